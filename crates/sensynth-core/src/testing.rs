//! Seeded random models shared by the unit tests (one generator, so every test draws its
//! games the same way; parameters keep each test's distribution).

use crate::game::{Game, Player, Sensor, Sensors, TurnGraph};
use crate::StateSet;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;

/// Each state's owner, a fair coin per state.
pub(crate) fn random_owners(rng: &mut ChaCha8Rng, n: usize) -> Vec<Player> {
    (0..n)
        .map(|_| {
            if rng.random_bool(0.5) {
                Player::System
            } else {
                Player::Environment
            }
        })
        .collect()
}

/// (source, action, target) edges: action a of `actions` at each state with probability `p`,
/// to a uniform target.
pub(crate) fn random_edges(
    rng: &mut ChaCha8Rng,
    n: usize,
    actions: u32,
    p: f64,
) -> (Vec<u32>, Vec<u32>, Vec<u32>) {
    let (mut src, mut act, mut dst) = (Vec::new(), Vec::new(), Vec::new());
    for q in 0..n as u32 {
        for a in 0..actions {
            if rng.random_bool(p) {
                src.push(q);
                act.push(a);
                dst.push(rng.random_range(0..n as u32));
            }
        }
    }
    (src, act, dst)
}

/// A random game with two observations per player, 40% accepting states, three actions
/// taken with probability `edge_p`, a number of everywhere-enabled sensors drawn from
/// `sensors`, and the first `initial` system states initial (state 0 if none).
pub(crate) fn random_observed_game(
    rng: &mut ChaCha8Rng,
    n: usize,
    edge_p: f64,
    sensors: std::ops::Range<i32>,
    initial: usize,
) -> Arc<Game> {
    let owner = random_owners(rng, n);
    let acc: Vec<bool> = (0..n).map(|_| rng.random_bool(0.4)).collect();
    let (src, act, dst) = random_edges(rng, n, 3, edge_p);
    let obs: Vec<u32> = owner
        .iter()
        .map(|&o| 2 * rng.random_range(0..2u32) + o as u32)
        .collect();
    let sensors = Sensors {
        sensors: (0..rng.random_range(sensors))
            .map(|i| Sensor {
                name: format!("s{i}"),
                truth: StateSet::from_bools(
                    &(0..n).map(|_| rng.random_bool(0.5)).collect::<Vec<_>>(),
                ),
                enabled: None,
            })
            .collect(),
        ..Sensors::none(n)
    };
    let init: Vec<u32> = (0..n as u32)
        .filter(|&q| owner[q as usize] == Player::System)
        .take(initial)
        .collect();
    let init = if init.is_empty() { vec![0] } else { init };
    let names = |p: &str| (0..4).map(|i| format!("{p}{i}")).collect::<Vec<_>>();
    let tg = TurnGraph::new(owner, obs, &init, &src, &act, &dst, names("a"), names("e")).unwrap();
    Arc::new(Game::new(tg, StateSet::from_bools(&acc), sensors).unwrap())
}
