//! The weighted belief: the exact support with a posterior over it (see [`crate::noisy`]).

use super::EnvModel;
use crate::belief::Belief;
use crate::error::{Error, Result};
use crate::game::{Game, Player};

/// A belief with a probability per state. Invariant: `states` is the support as
/// [`Belief`] tracks it (sorted, distinct), every weight positive, the weights summing to 1.
#[derive(Clone, Debug, PartialEq)]
pub struct Posterior {
    states: Vec<u32>,
    weights: Vec<f64>,
}

impl Posterior {
    /// The uniform posterior over a belief.
    pub fn uniform(belief: &Belief) -> Posterior {
        let n = belief.len().max(1) as f64;
        Posterior {
            states: belief.states().to_vec(),
            weights: vec![1.0 / n; belief.len()],
        }
    }

    /// A posterior from states and weights (normalised here). Errors: lengths differ, a
    /// weight not finite or not positive, no state.
    pub fn new(states: Vec<u32>, weights: Vec<f64>) -> Result<Posterior> {
        if states.len() != weights.len() {
            return Err(Error::LengthMismatch {
                what: "posterior weights".into(),
                expected: states.len(),
                got: weights.len(),
            });
        }
        if states.is_empty() {
            return Err(Error::invalid("a posterior must hold at least one state"));
        }
        if let Some(w) = weights.iter().find(|w| !w.is_finite() || **w <= 0.0) {
            return Err(Error::invalid(format!(
                "posterior weight {w} is not a finite positive number"
            )));
        }
        let mut pairs: Vec<(u32, f64)> = states.into_iter().zip(weights).collect();
        pairs.sort_unstable_by_key(|p| p.0);
        if pairs.windows(2).any(|w| w[0].0 == w[1].0) {
            return Err(Error::invalid("a posterior names a state twice"));
        }
        let (states, weights) = pairs.into_iter().unzip();
        let mut p = Posterior { states, weights };
        p.normalise();
        Ok(p)
    }

    /// The support, sorted.
    #[inline]
    pub fn states(&self) -> &[u32] {
        &self.states
    }

    /// The weights, in the order of [`Posterior::states`].
    #[inline]
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Size of the support.
    #[inline]
    pub fn len(&self) -> usize {
        self.states.len()
    }

