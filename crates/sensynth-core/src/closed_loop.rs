//! Exact verification of the composite controller in closed loop.
//!
//! A configuration is (true state q, belief B) with q ∈ B. Under the composite strategy the
//! configurations form a finite graph, explored breadth first from every initial state q₀
//! with B₀ = {q ∈ Q₀ | Obs(q) = Obs(q₀)}:
//! - at a system configuration where f_P(B) is defined, one *random* branch per action of its
//!   support (q' = T(q, a), B' = Obs(q') ∩ post(B, a));
//! - where f_P(B) is undefined and f_S(B) = φ, one *deterministic* branch: the answer that
//!   the true state gives (B' = B ∩ ⟦φ⟧ or B \ ⟦φ⟧);
//! - where both are undefined (a dead end: Assumption 1 fails) the planner's fallback, one
//!   random branch per action of allow(B), or a losing stop when allow(B) is empty;
//! - at an environment configuration, one *adversarial* branch per enabled move.
//!
//! Reported: the number of configurations; whether no dead end is reachable (with a shortest
//! counterexample otherwise, breadth first so it has the fewest steps); and whether the task
//! holds almost surely against every environment behaviour. The latter is exact: in the Markov
//! decision process where the environment chooses and the system's randomisation is chance,
//! the environment can avoid F forever with positive probability iff a losing stop is
//! reachable or some end component inside the configurations whose true state is not in F is
//! reachable. End components are found by the classic refinement: take the strongly connected
//! components of the candidate set, drop random and deterministic configurations with an edge
//! leaving their component and environment configurations with no edge staying in it, repeat.
//! A configuration budget bounds the exploration; past it the result is incomplete.

use crate::belief::Belief;
use crate::error::Result;
use crate::game::{Game, Player};
use crate::progress::{ProgressMode, ProgressTables};
use crate::sensing::{SensingAnswer, SensingStrategy};
use crate::solve::Solution;
use rustc_hash::FxHashMap;
use std::collections::VecDeque;

/// One step of a counterexample or witness path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Step {
    /// 0 sensing, 1 system action, 2 environment move (as in traces).
    pub kind: u8,
    /// Sensor index or action id.
    pub id: u32,
    /// Sensor answer (1/0), -1 for physical steps.
    pub value: i8,
    /// True state after the step.
    pub state: u32,
    /// Observation after the step.
    pub obs: u32,
}

/// A path of the closed loop from an initial state.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Path {
    /// The true initial state.
    pub initial_state: u32,
    /// The steps.
    pub steps: Vec<Step>,
    /// The belief at the end of the path.
    pub belief: Vec<u32>,
}

/// The verdict of [`verify`].
#[derive(Clone, Debug)]
pub struct Verification {
    /// Progress mode verified.
    pub mode: ProgressMode,
    /// Configurations explored.
    pub configurations: u64,
    /// Distinct beliefs met.
    pub beliefs: u64,
    /// Was the whole reachable closed loop explored?
    pub complete: bool,
    /// Initial states whose initial belief leaves Win₁ (the run cannot start).
    pub losing_initial: Vec<u32>,
    /// No reachable dead end (Assumption 1 holds on every reachable belief).
    pub dead_end_free: bool,
    /// Dead-end configurations met.
    pub dead_ends: u64,
    /// Almost-sure satisfaction against every environment (None when incomplete).
    pub almost_sure: Option<bool>,
    /// A shortest path to a dead end.
    pub counterexample: Option<Path>,
    /// A path into an end component that avoids F (when not almost sure).
    pub losing_loop: Option<Path>,
    /// Some configurations (true state, belief) of that end component.
    pub loop_configurations: Vec<(u32, Vec<u32>)>,
}

#[derive(Copy, Clone, PartialEq, Eq)]
enum Kind {
    Random,
    Deterministic,
    Adversarial,
    Win,
    Loss,
}

struct Graph {
    q: Vec<u32>,
    belief: Vec<u32>,
    kind: Vec<Kind>,
    dead_end: Vec<bool>,
    parent: Vec<(u32, Step)>,
    succ: Vec<Vec<u32>>,
}

