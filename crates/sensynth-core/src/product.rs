//! The product game G = M ⋉ A_φ (the paper's Section II.A).
//!
//! States are pairs (s, h); q₀ = (s₀, δ(h₀, L(s₀))) for every initial s₀;
//! T((s, h), σ) = (s', δ(h, L(s'))) when δ_M(s, σ) = s'; F = {(s, h) | h ∈ F_φ}. Owner and
//! observation are those of s, so two states differing only in h are observation-equivalent.
//! A pair whose automaton state is a rejecting sink is kept (it is reachable) but not expanded:
//! no accepting state can follow, so it is marked doomed (lost for the system) and has no
//! moves; this truncates, for example, everything after a violation of `G !crash`.
//! Only the part reachable from the initial states is built; ids follow the
//! (arena state, automaton state) order and each row keeps the arena's action order.
//! Time O(|reachable edges| + |S|·|H|/64).

use crate::automaton::Dba;
use crate::error::{Error, Result};
use crate::game::implicit::{ProductView, RankWord};
use crate::game::{Arena, Game, Origin, Player, TurnGraph};
use crate::stateset::StateSet;
use std::sync::Arc;

/// The automaton letter L(s) of every arena state: bit i is the truth of `dba.aps[i]`.
pub fn letters(arena: &Arena, dba: &Dba) -> Result<Vec<u32>> {
    let idx: Vec<usize> = dba
        .aps
        .iter()
        .map(|a| arena.prop_index(a))
        .collect::<Result<_>>()?;
    Ok((0..arena.num_states() as u32)
        .map(|s| {
            idx.iter()
                .enumerate()
                .fold(0u32, |l, (i, &p)| l | ((arena.holds(s, p) as u32) << i))
        })
        .collect())
}

/// Bytes of a game with `n` states and `m` edges as built here (forward and reverse CSR,
/// owner, observation, provenance and sensing keys), used for the memory budget.
pub fn estimated_bytes(n: u64, m: u64) -> u64 {
    m * 12 + n * 29
}

/// Bytes of an implicit product with `n` states, `m` edges over `pairs` pairs (S × H): row
/// offsets, owner, observation, provenance and sensing keys per state, the automaton state
/// again as a byte, a ranked bitset over the pairs, and one block entry per 64 edges. The
/// arena's reverse index is counted with the arena.
pub fn estimated_bytes_implicit(n: u64, m: u64, pairs: u64) -> u64 {
    n * 22 + pairs / 4 + m / 16
}

/// How the product stores its edges.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum ProductMode {
    /// Explicit below [`IMPLICIT_MIN_EDGES`] edges, implicit from there on, and implicit
    /// below it too when the explicit product would not fit the memory budget (when the
    /// automaton has at most 256 states). Overridden by the environment variable
    /// `SENSYNTH_PRODUCT` = `explicit` | `implicit` | `auto` (for tests and benchmarks).
    Auto,
    /// The edge arrays and the reverse index stored (fastest per edge; 16 bytes per edge).
    Explicit,
    /// Edges computed from the arena and the automaton (see [`crate::game::implicit`]);
    /// falls back to explicit for an automaton of more than 256 states or arena states with
    /// more than 256 distinct letters.
    Implicit,
}

/// Products with fewer edges than this are explicit under [`ProductMode::Auto`] (if they fit
/// the memory budget). Measured side by side from 2M to 147M edges (docs/scale.md), product
/// plus solve takes 0.84–1.18× the explicit time on the implicit product, and half the
/// memory or less; below this the explicit product's memory is small (under 300 MB) and it
/// is 10–13% faster. 2²⁶ was tried and reverted (docs/scale.md).
pub const IMPLICIT_MIN_EDGES: u64 = 1 << 24;

impl ProductMode {
    /// The mode for a product of `num_edges` edges over an automaton of `nh` states;
    /// `fits` says whether the explicit product fits the memory budget.
    fn implicit(self, num_edges: u64, nh: usize, fits: bool) -> bool {
        let mode = match (self, std::env::var("SENSYNTH_PRODUCT").as_deref()) {
            (ProductMode::Auto, Ok("explicit")) => ProductMode::Explicit,
            (ProductMode::Auto, Ok("implicit")) => ProductMode::Implicit,
            (m, _) => m,
        };
        nh <= 256
            && match mode {
                ProductMode::Explicit => false,
                ProductMode::Implicit => true,
                ProductMode::Auto => num_edges >= IMPLICIT_MIN_EDGES || !fits,
            }
    }
}

