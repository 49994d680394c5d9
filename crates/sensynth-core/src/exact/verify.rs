//! Closed-loop verification and simulation of the exact controllers, with the same verdicts
//! and figures as those of the composite controller ([`crate::closed_loop`], [`crate::sim`]),
//! so that the two are compared on the same terms.
//!
//! A configuration is (true state q, memory): the knowledge set K (and, for a sure
//! controller, its obligation set O), q ∈ K. At a system configuration the controller
//! randomises uniformly over its choices (a sure controller's choices all win; an almost-sure
//! controller's are Allow(K, W*)): one *random* branch per choice — a sensing action's branch
//! is the answer of the true state, a physical action's the successor of q. At an environment
//! configuration one *adversarial* branch per move; at a random state's configuration one
//! *random* branch per move (nature takes each with a positive probability, so an end
//! component keeps them all, as it keeps the controller's). A configuration where the
//! controller has no choice is a dead end (a losing stop). The task holds almost surely iff
//! no losing stop and no end component avoiding F is reachable (as for the composite
//! controller): almost-sure satisfaction over the controller's and nature's randomisation
//! against every environment, whichever controller is verified (a sure controller, solved
//! with nature read as an adversary, passes a fortiori).

use super::controller::{AlmostSureController, SureController};
use super::knowledge::Move;
use crate::closed_loop::{verdict, Kind, Step, Verification};
use crate::composite::StepKind;
use crate::error::{Error, Result};
use crate::game::{Game, Player};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rustc_hash::FxHashMap;
use std::collections::VecDeque;
use std::sync::Arc;

/// An exact controller to run.
#[derive(Clone, Copy)]
pub enum ExactStrategy<'a> {
    /// A sure-winning controller (memory (K, O)).
    Sure(&'a SureController),
    /// An almost-sure controller (memory K).
    AlmostSure(&'a AlmostSureController),
}

/// Memory of an exact controller: (K, O); O stays empty for an almost-sure controller.
type Memory = (Vec<u32>, Vec<u32>);

impl ExactStrategy<'_> {
    fn game(&self) -> &Arc<Game> {
        match self {
            ExactStrategy::Sure(c) => c.game(),
            ExactStrategy::AlmostSure(c) => c.game(),
        }
    }

    /// `"exact-sure"` or `"exact-almost-sure"`.
    pub fn name(&self) -> &'static str {
        match self {
            ExactStrategy::Sure(_) => "exact-sure",
            ExactStrategy::AlmostSure(_) => "exact-almost-sure",
        }
    }

    fn choices(&self, m: &Memory) -> Vec<Move> {
        match self {
            ExactStrategy::Sure(c) => c.choices(&m.0, &m.1),
            ExactStrategy::AlmostSure(c) => c.choices(&m.0),
        }
    }

    fn step(&self, m: &Memory, mv: Option<Move>, result: u32) -> Result<Memory> {
        match self {
            ExactStrategy::Sure(c) => c.step(&m.0, &m.1, mv, result),
            ExactStrategy::AlmostSure(c) => Ok((c.step(&m.0, &[], mv, result)?.0, Vec::new())),
        }
    }

    fn winning(&self, m: &Memory) -> bool {
        match self {
            ExactStrategy::Sure(c) => c.rank(&m.0, &m.1).is_some(),
            ExactStrategy::AlmostSure(c) => c.is_winning(&m.0),
        }
    }

    /// The initial memory when the true initial state is `q0`.
    fn initial(&self, q0: u32) -> Memory {
        let g = self.game();
        let o = g.graph.obs[q0 as usize];
        let mut k: Vec<u32> = g
            .graph
            .initial
            .iter()
            .copied()
            .filter(|&q| g.graph.obs[q as usize] == o)
            .collect();
        k.sort_unstable();
        k.dedup();
        let obligations = match self {
            ExactStrategy::Sure(_) => k
                .iter()
                .copied()
                .filter(|&q| !g.accepting.contains(q as usize))
                .collect(),
            ExactStrategy::AlmostSure(_) => Vec::new(),
        };
        (k, obligations)
    }

    /// The true state and memory after `mv` at system configuration (q, m).
    fn system_move(&self, q: u32, m: &Memory, mv: Move) -> Result<(u32, Memory, Step)> {
        let g = self.game();
        match mv {
            Move::Sense(i) => {
                let v = g.sensors.is_true(i as usize, q);
                let m2 = self.step(m, Some(mv), v as u32)?;
                Ok((q, m2, step(g, StepKind::Sensing, i, Some(v), q)))
            }
            Move::Act(a) => {
                let q2 = g.successor(q, a).ok_or_else(|| {
                    Error::invalid(format!(
                        "exact controller: action {a} is not enabled at state {q}"
                    ))
                })?;
                let m2 = self.step(m, Some(mv), g.graph.obs[q2 as usize])?;
                Ok((q2, m2, step(g, StepKind::System, a, None, q2)))
            }
        }
    }
}

