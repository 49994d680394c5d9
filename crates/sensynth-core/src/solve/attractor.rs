//! Attractors in linear time, with canonical breadth-first layers.
//!
//! Attr_P(T) inside a domain D: X₀ = T ∩ D and X_{i+1} = X_i ∪ {q ∈ D | q is P's and some
//! successor is in X_i, or q is the opponent's and every successor inside D is in X_i}. The
//! layer of q is the least i with q ∈ X_i. Edges leaving D are ignored, so an opponent state
//! whose every move leaves D (a dead end inside D) is attracted at layer 1: the opponent has no
//! move there. Implementation: predecessor lists and a counter of not-yet-attracted successors
//! per opponent state, processed frontier by frontier; O(|D| + |edges inside D|). One word
//! per state holds either that counter or the state's status (outside D, the player's,
//! attracted), so each predecessor costs one memory read. Large frontiers are split over the
//! cores: the words are atomic and a state is claimed by exactly one thread (compare and
//! swap), and since a state joins round i + 1 iff round i's frontier completes its condition,
//! the sets and layers do not depend on the schedule. A [`Workspace`] keeps the buffers
//! between calls, so repeated attractors (the Büchi iteration) allocate nothing per call.
//!
//! A random state counts as P's, for either P: it joins when some successor is in X_i (it
//! moves there with positive probability), which makes every attractor a positive attractor
//! of a 2½-player game and changes nothing on a game without random states.

use crate::game::{Game, Player};
use crate::parallel::threads;
use crate::stateset::StateSet;
use std::sync::atomic::{AtomicU32, AtomicU8, Ordering::Relaxed};

/// An attractor and the round in which each of its states joined (`u32::MAX` outside).
#[derive(Clone, Debug)]
pub struct Attractor {
    /// The attracted states.
    pub set: StateSet,
    /// Layer of each state.
    pub layer: Vec<u32>,
    /// Number of layers (the largest layer plus one; 0 if empty).
    pub num_layers: u32,
}

/// A word of [`Workspace`]: the counter of an opponent state, or one of four status values at
/// the top of the type's range (outside the domain, the player's, attracted, not yet
/// counted). A counter that reaches 0 is being claimed; it becomes DONE right after. The
/// words are bytes when every degree is below the status values, `u32` otherwise: the
/// attractor's cost is mostly cache misses on these words, and bytes put four times as many
/// in the cache (the 22M words of the 64×64 case fit in 32 MiB of L3).
trait Word: Send + Sync {
    /// Outside the domain.
    const OUT: u32;
    /// The player's state, not attracted yet.
    const PLAYER: u32 = Self::OUT - 1;
    /// Attracted.
    const DONE: u32 = Self::OUT - 2;
    /// An opponent state whose counter is computed at its first visit (closed domains).
    const UNSEEN: u32 = Self::OUT - 3;
    /// log₂ of the states per block of [`blocked_round`]: a block's words take 256 KiB.
    const BLOCK_BITS: u32;
    fn zero() -> Self;
    fn get(&mut self) -> u32;
    fn set(&mut self, v: u32);
    fn load(&self) -> u32;
    fn store(&self, v: u32);
    fn cas(&self, old: u32, new: u32) -> std::result::Result<u32, u32>;
}

impl Word for AtomicU32 {
    const OUT: u32 = u32::MAX;
    const BLOCK_BITS: u32 = 16;
    fn zero() -> Self {
        AtomicU32::new(0)
    }
    #[inline]
    fn get(&mut self) -> u32 {
        *self.get_mut()
    }
    #[inline]
    fn set(&mut self, v: u32) {
        *self.get_mut() = v
    }
    #[inline]
    fn load(&self) -> u32 {
        AtomicU32::load(self, Relaxed)
    }
    #[inline]
    fn store(&self, v: u32) {
        AtomicU32::store(self, v, Relaxed)
    }
    #[inline]
    fn cas(&self, old: u32, new: u32) -> std::result::Result<u32, u32> {
        self.compare_exchange(old, new, Relaxed, Relaxed)
    }
}

