//! Almost-sure winning with randomised observation-based strategies for Büchi, after
//! Chatterjee, Doyen, Henzinger and Raskin (LMCS 2007, Section 5): on the reachable
//! knowledge sets (belief supports), with configurations (q, K), q ∈ K.
//!
//! For a set W of knowledge sets, Allow(K, W) holds the moves of a system set K all of whose
//! outcomes are in W. The fixpoint starts from every reachable set without a doomed state
//! and repeats:
//! 1. safety: drop a system set with Allow(K, W) = ∅ and an environment or random set with
//!    an outcome outside W, until none is dropped;
//! 2. positive attractor on configurations: X₀ = {(q, K) | q ∈ F, or q an environment state
//!    without moves}; a system configuration joins when some move of Allow(K, W) leads it
//!    into X, an environment configuration when all its successors are in X, a random one
//!    (POMDP semantics: nature takes each successor with positive probability) when some
//!    successor is in X;
//! 3. drop every K with a configuration outside X; stop when none is dropped.
//!
//! At the fixpoint, playing uniformly over Allow(K, W) keeps the play in W and reaches F
//! with probability at least p > 0 within |X| steps from every configuration, so F is
//! visited infinitely often almost surely. Conversely the knowledge sets reached with
//! positive probability under any almost-sure winning strategy form a post-fixpoint, so the
//! greatest fixpoint is exact (docs/exact.md; with random states every configuration (q, K)
//! of such a set is still reached with positive probability, nature's moves having positive
//! probabilities, and outside the positive attractor the environment keeps the play outside
//! it surely, nature having no successor in it). F need not be observable: X₀ reads the true
//! state q of a configuration, not K, so no breakpoint is needed. Exponential in the worst case (the reachable
//! knowledge sets); each round is linear in the configuration graph (worklists with counters).
//!
//! Two reductions keep the explored part small; neither changes the fixpoint.
//! - A knowledge set holding a state outside the complete-information almost-sure region
//!   is lost (that state has positive probability, and even knowing it the system cannot win
//!   from it almost surely). It is dead from the start and not expanded, and a move with such
//!   an outcome is never allowed, so its other outcomes are not explored either.
//! - A random knowledge set reached by a system move (an action whose outcome nature
//!   resolves, as in a POMDP's probabilistic choices) is *inlined* into that move instead of
//!   being a set of its own: the move's outcomes are nature's outcomes, and the successors of
//!   a configuration (q, K) are those of the random state T(q, a). Such a set K_a was alive
//!   iff all its outcomes were and each of its configurations was in the attractor, i.e. had
//!   a successor in it: so the move is allowed iff its outcomes are alive and every inlined
//!   configuration reaches the attractor in one step of nature, which step 3 checks; and a
//!   system configuration joining through K_a's configuration joins when that one has a
//!   successor in X, the random rule. Only the (often far more numerous) random sets'
//!   configurations disappear.

use super::knowledge::{KnowledgeGame, Move};
use super::Budget;
use crate::game::Player;
use crate::stateset::StateSet;
use rustc_hash::FxHashMap;

/// The solved knowledge graph: the allowed moves of every winning knowledge set.
#[derive(Debug)]
pub struct AlmostSure {
    index: FxHashMap<Box<[u32]>, u32>,
    alive: Vec<bool>,
    allowed: Vec<Vec<Move>>,
    /// The complete-information almost-sure region (a set with a state outside is lost).
    complete_info: StateSet,
    /// Knowledge sets explored (the inlined random sets are not counted).
    pub num_sets: usize,
    /// Configurations (q, K) explored.
    pub num_configurations: usize,
}

impl AlmostSure {
    /// Is K almost-sure winning (explored and in the fixpoint)? A random set inlined into a
    /// system move is not explored on its own: see [`AlmostSure::is_winning_in`].
    pub fn is_winning(&self, k: &[u32]) -> bool {
        self.index.get(k).is_some_and(|&i| self.alive[i as usize])
    }

    /// Is K almost-sure winning in the knowledge game `kg` it was solved on? A random set
    /// that was inlined into the system moves leading to it is in the fixpoint iff it holds
    /// no lost state and its outcomes are (then each of its configurations has a successor
    /// in the attractor).
    pub fn is_winning_in(&self, kg: &KnowledgeGame<'_>, k: &[u32]) -> bool {
        if let Some(&i) = self.index.get(k) {
            return self.alive[i as usize];
        }
        if k.is_empty()
            || kg.owner(k) != Player::Random
            || kg.is_doomed(k)
            || k.iter().any(|&q| !self.complete_info.contains(q as usize))
        {
            return false;
        }
        kg.outcomes(k, &[], None, false)
            .iter()
            .all(|(k2, _)| self.is_winning(k2))
    }

