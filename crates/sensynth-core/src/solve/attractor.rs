//! Attractors in linear time, with canonical breadth-first layers.
//!
//! Attr_P(T) inside a domain D: X₀ = T ∩ D and X_{i+1} = X_i ∪ {q ∈ D | q is P's and some
//! successor is in X_i, or q is the opponent's and every successor inside D is in X_i}. The
//! layer of q is the least i with q ∈ X_i. Edges leaving D are ignored, so an opponent state
//! whose every move leaves D (a dead end inside D) is attracted at layer 1: the opponent has no
//! move there. Implementation: predecessor lists and a counter of not-yet-attracted successors
//! per opponent state, processed frontier by frontier; O(|D| + |edges inside D|). A
//! [`Workspace`] keeps the counters and frontiers between calls, so repeated attractors (the
//! Büchi iteration) allocate nothing per call.

use crate::game::{Game, Player};
use crate::stateset::StateSet;

/// An attractor and the round in which each of its states joined (`u32::MAX` outside).
#[derive(Clone, Debug)]
pub struct Attractor {
    /// The attracted states.
    pub set: StateSet,
    /// Layer of each state.
    pub layer: Vec<u32>,
    /// Number of layers (the largest layer plus one; 0 if empty).
    pub num_layers: u32,
}

// Status words of `Workspace::count` besides the counters of opponent states.
const OUT: u32 = u32::MAX;
const PLAYER: u32 = u32::MAX - 1;
const DONE: u32 = u32::MAX - 2;

/// Reusable buffers of [`attract`].
#[derive(Default)]
pub struct Workspace {
    count: Vec<u32>,
    frontier: Vec<u32>,
    next: Vec<u32>,
    vacuous: Vec<u32>,
}

/// Attr_`player`(`target`) inside `domain`, written into `set` (cleared first) and, if given,
/// `layer`; returns the number of layers.
pub fn attract(
    game: &Game,
    player: Player,
    target: &StateSet,
    domain: &StateSet,
    ws: &mut Workspace,
    set: &mut StateSet,
    mut layer: Option<&mut Vec<u32>>,
) -> u32 {
    let n = game.num_states();
    let g = &game.graph.graph;
    *set = StateSet::new(n);
    if ws.count.len() != n {
        ws.count = vec![0; n];
    }
    if let Some(l) = layer.as_deref_mut() {
        l.clear();
        l.resize(n, u32::MAX);
    }
    ws.frontier.clear();
    ws.vacuous.clear();
    // Initial counters, split over the cores by ranges of states (each thread writes its own
    // counters and lists; the lists are concatenated in range order).
    let threads = std::thread::available_parallelism()
        .map_or(1, |t| t.get())
        .clamp(1, 8);
    let threads = if n < 1 << 16 { 1 } else { threads };
    let chunk = n.div_ceil(threads).max(1);
    let parts: Vec<(Vec<u32>, Vec<u32>)> = std::thread::scope(|scope| {
        let handles: Vec<_> = ws
            .count
            .chunks_mut(chunk)
            .enumerate()
            .map(|(t, counts)| {
                scope.spawn(move || {
                    let (mut targets, mut vacuous) = (Vec::new(), Vec::new());
                    let lo = t * chunk;
                    for (k, c) in counts.iter_mut().enumerate() {
                        let q = (lo + k) as u32;
                        if !domain.contains(q as usize) {
                            *c = OUT;
                        } else if target.contains(q as usize) {
                            *c = DONE;
                            targets.push(q);
                        } else if game.owner(q) == player {
                            *c = PLAYER;
                        } else {
                            *c = g
                                .edges(q)
                                .filter(|&e| domain.contains(g.dst(e) as usize))
                                .count() as u32;
                            if *c == 0 {
                                vacuous.push(q);
                            }
                        }
                    }
                    (targets, vacuous)
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
            .collect()
    });
    for (targets, vacuous) in parts {
        for q in targets {
            set.insert(q as usize);
            if let Some(l) = layer.as_deref_mut() {
                l[q as usize] = 0;
            }
            ws.frontier.push(q);
        }
        ws.vacuous.extend(vacuous);
    }
    let mut round = 0u32;
    let mut num_layers = if ws.frontier.is_empty() { 0 } else { 1 };
    while !ws.frontier.is_empty() || (round == 0 && !ws.vacuous.is_empty()) {
        ws.next.clear();
        if round == 0 {
            for &q in &ws.vacuous {
                ws.count[q as usize] = DONE;
                set.insert(q as usize);
                if let Some(l) = layer.as_deref_mut() {
                    l[q as usize] = 1;
                }
                ws.next.push(q);
            }
        }
        for &q in &ws.frontier {
            for &p in game.rev.preds(q) {
                let pu = p as usize;
                // One read per predecessor: the state's status and counter share a word.
                let joins = match ws.count[pu] {
                    OUT | DONE => false,
                    PLAYER => true,
                    c => {
                        ws.count[pu] = c - 1;
                        c == 1
                    }
                };
                if joins {
                    ws.count[pu] = DONE;
                    set.insert(pu);
                    if let Some(l) = layer.as_deref_mut() {
                        l[pu] = round + 1;
                    }
                    ws.next.push(p);
                }
            }
        }
        round += 1;
        if !ws.next.is_empty() {
            num_layers = round + 1;
        }
        std::mem::swap(&mut ws.frontier, &mut ws.next);
    }
    num_layers
}

/// Attr_`player`(`target`) inside `domain`, as described in the module docs.
pub fn attractor(game: &Game, player: Player, target: &StateSet, domain: &StateSet) -> Attractor {
    let mut ws = Workspace::default();
    let mut set = StateSet::new(0);
    let mut layer = Vec::new();
    let num_layers = attract(
        game,
        player,
        target,
        domain,
        &mut ws,
        &mut set,
        Some(&mut layer),
    );
    Attractor {
        set,
        layer,
        num_layers,
    }
}