impl Word for AtomicU8 {
    const OUT: u32 = u8::MAX as u32;
    const BLOCK_BITS: u32 = 18;
    fn zero() -> Self {
        AtomicU8::new(0)
    }
    #[inline]
    fn get(&mut self) -> u32 {
        *self.get_mut() as u32
    }
    #[inline]
    fn set(&mut self, v: u32) {
        *self.get_mut() = v as u8
    }
    #[inline]
    fn load(&self) -> u32 {
        AtomicU8::load(self, Relaxed) as u32
    }
    #[inline]
    fn store(&self, v: u32) {
        AtomicU8::store(self, v as u8, Relaxed)
    }
    #[inline]
    fn cas(&self, old: u32, new: u32) -> std::result::Result<u32, u32> {
        self.compare_exchange(old as u8, new as u8, Relaxed, Relaxed)
            .map(u32::from)
            .map_err(u32::from)
    }
}

/// Frontiers smaller than this are processed on one thread.
const PARALLEL_FRONTIER: usize = 1 << 14;

/// Games with at least this many states visit large frontiers by blocks ([`blocked_round`]):
/// below, the words stay in the cache anyway.
const BLOCKED_STATES: usize = 1 << 18;

thread_local! {
    /// [`BLOCKED_STATES`], or what a test of this thread set.
    static BLOCKED_STATES_NOW: std::cell::Cell<usize> = const { std::cell::Cell::new(BLOCKED_STATES) };
}

/// Take the blocked path on games of at least `states` states on this thread (`None`: the
/// default); for tests, so that small games take every path.
pub fn set_blocked_states(states: Option<usize>) {
    BLOCKED_STATES_NOW.with(|b| b.set(states.unwrap_or(BLOCKED_STATES)));
}

/// Reusable buffers of [`attract`].
#[derive(Default)]
pub struct Workspace {
    /// The words, as `u32` or as bytes (one of the two is empty).
    count: Vec<AtomicU32>,
    small: Vec<AtomicU8>,
    frontier: Vec<u32>,
    next: Vec<u32>,
    vacuous: Vec<u32>,
    scratch: Vec<u32>,
}

/// Successors of `p` inside the domain: the counter of an opponent state.
#[inline]
fn successors_in(game: &Game, domain: &StateSet, p: u32) -> u32 {
    game.graph
        .graph
        .out(p)
        .filter(|&(_, _, d)| domain.contains(d as usize))
        .count() as u32
}

/// A visit's effect on a word `v` (a fresh counter already computed): the word after, and
/// whether the visit claims the state. The player's state and a counter at 1 are claimed, a
/// counter above 1 counts down, the rest (outside, attracted, a counter at 0) stays. Computed
/// without a branch on the status, which is random on a random game (the branches were
/// mispredicted about once per visit).
#[inline]
fn visited<W: Word>(v: u32) -> (u32, bool) {
    let claims = (v == W::PLAYER) | (v == 1);
    let counts = (v >= 2) & (v < W::UNSEEN);
    (if claims { W::DONE } else { v - counts as u32 }, claims)
}

/// One predecessor visit on the single-threaded path: does `p` join now?
#[inline]
fn visit<W: Word>(word: &mut W, fresh: impl FnOnce() -> u32) -> bool {
    let mut v = word.get();
    if v == W::UNSEEN {
        v = fresh();
    }
    let (after, claims) = visited::<W>(v);
    word.set(after);
    claims
}

/// [`visit`] through a shared reference, by the only thread touching the word at the time
/// (see [`blocked_round`]): plain loads and stores.
#[inline]
fn visit_owned<W: Word>(word: &W, fresh: impl FnOnce() -> u32) -> bool {
    let mut v = word.load();
    if v == W::UNSEEN {
        v = fresh();
    }
    let (after, claims) = visited::<W>(v);
    word.store(after);
    claims
}

