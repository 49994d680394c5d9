//! Sound values of one-player stochastic models: a game with one side's moves fixed (a
//! Markov decision process), or a closed loop. Every state has a [`Role`]: the chooser picks
//! one of its moves, a chance state moves by its probabilities, a fixed state takes one move,
//! and a terminal state is won or lost for the chooser.
//!
//! Two objectives, both reduced to reachability in the classic way (Baier and Katoen,
//! *Principles of Model Checking*, 10.6): the chooser's best probability of visiting a set
//! infinitely often is its best probability of reaching a maximal end component (MEC) that
//! holds a state of the set ([`max_buchi`]), and its best probability of staying in a set
//! from some point on is that of reaching a MEC inside the set ([`max_cobuchi`]); won
//! terminals count as reached. Reachability is then solved by *interval iteration*
//! (Haddad and Monmege, TCS 2018; Baier, Klein, Leuschner, Parker and Wunderlich, CAV'17):
//! a lower sequence from 0 and an upper sequence from 1, both monotone and both sound at every
//! step. The states that cannot reach the target are 0 at once; every MEC among the others is
//! collapsed (its value is the best value of a move leaving it, which both sequences use), so
//! no end component is left to hold the upper sequence above the value, and the two sequences
//! meet. They are run strongly connected component by component, sinks first (Tarjan's order):
//! a component without a cycle is exact after one update from its successors' bounds, and a
//! cyclic one iterates (Gauss–Seidel) until its width is at most ε or stops shrinking. The
//! stopping rule reads the width only, never the change between iterations, so the interval
//! returned always holds the value.

use std::ops::Range;
use std::time::Instant;

/// A finite model read by the solvers of this module: states, their moves (edge ids in
/// consecutive ranges), the moves' targets and, at chance states, their probabilities.
pub trait Model {
    /// Number of states.
    fn num_states(&self) -> usize;
    /// Edge ids of `q`'s moves.
    fn edges(&self, q: u32) -> Range<usize>;
    /// Target of edge `e`.
    fn dst(&self, e: usize) -> u32;
    /// Probability of edge `e` of the chance state `q`.
    fn prob(&self, q: u32, e: usize) -> f64;
}

/// How a state moves in a one-player model.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Role {
    /// The chooser (the maximiser of the objective) picks a move.
    Choose,
    /// The state moves by its probabilities.
    Chance,
    /// The state takes the move with this edge id (a fixed strategy).
    Fixed(u32),
    /// The play stops, won for the chooser.
    Win,
    /// The play stops, lost for the chooser.
    Lose,
}

/// Sound bounds on a value per state: `lo[q] ≤ value(q) ≤ hi[q]`.
#[derive(Clone, Debug, Default)]
pub struct Bounds {
    /// Lower bounds.
    pub lo: Vec<f64>,
    /// Upper bounds.
    pub hi: Vec<f64>,
    /// Did every component reach width ε (within the budget)?
    pub complete: bool,
    /// Gauss–Seidel sweeps over cyclic components, summed.
    pub sweeps: u64,
}

impl Bounds {
    /// The largest width hi − lo.
    pub fn width(&self) -> f64 {
        self.lo
            .iter()
            .zip(&self.hi)
            .map(|(l, h)| h - l)
            .fold(0.0, f64::max)
    }
}

/// Limits of an iteration.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    /// The width to reach.
    pub epsilon: f64,
    /// Stop (incomplete) once this instant has passed.
    pub deadline: Option<Instant>,
}

const NONE: u32 = u32::MAX;

#[inline]
fn role_edges<M: Model + ?Sized>(m: &M, role: Role, q: u32) -> Range<usize> {
    match role {
        Role::Choose | Role::Chance => m.edges(q),
        Role::Fixed(e) => e as usize..e as usize + 1,
        Role::Win | Role::Lose => 0..0,
    }
}

