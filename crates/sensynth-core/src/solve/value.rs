//! Values of 2½-player Büchi games, as certified intervals.
//!
//! value(q) = sup_σ inf_τ Pr_q^{σ,τ}[F infinitely often], random states moving by their
//! probabilities. Turn-based stochastic Büchi games have pure memoryless optimal strategies
//! for both players (Chatterjee, Jurdziński and Henzinger, SODA'04), so the value is
//! `max_σ val(σ) = min_τ val(τ)` over pure memoryless strategies, where val(σ) is the value of
//! the Markov decision process left to the adversary once σ is fixed, and val(τ) that of the
//! one left to the system once τ is fixed.
//!
//! **Soundness comes from evaluation, not from the search.** Whatever strategies the search
//! finds, the result reports lo = the lower end of a sound interval for val(σ) and hi = the
//! upper end of one for val(τ) ([`super::mdp`]: end components and interval iteration), so
//! lo ≤ val(σ) ≤ value ≤ val(τ) ≤ hi holds for every state, at every stage. The search only
//! decides how fast the two meet; the result is *complete* when hi − lo ≤ ε everywhere.
//!
//! **Where numbers are needed.** Win₁ of the qualitative solver ([`super::buchi`]) is exactly
//! the value-1 region, and WS wins there almost surely, so those states are 1 and the
//! strategies there are WS (for the adversary any move: all stay in Win₁). States from which
//! no path reaches F or a won stop are 0.
//!
//! **The search** is strategy iteration for each side, with the improvement step of
//! Chatterjee and Henzinger (*strategy improvement for stochastic parity games*, STACS'06) in
//! the form of its fixed point: given the current values v, a side's new strategy plays,
//! within each *value class* (states of equal v), a positive attractor strategy towards the
//! class's good exits. For the system: the moves that keep v (a profitable switch when v grows),
//! towards F, the random states with a successor in another class (whose average keeps v) and
//! the adversary states that can only leave upwards; for the adversary, dually, towards the
//! largest set where it can keep the play out of F within the class, and its own good exits.
//! With exact values these are the optimal strategies of CJH'04 (in each class of value r > 0
//! the system wins "F or exit" almost surely, and v is a martingale under its strategy); the
//! search stops when a side's strategy no longer changes or the interval is tight.

use super::buchi::Solution;
use super::mdp::{self, Bounds, Limits, Model, Role};
use crate::error::{Error, Result};
use crate::game::{Game, Player};
use std::collections::VecDeque;
use std::ops::Range;
use std::sync::Arc;
use std::time::Instant;

/// Default width of the intervals.
pub const DEFAULT_EPSILON: f64 = 1e-6;

impl Model for Game {
    fn num_states(&self) -> usize {
        Game::num_states(self)
    }
    fn edges(&self, q: u32) -> Range<usize> {
        self.graph.graph.edges(q)
    }
    fn dst(&self, e: usize) -> u32 {
        self.graph.graph.dst(e)
    }
    fn prob(&self, q: u32, e: usize) -> f64 {
        self.probability(q, e)
    }
}

/// Options of [`values`].
#[derive(Clone, Copy, Debug)]
pub struct ValueOptions {
    /// The largest width hi − lo allowed (0 < ε < 1).
    pub epsilon: f64,
    /// Rounds of strategy iteration per side, at most.
    pub max_iterations: u32,
    /// Stop (incomplete) once this instant has passed.
    pub deadline: Option<Instant>,
}

impl Default for ValueOptions {
    fn default() -> Self {
        ValueOptions {
            epsilon: DEFAULT_EPSILON,
            max_iterations: 100,
            deadline: None,
        }
    }
}

/// Check that `epsilon` is a width the solver can be asked for.
pub fn check_epsilon(epsilon: f64) -> Result<()> {
    if !(epsilon > 0.0 && epsilon < 1.0) {
        return Err(Error::invalid(format!(
            "epsilon must be strictly between 0 and 1, got {epsilon}"
        )));
    }
    Ok(())
}

