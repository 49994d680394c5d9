//! The online planner (the paper's Algorithm PlanningWithSensingActions): the composite
//! strategy ([`crate::composite`]) sampled along one run.
//!
//! At each system turn the planner asks [`Controller::choose`] for the choices at its belief
//! and takes one: the sensing action, or an action drawn uniformly from the progress support
//! or (at a dead end, recorded with the belief) from allow(B). With allow(B) empty it stops
//! with [`Error::DeadEnd`]. Every random choice draws from one seeded ChaCha8 stream.
//!
//! On a game with a noisy or delayed sensor the planner also keeps a posterior over its
//! belief and decides by the risk-bounded rule of [`crate::noisy`]: act with f_P on the
//! credible set C_δ, else sense with f_S(C_δ) within a reading budget, else the documented
//! fallback; every physical decision adds its risk to a [`RiskLedger`]. On a game whose
//! sensors are all perfect and instantaneous none of this runs: the decisions, and the
//! random draws, are the composite strategy's.

use crate::belief::Belief;
use crate::composite::{Choice, Controller, DeadEndReason};
use crate::error::{Error, Result};
use crate::game::{Game, Player};
use crate::noisy::{History, NoiseOptions, Posterior};
use crate::progress::ProgressMode;
use crate::sensing::{SensingAnswer, SensingStrategy};
use crate::solve::Solution;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;

pub use crate::composite::DEFAULT_SENSING_BUDGET;

/// Most beliefs followed by the staleness forecast of a delayed query batch.
pub const FORECAST_CAP: usize = 256;

/// What the planner wants to do next.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Decision {
    /// Apply sensing action `sensor`; `depth` is f_S's worst-case count from this belief.
    Sense {
        /// Sensor index.
        sensor: u32,
        /// Worst-case number of sensing actions still needed.
        depth: u32,
    },
    /// Apply physical action `action`; `fallback` when chosen by the dead-end fallback.
    Act {
        /// System action id.
        action: u32,
        /// Was this the dead-end fallback?
        fallback: bool,
    },
}

/// A belief where f_P and f_S were both undefined.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DeadEnd {
    /// The belief.
    pub belief: Vec<u32>,
    /// Why.
    pub reason: DeadEndReason,
}

/// The risk taken by the noisy decision rule so far (see [`crate::noisy`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RiskLedger {
    /// Physical decisions.
    pub decisions: u64,
    /// Σ of the bound of each decision: δ when acting on C_δ (or waiting on it), the weight
    /// left outside the set acted on at a fallback.
    pub risk_bound: f64,
    /// Σ of the posterior weight left outside the set acted on (≤ `risk_bound`).
    pub risk_spent: f64,
    /// Decisions taken by the fallback (reading budget spent, or f_S undefined on C_δ).
    pub fallbacks: u64,
    /// Decisions that waited (an action of allow(C_δ)) for a late answer.
    pub waits: u64,
    /// Readings asked for.
    pub readings: u64,
}

/// How a noisy decision was reached.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum NoisyKind {
    Credible,
    Wait,
    Fallback,
}

/// The state of the noisy rule.
#[derive(Clone, Debug)]
struct Noisy {
    opts: NoiseOptions,
    history: Option<History>,
    /// Readings since the last physical step.
    readings: u32,
    /// Late answers awaited: (sensor, round of the query).
    pending: Vec<(u32, u64)>,
    /// The queries still to issue this round (see [`Planner::plan_batch`]), with the round
    /// they were planned for; cleared by any new input.
    batch: Option<(u64, Vec<u32>)>,
    ledger: RiskLedger,
}

/// The online planner over a solved game.
#[derive(Clone, Debug)]
pub struct Planner {
    controller: Controller,
    rng: ChaCha8Rng,
    belief: Option<Belief>,
    noisy: Option<Noisy>,
    /// Dead ends met so far.
    pub dead_ends: Vec<DeadEnd>,
}

impl Planner {
    /// A planner over `sol` (and its game) with progress mode `mode`, seeded randomness and a
    /// sensing node budget.
    pub fn new(sol: &Solution, mode: ProgressMode, seed: u64, sensing_budget: u64) -> Planner {
        Planner::with_controller(Controller::new(sol, mode, sensing_budget), seed)
    }

