//! The active sensing strategy f_S (the paper's Section III.B), cached per belief.
//!
//! The belief revision tree BRTree(B) has a child pair (B ∩ ⟦φ⟧, B \ ⟦φ⟧) for every sensor
//! enabled on all of B that splits B into two non-empty parts, and leaves where f_P is defined
//! or nothing splits B. Reach is the set of nodes where f_P is defined; the attractor is
//! X₀ = Reach, X_{i+1} = X_i ∪ {B | ∃a splitting B with both children in X_i}, and f_S(B) is the
//! sensor with which B entered. B ∈ X_d \ X_{d-1} means d sensing actions suffice in the worst
//! case and fewer do not.
//!
//! Computed here without building the tree: depth(B) = 0 on Reach, else
//! min over splitting sensors of 1 + max(depth(B₁), depth(B₂)), ∞ if no sensor splits B.
//! A query works on bitmasks over the states of the queried belief (sub-beliefs are masks,
//! splits are two AND operations), with a memo over the revision *DAG* (a sub-belief met by
//! two paths is solved once). The search is iterative deepening per node: each node stores
//! its exact depth and sensor once solved, "unsolvable" when no depth works, or a proven lower
//! bound, so a shallow answer is found without exploring deep alternatives. Only distinct
//! splits are branched on: sensors that cut the queried belief the same way, or into
//! complementary parts, are one branch, and sensors that do not cut it are dropped. Splits
//! are tried most promising first (in the paper's mode: most conflicting pairs separated;
//! otherwise: most balanced), then by sensor index; among the sensors reaching the minimal
//! depth, f_S takes the first in that order (deterministic, so f_S is a function of the
//! belief). In the paper's mode a greedy clique of the conflict graph gives a lower bound
//! ⌈log₂ clique⌉ that prunes the deepening. The optimal strategy tree of every answered query is kept in a
//! cache keyed by belief (the paper's Remark), which can be saved and loaded. A node budget
//! bounds each query.
//!
//! Reach is tested on per-action masks over the queried belief (f_P(B) is defined in the
//! paper's mode iff B ⊆ Win₁ and every WS(q) lies in allow(B), and allow(B) is the set of
//! actions whose mask holds B), and the paper's conflict relation is counted by classes of
//! interchangeable states; the sensors that hold somewhere on the belief are found through
//! the transposed sensor truth (module `index`). A node met at the frontier of a deepening
//! pass gets its lower bound and its ordered splits only if a deeper pass expands it. Masks
//! are inline words up to 512 states (no allocation per node). See module `search` for the
//! details and docs/algorithms.md for the measurements.

mod cache;
mod index;
mod mask;
mod search;

use crate::game::Game;
use crate::progress::{ProgressMode, ProgressTables};
use index::SensorIndex;
use mask::{Inline, Wide};
use rustc_hash::FxHashMap;
use search::Search;
use std::sync::Arc;

#[derive(Copy, Clone, Debug, PartialEq, Eq)]
/// A cached or memoised node of the revision DAG.
pub(crate) enum Entry {
    /// f_S is known: `sensor` is `None` at depth 0 (f_P defined).
    Solved { depth: u32, sensor: Option<u32> },
    /// No sensing strategy exists.
    Unsolvable,
    /// A proven lower bound on the depth.
    AtLeast(u32),
}

/// What f_S says at a belief.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum SensingAnswer {
    /// f_P is defined: no sensing needed.
    Reach,
    /// Use `sensor`; `depth` sensing actions suffice in the worst case (and are needed).
    Sense {
        /// Sensor index.
        sensor: u32,
        /// Worst-case number of sensing actions from this belief.
        depth: u32,
    },
    /// No sequence of sensing actions reaches a belief where f_P is defined (a dead end).
    Unsolvable,
    /// The search met the node budget before deciding.
    OverBudget {
        /// Nodes visited by this query.
        nodes: u64,
    },
}

/// f_S with its cache (the paper's Remark: strategies computed at run time are kept).
#[derive(Clone, Debug)]
pub struct SensingStrategy {
    mode: ProgressMode,
    pub(crate) cache: FxHashMap<Box<[u32]>, Entry>,
    /// The game's sensors transposed, built at the first search (see [`index`]).
    index: IndexState,
    /// Node budget of one query.
    pub node_budget: u64,
    /// Nodes visited over all queries.
    pub total_visited: u64,
}

