//! Bindings of the planner (the composite strategy sampled along a run) and the simulator.

use crate::arrays::{arg_ids, natural, natural_u32};
use crate::errors::IntoPy;
use crate::game::Game;
use crate::solve::Solution;
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rand_chacha::ChaCha8Rng;
use sensynth_core::belief::Belief;
use sensynth_core::noisy::{
    EnvModel, NoiseOptions, Posterior, DEFAULT_READING_BUDGET, DEFAULT_RISK,
};
use sensynth_core::planner::Decision;
use sensynth_core::progress::ProgressMode;
use sensynth_core::sim::{self, Environment, GreedyEnvironment, SimOptions, UniformEnvironment};
use sensynth_core::Error;
use std::sync::Arc;

/// Decision: apply sensing action `sensor`; `depth` sensing actions suffice at worst.
#[pyclass(frozen, eq, hash, get_all, module = "sensynth._core")]
#[derive(Clone, PartialEq, Eq, Hash)]
pub struct Sense {
    sensor: String,
    depth: u32,
}

#[pymethods]
impl Sense {
    #[new]
    fn new(sensor: String, depth: u32) -> Self {
        Sense { sensor, depth }
    }

    fn __repr__(&self) -> String {
        format!("Sense(sensor={:?}, depth={})", self.sensor, self.depth)
    }
}

/// Decision: apply physical action `action` (`fallback`: chosen at a dead end).
#[pyclass(frozen, eq, hash, get_all, module = "sensynth._core")]
#[derive(Clone, PartialEq, Eq, Hash)]
pub struct Act {
    action: String,
    fallback: bool,
}

#[pymethods]
impl Act {
    #[new]
    #[pyo3(signature = (action, fallback=false))]
    fn new(action: String, fallback: bool) -> Self {
        Act { action, fallback }
    }

    fn __repr__(&self) -> String {
        let fb = if self.fallback { "True" } else { "False" };
        format!("Act(action={:?}, fallback={fb})", self.action)
    }
}

/// f_S at a belief.
#[pyclass(frozen, module = "sensynth._core")]
pub enum SensingAnswer {
    /// f_P is defined: no sensing needed.
    Reach {},
    /// Sense `sensor`; `depth` sensing actions suffice at worst.
    Sense {
        /// Sensor name.
        sensor: String,
        /// Worst-case sensing actions.
        depth: u32,
    },
    /// No sensing strategy exists (a dead end).
    Unsolvable {},
    /// The search met its node budget.
    OverBudget {
        /// Nodes visited.
        nodes: u64,
    },
}

/// A posterior as (states, weights) arrays.
type PosteriorArrays<'py> = (Bound<'py, PyArray1<u32>>, Bound<'py, PyArray1<f64>>);

/// The online planner (core object; use `sensynth.Planner`).
#[pyclass(module = "sensynth._core")]
pub struct Planner {
    inner: sensynth_core::planner::Planner,
}

fn belief_of(game: &sensynth_core::game::Game, states: &Bound<'_, PyAny>) -> PyResult<Belief> {
    let ids = arg_ids(states, "belief")?;
    if ids.is_empty() {
        return Err(Error::invalid("a belief must hold at least one state")).py();
    }
    let mut out = Vec::with_capacity(ids.len());
    for q in ids {
        let q = game
            .graph
            .check_state(q, "belief")
            .map_err(|e| Error::invalid(e.to_string()))
            .py()?;
        out.push(q);
    }
    Ok(Belief::new(out))
}

/// A Python callable `env(state) -> action id | None` as an environment (called with the GIL
/// held). An exception it raises is kept and re-raised unchanged to the caller.
struct CallbackEnvironment {
    f: Py<PyAny>,
    raised: Option<PyErr>,
}

