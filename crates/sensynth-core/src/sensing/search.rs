//! One f_S query: iterative deepening over the revision DAG of the queried belief, on masks
//! (see the module docs of [`crate::sensing`]).
//!
//! Everything a node needs is precomputed over the positions of the queried belief, as masks,
//! so that a node costs word-parallel operations on a handful of masks, never a pass over its
//! states:
//!
//! - per system action a (those allowed somewhere on the belief): ALLOW_a, the positions whose
//!   allow(q) holds a, WS_a (WS(q) = a) and LOWER_a (a ∈ lower(q)). allow(B) is then the set
//!   of actions a of allow(q₁) (q₁ the first state of B) with B ⊆ ALLOW_a, and Reach is
//!   B ⊆ ∪_{a∈allow(B)} WS_a in the paper's mode (every WS(q) is allowed on B),
//!   B ⊆ ∪_{a∈allow(B)} LOWER_a in the rank mode (every q has an allowed lowering action),
//!   ∃a ∈ allow(B): B ⊆ LOWER_a in the greedy mode, allow(B) ≠ ∅ in the fixed mode;
//!   O(deg(q₁) · words) instead of O(|B| · |Σ₁| / 64);
//! - in the paper's mode, the conflict relation (q and q' conflict iff WS(q) ∉ allow(q') or
//!   WS(q') ∉ allow(q)) by *types*: states with the same WS action and the same allow(q) are
//!   interchangeable, so the split score (conflicting pairs separated) is
//!   Σ_{t,u conflicting} |B₁ ∩ T_t| · |B₂ ∩ T_u| and the greedy clique of the lower bound runs
//!   over the types in the order of their first state in B. With many types (more than
//!   √(|B| · words)) the pairwise rows per state are used instead, as before;
//! - the sensors' truth and enabled masks, found through the transposed sensor index
//!   ([`super::index`]) when the game has one.
//!
//! Building these reads each state's rows once, in loops of independent reads (a belief's
//! states are spread over tables of millions of rows, so the reads overlap only when nothing
//! waits on them); the action masks are gathered a word at a time, and the types are found by
//! refining the belief with the ALLOW masks, then the WS masks, without hashing a state.
//!
//! The search does per node only what the answer needs. A node first met at the frontier of a
//! deepening pass (limit 0: most nodes) is tested for Reach and for having a split at all,
//! which decides "unsolvable" against "at least 1"; its lower bound and its plan (the scores,
//! order and duplicates of its splits) are made only if a deeper pass reaches it. Both are
//! functions of the node alone, so making them later changes nothing that is visited.
//!
//! The results (depths, sensors, the nodes visited, hence the budget's verdicts) are those of
//! the direct definitions: the same nodes are visited in the same order.

use super::index::{enable_key, truth_key, SensorIndex};
use super::mask::{and_count_in, Mask};
use super::{Entry, SensingAnswer};
use crate::game::Game;
use crate::progress::{ProgressMode, ProgressTables};
use rustc_hash::FxHashMap;
use std::rc::Rc;

/// Per action, masks over the positions of the queried belief (actions compacted to those
/// allowed at some position).
struct Actions<M> {
    allow: Vec<M>,
    ws: Vec<M>,
    lower: Vec<M>,
    /// allow(q) of each position, `tw` words each.
    rows: Vec<u64>,
    tw: usize,
    /// The compact id of each action allowed somewhere.
    compact: Vec<u32>,
}

impl<M> Actions<M> {
    /// The allowed actions (compact ids, by increasing action) of position k.
    #[inline]
    fn of(&self, k: usize) -> impl Iterator<Item = u32> + '_ {
        self.rows[k * self.tw..(k + 1) * self.tw]
            .iter()
            .enumerate()
            .flat_map(|(w, &row)| bits(row).map(move |b| w * 64 + b))
            .map(|a| self.compact[a])
    }
}

/// The set bits of a word, in increasing order.
#[inline]
fn bits(mut w: u64) -> impl Iterator<Item = usize> {
    std::iter::from_fn(move || {
        (w != 0).then(|| {
            let b = w.trailing_zeros() as usize;
            w &= w - 1;
            b
        })
    })
}

/// The paper's conflict relation over the positions (see the module docs).
enum Conflicts<M> {
    /// Not the paper's mode.
    Unused,
    /// Positions grouped into conflict classes: states with the same WS action and allow(q)
    /// are interchangeable, and so are types whose conflicts are the same. Per word k of the
    /// positions, the classes present there with their bits: `entries[off[k]..off[k+1]]`;
    /// the classes that class t conflicts with, as a bitmask of `rw` words:
    /// `rows[t * rw..(t + 1) * rw]`.
    Types {
        classes: usize,
        off: Vec<u32>,
        entries: Vec<(u32, u64)>,
        rows: Vec<u64>,
        rw: usize,
    },
    /// Per position, the positions it conflicts with.
    Rows(Vec<M>),
}

/// How a node branches, kept while its depth is not known (iterative deepening visits it
/// again with a larger limit).
struct Plan {
    /// Its distinct splits, most promising first, as positions in `Search::sensors`.
    splits: Box<[u32]>,
    /// The sensors (positions in `Search::sensors`) whose truth cuts the node: no other
    /// sensor cuts a sub-belief of it.
    cands: Rc<[u32]>,
}

