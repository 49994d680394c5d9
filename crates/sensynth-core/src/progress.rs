//! The belief-based progress strategy f_P (the paper's Section III.A) and two relaxations.
//!
//! With allow(B) = ∩_{q∈B} allow(q):
//! - [`ProgressMode::Paper`]: Progress(B) = ∪_{q∈B} WS(q); f_P(B) is uniform over Progress(B)
//!   when B ⊆ Win₁ and Progress(B) ⊆ allow(B), undefined otherwise. The condition is pairwise
//!   (WS(q) ∈ allow(q') for all q, q' ∈ B), so the beliefs where it holds are closed under
//!   subsets.
//! - [`ProgressMode::Rank`]: let lower(q) be the actions of allow(q) that lead to a lower rank
//!   (all of allow(q) when rank(q) = 0). f_P(B) is uniform over ∪_q (lower(q) ∩ allow(B)),
//!   defined when B ⊆ Win₁ and every q ∈ B has lower(q) ∩ allow(B) ≠ ∅. Defined wherever the
//!   paper's mode is, so it never needs more sensing.
//! - [`ProgressMode::Greedy`]: the smallest action of allow(B) ∩ ∩_q lower(q), taken
//!   deterministically; defined when that set is non-empty.
//!
//! Why the almost-sure argument survives (docs/progress.md): in every mode each chosen action
//! keeps every state of B inside Win₁, and for the true state q of rank i > 0 an action of the
//! support lowers its rank with probability ≥ 1/|Σ₁| (Rank, Paper) or 1 (Greedy); environment
//! moves never raise the rank outside W₀. So from anywhere in Win₁, W₀ ⊆ F is reached within
//! m + 1 lucky choices with probability ≥ |Σ₁|^-(m+1) > 0, hence infinitely often a.s.

use crate::error::{Error, Result};
use crate::game::{Game, Player};
use crate::solve::Solution;

/// Which progress strategy f_P to use.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum ProgressMode {
    /// The paper's f_P: uniform over ∪ WS(q), defined when it lies in allow(B).
    Paper,
    /// Uniform over the allowed actions that lower some state's rank.
    Rank,
    /// One allowed action that lowers the rank of every state, deterministically.
    Greedy,
    /// The smallest action of allow(B), deterministically. Safe but *not* almost-sure
    /// winning in general: it exists to exercise the closed-loop verifier.
    Fixed,
}

impl ProgressMode {
    /// All modes.
    pub const ALL: [ProgressMode; 3] = [
        ProgressMode::Paper,
        ProgressMode::Rank,
        ProgressMode::Greedy,
    ];

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            ProgressMode::Paper => "paper",
            ProgressMode::Rank => "rank",
            ProgressMode::Greedy => "greedy",
            ProgressMode::Fixed => "fixed",
        }
    }

    /// Parse a name.
    pub fn parse(name: &str) -> Result<ProgressMode> {
        match name {
            "paper" => Ok(ProgressMode::Paper),
            "rank" => Ok(ProgressMode::Rank),
            "greedy" => Ok(ProgressMode::Greedy),
            "fixed" => Ok(ProgressMode::Fixed),
            _ => Err(Error::invalid(format!(
                "unknown progress mode '{name}' (known: paper, rank, greedy, fixed)"
            ))),
        }
    }
}

/// Per-state action bitmasks derived from a [`Solution`], for O(|B|) evaluation of f_P.
#[derive(Clone, Debug)]
pub struct ProgressTables {
    sol: Solution,
    words: usize,
    allow: Vec<u64>,
    lower: Vec<u64>,
}

impl ProgressTables {
    /// Precompute allow(q) and lower(q) for every state of the solution's game.
    pub fn new(sol: &Solution) -> ProgressTables {
        let game: &Game = sol.game();
        let n = game.num_states();
        let words = game.graph.sys_actions.len().div_ceil(64).max(1);
        let g = &game.graph.graph;
        let mut allow = vec![0u64; n * words];
        let mut lower = vec![0u64; n * words];
        for q in 0..n as u32 {
            if game.owner(q) != Player::System {
                continue;
            }
            let rq = sol.rank(q);
            for e in g.edges(q) {
                let d = g.dst(e);
                let Some(rd) = sol.rank(d) else {
                    continue; // outside Win₁
                };
                let a = g.action(e) as usize;
                allow[q as usize * words + a / 64] |= 1 << (a % 64);
                if rq.is_some_and(|r| r == 0 || rd < r) {
                    lower[q as usize * words + a / 64] |= 1 << (a % 64);
                }
            }
        }
        ProgressTables {
            sol: sol.clone(),
            words,
            allow,
            lower,
        }
    }

    /// The solution the tables were derived from.
    pub fn solution(&self) -> &Solution {
        &self.sol
    }

    /// Words per action bitmask.
    pub fn words(&self) -> usize {
        self.words
    }

    /// allow(q) as a bitmask row.
    #[inline]
    pub fn allow_row(&self, q: u32) -> &[u64] {
        self.row(&self.allow, q)
    }

    /// lower(q) as a bitmask row.
    #[inline]
    pub fn lower_row(&self, q: u32) -> &[u64] {
        self.row(&self.lower, q)
    }

    /// WS(q), `None` where undefined.
    #[inline]
    pub fn ws(&self, q: u32) -> Option<u32> {
        self.sol.strategy(q)
    }

