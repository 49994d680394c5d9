//! `sensynth._core`: thin PyO3 bindings of sensynth-core. Each binding converts its arguments,
//! calls the core (with the GIL released for heavy work) and wraps the result.

mod arrays;
mod closed_loop;
mod errors;
mod game;
mod planner;
mod solve;

use pyo3::prelude::*;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<game::Arena>()?;
    m.add_class::<game::Dba>()?;
    m.add_class::<game::Game>()?;
    m.add_class::<solve::Solution>()?;
    m.add_class::<planner::Planner>()?;
    m.add_function(wrap_pyfunction!(solve::solve_buchi, m)?)?;
    m.add_function(wrap_pyfunction!(closed_loop::verify, m)?)?;
    m.add_function(wrap_pyfunction!(closed_loop::design_sensors, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