/// `input.map(f)`, split over the available cores.
fn par_map<T: Send + Copy>(input: &[u32], fill: T, f: impl Fn(u32) -> T + Sync) -> Vec<T> {
    let threads = crate::parallel::threads();
    let mut out = vec![fill; input.len()];
    let size = input.len().div_ceil(threads).max(1 << 16);
    std::thread::scope(|scope| {
        for (i, o) in input.chunks(size).zip(out.chunks_mut(size)) {
            let f = &f;
            scope.spawn(move || {
                for (x, y) in i.iter().zip(o.iter_mut()) {
                    *y = f(*x);
                }
            });
        }
    });
    out
}

/// δ(h, L(s')) for the automaton state h and the arena state s' entered: from a table over
/// the letter classes of the arena (one byte per arena state, so the random reads of a pass
/// over the product's edges touch a quarter of the memory of the letters), or from the
/// letters past 256 classes.
enum Step<'a> {
    Classes {
        class: &'a [u8],
        num_classes: usize,
        fwd: Vec<u32>,
    },
    Letters {
        dba: &'a Dba,
        letter: &'a [u32],
    },
}

impl<'a> Step<'a> {
    fn new(dba: &'a Dba, letter: &'a [u32], classes: Option<&'a (Vec<u8>, Vec<u32>)>) -> Self {
        match classes {
            Some((class, reps)) => {
                let nc = reps.len();
                let mut fwd = vec![0u32; dba.num_states() * nc];
                for h in 0..dba.num_states() {
                    for (c, &l) in reps.iter().enumerate() {
                        fwd[h * nc + c] = dba.step(h as u32, l);
                    }
                }
                Step::Classes {
                    class,
                    num_classes: nc,
                    fwd,
                }
            }
            None => Step::Letters { dba, letter },
        }
    }

    #[inline]
    fn next(&self, h: u32, s2: u32) -> u32 {
        match self {
            Step::Classes {
                class,
                num_classes,
                fwd,
            } => fwd[h as usize * num_classes + class[s2 as usize] as usize],
            Step::Letters { dba, letter } => dba.step(h, letter[s2 as usize]),
        }
    }
}

/// The union of sorted, pairwise disjoint lists, sorted (pairwise merges).
fn merge_sorted(mut lists: Vec<Vec<u64>>) -> Vec<u64> {
    while lists.len() > 1 {
        let b = lists.pop().unwrap_or_default();
        let a = lists.pop().unwrap_or_default();
        let mut out = Vec::with_capacity(a.len() + b.len());
        let (mut i, mut j) = (0, 0);
        while i < a.len() && j < b.len() {
            if a[i] < b[j] {
                out.push(a[i]);
                i += 1;
            } else {
                out.push(b[j]);
                j += 1;
            }
        }
        out.extend_from_slice(&a[i..]);
        out.extend_from_slice(&b[j..]);
        lists.push(out);
    }
    lists.pop().unwrap_or_default()
}

/// Pass 1: the pairs reachable from `initial`, as a bitset, with their number and the
/// number of product edges. Level-synchronous breadth-first search, each level split over
/// the available cores; the bitset is updated with atomic `fetch_or`, so a pair is claimed
/// by one thread only and the result does not depend on the schedule. None when more than
/// `limit` pairs are reachable.
fn reachable_pairs(
    g: &TurnGraph,
    dba: &Dba,
    sink: &[bool],
    step: &Step<'_>,
    words: usize,
    initial: &[u64],
    limit: u64,
) -> Option<(Vec<u64>, u64, u64)> {
    use std::sync::atomic::{AtomicU64, Ordering};
    let nh = dba.num_states() as u64;
    let seen: Vec<AtomicU64> = (0..words).map(|_| AtomicU64::new(0)).collect();
    let claim = |p: u64| -> bool {
        let (w, b) = ((p >> 6) as usize, 1u64 << (p & 63));
        seen[w].load(Ordering::Relaxed) & b == 0 && seen[w].fetch_or(b, Ordering::Relaxed) & b == 0
    };
    let mut frontier: Vec<u64> = Vec::new();
    for &p in initial {
        if claim(p) {
            frontier.push(p);
        }
    }
    let mut count = frontier.len() as u64;
    let mut num_edges = 0u64;
    let threads = crate::parallel::threads();
    let expand = |chunk: &[u64]| -> (Vec<u64>, u64) {
        let mut next = Vec::new();
        let mut edges = 0u64;
        for &p in chunk {
            let (s, h) = ((p / nh) as u32, (p % nh) as u32);
            if sink[h as usize] {
                continue;
            }
            for e in g.graph.edges(s) {
                let s2 = g.graph.dst(e);
                let p2 = s2 as u64 * nh + step.next(h, s2) as u64;
                edges += 1;
                if claim(p2) {
                    next.push(p2);
                }
            }
        }
        crate::radix::sort_ids(&mut next, &mut Vec::new(), words as u64 * 64);
        (next, edges)
    };
    while !frontier.is_empty() {
        let parts: Vec<(Vec<u64>, u64)> = if threads == 1 || frontier.len() < 4096 {
            vec![expand(&frontier)]
        } else {
            let size = frontier.len().div_ceil(threads);
            std::thread::scope(|scope| {
                let handles: Vec<_> = frontier
                    .chunks(size)
                    .map(|c| scope.spawn(move || expand(c)))
                    .collect();
                handles
                    .into_iter()
                    .map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
                    .collect()
            })
        };
        num_edges += parts.iter().map(|p| p.1).sum::<u64>();
        // Each level in pair order (each thread sorts its claims, then the lists are merged):
        // the next level then reads the arena's rows and the bitset in increasing order,
        // about a third less time than in claim order.
        frontier = merge_sorted(parts.into_iter().map(|p| p.0).collect());
        count += frontier.len() as u64;
        if count > limit {
            return None;
        }
    }
    Some((
        seen.into_iter().map(AtomicU64::into_inner).collect(),
        count,
        num_edges,
    ))
}