    /// Is q in Win₁?
    #[inline]
    pub fn is_winning(&self, q: u32) -> bool {
        self.sol.is_winning(q)
    }

    #[inline]
    fn row<'a>(&self, v: &'a [u64], q: u32) -> &'a [u64] {
        &v[q as usize * self.words..(q as usize + 1) * self.words]
    }

    /// allow(B) as a bitmask, or None when B is empty.
    fn allow_of(&self, belief: &[u32]) -> Vec<u64> {
        let mut acc = vec![u64::MAX; self.words];
        for &q in belief {
            for (a, &w) in acc.iter_mut().zip(self.row(&self.allow, q)) {
                *a &= w;
            }
        }
        acc
    }

    /// allow(B) as sorted action ids.
    pub fn allowed_actions(&self, belief: &[u32]) -> Vec<u32> {
        bits_to_ids(&self.allow_of(belief))
    }

    /// Is f_P defined at B?
    pub fn is_defined(&self, belief: &[u32], mode: ProgressMode) -> bool {
        self.support(belief, mode).is_some()
    }

    /// The support of f_P(B) (the distribution is uniform over it), or None where undefined.
    pub fn support(&self, belief: &[u32], mode: ProgressMode) -> Option<Vec<u32>> {
        if self.words == 1 && mode == ProgressMode::Paper {
            return self.paper_support_one_word(belief);
        }
        self.support_by_rows(belief, mode)
    }

    /// [`ProgressTables::support`] by the definitions, for any number of actions.
    fn support_by_rows(&self, belief: &[u32], mode: ProgressMode) -> Option<Vec<u32>> {
        if belief.is_empty() || belief.iter().any(|&q| !self.is_winning(q)) {
            return None;
        }
        let allow = self.allow_of(belief);
        let mut out = vec![0u64; self.words];
        match mode {
            ProgressMode::Paper => {
                for &q in belief {
                    let a = self.ws(q)?;
                    let (w, b) = (a as usize / 64, a % 64);
                    if (allow[w] >> b) & 1 == 0 {
                        return None;
                    }
                    out[w] |= 1 << b;
                }
            }
            ProgressMode::Rank => {
                for &q in belief {
                    let mut any = false;
                    for ((o, &l), &a) in out.iter_mut().zip(self.row(&self.lower, q)).zip(&allow) {
                        let m = l & a;
                        any |= m != 0;
                        *o |= m;
                    }
                    if !any {
                        return None;
                    }
                }
            }
            ProgressMode::Fixed => {
                let first = bits_to_ids(&allow).first().copied()?;
                return Some(vec![first]);
            }
            ProgressMode::Greedy => {
                out.copy_from_slice(&allow);
                for &q in belief {
                    for (o, &l) in out.iter_mut().zip(self.row(&self.lower, q)) {
                        *o &= l;
                    }
                }
                let first = bits_to_ids(&out).first().copied()?;
                return Some(vec![first]);
            }
        }
        let ids = bits_to_ids(&out);
        if ids.is_empty() {
            None
        } else {
            Some(ids)
        }
    }
}

impl ProgressTables {
    /// [`ProgressTables::support`] in the paper's mode with at most 64 system actions, in one
    /// pass over the belief: B ⊆ Win₁, every WS(q) defined, and ∪ WS(q) ⊆ allow(B). The
    /// belief's rows are spread over large tables, so one pass of independent reads is what
    /// this costs (a decision evaluates it at every step).
    fn paper_support_one_word(&self, belief: &[u32]) -> Option<Vec<u32>> {
        let (mut allow, mut progress) = (u64::MAX, 0u64);
        for &q in belief {
            let a = self.ws(q).filter(|_| self.is_winning(q))?;
            allow &= self.allow[q as usize];
            progress |= 1 << a;
        }
        (!belief.is_empty() && progress & !allow == 0).then(|| bits_to_ids(&[progress]))
    }
}

fn bits_to_ids(words: &[u64]) -> Vec<u32> {
    let mut v = Vec::new();
    for (i, &w) in words.iter().enumerate() {
        let mut w = w;
        while w != 0 {
            v.push(i as u32 * 64 + w.trailing_zeros());
            w &= w - 1;
        }
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::game::Player;
    use crate::solve::solve_buchi;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The one-pass support of the paper's mode is the support of the definitions, on random
    /// beliefs of random solved games (states outside Win₁ included).
    #[test]
    fn the_paper_support_in_one_pass_is_the_definition() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut defined = 0;
        for round in 0..300 {
            let g = crate::testing::random_observed_game(&mut rng, 3 + round % 12, 0.6, 0..2, 3);
            let sol = solve_buchi(&g);
            let tables = ProgressTables::new(&sol);
            assert_eq!(tables.words(), 1);
            let sys: Vec<u32> = (0..g.num_states() as u32)
                .filter(|&q| g.owner(q) == Player::System)
                .collect();
            for _ in 0..20 {
                let p = rng.random_range(0.1..1.0);
                let b: Vec<u32> = sys.iter().copied().filter(|_| rng.random_bool(p)).collect();
                let want = tables.support_by_rows(&b, ProgressMode::Paper);
                defined += want.is_some() as usize;
                assert_eq!(tables.support(&b, ProgressMode::Paper), want, "{b:?}");
            }
        }
        assert!(defined > 500, "{defined}");
    }
}
