//! Tests of the noisy rule: zero noise is the composite strategy, the posterior against a
//! direct computation, late answers against answers applied in order, validation.

use super::*;
use crate::belief::Belief;
use crate::game::sensors::{ErrorModel, Likelihood};
use crate::planner::Planner;
use crate::progress::ProgressMode;
use crate::sim::{simulate, SimOptions, Trace, UniformEnvironment};
use crate::solve::solve_buchi;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const MODES: [ProgressMode; 4] = [
    ProgressMode::Paper,
    ProgressMode::Rank,
    ProgressMode::Greedy,
    ProgressMode::Fixed,
];

/// A random game with two observations per player and one to four sensors.
fn random_game(rng: &mut ChaCha8Rng, n: usize) -> Arc<Game> {
    crate::testing::random_observed_game(rng, n, 0.7, 1..5, 4)
}

fn with_rates(game: &Game, fp: f64, fneg: f64, delay: u32) -> Arc<Game> {
    let errors = vec![ErrorModel::rates(fp, fneg, delay); game.sensors.len()];
    Arc::new(game.with_sensors(game.sensors.with_errors(errors).unwrap()))
}

/// The columns of a trace that the planner and the environment decide.
fn key(t: &Trace) -> impl PartialEq + std::fmt::Debug {
    (
        t.kind.clone(),
        t.action.clone(),
        t.value.clone(),
        t.state.clone(),
        t.belief_size.clone(),
        t.fallback.clone(),
        t.sensing_phases.clone(),
        t.stopped.clone(),
        t.initial_state,
    )
}

fn run(p: &mut Planner, seed: u64) -> crate::Result<Trace> {
    let opts = SimOptions {
        steps: 60,
        seed,
        ..Default::default()
    };
    simulate(p, &mut UniformEnvironment, &opts)
}

/// Zero noise is today's planner: the weighted rule forced on an exact game with δ = 0 and
/// an unbounded budget, and a game with explicit zero error models, make every decision of
/// the composite strategy, with the same draws, on hundreds of random games in every mode.
#[test]
fn zero_noise_is_the_composite_strategy() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut compared = 0;
    for round in 0..300 {
        let g = random_game(&mut rng, 3 + round % 12);
        let zero = with_rates(&g, 0.0, 0.0, 0);
        let sol = solve_buchi(&g);
        let sol0 = solve_buchi(&zero);
        for mode in MODES {
            for seed in 0..3 {
                let mut exact = Planner::new(&sol, mode, seed, 10_000);
                let mut forced = Planner::new(&sol, mode, seed, 10_000);
                forced
                    .set_noise(NoiseOptions {
                        risk: 0.0,
                        reading_budget: u32::MAX,
                        force: true,
                        ..Default::default()
                    })
                    .unwrap();
                assert!(forced.is_noisy());
                let mut explicit = Planner::new(&sol0, mode, seed, 10_000);
                assert!(!explicit.is_noisy());
                let a = run(&mut exact, seed);
                let b = run(&mut forced, seed);
                let c = run(&mut explicit, seed);
                match (&a, &b, &c) {
                    (Ok(a), Ok(b), Ok(c)) => {
                        assert_eq!(key(a), key(b), "round {round} {mode:?} seed {seed}");
                        assert_eq!(key(a), key(c), "round {round} {mode:?} seed {seed}");
                        assert_eq!(exact.dead_ends, forced.dead_ends);
                        assert_eq!(b.risk_bound, 0.0);
                        assert_eq!(a.crash_steps, b.crash_steps);
                        compared +=
                            usize::from(a.kind.contains(&crate::composite::StepKind::Sensing));
                    }
                    (Err(a), Err(b), Err(c)) => {
                        assert_eq!(a.to_string(), b.to_string());
                        assert_eq!(a.to_string(), c.to_string());
                    }
                    _ => panic!("round {round} {mode:?}: {a:?} / {b:?} / {c:?}"),
                }
            }
        }
    }
    assert!(compared > 100, "only {compared} runs sensed");
}