/// Strongly connected components of the states of `alive`, along the moves their roles
/// allow, numbered in the order Tarjan's algorithm completes them (every edge leaving a
/// component goes to a lower number: sinks first).
#[derive(Clone)]
pub(crate) struct Components {
    /// Component of every state (`NONE` outside `alive`).
    pub comp: Vec<u32>,
    /// Members of component c: `members[start[c]..start[c + 1]]`.
    pub members: Vec<u32>,
    pub start: Vec<u32>,
}

impl Components {
    pub fn len(&self) -> usize {
        self.start.len() - 1
    }

    pub fn of(&self, c: usize) -> &[u32] {
        &self.members[self.start[c] as usize..self.start[c + 1] as usize]
    }
}

/// Iterative Tarjan over `alive` (O(V + E)).
pub(crate) fn components<M: Model + ?Sized>(m: &M, role: &[Role], alive: &[bool]) -> Components {
    let n = m.num_states();
    let mut index = vec![NONE; n];
    let mut low = vec![0u32; n];
    let mut comp = vec![NONE; n];
    let mut stack: Vec<u32> = Vec::new();
    let mut members: Vec<u32> = Vec::new();
    let mut start: Vec<u32> = vec![0];
    let mut next = 0u32;
    // (state, next edge to read, end of its edges)
    let mut call: Vec<(u32, usize, usize)> = Vec::new();
    for root in 0..n {
        if !alive[root] || index[root] != NONE {
            continue;
        }
        let r = role_edges(m, role[root], root as u32);
        call.push((root as u32, r.start, r.end));
        index[root] = next;
        low[root] = next;
        next += 1;
        stack.push(root as u32);
        while let Some(top) = call.last_mut() {
            let v = top.0 as usize;
            if top.1 < top.2 {
                let w = m.dst(top.1) as usize;
                top.1 += 1;
                if !alive[w] {
                    continue;
                }
                if index[w] == NONE {
                    index[w] = next;
                    low[w] = next;
                    next += 1;
                    stack.push(w as u32);
                    let r = role_edges(m, role[w], w as u32);
                    call.push((w as u32, r.start, r.end));
                } else if comp[w] == NONE {
                    // On the stack (not yet in a completed component).
                    low[v] = low[v].min(index[w]);
                }
            } else {
                call.pop();
                if let Some(p) = call.last() {
                    let p = p.0 as usize;
                    low[p] = low[p].min(low[v]);
                }
                if low[v] == index[v] {
                    let c = start.len() as u32 - 1;
                    while let Some(w) = stack.pop() {
                        comp[w as usize] = c;
                        members.push(w);
                        if w as usize == v {
                            break;
                        }
                    }
                    start.push(members.len() as u32);
                }
            }
        }
    }
    Components {
        comp,
        members,
        start,
    }
}

/// Maximal end components inside `alive` (the classic refinement: components, then drop the
/// states that cannot stay in theirs: a chance or fixed state with a move leaving it, a
/// chooser without a move staying in it; repeat). Returns the MEC id of every state (`NONE`
/// outside every MEC) and the number of MECs.
pub(crate) fn end_components<M: Model + ?Sized>(
    m: &M,
    role: &[Role],
    alive: Vec<bool>,
) -> (Vec<u32>, usize) {
    end_components_from(m, role, alive, None)
}

