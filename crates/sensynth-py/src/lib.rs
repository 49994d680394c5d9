//! `sensynth._core`: thin PyO3 bindings of sensynth-core. Each binding converts its arguments,
//! calls the core (with the GIL released for heavy work) and wraps the result.

mod arrays;
mod closed_loop;
mod controller;
mod errors;
mod exact;
mod game;
mod noisy;
mod planner;
mod solve;
mod values;

use pyo3::prelude::*;
use sensynth_core::composite::StepKind;
use sensynth_core::progress::ProgressMode;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // The environment is checked by `sensynth/__init__.py` (check_environment), not here: a
    // failed extension import could not be reported by the command line as one line.
    m.add_function(wrap_pyfunction!(check_environment, m)?)?;
    m.add_class::<game::ModelBuilder>()?;
    m.add_class::<game::Arena>()?;
    m.add_class::<game::Dba>()?;
    m.add_class::<game::Game>()?;
    m.add_class::<solve::Solution>()?;
    m.add_class::<planner::Planner>()?;
    m.add_class::<planner::Sense>()?;
    m.add_class::<planner::Act>()?;
    m.add_class::<planner::SensingAnswer>()?;
    m.add_class::<controller::ControllerMachine>()?;
    m.add_function(wrap_pyfunction!(solve::solve_buchi, m)?)?;
    m.add_class::<values::Values>()?;
    m.add_function(wrap_pyfunction!(values::values, m)?)?;
    m.add_class::<exact::ExactResult>()?;
    m.add_class::<exact::ExactController>()?;
    m.add_function(wrap_pyfunction!(exact::solve_exact, m)?)?;
    m.add("DEFAULT_MAX_SETS", sensynth_core::exact::DEFAULT_MAX_SETS)?;
    m.add(
        "DEFAULT_MAX_ANTICHAIN",
        sensynth_core::exact::DEFAULT_MAX_ANTICHAIN,
    )?;
    m.add_function(wrap_pyfunction!(closed_loop::verify, m)?)?;
    m.add_function(wrap_pyfunction!(closed_loop::design_sensors, m)?)?;
    m.add_function(wrap_pyfunction!(controller::export_controller, m)?)?;
    m.add_function(wrap_pyfunction!(noisy::with_sensor_errors, m)?)?;
    m.add_function(wrap_pyfunction!(noisy::sensor_errors, m)?)?;
    m.add_function(wrap_pyfunction!(noisy::sensor_likelihood, m)?)?;
    m.add_function(wrap_pyfunction!(noisy::sensor_likelihoods, m)?)?;
    m.add_function(wrap_pyfunction!(set_threads, m)?)?;
    m.add_function(wrap_pyfunction!(threads, m)?)?;
    m.add("DEFAULT_RISK", sensynth_core::noisy::DEFAULT_RISK)?;
    m.add(
        "DEFAULT_READING_BUDGET",
        sensynth_core::noisy::DEFAULT_READING_BUDGET,
    )?;
    m.add("MAX_DELAY", sensynth_core::game::sensors::MAX_DELAY)?;
    // Constants defined once, in the core; the Python side reads them from here.
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    let modes: Vec<&str> = ProgressMode::ALL.iter().map(|m| m.name()).collect();
    m.add("MODES", modes)?;
    m.add("TEST_MODES", vec![ProgressMode::Fixed.name()])?;
    m.add(
        "DEFAULT_SENSING_BUDGET",
        sensynth_core::composite::DEFAULT_SENSING_BUDGET,
    )?;
    m.add(
        "DEFAULT_MAX_CONFIGURATIONS",
        sensynth_core::closed_loop::DEFAULT_MAX_CONFIGURATIONS,
    )?;
    m.add(
        "DEFAULT_MAX_NODES",
        sensynth_core::controller::DEFAULT_MAX_NODES,
    )?;
    let kinds: Vec<&str> = StepKind::ALL.iter().map(|k| k.name()).collect();
    m.add("STEP_KINDS", kinds)?;
    m.add("SYSTEM", sensynth_core::game::Player::System as u8)?;
    m.add(
        "ENVIRONMENT",
        sensynth_core::game::Player::Environment as u8,
    )?;
    m.add("RANDOM", sensynth_core::game::Player::Random as u8)?;
    Ok(())
}

/// Check the environment variables the core reads (`SENSYNTH_THREADS`, `SENSYNTH_PRODUCT`,
/// `SENSYNTH_TIMINGS`): an `InvalidArgumentError` naming the variable and its value.
#[pyfunction]
fn check_environment() -> PyResult<()> {
    sensynth_core::parallel::check_environment().map_err(errors::to_py)
}

/// Use `threads` threads in the core's parallel passes (None: the default).
#[pyfunction]
#[pyo3(signature = (threads))]
fn set_threads(threads: Option<i64>) -> PyResult<()> {
    sensynth_core::parallel::set_threads(threads).map_err(errors::to_py)
}

/// The threads the core's parallel passes use.
#[pyfunction]
fn threads() -> usize {
    sensynth_core::parallel::threads()
}
