//! One description of a model, validated once: a [`ModelSpec`] becomes an [`Arena`] or an
//! explicit [`Game`].
//!
//! Every way into the core (numpy arrays, a successor function enumerated in Python, the JSON
//! format, the gridworld) fills a spec; [`ModelSpec::build_arena`] and
//! [`ModelSpec::build_game`] check it and freeze it. Ids arrive as `i64` so that a negative
//! or oversized id is reported with its position instead of being wrapped by a conversion;
//! masks arrive as bool masks, id lists or the name of a proposition or predicate. Checked
//! here, each once: owner codes, state and action ids, action names in the namespace of the
//! source's owner, one transition per (state, action), observable turns, the initial set,
//! names (actions, propositions, predicates, sensors, states) distinct, predicate names
//! distinct from propositions, sensor tables and keys.

use super::arena::{Arena, Components};
use super::{owners_from_codes, Csr, Player, Predicates, Sensor, Sensors, TurnGraph};
use crate::error::{Error, Result};
use crate::stateset::StateSet;
use std::collections::BTreeMap;
use std::sync::Arc;

/// A set of states as given from outside.
#[derive(Clone, Debug)]
pub enum Mask {
    /// One flag per state.
    Bools(Vec<bool>),
    /// State ids.
    Ids(Vec<i64>),
    /// A proposition or predicate of the model.
    Name(String),
}

/// The action of every transition: ids in the namespace of the source's owner, or names.
#[derive(Clone, Debug)]
pub enum Actions {
    /// Action ids.
    Ids(Vec<i64>),
    /// Action names.
    Names(Vec<String>),
}

/// How the transitions are given.
#[derive(Clone, Debug)]
pub enum Transitions {
    /// Explicit edges: owner code (1 system, 2 environment, 3 random) per state, then
    /// (src, action, dst) and optionally a probability per edge (NaN: none given).
    Edges {
        /// Owner code of every state.
        owner: Vec<i64>,
        /// Sources.
        src: Vec<i64>,
        /// Actions.
        action: Actions,
        /// Targets.
        dst: Vec<i64>,
        /// Probabilities of the random states' edges.
        prob: Option<Vec<f64>>,
    },
    /// [`Transitions::Edges`] with action ids, where every value fits: owner codes in a byte,
    /// ids in 32 bits (numpy arrays of small unsigned dtypes arrive so, without a conversion).
    /// The same model with the same errors; input already in CSR order (sources
    /// non-decreasing, each source's actions increasing) is checked in one parallel pass and
    /// moved into the graph as it is.
    Edges32 {
        /// Owner code of every state.
        owner: Vec<u8>,
        /// Sources.
        src: Vec<u32>,
        /// Action ids.
        action: Vec<u32>,
        /// Targets.
        dst: Vec<u32>,
        /// Probabilities of the random states' edges.
        prob: Option<Vec<f64>>,
    },
    /// A system and an environment component moving in turn ([`Components`]); tables are
    /// row-major with -1 where a move is not enabled.
    Components {
        /// R, the system component's states.
        num_sys: usize,
        /// K, the environment component's states.
        num_env: usize,
        /// R × |Σ₁| table.
        sys_next: Vec<i64>,
        /// K × |Σ₂| table.
        env_next: Vec<i64>,
        /// Does the environment's component move at random (uniformly)?
        env_random: bool,
    },
}

/// How the observation of each state is given.
#[derive(Clone, Debug)]
pub enum Observations {
    /// Every state is its own observation (complete information).
    Complete,
    /// One observation id per state.
    Ids(Vec<i64>),
    /// The values of these propositions or predicates, with the turn, make the observation.
    Observable(Vec<String>),
}

/// A sensing action given by masks.
#[derive(Clone, Debug)]
pub struct SensorSpec {
    /// Name.
    pub name: String,
    /// Where the sensed formula holds.
    pub truth: Mask,
    /// Where the sensor may be used (`None`: everywhere).
    pub enabled: Option<Mask>,
}