/// Build the reachable product of `arena` and `dba`. `max_states` bounds the number of
/// product states and `max_bytes` the memory of the result ([`estimated_bytes`], or
/// [`estimated_bytes_implicit`] for an implicit product, which [`ProductMode::Auto`] picks
/// when the explicit one would not fit): past either, [`Error::BudgetExceeded`] or
/// [`Error::MemoryBudget`], and nothing is allocated for the game.
///
/// Four passes over the pair space S × H, in which pair (s, h) has index s·|H| + h:
/// (1) breadth-first reachability from the initial pairs into a bitset (|S|·|H| bits);
/// (2) ids by rank in pair order (a popcount prefix per 64-bit word), so product states are
/// numbered by arena state, then automaton state; (3) the row offsets (a row has its arena
/// state's degree); (4) the rows, in parallel over chunks of ids, reading the arena's CSR
/// sequentially. Nothing of size |S|·|H| words is allocated.
pub fn product(
    arena: &Arc<Arena>,
    dba: &Dba,
    max_states: Option<u64>,
    max_bytes: Option<u64>,
) -> Result<Game> {
    product_with(arena, dba, max_states, max_bytes, ProductMode::Auto)
}

/// [`product`] with its edges stored as `mode` says. Both representations give the same
/// game: the same states, ids, edges in the same order, F and doomed states.
pub fn product_with(
    arena: &Arc<Arena>,
    dba: &Dba,
    max_states: Option<u64>,
    max_bytes: Option<u64>,
    mode: ProductMode,
) -> Result<Game> {
    let mut phases = crate::timing::Phases::start("product");
    let letter = letters(arena, dba)?;
    let sink = dba.rejecting_sinks();
    let g = &arena.graph;
    let nh = dba.num_states();
    let limit = max_states
        .unwrap_or(u32::MAX as u64 - 1)
        .min(u32::MAX as u64 - 1);
    let num_pairs = g.num_states() * nh;
    let words = num_pairs.div_ceil(64);
    let over = || Error::BudgetExceeded {
        what: "number of product states".into(),
        limit,
    };
    let mut initial_pairs = Vec::with_capacity(g.initial.len());
    for &s0 in &g.initial {
        let h = dba.step(dba.initial, letter[s0 as usize]);
        initial_pairs.push(s0 as u64 * nh as u64 + h as u64);
    }
    let classes = crate::game::implicit::letter_classes(&letter);
    let step = Step::new(dba, &letter, classes.as_ref());
    let (seen, count, num_edges) =
        reachable_pairs(g, dba, &sink, &step, words, &initial_pairs, limit).ok_or_else(over)?;
    phases.done("reachable pairs");
    let fits = max_bytes.is_none_or(|limit| estimated_bytes(count, num_edges) <= limit);
    let implicit = classes.is_some() && mode.implicit(num_edges, nh, fits);
    if let Some(limit) = max_bytes {
        let need = if implicit {
            estimated_bytes_implicit(count, num_edges, num_pairs as u64)
        } else {
            estimated_bytes(count, num_edges)
        };
        if need > limit {
            return Err(Error::MemoryBudget {
                what: format!("the product game ({count} states, {num_edges} edges)"),
                need,
                limit,
            });
        }
    }
    if num_edges >= u32::MAX as u64 {
        return Err(Error::BudgetExceeded {
            what: "number of product edges".into(),
            limit: u32::MAX as u64 - 1,
        });
    }
    // Pass 2: rank of each word's first pair.
    let mut base = vec![0u32; words];
    let mut acc = 0u32;
    for (w, b) in seen.iter().zip(base.iter_mut()) {
        *b = acc;
        acc += w.count_ones();
    }
    let id_of = |p: u64| -> u32 {
        let (w, b) = ((p >> 6) as usize, p & 63);
        base[w] + (seen[w] & ((1u64 << b) - 1)).count_ones()
    };
    // Pass 3: ids in pair order, with their rows' offsets (a row has the arena state's degree).
    let n = count as usize;
    let (arena_state, dba_state, offsets) = ids_and_offsets(g, &seen, &base, n, nh, &sink);
    let off = offsets[n];
    let m = off as usize;
    phases.done("ids and row offsets");
    let arena_state = Arc::new(arena_state);
    let csr = if implicit {
        drop(step);
        let classes = classes.unwrap_or_default();
        let ranked: Vec<RankWord> = seen
            .iter()
            .zip(&base)
            .map(|(&bits, &base)| RankWord { bits, base })
            .collect();
        let small: Vec<u8> = dba_state.iter().map(|&h| h as u8).collect();
        let view = ProductView::new(
            arena.clone(),
            dba,
            classes,
            sink.clone(),
            ranked,
            arena_state.clone(),
            small,
            &offsets,
        );
        crate::game::Csr::implicit(offsets, Arc::new(view))
    } else {
        rows(
            g,
            dba,
            &step,
            &sink,
            &arena_state,
            &dba_state,
            offsets,
            m,
            &id_of,
        )
    };
    phases.done("rows");
    let mut initial: Vec<u32> = initial_pairs.iter().map(|&p| id_of(p)).collect();
    drop(base);
    drop(seen);
    let owner = par_map(&arena_state, Player::System, |s| g.owner[s as usize]);
    let obs = par_map(&arena_state, 0, |s| g.obs[s as usize]);
    let mut accepting = StateSet::new(arena_state.len());
    let mut doomed = StateSet::new(arena_state.len());
    for (q, &h) in dba_state.iter().enumerate() {
        if dba.is_accepting(h) {
            accepting.insert(q);
        }
        if sink[h as usize] {
            doomed.insert(q);
        }
    }
    initial.sort_unstable();
    initial.dedup();
    let num_random = if g.has_random() {
        owner.iter().filter(|&&p| p == Player::Random).count()
    } else {
        0
    };
    let graph = TurnGraph {
        owner,
        obs,
        initial,
        graph: csr,
        sys_actions: g.sys_actions.clone(),
        env_actions: g.env_actions.clone(),
        // A row keeps its arena row's order: the probabilities are the arena's
        // (`Game::probability`).
        prob: None,
        num_random,
    };
    phases.done("owners, observations, acceptance");
    let sensors = arena.sensors.lift(arena_state.clone());
    let rev = graph.graph.reverse();
    phases.done("sensors and reverse index");
    Ok(Game {
        graph: Arc::new(graph),
        rev: Arc::new(rev),
        accepting,
        origin: Some(Origin {
            arena: arena.clone(),
            arena_state,
            dba_state,
            num_dba_states: nh,
        }),
        sensors,
        doomed,
        predicates: Default::default(),
        state_names: None,
    })
}

