//! Noisy and delayed sensors: weighted beliefs, a risk-bounded decision rule, late answers.
//!
//! Model. A sensor's answer at state q is drawn from its likelihood table,
//! P(answer j | q) ([`crate::game::sensors::ErrorModel`]), independently at every query; it
//! may arrive d physical steps after the query. The environment moves by a stochastic model
//! ([`EnvModel`]: uniform over its enabled moves by default, or a weight per edge).
//!
//! Weighted belief ([`Posterior`]). The support is tracked exactly as by [`crate::belief`]
//! (an answer removes only the states where its likelihood is 0), and a posterior π over the
//! support by Bayes' law, with o the observation received:
//! - initial: π₀ uniform over B₀ (the simulator draws the initial state uniformly);
//! - after system action a: π'(q') ∝ Σ_{q: T(q,a)=q'} π(q), restricted to o;
//! - after an environment move: π'(q') ∝ Σ_q π(q) · P_env(q → q'), restricted to o;
//! - after answer j of sensor φ: π'(q) ∝ π(q) · P(j | q).
//!
//! Decision rule with risk δ ([`crate::planner::Planner`], see docs/noisy.md). The credible
//! set C_δ is the smallest prefix of the support ordered by decreasing weight (ties by state
//! id) holding at least 1 − δ of π. If f_P(C_δ) is defined, act with it. Otherwise sense with
//! f_S(C_δ), the paper's sensing strategy on the credible set (the sensor that reaches a set
//! where f_P is defined with the fewest worst-case readings if the answers were right), up to
//! a reading budget per decision; a noisy answer shifts weight and so shrinks C_δ. When the
//! budget is spent or f_S(C_δ) is undefined, the fallback acts with f_P on the longest prefix
//! of the weight order where f_P is defined (its risk, the weight outside, is recorded), else
//! uniformly on allow(C_δ), else the planner is stuck. Under the model, the probability that
//! a decision is unsafe for the true state is the weight outside the set acted on, at most δ
//! except at a fallback; over T decisions the union bound gives T·δ.
//!
//! Delays ([`History`]) count rounds: a round is one system action and the environment's
//! moves up to the next system turn; an answer of delay d to a query made at the system turn
//! of round t arrives at the system turn of round t + d. The planner keeps the inputs of the
//! last D rounds (D the largest delay), the posterior at the start of each with the answers
//! applied in it; a late answer is inserted where its query was made and the inputs since
//! are re-applied. When f_S(C_δ) asks a late sensor the planner issues a batch of queries
//! planned on C_δ for the belief their answers will meet d rounds later (a non-adaptive f_S
//! with a d-round forecast, docs/noisy.md), then waits with an action of allow(C_δ), safe
//! for every state of C_δ, preferring the actions of f_P on the likeliest states.
//!
//! A dead end of C_δ (f_S undefined there) is handled as the exact planner handles one: an
//! action of allow(C_δ), recorded, or stuck. So with perfect sensors, δ = 0 and an unbounded
//! budget the rule makes the composite strategy's decisions with the same random draws; a
//! model whose sensors are all perfect and instantaneous does not run it at all (unless
//! forced): the planner is the paper's composite strategy, decision for decision.

mod history;
mod posterior;

pub use history::History;
pub use posterior::Posterior;

use crate::error::{Error, Result};
use crate::game::{Game, Player};
use std::sync::Arc;

/// Default risk δ per decision.
pub const DEFAULT_RISK: f64 = 1e-3;

/// Default budget of readings per decision.
pub const DEFAULT_READING_BUDGET: u32 = 64;

/// The environment's stochastic model, used by the posterior.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum EnvModel {
    /// Uniform over the enabled moves.
    #[default]
    Uniform,
    /// A non-negative weight per edge of the game (indexed like the game's CSR edges);
    /// P(q → e) = w_e / Σ_{e' out of q} w_e'.
    Weights(Arc<Vec<f64>>),
}

impl EnvModel {
    /// Validate against `game`: one finite non-negative weight per edge, a positive sum at
    /// every environment state with moves.
    pub fn check(&self, game: &Game) -> Result<()> {
        let EnvModel::Weights(w) = self else {
            return Ok(());
        };
        let g = &game.graph.graph;
        if w.len() != g.num_edges() {
            return Err(Error::LengthMismatch {
                what: "environment weights (one per edge)".into(),
                expected: g.num_edges(),
                got: w.len(),
            });
        }
        if let Some((e, x)) = w
            .iter()
            .enumerate()
            .find(|(_, x)| !x.is_finite() || **x < 0.0)
        {
            return Err(Error::invalid(format!(
                "environment weight {x} of edge {e} is not a finite non-negative number"
            )));
        }
        for q in 0..game.num_states() as u32 {
            let r = g.edges(q);
            if game.owner(q) == Player::Environment
                && !r.is_empty()
                && w[r.clone()].iter().sum::<f64>() <= 0.0
            {
                return Err(Error::invalid(format!(
                    "the environment weights of state {q} sum to 0 (it has moves)"
                )));
            }
        }
        Ok(())
    }

    /// P(edge e) among the edges `r` of one state.
    #[inline]
    pub(crate) fn prob(&self, r: std::ops::Range<usize>, e: usize) -> f64 {
        match self {
            EnvModel::Uniform => 1.0 / r.len() as f64,
            EnvModel::Weights(w) => w[e] / w[r].iter().sum::<f64>(),
        }
    }
}

/// Options of the risk-bounded decision rule.
#[derive(Clone, Debug, PartialEq)]
pub struct NoiseOptions {
    /// δ: the posterior weight a decision may leave outside the set it acts on.
    pub risk: f64,
    /// Most readings between two physical actions.
    pub reading_budget: u32,
    /// The environment's model.
    pub env: EnvModel,
    /// Run the weighted rule even on a game whose sensors are all exact (with δ = 0 and an
    /// unbounded reading budget it then makes the composite strategy's decisions: the tests
    /// check it).
    pub force: bool,
}

impl Default for NoiseOptions {
    fn default() -> Self {
        NoiseOptions {
            risk: DEFAULT_RISK,
            reading_budget: DEFAULT_READING_BUDGET,
            env: EnvModel::Uniform,
            force: false,
        }
    }
}

impl NoiseOptions {
    /// Validate: δ in [0, 1), a positive budget, environment weights fitting `game`.
    pub fn check(&self, game: &Game) -> Result<()> {
        if !(0.0..1.0).contains(&self.risk) {
            return Err(Error::invalid(format!(
                "risk {} is not in [0, 1)",
                self.risk
            )));
        }
        if self.reading_budget == 0 {
            return Err(Error::invalid("reading_budget must be at least 1"));
        }
        self.env.check(game)
    }
}

#[cfg(test)]
mod tests;
