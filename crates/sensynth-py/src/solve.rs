//! Bindings of the Büchi solver and the solution's certificate check.

use crate::errors::IntoPy;
use crate::game::Game;
use numpy::PyArray1;
use pyo3::prelude::*;

/// The complete-information solution, holding its game (core object; use `sensynth.Solution`).
#[pyclass(frozen, module = "sensynth._core")]
pub struct Solution {
    pub(crate) inner: sensynth_core::solve::Solution,
}

impl Solution {
    /// This solution seen from `game`: its own game or one differing only in its sensors;
    /// any other game is an `InvalidArgumentError` naming the call.
    pub fn for_game(&self, game: &Game, context: &str) -> PyResult<sensynth_core::solve::Solution> {
        self.inner.for_game(&game.inner, context).py()
    }
}

fn with_minus_one(v: impl Iterator<Item = Option<u32>>) -> Vec<i64> {
    v.map(|x| x.map_or(-1, i64::from)).collect()
}

#[pymethods]
impl Solution {
    /// The game solved.
    #[getter]
    fn game(&self) -> Game {
        Game {
            inner: self.inner.game().clone(),
        }
    }

    /// Win₁ as a bool mask.
    #[getter]
    fn win<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_vec(py, self.inner.win.to_bools())
    }

    /// Rank per state, -1 outside Win₁.
    #[getter]
    fn rank<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        let n = self.inner.num_states() as u32;
        PyArray1::from_vec(py, with_minus_one((0..n).map(|q| self.inner.rank(q))))
    }

    /// WS action id per state, -1 where undefined.
    #[getter]
    fn strategy<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        let n = self.inner.num_states() as u32;
        PyArray1::from_vec(py, with_minus_one((0..n).map(|q| self.inner.strategy(q))))
    }

    /// Per edge (CSR order): does it lead into Win₁?
    #[getter]
    fn allowed<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_vec(py, self.inner.allowed.to_bools())
    }

    /// Was the solved game a product with implicit edges (computed from its arena and
    /// automaton, not stored)?
    #[getter]
    fn implicit_product(&self) -> bool {
        self.inner.game().graph.graph.is_implicit()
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

    /// The solution and its game as bytes (see `from_bytes`), for pickling.
    fn to_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, pyo3::types::PyBytes> {
        let s = self.inner.clone();
        let b = py.detach(move || s.to_bytes());
        pyo3::types::PyBytes::new(py, &b)
    }

    /// A solution and its game from `to_bytes`.
    #[staticmethod]
    fn from_bytes(py: Python<'_>, data: Vec<u8>) -> PyResult<Solution> {
        let s = py
            .detach(move || sensynth_core::solve::Solution::from_bytes(&data))
            .py()?;
        Ok(Solution { inner: s })
    }

    /// The certificate check against the solution's game; None, or the first violated
    /// property.
    fn certify(&self, py: Python<'_>) -> Option<String> {
        let s = self.inner.clone();
        py.detach(move || sensynth_core::certificate::check_solution(&s).err())
    }
}

/// Solve the Büchi game (GIL released).
#[pyfunction]
pub fn solve_buchi(py: Python<'_>, game: &Game) -> Solution {
    let g = game.inner.clone();
    Solution {
        inner: py.detach(move || sensynth_core::solve::solve_buchi(&g)),
    }
}
