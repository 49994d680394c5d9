//! Compressed sparse row storage of labelled edges, with a reverse index for attractors.
//!
//! Either representation of a graph answers the same queries (`edges`, `action`, `dst`,
//! `out`, `successor`, `for_each_pred`): the explicit one stores the edge arrays; a product
//! built implicitly ([`super::implicit::ProductView`]) stores only its row offsets and
//! computes edges from its arena and automaton, materialising the arrays on demand
//! (`actions()`, `targets()`, serialization) for exports.

use super::implicit::ProductView;
use crate::error::{Error, Result};
use std::borrow::Cow;
use std::sync::{Arc, OnceLock};

/// The three parallel edge arrays must have one length.
pub(crate) fn check_edge_arrays(src: &[u32], action: &[u32], dst: &[u32]) -> Result<()> {
    if action.len() != src.len() || dst.len() != src.len() {
        let got = if action.len() != src.len() {
            action.len()
        } else {
            dst.len()
        };
        return Err(Error::LengthMismatch {
            what: "transition arrays (src, action, dst)".into(),
            expected: src.len(),
            got,
        });
    }
    Ok(())
}

/// Forward edges in CSR form: the edges of state `q` are `offsets[q]..offsets[q+1]`, sorted by
/// action id, with at most one edge per (state, action). An implicit product keeps only the
/// offsets and computes each edge's action and target (see the module docs).
#[derive(Clone, Debug, Default)]
pub struct Csr {
    offsets: Vec<u32>,
    action: Vec<u32>,
    dst: Vec<u32>,
    view: Option<Arc<ProductView>>,
    /// The action and target arrays of an implicit graph, once asked for.
    full: OnceLock<(Vec<u32>, Vec<u32>)>,
    /// The two components of an arena built from them, whose reverse index follows from
    /// their tables (see [`super::Components`]).
    components: Option<Arc<super::Components>>,
}

/// Predecessor lists: the sources of the edges entering `q`, sorted by source, one per edge;
/// stored as `src[offsets[q]..offsets[q+1]]`, or computed for an implicit product.
#[derive(Clone, Debug, Default)]
pub struct Reverse {
    offsets: Vec<u32>,
    src: Vec<u32>,
    view: Option<Arc<ProductView>>,
}

/// The serialized form of both representations: the explicit arrays.
#[derive(serde::Serialize, serde::Deserialize)]
struct CsrData<'a> {
    offsets: Cow<'a, [u32]>,
    action: Cow<'a, [u32]>,
    dst: Cow<'a, [u32]>,
}

#[derive(serde::Serialize, serde::Deserialize)]
struct ReverseData<'a> {
    offsets: Cow<'a, [u32]>,
    src: Cow<'a, [u32]>,
}

impl serde::Serialize for Csr {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        CsrData {
            offsets: Cow::Borrowed(&self.offsets),
            action: Cow::Borrowed(self.actions()),
            dst: Cow::Borrowed(self.targets()),
        }
        .serialize(s)
    }
}

impl<'de> serde::Deserialize<'de> for Csr {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Csr, D::Error> {
        let c = CsrData::deserialize(d)?;
        Ok(Csr::from_parts(
            c.offsets.into_owned(),
            c.action.into_owned(),
            c.dst.into_owned(),
        ))
    }
}

impl serde::Serialize for Reverse {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match &self.view {
            None => ReverseData {
                offsets: Cow::Borrowed(&self.offsets),
                src: Cow::Borrowed(&self.src),
            }
            .serialize(s),
            Some(_) => {
                let e = self.materialise();
                ReverseData {
                    offsets: Cow::Owned(e.offsets),
                    src: Cow::Owned(e.src),
                }
                .serialize(s)
            }
        }
    }
}

impl<'de> serde::Deserialize<'de> for Reverse {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Reverse, D::Error> {
        let r = ReverseData::deserialize(d)?;
        Ok(Reverse {
            offsets: r.offsets.into_owned(),
            src: r.src.into_owned(),
            view: None,
        })
    }
}

/// The out-edges of one state as (edge id, action, target), for either representation.
pub struct Out<'a> {
    e: usize,
    end: usize,
    src: OutSrc<'a>,
}

enum OutSrc<'a> {
    Explicit {
        action: &'a [u32],
        dst: &'a [u32],
    },
    Product {
        view: &'a ProductView,
        h: u32,
        ae: usize,
    },
}