/// The posterior after a random sequence of inputs equals a direct computation of Bayes' law
/// over all states (a vector of n weights, no support bookkeeping), and its support is the
/// exact belief's (noisy answers remove nothing).
#[test]
fn posterior_matches_a_direct_computation() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut steps = 0;
    for round in 0..300 {
        let g0 = random_game(&mut rng, 3 + round % 12);
        let (fp, fneg) = (rng.random_range(0.0..0.4), rng.random_range(0.0..0.4));
        let g = with_rates(&g0, fp, fneg, 0);
        let n = g.num_states();
        let q0 = g.graph.initial[0];
        let Ok(b0) = Belief::initial(&g, g.graph.obs[q0 as usize]) else {
            continue;
        };
        let mut p = Posterior::uniform(&b0);
        let mut exact = b0.clone();
        let mut w = vec![0.0; n];
        for &q in b0.states() {
            w[q as usize] = 1.0 / b0.len() as f64;
        }
        let gr = &g.graph.graph;
        for _ in 0..20 {
            let q = p.states()[rng.random_range(0..p.len())];
            if g.owner(q) == Player::System && rng.random_bool(0.5) {
                let i = rng.random_range(0..g.sensors.len());
                let ans = rng.random_range(0..2u32);
                p = p.after_reading(&g, i, ans).unwrap();
                for (x, wx) in w.iter_mut().enumerate() {
                    *wx *= g.sensors.likelihood(i, x as u32, ans);
                }
            } else {
                let r = gr.edges(q);
                if r.is_empty() {
                    break;
                }
                let e = rng.random_range(r);
                let d = gr.dst(e);
                let o = g.graph.obs[d as usize];
                let mut nw = vec![0.0; n];
                if g.owner(q) == Player::System {
                    let a = gr.action(e);
                    p = p.after_action(&g, a, o).unwrap();
                    exact = exact.after_action(&g, a, o).unwrap();
                    for x in 0..n as u32 {
                        if let Some(y) = gr.successor(x, a) {
                            nw[y as usize] += w[x as usize];
                        }
                    }
                } else {
                    p = p.after_env_move(&g, &EnvModel::Uniform, o).unwrap();
                    exact = exact.after_env_move(&g, o).unwrap();
                    for x in 0..n as u32 {
                        let rx = gr.edges(x);
                        for e2 in rx.clone() {
                            nw[gr.dst(e2) as usize] += w[x as usize] / rx.len() as f64;
                        }
                    }
                }
                for (y, wy) in nw.iter_mut().enumerate() {
                    if g.graph.obs[y] != o {
                        *wy = 0.0;
                    }
                }
                w = nw;
            }
            let total: f64 = w.iter().sum();
            if fp > 0.0 && fneg > 0.0 {
                assert_eq!(p.states(), exact.states(), "round {round}");
            }
            for (&q, &pq) in p.states().iter().zip(p.weights()) {
                assert!((pq - w[q as usize] / total).abs() < 1e-9, "round {round}");
            }
            let listed: f64 = p.states().iter().map(|&q| w[q as usize]).sum();
            assert!(
                (listed - total).abs() < 1e-9 * total.max(1.0),
                "round {round}"
            );
            steps += 1;
        }
    }
    assert!(steps > 2000);
}

/// The credible set is a shortest prefix of the weight order with weight ≥ 1 − δ: dropping
/// its lightest state leaves less than 1 − δ, and no set of its size weighs more.
#[test]
fn credible_sets_are_minimal() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..2000 {
        let n = rng.random_range(1..12);
        let states: Vec<u32> = (0..n as u32).map(|i| 3 * i + 1).collect();
        let weights: Vec<f64> = (0..n).map(|_| rng.random_range(0.01..1.0)).collect();
        let p = Posterior::new(states, weights).unwrap();
        let delta = [0.0, 0.01, 0.1, 0.3, 0.6][rng.random_range(0..5)];
        let (c, mass) = p.credible(delta);
        assert!((mass - p.mass(&c)).abs() < 1e-12);
        assert!(mass >= 1.0 - delta - 1e-9);
        let mut ws: Vec<f64> = p.weights().to_vec();
        ws.sort_by(|a, b| b.total_cmp(a));
        let best: f64 = ws[..c.len()].iter().sum();
        assert!(
            (best - mass).abs() < 1e-12,
            "a heavier set of the same size"
        );
        if c.len() > 1 {
            assert!(ws[..c.len() - 1].iter().sum::<f64>() < 1.0 - delta - 1e-12);
        }
    }
}

/// A physical input (action or `None` for the environment, observation), or a reading.
type LogEntry = std::result::Result<(Option<u32>, u32), (usize, u32)>;

