//! Exact verification of the composite controller in closed loop.
//!
//! A configuration is (true state q, belief B) with q ∈ B. Under the composite strategy the
//! configurations form a finite graph, explored breadth first from every initial state q₀
//! with B₀ = {q ∈ Q₀ | Obs(q) = Obs(q₀)} ([`explore`]). At a system configuration the
//! branches are exactly the choices of [`Controller::choose`] at B:
//! - [`Choice::Progress`]: one *random* branch per action of the support
//!   (q' = T(q, a), B' = Obs(q') ∩ post(B, a));
//! - [`Choice::Sense`]: one *deterministic* branch, the answer that the true state gives
//!   (B' = B ∩ ⟦φ⟧ or B \ ⟦φ⟧);
//! - [`Choice::Fallback`] (a dead end: Assumption 1 fails) one random branch per action of
//!   allow(B); [`Choice::Stuck`] a losing stop;
//! - at an environment configuration, one *adversarial* branch per enabled move (a doomed
//!   state is a losing stop, a state without moves a winning one);
//! - at a random state's configuration, one *random* branch per move: nature takes each with
//!   a positive probability, so only the support matters to the almost-sure question.
//!
//! Reported: the number of configurations; whether no dead end is reachable (with a shortest
//! counterexample otherwise, breadth first so it has the fewest steps); and whether the task
//! holds almost surely against every environment behaviour. The latter is exact: in the Markov
//! decision process where the environment chooses and the system's randomisation and nature
//! are chance (an end component keeps every branch of a random configuration inside),
//! the environment can avoid F forever with positive probability iff a losing stop is
//! reachable or some end component inside the configurations whose true state is not in F is
//! reachable ([`end_components`]). A configuration budget bounds the exploration; past it the
//! result is incomplete.
//!
//! [`Choice::Progress`]: crate::composite::Choice::Progress
//! [`Choice::Sense`]: crate::composite::Choice::Sense
//! [`Choice::Fallback`]: crate::composite::Choice::Fallback
//! [`Choice::Stuck`]: crate::composite::Choice::Stuck

pub mod end_components;
pub mod explore;

pub use explore::{explore, ClosedLoop, Kind};

use crate::composite::{Controller, StepKind};
use crate::error::Result;
use crate::progress::ProgressMode;
use crate::solve::Solution;
use crate::stateset::StateSet;

/// Default configuration budget of one verification.
pub const DEFAULT_MAX_CONFIGURATIONS: u64 = 5_000_000;

/// One step of a counterexample or witness path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Step {
    /// What kind of step.
    pub kind: StepKind,
    /// Sensor index or action id (in the mover's namespace).
    pub id: u32,
    /// The sensor's answer, for sensing steps.
    pub value: Option<bool>,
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
    /// The strategy verified: the composite controller's progress mode (`paper`, `rank`,
    /// ...) or an exact controller (`exact-sure`, `exact-almost-sure`).
    pub mode: String,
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
    /// A path into an end component that avoids F, or to a losing stop (when not almost sure).
    pub losing_loop: Option<Path>,
    /// Some configurations (true state, belief) of that end component.
    pub loop_configurations: Vec<(u32, Vec<u32>)>,
    /// Sound bounds on the probability that the task holds, the worst case over the
    /// environment and over the initial states, random nature and the controller's coins
    /// by their probabilities; a dead end counts as a failure, an initial state whose belief
    /// leaves Win₁ as 0 (the controller cannot start). None when incomplete.
    pub probability: Option<(f64, f64)>,
}

/// Width of the intervals of [`Verification::probability`].
pub const PROBABILITY_EPSILON: f64 = 1e-9;

/// Sound bounds on the probability that F is visited infinitely often in an explored closed
/// loop, worst case over the environment and the initial configurations (see
/// [`Verification::probability`]).
fn closed_loop_probability(ex: &Explored<'_>, accepting: &StateSet) -> Option<(f64, f64)> {
    use crate::solve::mdp::{self, ExplicitModel, Limits, Role};
    if !ex.complete {
        return None;
    }
    if !ex.losing_initial.is_empty() {
        return Some((0.0, 0.0));
    }
    let n = ex.kind.len();
    let mut m = ExplicitModel {
        offsets: Vec::with_capacity(n + 1),
        ..Default::default()
    };
    m.offsets.push(0);
    for c in 0..n {
        m.dst.extend_from_slice(&ex.succ[c]);
        if ex.prob[c].len() == ex.succ[c].len() {
            m.prob.extend_from_slice(&ex.prob[c]);
        } else {
            m.prob.extend(std::iter::repeat_n(0.0, ex.succ[c].len()));
        }
        m.offsets.push(m.dst.len());
    }
    // The adversary maximises the co-Büchi objective (stay out of F from some point on).
    let role: Vec<Role> = (0..n)
        .map(|c| match ex.kind[c] {
            _ if ex.dead_end[c] => Role::Win,
            Kind::Loss => Role::Win,
            Kind::Win => Role::Lose,
            Kind::Adversarial => Role::Choose,
            Kind::Random | Kind::Deterministic => Role::Chance,
        })
        .collect();
    let stay: Vec<bool> = (0..n)
        .map(|c| !accepting.contains(ex.state[c] as usize))
        .collect();
    let limits = Limits {
        epsilon: PROBABILITY_EPSILON,
        deadline: None,
    };
    let co = mdp::max_cobuchi(&m, &role, &stay, limits);
    let initial = (0..n).filter(|&c| ex.parent[c].is_none());
    let (lo, hi) = initial.fold((1.0f64, 1.0f64), |(lo, hi), c| {
        (lo.min(1.0 - co.hi[c]), hi.min(1.0 - co.lo[c]))
    });
    Some((lo.max(0.0), hi.min(1.0)))
}