/// Verify the composite controller with progress mode `mode` on `game`.
pub fn verify(
    game: &Game,
    sol: &Solution,
    tables: &ProgressTables,
    mode: ProgressMode,
    sensing_budget: u64,
    max_configurations: u64,
) -> Result<Verification> {
    let mut sensing = SensingStrategy::new(mode, sensing_budget);
    let obs = &game.graph.obs;
    let mut beliefs: FxHashMap<Belief, u32> = FxHashMap::default();
    let mut belief_list: Vec<Belief> = Vec::new();
    let mut index: FxHashMap<(u32, u32), u32> = FxHashMap::default();
    let mut g = Graph {
        q: vec![],
        belief: vec![],
        kind: vec![],
        dead_end: vec![],
        parent: vec![],
        succ: vec![],
    };
    let mut queue: VecDeque<u32> = VecDeque::new();
    let mut complete = true;
    let mut losing_initial = Vec::new();
    const ROOT: u32 = u32::MAX;

    let intern_belief =
        |b: Belief, beliefs: &mut FxHashMap<Belief, u32>, list: &mut Vec<Belief>| -> u32 {
            if let Some(&i) = beliefs.get(&b) {
                return i;
            }
            let i = list.len() as u32;
            beliefs.insert(b.clone(), i);
            list.push(b);
            i
        };

    // Initial configurations.
    for &q0 in &game.graph.initial {
        let b0 = Belief::initial(game, obs[q0 as usize])?;
        if b0.states().iter().any(|&q| !sol.win.contains(q as usize)) {
            losing_initial.push(q0);
            continue;
        }
        let bi = intern_belief(b0, &mut beliefs, &mut belief_list);
        if let std::collections::hash_map::Entry::Vacant(e) = index.entry((q0, bi)) {
            let id = g.q.len() as u32;
            e.insert(id);
            g.q.push(q0);
            g.belief.push(bi);
            g.kind.push(Kind::Win);
            g.dead_end.push(false);
            g.parent.push((
                ROOT,
                Step {
                    kind: 255,
                    id: 0,
                    value: -1,
                    state: q0,
                    obs: obs[q0 as usize],
                },
            ));
            g.succ.push(Vec::new());
            queue.push_back(id);
        }
    }

    while let Some(c) = queue.pop_front() {
        let q = g.q[c as usize];
        let b = belief_list[g.belief[c as usize] as usize].clone();
        // (next state, next belief, step) of every branch.
        let mut branches: Vec<(u32, Belief, Step)> = Vec::new();
        let kind;
        match game.owner(q) {
            Player::Environment => {
                let gg = &game.graph.graph;
                if game.is_doomed(q) {
                    kind = Kind::Loss;
                } else if gg.degree(q) == 0 {
                    kind = Kind::Win;
                } else {
                    kind = Kind::Adversarial;
                    let post = b.post(game, None);
                    for e in gg.edges(q) {
                        let q2 = gg.dst(e);
                        let b2 = b.observe(game, post.clone(), obs[q2 as usize])?;
                        branches.push((
                            q2,
                            b2,
                            Step {
                                kind: 2,
                                id: gg.action(e),
                                value: -1,
                                state: q2,
                                obs: obs[q2 as usize],
                            },
                        ));
                    }
                }
            }
            Player::System => {
                let actions = match tables.support(b.states(), mode) {
                    Some(s) => Some(s),
                    None => match sensing.query(game, tables, b.states()) {
                        SensingAnswer::Sense { sensor, .. } => {
                            let v = game.sensors.is_true(sensor as usize, q);
                            let b2 = b.revise(game, sensor as usize, v)?;
                            branches.push((
                                q,
                                b2,
                                Step {
                                    kind: 0,
                                    id: sensor,
                                    value: v as i8,
                                    state: q,
                                    obs: obs[q as usize],
                                },
                            ));
                            None
                        }
                        SensingAnswer::Reach => {
                            return Err(crate::error::Error::invalid(
                                "verify(): an empty belief was met",
                            ));
                        }
                        SensingAnswer::Unsolvable | SensingAnswer::OverBudget { .. } => {
                            g.dead_end[c as usize] = true;
                            Some(tables.allowed_actions(b.states()))
                        }
                    },
                };
                match actions {
                    None => kind = Kind::Deterministic,
                    Some(acts) if acts.is_empty() => kind = Kind::Loss,
                    Some(acts) => {
                        kind = Kind::Random;
                        for a in acts {
                            let Some(q2) = game.successor(q, a) else {
                                continue;
                            };
                            let b2 = b.after_action(game, a, obs[q2 as usize])?;
                            branches.push((
                                q2,
                                b2,
                                Step {
                                    kind: 1,
                                    id: a,
                                    value: -1,
                                    state: q2,
                                    obs: obs[q2 as usize],
                                },
                            ));
                        }
                    }
                }
            }
        }
        g.kind[c as usize] = kind;
        for (q2, b2, step) in branches {
            let bi = intern_belief(b2, &mut beliefs, &mut belief_list);
            let id = match index.get(&(q2, bi)) {
                Some(&id) => id,
                None => {
                    if g.q.len() as u64 >= max_configurations {
                        complete = false;
                        continue;
                    }
                    let id = g.q.len() as u32;
                    index.insert((q2, bi), id);
                    g.q.push(q2);
                    g.belief.push(bi);
                    g.kind.push(Kind::Win);
                    g.dead_end.push(false);
                    g.parent.push((c, step));
                    g.succ.push(Vec::new());
                    queue.push_back(id);
                    id
                }
            };
            g.succ[c as usize].push(id);
        }
    }

    let n = g.q.len();
    let path_to = |target: u32| -> Path {
        let mut steps = Vec::new();
        let mut c = target;
        loop {
            let (p, s) = &g.parent[c as usize];
            if *p == ROOT {
                break;
            }
            steps.push(s.clone());
            c = *p;
        }
        steps.reverse();
        Path {
            initial_state: g.q[c as usize],
            steps,
            belief: belief_list[g.belief[target as usize] as usize]
                .states()
                .to_vec(),
        }
    };
    let dead_ends = g.dead_end.iter().filter(|&&d| d).count() as u64;
    // BFS order: the first dead end has the fewest steps.
    let counterexample = (0..n).find(|&c| g.dead_end[c]).map(|c| path_to(c as u32));
    let mut almost_sure = None;
    let mut losing_loop = None;
    let mut loop_configurations = Vec::new();
    if complete {
        if let Some(c) = (0..n).find(|&c| g.kind[c] == Kind::Loss) {
            almost_sure = Some(false);
            losing_loop = Some(path_to(c as u32));
        } else {
            let cand: Vec<bool> = (0..n)
                .map(|c| {
                    !game.accepting.contains(g.q[c] as usize)
                        && !matches!(g.kind[c], Kind::Win | Kind::Loss)
                })
                .collect();
            let mec = end_component_avoiding(&g, cand);
            match mec {
                Some(members) => {
                    almost_sure = Some(false);
                    let first = *members.iter().min().unwrap_or(&0);
                    losing_loop = Some(path_to(first));
                    loop_configurations = members
                        .iter()
                        .take(20)
                        .map(|&c| {
                            (
                                g.q[c as usize],
                                belief_list[g.belief[c as usize] as usize].states().to_vec(),
                            )
                        })
                        .collect();
                }
                None => almost_sure = Some(losing_initial.is_empty()),
            }
        }
    }
    Ok(Verification {
        mode,
        configurations: n as u64,
        beliefs: belief_list.len() as u64,
        complete,
        losing_initial,
        dead_end_free: dead_ends == 0,
        dead_ends,
        almost_sure,
        counterexample,
        losing_loop,
        loop_configurations,
    })
}

