//! `mmp._mmp`: the Python extension. A thin shell over the `mmp` library: NumPy arrays in
//! and out, library errors turned into `ValueError` (bad input) or `OSError` (files), the GIL
//! released while training and planning. The public Python API is `python/mmp/__init__.py`.

use pyo3::prelude::*;

mod config;
mod data;
mod distributed;
mod errors;
mod interactive;
mod model;
mod observe;
mod planning;

use crate::{config::*, data::*, errors::*, model::*, observe::*, planning::*};

#[pymodule]
fn _mmp(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyGridData>()?;
    m.add_class::<PyTabularData>()?;
    m.add_class::<data::PyGraphData>()?;
    m.add_class::<PyModel>()?;
    m.add_function(wrap_pyfunction!(read_dataset, m)?)?;
    m.add_function(wrap_pyfunction!(train, m)?)?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(solve, m)?)?;
    m.add_function(wrap_pyfunction!(generate_nav, m)?)?;
    m.add_function(wrap_pyfunction!(generate_graph, m)?)?;
    m.add_function(wrap_pyfunction!(shortest_route, m)?)?;
    m.add_class::<planning::PyGraph>()?;
    m.add_class::<PyConfig>()?;
    m.add_class::<distributed::PyHeader>()?;
    m.add_class::<distributed::PyShard>()?;
    m.add_function(wrap_pyfunction!(distributed::dataset_part, m)?)?;
    m.add_function(wrap_pyfunction!(distributed::train_remote_py, m)?)?;
    m.add_function(wrap_pyfunction!(interactive::dagger_py, m)?)?;
    m.add_function(wrap_pyfunction!(interactive::coactive_py, m)?)?;
    Ok(())
}
