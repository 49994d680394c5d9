//! Turn-based graphs: the arena M (states labelled with propositions) and the game G (states
//! marked accepting), both over one validated [`TurnGraph`] stored as CSR.
//!
//! Conventions: each state is owned by [`Player::System`] (player 1), [`Player::Environment`]
//! (player 2, an adversary) or [`Player::Random`] (nature: it moves to each of its successors
//! with a positive probability, uniform unless given); the system has its own action
//! namespace, the environment and nature share the other, so both sides may use the name `N`;
//! the transition function is deterministic and partial; a state with no enabled move is a
//! loss for the player who must move there (a random state must have a move).

pub mod arena;
pub mod graph;
pub mod implicit;
pub mod sensors;
pub mod spec;

pub use arena::{Arena, Components};
pub use graph::{Csr, CsrBuilder, Out, Reverse};
pub use sensors::{Sensor, Sensors};
pub use spec::{
    Actions, Mask, ModelSpec, Observations, SensorSpec, SensorTable, SensorsSpec, Transitions,
};

use crate::error::{Error, Result};
use crate::stateset::StateSet;
use rustc_hash::FxHashMap;
use std::sync::Arc;

/// Who moves at a state.
#[repr(u8)]
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Player {
    /// The controlled robot, player 1.
    System = 1,
    /// The environment, player 2: an adversary.
    Environment = 2,
    /// Nature: moves to each successor with its probability (a 2½-player game).
    Random = 3,
}

impl Player {
    /// Player from its number (1 system, 2 environment, 3 random).
    pub fn from_code(code: u8) -> Option<Player> {
        match code {
            1 => Some(Player::System),
            2 => Some(Player::Environment),
            3 => Some(Player::Random),
            _ => None,
        }
    }

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Player::System => "system",
            Player::Environment => "environment",
            Player::Random => "random",
        }
    }

    /// Is this the system's turn?
    #[inline]
    pub fn is_system(self) -> bool {
        self == Player::System
    }
}

/// The validated turn structure shared by arenas and games: owners, observations, initial set,
/// the deterministic transition function as CSR, the two action namespaces, and the
/// probabilities of the random states' moves.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct TurnGraph {
    /// Owner of every state.
    pub owner: Vec<Player>,
    /// Observation id of every state; an observation class never mixes owners.
    pub obs: Vec<u32>,
    /// Initial states, sorted and distinct.
    pub initial: Vec<u32>,
    /// Forward edges; an edge's action id is in the namespace of its source's owner.
    pub graph: Csr,
    /// System action names.
    pub sys_actions: Vec<String>,
    /// Environment action names (also those of the random states).
    pub env_actions: Vec<String>,
    /// Probability of every edge in CSR order where some random state's probabilities were
    /// given (an edge of another owner holds 0); `None`: every random state is uniform.
    #[serde(default)]
    pub prob: Option<Vec<f64>>,
    /// Number of random states.
    #[serde(default)]
    pub num_random: usize,
}

/// How far a random state's probabilities may sum from 1 before they are refused; within it
/// they are normalised (divided by their sum).
pub const PROBABILITY_TOLERANCE: f64 = 1e-6;

/// Owner codes (1, 2 or 3) to players, with the first bad index reported.
pub fn owners_from_codes(codes: &[i64]) -> Result<Vec<Player>> {
    codes
        .iter()
        .enumerate()
        .map(|(i, &c)| {
            u8::try_from(c)
                .ok()
                .and_then(Player::from_code)
                .ok_or(Error::BadOwner { state: i, code: c })
        })
        .collect()
}

