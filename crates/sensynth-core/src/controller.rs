//! The composite controller exported as a finite-state machine over the beliefs of its closed
//! loop.
//!
//! The nodes are the beliefs the composite strategy can reach; the machine's inputs are what
//! the system receives (observations and sensing answers) and its outputs are what
//! [`Controller::choose`] returns at each system-turn belief. Explored breadth first from every
//! initial belief B₀ = {q₀ ∈ Q₀ | Obs(q₀) = o}, one per observation o of an initial state
//! (those holding a state outside Win₁ are skipped and listed in
//! [`ControllerMachine::skipped_initial`]). At a node B:
//! - system turn, [`Choice::Sense`] φ: an edge per answer v with B' = B ∩ ⟦φ⟧ (v true) or
//!   B \ ⟦φ⟧ (v false) non-empty;
//! - system turn, [`Choice::Progress`] or [`Choice::Fallback`] (output: each action with
//!   probability 1/k): for each action a and each observation o of post(B, a), an edge (a, o)
//!   to B' = Obs⁻¹(o) ∩ post(B, a);
//! - system turn, [`Choice::Stuck`]: no output, no edge;
//! - environment turn: an edge per observation o of post(B) to Obs⁻¹(o) ∩ post(B).
//!
//! Every update is the [`Belief`] method the planner calls (`revise`, `after_action`,
//! `observe` of `post`), so a machine fed the planner's inputs walks through the planner's
//! beliefs. Because the choice depends on the belief only and every state of a reachable
//! belief is a possible true state, the nodes are exactly the beliefs of
//! [`crate::closed_loop::explore`]. Cost: one [`Controller::choose`] per node plus
//! O(Σ |post(B, a)| · k_B) set work, k_B the observations met at B.

use crate::belief::Belief;
use crate::composite::{Choice, Controller};
use crate::error::{Error, Result};
use crate::game::{Game, Player};
use crate::progress::ProgressMode;
use rustc_hash::FxHashMap;
use serde::Serialize;
use std::collections::VecDeque;
use std::sync::Arc;

/// Default node budget of one export.
pub const DEFAULT_MAX_NODES: u64 = 1_000_000;

/// Name of the JSON format written by [`ControllerMachine::to_json`].
pub const FORMAT: &str = "sensynth-controller";

/// Version of that format.
pub const VERSION: u32 = 1;

/// What the machine receives on an edge.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Input {
    /// The answer of the sensing action the node outputs.
    Answer(bool),
    /// The system applied `action` and then observed `obs`.
    Action {
        /// System action id.
        action: u32,
        /// Observation id after the action.
        obs: u32,
    },
    /// The environment moved and the system observed `obs`.
    Obs(u32),
}

/// One edge of the machine.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct Edge {
    /// The input.
    pub input: Input,
    /// The node reached.
    pub target: u32,
}

/// One node: a belief, whose turn it is, the composite strategy's choice there (system turns
/// only) and the edges out.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Node {
    /// The belief.
    pub belief: Belief,
    /// Whose turn it is (every state of a belief shares one observation, hence one owner).
    pub turn: Player,
    /// [`Controller::choose`] at the belief; `None` at an environment turn.
    pub choice: Option<Choice>,
    /// Edges out, in input order (answers true then false; actions in the choice's order, each
    /// with its observations ascending; observations ascending).
    pub edges: Vec<Edge>,
}

impl Node {
    /// Is the node a dead end (f_P and f_S undefined: a fallback or stuck node)?
    pub fn is_dead_end(&self) -> bool {
        matches!(
            self.choice,
            Some(Choice::Fallback { .. } | Choice::Stuck { .. })
        )
    }
}

/// An initial belief that was not explored because it holds states outside Win₁.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SkippedInitial {
    /// The initial observation.
    pub obs: u32,
    /// B₀ for it.
    pub belief: Belief,
    /// Its states outside Win₁.
    pub losing: Vec<u32>,
}

/// The composite controller as a finite-state machine over its reachable beliefs (see the
/// module docs). Node ids are in breadth-first order from the initial beliefs.
#[derive(Clone, Debug)]
pub struct ControllerMachine {
    game: Arc<Game>,
    mode: ProgressMode,
    nodes: Vec<Node>,
    initial: Vec<(u32, u32)>,
    skipped_initial: Vec<SkippedInitial>,
    index: FxHashMap<Belief, u32>,
}