/// One round of a large frontier, blocked: the predecessors of the frontier are first
/// gathered into one list per block of 2^`W::BLOCK_BITS` consecutive states (each thread a
/// part of the frontier), then each thread visits the predecessors of its own blocks. The
/// words of a block stay in L2 while it is visited, where visiting the predecessors as they
/// come is one cache miss each (the predecessors of a random graph are scattered over all
/// the words); and since every word is visited by one thread only, no atomic operation is
/// needed. The states claimed are the same as with any other order (a state joins round
/// i + 1 iff round i's frontier completes its condition); the caller sorts them.
fn blocked_round<W: Word>(
    game: &Game,
    domain: &StateSet,
    count: &[W],
    frontier: &[u32],
    threads: usize,
    next: &mut Vec<u32>,
) {
    let n = game.num_states();
    let shift = W::BLOCK_BITS;
    let blocks = (n >> shift) + 1;
    let threads = threads.max(1);
    let size = frontier.len().div_ceil(threads).max(1);
    let gathered: Vec<Vec<Vec<u32>>> = std::thread::scope(|scope| {
        let handles: Vec<_> = frontier
            .chunks(size)
            .map(|part| {
                scope.spawn(move || {
                    let mut lists: Vec<Vec<u32>> = vec![Vec::new(); blocks];
                    for &q in part {
                        game.rev
                            .for_each_pred(q, |p| lists[(p >> shift) as usize].push(p));
                    }
                    lists
                })
            })
            .collect();
        handles.into_iter().map(join).collect()
    });
    // Blocks split into contiguous runs with about equal numbers of visits.
    let sizes: Vec<usize> = (0..blocks)
        .map(|b| gathered.iter().map(|l| l[b].len()).sum())
        .collect();
    let total: usize = sizes.iter().sum();
    let mut cuts = vec![0usize];
    let mut acc = 0usize;
    for (b, &k) in sizes.iter().enumerate() {
        acc += k;
        if cuts.len() < threads && acc * threads >= total * cuts.len() {
            cuts.push(b + 1);
        }
    }
    cuts.push(blocks);
    cuts.dedup();
    let claimed: Vec<Vec<u32>> = std::thread::scope(|scope| {
        let handles: Vec<_> = cuts
            .windows(2)
            .map(|w| {
                let (b0, b1) = (w[0], w[1]);
                let gathered = &gathered;
                let cap: usize = sizes[b0..b1].iter().sum();
                scope.spawn(move || {
                    // Written at every visit and kept where it claims (no branch on the
                    // outcome, which is random on a random game).
                    let mut mine = vec![0u32; cap];
                    let mut k = 0;
                    for b in b0..b1 {
                        for lists in gathered {
                            for &p in &lists[b] {
                                let claims = visit_owned(&count[p as usize], || {
                                    successors_in(game, domain, p)
                                });
                                mine[k] = p;
                                k += claims as usize;
                            }
                        }
                    }
                    mine.truncate(k);
                    mine
                })
            })
            .collect();
        handles.into_iter().map(join).collect()
    });
    for mine in claimed {
        next.extend(mine);
    }
}

/// A thread's result, its panic resumed.
fn join<T>(h: std::thread::ScopedJoinHandle<'_, T>) -> T {
    h.join().unwrap_or_else(|e| std::panic::resume_unwind(e))
}

/// One predecessor visit shared between threads: true for the one thread that claims `p`.
#[inline]
fn visit_shared<W: Word>(word: &W, fresh: impl Fn() -> u32) -> bool {
    let mut v = word.load();
    loop {
        if v == W::UNSEEN {
            // First visit: install the counter (one thread wins; the others reread).
            let c = fresh();
            v = match word.cas(W::UNSEEN, c) {
                Ok(_) => c,
                Err(now) => now,
            };
            continue;
        }
        if v == W::OUT || v == W::DONE || v == 0 {
            return false;
        }
        if v == W::PLAYER {
            return word.cas(W::PLAYER, W::DONE).is_ok();
        }
        match word.cas(v, v - 1) {
            Ok(_) => {
                if v == 1 {
                    word.store(W::DONE);
                }
                return v == 1;
            }
            Err(now) => v = now,
        }
    }
}

/// Attr_`player`(`target`) inside `domain`, written into `set` (cleared first) and, if given,
/// `layer`; returns the number of layers.
pub fn attract(
    game: &Game,
    player: Player,
    target: &StateSet,
    domain: &StateSet,
    ws: &mut Workspace,
    set: &mut StateSet,
    layer: Option<&mut Vec<u32>>,
) -> u32 {
    let (t, pf) = (threads(), PARALLEL_FRONTIER);
    attract_with(game, player, target, domain, ws, set, layer, false, t, pf)
}

