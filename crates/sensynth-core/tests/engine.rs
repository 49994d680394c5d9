//! Integration tests of the core: solver against a naive fixed point on random games, the
//! independent verifier, beliefs, sensing depths and the closed loop.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sensynth_core::belief::Belief;
use sensynth_core::certificate::check_solution;
use sensynth_core::closed_loop::{explore, verify};
use sensynth_core::composite::{Choice, Controller, StepKind};
use sensynth_core::game::{Game, Player, Sensor, Sensors, TurnGraph};
use sensynth_core::planner::{Decision, Planner};
use sensynth_core::progress::{ProgressMode, ProgressTables};
use sensynth_core::sensing::{SensingAnswer, SensingStrategy};
use sensynth_core::sim::{simulate, SimOptions, UniformEnvironment};
use sensynth_core::solve::solve_buchi;
use sensynth_core::{Error, StateSet};
use std::sync::Arc;

fn game(
    owner: &[u8],
    acc: &[bool],
    edges: &[(u32, u32, u32)],
    initial: &[u32],
    obs: Option<Vec<u32>>,
    sensors: Sensors,
) -> Arc<Game> {
    let owner: Vec<Player> = owner
        .iter()
        .map(|&c| Player::from_code(c).unwrap())
        .collect();
    let n = owner.len();
    let src: Vec<u32> = edges.iter().map(|e| e.0).collect();
    let act: Vec<u32> = edges.iter().map(|e| e.1).collect();
    let dst: Vec<u32> = edges.iter().map(|e| e.2).collect();
    let tg = TurnGraph::new(
        owner,
        obs.unwrap_or_else(|| (0..n as u32).collect()),
        initial,
        &src,
        &act,
        &dst,
        (0..4).map(|i| format!("a{i}")).collect(),
        (0..4).map(|i| format!("e{i}")).collect(),
    )
    .unwrap();
    Arc::new(Game::new(tg, StateSet::from_bools(acc), sensors).unwrap())
}

/// ν Z. μ Y. (F ∩ CPre(Z)) ∪ CPre(Y), by rescanning every state each round.
fn naive_win(g: &Game) -> Vec<bool> {
    let n = g.num_states();
    let gr = &g.graph.graph;
    let cpre = |x: &[bool]| -> Vec<bool> {
        (0..n as u32)
            .map(|q| match g.owner(q) {
                Player::System => gr.edges(q).any(|e| x[gr.dst(e) as usize]),
                // (These games have no random states.)
                Player::Environment | Player::Random => gr.edges(q).all(|e| x[gr.dst(e) as usize]),
            })
            .collect()
    };
    let mut z = vec![true; n];
    loop {
        let cz = cpre(&z);
        let mut y = vec![false; n];
        loop {
            let cy = cpre(&y);
            let y2: Vec<bool> = (0..n)
                .map(|q| (g.accepting.contains(q) && cz[q]) || cy[q])
                .collect();
            if y2 == y {
                break;
            }
            y = y2;
        }
        if y == z {
            return z;
        }
        z = y;
    }
}

fn random_game(rng: &mut ChaCha8Rng, n: usize) -> Arc<Game> {
    let owner: Vec<u8> = (0..n).map(|_| rng.random_range(1..=2)).collect();
    let acc: Vec<bool> = (0..n).map(|_| rng.random_bool(0.3)).collect();
    let mut edges = Vec::new();
    for q in 0..n as u32 {
        for a in 0..4 {
            if rng.random_bool(0.5) {
                edges.push((q, a, rng.random_range(0..n as u32)));
            }
        }
    }
    game(&owner, &acc, &edges, &[0], None, Sensors::none(n))
}

#[test]
fn solver_matches_naive_fixed_point_and_verifier() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for round in 0..400 {
        let n = 1 + round % 25;
        let g = random_game(&mut rng, n);
        let sol = solve_buchi(&g);
        let naive = naive_win(&g);
        assert_eq!(sol.win.to_bools(), naive, "round {round}");
        check_solution(&sol).unwrap();
    }
}

