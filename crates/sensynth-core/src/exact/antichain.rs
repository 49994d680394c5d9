//! Sure winning on antichains (Chatterjee, Doyen, Henzinger, Raskin, LMCS 2007; De Wulf,
//! Doyen, Henzinger, Raskin, CAV 2006), over pairs (K, O) of a knowledge set and its
//! obligation set ([`super::knowledge`]).
//!
//! Order: (K, O) ⊑ (K', O') iff K ⊆ K' and O ⊆ O'. A set of pairs closed downward under ⊑
//! is kept as its maximal elements (an antichain), per observation class, as bitsets over
//! the class's states. The controllable predecessor CPre_Z(Y) = {(K, O) | K ∈ Z, some move
//! (all moves, at the environment's turn) leads every outcome from base O into Y} maps
//! down-sets to down-sets: a move enabled on K is enabled on a subset, and the outcomes of a
//! smaller pair are smaller or impossible. It is computed symbolically, without enumerating
//! pairs: for each move and each outcome class d (an observation after a physical move, an
//! answer after a sensing action) the pairs whose d-outcome lies below an element of Y form
//! the antichain of the elements' preimages (plus the pairs with no d-outcome), and the move
//! is the meet (pairwise intersection) of these antichains.
//!
//! The nested fixpoint, on the observation classes reachable from the initial ones:
//! Z₀ = {c \ doomed}; Y₀ = {(z, ∅) | z ∈ Z}, Y_{i+1} = Y₀ ∪ CPre_Z(Y_i) up to Y*; then
//! Z' = {K | (K, K) ∈ Y*} = max {O | (K, O) ∈ Y*}; repeat until Z' = Z. Z* holds exactly the
//! knowledge sets from which the system forces a breakpoint (every consistent history visits
//! F) again and again, i.e. sure winning (see docs/exact.md). Each antichain operation is
//! quadratic in the antichains' sizes; the sizes may be exponential in the classes'.

use super::knowledge::KnowledgeGame;
use super::Budget;
use std::collections::VecDeque;

/// One element (K, O): 2w words, K in the first w, O in the last w (class-local bits).
type Elem = Box<[u64]>;

fn leq(a: &[u64], b: &[u64]) -> bool {
    a.iter().zip(b).all(|(x, y)| x & !y == 0)
}

fn k_empty(e: &[u64]) -> bool {
    e[..e.len() / 2].iter().all(|&w| w == 0)
}

/// Insert `e` keeping only maximal elements; true if it was added.
fn insert(ac: &mut Vec<Elem>, e: Elem) -> bool {
    if k_empty(&e) || ac.iter().any(|x| leq(&e, x)) {
        return false;
    }
    ac.retain(|x| !leq(x, &e));
    ac.push(e);
    true
}

fn canonical(mut ac: Vec<Elem>) -> Vec<Elem> {
    ac.sort_unstable();
    ac
}

/// One conjunct of a move: the pairs whose outcome in one class lies below Y.
enum Conjunct {
    /// A physical move (or the environment's) into class `target`: (source bit, target bit,
    /// does an owing source keep owing there, i.e. the target is not in F).
    Post {
        target: usize,
        pairs: Vec<(u32, u32, bool)>,
        /// Domain states without a successor in `target`.
        none: Vec<u64>,
    },
    /// One answer of a sensing action: the states of the class giving it.
    Answer { states: Vec<u64> },
}

/// A move of a class: its domain (states where it is enabled) and conjuncts.
struct Choice {
    domain: Vec<u64>,
    conjuncts: Vec<Conjunct>,
}

/// The observation classes reachable from the initial ones.
struct Classes {
    members: Vec<Vec<u32>>,
    words: Vec<usize>,
    class_of: Vec<u32>,
    local: Vec<u32>,
}

fn bit(v: &mut [u64], i: u32) {
    v[i as usize >> 6] |= 1 << (i & 63);
}

fn has(v: &[u64], i: u32) -> bool {
    v[i as usize >> 6] >> (i & 63) & 1 == 1
}