/// [`end_components`], with the components of `alive` if already known (they start the
/// refinement: no first Tarjan pass).
pub(crate) fn end_components_from<M: Model + ?Sized>(
    m: &M,
    role: &[Role],
    mut alive: Vec<bool>,
    mut known: Option<Components>,
) -> (Vec<u32>, usize) {
    loop {
        let c = match known.take() {
            Some(c) => c,
            None => components(m, role, &alive),
        };
        let mut changed = false;
        for q in 0..alive.len() {
            if !alive[q] {
                continue;
            }
            let same = |e: usize| {
                let w = m.dst(e) as usize;
                alive[w] && c.comp[w] == c.comp[q]
            };
            let keep = match role[q] {
                Role::Chance | Role::Fixed(_) => role_edges(m, role[q], q as u32).all(same),
                Role::Choose => m.edges(q as u32).any(same),
                Role::Win | Role::Lose => false,
            };
            if !keep {
                alive[q] = false;
                changed = true;
            }
        }
        if !changed {
            // Renumber the surviving components densely.
            let mut id = vec![NONE; c.len()];
            let mut count = 0usize;
            let mut mec = vec![NONE; alive.len()];
            for q in 0..alive.len() {
                if alive[q] {
                    let k = c.comp[q] as usize;
                    if id[k] == NONE {
                        id[k] = count as u32;
                        count += 1;
                    }
                    mec[q] = id[k];
                }
            }
            return (mec, count);
        }
    }
}