    /// A planner sampling `controller`.
    pub fn with_controller(controller: Controller, seed: u64) -> Planner {
        let noisy = (!controller.game().sensors.is_exact()).then(|| Noisy {
            opts: NoiseOptions::default(),
            history: None,
            readings: 0,
            pending: Vec::new(),
            batch: None,
            ledger: RiskLedger::default(),
        });
        Planner {
            controller,
            rng: ChaCha8Rng::seed_from_u64(seed),
            belief: None,
            noisy,
            dead_ends: Vec::new(),
        }
    }

    /// Set the options of the noisy rule (validated against the game); a run in progress
    /// must be reset. On a game whose sensors are all perfect and instantaneous they are
    /// checked and have no effect unless `force` is set: the support is then certain and the
    /// planner takes no risk.
    pub fn set_noise(&mut self, opts: NoiseOptions) -> Result<()> {
        opts.check(self.game())?;
        if self.noisy.is_none() && opts.force {
            self.noisy = Some(Noisy {
                opts: opts.clone(),
                history: None,
                readings: 0,
                pending: Vec::new(),
                batch: None,
                ledger: RiskLedger::default(),
            });
        }
        if let Some(n) = &mut self.noisy {
            if !opts.force && self.controller.game().sensors.is_exact() {
                self.noisy = None;
            } else {
                n.opts = opts;
                n.history = None;
            }
            self.belief = None;
        }
        Ok(())
    }

    /// Does the planner run the noisy rule (the game has a noisy or delayed sensor)?
    pub fn is_noisy(&self) -> bool {
        self.noisy.is_some()
    }

    /// The options of the noisy rule (`None` on an exact game).
    pub fn noise(&self) -> Option<&NoiseOptions> {
        self.noisy.as_ref().map(|n| &n.opts)
    }

    /// The risk taken so far by the noisy rule (`None` on an exact game).
    pub fn ledger(&self) -> Option<&RiskLedger> {
        self.noisy.as_ref().map(|n| &n.ledger)
    }

    /// The posterior over the belief (`None` on an exact game or before `reset`).
    pub fn posterior(&self) -> Option<&Posterior> {
        self.noisy
            .as_ref()
            .and_then(|n| n.history.as_ref())
            .map(History::current)
    }

    /// Late answers awaited: (sensor, rounds since the query).
    pub fn pending(&self) -> Vec<(u32, u64)> {
        match &self.noisy {
            Some(Noisy {
                history: Some(h),
                pending,
                ..
            }) => pending.iter().map(|&(s, t)| (s, h.now() - t)).collect(),
            _ => Vec::new(),
        }
    }

    fn start_noisy(&mut self, p: Posterior) {
        let window = self.game().sensors.max_delay();
        if let Some(n) = &mut self.noisy {
            n.history = Some(History::new(p, window, n.opts.env.clone()));
            n.readings = 0;
            n.pending.clear();
            n.batch = None;
        }
    }

    /// The game.
    pub fn game(&self) -> &Arc<Game> {
        self.controller.game()
    }

    /// The solution.
    pub fn solution(&self) -> &Solution {
        self.controller.solution()
    }

    /// The composite strategy the planner samples.
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// Mutable access to the composite strategy (its sensing cache).
    pub fn controller_mut(&mut self) -> &mut Controller {
        &mut self.controller
    }

    /// The progress mode.
    pub fn mode(&self) -> ProgressMode {
        self.controller.mode()
    }

    /// The sensing strategy and its cache.
    pub fn sensing(&self) -> &SensingStrategy {
        self.controller.sensing()
    }

    /// The current belief.
    pub fn belief(&self) -> Result<&Belief> {
        self.belief
            .as_ref()
            .ok_or_else(|| Error::invalid("the planner has no belief yet: call reset(obs) first"))
    }

