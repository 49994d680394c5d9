//! Bindings of the closed-loop verifier and sensor design.

use crate::errors::IntoPy;
use crate::game::Game;
use crate::solve::Solution;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sensynth_core::closed_loop::{self, Path};
use sensynth_core::progress::{ProgressMode, ProgressTables};
use sensynth_core::Error;

fn path_dict<'py>(py: Python<'py>, p: &Path) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("initial_state", p.initial_state)?;
    let steps: Vec<(u8, u32, i8, u32, u32)> = p
        .steps
        .iter()
        .map(|s| (s.kind, s.id, s.value, s.state, s.obs))
        .collect();
    d.set_item("steps", steps)?;
    d.set_item("belief", p.belief.clone())?;
    Ok(d)
}

/// Verify the composite controller; returns a dict (see `sensynth.verify`).
#[pyfunction]
#[pyo3(signature = (game, solution, mode, sensing_budget, max_configurations))]
pub fn verify<'py>(
    py: Python<'py>,
    game: &Game,
    solution: &Solution,
    mode: &str,
    sensing_budget: u64,
    max_configurations: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let mode = ProgressMode::parse(mode).py()?;
    let (g, s) = (game.inner.clone(), solution.inner.clone());
    if s.win.universe() != g.num_states() {
        return Err(Error::invalid(
            "verify(): the solution belongs to another game",
        ))
        .py();
    }
    let v = py
        .detach(move || {
            let tables = ProgressTables::new(&g, &s);
            closed_loop::verify(&g, &s, &tables, mode, sensing_budget, max_configurations)
        })
        .py()?;
    let d = PyDict::new(py);
    d.set_item("mode", v.mode.name())?;
    d.set_item("configurations", v.configurations)?;
    d.set_item("beliefs", v.beliefs)?;
    d.set_item("complete", v.complete)?;
    d.set_item("losing_initial", v.losing_initial)?;
    d.set_item("dead_end_free", v.dead_end_free)?;
    d.set_item("dead_ends", v.dead_ends)?;
    d.set_item("almost_sure", v.almost_sure)?;
    d.set_item(
        "counterexample",
        v.counterexample
            .as_ref()
            .map(|p| path_dict(py, p))
            .transpose()?,
    )?;
    d.set_item(
        "losing_loop",
        v.losing_loop
            .as_ref()
            .map(|p| path_dict(py, p))
            .transpose()?,
    )?;
    d.set_item("loop_configurations", v.loop_configurations)?;
    Ok(d)
}

/// Greedy sensor design; returns (keep, cost, full_set_ok, verifications).
#[pyfunction]
#[pyo3(signature = (game, solution, mode, costs, sensing_budget, max_configurations))]
pub fn design_sensors(
    py: Python<'_>,
    game: &Game,
    solution: &Solution,
    mode: &str,
    costs: Vec<f64>,
    sensing_budget: u64,
    max_configurations: u64,
) -> PyResult<(Vec<usize>, f64, bool, u32)> {
    let mode = ProgressMode::parse(mode).py()?;
    let (g, s) = (game.inner.clone(), solution.inner.clone());
    let d = py
        .detach(move || {
            closed_loop::design_sensors(&g, &s, mode, &costs, sensing_budget, max_configurations)
        })
        .py()?;
    Ok((d.keep, d.cost, d.full_set_ok, d.verifications))
}
