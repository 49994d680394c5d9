//! The closed-loop configuration graph: (true state, belief) pairs under the composite
//! strategy, explored breadth first (see the parent module for the branching rules).

use super::{Path, Step};
use crate::belief::Belief;
use crate::composite::{Choice, Controller, StepKind};
use crate::error::Result;
use crate::game::{Game, Player};
use rustc_hash::FxHashMap;
use std::collections::VecDeque;

/// How a configuration's successors are chosen.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Chance picks: the system's randomisation (f_P's support, or the dead-end fallback),
    /// or nature at a random state (every successor has a positive probability).
    Random,
    /// One successor: the answer of the sensing action at the true state.
    Deterministic,
    /// The environment picks.
    Adversarial,
    /// The play ends won: the environment has no move.
    Win,
    /// The play ends lost: a doomed state, or a dead end with allow(B) empty.
    Loss,
}

/// The explored configurations. Configuration ids are in breadth-first order.
#[derive(Debug)]
pub struct ClosedLoop {
    /// True state of every configuration.
    pub state: Vec<u32>,
    /// Belief id of every configuration (into `beliefs`).
    pub belief: Vec<u32>,
    /// Distinct beliefs met.
    pub beliefs: Vec<Belief>,
    /// The composite strategy's choice at every belief of a system configuration.
    pub choice: Vec<Option<Choice>>,
    /// Kind of every configuration.
    pub kind: Vec<Kind>,
    /// Is the configuration a dead end (f_P and f_S undefined)?
    pub dead_end: Vec<bool>,
    /// The configuration it was first reached from, and the step (None for initial ones).
    pub parent: Vec<Option<(u32, Step)>>,
    /// Successor configurations.
    pub succ: Vec<Vec<u32>>,
    /// The probability of every successor of a random configuration (the controller's
    /// uniform randomisation, or nature's probabilities), parallel to `succ`.
    pub prob: Vec<Vec<f64>>,
    /// Was every reachable configuration explored (within the budget)?
    pub complete: bool,
    /// Initial states whose initial belief leaves Win₁ (not explored).
    pub losing_initial: Vec<u32>,
    index: FxHashMap<(u32, u32), u32>,
    belief_index: FxHashMap<Belief, u32>,
}

impl ClosedLoop {
    /// Number of configurations.
    pub fn len(&self) -> usize {
        self.state.len()
    }

    /// No configuration?
    pub fn is_empty(&self) -> bool {
        self.state.is_empty()
    }

    /// The id of configuration (q, B), if explored.
    pub fn find(&self, q: u32, belief: &Belief) -> Option<u32> {
        let b = self.belief_index.get(belief)?;
        self.index.get(&(q, *b)).copied()
    }

    /// The belief of configuration `c`.
    pub fn belief_of(&self, c: u32) -> &Belief {
        &self.beliefs[self.belief[c as usize] as usize]
    }

    /// The path from an initial configuration to `c` along first-discovery edges (a shortest
    /// one, by breadth-first order).
    pub fn path_to(&self, target: u32) -> Path {
        let belief = self.belief_of(target).states().to_vec();
        super::path_along(&self.parent, &self.state, target, belief)
    }

    fn intern_belief(&mut self, b: Belief) -> u32 {
        if let Some(&i) = self.belief_index.get(&b) {
            return i;
        }
        let i = self.beliefs.len() as u32;
        self.belief_index.insert(b.clone(), i);
        self.beliefs.push(b);
        self.choice.push(None);
        i
    }

    /// The configuration (q, B), added (and queued) if new and within `max`; None past it.
    fn intern(
        &mut self,
        q: u32,
        b: Belief,
        parent: Option<(u32, Step)>,
        max: u64,
        queue: &mut VecDeque<u32>,
    ) -> Option<u32> {
        let bi = self.intern_belief(b);
        if let Some(&id) = self.index.get(&(q, bi)) {
            return Some(id);
        }
        if self.state.len() as u64 >= max {
            self.complete = false;
            return None;
        }
        let id = self.state.len() as u32;
        self.index.insert((q, bi), id);
        self.state.push(q);
        self.belief.push(bi);
        self.kind.push(Kind::Win);
        self.dead_end.push(false);
        self.parent.push(parent);
        self.succ.push(Vec::new());
        self.prob.push(Vec::new());
        queue.push_back(id);
        Some(id)
    }
}

/// (next true state, next belief, the step taken, its probability) of one branch.
type Branch = (u32, Belief, Step, f64);

fn step(kind: StepKind, id: u32, value: Option<bool>, game: &Game, state: u32) -> Step {
    Step {
        kind,
        id,
        value,
        state,
        obs: game.graph.obs[state as usize],
    }
}