    /// Start a run: B₀ = the initial states with observation `obs`. Every state of B₀ must be
    /// in Win₁ (else f_P is undefined forever): the error names the losing ones.
    pub fn reset(&mut self, obs: u32) -> Result<()> {
        let b = Belief::initial(self.game(), obs)?;
        let sol = self.controller.solution();
        let losing: Vec<u32> = b
            .states()
            .iter()
            .copied()
            .filter(|&q| !sol.is_winning(q))
            .collect();
        if !losing.is_empty() {
            return Err(Error::invalid(format!(
                "reset(): the initial belief holds states outside Win1 (the system cannot win from them even with complete information): {losing:?}"
            )));
        }
        self.start_noisy(Posterior::uniform(&b));
        self.belief = Some(b);
        Ok(())
    }

    /// Start from an explicit belief (for replays and verification); the posterior, on a
    /// noisy game, is uniform over it.
    pub fn set_belief(&mut self, belief: Belief) {
        self.start_noisy(Posterior::uniform(&belief));
        self.belief = Some(belief);
    }

    /// Start from an explicit posterior (a noisy game; on an exact game only its support
    /// matters).
    pub fn set_posterior(&mut self, p: Posterior) {
        let b = p.belief();
        self.start_noisy(p);
        self.belief = Some(b);
    }

    /// The next decision at a system turn, drawn from [`Controller::choose`] (on a noisy
    /// game, by the risk-bounded rule of [`crate::noisy`]).
    pub fn decide(&mut self) -> Result<Decision> {
        if self.noisy.is_some() {
            return self.decide_noisy();
        }
        let b = self
            .belief
            .as_ref()
            .ok_or_else(|| Error::invalid("decide(): call reset(obs) first"))?;
        let (actions, fallback) = match self.controller.choose(b)? {
            Choice::Sense { sensor, depth } => return Ok(Decision::Sense { sensor, depth }),
            Choice::Progress(support) => (support, false),
            Choice::Fallback { actions, reason } => {
                self.dead_ends.push(DeadEnd {
                    belief: b.states().to_vec(),
                    reason,
                });
                (actions, true)
            }
            Choice::Stuck { reason } => {
                let belief = b.states().to_vec();
                self.dead_ends.push(DeadEnd {
                    belief: belief.clone(),
                    reason,
                });
                return Err(Error::DeadEnd { belief });
            }
        };
        let action = actions[self.rng.random_range(0..actions.len())];
        Ok(Decision::Act { action, fallback })
    }

    /// The answer `value` of sensor `sensor` (answer 1 for true, 0 for false), at once.
    pub fn sensed(&mut self, sensor: u32, value: bool) -> Result<()> {
        self.sensed_answer(sensor, u32::from(value), 0)
    }

    /// Answer `answer` of sensor `sensor`, queried `age` rounds ago (0: at this system turn;
    /// a round is one system action and the environment's moves after it).
    /// On an exact game the answer is 0 or 1 and arrives at once.
    pub fn sensed_answer(&mut self, sensor: u32, answer: u32, age: u32) -> Result<()> {
        let game = self.game().clone();
        let Some(n) = &mut self.noisy else {
            if age != 0 {
                return Err(Error::invalid(format!(
                    "sensed(): an answer {age} steps late, but the sensors of this game answer at once"
                )));
            }
            if answer > 1 {
                return Err(Error::invalid(format!(
                    "sensed(): answer {answer} of a sensor with answers 0 and 1"
                )));
            }
            let nb = self.belief()?.revise(&game, sensor as usize, answer == 1)?;
            self.belief = Some(nb);
            return Ok(());
        };
        let h = n
            .history
            .as_mut()
            .ok_or_else(|| Error::invalid("sensed(): call reset(obs) first"))?;
        h.read(&game, sensor, answer, age)?;
        let at = h.now().saturating_sub(u64::from(age));
        if let Some(i) = n.pending.iter().position(|&p| p == (sensor, at)) {
            n.pending.remove(i);
        }
        n.batch = None;
        self.belief = Some(h.current().belief());
        Ok(())
    }