impl Environment for CallbackEnvironment {
    fn choose(
        &mut self,
        game: &sensynth_core::game::Game,
        q: u32,
        _rng: &mut ChaCha8Rng,
    ) -> sensynth_core::Result<Option<u32>> {
        Python::attach(|py| {
            let r = match self.f.call1(py, (q,)) {
                Ok(r) => r,
                Err(e) => {
                    self.raised = Some(e);
                    return Err(Error::Callback("environment callback".into()));
                }
            };
            if r.is_none(py) {
                return Ok(None);
            }
            let a = r
                .bind(py)
                .extract::<i64>()
                .ok()
                .filter(|&a| a >= 0 && a <= u32::MAX as i64)
                .ok_or_else(|| {
                    Error::invalid(format!(
                        "environment callback at state {q} must return an action id or None"
                    ))
                })? as u32;
            if game.successor(q, a).is_none() {
                return Err(Error::invalid(format!(
                    "environment callback chose action {a}, not enabled at state {q}"
                )));
            }
            Ok(Some(a))
        })
    }
}

impl Planner {
    fn game(&self) -> &sensynth_core::game::Game {
        self.inner.game()
    }

    fn sensor_name(&self, i: u32) -> String {
        self.game().sensors.sensors[i as usize].name.clone()
    }
}