/// Sensors in factored form (see [`Sensors`]): sensor i holds at s iff
/// `truth[i·truth_cols + truth_key[s]]`, is enabled iff `enabled[i·enable_cols + enable_key[s]]`.
#[derive(Clone, Debug)]
pub struct SensorTable {
    /// Names.
    pub names: Vec<String>,
    /// Row-major truth table, one row per sensor.
    pub truth: Vec<bool>,
    /// Columns of the truth table (number of truth keys).
    pub truth_cols: usize,
    /// Truth key of every state.
    pub truth_key: Vec<i64>,
    /// Row-major enabled table and its number of columns (`None`: enabled everywhere).
    pub enabled: Option<(Vec<bool>, usize)>,
    /// Enable key of every state (with `enabled`).
    pub enable_key: Option<Vec<i64>>,
}

/// The sensing actions of a spec.
#[derive(Clone, Debug)]
pub enum SensorsSpec {
    /// Sensors one by one.
    List(Vec<SensorSpec>),
    /// A factored table.
    Table(SensorTable),
}

/// Everything that defines an arena or an explicit game.
#[derive(Clone, Debug)]
pub struct ModelSpec {
    /// The transitions (and with them the states and their owners).
    pub transitions: Transitions,
    /// System action names.
    pub sys_actions: Vec<String>,
    /// Environment action names.
    pub env_actions: Vec<String>,
    /// Initial states.
    pub initial: Vec<i64>,
    /// Propositions and where they hold.
    pub props: Vec<(String, Mask)>,
    /// Named predicates.
    pub predicates: Vec<(String, Mask)>,
    /// Observations.
    pub observations: Observations,
    /// Sensing actions.
    pub sensors: SensorsSpec,
    /// Display names of the states.
    pub state_names: Option<Vec<String>>,
}

/// The name a mask refers to, if it is given by name.
fn mask_name(m: &Mask) -> Option<&str> {
    match m {
        Mask::Name(n) => Some(n.as_str()),
        _ => None,
    }
}

/// Names distinct, or [`Error::DuplicateName`].
pub fn check_unique<'a>(what: &str, names: impl IntoIterator<Item = &'a str>) -> Result<()> {
    let mut seen = std::collections::HashSet::new();
    for n in names {
        if !seen.insert(n) {
            return Err(Error::DuplicateName {
                what: what.into(),
                name: n.into(),
            });
        }
    }
    Ok(())
}

/// `ids` as state ids below `n`; an error names `what[i]` and then `role` (`" (transition
/// target)"`, or nothing).
fn state_ids(ids: &[i64], n: usize, what: &str, role: &str) -> Result<Vec<u32>> {
    ids.iter()
        .enumerate()
        .map(|(i, &q)| {
            if q < 0 || q as u64 >= n as u64 {
                Err(Error::UnknownState {
                    context: format!("{what}[{i}]{role}"),
                    id: q,
                    num_states: n,
                })
            } else {
                Ok(q as u32)
            }
        })
        .collect()
}

/// Non-negative ids that fit 32 bits (observations, keys).
fn small_ids(ids: &[i64], what: &str) -> Result<Vec<u32>> {
    ids.iter()
        .enumerate()
        .map(|(i, &v)| {
            u32::try_from(v).map_err(|_| Error::BadId {
                what: format!("{what}[{i}]"),
                value: v,
                limit: u32::MAX as u64,
            })
        })
        .collect()
}

fn check_len(what: &str, expected: usize, got: usize) -> Result<()> {
    if expected != got {
        return Err(Error::LengthMismatch {
            what: what.into(),
            expected,
            got,
        });
    }
    Ok(())
}

/// Resolves masks against the propositions and predicates declared so far.
struct Masks<'a> {
    n: usize,
    named: &'a [(String, StateSet)],
}

impl Masks<'_> {
    fn resolve(&self, m: &Mask, what: &str) -> Result<StateSet> {
        match m {
            Mask::Bools(b) => {
                check_len(what, self.n, b.len())?;
                Ok(StateSet::from_bools(b))
            }
            Mask::Ids(ids) => Ok(StateSet::from_ids(
                self.n,
                state_ids(ids, self.n, what, "")?,
            )),
            Mask::Name(name) => self
                .named
                .iter()
                .find(|(n, _)| n == name)
                .map(|(_, s)| s.clone())
                .ok_or_else(|| {
                    Error::unknown_name(
                        what,
                        "proposition or predicate",
                        name,
                        self.named.iter().map(|(n, _)| n.as_str()),
                    )
                }),
        }
    }
}

