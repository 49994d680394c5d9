//! The knowledge game of a [`Game`] for a system that sees only observations.
//!
//! A knowledge set K is a non-empty set of states sharing one observation (the update law of
//! [`crate::belief::Belief`]). An *obligation set* O ⊆ K holds the states some consistent
//! history of which has not visited F since the last breakpoint (Miyano–Hayashi); O = ∅ is a
//! breakpoint, after which the obligations restart from all of K.
//!
//! Moves at a system knowledge set K:
//! - a physical action a enabled at every state of K: for each observation o of a successor,
//!   K' = o ∩ {T(q, a) | q ∈ K} and O' = (o ∩ {T(q, a) | q ∈ B}) \ F, with B = O, or B = K at
//!   a breakpoint;
//! - with sensing, a sensor φ enabled at every state of K whose answer is not known
//!   (K ∩ ⟦φ⟧ and K \ ⟦φ⟧ both non-empty): K' = K ∩ ⟦φ⟧ or K \ ⟦φ⟧, O' = B ∩ K'. Sensing
//!   changes no state and gives the environment no turn.
//!
//! At an environment knowledge set the environment moves unseen: for each observation o,
//! K' = o ∩ {T(q, σ) | q ∈ K, σ enabled at q}, O' likewise from B, minus F. Knowledge sets
//! never mix owners (the turn is observable). A knowledge set holding a doomed state is lost.

use super::refine::Refinement;
use crate::game::{Game, Player};

/// A move of the system in the knowledge game.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Move {
    /// A sensing action (sensor index).
    Sense(u32),
    /// A physical system action (action id).
    Act(u32),
}

/// One outcome of a move: the next knowledge set and obligation set (sorted state ids).
pub type Outcome = (Vec<u32>, Vec<u32>);

/// The knowledge game over a game, with or without sensing.
#[derive(Clone, Copy)]
pub struct KnowledgeGame<'g> {
    /// The game.
    pub game: &'g Game,
    /// May the system sense?
    pub sensing: bool,
    /// The observation the system sees of each state: the game's, or its refinement by the
    /// sensing closure ([`super::refine`]).
    pub obs: &'g [u32],
}

impl<'g> KnowledgeGame<'g> {
    /// The knowledge game of `game` under its own observations.
    pub fn new(game: &'g Game, sensing: bool) -> KnowledgeGame<'g> {
        KnowledgeGame {
            game,
            sensing,
            obs: &game.graph.obs,
        }
    }

    /// The knowledge game of `game` when every informative sensor is read before each
    /// physical action: observations refined by `refined`, no sensing moves.
    pub fn refined(game: &'g Game, refined: &'g Refinement) -> KnowledgeGame<'g> {
        KnowledgeGame {
            game,
            sensing: false,
            obs: &refined.obs,
        }
    }

    /// Who moves at knowledge set `k` (non-empty).
    pub fn owner(&self, k: &[u32]) -> Player {
        self.game.owner(k[0])
    }

    /// Does `k` hold a doomed state?
    pub fn is_doomed(&self, k: &[u32]) -> bool {
        k.iter().any(|&q| self.game.is_doomed(q))
    }

    /// The system's moves at system knowledge set `k`: sensors first (by index), then
    /// physical actions (by id).
    pub fn moves(&self, k: &[u32]) -> Vec<Move> {
        let g = self.game;
        let mut out = Vec::new();
        if self.sensing {
            let s = &g.sensors;
            for i in 0..s.len() {
                if k.iter().all(|&q| s.is_enabled(i, q)) {
                    let t = k.iter().filter(|&&q| s.is_true(i, q)).count();
                    if t > 0 && t < k.len() {
                        out.push(Move::Sense(i as u32));
                    }
                }
            }
        }
        let csr = &g.graph.graph;
        for e in csr.edges(k[0]) {
            let a = csr.action(e);
            if k[1..].iter().all(|&q| csr.successor(q, a).is_some()) {
                out.push(Move::Act(a));
            }
        }
        out
    }

    /// The outcomes of `mv` (a system move, or `None` for the environment's turn) from
    /// (K, O), sorted; `o` is the obligation set (empty: a breakpoint, the base is K). With
    /// `track` false the obligation sets are left empty.
    pub fn outcomes(&self, k: &[u32], o: &[u32], mv: Option<Move>, track: bool) -> Vec<Outcome> {
        let g = self.game;
        let base: &[u32] = if o.is_empty() { k } else { o };
        match mv {
            Some(Move::Sense(i)) => {
                let s = &g.sensors;
                let mut out = Vec::with_capacity(2);
                for v in [true, false] {
                    let k2: Vec<u32> = k
                        .iter()
                        .copied()
                        .filter(|&q| s.is_true(i as usize, q) == v)
                        .collect();
                    if k2.is_empty() {
                        continue;
                    }
                    let o2 = if track {
                        base.iter()
                            .copied()
                            .filter(|&q| s.is_true(i as usize, q) == v)
                            .collect()
                    } else {
                        Vec::new()
                    };
                    out.push((k2, o2));
                }
                out
            }
            _ => {
                let csr = &g.graph.graph;
                let obs = self.obs;
                // (observation, target, owes) for every successor; the base is a subset of
                // K, so membership is a merge over the two sorted lists.
                let mut succ: Vec<(u32, u32, bool)> = Vec::with_capacity(k.len() * 2);
                let mut bi = 0;
                for &q in k {
                    while bi < base.len() && base[bi] < q {
                        bi += 1;
                    }
                    let owes = track && bi < base.len() && base[bi] == q;
                    let mut push = |t: u32| {
                        let owe = owes && !g.accepting.contains(t as usize);
                        succ.push((obs[t as usize], t, owe));
                    };
                    match mv {
                        Some(Move::Act(a)) => {
                            if let Some(t) = csr.successor(q, a) {
                                push(t);
                            }
                        }
                        _ => {
                            for e in csr.edges(q) {
                                push(csr.dst(e));
                            }
                        }
                    }
                }
                succ.sort_unstable();
                let mut out: Vec<Outcome> = Vec::new();
                let mut last: Option<u32> = None;
                for (ob, t, owe) in succ {
                    if last != Some(ob) {
                        out.push((Vec::new(), Vec::new()));
                        last = Some(ob);
                    }
                    let last_out = out.len() - 1;
                    let (k2, o2) = &mut out[last_out];
                    if k2.last() != Some(&t) {
                        k2.push(t);
                    }
                    if owe && o2.last() != Some(&t) {
                        o2.push(t);
                    }
                }
                out
            }
        }
    }

    /// The initial knowledge sets, one per observation of the initial states, with their
    /// obligation sets K₀ \ F.
    pub fn initial(&self) -> Vec<Outcome> {
        let g = self.game;
        let mut init: Vec<(u32, u32)> = g
            .graph
            .initial
            .iter()
            .map(|&q| (self.obs[q as usize], q))
            .collect();
        init.sort_unstable();
        let mut out: Vec<Outcome> = Vec::new();
        let mut last = None;
        for (ob, q) in init {
            if last != Some(ob) {
                out.push((Vec::new(), Vec::new()));
                last = Some(ob);
            }
            let last_out = out.len() - 1;
            let (k, o) = &mut out[last_out];
            k.push(q);
            if !g.accepting.contains(q as usize) {
                o.push(q);
            }
        }
        out
    }
}