#[pymethods]
impl Planner {
    #[new]
    #[pyo3(signature = (game, solution, mode="paper", seed=None, sensing_budget=None, risk=None, reading_budget=None, env_weights=None, force_noisy=false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        game: &Game,
        solution: &Solution,
        mode: &str,
        seed: Option<&Bound<'_, PyAny>>,
        sensing_budget: Option<&Bound<'_, PyAny>>,
        risk: Option<f64>,
        reading_budget: Option<&Bound<'_, PyAny>>,
        env_weights: Option<PyReadonlyArray1<'_, f64>>,
        force_noisy: bool,
    ) -> PyResult<Self> {
        let mode = ProgressMode::parse(mode).py()?;
        let sol = solution.for_game(game, "Planner()")?;
        let seed = seed.map(|s| natural(s, "seed")).transpose()?.unwrap_or(0);
        let budget = sensing_budget
            .map(|b| natural(b, "sensing_budget"))
            .transpose()?
            .unwrap_or(sensynth_core::composite::DEFAULT_SENSING_BUDGET);
        let mut inner = sensynth_core::planner::Planner::new(&sol, mode, seed, budget);
        let reading_budget = reading_budget
            .map(|b| natural_u32(b, "reading_budget"))
            .transpose()?
            .unwrap_or(DEFAULT_READING_BUDGET);
        inner
            .set_noise(NoiseOptions {
                risk: risk.unwrap_or(DEFAULT_RISK),
                reading_budget,
                env: match env_weights {
                    None => EnvModel::Uniform,
                    Some(w) => EnvModel::Weights(Arc::new(w.as_array().to_vec())),
                },
                force: force_noisy,
            })
            .py()?;
        Ok(Planner { inner })
    }

    /// Does the planner run the noisy rule?
    #[getter]
    fn is_noisy(&self) -> bool {
        self.inner.is_noisy()
    }

    /// Answer `answer` of sensor `sensor`, queried `age` rounds ago.
    fn sensed_answer(
        &mut self,
        sensor: &Bound<'_, PyAny>,
        answer: &Bound<'_, PyAny>,
        age: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let s = natural_u32(sensor, "sensed(): sensor")?;
        let a = natural_u32(answer, "sensed(): answer")?;
        let age = natural_u32(age, "sensed(): age")?;
        self.inner.sensed_answer(s, a, age).py()
    }

    /// The posterior (states, weights), or None on an exact game or before reset.
    #[getter]
    fn posterior<'py>(&self, py: Python<'py>) -> Option<PosteriorArrays<'py>> {
        self.inner.posterior().map(|p| {
            (
                PyArray1::from_slice(py, p.states()),
                PyArray1::from_slice(py, p.weights()),
            )
        })
    }

    /// Start from an explicit posterior over states (weights normalised).
    fn set_posterior(&mut self, states: &Bound<'_, PyAny>, weights: Vec<f64>) -> PyResult<()> {
        let b = belief_of(self.game(), states)?;
        let ids = arg_ids(states, "belief")?;
        if ids.len() != b.len() {
            return Err(Error::invalid("set_posterior(): a state is listed twice")).py();
        }
        let p = Posterior::new(ids.iter().map(|&q| q as u32).collect(), weights).py()?;
        self.inner.set_posterior(p);
        Ok(())
    }

    /// The risk ledger of the noisy rule as a dict, or None on an exact game.
    #[getter]
    fn ledger<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(l) = self.inner.ledger() else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("decisions", l.decisions)?;
        d.set_item("risk_bound", l.risk_bound)?;
        d.set_item("risk_spent", l.risk_spent)?;
        d.set_item("fallbacks", l.fallbacks)?;
        d.set_item("waits", l.waits)?;
        d.set_item("readings", l.readings)?;
        Ok(Some(d))
    }

    /// The risk δ of the noisy rule (None on an exact game).
    #[getter]
    fn risk(&self) -> Option<f64> {
        self.inner.noise().map(|n| n.risk)
    }

    /// Late answers awaited: (sensor index, rounds since the query).
    #[getter]
    fn pending(&self) -> Vec<(u32, u64)> {
        self.inner.pending()
    }

    /// Is this planner playing `game` (or a game differing from it only in sensors)?
    fn plays(&self, game: &Game) -> bool {
        self.inner.game().same_play(&game.inner)
    }

    /// Start a run from observation `obs`.
    fn reset(&mut self, obs: &Bound<'_, PyAny>) -> PyResult<()> {
        let obs = natural_u32(obs, "reset(): obs")?;
        self.inner.reset(obs).py()
    }

    /// Start from an explicit belief.
    fn set_belief(&mut self, states: &Bound<'_, PyAny>) -> PyResult<()> {
        let b = belief_of(self.game(), states)?;
        self.inner.set_belief(b);
        Ok(())
    }

    /// The next decision: a `Sense` or an `Act`.
    fn decide(&mut self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        Ok(match self.inner.decide().py()? {
            Decision::Sense { sensor, depth } => Sense {
                sensor: self.sensor_name(sensor),
                depth,
            }
            .into_pyobject(py)?
            .into_any()
            .unbind(),
            Decision::Act { action, fallback } => Act {
                action: self.game().graph.sys_actions[action as usize].clone(),
                fallback,
            }
            .into_pyobject(py)?
            .into_any()
            .unbind(),
        })
    }

    /// Sensor answer.
    fn sensed(&mut self, sensor: &Bound<'_, PyAny>, value: bool) -> PyResult<()> {
        let s = natural_u32(sensor, "sensed(): sensor")?;
        self.inner.sensed(s, value).py()
    }

    /// Own action and the observation after it.
    fn acted(&mut self, action: &Bound<'_, PyAny>, obs: &Bound<'_, PyAny>) -> PyResult<()> {
        let a = natural_u32(action, "acted(): action")?;
        let o = natural_u32(obs, "acted(): obs")?;
        self.inner.acted(a, o).py()
    }

    /// Environment move and the observation after it.
    fn env_moved(&mut self, obs: &Bound<'_, PyAny>) -> PyResult<()> {
        let o = natural_u32(obs, "env_moved(): obs")?;
        self.inner.env_moved(o).py()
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
            .map(|d| (d.belief.clone(), d.reason.describe()))
            .collect()
    }

    /// Support of f_P at a belief (None where undefined).
    fn progress_support(&self, states: &Bound<'_, PyAny>) -> PyResult<Option<Vec<u32>>> {
        let b = belief_of(self.game(), states)?;
        let c = self.inner.controller();
        Ok(c.tables().support(b.states(), c.mode()))
    }

    /// allow(B) as action ids.
    fn allowed_actions(&self, states: &Bound<'_, PyAny>) -> PyResult<Vec<u32>> {
        let b = belief_of(self.game(), states)?;
        Ok(self.inner.controller().tables().allowed_actions(b.states()))
    }

    /// f_S at a belief.
    fn sensing_query(&mut self, states: &Bound<'_, PyAny>) -> PyResult<SensingAnswer> {
        use sensynth_core::sensing::SensingAnswer as A;
        let b = belief_of(self.game(), states)?;
        Ok(match self.inner.controller_mut().sensing_query(&b) {
            A::Reach => SensingAnswer::Reach {},
            A::Sense { sensor, depth } => SensingAnswer::Sense {
                sensor: self.sensor_name(sensor),
                depth,
            },
            A::Unsolvable => SensingAnswer::Unsolvable {},
            A::OverBudget { nodes } => SensingAnswer::OverBudget { nodes },
        })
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
        self.inner
            .controller_mut()
            .sensing_mut()
            .load_json(&game, text)
            .py()
    }

    /// Run the simulator; `env` is "uniform", a score array (greedy, least score first) or a
    /// callable `state -> action id | None`. Returns a dict of numpy arrays.
    #[pyo3(signature = (steps, seed, env, initial_state=None, record_beliefs=false))]
    fn simulate<'py>(
        &mut self,
        py: Python<'py>,
        steps: &Bound<'py, PyAny>,
        seed: &Bound<'py, PyAny>,
        env: Bound<'py, PyAny>,
        initial_state: Option<&Bound<'py, PyAny>>,
        record_beliefs: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let steps = natural(steps, "simulate(): steps")?;
        let steps = usize::try_from(steps).unwrap_or(usize::MAX);
        let opts = SimOptions {
            steps,
            seed: natural(seed, "simulate(): seed")?,
            initial_state: initial_state
                .map(|q| natural_u32(q, "simulate(): initial_state"))
                .transpose()?,
            record_beliefs,
        };
        let planner = &mut self.inner;
        let trace = if let Ok(s) = env.extract::<String>() {
            if s != "uniform" {
                return Err(Error::invalid(format!("simulate(): unknown environment '{s}' (use 'uniform', a score array or a callable)"))).py();
            }
            py.detach(move || sim::simulate(planner, &mut UniformEnvironment, &opts))
        } else if let Ok(arr) = env.extract::<PyReadonlyArray1<'_, i64>>() {
            let score = arr.as_array().to_vec();
            py.detach(move || sim::simulate(planner, &mut GreedyEnvironment { score }, &opts))
        } else if env.is_callable() {
            let mut cb = CallbackEnvironment {
                f: env.unbind(),
                raised: None,
            };
            let r = sim::simulate(planner, &mut cb, &opts);
            if let Some(e) = cb.raised.take() {
                return Err(e);
            }
            r
        } else {
            return Err(Error::invalid("simulate(): env must be 'uniform', an int64 score array (one per game state) or a callable")).py();
        }
        .py()?;
        let d = PyDict::new(py);
        let kind: Vec<u8> = trace.kind.iter().map(|&k| k as u8).collect();
        let value: Vec<i8> = trace.value.iter().map(|v| v.map_or(-1, i8::from)).collect();
        d.set_item("kind", PyArray1::from_vec(py, kind))?;
        d.set_item("action", PyArray1::from_vec(py, trace.action))?;
        d.set_item("value", PyArray1::from_vec(py, value))?;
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
        let answer: Vec<i64> = trace
            .answer
            .iter()
            .map(|a| a.map_or(-1, i64::from))
            .collect();
        d.set_item("answer", PyArray1::from_vec(py, answer))?;
        d.set_item("crash_steps", PyArray1::from_vec(py, trace.crash_steps))?;
        d.set_item("risk_bound", trace.risk_bound)?;
        d.set_item("risk_spent", trace.risk_spent)?;
        d.set_item("late_answers", trace.late_answers)?;
        d.set_item("waits", trace.waits)?;
        d.set_item("noisy_fallbacks", trace.noisy_fallbacks)?;
        Ok(d)
    }
}
