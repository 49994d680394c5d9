//! Bindings of the quantitative solver: values of 2½-player Büchi games as certified
//! intervals.

use crate::errors::IntoPy;
use crate::game::Game;
use crate::solve::Solution;
use numpy::PyArray1;
use pyo3::prelude::*;
use std::time::{Duration, Instant};

/// The values of a game (core object; use `sensynth.Values`).
#[pyclass(frozen, module = "sensynth._core")]
pub struct Values {
    pub(crate) inner: sensynth_core::solve::Values,
}

/// The instant `seconds` from now; None (no deadline) for a span too long to represent.
fn deadline_after(seconds: f64) -> Option<Instant> {
    Duration::try_from_secs_f64(seconds.max(0.0))
        .ok()
        .and_then(|d| Instant::now().checked_add(d))
}

fn ids(v: &[Option<u32>]) -> Vec<i64> {
    v.iter().map(|x| x.map_or(-1, i64::from)).collect()
}

#[pymethods]
impl Values {
    /// Lower bounds per state.
    #[getter]
    fn lo<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.lo.clone())
    }

    /// Upper bounds per state.
    #[getter]
    fn hi<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.hi.clone())
    }

    /// The system's action id per state, -1 where none.
    #[getter]
    fn strategy<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        PyArray1::from_vec(py, ids(&self.inner.strategy))
    }

    /// The adversary's action id per state, -1 where none.
    #[getter]
    fn adversary_strategy<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        PyArray1::from_vec(py, ids(&self.inner.adversary))
    }

    /// The width asked for.
    #[getter]
    fn epsilon(&self) -> f64 {
        self.inner.epsilon
    }

    /// Is hi − lo ≤ ε everywhere?
    #[getter]
    fn complete(&self) -> bool {
        self.inner.complete
    }

    /// Strategy evaluations made.
    #[getter]
    fn evaluations(&self) -> u32 {
        self.inner.evaluations
    }

    /// The interval at the initial states (smallest lo, smallest hi).
    #[getter]
    fn initial(&self) -> (f64, f64) {
        self.inner.initial()
    }

    /// The solution the values belong to.
    #[getter]
    fn solution(&self) -> Solution {
        Solution {
            inner: self.inner.solution().clone(),
        }
    }

    /// The game.
    #[getter]
    fn game(&self) -> Game {
        Game {
            inner: self.inner.game().clone(),
        }
    }

    /// Re-evaluate both strategies on the whole game: (holds, first failing state or None,
    /// fresh lower bounds of val σ, fresh upper bounds of val τ, complete).
    #[allow(clippy::type_complexity)]
    #[pyo3(signature = (time_limit=None))]
    fn certify<'py>(
        &self,
        py: Python<'py>,
        time_limit: Option<f64>,
    ) -> (
        bool,
        Option<u32>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
        bool,
    ) {
        let v = self.inner.clone();
        let deadline = time_limit.and_then(deadline_after);
        let c = py.detach(move || sensynth_core::solve::certify(&v, deadline));
        let complete = c.system.complete && c.adversary.complete;
        (
            c.holds,
            c.failure,
            PyArray1::from_vec(py, c.system.lo),
            PyArray1::from_vec(py, c.adversary.hi),
            complete,
        )
    }
}

/// The values of the solution's game (GIL released).
#[pyfunction]
#[pyo3(signature = (solution, epsilon=sensynth_core::solve::value::DEFAULT_EPSILON, max_iterations=100, time_limit=None))]
pub fn values(
    py: Python<'_>,
    solution: &Solution,
    epsilon: f64,
    max_iterations: u32,
    time_limit: Option<f64>,
) -> PyResult<Values> {
    if let Some(t) = time_limit {
        if t.is_nan() || t <= 0.0 {
            return Err(sensynth_core::Error::invalid(format!(
                "time_limit must be positive, got {t}"
            )))
            .py();
        }
    }
    let sol = solution.inner.clone();
    let opts = sensynth_core::solve::ValueOptions {
        epsilon,
        max_iterations,
        deadline: time_limit.and_then(deadline_after),
    };
    let v = py
        .detach(move || sensynth_core::solve::values(&sol, &opts))
        .py()?;
    Ok(Values { inner: v })
}
