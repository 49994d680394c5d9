//! The arena M = ⟨S, Σ₁ ∪ Σ₂, δ, S₀, AP, L⟩: a turn graph whose states carry atomic
//! propositions, plus the sensing actions defined over its states.

use super::{Sensors, TurnGraph};
use crate::error::{Error, Result};

/// A labelled turn-based transition system.
#[derive(Clone, Debug)]
pub struct Arena {
    /// Turn structure.
    pub graph: TurnGraph,
    /// Atomic proposition names.
    pub props: Vec<String>,
    /// Row-major label bits: `words` u64 words per state.
    labels: Vec<u64>,
    words: usize,
    /// Sensing actions over arena states.
    pub sensors: Sensors,
}

impl Arena {
    /// Build from a turn graph, proposition names and a row-major `num_states × num_props`
    /// truth table.
    pub fn new(
        graph: TurnGraph,
        props: Vec<String>,
        labels: &[bool],
        sensors: Sensors,
    ) -> Result<Arena> {
        let n = graph.num_states();
        let k = props.len();
        if labels.len() != n * k {
            return Err(Error::LengthMismatch {
                what: "label table (states × propositions)".into(),
                expected: n * k,
                got: labels.len(),
            });
        }
        let mut seen = std::collections::HashSet::new();
        for p in &props {
            if !seen.insert(p.as_str()) {
                return Err(Error::invalid(format!(
                    "proposition '{p}' is declared twice"
                )));
            }
        }
        sensors.check(n)?;
        let words = k.div_ceil(64).max(1);
        let mut bits = vec![0u64; n * words];
        for s in 0..n {
            for p in 0..k {
                if labels[s * k + p] {
                    bits[s * words + p / 64] |= 1 << (p % 64);
                }
            }
        }
        Ok(Arena {
            graph,
            props,
            labels: bits,
            words,
            sensors,
        })
    }

    /// Number of states.
    pub fn num_states(&self) -> usize {
        self.graph.num_states()
    }

    /// Does proposition `p` hold at `s`?
    #[inline]
    pub fn holds(&self, s: u32, p: usize) -> bool {
        (self.labels[s as usize * self.words + p / 64] >> (p % 64)) & 1 == 1
    }

    /// Index of proposition `name`, or an error naming the known ones.
    pub fn prop_index(&self, name: &str) -> Result<usize> {
        self.props
            .iter()
            .position(|p| p == name)
            .ok_or_else(|| Error::UnknownProposition {
                name: name.into(),
                known: self.props.join(", "),
            })
    }
}
