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

use super::knowledge::{KnowledgeGame, Move};
use super::Budget;
use crate::game::Player;
use rustc_hash::FxHashMap;

/// A move at a knowledge set and its effect.
#[derive(Debug)]
struct MoveData {
    mv: Option<Move>,
    /// Outcome knowledge set ids.
    outcomes: Vec<u32>,
    /// Successor configurations of each state of K (by position in K).
    succ: Vec<Vec<u32>>,
}

/// The solved knowledge graph: the allowed moves of every winning knowledge set.
#[derive(Debug)]
pub struct AlmostSure {
    index: FxHashMap<Box<[u32]>, u32>,
    alive: Vec<bool>,
    allowed: Vec<Vec<Move>>,
    /// Knowledge sets explored.
    pub num_sets: usize,
    /// Configurations (q, K) explored.
    pub num_configurations: usize,
}

impl AlmostSure {
    /// Is K almost-sure winning (explored and in the fixpoint)?
    pub fn is_winning(&self, k: &[u32]) -> bool {
        self.index.get(k).is_some_and(|&i| self.alive[i as usize])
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

/// Explore and solve; None when a budget ran out.
pub fn solve(kg: KnowledgeGame<'_>, budget: &mut Budget<'_>) -> Option<AlmostSure> {
    let g = kg.game;
    let mut index: FxHashMap<Box<[u32]>, u32> = FxHashMap::default();
    let mut sets: Vec<Vec<u32>> = Vec::new();
    let mut offset: Vec<u32> = Vec::new();
    let mut total = 0u32;
    let mut intern = |k: Vec<u32>, sets: &mut Vec<Vec<u32>>, offset: &mut Vec<u32>| -> u32 {
        if let Some(&id) = index.get(k.as_slice()) {
            return id;
        }
        let id = sets.len() as u32;
        index.insert(k.clone().into_boxed_slice(), id);
        offset.push(total);
        total += k.len() as u32;
        sets.push(k);
        id
    };
    for (k, _) in kg.initial() {
        intern(k, &mut sets, &mut offset);
    }
    let mut moves: Vec<Vec<MoveData>> = Vec::new();
    let mut doomed: Vec<bool> = Vec::new();
    let mut next = 0usize;
    while next < sets.len() {
        if !budget.tick("almost-sure winning: exploring", 1, 0) {
            return None;
        }
        let k = sets[next].clone();
        let is_doomed = kg.is_doomed(&k);
        doomed.push(is_doomed);
        let mut md = Vec::new();
        if !is_doomed {
            let choices: Vec<Option<Move>> = match kg.owner(&k) {
                Player::System => kg.moves(&k).into_iter().map(Some).collect(),
                Player::Environment | Player::Random => vec![None],
            };
            for mv in choices {
                let outs = kg.outcomes(&k, &[], mv, false);
                let ids: Vec<u32> = outs
                    .into_iter()
                    .map(|(k2, _)| intern(k2, &mut sets, &mut offset))
                    .collect();
                // The successor configurations of each q ∈ K.
                let find = |t: u32, sets: &[Vec<u32>], offset: &[u32]| -> Option<u32> {
                    ids.iter().find_map(|&id| {
                        let s = &sets[id as usize];
                        s.binary_search(&t)
                            .ok()
                            .map(|p| offset[id as usize] + p as u32)
                    })
                };
                let csr = &g.graph.graph;
                let succ: Vec<Vec<u32>> = k
                    .iter()
                    .map(|&q| {
                        let targets: Vec<u32> = match mv {
                            // q lies in exactly one answer's part.
                            Some(Move::Sense(_)) => find(q, &sets, &offset).into_iter().collect(),
                            Some(Move::Act(a)) => csr
                                .successor(q, a)
                                .and_then(|t| find(t, &sets, &offset))
                                .into_iter()
                                .collect(),
                            None => csr
                                .edges(q)
                                .filter_map(|e| find(csr.dst(e), &sets, &offset))
                                .collect(),
                        };
                        targets
                    })
                    .collect();
                md.push(MoveData {
                    mv,
                    outcomes: ids,
                    succ,
                });
            }
        }
        moves.push(md);
        next += 1;
    }
    let n = sets.len();
    let nconf = total as usize;
    let owner: Vec<Player> = sets.iter().map(|k| kg.owner(k)).collect();
    // Configuration c belongs to set conf_set[c], state sets[..][c - offset].
    let mut conf_set = vec![0u32; nconf];
    for (s, k) in sets.iter().enumerate() {
        for p in 0..k.len() {
            conf_set[offset[s] as usize + p] = s as u32;
        }
    }
    // users[o]: the (set, move) pairs with outcome o; preds[d]: the (configuration, move)
    // pairs with successor d (once per occurrence).
    let mut users: Vec<Vec<(u32, u32)>> = vec![Vec::new(); n];
    let mut preds: Vec<Vec<(u32, u32)>> = vec![Vec::new(); nconf];
    for (s, md) in moves.iter().enumerate() {
        for (m, data) in md.iter().enumerate() {
            for &o in &data.outcomes {
                users[o as usize].push((s as u32, m as u32));
            }
            for (p, succ) in data.succ.iter().enumerate() {
                for &d in succ {
                    preds[d as usize].push((offset[s] + p as u32, m as u32));
                }
            }
        }
    }
    let mut alive: Vec<bool> = doomed.iter().map(|&d| !d).collect();
    let mut move_ok: Vec<Vec<bool>> = moves.iter().map(|md| vec![true; md.len()]).collect();
    let mut ok_count: Vec<usize> = moves.iter().map(|md| md.len()).collect();
    let mut dead: Vec<u32> = (0..n as u32).filter(|&s| !alive[s as usize]).collect();
    // A system set without moves has Allow = ∅ from the start.
    for s in 0..n {
        if alive[s] && owner[s] == Player::System && ok_count[s] == 0 {
            alive[s] = false;
            dead.push(s as u32);
        }
    }
    loop {
        if !budget.tick("almost-sure winning: solving", 0, 0) {
            return None;
        }
        // 1. Safety, by propagation from the sets just dropped: a move with a dead outcome
        // leaves Allow; a system set with Allow = ∅ dies, an environment set with any.
        while let Some(d) = dead.pop() {
            for &(s, m) in &users[d as usize] {
                let (s, m) = (s as usize, m as usize);
                if !alive[s] || !move_ok[s][m] {
                    continue;
                }
                move_ok[s][m] = false;
                ok_count[s] -= 1;
                if !owner[s].is_system() || ok_count[s] == 0 {
                    alive[s] = false;
                    dead.push(s as u32);
                }
            }
        }
        // 2. Positive attractor on configurations, by a worklist: a system configuration
        // joins with one allowed move into X, an environment one when its last successor
        // does (counted per occurrence).
        let mut in_x = vec![false; nconf];
        let mut missing = vec![0u32; nconf];
        let mut queue: Vec<u32> = Vec::new();
        for s in 0..n {
            if !alive[s] {
                continue;
            }
            for (p, &q) in sets[s].iter().enumerate() {
                let c = offset[s] as usize + p;
                let env_stop = g.owner(q) == Player::Environment && g.graph.graph.degree(q) == 0;
                if g.accepting.contains(q as usize) || env_stop {
                    in_x[c] = true;
                    queue.push(c as u32);
                } else if owner[s] == Player::Environment {
                    missing[c] = moves[s].first().map_or(0, |m| m.succ[p].len() as u32);
                }
            }
        }
        let mut popped = 0u32;
        while let Some(d) = queue.pop() {
            popped = popped.wrapping_add(1);
            if popped % 4096 == 0 && !budget.tick("almost-sure winning: solving", 0, 0) {
                return None;
            }
            for &(c, m) in &preds[d as usize] {
                let (c, m) = (c as usize, m as usize);
                let s = conf_set[c] as usize;
                if in_x[c] || !alive[s] {
                    continue;
                }
                let join = match owner[s] {
                    Player::System => move_ok[s][m],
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
        // 3. Drop the sets with a configuration outside X.
        for s in 0..n {
            if alive[s] {
                let lo = offset[s] as usize;
                if (lo..lo + sets[s].len()).any(|c| !in_x[c]) {
                    alive[s] = false;
                    dead.push(s as u32);
                }
            }
        }
        if dead.is_empty() {
            break;
        }
    }
    let allowed = (0..n)
        .map(|s| {
            if alive[s] && owner[s] == Player::System {
                (0..moves[s].len())
                    .filter(|&m| move_ok[s][m])
                    .filter_map(|m| moves[s][m].mv)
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
        num_sets: n,
        num_configurations: nconf,
    })
}