/// The path from an initial configuration to `target` along first-discovery edges (`parent`),
/// ending with `belief`.
pub(crate) fn path_along(
    parent: &[Option<(u32, Step)>],
    state: &[u32],
    target: u32,
    belief: Vec<u32>,
) -> Path {
    let mut steps = Vec::new();
    let mut c = target;
    while let Some((p, s)) = &parent[c as usize] {
        steps.push(s.clone());
        c = *p;
    }
    steps.reverse();
    Path {
        initial_state: state[c as usize],
        steps,
        belief,
    }
}

/// What a verdict reads of an explored closed loop, whatever the controller's memory (a
/// belief, or an exact controller's knowledge set and obligations): per configuration, in
/// breadth-first order, its true state, kind, successors, first-discovery edge and whether
/// the controller had no choice there.
pub(crate) struct Explored<'a> {
    pub state: &'a [u32],
    pub kind: &'a [Kind],
    pub succ: &'a [Vec<u32>],
    /// Probability of every successor of a random configuration (parallel to `succ`).
    pub prob: &'a [Vec<f64>],
    pub parent: &'a [Option<(u32, Step)>],
    pub dead_end: &'a [bool],
    pub complete: bool,
    pub losing_initial: &'a [u32],
    /// Distinct beliefs (or knowledge sets) met.
    pub beliefs: u64,
}

/// Why the task may fail with positive probability in an explored closed loop: a losing
/// stop (with no members), or an end component avoiding F — the configuration to show a path
/// to, and the component's members.
fn losing_configurations(ex: &Explored<'_>, accepting: &StateSet) -> Option<(u32, Vec<u32>)> {
    let n = ex.kind.len();
    if let Some(c) = (0..n).find(|&c| ex.kind[c] == Kind::Loss) {
        return Some((c as u32, Vec::new()));
    }
    let cand: Vec<bool> = (0..n)
        .map(|c| {
            !accepting.contains(ex.state[c] as usize)
                && !matches!(ex.kind[c], Kind::Win | Kind::Loss)
        })
        .collect();
    let members = end_components::end_component_avoiding(ex.kind, ex.succ, cand)?;
    let first = *members.iter().min()?;
    Some((first, members))
}

/// The verdict on an explored closed loop of the strategy `mode` for the task with accepting
/// states `accepting`; `belief_of(c)` is the belief (or knowledge set) reported with
/// configuration `c`.
pub(crate) fn verdict(
    ex: Explored<'_>,
    accepting: &StateSet,
    mode: String,
    belief_of: impl Fn(u32) -> Vec<u32>,
) -> Verification {
    let path_to = |c: u32| path_along(ex.parent, ex.state, c, belief_of(c));
    let dead_ends = ex.dead_end.iter().filter(|&&d| d).count() as u64;
    let probability = closed_loop_probability(&ex, accepting);
    // Breadth-first order: the first dead end has the fewest steps.
    let counterexample = ex
        .dead_end
        .iter()
        .position(|&d| d)
        .map(|c| path_to(c as u32));
    let (almost_sure, losing_loop, loop_configurations) = if !ex.complete {
        (None, None, Vec::new())
    } else {
        match losing_configurations(&ex, accepting) {
            Some((first, members)) => {
                let configurations = members
                    .iter()
                    .take(20)
                    .map(|&c| (ex.state[c as usize], belief_of(c)))
                    .collect();
                (Some(false), Some(path_to(first)), configurations)
            }
            None => (Some(ex.losing_initial.is_empty()), None, Vec::new()),
        }
    };
    Verification {
        mode,
        configurations: ex.state.len() as u64,
        beliefs: ex.beliefs,
        complete: ex.complete,
        losing_initial: ex.losing_initial.to_vec(),
        dead_end_free: dead_ends == 0,
        dead_ends,
        almost_sure,
        counterexample,
        losing_loop,
        loop_configurations,
        probability,
    }
}

/// The verdict on the composite controller's explored closed loop.
fn composite_verdict(cl: &ClosedLoop, sol: &Solution, mode: ProgressMode) -> Verification {
    let ex = Explored {
        state: &cl.state,
        kind: &cl.kind,
        succ: &cl.succ,
        prob: &cl.prob,
        parent: &cl.parent,
        dead_end: &cl.dead_end,
        complete: cl.complete,
        losing_initial: &cl.losing_initial,
        beliefs: cl.beliefs.len() as u64,
    };
    verdict(ex, &sol.game().accepting, mode.name().to_string(), |c| {
        cl.belief_of(c).states().to_vec()
    })
}

/// Verify `controller` in closed loop (exploring at most `max_configurations`).
pub fn verify_controller(
    controller: &mut Controller,
    max_configurations: u64,
) -> Result<Verification> {
    let cl = explore(controller, max_configurations)?;
    Ok(composite_verdict(
        &cl,
        controller.solution(),
        controller.mode(),
    ))
}

/// Verify the composite controller with progress mode `mode` on the solution's game.
pub fn verify(
    sol: &Solution,
    mode: ProgressMode,
    sensing_budget: u64,
    max_configurations: u64,
) -> Result<Verification> {
    verify_controller(
        &mut Controller::new(sol, mode, sensing_budget),
        max_configurations,
    )
}