/// The chooser's best probability of reaching `target` (a won terminal counts only if it is
/// in `target`), as sound bounds of width at most `limits.epsilon` (see the module docs).
pub fn max_reach<M: Model + ?Sized>(
    m: &M,
    role: &[Role],
    target: &[bool],
    limits: Limits,
) -> Bounds {
    let n = m.num_states();
    let mut phases = crate::timing::Phases::start("reach");
    // Graph analysis first (as Storm's prob0/prob1): the states that cannot reach the target
    // are 0, those from which the chooser reaches it almost surely are 1. Only the others
    // are iterated, and interval iteration converges slowly exactly where the target is
    // reached surely but late (many small-probability attempts).
    let (reach, one) = qualitative(m, role, target);
    phases.done("prob0 and prob1");
    let target: Vec<bool> = (0..n).map(|q| target[q] || one[q]).collect();
    let maybe: Vec<bool> = (0..n).map(|q| reach[q] && !target[q]).collect();
    let comps = components(m, role, &maybe);
    phases.done("components");
    // Every component of `maybe` reaches the target; they start the MEC refinement.
    let (mec, num_mecs) = end_components_from(m, role, maybe.clone(), Some(comps.clone()));
    phases.done("end components");
    let mut lo: Vec<f64> = target.iter().map(|&t| if t { 1.0 } else { 0.0 }).collect();
    let mut hi: Vec<f64> = (0..n)
        .map(|q| if target[q] || maybe[q] { 1.0 } else { 0.0 })
        .collect();
    let mut mec_members: Vec<Vec<u32>> = vec![Vec::new(); num_mecs];
    for q in 0..n {
        if mec[q] != NONE {
            mec_members[mec[q] as usize].push(q as u32);
        }
    }
    let mut complete = true;
    let mut sweeps = 0u64;
    let eps = limits.epsilon;
    // One state's update from its successors' bounds (not for MEC members).
    let update = |q: u32, lo: &[f64], hi: &[f64]| -> (f64, f64) {
        match role[q as usize] {
            Role::Choose => m.edges(q).fold((0.0f64, 0.0f64), |(l, h), e| {
                let w = m.dst(e) as usize;
                (l.max(lo[w]), h.max(hi[w]))
            }),
            Role::Chance => m.edges(q).fold((0.0, 0.0), |(l, h), e| {
                let w = m.dst(e) as usize;
                let p = m.prob(q, e);
                (l + p * lo[w], h + p * hi[w])
            }),
            Role::Fixed(e) => {
                let w = m.dst(e as usize) as usize;
                (lo[w], hi[w])
            }
            Role::Win | Role::Lose => (lo[q as usize], hi[q as usize]),
        }
    };
    // A MEC's value: the best move leaving it (only choosers have such moves).
    let mec_value = |k: usize, lo: &[f64], hi: &[f64]| -> (f64, f64) {
        let mut best = (0.0f64, 0.0f64);
        for &q in &mec_members[k] {
            if role[q as usize] != Role::Choose {
                continue;
            }
            for e in m.edges(q) {
                let w = m.dst(e) as usize;
                if mec[w] != k as u32 {
                    best = (best.0.max(lo[w]), best.1.max(hi[w]));
                }
            }
        }
        best
    };
    let mut comp_mecs: Vec<u32> = Vec::new();
    let mut local = vec![NONE; n];
    for c in 0..comps.len() {
        let members = comps.of(c);
        let single = members.len() == 1;
        let cyclic = !single
            || role_edges(m, role[members[0] as usize], members[0]).any(|e| m.dst(e) == members[0]);
        if !cyclic {
            let q = members[0];
            let (l, h) = update(q, &lo, &hi);
            lo[q as usize] = l;
            hi[q as usize] = h.min(1.0);
            continue;
        }
        // Gauss–Seidel in order of distance from the component's exits, nearest first: a
        // sweep then carries the exits' values through the whole component.
        let ordered = exit_order(m, role, &comps, c, &mut local);
        let members: &[u32] = &ordered;
        comp_mecs.clear();
        comp_mecs.extend(
            members
                .iter()
                .map(|&q| mec[q as usize])
                .filter(|&k| k != NONE),
        );
        comp_mecs.sort_unstable();
        comp_mecs.dedup();
        // The component's rows, copied once into flat arrays (a product computes every
        // target on the fly, a game's probabilities go through its arena): the sweeps then
        // read memory in order.
        let rows = Rows::of(m, role, members, &mec);
        loop {
            sweeps += 1;
            let mut width = 0.0f64;
            let mut change = 0.0f64;
            for (i, &q) in rows.state.iter().enumerate() {
                let r = rows.off[i] as usize..rows.off[i + 1] as usize;
                let (l, h) = if rows.choose[i] {
                    rows.dst[r].iter().fold((0.0f64, 0.0f64), |(l, h), &w| {
                        (l.max(lo[w as usize]), h.max(hi[w as usize]))
                    })
                } else {
                    rows.dst[r.clone()]
                        .iter()
                        .zip(&rows.prob[r])
                        .fold((0.0, 0.0), |(l, h), (&w, &p)| {
                            (l + p * lo[w as usize], h + p * hi[w as usize])
                        })
                };
                // Both sequences are monotone: keep the better bound (rounding cannot undo
                // progress).
                let q = q as usize;
                let (l, h) = (l.max(lo[q]), h.min(hi[q]));
                change = change.max(l - lo[q]).max(hi[q] - h);
                lo[q] = l;
                hi[q] = h;
            }
            for &k in comp_mecs.iter() {
                let (l, h) = mec_value(k as usize, &lo, &hi);
                for &q in &mec_members[k as usize] {
                    let (l, h) = (l.max(lo[q as usize]), h.min(hi[q as usize]));
                    change = change.max(l - lo[q as usize]).max(hi[q as usize] - h);
                    lo[q as usize] = l;
                    hi[q as usize] = h;
                }
            }
            for &q in members {
                width = width.max(hi[q as usize] - lo[q as usize]);
            }
            if width <= eps || change <= 1e-15 {
                break;
            }
            if sweeps & 63 == 0 && limits.deadline.is_some_and(|d| Instant::now() > d) {
                complete = false;
                break;
            }
        }
    }
    phases.done("interval iteration");
    let bounds = Bounds {
        lo,
        hi,
        complete,
        sweeps,
    };
    let complete = bounds.complete && bounds.width() <= eps;
    Bounds { complete, ..bounds }
}

/// The rows of a component's states outside MECs, flat: a chooser's targets (it takes the
/// best), or a chance or fixed state's targets with their probabilities (the average).
struct Rows {
    state: Vec<u32>,
    choose: Vec<bool>,
    off: Vec<u32>,
    dst: Vec<u32>,
    prob: Vec<f64>,
}