/// Members of one end component inside `cand`, or None.
fn end_component_avoiding(g: &Graph, mut cand: Vec<bool>) -> Option<Vec<u32>> {
    loop {
        let comp = tarjan(&g.succ, &cand);
        let mut changed = false;
        for v in 0..cand.len() {
            if !cand[v] {
                continue;
            }
            let same = |w: &u32| cand[*w as usize] && comp[*w as usize] == comp[v];
            let keep = match g.kind[v] {
                Kind::Random | Kind::Deterministic => g.succ[v].iter().all(same),
                Kind::Adversarial => g.succ[v].iter().any(same),
                Kind::Win | Kind::Loss => false,
            };
            if !keep {
                cand[v] = false;
                changed = true;
            }
        }
        if !changed {
            // Every remaining configuration keeps an edge inside its component.
            let v = (0..cand.len()).find(|&v| cand[v])?;
            let c = comp[v];
            return Some(
                (0..cand.len())
                    .filter(|&w| cand[w] && comp[w] == c)
                    .map(|w| w as u32)
                    .collect(),
            );
        }
    }
}

/// Strongly connected components (iterative Tarjan) of the subgraph induced by `alive`.
fn tarjan(succ: &[Vec<u32>], alive: &[bool]) -> Vec<u32> {
    let n = succ.len();
    const UNSEEN: u32 = u32::MAX;
    let mut index = vec![UNSEEN; n];
    let mut low = vec![0u32; n];
    let mut comp = vec![UNSEEN; n];
    let mut on_stack = vec![false; n];
    let mut stack: Vec<u32> = Vec::new();
    let mut next = 0u32;
    let mut ncomp = 0u32;
    let mut call: Vec<(u32, usize)> = Vec::new();
    for root in 0..n {
        if !alive[root] || index[root] != UNSEEN {
            continue;
        }
        call.push((root as u32, 0));
        index[root] = next;
        low[root] = next;
        next += 1;
        stack.push(root as u32);
        on_stack[root] = true;
        while let Some(&mut (v, ref mut i)) = call.last_mut() {
            let vu = v as usize;
            if *i < succ[vu].len() {
                let w = succ[vu][*i] as usize;
                *i += 1;
                if !alive[w] {
                    continue;
                }
                if index[w] == UNSEEN {
                    index[w] = next;
                    low[w] = next;
                    next += 1;
                    stack.push(w as u32);
                    on_stack[w] = true;
                    call.push((w as u32, 0));
                } else if on_stack[w] {
                    low[vu] = low[vu].min(index[w]);
                }
            } else {
                call.pop();
                if let Some(&(p, _)) = call.last() {
                    low[p as usize] = low[p as usize].min(low[vu]);
                }
                if low[vu] == index[vu] {
                    while let Some(w) = stack.pop() {
                        on_stack[w as usize] = false;
                        comp[w as usize] = ncomp;
                        if w == v {
                            break;
                        }
                    }
                    ncomp += 1;
                }
            }
        }
    }
    comp
}

