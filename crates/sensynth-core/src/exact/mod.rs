//! The exact partial-information solution: observation-based strategies over the knowledge
//! game ([`knowledge`]), side by side with the paper's composite method.
//!
//! - **Sure winning** (deterministic observation-based strategies) for the Büchi objective
//!   "the *true* play visits F infinitely often", F not necessarily observable: the
//!   knowledge game is paired with Miyano–Hayashi obligation sets (a breakpoint when every
//!   consistent history has visited F since the last one), which turns the universal
//!   condition over the consistent histories into a Büchi condition on (K, O). Solved either
//!   explicitly ([`explicit`]: the reachable (K, O) graph, then a Büchi solve) or with
//!   antichains ([`antichain`]: νZ.μY over ⊆-closed sets kept as their maximal elements).
//! - **Almost-sure winning** (randomised observation-based strategies) for Büchi
//!   ([`almost`]): the belief-support fixpoint of Chatterjee, Doyen, Henzinger and Raskin
//!   (LMCS 2007) on the reachable knowledge sets; uniform play over the allowed moves of a
//!   knowledge set suffices.
//!
//! Random states (2½-player games) are read as an adversary by the sure solvers (the answer
//! of [`Game::adversarial`]) and as chance by the almost-sure solver (POMDP semantics:
//! nature takes each successor with a positive probability; the environment stays an
//! adversary).
//!
//! Each yields a finite controller ([`controller`]). Budgets (sets, antichain size, time)
//! end a run as incomplete, never as a hang; a progress callback is called about every
//! 200 ms.

pub mod almost;
pub mod antichain;
pub mod controller;
pub mod explicit;
pub mod knowledge;
pub mod refine;
pub mod verify;

pub use controller::{AlmostSureController, SureController};
pub use knowledge::{KnowledgeGame, Move};

use crate::error::{Error, Result};
use crate::game::Game;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Which winning notion to decide.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Objective {
    /// Sure winning with deterministic observation-based strategies.
    Sure,
    /// Almost-sure winning with randomised observation-based strategies.
    AlmostSure,
    /// Both.
    Both,
}

impl Objective {
    /// From its name (`sure`, `almost-sure`, `both`).
    pub fn parse(name: &str) -> Result<Objective> {
        match name {
            "sure" => Ok(Objective::Sure),
            "almost-sure" => Ok(Objective::AlmostSure),
            "both" => Ok(Objective::Both),
            _ => Err(Error::unknown_name(
                "solve_exact()",
                "objective",
                name,
                ["sure", "almost-sure", "both"],
            )),
        }
    }

    fn sure(self) -> bool {
        matches!(self, Objective::Sure | Objective::Both)
    }

    fn almost_sure(self) -> bool {
        matches!(self, Objective::AlmostSure | Objective::Both)
    }
}

/// How sure winning is computed.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Backward fixpoint on antichains of maximal (K, O) pairs.
    Antichain,
    /// Forward exploration of the reachable (K, O) graph and an explicit Büchi solve.
    Explicit,
}

impl Mode {
    /// From its name (`antichain`, `explicit`).
    pub fn parse(name: &str) -> Result<Mode> {
        match name {
            "antichain" => Ok(Mode::Antichain),
            "explicit" => Ok(Mode::Explicit),
            _ => Err(Error::unknown_name(
                "solve_exact()",
                "mode",
                name,
                ["antichain", "explicit"],
            )),
        }
    }

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Antichain => "antichain",
            Mode::Explicit => "explicit",
        }
    }
}

/// Options of [`solve_exact`].
#[derive(Clone, Debug)]
pub struct Options {
    /// May the system sense?
    pub sensing: bool,
    /// What to decide.
    pub objective: Objective,
    /// How to compute sure winning.
    pub mode: Mode,
    /// Budget on knowledge sets (explicit: nodes explored; antichain: elements created).
    pub max_sets: u64,
    /// Budget on the size of one antichain.
    pub max_antichain: u64,
    /// Wall-clock budget.
    pub time_limit: Option<Duration>,
    /// With sensing, solve the game in which every informative sensor is read before each
    /// physical action (sensing as observation, [`refine`]) where sensor availability allows;
    /// same verdicts, far fewer knowledge sets. False keeps sensing as moves.
    pub reduce_sensing: bool,
}

/// Default budget on knowledge sets.
pub const DEFAULT_MAX_SETS: u64 = 2_000_000;
/// Default budget on the size of one antichain.
pub const DEFAULT_MAX_ANTICHAIN: u64 = 200_000;

impl Default for Options {
    fn default() -> Options {
        Options {
            sensing: true,
            objective: Objective::Both,
            mode: Mode::Antichain,
            max_sets: DEFAULT_MAX_SETS,
            max_antichain: DEFAULT_MAX_ANTICHAIN,
            time_limit: None,
            reduce_sensing: true,
        }
    }
}