impl Rows {
    fn of<M: Model + ?Sized>(m: &M, role: &[Role], members: &[u32], mec: &[u32]) -> Rows {
        let mut rows = Rows {
            state: Vec::new(),
            choose: Vec::new(),
            off: vec![0],
            dst: Vec::new(),
            prob: Vec::new(),
        };
        for &q in members {
            if mec[q as usize] != NONE {
                continue;
            }
            let r = role[q as usize];
            for e in role_edges(m, r, q) {
                rows.dst.push(m.dst(e));
                rows.prob.push(match r {
                    Role::Chance => m.prob(q, e),
                    _ => 1.0,
                });
            }
            rows.state.push(q);
            rows.choose.push(r == Role::Choose);
            rows.off.push(rows.dst.len() as u32);
        }
        rows
    }
}

/// The states that can reach `target` along the moves their roles allow (prob > 0), and
/// those from which the chooser reaches it with probability 1 (prob = 1): the classic
/// νX. μY. target ∪ {s ∈ X | a move of s (all moves of a chance state) stays in X and
/// reaches Y}, by backward breadth-first search over a predecessor index. O(rounds · E).
pub(crate) fn qualitative<M: Model + ?Sized>(
    m: &M,
    role: &[Role],
    target: &[bool],
) -> (Vec<bool>, Vec<bool>) {
    let n = m.num_states();
    // Predecessors along the moves of the non-target states.
    let mut off = vec![0u32; n + 1];
    for q in 0..n {
        if !target[q] {
            for e in role_edges(m, role[q], q as u32) {
                off[m.dst(e) as usize + 1] += 1;
            }
        }
    }
    for i in 0..n {
        off[i + 1] += off[i];
    }
    let mut fill = off.clone();
    let mut src = vec![0u32; off[n] as usize];
    for q in 0..n {
        if !target[q] {
            for e in role_edges(m, role[q], q as u32) {
                let w = m.dst(e) as usize;
                src[fill[w] as usize] = q as u32;
                fill[w] += 1;
            }
        }
    }
    drop(fill);
    let preds = |q: usize| &src[off[q] as usize..off[q + 1] as usize];
    let mut reach = target.to_vec();
    let mut queue: Vec<u32> = (0..n as u32).filter(|&q| target[q as usize]).collect();
    let mut head = 0;
    while head < queue.len() {
        let q = queue[head] as usize;
        head += 1;
        for &p in preds(q) {
            if !reach[p as usize] {
                reach[p as usize] = true;
                queue.push(p);
            }
        }
    }
    // prob1: shrink X from `reach` until the attractor inside it is all of it. Only the
    // non-target states of X are ever undecided, and the search starts from the targets
    // that have a predecessor.
    let mut x = reach.clone();
    let mut cand: Vec<u32> = (0..n as u32)
        .filter(|&q| reach[q as usize] && !target[q as usize])
        .collect();
    let frontier: Vec<u32> = (0..n as u32)
        .filter(|&q| target[q as usize] && off[q as usize] < off[q as usize + 1])
        .collect();
    // 0 unseen this round, 1 in Y, 2 refused this round (a chance state leaving X).
    let mut state = vec![0u8; n];
    loop {
        for &q in &cand {
            state[q as usize] = 0;
        }
        queue.clear();
        queue.extend_from_slice(&frontier);
        let mut head = 0;
        while head < queue.len() {
            let q = queue[head] as usize;
            head += 1;
            for &p in preds(q) {
                let pi = p as usize;
                if state[pi] != 0 || !x[pi] {
                    continue;
                }
                let ok = match role[pi] {
                    Role::Chance => m.edges(p).all(|e| x[m.dst(e) as usize]),
                    _ => true,
                };
                state[pi] = if ok { 1 } else { 2 };
                if ok {
                    queue.push(p);
                }
            }
        }
        let before = cand.len();
        cand.retain(|&q| {
            let keep = state[q as usize] == 1;
            if !keep {
                x[q as usize] = false;
            }
            keep
        });
        if cand.len() == before {
            return (reach, x);
        }
    }
}