impl TurnGraph {
    /// Validate and build (random states uniform). Errors: length mismatches, an edge to or
    /// from a missing state, an action not declared for the source's owner, two edges for one
    /// (state, action), an observation mixing owners, an empty or out-of-range initial set, a
    /// random state without moves.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        owner: Vec<Player>,
        obs: Vec<u32>,
        initial: &[u32],
        src: &[u32],
        action: &[u32],
        dst: &[u32],
        sys_actions: Vec<String>,
        env_actions: Vec<String>,
    ) -> Result<TurnGraph> {
        let (s, a) = (sys_actions, env_actions);
        TurnGraph::with_probabilities(owner, obs, initial, src, action, dst, None, s, a)
    }

    /// [`TurnGraph::new`] with `prob` (one entry per edge, NaN where none is given), checked
    /// as [`edge_probabilities`] says.
    #[allow(clippy::too_many_arguments)]
    pub fn with_probabilities(
        owner: Vec<Player>,
        obs: Vec<u32>,
        initial: &[u32],
        src: &[u32],
        action: &[u32],
        dst: &[u32],
        prob: Option<&[f64]>,
        sys_actions: Vec<String>,
        env_actions: Vec<String>,
    ) -> Result<TurnGraph> {
        let n = owner.len();
        check_state_count(n, obs.len())?;
        graph::check_edge_arrays(src, action, dst)?;
        for (i, ((&s, &a), &d)) in src.iter().zip(action).zip(dst).enumerate() {
            if s as usize >= n {
                return Err(Error::UnknownState {
                    context: format!("transition {i} source"),
                    id: s as i64,
                    num_states: n,
                });
            }
            if d as usize >= n {
                return Err(Error::UnknownState {
                    context: format!("transition {i} target"),
                    id: d as i64,
                    num_states: n,
                });
            }
            let player = owner[s as usize];
            let names = if player.is_system() {
                &sys_actions
            } else {
                &env_actions
            };
            if a as usize >= names.len() {
                return Err(Error::UnknownAction {
                    state: s,
                    action: format!("#{a}"),
                    player: player.name().into(),
                });
            }
        }
        let graph = Csr::from_edges(n, src, action, dst, |q, a| {
            let names = if owner[q as usize] == Player::System {
                &sys_actions
            } else {
                &env_actions
            };
            names
                .get(a as usize)
                .cloned()
                .unwrap_or_else(|| format!("#{a}"))
        })?;
        TurnGraph::from_csr(
            owner,
            obs,
            initial,
            graph,
            prob.map(|p| (src, action, p)),
            sys_actions,
            env_actions,
        )
    }

    /// The checks of [`TurnGraph::with_probabilities`] that follow the CSR (observations,
    /// initial set, probabilities given per input edge with its source and action, random
    /// moves), on a graph already built and checked.
    pub(crate) fn from_csr(
        owner: Vec<Player>,
        obs: Vec<u32>,
        initial: &[u32],
        graph: Csr,
        prob: Option<(&[u32], &[u32], &[f64])>,
        sys_actions: Vec<String>,
        env_actions: Vec<String>,
    ) -> Result<TurnGraph> {
        let n = owner.len();
        check_observations(&owner, &obs)?;
        let init = initial_states(initial, n)?;
        let prob = match prob {
            Some((src, action, p)) => edge_probabilities(&owner, &graph, src, action, p)?,
            None => None,
        };
        let num_random = owner.iter().filter(|&&p| p == Player::Random).count();
        // A random state without moves is refused by the arena and game builders, which
        // know the doomed states (a saved product's doomed states have no moves).
        Ok(TurnGraph {
            owner,
            obs,
            initial: init,
            graph,
            sys_actions,
            env_actions,
            prob,
            num_random,
        })
    }

    /// Does some state move at random?
    #[inline]
    pub fn has_random(&self) -> bool {
        self.num_random > 0
    }

    /// The same turn graph with every random state the environment's.
    pub fn adversarial_turns(&self) -> TurnGraph {
        let mut g = self.clone();
        for p in g.owner.iter_mut() {
            if *p == Player::Random {
                *p = Player::Environment;
            }
        }
        g.prob = None;
        g.num_random = 0;
        g
    }

    /// Every random state has a move (nature must move), but for the `doomed` ones (lost
    /// whatever they do: a product does not expand them).
    pub fn check_random_moves(&self, doomed: Option<&StateSet>) -> Result<()> {
        if !self.has_random() {
            return Ok(());
        }
        match (0..self.num_states() as u32).find(|&q| {
            self.owner[q as usize] == Player::Random
                && self.graph.degree(q) == 0
                && !doomed.is_some_and(|d| d.contains(q as usize))
        }) {
            Some(q) => Err(Error::BadProbability {
                context: format!("random state {q}"),
                msg: "it has no successors (a random state must move)".into(),
            }),
            None => Ok(()),
        }
    }

    /// The probability of edge `e`, which leaves the random state `q`.
    #[inline]
    pub fn probability(&self, q: u32, e: usize) -> f64 {
        match &self.prob {
            Some(p) => p[e],
            None => 1.0 / self.graph.degree(q) as f64,
        }
    }

    /// Number of states.
    #[inline]
    pub fn num_states(&self) -> usize {
        self.owner.len()
    }

    /// Number of edges.
    #[inline]
    pub fn num_edges(&self) -> usize {
        self.graph.num_edges()
    }

    /// Action names of `player` (nature's are the environment's).
    pub fn actions_of(&self, player: Player) -> &[String] {
        match player {
            Player::System => &self.sys_actions,
            Player::Environment | Player::Random => &self.env_actions,
        }
    }

    /// Name of the action of edge `e`, which leaves state `q`.
    pub fn action_name(&self, q: u32, e: usize) -> &str {
        &self.actions_of(self.owner[q as usize])[self.graph.action(e) as usize]
    }

    /// Check a state id from outside.
    pub fn check_state(&self, q: i64, context: &str) -> Result<u32> {
        if q < 0 || q as u64 >= self.num_states() as u64 {
            Err(Error::UnknownState {
                context: context.into(),
                id: q,
                num_states: self.num_states(),
            })
        } else {
            Ok(q as u32)
        }
    }
}