impl ModelSpec {
    /// Number of states the transitions define.
    fn num_states(&self) -> Result<usize> {
        match &self.transitions {
            Transitions::Edges { owner, .. } => Ok(owner.len()),
            Transitions::Edges32 { owner, .. } => Ok(owner.len()),
            Transitions::Components {
                num_sys, num_env, ..
            } => num_sys
                .checked_mul(*num_env)
                .and_then(|x| x.checked_mul(2))
                .ok_or_else(|| Error::BudgetExceeded {
                    what: "number of states".into(),
                    limit: u32::MAX as u64 - 1,
                }),
        }
    }

    /// Owner of every state (before the graph exists; needed for the observations).
    fn owners(&self, n: usize) -> Result<Vec<Player>> {
        match &self.transitions {
            Transitions::Edges { owner, .. } => owners_from_codes(owner),
            Transitions::Edges32 { owner, .. } => owner
                .iter()
                .enumerate()
                .map(|(i, &c)| {
                    Player::from_code(c).ok_or(Error::BadOwner {
                        state: i,
                        code: c as i64,
                    })
                })
                .collect(),
            Transitions::Components { env_random, .. } => {
                let mut o = vec![Player::System; n];
                o[n / 2..].fill(if *env_random {
                    Player::Random
                } else {
                    Player::Environment
                });
                Ok(o)
            }
        }
    }

    fn observations(&self, owner: &[Player], masks: &Masks<'_>) -> Result<Vec<u32>> {
        let n = owner.len();
        match &self.observations {
            Observations::Complete => Ok((0..n as u32).collect()),
            Observations::Ids(ids) => {
                check_len("observation array", n, ids.len())?;
                small_ids(ids, "obs")
            }
            Observations::Observable(names) => {
                let cols: Vec<StateSet> = names
                    .iter()
                    .map(|p| masks.resolve(&Mask::Name(p.clone()), "observable"))
                    .collect::<Result<_>>()?;
                // Ids in the sorted order of the (turn, values) rows.
                let rows: Vec<(u8, Vec<bool>)> = (0..n)
                    .map(|q| (owner[q] as u8, cols.iter().map(|c| c.contains(q)).collect()))
                    .collect();
                let mut ids: BTreeMap<&(u8, Vec<bool>), u32> =
                    rows.iter().map(|r| (r, 0)).collect();
                for (i, v) in ids.values_mut().enumerate() {
                    *v = i as u32;
                }
                Ok(rows.iter().map(|r| ids[r]).collect())
            }
        }
    }

