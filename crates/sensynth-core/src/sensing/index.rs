//! The sensors' truth transposed, so that a query finds the sensors that hold somewhere on its
//! belief without testing every sensor at every state.
//!
//! Sensors store their truth over *truth keys* (`Sensors` docs): sensor i holds at q iff
//! `truth[i]` contains `truth_key[via[q]]`. The index lists, per truth key, the sensors that
//! hold there (CSR: `offsets` per key into `sensors`). A query over a belief of n states then
//! builds the truth masks of the sensors that hold somewhere on it in O(n + Σ_q |sensors(q)|)
//! instead of O(|sensors| · n) bit tests; a sensor that holds nowhere on the belief cuts
//! nothing and is never looked at. Building the index costs O(|sensors| · keys / 64 + nnz)
//! once per game; past [`MAX_ENTRIES`] entries it is not built and queries test every sensor.

use super::mask::Mask;
use crate::game::Sensors;

/// Most (key, sensor) pairs an index holds (16 MiB of ids).
pub(crate) const MAX_ENTRIES: usize = 1 << 22;

/// Per truth key, the sensors whose formula holds there.
#[derive(Clone, Debug)]
pub(crate) struct SensorIndex {
    /// What the index was built from: the address and length of the sensor list and the
    /// number of truth keys (a sensing strategy serves one game; this guards the rest).
    origin: (usize, usize, usize),
    offsets: Vec<u32>,
    sensors: Vec<u32>,
}

impl SensorIndex {
    /// The index of `s`, or `None` when it would exceed [`MAX_ENTRIES`] entries.
    pub(crate) fn build(s: &Sensors) -> Option<SensorIndex> {
        let keys = s.num_truth_keys;
        if keys >= MAX_ENTRIES || s.len() >= u32::MAX as usize {
            return None;
        }
        let mut count = vec![0u32; keys + 1];
        let mut total = 0usize;
        for sensor in &s.sensors {
            for k in sensor.truth.iter() {
                count[k as usize + 1] += 1;
                total += 1;
                if total > MAX_ENTRIES {
                    return None;
                }
            }
        }
        for k in 0..keys {
            count[k + 1] += count[k];
        }
        let offsets = count.clone();
        let mut sensors = vec![0u32; total];
        // Sensors in index order, so each key's list is sorted.
        for (i, sensor) in s.sensors.iter().enumerate() {
            for k in sensor.truth.iter() {
                let slot = &mut count[k as usize];
                sensors[*slot as usize] = i as u32;
                *slot += 1;
            }
        }
        Some(SensorIndex {
            origin: origin(s),
            offsets,
            sensors,
        })
    }

    /// Was the index built from `s`?
    pub(crate) fn is_for(&self, s: &Sensors) -> bool {
        self.origin == origin(s)
    }

    /// The sensors (in index order) that hold at truth key `key`.
    #[inline]
    pub(crate) fn holding_at(&self, key: usize) -> &[u32] {
        &self.sensors[self.offsets[key] as usize..self.offsets[key + 1] as usize]
    }

    /// The truth masks over the positions of a query (whose truth keys are `keys`) of the
    /// sensors that hold at some position, in index order (`words`: the query's words).
    /// The table of [`SensorIndex::truth_direct`] is cleared and scanned whole, so it is used
    /// when it is not much larger than the (state, sensor) pairs to set.
    pub(crate) fn truth_masks<M: Mask>(&self, keys: &[usize], words: usize) -> Vec<(u32, M)> {
        let table = self.origin.1.saturating_mul(M::empty(words).words().len());
        let pairs: usize = keys.iter().map(|&k| self.holding_at(k).len()).sum();
        if table <= pairs.saturating_mul(4).saturating_add(DIRECT_TRUTH_WORDS) {
            self.truth_direct(keys, words)
        } else {
            self.truth_slots(keys, words)
        }
    }

    /// [`SensorIndex::truth_masks`] from a table with a row per sensor of the game: each
    /// (position, holding sensor) pair sets one bit where it belongs, without a lookup or a
    /// branch. O(sensors · words + Σ_q |sensors holding at q|).
    fn truth_direct<M: Mask>(&self, keys: &[usize], words: usize) -> Vec<(u32, M)> {
        let ml = M::empty(words).words().len();
        if ml == 0 {
            return Vec::new(); // no positions: no sensor holds anywhere
        }
        let mut table = vec![0u64; self.origin.1 * ml];
        for (k, &key) in keys.iter().enumerate() {
            let (w, bit) = (k / 64, 1u64 << (k % 64));
            for &i in self.holding_at(key) {
                table[i as usize * ml + w] |= bit;
            }
        }
        table
            .chunks_exact(ml)
            .enumerate()
            .filter(|(_, t)| t.iter().any(|&x| x != 0))
            .map(|(i, t)| (i as u32, M::from_words(t)))
            .collect()
    }

    /// [`SensorIndex::truth_masks`] with a mask only for the sensors met (for games with many
    /// sensors). O(sensors + Σ_q |sensors holding at q| + m log m) for the m sensors met.
    fn truth_slots<M: Mask>(&self, keys: &[usize], words: usize) -> Vec<(u32, M)> {
        let mut slot = vec![u32::MAX; self.origin.1];
        let mut found: Vec<(u32, M)> = Vec::new();
        for (k, &key) in keys.iter().enumerate() {
            for &i in self.holding_at(key) {
                let j = &mut slot[i as usize];
                if *j == u32::MAX {
                    *j = found.len() as u32;
                    found.push((i, M::empty(words)));
                }
                found[*j as usize].1.set(k);
            }
        }
        found.sort_unstable_by_key(|(i, _)| *i);
        found
    }
}

