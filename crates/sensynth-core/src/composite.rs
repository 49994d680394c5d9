//! The composite strategy (the paper's Section III.C) as one function from a belief to the
//! controller's choices. The planner samples from it, the simulator runs the planner, and the
//! closed-loop verifier branches over exactly what it returns, so what `verify` proves is
//! what runs.
//!
//! At a belief B of a system turn:
//! - f_P(B) defined: [`Choice::Progress`], an action uniform over the support of f_P(B);
//! - else f_S(B) = φ: [`Choice::Sense`], the sensing action φ and f_S's worst-case depth;
//! - else (a dead end: the paper's Assumption 1 fails at B) [`Choice::Fallback`], an action
//!   uniform over allow(B), or [`Choice::Stuck`] when allow(B) is empty.

use crate::belief::Belief;
use crate::error::{Error, Result};
use crate::game::{Game, Player};
use crate::progress::{ProgressMode, ProgressTables};
use crate::sensing::{SensingAnswer, SensingStrategy};
use crate::solve::Solution;
use std::sync::Arc;

/// Default node budget of one sensing query.
pub const DEFAULT_SENSING_BUDGET: u64 = 200_000;

/// Why a belief is a dead end.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum DeadEndReason {
    /// No sensing strategy exists at the belief (Assumption 1 fails).
    NoSensingStrategy,
    /// The sensing search met its node budget.
    SensingBudget,
}

impl DeadEndReason {
    /// Human-readable reason.
    pub fn describe(self) -> &'static str {
        match self {
            DeadEndReason::NoSensingStrategy => "no sensing strategy",
            DeadEndReason::SensingBudget => "no sensing strategy within budget",
        }
    }
}

/// What the composite strategy may do at a belief.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Choice {
    /// f_P(B) is defined: one of these actions, uniformly.
    Progress(Vec<u32>),
    /// f_P(B) is undefined and f_S(B) is this sensor; `depth` sensing actions suffice in the
    /// worst case (and fewer do not).
    Sense {
        /// Sensor index.
        sensor: u32,
        /// Worst-case number of sensing actions from this belief.
        depth: u32,
    },
    /// A dead end: one of allow(B) (never empty here), uniformly.
    Fallback {
        /// allow(B).
        actions: Vec<u32>,
        /// Why f_S is undefined.
        reason: DeadEndReason,
    },
    /// A dead end with allow(B) empty: the controller has no move.
    Stuck {
        /// Why f_S is undefined.
        reason: DeadEndReason,
    },
}

/// The kind of one step of a run, in traces and closed-loop paths.
#[repr(u8)]
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum StepKind {
    /// A sensing action.
    Sensing = 0,
    /// A physical system action.
    System = 1,
    /// An environment move.
    Environment = 2,
}

impl StepKind {
    /// All kinds, in code order.
    pub const ALL: [StepKind; 3] = [StepKind::Sensing, StepKind::System, StepKind::Environment];

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            StepKind::Sensing => "sensing",
            StepKind::System => "system",
            StepKind::Environment => "environment",
        }
    }
}

/// The composite strategy of one solved game and progress mode, with f_S's cache.
#[derive(Clone, Debug)]
pub struct Controller {
    sol: Solution,
    tables: Arc<ProgressTables>,
    mode: ProgressMode,
    sensing: SensingStrategy,
}

impl Controller {
    /// The composite strategy over `sol` with progress mode `mode` and a sensing node budget.
    pub fn new(sol: &Solution, mode: ProgressMode, sensing_budget: u64) -> Controller {
        Controller {
            sol: sol.clone(),
            tables: Arc::new(ProgressTables::new(sol)),
            mode,
            sensing: SensingStrategy::new(mode, sensing_budget),
        }
    }

    /// As [`Controller::new`], sharing tables computed for the same play (the tables do not
    /// depend on the sensors, so a game with fewer sensors can share them).
    pub fn with_tables(
        sol: &Solution,
        tables: Arc<ProgressTables>,
        mode: ProgressMode,
        sensing_budget: u64,
    ) -> Result<Controller> {
        if !tables.solution().game().same_play(sol.game()) {
            return Err(Error::WrongGame {
                context: "Controller::with_tables()".into(),
                what: "progress tables".into(),
            });
        }
        Ok(Controller {
            sol: sol.clone(),
            tables,
            mode,
            sensing: SensingStrategy::new(mode, sensing_budget),
        })
    }

    /// The solution (and through it the game) the controller plays.
    pub fn solution(&self) -> &Solution {
        &self.sol
    }

    /// The game.
    pub fn game(&self) -> &Arc<Game> {
        self.sol.game()
    }

    /// The progress tables.
    pub fn tables(&self) -> &Arc<ProgressTables> {
        &self.tables
    }

    /// The progress mode.
    pub fn mode(&self) -> ProgressMode {
        self.mode
    }

    /// f_S and its cache.
    pub fn sensing(&self) -> &SensingStrategy {
        &self.sensing
    }

    /// Mutable access to f_S's cache (to load a library).
    pub fn sensing_mut(&mut self) -> &mut SensingStrategy {
        &mut self.sensing
    }

    /// f_S at a belief (any belief of system states; cached).
    pub fn sensing_query(&mut self, belief: &Belief) -> SensingAnswer {
        self.sensing
            .query(self.sol.game(), &self.tables, belief.states())
    }

    /// The composite strategy's choices at `belief` (see the module docs). Errors: an empty
    /// belief, or a belief holding environment states (not the system's turn).
    pub fn choose(&mut self, belief: &Belief) -> Result<Choice> {
        let states = belief.states();
        if states.is_empty() {
            return Err(Error::invalid("a belief must hold at least one state"));
        }
        let game = self.sol.game();
        if let Some(&q) = states.iter().find(|&&q| game.owner(q) != Player::System) {
            return Err(Error::invalid(format!(
                "decide(): state {q} of the belief is an environment state: it is not the system's turn"
            )));
        }
        if let Some(support) = self.tables.support(states, self.mode) {
            return Ok(Choice::Progress(support));
        }
        let reason = match self
            .sensing
            .query_undefined(self.sol.game(), &self.tables, states)
        {
            SensingAnswer::Sense { sensor, depth } => return Ok(Choice::Sense { sensor, depth }),
            // Reach means f_P is defined, which was just found false.
            SensingAnswer::Reach => {
                return Err(Error::invalid(
                    "decide(): f_P and f_S disagree at the belief (an inconsistent sensing cache?)",
                ))
            }
            SensingAnswer::Unsolvable => DeadEndReason::NoSensingStrategy,
            SensingAnswer::OverBudget { .. } => DeadEndReason::SensingBudget,
        };
        let actions = self.tables.allowed_actions(states);
        Ok(if actions.is_empty() {
            Choice::Stuck { reason }
        } else {
            Choice::Fallback { actions, reason }
        })
    }
}