fn step(game: &Game, kind: StepKind, id: u32, value: Option<bool>, state: u32) -> Step {
    Step {
        kind,
        id,
        value,
        state,
        obs: game.graph.obs[state as usize],
    }
}

/// The explored closed loop of an exact controller.
struct Explored {
    state: Vec<u32>,
    memory: Vec<u32>,
    memories: Vec<Memory>,
    kind: Vec<Kind>,
    stuck: Vec<bool>,
    parent: Vec<Option<(u32, Step)>>,
    succ: Vec<Vec<u32>>,
    prob: Vec<Vec<f64>>,
    complete: bool,
    losing_initial: Vec<u32>,
}

fn explore(strategy: ExactStrategy<'_>, max_configurations: u64) -> Result<Explored> {
    let game = strategy.game().clone();
    let mut ex = Explored {
        state: vec![],
        memory: vec![],
        memories: vec![],
        kind: vec![],
        stuck: vec![],
        parent: vec![],
        succ: vec![],
        prob: vec![],
        complete: true,
        losing_initial: vec![],
    };
    let mut memory_index: FxHashMap<Memory, u32> = FxHashMap::default();
    let mut index: FxHashMap<(u32, u32), u32> = FxHashMap::default();
    let mut queue: VecDeque<u32> = VecDeque::new();
    let mut intern = |ex: &mut Explored,
                      q: u32,
                      m: Memory,
                      parent: Option<(u32, Step)>,
                      queue: &mut VecDeque<u32>|
     -> Option<u32> {
        let next = ex.memories.len() as u32;
        let mi = *memory_index.entry(m.clone()).or_insert(next);
        if mi == next {
            ex.memories.push(m);
        }
        if let Some(&id) = index.get(&(q, mi)) {
            return Some(id);
        }
        if ex.state.len() as u64 >= max_configurations {
            ex.complete = false;
            return None;
        }
        let id = ex.state.len() as u32;
        index.insert((q, mi), id);
        ex.state.push(q);
        ex.memory.push(mi);
        ex.kind.push(Kind::Win);
        ex.stuck.push(false);
        ex.parent.push(parent);
        ex.succ.push(Vec::new());
        ex.prob.push(Vec::new());
        queue.push_back(id);
        Some(id)
    };
    for &q0 in &game.graph.initial {
        let m0 = strategy.initial(q0);
        if !strategy.winning(&m0) {
            ex.losing_initial.push(q0);
            continue;
        }
        intern(&mut ex, q0, m0, None, &mut queue);
    }
    ex.losing_initial.sort_unstable();
    ex.losing_initial.dedup();
    while let Some(c) = queue.pop_front() {
        let q = ex.state[c as usize];
        let m = ex.memories[ex.memory[c as usize] as usize].clone();
        let mut branches: Vec<(u32, Memory, Step)> = Vec::new();
        let mut probs: Vec<f64> = Vec::new();
        let kind = match game.owner(q) {
            Player::Environment | Player::Random if game.is_doomed(q) => Kind::Loss,
            Player::Environment if game.graph.graph.degree(q) == 0 => Kind::Win,
            who @ (Player::Environment | Player::Random) => {
                let g = &game.graph.graph;
                for e in g.edges(q) {
                    let q2 = g.dst(e);
                    let m2 = strategy.step(&m, None, game.graph.obs[q2 as usize])?;
                    branches.push((
                        q2,
                        m2,
                        step(&game, StepKind::Environment, g.action(e), None, q2),
                    ));
                    probs.push(game.probability(q, e));
                }
                // Nature's branches are chance: an end component keeps them all.
                if who == Player::Random {
                    Kind::Random
                } else {
                    Kind::Adversarial
                }
            }
            Player::System if game.is_doomed(q) => Kind::Loss,
            Player::System => {
                let choices = strategy.choices(&m);
                if choices.is_empty() {
                    ex.stuck[c as usize] = true;
                    Kind::Loss
                } else {
                    // The controller picks uniformly among its choices.
                    let p = 1.0 / choices.len() as f64;
                    for mv in choices {
                        branches.push(strategy.system_move(q, &m, mv)?);
                        probs.push(p);
                    }
                    Kind::Random
                }
            }
        };
        ex.kind[c as usize] = kind;
        for ((q2, m2, st), p) in branches.into_iter().zip(probs) {
            if let Some(id) = intern(&mut ex, q2, m2, Some((c, st)), &mut queue) {
                ex.succ[c as usize].push(id);
                ex.prob[c as usize].push(p);
            }
        }
    }
    Ok(ex)
}