impl Iterator for Out<'_> {
    type Item = (usize, u32, u32);

    #[inline]
    fn next(&mut self) -> Option<(usize, u32, u32)> {
        if self.e >= self.end {
            return None;
        }
        let e = self.e;
        self.e += 1;
        match &mut self.src {
            OutSrc::Explicit { action, dst } => Some((e, action[e], dst[e])),
            OutSrc::Product { view, h, ae } => {
                let (a, d) = view.row_target(*h, *ae);
                *ae += 1;
                Some((e, a, d))
            }
        }
    }

    #[inline]
    fn size_hint(&self) -> (usize, Option<usize>) {
        let n = self.end - self.e;
        (n, Some(n))
    }
}

impl ExactSizeIterator for Out<'_> {}

impl Csr {
    /// Build from parallel edge arrays. `action_name(state, action)` names an action for the
    /// duplicate-transition message. Runs a counting sort on sources, then sorts each row.
    pub fn from_edges(
        num_nodes: usize,
        src: &[u32],
        action: &[u32],
        dst: &[u32],
        action_name: impl Fn(u32, u32) -> String,
    ) -> Result<Csr> {
        check_edge_arrays(src, action, dst)?;
        if src.len() >= u32::MAX as usize {
            return Err(Error::BudgetExceeded {
                what: "number of edges".into(),
                limit: u32::MAX as u64,
            });
        }
        for (what, arr) in [("transition source", src), ("transition target", dst)] {
            if let Some(&bad) = arr.iter().find(|&&v| v as usize >= num_nodes) {
                return Err(Error::UnknownState {
                    context: what.into(),
                    id: bad as i64,
                    num_states: num_nodes,
                });
            }
        }
        let mut offsets = vec![0u32; num_nodes + 1];
        for &s in src {
            offsets[s as usize + 1] += 1;
        }
        for i in 0..num_nodes {
            offsets[i + 1] += offsets[i];
        }
        let mut fill = offsets.clone();
        let mut pairs = vec![(0u32, 0u32); src.len()];
        for i in 0..src.len() {
            let s = src[i] as usize;
            pairs[fill[s] as usize] = (action[i], dst[i]);
            fill[s] += 1;
        }
        for q in 0..num_nodes {
            let row = &mut pairs[offsets[q] as usize..offsets[q + 1] as usize];
            row.sort_unstable();
            for w in row.windows(2) {
                if w[0].0 == w[1].0 {
                    return Err(Error::DuplicateTransition {
                        state: q as u32,
                        action: action_name(q as u32, w[0].0),
                    });
                }
            }
        }
        let (action, dst) = pairs.into_iter().unzip();
        Ok(Csr::from_parts(offsets, action, dst))
    }

    /// Build from edge arrays that are already in CSR order, checked in one pass and moved
    /// into the graph without a copy: sources non-decreasing and below `num_nodes`, actions
    /// strictly increasing along a row (so at most one edge per (state, action)) and below
    /// `num_actions(source)`, targets below `num_nodes`. The check and the row offsets are
    /// computed in parallel over ranges of states. On the first irregularity of any kind (an
    /// unsorted edge, a bad id, too many edges) the arrays come back unchanged, for the
    /// general path ([`Csr::from_edges`]) and its errors.
    pub fn from_sorted(
        num_nodes: usize,
        src: &[u32],
        action: Vec<u32>,
        dst: Vec<u32>,
        num_actions: impl Fn(u32) -> u32 + Sync,
    ) -> std::result::Result<Csr, (Vec<u32>, Vec<u32>)> {
        let m = src.len();
        if action.len() != m || dst.len() != m || m >= u32::MAX as usize {
            return Err((action, dst));
        }
        let n = num_nodes;
        let threads = if m < 1 << 18 {
            1
        } else {
            crate::parallel::threads()
        };
        let states: Vec<usize> = (0..=threads).map(|t| n * t / threads).collect();
        // The edges of each range of states (the first edge whose source is at least the
        // range's first state): contiguous and in order iff the sources are sorted, which
        // each range then checks for its own edges.
        let mut first: Vec<usize> = states
            .iter()
            .map(|&a| src.partition_point(|&s| (s as usize) < a))
            .collect();
        first[0] = 0;
        first[threads] = m;
        if first.windows(2).any(|w| w[0] > w[1]) {
            return Err((action, dst));
        }
        let mut offsets = vec![0u32; n + 1];
        offsets[n] = m as u32;
        let ok = {
            let (act, dsts) = (&action, &dst);
            let check = |t: usize, off: &mut [u32]| -> bool {
                let (a, b) = (states[t], states[t + 1]);
                let (lo, hi) = (first[t], first[t + 1]);
                let mut q = a;
                let mut prev: Option<(u32, u32)> = None;
                for i in lo..hi {
                    let (s, x, d) = (src[i], act[i], dsts[i]);
                    if (s as usize) < a || (s as usize) >= b || d as usize >= n {
                        return false;
                    }
                    match prev {
                        Some((ps, px)) if ps == s && px >= x => return false,
                        Some((ps, _)) if ps > s => return false,
                        _ => {}
                    }
                    if x >= num_actions(s) {
                        return false;
                    }
                    while q <= s as usize {
                        off[q - a] = i as u32;
                        q += 1;
                    }
                    prev = Some((s, x));
                }
                while q < b {
                    off[q - a] = hi as u32;
                    q += 1;
                }
                true
            };
            if threads == 1 {
                check(0, &mut offsets[..n])
            } else {
                std::thread::scope(|scope| {
                    let mut rest = &mut offsets[..n];
                    let mut handles = Vec::with_capacity(threads);
                    for t in 0..threads {
                        let (mine, r) =
                            std::mem::take(&mut rest).split_at_mut(states[t + 1] - states[t]);
                        rest = r;
                        let check = &check;
                        handles.push(scope.spawn(move || check(t, mine)));
                    }
                    let oks: Vec<bool> = handles
                        .into_iter()
                        .map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
                        .collect();
                    oks.into_iter().all(|ok| ok)
                })
            }
        };
        if !ok {
            return Err((action, dst));
        }
        Ok(Csr::from_parts(offsets, action, dst))
    }