impl Classes {
    fn new(kg: &KnowledgeGame<'_>) -> Classes {
        let g = kg.game;
        let n = g.num_states();
        let csr = &g.graph.graph;
        let mut by_obs: rustc_hash::FxHashMap<u32, Vec<u32>> = Default::default();
        for q in 0..n as u32 {
            by_obs.entry(kg.obs[q as usize]).or_default().push(q);
        }
        let mut class_of = vec![u32::MAX; n];
        let mut local = vec![0u32; n];
        let mut members: Vec<Vec<u32>> = Vec::new();
        let mut queue = VecDeque::new();
        let mut add = |o: u32, members: &mut Vec<Vec<u32>>, queue: &mut VecDeque<usize>| {
            let qs = &by_obs[&o];
            if class_of[qs[0] as usize] != u32::MAX {
                return;
            }
            let c = members.len();
            for (i, &q) in qs.iter().enumerate() {
                class_of[q as usize] = c as u32;
                local[q as usize] = i as u32;
            }
            members.push(qs.clone());
            queue.push_back(c);
        };
        for &q in &g.graph.initial {
            add(kg.obs[q as usize], &mut members, &mut queue);
        }
        while let Some(c) = queue.pop_front() {
            let qs = members[c].clone();
            for q in qs {
                for e in csr.edges(q) {
                    add(kg.obs[csr.dst(e) as usize], &mut members, &mut queue);
                }
            }
        }
        let words = members.iter().map(|m| m.len().div_ceil(64)).collect();
        Classes {
            members,
            words,
            class_of,
            local,
        }
    }

    fn bits(&self, c: usize, states: &[u32]) -> Vec<u64> {
        let mut v = vec![0u64; self.words[c]];
        for &q in states {
            bit(&mut v, self.local[q as usize]);
        }
        v
    }
}

/// The moves of every class, as conjuncts.
fn choices(kg: &KnowledgeGame<'_>, cl: &Classes) -> Vec<Vec<Choice>> {
    let g = kg.game;
    let csr = &g.graph.graph;
    let post = |c: usize, domain: &[u64], act: Option<u32>| -> Vec<Conjunct> {
        let mut by_target: rustc_hash::FxHashMap<usize, Vec<(u32, u32, bool)>> = Default::default();
        for (i, &q) in cl.members[c].iter().enumerate() {
            if !has(domain, i as u32) {
                continue;
            }
            let mut push = |t: u32| {
                let d = cl.class_of[t as usize] as usize;
                let owes = !g.accepting.contains(t as usize);
                by_target
                    .entry(d)
                    .or_default()
                    .push((i as u32, cl.local[t as usize], owes));
            };
            match act {
                Some(a) => {
                    if let Some(t) = csr.successor(q, a) {
                        push(t);
                    }
                }
                None => csr.edges(q).for_each(|e| push(csr.dst(e))),
            }
        }
        let mut targets: Vec<_> = by_target.into_iter().collect();
        targets.sort_unstable_by_key(|(d, _)| *d);
        targets
            .into_iter()
            .map(|(target, pairs)| {
                let mut none = domain.to_vec();
                for &(i, _, _) in &pairs {
                    none[i as usize >> 6] &= !(1 << (i & 63));
                }
                Conjunct::Post {
                    target,
                    pairs,
                    none,
                }
            })
            .collect()
    };
    (0..cl.members.len())
        .map(|c| {
            let qs = &cl.members[c];
            let full = cl.bits(c, qs);
            // Sure winning: nature is read as an adversary.
            if !g.owner(qs[0]).is_system() {
                return vec![Choice {
                    conjuncts: post(c, &full, None),
                    domain: full,
                }];
            }
            let mut out = Vec::new();
            if kg.sensing {
                let s = &g.sensors;
                for i in 0..s.len() {
                    let enabled: Vec<u32> =
                        qs.iter().copied().filter(|&q| s.is_enabled(i, q)).collect();
                    if enabled.is_empty() {
                        continue;
                    }
                    let yes: Vec<u32> = qs.iter().copied().filter(|&q| s.is_true(i, q)).collect();
                    let no: Vec<u32> = qs.iter().copied().filter(|&q| !s.is_true(i, q)).collect();
                    let (yes, no) = (cl.bits(c, &yes), cl.bits(c, &no));
                    out.push(Choice {
                        domain: cl.bits(c, &enabled),
                        conjuncts: vec![
                            Conjunct::Answer { states: yes },
                            Conjunct::Answer { states: no },
                        ],
                    });
                }
            }
            let mut actions: Vec<u32> = qs
                .iter()
                .flat_map(|&q| csr.edges(q).map(|e| csr.action(e)))
                .collect();
            actions.sort_unstable();
            actions.dedup();
            for a in actions {
                let enabled: Vec<u32> = qs
                    .iter()
                    .copied()
                    .filter(|&q| csr.successor(q, a).is_some())
                    .collect();
                let domain = cl.bits(c, &enabled);
                out.push(Choice {
                    conjuncts: post(c, &domain, Some(a)),
                    domain,
                });
            }
            out
        })
        .collect()
}