/// Verify an exact controller in closed loop (at most `max_configurations`); the verdict's
/// `dead_ends` are configurations where the controller has no choice.
pub fn verify_exact(strategy: ExactStrategy<'_>, max_configurations: u64) -> Result<Verification> {
    let ex = explore(strategy, max_configurations)?;
    let beliefs = {
        let mut ks: Vec<&Vec<u32>> = ex.memories.iter().map(|m| &m.0).collect();
        ks.sort_unstable();
        ks.dedup();
        ks.len() as u64
    };
    let explored = crate::closed_loop::Explored {
        state: &ex.state,
        kind: &ex.kind,
        succ: &ex.succ,
        prob: &ex.prob,
        parent: &ex.parent,
        dead_end: &ex.stuck,
        complete: ex.complete,
        losing_initial: &ex.losing_initial,
        beliefs,
    };
    Ok(verdict(
        explored,
        &strategy.game().accepting,
        strategy.name().to_string(),
        |c| ex.memories[ex.memory[c as usize] as usize].0.clone(),
    ))
}

/// Totals of one simulated run of an exact controller.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ExactRun {
    /// Steps taken (sensing actions, physical actions and environment moves).
    pub steps: u64,
    /// Sensing actions.
    pub sensing_actions: u64,
    /// Physical system actions.
    pub physical_actions: u64,
    /// Environment moves.
    pub environment_moves: u64,
    /// Moves landing in F.
    pub f_visits: u64,
    /// Largest knowledge set met.
    pub max_knowledge: u64,
    /// Why the run stopped early, if it did.
    pub stopped: Option<String>,
}