/// The values of a game: an interval per state, the two strategies that certify it, and the
/// game they belong to.
#[derive(Clone, Debug)]
pub struct Values {
    solution: Solution,
    /// Lower bounds: the system's strategy gets at least this against every adversary.
    pub lo: Vec<f64>,
    /// Upper bounds: against the adversary's strategy no system strategy gets more.
    pub hi: Vec<f64>,
    /// The system's action id at every system state that has a move.
    pub strategy: Vec<Option<u32>>,
    /// The adversary's action id at every environment state that has a move.
    pub adversary: Vec<Option<u32>>,
    /// The width asked for.
    pub epsilon: f64,
    /// Is hi − lo ≤ ε at every state?
    pub complete: bool,
    /// Strategy evaluations made (both sides).
    pub evaluations: u32,
}

impl Values {
    /// The solution (and game) the values belong to.
    pub fn solution(&self) -> &Solution {
        &self.solution
    }

    /// The game.
    pub fn game(&self) -> &Arc<Game> {
        self.solution.game()
    }

    /// The interval at the initial states: the smallest lower and the smallest upper bound.
    pub fn initial(&self) -> (f64, f64) {
        let init = &self.game().graph.initial;
        let lo = init
            .iter()
            .map(|&q| self.lo[q as usize])
            .fold(1.0, f64::min);
        let hi = init
            .iter()
            .map(|&q| self.hi[q as usize])
            .fold(1.0, f64::min);
        (lo, hi)
    }
}

/// How the game's states move once one side's strategy is fixed.
fn roles(
    game: &Game,
    fixed: Player,
    strategy: &[Option<u32>],
    shortcut: Option<&Solution>,
) -> Vec<Role> {
    let n = game.num_states();
    let g = &game.graph.graph;
    // The roles of the MDP where the side that is not `fixed` chooses; Win/Lose are for the
    // chooser. The system's MDP maximises Büchi; the adversary's maximises co-Büchi.
    let system_chooses = fixed == Player::Environment;
    (0..n as u32)
        .map(|q| {
            let won_for_system = |w: bool| {
                if w == system_chooses {
                    Role::Win
                } else {
                    Role::Lose
                }
            };
            if game.is_doomed(q) {
                return won_for_system(false);
            }
            if let Some(sol) = shortcut {
                if sol.is_winning(q) {
                    return won_for_system(true);
                }
            }
            let owner = game.owner(q);
            if g.degree(q) == 0 {
                // No move: lost for the player who must move (nature always moves).
                return won_for_system(owner != Player::System);
            }
            match owner {
                Player::Random => Role::Chance,
                p if p == fixed => match strategy[q as usize] {
                    Some(a) => g
                        .out(q)
                        .find(|&(_, act, _)| act == a)
                        .map(|(e, _, _)| Role::Fixed(e as u32))
                        .unwrap_or(Role::Chance),
                    // No strategy given (cannot happen for states with moves): chance.
                    None => Role::Chance,
                },
                _ => Role::Choose,
            }
        })
        .collect()
}

/// Sound bounds on val(σ), the value of the system's strategy σ against its best adversary,
/// per state. With `shortcut`, the states of Win₁ are 1 (σ must be WS there).
pub fn evaluate_system(
    game: &Game,
    sigma: &[Option<u32>],
    shortcut: Option<&Solution>,
    limits: Limits,
) -> Bounds {
    let mut phases = crate::timing::Phases::start("evaluate σ");
    let role = roles(game, Player::System, sigma, shortcut);
    phases.done("roles");
    let stay: Vec<bool> = (0..game.num_states())
        .map(|q| !game.accepting.contains(q))
        .collect();
    let co = mdp::max_cobuchi(game, &role, &stay, limits);
    Bounds {
        lo: co.hi.iter().map(|h| (1.0 - h).max(0.0)).collect(),
        hi: co.lo.iter().map(|l| (1.0 - l).min(1.0)).collect(),
        complete: co.complete,
        sweeps: co.sweeps,
    }
}

/// Sound bounds on val(τ), the best value of a system strategy against the adversary's τ.
pub fn evaluate_adversary(
    game: &Game,
    tau: &[Option<u32>],
    shortcut: Option<&Solution>,
    limits: Limits,
) -> Bounds {
    let mut phases = crate::timing::Phases::start("evaluate τ");
    let role = roles(game, Player::Environment, tau, shortcut);
    phases.done("roles");
    let hit: Vec<bool> = (0..game.num_states())
        .map(|q| game.accepting.contains(q))
        .collect();
    mdp::max_buchi(game, &role, &hit, limits)
}

const INF: u32 = u32::MAX;