impl ControllerMachine {
    /// The game the controller plays.
    pub fn game(&self) -> &Arc<Game> {
        &self.game
    }

    /// The progress mode.
    pub fn mode(&self) -> ProgressMode {
        self.mode
    }

    /// The nodes, by id.
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// Number of nodes.
    pub fn num_nodes(&self) -> usize {
        self.nodes.len()
    }

    /// Number of edges.
    pub fn num_edges(&self) -> usize {
        self.nodes.iter().map(|n| n.edges.len()).sum()
    }

    /// (initial observation, node) pairs, by observation.
    pub fn initial(&self) -> &[(u32, u32)] {
        &self.initial
    }

    /// Initial beliefs not explored (they hold states outside Win₁), by observation.
    pub fn skipped_initial(&self) -> &[SkippedInitial] {
        &self.skipped_initial
    }

    /// The node of a belief, if reachable.
    pub fn find(&self, belief: &Belief) -> Option<u32> {
        self.index.get(belief).copied()
    }

    /// The node a run starts at after initial observation `obs`, if explored.
    pub fn start(&self, obs: u32) -> Option<u32> {
        self.initial
            .iter()
            .find(|&&(o, _)| o == obs)
            .map(|&(_, n)| n)
    }

    /// The node reached from `node` on `input`, if the machine has that edge.
    pub fn next(&self, node: u32, input: Input) -> Option<u32> {
        self.nodes
            .get(node as usize)?
            .edges
            .iter()
            .find(|e| e.input == input)
            .map(|e| e.target)
    }

    /// The machine as a `sensynth-controller` JSON document (see docs/controller.md): sensor,
    /// action and observation names, the initial nodes, the skipped initial beliefs, and per
    /// node its belief, turn, output and edges keyed by input.
    pub fn to_json(&self) -> String {
        let g = &self.game;
        let sensors: Vec<&str> = g.sensors.sensors.iter().map(|s| s.name.as_str()).collect();
        let actions = &g.graph.sys_actions;
        let mut observations = g.graph.obs.clone();
        observations.sort_unstable();
        observations.dedup();
        let nodes = self
            .nodes
            .iter()
            .enumerate()
            .map(|(id, n)| {
                let output = n.choice.as_ref().map(|c| match c {
                    Choice::Sense { sensor, .. } => Output::Sense {
                        sense: sensors[*sensor as usize],
                    },
                    Choice::Progress(acts) | Choice::Fallback { actions: acts, .. } => {
                        let p = 1.0 / acts.len() as f64;
                        Output::Act {
                            act: Distribution(
                                acts.iter()
                                    .map(|&a| (actions[a as usize].as_str(), p))
                                    .collect(),
                            ),
                        }
                    }
                    Choice::Stuck { .. } => Output::Stuck { stuck: true },
                });
                let edges = n
                    .edges
                    .iter()
                    .map(|e| match e.input {
                        Input::Answer(v) => EdgeDoc::Answer {
                            answer: v,
                            to: e.target,
                        },
                        Input::Action { action, obs } => EdgeDoc::Action {
                            action: actions[action as usize].as_str(),
                            obs,
                            to: e.target,
                        },
                        Input::Obs(obs) => EdgeDoc::Obs { obs, to: e.target },
                    })
                    .collect();
                NodeDoc {
                    id: id as u32,
                    belief: n.belief.states(),
                    turn: n.turn.name(),
                    output,
                    dead_end: n.is_dead_end(),
                    edges,
                }
            })
            .collect();
        let doc = MachineDoc {
            format: FORMAT,
            version: VERSION,
            mode: self.mode.name(),
            fingerprint: format!("{:016x}", g.fingerprint()),
            num_states: g.num_states(),
            sensors,
            actions: actions.iter().map(String::as_str).collect(),
            observations,
            initial: self
                .initial
                .iter()
                .map(|&(obs, node)| InitialDoc { obs, node })
                .collect(),
            skipped_initial: self
                .skipped_initial
                .iter()
                .map(|s| SkippedDoc {
                    obs: s.obs,
                    belief: s.belief.states(),
                    losing: &s.losing,
                })
                .collect(),
            nodes,
        };
        // Serialising plain strings, numbers and finite floats cannot fail.
        serde_json::to_string(&doc).unwrap_or_default()
    }

