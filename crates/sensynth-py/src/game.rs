//! Bindings of model specs, arenas, automata and games: convert, call the core, wrap.

use crate::arrays::{bools, floats, int_ids, names_or_ids, narrow, state_arg};
use crate::errors::IntoPy;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use sensynth_core::game::{
    Actions, Mask, ModelSpec, Observations, Player, SensorSpec, SensorTable, SensorsSpec,
    Transitions,
};
use sensynth_core::Error;
use std::sync::Arc;

/// A mask from Python: a proposition or predicate name, a bool array or state ids.
fn mask(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Mask> {
    if let Ok(name) = obj.extract::<String>() {
        return Ok(Mask::Name(name));
    }
    if let Some(b) = bools(obj)? {
        return Ok(Mask::Bools(b));
    }
    Ok(Mask::Ids(int_ids(obj, what)?))
}

/// The one way to describe an arena or an explicit game to the core (see
/// `sensynth_core::game::spec`): set the parts, then `build_arena()` or `build_game(...)`.
#[pyclass(module = "sensynth._core")]
pub struct ModelBuilder {
    spec: ModelSpec,
}

#[pymethods]
impl ModelBuilder {
    #[new]
    fn new(sys_actions: Vec<String>, env_actions: Vec<String>) -> Self {
        ModelBuilder {
            spec: ModelBuilder::empty(sys_actions, env_actions),
        }
    }

    /// Explicit transitions: owner codes, then (src, action ids or names, dst) and optionally
    /// the probability of every transition (NaN where none is given).
    #[pyo3(signature = (owner, src, action, dst, prob=None))]
    fn edges(
        &mut self,
        owner: &Bound<'_, PyAny>,
        src: &Bound<'_, PyAny>,
        action: &Bound<'_, PyAny>,
        dst: &Bound<'_, PyAny>,
        prob: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        // numpy ids that fit 32 bits (owner codes a byte) skip the i64 detour; anything else
        // (names, other values, lists) takes the general path, which reports what is wrong.
        if let (Some(owner), Some(src), Some(action), Some(dst)) = (
            narrow::<u8>(owner)?,
            narrow::<u32>(src)?,
            narrow::<u32>(action)?,
            narrow::<u32>(dst)?,
        ) {
            self.spec.transitions = Transitions::Edges32 {
                owner,
                src,
                action,
                dst,
                prob: prob.map(|p| floats(p, "prob")).transpose()?,
            };
            return Ok(());
        }
        let action = match names_or_ids(action, "action")? {
            Ok(names) => Actions::Names(names),
            Err(ids) => Actions::Ids(ids),
        };
        self.spec.transitions = Transitions::Edges {
            owner: int_ids(owner, "owner")?,
            src: int_ids(src, "src")?,
            action,
            dst: int_ids(dst, "dst")?,
            prob: prob.map(|p| floats(p, "prob")).transpose()?,
        };
        Ok(())
    }

    /// Two components moving in turn: row-major move tables with -1 where not enabled; the
    /// environment's component moves uniformly at random if `env_random`.
    #[pyo3(signature = (num_sys, num_env, sys_next, env_next, env_random=false))]
    fn components(
        &mut self,
        num_sys: usize,
        num_env: usize,
        sys_next: &Bound<'_, PyAny>,
        env_next: &Bound<'_, PyAny>,
        env_random: bool,
    ) -> PyResult<()> {
        self.spec.transitions = Transitions::Components {
            num_sys,
            num_env,
            sys_next: int_ids(sys_next, "sys_next")?,
            env_next: int_ids(env_next, "env_next")?,
            env_random,
        };
        Ok(())
    }

    /// Initial states.
    fn initial(&mut self, ids: &Bound<'_, PyAny>) -> PyResult<()> {
        self.spec.initial = int_ids(ids, "initial")?;
        Ok(())
    }

    /// One observation id per state.
    fn observations(&mut self, ids: &Bound<'_, PyAny>) -> PyResult<()> {
        self.spec.observations = Observations::Ids(int_ids(ids, "obs")?);
        Ok(())
    }

    /// Observations made of the values of these propositions or predicates (with the turn).
    fn observable(&mut self, names: Vec<String>) {
        self.spec.observations = Observations::Observable(names);
    }

    /// A proposition and where it holds.
    fn prop(&mut self, name: String, mask_: &Bound<'_, PyAny>) -> PyResult<()> {
        let m = mask(mask_, &format!("proposition '{name}'"))?;
        self.spec.props.push((name, m));
        Ok(())
    }

    /// A named predicate.
    fn predicate(&mut self, name: String, mask_: &Bound<'_, PyAny>) -> PyResult<()> {
        let m = mask(mask_, &format!("predicate '{name}'"))?;
        self.spec.predicates.push((name, m));
        Ok(())
    }

    /// A sensing action: where its formula holds and where it is enabled (None: everywhere).
    #[pyo3(signature = (name, truth, enabled=None))]
    fn sensor(
        &mut self,
        name: String,
        truth: &Bound<'_, PyAny>,
        enabled: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let t = mask(truth, &format!("sensor '{name}' truth"))?;
        let e = enabled
            .map(|e| mask(e, &format!("sensor '{name}' enabled")))
            .transpose()?;
        if let SensorsSpec::Table(_) = self.spec.sensors {
            self.spec.sensors = SensorsSpec::List(vec![]);
        }
        if let SensorsSpec::List(list) = &mut self.spec.sensors {
            list.push(SensorSpec {
                name,
                truth: t,
                enabled: e,
            });
        }
        Ok(())
    }

    /// Sensors in factored form: 2-d truth (sensors × keys) and key per state; optionally the
    /// enabled table and enable keys.
    #[pyo3(signature = (names, truth, truth_key, enabled=None, enable_key=None))]
    fn sensor_table(
        &mut self,
        names: Vec<String>,
        truth: &Bound<'_, PyAny>,
        truth_key: &Bound<'_, PyAny>,
        enabled: Option<&Bound<'_, PyAny>>,
        enable_key: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let (t, tc) = crate::arrays::bool_table(truth, "sensor truth table", names.len())?;
        let en = enabled
            .map(|e| crate::arrays::bool_table(e, "sensor enabled table", names.len()))
            .transpose()?;
        self.spec.sensors = SensorsSpec::Table(SensorTable {
            names,
            truth: t,
            truth_cols: tc,
            truth_key: int_ids(truth_key, "truth_key")?,
            enabled: en,
            enable_key: enable_key.map(|k| int_ids(k, "enable_key")).transpose()?,
        });
        Ok(())
    }

    /// Display names of the states.
    fn state_names(&mut self, names: Vec<String>) {
        self.spec.state_names = Some(names);
    }

    /// Validate and build the arena (GIL released). The builder gives its edge arrays to the
    /// arena: it builds once.
    fn build_arena(&mut self, py: Python<'_>) -> PyResult<Arena> {
        let spec = self.take_spec();
        let a = py.detach(|| spec.into_arena()).py()?;
        Ok(Arena { inner: Arc::new(a) })
    }

    /// Validate and build an explicit game (the builder gives its edge arrays to the game).
    #[pyo3(signature = (accepting, doomed=None))]
    fn build_game(
        &mut self,
        py: Python<'_>,
        accepting: &Bound<'_, PyAny>,
        doomed: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Game> {
        let acc = mask(accepting, "accepting")?;
        let doomed = doomed.map(|d| mask(d, "doomed")).transpose()?;
        let spec = self.take_spec();
        let g = py.detach(|| spec.into_game(&acc, doomed.as_ref())).py()?;
        Ok(Game { inner: Arc::new(g) })
    }
}

impl ModelBuilder {
    /// A spec with nothing but the action names.
    fn empty(sys_actions: Vec<String>, env_actions: Vec<String>) -> ModelSpec {
        ModelSpec {
            transitions: Transitions::Edges {
                owner: vec![],
                src: vec![],
                action: Actions::Ids(vec![]),
                dst: vec![],
                prob: None,
            },
            sys_actions,
            env_actions,
            initial: vec![],
            props: vec![],
            predicates: vec![],
            observations: Observations::Complete,
            sensors: SensorsSpec::List(vec![]),
            state_names: None,
        }
    }

    /// The spec, moved out (its arrays go into what it builds); the builder is left empty.
    fn take_spec(&mut self) -> ModelSpec {
        let (s, e) = (self.spec.sys_actions.clone(), self.spec.env_actions.clone());
        std::mem::replace(&mut self.spec, ModelBuilder::empty(s, e))
    }
}

type U32Array<'py> = Bound<'py, PyArray1<u32>>;
type EdgeArrays<'py> = (U32Array<'py>, U32Array<'py>, U32Array<'py>);

/// (src, action, dst) of every edge of `g`, as numpy arrays.
fn edge_arrays<'py>(py: Python<'py>, g: &sensynth_core::game::Csr) -> EdgeArrays<'py> {
    (
        PyArray1::from_vec(py, g.sources()),
        PyArray1::from_slice(py, g.actions()),
        PyArray1::from_slice(py, g.targets()),
    )
}

