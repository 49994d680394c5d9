//! The arena M = ⟨S, Σ₁ ∪ Σ₂, δ, S₀, AP, L⟩: a turn graph whose states carry atomic
//! propositions, plus the sensing actions defined over its states.

use super::{Predicates, Sensors, TurnGraph};
use crate::error::{Error, Result};
use crate::stateset::StateSet;
use std::sync::Arc;

/// A labelled turn-based transition system.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Arena {
    /// Turn structure.
    pub graph: TurnGraph,
    /// Atomic proposition names.
    pub props: Vec<String>,
    /// Row-major label bits: `words` u64 words per state.
    labels: Vec<u64>,
    words: usize,
    /// Named predicates (state masks that are not propositions).
    pub predicates: Predicates,
    /// Sensing actions over arena states.
    pub sensors: Sensors,
    /// Display names of the states, if given.
    pub state_names: Option<Arc<Vec<String>>>,
}

impl Arena {
    /// Build from a turn graph and one mask per proposition (names distinct, masks over the
    /// states). Predicates and state names start empty.
    pub fn new(
        graph: TurnGraph,
        props: Vec<(String, StateSet)>,
        sensors: Sensors,
    ) -> Result<Arena> {
        let n = graph.num_states();
        let k = props.len();
        super::spec::check_unique("proposition", props.iter().map(|(p, _)| p.as_str()))?;
        sensors.check(n)?;
        let words = k.div_ceil(64).max(1);
        let mut bits = vec![0u64; n * words];
        for (p, (name, mask)) in props.iter().enumerate() {
            if mask.universe() != n {
                return Err(Error::LengthMismatch {
                    what: format!("mask of proposition '{name}'"),
                    expected: n,
                    got: mask.universe(),
                });
            }
            for s in mask.iter() {
                bits[s as usize * words + p / 64] |= 1 << (p % 64);
            }
        }
        Ok(Arena {
            graph,
            props: props.into_iter().map(|(p, _)| p).collect(),
            labels: bits,
            words,
            predicates: Predicates::default(),
            sensors,
            state_names: None,
        })
    }

    /// The mask of a proposition or predicate.
    pub fn mask(&self, name: &str) -> Result<StateSet> {
        if let Some(m) = self.predicates.get(name) {
            return Ok(m.clone());
        }
        match self.props.iter().position(|p| p == name) {
            Some(p) => Ok(StateSet::from_ids(
                self.num_states(),
                (0..self.num_states() as u32).filter(|&s| self.holds(s, p)),
            )),
            None => Err(Error::unknown_name(
                "predicate()",
                "proposition or predicate",
                name,
                self.mask_names().iter().map(|s| s.as_str()),
            )),
        }
    }

    /// Propositions, then predicates.
    pub fn mask_names(&self) -> Vec<String> {
        self.props
            .iter()
            .cloned()
            .chain(self.predicates.names().map(String::from))
            .collect()
    }

    /// Display name of state `s`.
    pub fn state_name(&self, s: u32) -> String {
        match &self.state_names {
            Some(n) => n[s as usize].clone(),
            None => s.to_string(),
        }
    }

    /// Number of states.
    pub fn num_states(&self) -> usize {
        self.graph.num_states()
    }

    /// Does proposition `p` hold at `s`?
    #[inline]
    pub fn holds(&self, s: u32, p: usize) -> bool {
        (self.labels[s as usize * self.words + p / 64] >> (p % 64)) & 1 == 1
    }

    /// Index of proposition `name`, or an error naming the known ones.
    pub fn prop_index(&self, name: &str) -> Result<usize> {
        self.props
            .iter()
            .position(|p| p == name)
            .ok_or_else(|| Error::UnknownProposition {
                name: name.into(),
                known: self.props.join(", "),
            })
    }
}

/// An arena given as two components that move in turn: the system's component has `R`
/// states and moves by `sys_next[r·|Σ₁| + a]`, the environment's has `K` states and moves by
/// `env_next[w·|Σ₂| + b]` (`None`: not enabled). Arena state `turn·R·K + r·K + w` is the
/// system's turn (turn 0) or the environment's (turn 1) with the components in `r` and `w`;
/// a system move changes `r` and hands the turn over, an environment move changes `w`. This is
/// the robot-against-environment shape of the gridworld, built straight into CSR form (rows
/// come out sorted, nothing to validate per edge).
#[derive(Clone, Debug)]
pub struct Components {
    /// Number of system component states R.
    pub num_sys: usize,
    /// Number of environment component states K.
    pub num_env: usize,
    /// System moves, R × |Σ₁| row-major.
    pub sys_next: Vec<Option<u32>>,
    /// Environment moves, K × |Σ₂| row-major.
    pub env_next: Vec<Option<u32>>,
    /// System action names.
    pub sys_actions: Vec<String>,
    /// Environment action names.
    pub env_actions: Vec<String>,
    /// Who moves the environment's component: [`Player::Environment`] (an adversary) or
    /// [`Player::Random`] (uniformly at random over its enabled moves).
    pub env_owner: super::Player,
}