/// [`attract`] for a *closed* domain: every opponent state of the domain that has a move has
/// one inside the domain (true of the Büchi iteration's domains). The opponent's counters are
/// then computed at their first visit, so a small attractor costs little more than its own
/// edges, and dead ends are found by degree.
pub fn attract_closed(
    game: &Game,
    player: Player,
    target: &StateSet,
    domain: &StateSet,
    ws: &mut Workspace,
    set: &mut StateSet,
    layer: Option<&mut Vec<u32>>,
) -> u32 {
    let (t, pf) = (threads(), PARALLEL_FRONTIER);
    attract_with(game, player, target, domain, ws, set, layer, true, t, pf)
}

/// [`attract`] for a domain that is a *trap* for the opponent: every move of every opponent
/// state of the domain stays inside it (true of the Büchi iteration's domains Z for the
/// environment). An opponent state's counter is then its degree: no successor is read
/// before the state's first predecessor visit, which saves a pass over every edge.
pub fn attract_trap(
    game: &Game,
    player: Player,
    target: &StateSet,
    domain: &StateSet,
    ws: &mut Workspace,
    set: &mut StateSet,
    layer: Option<&mut Vec<u32>>,
) -> u32 {
    let (t, pf) = (threads(), PARALLEL_FRONTIER);
    attract_impl(
        game,
        player,
        target,
        domain,
        ws,
        set,
        layer,
        Counting::Degree,
        t,
        pf,
    )
}

/// How the opponent's counters are set (see [`attract`], [`attract_closed`], [`attract_trap`],
/// [`Shrinking`]).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Counting {
    /// Successors inside the domain, counted for every opponent state first.
    Eager,
    /// Successors inside the domain, counted at the first visit (closed domains).
    Lazy,
    /// The degree (domains that trap the opponent).
    Degree,
    /// The counters left in the workspace by the previous call (see [`Shrinking`]).
    Kept,
}

/// The attractors of one player inside a domain that only shrinks: each call's domain is the
/// previous call's domain minus the previous attractor, and every domain is closed (the
/// environment's attractors of the Büchi iteration, which remove Attr₂(Z \ Y) from Z).
///
/// The opponent's counters are kept between calls. After Attr(T) inside D, the counter of an
/// opponent state p of D \ Attr(T) has been decremented once per edge into Attr(T), so it
/// is |succ(p) ∩ (D \ Attr(T))|: the counter the next call needs. A counter is set once,
/// to the degree when the first domain is the whole game (every successor is inside), or at
/// its first visit otherwise; so over all the calls no state's successors are read at all
/// in the first case, and at most once in the second. That matters on implicit products,
/// where reading a row computes every target. Cost of a call: its attractor's edges plus one
/// pass over the states to set the status words.
pub struct Shrinking {
    player: Player,
    ws: Workspace,
    started: bool,
}

impl Shrinking {
    /// No call made yet; the attractors will be `player`'s.
    pub fn new(player: Player) -> Shrinking {
        Shrinking {
            player,
            ws: Workspace::default(),
            started: false,
        }
    }

    /// Attr(`target`) inside `domain` into `set` (cleared first) and, if given, `layer`;
    /// returns the number of layers. `domain` must be closed, and from the second call on be
    /// the previous domain minus the previous attractor (the counters are wrong otherwise).
    pub fn attract(
        &mut self,
        game: &Game,
        target: &StateSet,
        domain: &StateSet,
        set: &mut StateSet,
        layer: Option<&mut Vec<u32>>,
    ) -> u32 {
        self.attract_with(
            game,
            target,
            domain,
            set,
            layer,
            threads(),
            PARALLEL_FRONTIER,
        )
    }

    /// [`Shrinking::attract`] with an explicit number of threads and the smallest frontier
    /// worth splitting (for tests).
    #[allow(clippy::too_many_arguments)]
    pub fn attract_with(
        &mut self,
        game: &Game,
        target: &StateSet,
        domain: &StateSet,
        set: &mut StateSet,
        layer: Option<&mut Vec<u32>>,
        threads: usize,
        parallel_frontier: usize,
    ) -> u32 {
        let counting = if self.started {
            Counting::Kept
        } else if domain.count() == game.num_states() {
            Counting::Degree
        } else {
            Counting::Lazy
        };
        self.started = true;
        attract_impl(
            game,
            self.player,
            target,
            domain,
            &mut self.ws,
            set,
            layer,
            counting,
            threads,
            parallel_frontier,
        )
    }
}