/// Run an exact controller for `steps` steps against the uniform environment: the initial
/// state uniformly among the initial states, the controller uniformly among its choices,
/// the environment uniformly among the enabled moves, a random state by its probabilities
/// ([`crate::sim::random_move`]), all from `seed`.
pub fn simulate_exact(strategy: ExactStrategy<'_>, steps: u64, seed: u64) -> Result<ExactRun> {
    let game = strategy.game().clone();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let init = &game.graph.initial;
    if init.is_empty() {
        return Err(Error::invalid(
            "simulate_exact(): the game has no initial state",
        ));
    }
    let mut q = init[rng.random_range(0..init.len())];
    let mut m = strategy.initial(q);
    let mut run = ExactRun {
        max_knowledge: m.0.len() as u64,
        ..ExactRun::default()
    };
    let g = &game.graph.graph;
    for _ in 0..steps {
        let lands = match game.owner(q) {
            who @ (Player::Environment | Player::Random) => {
                if game.is_doomed(q) {
                    run.stopped = Some("a doomed state was reached".into());
                    break;
                }
                let r = g.edges(q);
                if r.is_empty() {
                    run.stopped = Some("the environment has no move".into());
                    break;
                }
                // Nature by its probabilities, the environment uniformly.
                let a = if who == Player::Random {
                    crate::sim::random_move(&game, q, &mut rng).unwrap_or(g.action(r.start))
                } else {
                    g.action(r.start + rng.random_range(0..r.len()))
                };
                let e = g.edges(q).find(|&e| g.action(e) == a).unwrap_or(r.start);
                q = g.dst(e);
                m = strategy.step(&m, None, game.graph.obs[q as usize])?;
                run.environment_moves += 1;
                true
            }
            Player::System => {
                let choices = strategy.choices(&m);
                if choices.is_empty() {
                    run.stopped = Some("the controller has no winning move".into());
                    break;
                }
                let mv = choices[rng.random_range(0..choices.len())];
                let (q2, m2, _) = strategy.system_move(q, &m, mv)?;
                let physical = matches!(mv, Move::Act(_));
                if physical {
                    run.physical_actions += 1;
                } else {
                    run.sensing_actions += 1;
                }
                q = q2;
                m = m2;
                physical
            }
        };
        if lands && game.accepting.contains(q as usize) {
            run.f_visits += 1;
        }
        run.steps += 1;
        run.max_knowledge = run.max_knowledge.max(m.0.len() as u64);
    }
    Ok(run)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::exact::{solve_exact, Objective, Options};
    use crate::game::{Sensor, Sensors, TurnGraph};
    use crate::stateset::StateSet;

    /// System states 0 and 1 in one observation; action `a` is right at 0 (to F, state 2)
    /// and wrong at 1 (to the doomed state 3), `b` the reverse; sensor `s` holds at 0. The
    /// environment at 2 moves back to 0 or 1.
    fn guess() -> Arc<Game> {
        let tg = TurnGraph::new(
            vec![
                Player::System,
                Player::System,
                Player::Environment,
                Player::Environment,
            ],
            vec![0, 0, 1, 2],
            &[0, 1],
            &[0, 0, 1, 1, 2, 2],
            &[0, 1, 0, 1, 0, 1],
            &[2, 3, 3, 2, 0, 1],
            vec!["a".into(), "b".into()],
            vec!["x".into(), "y".into()],
        )
        .unwrap();
        let sensors = Sensors {
            sensors: vec![Sensor {
                name: "s".into(),
                truth: StateSet::from_ids(4, [0]),
                enabled: None,
            }],
            ..Sensors::none(4)
        };
        let mut g = Game::new(tg, StateSet::from_ids(4, [2]), sensors).unwrap();
        g.doomed = StateSet::from_ids(4, [3]);
        Arc::new(g)
    }

    #[test]
    fn exact_controllers_verify_and_run() {
        let game = guess();
        for reduce_sensing in [true, false] {
            let opts = Options {
                objective: Objective::Both,
                reduce_sensing,
                ..Options::default()
            };
            let r = solve_exact(&game, &opts, None).unwrap();
            assert_eq!(r.sure, Some(true));
            let sure = r.sure_controller.as_ref().unwrap();
            let v = verify_exact(ExactStrategy::Sure(sure), 1000).unwrap();
            assert!(v.complete && v.dead_end_free && v.almost_sure == Some(true));
            let run = simulate_exact(ExactStrategy::Sure(sure), 200, 7).unwrap();
            assert_eq!(run.stopped, None);
            assert_eq!(run.steps, 200);
            // Every physical action follows a read, and every other one lands in F.
            assert_eq!(run.sensing_actions, run.physical_actions);
            assert_eq!(run.f_visits, run.physical_actions);
            assert_eq!(
                run,
                simulate_exact(ExactStrategy::Sure(sure), 200, 7).unwrap()
            );
        }
        // Without sensing the system must guess: not winning from the initial knowledge.
        let blind = Options {
            sensing: false,
            objective: Objective::AlmostSure,
            ..Options::default()
        };
        let r = solve_exact(&game, &blind, None).unwrap();
        assert_eq!(r.almost_sure, Some(false));
        let c = r.almost_sure_controller.as_ref().unwrap();
        let v = verify_exact(ExactStrategy::AlmostSure(c), 1000).unwrap();
        assert_eq!(v.losing_initial, vec![0, 1]);
        assert_eq!(v.almost_sure, Some(false));
    }
}