/// The antichain of the pairs of class `c` satisfying one conjunct against `y`.
fn conjunct_antichain(
    cl: &Classes,
    c: usize,
    domain: &[u64],
    conj: &Conjunct,
    y: &[Vec<Elem>],
) -> Vec<Elem> {
    let w = cl.words[c];
    let mut out: Vec<Elem> = Vec::new();
    let pair = |k: &[u64], o: &[u64]| -> Elem {
        let mut e = vec![0u64; 2 * w];
        for i in 0..w {
            e[i] = k[i] & domain[i];
            e[w + i] = o[i] & domain[i];
        }
        e.into_boxed_slice()
    };
    match conj {
        Conjunct::Post {
            target,
            pairs,
            none,
        } => {
            insert(&mut out, pair(none, none));
            let wd = cl.words[*target];
            for e in &y[*target] {
                let (ek, eo) = (&e[..wd], &e[wd..]);
                let mut k = domain.to_vec();
                let mut o = domain.to_vec();
                for &(i, j, owes) in pairs {
                    if !has(ek, j) {
                        k[i as usize >> 6] &= !(1 << (i & 63));
                    }
                    if owes && !has(eo, j) {
                        o[i as usize >> 6] &= !(1 << (i & 63));
                    }
                }
                insert(&mut out, pair(&k, &o));
            }
        }
        Conjunct::Answer { states } => {
            let not: Vec<u64> = states.iter().map(|&s| !s).collect();
            insert(&mut out, pair(&not, &not));
            for e in &y[c] {
                let k: Vec<u64> = (0..w).map(|i| e[i] | not[i]).collect();
                let o: Vec<u64> = (0..w).map(|i| e[w + i] | not[i]).collect();
                insert(&mut out, pair(&k, &o));
            }
        }
    }
    out
}

/// The pairwise intersections of `a` and `b`, maximal elements kept; None when a budget
/// ran out (checked every few thousand pairs: one meet of large antichains can take long).
fn meet(a: &[Elem], b: &[Elem], budget: &mut Budget<'_>) -> Option<Vec<Elem>> {
    let mut out = Vec::new();
    let mut pairs = 0u32;
    for x in a {
        for y in b {
            let e: Elem = x.iter().zip(y.iter()).map(|(p, q)| p & q).collect();
            insert(&mut out, e);
            pairs = pairs.wrapping_add(1);
            if pairs % 4096 == 0 && !budget.tick("sure winning (antichains)", 0, out.len() as u64) {
                return None;
            }
        }
    }
    Some(out)
}

/// The solved fixpoint: Z* and the layers Y₀ ⊆ Y₁ ⊆ … ⊆ Y* of its last inner iteration.
pub struct AntichainSure {
    classes: Classes,
    z: Vec<Vec<Vec<u64>>>,
    layers: Vec<Vec<Vec<Elem>>>,
}

impl std::fmt::Debug for AntichainSure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("AntichainSure")
            .field("classes", &self.classes.members.len())
            .field("layers", &self.layers.len())
            .finish()
    }
}

impl AntichainSure {
    fn class_bits(&self, k: &[u32]) -> Option<(usize, Vec<u64>)> {
        let c = *self.classes.class_of.get(k[0] as usize)?;
        if c == u32::MAX {
            return None;
        }
        Some((c as usize, self.classes.bits(c as usize, k)))
    }

    /// Is the knowledge set K in Z* (sure winning)?
    pub fn is_winning(&self, k: &[u32]) -> bool {
        self.class_bits(k)
            .is_some_and(|(c, kb)| self.z[c].iter().any(|z| leq(&kb, z)))
    }

    /// The rank of (K, O): 0 at a breakpoint of Z*, else the least i with (K, O) ∈ ↓Y_i.
    pub fn rank(&self, k: &[u32], o: &[u32]) -> Option<u32> {
        if o.is_empty() {
            return self.is_winning(k).then_some(0);
        }
        let (c, kb) = self.class_bits(k)?;
        let mut e = kb;
        e.extend(self.classes.bits(c, o));
        self.layers
            .iter()
            .position(|layer| layer[c].iter().any(|x| leq(&e, x)))
            .map(|i| i as u32)
    }

    /// Number of elements of Z*.
    pub fn num_maximal(&self) -> usize {
        self.z.iter().map(|v| v.len()).sum()
    }
}