/// Pass 3: the arena and automaton state of every id and the row offsets, in parallel over
/// ranges of words: each thread fills its own ids (their positions are the words' ranks) with
/// offsets relative to its first row, then adds the rows before its range.
fn ids_and_offsets(
    g: &TurnGraph,
    seen: &[u64],
    base: &[u32],
    n: usize,
    nh: usize,
    sink: &[bool],
) -> (Vec<u32>, Vec<u32>, Vec<u32>) {
    let mut arena_state = vec![0u32; n];
    let mut dba_state = vec![0u32; n];
    let mut offsets = vec![0u32; n + 1];
    let threads = if n < 1 << 16 {
        1
    } else {
        crate::parallel::threads()
    };
    let per = seen.len().div_ceil(threads).max(1);
    let ranges: Vec<(usize, usize)> = (0..threads)
        .map(|t| ((t * per).min(seen.len()), ((t + 1) * per).min(seen.len())))
        .collect();
    let first_id = |w: usize| if w < base.len() { base[w] as usize } else { n };
    let totals: Vec<u32> = std::thread::scope(|scope| {
        let (mut sr, mut dr, mut or) =
            (&mut arena_state[..], &mut dba_state[..], &mut offsets[1..]);
        let mut handles = Vec::with_capacity(threads);
        for &(a, b) in &ranges {
            let len = first_id(b) - first_id(a);
            let (s_mine, s_rest) = std::mem::take(&mut sr).split_at_mut(len);
            let (d_mine, d_rest) = std::mem::take(&mut dr).split_at_mut(len);
            let (o_mine, o_rest) = std::mem::take(&mut or).split_at_mut(len);
            (sr, dr, or) = (s_rest, d_rest, o_rest);
            handles.push(scope.spawn(move || {
                let (mut i, mut off) = (0usize, 0u32);
                for (w, &bits) in seen[a..b].iter().enumerate() {
                    let mut bits = bits;
                    while bits != 0 {
                        let p = ((a + w) as u64) * 64 + bits.trailing_zeros() as u64;
                        bits &= bits - 1;
                        let (s, h) = ((p / nh as u64) as u32, (p % nh as u64) as u32);
                        s_mine[i] = s;
                        d_mine[i] = h;
                        if !sink[h as usize] {
                            off += g.graph.degree(s) as u32;
                        }
                        o_mine[i] = off;
                        i += 1;
                    }
                }
                off
            }));
        }
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
            .collect()
    });
    // The rows before each range (the total fits: the edges were counted below u32::MAX).
    std::thread::scope(|scope| {
        let mut rest = &mut offsets[1..];
        let mut before = 0u32;
        for (t, &(a, b)) in ranges.iter().enumerate() {
            let len = first_id(b) - first_id(a);
            let (mine, r) = std::mem::take(&mut rest).split_at_mut(len);
            rest = r;
            if before > 0 {
                scope.spawn(move || mine.iter_mut().for_each(|o| *o += before));
            }
            before += totals[t];
        }
    });
    (arena_state, dba_state, offsets)
}

