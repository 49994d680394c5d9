//! The product graph M × A_φ without its edge arrays: successors and predecessors computed
//! from the arena's CSR and reverse index and the automaton's tables.
//!
//! Product state q is the pair p = s·|H| + h of its arena state s and automaton state h; ids
//! are the ranks of the reachable pairs in a bitset (a popcount prefix stored beside each
//! 64-bit word, so a rank costs one cache line). The i-th edge of q = (s, h) is the i-th
//! edge of s in the arena, with target rank(s'·|H| + δ(h, L(s'))); a pair whose h is a
//! rejecting sink has no edges. The predecessors of q' = (s', h') are the reachable pairs
//! (s, h) with s a predecessor of s' in the arena (one per arena edge, so with the
//! multiplicity of the explicit reverse index), h not a sink and δ(h, L(s')) = h' (an
//! inverse table of the automaton, per class of letters). Edge ids are dense, as in the
//! explicit product: the edges of q are `offsets[q]..offsets[q+1]`; the state owning an
//! edge id is found from a table of the state owning every 64th edge and a short scan of
//! the offsets. Memory per product state: 1 byte (h) plus the shared arena state; per edge
//! 1/16 byte; per pair 1/4 byte. Each successor costs a few dependent reads (arena offset,
//! arena target, letter class, rank word) instead of one.

use super::{Arena, Reverse};
use std::sync::Arc;

/// A bitset word with the rank of its first bit.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(16))]
pub(crate) struct RankWord {
    pub bits: u64,
    pub base: u32,
}

/// The product graph of an arena and an automaton, computed on the fly (see the module docs).
#[derive(Debug)]
pub struct ProductView {
    arena: Arc<Arena>,
    arena_rev: Reverse,
    nh: u32,
    /// Letter class of every arena state (states with one letter share a class).
    class: Vec<u8>,
    num_classes: u32,
    /// δ(h, class c) at `h * num_classes + c`.
    fwd: Vec<u32>,
    /// The non-sink h with δ(h, class c) = h', at `inv_src[inv_off[c·|H| + h'] ..]`.
    inv_off: Vec<u32>,
    inv_src: Vec<u32>,
    sink: Vec<bool>,
    ranked: Vec<RankWord>,
    arena_state: Arc<Vec<u32>>,
    dba_state: Vec<u8>,
    /// The state owning edge 64·i.
    block: Vec<u32>,
}

/// Letter classes: the distinct letters of `letter`, numbered in order of first appearance,
/// as (class of every state, letter of every class); None past 256 classes.
pub(crate) fn letter_classes(letter: &[u32]) -> Option<(Vec<u8>, Vec<u32>)> {
    let mut reps: Vec<u32> = Vec::new();
    let mut last = (u32::MAX, 0u8);
    let mut class = Vec::with_capacity(letter.len());
    for &l in letter {
        if l != last.0 {
            let c = match reps.iter().position(|&r| r == l) {
                Some(c) => c,
                None if reps.len() < 256 => {
                    reps.push(l);
                    reps.len() - 1
                }
                None => return None,
            };
            last = (l, c as u8);
        }
        class.push(last.1);
    }
    Some((class, reps))
}