/// [`sensynth_core::game::TurnGraph::probability`] of every edge, 0 off random states.
fn edge_probabilities(g: &sensynth_core::game::TurnGraph) -> Vec<f64> {
    let mut p = vec![0.0; g.num_edges()];
    if g.has_random() {
        for q in 0..g.num_states() as u32 {
            if g.owner[q as usize] == Player::Random {
                for e in g.graph.edges(q) {
                    p[e] = g.probability(q, e);
                }
            }
        }
    }
    p
}

fn owner_codes(owner: &[Player]) -> Vec<u8> {
    owner.iter().map(|&p| p as u8).collect()
}

/// A labelled turn-based arena M (core object; use `sensynth.Arena`).
#[pyclass(frozen, module = "sensynth._core")]
pub struct Arena {
    pub(crate) inner: Arc<sensynth_core::game::Arena>,
}

#[pymethods]
impl Arena {
    /// (src, action, dst) of every transition, in CSR order.
    fn edges<'py>(&self, py: Python<'py>) -> EdgeArrays<'py> {
        edge_arrays(py, &self.inner.graph.graph)
    }

    /// Owner per state (1 system, 2 environment).
    #[getter]
    fn owner<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u8>> {
        PyArray1::from_vec(py, owner_codes(&self.inner.graph.owner))
    }

    /// The probability of every edge (CSR order): a random state's move its probability,
    /// any other edge 0.
    #[getter]
    fn prob<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, edge_probabilities(&self.inner.graph))
    }

    /// Observation per state.
    #[getter]
    fn obs<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        PyArray1::from_slice(py, &self.inner.graph.obs)
    }

    /// Initial states.
    #[getter]
    fn initial<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        PyArray1::from_slice(py, &self.inner.graph.initial)
    }

    /// Number of states.
    #[getter]
    fn num_states(&self) -> usize {
        self.inner.num_states()
    }

    /// Number of transitions.
    #[getter]
    fn num_edges(&self) -> usize {
        self.inner.graph.num_edges()
    }

    /// Proposition names.
    #[getter]
    fn props(&self) -> Vec<String> {
        self.inner.props.clone()
    }

    /// Predicate names.
    #[getter]
    fn predicate_names(&self) -> Vec<String> {
        self.inner.predicates.names().map(String::from).collect()
    }

    /// System action names.
    #[getter]
    fn sys_actions(&self) -> Vec<String> {
        self.inner.graph.sys_actions.clone()
    }

    /// Environment action names.
    #[getter]
    fn env_actions(&self) -> Vec<String> {
        self.inner.graph.env_actions.clone()
    }

    /// The label table, states × propositions.
    #[getter]
    fn labels<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<bool>>> {
        let (n, k) = (self.inner.num_states(), self.inner.props.len());
        let flat: Vec<bool> = (0..n as u32)
            .flat_map(|s| (0..k).map(move |p| (s, p)))
            .map(|(s, p)| self.inner.holds(s, p))
            .collect();
        PyArray1::from_vec(py, flat).reshape([n, k])
    }

    /// The mask of a proposition or predicate.
    fn mask<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyArray1<bool>>> {
        let m = self
            .inner
            .mask(name)
            .map_err(|e| Error::invalid(e.to_string()))
            .py()?;
        Ok(PyArray1::from_vec(py, m.to_bools()))
    }

    /// Sensor names.
    #[getter]
    fn sensor_names(&self) -> Vec<String> {
        self.inner
            .sensors
            .sensors
            .iter()
            .map(|s| s.name.clone())
            .collect()
    }

    /// Display name of state `s`.
    fn state_name(&self, s: &Bound<'_, PyAny>) -> PyResult<String> {
        let s = state_arg(s, self.inner.num_states(), "state_name()")?;
        Ok(self.inner.state_name(s))
    }

    /// Are display names given?
    #[getter]
    fn has_state_names(&self) -> bool {
        self.inner.state_names.is_some()
    }
}