/// Pass 4 of an explicit product: the rows, in parallel over chunks of ids with about equal
/// numbers of edges, reading the arena's CSR sequentially.
#[allow(clippy::too_many_arguments)]
fn rows(
    g: &TurnGraph,
    dba: &Dba,
    step: &Step<'_>,
    sink: &[bool],
    arena_state: &[u32],
    dba_state: &[u32],
    offsets: Vec<u32>,
    m: usize,
    id_of: &(impl Fn(u64) -> u32 + Sync),
) -> crate::game::Csr {
    let n = arena_state.len();
    let nh = dba.num_states();
    let mut action = vec![0u32; m];
    let mut dst = vec![0u32; m];
    let threads = crate::parallel::threads();
    let threads = if m < 1 << 16 { 1 } else { threads };
    let mut bounds = vec![0usize];
    for t in 1..threads {
        let target = (m as u64 * t as u64 / threads as u64) as u32;
        bounds.push(offsets.partition_point(|&o| o < target).min(n));
    }
    bounds.push(n);
    std::thread::scope(|scope| {
        let (mut act_rest, mut dst_rest) = (&mut action[..], &mut dst[..]);
        for t in 0..threads {
            let (a, b) = (bounds[t], bounds[t + 1]);
            let len = (offsets[b] - offsets[a]) as usize;
            let (act_chunk, ar) = std::mem::take(&mut act_rest).split_at_mut(len);
            let (dst_chunk, dr) = std::mem::take(&mut dst_rest).split_at_mut(len);
            act_rest = ar;
            dst_rest = dr;
            let (arena_state, dba_state, id_of, sink) = (&arena_state, &dba_state, &id_of, &sink);
            scope.spawn(move || {
                let mut k = 0;
                for id in a..b {
                    let (s, h) = (arena_state[id], dba_state[id]);
                    if sink[h as usize] {
                        continue;
                    }
                    for e in g.graph.edges(s) {
                        let s2 = g.graph.dst(e);
                        let h2 = step.next(h, s2);
                        act_chunk[k] = g.graph.action(e);
                        dst_chunk[k] = id_of(s2 as u64 * nh as u64 + h2 as u64);
                        k += 1;
                    }
                }
            });
        }
    });
    crate::game::Csr::from_parts(offsets, action, dst)
}