/// A memoised node: its entry and, while it is a lower bound, its plan.
type Node = (Entry, Option<Rc<Plan>>);

/// One query's search state over masks of the queried belief.
pub(crate) struct Search<'a, M: Mask> {
    mode: ProgressMode,
    states: &'a [u32],
    /// Usable sensors: (index, truth mask, enabled mask or `None` on the whole belief),
    /// distinct cuts of the root, in index order.
    sensors: Vec<(u32, M, Option<M>)>,
    acts: Actions<M>,
    conflicts: Conflicts<M>,
    /// Positions that keep f_P undefined on every belief holding them: outside Win₁, and in
    /// the paper's mode also without a WS action.
    unreach: M,
    /// Positions outside Win₁ or without a WS action (every mode): beliefs holding one are
    /// unsolvable.
    bad: M,
    memo: FxHashMap<M, Node>,
    visited: u64,
    budget: u64,
    /// allow(B) of the node being tested (compact action ids).
    scratch: Vec<u32>,
}

#[derive(Clone, Copy)]
enum Found {
    Solved(u32),
    Fail { cutoff: bool },
}

/// What the memo knows about a node at a depth limit.
enum Known {
    /// Enough to answer at this limit.
    Settled(Found),
    /// A lower bound within the limit ([`PENDING`]: not computed yet), and the node's plan
    /// if made.
    Bound(u32, Option<Rc<Plan>>),
    /// Nothing: the node was never visited.
    New,
}

/// The bound of a node met at a pass's frontier (limit 0) and not expanded: it is in no
/// Reach, so its depth is at least 1, and [`Search::lower_bound`] is computed only if a
/// deeper pass reaches it.
const PENDING: u32 = 0;

struct OverBudget;

impl<'a, M: Mask> Search<'a, M> {
    pub(crate) fn new(
        game: &Game,
        tables: &ProgressTables,
        index: Option<&SensorIndex>,
        mode: ProgressMode,
        states: &'a [u32],
        budget: u64,
    ) -> Self {
        let n = states.len();
        let words = n.div_ceil(64);
        let mut bad = M::empty(words);
        let mut notwin = M::empty(words);
        // WS(q) of each position (u32::MAX where undefined).
        let mut ws = Vec::with_capacity(n);
        // A state outside Win₁ stays in some part of any split, and no part holding it is in
        // Reach (in every mode): such beliefs are unsolvable at once.
        for (i, &q) in states.iter().enumerate() {
            let a = tables.ws(q);
            ws.push(a.unwrap_or(u32::MAX));
            if !tables.is_winning(q) {
                notwin.set(i);
            }
            if !tables.is_winning(q) || a.is_none() {
                bad.set(i);
            }
        }
        let with_lower = matches!(mode, ProgressMode::Rank | ProgressMode::Greedy);
        let acts = actions(tables, states, &ws, words, with_lower);
        let conflicts = if mode == ProgressMode::Paper {
            conflicts(tables, states, &acts, &ws, &bad, words)
        } else {
            Conflicts::Unused
        };
        let sensors = sensors(game, index, states, words);
        Search {
            mode,
            states,
            sensors,
            acts,
            conflicts,
            unreach: if mode == ProgressMode::Paper {
                bad.clone()
            } else {
                notwin
            },
            bad,
            memo: FxHashMap::default(),
            visited: 0,
            budget,
            scratch: Vec::new(),
        }
    }

    /// Is f_P defined on `b`? (See the module docs for the tests per mode.)
    fn is_reach(&mut self, b: &M) -> bool {
        let (lo, hi) = b.range();
        let bw = &b.words()[lo..hi];
        if bw.is_empty() || intersects_in(bw, &self.unreach.words()[lo..hi]) {
            return false;
        }
        let acts = &self.acts;
        let allowed = &mut self.scratch;
        allowed.clear();
        allowed.extend(
            acts.of(b.first())
                .filter(|&a| subset_in(bw, &acts.allow[a as usize].words()[lo..hi])),
        );
        match self.mode {
            ProgressMode::Paper => is_covered(bw, lo, &acts.ws, allowed),
            ProgressMode::Rank => is_covered(bw, lo, &acts.lower, allowed),
            ProgressMode::Greedy => allowed
                .iter()
                .any(|&a| subset_in(bw, &acts.lower[a as usize].words()[lo..hi])),
            ProgressMode::Fixed => !allowed.is_empty(),
        }
    }

    /// Does some sensor of `cands` split `b` (cut it into two non-empty parts while enabled on
    /// all of it)? Exactly when [`Search::plan`] finds a split, without scoring or ordering.
    fn can_split(&self, b: &M, cands: &[u32]) -> bool {
        let (lo, hi) = b.range();
        let bw = &b.words()[lo..hi];
        let nb = b.count();
        cands.iter().any(|&s| {
            let (_, t, en) = &self.sensors[s as usize];
            let c = and_count_in(bw, &t.words()[lo..hi]);
            c != 0
                && c != nb
                && en
                    .as_ref()
                    .is_none_or(|en| subset_in(bw, &en.words()[lo..hi]))
        })
    }

