//! Bindings of the closed-loop verifier and sensor design.

use crate::arrays::natural;
use crate::errors::IntoPy;
use crate::game::Game;
use crate::solve::Solution;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sensynth_core::closed_loop::{self, Path};
use sensynth_core::progress::ProgressMode;

type StepTuple = (&'static str, u32, Option<bool>, u32, u32);

fn path_dict<'py>(py: Python<'py>, p: &Path) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("initial_state", p.initial_state)?;
    let steps: Vec<StepTuple> = p
        .steps
        .iter()
        .map(|s| (s.kind.name(), s.id, s.value, s.state, s.obs))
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
    sensing_budget: &Bound<'py, PyAny>,
    max_configurations: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let mode = ProgressMode::parse(mode).py()?;
    let sol = solution.for_game(game, "verify()")?;
    let budget = natural(sensing_budget, "verify(): sensing_budget")?;
    let max = natural(max_configurations, "verify(): max_configurations")?;
    let v = py
        .detach(move || closed_loop::verify(&sol, mode, budget, max))
        .py()?;
    verification_dict(py, &v)
}

/// A verdict as the dict `sensynth.verify` reads.
pub(crate) fn verification_dict<'py>(
    py: Python<'py>,
    v: &closed_loop::Verification,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("mode", &v.mode)?;
    d.set_item("configurations", v.configurations)?;
    d.set_item("beliefs", v.beliefs)?;
    d.set_item("complete", v.complete)?;
    d.set_item("losing_initial", v.losing_initial.clone())?;
    d.set_item("dead_end_free", v.dead_end_free)?;
    d.set_item("dead_ends", v.dead_ends)?;
    d.set_item("almost_sure", v.almost_sure)?;
    d.set_item("probability", v.probability)?;
    let paths = [
        ("counterexample", &v.counterexample),
        ("losing_loop", &v.losing_loop),
    ];
    for (key, p) in paths {
        d.set_item(key, p.as_ref().map(|p| path_dict(py, p)).transpose()?)?;
    }
    d.set_item("loop_configurations", v.loop_configurations.clone())?;
    Ok(d)
}

/// Greedy sensor design; returns (keep, cost, full_set_ok, verifications).
#[pyfunction]
#[pyo3(signature = (game, solution, mode, costs, sensing_budget, max_configurations))]
pub fn design_sensors<'py>(
    py: Python<'py>,
    game: &Game,
    solution: &Solution,
    mode: &str,
    costs: Vec<f64>,
    sensing_budget: &Bound<'py, PyAny>,
    max_configurations: &Bound<'py, PyAny>,
) -> PyResult<(Vec<usize>, f64, bool, u32)> {
    let mode = ProgressMode::parse(mode).py()?;
    let sol = solution.for_game(game, "design_sensors()")?;
    let budget = natural(sensing_budget, "design_sensors(): sensing_budget")?;
    let max = natural(max_configurations, "design_sensors(): max_configurations")?;
    let d = py
        .detach(move || {
            sensynth_core::sensor_design::design_sensors(&sol, mode, &costs, budget, max)
        })
        .py()?;
    Ok((d.keep, d.cost, d.full_set_ok, d.verifications))
}
