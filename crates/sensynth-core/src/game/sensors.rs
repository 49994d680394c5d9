//! Sensing actions: each reveals the truth of a formula ⟦φ⟧ and is enabled on a set Γ.
//!
//! Masks are stored over *keys* rather than states, so that thousands of sensors stay small:
//! the truth of sensor `i` at state `q` is `truth[i][truth_key[q]]` and its enabledness is
//! `enabled[i][enable_key[q]]`. With identity keys a mask is simply a state set. In the
//! gridworld the truth key is the Wumpus cell and the enable key is the robot cell.

use crate::error::{Error, Result};
use crate::stateset::StateSet;

/// One sensing action.
#[derive(Clone, Debug)]
pub struct Sensor {
    /// Name, e.g. `smell_2_2`.
    pub name: String,
    /// Keys (truth keys) at which the sensed formula holds.
    pub truth: StateSet,
    /// Keys (enable keys) at which the sensor may be used; `None` means everywhere.
    pub enabled: Option<StateSet>,
}

/// The sensing actions of an arena or game, with their key maps.
#[derive(Clone, Debug, Default)]
pub struct Sensors {
    /// Truth key of each state; `None` means the state id itself.
    pub truth_key: Option<Vec<u32>>,
    /// Enable key of each state; `None` means the state id itself.
    pub enable_key: Option<Vec<u32>>,
    /// Number of distinct truth keys (size of each `truth` mask).
    pub num_truth_keys: usize,
    /// Number of distinct enable keys.
    pub num_enable_keys: usize,
    /// The sensors, in declaration order (their index breaks ties).
    pub sensors: Vec<Sensor>,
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
    fn tkey(&self, q: u32) -> usize {
        self.truth_key
            .as_ref()
            .map_or(q as usize, |k| k[q as usize] as usize)
    }

    #[inline]
    fn ekey(&self, q: u32) -> usize {
        self.enable_key
            .as_ref()
            .map_or(q as usize, |k| k[q as usize] as usize)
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
        for (what, key, nk) in [
            ("sensor truth keys", &self.truth_key, self.num_truth_keys),
            ("sensor enable keys", &self.enable_key, self.num_enable_keys),
        ] {
            match key {
                Some(k) => {
                    if k.len() != num_states {
                        return Err(Error::LengthMismatch {
                            what: what.into(),
                            expected: num_states,
                            got: k.len(),
                        });
                    }
                    if let Some(&bad) = k.iter().find(|&&v| v as usize >= nk) {
                        return Err(Error::invalid(format!(
                            "{what}: key {bad} is not below the number of keys {nk}"
                        )));
                    }
                }
                None => {
                    if nk != num_states {
                        return Err(Error::LengthMismatch {
                            what: what.into(),
                            expected: num_states,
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
        Ok(())
    }

    /// The same sensors seen through a state map (`map[q]` = the state of the original model
    /// that `q` stands for), as when lifting arena sensors to the product.
    pub fn lift(&self, map: &[u32]) -> Sensors {
        let compose = |key: &Option<Vec<u32>>| -> Vec<u32> {
            match key {
                None => map.to_vec(),
                Some(k) => map.iter().map(|&s| k[s as usize]).collect(),
            }
        };
        Sensors {
            truth_key: Some(compose(&self.truth_key)),
            enable_key: Some(compose(&self.enable_key)),
            num_truth_keys: self.num_truth_keys,
            num_enable_keys: self.num_enable_keys,
            sensors: self.sensors.clone(),
        }
    }

    /// A subset of the sensors, by index (for sensor design).
    pub fn select(&self, keep: &[usize]) -> Sensors {
        Sensors {
            truth_key: self.truth_key.clone(),
            enable_key: self.enable_key.clone(),
            num_truth_keys: self.num_truth_keys,
            num_enable_keys: self.num_enable_keys,
            sensors: keep.iter().map(|&i| self.sensors[i].clone()).collect(),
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