/// `n` states fit 32-bit ids and there is one observation per state.
pub fn check_state_count(n: usize, num_obs: usize) -> Result<()> {
    if n >= u32::MAX as usize {
        return Err(Error::BudgetExceeded {
            what: "number of states".into(),
            limit: u32::MAX as u64 - 1,
        });
    }
    if num_obs != n {
        return Err(Error::LengthMismatch {
            what: "observation array".into(),
            expected: n,
            got: num_obs,
        });
    }
    Ok(())
}

/// The initial states, checked (non-empty, existing), sorted and distinct.
pub fn initial_states(initial: &[u32], num_states: usize) -> Result<Vec<u32>> {
    let mut init = initial.to_vec();
    if init.is_empty() {
        return Err(Error::EmptyInitial);
    }
    if let Some(&bad) = init.iter().find(|&&q| q as usize >= num_states) {
        return Err(Error::UnknownState {
            context: "initial state".into(),
            id: bad as i64,
            num_states,
        });
    }
    init.sort_unstable();
    init.dedup();
    Ok(init)
}

/// Per-edge probabilities in CSR order from `prob` given per input edge (NaN: none given),
/// validated: a probability only on a random state's edge, positive and finite, given for all
/// of a state's edges or none (none: uniform), summing to 1 within
/// [`PROBABILITY_TOLERANCE`] (then normalised). `None` when no probability is given.
pub fn edge_probabilities(
    owner: &[Player],
    graph: &Csr,
    src: &[u32],
    action: &[u32],
    prob: &[f64],
) -> Result<Option<Vec<f64>>> {
    if prob.len() != src.len() {
        return Err(Error::LengthMismatch {
            what: "transition probabilities".into(),
            expected: src.len(),
            got: prob.len(),
        });
    }
    if prob.iter().all(|p| p.is_nan()) {
        return Ok(None);
    }
    let mut out = vec![0.0; graph.num_edges()];
    let mut given = StateSet::new(graph.num_edges());
    for (i, ((&s, &a), &p)) in src.iter().zip(action).zip(prob).enumerate() {
        if p.is_nan() {
            continue;
        }
        let who = owner[s as usize];
        if who != Player::Random {
            return Err(Error::BadProbability {
                context: format!("transition {i}"),
                msg: format!(
                    "probability {p} on {} state {s}: only random states (owner 3) move by probabilities",
                    who.name()
                ),
            });
        }
        if !(p > 0.0 && p.is_finite()) {
            return Err(Error::BadProbability {
                context: format!("transition {i}"),
                msg: format!("probability {p} of random state {s} must be positive and finite"),
            });
        }
        // Rows are sorted by action: the edge's CSR position, by binary search.
        let row = graph.edges(s);
        let k = row.start + graph.actions()[row].binary_search(&a).unwrap_or(0);
        out[k] = p;
        given.insert(k);
    }
    for q in 0..owner.len() as u32 {
        if owner[q as usize] != Player::Random {
            continue;
        }
        let row = graph.edges(q);
        let n_given = row.clone().filter(|&e| given.contains(e)).count();
        if n_given == 0 {
            let u = 1.0 / row.len().max(1) as f64;
            row.for_each(|e| out[e] = u);
            continue;
        }
        if n_given < row.len() {
            return Err(Error::BadProbability {
                context: format!("random state {q}"),
                msg: format!(
                    "probabilities given for {n_given} of its {} moves (give all or none; none: uniform)",
                    row.len()
                ),
            });
        }
        let sum: f64 = row.clone().map(|e| out[e]).sum();
        if (sum - 1.0).abs() > PROBABILITY_TOLERANCE {
            return Err(Error::BadProbability {
                context: format!("random state {q}"),
                msg: format!(
                    "probabilities sum to {sum}, not 1 (tolerance {PROBABILITY_TOLERANCE})"
                ),
            });
        }
        row.for_each(|e| out[e] /= sum);
    }
    Ok(Some(out))
}