/// Compute Z* and the last layers; None when a budget ran out.
pub fn solve(kg: KnowledgeGame<'_>, budget: &mut Budget<'_>) -> Option<AntichainSure> {
    let cl = Classes::new(&kg);
    let moves = choices(&kg, &cl);
    let nc = cl.members.len();
    let g = kg.game;
    // users[d]: the classes whose moves read Y on class d (a post into d, or a sensing
    // answer of d itself); a round recomputes only the users of the classes that changed.
    let mut users: Vec<Vec<usize>> = vec![Vec::new(); nc];
    for (c, mv) in moves.iter().enumerate() {
        for ch in mv {
            for conj in &ch.conjuncts {
                let d = match conj {
                    Conjunct::Post { target, .. } => *target,
                    Conjunct::Answer { .. } => c,
                };
                if users[d].last() != Some(&c) {
                    users[d].push(c);
                }
            }
        }
    }
    let mut z: Vec<Vec<Vec<u64>>> = (0..nc)
        .map(|c| {
            let keep: Vec<u32> = cl.members[c]
                .iter()
                .copied()
                .filter(|&q| !g.is_doomed(q))
                .collect();
            if keep.is_empty() {
                Vec::new()
            } else {
                vec![cl.bits(c, &keep)]
            }
        })
        .collect();
    loop {
        // Y₀ = {(z, ∅)}.
        let y0: Vec<Vec<Elem>> = (0..nc)
            .map(|c| {
                z[c].iter()
                    .map(|zk| {
                        let mut e = zk.clone();
                        e.extend(std::iter::repeat_n(0, cl.words[c]));
                        e.into_boxed_slice()
                    })
                    .collect()
            })
            .collect();
        let y0: Vec<Vec<Elem>> = y0.into_iter().map(canonical).collect();
        let mut layers = vec![y0.clone()];
        let mut dirty = vec![true; nc];
        loop {
            let y = &layers[layers.len() - 1];
            let mut next = y0.clone();
            let mut created = 0u64;
            let mut largest = 0u64;
            for c in 0..nc {
                if z[c].is_empty() {
                    continue;
                }
                if !dirty[c] {
                    // CPre is monotone and its inputs for c did not change: same result.
                    next[c] = y[c].clone();
                    continue;
                }
                let w = cl.words[c];
                for ch in &moves[c] {
                    let mut acc: Option<Vec<Elem>> = None;
                    for conj in &ch.conjuncts {
                        let a = conjunct_antichain(&cl, c, &ch.domain, conj, y);
                        largest = largest.max(a.len() as u64);
                        acc = Some(match acc {
                            None => a,
                            Some(prev) => meet(&prev, &a, budget)?,
                        });
                        largest = largest.max(acc.as_ref().map_or(0, |v| v.len() as u64));
                        if !budget.tick("sure winning (antichains)", 0, largest) {
                            return None;
                        }
                    }
                    // No conjunct: every outcome is impossible (the environment has no
                    // move anywhere in the domain), which holds vacuously.
                    let acc = acc.unwrap_or_else(|| {
                        let mut e = ch.domain.clone();
                        e.extend_from_slice(&ch.domain);
                        vec![e.into_boxed_slice()]
                    });
                    for e in acc {
                        // O ⊆ K, and K ∈ Z.
                        for zk in &z[c] {
                            let mut x = e.clone();
                            for i in 0..w {
                                x[i] &= zk[i];
                                x[w + i] &= x[i];
                            }
                            if insert(&mut next[c], x) {
                                created += 1;
                            }
                        }
                    }
                }
                largest = largest.max(next[c].len() as u64);
            }
            if !budget.tick("sure winning (antichains)", created, largest) {
                return None;
            }
            let next: Vec<Vec<Elem>> = next.into_iter().map(canonical).collect();
            if next == *y {
                break;
            }
            dirty.fill(false);
            for d in (0..nc).filter(|&d| next[d] != y[d]) {
                for &c in &users[d] {
                    dirty[c] = true;
                }
            }
            layers.push(next);
        }
        let ystar = &layers[layers.len() - 1];
        let z2: Vec<Vec<Vec<u64>>> = (0..nc)
            .map(|c| {
                let w = cl.words[c];
                let mut ac: Vec<Elem> = Vec::new();
                for e in &ystar[c] {
                    // (K, K) ⊑ (k, o) iff K ⊆ o (o ⊆ k).
                    let mut x = e[w..].to_vec();
                    x.extend_from_slice(&e[w..]);
                    insert(&mut ac, x.into_boxed_slice());
                }
                let mut v: Vec<Vec<u64>> = ac.into_iter().map(|e| e[..w].to_vec()).collect();
                v.sort_unstable();
                v
            })
            .collect();
        let zc: Vec<Vec<Vec<u64>>> = z
            .iter()
            .map(|v| {
                let mut v = v.clone();
                v.sort_unstable();
                v
            })
            .collect();
        if z2 == zc {
            return Some(AntichainSure {
                classes: cl,
                z: z2,
                layers,
            });
        }
        z = z2;
    }
}