    fn intern(&mut self, b: Belief, max_nodes: u64, queue: &mut VecDeque<u32>) -> Result<u32> {
        if let Some(&i) = self.index.get(&b) {
            return Ok(i);
        }
        if self.nodes.len() as u64 >= max_nodes {
            return Err(Error::BudgetExceeded {
                what: "the controller machine's node count".into(),
                limit: max_nodes,
            });
        }
        let id = self.nodes.len() as u32;
        // A belief is never empty and its states share one observation, hence one owner.
        let turn = self.game.owner(b.states()[0]);
        self.index.insert(b.clone(), id);
        self.nodes.push(Node {
            belief: b,
            turn,
            choice: None,
            edges: Vec::new(),
        });
        queue.push_back(id);
        Ok(id)
    }
}

#[derive(Serialize)]
struct MachineDoc<'a> {
    format: &'static str,
    version: u32,
    mode: &'static str,
    fingerprint: String,
    num_states: usize,
    sensors: Vec<&'a str>,
    actions: Vec<&'a str>,
    observations: Vec<u32>,
    initial: Vec<InitialDoc>,
    skipped_initial: Vec<SkippedDoc<'a>>,
    nodes: Vec<NodeDoc<'a>>,
}

#[derive(Serialize)]
struct InitialDoc {
    obs: u32,
    node: u32,
}

#[derive(Serialize)]
struct SkippedDoc<'a> {
    obs: u32,
    belief: &'a [u32],
    losing: &'a [u32],
}

#[derive(Serialize)]
struct NodeDoc<'a> {
    id: u32,
    belief: &'a [u32],
    turn: &'static str,
    output: Option<Output<'a>>,
    dead_end: bool,
    edges: Vec<EdgeDoc<'a>>,
}

#[derive(Serialize)]
#[serde(untagged)]
enum Output<'a> {
    Sense { sense: &'a str },
    Act { act: Distribution<'a> },
    Stuck { stuck: bool },
}

/// Action name → probability, as a JSON object in the support's order.
struct Distribution<'a>(Vec<(&'a str, f64)>);

impl Serialize for Distribution<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.collect_map(self.0.iter().map(|(k, v)| (k, v)))
    }
}

#[derive(Serialize)]
#[serde(untagged)]
enum EdgeDoc<'a> {
    Answer { answer: bool, to: u32 },
    Action { action: &'a str, obs: u32, to: u32 },
    Obs { obs: u32, to: u32 },
}

/// The observations of a successor set, ascending.
fn observations_of(game: &Game, succ: &[u32]) -> Vec<u32> {
    let mut obs: Vec<u32> = succ.iter().map(|&q| game.graph.obs[q as usize]).collect();
    obs.sort_unstable();
    obs.dedup();
    obs
}

/// The (input, next belief) pairs out of belief `b` under `choice` (None at an environment
/// turn), each computed by the planner's update.
fn branches(game: &Game, b: &Belief, choice: Option<&Choice>) -> Result<Vec<(Input, Belief)>> {
    let mut out = Vec::new();
    match choice {
        None => {
            let post = b.post(game, None);
            for o in observations_of(game, &post) {
                out.push((Input::Obs(o), b.observe(game, post.clone(), o)?));
            }
        }
        Some(Choice::Sense { sensor, .. }) => {
            let s = *sensor as usize;
            for v in [true, false] {
                if b.states().iter().any(|&q| game.sensors.is_true(s, q) == v) {
                    out.push((Input::Answer(v), b.revise(game, s, v)?));
                }
            }
        }
        Some(Choice::Progress(actions) | Choice::Fallback { actions, .. }) => {
            for &a in actions {
                for o in observations_of(game, &b.post(game, Some(a))) {
                    out.push((
                        Input::Action { action: a, obs: o },
                        b.after_action(game, a, o)?,
                    ));
                }
            }
        }
        Some(Choice::Stuck { .. }) => {}
    }
    Ok(out)
}

