//! Late answers: the last D physical steps of a run, re-applied when an answer arrives late.
//!
//! A physical step (a *round*) is one system action followed by the environment's moves up
//! to the next system turn. An answer to a query made at the system turn of round t arrives
//! d rounds later, at the system turn of round t + d (before that turn's decision): d = 1 is
//! the next system turn, d = 2 the one after.

use super::{EnvModel, Posterior};
use crate::error::{Error, Result};
use crate::game::Game;
use std::collections::VecDeque;

/// A physical input: what ended a step.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum Input {
    Action { action: u32, obs: u32 },
    Env { obs: u32 },
}

/// One physical step: the posterior at its start, the answers applied in it (in arrival
/// order), and the input that ended it (`None` for the current step).
#[derive(Clone, Debug)]
struct Step {
    before: Posterior,
    readings: Vec<(u32, u32)>,
    input: Option<Input>,
}

/// The posterior with the inputs of the last `window` rounds kept, so that an answer `age` ≤
/// `window` rounds late is applied where its query was made: the posterior at the start of
/// that input step, its answers with the late one added, then every input since, re-applied
/// in order. Cost O(inputs since the query · support · degree) per late answer.
#[derive(Clone, Debug)]
pub struct History {
    /// One entry per input (system action or environment move), the current step last.
    steps: VecDeque<Step>,
    window: usize,
    current: Posterior,
    /// Rounds so far (system actions).
    now: u64,
    env: EnvModel,
}

impl History {
    /// A run starting at `p`, keeping `window` past steps, the environment moving by `env`.
    pub fn new(p: Posterior, window: u32, env: EnvModel) -> History {
        let mut steps = VecDeque::with_capacity(window as usize + 1);
        steps.push_back(Step {
            before: p.clone(),
            readings: Vec::new(),
            input: None,
        });
        History {
            steps,
            window: window as usize,
            current: p,
            now: 0,
            env,
        }
    }

    /// The posterior with every answer received so far.
    #[inline]
    pub fn current(&self) -> &Posterior {
        &self.current
    }

    /// Rounds so far (system actions applied).
    #[inline]
    pub fn now(&self) -> u64 {
        self.now
    }

    /// Rounds whose inputs are kept (at most the window).
    fn kept_rounds(&self) -> usize {
        self.steps
            .iter()
            .filter(|s| matches!(s.input, Some(Input::Action { .. })))
            .count()
    }

    /// The index of the step at which a query `age` rounds ago was made: the step ended by
    /// the age-th system action counted back from now (the current step for age 0).
    fn step_of(&self, age: usize) -> Option<usize> {
        if age == 0 {
            return Some(self.steps.len() - 1);
        }
        let mut seen = 0;
        for j in (0..self.steps.len() - 1).rev() {
            if matches!(self.steps[j].input, Some(Input::Action { .. })) {
                seen += 1;
                if seen == age {
                    return Some(j);
                }
            }
        }
        None
    }

    /// Answer `answer` of sensor `sensor`, queried `age` rounds ago (at the system turn of
    /// round now − age).
    pub fn read(&mut self, game: &Game, sensor: u32, answer: u32, age: u32) -> Result<()> {
        if age == 0 {
            self.current = self.current.after_reading(game, sensor as usize, answer)?;
            if let Some(s) = self.steps.back_mut() {
                s.readings.push((sensor, answer));
            }
            return Ok(());
        }
        let Some(at) = self.step_of(age as usize) else {
            return Err(Error::invalid(format!(
                "sensed(): an answer {age} physical steps late, but the planner keeps {} (the largest sensor delay, or the steps so far)",
                self.kept_rounds()
            )));
        };
        // Checked first on the posterior of that step, so that a bad answer changes nothing.
        let mut p = self.steps[at].before.clone();
        for &(s, a) in &self.steps[at].readings {
            p = p.after_reading(game, s as usize, a)?;
        }
        p = p.after_reading(game, sensor as usize, answer)?;
        let mut rebuilt: Vec<Posterior> = Vec::with_capacity(self.steps.len() - at);
        for j in at..self.steps.len() - 1 {
            let input = self.steps[j].input.ok_or_else(|| {
                Error::invalid("History: a past step without its input (internal)")
            })?;
            p = match input {
                Input::Action { action, obs } => p.after_action(game, action, obs)?,
                Input::Env { obs } => p.after_env_move(game, &self.env, obs)?,
            };
            rebuilt.push(p.clone());
            for &(s, a) in &self.steps[j + 1].readings {
                p = p.after_reading(game, s as usize, a)?;
            }
        }
        self.steps[at].readings.push((sensor, answer));
        for (k, b) in rebuilt.into_iter().enumerate() {
            self.steps[at + 1 + k].before = b;
        }
        self.current = p;
        Ok(())
    }

    fn push(&mut self, input: Input, next: Posterior) {
        if let Some(s) = self.steps.back_mut() {
            s.input = Some(input);
        }
        self.steps.push_back(Step {
            before: next.clone(),
            readings: Vec::new(),
            input: None,
        });
        // Drop the oldest step while the later ones still hold `window` system actions.
        while self.steps.len() > 1
            && self
                .steps
                .iter()
                .skip(1)
                .filter(|s| matches!(s.input, Some(Input::Action { .. })))
                .count()
                >= self.window
        {
            self.steps.pop_front();
        }
        self.current = next;
        if matches!(input, Input::Action { .. }) {
            self.now += 1;
        }
    }

    /// The system applied `action` and observed `obs`.
    pub fn act(&mut self, game: &Game, action: u32, obs: u32) -> Result<()> {
        let next = self.current.after_action(game, action, obs)?;
        self.push(Input::Action { action, obs }, next);
        Ok(())
    }

    /// The environment moved and the system observed `obs`.
    pub fn env_moved(&mut self, game: &Game, obs: u32) -> Result<()> {
        let next = self.current.after_env_move(game, &self.env, obs)?;
        self.push(Input::Env { obs }, next);
        Ok(())
    }
}