    fn turn_graph(
        &self,
        transitions: Transitions,
        owner: Vec<Player>,
        obs: Vec<u32>,
    ) -> Result<TurnGraph> {
        let n = owner.len();
        let initial = state_ids(&self.initial, n, "initial", "")?;
        match transitions {
            Transitions::Edges32 {
                owner: codes,
                src,
                action,
                dst,
                prob,
            } => {
                check_len("action (transition actions)", src.len(), action.len())?;
                check_len("dst (transition targets)", src.len(), dst.len())?;
                if let Some(p) = &prob {
                    check_len("prob (transition probabilities)", src.len(), p.len())?;
                }
                let (ns, ne) = (self.sys_actions.len(), self.env_actions.len());
                let limit = |s: u32| {
                    let k = if owner[s as usize].is_system() {
                        ns
                    } else {
                        ne
                    };
                    k.min(u32::MAX as usize) as u32
                };
                let (action, dst) = match Csr::from_sorted(n, &src, action, dst, limit) {
                    Ok(graph) => {
                        // Input order is CSR order: each edge is its own position.
                        let acts = if prob.is_some() {
                            graph.actions().to_vec()
                        } else {
                            Vec::new()
                        };
                        let prob = prob
                            .as_deref()
                            .map(|p| (src.as_slice(), acts.as_slice(), p));
                        return TurnGraph::from_csr(
                            owner,
                            obs,
                            &initial,
                            graph,
                            prob,
                            self.sys_actions.clone(),
                            self.env_actions.clone(),
                        );
                    }
                    Err(arrays) => arrays,
                };
                let valid = src
                    .iter()
                    .zip(&action)
                    .zip(&dst)
                    .all(|((&s, &a), &d)| (s as usize) < n && (d as usize) < n && a < limit(s));
                if valid {
                    // Not in CSR order but valid: the general path without the i64 detour.
                    return TurnGraph::with_probabilities(
                        owner,
                        obs,
                        &initial,
                        &src,
                        &action,
                        &dst,
                        prob.as_deref(),
                        self.sys_actions.clone(),
                        self.env_actions.clone(),
                    );
                }
                // A bad id: the general path reports it, as it always has.
                let wide = |v: &[u32]| v.iter().map(|&x| x as i64).collect::<Vec<i64>>();
                let general = Transitions::Edges {
                    owner: codes.iter().map(|&c| c as i64).collect(),
                    src: wide(&src),
                    action: Actions::Ids(wide(&action)),
                    dst: wide(&dst),
                    prob,
                };
                self.turn_graph(general, owner, obs)
            }
            Transitions::Edges {
                src,
                action,
                dst,
                prob,
                ..
            } => {
                check_len(
                    "action (transition actions)",
                    src.len(),
                    action_len(&action),
                )?;
                check_len("dst (transition targets)", src.len(), dst.len())?;
                if let Some(p) = &prob {
                    check_len("prob (transition probabilities)", src.len(), p.len())?;
                }
                let src = state_ids(&src, n, "src", " (transition source)")?;
                let dst = state_ids(&dst, n, "dst", " (transition target)")?;
                let act = self.action_ids(&owner, &src, &action)?;
                TurnGraph::with_probabilities(
                    owner,
                    obs,
                    &initial,
                    &src,
                    &act,
                    &dst,
                    prob.as_deref(),
                    self.sys_actions.clone(),
                    self.env_actions.clone(),
                )
            }
            Transitions::Components {
                num_sys,
                num_env,
                sys_next,
                env_next,
                env_random,
            } => {
                let opt = |t: &[i64], what: &str, bound: usize| -> Result<Vec<Option<u32>>> {
                    t.iter()
                        .map(|&v| match v {
                            -1 => Ok(None),
                            v if v >= 0 && (v as u64) < bound as u64 => Ok(Some(v as u32)),
                            v => Err(Error::UnknownState {
                                context: format!("{what} table (-1: not enabled)"),
                                id: v,
                                num_states: bound,
                            }),
                        })
                        .collect()
                };
                let comp = Components {
                    num_sys,
                    num_env,
                    sys_next: opt(&sys_next, "system moves", num_sys)?,
                    env_next: opt(&env_next, "environment moves", num_env)?,
                    sys_actions: self.sys_actions.clone(),
                    env_actions: self.env_actions.clone(),
                    env_owner: if env_random {
                        Player::Random
                    } else {
                        Player::Environment
                    },
                };
                comp.turn_graph(obs, &initial)
            }
        }
    }

    /// Action ids of the edges, names looked up in the namespace of the source's owner.
    fn action_ids(&self, owner: &[Player], src: &[u32], action: &Actions) -> Result<Vec<u32>> {
        let names_of = |p: Player| {
            if p.is_system() {
                &self.sys_actions
            } else {
                &self.env_actions
            }
        };
        match action {
            Actions::Ids(ids) => ids
                .iter()
                .zip(src)
                .enumerate()
                .map(|(i, (&a, &s))| {
                    let p = owner[s as usize];
                    if a < 0 || a as u64 >= names_of(p).len() as u64 {
                        Err(Error::UnknownAction {
                            state: s,
                            action: format!("#{a} (action[{i}])"),
                            player: p.name().into(),
                        })
                    } else {
                        Ok(a as u32)
                    }
                })
                .collect(),
            Actions::Names(names) => {
                let index = |p: Player| -> rustc_hash::FxHashMap<&str, u32> {
                    names_of(p)
                        .iter()
                        .enumerate()
                        .map(|(i, a)| (a.as_str(), i as u32))
                        .collect()
                };
                let (sys, env) = (index(Player::System), index(Player::Environment));
                names
                    .iter()
                    .zip(src)
                    .enumerate()
                    .map(|(i, (a, &s))| {
                        let p = owner[s as usize];
                        let ix = if p == Player::System { &sys } else { &env };
                        ix.get(a.as_str()).copied().ok_or_else(|| {
                            Error::unknown_name(
                                format!("action[{i}] (state {s}, a {} state)", p.name()),
                                &format!("{} action", p.name()),
                                a,
                                names_of(p).iter().map(|x| x.as_str()),
                            )
                        })
                    })
                    .collect()
            }
        }
    }