    /// The distinct splits of `b`, most promising first: in the paper's mode by the number of
    /// conflicting pairs they separate, otherwise by balance; then by sensor index. Only the
    /// sensors of `cands` (a superset of those whose truth cuts `b`) are looked at, and no
    /// split is built: a node builds the parts of a split when its search reaches it.
    fn plan(&self, b: &M, cands: &Rc<[u32]>) -> Plan {
        let (lo, hi) = b.range();
        let bw = &b.words()[lo..hi];
        let nb = b.count();
        let first = b.first();
        // The candidates that still cut b, copied only once one is dropped.
        let mut narrowed: Option<Vec<u32>> = None;
        // (score, position in self.sensors)
        let mut found: Vec<(u64, u32)> = Vec::new();
        // Per class: the states of b in it, then the states of b it conflicts with.
        let mut across: Vec<u64> = Vec::new();
        if let Conflicts::Types {
            classes,
            off,
            entries,
            rows,
            rw,
        } = &self.conflicts
        {
            let mut b_counts = vec![0; *classes];
            count_classes(off, entries, lo, bw, |k| bw[k], &mut b_counts);
            across = (0..*classes)
                .map(|t| sum_over(&rows[t * rw..(t + 1) * rw], &b_counts))
                .collect();
        }
        let mut t_counts = vec![0u64; across.len()];
        for (x, &s) in cands.iter().enumerate() {
            let (_, t, en) = &self.sensors[s as usize];
            let tw = &t.words()[lo..hi];
            let c = match &self.conflicts {
                // The classes hold every position of b (b has no bad position here).
                Conflicts::Types { off, entries, .. } => {
                    t_counts.iter_mut().for_each(|x| *x = 0);
                    count_classes(off, entries, lo, bw, |k| bw[k] & tw[k], &mut t_counts);
                    t_counts.iter().sum::<u64>() as usize
                }
                _ => and_count_in(bw, tw),
            };
            if c == 0 || c == nb {
                // Its truth cuts no sub-belief of b.
                narrowed.get_or_insert_with(|| cands[..x].to_vec());
                continue;
            }
            if let Some(v) = &mut narrowed {
                v.push(s);
            }
            if en
                .as_ref()
                .is_some_and(|en| !subset_in(bw, &en.words()[lo..hi]))
            {
                continue;
            }
            let score = match &self.conflicts {
                Conflicts::Unused => c.min(nb - c) as u64,
                Conflicts::Types { rows, rw, .. } => {
                    separated_by_types(rows, *rw, &across, &t_counts)
                }
                Conflicts::Rows(rows) => {
                    let (tt, ff) = (b.and(t), b.andnot(t));
                    let mut sep = 0u64;
                    tt.for_each(|k| {
                        sep += rows[k].and_count(&ff) as u64;
                        true
                    });
                    sep
                }
            };
            found.push((score, s));
        }
        // Positions in self.sensors follow the sensor index. Packed into one word (score
        // descending, then position) when the scores fit, which sorts faster.
        if found.iter().all(|&(score, _)| score <= u32::MAX as u64) {
            let mut packed: Vec<u64> = found
                .iter()
                .map(|&(score, s)| ((u32::MAX as u64 - score) << 32) | s as u64)
                .collect();
            packed.sort_unstable();
            for (f, p) in found.iter_mut().zip(packed) {
                *f = (u32::MAX as u64 - (p >> 32), p as u32);
            }
        } else {
            found.sort_unstable_by(|x, y| y.0.cmp(&x.0).then(x.1.cmp(&y.1)));
        }
        // Splits that cut b alike are one branch (the first in sensor order is kept); they
        // have the same score, so only splits of equal score are compared. The part holding
        // b's first position names a split.
        let key = |s: u32| {
            let t = &self.sensors[s as usize].1;
            (&t.words()[lo..hi], t.contains(first))
        };
        let mut splits: Vec<u32> = Vec::with_capacity(found.len());
        let mut hashes: Vec<u64> = Vec::new();
        for group in found.chunk_by(|x, y| x.0 == y.0) {
            let start = splits.len();
            // Long groups compare hashes first.
            let hashed = group.len() > 8;
            hashes.clear();
            for &(_, s) in group {
                let (t, kt) = key(s);
                let h = if hashed { key_hash(bw, t, kt) } else { 0 };
                let dup = splits[start..].iter().enumerate().any(|(x, &s2)| {
                    let (t2, kt2) = key(s2);
                    (!hashed || hashes[x] == h) && same_key(bw, t, kt, t2, kt2)
                });
                if !dup {
                    splits.push(s);
                    if hashed {
                        hashes.push(h);
                    }
                }
            }
        }
        let cands = narrowed.map_or_else(|| cands.clone(), Rc::from);
        Plan {
            splits: splits.into_boxed_slice(),
            cands,
        }
    }

