//! The grid dataset `mmp-grid/1`: a JSON manifest with `.npy` arrays beside it (DESIGN §3).
//!
//! ```json
//! {"format": "mmp-grid/1", "feature_names": ["road", ...], "connectivity": 8,
//!  "maps": [{"features": "map0.npy", "paths": [[[r, c], ...], ...], "weight": 1.0,
//!            "blocked": "map0_blocked.npy", "true_cost": "map0_cost.npy"}]}
//! ```

use super::feature_names;
use super::json::Located;
use super::npy::{read_f32, read_f64_2d, read_mask, write_f32, write_f64, write_mask};
use super::tabular::check_format;
use super::{write_json, IoError};
use crate::data::{DatasetHeader, GridDataset, GridRecord};
use crate::learn::GridMap;
use crate::plan::Connectivity;
use serde_json::{json, Value};
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The format tag.
pub const GRID_FORMAT: &str = "mmp-grid/1";

fn beside(manifest: &Path, rel: &str) -> PathBuf {
    manifest.parent().unwrap_or(Path::new(".")).join(rel)
}

/// Reads one feature map (H, W, d) and its optional mask, checking them against `dim`.
pub fn read_map(
    features: &Path,
    blocked: Option<&Path>,
    dim: Option<usize>,
) -> Result<GridMap, IoError> {
    let arr = read_f32(features, 3)?;
    map_from(features, (arr.shape, arr.data.into()), blocked, dim)
}

/// [`read_map`] with the features of a float32 file read in place from a memory map
/// ([`super::npy::read_f32_in_place`]: no copy; the file must not be truncated while the map
/// is in use). For a short-lived process that plans once on a large map (`mmp plan`).
pub fn read_map_in_place(
    features: &Path,
    blocked: Option<&Path>,
    dim: Option<usize>,
) -> Result<GridMap, IoError> {
    let arr = super::npy::read_f32_in_place(features, 3)?;
    map_from(features, arr, blocked, dim)
}

/// The map of features (shape (H, W, d), from the file `features`) and an optional mask file,
/// checked against `dim`.
fn map_from(
    features: &Path,
    (shape, data): (Vec<usize>, crate::mem::F32Array),
    blocked: Option<&Path>,
    dim: Option<usize>,
) -> Result<GridMap, IoError> {
    let (h, w, d) = (shape[0], shape[1], shape[2]);
    if let Some(expected) = dim {
        if d != expected {
            return Err(IoError::invalid(
                features,
                "(npy shape)",
                format!("{d} feature layers, but feature_names lists {expected}"),
            ));
        }
    }
    let mask = match blocked {
        Some(bp) => {
            let m = read_mask(bp)?;
            if m.shape != [h, w] {
                return Err(IoError::invalid(
                    bp,
                    "(npy shape)",
                    format!("mask shape {:?} differs from the map's {h}×{w}", m.shape),
                ));
            }
            Some(m.data)
        }
        None => None,
    };
    GridMap::from_array(h, w, d, data, mask)
        .map_err(|m| IoError::invalid(features, "(npy data)", m.to_string()))
}

/// Reads and validates a grid dataset, including every path against its map.
pub fn read_grid(path: &Path) -> Result<GridDataset, IoError> {
    parse_grid(&super::read_bytes(path)?, path)
}

/// [`read_grid`] on manifest bytes already in memory; arrays are read relative to `path`.
pub fn parse_grid(bytes: &[u8], path: &Path) -> Result<GridDataset, IoError> {
    parse_grid_part(bytes, path, None)
}

/// What grid manifest bytes (from `path`) say without the arrays: feature names,
/// connectivity, paths per map, whether any map has waypoints — for a driver that leaves the
/// maps to its workers.
pub fn parse_grid_header(bytes: &[u8], path: &Path) -> Result<DatasetHeader, IoError> {
    let value: Value = super::parse_json(bytes, path)?;
    let root = Located::root(&value, path);
    let (feature_names, connectivity, items) = manifest_fields(&root)?;
    let mut paths_per_map = Vec::with_capacity(items.len());
    let mut waypoints = false;
    for m in &items {
        paths_per_map.push(match m.opt("paths")? {
            Some(p) => p.items()?.len(),
            None => 0,
        });
        waypoints |= m.opt("waypoints")?.is_some();
    }
    Ok(DatasetHeader {
        kind: crate::data::ModelKind::Grid,
        feature_names,
        connectivity: Some(connectivity.count()),
        examples_per_part: paths_per_map,
        routes_per_graph: Vec::new(),
        tabular_loss: None,
        waypoints,
    })
}

/// The format check, feature names, connectivity and map entries of a manifest.
fn manifest_fields<'a>(
    root: &Located<'a>,
) -> Result<(Vec<String>, Connectivity, Vec<Located<'a>>), IoError> {
    check_format(root, GRID_FORMAT)?;
    let feature_names = feature_names(root)?;
    let connectivity = match root.opt("connectivity")? {
        Some(c) => {
            let k = c.usize()?;
            Connectivity::from_count(k as u32)
                .ok_or_else(|| c.err(format!("{k} must be 4 or 8")))?
        }
        None => Connectivity::Eight,
    };
    let maps_node = root.get("maps")?;
    let items = maps_node.items()?;
    if items.is_empty() {
        return Err(maps_node.err("the dataset has no maps"));
    }
    Ok((feature_names, connectivity, items))
}

