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

    /// The predecessor index, by a counting sort on targets. The targets are split into one
    /// range per core; each thread counts and fills the predecessor lists of its own range
    /// (scanning every edge in source order, so each list is sorted by source).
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
        let n = self.num_nodes();
        let m = self.dst.len();
        let threads = crate::parallel::threads();
        let threads = if m < 1 << 18 { 1 } else { threads };
        let bounds: Vec<usize> = (0..=threads).map(|t| n * t / threads).collect();
        // Counts: offsets[d + 1] = in-degree of d, each thread on its own slice.
        let mut offsets = vec![0u32; n + 1];
        {
            let mut rest = &mut offsets[1..];
            let mut slices = Vec::with_capacity(threads);
            for t in 0..threads {
                let (a, b) = std::mem::take(&mut rest).split_at_mut(bounds[t + 1] - bounds[t]);
                slices.push((bounds[t], a));
                rest = b;
            }
            std::thread::scope(|scope| {
                for (lo, slice) in slices {
                    let dst = &self.dst;
                    scope.spawn(move || {
                        let hi = lo + slice.len();
                        for &d in dst.iter() {
                            let d = d as usize;
                            if d >= lo && d < hi {
                                slice[d - lo] += 1;
                            }
                        }
                    });
                }
            });
        }
        for i in 0..n {
            offsets[i + 1] += offsets[i];
        }
        let mut src = vec![0u32; m];
        {
            let mut rest = &mut src[..];
            let mut parts = Vec::with_capacity(threads);
            for t in 0..threads {
                let len = (offsets[bounds[t + 1]] - offsets[bounds[t]]) as usize;
                let (a, b) = std::mem::take(&mut rest).split_at_mut(len);
                parts.push((bounds[t], bounds[t + 1], a));
                rest = b;
            }
            let offsets = &offsets;
            std::thread::scope(|scope| {
                for (lo, hi, part) in parts {
                    scope.spawn(move || {
                        let base = offsets[lo];
                        let mut fill: Vec<u32> =
                            offsets[lo..hi].iter().map(|&o| o - base).collect();
                        for q in 0..n {
                            for e in self.edges(q as u32) {
                                let d = self.dst[e] as usize;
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
        }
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
