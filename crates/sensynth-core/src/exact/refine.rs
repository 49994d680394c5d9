//! Sensing as observation: the reduction that makes the exact solver with sensing tractable.
//!
//! Sensing is free in the knowledge game (it changes no state, gives the environment no turn
//! and costs nothing in the Büchi objective), and knowing more never hurts: a system that
//! senses *every* informative sensor before each physical action can simulate any
//! observation-based strategy σ — each sensor σ would query is enabled on σ's knowledge,
//! hence on the smaller knowledge of the sensing-everything system, and its answer there is
//! known (the closed set is not split by it), while every action σ plays is enabled on the
//! smaller set too. The true plays are the same, so sure and almost-sure winning with sensing
//! are those of the game in which the sensing closure is part of the observation, and that
//! game has no sensing moves: the knowledge sets reachable in it are far fewer (on the
//! Wumpus, where the smell sensors locate the Wumpus, they are nearly singletons).
//!
//! The closure is a fixed partition of every system observation class when sensor
//! availability is constant on its blocks: refine each class by the sensors enabled on all
//! of it, then each block by the sensors enabled on all of the block, until stable. If every
//! sensor is then enabled on all or none of each block, a knowledge set K inside a class is
//! closed (no enabled sensor splits it) iff it lies inside one block, and the block is the
//! refined observation. Otherwise (a sensor enabled on part of a block) the closure depends
//! on K and the reduction is not applied: sensing stays a move of the knowledge game.
//! Environment states keep their observation: the system senses only at its own turn.

use crate::game::{Game, Player};
use rustc_hash::FxHashMap;

/// The refined observation of every state (system blocks renumbered after the original
/// observations, environment states unchanged).
#[derive(Clone, Debug)]
pub struct Refinement {
    /// Refined observation of each state.
    pub obs: Vec<u32>,
}

impl Refinement {
    /// Do all states of `k` lie in one block?
    pub fn is_closed(&self, k: &[u32]) -> bool {
        k.split_first().is_none_or(|(&q, rest)| {
            rest.iter()
                .all(|&p| self.obs[p as usize] == self.obs[q as usize])
        })
    }
}

/// The sensors enabled at every state of `block`.
fn enabled_on(game: &Game, block: &[u32]) -> Vec<usize> {
    let s = &game.sensors;
    (0..s.len())
        .filter(|&i| block.iter().all(|&q| s.is_enabled(i, q)))
        .collect()
}

/// Split `block` by the truth of `sensors` (order of first appearance).
fn split(game: &Game, block: &[u32], sensors: &[usize]) -> Vec<Vec<u32>> {
    let s = &game.sensors;
    let mut parts: FxHashMap<Vec<bool>, usize> = FxHashMap::default();
    let mut out: Vec<Vec<u32>> = Vec::new();
    for &q in block {
        let sig: Vec<bool> = sensors.iter().map(|&i| s.is_true(i, q)).collect();
        let next = out.len();
        let p = *parts.entry(sig).or_insert(next);
        if p == next {
            out.push(Vec::new());
        }
        out[p].push(q);
    }
    out
}

/// The refinement of `game`'s observations by its sensing closure, or None when the game has
/// no sensors, no class is split, or sensor availability is not constant on the blocks.
pub fn sensing_refinement(game: &Game) -> Option<Refinement> {
    if game.sensors.is_empty() {
        return None;
    }
    let obs = &game.graph.obs;
    let mut classes: FxHashMap<u32, Vec<u32>> = FxHashMap::default();
    for q in 0..game.num_states() as u32 {
        if game.owner(q) == Player::System {
            classes.entry(obs[q as usize]).or_default().push(q);
        }
    }
    let mut refined = obs.clone();
    let mut next = obs.iter().copied().max().map_or(0, |m| m + 1);
    let mut split_any = false;
    let mut keys: Vec<u32> = classes.keys().copied().collect();
    keys.sort_unstable();
    for key in keys {
        let mut work = vec![classes.remove(&key).unwrap_or_default()];
        let mut blocks: Vec<Vec<u32>> = Vec::new();
        while let Some(b) = work.pop() {
            let parts = split(game, &b, &enabled_on(game, &b));
            if parts.len() == 1 {
                blocks.push(b);
            } else {
                split_any = true;
                work.extend(parts);
            }
        }
        let s = &game.sensors;
        for b in &blocks {
            for i in 0..s.len() {
                let on = b.iter().filter(|&&q| s.is_enabled(i, q)).count();
                if on != 0 && on != b.len() {
                    return None;
                }
            }
        }
        if blocks.len() > 1 {
            for b in &blocks {
                for &q in b {
                    refined[q as usize] = next;
                }
                next += 1;
            }
        }
    }
    split_any.then_some(Refinement { obs: refined })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::game::{Sensor, Sensors, TurnGraph};
    use crate::stateset::StateSet;

    /// System states 0, 1, 2 in one observation, each moving to environment state 3, which
    /// moves back to 0; sensor `a` holds at 0 (everywhere enabled), sensor `b` at 1, enabled
    /// at `b_enabled`.
    fn game(b_enabled: &[u32]) -> Game {
        let tg = TurnGraph::new(
            vec![
                Player::System,
                Player::System,
                Player::System,
                Player::Environment,
            ],
            vec![0, 0, 0, 1],
            &[0, 1, 2],
            &[0, 1, 2, 3],
            &[0, 0, 0, 0],
            &[3, 3, 3, 0],
            vec!["go".into()],
            vec!["back".into()],
        )
        .unwrap();
        let sensor = |name: &str, truth: &[u32], enabled: Option<&[u32]>| Sensor {
            name: name.into(),
            truth: StateSet::from_ids(4, truth.iter().copied()),
            enabled: enabled.map(|e| StateSet::from_ids(4, e.iter().copied())),
        };
        let sensors = Sensors {
            sensors: vec![sensor("a", &[0], None), sensor("b", &[1], Some(b_enabled))],
            ..Sensors::none(4)
        };
        Game::new(tg, StateSet::from_ids(4, [3]), sensors).unwrap()
    }

    #[test]
    fn sensors_enabled_on_a_whole_block_refine_it() {
        let g = game(&[1, 2]);
        let r = sensing_refinement(&g).expect("availability is constant on the blocks");
        let o = &r.obs;
        assert!(o[0] != o[1] && o[1] != o[2] && o[0] != o[2]);
        assert_eq!(o[3], 1, "environment states keep their observation");
        assert!(r.is_closed(&[1]) && !r.is_closed(&[1, 2]));
    }

    #[test]
    fn a_sensor_enabled_on_part_of_a_block_keeps_sensing_as_moves() {
        // After `a`, block {1, 2} has `b` enabled at 1 only: the closure of {1, 2} and of
        // its subsets differ, so no fixed refinement exists.
        assert!(sensing_refinement(&game(&[1])).is_none());
        // `b` enabled at 0 only: constant on the blocks {0} and {1, 2}.
        assert!(sensing_refinement(&game(&[0])).is_some());
    }
}
