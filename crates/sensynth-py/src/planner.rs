//! Bindings of the belief-based planner and the simulator.

use crate::arrays::slice;
use crate::errors::IntoPy;
use crate::game::Game;
use crate::solve::Solution;
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rand_chacha::ChaCha8Rng;
use sensynth_core::belief::Belief;
use sensynth_core::planner::{DeadEndReason, Decision};
use sensynth_core::progress::ProgressMode;
use sensynth_core::sensing::SensingAnswer;
use sensynth_core::sim::{self, Environment, GreedyEnvironment, SimOptions, UniformEnvironment};
use sensynth_core::Error;
use std::sync::Arc;

/// The online planner (core object; use `sensynth.Planner`).
#[pyclass(module = "sensynth._core")]
pub struct Planner {
    inner: sensynth_core::planner::Planner,
    sol: Arc<sensynth_core::solve::Solution>,
}

fn reason_name(r: DeadEndReason) -> &'static str {
    match r {
        DeadEndReason::NoSensingStrategy => "no sensing strategy",
        DeadEndReason::SensingBudget => "no sensing strategy within budget",
    }
}

fn belief_of(game: &sensynth_core::game::Game, states: &[u32]) -> PyResult<Belief> {
    if states.is_empty() {
        return Err(Error::invalid("a belief must hold at least one state")).py();
    }
    if let Some(&q) = states.iter().find(|&&q| q as usize >= game.num_states()) {
        return Err(Error::UnknownState {
            context: "belief".into(),
            id: q as u64,
            num_states: game.num_states(),
        })
        .py();
    }
    Ok(Belief::new(states.to_vec()))
}

/// A Python callable `env(state) -> action id` as an environment (called with the GIL held).
struct CallbackEnvironment {
    f: Py<PyAny>,
}

impl Environment for CallbackEnvironment {
    fn choose(
        &mut self,
        game: &sensynth_core::game::Game,
        q: u32,
        _rng: &mut ChaCha8Rng,
    ) -> sensynth_core::Result<Option<u32>> {
        Python::attach(|py| {
            let r = self.f.call1(py, (q,)).map_err(|e| {
                Error::invalid(format!("environment callback failed at state {q}: {e}"))
            })?;
            if r.is_none(py) {
                return Ok(None);
            }
            let a: u32 = r.extract(py).map_err(|_| {
                Error::invalid(format!(
                    "environment callback at state {q} must return an action id or None"
                ))
            })?;
            if game.successor(q, a).is_none() {
                return Err(Error::invalid(format!(
                    "environment callback chose action {a}, not enabled at state {q}"
                )));
            }
            Ok(Some(a))
        })
    }
}

#[pymethods]
impl Planner {
    #[new]
    #[pyo3(signature = (game, solution, mode="paper", seed=0, sensing_budget=sensynth_core::planner::DEFAULT_SENSING_BUDGET))]
    fn new(
        game: &Game,
        solution: &Solution,
        mode: &str,
        seed: u64,
        sensing_budget: u64,
    ) -> PyResult<Self> {
        let mode = ProgressMode::parse(mode).py()?;
        if solution.inner.win.universe() != game.inner.num_states() {
            return Err(Error::invalid(
                "Planner(): the solution belongs to another game",
            ))
            .py();
        }
        let inner = sensynth_core::planner::Planner::new(
            game.inner.clone(),
            &solution.inner,
            mode,
            seed,
            sensing_budget,
        );
        Ok(Planner {
            inner,
            sol: solution.inner.clone(),
        })
    }

    /// Start a run from observation `obs`.
    fn reset(&mut self, obs: u32) -> PyResult<()> {
        self.inner.reset(obs, &self.sol.win).py()
    }

    /// Start from an explicit belief.
    fn set_belief(&mut self, states: PyReadonlyArray1<'_, u32>) -> PyResult<()> {
        let b = belief_of(self.inner.game(), slice(&states, "belief")?)?;
        self.inner.set_belief(b);
        Ok(())
    }

    /// (kind, id, extra): kind 0 = sense (id sensor, extra depth), 1 = act (id action, extra
    /// 1 for the dead-end fallback).
    fn decide(&mut self) -> PyResult<(u8, u32, u32)> {
        Ok(match self.inner.decide().py()? {
            Decision::Sense { sensor, depth } => (0, sensor, depth),
            Decision::Act { action, fallback } => (1, action, fallback as u32),
        })
    }

    /// Sensor answer.
    fn sensed(&mut self, sensor: u32, value: bool) -> PyResult<()> {
        self.inner.sensed(sensor, value).py()
    }

    /// Own action and the observation after it.
    fn acted(&mut self, action: u32, obs: u32) -> PyResult<()> {
        self.inner.acted(action, obs).py()
    }

    /// Environment move and the observation after it.
    fn env_moved(&mut self, obs: u32) -> PyResult<()> {
        self.inner.env_moved(obs).py()
    }

    /// Current belief (sorted state ids).
    #[getter]
    fn belief<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<u32>>> {
        Ok(PyArray1::from_slice(py, self.inner.belief().py()?.states()))
    }

    /// Dead ends met: list of (belief, reason).
    #[getter]
    fn dead_ends(&self) -> Vec<(Vec<u32>, &'static str)> {
        self.inner
            .dead_ends
            .iter()
            .map(|d| (d.belief.clone(), reason_name(d.reason)))
            .collect()
    }

