//! Büchi games with complete information.
//!
//! Win₁ = νZ. Attr₁(F ∩ CPre₁(Z)) inside Z, computed by the classic iteration: Y = Attr₁ of the
//! accepting states of Z that can stay in Z; if Y = Z stop, else remove Attr₂(Z \ Y) from Z.
//! Each round is linear, at most |Q| rounds: O(|Q|·|E|) worst case, few rounds in practice.
//! Every domain of the iteration is closed (an environment state of Z has all its moves in Z,
//! a system state of Z some) and traps the environment, so the system's attractors count an
//! environment state's moves by its degree; Z only ever loses the environment's attractors,
//! so those keep their counters of system successors inside Z from one round to the next
//! ([`super::attractor::Shrinking`]): they start at the degree and no row is read.
//!
//! Then the rank layers: W₀ = F ∩ Win₁ and W_i the states that Attr₁(W₀) inside Win₁ adds in
//! its i-th breadth-first round (so ranks are canonical). A system state of W_i, i > 0, has a
//! move into W_{i-1}; an environment state of W_i has all its moves into lower layers; a
//! state of W₀ has a move (system) or all moves (environment) inside Win₁. WS picks, at each
//! system state of Win₁, the move to the successor of least rank in Win₁, the smallest action
//! id among ties; allow(q) holds the actions whose successor is in Win₁. A state with no
//! enabled move is lost by the player who must move there; a doomed state is lost for the
//! system whoever owns it (the iteration starts outside the environment's attractor to them).
//!
//! Random states (2½-player games): every attractor is a *positive* attractor, where a random
//! state joins as soon as one of its successors is in (it reaches it with positive
//! probability), for the system's attractors and the environment's alike. The same iteration
//! then computes the almost-sure winning region (Chatterjee, Jurdziński and Henzinger's
//! algorithm for 2½-player Büchi games): Y = Attr₁⁺(F ∩ Z) inside Z; from Z \ Y the
//! environment keeps the play out of F surely, so Attr₂⁺(Z \ Y), from which it gets there with
//! positive probability, is lost with positive probability and leaves Z; the fixed point Z is
//! closed under random moves too. Layers, WS and allow are defined as above, a random state
//! of W_i having *some* move into W_{i-1}: under WS, F is reached within m moves with
//! probability at least p_min^m from anywhere in Win₁, and no play leaves Win₁, so F is visited
//! infinitely often with probability 1 (docs/stochastic.md). Without random states nothing
//! changes: these are the classic attractors, the same sets, layers and strategy.

use super::attractor::{attract_trap, Shrinking, Workspace};
use crate::error::{Error, Result};
use crate::game::{Game, Player};
use crate::stateset::StateSet;
use std::num::NonZeroU32;
use std::sync::Arc;

/// What the solver computes (see [`Solution`], which holds it with its game).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Winning {
    /// Win₁, the system's winning region.
    pub win: StateSet,
    /// Rank + 1 of every state of Win₁ (the niche keeps the table at 4 bytes per state).
    rank: Vec<Option<NonZeroU32>>,
    /// WS action id + 1 of every system state of Win₁.
    strategy: Vec<Option<NonZeroU32>>,
    /// Edges whose target is in Win₁ (for system sources this is allow(q)).
    pub allowed: StateSet,
    /// Number of rank layers m + 1.
    pub num_layers: u32,
    /// Rounds of the outer fixed point.
    pub iterations: u32,
}

fn pack(v: Option<u32>) -> Option<NonZeroU32> {
    v.and_then(|x| NonZeroU32::new(x.wrapping_add(1)))
}

impl Winning {
    /// Is `q` in Win₁?
    #[inline]
    pub fn is_winning(&self, q: u32) -> bool {
        self.win.contains(q as usize)
    }

    /// Rank layer of `q`, `None` outside Win₁.
    #[inline]
    pub fn rank(&self, q: u32) -> Option<u32> {
        self.rank[q as usize].map(|r| r.get() - 1)
    }

    /// WS(q): the action id at a system state of Win₁, `None` elsewhere.
    #[inline]
    pub fn strategy(&self, q: u32) -> Option<u32> {
        self.strategy[q as usize].map(|a| a.get() - 1)
    }