    /// Allow(K, W*): the moves the controller plays uniformly at K (empty if K is not
    /// winning, and at an environment set).
    pub fn allowed(&self, k: &[u32]) -> &[Move] {
        match self.index.get(k) {
            Some(&i) if self.alive[i as usize] => &self.allowed[i as usize],
            _ => &[],
        }
    }
}

/// Interned knowledge sets and their configurations (consecutive ids per set).
#[derive(Default)]
struct Sets {
    index: FxHashMap<Box<[u32]>, u32>,
    sets: Vec<Vec<u32>>,
    /// The first configuration of every set.
    offset: Vec<u32>,
    total: u32,
}

impl Sets {
    fn intern(&mut self, k: Vec<u32>) -> u32 {
        if let Some(&id) = self.index.get(k.as_slice()) {
            return id;
        }
        let id = self.sets.len() as u32;
        self.index.insert(k.clone().into_boxed_slice(), id);
        self.offset.push(self.total);
        self.total += k.len() as u32;
        self.sets.push(k);
        id
    }

    /// [`Sets::intern`] of a slice (copied only when new).
    fn intern_slice(&mut self, k: &[u32]) -> u32 {
        match self.index.get(k) {
            Some(&id) => id,
            None => self.intern(k.to_vec()),
        }
    }

    /// The configuration (t, K) for the outcome set among `ids` that holds `t`.
    fn find(&self, ids: &[u32], t: u32) -> Option<u32> {
        ids.iter().find_map(|&id| {
            self.sets[id as usize]
                .binary_search(&t)
                .ok()
                .map(|p| self.offset[id as usize] + p as u32)
        })
    }
}

/// The explored moves, flat: move m belongs to set `set[m]`; its outcomes are
/// `outs[out_start[m]..out_start[m + 1]]`; its slots (one per position of the set's K) are
/// `slot_start[m]..slot_start[m + 1]`, slot i having the successor configurations
/// `succ[succ_start[i]..succ_start[i + 1]]` and being inlined (through nature) or not.
#[derive(Default)]
struct Moves {
    set: Vec<u32>,
    mv: Vec<Option<Move>>,
    out_start: Vec<u32>,
    outs: Vec<u32>,
    slot_start: Vec<u32>,
    slot_inlined: Vec<bool>,
    /// The inlined random state of the slot is accepting: its configuration is in the
    /// attractor from the start.
    slot_goal: Vec<bool>,
    succ_start: Vec<u32>,
    succ: Vec<u32>,
}

impl Moves {
    fn new() -> Moves {
        Moves {
            out_start: vec![0],
            slot_start: vec![0],
            succ_start: vec![0],
            ..Moves::default()
        }
    }

    fn len(&self) -> usize {
        self.set.len()
    }
}

