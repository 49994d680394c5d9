//! Turn-based graphs: the arena M (states labelled with propositions) and the game G (states
//! marked accepting), both over one validated [`TurnGraph`] stored as CSR.
//!
//! Conventions: each state is owned by [`Player::System`] (player 1) or
//! [`Player::Environment`] (player 2); each player has its own action namespace, so both may
//! use the name `N`; the transition function is deterministic and partial; a state with no
//! enabled move is a loss for the player who must move there.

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
    /// The environment, player 2.
    Environment = 2,
}

impl Player {
    /// Player from its number (1 system, 2 environment).
    pub fn from_code(code: u8) -> Option<Player> {
        match code {
            1 => Some(Player::System),
            2 => Some(Player::Environment),
            _ => None,
        }
    }

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Player::System => "system",
            Player::Environment => "environment",
        }
    }

    /// The other player.
    pub fn opponent(self) -> Player {
        match self {
            Player::System => Player::Environment,
            Player::Environment => Player::System,
        }
    }
}

/// The validated turn structure shared by arenas and games: owners, observations, initial set,
/// the deterministic transition function as CSR, and the two action namespaces.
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
    /// Environment action names.
    pub env_actions: Vec<String>,
}

/// Owner codes (1 or 2) to players, with the first bad index reported.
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
    /// Validate and build. Errors: length mismatches, an edge to or from a missing state, an
    /// action not declared for the source's owner, two edges for one (state, action), an
    /// observation mixing owners, an empty or out-of-range initial set.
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
            let (names, player) = match owner[s as usize] {
                Player::System => (&sys_actions, Player::System),
                Player::Environment => (&env_actions, Player::Environment),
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
        check_observations(&owner, &obs)?;
        let init = initial_states(initial, n)?;
        Ok(TurnGraph {
            owner,
            obs,
            initial: init,
            graph,
            sys_actions,
            env_actions,
        })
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

    /// Action names of `player`.
    pub fn actions_of(&self, player: Player) -> &[String] {
        match player {
            Player::System => &self.sys_actions,
            Player::Environment => &self.env_actions,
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

/// The turn must be observable: every observation class holds states of one owner only.
pub fn check_observations(owner: &[Player], obs: &[u32]) -> Result<()> {
    let mixed = |o: u32, p0: Player, q0: u32, q: u32| {
        let (s, e) = if p0 == Player::System {
            (q0, q)
        } else {
            (q, q0)
        };
        Err(Error::MixedObservation {
            obs: o,
            system_state: s,
            environment_state: e,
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