/// A deterministic Büchi automaton (core object).
#[pyclass(frozen, module = "sensynth._core")]
pub struct Dba {
    pub(crate) inner: Arc<sensynth_core::automaton::Dba>,
}

#[pymethods]
impl Dba {
    /// Parse a HOA document.
    #[staticmethod]
    fn from_hoa(text: &str) -> PyResult<Self> {
        Ok(Dba {
            inner: Arc::new(sensynth_core::automaton::Dba::from_hoa(text).py()?),
        })
    }

    /// Propositions, in letter-bit order.
    #[getter]
    fn aps(&self) -> Vec<String> {
        self.inner.aps.clone()
    }

    /// Number of states.
    #[getter]
    fn num_states(&self) -> usize {
        self.inner.num_states()
    }

    /// Initial state.
    #[getter]
    fn initial(&self) -> u32 {
        self.inner.initial
    }

    /// Accepting flag per state.
    #[getter]
    fn accepting<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_vec(py, self.inner.accepting.clone())
    }

    /// δ(h, letter).
    fn step(&self, h: i64, letter: i64) -> PyResult<u32> {
        let d = &self.inner;
        let ok = |v: i64, bound: u64| v >= 0 && (v as u64) < bound;
        if !ok(h, d.num_states() as u64) || !ok(letter, 1u64 << d.aps.len()) {
            return Err(Error::invalid(format!(
                "step({h}, {letter}): state or letter out of range"
            )))
            .py();
        }
        Ok(d.step(h as u32, letter as u32))
    }
}

