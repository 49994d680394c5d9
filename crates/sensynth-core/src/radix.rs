//! Sorting dense ids (state ids, pair indices) by least-significant-digit radix passes: the
//! frontiers of the attractors and of the product's breadth-first search are sorted every
//! round so that the next round reads its rows in increasing order, and for lists of millions
//! of ids below a known bound a few counting passes beat a comparison sort by several times.

/// An id type that [`sort_ids`] sorts.
pub(crate) trait Id: Copy + Ord + Default {
    /// The id as a number.
    fn key(self) -> u64;
}

impl Id for u32 {
    #[inline]
    fn key(self) -> u64 {
        self as u64
    }
}

impl Id for u64 {
    #[inline]
    fn key(self) -> u64 {
        self
    }
}

/// Sort ids below `n`: a comparison sort for short lists, else passes of at most 11 bits
/// (a counting table that stays in L1), through `scratch`. O(len · ⌈log₂ n / 11⌉).
pub(crate) fn sort_ids<T: Id>(v: &mut Vec<T>, scratch: &mut Vec<T>, n: u64) {
    if v.len() < 1 << 12 {
        v.sort_unstable();
        return;
    }
    let bits = u64::BITS - n.saturating_sub(1).leading_zeros();
    let passes = bits.div_ceil(11).max(1);
    let width = bits.div_ceil(passes);
    let mask = (1u64 << width) - 1;
    scratch.clear();
    scratch.resize(v.len(), T::default());
    let mut count = vec![0usize; 1 << width];
    for pass in 0..passes {
        let shift = pass * width;
        count.iter_mut().for_each(|c| *c = 0);
        for &x in v.iter() {
            count[((x.key() >> shift) & mask) as usize] += 1;
        }
        let mut sum = 0;
        for c in count.iter_mut() {
            let k = *c;
            *c = sum;
            sum += k;
        }
        for &x in v.iter() {
            let d = ((x.key() >> shift) & mask) as usize;
            scratch[count[d]] = x;
            count[d] += 1;
        }
        std::mem::swap(v, scratch);
    }
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};

    #[test]
    fn radix_sorted_ids_are_sorted() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(31);
        let (mut scratch, mut scratch64) = (Vec::new(), Vec::new());
        for n in [
            1u64,
            2,
            1000,
            1 << 11,
            (1 << 11) + 1,
            70_000,
            1 << 22,
            3 << 24,
            u32::MAX as u64,
            1 << 40,
            u64::MAX,
        ] {
            for len in [0usize, 5, 5000, 20_000] {
                let mut v: Vec<u64> = (0..len).map(|_| rng.random_range(0..n)).collect();
                let mut expect = v.clone();
                expect.sort_unstable();
                if n <= u32::MAX as u64 + 1 {
                    let mut v32: Vec<u32> = v.iter().map(|&x| x as u32).collect();
                    super::sort_ids(&mut v32, &mut scratch, n);
                    let e32: Vec<u32> = expect.iter().map(|&x| x as u32).collect();
                    assert_eq!(v32, e32, "u32: n {n} len {len}");
                }
                super::sort_ids(&mut v, &mut scratch64, n);
                assert_eq!(v, expect, "u64: n {n} len {len}");
            }
        }
    }
}