/// Maps `part` of the grid manifest `bytes` from `path` (a shard; `None`: every map): only
/// their arrays are read; errors name the maps by their index in the whole manifest.
/// Refuses an empty or out-of-range part.
pub fn parse_grid_part(
    bytes: &[u8],
    path: &Path,
    part: Option<Range<usize>>,
) -> Result<GridDataset, IoError> {
    let value: Value = super::parse_json(bytes, path)?;
    let root = Located::root(&value, path);
    let (feature_names, connectivity, items) = manifest_fields(&root)?;
    let part = part.unwrap_or(0..items.len());
    if part.start >= part.end || part.end > items.len() {
        return Err(IoError::invalid(
            path,
            "maps",
            format!(
                "the part {}..{} is not a non-empty range of the {} maps",
                part.start,
                part.end,
                items.len()
            ),
        ));
    }
    let first_map = part.start;
    let items = &items[part];
    let mut maps = Vec::with_capacity(items.len());
    for m in items {
        let fp = beside(path, m.get("features")?.str()?);
        let bp = m
            .opt("blocked")?
            .map(|b| b.str().map(|s| beside(path, s)))
            .transpose()?;
        let map = Arc::new(read_map(&fp, bp.as_deref(), Some(feature_names.len()))?);
        // weights, paths and true costs are checked by GridDataset::new below
        let weight = match m.opt("weight")? {
            Some(w) => w.f64()?,
            None => 1.0,
        };
        // paths, waypoints or both; checked by GridDataset::new below
        let waypoints = match m.opt("waypoints")? {
            Some(node) => cell_lists(&node)?,
            None => Vec::new(),
        };
        let paths = match (m.opt("paths")?, waypoints.is_empty()) {
            (Some(node), _) => cell_lists(&node)?,
            (None, false) => Vec::new(),
            (None, true) => cell_lists(&m.get("paths")?)?,
        };
        let true_cost = match m.opt("true_cost")? {
            Some(tc) => {
                let tp = beside(path, tc.str()?);
                let arr = read_f64_2d(&tp)?;
                if arr.shape != [map.rows(), map.cols()] {
                    return Err(IoError::invalid(
                        &tp,
                        "(npy shape)",
                        format!(
                            "shape {:?} differs from the map's {}×{}",
                            arr.shape,
                            map.rows(),
                            map.cols()
                        ),
                    ));
                }
                crate::data::check_true_cost(&arr.data, map.cols())
                    .map_err(|e| IoError::invalid(&tp, "(npy data)", e))?;
                Some(arr.data)
            }
            None => None,
        };
        maps.push(GridRecord {
            map,
            paths,
            waypoints,
            weight,
            true_cost,
        });
    }
    GridDataset::new_part(first_map, feature_names, connectivity, maps)
        .map_err(|e| IoError::invalid(path, e.field, e.message))
}

/// A list of cell lists, `[[[r, c], ...], ...]`.
fn cell_lists(node: &Located<'_>) -> Result<Vec<Vec<(usize, usize)>>, IoError> {
    node.items()?
        .iter()
        .map(|p| {
            p.items()?
                .iter()
                .map(|c| c.pair("[row, col]"))
                .collect::<Result<_, _>>()
        })
        .collect()
}

/// Writes a grid dataset: `map{k}.npy` (float32), optional `map{k}_blocked.npy` and
/// `map{k}_cost.npy` beside the manifest, then the manifest (each atomically).
pub fn write_grid(manifest: &Path, ds: &GridDataset) -> Result<(), IoError> {
    let mut maps = Vec::new();
    for (k, rec) in ds.maps.iter().enumerate() {
        let m = &rec.map;
        let fname = format!("map{k}.npy");
        write_f32(
            &beside(manifest, &fname),
            &[m.rows(), m.cols(), m.dim()],
            m.features(),
        )?;
        let mut entry = json!({
            "features": fname,
            "paths": rec.paths.iter().map(|p| p.iter().map(|&(r, c)| [r, c]).collect::<Vec<_>>()).collect::<Vec<_>>(),
            "weight": rec.weight,
        });
        if !rec.waypoints.is_empty() {
            entry["waypoints"] = json!(rec
                .waypoints
                .iter()
                .map(|p| p.iter().map(|&(r, c)| [r, c]).collect::<Vec<_>>())
                .collect::<Vec<_>>());
        }
        if let Some(b) = m.blocked() {
            let bname = format!("map{k}_blocked.npy");
            write_mask(&beside(manifest, &bname), &[m.rows(), m.cols()], b)?;
            entry["blocked"] = json!(bname);
        }
        if let Some(tc) = &rec.true_cost {
            let cname = format!("map{k}_cost.npy");
            write_f64(&beside(manifest, &cname), &[m.rows(), m.cols()], tc)?;
            entry["true_cost"] = json!(cname);
        }
        maps.push(entry);
    }
    write_json(
        manifest,
        &json!({
            "format": GRID_FORMAT,
            "feature_names": ds.feature_names,
            "connectivity": ds.connectivity.count(),
            "maps": maps,
        }),
    )
}