/// Explore and solve; None when a budget ran out.
pub fn solve(kg: KnowledgeGame<'_>, budget: &mut Budget<'_>) -> Option<AlmostSure> {
    let g = kg.game;
    let csr = &g.graph.graph;
    let complete_info = crate::solve::buchi::winning(g).win;
    let lost =
        |k: &[u32]| kg.is_doomed(k) || k.iter().any(|&q| !complete_info.contains(q as usize));
    let lost_state = |q: u32| g.is_doomed(q) || !complete_info.contains(q as usize);
    let mut sets = Sets::default();
    for (k, _) in kg.initial() {
        sets.intern(k);
    }
    let mut moves = Moves::new();
    // move_start[s]..move_start[s + 1]: the moves of set s.
    let mut move_start: Vec<u32> = vec![0];
    let mut doomed: Vec<bool> = Vec::new();
    // Scratch of an inlined move: the random states T(q, a); the (observation of T(q, a),
    // observation of the successor, successor) triples, sorted, and each one's configuration.
    let mut triples: Vec<(u32, u32, u32)> = Vec::new();
    let mut conf_of: Vec<u32> = Vec::new();
    let mut targets: Vec<u32> = Vec::new();
    let mut members: Vec<u32> = Vec::new();
    let obs = kg.obs;
    let mut next = 0usize;
    while next < sets.sets.len() {
        if !budget.tick("almost-sure winning: exploring", 1, 0) {
            return None;
        }
        let k = sets.sets[next].clone();
        let owner = kg.owner(&k);
        let mut is_doomed = lost(&k);
        if !is_doomed {
            let choices: Vec<Option<Move>> = match owner {
                Player::System => kg.moves(&k).into_iter().map(Some).collect(),
                Player::Environment | Player::Random => vec![None],
            };
            for mv in choices {
                // A physical action whose every successor is random: nature's outcomes are
                // the move's (inlined), grouped by the observation of the random state and
                // then of nature's successor, exactly the sets K_a and then its outcomes.
                if let Some(Move::Act(a)) = mv {
                    targets.clear();
                    targets.extend(k.iter().filter_map(|&q| csr.successor(q, a)));
                    if targets.len() == k.len()
                        && targets.iter().all(|&t| g.owner(t) == Player::Random)
                    {
                        if targets.iter().any(|&t| lost_state(t)) {
                            continue;
                        }
                        triples.clear();
                        for &t in &targets {
                            for e in csr.edges(t) {
                                let t2 = csr.dst(e);
                                triples.push((obs[t as usize], obs[t2 as usize], t2));
                            }
                        }
                        if triples.iter().any(|&(_, _, t2)| lost_state(t2)) {
                            continue;
                        }
                        triples.sort_unstable();
                        triples.dedup();
                        // Each run of one (o1, o2) is an outcome; the configuration of a
                        // triple is its set's first configuration plus its place in the run.
                        moves.set.push(next as u32);
                        moves.mv.push(mv);
                        conf_of.clear();
                        let mut i = 0;
                        while i < triples.len() {
                            let (o1, o2, _) = triples[i];
                            let j = i + triples[i..]
                                .iter()
                                .position(|&(x, y, _)| (x, y) != (o1, o2))
                                .unwrap_or(triples.len() - i);
                            members.clear();
                            members.extend(triples[i..j].iter().map(|&(_, _, t2)| t2));
                            let id = sets.intern_slice(&members);
                            moves.outs.push(id);
                            let base = sets.offset[id as usize];
                            conf_of.extend((0..(j - i) as u32).map(|p| base + p));
                            i = j;
                        }
                        moves.out_start.push(moves.outs.len() as u32);
                        for &t in &targets {
                            let o1 = obs[t as usize];
                            for e in csr.edges(t) {
                                let t2 = csr.dst(e);
                                let key = (o1, obs[t2 as usize], t2);
                                let at = triples.partition_point(|&x| x < key);
                                moves.succ.push(conf_of[at]);
                            }
                            moves.slot_inlined.push(true);
                            moves.slot_goal.push(g.accepting.contains(t as usize));
                            moves.succ_start.push(moves.succ.len() as u32);
                        }
                        moves.slot_start.push(moves.slot_inlined.len() as u32);
                        continue;
                    }
                }
                let outs = kg.outcomes(&k, &[], mv, false);
                if outs.iter().any(|(k2, _)| lost(k2)) {
                    if mv.is_none() {
                        // The environment (or nature, with positive probability) leads the
                        // play into a lost set.
                        is_doomed = true;
                    }
                    continue;
                }
                let ids: Vec<u32> = outs.into_iter().map(|(k2, _)| sets.intern(k2)).collect();
                moves.set.push(next as u32);
                moves.mv.push(mv);
                moves.outs.extend_from_slice(&ids);
                moves.out_start.push(moves.outs.len() as u32);
                // One slot per q ∈ K: the successor configurations of (q, K) under the move.
                for &q in &k {
                    match mv {
                        // q lies in exactly one answer's part.
                        Some(Move::Sense(_)) => moves.succ.extend(sets.find(&ids, q)),
                        Some(Move::Act(a)) => {
                            if let Some(t) = csr.successor(q, a) {
                                moves.succ.extend(sets.find(&ids, t));
                            }
                        }
                        None => {
                            for e in csr.edges(q) {
                                moves.succ.extend(sets.find(&ids, csr.dst(e)));
                            }
                        }
                    }
                    moves.slot_inlined.push(false);
                    moves.slot_goal.push(false);
                    moves.succ_start.push(moves.succ.len() as u32);
                }
                moves.slot_start.push(moves.slot_inlined.len() as u32);
            }
        }
        if is_doomed {
            // Forget the moves of a lost set (an environment set records none).
            let first = move_start[next] as usize;
            truncate(&mut moves, first);
        }
        doomed.push(is_doomed);
        move_start.push(moves.len() as u32);
        next += 1;
    }
    let Sets {
        index,
        sets,
        offset,
        total,
    } = sets;
    let n = sets.len();
    let nconf = total as usize;
    let nmoves = moves.len();
    let nslots = moves.slot_inlined.len();
    let owner: Vec<Player> = sets.iter().map(|k| kg.owner(k)).collect();
    let mut conf_set = vec![0u32; nconf];
    for (s, k) in sets.iter().enumerate() {
        for p in 0..k.len() {
            conf_set[offset[s] as usize + p] = s as u32;
        }
    }
    // The configuration and the move of every slot.
    let mut slot_conf = vec![0u32; nslots];
    let mut slot_move = vec![0u32; nslots];
    for m in 0..nmoves {
        let base = offset[moves.set[m] as usize];
        let (lo, hi) = (moves.slot_start[m], moves.slot_start[m + 1]);
        for (p, slot) in (lo..hi).enumerate() {
            slot_conf[slot as usize] = base + p as u32;
            slot_move[slot as usize] = m as u32;
        }
    }
    // users[o]: the moves with outcome o; preds[d]: the slots with successor d (once per
    // occurrence), both as CSR.
    let users = csr_of(n, |push| {
        for m in 0..nmoves {
            let (lo, hi) = (moves.out_start[m] as usize, moves.out_start[m + 1] as usize);
            for &o in &moves.outs[lo..hi] {
                push(o, m as u32);
            }
        }
    });
    let preds = csr_of(nconf, |push| {
        for slot in 0..nslots {
            let (lo, hi) = (
                moves.succ_start[slot] as usize,
                moves.succ_start[slot + 1] as usize,
            );
            for &d in &moves.succ[lo..hi] {
                push(d, slot as u32);
            }
        }
    });
    let mut alive: Vec<bool> = doomed.iter().map(|&d| !d).collect();
    let mut move_ok = vec![true; nmoves];
    let mut ok_count: Vec<u32> = (0..n).map(|s| move_start[s + 1] - move_start[s]).collect();
    let mut dead: Vec<u32> = (0..n as u32).filter(|&s| !alive[s as usize]).collect();
    // A system set without moves has Allow = ∅ from the start.
    for s in 0..n {
        if alive[s] && owner[s] == Player::System && ok_count[s] == 0 {
            alive[s] = false;
            dead.push(s as u32);
        }
    }
    let mut in_x = vec![false; nconf];
    let mut missing = vec![0u32; nconf];
    let mut reached = vec![false; nslots];
    loop {
        if !budget.tick("almost-sure winning: solving", 0, 0) {
            return None;
        }
        // 1. Safety, by propagation from the sets just dropped: a move with a dead outcome
        // leaves Allow; a system set with Allow = ∅ dies, an environment set with any.
        while let Some(d) = dead.pop() {
            for &m in users.of(d as usize) {
                let s = moves.set[m as usize] as usize;
                if !alive[s] || !move_ok[m as usize] {
                    continue;
                }
                move_ok[m as usize] = false;
                ok_count[s] -= 1;
                if !owner[s].is_system() || ok_count[s] == 0 {
                    alive[s] = false;
                    dead.push(s as u32);
                }
            }
        }
        // 2. Positive attractor on configurations, by a worklist: a system configuration
        // joins with one allowed move into X, an environment one when its last successor
        // does (counted per occurrence), a random one with its first.
        in_x.iter_mut().for_each(|x| *x = false);
        reached.iter_mut().for_each(|x| *x = false);
        let mut queue: Vec<u32> = Vec::new();
        for s in 0..n {
            if !alive[s] {
                continue;
            }
            for (p, &q) in sets[s].iter().enumerate() {
                let c = offset[s] as usize + p;
                let env_stop = g.owner(q) == Player::Environment && csr.degree(q) == 0;
                if g.accepting.contains(q as usize) || env_stop {
                    in_x[c] = true;
                    queue.push(c as u32);
                } else if owner[s] == Player::Environment {
                    let m = move_start[s] as usize;
                    missing[c] = if m < move_start[s + 1] as usize {
                        let slot = (moves.slot_start[m] as usize) + p;
                        moves.succ_start[slot + 1] - moves.succ_start[slot]
                    } else {
                        0
                    };
                }
            }
        }
        // A configuration of an inlined random set whose state is accepting is in X₀: the
        // system configurations leading there by an allowed move join.
        for s in 0..n {
            if !alive[s] || owner[s] != Player::System {
                continue;
            }
            let range = move_start[s] as usize..move_start[s + 1] as usize;
            for m in range.filter(|&m| move_ok[m]) {
                for slot in moves.slot_start[m] as usize..moves.slot_start[m + 1] as usize {
                    if moves.slot_goal[slot] {
                        reached[slot] = true;
                        let c = slot_conf[slot] as usize;
                        if !in_x[c] {
                            in_x[c] = true;
                            queue.push(c as u32);
                        }
                    }
                }
            }
        }
        let mut popped = 0u32;
        while let Some(d) = queue.pop() {
            popped = popped.wrapping_add(1);
            if popped % 4096 == 0 && !budget.tick("almost-sure winning: solving", 0, 0) {
                return None;
            }
            for &slot in preds.of(d as usize) {
                let slot = slot as usize;
                reached[slot] = true;
                let c = slot_conf[slot] as usize;
                let s = conf_set[c] as usize;
                if in_x[c] || !alive[s] {
                    continue;
                }
                let join = match owner[s] {
                    Player::System => move_ok[slot_move[slot] as usize],
                    Player::Environment => {
                        missing[c] -= 1;
                        missing[c] == 0
                    }
                    // Nature takes this successor with positive probability.
                    Player::Random => true,
                };
                if join {
                    in_x[c] = true;
                    queue.push(c as u32);
                }
            }
        }
        // 3. Drop the sets with a configuration outside X, and the system moves through an
        // inlined random set one of whose configurations is outside X (no successor in it).
        let mut changed = false;
        for s in 0..n {
            if !alive[s] {
                continue;
            }
            let lo = offset[s] as usize;
            if (lo..lo + sets[s].len()).any(|c| !in_x[c]) {
                alive[s] = false;
                dead.push(s as u32);
                continue;
            }
            if owner[s] != Player::System {
                continue;
            }
            let (lo, hi) = (move_start[s] as usize, move_start[s + 1] as usize);
            for (m, ok) in move_ok.iter_mut().enumerate().take(hi).skip(lo) {
                let (a, b) = (
                    moves.slot_start[m] as usize,
                    moves.slot_start[m + 1] as usize,
                );
                if *ok && (a..b).any(|i| moves.slot_inlined[i] && !reached[i]) {
                    *ok = false;
                    ok_count[s] -= 1;
                    changed = true;
                }
            }
            if ok_count[s] == 0 {
                alive[s] = false;
                dead.push(s as u32);
            }
        }
        if dead.is_empty() && !changed {
            break;
        }
    }
    let allowed = (0..n)
        .map(|s| {
            if alive[s] && owner[s] == Player::System {
                (move_start[s] as usize..move_start[s + 1] as usize)
                    .filter(|&m| move_ok[m])
                    .filter_map(|m| moves.mv[m])
                    .collect()
            } else {
                Vec::new()
            }
        })
        .collect();
    Some(AlmostSure {
        index,
        alive,
        allowed,
        complete_info,
        num_sets: n,
        num_configurations: nconf,
    })
}