impl ProductView {
    /// Assemble a view. `classes` is [`letter_classes`] of L(s) per arena state, `ranked`
    /// the reachable pairs, `offsets` the product's row offsets; `dba_state` must fit a byte
    /// (|H| ≤ 256).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        arena: Arc<Arena>,
        dba: &crate::automaton::Dba,
        classes: (Vec<u8>, Vec<u32>),
        sink: Vec<bool>,
        ranked: Vec<RankWord>,
        arena_state: Arc<Vec<u32>>,
        dba_state: Vec<u8>,
        offsets: &[u32],
    ) -> ProductView {
        let nh = dba.num_states();
        let (class, reps) = classes;
        let nc = reps.len();
        let mut fwd = vec![0u32; nh * nc];
        for h in 0..nh {
            for (c, &l) in reps.iter().enumerate() {
                fwd[h * nc + c] = dba.step(h as u32, l);
            }
        }
        let mut inv_off = vec![0u32; nc * nh + 1];
        let mut inv_src = Vec::new();
        for c in 0..nc {
            for h2 in 0..nh {
                for h in 0..nh {
                    if !sink[h] && fwd[h * nc + c] as usize == h2 {
                        inv_src.push(h as u32);
                    }
                }
                inv_off[c * nh + h2 + 1] = inv_src.len() as u32;
            }
        }
        let m = offsets.last().copied().unwrap_or(0) as usize;
        let mut block = Vec::with_capacity(m.div_ceil(64));
        let mut q = 0usize;
        for b in 0..m.div_ceil(64) {
            let e = (b * 64) as u32;
            while offsets[q + 1] <= e {
                q += 1;
            }
            block.push(q as u32);
        }
        let arena_rev = arena.graph.graph.reverse();
        ProductView {
            arena,
            arena_rev,
            nh: nh as u32,
            class,
            num_classes: nc as u32,
            fwd,
            inv_off,
            inv_src,
            sink,
            ranked,
            arena_state,
            dba_state,
            block,
        }
    }

    /// Id of the reachable pair `p`.
    #[inline]
    fn rank(&self, p: u64) -> u32 {
        let w = self.ranked[(p >> 6) as usize];
        w.base + (w.bits & ((1u64 << (p & 63)) - 1)).count_ones()
    }

    /// Id of pair `p` if it is reachable (one read of its word).
    #[inline]
    fn rank_if_reachable(&self, p: u64) -> Option<u32> {
        let w = self.ranked[(p >> 6) as usize];
        let b = p & 63;
        (w.bits >> b & 1 == 1).then(|| w.base + (w.bits & ((1u64 << b) - 1)).count_ones())
    }

    /// Target of the arena edge `ae` taken from automaton state `h`.
    #[inline]
    fn target(&self, h: u32, ae: usize) -> u32 {
        let g = &self.arena.graph.graph;
        let s2 = g.dst(ae);
        let h2 = self.fwd[(h * self.num_classes + self.class[s2 as usize] as u32) as usize];
        self.rank(s2 as u64 * self.nh as u64 + h2 as u64)
    }

    /// The state owning edge `e`.
    #[inline]
    fn locate(&self, offsets: &[u32], e: usize) -> u32 {
        let mut q = self.block[e >> 6] as usize;
        while offsets[q + 1] as usize <= e {
            q += 1;
        }
        q as u32
    }

    /// The arena edge of product edge `e` and the automaton state of its source.
    #[inline]
    fn arena_edge(&self, offsets: &[u32], e: usize) -> (u32, usize) {
        let q = self.locate(offsets, e);
        let s = self.arena_state[q as usize];
        let i = e - offsets[q as usize] as usize;
        (
            self.dba_state[q as usize] as u32,
            self.arena.graph.graph.edges(s).start + i,
        )
    }

    /// Action of product edge `e`.
    #[inline]
    pub(crate) fn action(&self, offsets: &[u32], e: usize) -> u32 {
        let (_, ae) = self.arena_edge(offsets, e);
        self.arena.graph.graph.action(ae)
    }

    /// Target of product edge `e`.
    #[inline]
    pub(crate) fn dst(&self, offsets: &[u32], e: usize) -> u32 {
        let (h, ae) = self.arena_edge(offsets, e);
        self.target(h, ae)
    }

    /// The arena edges of `q` (empty for a doomed pair) and its automaton state.
    #[inline]
    pub(crate) fn row(&self, q: u32) -> (u32, std::ops::Range<usize>) {
        let h = self.dba_state[q as usize] as u32;
        if self.sink[h as usize] {
            return (h, 0..0);
        }
        (
            h,
            self.arena.graph.graph.edges(self.arena_state[q as usize]),
        )
    }

    /// Target of the arena edge `ae` from automaton state `h` (for [`super::Out`]).
    #[inline]
    pub(crate) fn row_target(&self, h: u32, ae: usize) -> (u32, u32) {
        (self.arena.graph.graph.action(ae), self.target(h, ae))
    }

    /// Call `f` on every predecessor of `q` (one call per entering edge).
    #[inline]
    pub(crate) fn for_each_pred(&self, q: u32, mut f: impl FnMut(u32)) {
        let s2 = self.arena_state[q as usize];
        let h2 = self.dba_state[q as usize] as u32;
        let c = self.class[s2 as usize] as u32;
        let k = (c * self.nh + h2) as usize;
        let hs = &self.inv_src[self.inv_off[k] as usize..self.inv_off[k + 1] as usize];
        if hs.is_empty() {
            return;
        }
        let nh = self.nh as u64;
        // The arena's list is sorted by source, so equal sources are adjacent; each (s, h)
        // is emitted once per arena edge s → s', in increasing pair order as in the
        // explicit index.
        let preds = self.arena_rev.preds(s2);
        let mut i = 0;
        while i < preds.len() {
            let s = preds[i];
            let mut k = 1;
            while i + k < preds.len() && preds[i + k] == s {
                k += 1;
            }
            i += k;
            for &h in hs {
                if let Some(id) = self.rank_if_reachable(s as u64 * nh + h as u64) {
                    for _ in 0..k {
                        f(id);
                    }
                }
            }
        }
    }

    /// Number of product states.
    pub(crate) fn num_states(&self) -> usize {
        self.dba_state.len()
    }

    /// The arena's forward graph.
    #[inline]
    pub(crate) fn arena_csr(&self) -> &super::Csr {
        &self.arena.graph.graph
    }

    /// Bytes held by the view (the arena is counted apart).
    pub fn heap_bytes(&self) -> usize {
        self.arena_rev.heap_bytes()
            + 4 * (self.fwd.capacity()
                + self.inv_off.capacity()
                + self.inv_src.capacity()
                + self.block.capacity())
            + 16 * self.ranked.capacity()
            + self.dba_state.capacity()
            + self.class.capacity()
            + self.sink.capacity()
    }
}