/// Words of the per-sensor table of [`SensorIndex::truth_masks`] always allowed (32 KiB) on
/// top of four per (state, sensor) pair.
const DIRECT_TRUTH_WORDS: usize = 1 << 12;

pub(crate) fn origin(s: &Sensors) -> (usize, usize, usize) {
    (s.sensors.as_ptr() as usize, s.len(), s.num_truth_keys)
}

/// The truth key of state `q` (`Sensors::is_true` reads `truth[i]` there).
#[inline]
pub(crate) fn truth_key(s: &Sensors, q: u32) -> usize {
    let m = s
        .via
        .as_ref()
        .map_or(q as usize, |v| v[q as usize] as usize);
    s.truth_key.as_ref().map_or(m, |k| k[m] as usize)
}

/// The enable key of state `q` (`Sensors::is_enabled` reads `enabled[i]` there).
#[inline]
pub(crate) fn enable_key(s: &Sensors, q: u32) -> usize {
    let m = s
        .via
        .as_ref()
        .map_or(q as usize, |v| v[q as usize] as usize);
    s.enable_key.as_ref().map_or(m, |k| k[m] as usize)
}

#[cfg(test)]
mod tests {
    use super::super::mask::{Inline, Wide};
    use super::*;
    use crate::game::Sensor;
    use crate::StateSet;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::sync::Arc;

    /// Random sensors over keys (or identity keys), seen through a random state map, as in
    /// a product.
    fn random_sensors(rng: &mut ChaCha8Rng) -> (Sensors, usize) {
        let n = rng.random_range(1..40);
        let arena = rng.random_range(1..20usize);
        let key_map = |rng: &mut ChaCha8Rng| -> (Option<Arc<Vec<u32>>>, usize) {
            if rng.random_bool(0.3) {
                return (None, arena);
            }
            let k = rng.random_range(1..10);
            let map = (0..arena).map(|_| rng.random_range(0..k as u32)).collect();
            (Some(Arc::new(map)), k)
        };
        let (truth_key, tk) = key_map(rng);
        let (enable_key, ek) = key_map(rng);
        let sensors = (0..rng.random_range(0..12))
            .map(|i| Sensor {
                name: format!("s{i}"),
                truth: StateSet::from_ids(tk, (0..tk as u32).filter(|_| rng.random_bool(0.3))),
                enabled: rng.random_bool(0.5).then(|| {
                    StateSet::from_ids(ek, (0..ek as u32).filter(|_| rng.random_bool(0.7)))
                }),
            })
            .collect();
        let via = (0..n).map(|_| rng.random_range(0..arena as u32)).collect();
        let s = Sensors {
            via: Some(Arc::new(via)),
            truth_key,
            enable_key,
            num_truth_keys: tk,
            num_enable_keys: ek,
            sensors,
            ..Sensors::default()
        };
        s.check(n).expect("a valid sensor set");
        (s, n)
    }

    /// Both ways of building a query's truth masks give the masks of the definition.
    fn check_truth_masks<M: Mask + std::fmt::Debug>(rng: &mut ChaCha8Rng, max_len: usize) {
        let (s, n) = random_sensors(rng);
        let index = SensorIndex::build(&s).expect("small");
        // The positions of a query (states may repeat here, so that queries span several
        // words although the games are small).
        let len = rng.random_range(0..=max_len);
        let states: Vec<u32> = (0..len).map(|_| rng.random_range(0..n as u32)).collect();
        let keys: Vec<usize> = states.iter().map(|&q| truth_key(&s, q)).collect();
        let words = states.len().div_ceil(64);
        let want: Vec<(u32, M)> = (0..s.len())
            .filter_map(|i| {
                let mut t = M::empty(words);
                for (k, &q) in states.iter().enumerate() {
                    if s.is_true(i, q) {
                        t.set(k);
                    }
                }
                (!t.is_empty()).then_some((i as u32, t))
            })
            .collect();
        assert_eq!(index.truth_direct::<M>(&keys, words), want);
        assert_eq!(index.truth_slots::<M>(&keys, words), want);
        assert_eq!(index.truth_masks::<M>(&keys, words), want);
    }

    #[test]
    fn truth_masks_by_table_and_by_slots_agree_with_the_sensors() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for _ in 0..300 {
            check_truth_masks::<Inline<2>>(&mut rng, 128);
            check_truth_masks::<Inline<4>>(&mut rng, 256);
            check_truth_masks::<Wide>(&mut rng, 300);
        }
    }

    #[test]
    fn the_index_and_the_keys_agree_with_the_sensors() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for _ in 0..300 {
            let (s, n) = random_sensors(&mut rng);
            let index = SensorIndex::build(&s).expect("small");
            assert!(index.is_for(&s));
            for q in 0..n as u32 {
                let holding: Vec<u32> = (0..s.len() as u32)
                    .filter(|&i| s.is_true(i as usize, q))
                    .collect();
                assert_eq!(index.holding_at(truth_key(&s, q)), &holding[..]);
                for i in 0..s.len() {
                    let en = s.sensors[i]
                        .enabled
                        .as_ref()
                        .is_none_or(|m| m.contains(enable_key(&s, q)));
                    assert_eq!(en, s.is_enabled(i, q));
                }
            }
        }
    }
}
