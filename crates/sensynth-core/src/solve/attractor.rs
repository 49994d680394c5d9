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

use crate::game::{Game, Player};
use crate::parallel::threads;
use crate::stateset::StateSet;
use std::sync::atomic::{AtomicU32, Ordering::Relaxed};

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

// Status words of `Workspace::count` besides the counters of opponent states. A counter
// that reaches 0 is being claimed; it becomes DONE right after.
const OUT: u32 = u32::MAX;
const PLAYER: u32 = u32::MAX - 1;
const DONE: u32 = u32::MAX - 2;
/// An opponent state whose counter is computed at its first visit (closed domains).
const UNSEEN: u32 = u32::MAX - 3;

/// Frontiers smaller than this are processed on one thread.
const PARALLEL_FRONTIER: usize = 1 << 14;

/// Reusable buffers of [`attract`].
#[derive(Default)]
pub struct Workspace {
    count: Vec<AtomicU32>,
    frontier: Vec<u32>,
    next: Vec<u32>,
    vacuous: Vec<u32>,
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

/// One predecessor visit on the single-threaded path: does `p` join now?
#[inline]
fn visit(word: &mut u32, fresh: impl FnOnce() -> u32) -> bool {
    if *word == UNSEEN {
        *word = fresh();
    }
    match *word {
        OUT | DONE | 0 => false,
        PLAYER => {
            *word = DONE;
            true
        }
        c => {
            *word = c - 1;
            if c == 1 {
                *word = DONE;
            }
            c == 1
        }
    }
}

/// One predecessor visit shared between threads: true for the one thread that claims `p`.
#[inline]
fn visit_shared(word: &AtomicU32, fresh: impl Fn() -> u32) -> bool {
    let mut v = word.load(Relaxed);
    loop {
        if v == UNSEEN {
            // First visit: install the counter (one thread wins; the others reread).
            let c = fresh();
            v = match word.compare_exchange(UNSEEN, c, Relaxed, Relaxed) {
                Ok(_) => c,
                Err(now) => now,
            };
            continue;
        }
        match v {
            OUT | DONE | 0 => return false,
            PLAYER => {
                return word
                    .compare_exchange(PLAYER, DONE, Relaxed, Relaxed)
                    .is_ok()
            }
            c => match word.compare_exchange_weak(c, c - 1, Relaxed, Relaxed) {
                Ok(_) => {
                    if c == 1 {
                        word.store(DONE, Relaxed);
                    }
                    return c == 1;
                }
                Err(now) => v = now,
            },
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
    mut layer: Option<&mut Vec<u32>>,
    counting: Counting,
    threads: usize,
    parallel_frontier: usize,
) -> u32 {
    let n = game.num_states();
    let g = &game.graph.graph;
    *set = StateSet::new(n);
    if ws.count.len() != n {
        ws.count = (0..n).map(|_| AtomicU32::new(0)).collect();
    }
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
        let handles: Vec<_> = ws
            .count
            .chunks_mut(chunk)
            .enumerate()
            .map(|(t, words)| {
                scope.spawn(move || {
                    let (mut targets, mut vacuous) = (Vec::new(), Vec::new());
                    let lo = t * chunk;
                    for (k, w) in words.iter_mut().enumerate() {
                        let q = (lo + k) as u32;
                        let w = w.get_mut();
                        if !domain.contains(q as usize) {
                            *w = OUT;
                        } else if target.contains(q as usize) {
                            *w = DONE;
                            targets.push(q);
                        } else if game.owner(q) == player {
                            *w = PLAYER;
                        } else {
                            *w = match counting {
                                Counting::Lazy if g.degree(q) > 0 => UNSEEN,
                                Counting::Lazy => 0,
                                Counting::Degree => g.degree(q) as u32,
                                Counting::Eager => successors_in(game, domain, q),
                                // A counter of the previous call (at least 1) or UNSEEN.
                                Counting::Kept => *w,
                            };
                            if *w == 0 {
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
                *ws.count[q as usize].get_mut() = DONE;
                ws.next.push(q);
            }
        }
        if threads > 1 && ws.frontier.len() >= parallel_frontier.max(1) {
            let size = ws.frontier.len().div_ceil(threads);
            let count = &ws.count;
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
            let (count, next) = (&mut ws.count, &mut ws.next);
            for &q in &ws.frontier {
                game.rev.for_each_pred(q, |p| {
                    if visit(count[p as usize].get_mut(), || {
                        successors_in(game, domain, p)
                    }) {
                        next.push(p);
                    }
                });
            }
        }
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