/// The machine of `controller` (see the module docs), with at most `max_nodes` nodes (past it
/// [`Error::BudgetExceeded`]).
pub fn export(controller: &mut Controller, max_nodes: u64) -> Result<ControllerMachine> {
    let game = controller.game().clone();
    let mut m = ControllerMachine {
        game: game.clone(),
        mode: controller.mode(),
        nodes: Vec::new(),
        initial: Vec::new(),
        skipped_initial: Vec::new(),
        index: FxHashMap::default(),
    };
    let mut queue = VecDeque::new();
    for o in observations_of(&game, &game.graph.initial) {
        let b0 = Belief::initial(&game, o)?;
        let losing: Vec<u32> = b0
            .states()
            .iter()
            .copied()
            .filter(|&q| !controller.solution().is_winning(q))
            .collect();
        if !losing.is_empty() {
            m.skipped_initial.push(SkippedInitial {
                obs: o,
                belief: b0,
                losing,
            });
            continue;
        }
        let id = m.intern(b0, max_nodes, &mut queue)?;
        m.initial.push((o, id));
    }
    while let Some(n) = queue.pop_front() {
        let node = &m.nodes[n as usize];
        let b = node.belief.clone();
        let choice = match node.turn {
            Player::System => Some(controller.choose(&b)?),
            Player::Environment | Player::Random => None,
        };
        let out = branches(&game, &b, choice.as_ref())?;
        let mut edges = Vec::with_capacity(out.len());
        for (input, b2) in out {
            let target = m.intern(b2, max_nodes, &mut queue)?;
            edges.push(Edge { input, target });
        }
        let node = &mut m.nodes[n as usize];
        node.choice = choice;
        node.edges = edges;
    }
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closed_loop::explore;
    use crate::planner::{Decision, Planner};
    use crate::solve::solve_buchi;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use std::collections::BTreeSet;

    const MODES: [ProgressMode; 4] = [
        ProgressMode::Paper,
        ProgressMode::Rank,
        ProgressMode::Greedy,
        ProgressMode::Fixed,
    ];

    /// A random game with two observations per player and up to three sensors (as
    /// `tests/engine.rs` builds them).
    fn random_observed_game(rng: &mut ChaCha8Rng, n: usize) -> Arc<Game> {
        crate::testing::random_observed_game(rng, n, 0.6, 0..4, 3)
    }

    /// The nodes are exactly the beliefs of the verified closed loop, and the skipped initial
    /// beliefs are those of its losing initial states.
    #[test]
    fn nodes_are_the_beliefs_of_the_closed_loop() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut compared = 0;
        for round in 0..300 {
            let g = random_observed_game(&mut rng, 3 + round % 10);
            let sol = solve_buchi(&g);
            for mode in MODES {
                let mut ctl = Controller::new(&sol, mode, 10_000);
                let cl = explore(&mut ctl, 1_000_000).unwrap();
                assert!(cl.complete);
                let m = export(&mut ctl, 1_000_000).unwrap();
                let machine: BTreeSet<&Belief> = m.nodes().iter().map(|n| &n.belief).collect();
                let closed: BTreeSet<&Belief> = cl.beliefs.iter().collect();
                assert_eq!(machine, closed, "round {round} {mode:?}");
                assert_eq!(m.num_nodes(), cl.beliefs.len());
                let skipped: BTreeSet<u32> = m.skipped_initial().iter().map(|s| s.obs).collect();
                let losing: BTreeSet<u32> = cl
                    .losing_initial
                    .iter()
                    .map(|&q| g.graph.obs[q as usize])
                    .collect();
                assert_eq!(skipped, losing, "round {round} {mode:?}");
                compared += usize::from(m.num_nodes() > 1);
            }
        }
        assert!(compared > 300, "only {compared} non-trivial machines");
    }

    /// A planner set to a node's belief decides as the node's output says, and fed an edge's
    /// input reaches the edge's target belief.
    #[test]
    fn edges_are_the_planners_updates() {
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        let mut edges = 0;
        for round in 0..200 {
            let g = random_observed_game(&mut rng, 3 + round % 10);
            let sol = solve_buchi(&g);
            for mode in MODES {
                let m = export(&mut Controller::new(&sol, mode, 10_000), 1_000_000).unwrap();
                let mut p = Planner::new(&sol, mode, round as u64, 10_000);
                for (id, node) in m.nodes().iter().enumerate() {
                    p.set_belief(node.belief.clone());
                    match (&node.choice, p.decide()) {
                        (None, Err(_)) => {}
                        (
                            Some(Choice::Sense { sensor, .. }),
                            Ok(Decision::Sense { sensor: s, .. }),
                        ) => {
                            assert_eq!(*sensor, s)
                        }
                        (Some(Choice::Progress(a)), Ok(Decision::Act { action, fallback })) => {
                            assert!(a.contains(&action) && !fallback)
                        }
                        (
                            Some(Choice::Fallback { actions, .. }),
                            Ok(Decision::Act { action, fallback }),
                        ) => assert!(actions.contains(&action) && fallback),
                        (Some(Choice::Stuck { .. }), Err(Error::DeadEnd { .. })) => {}
                        (c, d) => panic!("round {round} {mode:?} node {id}: {c:?} vs {d:?}"),
                    }
                    for e in &node.edges {
                        p.set_belief(node.belief.clone());
                        match e.input {
                            Input::Answer(v) => {
                                let Some(Choice::Sense { sensor, .. }) = node.choice else {
                                    panic!("an answer edge out of a node that does not sense")
                                };
                                p.sensed(sensor, v).unwrap();
                            }
                            Input::Action { action, obs } => p.acted(action, obs).unwrap(),
                            Input::Obs(obs) => p.env_moved(obs).unwrap(),
                        }
                        let target = &m.nodes()[e.target as usize].belief;
                        assert_eq!(p.belief().unwrap(), target, "round {round} {mode:?}");
                        assert_eq!(m.next(id as u32, e.input), Some(e.target));
                        edges += 1;
                    }
                }
                for &(obs, node) in m.initial() {
                    assert_eq!(m.start(obs), Some(node));
                    p.reset(obs).unwrap();
                    assert_eq!(p.belief().unwrap(), &m.nodes()[node as usize].belief);
                }
            }
        }
        assert!(edges > 2000, "only {edges} edges checked");
    }

    #[test]
    fn the_node_budget_is_an_error() {
        let mut rng = ChaCha8Rng::seed_from_u64(13);
        let (sol, n) = (0..100)
            .find_map(|round| {
                let g = random_observed_game(&mut rng, 4 + round % 8);
                let sol = solve_buchi(&g);
                let m = export(
                    &mut Controller::new(&sol, ProgressMode::Paper, 10_000),
                    1000,
                )
                .unwrap();
                (m.num_nodes() > 2).then_some((sol, m.num_nodes() as u64))
            })
            .unwrap();
        let mut ctl = Controller::new(&sol, ProgressMode::Paper, 10_000);
        assert!(export(&mut ctl, n).is_ok());
        let e = export(&mut ctl, n - 1).unwrap_err();
        assert!(matches!(e, Error::BudgetExceeded { limit, .. } if limit == n - 1));
    }

    #[test]
    fn the_json_document_names_every_node_and_edge() {
        let mut rng = ChaCha8Rng::seed_from_u64(14);
        for round in 0..50 {
            let g = random_observed_game(&mut rng, 4 + round % 8);
            let sol = solve_buchi(&g);
            let m = export(&mut Controller::new(&sol, ProgressMode::Rank, 10_000), 1000).unwrap();
            let doc: serde_json::Value = serde_json::from_str(&m.to_json()).unwrap();
            assert_eq!(doc["format"], FORMAT);
            assert_eq!(doc["mode"], "rank");
            let nodes = doc["nodes"].as_array().unwrap();
            assert_eq!(nodes.len(), m.num_nodes());
            let edges: usize = nodes
                .iter()
                .map(|n| n["edges"].as_array().unwrap().len())
                .sum();
            assert_eq!(edges, m.num_edges());
            for (n, d) in m.nodes().iter().zip(nodes) {
                let belief: Vec<u32> = serde_json::from_value(d["belief"].clone()).unwrap();
                assert_eq!(belief, n.belief.states());
                if let Some(Choice::Progress(a)) = &n.choice {
                    let act = d["output"]["act"].as_object().unwrap();
                    assert_eq!(act.len(), a.len());
                    let total: f64 = act.values().map(|p| p.as_f64().unwrap()).sum();
                    assert!((total - 1.0).abs() < 1e-9);
                }
            }
        }
    }
}
