//! The simulator: runs a [`Planner`] against an environment for N steps and records a trace.
//!
//! A step is one sensing action, one physical system action or one environment move, as in the
//! paper. The true initial state is drawn uniformly from the initial states (or given); every
//! random choice (initial state, environment, planner) comes from the seed, so the same seed
//! gives the same trace (decision times aside).
//!
//! Noisy sensors: the answer of a sensor with an error model is drawn from its likelihood at
//! the true state, from its own stream of the seed (stream 2; the environment draws from
//! stream 1, the planner from its own seed), so a run whose sensors are exact draws nothing
//! //! more and is the same run as before. Delays count *rounds*: a round is one physical system
//! action followed by the environment's moves up to the next system turn. The answer to a
//! query made at the system turn of round t is handed to the planner, with its age d, at the
//! system turn of round t + d, before that turn's first decision (d = 1: the next system turn,
//! d = 2: the one after; the sensing steps of a turn do not advance the clock).
//!
//! Crashes: a crash is a physical step after which the true state is outside Win₁ (a doomed
//! state of the product, after a violation of a safety part such as `G !crash`, is never in
//! Win₁) while it was inside before, or a step at which the planner's action (or sensor) is
//! not enabled at the true state (the run then stops). The trace counts them with the risk the
//! planner booked ([`crate::planner::RiskLedger`]).

use crate::composite::StepKind;
use crate::error::{Error, Result};
use crate::game::{Game, Player};
use crate::planner::{Decision, Planner};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

/// How the environment chooses its moves.
pub trait Environment {
    /// The environment action id to play at environment state `q`, or `None` to stop.
    fn choose(&mut self, game: &Game, q: u32, rng: &mut ChaCha8Rng) -> Result<Option<u32>>;
}

/// Uniformly random among the enabled environment actions.
pub struct UniformEnvironment;

impl Environment for UniformEnvironment {
    fn choose(&mut self, game: &Game, q: u32, rng: &mut ChaCha8Rng) -> Result<Option<u32>> {
        let g = &game.graph.graph;
        let r = g.edges(q);
        if r.is_empty() {
            return Ok(None);
        }
        Ok(Some(g.action(r.start + rng.random_range(0..r.len()))))
    }
}

/// The move of the random state `q` drawn by its probabilities (inverse CDF over its row;
/// uniform rows draw like [`UniformEnvironment`]); `None` if it has no move.
pub fn random_move(game: &Game, q: u32, rng: &mut ChaCha8Rng) -> Option<u32> {
    let g = &game.graph.graph;
    let r = g.edges(q);
    if r.is_empty() {
        return None;
    }
    let has_prob = game.graph.prob.is_some()
        || game
            .origin
            .as_ref()
            .is_some_and(|o| o.arena.graph.prob.is_some());
    if !has_prob {
        return Some(g.action(r.start + rng.random_range(0..r.len())));
    }
    let u: f64 = rng.random();
    let mut acc = 0.0;
    for e in r.clone() {
        acc += game.probability(q, e);
        if u < acc {
            return Some(g.action(e));
        }
    }
    // Rounding left u above the last partial sum.
    Some(g.action(r.end - 1))
}

/// Greedy on a score per game state: moves to a successor of least score (for example the
/// distance between the Wumpus and the robot), ties broken uniformly.
pub struct GreedyEnvironment {
    /// Score of every game state.
    pub score: Vec<i64>,
}

impl Environment for GreedyEnvironment {
    fn choose(&mut self, game: &Game, q: u32, rng: &mut ChaCha8Rng) -> Result<Option<u32>> {
        let g = &game.graph.graph;
        if self.score.len() != game.num_states() {
            return Err(Error::LengthMismatch {
                what: "environment score".into(),
                expected: game.num_states(),
                got: self.score.len(),
            });
        }
        // One pass over the row (an implicit product computes each target once).
        let row: Vec<(u32, i64)> = g
            .out(q)
            .map(|(_, a, d)| (a, self.score[d as usize]))
            .collect();
        let Some(best) = row.iter().map(|&(_, s)| s).min() else {
            return Ok(None);
        };
        let ties: Vec<u32> = row
            .iter()
            .filter(|&&(_, s)| s == best)
            .map(|&(a, _)| a)
            .collect();
        Ok(Some(ties[rng.random_range(0..ties.len())]))
    }
}