/// A turn-based Büchi game (core object; use `sensynth.Game`).
#[pyclass(frozen, module = "sensynth._core")]
pub struct Game {
    pub(crate) inner: Arc<sensynth_core::game::Game>,
}

impl Game {
    fn sensor_index(&self, i: i64) -> PyResult<usize> {
        let m = self.inner.sensors.len();
        if i < 0 || i as u64 >= m as u64 {
            return Err(Error::invalid(format!(
                "sensor index {i} out of range ({m} sensors)"
            )))
            .py();
        }
        Ok(i as usize)
    }
}

#[pymethods]
impl Game {
    /// The reachable product of an arena and a DBA.
    #[staticmethod]
    #[pyo3(signature = (arena, dba, max_states=None, max_bytes=None))]
    fn product(
        py: Python<'_>,
        arena: &Arena,
        dba: &Dba,
        max_states: Option<u64>,
        max_bytes: Option<u64>,
    ) -> PyResult<Self> {
        let (a, d) = (arena.inner.clone(), dba.inner.clone());
        let g = py
            .detach(move || sensynth_core::product::product(&a, &d, max_states, max_bytes))
            .py()?;
        Ok(Game { inner: Arc::new(g) })
    }

    /// Number of states.
    #[getter]
    fn num_states(&self) -> usize {
        self.inner.num_states()
    }

