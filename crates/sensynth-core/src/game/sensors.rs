//! Sensing actions: each reveals the truth of a formula ⟦φ⟧ and is enabled on a set Γ.
//!
//! Masks are stored over *keys* rather than states, so that thousands of sensors stay small:
//! the truth of sensor `i` at state `q` is `truth[i][truth_key[q]]` and its enabledness is
//! `enabled[i][enable_key[q]]`. With identity keys a mask is simply a state set. In the
//! gridworld the truth key is the Wumpus cell and the enable key is the robot cell.

use crate::error::{Error, Result};
use crate::stateset::StateSet;
use std::sync::Arc;

/// One sensing action.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Sensor {
    /// Name, e.g. `smell_2_2`.
    pub name: String,
    /// Keys (truth keys) at which the sensed formula holds.
    pub truth: StateSet,
    /// Keys (enable keys) at which the sensor may be used; `None` means everywhere.
    pub enabled: Option<StateSet>,
}

/// The sensing actions of an arena or game, with their key maps.
///
/// Key maps are shared (`Arc`), so lifting sensors to a product or selecting a subset copies
/// no per-state array: a lifted state first goes through `via` (product state → arena state).
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Sensors {
    /// State map applied before the keys (product state → arena state); `None`: identity.
    pub via: Option<Arc<Vec<u32>>>,
    /// Truth key of each (mapped) state; `None` means the state id itself.
    pub truth_key: Option<Arc<Vec<u32>>>,
    /// Enable key of each (mapped) state; `None` means the state id itself.
    pub enable_key: Option<Arc<Vec<u32>>>,
    /// Number of distinct truth keys (size of each `truth` mask).
    pub num_truth_keys: usize,
    /// Number of distinct enable keys.
    pub num_enable_keys: usize,
    /// The sensors, in declaration order (their index breaks ties).
    pub sensors: Vec<Sensor>,
    /// Error model of every sensor, in the order of `sensors`; empty: every sensor is perfect
    /// and answers at once (today's model).
    #[serde(default)]
    pub errors: Vec<ErrorModel>,
}

/// Most physical steps a sensor answer may be late.
pub const MAX_DELAY: u32 = 64;

/// Most answers of a likelihood table.
pub const MAX_ANSWERS: u32 = 64;

/// How a sensor's answer is distributed at a state.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Likelihood {
    /// Two answers, 1 ("true") and 0: P(1 | φ holds) = 1 − false_negative,
    /// P(1 | φ fails) = false_positive.
    Rates {
        /// P(answer 1 | φ fails).
        false_positive: f64,
        /// P(answer 0 | φ holds).
        false_negative: f64,
    },
    /// `answers` answers; P(answer j | state q) = `table[truth_key(q) · answers + j]` (the
    /// paper's "distribution over a set of states", one row per truth key).
    Table {
        /// Number of answers k (at least 2).
        answers: u32,
        /// Row-major, one row of k probabilities per truth key.
        table: Vec<f64>,
    },
}

/// A sensor's error model: the likelihood of its answers and how late they arrive. Answers to
/// repeated queries in the same state are independent draws.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ErrorModel {
    /// The answer distribution.
    pub likelihood: Likelihood,
    /// Physical steps between the query and its answer (0: at once).
    pub delay: u32,
}

impl ErrorModel {
    /// A perfect, instantaneous sensor.
    pub fn perfect() -> ErrorModel {
        ErrorModel::rates(0.0, 0.0, 0)
    }

    /// False-positive and false-negative rates with a delay.
    pub fn rates(false_positive: f64, false_negative: f64, delay: u32) -> ErrorModel {
        ErrorModel {
            likelihood: Likelihood::Rates {
                false_positive,
                false_negative,
            },
            delay,
        }
    }

    /// Does the sensor answer the truth at once (rates 0, or a 0/1 table that is the truth)?
    pub fn is_exact(&self) -> bool {
        self.delay == 0
            && matches!(self.likelihood, Likelihood::Rates { false_positive, false_negative }
                if false_positive == 0.0 && false_negative == 0.0)
    }

    /// Number of answers (2 for rates).
    pub fn num_answers(&self) -> u32 {
        match &self.likelihood {
            Likelihood::Rates { .. } => 2,
            Likelihood::Table { answers, .. } => *answers,
        }
    }