/// Drop the moves from `first` on (those of a set found lost while exploring it).
fn truncate(moves: &mut Moves, first: usize) {
    if moves.len() <= first {
        return;
    }
    let slots = moves.slot_start[first] as usize;
    let succ = moves.succ_start[slots] as usize;
    let outs = moves.out_start[first] as usize;
    moves.set.truncate(first);
    moves.mv.truncate(first);
    moves.out_start.truncate(first + 1);
    moves.outs.truncate(outs);
    moves.slot_start.truncate(first + 1);
    moves.slot_inlined.truncate(slots);
    moves.slot_goal.truncate(slots);
    moves.succ_start.truncate(slots + 1);
    moves.succ.truncate(succ);
}

/// Lists of values per key, as CSR.
struct Csr {
    start: Vec<u32>,
    values: Vec<u32>,
}

impl Csr {
    fn of(&self, key: usize) -> &[u32] {
        &self.values[self.start[key] as usize..self.start[key + 1] as usize]
    }
}

/// The CSR of the (key, value) pairs that `pairs` pushes (it is called twice: to count, then
/// to fill).
fn csr_of(keys: usize, pairs: impl Fn(&mut dyn FnMut(u32, u32))) -> Csr {
    let mut start = vec![0u32; keys + 1];
    pairs(&mut |k, _| start[k as usize + 1] += 1);
    for i in 0..keys {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut values = vec![0u32; start[keys] as usize];
    pairs(&mut |k, v| {
        let at = &mut fill[k as usize];
        values[*at as usize] = v;
        *at += 1;
    });
    Csr { start, values }
}