    /// Number of states.
    pub fn num_states(&self) -> usize {
        self.rank.len()
    }
}

/// The complete-information solution of a Büchi game, holding the game it belongs to.
/// Dereferences to its [`Winning`] (win, ranks, WS, allow).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Solution {
    game: Arc<Game>,
    data: Arc<Winning>,
}

impl std::ops::Deref for Solution {
    type Target = Winning;
    fn deref(&self) -> &Winning {
        &self.data
    }
}

impl Solution {
    /// The game solved.
    pub fn game(&self) -> &Arc<Game> {
        &self.game
    }

    /// Does every initial state lie in Win₁?
    pub fn initial_winning(&self) -> bool {
        self.game.graph.initial.iter().all(|&q| self.is_winning(q))
    }

    /// The solution seen from `game`, which must be this solution's game or one derived from
    /// it by [`Game::with_sensors`] (the same play, other sensors); anything else is
    /// [`Error::WrongGame`]. Nothing is copied.
    pub fn for_game(&self, game: &Arc<Game>, context: &str) -> Result<Solution> {
        if Arc::ptr_eq(&self.game, game) || self.game.same_play(game) {
            Ok(Solution {
                game: game.clone(),
                data: self.data.clone(),
            })
        } else {
            Err(Error::WrongGame {
                context: context.into(),
                what: "solution".into(),
            })
        }
    }
}

#[cfg(test)]
impl Solution {
    /// A solution with altered data, to test the certificate check.
    pub(crate) fn with_winning(&self, data: Winning) -> Solution {
        Solution {
            game: self.game.clone(),
            data: Arc::new(data),
        }
    }
}

impl Solution {
    /// The solution with its game as bytes (to ship a solved game to another process, e.g.
    /// through a cluster's object store); [`Solution::from_bytes`] restores both.
    pub fn to_bytes(&self) -> Vec<u8> {
        serde_json::to_vec(self).unwrap_or_default()
    }

    /// A solution (and its game) from [`Solution::to_bytes`].
    pub fn from_bytes(bytes: &[u8]) -> Result<Solution> {
        serde_json::from_slice(bytes).map_err(|e| Error::Format {
            what: "serialized solution".into(),
            msg: e.to_string(),
        })
    }
}

/// Solve the Büchi game `game` for the system (see the module docs).
pub fn solve_buchi(game: &Arc<Game>) -> Solution {
    Solution {
        game: game.clone(),
        data: Arc::new(winning(game)),
    }
}

/// The solution's data (Win₁, ranks, WS, allow) of `game`, without the handle.
pub fn winning(game: &Game) -> Winning {
    let n = game.num_states();
    let g = &game.graph.graph;
    let mut phases = crate::timing::Phases::start("solve");
    let mut z = StateSet::full(n);
    let mut ws = Workspace::default();
    // Z only loses the environment's attractors, so their counters carry over (see
    // `Shrinking`): no system state's successors are counted twice, or at all.
    let mut env = Shrinking::new(Player::Environment);
    if !game.doomed.is_empty() {
        // Doomed states are lost whoever owns them: start from the complement of the
        // environment's attractor to them.
        let mut a = StateSet::new(n);
        env.attract(game, &game.doomed, &z, &mut a, None);
        for q in a.iter() {
            z.remove(q as usize);
        }
    }
    let mut zc = z.count();
    let mut iterations = 0;
    let mut y = StateSet::new(n);
    let mut a = StateSet::new(n);
    let mut rank = Vec::new();
    let mut num_layers;
    loop {
        iterations += 1;
        // T = F ∩ CPre₁(Z) ∩ Z. Z is closed (see the module docs), so a system state of Z has
        // a move into Z unless it has none at all (only before the first environment
        // attractor, when Z is every state), and an environment state has all its moves in
        // Z: T is F ∩ Z without the system's dead ends, and no row is read.
        let mut t = StateSet::new(n);
        for q in game.accepting.iter() {
            if z.contains(q as usize) && (!game.owner(q).is_system() || g.degree(q) > 0) {
                t.insert(q as usize);
            }
        }
        debug_assert!(game.accepting.iter().all(|q| {
            let ok = z.contains(q as usize)
                && match game.owner(q) {
                    Player::System => g.out(q).any(|(_, _, d)| z.contains(d as usize)),
                    Player::Environment | Player::Random => {
                        g.out(q).all(|(_, _, d)| z.contains(d as usize))
                    }
                };
            ok == t.contains(q as usize)
        }));
        // Z traps the environment (its states in Z have every move in Z), so the system's
        // attractor counts an environment state's moves by its degree.
        num_layers = attract_trap(
            game,
            Player::System,
            &t,
            &z,
            &mut ws,
            &mut y,
            Some(&mut rank),
        );
        let yc = y.count();
        phases.done("system attractor");
        if yc == zc {
            // At the fixed point T = F ∩ Z (an accepting state of Y not in T would have been
            // attracted, so it has a successor in Z): this attractor is the rank attractor.
            break;
        }
        let mut d = z.clone();
        for q in y.iter() {
            d.remove(q as usize);
        }
        env.attract(game, &d, &z, &mut a, None);
        for q in a.iter() {
            z.remove(q as usize);
        }
        zc = z.count();
        phases.done("environment attractor");
    }
    drop(ws);
    drop(env);
    let (strategy, allowed) = strategy_and_allow(game, &z, &rank);
    phases.done("WS and allow");
    // In place (the same size), so the layers and the packed ranks do not coexist.
    let rank = rank
        .into_iter()
        .enumerate()
        .map(|(q, r)| pack(z.contains(q).then_some(r)))
        .collect();
    phases.done("ranks");
    Winning {
        win: z,
        rank,
        strategy,
        allowed,
        num_layers,
        iterations,
    }
}