    /// From parts already in CSR form (offsets of length n + 1, rows sorted by action).
    pub(crate) fn from_parts(offsets: Vec<u32>, action: Vec<u32>, dst: Vec<u32>) -> Csr {
        debug_assert_eq!(offsets.last().copied().unwrap_or(0) as usize, dst.len());
        Csr {
            offsets,
            action,
            dst,
            view: None,
            full: OnceLock::new(),
            components: None,
        }
    }

    /// The graph of `components` (its rows as [`super::Components`] generates them).
    pub(crate) fn with_components(mut self, components: Arc<super::Components>) -> Csr {
        self.components = Some(components);
        self
    }

    /// An implicit graph: the row offsets and the view that computes the edges.
    pub(crate) fn implicit(offsets: Vec<u32>, view: Arc<ProductView>) -> Csr {
        Csr {
            offsets,
            action: Vec::new(),
            dst: Vec::new(),
            view: Some(view),
            full: OnceLock::new(),
            components: None,
        }
    }

    /// Is the graph computed on the fly (an implicit product)?
    pub fn is_implicit(&self) -> bool {
        self.view.is_some()
    }

    /// The same graph with its edge arrays stored.
    pub fn materialise(&self) -> Csr {
        Csr::from_parts(
            self.offsets.clone(),
            self.actions().to_vec(),
            self.targets().to_vec(),
        )
    }

    /// The action and target arrays of an implicit graph, computed once.
    fn full(&self) -> &(Vec<u32>, Vec<u32>) {
        self.full.get_or_init(|| {
            let m = self.num_edges();
            let (mut action, mut dst) = (Vec::with_capacity(m), Vec::with_capacity(m));
            for q in 0..self.num_nodes() as u32 {
                for (_, a, d) in self.out(q) {
                    action.push(a);
                    dst.push(d);
                }
            }
            (action, dst)
        })
    }

    /// Number of nodes.
    #[inline]
    pub fn num_nodes(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// Number of edges.
    #[inline]
    pub fn num_edges(&self) -> usize {
        self.offsets.last().copied().unwrap_or(0) as usize
    }

    /// Edge indices of node `q`.
    #[inline]
    pub fn edges(&self, q: u32) -> std::ops::Range<usize> {
        self.offsets[q as usize] as usize..self.offsets[q as usize + 1] as usize
    }

    /// Out-degree of `q`.
    #[inline]
    pub fn degree(&self, q: u32) -> usize {
        (self.offsets[q as usize + 1] - self.offsets[q as usize]) as usize
    }

    /// Action of edge `e`.
    #[inline]
    pub fn action(&self, e: usize) -> u32 {
        match &self.view {
            None => self.action[e],
            Some(v) => v.action(&self.offsets, e),
        }
    }

    /// Target of edge `e`.
    #[inline]
    pub fn dst(&self, e: usize) -> u32 {
        match &self.view {
            None => self.dst[e],
            Some(v) => v.dst(&self.offsets, e),
        }
    }

    /// The edges of `q` as (edge id, action, target), in action order: the fast way to read
    /// a row of either representation.
    #[inline]
    pub fn out(&self, q: u32) -> Out<'_> {
        let r = self.edges(q);
        let src = match &self.view {
            None => OutSrc::Explicit {
                action: &self.action,
                dst: &self.dst,
            },
            Some(v) => {
                let (h, ar) = v.row(q);
                OutSrc::Product {
                    view: v,
                    h,
                    ae: ar.start,
                }
            }
        };
        Out {
            e: r.start,
            end: r.end,
            src,
        }
    }