    /// The system applied `action` and then observed `obs`.
    pub fn acted(&mut self, action: u32, obs: u32) -> Result<()> {
        let game = self.game().clone();
        if let Some(n) = &mut self.noisy {
            let h = n
                .history
                .as_mut()
                .ok_or_else(|| Error::invalid("acted(): call reset(obs) first"))?;
            h.act(&game, action, obs)?;
            n.readings = 0;
            n.batch = None;
            self.belief = Some(h.current().belief());
            return Ok(());
        }
        let nb = self.belief()?.after_action(&game, action, obs)?;
        self.belief = Some(nb);
        Ok(())
    }

    /// The environment moved and the system observed `obs`.
    pub fn env_moved(&mut self, obs: u32) -> Result<()> {
        let game = self.game().clone();
        if let Some(n) = &mut self.noisy {
            let h = n
                .history
                .as_mut()
                .ok_or_else(|| Error::invalid("env_moved(): call reset(obs) first"))?;
            h.env_moved(&game, obs)?;
            n.readings = 0;
            n.batch = None;
            self.belief = Some(h.current().belief());
            return Ok(());
        }
        let nb = self.belief()?.after_env_move(&game, obs)?;
        self.belief = Some(nb);
        Ok(())
    }

    /// One physical decision of the noisy rule: sample `actions`, book its risk.
    fn noisy_act(&mut self, actions: &[u32], outside: f64, kind: NoisyKind) -> Decision {
        let action = actions[self.rng.random_range(0..actions.len())];
        if let Some(n) = &mut self.noisy {
            let l = &mut n.ledger;
            l.decisions += 1;
            l.risk_spent += outside;
            l.risk_bound += match kind {
                NoisyKind::Fallback => outside.max(n.opts.risk),
                _ => n.opts.risk,
            };
            l.fallbacks += u64::from(kind == NoisyKind::Fallback);
            l.waits += u64::from(kind == NoisyKind::Wait);
        }
        Decision::Act {
            action,
            fallback: kind == NoisyKind::Fallback,
        }
    }

    /// The moves to wait with while answers are on their way: allow(C_δ) (safe for every
    /// state of C_δ, so the decision's risk stays within δ), narrowed to the actions of f_P
    /// on the longest prefix of the weight order where f_P is defined, when some of them are
    /// in allow(C_δ) — waiting moves towards progress for the likeliest states.
    fn waiting_moves(&self, post: &Posterior, credible: &[u32]) -> Vec<u32> {
        let tables = self.controller.tables();
        let mode = self.controller.mode();
        let wait = tables.allowed_actions(credible);
        if wait.len() < 2 {
            return wait;
        }
        let order = post.order();
        for len in (1..=order.len()).rev() {
            let mut prefix: Vec<u32> = order[..len].iter().map(|&i| post.states()[i]).collect();
            prefix.sort_unstable();
            if let Some(support) = tables.support(&prefix, mode) {
                let both: Vec<u32> = wait
                    .iter()
                    .copied()
                    .filter(|a| support.contains(a))
                    .collect();
                if !both.is_empty() {
                    return both;
                }
                break;
            }
        }
        wait
    }

    /// Book a reading of `sensor` (pending when `late`).
    fn noisy_sense(&mut self, sensor: u32, depth: u32, now: u64, late: bool) -> Decision {
        if let Some(n) = &mut self.noisy {
            n.readings += 1;
            n.ledger.readings += 1;
            if late {
                n.pending.push((sensor, now));
            }
        }
        Decision::Sense { sensor, depth }
    }

