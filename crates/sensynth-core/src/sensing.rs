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
//! In the paper's mode f_P(B) is defined iff B ⊆ Win₁ and WS(q) ∈ allow(q') for all q, q' ∈ B,
//! so Reach is tested with a precomputed pairwise conflict mask per state.

use crate::error::{Error, Result};
use crate::game::Game;
use crate::progress::{ProgressMode, ProgressTables};
use rustc_hash::FxHashMap;
use serde::{Deserialize, Serialize};
use std::hash::Hash;

#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum Entry {
    Solved { depth: u32, sensor: u32 },
    Unsolvable,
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

/// A set of positions in the queried belief.
trait Mask: Clone + Eq + Hash {
    fn empty(words: usize) -> Self;
    fn set(&mut self, i: usize);
    fn and(&self, o: &Self) -> Self;
    fn andnot(&self, o: &Self) -> Self;
    fn is_empty(&self) -> bool;
    fn intersects(&self, o: &Self) -> bool;
    fn is_subset(&self, o: &Self) -> bool;
    fn contains(&self, i: usize) -> bool;
    fn first(&self) -> usize;
    fn count(&self) -> usize;
    fn for_each(&self, f: impl FnMut(usize) -> bool) -> bool;
}

impl Mask for u128 {
    #[inline]
    fn empty(_: usize) -> Self {
        0
    }
    #[inline]
    fn set(&mut self, i: usize) {
        *self |= 1u128 << i;
    }
    #[inline]
    fn and(&self, o: &Self) -> Self {
        self & o
    }
    #[inline]
    fn andnot(&self, o: &Self) -> Self {
        self & !o
    }
    #[inline]
    fn is_empty(&self) -> bool {
        *self == 0
    }
    #[inline]
    fn intersects(&self, o: &Self) -> bool {
        self & o != 0
    }
    #[inline]
    fn is_subset(&self, o: &Self) -> bool {
        self & !o == 0
    }
    #[inline]
    fn contains(&self, i: usize) -> bool {
        (self >> i) & 1 == 1
    }
    #[inline]
    fn first(&self) -> usize {
        self.trailing_zeros() as usize
    }
    #[inline]
    fn count(&self) -> usize {
        self.count_ones() as usize
    }
    #[inline]
    fn for_each(&self, mut f: impl FnMut(usize) -> bool) -> bool {
        let mut w = *self;
        while w != 0 {
            if !f(w.trailing_zeros() as usize) {
                return false;
            }
            w &= w - 1;
        }
        true
    }
}

#[derive(Clone, PartialEq, Eq, Hash)]
struct Wide(Box<[u64]>);

impl Mask for Wide {
    fn empty(words: usize) -> Self {
        Wide(vec![0; words].into_boxed_slice())
    }
    fn set(&mut self, i: usize) {
        self.0[i / 64] |= 1 << (i % 64);
    }
    fn and(&self, o: &Self) -> Self {
        Wide(self.0.iter().zip(o.0.iter()).map(|(a, b)| a & b).collect())
    }
    fn andnot(&self, o: &Self) -> Self {
        Wide(self.0.iter().zip(o.0.iter()).map(|(a, b)| a & !b).collect())
    }
    fn is_empty(&self) -> bool {
        self.0.iter().all(|&w| w == 0)
    }
    fn intersects(&self, o: &Self) -> bool {
        self.0.iter().zip(o.0.iter()).any(|(a, b)| a & b != 0)
    }
    fn is_subset(&self, o: &Self) -> bool {
        self.0.iter().zip(o.0.iter()).all(|(a, b)| a & !b == 0)
    }
    fn contains(&self, i: usize) -> bool {
        (self.0[i / 64] >> (i % 64)) & 1 == 1
    }
    fn first(&self) -> usize {
        for (k, &w) in self.0.iter().enumerate() {
            if w != 0 {
                return k * 64 + w.trailing_zeros() as usize;
            }
        }
        usize::MAX
    }
    fn count(&self) -> usize {
        self.0.iter().map(|w| w.count_ones() as usize).sum()
    }
    fn for_each(&self, mut f: impl FnMut(usize) -> bool) -> bool {
        for (k, &w) in self.0.iter().enumerate() {
            let mut w = w;
            while w != 0 {
                if !f(k * 64 + w.trailing_zeros() as usize) {
                    return false;
                }
                w &= w - 1;
            }
        }
        true
    }
}

/// One query's search state over masks of the queried belief.
struct Search<'a, M: Mask> {
    mode: ProgressMode,
    tables: &'a ProgressTables,
    states: &'a [u32],
    /// Usable sensors: (index, truth mask, enabled mask), distinct cuts of the root.
    sensors: Vec<(u32, M, M)>,
    /// Paper mode: positions conflicting with each position. `bad` (every mode) holds the
    /// positions outside Win₁ or without a WS action.
    conflict: Vec<M>,
    bad: M,
    memo: FxHashMap<M, Entry>,
    visited: u64,
    budget: u64,
}