/// A progress report.
#[derive(Clone, Debug)]
pub struct Progress {
    /// What is being computed.
    pub phase: &'static str,
    /// Knowledge sets so far.
    pub sets: u64,
    /// Largest antichain so far.
    pub antichain: u64,
    /// Seconds since the start.
    pub elapsed: f64,
}

/// The progress callback: returns false to stop (the result is then incomplete).
pub type ProgressFn<'a> = dyn FnMut(&Progress) -> bool + 'a;

/// Budgets and progress of one run.
pub struct Budget<'a> {
    start: Instant,
    last: Instant,
    opts: Options,
    progress: Option<&'a mut ProgressFn<'a>>,
    /// Knowledge sets counted so far (all phases).
    pub sets: u64,
    /// Largest antichain so far.
    pub antichain: u64,
    /// Why the run stopped, if it did.
    pub stopped: Option<String>,
}

impl<'a> Budget<'a> {
    /// A budget from the options, with an optional progress callback.
    pub fn new(opts: &Options, progress: Option<&'a mut ProgressFn<'a>>) -> Budget<'a> {
        let now = Instant::now();
        Budget {
            start: now,
            last: now,
            opts: opts.clone(),
            progress,
            sets: 0,
            antichain: 0,
            stopped: None,
        }
    }

    /// Record `new_sets` more sets and an antichain of `antichain` elements; false when a
    /// budget is exceeded or the callback asked to stop.
    pub fn tick(&mut self, phase: &'static str, new_sets: u64, antichain: u64) -> bool {
        self.sets += new_sets;
        self.antichain = self.antichain.max(antichain);
        if self.stopped.is_some() {
            return false;
        }
        if self.sets > self.opts.max_sets {
            self.stopped = Some(format!("{} knowledge sets", self.opts.max_sets));
        } else if self.antichain > self.opts.max_antichain {
            self.stopped = Some(format!("antichain of {} elements", self.opts.max_antichain));
        }
        let now = Instant::now();
        if now.duration_since(self.last) >= Duration::from_millis(200) {
            self.last = now;
            if let Some(limit) = self.opts.time_limit {
                if now.duration_since(self.start) > limit {
                    self.stopped = Some(format!("time limit of {:.3} s", limit.as_secs_f64()));
                }
            }
            let report = Progress {
                phase,
                sets: self.sets,
                antichain: self.antichain,
                elapsed: self.elapsed(),
            };
            if let Some(cb) = self.progress.as_mut() {
                if !cb(&report) && self.stopped.is_none() {
                    self.stopped = Some("stopped by the caller".into());
                }
            }
        }
        self.stopped.is_none()
    }

    /// Seconds since the start.
    pub fn elapsed(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }
}

/// The exact solution of one game (see the module docs).
#[derive(Clone, Debug)]
pub struct Exact {
    /// Options used.
    pub options: Options,
    /// Sure winning from every initial state (None when not computed or incomplete).
    pub sure: Option<bool>,
    /// Almost-sure winning from every initial state (None when not computed or incomplete).
    pub almost_sure: Option<bool>,
    /// Was `almost_sure` inferred from a sure win rather than computed?
    pub almost_sure_implied: bool,
    /// Was sensing reduced to observation ([`refine`])?
    pub sensing_reduced: bool,
    /// Knowledge sets explored (explicit: (K, O) nodes and knowledge sets; antichain:
    /// antichain elements created).
    pub knowledge_sets: u64,
    /// Largest antichain (0 in explicit mode).
    pub antichain_max: u64,
    /// Did every requested computation finish within its budgets?
    pub complete: bool,
    /// Why the run stopped early, if it did.
    pub stopped: Option<String>,
    /// Wall-clock seconds.
    pub time_s: f64,
    /// The sure-winning controller (when sure winning was computed and complete).
    pub sure_controller: Option<SureController>,
    /// The almost-sure controller (when almost-sure winning was computed and complete).
    pub almost_sure_controller: Option<AlmostSureController>,
}