    /// Successor of `q` under `action`, if enabled (binary search: rows are sorted by action).
    #[inline]
    pub fn successor(&self, q: u32, action: u32) -> Option<u32> {
        match &self.view {
            None => {
                let r = self.edges(q);
                let row = &self.action[r.clone()];
                row.binary_search(&action)
                    .ok()
                    .map(|i| self.dst[r.start + i])
            }
            Some(v) => {
                let (h, ar) = v.row(q);
                let row = &v.arena_csr().action[ar.clone()];
                row.binary_search(&action)
                    .ok()
                    .map(|i| v.row_target(h, ar.start + i).1)
            }
        }
    }

    /// All offsets (length `num_nodes + 1`).
    pub fn offsets(&self) -> &[u32] {
        &self.offsets
    }

    /// All edge actions (computed once for an implicit graph).
    pub fn actions(&self) -> &[u32] {
        match &self.view {
            None => &self.action,
            Some(_) => &self.full().0,
        }
    }

    /// All edge targets (computed once for an implicit graph).
    pub fn targets(&self) -> &[u32] {
        match &self.view {
            None => &self.dst,
            Some(_) => &self.full().1,
        }
    }

    /// Feed the offsets, actions and targets to `h` as the slices `offsets()`, `actions()`
    /// and `targets()` would be, without keeping an implicit graph's arrays afterwards.
    pub fn hash_edges<H: std::hash::Hasher>(&self, h: &mut H) {
        use std::hash::Hash;
        self.offsets.hash(h);
        match (&self.view, self.full.get()) {
            (None, _) => {
                self.action.hash(h);
                self.dst.hash(h);
            }
            (Some(_), Some((a, d))) => {
                a.hash(h);
                d.hash(h);
            }
            (Some(_), None) => {
                let e = self.materialise();
                e.action.hash(h);
                e.dst.hash(h);
            }
        }
    }

    /// The source node of every edge.
    pub fn sources(&self) -> Vec<u32> {
        let mut out = Vec::with_capacity(self.num_edges());
        for q in 0..self.num_nodes() {
            out.extend(std::iter::repeat_n(q as u32, self.degree(q as u32)));
        }
        out
    }

    /// The predecessor index (see [`reverse_index`]).
    pub fn reverse(&self) -> Reverse {
        if let Some(v) = &self.view {
            return Reverse {
                offsets: Vec::new(),
                src: Vec::new(),
                view: Some(v.clone()),
            };
        }
        if let Some(c) = &self.components {
            let (offsets, src) = c.reverse();
            return Reverse {
                offsets,
                src,
                view: None,
            };
        }
        let (offsets, src) = reverse_index(&self.offsets, &self.dst);
        Reverse {
            offsets,
            src,
            view: None,
        }
    }

    /// Bytes held by the arrays (and by the view of an implicit graph).
    pub fn heap_bytes(&self) -> usize {
        let full = self
            .full
            .get()
            .map_or(0, |(a, d)| a.capacity() + d.capacity());
        4 * (self.offsets.capacity() + self.action.capacity() + self.dst.capacity() + full)
            + self.view.as_ref().map_or(0, |v| v.heap_bytes())
    }
}

/// States per bucket of [`reverse_index`]: its counters (64 KiB) stay in L2.
const REVERSE_BUCKET_BITS: u32 = 14;