/// [`attract`] with an explicit number of threads and the smallest frontier worth splitting
/// (the results are the same for every choice; exposed for tests). `closed` selects
/// [`attract_closed`]'s counting.
#[allow(clippy::too_many_arguments)]
pub fn attract_with(
    game: &Game,
    player: Player,
    target: &StateSet,
    domain: &StateSet,
    ws: &mut Workspace,
    set: &mut StateSet,
    layer: Option<&mut Vec<u32>>,
    closed: bool,
    threads: usize,
    parallel_frontier: usize,
) -> u32 {
    let counting = if closed {
        Counting::Lazy
    } else {
        Counting::Eager
    };
    attract_impl(
        game,
        player,
        target,
        domain,
        ws,
        set,
        layer,
        counting,
        threads,
        parallel_frontier,
    )
}

/// [`attract_with`] with any [`Counting`].
#[allow(clippy::too_many_arguments)]
pub fn attract_impl(
    game: &Game,
    player: Player,
    target: &StateSet,
    domain: &StateSet,
    ws: &mut Workspace,
    set: &mut StateSet,
    layer: Option<&mut Vec<u32>>,
    counting: Counting,
    threads: usize,
    parallel_frontier: usize,
) -> u32 {
    let n = game.num_states();
    let g = &game.graph.graph;
    if ws.count.len().max(ws.small.len()) != n {
        let max_degree = (0..n as u32).map(|q| g.degree(q)).max().unwrap_or(0);
        ws.count = Vec::new();
        ws.small = Vec::new();
        if max_degree < AtomicU8::UNSEEN as usize {
            ws.small = (0..n).map(|_| AtomicU8::zero()).collect();
        } else {
            ws.count = (0..n).map(|_| AtomicU32::zero()).collect();
        }
    }
    let args = Args {
        game,
        player,
        target,
        domain,
        counting,
        threads,
        parallel_frontier,
        blocked_states: BLOCKED_STATES_NOW.with(|b| b.get()),
    };
    if ws.small.is_empty() && n > 0 {
        let mut count = std::mem::take(&mut ws.count);
        let k = run(&args, &mut count, ws, set, layer);
        ws.count = count;
        k
    } else {
        let mut small = std::mem::take(&mut ws.small);
        let k = run(&args, &mut small, ws, set, layer);
        ws.small = small;
        k
    }
}

/// The arguments of [`attract_impl`] that [`run`] only reads.
struct Args<'a> {
    game: &'a Game,
    player: Player,
    target: &'a StateSet,
    domain: &'a StateSet,
    counting: Counting,
    threads: usize,
    parallel_frontier: usize,
    /// [`BLOCKED_STATES`] (0 in tests, to take the blocked path on small games).
    blocked_states: usize,
}