enum Found {
    Solved(u32),
    Fail { cutoff: bool },
}

struct OverBudget;

impl<'a, M: Mask> Search<'a, M> {
    fn new(
        game: &Game,
        tables: &'a ProgressTables,
        mode: ProgressMode,
        states: &'a [u32],
        budget: u64,
    ) -> Self {
        let n = states.len();
        let words = n.div_ceil(64);
        let s = &game.sensors;
        let mut sensors: Vec<(u32, M, M)> = Vec::new();
        for i in 0..s.len() {
            let mut t = M::empty(words);
            let mut en = M::empty(words);
            for (k, &q) in states.iter().enumerate() {
                if s.is_true(i, q) {
                    t.set(k);
                }
                if s.is_enabled(i, q) {
                    en.set(k);
                }
            }
            let tt = t.and(&en);
            if tt.is_empty() || tt == en {
                continue; // cuts no sub-belief it is enabled on
            }
            let dup = sensors
                .iter()
                .any(|(_, t2, e2)| *e2 == en && (t2.and(&en) == tt || en.andnot(t2) == tt));
            if !dup {
                sensors.push((i as u32, t, en));
            }
        }
        let mut conflict = Vec::new();
        let mut bad = M::empty(words);
        // A state outside Win₁ stays in some part of any split, and no part holding it is in
        // Reach (in every mode): such beliefs are unsolvable at once.
        for (i, &q) in states.iter().enumerate() {
            if !tables.is_winning(q) || tables.ws(q) == u32::MAX {
                bad.set(i);
            }
        }
        if mode == ProgressMode::Paper {
            conflict = vec![M::empty(words); n];
            for (i, &q) in states.iter().enumerate() {
                let a = tables.ws(q);
                if a == u32::MAX {
                    continue;
                }
                for (j, &q2) in states.iter().enumerate() {
                    let row = tables.allow_row(q2);
                    if (row[a as usize / 64] >> (a % 64)) & 1 == 0 {
                        conflict[i].set(j);
                        conflict[j].set(i);
                    }
                }
            }
        }
        Search {
            mode,
            tables,
            states,
            sensors,
            conflict,
            bad,
            memo: FxHashMap::default(),
            visited: 0,
            budget,
        }
    }

    fn is_reach(&self, b: &M) -> bool {
        if self.mode == ProgressMode::Paper {
            if b.intersects(&self.bad) {
                return false;
            }
            let conflict = &self.conflict;
            return b.for_each(|i| !conflict[i].intersects(b));
        }
        // Rank and greedy modes: rebuild the belief's state list.
        let mut ids = Vec::new();
        b.for_each(|i| {
            ids.push(self.states[i]);
            true
        });
        self.tables.is_defined(&ids, self.mode)
    }

    /// Distinct splits of `b`, most promising first: in the paper's mode by the number of
    /// conflicting pairs they separate, otherwise by balance; then by sensor index.
    fn splits(&self, b: &M) -> Vec<(u32, M, M)> {
        let mut out: Vec<(u64, u32, M, M)> = Vec::new();
        let first = b.first();
        for (i, t, en) in &self.sensors {
            if !b.is_subset(en) {
                continue;
            }
            let tt = b.and(t);
            if tt.is_empty() || tt == *b {
                continue;
            }
            let ff = b.andnot(t);
            let key = if tt.contains(first) { &tt } else { &ff };
            if out.iter().any(|(_, _, a, c)| a == key || c == key) {
                continue;
            }
            let score = if self.mode == ProgressMode::Paper {
                let mut sep = 0u64;
                tt.for_each(|k| {
                    sep += self.conflict[k].and(&ff).count() as u64;
                    true
                });
                sep
            } else {
                tt.count().min(ff.count()) as u64
            };
            out.push((score, *i, tt, ff));
        }
        out.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
        out.into_iter().map(|(_, i, t, f)| (i, t, f)).collect()
    }

    /// A lower bound on depth(b) for a belief outside Reach: in the paper's mode, d sensing
    /// actions leave at most 2^d parts, each free of conflicts, so a clique of c pairwise
    /// conflicting states needs d ≥ ⌈log₂ c⌉ (the clique is found greedily).
    fn lower_bound(&self, b: &M) -> u32 {
        if self.mode != ProgressMode::Paper {
            return 1;
        }
        let mut clique: Vec<usize> = Vec::new();
        b.for_each(|i| {
            if clique.iter().all(|&j| self.conflict[i].contains(j)) {
                clique.push(i);
            }
            true
        });
        let c = clique.len().max(2) as u32;
        32 - (c - 1).leading_zeros()
    }

