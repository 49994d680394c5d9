//! Sets of positions in a queried belief: inline words up to 1024 states (2, 4, 8 or 16 words,
//! the fewest that hold the belief), boxed words past it.
//!
//! Every operation is word-parallel over slices (so bounds checks vanish and short loops
//! unroll); the ones a search node runs (`and_count`, `intersects`, `range`)
//! allocate nothing, and the `_in` forms only read the words of a range that holds the node.

use std::borrow::Borrow;
use std::hash::Hash;

/// A set of positions in the queried belief. It hashes and compares as its word slice, so a
/// memo keyed by masks can be probed with words computed into a buffer.
pub(crate) trait Mask: Clone + Eq + Hash + Borrow<[u64]> {
    fn empty(words: usize) -> Self;
    fn from_words(words: &[u64]) -> Self;
    fn words(&self) -> &[u64];
    fn words_mut(&mut self) -> &mut [u64];

    #[inline]
    fn set(&mut self, i: usize) {
        self.words_mut()[i / 64] |= 1 << (i % 64);
    }
    #[inline]
    fn and(&self, o: &Self) -> Self {
        let mut m = self.clone();
        for (a, b) in m.words_mut().iter_mut().zip(o.words()) {
            *a &= b;
        }
        m
    }
    #[inline]
    fn andnot(&self, o: &Self) -> Self {
        let mut m = self.clone();
        for (a, b) in m.words_mut().iter_mut().zip(o.words()) {
            *a &= !b;
        }
        m
    }
    #[inline]
    fn is_empty(&self) -> bool {
        self.words().iter().all(|&w| w == 0)
    }
    #[inline]
    fn intersects(&self, o: &Self) -> bool {
        self.words().iter().zip(o.words()).any(|(a, b)| a & b != 0)
    }
    #[inline]
    fn contains(&self, i: usize) -> bool {
        (self.words()[i / 64] >> (i % 64)) & 1 == 1
    }
    /// The least position (`usize::MAX` when empty).
    #[inline]
    fn first(&self) -> usize {
        self.words()
            .iter()
            .enumerate()
            .find(|(_, &w)| w != 0)
            .map_or(usize::MAX, |(k, w)| k * 64 + w.trailing_zeros() as usize)
    }
    #[inline]
    fn count(&self) -> usize {
        self.words().iter().map(|w| w.count_ones() as usize).sum()
    }
    /// |self ∩ o|.
    #[inline]
    fn and_count(&self, o: &Self) -> usize {
        and_count_in(self.words(), o.words())
    }
    /// The words lo..hi outside which the set is empty (an empty set has lo = hi).
    #[inline]
    fn range(&self) -> (usize, usize) {
        let w = self.words();
        match w.iter().position(|&x| x != 0) {
            None => (0, 0),
            Some(lo) => (lo, w.iter().rposition(|&x| x != 0).map_or(lo, |h| h + 1)),
        }
    }
    /// Calls `f` on each position in increasing order while it returns true; false if it
    /// stopped early.
    #[inline]
    fn for_each(&self, mut f: impl FnMut(usize) -> bool) -> bool {
        for (k, &w) in self.words().iter().enumerate() {
            let mut w = w;
            while w != 0 {
                if !f(k * 64 + w.trailing_zeros() as usize) {
                    return false;
                }
                w &= w - 1;
            }
        }
        true
    }
}

/// Σ popcount(a[k] & b[k]).
#[inline]
pub(crate) fn and_count_in(a: &[u64], b: &[u64]) -> usize {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x & y).count_ones() as usize)
        .sum()
}

/// Up to 64·W positions, inline (a memo key or a split costs no allocation).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub(crate) struct Inline<const W: usize>([u64; W]);

impl<const W: usize> Mask for Inline<W> {
    #[inline]
    fn empty(_: usize) -> Self {
        Inline([0; W])
    }
    #[inline]
    fn from_words(words: &[u64]) -> Self {
        let mut m = [0; W];
        m.copy_from_slice(&words[..W]);
        Inline(m)
    }
    #[inline]
    fn words(&self) -> &[u64] {
        &self.0
    }
    #[inline]
    fn words_mut(&mut self) -> &mut [u64] {
        &mut self.0
    }
}

impl<const W: usize> Borrow<[u64]> for Inline<W> {
    #[inline]
    fn borrow(&self) -> &[u64] {
        &self.0
    }
}

/// Any number of positions.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub(crate) struct Wide(Box<[u64]>);

impl Mask for Wide {
    fn empty(words: usize) -> Self {
        Wide(vec![0; words].into_boxed_slice())
    }
    fn from_words(words: &[u64]) -> Self {
        Wide(words.into())
    }
    #[inline]
    fn words(&self) -> &[u64] {
        &self.0
    }
    #[inline]
    fn words_mut(&mut self) -> &mut [u64] {
        &mut self.0
    }
}

impl Borrow<[u64]> for Wide {
    #[inline]
    fn borrow(&self) -> &[u64] {
        &self.0
    }
}