/// The body of [`attract_impl`] on words of type `W` (`ws`'s own words are not used).
fn run<W: Word>(
    args: &Args<'_>,
    count: &mut [W],
    ws: &mut Workspace,
    set: &mut StateSet,
    mut layer: Option<&mut Vec<u32>>,
) -> u32 {
    let Args {
        game,
        player,
        target,
        domain,
        counting,
        threads,
        parallel_frontier,
        blocked_states,
    } = *args;
    let n = game.num_states();
    let g = &game.graph.graph;
    *set = StateSet::new(n);
    if let Some(l) = layer.as_deref_mut() {
        l.clear();
        l.resize(n, u32::MAX);
    }
    ws.frontier.clear();
    ws.vacuous.clear();
    // Initial words, split over the cores by ranges of states (each thread writes its own
    // words and lists; the lists are concatenated in range order).
    let init_threads = if n < 1 << 16 { 1 } else { threads.max(1) };
    let chunk = n.div_ceil(init_threads).max(1);
    let parts: Vec<(Vec<u32>, Vec<u32>)> = std::thread::scope(|scope| {
        let handles: Vec<_> = count
            .chunks_mut(chunk)
            .enumerate()
            .map(|(t, words)| {
                scope.spawn(move || {
                    let (mut targets, mut vacuous) = (Vec::new(), Vec::new());
                    let lo = t * chunk;
                    for (k, w) in words.iter_mut().enumerate() {
                        let q = (lo + k) as u32;
                        if !domain.contains(q as usize) {
                            w.set(W::OUT);
                        } else if target.contains(q as usize) {
                            w.set(W::DONE);
                            targets.push(q);
                        } else if game.owner(q) == player || game.owner(q) == Player::Random {
                            // Nature joins on one successor: positive attractors.
                            w.set(W::PLAYER);
                        } else {
                            let c = match counting {
                                Counting::Lazy if g.degree(q) > 0 => W::UNSEEN,
                                Counting::Lazy => 0,
                                Counting::Degree => g.degree(q) as u32,
                                Counting::Eager => successors_in(game, domain, q),
                                // A counter of the previous call (at least 1) or UNSEEN.
                                Counting::Kept => w.get(),
                            };
                            w.set(c);
                            if c == 0 {
                                vacuous.push(q);
                            }
                        }
                    }
                    (targets, vacuous)
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
            .collect()
    });
    for (targets, vacuous) in parts {
        for q in targets {
            set.insert(q as usize);
            if let Some(l) = layer.as_deref_mut() {
                l[q as usize] = 0;
            }
            ws.frontier.push(q);
        }
        ws.vacuous.extend(vacuous);
    }
    let mut round = 0u32;
    let mut num_layers = if ws.frontier.is_empty() { 0 } else { 1 };
    while !ws.frontier.is_empty() || (round == 0 && !ws.vacuous.is_empty()) {
        ws.next.clear();
        if round == 0 {
            for &q in &ws.vacuous {
                count[q as usize].set(W::DONE);
                ws.next.push(q);
            }
        }
        // Not on products: their states are numbered breadth-first, so a frontier's
        // predecessors are already close together, and blocks were measured slower there
        // (win16 stored, win64 implicit); explicit games, random ones above all, gain.
        if n >= blocked_states
            && (game.origin.is_none() || blocked_states == 0)
            && ws.frontier.len() >= parallel_frontier.max(1)
        {
            blocked_round(game, domain, count, &ws.frontier, threads, &mut ws.next);
        } else if threads > 1 && ws.frontier.len() >= parallel_frontier.max(1) {
            let size = ws.frontier.len().div_ceil(threads);
            let count = &*count;
            let claimed: Vec<Vec<u32>> = std::thread::scope(|scope| {
                let handles: Vec<_> = ws
                    .frontier
                    .chunks(size)
                    .map(|part| {
                        scope.spawn(move || {
                            let mut mine = Vec::new();
                            for &q in part {
                                game.rev.for_each_pred(q, |p| {
                                    if visit_shared(&count[p as usize], || {
                                        successors_in(game, domain, p)
                                    }) {
                                        mine.push(p);
                                    }
                                });
                            }
                            mine
                        })
                    })
                    .collect();
                handles
                    .into_iter()
                    .map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
                    .collect()
            });
            for mine in claimed {
                ws.next.extend(mine);
            }
        } else {
            let next = &mut ws.next;
            for &q in &ws.frontier {
                game.rev.for_each_pred(q, |p| {
                    if visit(&mut count[p as usize], || successors_in(game, domain, p)) {
                        next.push(p);
                    }
                });
            }
        }
        // The next frontier in id order: the predecessor lists and per-state words it reads
        // are then visited in increasing order, which halves the cache misses of a round on
        // large games (the sets and layers do not depend on the order).
        crate::radix::sort_ids(&mut ws.next, &mut ws.scratch, n as u64);
        for &p in &ws.next {
            set.insert(p as usize);
            if let Some(l) = layer.as_deref_mut() {
                l[p as usize] = round + 1;
            }
        }
        round += 1;
        if !ws.next.is_empty() {
            num_layers = round + 1;
        }
        std::mem::swap(&mut ws.frontier, &mut ws.next);
    }
    num_layers
}

/// Attr_`player`(`target`) inside `domain`, as described in the module docs.
pub fn attractor(game: &Game, player: Player, target: &StateSet, domain: &StateSet) -> Attractor {
    let mut ws = Workspace::default();
    let mut set = StateSet::new(0);
    let mut layer = Vec::new();
    let num_layers = attract(
        game,
        player,
        target,
        domain,
        &mut ws,
        &mut set,
        Some(&mut layer),
    );
    Attractor {
        set,
        layer,
        num_layers,
    }
}

#[cfg(test)]
mod tests {
    //! Both word widths against a naive layer-by-layer attractor on seeded random games, some
    //! with states of degree 300 (which select the `u32` words).
    use super::*;
    use crate::game::{Sensors, TurnGraph};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_game(rng: &mut ChaCha8Rng, n: usize, hubs: bool) -> Game {
        let owner = crate::testing::random_owners(rng, n);
        let (mut src, mut act, mut dst) = (vec![], vec![], vec![]);
        for q in 0..n as u32 {
            let deg = if hubs && q % 7 == 0 { 300 } else { 4 };
            for a in 0..deg {
                if deg == 300 || rng.random_bool(0.5) {
                    src.push(q);
                    act.push(a);
                    dst.push(rng.random_range(0..n as u32));
                }
            }
        }
        let obs = owner.iter().map(|&p| p as u32).collect();
        let names = |p: &str| (0..300).map(|i| format!("{p}{i}")).collect();
        let tg =
            TurnGraph::new(owner, obs, &[0], &src, &act, &dst, names("a"), names("e")).unwrap();
        Game::new(tg, StateSet::new(n), Sensors::none(n)).unwrap()
    }

    /// X₀ = T ∩ D, X_{i+1} = X_i ∪ the states of D \ X_i that the definition adds.
    fn naive(g: &Game, player: Player, t: &StateSet, d: &StateSet) -> (StateSet, Vec<u32>, u32) {
        let n = g.num_states();
        let mut layer = vec![u32::MAX; n];
        let mut set = StateSet::new(n);
        for q in t.iter() {
            if d.contains(q as usize) {
                set.insert(q as usize);
                layer[q as usize] = 0;
            }
        }
        let mut i = 0;
        loop {
            let add: Vec<u32> = (0..n as u32)
                .filter(|&q| d.contains(q as usize) && !set.contains(q as usize))
                .filter(|&q| {
                    let mut inside = g
                        .graph
                        .graph
                        .out(q)
                        .map(|(_, _, s)| s)
                        .filter(|&s| d.contains(s as usize));
                    if g.owner(q) == player {
                        inside.any(|s| layer[s as usize] <= i)
                    } else {
                        inside.all(|s| layer[s as usize] <= i)
                    }
                })
                .collect();
            if add.is_empty() {
                break;
            }
            i += 1;
            for q in add {
                set.insert(q as usize);
                layer[q as usize] = i;
            }
        }
        let k = layer
            .iter()
            .filter(|&&l| l != u32::MAX)
            .max()
            .map_or(0, |&l| l + 1);
        (set, layer, k)
    }

    #[test]
    fn byte_and_word_counters_match_a_naive_attractor() {
        let mut rng = ChaCha8Rng::seed_from_u64(23);
        for round in 0..40 {
            let hubs = round % 2 == 1;
            let g = random_game(&mut rng, 1 + round * 10, hubs);
            let n = g.num_states();
            let bits = |p: f64, rng: &mut ChaCha8Rng| {
                StateSet::from_bools(&(0..n).map(|_| rng.random_bool(p)).collect::<Vec<_>>())
            };
            let t = bits(0.1, &mut rng);
            let d = if round % 3 == 0 {
                StateSet::full(n)
            } else {
                bits(0.8, &mut rng)
            };
            for player in [Player::System, Player::Environment] {
                let expect = naive(&g, player, &t, &d);
                for (threads, frontier, blocked) in [
                    (1, usize::MAX, false),
                    (2, 1, false),
                    (1, 1, true),
                    (2, 1, true),
                    (3, 4, true),
                ] {
                    set_blocked_states(blocked.then_some(0));
                    let mut ws = Workspace::default();
                    let (mut set, mut layer) = (StateSet::new(0), vec![]);
                    let k = attract_with(
                        &g,
                        player,
                        &t,
                        &d,
                        &mut ws,
                        &mut set,
                        Some(&mut layer),
                        false,
                        threads,
                        frontier,
                    );
                    assert_eq!(ws.small.is_empty(), hubs && n > 0);
                    set_blocked_states(None);
                    assert_eq!(
                        (&set, &layer, k),
                        (&expect.0, &expect.1, expect.2),
                        "{round} threads {threads} blocked {blocked}"
                    );
                }
            }
        }
    }
}