    fn build_sensors(&self, n: usize, masks: &Masks<'_>) -> Result<Sensors> {
        match &self.sensors {
            SensorsSpec::List(list) => {
                check_unique("sensor", list.iter().map(|s| s.name.as_str()))?;
                let mut out = Sensors::none(n);
                for s in list {
                    let truth = masks.resolve(&s.truth, &format!("sensor '{}' truth", s.name))?;
                    let enabled = s
                        .enabled
                        .as_ref()
                        .map(|e| masks.resolve(e, &format!("sensor '{}' enabled", s.name)))
                        .transpose()?;
                    out.sensors.push(Sensor {
                        name: s.name.clone(),
                        truth,
                        enabled,
                    });
                }
                out.check(n)?;
                Ok(out)
            }
            SensorsSpec::Table(t) => {
                check_unique("sensor", t.names.iter().map(|s| s.as_str()))?;
                let m = t.names.len();
                check_len("sensor truth table", m * t.truth_cols, t.truth.len())?;
                check_len("sensor truth keys", n, t.truth_key.len())?;
                let mut out = Sensors::none(n);
                out.truth_key = Some(Arc::new(small_ids(&t.truth_key, "truth_key")?));
                out.num_truth_keys = t.truth_cols;
                let en = match (&t.enabled, &t.enable_key) {
                    (Some((table, cols)), Some(key)) => {
                        check_len("sensor enabled table", m * cols, table.len())?;
                        check_len("sensor enable keys", n, key.len())?;
                        out.enable_key = Some(Arc::new(small_ids(key, "enable_key")?));
                        out.num_enable_keys = *cols;
                        Some((table, *cols))
                    }
                    (None, None) => None,
                    _ => {
                        return Err(Error::invalid(
                            "sensor table: give the enabled table and the enable keys together",
                        ))
                    }
                };
                for (i, name) in t.names.iter().enumerate() {
                    let c = t.truth_cols;
                    let enabled = en.map(|(e, ec)| StateSet::from_bools(&e[i * ec..(i + 1) * ec]));
                    out.sensors.push(Sensor {
                        name: name.clone(),
                        truth: StateSet::from_bools(&t.truth[i * c..(i + 1) * c]),
                        enabled: enabled.filter(|e| e.count() < e.universe()),
                    });
                }
                out.check(n)?;
                Ok(out)
            }
        }
    }

    /// Propositions and predicates resolved, names checked.
    fn named_masks(&self, n: usize) -> Result<(Vec<(String, StateSet)>, usize)> {
        check_unique(
            "proposition or predicate",
            self.props
                .iter()
                .chain(&self.predicates)
                .map(|(p, _)| p.as_str()),
        )?;
        let mut named: Vec<(String, StateSet)> = Vec::new();
        for (what, list) in [
            ("proposition", &self.props),
            ("predicate", &self.predicates),
        ] {
            for (name, m) in list {
                let set = Masks { n, named: &named }.resolve(m, &format!("{what} '{name}'"))?;
                named.push((name.clone(), set));
            }
        }
        Ok((named, self.props.len()))
    }

    fn names(&self, n: usize) -> Result<Option<Arc<Vec<String>>>> {
        match &self.state_names {
            None => Ok(None),
            Some(names) => {
                check_len("state names", n, names.len())?;
                Ok(Some(Arc::new(names.clone())))
            }
        }
    }