    /// The queries to issue at this system turn when f_P(C_δ) is undefined and f_S(C_δ)
    /// asks a sensor whose answer arrives `delay` rounds late (docs/noisy.md, "Delays").
    ///
    /// A non-adaptive f_S: the answers cannot steer the next query, so the queries are
    /// chosen together on C_δ, the belief they refine. C_δ is split into cells by the
    /// truth of the sensors already asked this round (`asked`) and of those planned; the
    /// heaviest cell X that is not *settled* gets one more sensor — f_S(X) when f_P(X) is
    /// undefined, else the sensor splitting X most evenly (ties by index) — until every
    /// cell is settled or `room` queries are planned. X is settled when it is one state,
    /// has no usable splitting sensor, or f_P is defined on X and on every belief its
    /// answers can meet after `delay` rounds ([`Planner::stale_ok`]). Sensors must be
    /// enabled on the whole support of `post`. A noisy sensor is asked [`repeats`] times
    /// (independent answers), since no later answer of this round can confirm it.
    /// O(room · (cells · |C_δ| · sensors + forecast)).
    fn plan_batch(
        &mut self,
        post: &Posterior,
        credible: &[u32],
        asked: &[u32],
        delay: u32,
        room: usize,
        risk: f64,
    ) -> Vec<u32> {
        let game = self.game().clone();
        let tables = self.controller.tables().clone();
        let mode = self.controller.mode();
        let sensors = &game.sensors;
        let usable: Vec<bool> = (0..sensors.len())
            .map(|i| post.states().iter().all(|&q| sensors.is_enabled(i, q)))
            .collect();
        let wait = tables.allowed_actions(credible);
        let split = |cells: Vec<Vec<u32>>, s: usize| -> Vec<Vec<u32>> {
            let mut out = Vec::with_capacity(cells.len() * 2);
            for c in cells {
                let (t, f): (Vec<u32>, Vec<u32>) = c.iter().partition(|&&q| sensors.is_true(s, q));
                out.extend([t, f].into_iter().filter(|x| !x.is_empty()));
            }
            out
        };
        let mut cells = vec![credible.to_vec()];
        let mut used: Vec<u32> = asked.to_vec();
        for &s in asked {
            cells = split(cells, s as usize);
        }
        let mut settled: Vec<Vec<u32>> = Vec::new();
        let mut planned = Vec::new();
        while planned.len() < room {
            // The heaviest unsettled cell.
            let mut best: Option<(usize, f64)> = None;
            for (i, c) in cells.iter().enumerate() {
                if settled.contains(c) {
                    continue;
                }
                let m = post.mass(c);
                if best.is_none_or(|(_, bm)| m > bm) {
                    best = Some((i, m));
                }
            }
            let Some((i, _)) = best else { break };
            let x = cells[i].clone();
            let defined = tables.support(&x, mode).is_some();
            if x.len() == 1 || (defined && self.stale_ok(&x, &wait, delay)) {
                settled.push(x);
                continue;
            }
            let mut pick = None;
            if !defined {
                if let SensingAnswer::Sense { sensor, .. } =
                    self.controller.sensing_query(&Belief::new(x.clone()))
                {
                    if usable[sensor as usize] && !used.contains(&sensor) {
                        pick = Some(sensor);
                    }
                }
            }
            if pick.is_none() {
                let mut top = 0;
                for (s, &ok) in usable.iter().enumerate() {
                    if !ok || used.contains(&(s as u32)) {
                        continue;
                    }
                    let t = x.iter().filter(|&&q| sensors.is_true(s, q)).count();
                    let even = t.min(x.len() - t);
                    if even > top {
                        top = even;
                        pick = Some(s as u32);
                    }
                }
            }
            let Some(s) = pick else {
                settled.push(x);
                continue;
            };
            used.push(s);
            let r = repeats(sensors, s as usize, risk).min(room - planned.len());
            planned.extend(std::iter::repeat_n(s, r));
            cells = split(cells, s as usize);
        }
        planned
    }