impl Components {
    /// The turn graph of the components with the given observations and initial states.
    pub fn turn_graph(self, obs: Vec<u32>, initial: &[u32]) -> Result<TurnGraph> {
        use super::{check_observations, Player};
        let (r, k) = (self.num_sys, self.num_env);
        let (na, nb) = (self.sys_actions.len(), self.env_actions.len());
        for (what, table, rows, cols, bound) in [
            ("system moves", &self.sys_next, r, na, r),
            ("environment moves", &self.env_next, k, nb, k),
        ] {
            if table.len() != rows * cols {
                return Err(Error::LengthMismatch {
                    what: format!("{what} table"),
                    expected: rows * cols,
                    got: table.len(),
                });
            }
            if let Some(bad) = table.iter().flatten().find(|&&t| t as usize >= bound) {
                return Err(Error::UnknownState {
                    context: format!("{what} table"),
                    id: *bad as i64,
                    num_states: bound,
                });
            }
        }
        let n = 2 * r * k;
        super::check_state_count(n, obs.len())?;
        // The tables without the action names: the graph keeps them for its reverse index.
        let tables = Arc::new(Components {
            sys_actions: Vec::new(),
            env_actions: Vec::new(),
            ..self.clone()
        });
        let graph = self.rows()?.with_components(tables);
        if self.env_owner == Player::System {
            return Err(Error::invalid(
                "components: the environment's component cannot be owned by the system",
            ));
        }
        let mut owner = vec![Player::System; n];
        owner[r * k..].fill(self.env_owner);
        check_observations(&owner, &obs)?;
        let init = super::initial_states(initial, n)?;
        let g = TurnGraph {
            owner,
            obs,
            initial: init,
            graph,
            sys_actions: self.sys_actions,
            env_actions: self.env_actions,
            prob: None,
            num_random: if self.env_owner == Player::Random {
                r * k
            } else {
                0
            },
        };
        g.check_random_moves(None)?;
        Ok(g)
    }

