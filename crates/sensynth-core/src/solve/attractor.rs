//! Attractors in linear time, with canonical breadth-first layers.
//!
//! Attr_P(T) inside a domain D: X₀ = T ∩ D and X_{i+1} = X_i ∪ {q ∈ D | q is P's and some
//! successor is in X_i, or q is the opponent's and every successor inside D is in X_i}. The
//! layer of q is the least i with q ∈ X_i. Edges leaving D are ignored, so an opponent state
//! whose every move leaves D (a dead end inside D) is attracted at layer 1: the opponent has no
//! move there. Implementation: predecessor lists and a counter of not-yet-attracted successors
//! per opponent state, processed frontier by frontier; O(|D| + |edges inside D|).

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

/// Attr_`player`(`target`) inside `domain`, as described in the module docs.
pub fn attractor(game: &Game, player: Player, target: &StateSet, domain: &StateSet) -> Attractor {
    let n = game.num_states();
    let g = &game.graph.graph;
    let mut set = StateSet::new(n);
    let mut layer = vec![u32::MAX; n];
    let mut count = vec![0u32; n];
    let mut frontier: Vec<u32> = Vec::new();
    let mut vacuous: Vec<u32> = Vec::new();
    for q in domain.iter() {
        if target.contains(q as usize) {
            set.insert(q as usize);
            layer[q as usize] = 0;
            frontier.push(q);
        } else if game.owner(q) != player {
            let c = g
                .edges(q)
                .filter(|&e| domain.contains(g.dst(e) as usize))
                .count() as u32;
            count[q as usize] = c;
            if c == 0 {
                vacuous.push(q);
            }
        }
    }
    let mut round = 0u32;
    let mut num_layers = if frontier.is_empty() { 0 } else { 1 };
    while !frontier.is_empty() || (round == 0 && !vacuous.is_empty()) {
        let mut next: Vec<u32> = Vec::new();
        if round == 0 {
            for &q in &vacuous {
                set.insert(q as usize);
                layer[q as usize] = 1;
                next.push(q);
            }
        }
        for &q in &frontier {
            for &p in game.rev.preds(q) {
                let pu = p as usize;
                if set.contains(pu) || !domain.contains(pu) {
                    continue;
                }
                if game.owner(p) == player {
                    set.insert(pu);
                    layer[pu] = round + 1;
                    next.push(p);
                } else {
                    count[pu] -= 1;
                    if count[pu] == 0 {
                        set.insert(pu);
                        layer[pu] = round + 1;
                        next.push(p);
                    }
                }
            }
        }
        round += 1;
        if !next.is_empty() {
            num_layers = round + 1;
        }
        frontier = next;
    }
    Attractor {
        set,
        layer,
        num_layers,
    }
}