/// The members of component `c` in breadth-first order backwards from its exits (members
/// with a move leaving the component), the others after them. `local` is scratch space of
/// one entry per state, left as it was found (all `NONE`).
fn exit_order<M: Model + ?Sized>(
    m: &M,
    role: &[Role],
    comps: &Components,
    c: usize,
    local: &mut [u32],
) -> Vec<u32> {
    let members = comps.of(c);
    let k = members.len();
    for (i, &q) in members.iter().enumerate() {
        local[q as usize] = i as u32;
    }
    // Predecessors inside the component, as CSR.
    let mut count = vec![0u32; k + 1];
    let mut exits = Vec::new();
    for &q in members {
        let mut leaves = false;
        for e in role_edges(m, role[q as usize], q) {
            let w = m.dst(e) as usize;
            if comps.comp[w] == c as u32 {
                count[local[w] as usize + 1] += 1;
            } else {
                leaves = true;
            }
        }
        if leaves {
            exits.push(local[q as usize]);
        }
    }
    for i in 0..k {
        count[i + 1] += count[i];
    }
    let mut fill = count.clone();
    let mut pred = vec![0u32; count[k] as usize];
    for &q in members {
        for e in role_edges(m, role[q as usize], q) {
            let w = m.dst(e) as usize;
            if comps.comp[w] == c as u32 {
                let j = local[w] as usize;
                pred[fill[j] as usize] = local[q as usize];
                fill[j] += 1;
            }
        }
    }
    let mut seen = vec![false; k];
    let mut order: Vec<u32> = Vec::with_capacity(k);
    for &x in &exits {
        seen[x as usize] = true;
        order.push(x);
    }
    let mut head = 0;
    while head < order.len() {
        let x = order[head] as usize;
        head += 1;
        for &p in &pred[count[x] as usize..count[x + 1] as usize] {
            if !seen[p as usize] {
                seen[p as usize] = true;
                order.push(p);
            }
        }
    }
    order.extend((0..k as u32).filter(|&x| !seen[x as usize]));
    for &q in members {
        local[q as usize] = NONE;
    }
    order.into_iter().map(|x| members[x as usize]).collect()
}

/// The chooser's best probability of visiting `hit` infinitely often (or of stopping at a
/// won terminal): reachability of the MECs that hold a state of `hit`.
pub fn max_buchi<M: Model + ?Sized>(m: &M, role: &[Role], hit: &[bool], limits: Limits) -> Bounds {
    let alive: Vec<bool> = role
        .iter()
        .map(|r| !matches!(r, Role::Win | Role::Lose))
        .collect();
    let mut phases = crate::timing::Phases::start("buchi");
    let (mec, num) = end_components(m, role, alive);
    phases.done("end components");
    let mut accepting = vec![false; num];
    for q in 0..mec.len() {
        if mec[q] != NONE && hit[q] {
            accepting[mec[q] as usize] = true;
        }
    }
    let target: Vec<bool> = (0..mec.len())
        .map(|q| role[q] == Role::Win || (mec[q] != NONE && accepting[mec[q] as usize]))
        .collect();
    max_reach(m, role, &target, limits)
}

/// The chooser's best probability of staying in `stay` from some point on (or of stopping
/// at a won terminal): reachability of the MECs inside `stay`.
pub fn max_cobuchi<M: Model + ?Sized>(
    m: &M,
    role: &[Role],
    stay: &[bool],
    limits: Limits,
) -> Bounds {
    let alive: Vec<bool> = role
        .iter()
        .zip(stay)
        .map(|(r, &s)| s && !matches!(r, Role::Win | Role::Lose))
        .collect();
    let mut phases = crate::timing::Phases::start("co-buchi");
    let (mec, _) = end_components(m, role, alive);
    phases.done("end components");
    let target: Vec<bool> = (0..mec.len())
        .map(|q| role[q] == Role::Win || mec[q] != NONE)
        .collect();
    max_reach(m, role, &target, limits)
}