/// WS and allow, in parallel over ranges of states with about equal numbers of edges: each
/// thread fills its states' strategy entries and the allow bits of its own edges, in words
/// relative to its first edge; the words are then merged in order.
///
/// When Win₁ misses few states, allow starts from every edge and loses only the edges into
/// the rest, found through the reverse index; then only the system rows inside Win₁ are read
/// (for WS). On an implicit product every row read decodes its targets, so on a game that is
/// mostly winning this reads about a third fewer edges.
fn strategy_and_allow(
    game: &Game,
    z: &StateSet,
    rank: &[u32],
) -> (Vec<Option<NonZeroU32>>, StateSet) {
    let (n, m) = (game.num_states(), game.graph.graph.num_edges());
    debug_assert!((0..n).all(|q| (rank[q] != u32::MAX) == z.contains(q)));
    let lost = n - z.count();
    // Reading the rows of the losing states' predecessors costs about lost · (m / n)² edge
    // reads against m for a pass over every row.
    let avg = m as u64 / n.max(1) as u64 + 1;
    let by_complement = (lost as u64).saturating_mul(avg * avg).saturating_mul(8) <= m as u64;
    // The ranks of the targets are read at random: in a byte or two per state when they fit,
    // a table four or two times smaller, which stays in the cache on games of millions of
    // states (u32::MAX, outside Win₁, becomes the type's MAX, never read: only the ranks of
    // targets in Win₁ are).
    let top = (0..n).filter(|&q| z.contains(q)).map(|q| rank[q]).max();
    // (Not on products: their rows read targets close together, the table is cached anyway.)
    let narrow = m >= 1 << 20 && game.origin.is_none();
    match top {
        Some(t) if narrow && t < u8::MAX as u32 => {
            let r: Vec<u8> = rank.iter().map(|&x| x.min(u8::MAX as u32) as u8).collect();
            strategy_and_allow_with(game, z, &r, u8::MAX as u32, by_complement)
        }
        Some(t) if narrow && t < u16::MAX as u32 => {
            let r: Vec<u16> = rank
                .iter()
                .map(|&x| x.min(u16::MAX as u32) as u16)
                .collect();
            strategy_and_allow_with(game, z, &r, u16::MAX as u32, by_complement)
        }
        _ => strategy_and_allow_with(game, z, rank, u32::MAX, by_complement),
    }
}