/// The predecessor index of the CSR graph (`offsets`, `dst`): for every target, the sources
/// of its entering edges in increasing order, one per edge, as (offsets, sources).
///
/// A counting sort on targets in two cache-friendly passes instead of one pass of random
/// writes: the edges are first scattered, as (target, source) pairs in source order, into
/// buckets of 2^14 consecutive targets (each thread a range of sources with about equal
/// numbers of edges, and its own slot in every bucket, so each bucket stays in source
/// order), then each bucket is counting-sorted on its targets alone, its counters in L2 and
/// its output one contiguous range. Both passes run in parallel; the result does not depend
/// on the number of threads.
///
/// Targets that follow each other closely in edge order (a product's, numbered breadth-first:
/// about two thirds of consecutive edges have targets within a bucket of each other, against
/// 3% on a random game) take [`reverse_index_local`] instead, whose single pass of writes
/// then stays in the cache and which the two passes were measured slower than (win16's index
/// 48 → 71 ms).
pub fn reverse_index(offsets: &[u32], dst: &[u32]) -> (Vec<u32>, Vec<u32>) {
    if targets_local(dst) {
        reverse_index_local(offsets, dst)
    } else {
        reverse_index_bucketed(offsets, dst)
    }
}

/// Do most consecutive edges (on a sample of 4,096 evenly spaced pairs) have targets within
/// a bucket of [`reverse_index`] of each other?
fn targets_local(dst: &[u32]) -> bool {
    if dst.len() < 2 {
        return false;
    }
    let pairs = dst.len() - 1;
    let sample = pairs.min(4096);
    let near = (0..sample)
        .map(|i| i * pairs / sample)
        .filter(|&e| dst[e].abs_diff(dst[e + 1]) < 1 << REVERSE_BUCKET_BITS)
        .count();
    2 * near >= sample
}

/// [`reverse_index`] by one counting sort on targets, scanning every edge in source order
/// (so each list is sorted by source): on one thread below 2^18 edges, else with the targets
/// split into one range per core, each thread counting and filling the lists of its own
/// range.
pub fn reverse_index_local(offsets: &[u32], dst: &[u32]) -> (Vec<u32>, Vec<u32>) {
    let n = offsets.len().saturating_sub(1);
    let m = dst.len();
    if m < 1 << 18 {
        let mut off = vec![0u32; n + 1];
        for &d in dst {
            off[d as usize + 1] += 1;
        }
        for i in 0..n {
            off[i + 1] += off[i];
        }
        let mut fill = off.clone();
        let mut src = vec![0u32; m];
        for q in 0..n {
            for &d in &dst[offsets[q] as usize..offsets[q + 1] as usize] {
                let f = &mut fill[d as usize];
                src[*f as usize] = q as u32;
                *f += 1;
            }
        }
        return (off, src);
    }
    let threads = crate::parallel::threads();
    let bounds: Vec<usize> = (0..=threads).map(|t| n * t / threads).collect();
    // Counts: off[d + 1] = in-degree of d, each thread on its own slice.
    let mut off = vec![0u32; n + 1];
    std::thread::scope(|scope| {
        let mut rest = &mut off[1..];
        for t in 0..threads {
            let (slice, r) = std::mem::take(&mut rest).split_at_mut(bounds[t + 1] - bounds[t]);
            rest = r;
            let lo = bounds[t];
            scope.spawn(move || {
                let hi = lo + slice.len();
                for &d in dst {
                    let d = d as usize;
                    if d >= lo && d < hi {
                        slice[d - lo] += 1;
                    }
                }
            });
        }
    });
    for i in 0..n {
        off[i + 1] += off[i];
    }
    let mut src = vec![0u32; m];
    std::thread::scope(|scope| {
        let mut rest = &mut src[..];
        let off = &off;
        for t in 0..threads {
            let (lo, hi) = (bounds[t], bounds[t + 1]);
            let len = (off[hi] - off[lo]) as usize;
            let (part, r) = std::mem::take(&mut rest).split_at_mut(len);
            rest = r;
            scope.spawn(move || {
                let base = off[lo];
                let mut fill: Vec<u32> = off[lo..hi].iter().map(|&o| o - base).collect();
                for q in 0..n {
                    for &d in &dst[offsets[q] as usize..offsets[q + 1] as usize] {
                        let d = d as usize;
                        if d >= lo && d < hi {
                            let f = &mut fill[d - lo];
                            part[*f as usize] = q as u32;
                            *f += 1;
                        }
                    }
                }
            });
        }
    });
    (off, src)
}

