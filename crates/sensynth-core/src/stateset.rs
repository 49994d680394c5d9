//! A fixed-size bitset over dense ids (states, edges, sensing keys).

/// A set of ids in `0..len`, one bit each.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize)]
pub struct StateSet {
    words: Vec<u64>,
    len: usize,
}

impl StateSet {
    /// The empty set over `0..len`.
    pub fn new(len: usize) -> Self {
        StateSet {
            words: vec![0; len.div_ceil(64)],
            len,
        }
    }

    /// The full set over `0..len`.
    pub fn full(len: usize) -> Self {
        let mut s = StateSet {
            words: vec![u64::MAX; len.div_ceil(64)],
            len,
        };
        s.trim();
        s
    }

    /// The set holding exactly the given ids (each must be `< len`).
    pub fn from_ids(len: usize, ids: impl IntoIterator<Item = u32>) -> Self {
        let mut s = StateSet::new(len);
        for i in ids {
            s.insert(i as usize);
        }
        s
    }

    /// The set of indices where `mask` is true.
    pub fn from_bools(mask: &[bool]) -> Self {
        let mut s = StateSet::new(mask.len());
        for (i, &b) in mask.iter().enumerate() {
            if b {
                s.insert(i);
            }
        }
        s
    }

    fn trim(&mut self) {
        let r = self.len % 64;
        if r != 0 {
            if let Some(w) = self.words.last_mut() {
                *w &= (1u64 << r) - 1;
            }
        }
    }

    /// Size of the universe.
    #[inline]
    pub fn universe(&self) -> usize {
        self.len
    }

    /// Is `i` in the set?
    #[inline]
    pub fn contains(&self, i: usize) -> bool {
        i < self.len && (self.words[i >> 6] >> (i & 63)) & 1 == 1
    }

    /// Add `i`.
    #[inline]
    pub fn insert(&mut self, i: usize) {
        self.words[i >> 6] |= 1u64 << (i & 63);
    }

    /// Remove `i`.
    #[inline]
    pub fn remove(&mut self, i: usize) {
        self.words[i >> 6] &= !(1u64 << (i & 63));
    }

    /// Number of members.
    pub fn count(&self) -> usize {
        self.words.iter().map(|w| w.count_ones() as usize).sum()
    }

    /// Is the set empty?
    pub fn is_empty(&self) -> bool {
        self.words.iter().all(|&w| w == 0)
    }

    /// Members in increasing order.
    pub fn iter(&self) -> impl Iterator<Item = u32> + '_ {
        self.words.iter().enumerate().flat_map(|(wi, &w)| {
            let mut w = w;
            std::iter::from_fn(move || {
                if w == 0 {
                    None
                } else {
                    let b = w.trailing_zeros();
                    w &= w - 1;
                    Some((wi as u32) * 64 + b)
                }
            })
        })
    }

    /// One bool per id.
    pub fn to_bools(&self) -> Vec<bool> {
        (0..self.len).map(|i| self.contains(i)).collect()
    }
}

impl StateSet {
    /// OR `words` into the set's words from word `at` on (bit `64·at + i` of the set takes bit
    /// `i` of the slice): merges sets built in parallel over word-aligned ranges at the cost of
    /// a copy. Bits past the universe are dropped.
    pub(crate) fn or_words_at(&mut self, at: usize, words: &[u64]) {
        for (w, &x) in self.words[at..].iter_mut().zip(words) {
            *w |= x;
        }
        self.trim();
    }
}