    /// Number of edges.
    #[getter]
    fn num_edges(&self) -> usize {
        self.inner.num_edges()
    }

    /// Owner per state (1 system, 2 environment).
    #[getter]
    fn owner<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u8>> {
        PyArray1::from_vec(py, owner_codes(&self.inner.graph.owner))
    }

    /// Observation per state.
    #[getter]
    fn obs<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        PyArray1::from_slice(py, &self.inner.graph.obs)
    }

    /// Accepting flag per state.
    #[getter]
    fn accepting<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_vec(py, self.inner.accepting.to_bools())
    }

    /// Doomed flag per state (lost for the system whoever owns it).
    #[getter]
    fn doomed<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_vec(py, self.inner.doomed.to_bools())
    }

    /// Initial states.
    #[getter]
    fn initial<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        PyArray1::from_slice(py, &self.inner.graph.initial)
    }

    /// CSR offsets (length num_states + 1).
    #[getter]
    fn offsets<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        PyArray1::from_slice(py, self.inner.graph.graph.offsets())
    }

    /// (src, action, dst) of every edge, in CSR order.
    fn edges<'py>(&self, py: Python<'py>) -> EdgeArrays<'py> {
        edge_arrays(py, &self.inner.graph.graph)
    }

    /// System action names.
    #[getter]
    fn sys_actions(&self) -> Vec<String> {
        self.inner.graph.sys_actions.clone()
    }

    /// Environment action names.
    #[getter]
    fn env_actions(&self) -> Vec<String> {
        self.inner.graph.env_actions.clone()
    }

    /// Is this a product (with an arena and an automaton)?
    #[getter]
    fn is_product(&self) -> bool {
        self.inner.origin.is_some()
    }

    /// The product's arena (None for an explicit game).
    #[getter]
    fn arena(&self) -> Option<Arena> {
        self.inner.origin.as_ref().map(|o| Arena {
            inner: o.arena.clone(),
        })
    }

    /// Arena state per product state (None for an explicit game).
    #[getter]
    fn arena_state<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<u32>>> {
        self.inner
            .origin
            .as_ref()
            .map(|o| PyArray1::from_slice(py, &o.arena_state))
    }

    /// Automaton state per product state (None for an explicit game).
    #[getter]
    fn dba_state<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<u32>>> {
        self.inner
            .origin
            .as_ref()
            .map(|o| PyArray1::from_slice(py, &o.dba_state))
    }

    /// Sensor names.
    #[getter]
    fn sensor_names(&self) -> Vec<String> {
        self.inner
            .sensors
            .sensors
            .iter()
            .map(|s| s.name.clone())
            .collect()
    }

    /// Truth of sensor `i` at every state.
    fn sensor_truth<'py>(&self, py: Python<'py>, i: i64) -> PyResult<Bound<'py, PyArray1<bool>>> {
        let i = self.sensor_index(i)?;
        let s = &self.inner.sensors;
        Ok(PyArray1::from_vec(
            py,
            (0..self.inner.num_states() as u32)
                .map(|q| s.is_true(i, q))
                .collect(),
        ))
    }

    /// Enabledness of sensor `i` at every state.
    fn sensor_enabled<'py>(&self, py: Python<'py>, i: i64) -> PyResult<Bound<'py, PyArray1<bool>>> {
        let i = self.sensor_index(i)?;
        let s = &self.inner.sensors;
        Ok(PyArray1::from_vec(
            py,
            (0..self.inner.num_states() as u32)
                .map(|q| s.is_enabled(i, q))
                .collect(),
        ))
    }

    /// A proposition or predicate over the game's states.
    fn predicate<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyArray1<bool>>> {
        let m = self
            .inner
            .predicate(name)
            .map_err(|e| Error::invalid(e.to_string()))
            .py()?;
        Ok(PyArray1::from_vec(py, m.to_bools()))
    }

    /// Names usable with `predicate`.
    #[getter]
    fn predicate_names(&self) -> Vec<String> {
        self.inner.predicate_names()
    }

    /// Display name of state `q`.
    fn state_name(&self, q: &Bound<'_, PyAny>) -> PyResult<String> {
        let q = state_arg(q, self.inner.num_states(), "state_name()")?;
        Ok(self.inner.state_name(q))
    }

    /// Successor of `q` under action id `action`, or None.
    fn successor(&self, q: &Bound<'_, PyAny>, action: i64) -> PyResult<Option<u32>> {
        let q = state_arg(q, self.inner.num_states(), "successor()")?;
        if action < 0 || action > u32::MAX as i64 {
            return Ok(None);
        }
        Ok(self.inner.successor(q, action as u32))
    }

    /// The game in PGSolver format (see docs/formats.md).
    fn to_pgsolver(&self, py: Python<'_>) -> PyResult<String> {
        let g = self.inner.clone();
        let bytes = py.detach(move || {
            let mut buf = Vec::new();
            sensynth_core::io::pgsolver::write_pgsolver(&g, &mut buf).map(|_| buf)
        })?;
        Ok(String::from_utf8_lossy(&bytes).into_owned())
    }

    /// The game in HOA with Spot's game extension (see docs/formats.md).
    fn to_hoa(&self, py: Python<'_>) -> PyResult<String> {
        let g = self.inner.clone();
        let bytes = py.detach(move || {
            let mut buf = Vec::new();
            sensynth_core::io::hoa::write_hoa(&g, &mut buf).map(|_| buf)
        })?;
        Ok(String::from_utf8_lossy(&bytes).into_owned())
    }

    /// Approximate heap bytes.
    #[getter]
    fn heap_bytes(&self) -> usize {
        self.inner.heap_bytes()
    }

    /// The same game keeping only the sensors at the given indices (the graph is shared).
    fn with_sensors(&self, keep: Vec<i64>) -> PyResult<Game> {
        let keep: Vec<usize> = keep
            .into_iter()
            .map(|i| self.sensor_index(i))
            .collect::<PyResult<_>>()?;
        let mut seen = std::collections::HashSet::new();
        if let Some(&d) = keep.iter().find(|&&i| !seen.insert(i)) {
            return Err(Error::DuplicateName {
                what: "sensor".into(),
                name: self.inner.sensors.sensors[d].name.clone(),
            })
            .py();
        }
        Ok(Game {
            inner: Arc::new(self.inner.with_sensors(self.inner.sensors.select(&keep))),
        })
    }

    /// Do the two games share their play (they differ at most in their sensors)?
    fn same_play(&self, other: &Game) -> bool {
        self.inner.same_play(&other.inner)
    }

    /// Does some state move at random?
    #[getter]
    fn has_random(&self) -> bool {
        self.inner.has_random()
    }

    /// The probability of every edge (CSR order): a random state's move its probability,
    /// any other edge 0.
    #[getter]
    fn prob<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let g = &self.inner;
        let mut p = vec![0.0; g.num_edges()];
        if g.has_random() {
            for q in 0..g.num_states() as u32 {
                if g.owner(q) == Player::Random {
                    for e in g.graph.graph.edges(q) {
                        p[e] = g.probability(q, e);
                    }
                }
            }
        }
        PyArray1::from_vec(py, p)
    }

    /// The same game with every random state the environment's (the sure-winning reading).
    fn adversarial(&self) -> Game {
        Game {
            inner: Arc::new(self.inner.adversarial()),
        }
    }
}