/// A recorded run, one entry per step.
#[derive(Clone, Debug, Default)]
pub struct Trace {
    /// Step kind.
    pub kind: Vec<StepKind>,
    /// Sensor index for sensing steps, action id otherwise.
    pub action: Vec<u32>,
    /// Sensor answer for sensing steps.
    pub value: Vec<Option<bool>>,
    /// Belief size after the step.
    pub belief_size: Vec<u32>,
    /// True state after the step.
    pub state: Vec<u32>,
    /// Is the true state after the step in F?
    pub in_f: Vec<bool>,
    /// Decision time in nanoseconds (0 for environment steps).
    pub decision_ns: Vec<u64>,
    /// Was the step the dead-end fallback?
    pub fallback: Vec<bool>,
    /// f_S's reported depth at the first sensing step of each sensing phase, with the
    /// number of sensing steps that phase used: (reported, used).
    pub sensing_phases: Vec<(u32, u32)>,
    /// With belief recording: the belief after step i is
    /// `belief_states[belief_offsets[i]..belief_offsets[i+1]]`.
    pub belief_offsets: Vec<u64>,
    /// Recorded belief states (see `belief_offsets`).
    pub belief_states: Vec<u32>,
    /// The answer of each sensing step (drawn at the query, even when it arrives late).
    pub answer: Vec<Option<u32>>,
    /// Steps at which a crash happened (see the module docs).
    pub crash_steps: Vec<u32>,
    /// Risk bound the planner booked during the run (0 on an exact game).
    pub risk_bound: f64,
    /// Posterior weight the planner left outside the sets it acted on (0 on an exact game).
    pub risk_spent: f64,
    /// Late answers handed to the planner.
    pub late_answers: u32,
    /// Decisions that waited for a late answer.
    pub waits: u64,
    /// Decisions taken by the noisy rule's fallback.
    pub noisy_fallbacks: u64,
    /// The true initial state.
    pub initial_state: u32,
    /// Why the run stopped before N steps, if it did.
    pub stopped: Option<String>,
}

/// Options of one simulation run.
#[derive(Clone, Debug, Default)]
pub struct SimOptions {
    /// Number of steps.
    pub steps: usize,
    /// Seed of the initial-state draw and the environment (the planner has its own seed).
    pub seed: u64,
    /// The true initial state (default: drawn uniformly from the initial states).
    pub initial_state: Option<u32>,
    /// Record the belief after every step.
    pub record_beliefs: bool,
}

/// Run `planner` against `env` on the planner's game, as `opts` says.
pub fn simulate(
    planner: &mut Planner,
    env: &mut dyn Environment,
    opts: &SimOptions,
) -> Result<Trace> {
    let game = planner.game().clone();
    let game: &Game = &game;
    let SimOptions {
        steps,
        seed,
        initial_state,
        record_beliefs,
    } = *opts;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(1);
    let mut noise = ChaCha8Rng::seed_from_u64(seed);
    noise.set_stream(2);
    let sol = planner.solution().clone();
    let ledger0 = planner.ledger().cloned().unwrap_or_default();
    // Late answers: (due round, sensor, answer, round of the query).
    let mut late: Vec<(u64, u32, u32, u64)> = Vec::new();
    // Rounds so far: physical system actions.
    let mut rounds: u64 = 0;
    let init = &game.graph.initial;
    let mut q = match initial_state {
        Some(q) => {
            if !init.contains(&q) {
                return Err(Error::invalid(format!(
                    "simulate(): state {q} is not an initial state"
                )));
            }
            q
        }
        None => init[rng.random_range(0..init.len())],
    };
    planner.reset(game.graph.obs[q as usize])?;
    let mut t = Trace {
        initial_state: q,
        ..Default::default()
    };
    if record_beliefs {
        t.belief_offsets.push(0);
    }
    let mut phase: Option<(u32, u32)> = None;
    let g = &game.graph.graph;
    while t.kind.len() < steps {
        match game.owner(q) {
            Player::System => {
                deliver(planner, &mut late, rounds, &mut t)?;
                let t0 = Instant::now();
                let d = planner.decide();
                let dt = t0.elapsed().as_nanos() as u64;
                let d = match d {
                    Ok(d) => d,
                    Err(Error::DeadEnd { belief }) => {
                        t.stopped =
                            Some(format!("dead end with empty allow(B) at belief {belief:?}"));
                        break;
                    }
                    Err(e) => return Err(e),
                };
                match d {
                    Decision::Sense { sensor, depth } => {
                        let i = sensor as usize;
                        if !game.sensors.is_enabled(i, q) {
                            t.crash_steps.push(t.kind.len() as u32);
                            t.stopped = Some(format!(
                                "sensor {sensor} is not enabled at the true state {q}: the planner sensed on a credible set without it (a crash)"
                            ));
                            break;
                        }
                        let answer = match game.sensors.error(i) {
                            Some(e) if !e.is_exact() => draw_answer(game, i, q, &mut noise),
                            _ => u32::from(game.sensors.is_true(i, q)),
                        };
                        let delay = game.sensors.delay(i);
                        if delay == 0 {
                            planner.sensed_answer(sensor, answer, 0)?;
                        } else {
                            late.push((rounds + u64::from(delay), sensor, answer, rounds));
                        }
                        let p = phase.get_or_insert((depth, 0));
                        p.1 += 1;
                        t.push(
                            StepKind::Sensing,
                            sensor,
                            (game.sensors.num_answers(i) == 2).then_some(answer == 1),
                            planner.belief()?.len(),
                            q,
                            game,
                            dt,
                            false,
                        );
                        t.answer.push(Some(answer));
                        t.record(planner, record_beliefs)?;
                    }
                    Decision::Act { action, fallback } => {
                        if let Some(p) = phase.take() {
                            t.sensing_phases.push(p);
                        }
                        let Some(nq) = g.successor(q, action) else {
                            t.crash_steps.push(t.kind.len() as u32);
                            t.stopped = Some(if fallback || !planner.is_noisy() {
                                format!("the fallback action {action} is not enabled at the true state {q}")
                            } else {
                                format!("the action {action} is not enabled at the true state {q}: the planner acted on a credible set without it (a crash)")
                            });
                            break;
                        };
                        let was = sol.is_winning(q);
                        q = nq;
                        planner.acted(action, game.graph.obs[q as usize])?;
                        rounds += 1;
                        t.push(
                            StepKind::System,
                            action,
                            None,
                            planner.belief()?.len(),
                            q,
                            game,
                            dt,
                            fallback,
                        );
                        t.answer.push(None);
                        if was && !sol.is_winning(q) {
                            t.crash_steps.push(t.kind.len() as u32 - 1);
                        }
                        t.record(planner, record_beliefs)?;
                    }
                }
            }
            who @ (Player::Environment | Player::Random) => {
                if game.is_doomed(q) {
                    t.stopped = Some(format!("the play is lost at state {q} (doomed: the automaton is in a rejecting sink)"));
                    break;
                }
                // Nature moves by its probabilities; the environment policy drives only the
                // adversary's states.
                let choice = if who == Player::Random {
                    random_move(game, q, &mut rng)
                } else {
                    env.choose(game, q, &mut rng)?
                };
                let Some(a) = choice else {
                    t.stopped = Some(format!("the environment has no move at state {q}"));
                    break;
                };
                let Some(nq) = g.successor(q, a) else {
                    return Err(Error::invalid(format!(
                        "the environment chose action {a}, not enabled at state {q}"
                    )));
                };
                let was = sol.is_winning(q);
                q = nq;
                planner.env_moved(game.graph.obs[q as usize])?;
                t.push(
                    StepKind::Environment,
                    a,
                    None,
                    planner.belief()?.len(),
                    q,
                    game,
                    0,
                    false,
                );
                t.answer.push(None);
                if was && !sol.is_winning(q) {
                    t.crash_steps.push(t.kind.len() as u32 - 1);
                }
                t.record(planner, record_beliefs)?;
            }
        }
    }
    if let Some(p) = phase.take() {
        t.sensing_phases.push(p);
    }
    if let Some(l) = planner.ledger() {
        t.risk_bound = l.risk_bound - ledger0.risk_bound;
        t.risk_spent = l.risk_spent - ledger0.risk_spent;
        t.waits = l.waits - ledger0.waits;
        t.noisy_fallbacks = l.fallbacks - ledger0.fallbacks;
    }
    Ok(t)
}