    /// Support of f_P at a belief (None where undefined).
    fn progress_support(&self, states: PyReadonlyArray1<'_, u32>) -> PyResult<Option<Vec<u32>>> {
        let b = belief_of(self.inner.game(), slice(&states, "belief")?)?;
        Ok(self.inner.tables().support(b.states(), self.inner.mode()))
    }

    /// allow(B) as action ids.
    fn allowed_actions(&self, states: PyReadonlyArray1<'_, u32>) -> PyResult<Vec<u32>> {
        let b = belief_of(self.inner.game(), slice(&states, "belief")?)?;
        Ok(self.inner.tables().allowed_actions(b.states()))
    }

    /// f_S at a belief: ("reach", -1, 0) | ("sense", sensor, depth) | ("unsolvable", -1, -1) |
    /// ("over_budget", -1, nodes).
    fn sensing_query(
        &mut self,
        states: PyReadonlyArray1<'_, u32>,
    ) -> PyResult<(&'static str, i64, i64)> {
        let b = belief_of(self.inner.game(), slice(&states, "belief")?)?;
        let game = self.inner.game().clone();
        let tables = self.inner.tables().clone();
        Ok(
            match self.inner.sensing_mut().query(&game, &tables, b.states()) {
                SensingAnswer::Reach => ("reach", -1, 0),
                SensingAnswer::Sense { sensor, depth } => ("sense", sensor as i64, depth as i64),
                SensingAnswer::Unsolvable => ("unsolvable", -1, -1),
                SensingAnswer::OverBudget { nodes } => ("over_budget", -1, nodes as i64),
            },
        )
    }

    /// Number of beliefs in the sensing cache.
    #[getter]
    fn cache_size(&self) -> usize {
        self.inner.sensing().len()
    }

    /// Nodes visited by all sensing searches.
    #[getter]
    fn sensing_nodes(&self) -> u64 {
        self.inner.sensing().total_visited
    }

    /// The sensing cache as JSON text.
    fn cache_json(&self) -> String {
        self.inner.sensing().to_json(self.inner.game())
    }

    /// Load a sensing cache saved by `cache_json`; returns the number of entries.
    fn load_cache_json(&mut self, text: &str) -> PyResult<usize> {
        let game = self.inner.game().clone();
        self.inner.sensing_mut().load_json(&game, text).py()
    }

    /// Run the simulator; `env` is "uniform", a score array (greedy, least score first) or a
    /// callable `state -> action id | None`. Returns a dict of numpy arrays.
    #[pyo3(signature = (steps, seed, env, initial_state=None, record_beliefs=false))]
    fn simulate<'py>(
        &mut self,
        py: Python<'py>,
        steps: usize,
        seed: u64,
        env: Bound<'py, PyAny>,
        initial_state: Option<u32>,
        record_beliefs: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let game = self.inner.game().clone();
        let sol = self.sol.clone();
        let opts = SimOptions {
            steps,
            seed,
            initial_state,
            record_beliefs,
        };
        let trace = if let Ok(s) = env.extract::<String>() {
            if s != "uniform" {
                return Err(Error::invalid(format!("simulate(): unknown environment '{s}' (use 'uniform', a score array or a callable)"))).py();
            }
            let planner = &mut self.inner;
            py.detach(move || sim::simulate(&game, &sol, planner, &mut UniformEnvironment, &opts))
        } else if let Ok(arr) = env.extract::<PyReadonlyArray1<'_, i64>>() {
            let score = slice(&arr, "environment score")?.to_vec();
            let planner = &mut self.inner;
            py.detach(move || sim::simulate(&game, &sol, planner, &mut GreedyEnvironment { score }, &opts))
        } else if env.is_callable() {
            let mut cb = CallbackEnvironment { f: env.unbind() };
            sim::simulate(&game, &sol, &mut self.inner, &mut cb, &opts)
        } else {
            return Err(Error::invalid("simulate(): env must be 'uniform', an int64 score array or a callable")).py();
        }
        .py()?;
        let d = PyDict::new(py);
        d.set_item("kind", PyArray1::from_vec(py, trace.kind))?;
        d.set_item("action", PyArray1::from_vec(py, trace.action))?;
        d.set_item("value", PyArray1::from_vec(py, trace.value))?;
        d.set_item("belief_size", PyArray1::from_vec(py, trace.belief_size))?;
        d.set_item("state", PyArray1::from_vec(py, trace.state))?;
        d.set_item("in_f", PyArray1::from_vec(py, trace.in_f))?;
        d.set_item("decision_ns", PyArray1::from_vec(py, trace.decision_ns))?;
        d.set_item("fallback", PyArray1::from_vec(py, trace.fallback))?;
        d.set_item("sensing_phases", trace.sensing_phases)?;
        d.set_item("initial_state", trace.initial_state)?;
        d.set_item(
            "belief_offsets",
            PyArray1::from_vec(py, trace.belief_offsets),
        )?;
        d.set_item("belief_states", PyArray1::from_vec(py, trace.belief_states))?;
        d.set_item("stopped", trace.stopped)?;
        Ok(d)
    }
}
