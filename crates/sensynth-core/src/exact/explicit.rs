//! Sure winning by explicit subset construction: the reachable (K, O) graph of the knowledge
//! game with obligation sets ([`super::knowledge`]), explored breadth first from the initial
//! knowledge sets, then the Büchi game on it solved by the classic iteration
//! Z ← μY. (Acc ∩ CPre(Z)) ∪ CPre(Y) with Acc = {(K, ∅)}, each μY by counters over
//! predecessor lists: O(|nodes| · |edges|) worst case.
//!
//! CPre at a system node: some move all of whose outcomes are in the set; at an environment
//! node: every outcome (none: the play ends, won). A doomed knowledge set is lost.

use super::knowledge::{KnowledgeGame, Move};
use super::Budget;
use crate::game::Player;
use rustc_hash::FxHashMap;

/// Interning key of a node: |K|, then K, then O.
fn key(k: &[u32], o: &[u32]) -> Box<[u32]> {
    let mut v = Vec::with_capacity(1 + k.len() + o.len());
    v.push(k.len() as u32);
    v.extend_from_slice(k);
    v.extend_from_slice(o);
    v.into_boxed_slice()
}

/// The solved (K, O) graph: the Büchi rank of every explored winning node.
#[derive(Debug)]
pub struct ExplicitSure {
    index: FxHashMap<Box<[u32]>, u32>,
    rank: Vec<Option<u32>>,
    /// Number of (K, O) nodes explored.
    pub num_nodes: usize,
}

impl ExplicitSure {
    /// The rank of (K, O): 0 at a winning breakpoint, r > 0 where the system forces a
    /// breakpoint within r steps; None at a losing or unexplored node.
    pub fn rank(&self, k: &[u32], o: &[u32]) -> Option<u32> {
        let id = *self.index.get(&key(k, o))?;
        self.rank[id as usize]
    }
}

/// Explore and solve; None when a budget ran out.
pub fn solve(kg: KnowledgeGame<'_>, budget: &mut Budget<'_>) -> Option<ExplicitSure> {
    let mut index: FxHashMap<Box<[u32]>, u32> = FxHashMap::default();
    let mut nodes: Vec<(Vec<u32>, Vec<u32>)> = Vec::new();
    let mut intern = |k: Vec<u32>, o: Vec<u32>, nodes: &mut Vec<(Vec<u32>, Vec<u32>)>| -> u32 {
        let key = key(&k, &o);
        if let Some(&id) = index.get(&key) {
            return id;
        }
        let id = nodes.len() as u32;
        index.insert(key, id);
        nodes.push((k, o));
        id
    };
    for (k, o) in kg.initial() {
        intern(k, o, &mut nodes);
    }
    // Choices of node n: choice_off[n]..choice_off[n + 1]; outcomes of choice c:
    // outs[out_off[c]..out_off[c + 1]].
    let mut choice_off = vec![0u32];
    let mut out_off = vec![0u32];
    let mut outs: Vec<u32> = Vec::new();
    let mut choice_node: Vec<u32> = Vec::new();
    let mut doomed: Vec<bool> = Vec::new();
    let mut next = 0usize;
    while next < nodes.len() {
        if !budget.tick("sure winning (explicit): exploring", 1, 0) {
            return None;
        }
        let (k, o) = nodes[next].clone();
        let is_doomed = kg.is_doomed(&k);
        doomed.push(is_doomed);
        if !is_doomed {
            let choices: Vec<Option<Move>> = match kg.owner(&k) {
                Player::System => kg.moves(&k).into_iter().map(Some).collect(),
                // Sure winning: nature is read as an adversary.
                Player::Environment | Player::Random => vec![None],
            };
            for mv in choices {
                for (k2, o2) in kg.outcomes(&k, &o, mv, true) {
                    let id = intern(k2, o2, &mut nodes);
                    outs.push(id);
                }
                out_off.push(outs.len() as u32);
                choice_node.push(next as u32);
            }
        }
        choice_off.push(choice_node.len() as u32);
        next += 1;
    }
    let n = nodes.len();
    let accepting: Vec<bool> = nodes.iter().map(|(_, o)| o.is_empty()).collect();
    let num_choices = choice_node.len();
    let mut rev_off = vec![0u32; n + 1];
    for &y in &outs {
        rev_off[y as usize + 1] += 1;
    }
    for i in 0..n {
        rev_off[i + 1] += rev_off[i];
    }
    let mut fill = rev_off.clone();
    let mut rev = vec![0u32; outs.len()];
    for c in 0..num_choices {
        for &y in &outs[out_off[c] as usize..out_off[c + 1] as usize] {
            rev[fill[y as usize] as usize] = c as u32;
            fill[y as usize] += 1;
        }
    }
    let choices_of = |p: usize| choice_off[p] as usize..choice_off[p + 1] as usize;
    let outs_of = |c: usize| &outs[out_off[c] as usize..out_off[c + 1] as usize];
    let mut z: Vec<bool> = doomed.iter().map(|&d| !d).collect();
    let mut zc = z.iter().filter(|&&b| b).count();
    let mut rank = vec![u32::MAX; n];
    loop {
        if !budget.tick("sure winning (explicit): solving", 0, 0) {
            return None;
        }
        let mut in_y = vec![false; n];
        rank.iter_mut().for_each(|r| *r = u32::MAX);
        let mut count: Vec<u32> = (0..num_choices).map(|c| outs_of(c).len() as u32).collect();
        let mut frontier: Vec<u32> = Vec::new();
        for p in 0..n {
            if z[p]
                && accepting[p]
                && choices_of(p).any(|c| outs_of(c).iter().all(|&y| z[y as usize]))
            {
                in_y[p] = true;
                rank[p] = 0;
                frontier.push(p as u32);
            }
        }
        // Choices without outcomes (an environment whose every state is a dead end) hold
        // vacuously: their node joins in round 1.
        let mut vacuous: Vec<u32> = (0..num_choices)
            .filter(|&c| count[c] == 0)
            .map(|c| choice_node[c])
            .collect();
        let mut round = 0u32;
        while !frontier.is_empty() || !vacuous.is_empty() {
            let mut nxt = Vec::new();
            for p in vacuous.drain(..) {
                if z[p as usize] && !in_y[p as usize] {
                    in_y[p as usize] = true;
                    rank[p as usize] = round + 1;
                    nxt.push(p);
                }
            }
            for &y in &frontier {
                for &c in &rev[rev_off[y as usize] as usize..rev_off[y as usize + 1] as usize] {
                    let c = c as usize;
                    count[c] -= 1;
                    let p = choice_node[c] as usize;
                    if count[c] == 0 && z[p] && !in_y[p] {
                        in_y[p] = true;
                        rank[p] = round + 1;
                        nxt.push(p as u32);
                    }
                }
            }
            round += 1;
            frontier = nxt;
        }
        let yc = in_y.iter().filter(|&&b| b).count();
        if yc == zc {
            break;
        }
        z = in_y;
        zc = yc;
    }
    let rank = (0..n)
        .map(|p| (z[p] && rank[p] != u32::MAX).then_some(rank[p]))
        .collect();
    Some(ExplicitSure {
        index,
        rank,
        num_nodes: n,
    })
}