    /// Validate against `num_truth_keys` keys: rates in [0, 1) with fp + fn < 1 (else the
    /// answer says nothing or inverts the truth), k in [2, MAX_ANSWERS], rows of k
    /// probabilities in [0, 1] summing to 1, delay at most [`MAX_DELAY`].
    pub fn check(&self, sensor: &str, num_truth_keys: usize) -> Result<()> {
        let bad = |m: String| Err(Error::invalid(format!("sensor '{sensor}': {m}")));
        if self.delay > MAX_DELAY {
            return bad(format!(
                "delay {} is above the limit {MAX_DELAY}",
                self.delay
            ));
        }
        match &self.likelihood {
            Likelihood::Rates {
                false_positive: fp,
                false_negative: fneg,
            } => {
                for (what, r) in [("false_positive", fp), ("false_negative", fneg)] {
                    if !(0.0..1.0).contains(r) {
                        return bad(format!("{what} {r} is not in [0, 1)"));
                    }
                }
                if fp + fneg >= 1.0 {
                    return bad(format!(
                        "false_positive + false_negative = {} must be below 1 (at 1 the answer says nothing, above it inverts the truth)",
                        fp + fneg
                    ));
                }
            }
            Likelihood::Table { answers, table } => {
                if !(2..=MAX_ANSWERS).contains(answers) {
                    return bad(format!(
                        "a likelihood table has {answers} answers (2 to {MAX_ANSWERS})"
                    ));
                }
                let k = *answers as usize;
                if table.len() != num_truth_keys * k {
                    return bad(format!(
                        "the likelihood table has {} entries, expected {num_truth_keys} rows of {k}",
                        table.len()
                    ));
                }
                for (row, r) in table.chunks(k).enumerate() {
                    if let Some(p) = r.iter().find(|p| !(0.0..=1.0).contains(*p)) {
                        return bad(format!(
                            "likelihood row {row}: probability {p} is not in [0, 1]"
                        ));
                    }
                    let sum: f64 = r.iter().sum();
                    if (sum - 1.0).abs() > 1e-9 {
                        return bad(format!("likelihood row {row} sums to {sum}, not 1"));
                    }
                }
            }
        }
        Ok(())
    }
}

impl Sensors {
    /// No sensors over `num_states` states.
    pub fn none(num_states: usize) -> Sensors {
        Sensors {
            num_truth_keys: num_states,
            num_enable_keys: num_states,
            ..Default::default()
        }
    }

    /// Number of sensors.
    pub fn len(&self) -> usize {
        self.sensors.len()
    }

    /// No sensors?
    pub fn is_empty(&self) -> bool {
        self.sensors.is_empty()
    }

    #[inline]
    fn mapped(&self, q: u32) -> usize {
        self.via
            .as_ref()
            .map_or(q as usize, |v| v[q as usize] as usize)
    }

    #[inline]
    fn tkey(&self, q: u32) -> usize {
        let s = self.mapped(q);
        self.truth_key.as_ref().map_or(s, |k| k[s] as usize)
    }

    #[inline]
    fn ekey(&self, q: u32) -> usize {
        let s = self.mapped(q);
        self.enable_key.as_ref().map_or(s, |k| k[s] as usize)
    }

    /// The truth key of state `q` (the column of the sensors' truth masks and likelihood
    /// tables that `q` reads).
    #[inline]
    pub fn truth_key_of(&self, q: u32) -> usize {
        self.tkey(q)
    }

    /// The error model of sensor `i` (`None`: perfect and instantaneous).
    #[inline]
    pub fn error(&self, i: usize) -> Option<&ErrorModel> {
        self.errors.get(i)
    }

    /// Is every sensor perfect and instantaneous (the paper's model)?
    pub fn is_exact(&self) -> bool {
        self.errors.iter().all(ErrorModel::is_exact)
    }

    /// Number of answers of sensor `i` (2 unless a likelihood table says otherwise).
    pub fn num_answers(&self, i: usize) -> u32 {
        self.error(i).map_or(2, ErrorModel::num_answers)
    }

    /// Delay of sensor `i` in physical steps.
    pub fn delay(&self, i: usize) -> u32 {
        self.error(i).map_or(0, |e| e.delay)
    }

    /// Largest delay of any sensor.
    pub fn max_delay(&self) -> u32 {
        self.errors.iter().map(|e| e.delay).max().unwrap_or(0)
    }

    /// P(sensor `i` answers `answer` | the state is `q`); a perfect sensor answers 1 where
    /// its formula holds and 0 elsewhere. Answers beyond the sensor's range have probability 0.
    pub fn likelihood(&self, i: usize, q: u32, answer: u32) -> f64 {
        match self.error(i).map(|e| &e.likelihood) {
            None => f64::from(u8::from(u32::from(self.is_true(i, q)) == answer)),
            Some(Likelihood::Rates {
                false_positive,
                false_negative,
            }) => match (self.is_true(i, q), answer) {
                (true, 1) => 1.0 - false_negative,
                (true, 0) => *false_negative,
                (false, 1) => *false_positive,
                (false, 0) => 1.0 - false_positive,
                _ => 0.0,
            },
            Some(Likelihood::Table { answers, table }) => {
                if answer >= *answers {
                    0.0
                } else {
                    table[self.tkey(q) * *answers as usize + answer as usize]
                }
            }
        }
    }

    /// The same sensors with error models (one per sensor, in order), validated.
    pub fn with_errors(&self, errors: Vec<ErrorModel>) -> Result<Sensors> {
        if errors.len() != self.sensors.len() {
            return Err(Error::LengthMismatch {
                what: "sensor error models".into(),
                expected: self.sensors.len(),
                got: errors.len(),
            });
        }
        for (s, e) in self.sensors.iter().zip(&errors) {
            e.check(&s.name, self.num_truth_keys)?;
        }
        Ok(Sensors {
            errors,
            ..self.clone()
        })
    }