/// The outcome of [`design_sensors`].
#[derive(Clone, Debug)]
pub struct SensorDesign {
    /// Indices (into the candidate sensors) of the chosen set, increasing.
    pub keep: Vec<usize>,
    /// Total cost of the chosen set.
    pub cost: f64,
    /// Did the full candidate set pass (dead-end free and almost sure, completely explored)?
    pub full_set_ok: bool,
    /// Verifications run.
    pub verifications: u32,
}

/// Greedy sensor design: starting from all candidates, try to drop each sensor, most
/// expensive first (ties: the last declared first), and keep the removal when the closed loop
/// stays completely explored, dead-end free and almost-sure winning. The result is minimal
/// for inclusion: no single sensor of it can be dropped.
pub fn design_sensors(
    game: &Game,
    sol: &Solution,
    mode: ProgressMode,
    costs: &[f64],
    sensing_budget: u64,
    max_configurations: u64,
) -> Result<SensorDesign> {
    let m = game.sensors.len();
    if costs.len() != m {
        return Err(crate::error::Error::LengthMismatch {
            what: "sensor costs".into(),
            expected: m,
            got: costs.len(),
        });
    }
    let tables = ProgressTables::new(game, sol);
    let ok = |keep: &[usize]| -> Result<bool> {
        let g = game.with_sensors(game.sensors.select(keep));
        let v = verify(&g, sol, &tables, mode, sensing_budget, max_configurations)?;
        Ok(v.complete && v.dead_end_free && v.almost_sure == Some(true))
    };
    let mut keep: Vec<usize> = (0..m).collect();
    let mut verifications = 1;
    let full_set_ok = ok(&keep)?;
    if full_set_ok {
        let mut order: Vec<usize> = (0..m).collect();
        order.sort_by(|&a, &b| costs[b].total_cmp(&costs[a]).then(b.cmp(&a)));
        for i in order {
            let trial: Vec<usize> = keep.iter().copied().filter(|&k| k != i).collect();
            verifications += 1;
            if ok(&trial)? {
                keep = trial;
            }
        }
    }
    let cost = keep.iter().map(|&i| costs[i]).sum();
    Ok(SensorDesign {
        keep,
        cost,
        full_set_ok,
        verifications,
    })
}