/// A late answer gives the posterior that the same answer, applied when it was asked for,
/// and the later inputs give (history re-applied vs recomputed from scratch).
#[test]
fn late_answers_equal_answers_in_order() {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let mut checked = 0;
    for round in 0..300 {
        let g0 = random_game(&mut rng, 3 + round % 12);
        let g = with_rates(&g0, 0.2, 0.1, 3);
        let q0 = g.graph.initial[0];
        let Ok(b0) = Belief::initial(&g, g.graph.obs[q0 as usize]) else {
            continue;
        };
        let p0 = Posterior::uniform(&b0);
        let mut h = History::new(p0.clone(), 3, EnvModel::Uniform);
        // The inputs in true order: Ok(physical (action or None for env, obs)), Err(reading).
        let mut log: Vec<LogEntry> = Vec::new();
        let mut q = q0;
        let gr = &g.graph.graph;
        for _ in 0..12 {
            if g.owner(q) == Player::System && rng.random_bool(0.4) {
                let i = rng.random_range(0..g.sensors.len());
                let ans = rng.random_range(0..2u32);
                // Deliver it 0 to 3 rounds late: insert it in the log at its query.
                let age = rng.random_range(0..4u32).min(h.now() as u32);
                // The query happened `age` rounds ago, at the system turn ended by the
                // age-th system action counted back: just before that action in the log.
                let mut seen = 0;
                let mut pos = log.len();
                while seen < age {
                    pos -= 1;
                    if matches!(log[pos], Ok((Some(_), _))) {
                        seen += 1;
                    }
                }
                // Readings of that step that came after it are fine: answers commute.
                if h.read(&g, i as u32, ans, age).is_ok() {
                    log.insert(pos, Err((i, ans)));
                }
                continue;
            }
            let r = gr.edges(q);
            if r.is_empty() {
                break;
            }
            let e = rng.random_range(r);
            let d = gr.dst(e);
            let o = g.graph.obs[d as usize];
            if g.owner(q) == Player::System {
                h.act(&g, gr.action(e), o).unwrap();
                log.push(Ok((Some(gr.action(e)), o)));
            } else {
                h.env_moved(&g, o).unwrap();
                log.push(Ok((None, o)));
            }
            q = d;
        }
        let mut p = p0;
        for x in &log {
            p = match *x {
                Ok((Some(a), o)) => p.after_action(&g, a, o).unwrap(),
                Ok((None, o)) => p.after_env_move(&g, &EnvModel::Uniform, o).unwrap(),
                Err((i, ans)) => p.after_reading(&g, i, ans).unwrap(),
            };
        }
        assert_eq!(p.states(), h.current().states(), "round {round}");
        for (a, b) in p.weights().iter().zip(h.current().weights()) {
            assert!((a - b).abs() < 1e-9, "round {round}");
        }
        checked += usize::from(log.iter().any(|x| x.is_err()));
    }
    assert!(checked > 50);
}

/// Error models are validated, and reading an answer too late is refused.
#[test]
fn validation() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let g = random_game(&mut rng, 6);
    let k = g.sensors.len();
    let bad = |e: ErrorModel| g.sensors.with_errors(vec![e; k]).unwrap_err().to_string();
    assert!(bad(ErrorModel::rates(1.0, 0.0, 0)).contains("not in [0, 1)"));
    assert!(bad(ErrorModel::rates(-0.1, 0.0, 0)).contains("not in [0, 1)"));
    assert!(bad(ErrorModel::rates(0.5, 0.5, 0)).contains("below 1"));
    assert!(bad(ErrorModel::rates(0.1, 0.1, 1000)).contains("delay"));
    let table = |answers, table| ErrorModel {
        likelihood: Likelihood::Table { answers, table },
        delay: 0,
    };
    let n = g.sensors.num_truth_keys;
    assert!(bad(table(2, vec![0.5; 2 * n - 1])).contains("entries"));
    assert!(bad(table(2, vec![0.6; 2 * n])).contains("sums to"));
    assert!(bad(table(1, vec![1.0; n])).contains("answers"));
    let ok = g
        .sensors
        .with_errors(vec![table(3, [0.2, 0.3, 0.5].repeat(n)); k])
        .unwrap();
    assert_eq!(ok.num_answers(0), 3);
    assert!((ok.likelihood(0, 0, 2) - 0.5).abs() < 1e-15);
    assert!(g.sensors.with_errors(vec![]).is_err());
    let opts = |risk| NoiseOptions {
        risk,
        ..Default::default()
    };
    assert!(opts(1.0).check(&g).is_err());
    assert!(opts(-0.5).check(&g).is_err());
    let w = NoiseOptions {
        env: EnvModel::Weights(Arc::new(vec![1.0; 1])),
        ..Default::default()
    };
    assert!(w.check(&g).is_err() || g.num_edges() == 1);
}