/// The turn must be observable: every observation class holds states of one owner only.
pub fn check_observations(owner: &[Player], obs: &[u32]) -> Result<()> {
    let mixed = |o: u32, p0: Player, q0: u32, q: u32| {
        // The system's state first (the usual mistake), else in id order.
        let ((a, pa), (b, pb)) = if owner[q as usize].is_system() {
            ((q, owner[q as usize]), (q0, p0))
        } else {
            ((q0, p0), (q, owner[q as usize]))
        };
        Err(Error::MixedObservation {
            obs: o,
            first: a,
            first_owner: pa.name(),
            second: b,
            second_owner: pb.name(),
        })
    };
    let max = obs.iter().copied().max().unwrap_or(0) as usize;
    if max <= 4 * obs.len() + 1024 {
        // Dense ids (the usual case): the first state of each observation, in a table.
        let mut first = vec![u32::MAX; max + 1];
        for (q, (&p, &o)) in owner.iter().zip(obs).enumerate() {
            let f = &mut first[o as usize];
            if *f == u32::MAX {
                *f = q as u32;
            } else if owner[*f as usize] != p {
                return mixed(o, owner[*f as usize], *f, q as u32);
            }
        }
        return Ok(());
    }
    let mut seen: FxHashMap<u32, (Player, u32)> = FxHashMap::default();
    for (q, (&p, &o)) in owner.iter().zip(obs).enumerate() {
        match seen.get(&o) {
            None => {
                seen.insert(o, (p, q as u32));
            }
            Some(&(p0, q0)) if p0 != p => return mixed(o, p0, q0, q as u32),
            Some(_) => {}
        }
    }
    Ok(())
}

/// Named state masks (predicates), in declaration order.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Predicates(pub Vec<(String, StateSet)>);

impl Predicates {
    /// The mask of `name`, if declared.
    pub fn get(&self, name: &str) -> Option<&StateSet> {
        self.0.iter().find(|(n, _)| n == name).map(|(_, m)| m)
    }

    /// The names, in declaration order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.0.iter().map(|(n, _)| n.as_str())
    }
}

/// Where a product state comes from.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Origin {
    /// The arena of the product.
    pub arena: Arc<Arena>,
    /// Arena state of every game state.
    pub arena_state: Arc<Vec<u32>>,
    /// Automaton state of every game state.
    pub dba_state: Vec<u32>,
    /// Number of automaton states.
    pub num_dba_states: usize,
}