#[test]
fn ranks_on_a_chain() {
    // 0 -> 1 -> 2 -> 2 (accepting self loop), all system states.
    let g = game(
        &[1, 1, 1],
        &[false, false, true],
        &[(0, 0, 1), (1, 0, 2), (2, 0, 2)],
        &[0],
        None,
        Sensors::none(3),
    );
    let sol = solve_buchi(&g);
    assert_eq!(
        (0..3).map(|q| sol.rank(q)).collect::<Vec<_>>(),
        vec![Some(2), Some(1), Some(0)]
    );
    assert_eq!(sol.num_layers, 3);
    let g2 = game(
        &[1, 1, 1],
        &[false, false, false],
        &[(0, 0, 1), (1, 0, 2), (2, 0, 2)],
        &[0],
        None,
        Sensors::none(3),
    );
    let s2 = solve_buchi(&g2);
    assert!((0..3).all(|q| s2.rank(q).is_none()));
}

fn guessing(k: u32, sensor_sets: &[&[u32]]) -> Arc<Game> {
    // k look-alike system states; only action i is safe at state i; k: win sink, k+1: loss.
    let mut owner = vec![1u8; k as usize];
    owner.extend([2, 2]);
    let mut acc = vec![false; k as usize];
    acc.extend([true, false]);
    let mut edges = Vec::new();
    for i in 0..k {
        for j in 0..k {
            edges.push((i, j, if i == j { k } else { k + 1 }));
        }
    }
    edges.push((k, 0, k));
    edges.push((k + 1, 0, k + 1));
    let n = k as usize + 2;
    let mut obs = vec![0u32; k as usize];
    obs.extend([1, 2]);
    let sensors = Sensors {
        sensors: sensor_sets
            .iter()
            .enumerate()
            .map(|(i, s)| Sensor {
                name: format!("s{i}"),
                truth: StateSet::from_ids(n, s.iter().copied()),
                enabled: None,
            })
            .collect(),
        ..Sensors::none(n)
    };
    let init: Vec<u32> = (0..k).collect();
    // Only 4 action names are declared by `game`; keep k <= 4.
    game(&owner, &acc, &edges, &init, Some(obs), sensors)
}

#[test]
fn sensing_depths() {
    for (k, sets, expected) in [
        (2u32, vec![&[0u32][..]], Some(1)),
        (4, vec![&[0, 1][..], &[0, 2][..]], Some(2)),
        (4, vec![&[0][..], &[1][..], &[2][..]], Some(3)),
        (3, vec![&[0, 1][..]], None),
    ] {
        let g = guessing(k, &sets);
        let sol = solve_buchi(&g);
        let t = ProgressTables::new(&sol);
        let mut s = SensingStrategy::new(ProgressMode::Paper, 10_000);
        let b: Vec<u32> = (0..k).collect();
        let got = match s.query(&g, &t, &b) {
            SensingAnswer::Sense { depth, .. } => Some(depth),
            SensingAnswer::Unsolvable => None,
            other => panic!("unexpected {other:?}"),
        };
        assert_eq!(got, expected, "k={k}");
    }
}

#[test]
fn beliefs_update_and_reject_impossible_observations() {
    let g = guessing(2, &[&[0]]);
    let b = Belief::initial(&g, 0).unwrap();
    assert_eq!(b.states(), &[0, 1]);
    let b2 = b.revise(&g, 0, true).unwrap();
    assert_eq!(b2.states(), &[0]);
    assert!(matches!(
        Belief::initial(&g, 7),
        Err(Error::ImpossibleObservation { .. })
    ));
    let after = b2.after_action(&g, 0, 1).unwrap();
    assert_eq!(after.states(), &[2]);
    assert!(matches!(
        b2.after_action(&g, 0, 2),
        Err(Error::ImpossibleObservation { .. })
    ));
}