    /// Is f_P defined on every belief that cell `x` (the current states an answer leaves)
    /// can become after `delay` rounds? The forecast follows every action the planner may
    /// take: `first` (allow(C_δ), the waiting moves) in the first round, allow(Y) after,
    /// then the environment's moves up to the next system turn, splitting by observation.
    /// At most [`FORECAST_CAP`] beliefs are followed (beyond: not settled).
    fn stale_ok(&self, x: &[u32], first: &[u32], delay: u32) -> bool {
        let game = self.game();
        let tables = self.controller.tables();
        let mode = self.controller.mode();
        let g = &game.graph.graph;
        let by_obs = |states: Vec<u32>| -> Vec<Vec<u32>> {
            let mut v = states;
            v.sort_unstable_by_key(|&q| (game.graph.obs[q as usize], q));
            v.dedup();
            v.chunk_by(|a, b| game.graph.obs[*a as usize] == game.graph.obs[*b as usize])
                .map(<[u32]>::to_vec)
                .collect()
        };
        let mut beliefs = vec![x.to_vec()];
        for round in 0..delay {
            let mut next = Vec::new();
            for y in &beliefs {
                let acts = if round == 0 {
                    first.to_vec()
                } else {
                    tables.allowed_actions(y)
                };
                for a in acts {
                    let moved: Vec<u32> = y.iter().filter_map(|&q| g.successor(q, a)).collect();
                    let mut frontier = by_obs(moved);
                    // The environment's moves up to the next system turn (bounded).
                    for _ in 0..8 {
                        if frontier
                            .iter()
                            .all(|z| z.iter().all(|&q| game.owner(q) == Player::System))
                        {
                            break;
                        }
                        let mut after = Vec::new();
                        for z in frontier {
                            if z.iter().any(|&q| game.owner(q) == Player::System) {
                                return false;
                            }
                            let succ = z.iter().flat_map(|&q| g.edges(q).map(|e| g.dst(e)));
                            after.extend(by_obs(succ.collect()));
                        }
                        frontier = after;
                    }
                    next.extend(frontier);
                    if next.len() > FORECAST_CAP {
                        return false;
                    }
                }
            }
            next.sort_unstable();
            next.dedup();
            beliefs = next;
        }
        beliefs.iter().all(|y| tables.support(y, mode).is_some())
    }