    /// The rows of [`Components::turn_graph`]: system state (x, w) (id x·K + w) moves by
    /// `sys_next[x]` to the environment's (x', w), environment state (x, w) (id R·K + x·K + w)
    /// by `env_next[w]` to the system's (x, w'). Every row's offset follows from the degrees
    /// of the two tables, so the rows are written in parallel over ranges of x.
    fn rows(&self) -> Result<super::Csr> {
        let (r, k) = (self.num_sys, self.num_env);
        let (na, nb) = (self.sys_actions.len(), self.env_actions.len());
        let degree = |row: &[Option<u32>]| row.iter().filter(|t| t.is_some()).count() as u64;
        let deg_sys: Vec<u64> = (0..r)
            .map(|x| degree(&self.sys_next[x * na..(x + 1) * na]))
            .collect();
        let deg_env: Vec<u64> = (0..k)
            .map(|w| degree(&self.env_next[w * nb..(w + 1) * nb]))
            .collect();
        let mut before_sys = Vec::with_capacity(r + 1);
        before_sys.push(0u64);
        for &d in &deg_sys {
            before_sys.push(before_sys.last().copied().unwrap_or(0) + d);
        }
        let mut before_env = Vec::with_capacity(k + 1);
        before_env.push(0u64);
        for &d in &deg_env {
            before_env.push(before_env.last().copied().unwrap_or(0) + d);
        }
        let (sys_edges, env_row) = (before_sys[r] * k as u64, before_env[k]);
        let m = sys_edges + r as u64 * env_row;
        if m >= u32::MAX as u64 {
            return Err(Error::BudgetExceeded {
                what: "number of edges".into(),
                limit: u32::MAX as u64,
            });
        }
        let n = 2 * r * k;
        let (mut offsets, mut action, mut dst) = (
            vec![0u32; n + 1],
            vec![0u32; m as usize],
            vec![0u32; m as usize],
        );
        let xs = x_ranges(r, m);
        std::thread::scope(|scope| {
            // Ranges of the system rows, then of the environment rows, in id order.
            let (sys_off, env_off) = offsets[1..].split_at_mut(r * k);
            let (sys_act, env_act) = action.split_at_mut(sys_edges as usize);
            let (sys_dst, env_dst) = dst.split_at_mut(sys_edges as usize);
            let (mut so, mut sa, mut sd) = (sys_off, sys_act, sys_dst);
            let (mut eo, mut ea, mut ed) = (env_off, env_act, env_dst);
            for &(x0, x1) in &xs {
                let len_s = ((before_sys[x1] - before_sys[x0]) * k as u64) as usize;
                let len_e = (x1 - x0) * env_row as usize;
                let (o1, o2) = std::mem::take(&mut so).split_at_mut((x1 - x0) * k);
                let (a1, a2) = std::mem::take(&mut sa).split_at_mut(len_s);
                let (d1, d2) = std::mem::take(&mut sd).split_at_mut(len_s);
                (so, sa, sd) = (o2, a2, d2);
                let (p1, p2) = std::mem::take(&mut eo).split_at_mut((x1 - x0) * k);
                let (b1, b2) = std::mem::take(&mut ea).split_at_mut(len_e);
                let (e1, e2) = std::mem::take(&mut ed).split_at_mut(len_e);
                (eo, ea, ed) = (p2, b2, e2);
                let (before_sys, deg_sys, deg_env, this) = (&before_sys, &deg_sys, &deg_env, self);
                scope.spawn(move || {
                    let mut i = 0usize;
                    let mut off = before_sys[x0] * k as u64;
                    for x in x0..x1 {
                        let row = &this.sys_next[x * na..(x + 1) * na];
                        for w in 0..k {
                            for (a, x2) in row.iter().enumerate() {
                                if let Some(x2) = *x2 {
                                    a1[i] = a as u32;
                                    d1[i] = (r * k + x2 as usize * k + w) as u32;
                                    i += 1;
                                }
                            }
                            off += deg_sys[x];
                            o1[(x - x0) * k + w] = off as u32;
                        }
                    }
                    let mut i = 0usize;
                    let mut off = sys_edges + x0 as u64 * env_row;
                    for x in x0..x1 {
                        for w in 0..k {
                            let row = &this.env_next[w * nb..(w + 1) * nb];
                            for (b, w2) in row.iter().enumerate() {
                                if let Some(w2) = *w2 {
                                    b1[i] = b as u32;
                                    e1[i] = (x * k + w2 as usize) as u32;
                                    i += 1;
                                }
                            }
                            off += deg_env[w];
                            p1[(x - x0) * k + w] = off as u32;
                        }
                    }
                });
            }
        });
        Ok(super::Csr::from_parts(offsets, action, dst))
    }