impl SensingStrategy {
    /// An empty strategy for progress mode `mode`, with a per-query node budget.
    pub fn new(mode: ProgressMode, node_budget: u64) -> SensingStrategy {
        SensingStrategy {
            mode,
            cache: FxHashMap::default(),
            index: IndexState::NotBuilt,
            node_budget,
            total_visited: 0,
        }
    }

    /// The progress mode whose Reach set this strategy targets.
    pub fn mode(&self) -> ProgressMode {
        self.mode
    }

    /// Number of cached beliefs.
    pub fn len(&self) -> usize {
        self.cache.len()
    }

    /// Is the cache empty?
    pub fn is_empty(&self) -> bool {
        self.cache.is_empty()
    }

    /// f_S(B) for a belief given as sorted distinct state ids, computing and caching what is
    /// needed.
    pub fn query(&mut self, game: &Game, tables: &ProgressTables, belief: &[u32]) -> SensingAnswer {
        self.query_checked(game, tables, belief, true)
    }

    /// [`SensingStrategy::query`] at a belief where f_P is known to be undefined (the
    /// composite strategy has just evaluated it): the same answer without testing Reach again.
    pub(crate) fn query_undefined(
        &mut self,
        game: &Game,
        tables: &ProgressTables,
        belief: &[u32],
    ) -> SensingAnswer {
        debug_assert!(!tables.is_defined(belief, self.mode));
        self.query_checked(game, tables, belief, false)
    }

    fn query_checked(
        &mut self,
        game: &Game,
        tables: &ProgressTables,
        belief: &[u32],
        test_reach: bool,
    ) -> SensingAnswer {
        match self.cache.get(belief) {
            Some(&Entry::Solved { depth: 0, .. }) => return SensingAnswer::Reach,
            Some(&Entry::Solved {
                depth,
                sensor: Some(sensor),
            }) => return SensingAnswer::Sense { sensor, depth },
            Some(Entry::Unsolvable) => return SensingAnswer::Unsolvable,
            _ => {}
        }
        if belief.is_empty() {
            return SensingAnswer::Unsolvable;
        }
        if test_reach && tables.is_defined(belief, self.mode) {
            return SensingAnswer::Reach;
        }
        let index = self.index(game);
        let index = index.as_deref();
        let (mode, budget) = (self.mode, self.node_budget);
        let cache = &mut self.cache;
        let (ans, visited) = match belief.len() {
            0..=128 => {
                Search::<Inline<2>>::new(game, tables, index, mode, belief, budget).run(cache)
            }
            129..=256 => {
                Search::<Inline<4>>::new(game, tables, index, mode, belief, budget).run(cache)
            }
            257..=512 => {
                Search::<Inline<8>>::new(game, tables, index, mode, belief, budget).run(cache)
            }
            _ => Search::<Wide>::new(game, tables, index, mode, belief, budget).run(cache),
        };
        self.total_visited += visited;
        ans
    }

    /// The sensor index of `game`, built on first use (`None`: too large, see [`index`]).
    fn index(&mut self, game: &Game) -> Option<Arc<SensorIndex>> {
        let s = &game.sensors;
        let fresh = match &self.index {
            IndexState::Built(ix) => !ix.is_for(s),
            IndexState::TooLarge(origin) => *origin != index::origin(s),
            IndexState::NotBuilt => true,
        };
        if fresh {
            self.index = match SensorIndex::build(s) {
                Some(ix) => IndexState::Built(Arc::new(ix)),
                None => IndexState::TooLarge(index::origin(s)),
            };
        }
        match &self.index {
            IndexState::Built(ix) => Some(ix.clone()),
            _ => None,
        }
    }
}

/// The sensor index of a strategy, shared by its clones.
#[derive(Clone, Debug)]
enum IndexState {
    NotBuilt,
    Built(Arc<SensorIndex>),
    /// Too large for the game with this origin: queries test every sensor.
    TooLarge((usize, usize, usize)),
}