    /// The risk-bounded rule (module docs of [`crate::noisy`]).
    fn decide_noisy(&mut self) -> Result<Decision> {
        let game = self.game().clone();
        let tables = self.controller.tables().clone();
        let mode = self.controller.mode();
        let Some(Noisy {
            opts,
            history: Some(h),
            readings,
            pending,
            ..
        }) = &self.noisy
        else {
            return Err(Error::invalid("decide(): call reset(obs) first"));
        };
        let (risk, budget, now, readings) = (opts.risk, opts.reading_budget, h.now(), *readings);
        // Decide on the posterior given that the play is not lost yet: a state of the support
        // outside Win₁ means a crash has already happened (and was booked at the decision
        // that risked it); nothing can be done for it.
        let post = h.current().clone();
        let post = if post.states().iter().all(|&q| tables.is_winning(q)) {
            post
        } else {
            let (states, weights): (Vec<u32>, Vec<f64>) = post
                .states()
                .iter()
                .zip(post.weights())
                .filter(|(&q, _)| tables.is_winning(q))
                .map(|(&q, &w)| (q, w))
                .unzip();
            if states.is_empty() {
                let belief = post.states().to_vec();
                self.dead_ends.push(DeadEnd {
                    belief: belief.clone(),
                    reason: DeadEndReason::NoSensingStrategy,
                });
                return Err(Error::DeadEnd { belief });
            }
            Posterior::new(states, weights)?
        };
        if let Some(&q) = post
            .states()
            .iter()
            .find(|&&q| game.owner(q) != Player::System)
        {
            return Err(Error::invalid(format!(
                "decide(): state {q} of the belief is an environment state: it is not the system's turn"
            )));
        }
        let (credible, mass) = post.credible(risk);
        let outside = (1.0 - mass).max(0.0);
        if let Some(support) = tables.support(&credible, mode) {
            return Ok(self.noisy_act(&support, outside, NoisyKind::Credible));
        }
        if readings < budget {
            let cb = Belief::new(credible.clone());
            let reason = match self.controller.sensing_query(&cb) {
                SensingAnswer::Sense { sensor, depth } => {
                    let usable = post
                        .states()
                        .iter()
                        .all(|&q| game.sensors.is_enabled(sensor as usize, q));
                    let delay = game.sensors.delay(sensor as usize);
                    if usable && delay == 0 {
                        return Ok(self.noisy_sense(sensor, depth, now, false));
                    }
                    if usable {
                        // A late sensor: issue this round's batch of queries (planned on the
                        // current belief, for the belief their answers will meet), one per
                        // decision; once it is issued, wait with a move safe for all of C_δ.
                        let stale = self.noisy.as_ref().and_then(|n| n.batch.clone());
                        let mut batch = match stale {
                            Some((r, b)) if r == now => b,
                            _ => {
                                let asked: Vec<u32> = pending
                                    .iter()
                                    .filter(|p| p.1 == now)
                                    .map(|p| p.0)
                                    .collect();
                                let room = (budget - readings) as usize;
                                self.plan_batch(&post, &credible, &asked, delay, room, risk)
                            }
                        };
                        let next = (!batch.is_empty()).then(|| batch.remove(0));
                        if let Some(n) = &mut self.noisy {
                            n.batch = Some((now, batch));
                        }
                        if let Some(s) = next {
                            let late = game.sensors.delay(s as usize) > 0;
                            return Ok(self.noisy_sense(s, depth, now, late));
                        }
                        let wait = self.waiting_moves(&post, &credible);
                        if !wait.is_empty() {
                            return Ok(self.noisy_act(&wait, outside, NoisyKind::Wait));
                        }
                    }
                    None
                }
                SensingAnswer::Reach => {
                    return Err(Error::invalid(
                        "decide(): f_P and f_S disagree at the credible set (an inconsistent sensing cache?)",
                    ))
                }
                SensingAnswer::Unsolvable => Some(DeadEndReason::NoSensingStrategy),
                SensingAnswer::OverBudget { .. } => Some(DeadEndReason::SensingBudget),
            };
            if let Some(reason) = reason {
                // A dead end of C_δ (Assumption 1 fails there): as the exact planner does.
                self.dead_ends.push(DeadEnd {
                    belief: credible.clone(),
                    reason,
                });
                let actions = tables.allowed_actions(&credible);
                if actions.is_empty() {
                    return Err(Error::DeadEnd { belief: credible });
                }
                return Ok(self.noisy_act(&actions, outside, NoisyKind::Fallback));
            }
        }
        // The reading budget is spent (or f_S(C_δ) needs a sensor not enabled on the whole
        // support, or waits for an answer with allow(C_δ) empty): f_P on the longest prefix
        // of the weight order where it is defined.
        let order = post.order();
        for len in (1..=order.len()).rev() {
            let mut prefix: Vec<u32> = order[..len].iter().map(|&i| post.states()[i]).collect();
            prefix.sort_unstable();
            if let Some(support) = tables.support(&prefix, mode) {
                let out = (1.0 - post.mass(&prefix)).max(0.0);
                return Ok(self.noisy_act(&support, out, NoisyKind::Fallback));
            }
        }
        self.dead_ends.push(DeadEnd {
            belief: post.states().to_vec(),
            reason: DeadEndReason::NoSensingStrategy,
        });
        let actions = tables.allowed_actions(&credible);
        if actions.is_empty() {
            return Err(Error::DeadEnd {
                belief: post.states().to_vec(),
            });
        }
        Ok(self.noisy_act(&actions, outside, NoisyKind::Fallback))
    }
}

/// How often a batch asks sensor `i` in one round: the consistent readings that take the
/// odds of its two sides from even to (1 − δ) : δ, ⌈ln((1 − δ)/δ) / λ⌉ with λ = the smaller
/// log-likelihood ratio of one reading, min(ln((1 − fn)/fp), ln((1 − fp)/fn)); 1 for an exact
/// sensor or a likelihood table, at most 8.
fn repeats(sensors: &crate::game::sensors::Sensors, i: usize, risk: f64) -> usize {
    use crate::game::sensors::Likelihood;
    let Some(Likelihood::Rates {
        false_positive: fp,
        false_negative: fneg,
    }) = sensors.error(i).map(|e| &e.likelihood)
    else {
        return 1;
    };
    if *fp == 0.0 || *fneg == 0.0 || risk <= 0.0 {
        return 1;
    }
    let lambda = ((1.0 - fneg) / fp).ln().min(((1.0 - fp) / fneg).ln());
    if lambda <= 0.0 {
        return 1;
    }
    (((1.0 - risk) / risk).ln() / lambda).ceil().clamp(1.0, 8.0) as usize
}