/// A turn-based Büchi game G: the turn graph, its predecessor index, the accepting set F, the
/// sensing actions, and (for a product) the arena and automaton state of every state.
///
/// The turn graph and its reverse index are shared (`Arc`): a game with other sensors
/// ([`Game::with_sensors`]) shares them, and so does every result computed for the game.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Game {
    /// Turn structure.
    pub graph: Arc<TurnGraph>,
    /// Predecessor index of `graph.graph`.
    pub rev: Arc<Reverse>,
    /// Accepting states F.
    pub accepting: StateSet,
    /// Product provenance, `None` for an explicit game.
    pub origin: Option<Origin>,
    /// Sensing actions over the game's states.
    pub sensors: Sensors,
    /// States known to be lost for the system whoever owns them. A product marks those whose
    /// automaton state is a rejecting sink (no accepting state can follow, e.g. after a
    /// violation of `G !crash`) and leaves them without moves; an explicit game may give them
    /// moves, which then never matter.
    pub doomed: StateSet,
    /// Named predicates over the game's states (an explicit game's; a product's are its
    /// arena's, see [`Game::predicate`]).
    pub predicates: Predicates,
    /// Display names of the states (an explicit game's, if given).
    pub state_names: Option<Arc<Vec<String>>>,
}

impl Game {
    /// An explicit game from a validated turn graph.
    pub fn new(graph: TurnGraph, accepting: StateSet, sensors: Sensors) -> Result<Game> {
        let n = graph.num_states();
        if accepting.universe() != n {
            return Err(Error::LengthMismatch {
                what: "accepting mask".into(),
                expected: n,
                got: accepting.universe(),
            });
        }
        sensors.check(n)?;
        let rev = graph.graph.reverse();
        Ok(Game {
            graph: Arc::new(graph),
            rev: Arc::new(rev),
            accepting,
            origin: None,
            sensors,
            doomed: StateSet::new(n),
            predicates: Predicates::default(),
            state_names: None,
        })
    }

    /// The same game with the states of `doomed` declared lost for the system.
    pub fn with_doomed(mut self, doomed: StateSet) -> Result<Game> {
        if doomed.universe() != self.num_states() {
            return Err(Error::LengthMismatch {
                what: "doomed mask".into(),
                expected: self.num_states(),
                got: doomed.universe(),
            });
        }
        self.doomed = doomed;
        Ok(self)
    }

    /// Is `q` doomed (lost for the system)?
    #[inline]
    pub fn is_doomed(&self, q: u32) -> bool {
        self.doomed.contains(q as usize)
    }

    /// Number of states.
    #[inline]
    pub fn num_states(&self) -> usize {
        self.graph.num_states()
    }

    /// Number of edges.
    #[inline]
    pub fn num_edges(&self) -> usize {
        self.graph.num_edges()
    }

    /// Owner of `q`.
    #[inline]
    pub fn owner(&self, q: u32) -> Player {
        self.graph.owner[q as usize]
    }

    /// Does some state move at random (a 2½-player game)?
    #[inline]
    pub fn has_random(&self) -> bool {
        self.graph.has_random()
    }

    /// Probability of edge `e`, which leaves the random state `q` (a product's edges carry
    /// their arena edges' probabilities: a row keeps its arena row's order).
    #[inline]
    pub fn probability(&self, q: u32, e: usize) -> f64 {
        match &self.origin {
            Some(o) if o.arena.graph.prob.is_some() => {
                let s = o.arena_state[q as usize];
                let k = e - self.graph.graph.edges(q).start;
                o.arena
                    .graph
                    .probability(s, o.arena.graph.graph.edges(s).start + k)
            }
            _ => self.graph.probability(q, e),
        }
    }