/// The system's class strategy for the values `v` (see the module docs): at every system
/// state outside Win₁ with moves, a move keeping v (within `tol`) towards the least attractor
/// rank of F and the class's good exits.
fn system_step(sol: &Solution, v: &[f64], tol: f64) -> Vec<Option<u32>> {
    let game = sol.game();
    let g = &game.graph.graph;
    let n = game.num_states();
    let best = |q: u32| g.out(q).map(|(_, _, s)| v[s as usize]).fold(0.0, f64::max);
    let mut rank = vec![INF; n];
    let mut count = vec![0u32; n];
    let mut queue = VecDeque::new();
    for q in 0..n as u32 {
        let qi = q as usize;
        if game.is_doomed(q) {
            continue;
        }
        let owner = game.owner(q);
        let deg = g.degree(q);
        let target = sol.is_winning(q)
            || (deg == 0 && owner != Player::System)
            || (deg > 0 && game.accepting.contains(qi))
            || match owner {
                Player::Random => g
                    .out(q)
                    .any(|(_, _, s)| (v[s as usize] - v[qi]).abs() > tol),
                // An adversary state that could leave upwards is no target: it may stay.
                Player::Environment | Player::System => false,
            };
        if owner == Player::Environment && !target {
            // Moves leaving upwards count as taken: the adversary would only lose by them.
            count[qi] = g
                .out(q)
                .filter(|&(_, _, s)| v[s as usize] <= v[qi] + tol)
                .count() as u32;
        }
        if target || (owner == Player::Environment && deg > 0 && count[qi] == 0) {
            rank[qi] = 0;
            queue.push_back(q);
        }
    }
    while let Some(s) = queue.pop_front() {
        let r = rank[s as usize] + 1;
        game.rev.for_each_pred(s, |p| {
            let pi = p as usize;
            if rank[pi] != INF || game.is_doomed(p) {
                return;
            }
            let join = match game.owner(p) {
                Player::Environment => {
                    if v[s as usize] <= v[pi] + tol {
                        count[pi] -= 1;
                    }
                    count[pi] == 0
                }
                Player::Random => true,
                Player::System => v[s as usize] >= best(p) - tol,
            };
            if join {
                rank[pi] = r;
                queue.push_back(p);
            }
        });
    }
    (0..n as u32)
        .map(|q| {
            if game.owner(q) != Player::System || g.degree(q) == 0 {
                return None;
            }
            if sol.is_winning(q) {
                return sol.strategy(q);
            }
            let b = best(q);
            g.out(q)
                .filter(|&(_, _, s)| v[s as usize] >= b - tol)
                .min_by(|x, y| {
                    let (rx, ry) = (rank[x.2 as usize], rank[y.2 as usize]);
                    rx.cmp(&ry)
                        .then(v[y.2 as usize].total_cmp(&v[x.2 as usize]))
                        .then(x.0.cmp(&y.0))
                })
                .map(|(_, a, _)| a)
        })
        .collect()
}