/// The branches of system configuration (q, B) under `choice`: its kind, whether it is a dead
/// end, and (next state, next belief, step) per branch.
fn system_branches(
    game: &Game,
    q: u32,
    b: &Belief,
    choice: &Choice,
) -> Result<(Kind, bool, Vec<Branch>)> {
    let (actions, dead_end) = match choice {
        Choice::Sense { sensor, .. } => {
            let v = game.sensors.is_true(*sensor as usize, q);
            let b2 = b.revise(game, *sensor as usize, v)?;
            let st = step(StepKind::Sensing, *sensor, Some(v), game, q);
            return Ok((Kind::Deterministic, false, vec![(q, b2, st, 1.0)]));
        }
        Choice::Stuck { .. } => return Ok((Kind::Loss, true, Vec::new())),
        Choice::Progress(actions) => (actions, false),
        Choice::Fallback { actions, .. } => (actions, true),
    };
    let mut out = Vec::with_capacity(actions.len());
    for &a in actions {
        // allow(B) keeps every state of B in Win₁, so each action is enabled at q.
        let Some(q2) = game.successor(q, a) else {
            continue;
        };
        let b2 = b.after_action(game, a, game.graph.obs[q2 as usize])?;
        out.push((q2, b2, step(StepKind::System, a, None, game, q2), 0.0));
    }
    // f_P (and the fallback) picks uniformly among the actions.
    let p = 1.0 / out.len().max(1) as f64;
    out.iter_mut().for_each(|br| br.3 = p);
    Ok((Kind::Random, dead_end, out))
}

fn environment_branches(game: &Game, q: u32, b: &Belief) -> Result<(Kind, Vec<Branch>)> {
    let g = &game.graph.graph;
    if game.is_doomed(q) {
        return Ok((Kind::Loss, Vec::new()));
    }
    if g.degree(q) == 0 {
        return Ok((Kind::Win, Vec::new()));
    }
    let post = b.post(game, None);
    let mut out = Vec::with_capacity(g.degree(q));
    for e in g.edges(q) {
        let q2 = g.dst(e);
        let b2 = b.observe(game, post.clone(), game.graph.obs[q2 as usize])?;
        out.push((
            q2,
            b2,
            step(StepKind::Environment, g.action(e), None, game, q2),
            game.probability(q, e),
        ));
    }
    let kind = if game.owner(q) == Player::Random {
        Kind::Random
    } else {
        Kind::Adversarial
    };
    Ok((kind, out))
}

/// Explore every configuration reachable under `controller`'s composite strategy, at most
/// `max_configurations` of them (past it `complete` is false).
pub fn explore(controller: &mut Controller, max_configurations: u64) -> Result<ClosedLoop> {
    let game = controller.game().clone();
    let mut cl = ClosedLoop {
        state: vec![],
        belief: vec![],
        beliefs: vec![],
        choice: vec![],
        kind: vec![],
        dead_end: vec![],
        parent: vec![],
        succ: vec![],
        prob: vec![],
        complete: true,
        losing_initial: vec![],
        index: FxHashMap::default(),
        belief_index: FxHashMap::default(),
    };
    let mut queue = VecDeque::new();
    for &q0 in &game.graph.initial {
        let b0 = Belief::initial(&game, game.graph.obs[q0 as usize])?;
        if b0
            .states()
            .iter()
            .any(|&q| !controller.solution().is_winning(q))
        {
            cl.losing_initial.push(q0);
            continue;
        }
        cl.intern(q0, b0, None, max_configurations, &mut queue);
    }
    while let Some(c) = queue.pop_front() {
        let q = cl.state[c as usize];
        let bi = cl.belief[c as usize] as usize;
        let b = cl.beliefs[bi].clone();
        let (kind, branches) = match game.owner(q) {
            Player::Environment | Player::Random => environment_branches(&game, q, &b)?,
            Player::System => {
                let choice = match &cl.choice[bi] {
                    Some(ch) => ch.clone(),
                    None => {
                        let ch = controller.choose(&b)?;
                        cl.choice[bi] = Some(ch.clone());
                        ch
                    }
                };
                let (kind, dead_end, branches) = system_branches(&game, q, &b, &choice)?;
                cl.dead_end[c as usize] = dead_end;
                (kind, branches)
            }
        };
        cl.kind[c as usize] = kind;
        for (q2, b2, st, p) in branches {
            if let Some(id) = cl.intern(q2, b2, Some((c, st)), max_configurations, &mut queue) {
                cl.succ[c as usize].push(id);
                cl.prob[c as usize].push(p);
            }
        }
    }
    Ok(cl)
}