    /// Does the formula of sensor `i` hold at `q`?
    #[inline]
    pub fn is_true(&self, i: usize, q: u32) -> bool {
        self.sensors[i].truth.contains(self.tkey(q))
    }

    /// Is sensor `i` enabled at `q` (q ∈ Γ_i)?
    #[inline]
    pub fn is_enabled(&self, i: usize, q: u32) -> bool {
        match &self.sensors[i].enabled {
            None => true,
            Some(m) => m.contains(self.ekey(q)),
        }
    }

    /// Index of the sensor called `name`.
    pub fn index_of(&self, name: &str) -> Result<usize> {
        self.sensors
            .iter()
            .position(|s| s.name == name)
            .ok_or_else(|| {
                let known: Vec<&str> = self
                    .sensors
                    .iter()
                    .take(20)
                    .map(|s| s.name.as_str())
                    .collect();
                Error::invalid(format!(
                    "unknown sensor '{name}' (known: {}{})",
                    known.join(", "),
                    if self.sensors.len() > 20 { ", ..." } else { "" }
                ))
            })
    }

    /// Check sizes against `num_states` states and the uniqueness of names.
    pub fn check(&self, num_states: usize) -> Result<()> {
        let domain = match &self.via {
            Some(v) => {
                if v.len() != num_states {
                    return Err(Error::LengthMismatch {
                        what: "sensor state map".into(),
                        expected: num_states,
                        got: v.len(),
                    });
                }
                v.iter().map(|&x| x as usize + 1).max().unwrap_or(0)
            }
            None => num_states,
        };
        for (what, key, nk) in [
            ("sensor truth keys", &self.truth_key, self.num_truth_keys),
            ("sensor enable keys", &self.enable_key, self.num_enable_keys),
        ] {
            match key {
                Some(k) => {
                    if k.len() < domain || (self.via.is_none() && k.len() != num_states) {
                        return Err(Error::LengthMismatch {
                            what: what.into(),
                            expected: domain,
                            got: k.len(),
                        });
                    }
                    if let Some((i, &bad)) = k.iter().enumerate().find(|(_, &v)| v as usize >= nk) {
                        return Err(Error::BadId {
                            what: format!("{what}[{i}]"),
                            value: bad as i64,
                            limit: nk as u64,
                        });
                    }
                }
                None => {
                    if nk < domain {
                        return Err(Error::LengthMismatch {
                            what: what.into(),
                            expected: domain,
                            got: nk,
                        });
                    }
                }
            }
        }
        let mut names = std::collections::HashSet::new();
        for s in &self.sensors {
            if !names.insert(s.name.as_str()) {
                return Err(Error::invalid(format!(
                    "two sensors are named '{}'",
                    s.name
                )));
            }
            if s.truth.universe() != self.num_truth_keys {
                return Err(Error::LengthMismatch {
                    what: format!("truth mask of sensor '{}'", s.name),
                    expected: self.num_truth_keys,
                    got: s.truth.universe(),
                });
            }
            if let Some(e) = &s.enabled {
                if e.universe() != self.num_enable_keys {
                    return Err(Error::LengthMismatch {
                        what: format!("enabled mask of sensor '{}'", s.name),
                        expected: self.num_enable_keys,
                        got: e.universe(),
                    });
                }
            }
        }
        if !self.errors.is_empty() {
            if self.errors.len() != self.sensors.len() {
                return Err(Error::LengthMismatch {
                    what: "sensor error models".into(),
                    expected: self.sensors.len(),
                    got: self.errors.len(),
                });
            }
            for (s, e) in self.sensors.iter().zip(&self.errors) {
                e.check(&s.name, self.num_truth_keys)?;
            }
        }
        Ok(())
    }

    /// The same sensors seen through a state map (`map[q]` = the state of the original model
    /// that `q` stands for), as when lifting arena sensors to the product. Nothing per state
    /// is copied: the map is shared.
    pub fn lift(&self, map: Arc<Vec<u32>>) -> Sensors {
        let via = match &self.via {
            None => map,
            Some(v) => Arc::new(map.iter().map(|&s| v[s as usize]).collect()),
        };
        Sensors {
            via: Some(via),
            ..self.clone()
        }
    }

    /// A subset of the sensors, by index (for sensor design).
    pub fn select(&self, keep: &[usize]) -> Sensors {
        Sensors {
            sensors: keep.iter().map(|&i| self.sensors[i].clone()).collect(),
            errors: if self.errors.is_empty() {
                Vec::new()
            } else {
                keep.iter().map(|&i| self.errors[i].clone()).collect()
            },
            ..self.clone()
        }
    }

    /// Approximate heap bytes.
    pub fn heap_bytes(&self) -> usize {
        4 * (self.truth_key.as_ref().map_or(0, |k| k.len())
            + self.enable_key.as_ref().map_or(0, |k| k.len()))
            + self
                .sensors
                .iter()
                .map(|s| {
                    s.truth.universe() / 8 + s.enabled.as_ref().map_or(0, |e| e.universe() / 8)
                })
                .sum::<usize>()
    }
}