/// The adversary's class strategy for the values `v` (see the module docs): the largest set
/// X where it keeps the play out of F (or at its good exits) within the classes, and moves
/// keeping v towards the least attractor rank of X elsewhere.
fn adversary_step(sol: &Solution, v: &[f64], tol: f64) -> Vec<Option<u32>> {
    let game = sol.game();
    let g = &game.graph.graph;
    let n = game.num_states();
    let worst = |q: u32| g.out(q).map(|(_, _, s)| v[s as usize]).fold(1.0, f64::min);
    let opt = |q: u32, s: u32| v[s as usize] <= worst(q) + tol;
    let down = |q: u32, s: u32| v[s as usize] < v[q as usize] - tol;
    // Good stops and exits for the adversary.
    let good: Vec<bool> = (0..n as u32)
        .map(|q| {
            let qi = q as usize;
            if game.is_doomed(q) {
                return true;
            }
            if sol.is_winning(q) {
                return false;
            }
            let owner = game.owner(q);
            if g.degree(q) == 0 {
                return owner == Player::System;
            }
            match owner {
                Player::Random => g
                    .out(q)
                    .any(|(_, _, s)| (v[s as usize] - v[qi]).abs() > tol),
                // A system state that could leave downwards is no good stop (it may stay),
                // unless it can only leave downwards.
                Player::System => g.out(q).all(|(_, _, s)| v[s as usize] < v[qi] - tol),
                Player::Environment => false,
            }
        })
        .collect();
    // The co-Büchi fixed point μW. νX. (¬F ∧ Pre₂(X)) ∨ Pre₂(W), one level per round: X_k is
    // the greatest set of decided states (good ones and those of earlier levels) and states
    // outside F the adversary can keep the play in; the adversary's positive attractor to X_k
    // is decided at level k. A state's key is (level, 0) when it is in X_k, (level, rank) when
    // attracted: τ moves to a successor of smaller key.
    let mut key: Vec<(u32, u32)> = (0..n)
        .map(|q| if good[q] { (0, 0) } else { (INF, INF) })
        .collect();
    let decided = |key: &[(u32, u32)], q: usize| key[q].0 != INF;
    let mut count = vec![0u32; n];
    let mut level = 0u32;
    loop {
        level += 1;
        let mut in_x: Vec<bool> = (0..n as u32)
            .map(|q| {
                let qi = q as usize;
                decided(&key, qi)
                    || (!sol.is_winning(q)
                        && !game.is_doomed(q)
                        && g.degree(q) > 0
                        && !game.accepting.contains(qi))
            })
            .collect();
        let mut removed = VecDeque::new();
        for q in 0..n as u32 {
            let qi = q as usize;
            if !in_x[qi] || decided(&key, qi) {
                continue;
            }
            let keep = match game.owner(q) {
                Player::Environment => {
                    count[qi] = g
                        .out(q)
                        .filter(|&(_, _, s)| in_x[s as usize] && opt(q, s))
                        .count() as u32;
                    count[qi] > 0
                }
                // The system's moves leaving downwards count as staying: it would only
                // lose by them.
                _ => g.out(q).all(|(_, _, s)| in_x[s as usize] || down(q, s)),
            };
            if !keep {
                removed.push_back(q);
            }
        }
        for &q in &removed {
            in_x[q as usize] = false;
        }
        while let Some(s) = removed.pop_front() {
            game.rev.for_each_pred(s, |p| {
                let pi = p as usize;
                if !in_x[pi] || decided(&key, pi) {
                    return;
                }
                let drop = match game.owner(p) {
                    Player::Environment => {
                        if opt(p, s) {
                            count[pi] -= 1;
                        }
                        count[pi] == 0
                    }
                    Player::System => !down(p, s),
                    Player::Random => true,
                };
                if drop {
                    in_x[pi] = false;
                    removed.push_back(p);
                }
            });
        }
        // The adversary's positive attractor to X_k.
        let mut rank = vec![INF; n];
        let mut queue = VecDeque::new();
        for q in 0..n as u32 {
            let qi = q as usize;
            if in_x[qi] {
                rank[qi] = 0;
                queue.push_back(q);
            } else if game.owner(q) == Player::System {
                count[qi] = g.out(q).filter(|&(_, _, s)| !down(q, s)).count() as u32;
            }
        }
        while let Some(s) = queue.pop_front() {
            let r = rank[s as usize] + 1;
            game.rev.for_each_pred(s, |p| {
                let pi = p as usize;
                if rank[pi] != INF || game.is_doomed(p) || sol.is_winning(p) {
                    return;
                }
                let join = match game.owner(p) {
                    Player::System => {
                        if !down(p, s) {
                            count[pi] -= 1;
                        }
                        count[pi] == 0
                    }
                    Player::Random => true,
                    Player::Environment => opt(p, s),
                };
                if join {
                    rank[pi] = r;
                    queue.push_back(p);
                }
            });
        }
        let mut grew = false;
        for q in 0..n {
            if rank[q] != INF && !decided(&key, q) {
                key[q] = (level, rank[q]);
                grew = true;
            }
        }
        if !grew {
            break;
        }
    }
    (0..n as u32)
        .map(|q| {
            if game.owner(q) != Player::Environment || g.degree(q) == 0 {
                return None;
            }
            g.out(q)
                .filter(|&(_, _, s)| opt(q, s))
                .min_by(|x, y| {
                    key[x.2 as usize]
                        .cmp(&key[y.2 as usize])
                        .then(v[x.2 as usize].total_cmp(&v[y.2 as usize]))
                        .then(x.0.cmp(&y.0))
                })
                .map(|(_, a, _)| a)
        })
        .collect()
}

