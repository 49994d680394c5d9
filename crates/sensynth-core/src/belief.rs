//! Beliefs and their update law (the paper's Section II.B).
//!
//! A belief B is the set of game states the play may be in given what the system observed; all
//! its states share one observation. Stored as sorted distinct `u32` ids (hashable, compact,
//! and cheap to intersect and split at the sizes that occur).
//!
//! Update law, with o the observation received:
//! - initial: B₀ = {q₀ ∈ Q₀ | Obs(q₀) = o};
//! - after system action a: B' = o ∩ {T(q, a) | q ∈ B};
//! - after an environment move (or nature's, at a random state): B' = o ∩ {T(q, σ) | q ∈ B,
//!   σ ∈ Σ₂} (beliefs are supports: every move of positive probability is kept);
//! - after sensing φ with answer v: B' = B ∩ ⟦φ⟧ if v, else B \ ⟦φ⟧.
//!
//! An empty result (an observation the model says is impossible) is the error
//! [`Error::ImpossibleObservation`] carrying the last belief and the observation.

use crate::error::{Error, Result};
use crate::game::{Game, Player};

/// A set of game states sharing one observation.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Belief(Box<[u32]>);

impl Belief {
    /// A belief from any ids (sorted and deduplicated here).
    pub fn new(mut states: Vec<u32>) -> Belief {
        states.sort_unstable();
        states.dedup();
        Belief(states.into_boxed_slice())
    }

    /// From ids already sorted and distinct.
    pub(crate) fn from_sorted(states: Vec<u32>) -> Belief {
        debug_assert!(states.windows(2).all(|w| w[0] < w[1]));
        Belief(states.into_boxed_slice())
    }

    /// The states, sorted.
    #[inline]
    pub fn states(&self) -> &[u32] {
        &self.0
    }

    /// Number of states.
    #[inline]
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Is the belief empty?
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// B₀: the initial states with observation `obs`.
    pub fn initial(game: &Game, obs: u32) -> Result<Belief> {
        let states: Vec<u32> = game
            .graph
            .initial
            .iter()
            .copied()
            .filter(|&q| game.graph.obs[q as usize] == obs)
            .collect();
        if states.is_empty() {
            return Err(Error::ImpossibleObservation {
                belief: game.graph.initial.clone(),
                obs,
            });
        }
        Ok(Belief::from_sorted(states))
    }

    /// The successors of B without the observation: under system action `action`, or under
    /// every environment move when `action` is `None`.
    pub fn post(&self, game: &Game, action: Option<u32>) -> Vec<u32> {
        let g = &game.graph.graph;
        let mut out = Vec::with_capacity(self.len() * 2);
        for &q in self.states() {
            match action {
                Some(a) => {
                    if let Some(d) = g.successor(q, a) {
                        out.push(d);
                    }
                }
                // Rows, not edge ids: an implicit product decodes a row at once.
                None => out.extend(g.out(q).map(|(_, _, d)| d)),
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    }

    /// Intersect a successor set with the observation class `obs`.
    pub fn observe(&self, game: &Game, succ: Vec<u32>, obs: u32) -> Result<Belief> {
        let states: Vec<u32> = succ
            .into_iter()
            .filter(|&q| game.graph.obs[q as usize] == obs)
            .collect();
        if states.is_empty() {
            return Err(Error::ImpossibleObservation {
                belief: self.0.to_vec(),
                obs,
            });
        }
        Ok(Belief::from_sorted(states))
    }

    /// B' after system action `action` and observation `obs`. Errors: an action id that does
    /// not exist, an action that no state of B enables ([`Error::NotEnabled`]), an
    /// observation that no successor has.
    pub fn after_action(&self, game: &Game, action: u32, obs: u32) -> Result<Belief> {
        if let Some(&q) = self
            .states()
            .iter()
            .find(|&&q| game.owner(q) != Player::System)
        {
            return Err(Error::invalid(format!(
                "acted(): state {q} of the belief is not a system state (not the system's turn)"
            )));
        }
        let Some(name) = game.graph.sys_actions.get(action as usize) else {
            return Err(Error::invalid(format!(
                "acted(): system action id {action} does not exist ({} actions)",
                game.graph.sys_actions.len()
            )));
        };
        let post = self.post(game, Some(action));
        if post.is_empty() {
            return Err(Error::NotEnabled {
                context: "acted()".into(),
                action: name.clone(),
                belief: self.states().iter().take(20).copied().collect(),
            });
        }
        self.observe(game, post, obs)
    }

    /// B' after an environment (or nature's) move and observation `obs`.
    pub fn after_env_move(&self, game: &Game, obs: u32) -> Result<Belief> {
        if let Some(&q) = self.states().iter().find(|&&q| game.owner(q).is_system()) {
            return Err(Error::invalid(format!("env_moved(): state {q} of the belief is not an environment state (not the environment's turn)")));
        }
        self.observe(game, self.post(game, None), obs)
    }

    /// B' after sensor `sensor` answered `value`.
    pub fn revise(&self, game: &Game, sensor: usize, value: bool) -> Result<Belief> {
        check_sensing(game, self.states(), sensor)?;
        let s = &game.sensors;
        let states: Vec<u32> = self
            .states()
            .iter()
            .copied()
            .filter(|&q| s.is_true(sensor, q) == value)
            .collect();
        if states.is_empty() {
            return Err(Error::invalid(format!(
                "sensed(): sensor '{}' cannot answer {value} at belief {:?}",
                s.sensors[sensor].name,
                self.states()
            )));
        }
        Ok(Belief::from_sorted(states))
    }
}

/// The preconditions of a reading of `sensor` at a belief with support `states`: the sensor
/// exists, it is the system's turn at every state, and the sensor is enabled at every state
/// (shared by [`Belief::revise`] and the weighted beliefs of noisy sensors).
pub(crate) fn check_sensing(game: &Game, states: &[u32], sensor: usize) -> Result<()> {
    let s = &game.sensors;
    if sensor >= s.len() {
        return Err(Error::invalid(format!(
            "sensor index {sensor} out of range ({} sensors)",
            s.len()
        )));
    }
    if let Some(&q) = states.iter().find(|&&q| game.owner(q) != Player::System) {
        return Err(Error::invalid(format!(
            "sensed(): state {q} of the belief is an environment state (not the system's turn)"
        )));
    }
    if let Some(&q) = states.iter().find(|&&q| !s.is_enabled(sensor, q)) {
        return Err(Error::invalid(format!(
            "sensed(): sensor '{}' is not enabled at state {q} of the belief",
            s.sensors[sensor].name
        )));
    }
    Ok(())
}