    /// A lower bound on depth(b) for a belief outside Reach: in the paper's mode, d sensing
    /// actions leave at most 2^d parts, each free of conflicts, so a clique of c pairwise
    /// conflicting states needs d ≥ ⌈log₂ c⌉ (the clique is found greedily, in position
    /// order).
    fn lower_bound(&self, b: &M) -> u32 {
        let c = match &self.conflicts {
            Conflicts::Unused => return 1,
            Conflicts::Types {
                classes,
                off,
                entries,
                rows,
                rw,
            } => {
                // States of one class do not conflict (no class conflicts with itself here),
                // and two classes conflict alike, so the greedy clique over positions takes at
                // most the first state of each class, and takes it iff its class conflicts with
                // the classes taken before.
                let (lo, hi) = b.range();
                let mut firsts: Vec<(usize, usize)> = Vec::with_capacity(*classes);
                let mut seen = vec![false; *classes];
                for k in lo..hi {
                    let w = b.words()[k];
                    for &(u, m) in &entries[off[k] as usize..off[k + 1] as usize] {
                        if w & m != 0 && !seen[u as usize] {
                            seen[u as usize] = true;
                            firsts.push((k * 64 + (w & m).trailing_zeros() as usize, u as usize));
                        }
                    }
                }
                firsts.sort_unstable();
                let mut clique = vec![0u64; *rw];
                let mut size = 0;
                for (_, t) in firsts {
                    let row = &rows[t * rw..(t + 1) * rw];
                    if clique.iter().zip(row).all(|(c, r)| c & !r == 0) {
                        clique[t / 64] |= 1 << (t % 64);
                        size += 1;
                    }
                }
                size
            }
            Conflicts::Rows(rows) => {
                let mut clique: Vec<usize> = Vec::new();
                b.for_each(|i| {
                    if clique.iter().all(|&j| rows[i].contains(j)) {
                        clique.push(i);
                    }
                    true
                });
                clique.len()
            }
        };
        let c = c.max(2) as u32;
        32 - (c - 1).leading_zeros()
    }

    /// What the memo knows about the node with these words, at `limit`.
    fn lookup(&self, words: &[u64], limit: u32) -> Known {
        match self.memo.get(words) {
            None => Known::New,
            Some(&(Entry::Solved { depth, .. }, _)) => Known::Settled(if depth <= limit {
                Found::Solved(depth)
            } else {
                Found::Fail { cutoff: true }
            }),
            Some((Entry::Unsolvable, _)) => Known::Settled(Found::Fail { cutoff: false }),
            // A pending bound is at least 1 (the node is not in Reach).
            Some(&(Entry::AtLeast(k), _)) if limit < k.max(1) => {
                Known::Settled(Found::Fail { cutoff: true })
            }
            Some((Entry::AtLeast(k), plan)) => Known::Bound(*k, plan.clone()),
        }
    }

    /// Sets the memo's node for `b`.
    fn remember(&mut self, b: &M, node: Node) {
        match self.memo.get_mut(b.words()) {
            Some(v) => *v = node,
            None => {
                self.memo.insert(b.clone(), node);
            }
        }
    }

    /// Solve the part of `b` that sensor position `s` answers `value` on, within `limit`; the
    /// part's words are computed into `buf` and allocated as a mask only if the memo does not
    /// settle it.
    fn solve_part(
        &mut self,
        b: &M,
        s: u32,
        value: bool,
        limit: u32,
        cands: &Rc<[u32]>,
        buf: &mut Vec<u64>,
    ) -> std::result::Result<Found, OverBudget> {
        buf.clear();
        let t = self.sensors[s as usize].1.words();
        if value {
            buf.extend(b.words().iter().zip(t).map(|(x, y)| x & y));
        } else {
            buf.extend(b.words().iter().zip(t).map(|(x, y)| x & !y));
        }
        match self.lookup(buf, limit) {
            Known::Settled(found) => Ok(found),
            known => self.solve(M::from_words(buf), limit, cands, known),
        }
    }

    /// Solve `b` within `limit`, the memo knowing `known` of it (not settled).
    fn solve(
        &mut self,
        b: M,
        limit: u32,
        cands: &Rc<[u32]>,
        known: Known,
    ) -> std::result::Result<Found, OverBudget> {
        let (lb, plan) = match known {
            Known::Settled(found) => return Ok(found),
            // Met before at a pass's frontier: the bound is computed now.
            Known::Bound(PENDING, _) => {
                let lb = self.lower_bound(&b);
                if limit < lb {
                    self.remember(&b, (Entry::AtLeast(lb), None));
                    return Ok(Found::Fail { cutoff: true });
                }
                (lb, None)
            }
            Known::Bound(k, plan) => (k, plan),
            Known::New => {
                self.visited += 1;
                if self.visited > self.budget {
                    return Err(OverBudget);
                }
                if self.is_reach(&b) {
                    let solved = Entry::Solved {
                        depth: 0,
                        sensor: None,
                    };
                    self.memo.insert(b, (solved, None));
                    return Ok(Found::Solved(0));
                }
                if b.intersects(&self.bad) || !self.can_split(&b, cands) {
                    self.memo.insert(b, (Entry::Unsolvable, None));
                    return Ok(Found::Fail { cutoff: false });
                }
                // Most nodes are first met at the frontier of a deepening pass (limit 0) and
                // never expanded: their bound (at least 1) and their plan are made when a
                // deeper pass reaches them.
                if limit == 0 {
                    self.memo.insert(b, (Entry::AtLeast(PENDING), None));
                    return Ok(Found::Fail { cutoff: true });
                }
                let lb = self.lower_bound(&b);
                if limit < lb {
                    self.memo.insert(b, (Entry::AtLeast(lb), None));
                    return Ok(Found::Fail { cutoff: true });
                }
                (lb, None)
            }
        };
        let plan = plan.unwrap_or_else(|| Rc::new(self.plan(&b, cands)));
        if plan.splits.is_empty() {
            self.remember(&b, (Entry::Unsolvable, None));
            return Ok(Found::Fail { cutoff: false });
        }
        let mut buf = Vec::with_capacity(b.words().len());
        let mut d = lb;
        while d <= limit {
            let mut any_cutoff = false;
            for &s in plan.splits.iter() {
                let k1 = match self.solve_part(&b, s, true, d - 1, &plan.cands, &mut buf)? {
                    Found::Solved(k) => k,
                    Found::Fail { cutoff } => {
                        any_cutoff |= cutoff;
                        continue;
                    }
                };
                match self.solve_part(&b, s, false, d - 1, &plan.cands, &mut buf)? {
                    Found::Solved(k2) => {
                        let depth = 1 + k1.max(k2);
                        let solved = Entry::Solved {
                            depth,
                            sensor: Some(self.sensors[s as usize].0),
                        };
                        self.remember(&b, (solved, None));
                        return Ok(Found::Solved(depth));
                    }
                    Found::Fail { cutoff } => any_cutoff |= cutoff,
                }
            }
            if !any_cutoff {
                self.remember(&b, (Entry::Unsolvable, None));
                return Ok(Found::Fail { cutoff: false });
            }
            d += 1;
            self.remember(&b, (Entry::AtLeast(d), Some(plan.clone())));
        }
        Ok(Found::Fail { cutoff: true })
    }