    /// Is the support empty (never, for a valid posterior)?
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }

    /// The support as a belief.
    pub fn belief(&self) -> Belief {
        Belief::from_sorted(self.states.clone())
    }

    fn normalise(&mut self) {
        let s: f64 = self.weights.iter().sum();
        for w in &mut self.weights {
            *w /= s;
        }
    }

    /// Weights of `pairs` (successor, weight) summed per successor of `support`, normalised.
    fn collect(support: Belief, mut pairs: Vec<(u32, f64)>) -> Posterior {
        let states = support.states().to_vec();
        let mut weights = vec![0.0; states.len()];
        pairs.sort_unstable_by_key(|p| p.0);
        for (d, w) in pairs {
            if let Ok(i) = states.binary_search(&d) {
                weights[i] += w;
            }
        }
        // Every state of the support has a predecessor of positive weight.
        let mut p = Posterior { states, weights };
        p.normalise();
        p
    }

    /// After system action `action` and observation `obs` (the support by
    /// [`Belief::after_action`], which checks the arguments).
    pub fn after_action(&self, game: &Game, action: u32, obs: u32) -> Result<Posterior> {
        let support = self.belief().after_action(game, action, obs)?;
        let g = &game.graph.graph;
        let pairs = self
            .states
            .iter()
            .zip(&self.weights)
            .filter_map(|(&q, &w)| g.successor(q, action).map(|d| (d, w)))
            .collect();
        Ok(Posterior::collect(support, pairs))
    }

    /// After an environment move by the model `env` and observation `obs`.
    pub fn after_env_move(&self, game: &Game, env: &EnvModel, obs: u32) -> Result<Posterior> {
        let support = self.belief().after_env_move(game, obs)?;
        let g = &game.graph.graph;
        let mut pairs = Vec::with_capacity(self.len() * 4);
        for (&q, &w) in self.states.iter().zip(&self.weights) {
            let r = g.edges(q);
            // Nature moves by the model's own probabilities; the environment model covers
            // the adversary's states.
            let random = game.owner(q) == Player::Random;
            for e in r.clone() {
                let p = if random {
                    game.probability(q, e)
                } else {
                    env.prob(r.clone(), e)
                };
                if p > 0.0 {
                    pairs.push((g.dst(e), w * p));
                }
            }
        }
        let p = Posterior::collect(support, pairs);
        // With weights, a successor reached only by zero-weight moves has no weight: the model
        // says it cannot be, so it leaves the support (the observation made it the only one?
        // then the observation contradicts the model).
        if p.weights.iter().any(|&w| w <= 0.0 || w.is_nan()) {
            let keep: Vec<usize> = (0..p.len()).filter(|&i| p.weights[i] > 0.0).collect();
            if keep.is_empty() {
                return Err(Error::ImpossibleObservation {
                    belief: self.states.clone(),
                    obs,
                });
            }
            let mut out = Posterior {
                states: keep.iter().map(|&i| p.states[i]).collect(),
                weights: keep.iter().map(|&i| p.weights[i]).collect(),
            };
            out.normalise();
            return Ok(out);
        }
        Ok(p)
    }

    /// After answer `answer` of sensor `sensor`: π'(q) ∝ π(q) · P(answer | q); states of
    /// likelihood 0 leave the support. Errors as [`Belief::revise`] (sensor out of range, not
    /// the system's turn, sensor not enabled), or an answer impossible at every state.
    pub fn after_reading(&self, game: &Game, sensor: usize, answer: u32) -> Result<Posterior> {
        crate::belief::check_sensing(game, &self.states, sensor)?;
        let s = &game.sensors;
        let k = s.num_answers(sensor);
        if answer >= k {
            return Err(Error::invalid(format!(
                "sensed(): sensor '{}' has {k} answers, got answer {answer}",
                s.sensors[sensor].name
            )));
        }
        let mut states = Vec::with_capacity(self.len());
        let mut weights = Vec::with_capacity(self.len());
        for (&q, &w) in self.states.iter().zip(&self.weights) {
            let l = s.likelihood(sensor, q, answer);
            if l > 0.0 {
                states.push(q);
                weights.push(w * l);
            }
        }
        if states.is_empty() {
            return Err(Error::invalid(format!(
                "sensed(): sensor '{}' cannot answer {answer} at belief {:?}",
                s.sensors[sensor].name, self.states
            )));
        }
        let mut p = Posterior { states, weights };
        p.normalise();
        Ok(p)
    }

    /// The states in decreasing weight (ties by increasing id).
    pub fn order(&self) -> Vec<usize> {
        let mut ix: Vec<usize> = (0..self.len()).collect();
        ix.sort_unstable_by(|&a, &b| {
            self.weights[b]
                .total_cmp(&self.weights[a])
                .then(self.states[a].cmp(&self.states[b]))
        });
        ix
    }

    /// The credible set C_δ: the shortest prefix of [`Posterior::order`] of weight at least
    /// 1 − δ (all of the support when δ = 0), as sorted ids, with its weight. O(n log n).
    pub fn credible(&self, risk: f64) -> (Vec<u32>, f64) {
        if risk <= 0.0 {
            return (self.states.clone(), 1.0);
        }
        let order = self.order();
        let mut mass = 0.0;
        let mut out = Vec::with_capacity(self.len());
        for &i in &order {
            out.push(self.states[i]);
            mass += self.weights[i];
            // A relative slack of 1e-12 absorbs rounding in the sums.
            if mass >= 1.0 - risk - 1e-12 {
                break;
            }
        }
        out.sort_unstable();
        (out, mass.min(1.0))
    }

    /// The weight of a set of states (sorted ids).
    pub fn mass(&self, set: &[u32]) -> f64 {
        set.iter()
            .filter_map(|q| self.states.binary_search(q).ok())
            .map(|i| self.weights[i])
            .sum::<f64>()
            .min(1.0)
    }
}