    fn solve(&mut self, b: &M, limit: u32) -> std::result::Result<Found, OverBudget> {
        let lb = match self.memo.get(b) {
            Some(&Entry::Solved { depth, .. }) => {
                return Ok(if depth <= limit {
                    Found::Solved(depth)
                } else {
                    Found::Fail { cutoff: true }
                });
            }
            Some(Entry::Unsolvable) => return Ok(Found::Fail { cutoff: false }),
            Some(&Entry::AtLeast(k)) => {
                if limit < k {
                    return Ok(Found::Fail { cutoff: true });
                }
                k
            }
            None => {
                self.visited += 1;
                if self.visited > self.budget {
                    return Err(OverBudget);
                }
                if self.is_reach(b) {
                    self.memo.insert(
                        b.clone(),
                        Entry::Solved {
                            depth: 0,
                            sensor: u32::MAX,
                        },
                    );
                    return Ok(Found::Solved(0));
                }
                if b.intersects(&self.bad) {
                    self.memo.insert(b.clone(), Entry::Unsolvable);
                    return Ok(Found::Fail { cutoff: false });
                }
                self.lower_bound(b)
            }
        };
        let splits = self.splits(b);
        if splits.is_empty() {
            self.memo.insert(b.clone(), Entry::Unsolvable);
            return Ok(Found::Fail { cutoff: false });
        }
        if limit < lb {
            self.memo.insert(b.clone(), Entry::AtLeast(lb));
            return Ok(Found::Fail { cutoff: true });
        }
        let mut d = lb;
        while d <= limit {
            let mut any_cutoff = false;
            for (sensor, t, f) in &splits {
                let k1 = match self.solve(t, d - 1)? {
                    Found::Solved(k) => k,
                    Found::Fail { cutoff } => {
                        any_cutoff |= cutoff;
                        continue;
                    }
                };
                match self.solve(f, d - 1)? {
                    Found::Solved(k2) => {
                        let depth = 1 + k1.max(k2);
                        self.memo.insert(
                            b.clone(),
                            Entry::Solved {
                                depth,
                                sensor: *sensor,
                            },
                        );
                        return Ok(Found::Solved(depth));
                    }
                    Found::Fail { cutoff } => any_cutoff |= cutoff,
                }
            }
            if !any_cutoff {
                self.memo.insert(b.clone(), Entry::Unsolvable);
                return Ok(Found::Fail { cutoff: false });
            }
            d += 1;
            self.memo.insert(b.clone(), Entry::AtLeast(d));
        }
        Ok(Found::Fail { cutoff: true })
    }

    /// Run the root query, then copy the optimal strategy tree into `out` (global ids).
    fn run(&mut self, out: &mut FxHashMap<Box<[u32]>, Entry>) -> (SensingAnswer, u64) {
        let n = self.states.len();
        let mut root = M::empty(n.div_ceil(64));
        for i in 0..n {
            root.set(i);
        }
        let mut limit = 1u32;
        let ans = loop {
            match self.solve(&root, limit) {
                Err(OverBudget) => {
                    break SensingAnswer::OverBudget {
                        nodes: self.visited,
                    }
                }
                Ok(Found::Solved(0)) => break SensingAnswer::Reach,
                Ok(Found::Solved(d)) => match self.memo.get(&root) {
                    Some(&Entry::Solved { sensor, .. }) => {
                        break SensingAnswer::Sense { sensor, depth: d }
                    }
                    _ => unreachable!("a solved belief is in the memo"),
                },
                Ok(Found::Fail { cutoff: false }) => break SensingAnswer::Unsolvable,
                Ok(Found::Fail { cutoff: true }) => limit += 1,
            }
        };
        match ans {
            SensingAnswer::Unsolvable => {
                out.insert(self.states.into(), Entry::Unsolvable);
            }
            SensingAnswer::Sense { .. } | SensingAnswer::Reach => self.export(&root, out),
            SensingAnswer::OverBudget { .. } => {}
        }
        (ans, self.visited)
    }

    fn export(&self, b: &M, out: &mut FxHashMap<Box<[u32]>, Entry>) {
        let Some(&Entry::Solved { depth, sensor }) = self.memo.get(b) else {
            return;
        };
        let mut ids = Vec::new();
        b.for_each(|i| {
            ids.push(self.states[i]);
            true
        });
        out.insert(ids.into_boxed_slice(), Entry::Solved { depth, sensor });
        if depth > 0 {
            if let Some((_, t, _)) = self.sensors.iter().find(|(i, _, _)| *i == sensor) {
                let (tt, ff) = (b.and(t), b.andnot(t));
                self.export(&tt, out);
                self.export(&ff, out);
            }
        }
    }
}