/// [`reverse_index`] in two cache-friendly passes (see there).
pub fn reverse_index_bucketed(offsets: &[u32], dst: &[u32]) -> (Vec<u32>, Vec<u32>) {
    let n = offsets.len().saturating_sub(1);
    let m = dst.len();
    if m < 1 << 18 {
        return reverse_index_local(offsets, dst);
    }
    let threads = crate::parallel::threads();
    let shift = REVERSE_BUCKET_BITS;
    let buckets = (n >> shift) + 1;
    // Source ranges with about equal numbers of edges.
    let mut bounds = vec![0usize];
    for t in 1..threads {
        let target = (m as u64 * t as u64 / threads as u64) as u32;
        bounds.push(offsets.partition_point(|&o| o < target).min(n));
    }
    bounds.push(n);
    let edge_range = |t: usize| offsets[bounds[t]] as usize..offsets[bounds[t + 1]] as usize;
    // Bucket sizes per thread.
    let hist: Vec<Vec<u32>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let r = edge_range(t);
                scope.spawn(move || {
                    let mut h = vec![0u32; buckets];
                    for &d in &dst[r] {
                        h[(d >> shift) as usize] += 1;
                    }
                    h
                })
            })
            .collect();
        handles.into_iter().map(join).collect()
    });
    // Where each bucket starts in the output, and in each thread's own pairs.
    let mut bucket_start = vec![0usize; buckets + 1];
    for b in 0..buckets {
        bucket_start[b + 1] = bucket_start[b] + hist.iter().map(|h| h[b] as usize).sum::<usize>();
    }
    let local: Vec<Vec<usize>> = hist
        .iter()
        .map(|h| {
            let mut v = vec![0usize; buckets + 1];
            for b in 0..buckets {
                v[b + 1] = v[b] + h[b] as usize;
            }
            v
        })
        .collect();
    // Scatter (target, source) pairs into the buckets, each thread into its own array.
    let pairs: Vec<Vec<u64>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let (a, b) = (bounds[t], bounds[t + 1]);
                let mut pos = local[t][..buckets].to_vec();
                let len = local[t][buckets];
                scope.spawn(move || {
                    let mut out = vec![0u64; len];
                    for q in a..b {
                        let r = offsets[q] as usize..offsets[q + 1] as usize;
                        for &d in &dst[r] {
                            let p = &mut pos[(d >> shift) as usize];
                            out[*p] = ((d as u64) << 32) | q as u64;
                            *p += 1;
                        }
                    }
                    out
                })
            })
            .collect();
        handles.into_iter().map(join).collect()
    });
    // Counting sort of each bucket on its targets; buckets split between the threads in
    // contiguous runs of about equal numbers of edges.
    let mut off = vec![0u32; n + 1];
    off[n] = m as u32;
    let mut src = vec![0u32; m];
    let mut cut = vec![0usize];
    for t in 1..threads {
        let target = m * t / threads;
        cut.push(bucket_start.partition_point(|&s| s < target).min(buckets));
    }
    cut.push(buckets);
    std::thread::scope(|scope| {
        let mut off_rest = &mut off[..n];
        let mut src_rest = &mut src[..];
        let mut states_done = 0usize;
        for t in 0..threads {
            let (b0, b1) = (cut[t], cut[t + 1]);
            let (s0, s1) = ((b0 << shift).min(n), (b1 << shift).min(n));
            let (my_off, r) = std::mem::take(&mut off_rest).split_at_mut(s1 - s0);
            off_rest = r;
            let (e0, e1) = (bucket_start[b0], bucket_start[b1]);
            let (my_src, r) = std::mem::take(&mut src_rest).split_at_mut(e1 - e0);
            src_rest = r;
            debug_assert_eq!(states_done, s0);
            states_done = s1;
            let (pairs, bucket_start, local) = (&pairs, &bucket_start, &local);
            scope.spawn(move || {
                let mut count = vec![0u32; 1 << shift];
                for b in b0..b1 {
                    let lo = b << shift;
                    let hi = ((b + 1) << shift).min(n);
                    if lo >= hi {
                        continue;
                    }
                    let width = hi - lo;
                    let e_lo = bucket_start[b];
                    // The bucket's pairs, thread by thread: in source order.
                    let parts = || {
                        pairs
                            .iter()
                            .zip(local)
                            .flat_map(move |(p, l)| p[l[b]..l[b + 1]].iter().copied())
                    };
                    let count = &mut count[..width];
                    count.iter_mut().for_each(|c| *c = 0);
                    for pr in parts() {
                        count[((pr >> 32) as usize) - lo] += 1;
                    }
                    let mut sum = (e_lo - e0) as u32;
                    for (i, c) in count.iter_mut().enumerate() {
                        my_off[lo - s0 + i] = e0 as u32 + sum;
                        let k = *c;
                        *c = sum;
                        sum += k;
                    }
                    for pr in parts() {
                        let c = &mut count[((pr >> 32) as usize) - lo];
                        my_src[*c as usize] = pr as u32;
                        *c += 1;
                    }
                }
            });
        }
    });
    (off, src)
}