#[test]
fn planner_senses_then_acts_safely_and_closed_loop_is_almost_sure() {
    let g = guessing(4, &[&[0, 1], &[0, 2]]);
    let sol = solve_buchi(&g);
    for truth in 0..4u32 {
        let mut p = Planner::new(&sol, ProgressMode::Paper, truth as u64, 10_000);
        p.reset(0).unwrap();
        let mut used = 0;
        loop {
            match p.decide().unwrap() {
                Decision::Sense { sensor, depth } => {
                    assert!(depth >= 1);
                    used += 1;
                    p.sensed(sensor, g.sensors.is_true(sensor as usize, truth))
                        .unwrap();
                }
                Decision::Act { action, fallback } => {
                    assert!(!fallback);
                    assert_eq!(action, truth);
                    break;
                }
            }
        }
        assert_eq!(used, 2);
    }
    let v = verify(&sol, ProgressMode::Paper, 10_000, 1_000_000).unwrap();
    assert!(v.complete && v.dead_end_free && v.almost_sure == Some(true));
    let blind = guessing(2, &[]);
    let sb = solve_buchi(&blind);
    let vb = verify(&sb, ProgressMode::Paper, 10_000, 1_000_000).unwrap();
    assert!(!vb.dead_end_free && vb.almost_sure == Some(false));
    assert!(vb.counterexample.is_some());
}

#[test]
fn model_errors() {
    let bad = TurnGraph::new(
        vec![Player::System],
        vec![0],
        &[0],
        &[0, 0],
        &[0, 0],
        &[0, 0],
        vec!["a".into()],
        vec![],
    );
    assert!(matches!(bad, Err(Error::DuplicateTransition { .. })));
    let mixed = TurnGraph::new(
        vec![Player::System, Player::Environment],
        vec![0, 0],
        &[0],
        &[],
        &[],
        &[],
        vec![],
        vec![],
    );
    assert!(matches!(mixed, Err(Error::MixedObservation { .. })));
    let empty = TurnGraph::new(
        vec![Player::System],
        vec![0],
        &[],
        &[],
        &[],
        &[],
        vec![],
        vec![],
    );
    assert!(matches!(empty, Err(Error::EmptyInitial)));
    let undeclared = TurnGraph::new(
        vec![Player::System],
        vec![0],
        &[0],
        &[0],
        &[3],
        &[0],
        vec!["a".into()],
        vec![],
    );
    assert!(matches!(undeclared, Err(Error::UnknownAction { .. })));
}

#[test]
fn parallel_attractor_rounds_match_the_single_threaded_ones() {
    use sensynth_core::solve::attractor::{attract_with, Workspace};
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for round in 0..6 {
        let n = 20_000 + round * 3_000;
        let g = random_game(&mut rng, n);
        let target =
            StateSet::from_bools(&(0..n).map(|_| rng.random_bool(0.05)).collect::<Vec<_>>());
        let domain = if round % 2 == 0 {
            StateSet::full(n)
        } else {
            StateSet::from_bools(&(0..n).map(|_| rng.random_bool(0.9)).collect::<Vec<_>>())
        };
        // A full domain is closed, so the lazy counters must give the same result there.
        let closed = round % 2 == 0;
        for player in [Player::System, Player::Environment] {
            let (mut ws1, mut ws2) = (Workspace::default(), Workspace::default());
            let (mut s1, mut s2) = (StateSet::new(0), StateSet::new(0));
            let (mut l1, mut l2) = (Vec::new(), Vec::new());
            let k1 = attract_with(
                &g,
                player,
                &target,
                &domain,
                &mut ws1,
                &mut s1,
                Some(&mut l1),
                false,
                1,
                usize::MAX,
            );
            let k2 = attract_with(
                &g,
                player,
                &target,
                &domain,
                &mut ws2,
                &mut s2,
                Some(&mut l2),
                closed,
                2,
                1,
            );
            assert_eq!(s1, s2);
            assert_eq!(l1, l2);
            assert_eq!(k1, k2);
        }
    }
}