    /// The same game with every random state read as the environment's (an adversary): the
    /// question of sure winning. Shares nothing with `self` that it changes.
    pub fn adversarial(&self) -> Game {
        if !self.has_random() {
            return self.clone();
        }
        let graph = self.graph.adversarial_turns();
        let mut origin = self.origin.clone();
        if let Some(o) = &mut origin {
            if o.arena.graph.has_random() {
                let mut arena = (*o.arena).clone();
                arena.graph = arena.graph.adversarial_turns();
                o.arena = Arc::new(arena);
            }
        }
        Game {
            graph: Arc::new(graph),
            origin,
            ..self.clone()
        }
    }

    /// Successor of `q` under `action`.
    #[inline]
    pub fn successor(&self, q: u32, action: u32) -> Option<u32> {
        self.graph.graph.successor(q, action)
    }

    /// The same game with another set of sensing actions; the graph is shared, not copied.
    pub fn with_sensors(&self, sensors: Sensors) -> Game {
        Game {
            sensors,
            ..self.clone()
        }
    }

    /// Do `self` and `other` have the same states, moves, F and doomed states (they differ at
    /// most in their sensors)? True only for one game and the games derived from it by
    /// [`Game::with_sensors`]: two games built separately are different games.
    pub fn same_play(&self, other: &Game) -> bool {
        Arc::ptr_eq(&self.graph, &other.graph)
            && self.accepting == other.accepting
            && self.doomed == other.doomed
    }

    /// A proposition or predicate over the game's states: an explicit game's own predicates;
    /// for a product, the arena's propositions and predicates lifted through the arena state.
    pub fn predicate(&self, name: &str) -> Result<StateSet> {
        if let Some(o) = &self.origin {
            let m = o.arena.mask(name)?;
            return Ok(StateSet::from_ids(
                self.num_states(),
                o.arena_state
                    .iter()
                    .enumerate()
                    .filter(|(_, &s)| m.contains(s as usize))
                    .map(|(q, _)| q as u32),
            ));
        }
        self.predicates.get(name).cloned().ok_or_else(|| {
            Error::unknown_name("predicate()", "predicate", name, self.predicates.names())
        })
    }

    /// Names usable with [`Game::predicate`].
    pub fn predicate_names(&self) -> Vec<String> {
        match &self.origin {
            Some(o) => o.arena.mask_names(),
            None => self.predicates.names().map(String::from).collect(),
        }
    }

    /// Display name of `q`: its given name, `(arena state name, automaton state)` for a
    /// product, else its id.
    pub fn state_name(&self, q: u32) -> String {
        if let Some(names) = &self.state_names {
            return names[q as usize].clone();
        }
        match &self.origin {
            Some(o) => format!(
                "({}, {})",
                o.arena.state_name(o.arena_state[q as usize]),
                o.dba_state[q as usize]
            ),
            None => q.to_string(),
        }
    }

    /// A 64-bit fingerprint of the play (owners, observations, initial states, moves, F,
    /// doomed states, action names), stable across runs: files computed for one game (a
    /// sensing cache) name it, so that they are refused for another game of the same size.
    pub fn fingerprint(&self) -> u64 {
        use std::hash::{Hash, Hasher};
        let mut h = rustc_hash::FxHasher::default();
        let g = &self.graph;
        g.owner.iter().for_each(|&p| (p as u8).hash(&mut h));
        let arena_prob = self
            .origin
            .as_ref()
            .and_then(|o| o.arena.graph.prob.as_deref());
        for p in [g.prob.as_deref(), arena_prob].into_iter().flatten() {
            p.iter().for_each(|x| x.to_bits().hash(&mut h));
        }
        g.obs.hash(&mut h);
        g.initial.hash(&mut h);
        g.graph.hash_edges(&mut h);
        g.sys_actions.hash(&mut h);
        g.env_actions.hash(&mut h);
        self.accepting.hash(&mut h);
        self.doomed.hash(&mut h);
        h.finish()
    }

    /// Approximate heap bytes of the game.
    pub fn heap_bytes(&self) -> usize {
        let n = self.num_states();
        self.graph.graph.heap_bytes()
            + self.rev.heap_bytes()
            + n * 5
            + n / 8
            + self.origin.as_ref().map_or(0, |o| 8 * o.arena_state.len())
            + self.sensors.heap_bytes()
    }
}