#[cfg(test)]
mod tests {
    //! The implicit product against the explicit one on seeded random arenas and automata:
    //! the same edges, predecessor lists, serialized form and solution (Win₁, ranks, WS,
    //! allow), each solution checked by the independent verifier.
    use super::*;
    use crate::game::Sensors;
    use crate::solve::{solve_buchi, Solution};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_arena(rng: &mut ChaCha8Rng, n: usize, props: usize) -> Arc<Arena> {
        let owner = crate::testing::random_owners(rng, n);
        let (src, act, dst) = crate::testing::random_edges(rng, n, 4, 0.6);
        let obs = owner.iter().map(|&p| p as u32).collect();
        let initial: Vec<u32> = (0..rng.random_range(1..4))
            .map(|_| rng.random_range(0..n as u32))
            .collect();
        let names = |p: &str| (0..4).map(|i| format!("{p}{i}")).collect();
        let tg = TurnGraph::new(
            owner,
            obs,
            &initial,
            &src,
            &act,
            &dst,
            names("a"),
            names("e"),
        )
        .unwrap();
        let masks = (0..props)
            .map(|i| {
                let m: Vec<bool> = (0..n).map(|_| rng.random_bool(0.4)).collect();
                (format!("p{i}"), StateSet::from_bools(&m))
            })
            .collect();
        Arc::new(Arena::new(tg, masks, Sensors::none(n)).unwrap())
    }

    /// A random complete DBA over `props` propositions, with a rejecting sink sometimes.
    fn random_dba(rng: &mut ChaCha8Rng, props: usize) -> Dba {
        let h = rng.random_range(1..6usize);
        let sink = rng.random_bool(0.5);
        let nh = h + sink as usize;
        let mut delta = Vec::new();
        for q in 0..nh {
            for _ in 0..1usize << props {
                delta.push(if sink && q == h {
                    h as u32
                } else {
                    rng.random_range(0..nh as u32)
                });
            }
        }
        let accepting = (0..nh).map(|q| q < h && rng.random_bool(0.5)).collect();
        Dba::new(
            (0..props).map(|i| format!("p{i}")).collect(),
            0,
            accepting,
            delta,
        )
        .unwrap()
    }

    #[test]
    fn implicit_product_is_the_explicit_product() {
        let mut rng = ChaCha8Rng::seed_from_u64(13);
        for round in 0..300 {
            let n = 1 + round % 60 + (round / 100) * 400;
            let props = rng.random_range(0..4);
            let arena = random_arena(&mut rng, n, props);
            let dba = random_dba(&mut rng, props);
            let ex = product_with(&arena, &dba, None, None, ProductMode::Explicit).unwrap();
            let im = product_with(&arena, &dba, None, None, ProductMode::Implicit).unwrap();
            assert!(!ex.graph.graph.is_implicit() && im.graph.graph.is_implicit());
            let (ge, gi) = (&ex.graph.graph, &im.graph.graph);
            assert_eq!(ex.num_states(), im.num_states());
            assert_eq!(ge.offsets(), gi.offsets());
            for q in 0..ex.num_states() as u32 {
                let a: Vec<_> = ge.out(q).collect();
                let b: Vec<_> = gi.out(q).collect();
                assert_eq!(a, b, "round {round}: row {q}");
                for &(e, act, d) in &b {
                    assert_eq!((gi.action(e), gi.dst(e)), (act, d));
                    assert_eq!(gi.successor(q, act), Some(d));
                }
                assert_eq!(gi.successor(q, 99), None);
                assert_eq!(ex.rev.preds_of(q), im.rev.preds_of(q), "round {round}: {q}");
            }
            // Edges by id in a random order too (the implicit graph remembers the last row).
            for _ in 0..gi.num_edges().min(200) {
                let e = rng.random_range(0..gi.num_edges());
                assert_eq!((ge.action(e), ge.dst(e)), (gi.action(e), gi.dst(e)));
            }
            assert_eq!(ge.actions(), gi.actions());
            assert_eq!(ge.targets(), gi.targets());
            assert_eq!(ex.fingerprint(), im.fingerprint());
            assert_eq!(ex.accepting, im.accepting);
            assert_eq!(ex.doomed, im.doomed);
            assert_eq!(ex.graph.initial, im.graph.initial);
            let (se, si) = (solve_buchi(&Arc::new(ex)), solve_buchi(&Arc::new(im)));
            assert_eq!(se.win, si.win, "round {round}");
            assert_eq!(se.allowed, si.allowed);
            assert_eq!(se.num_layers, si.num_layers);
            for q in 0..se.num_states() as u32 {
                assert_eq!(se.rank(q), si.rank(q));
                assert_eq!(se.strategy(q), si.strategy(q));
            }
            crate::certificate::check_solution(&si).unwrap();
            if round % 50 == 0 {
                let back = Solution::from_bytes(&si.to_bytes()).unwrap();
                assert!(!back.game().graph.graph.is_implicit());
                assert_eq!(back.game().fingerprint(), si.game().fingerprint());
                assert_eq!(back.win, si.win);
            }
        }
    }