/// f_S with its cache (the paper's Remark: strategies computed at run time are kept).
#[derive(Clone, Debug)]
pub struct SensingStrategy {
    mode: ProgressMode,
    cache: FxHashMap<Box<[u32]>, Entry>,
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
        match self.cache.get(belief) {
            Some(&Entry::Solved { depth: 0, .. }) => return SensingAnswer::Reach,
            Some(&Entry::Solved { depth, sensor }) => {
                return SensingAnswer::Sense { sensor, depth }
            }
            Some(Entry::Unsolvable) => return SensingAnswer::Unsolvable,
            _ => {}
        }
        if belief.is_empty() {
            return SensingAnswer::Unsolvable;
        }
        if tables.is_defined(belief, self.mode) {
            return SensingAnswer::Reach;
        }
        let (ans, visited) = if belief.len() <= 128 {
            Search::<u128>::new(game, tables, self.mode, belief, self.node_budget)
                .run(&mut self.cache)
        } else {
            Search::<Wide>::new(game, tables, self.mode, belief, self.node_budget)
                .run(&mut self.cache)
        };
        self.total_visited += visited;
        ans
    }

    /// Save the solved and unsolvable entries (a precomputed library) as JSON.
    pub fn to_json(&self, game: &Game) -> String {
        let mut entries: Vec<CacheEntry> = self
            .cache
            .iter()
            .filter_map(|(k, v)| match *v {
                Entry::Solved { depth, sensor } => Some(CacheEntry {
                    belief: k.to_vec(),
                    depth: Some(depth),
                    sensor: if sensor == u32::MAX {
                        None
                    } else {
                        Some(game.sensors.sensors[sensor as usize].name.clone())
                    },
                }),
                Entry::Unsolvable => Some(CacheEntry {
                    belief: k.to_vec(),
                    depth: None,
                    sensor: None,
                }),
                Entry::AtLeast(_) => None,
            })
            .collect();
        entries.sort_by(|a, b| a.belief.cmp(&b.belief));
        let doc = CacheFile {
            format: "sensynth-sensing-cache".into(),
            version: 1,
            mode: self.mode.name().into(),
            num_states: game.num_states(),
            num_edges: game.num_edges(),
            sensors: game
                .sensors
                .sensors
                .iter()
                .map(|s| s.name.clone())
                .collect(),
            entries,
        };
        serde_json::to_string(&doc).unwrap_or_default()
    }

    /// Load entries saved by [`SensingStrategy::to_json`] for the same game, mode and sensors.
    pub fn load_json(&mut self, game: &Game, text: &str) -> Result<usize> {
        let doc: CacheFile = serde_json::from_str(text)
            .map_err(|e| Error::invalid(format!("sensing cache: line {}: {e}", e.line())))?;
        if doc.format != "sensynth-sensing-cache" || doc.version != 1 {
            return Err(Error::invalid(
                "sensing cache: not a sensynth-sensing-cache version 1 file",
            ));
        }
        if doc.mode != self.mode.name() {
            return Err(Error::invalid(format!(
                "sensing cache: made for mode '{}', the planner uses '{}'",
                doc.mode,
                self.mode.name()
            )));
        }
        let names: Vec<&str> = game
            .sensors
            .sensors
            .iter()
            .map(|s| s.name.as_str())
            .collect();
        if doc.num_states != game.num_states()
            || doc.num_edges != game.num_edges()
            || doc
                .sensors
                .iter()
                .map(|s| s.as_str())
                .ne(names.iter().copied())
        {
            return Err(Error::invalid(
                "sensing cache: made for another game or another sensor set",
            ));
        }
        let mut entries = Vec::with_capacity(doc.entries.len());
        for e in doc.entries {
            if e.belief.is_empty()
                || e.belief.windows(2).any(|w| w[0] >= w[1])
                || e.belief.iter().any(|&q| q as usize >= game.num_states())
            {
                return Err(Error::invalid(
                    "sensing cache: a belief is not a sorted list of state ids",
                ));
            }
            let entry = match (e.depth, e.sensor) {
                (None, _) => Entry::Unsolvable,
                (Some(depth), None) => Entry::Solved {
                    depth,
                    sensor: u32::MAX,
                },
                (Some(depth), Some(name)) => Entry::Solved {
                    depth,
                    sensor: game.sensors.index_of(&name)? as u32,
                },
            };
            entries.push((e.belief.into_boxed_slice(), entry));
        }
        let n = entries.len();
        self.cache.extend(entries);
        Ok(n)
    }
}

#[derive(Serialize, Deserialize)]
struct CacheEntry {
    belief: Vec<u32>,
    depth: Option<u32>,
    sensor: Option<String>,
}

#[derive(Serialize, Deserialize)]
struct CacheFile {
    format: String,
    version: u32,
    mode: String,
    num_states: usize,
    num_edges: usize,
    sensors: Vec<String>,
    entries: Vec<CacheEntry>,
}