    /// The reverse index of [`Components::turn_graph`]'s graph, from the tables: the
    /// predecessors of system state (x, w) are the environment states (x, w') with a move
    /// w' → w, those of environment state (x', w) the system states (x, w) with a move
    /// x → x'; one per move, sorted by source (as [`super::Csr::reverse`] lists them), and
    /// written in parallel over ranges of x.
    pub(crate) fn reverse(&self) -> (Vec<u32>, Vec<u32>) {
        let (r, k) = (self.num_sys, self.num_env);
        let (na, nb) = (self.sys_actions_len(), self.env_actions_len());
        // Sources of each component move, by target, with multiplicity, sorted.
        let inverse = |table: &[Option<u32>], rows: usize, cols: usize, targets: usize| {
            let mut inv: Vec<Vec<u32>> = vec![Vec::new(); targets];
            for x in 0..rows {
                for t in table[x * cols..(x + 1) * cols].iter().flatten() {
                    inv[*t as usize].push(x as u32);
                }
            }
            inv
        };
        let into_env = inverse(&self.env_next, k, nb, k); // w → [w']
        let into_sys = inverse(&self.sys_next, r, na, r); // x' → [x]
        let prefix = |inv: &[Vec<u32>]| {
            let mut p = Vec::with_capacity(inv.len() + 1);
            p.push(0u64);
            for l in inv {
                p.push(p.last().copied().unwrap_or(0) + l.len() as u64);
            }
            p
        };
        let (pe, ps) = (prefix(&into_env), prefix(&into_sys));
        let (env_moves, sys_part) = (pe[k], r as u64 * pe[k]);
        let m = (sys_part + ps[r] * k as u64) as usize;
        let n = 2 * r * k;
        let mut offsets = vec![0u32; n + 1];
        let mut src = vec![0u32; m];
        let xs = x_ranges(r, m as u64);
        std::thread::scope(|scope| {
            let (sys_off, env_off) = offsets[1..].split_at_mut(r * k);
            let (sys_src, env_src) = src.split_at_mut(sys_part as usize);
            let (mut so, mut ss) = (sys_off, sys_src);
            let (mut eo, mut es) = (env_off, env_src);
            for &(x0, x1) in &xs {
                let len_s = (x1 - x0) * env_moves as usize;
                let len_e = ((ps[x1] - ps[x0]) * k as u64) as usize;
                let (o1, o2) = std::mem::take(&mut so).split_at_mut((x1 - x0) * k);
                let (s1, s2) = std::mem::take(&mut ss).split_at_mut(len_s);
                (so, ss) = (o2, s2);
                let (p1, p2) = std::mem::take(&mut eo).split_at_mut((x1 - x0) * k);
                let (e1, e2) = std::mem::take(&mut es).split_at_mut(len_e);
                (eo, es) = (p2, e2);
                let (into_env, into_sys, ps) = (&into_env, &into_sys, &ps);
                scope.spawn(move || {
                    let (mut i, mut off) = (0usize, x0 as u64 * env_moves);
                    for x in x0..x1 {
                        for (w, from) in into_env.iter().enumerate() {
                            for &w2 in from {
                                s1[i] = (r * k + x * k + w2 as usize) as u32;
                                i += 1;
                            }
                            off += from.len() as u64;
                            o1[(x - x0) * k + w] = off as u32;
                        }
                    }
                    let (mut i, mut off) = (0usize, sys_part + ps[x0] * k as u64);
                    for (x2, from) in into_sys.iter().enumerate().take(x1).skip(x0) {
                        for w in 0..k {
                            for &x in from {
                                e1[i] = (x as usize * k + w) as u32;
                                i += 1;
                            }
                            off += from.len() as u64;
                            p1[(x2 - x0) * k + w] = off as u32;
                        }
                    }
                });
            }
        });
        (offsets, src)
    }

    fn sys_actions_len(&self) -> usize {
        self.sys_next.len() / self.num_sys.max(1)
    }

    fn env_actions_len(&self) -> usize {
        self.env_next.len() / self.num_env.max(1)
    }
}

/// Ranges of the system component's states x, one per thread, for a pass over `m` edges
/// (one range below the size at which splitting pays).
fn x_ranges(r: usize, m: u64) -> Vec<(usize, usize)> {
    let threads = if m < 1 << 18 {
        1
    } else {
        crate::parallel::threads()
    };
    let per = r.div_ceil(threads).max(1);
    (0..r.div_ceil(per))
        .map(|t| (t * per, ((t + 1) * per).min(r)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::game::Csr;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The reverse index from the tables against the counting sort over the edges, on random
    /// components, some past the size of the parallel passes.
    #[test]
    fn component_reverse_is_the_counting_sort() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for round in 0..40 {
            let (r, k) = if round < 36 {
                (rng.random_range(1..12), rng.random_range(1..9))
            } else {
                (rng.random_range(300..500), rng.random_range(200..300))
            };
            let (na, nb) = (rng.random_range(1..5), rng.random_range(1..4));
            let mut table = |rows: usize, cols: usize, bound: usize| -> Vec<Option<u32>> {
                (0..rows * cols)
                    .map(|_| {
                        rng.random_bool(0.7)
                            .then(|| rng.random_range(0..bound as u32))
                    })
                    .collect()
            };
            let comp = Components {
                num_sys: r,
                num_env: k,
                sys_next: table(r, na, r),
                env_next: table(k, nb, k),
                sys_actions: (0..na).map(|a| format!("a{a}")).collect(),
                env_actions: (0..nb).map(|b| format!("b{b}")).collect(),
                env_owner: crate::game::Player::Environment,
            };
            let n = 2 * r * k;
            let obs = (0..n as u32)
                .map(|q| (q >= (r * k) as u32) as u32)
                .collect();
            let tg = comp.turn_graph(obs, &[0]).unwrap();
            let g = &tg.graph;
            let plain = Csr::from_parts(
                g.offsets().to_vec(),
                g.actions().to_vec(),
                g.targets().to_vec(),
            );
            let (fast, slow) = (g.reverse(), plain.reverse());
            for q in 0..n as u32 {
                assert_eq!(
                    fast.preds_of(q),
                    slow.preds_of(q),
                    "round {round}: state {q}"
                );
            }
        }
    }
}