/// A model given by arrays: `offsets` (per state, into `dst`/`prob`), targets, and the
/// probability of every edge (read at chance states only).
#[derive(Clone, Debug, Default)]
pub struct ExplicitModel {
    /// Edge ranges: the edges of q are `offsets[q]..offsets[q + 1]`.
    pub offsets: Vec<usize>,
    /// Target of every edge.
    pub dst: Vec<u32>,
    /// Probability of every edge.
    pub prob: Vec<f64>,
}

impl Model for ExplicitModel {
    fn num_states(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }
    fn edges(&self, q: u32) -> Range<usize> {
        self.offsets[q as usize]..self.offsets[q as usize + 1]
    }
    fn dst(&self, e: usize) -> u32 {
        self.dst[e]
    }
    fn prob(&self, _q: u32, e: usize) -> f64 {
        self.prob[e]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(rows: &[&[(u32, f64)]]) -> ExplicitModel {
        let mut m = ExplicitModel {
            offsets: vec![0],
            ..Default::default()
        };
        for row in rows {
            for &(d, p) in row.iter() {
                m.dst.push(d);
                m.prob.push(p);
            }
            m.offsets.push(m.dst.len());
        }
        m
    }

    const LIM: Limits = Limits {
        epsilon: 1e-9,
        deadline: None,
    };

    #[test]
    fn coin_reach() {
        // 0: chance ½ → 1 (target), ½ → 0 (itself): reaches 1 surely.
        let m = model(&[&[(1, 0.5), (0, 0.5)], &[]]);
        let role = [Role::Chance, Role::Win];
        let b = max_reach(&m, &role, &[false, true], LIM);
        assert!(b.complete);
        assert!((b.lo[0] - 1.0).abs() < 1e-9 && b.hi[0] >= 1.0 - 1e-12);
    }

    #[test]
    fn end_component_collapsed() {
        // 0 ↔ 1 chooser loop (an end component), 1 can exit to a coin 2: ½ goal 3, ½ sink 4.
        let m = model(&[
            &[(1, 1.0)],
            &[(0, 1.0), (2, 1.0)],
            &[(3, 0.5), (4, 0.5)],
            &[],
            &[],
        ]);
        let role = [
            Role::Choose,
            Role::Choose,
            Role::Chance,
            Role::Win,
            Role::Lose,
        ];
        let b = max_reach(&m, &role, &[false, false, false, true, false], LIM);
        assert!(b.complete, "{b:?}");
        for q in 0..3 {
            assert!(b.lo[q] <= 0.5 + 1e-12 && b.hi[q] >= 0.5 - 1e-12, "{b:?}");
            assert!(b.hi[q] - b.lo[q] <= 1e-9);
        }
    }

    #[test]
    fn buchi_and_cobuchi() {
        // 0 chooser: self-loop (in F) or to 1; 1 chance ½ → 0, ½ → 2; 2 absorbing outside F.
        let m = model(&[&[(0, 1.0), (1, 1.0)], &[(0, 0.5), (2, 0.5)], &[(2, 1.0)]]);
        let role = [Role::Choose, Role::Chance, Role::Fixed(3)];
        let f = [true, false, false];
        let b = max_buchi(&m, &role, &f, LIM);
        assert!((b.lo[0] - 1.0).abs() < 1e-9 && (b.lo[1] - 0.5).abs() < 1e-9);
        assert!(b.hi[2] == 0.0);
        let stay = [false, true, true];
        let c = max_cobuchi(&m, &role, &stay, LIM);
        assert!((c.lo[0] - 1.0).abs() < 1e-9, "{c:?}");
        assert!((c.lo[2] - 1.0).abs() < 1e-9);
    }
}