    /// The product by a naive breadth-first search over pairs (a hash map of the pairs seen,
    /// ids in pair order), against the product's states, rows, F and doomed states; the
    /// larger arenas give products past the size at which every pass runs in parallel.
    #[test]
    fn products_are_the_naive_product() {
        let mut rng = ChaCha8Rng::seed_from_u64(71);
        let mut large = 0;
        for round in 0..12 {
            let n = if round < 8 { 1 + round * 37 } else { 40_000 };
            let props = rng.random_range(0..4);
            let arena = random_arena(&mut rng, n, props);
            let dba = random_dba(&mut rng, props);
            let g = &arena.graph;
            let letter = letters(&arena, &dba).unwrap();
            let sink = dba.rejecting_sinks();
            let nh = dba.num_states() as u64;
            let mut seen = std::collections::HashSet::new();
            let mut queue: std::collections::VecDeque<u64> = g
                .initial
                .iter()
                .map(|&s| s as u64 * nh + dba.step(dba.initial, letter[s as usize]) as u64)
                .collect();
            seen.extend(queue.iter().copied());
            while let Some(p) = queue.pop_front() {
                let (s, h) = ((p / nh) as u32, (p % nh) as u32);
                if sink[h as usize] {
                    continue;
                }
                for e in g.graph.edges(s) {
                    let s2 = g.graph.dst(e);
                    let p2 = s2 as u64 * nh + dba.step(h, letter[s2 as usize]) as u64;
                    if seen.insert(p2) {
                        queue.push_back(p2);
                    }
                }
            }
            let mut pairs: Vec<u64> = seen.into_iter().collect();
            pairs.sort_unstable();
            large += (pairs.len() >= 1 << 16) as usize;
            let id: std::collections::HashMap<u64, u32> = pairs
                .iter()
                .enumerate()
                .map(|(i, &p)| (p, i as u32))
                .collect();
            for mode in [ProductMode::Explicit, ProductMode::Implicit] {
                let game = product_with(&arena, &dba, None, None, mode).unwrap();
                assert_eq!(game.num_states(), pairs.len(), "round {round}");
                let origin = game.origin.as_ref().unwrap();
                for (q, &p) in pairs.iter().enumerate() {
                    let (s, h) = ((p / nh) as u32, (p % nh) as u32);
                    assert_eq!((origin.arena_state[q], origin.dba_state[q]), (s, h));
                    assert_eq!(game.accepting.contains(q), dba.is_accepting(h));
                    assert_eq!(game.doomed.contains(q), sink[h as usize]);
                    let want: Vec<(u32, u32)> = if sink[h as usize] {
                        Vec::new()
                    } else {
                        g.graph
                            .edges(s)
                            .map(|e| {
                                let s2 = g.graph.dst(e);
                                let h2 = dba.step(h, letter[s2 as usize]) as u64;
                                (g.graph.action(e), id[&(s2 as u64 * nh + h2)])
                            })
                            .collect()
                    };
                    let got: Vec<(u32, u32)> = game
                        .graph
                        .graph
                        .out(q as u32)
                        .map(|(_, a, d)| (a, d))
                        .collect();
                    assert_eq!(got, want, "round {round}, {mode:?}: row {q}");
                }
            }
        }
        assert!(
            large >= 2,
            "{large} products large enough for the parallel passes"
        );
    }

    #[test]
    fn merged_lists_are_sorted() {
        let mut rng = ChaCha8Rng::seed_from_u64(37);
        for k in 0..6 {
            let mut all: Vec<u64> = (0..rng.random_range(0..2000))
                .map(|_| rng.random())
                .collect();
            all.sort_unstable();
            all.dedup();
            let mut lists = vec![Vec::new(); k.max(1)];
            for &x in &all {
                lists[rng.random_range(0..k.max(1))].push(x);
            }
            assert_eq!(merge_sorted(lists), all);
        }
        assert_eq!(merge_sorted(vec![]), Vec::<u64>::new());
    }