/// One step of strategy improvement for `player` from its strategy's own values `v`: the
/// profitable switches (a move whose successor is better by more than `tol`, to the best
/// successor), or, where there are none, the class step.
fn improve(
    sol: &Solution,
    current: &[Option<u32>],
    v: &[f64],
    tol: f64,
    player: Player,
) -> Vec<Option<u32>> {
    let game = sol.game();
    let g = &game.graph.graph;
    let up = player == Player::System;
    let better = |a: f64, b: f64| if up { a > b + tol } else { a < b - tol };
    let mut next = current.to_vec();
    let mut switched = false;
    for q in 0..game.num_states() as u32 {
        if game.owner(q) != player || g.degree(q) == 0 || game.is_doomed(q) {
            continue;
        }
        if up && sol.is_winning(q) {
            continue;
        }
        let Some(a) = current[q as usize] else {
            continue;
        };
        let Some(now) = g.successor(q, a) else {
            continue;
        };
        let best = g.out(q).fold(None, |acc: Option<(u32, f64)>, (_, b, s)| {
            let x = v[s as usize];
            match acc {
                Some((_, y)) if !better(x, y) => acc,
                _ => Some((b, x)),
            }
        });
        if let Some((b, x)) = best {
            if better(x, v[now as usize]) {
                next[q as usize] = Some(b);
                switched = true;
            }
        }
    }
    if switched {
        next
    } else if up {
        system_step(sol, v, tol)
    } else {
        adversary_step(sol, v, tol)
    }
}

fn midpoint(b: &Bounds) -> Vec<f64> {
    b.lo.iter().zip(&b.hi).map(|(l, h)| 0.5 * (l + h)).collect()
}

/// Is `new` nowhere worse than `old` (for the side whose bounds grow when it improves)?
fn no_worse(new: &[f64], old: &[f64], tol: f64, up: bool) -> bool {
    new.iter()
        .zip(old)
        .all(|(&a, &b)| if up { a >= b - tol } else { a <= b + tol })
}