/// A random game with partial observation (two observation classes per owner) and sensors.
fn random_observed_game(rng: &mut ChaCha8Rng, n: usize) -> Arc<Game> {
    let owner: Vec<u8> = (0..n)
        .map(|_| if rng.random_bool(0.5) { 1 } else { 2 })
        .collect();
    let acc: Vec<bool> = (0..n).map(|_| rng.random_bool(0.4)).collect();
    let mut edges = Vec::new();
    for q in 0..n as u32 {
        for a in 0..3u32 {
            if rng.random_bool(0.6) {
                edges.push((q, a, rng.random_range(0..n as u32)));
            }
        }
    }
    let obs: Vec<u32> = owner
        .iter()
        .map(|&o| 2 * rng.random_range(0..2u32) + o as u32)
        .collect();
    let sensors = Sensors {
        sensors: (0..rng.random_range(0..4))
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
        .filter(|&q| owner[q as usize] == 1)
        .take(3)
        .collect();
    let init = if init.is_empty() { vec![0] } else { init };
    game(&owner, &acc, &edges, &init, Some(obs), sensors)
}

/// The verified object is the running object: every decision a planner makes along simulated
/// runs is one of the branches the verifier explored at that (state, belief) configuration.
#[test]
fn planner_decisions_are_branches_of_the_verified_closed_loop() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut checked = 0;
    for round in 0..300 {
        let g = random_observed_game(&mut rng, 3 + round % 9);
        let sol = solve_buchi(&g);
        for mode in [
            ProgressMode::Paper,
            ProgressMode::Rank,
            ProgressMode::Greedy,
            ProgressMode::Fixed,
        ] {
            let mut ctl = Controller::new(&sol, mode, 10_000);
            let cl = explore(&mut ctl, 1_000_000).unwrap();
            if !cl.losing_initial.is_empty() {
                continue;
            }
            let mut p = Planner::new(&sol, mode, round as u64, 10_000);
            let opts = SimOptions {
                steps: 60,
                seed: round as u64,
                initial_state: None,
                record_beliefs: true,
            };
            let t = simulate(&mut p, &mut UniformEnvironment, &opts).unwrap();
            let mut q = t.initial_state;
            let mut b = Belief::initial(&g, g.graph.obs[q as usize]).unwrap();
            for i in 0..t.len() {
                let c = cl
                    .find(q, &b)
                    .expect("a simulated configuration was not explored");
                if t.kind[i] != StepKind::Environment {
                    let choice = cl.choice[cl.belief[c as usize] as usize].as_ref().unwrap();
                    let ok = match (t.kind[i], choice) {
                        (StepKind::Sensing, Choice::Sense { sensor, .. }) => *sensor == t.action[i],
                        (StepKind::System, Choice::Progress(a)) => a.contains(&t.action[i]),
                        (StepKind::System, Choice::Fallback { actions, .. }) => {
                            actions.contains(&t.action[i])
                        }
                        _ => false,
                    };
                    assert!(
                        ok,
                        "round {round} {mode:?} step {i}: {:?} not in {choice:?}",
                        t.kind[i]
                    );
                    checked += 1;
                }
                q = t.state[i];
                let lo = t.belief_offsets[i + 1 - 1] as usize;
                let hi = t.belief_offsets[i + 1] as usize;
                b = Belief::new(t.belief_states[lo..hi].to_vec());
            }
        }
    }
    assert!(checked > 1000, "only {checked} decisions checked");
}

/// A solution travels with its game as bytes and comes back equal.
#[test]
fn solutions_round_trip_through_bytes() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for round in 0..50 {
        let g = random_observed_game(&mut rng, 3 + round % 9);
        let sol = solve_buchi(&g);
        let back = sensynth_core::solve::Solution::from_bytes(&sol.to_bytes()).unwrap();
        assert_eq!(back.win, sol.win);
        assert_eq!(back.game().fingerprint(), g.fingerprint());
        for q in 0..g.num_states() as u32 {
            assert_eq!(back.rank(q), sol.rank(q));
            assert_eq!(back.strategy(q), sol.strategy(q));
        }
        check_solution(&back).unwrap();
    }
    assert!(matches!(
        sensynth_core::solve::Solution::from_bytes(b"{\"game\": 5}"),
        Err(Error::Format { .. })
    ));
}
