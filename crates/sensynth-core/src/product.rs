//! The product game G = M ⋉ A_φ (the paper's Section II.A).
//!
//! States are pairs (s, h); q₀ = (s₀, δ(h₀, L(s₀))) for every initial s₀;
//! T((s, h), σ) = (s', δ(h, L(s'))) when δ_M(s, σ) = s'; F = {(s, h) | h ∈ F_φ}. Owner and
//! observation are those of s, so two states differing only in h are observation-equivalent.
//! Only the part reachable from the initial states is built; ids follow the
//! (arena state, automaton state) order and each row keeps the arena's action order.
//! Time O(|reachable edges| + |S|·|H|/64).

use crate::automaton::Dba;
use crate::error::{Error, Result};
use crate::game::{Arena, Game, Origin, TurnGraph};
use crate::stateset::StateSet;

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

/// Build the reachable product of `arena` and `dba`. `max_states` bounds the number of
/// product states and `max_bytes` the memory of the result ([`estimated_bytes`]): past
/// either, [`Error::BudgetExceeded`] and nothing is allocated for the game.
///
/// Three passes over the pair space S × H, in which pair (s, h) has index s·|H| + h:
/// (1) breadth-first reachability from the initial pairs into a bitset (|S|·|H| bits);
/// (2) ids by rank in pair order (a popcount prefix per 64-bit word), so product states are
/// numbered by arena state, then automaton state; (3) the row offsets (a row has its arena
/// state's degree); (4) the rows, in parallel over chunks of ids, reading the arena's CSR
/// sequentially. Nothing of size |S|·|H| words is allocated.
pub fn product(
    arena: &Arena,
    dba: &Dba,
    max_states: Option<u64>,
    max_bytes: Option<u64>,
) -> Result<Game> {
    let letter = letters(arena, dba)?;
    let g = &arena.graph;
    let nh = dba.num_states();
    let limit = max_states
        .unwrap_or(u32::MAX as u64 - 1)
        .min(u32::MAX as u64 - 1);
    let num_pairs = g.num_states() * nh;
    let words = num_pairs.div_ceil(64);
    let mut seen = vec![0u64; words];
    let mut count: u64 = 0;
    let mut queue: Vec<u64> = Vec::new();
    let over = || Error::BudgetExceeded {
        what: "number of product states".into(),
        limit,
    };
    let mut initial_pairs = Vec::with_capacity(g.initial.len());
    for &s0 in &g.initial {
        let h = dba.step(dba.initial, letter[s0 as usize]);
        let p = s0 as u64 * nh as u64 + h as u64;
        initial_pairs.push(p);
        if seen[(p >> 6) as usize] & (1 << (p & 63)) == 0 {
            seen[(p >> 6) as usize] |= 1 << (p & 63);
            count += 1;
            queue.push(p);
        }
    }
    // Pass 1: reachability. The queue is consumed from the front; it holds each pair once.
    let mut head = 0;
    let mut num_edges: u64 = 0;
    while head < queue.len() {
        let p = queue[head];
        head += 1;
        let (s, h) = ((p / nh as u64) as u32, (p % nh as u64) as u32);
        for e in g.graph.edges(s) {
            let s2 = g.graph.dst(e);
            let h2 = dba.step(h, letter[s2 as usize]);
            let p2 = s2 as u64 * nh as u64 + h2 as u64;
            let (w, b) = ((p2 >> 6) as usize, p2 & 63);
            num_edges += 1;
            if seen[w] & (1 << b) == 0 {
                seen[w] |= 1 << b;
                count += 1;
                if count > limit {
                    return Err(over());
                }
                queue.push(p2);
            }
        }
        if head > 1 << 16 && head * 2 > queue.len() {
            // Drop the consumed prefix so the queue stays at most twice the frontier.
            queue.drain(..head);
            head = 0;
        }
    }
    drop(queue);
    if let Some(limit) = max_bytes {
        let need = estimated_bytes(count, num_edges);
        if need > limit {
            return Err(Error::BudgetExceeded {
                what: format!("memory of the product game ({count} states, {num_edges} edges, about {need} bytes)"),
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
    let mut arena_state = Vec::with_capacity(n);
    let mut dba_state = Vec::with_capacity(n);
    let mut offsets = Vec::with_capacity(n + 1);
    offsets.push(0u32);
    let mut off = 0u32;
    for (w, &bits) in seen.iter().enumerate() {
        let mut bits = bits;
        while bits != 0 {
            let p = (w as u64) * 64 + bits.trailing_zeros() as u64;
            bits &= bits - 1;
            let s = (p / nh as u64) as u32;
            arena_state.push(s);
            dba_state.push((p % nh as u64) as u32);
            off += g.graph.degree(s) as u32;
            offsets.push(off);
        }
    }
    // Pass 4: the rows, in parallel over chunks of ids with about equal numbers of edges.
    let m = off as usize;
    let mut action = vec![0u32; m];
    let mut dst = vec![0u32; m];
    let threads = std::thread::available_parallelism()
        .map_or(1, |t| t.get())
        .clamp(1, 8);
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
            let (arena_state, dba_state, letter, id_of) =
                (&arena_state, &dba_state, &letter, &id_of);
            scope.spawn(move || {
                let mut k = 0;
                for id in a..b {
                    let (s, h) = (arena_state[id], dba_state[id]);
                    for e in g.graph.edges(s) {
                        let s2 = g.graph.dst(e);
                        let h2 = dba.step(h, letter[s2 as usize]);
                        act_chunk[k] = g.graph.action(e);
                        dst_chunk[k] = id_of(s2 as u64 * nh as u64 + h2 as u64);
                        k += 1;
                    }
                }
            });
        }
    });
    let csr = crate::game::Csr::from_parts(offsets, action, dst);
    let mut initial: Vec<u32> = initial_pairs.iter().map(|&p| id_of(p)).collect();
    drop(base);
    drop(seen);
    let owner = arena_state.iter().map(|&s| g.owner[s as usize]).collect();
    let obs = arena_state.iter().map(|&s| g.obs[s as usize]).collect();
    let mut accepting = StateSet::new(arena_state.len());
    for (q, &h) in dba_state.iter().enumerate() {
        if dba.is_accepting(h) {
            accepting.insert(q);
        }
    }
    initial.sort_unstable();
    initial.dedup();
    let graph = TurnGraph {
        owner,
        obs,
        initial,
        graph: csr,
        sys_actions: g.sys_actions.clone(),
        env_actions: g.env_actions.clone(),
    };
    let sensors = arena.sensors.lift(&arena_state);
    let rev = graph.graph.reverse();
    Ok(Game {
        graph,
        rev,
        accepting,
        origin: Some(Origin {
            arena_state,
            dba_state,
            num_dba_states: nh,
        }),
        sensors,
    })
}
