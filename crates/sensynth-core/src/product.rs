//! The product game G = M ⋉ A_φ (the paper's Section II.A).
//!
//! States are pairs (s, h); q₀ = (s₀, δ(h₀, L(s₀))) for every initial s₀;
//! T((s, h), σ) = (s', δ(h, L(s'))) when δ_M(s, σ) = s'; F = {(s, h) | h ∈ F_φ}. Owner and
//! observation are those of s, so two states differing only in h are observation-equivalent.
//! Only the part reachable from the initial states is built, breadth first, so the ids are
//! BFS order and each row keeps the arena's action order. Time O(|reachable edges|).

use crate::automaton::Dba;
use crate::error::{Error, Result};
use crate::game::{Arena, CsrBuilder, Game, Origin, TurnGraph};
use crate::stateset::StateSet;
use rustc_hash::FxHashMap;

/// Pair index: a dense table while it is small, a hash map beyond.
enum PairIndex {
    Dense(Vec<u32>),
    Sparse(FxHashMap<u64, u32>),
}

const DENSE_LIMIT: usize = 1 << 28;

impl PairIndex {
    fn new(num_pairs: usize) -> Self {
        if num_pairs <= DENSE_LIMIT {
            PairIndex::Dense(vec![u32::MAX; num_pairs])
        } else {
            PairIndex::Sparse(FxHashMap::default())
        }
    }
    #[inline]
    fn get(&self, key: usize) -> Option<u32> {
        match self {
            PairIndex::Dense(v) => Some(v[key]).filter(|&x| x != u32::MAX),
            PairIndex::Sparse(m) => m.get(&(key as u64)).copied(),
        }
    }
    #[inline]
    fn set(&mut self, key: usize, id: u32) {
        match self {
            PairIndex::Dense(v) => v[key] = id,
            PairIndex::Sparse(m) => {
                m.insert(key as u64, id);
            }
        }
    }
}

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

/// Build the reachable product of `arena` and `dba`. `max_states` bounds the number of
/// product states (error [`Error::BudgetExceeded`] past it, nothing returned).
pub fn product(arena: &Arena, dba: &Dba, max_states: Option<u64>) -> Result<Game> {
    let letter = letters(arena, dba)?;
    let g = &arena.graph;
    let nh = dba.num_states();
    let limit = max_states
        .unwrap_or(u32::MAX as u64 - 1)
        .min(u32::MAX as u64 - 1);
    let mut index = PairIndex::new(g.num_states() * nh);
    let mut arena_state: Vec<u32> = Vec::new();
    let mut dba_state: Vec<u32> = Vec::new();
    let mut initial = Vec::new();
    let over = || Error::BudgetExceeded {
        what: "number of product states".into(),
        limit,
    };
    let mut intern =
        |s: u32, h: u32, arena_state: &mut Vec<u32>, dba_state: &mut Vec<u32>| -> Result<u32> {
            let key = s as usize * nh + h as usize;
            if let Some(id) = index.get(key) {
                return Ok(id);
            }
            let id = arena_state.len() as u32;
            if id as u64 >= limit {
                return Err(over());
            }
            index.set(key, id);
            arena_state.push(s);
            dba_state.push(h);
            Ok(id)
        };
    for &s0 in &g.initial {
        let h = dba.step(dba.initial, letter[s0 as usize]);
        initial.push(intern(s0, h, &mut arena_state, &mut dba_state)?);
    }
    let mut csr = CsrBuilder::with_capacity(g.num_states(), g.num_edges());
    let mut next = 0usize;
    while next < arena_state.len() {
        let (s, h) = (arena_state[next], dba_state[next]);
        for e in g.graph.edges(s) {
            let s2 = g.graph.dst(e);
            let h2 = dba.step(h, letter[s2 as usize]);
            let q2 = intern(s2, h2, &mut arena_state, &mut dba_state)?;
            csr.push_edge(g.graph.action(e), q2);
        }
        csr.end_row()?;
        next += 1;
    }
    drop(index);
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
        graph: csr.finish(),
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
