//! The composite strategy and the online planner (the paper's Algorithm
//! PlanningWithSensingActions).
//!
//! At each system turn: while f_P(B) is undefined, apply f_S(B), read the sensor's answer and
//! refine B; then sample a physical action from f_P(B). Where f_S(B) is undefined too (the
//! paper's Assumption 1 fails: a dead end) a dead-end event is recorded with the belief, and
//! the fallback is a uniformly random action of allow(B); if allow(B) is empty the planner
//! stops with [`Error::DeadEnd`]. Every random choice draws from one seeded ChaCha8 stream.

use crate::belief::Belief;
use crate::error::{Error, Result};
use crate::game::{Game, Player};
use crate::progress::{ProgressMode, ProgressTables};
use crate::sensing::{SensingAnswer, SensingStrategy};
use crate::solve::Solution;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;

/// Default node budget of one sensing query.
pub const DEFAULT_SENSING_BUDGET: u64 = 200_000;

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

/// Why a dead end was met.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum DeadEndReason {
    /// No sensing strategy exists at the belief (Assumption 1 fails).
    NoSensingStrategy,
    /// The sensing search met its node budget.
    SensingBudget,
}

/// A belief where f_P and f_S were both undefined.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DeadEnd {
    /// The belief.
    pub belief: Vec<u32>,
    /// Why.
    pub reason: DeadEndReason,
}

/// The online planner over a solved game.
#[derive(Clone, Debug)]
pub struct Planner {
    game: Arc<Game>,
    tables: Arc<ProgressTables>,
    mode: ProgressMode,
    sensing: SensingStrategy,
    rng: ChaCha8Rng,
    belief: Option<Belief>,
    /// Dead ends met so far.
    pub dead_ends: Vec<DeadEnd>,
}

impl Planner {
    /// A planner with progress mode `mode`, seeded randomness and a sensing node budget.
    pub fn new(
        game: Arc<Game>,
        sol: &Solution,
        mode: ProgressMode,
        seed: u64,
        sensing_budget: u64,
    ) -> Planner {
        let tables = Arc::new(ProgressTables::new(&game, sol));
        Planner::with_tables(game, tables, mode, seed, sensing_budget)
    }

    /// As [`Planner::new`], sharing precomputed tables.
    pub fn with_tables(
        game: Arc<Game>,
        tables: Arc<ProgressTables>,
        mode: ProgressMode,
        seed: u64,
        sensing_budget: u64,
    ) -> Planner {
        Planner {
            game,
            tables,
            mode,
            sensing: SensingStrategy::new(mode, sensing_budget),
            rng: ChaCha8Rng::seed_from_u64(seed),
            belief: None,
            dead_ends: Vec::new(),
        }
    }

    /// The game.
    pub fn game(&self) -> &Arc<Game> {
        &self.game
    }

    /// The progress tables.
    pub fn tables(&self) -> &Arc<ProgressTables> {
        &self.tables
    }

    /// The progress mode.
    pub fn mode(&self) -> ProgressMode {
        self.mode
    }

    /// The sensing strategy and its cache.
    pub fn sensing(&self) -> &SensingStrategy {
        &self.sensing
    }

    /// Mutable access to the sensing cache (to load a library).
    pub fn sensing_mut(&mut self) -> &mut SensingStrategy {
        &mut self.sensing
    }

    /// The current belief.
    pub fn belief(&self) -> Result<&Belief> {
        self.belief
            .as_ref()
            .ok_or_else(|| Error::invalid("the planner has no belief yet: call reset(obs) first"))
    }

    /// Start a run: B₀ = the initial states with observation `obs`. Every state of B₀ must be
    /// in Win₁ (else f_P is undefined forever): the error names the losing ones.
    pub fn reset(&mut self, obs: u32, win: &crate::stateset::StateSet) -> Result<()> {
        let b = Belief::initial(&self.game, obs)?;
        let losing: Vec<u32> = b
            .states()
            .iter()
            .copied()
            .filter(|&q| !win.contains(q as usize))
            .collect();
        if !losing.is_empty() {
            return Err(Error::invalid(format!(
                "reset(): the initial belief holds states outside Win1 (the system cannot win from them even with complete information): {losing:?}"
            )));
        }
        self.belief = Some(b);
        Ok(())
    }

    /// Start from an explicit belief (for replays and verification).
    pub fn set_belief(&mut self, belief: Belief) {
        self.belief = Some(belief);
    }

    /// The next decision at a system turn.
    pub fn decide(&mut self) -> Result<Decision> {
        let b = self
            .belief
            .as_ref()
            .ok_or_else(|| Error::invalid("decide(): call reset(obs) first"))?;
        if let Some(&q) = b
            .states()
            .iter()
            .find(|&&q| self.game.owner(q) != Player::System)
        {
            return Err(Error::invalid(format!("decide(): state {q} of the belief is an environment state: it is not the system's turn")));
        }
        if let Some(support) = self.tables.support(b.states(), self.mode) {
            let a = support[self.rng.random_range(0..support.len())];
            return Ok(Decision::Act {
                action: a,
                fallback: false,
            });
        }
        let reason = match self.sensing.query(&self.game, &self.tables, b.states()) {
            SensingAnswer::Sense { sensor, depth } => return Ok(Decision::Sense { sensor, depth }),
            // Only an empty belief is in Reach with f_P undefined; beliefs are never empty.
            SensingAnswer::Reach => {
                return Err(Error::invalid("decide(): the belief is empty"));
            }
            SensingAnswer::Unsolvable => DeadEndReason::NoSensingStrategy,
            SensingAnswer::OverBudget { .. } => DeadEndReason::SensingBudget,
        };
        let belief = b.states().to_vec();
        let allow = self.tables.allowed_actions(&belief);
        self.dead_ends.push(DeadEnd {
            belief: belief.clone(),
            reason,
        });
        if allow.is_empty() {
            return Err(Error::DeadEnd { belief });
        }
        let a = allow[self.rng.random_range(0..allow.len())];
        Ok(Decision::Act {
            action: a,
            fallback: true,
        })
    }

    /// The answer `value` of sensor `sensor`.
    pub fn sensed(&mut self, sensor: u32, value: bool) -> Result<()> {
        let b = self.belief()?;
        let nb = b.revise(&self.game, sensor as usize, value)?;
        self.belief = Some(nb);
        Ok(())
    }

    /// The system applied `action` and then observed `obs`.
    pub fn acted(&mut self, action: u32, obs: u32) -> Result<()> {
        let b = self.belief()?;
        if action as usize >= self.game.graph.sys_actions.len() {
            return Err(Error::invalid(format!(
                "acted(): system action id {action} out of range"
            )));
        }
        let nb = b.after_action(&self.game, action, obs)?;
        self.belief = Some(nb);
        Ok(())
    }

    /// The environment moved and the system observed `obs`.
    pub fn env_moved(&mut self, obs: u32) -> Result<()> {
        let b = self.belief()?;
        let nb = b.after_env_move(&self.game, obs)?;
        self.belief = Some(nb);
        Ok(())
    }

    /// Draw a uniform index below `n` from the planner's stream (for simulators sharing it).
    pub fn random_index(&mut self, n: usize) -> usize {
        self.rng.random_range(0..n)
    }
}