/// The values of the solution's game, as intervals of width at most `opts.epsilon` where the
/// search completes (see the module docs). `sol` gives Win₁ (value 1) and WS.
pub fn values(sol: &Solution, opts: &ValueOptions) -> Result<Values> {
    check_epsilon(opts.epsilon)?;
    let game = sol.game().clone();
    let n = game.num_states();
    let eps = opts.epsilon;
    let mut limits = Limits {
        epsilon: eps / 8.0,
        deadline: opts.deadline,
    };
    let mut tol = eps / 2.0;
    let timed_out = || opts.deadline.is_some_and(|d| Instant::now() > d);
    let mut evaluations = 0u32;
    let mut phases = crate::timing::Phases::start("values");
    let gap = |low: &Bounds, high: &Bounds| {
        low.lo
            .iter()
            .zip(&high.hi)
            .map(|(l, h)| h - l)
            .fold(0.0, f64::max)
    };
    // Without an adversary to choose (outside Win₁), val(τ) is the MDP's value itself: the
    // upper bounds are final and the system's best guide, so they come first.
    let g = &game.graph.graph;
    let adversary_chooses = (0..n as u32).any(|q| {
        game.owner(q) == Player::Environment
            && g.degree(q) > 0
            && !sol.is_winning(q)
            && !game.is_doomed(q)
    });
    let (mut sigma, mut low, mut tau, mut high);
    if adversary_chooses {
        // Start: 1 on Win₁, 0 elsewhere (the system heads for F and Win₁ with positive
        // probability).
        let start: Vec<f64> = (0..n as u32)
            .map(|q| if sol.is_winning(q) { 1.0 } else { 0.0 })
            .collect();
        sigma = system_step(sol, &start, tol);
        phases.done("system step");
        low = evaluate_system(&game, &sigma, Some(sol), limits);
        tau = adversary_step(sol, &midpoint(&low), tol);
        phases.done("adversary step");
        high = evaluate_adversary(&game, &tau, Some(sol), limits);
    } else {
        tau = vec![None; n];
        high = evaluate_adversary(&game, &tau, Some(sol), limits);
        sigma = system_step(sol, &midpoint(&high), tol);
        phases.done("system step");
        low = evaluate_system(&game, &sigma, Some(sol), limits);
    }
    evaluations += 2;
    // Values closer than the tolerance share a class, which may cost up to about that much
    // per step: where the interval stays wider than ε, the search goes on with a finer
    // tolerance and finer evaluations (at most twice).
    for refinement in 0..3 {
        if refinement > 0 {
            if gap(&low, &high) <= eps || timed_out() {
                break;
            }
            tol /= 16.0;
            limits.epsilon /= 16.0;
            low = evaluate_system(&game, &sigma, Some(sol), limits);
            high = evaluate_adversary(&game, &tau, Some(sol), limits);
            evaluations += 2;
        }
        let mut rounds = 0u32;
        while gap(&low, &high) > eps && rounds < opts.max_iterations && !timed_out() {
            rounds += 1;
            let mut changed = false;
            // Both sides improve from their own values (strategy iteration), else from the best
            // estimate so far, else from the other side's bounds; candidates are made lazily.
            let estimate = |low: &Bounds, high: &Bounds| -> Vec<f64> {
                low.lo
                    .iter()
                    .zip(&high.hi)
                    .map(|(&l, &h)| 0.5 * (l + h))
                    .collect()
            };
            let order: [u8; 3] = if adversary_chooses {
                [0, 1, 2]
            } else {
                [2, 0, 1]
            };
            for k in order {
                let s = match k {
                    0 => improve(sol, &sigma, &midpoint(&low), tol, Player::System),
                    1 => system_step(sol, &estimate(&low, &high), tol),
                    _ => system_step(sol, &midpoint(&high), tol),
                };
                phases.done("system step");
                if s == sigma {
                    continue;
                }
                let b = evaluate_system(&game, &s, Some(sol), limits);
                evaluations += 1;
                if no_worse(&b.lo, &low.lo, tol / 4.0, true) && b.lo != low.lo {
                    sigma = s;
                    low = b;
                    changed = true;
                    break;
                }
            }
            if gap(&low, &high) <= eps || timed_out() {
                break;
            }
            if adversary_chooses {
                for k in 0..3u8 {
                    let t = match k {
                        0 => improve(sol, &tau, &midpoint(&high), tol, Player::Environment),
                        1 => adversary_step(sol, &estimate(&low, &high), tol),
                        _ => adversary_step(sol, &midpoint(&low), tol),
                    };
                    phases.done("adversary step");
                    if t == tau {
                        continue;
                    }
                    let b = evaluate_adversary(&game, &t, Some(sol), limits);
                    evaluations += 1;
                    if no_worse(&b.hi, &high.hi, tol / 4.0, false) && b.hi != high.hi {
                        tau = t;
                        high = b;
                        changed = true;
                        break;
                    }
                }
            }
            if !changed {
                break;
            }
        }
    }
    let complete = gap(&low, &high) <= eps;
    // The adversary's strategy inside Win₁ is arbitrary (every move stays there): its first.
    for q in 0..n as u32 {
        if tau[q as usize].is_none() && game.owner(q) == Player::Environment && g.degree(q) > 0 {
            tau[q as usize] = g.out(q).next().map(|(_, a, _)| a);
        }
    }
    let hi: Vec<f64> = high
        .hi
        .iter()
        .zip(&low.lo)
        .map(|(&h, &l)| h.max(l))
        .collect();
    Ok(Values {
        solution: sol.clone(),
        lo: low.lo,
        hi,
        strategy: sigma,
        adversary: tau,
        epsilon: eps,
        complete,
        evaluations,
    })
}

/// What [`certify`] found.
#[derive(Clone, Debug)]
pub struct Certificate {
    /// Sound bounds on val(σ), evaluated on the whole game (Win₁ included).
    pub system: Bounds,
    /// Sound bounds on val(τ), evaluated on the whole game.
    pub adversary: Bounds,
    /// Do the fresh bounds confirm lo ≤ val(σ) and val(τ) ≤ hi at every state, up to their
    /// own width (ε/64)?
    pub holds: bool,
    /// The first state where it does not.
    pub failure: Option<u32>,
}