/// [`strategy_and_allow`], allow by the complement or not as `by_complement` says.
fn strategy_and_allow_with<R: Copy + Into<u32> + Sync>(
    game: &Game,
    z: &StateSet,
    rank: &[R],
    outside: u32,
    by_complement: bool,
) -> (Vec<Option<NonZeroU32>>, StateSet) {
    let n = game.num_states();
    let g = &game.graph.graph;
    let m = g.num_edges();
    let mut allowed = if by_complement {
        let mut allowed = StateSet::full(m);
        let mut preds = Vec::new();
        for q in 0..n as u32 {
            if !z.contains(q as usize) {
                game.rev.for_each_pred(q, |p| preds.push(p));
            }
        }
        preds.sort_unstable();
        preds.dedup();
        for &p in &preds {
            for (e, _, d) in g.out(p) {
                if !z.contains(d as usize) {
                    allowed.remove(e);
                }
            }
        }
        allowed
    } else {
        StateSet::new(m)
    };
    let threads = if m < 1 << 18 {
        1
    } else {
        crate::parallel::threads()
    };
    let offsets = g.offsets();
    let mut bounds = vec![0usize];
    for t in 1..threads {
        let target = (m as u64 * t as u64 / threads as u64) as u32;
        bounds.push(offsets.partition_point(|&o| o < target).min(n));
    }
    bounds.push(n);
    let mut strategy = vec![None; n];
    let work = |a: usize, b: usize, mine: &mut [Option<NonZeroU32>]| -> (usize, Vec<u64>) {
        let first = offsets[a] as usize & !63;
        let last = offsets[b] as usize;
        let mut words = if by_complement {
            Vec::new()
        } else {
            vec![0u64; (last - first).div_ceil(64)]
        };
        // Rows in batches of about BATCH edges: the ranks of a batch's targets are loaded
        // first, in a loop of independent reads that the processor overlaps (they are cache
        // misses on a large game), then the batch's rows are decided from them.
        if game.origin.is_some() {
            // Products: their rows read targets close together (states numbered breadth-first)
            // and an implicit product computes its targets as it reads; the row loop as it
            // was, stopping at WS in the complement route.
            for q in a..b {
                let q = q as u32;
                let sys = game.owner(q) == Player::System && z.contains(q as usize);
                if by_complement && !sys {
                    continue;
                }
                let own: u32 = rank[q as usize].into();
                let below = if by_complement && sys && own > 0 {
                    own - 1
                } else {
                    u32::MAX
                };
                let mut best: Option<(u32, u32)> = None;
                for (e, act, d) in g.out(q) {
                    if z.contains(d as usize) {
                        if !by_complement {
                            let k = e - first;
                            words[k >> 6] |= 1u64 << (k & 63);
                        }
                        if sys {
                            let r: u32 = rank[d as usize].into();
                            if best.is_none_or(|(br, _)| r < br) {
                                best = Some((r, act));
                            }
                            if r == below {
                                break;
                            }
                        }
                    }
                }
                if let Some((_, act)) = best {
                    mine[(q as usize) - a] = pack(Some(act));
                }
            }
            return (first, words);
        }
        // Explicit games. Allow is the bit of Win₁ of each edge's target, whoever owns the
        // source (Win₁ traps the environment and nature, and a system state outside it that is
        // not doomed has no move into it): one pass over the targets without a branch, the
        // bits of the set read in a table of n / 8 bytes that stays in the cache. (Deciding
        // it row by row, from the ranks, mispredicted a branch at every other edge of a
        // random game.) The edges before the part's first row, in its first word, are
        // computed too: the same bits as the part before writes.
        if !by_complement {
            let dst = &g.targets()[first..last];
            for (w, chunk) in words.iter_mut().zip(dst.chunks(64)) {
                let mut bits = 0u64;
                for (j, &d) in chunk.iter().enumerate() {
                    bits |= (z.contains(d as usize) as u64) << j;
                }
                *w = bits;
            }
        }
        // WS, from the rows of the system's states of Win₁ only, in batches of about BATCH
        // edges: the ranks of a batch's targets are loaded first, in a loop of independent
        // reads that the processor overlaps (they are cache misses on a large game), then
        // the batch's rows are decided from them.
        const BATCH: usize = 512;
        let mut ranks: Vec<u32> = Vec::new();
        let mut qa = a;
        while qa < b {
            let e0 = offsets[qa] as usize;
            let mut qb = qa + 1;
            while qb < b && offsets[qb + 1] as usize - e0 <= BATCH {
                qb += 1;
            }
            ranks.clear();
            ranks.resize(offsets[qb] as usize - e0, outside);
            let sys = |q: u32| game.owner(q) == Player::System && z.contains(q as usize);
            for q in qa..qb {
                let q = q as u32;
                if sys(q) {
                    for (e, _, d) in g.out(q) {
                        ranks[e - e0] = rank[d as usize].into();
                    }
                }
            }
            for q in qa..qb {
                let q = q as u32;
                if !sys(q) {
                    continue;
                }
                // Rows are sorted by action and a system state of layer i > 0 has no
                // successor below layer i − 1 (it would have joined earlier): its first
                // successor of layer i − 1 is WS. A target has a rank iff it is in Win₁
                // (Y = Z at the fixed point).
                let own: u32 = rank[q as usize].into();
                let below = if own > 0 { own - 1 } else { u32::MAX };
                let mut best: Option<(u32, usize)> = None;
                for e in g.edges(q) {
                    let r = ranks[e - e0];
                    if r == outside {
                        continue;
                    }
                    if best.is_none_or(|(br, _)| r < br) {
                        best = Some((r, e));
                    }
                    if r == below {
                        break;
                    }
                }
                if let Some((_, e)) = best {
                    mine[(q as usize) - a] = pack(Some(g.action(e)));
                }
            }
            qa = qb;
        }
        (first, words)
    };
    let parts: Vec<(usize, Vec<u64>)> = if threads == 1 {
        vec![work(0, n, &mut strategy)]
    } else {
        std::thread::scope(|scope| {
            let mut rest = &mut strategy[..];
            let mut handles = Vec::with_capacity(threads);
            for t in 0..threads {
                let (a, b) = (bounds[t], bounds[t + 1]);
                let (mine, r) = std::mem::take(&mut rest).split_at_mut(b - a);
                rest = r;
                let work = &work;
                handles.push(scope.spawn(move || work(a, b, mine)));
            }
            handles
                .into_iter()
                .map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
                .collect()
        })
    };
    // Each part starts at a word boundary (its first edge rounded down), so it merges word by
    // word; neighbouring parts share at most their boundary word.
    for (first, words) in parts {
        allowed.or_words_at(first / 64, &words);
    }
    (strategy, allowed)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::random_observed_game;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// WS and allow by either route against their definitions: allow holds the edges into
    /// Win₁, WS the least-rank successor in Win₁ with the least action among ties.
    #[test]
    fn strategy_and_allow_by_either_route_match_the_definitions() {
        let mut rng = ChaCha8Rng::seed_from_u64(13);
        for _ in 0..300 {
            let n = rng.random_range(1..40);
            let p = rng.random_range(0.2..0.9);
            let game = random_observed_game(&mut rng, n, p, 0..1, 1);
            let sol = solve_buchi(&game);
            let g = &game.graph.graph;
            let rank: Vec<u32> = (0..n as u32)
                .map(|q| sol.rank(q).unwrap_or(u32::MAX))
                .collect();
            let rank8: Vec<u8> = rank.iter().map(|&r| r.min(255) as u8).collect();
            for (by_complement, narrow) in [(false, false), (true, false), (false, true)] {
                let (strategy, allowed) = if narrow {
                    strategy_and_allow_with(&game, &sol.win, &rank8, 255, by_complement)
                } else {
                    strategy_and_allow_with(&game, &sol.win, &rank, u32::MAX, by_complement)
                };
                for q in 0..n as u32 {
                    let mut best: Option<(u32, u32)> = None;
                    for e in g.edges(q) {
                        let d = g.dst(e);
                        assert_eq!(allowed.contains(e), sol.win.contains(d as usize));
                        if sol.win.contains(d as usize)
                            && best.is_none_or(|b| (rank[d as usize], g.action(e)) < b)
                        {
                            best = Some((rank[d as usize], g.action(e)));
                        }
                    }
                    let sys = game.owner(q) == Player::System && sol.win.contains(q as usize);
                    let want = if sys { best.map(|b| b.1) } else { None };
                    assert_eq!(strategy[q as usize].map(|a| a.get() - 1), want, "state {q}");
                    assert_eq!(sol.strategy(q), want, "state {q}");
                }
            }
        }
    }
}