    /// Every name the spec declares or refers to, with what it names.
    fn all_names(&self) -> Vec<(&'static str, &str)> {
        let mut out: Vec<(&'static str, &str)> = Vec::new();
        out.extend(
            self.sys_actions
                .iter()
                .map(|a| ("system action", a.as_str())),
        );
        out.extend(
            self.env_actions
                .iter()
                .map(|a| ("environment action", a.as_str())),
        );
        if let Transitions::Edges {
            action: Actions::Names(names),
            ..
        } = &self.transitions
        {
            out.extend(names.iter().map(|a| ("transition action", a.as_str())));
        }
        for (what, list) in [
            ("proposition", &self.props),
            ("predicate", &self.predicates),
        ] {
            for (name, m) in list {
                out.push((what, name.as_str()));
                out.extend(mask_name(m).map(|n| ("proposition or predicate", n)));
            }
        }
        if let Observations::Observable(names) = &self.observations {
            out.extend(names.iter().map(|n| ("observable", n.as_str())));
        }
        match &self.sensors {
            SensorsSpec::List(list) => {
                for s in list {
                    out.push(("sensor", s.name.as_str()));
                    for m in std::iter::once(&s.truth).chain(&s.enabled) {
                        out.extend(mask_name(m).map(|n| ("proposition or predicate", n)));
                    }
                }
            }
            SensorsSpec::Table(t) => out.extend(t.names.iter().map(|n| ("sensor", n.as_str()))),
        }
        if let Some(names) = &self.state_names {
            out.extend(names.iter().map(|n| ("state name", n.as_str())));
        }
        out
    }

    /// Names are one line: they are printed in messages, traces and exports, and a line break
    /// in one would split an error message or a file record.
    fn check_names(&self) -> Result<()> {
        match self
            .all_names()
            .into_iter()
            .find(|(_, n)| n.chars().any(char::is_control))
        {
            Some((what, name)) => Err(Error::BadName {
                what: what.into(),
                name: name.into(),
            }),
            None => Ok(()),
        }
    }

    fn parts(&mut self) -> Result<Parts> {
        let mut phases = crate::timing::Phases::start("model");
        self.check_names()?;
        check_unique("system action", self.sys_actions.iter().map(|s| s.as_str()))?;
        check_unique(
            "environment action",
            self.env_actions.iter().map(|s| s.as_str()),
        )?;
        let n = self.num_states()?;
        super::check_state_count(n, n)?;
        let (named, num_props) = self.named_masks(n)?;
        let masks = Masks { n, named: &named };
        let owner = self.owners(n)?;
        let obs = self.observations(&owner, &masks)?;
        let sensors = self.build_sensors(n, &masks)?;
        phases.done("owners, observations, sensors");
        let transitions = std::mem::replace(
            &mut self.transitions,
            Transitions::Edges32 {
                owner: Vec::new(),
                src: Vec::new(),
                action: Vec::new(),
                dst: Vec::new(),
                prob: None,
            },
        );
        let graph = self.turn_graph(transitions, owner, obs)?;
        phases.done("transitions");
        let state_names = self.names(n)?;
        let mut named = named;
        let predicates = Predicates(named.split_off(num_props));
        Ok(Parts {
            graph,
            props: named,
            predicates,
            sensors,
            state_names,
        })
    }

    /// Validate and build the arena.
    pub fn build_arena(&self) -> Result<Arena> {
        self.clone().into_arena()
    }

    /// [`ModelSpec::build_arena`], consuming the spec: its edge arrays move into the arena
    /// when they can.
    pub fn into_arena(mut self) -> Result<Arena> {
        let p = self.parts()?;
        p.graph.check_random_moves(None)?;
        let mut arena = Arena::new(p.graph, p.props, p.sensors)?;
        arena.predicates = p.predicates;
        arena.state_names = p.state_names;
        Ok(arena)
    }

    /// Validate and build an explicit Büchi game with accepting states `accepting` and doomed
    /// states `doomed` (lost for the system whoever owns them). Propositions of the spec become
    /// predicates of the game.
    pub fn build_game(&self, accepting: &Mask, doomed: Option<&Mask>) -> Result<super::Game> {
        self.clone().into_game(accepting, doomed)
    }

    /// [`ModelSpec::build_game`], consuming the spec: its edge arrays move into the game when
    /// they can.
    pub fn into_game(mut self, accepting: &Mask, doomed: Option<&Mask>) -> Result<super::Game> {
        for m in std::iter::once(accepting).chain(doomed) {
            if let Some(name) = mask_name(m).filter(|n| n.chars().any(char::is_control)) {
                return Err(Error::BadName {
                    what: "accepting or doomed".into(),
                    name: name.into(),
                });
            }
        }
        let p = self.parts()?;
        let n = p.graph.num_states();
        let mut preds = p.props;
        preds.extend(p.predicates.0);
        let masks = Masks { n, named: &preds };
        let acc = masks.resolve(accepting, "accepting")?;
        let doomed = doomed
            .map(|d| masks.resolve(d, "doomed"))
            .transpose()?
            .unwrap_or_else(|| StateSet::new(n));
        p.graph.check_random_moves(Some(&doomed))?;
        let mut phases = crate::timing::Phases::start("model");
        let mut g = super::Game::new(p.graph, acc, p.sensors)?.with_doomed(doomed)?;
        phases.done("game and reverse index");
        g.predicates = Predicates(preds);
        g.state_names = p.state_names;
        Ok(g)
    }
}

struct Parts {
    graph: TurnGraph,
    props: Vec<(String, StateSet)>,
    predicates: Predicates,
    sensors: Sensors,
    state_names: Option<Arc<Vec<String>>>,
}

fn action_len(a: &Actions) -> usize {
    match a {
        Actions::Ids(v) => v.len(),
        Actions::Names(v) => v.len(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> ModelSpec {
        ModelSpec {
            transitions: Transitions::Edges {
                owner: vec![1, 2, 1],
                src: vec![0, 1, 2],
                action: Actions::Names(vec!["go".into(), "x".into(), "go".into()]),
                dst: vec![1, 2, 0],
                prob: None,
            },
            sys_actions: vec!["go".into()],
            env_actions: vec!["x".into()],
            initial: vec![0],
            props: vec![("a".into(), Mask::Ids(vec![2]))],
            predicates: vec![("p".into(), Mask::Bools(vec![true, false, false]))],
            observations: Observations::Complete,
            sensors: SensorsSpec::List(vec![SensorSpec {
                name: "s".into(),
                truth: Mask::Name("a".into()),
                enabled: None,
            }]),
            state_names: None,
        }
    }

    #[test]
    fn builds_arena_and_game() {
        let a = spec().build_arena().unwrap();
        assert_eq!(a.num_states(), 3);
        assert!(a.holds(2, 0));
        assert_eq!(a.mask("p").unwrap().iter().collect::<Vec<_>>(), vec![0]);
        assert!(a.sensors.is_true(0, 2));
        let g = spec().build_game(&Mask::Name("a".into()), None).unwrap();
        assert!(g.accepting.contains(2));
        assert_eq!(g.predicate_names(), vec!["a", "p"]);
    }

    #[test]
    fn rejects_bad_input_with_context() {
        let mut s = spec();
        s.predicates.push(("a".into(), Mask::Ids(vec![])));
        assert!(matches!(s.build_arena(), Err(Error::DuplicateName { .. })));
        let mut s = spec();
        s.initial = vec![-1];
        assert!(matches!(s.build_arena(), Err(Error::UnknownState { .. })));
        let mut s = spec();
        s.transitions = Transitions::Edges {
            owner: vec![1, 2, 3],
            src: vec![],
            action: Actions::Ids(vec![]),
            dst: vec![],
            prob: None,
        };
        assert!(s.build_arena().is_err());
        let mut s = spec();
        s.sensors = SensorsSpec::List(vec![
            SensorSpec {
                name: "s".into(),
                truth: Mask::Ids(vec![]),
                enabled: None,
            };
            2
        ]);
        assert!(matches!(s.build_arena(), Err(Error::DuplicateName { .. })));
        let mut s = spec();
        s.transitions = Transitions::Edges {
            owner: vec![1, 2, 1],
            src: vec![0],
            action: Actions::Names(vec!["x".into()]),
            dst: vec![1],
            prob: None,
        };
        let e = s.build_arena().unwrap_err().to_string();
        assert!(e.contains("unknown system action 'x'"), "{e}");
    }

    #[test]
    fn names_with_line_breaks_are_rejected_in_one_line() {
        // Found by fuzzing (tests/fuzz_parsers.rs): a name with a line break made every
        // message naming it (declared twice, unknown, ...) span several lines.
        let edits: [fn(&mut ModelSpec); 6] = [
            |s| s.sys_actions[0] = "g\no".into(),
            |s| s.props[0].0 = "a\r".into(),
            |s| s.predicates.push(("p\nq".into(), Mask::Name("a".into()))),
            |s| s.props.push(("b".into(), Mask::Name("a\nb".into()))),
            |s| s.state_names = Some(vec!["x".into(), "y\tz".into(), "w".into()]),
            |s| {
                s.sensors = SensorsSpec::List(vec![SensorSpec {
                    name: "s\n".into(),
                    truth: Mask::Ids(vec![]),
                    enabled: None,
                }])
            },
        ];
        for edit in edits {
            let mut s = spec();
            edit(&mut s);
            let e = s.build_arena().unwrap_err();
            assert!(matches!(e, Error::BadName { .. }), "{e:?}");
            let msg = e.to_string();
            assert!(!msg.contains('\n') && !msg.contains('\r'), "{msg}");
            assert!(msg.contains("control characters"), "{msg}");
        }
        let e = spec()
            .build_game(&Mask::Name("a\nb".into()), None)
            .unwrap_err()
            .to_string();
        assert!(e.contains(r#""a\nb""#) && !e.contains('\n'), "{e}");
    }
}