    /// Run the root query, then copy the optimal strategy tree into `out` (global ids).
    pub(crate) fn run(&mut self, out: &mut FxHashMap<Box<[u32]>, Entry>) -> (SensingAnswer, u64) {
        let n = self.states.len();
        let root = full::<M>(n);
        let all: Rc<[u32]> = (0..self.sensors.len() as u32).collect();
        let mut limit = 1u32;
        let ans = loop {
            let known = self.lookup(root.words(), limit);
            match self.solve(root.clone(), limit, &all, known) {
                Err(OverBudget) => {
                    break SensingAnswer::OverBudget {
                        nodes: self.visited,
                    }
                }
                Ok(Found::Solved(0)) => break SensingAnswer::Reach,
                Ok(Found::Solved(d)) => match self.memo.get(root.words()) {
                    Some(&(
                        Entry::Solved {
                            sensor: Some(sensor),
                            ..
                        },
                        _,
                    )) => break SensingAnswer::Sense { sensor, depth: d },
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
        let Some(&(Entry::Solved { depth, sensor }, _)) = self.memo.get(b.words()) else {
            return;
        };
        let mut ids = Vec::with_capacity(b.count());
        b.for_each(|i| {
            ids.push(self.states[i]);
            true
        });
        out.insert(ids.into_boxed_slice(), Entry::Solved { depth, sensor });
        if let Some(sensor) = sensor {
            if let Some((_, t, _)) = self.sensors.iter().find(|(i, _, _)| *i == sensor) {
                let (tt, ff) = (b.and(t), b.andnot(t));
                self.export(&tt, out);
                self.export(&ff, out);
            }
        }
    }
}

/// Adds to `counts[u]`, for each class u, popcount(f(k) & class bits) over the words
/// k = lo..lo + b.len() (f takes k - lo).
#[inline]
fn count_classes(
    off: &[u32],
    entries: &[(u32, u64)],
    lo: usize,
    b: &[u64],
    f: impl Fn(usize) -> u64,
    counts: &mut [u64],
) {
    for k in 0..b.len() {
        let x = f(k);
        if x == 0 {
            continue;
        }
        let es = &entries[off[lo + k] as usize..off[lo + k + 1] as usize];
        if let [(u, _)] = es {
            // One class in the word: all its bits are that class's.
            counts[*u as usize] += x.count_ones() as u64;
        } else {
            for &(u, m) in es {
                counts[u as usize] += (x & m).count_ones() as u64;
            }
        }
    }
}

/// Conflicting pairs between the true part (`t_counts` states per class) and the false part,
/// given per class the states of the node it conflicts with (`across`):
/// Σ_t |T ∩ C_t| · (across_t − Σ_{u ~ t} |T ∩ C_u|).
fn separated_by_types(rows: &[u64], rw: usize, across: &[u64], t_counts: &[u64]) -> u64 {
    let mut sep = 0u64;
    for (t, &ct) in t_counts.iter().enumerate() {
        if ct != 0 {
            sep += ct * (across[t] - sum_over(&rows[t * rw..(t + 1) * rw], t_counts));
        }
    }
    sep
}

/// Σ counts[u] over the bits u of `set`.
#[inline]
fn sum_over(set: &[u64], counts: &[u64]) -> u64 {
    let mut sum = 0;
    for (w, &bits) in set.iter().enumerate() {
        let mut bits = bits;
        while bits != 0 {
            sum += counts[w * 64 + bits.trailing_zeros() as usize];
            bits &= bits - 1;
        }
    }
    sum
}

/// A hash of b ∩ t (`with_t`) or b \ t, word by word.
#[inline]
fn key_hash(b: &[u64], t: &[u64], with_t: bool) -> u64 {
    let mut h = 0u64;
    for (&x, &y) in b.iter().zip(t) {
        let w = if with_t { x & y } else { x & !y };
        h = (h.rotate_left(5) ^ w).wrapping_mul(0x517c_c1b7_2722_0a95);
    }
    h
}

/// Is (b ∩ t1 or b \ t1) equal to (b ∩ t2 or b \ t2)?
#[inline]
fn same_key(b: &[u64], t1: &[u64], with_t1: bool, t2: &[u64], with_t2: bool) -> bool {
    b.iter().zip(t1.iter().zip(t2)).all(|(&w, (&x, &y))| {
        let x = if with_t1 { x } else { !x };
        let y = if with_t2 { y } else { !y };
        w & x == w & y
    })
}

/// a ∩ b ≠ ∅, over equal word slices.
#[inline]
fn intersects_in(a: &[u64], b: &[u64]) -> bool {
    a.iter().zip(b).any(|(x, y)| x & y != 0)
}

/// a ⊆ b, over equal word slices.
#[inline]
fn subset_in(a: &[u64], b: &[u64]) -> bool {
    a.iter().zip(b).all(|(x, y)| x & !y == 0)
}

/// b ⊆ ∪_{a ∈ which} parts[a], word by word (`b` holds the words from `lo` on).
#[inline]
fn is_covered<M: Mask>(b: &[u64], lo: usize, parts: &[M], which: &[u32]) -> bool {
    b.iter().enumerate().all(|(k, &w)| {
        w == 0 || {
            let mut union = 0u64;
            for &a in which {
                union |= parts[a as usize].words()[lo + k];
            }
            w & !union == 0
        }
    })
}

/// The per-action masks over the positions of `states` (whose WS actions are `ws`, u32::MAX
/// where undefined); the LOWER masks only `with_lower` (the paper's and the fixed mode do not
/// read them), otherwise they stay empty. A mask word is gathered from the rows of its 64
/// positions, one action at a time: O(|actions allowed somewhere| · |states|) steps without a
/// branch, where setting bits per (state, action) mispredicts at every state.
fn actions<M: Mask>(
    tables: &ProgressTables,
    states: &[u32],
    ws: &[u32],
    words: usize,
    with_lower: bool,
) -> Actions<M> {
    // The rows first, in a loop of independent reads: the tables are large and a belief's
    // states are spread over them, so the reads overlap only when nothing else waits on them.
    let tw = tables.words();
    let mut rows = Vec::with_capacity(states.len() * tw);
    for &q in states {
        rows.extend_from_slice(tables.allow_row(q));
    }
    let mut lower_rows = Vec::new();
    if with_lower {
        lower_rows.reserve(states.len() * tw);
        for &q in states {
            lower_rows.extend_from_slice(tables.lower_row(q));
        }
    }
    let mut any = vec![0u64; tw];
    for row in rows.chunks_exact(tw) {
        any.iter_mut().zip(row).for_each(|(x, &r)| *x |= r);
    }
    let mut compact = vec![u32::MAX; tw * 64];
    let mut ids = Vec::new();
    for (w, &x) in any.iter().enumerate() {
        for b in bits(x) {
            compact[w * 64 + b] = ids.len() as u32;
            ids.push((w * 64 + b) as u32);
        }
    }
    let n = states.len();
    let bit =
        |rows: &[u64], k: usize, a: u32| (rows[k * tw + a as usize / 64] >> (a % 64)) & 1 == 1;
    let mut acts = Actions {
        allow: Vec::with_capacity(ids.len()),
        ws: Vec::with_capacity(ids.len()),
        lower: Vec::with_capacity(ids.len()),
        rows: Vec::new(),
        tw,
        compact,
    };
    for &a in &ids {
        acts.allow.push(gather(n, words, |k| bit(&rows, k, a)));
        // A WS action allowed at no position is allowed on no belief: it needs no mask, and a
        // position without one is covered by no union of WS masks.
        acts.ws.push(gather(n, words, |k| ws[k] == a));
        acts.lower.push(if with_lower {
            gather(n, words, |k| bit(&lower_rows, k, a))
        } else {
            M::empty(words)
        });
    }
    acts.rows = rows;
    acts
}

/// The mask of the positions k < n where `f(k)`, a word at a time.
#[inline]
fn gather<M: Mask>(n: usize, words: usize, f: impl Fn(usize) -> bool) -> M {
    let mut m = M::empty(words);
    for (x, start) in m.words_mut().iter_mut().zip((0..n).step_by(64)) {
        let end = (start + 64).min(n);
        *x = (start..end).fold(0u64, |acc, k| acc | (f(k) as u64) << (k - start));
    }
    m
}

/// The paper's conflict relation over the positions outside `bad` (see the module docs),
/// given the belief's per-action masks and WS actions.
fn conflicts<M: Mask>(
    tables: &ProgressTables,
    states: &[u32],
    acts: &Actions<M>,
    ws: &[u32],
    bad: &M,
    words: usize,
) -> Conflicts<M> {
    let n = states.len();
    let allows = |q: u32, a: u32| (tables.allow_row(q)[a as usize / 64] >> (a % 64)) & 1 == 1;
    // Tiny beliefs keep the per-state rows: building the classes costs more than it saves.
    let max_types = if n <= 32 {
        0
    } else {
        ((n * words) as f64).sqrt() as usize + 1
    };
    if let Some(masks) = types(acts, &full::<M>(n).andnot(bad), max_types) {
        let ty = masks.len();
        // Any state of a type stands for it: (WS(q), allow(q)) of its first position.
        let tw = acts.tw;
        let reps: Vec<(u32, &[u64])> = masks
            .iter()
            .map(|m| {
                let k = m.first();
                (ws[k], &acts.rows[k * tw..(k + 1) * tw])
            })
            .collect();
        let has = |row: &[u64], a: u32| (row[a as usize / 64] >> (a % 64)) & 1 == 1;
        let mut conflict = vec![false; ty * ty];
        for (t, &(wt, rt)) in reps.iter().enumerate() {
            for (u, &(wu, ru)) in reps.iter().enumerate() {
                conflict[t * ty + u] = !has(ru, wt) || !has(rt, wu);
            }
        }
        // The clique bound by types assumes that no type conflicts with itself (WS(q) is
        // allowed at q, as in every solution the solver returns); otherwise use the rows.
        if (0..ty).all(|t| !conflict[t * ty + t]) {
            return classes(&masks, &conflict, words);
        }
    }
    let mut rows = vec![M::empty(words); n];
    for (i, &q) in states.iter().enumerate() {
        let Some(a) = tables.ws(q) else {
            continue;
        };
        for (j, &q2) in states.iter().enumerate() {
            if !allows(q2, a) {
                rows[i].set(j);
                rows[j].set(i);
            }
        }
    }
    Conflicts::Rows(rows)
}

/// The types of the positions of `good` (the same allow(q) and the same WS(q)) as masks, by
/// refining `good` with each action's ALLOW mask and then by WS action: O(types · words) per
/// action instead of hashing every state's row; `None` past `max_types` types, or when the
/// WS action of a state is allowed nowhere on the belief.
fn types<M: Mask>(acts: &Actions<M>, good: &M, max_types: usize) -> Option<Vec<M>> {
    let mut parts: Vec<M> = Vec::new();
    if !good.is_empty() {
        parts.push(good.clone());
    }
    let split = |parts: Vec<M>, by: &M| -> Vec<M> {
        let mut next = Vec::with_capacity(parts.len() * 2);
        for p in parts {
            let (i, o) = (p.and(by), p.andnot(by));
            next.extend([i, o].into_iter().filter(|m| !m.is_empty()));
        }
        next
    };
    for allow in &acts.allow {
        parts = split(parts, allow);
        if parts.len() > max_types {
            return None;
        }
    }
    // Within a part all states allow the same actions; split it by WS action. A state whose
    // WS action is allowed nowhere on the belief (not at the state itself either: its type
    // would conflict with itself) is in no WS mask, and the caller uses the rows then.
    let mut types = Vec::new();
    for p in parts {
        let mut rest = p.clone();
        for w in &acts.ws {
            let t = p.and(w);
            if !t.is_empty() {
                rest = rest.andnot(&t);
                types.push(t);
            }
        }
        if !rest.is_empty() || types.len() > max_types {
            return None;
        }
    }
    Some(types)
}

/// Types merged into conflict classes (types with the same conflict row), as per-word
/// entries.
fn classes<M: Mask>(masks: &[M], conflict: &[bool], words: usize) -> Conflicts<M> {
    let ty = masks.len();
    // A mask's own length (a small mask has two words whatever the belief's size).
    let words = M::empty(words).words().len();
    let mut class_of: FxHashMap<&[bool], usize> = FxHashMap::default();
    let mut rep: Vec<usize> = Vec::new();
    let of: Vec<usize> = (0..ty)
        .map(|t| {
            *class_of
                .entry(&conflict[t * ty..(t + 1) * ty])
                .or_insert_with(|| {
                    rep.push(t);
                    rep.len() - 1
                })
        })
        .collect();
    let classes = rep.len();
    let mut merged = vec![0u64; classes * words];
    for (t, m) in masks.iter().enumerate() {
        for (k, &w) in m.words().iter().enumerate() {
            merged[of[t] * words + k] |= w;
        }
    }
    let mut off = Vec::with_capacity(words + 1);
    let mut entries = Vec::new();
    off.push(0);
    for k in 0..words {
        for u in 0..classes {
            let w = merged[u * words + k];
            if w != 0 {
                entries.push((u as u32, w));
            }
        }
        off.push(entries.len() as u32);
    }
    let rw = classes.div_ceil(64);
    let mut rows = vec![0u64; classes * rw];
    for t in 0..classes {
        for u in 0..classes {
            if conflict[rep[t] * ty + rep[u]] {
                rows[t * rw + u / 64] |= 1 << (u % 64);
            }
        }
    }
    Conflicts::Types {
        classes,
        off,
        entries,
        rows,
        rw,
    }
}

/// The usable sensors of the query: (index, truth mask, enabled mask or `None` when enabled
/// on the whole belief) of each sensor that cuts some sub-belief it is enabled on, the first
/// (by index) of those that cut the root alike.
fn sensors<M: Mask>(
    game: &Game,
    index: Option<&SensorIndex>,
    states: &[u32],
    words: usize,
) -> Vec<(u32, M, Option<M>)> {
    let s = &game.sensors;
    let n = states.len();
    let root = full::<M>(n);
    // The truth masks of the sensors holding somewhere on the belief, in index order; the
    // others cut nothing.
    let truth: Vec<(u32, M)> = match index.filter(|ix| ix.is_for(s)) {
        Some(ix) => {
            // The keys first, in a loop of independent reads (see `actions`).
            let keys: Vec<usize> = states.iter().map(|&q| truth_key(s, q)).collect();
            ix.truth_masks(&keys, words)
        }
        None => (0..s.len())
            .filter_map(|i| {
                let mut t = M::empty(words);
                for (k, &q) in states.iter().enumerate() {
                    if s.is_true(i, q) {
                        t.set(k);
                    }
                }
                (!t.is_empty()).then_some((i as u32, t))
            })
            .collect(),
    };
    let ekeys: Vec<usize> = if s.sensors.iter().any(|x| x.enabled.is_some()) {
        states.iter().map(|&q| enable_key(s, q)).collect()
    } else {
        Vec::new()
    };
    // Sensors enabled alike that cut alike (or into complementary parts) are one: the first
    // by index is kept. A cut is named by its part holding the first enabled position.
    // Per hash, the last sensor kept with it; per sensor kept, the one before with its hash.
    let mut kept: FxHashMap<u64, u32> = FxHashMap::default();
    let mut before: Vec<u32> = Vec::new();
    let mut out: Vec<(u32, M, Option<M>)> = Vec::new();
    for (i, t) in truth {
        let en = s.sensors[i as usize].enabled.as_ref().and_then(|m| {
            let mut en = M::empty(words);
            for (k, &key) in ekeys.iter().enumerate() {
                if m.contains(key) {
                    en.set(k);
                }
            }
            // Enabled on the whole belief is enabled everywhere, as far as the query goes.
            (en != root).then_some(en)
        });
        let (e, size, first) = match &en {
            Some(en) => (en, en.count(), en.first()),
            None => (&root, n, 0),
        };
        let c = t.and_count(e);
        if c == 0 || c == size {
            continue; // cuts no sub-belief it is enabled on
        }
        let key_true = t.contains(first);
        let h = key_hash(e.words(), t.words(), key_true)
            ^ en.as_ref()
                .map_or(0, |m| key_hash(m.words(), m.words(), true).rotate_left(17));
        let last = kept.get(&h).copied().unwrap_or(u32::MAX);
        let mut o = last;
        let mut dup = false;
        while o != u32::MAX && !dup {
            let (_, t2, en2) = &out[o as usize];
            dup = *en2 == en
                && same_key(
                    e.words(),
                    t.words(),
                    key_true,
                    t2.words(),
                    t2.contains(first),
                );
            o = before[o as usize];
        }
        if !dup {
            kept.insert(h, out.len() as u32);
            before.push(last);
            out.push((i, t, en));
        }
    }
    out
}

/// All positions 0..n.
fn full<M: Mask>(n: usize) -> M {
    let mut m = M::empty(n.div_ceil(64));
    for i in 0..n {
        m.set(i);
    }
    m
}

#[cfg(test)]
mod tests {
    use super::super::mask::{Inline, Wide};
    use super::*;
    use crate::game::Player;
    use crate::solve::solve_buchi;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    type Outcome = (SensingAnswer, u64, Vec<(Box<[u32]>, Entry)>);

    /// One query's answer, nodes visited and exported strategy tree, on masks `M`.
    fn query<M: Mask>(
        game: &Game,
        tables: &ProgressTables,
        index: Option<&SensorIndex>,
        mode: ProgressMode,
        states: &[u32],
        budget: u64,
    ) -> Outcome {
        let mut out = FxHashMap::default();
        let (ans, visited) =
            Search::<M>::new(game, tables, index, mode, states, budget).run(&mut out);
        let mut tree: Vec<_> = out.into_iter().collect();
        tree.sort_unstable_by(|x, y| x.0.cmp(&y.0));
        (ans, visited, tree)
    }

    /// The search decides alike on every mask representation, with the sensor index and
    /// without it: the same answers, nodes visited (so budget verdicts) and strategy trees.
    #[test]
    fn answers_do_not_depend_on_the_masks_or_the_index() {
        let mut rng = ChaCha8Rng::seed_from_u64(17);
        let (mut sensed, mut over) = (0, 0);
        for round in 0..150 {
            let n = 10 + (round * 7) % 110;
            let g = crate::testing::random_observed_game(&mut rng, n, 0.5, 2..12, 3);
            let sol = solve_buchi(&g);
            let tables = ProgressTables::new(&sol);
            let index = SensorIndex::build(&g.sensors).expect("small");
            let sys: Vec<u32> = (0..n as u32)
                .filter(|&q| g.owner(q) == Player::System)
                .collect();
            for mode in [
                ProgressMode::Paper,
                ProgressMode::Rank,
                ProgressMode::Greedy,
                ProgressMode::Fixed,
            ] {
                for _ in 0..4 {
                    let p = rng.random_range(0.3..1.0);
                    let b: Vec<u32> = sys.iter().copied().filter(|_| rng.random_bool(p)).collect();
                    if b.is_empty() {
                        continue;
                    }
                    let budget = [3, 40, 100_000][rng.random_range(0..3)];
                    let want = query::<Wide>(&g, &tables, Some(&index), mode, &b, budget);
                    sensed += matches!(want.0, SensingAnswer::Sense { .. }) as usize;
                    over += matches!(want.0, SensingAnswer::OverBudget { .. }) as usize;
                    let others = [
                        query::<Inline<2>>(&g, &tables, Some(&index), mode, &b, budget),
                        query::<Inline<4>>(&g, &tables, Some(&index), mode, &b, budget),
                        query::<Inline<8>>(&g, &tables, None, mode, &b, budget),
                        query::<Wide>(&g, &tables, None, mode, &b, budget),
                    ];
                    for got in others {
                        assert_eq!(got, want, "{mode:?} {b:?}");
                    }
                }
            }
        }
        assert!(sensed > 100 && over > 20, "{sensed} {over}");
    }
}
