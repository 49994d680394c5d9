//! Bindings of the Büchi solver and the independent verifier.

use crate::game::Game;
use numpy::PyArray1;
use pyo3::prelude::*;
use sensynth_core::solve::{NO_ACTION, NO_RANK};
use std::sync::Arc;

/// The complete-information solution (core object; use `sensynth.Solution`).
#[pyclass(frozen, module = "sensynth._core")]
pub struct Solution {
    pub(crate) inner: Arc<sensynth_core::solve::Solution>,
}

#[pymethods]
impl Solution {
    /// Win₁ as a bool mask.
    #[getter]
    fn win<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_vec(py, self.inner.win.to_bools())
    }

    /// Rank per state, -1 outside Win₁.
    #[getter]
    fn rank<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        PyArray1::from_vec(
            py,
            self.inner
                .rank
                .iter()
                .map(|&r| if r == NO_RANK { -1 } else { r as i64 })
                .collect(),
        )
    }

    /// WS action id per state, -1 where undefined.
    #[getter]
    fn strategy<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        PyArray1::from_vec(
            py,
            self.inner
                .strategy
                .iter()
                .map(|&a| if a == NO_ACTION { -1 } else { a as i64 })
                .collect(),
        )
    }

    /// Per edge (CSR order): does it lead into Win₁?
    #[getter]
    fn allowed<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_vec(py, self.inner.allowed.to_bools())
    }

    /// Number of rank layers.
    #[getter]
    fn num_layers(&self) -> u32 {
        self.inner.num_layers
    }

    /// Rounds of the outer fixed point.
    #[getter]
    fn iterations(&self) -> u32 {
        self.inner.iterations
    }

    /// Number of winning states.
    #[getter]
    fn num_winning(&self) -> usize {
        self.inner.win.count()
    }

    /// Independent check; returns None or the first violated property.
    fn verify(&self, py: Python<'_>, game: &Game) -> Option<String> {
        let (g, s) = (game.inner.clone(), self.inner.clone());
        py.detach(move || sensynth_core::verify::verify_solution(&g, &s).err())
    }
}

/// Solve the Büchi game (GIL released).
#[pyfunction]
pub fn solve_buchi(py: Python<'_>, game: &Game) -> Solution {
    let g = game.inner.clone();
    let sol = py.detach(move || sensynth_core::solve::solve_buchi(&g));
    Solution {
        inner: Arc::new(sol),
    }
}
