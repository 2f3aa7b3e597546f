//! Reading a dataset file of any kind, told apart by its `format` field.

use super::Dataset;
use crate::io::IoError;
use crate::model::ModelKind;
use std::path::Path;

/// Reads a dataset file once: its bytes and the format its `format` field names.
pub(crate) fn read_tagged(path: &Path) -> Result<(Vec<u8>, ModelKind), IoError> {
    let bytes = crate::io::read_bytes(path)?;
    let v: serde_json::Value = crate::io::parse_json(&bytes, path)?;
    let invalid = |message: String| IoError::Invalid {
        path: path.to_path_buf(),
        field: "format".into(),
        message,
    };
    let format = match v.get("format").and_then(|f| f.as_str()) {
        Some("mmp-grid/1") => ModelKind::Grid,
        Some("mmp-tabular/1") => ModelKind::Tabular,
        Some("mmp-graph/1") => ModelKind::Graph,
        Some(other) => {
            return Err(invalid(format!(
                "unknown format \"{other}\" (expected \"mmp-grid/1\", \"mmp-tabular/1\" or \"mmp-graph/1\")"
            )))
        }
        None => {
            return Err(invalid(
                "missing field \"format\" (expected \"mmp-grid/1\", \"mmp-tabular/1\" or \"mmp-graph/1\")".into(),
            ))
        }
    };
    Ok((bytes, format))
}

/// Reads a grid manifest (`mmp-grid/1`), a tabular dataset (`mmp-tabular/1`) or a graph
/// manifest (`mmp-graph/1`), told apart by their `format` field.
pub fn read_dataset(path: &Path) -> Result<Dataset, IoError> {
    let (bytes, format) = read_tagged(path)?;
    Ok(match format {
        ModelKind::Grid => Dataset::Grid(crate::io::grid::parse_grid(&bytes, path)?),
        ModelKind::Tabular => Dataset::Tabular(crate::io::tabular::parse_tabular(&bytes, path)?),
        ModelKind::Graph => Dataset::Graph(crate::io::graph::parse_graph_dataset(&bytes, path)?),
    })
}