/// A thread's result, its panic resumed.
fn join<T>(h: std::thread::ScopedJoinHandle<'_, T>) -> T {
    h.join().unwrap_or_else(|e| std::panic::resume_unwind(e))
}

/// Incremental construction of a CSR row by row (rows pushed in node order, each sorted).
#[derive(Default)]
pub struct CsrBuilder {
    csr: Csr,
}

impl CsrBuilder {
    /// An empty builder with capacity hints.
    pub fn with_capacity(nodes: usize, edges: usize) -> Self {
        let mut offsets = Vec::with_capacity(nodes + 1);
        offsets.push(0);
        CsrBuilder {
            csr: Csr::from_parts(
                offsets,
                Vec::with_capacity(edges),
                Vec::with_capacity(edges),
            ),
        }
    }

    /// Append one edge of the current row.
    #[inline]
    pub fn push_edge(&mut self, action: u32, dst: u32) {
        self.csr.action.push(action);
        self.csr.dst.push(dst);
    }

    /// Close the current row.
    #[inline]
    pub fn end_row(&mut self) -> Result<()> {
        let n = self.csr.dst.len();
        if n >= u32::MAX as usize {
            return Err(Error::BudgetExceeded {
                what: "number of edges".into(),
                limit: u32::MAX as u64,
            });
        }
        self.csr.offsets.push(n as u32);
        Ok(())
    }

    /// Finish.
    pub fn finish(mut self) -> Csr {
        self.csr.offsets.shrink_to_fit();
        self.csr.action.shrink_to_fit();
        self.csr.dst.shrink_to_fit();
        self.csr
    }
}

impl Reverse {
    /// Predecessors of `q` in a stored index (with multiplicity: one per entering edge).
    #[inline]
    pub(crate) fn preds(&self, q: u32) -> &[u32] {
        &self.src[self.offsets[q as usize] as usize..self.offsets[q as usize + 1] as usize]
    }

    /// Call `f` on every predecessor of `q`, in increasing order, once per entering edge.
    #[inline]
    pub fn for_each_pred(&self, q: u32, mut f: impl FnMut(u32)) {
        match &self.view {
            None => {
                for &p in self.preds(q) {
                    f(p)
                }
            }
            Some(v) => v.for_each_pred(q, f),
        }
    }

    /// The predecessors of `q` as a vector (see [`Reverse::for_each_pred`]).
    pub fn preds_of(&self, q: u32) -> Vec<u32> {
        let mut out = Vec::new();
        self.for_each_pred(q, |p| out.push(p));
        out
    }

    /// Is the index computed on the fly (an implicit product)?
    pub fn is_implicit(&self) -> bool {
        self.view.is_some()
    }