    #[test]
    fn auto_mode_goes_implicit_when_the_explicit_product_would_not_fit() {
        let mut rng = ChaCha8Rng::seed_from_u64(29);
        let arena = random_arena(&mut rng, 2000, 2);
        let dba = random_dba(&mut rng, 2);
        let ex = product_with(&arena, &dba, None, None, ProductMode::Explicit).unwrap();
        let (n, m) = (ex.num_states() as u64, ex.graph.graph.num_edges() as u64);
        let pairs = (arena.num_states() * dba.num_states()) as u64;
        let (stored, implicit) = (estimated_bytes(n, m), estimated_bytes_implicit(n, m, pairs));
        assert!(implicit < stored);
        let small = Some(stored - 1);
        let auto = product(&arena, &dba, None, small).unwrap();
        assert!(auto.graph.graph.is_implicit());
        assert_eq!(auto.fingerprint(), ex.fingerprint());
        assert!(!product(&arena, &dba, None, Some(stored))
            .unwrap()
            .graph
            .graph
            .is_implicit());
        let err = product_with(&arena, &dba, None, small, ProductMode::Explicit).unwrap_err();
        assert!(matches!(err, Error::MemoryBudget { .. }), "{err}");
        let err = product(&arena, &dba, None, Some(implicit - 1)).unwrap_err();
        assert!(matches!(err, Error::MemoryBudget { .. }), "{err}");
    }

    #[test]
    fn shrinking_attractors_keep_their_counters() {
        // A sequence of attractors, each inside the previous domain minus the previous
        // attractor, from the whole game: the kept counters must give what fresh attractors
        // (counting every successor inside the domain first) give, for both players, both
        // representations, one thread or several.
        use crate::solve::attractor::{attract_with, Shrinking, Workspace};
        let mut rng = ChaCha8Rng::seed_from_u64(19);
        for round in 0..60 {
            let n = if round % 10 == 9 {
                3000
            } else {
                1 + round % 50
            };
            let props = rng.random_range(0..3);
            let arena = random_arena(&mut rng, n, props);
            let dba = random_dba(&mut rng, props);
            let mode = if round % 2 == 0 {
                ProductMode::Explicit
            } else {
                ProductMode::Implicit
            };
            let g = product_with(&arena, &dba, None, None, mode).unwrap();
            let n = g.num_states();
            let player = if round % 4 < 2 {
                Player::Environment
            } else {
                Player::System
            };
            let (threads, frontier) = if round % 3 == 0 {
                (2, 1)
            } else {
                (1, usize::MAX)
            };
            let mut kept = Shrinking::new(player);
            let mut d = StateSet::full(n);
            for step in 0..4 {
                let p = [0.02, 0.1, 0.3][rng.random_range(0..3)];
                let mut t = StateSet::new(n);
                for q in d.iter() {
                    if rng.random_bool(p) {
                        t.insert(q as usize);
                    }
                }
                let (mut ws, mut fresh, mut fl) = (Workspace::default(), StateSet::new(0), vec![]);
                let k1 = attract_with(
                    &g,
                    player,
                    &t,
                    &d,
                    &mut ws,
                    &mut fresh,
                    Some(&mut fl),
                    false,
                    1,
                    usize::MAX,
                );
                let (mut set, mut layer) = (StateSet::new(0), vec![]);
                let k2 =
                    kept.attract_with(&g, &t, &d, &mut set, Some(&mut layer), threads, frontier);
                assert_eq!(
                    (&fresh, &fl, k1),
                    (&set, &layer, k2),
                    "round {round} step {step}"
                );
                for q in set.iter() {
                    d.remove(q as usize);
                }
            }
        }
    }

    #[test]
    fn parallel_implicit_attractors_match_the_explicit_ones() {
        use crate::solve::attractor::{attract_with, Workspace};
        let mut rng = ChaCha8Rng::seed_from_u64(17);
        for _ in 0..20 {
            let arena = random_arena(&mut rng, 3000, 2);
            let dba = random_dba(&mut rng, 2);
            let ex = product_with(&arena, &dba, None, None, ProductMode::Explicit).unwrap();
            let im = product_with(&arena, &dba, None, None, ProductMode::Implicit).unwrap();
            let n = ex.num_states();
            let t =
                StateSet::from_bools(&(0..n).map(|_| rng.random_bool(0.05)).collect::<Vec<_>>());
            let d = StateSet::from_bools(&(0..n).map(|_| rng.random_bool(0.9)).collect::<Vec<_>>());
            for player in [Player::System, Player::Environment] {
                let run = |g: &Game, threads| {
                    let (mut ws, mut set, mut layer) =
                        (Workspace::default(), StateSet::new(0), vec![]);
                    attract_with(
                        g,
                        player,
                        &t,
                        &d,
                        &mut ws,
                        &mut set,
                        Some(&mut layer),
                        false,
                        threads,
                        1,
                    );
                    (set, layer)
                };
                assert_eq!(run(&ex, 1), run(&im, 4));
            }
        }
    }
}