/// Solve `game` exactly with `opts` (see the module docs).
pub fn solve_exact<'a>(
    game: &Arc<Game>,
    opts: &Options,
    progress: Option<&'a mut ProgressFn<'a>>,
) -> Result<Exact> {
    if opts.time_limit.is_some_and(|t| t.is_zero()) {
        return Err(Error::invalid("solve_exact(): time_limit must be positive"));
    }
    let mut budget = Budget::new(opts, progress);
    let refinement = if opts.sensing && opts.reduce_sensing {
        refine::sensing_refinement(game).map(Arc::new)
    } else {
        None
    };
    let kg = match &refinement {
        Some(r) => KnowledgeGame::refined(game, r),
        None => KnowledgeGame::new(game, opts.sensing),
    };
    let mut sure = None;
    let mut sure_controller = None;
    if opts.objective.sure() {
        let oracle = match opts.mode {
            Mode::Explicit => {
                explicit::solve(kg, &mut budget).map(controller::SureOracle::Explicit)
            }
            Mode::Antichain => {
                antichain::solve(kg, &mut budget).map(controller::SureOracle::Antichain)
            }
        };
        if let Some(oracle) = oracle {
            let c = SureController::new(game.clone(), opts.sensing, refinement.clone(), oracle);
            sure = Some(c.initial_winning());
            sure_controller = Some(c);
        }
    }
    let mut almost_sure = None;
    let mut almost_sure_controller = None;
    // Sure winning implies almost-sure winning (a deterministic strategy is a randomised one
    // and every play it allows is won): with `Both`, a sure win answers both, and the
    // (often far larger) exploration of the almost-sure fixpoint is skipped.
    let implied = opts.objective == Objective::Both && sure == Some(true);
    if implied {
        almost_sure = Some(true);
    } else if opts.objective.almost_sure() && budget.stopped.is_none() {
        if let Some(sol) = almost::solve(kg, &mut budget) {
            let c = AlmostSureController::new(
                game.clone(),
                opts.sensing,
                refinement.clone(),
                Arc::new(sol),
            );
            almost_sure = Some(c.initial_winning());
            almost_sure_controller = Some(c);
        }
    }
    Ok(Exact {
        options: opts.clone(),
        sure,
        almost_sure,
        almost_sure_implied: implied,
        sensing_reduced: refinement.is_some(),
        knowledge_sets: budget.sets,
        antichain_max: budget.antichain,
        complete: budget.stopped.is_none(),
        stopped: budget.stopped.clone(),
        time_s: budget.elapsed(),
        sure_controller,
        almost_sure_controller,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::game::{Player, Sensors, TurnGraph};
    use crate::stateset::StateSet;

    /// Environment states 0 and 1 in one observation, F = {0}; 0 → 1, 1 → 0 and, with
    /// `stay`, 1 → 1.
    fn hidden_f(stay: bool) -> Arc<Game> {
        hidden_f_of(Player::Environment, stay)
    }

    /// [`hidden_f`] with both states owned by `who`.
    fn hidden_f_of(who: Player, stay: bool) -> Arc<Game> {
        let (mut src, mut act, mut dst) = (vec![0, 1], vec![0, 0], vec![1, 0]);
        if stay {
            src.push(1);
            act.push(1);
            dst.push(1);
        }
        let tg = TurnGraph::new(
            vec![who; 2],
            vec![0, 0],
            &[0, 1],
            &src,
            &act,
            &dst,
            vec![],
            vec!["x".into(), "y".into()],
        )
        .unwrap();
        Arc::new(Game::new(tg, StateSet::from_ids(2, [0]), Sensors::none(2)).unwrap())
    }

    fn verdicts(game: &Arc<Game>) -> Vec<Option<bool>> {
        [Mode::Antichain, Mode::Explicit]
            .into_iter()
            .map(|mode| {
                let opts = Options {
                    mode,
                    objective: Objective::Sure,
                    ..Options::default()
                };
                solve_exact(game, &opts, None).unwrap().sure
            })
            .chain(std::iter::once({
                let opts = Options {
                    objective: Objective::AlmostSure,
                    ..Options::default()
                };
                solve_exact(game, &opts, None).unwrap().almost_sure
            }))
            .collect()
    }

    #[test]
    fn a_knowledge_set_touching_f_is_not_a_visit() {
        assert_eq!(verdicts(&hidden_f(true)), vec![Some(false); 3]);
        assert_eq!(verdicts(&hidden_f(false)), vec![Some(true); 3]);
    }

    #[test]
    fn nature_is_an_adversary_for_sure_winning_and_chance_for_almost_sure() {
        // Nature at 1 moves back to 0 or stays: an adversary stays forever, nature leaves
        // with probability 1.
        let g = hidden_f_of(Player::Random, true);
        assert_eq!(verdicts(&g), vec![Some(false), Some(false), Some(true)]);
        assert_eq!(verdicts(&Arc::new(g.adversarial())), vec![Some(false); 3]);
        let both = solve_exact(&g, &Options::default(), None).unwrap();
        assert_eq!((both.sure, both.almost_sure), (Some(false), Some(true)));
        assert!(!both.almost_sure_implied);
    }

    #[test]
    fn budgets_stop_without_a_verdict() {
        let opts = Options {
            mode: Mode::Explicit,
            max_sets: 0,
            ..Options::default()
        };
        let r = solve_exact(&hidden_f(true), &opts, None).unwrap();
        assert!(!r.complete && r.sure.is_none() && r.almost_sure.is_none());
    }
}