/// Re-check the values on their own: evaluate σ and τ again on the whole game (no shortcut
/// through Win₁), each on its own Markov decision process, and compare with lo and hi.
pub fn certify(values: &Values, deadline: Option<Instant>) -> Certificate {
    let game = values.game();
    let limits = Limits {
        epsilon: values.epsilon / 64.0,
        deadline,
    };
    let system = evaluate_system(game, &values.strategy, None, limits);
    let adversary = evaluate_adversary(game, &values.adversary, None, limits);
    // If lo and hi are sound, the fresh bounds, of width at most δ, confirm them up to δ.
    let delta = limits.epsilon + 1e-12;
    let failure = (0..game.num_states())
        .find(|&q| values.lo[q] > system.lo[q] + delta || values.hi[q] < adversary.hi[q] - delta);
    Certificate {
        system,
        adversary,
        holds: failure.is_none(),
        failure: failure.map(|q| q as u32),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::game::{Sensors, TurnGraph};
    use crate::solve::solve_buchi;
    use crate::stateset::StateSet;

    /// A state's owner and moves (action, target, probability: NaN where not random).
    type Row<'a> = (Player, &'a [(u32, u32, f64)]);

    /// A game from its rows.
    fn game(rows: &[Row<'_>], accepting: &[u32]) -> Arc<Game> {
        let n = rows.len();
        let (mut src, mut act, mut dst, mut prob) = (vec![], vec![], vec![], vec![]);
        for (q, (_, edges)) in rows.iter().enumerate() {
            for &(a, d, p) in edges.iter() {
                src.push(q as u32);
                act.push(a);
                dst.push(d);
                prob.push(p);
            }
        }
        let owner = rows.iter().map(|r| r.0).collect();
        let obs = (0..n as u32).collect();
        let names = |p: &str| (0..3).map(|i| format!("{p}{i}")).collect::<Vec<_>>();
        let tg = TurnGraph::with_probabilities(
            owner,
            obs,
            &[0],
            &src,
            &act,
            &dst,
            Some(&prob),
            names("a"),
            names("e"),
        )
        .unwrap();
        let acc = StateSet::from_ids(n, accepting.iter().copied());
        Arc::new(Game::new(tg, acc, Sensors::none(n)).unwrap())
    }

    const NAN: f64 = f64::NAN;

    #[test]
    fn an_adversary_that_may_loop_through_f_gambles() {
        // 0 (adversary, in F): loop, or a fair coin 1 to the won loop 2 or the lost loop 3.
        use Player::*;
        let g = game(
            &[
                (Environment, &[(0, 0, NAN), (1, 1, NAN)]),
                (Random, &[(0, 2, 0.5), (1, 3, 0.5)]),
                (System, &[(0, 2, NAN)]),
                (System, &[(0, 3, NAN)]),
            ],
            &[0, 2],
        );
        let sol = solve_buchi(&g);
        let v = values(&sol, &ValueOptions::default()).unwrap();
        assert!(v.complete);
        for (q, want) in [(0, 0.5), (1, 0.5), (2, 1.0), (3, 0.0)] {
            assert!(v.lo[q] <= want && want <= v.hi[q], "{q}: {v:?}");
            assert!(v.hi[q] - v.lo[q] <= 1e-6);
        }
        assert_eq!(v.adversary[0], Some(1), "the adversary gambles");
        assert!(certify(&v, None).holds);
    }

    #[test]
    fn the_system_chooses_the_better_coin() {
        // 0 (system): coin 1 (⅓ win) or coin 2 (¾ win); 3 won loop (F), 4 lost loop.
        use Player::*;
        let g = game(
            &[
                (System, &[(0, 1, NAN), (1, 2, NAN)]),
                (Random, &[(0, 3, 1.0 / 3.0), (1, 4, 2.0 / 3.0)]),
                (Random, &[(0, 3, 0.75), (1, 4, 0.25)]),
                (System, &[(0, 3, NAN)]),
                (System, &[(0, 4, NAN)]),
            ],
            &[3],
        );
        let sol = solve_buchi(&g);
        let v = values(&sol, &ValueOptions::default()).unwrap();
        assert!(v.complete && v.lo[0] <= 0.75 && 0.75 <= v.hi[0]);
        assert_eq!(v.strategy[0], Some(1));
        assert!(certify(&v, None).holds);
    }

    #[test]
    fn epsilon_is_checked() {
        use Player::*;
        let g = game(&[(System, &[(0, 0, NAN)])], &[0]);
        let sol = solve_buchi(&g);
        for e in [0.0, 1.0, -1.0, f64::NAN] {
            let opts = ValueOptions {
                epsilon: e,
                ..ValueOptions::default()
            };
            assert!(matches!(
                values(&sol, &opts),
                Err(Error::InvalidArgument(_))
            ));
        }
    }
}