/// An answer of sensor `i` at state `q`, drawn from its likelihood (inverse CDF).
fn draw_answer(game: &Game, i: usize, q: u32, rng: &mut ChaCha8Rng) -> u32 {
    let k = game.sensors.num_answers(i);
    let u: f64 = rng.random();
    let mut acc = 0.0;
    let mut last = 0;
    for j in 0..k {
        let p = game.sensors.likelihood(i, q, j);
        if p > 0.0 {
            last = j;
            acc += p;
            if u < acc {
                return j;
            }
        }
    }
    // Rounding left u above the sum: the last possible answer.
    last
}

/// Hand the planner the late answers due at round `now` (at its system turn), in query order.
fn deliver(
    planner: &mut Planner,
    late: &mut Vec<(u64, u32, u32, u64)>,
    now: u64,
    t: &mut Trace,
) -> Result<()> {
    if late.is_empty() {
        return Ok(());
    }
    let mut i = 0;
    while i < late.len() {
        let (due, sensor, answer, asked) = late[i];
        if due <= now {
            late.remove(i);
            planner.sensed_answer(sensor, answer, (now - asked) as u32)?;
            t.late_answers += 1;
        } else {
            i += 1;
        }
    }
    Ok(())
}

impl Trace {
    #[allow(clippy::too_many_arguments)]
    fn push(
        &mut self,
        k: StepKind,
        a: u32,
        v: Option<bool>,
        bsize: usize,
        q: u32,
        game: &Game,
        ns: u64,
        fb: bool,
    ) {
        self.kind.push(k);
        self.action.push(a);
        self.value.push(v);
        self.belief_size.push(bsize as u32);
        self.state.push(q);
        self.in_f.push(game.accepting.contains(q as usize));
        self.decision_ns.push(ns);
        self.fallback.push(fb);
    }

    fn record(&mut self, planner: &Planner, on: bool) -> Result<()> {
        if on {
            self.belief_states
                .extend_from_slice(planner.belief()?.states());
            self.belief_offsets.push(self.belief_states.len() as u64);
        }
        Ok(())
    }

    /// Number of crashes.
    pub fn crashes(&self) -> usize {
        self.crash_steps.len()
    }

    /// Number of steps.
    pub fn len(&self) -> usize {
        self.kind.len()
    }

    /// No steps?
    pub fn is_empty(&self) -> bool {
        self.kind.is_empty()
    }
}