    /// The same index stored (the lists computed for every state of an implicit product).
    pub fn materialise(&self) -> Reverse {
        let Some(v) = &self.view else {
            return self.clone();
        };
        let n = v.num_states();
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0u32);
        let mut src = Vec::new();
        for q in 0..n as u32 {
            v.for_each_pred(q, |p| src.push(p));
            offsets.push(src.len() as u32);
        }
        Reverse {
            offsets,
            src,
            view: None,
        }
    }

    /// Bytes held by the arrays (a view is counted with its forward graph).
    pub fn heap_bytes(&self) -> usize {
        4 * (self.offsets.capacity() + self.src.capacity())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The predecessor lists by definition: every edge's source under its target, in source
    /// order.
    fn naive_reverse(offsets: &[u32], dst: &[u32]) -> (Vec<u32>, Vec<u32>) {
        let n = offsets.len() - 1;
        let mut lists = vec![Vec::new(); n];
        for q in 0..n {
            for &d in &dst[offsets[q] as usize..offsets[q + 1] as usize] {
                lists[d as usize].push(q as u32);
            }
        }
        let mut off = vec![0u32];
        let mut src = Vec::new();
        for l in lists {
            src.extend(l);
            off.push(src.len() as u32);
        }
        (off, src)
    }

    fn random_csr(rng: &mut ChaCha8Rng, n: usize, max_deg: u32) -> (Vec<u32>, Vec<u32>, Vec<u32>) {
        let (mut src, mut act, mut dst) = (Vec::new(), Vec::new(), Vec::new());
        for q in 0..n as u32 {
            let deg = rng.random_range(0..=max_deg);
            let mut a = 0;
            for _ in 0..deg {
                a += rng.random_range(1..3);
                src.push(q);
                act.push(a);
                // Skewed targets: some states collect many predecessors.
                let d = if rng.random_bool(0.2) {
                    rng.random_range(0..(n as u32).min(40))
                } else {
                    rng.random_range(0..n as u32)
                };
                dst.push(d);
            }
        }
        (src, act, dst)
    }

    #[test]
    fn reverse_index_matches_the_definition_on_every_thread_count() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for (n, max_deg) in [
            (1usize, 3u32),
            (50, 4),
            (3000, 6),
            (70_000, 7),
            (200_000, 3),
        ] {
            let (src, act, dst) = random_csr(&mut rng, n, max_deg);
            let g = Csr::from_edges(n, &src, &act, &dst, |_, a| a.to_string()).unwrap();
            let want = naive_reverse(g.offsets(), g.targets());
            for t in [1, 2, 3, 8] {
                crate::parallel::set_threads(Some(t)).unwrap();
                for (way, build) in [
                    (
                        "bucketed",
                        reverse_index_bucketed as fn(&[u32], &[u32]) -> _,
                    ),
                    ("local", reverse_index_local),
                    ("chosen", reverse_index),
                ] {
                    assert_eq!(
                        build(g.offsets(), g.targets()),
                        want,
                        "n {n} threads {t} {way}"
                    );
                }
            }
            crate::parallel::set_threads(None).unwrap();
        }
    }

    #[test]
    fn targets_close_in_edge_order_take_the_local_index() {
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        let n = 300_000usize;
        let (src, act, mut dst) = random_csr(&mut rng, n, 4);
        assert!(!targets_local(&dst));
        // Targets near the source's mirror (as a product's sources and targets interleave).
        for (d, &q) in dst.iter_mut().zip(&src) {
            *d = ((q as usize + n / 2 + rng.random_range(0..100)) % n) as u32;
        }
        assert!(targets_local(&dst));
        let g = Csr::from_edges(n, &src, &act, &dst, |_, a| a.to_string()).unwrap();
        assert_eq!(
            reverse_index(g.offsets(), g.targets()),
            naive_reverse(g.offsets(), g.targets())
        );
    }

    #[test]
    fn sorted_input_builds_the_same_csr_and_anything_irregular_comes_back() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        for (n, max_deg) in [(1usize, 2u32), (40, 4), (100_000, 5)] {
            let (src, act, dst) = random_csr(&mut rng, n, max_deg);
            let limit = |_: u32| 4 * max_deg;
            let want = Csr::from_edges(n, &src, &act, &dst, |_, a| a.to_string()).unwrap();
            for t in [1, 2, 5] {
                crate::parallel::set_threads(Some(t)).unwrap();
                let got = Csr::from_sorted(n, &src, act.clone(), dst.clone(), limit).unwrap();
                assert_eq!(got.offsets(), want.offsets());
                assert_eq!(got.actions(), want.actions());
                assert_eq!(got.targets(), want.targets());
                if src.len() < 2 {
                    continue;
                }
                // Each irregularity at a random place: the arrays come back as they were.
                let i = rng.random_range(1..src.len());
                let mut bad: Vec<(Vec<u32>, Vec<u32>, Vec<u32>)> = Vec::new();
                let mut s = src.clone();
                s.swap(0, i);
                if s != src {
                    bad.push((s, act.clone(), dst.clone()));
                }
                let mut d = dst.clone();
                d[i] = n as u32;
                bad.push((src.clone(), act.clone(), d));
                let mut a = act.clone();
                a[i] = 4 * max_deg;
                bad.push((src.clone(), a, dst.clone()));
                let mut s = src.clone();
                s[i] = n as u32;
                bad.push((s, act.clone(), dst.clone()));
                if src[i] == src[i - 1] {
                    let mut a = act.clone();
                    a[i] = a[i - 1];
                    bad.push((src.clone(), a, dst.clone()));
                }
                for (s, a, d) in bad {
                    let back = Csr::from_sorted(n, &s, a.clone(), d.clone(), limit).unwrap_err();
                    assert_eq!(back, (a, d));
                }
            }
            crate::parallel::set_threads(None).unwrap();
        }
    }
}
