//! The exact winning strategies as finite controllers.
//!
//! [`SureController`]: memory (K, O), a knowledge set and its obligation set. At a winning
//! breakpoint (O = ∅) its choices are the moves all of whose outcomes are winning; at rank
//! r > 0 the moves all of whose outcomes have rank < r (a breakpoint is forced within r
//! steps). Any choice may be played; the play stays winning.
//!
//! [`AlmostSureController`]: memory K; its choices are Allow(K, W*), to be played uniformly.
//!
//! Both update their memory with [`step`], the knowledge game's law.

use super::almost::AlmostSure;
use super::antichain::AntichainSure;
use super::explicit::ExplicitSure;
use super::knowledge::{KnowledgeGame, Move};
use super::refine::Refinement;
use crate::error::{Error, Result};
use crate::game::{Game, Player};
use std::sync::Arc;

/// Where the ranks of a sure controller come from.
#[derive(Debug)]
pub enum SureOracle {
    /// The explicit (K, O) graph.
    Explicit(ExplicitSure),
    /// The antichain fixpoint.
    Antichain(AntichainSure),
}

impl SureOracle {
    fn rank(&self, k: &[u32], o: &[u32]) -> Option<u32> {
        match self {
            SureOracle::Explicit(e) => e.rank(k, o),
            SureOracle::Antichain(a) => a.rank(k, o),
        }
    }
}

/// Check a knowledge set from outside: non-empty, existing states, one observation.
pub fn check_knowledge(game: &Game, k: &[u32], context: &str) -> Result<Vec<u32>> {
    let mut k = k.to_vec();
    k.sort_unstable();
    k.dedup();
    let Some(&first) = k.first() else {
        return Err(Error::invalid(format!(
            "{context}: a knowledge set must hold at least one state"
        )));
    };
    for &q in &k {
        game.graph.check_state(q as i64, context)?;
    }
    let o = game.graph.obs[first as usize];
    if let Some(&q) = k.iter().find(|&&q| game.graph.obs[q as usize] != o) {
        return Err(Error::invalid(format!(
            "{context}: states {first} and {q} of the knowledge set have different observations"
        )));
    }
    Ok(k)
}

/// The memory update after `mv` (None: an environment move) with the result `obs` (the
/// observation after a physical move, 1/0 the answer of a sensing action): the outcome of
/// the knowledge game holding the states with that observation or answer. With a
/// `refinement` (sensing as observation), a sensing answer keeps the states of K and O
/// giving it, a breakpoint (O = ∅) staying one: the law of the refined game, whose
/// observation the answers reveal.
pub fn step(
    game: &Game,
    sensing: bool,
    refinement: Option<&Refinement>,
    k: &[u32],
    o: &[u32],
    mv: Option<Move>,
    obs: u32,
) -> Result<(Vec<u32>, Vec<u32>)> {
    let kg = KnowledgeGame::new(game, sensing);
    let owner = kg.owner(k);
    match (owner, mv) {
        (Player::Environment | Player::Random, Some(_)) => {
            return Err(Error::invalid(
                "step(): the knowledge set holds non-system states: not the system's turn",
            ))
        }
        (Player::System, None) => {
            return Err(Error::invalid(
                "step(): the knowledge set holds system states: not the environment's turn",
            ))
        }
        _ => {}
    }
    if let Some(m) = mv {
        if !kg.moves(k).contains(&m)
            && !matches!(m, Move::Sense(i) if sensing && (i as usize) < game.sensors.len())
        {
            return Err(Error::invalid(format!(
                "step(): {m:?} is not enabled at every state of the knowledge set"
            )));
        }
    }
    if let (Some(_), Some(Move::Sense(i))) = (refinement, mv) {
        let keep = |q: &&u32| game.sensors.is_true(i as usize, **q) == (obs != 0);
        let k2: Vec<u32> = k.iter().filter(keep).copied().collect();
        if k2.is_empty() {
            return Err(Error::ImpossibleObservation {
                belief: k.to_vec(),
                obs,
            });
        }
        return Ok((k2, o.iter().filter(keep).copied().collect()));
    }
    let outs = kg.outcomes(k, o, mv, true);
    let found = outs.into_iter().find(|(k2, _)| match mv {
        Some(Move::Sense(i)) => game.sensors.is_true(i as usize, k2[0]) == (obs != 0),
        _ => game.graph.obs[k2[0] as usize] == obs,
    });
    found.ok_or_else(|| Error::ImpossibleObservation {
        belief: k.to_vec(),
        obs,
    })
}

/// The sensors splitting `k` most evenly among those enabled on all of it (the reads that
/// close a knowledge set fastest in the worst case).
fn closing_sensors(game: &Game, k: &[u32]) -> Vec<Move> {
    let s = &game.sensors;
    let mut best = 0usize;
    let mut out = Vec::new();
    for i in 0..s.len() {
        if !k.iter().all(|&q| s.is_enabled(i, q)) {
            continue;
        }
        let t = k.iter().filter(|&&q| s.is_true(i, q)).count();
        let balance = t.min(k.len() - t);
        if balance > 0 && balance >= best {
            if balance > best {
                out.clear();
                best = balance;
            }
            out.push(Move::Sense(i as u32));
        }
    }
    out
}

/// The parts of (K, O) in each refined observation, in order of their first state.
fn blocks(r: &Refinement, k: &[u32], o: &[u32]) -> Vec<(Vec<u32>, Vec<u32>)> {
    let mut out: Vec<(u32, Vec<u32>, Vec<u32>)> = Vec::new();
    for &q in k {
        let b = r.obs[q as usize];
        match out.iter_mut().find(|(c, _, _)| *c == b) {
            Some(part) => part.1.push(q),
            None => out.push((b, vec![q], Vec::new())),
        }
    }
    for &q in o {
        let b = r.obs[q as usize];
        if let Some(part) = out.iter_mut().find(|(c, _, _)| *c == b) {
            part.2.push(q);
        }
    }
    out.into_iter().map(|(_, k, o)| (k, o)).collect()
}

/// The game a controller was solved on: the game itself, or its refinement by the sensing
/// closure (then its choices at a knowledge set spanning several refined observations are the
/// sensors that split it, and its solved data is queried once the set is closed).
#[derive(Clone, Debug)]
struct Solved {
    game: Arc<Game>,
    sensing: bool,
    refinement: Option<Arc<Refinement>>,
}

impl Solved {
    /// The knowledge game the solution lives in.
    fn kg(&self) -> KnowledgeGame<'_> {
        match &self.refinement {
            Some(r) => KnowledgeGame::refined(&self.game, r),
            None => KnowledgeGame::new(&self.game, self.sensing),
        }
    }

    /// `Some(blocks)` when `k` is a system set spanning several refined observations.
    fn open_blocks(&self, k: &[u32], o: &[u32]) -> Option<Vec<(Vec<u32>, Vec<u32>)>> {
        let r = self.refinement.as_ref()?;
        (!r.is_closed(k)).then(|| blocks(r, k, o))
    }

    fn step(
        &self,
        k: &[u32],
        o: &[u32],
        mv: Option<Move>,
        obs: u32,
    ) -> Result<(Vec<u32>, Vec<u32>)> {
        step(
            &self.game,
            self.sensing,
            self.refinement.as_deref(),
            k,
            o,
            mv,
            obs,
        )
    }
}

/// The sure-winning controller over (K, O).
#[derive(Clone, Debug)]
pub struct SureController {
    solved: Solved,
    oracle: Arc<SureOracle>,
}

impl SureController {
    /// A controller over `oracle`'s ranks, computed on `game` (refined by `refinement` when
    /// sensing was reduced to observation).
    pub fn new(
        game: Arc<Game>,
        sensing: bool,
        refinement: Option<Arc<Refinement>>,
        oracle: SureOracle,
    ) -> SureController {
        SureController {
            solved: Solved {
                game,
                sensing,
                refinement,
            },
            oracle: Arc::new(oracle),
        }
    }

    /// The game.
    pub fn game(&self) -> &Arc<Game> {
        &self.solved.game
    }

    /// May the controller sense?
    pub fn sensing(&self) -> bool {
        self.solved.sensing
    }

    /// Was sensing reduced to observation (every informative sensor read before acting)?
    pub fn sensing_reduced(&self) -> bool {
        self.solved.refinement.is_some()
    }

    /// The rank of (K, O), None if losing (with reduced sensing, of a set spanning several
    /// refined observations: the largest rank of its parts).
    pub fn rank(&self, k: &[u32], o: &[u32]) -> Option<u32> {
        match self.solved.open_blocks(k, o) {
            Some(parts) => parts
                .iter()
                .map(|(k, o)| self.oracle.rank(k, o))
                .try_fold(0, |m, r| r.map(|r| m.max(r))),
            None => self.oracle.rank(k, o),
        }
    }

    /// Is (K₀, K₀ \ F) winning for every initial knowledge set?
    pub fn initial_winning(&self) -> bool {
        self.solved
            .kg()
            .initial()
            .iter()
            .all(|(k, o)| self.rank(k, o).is_some())
    }

    /// The winning moves at (K, O) of a system turn (see the module docs); empty where
    /// (K, O) is losing.
    pub fn choices(&self, k: &[u32], o: &[u32]) -> Vec<Move> {
        let kg = self.solved.kg();
        if kg.owner(k) != Player::System {
            return Vec::new();
        }
        let Some(r) = self.rank(k, o) else {
            return Vec::new();
        };
        if self.solved.open_blocks(k, o).is_some() {
            return closing_sensors(&self.solved.game, k);
        }
        kg.moves(k)
            .into_iter()
            .filter(|&m| {
                kg.outcomes(k, o, Some(m), true)
                    .iter()
                    .all(|(k2, o2)| match self.rank(k2, o2) {
                        Some(r2) => r == 0 || r2 < r,
                        None => false,
                    })
            })
            .collect()
    }

    /// The memory after `mv` with its result (see [`step`]).
    pub fn step(
        &self,
        k: &[u32],
        o: &[u32],
        mv: Option<Move>,
        obs: u32,
    ) -> Result<(Vec<u32>, Vec<u32>)> {
        self.solved.step(k, o, mv, obs)
    }
}

/// The almost-sure controller over K.
#[derive(Clone, Debug)]
pub struct AlmostSureController {
    solved: Solved,
    sol: Arc<AlmostSure>,
}

impl AlmostSureController {
    /// A controller over a solved knowledge graph (of `game` refined by `refinement` when
    /// sensing was reduced to observation).
    pub fn new(
        game: Arc<Game>,
        sensing: bool,
        refinement: Option<Arc<Refinement>>,
        sol: Arc<AlmostSure>,
    ) -> AlmostSureController {
        AlmostSureController {
            solved: Solved {
                game,
                sensing,
                refinement,
            },
            sol,
        }
    }

    /// The game.
    pub fn game(&self) -> &Arc<Game> {
        &self.solved.game
    }

    /// May the controller sense?
    pub fn sensing(&self) -> bool {
        self.solved.sensing
    }

    /// Was sensing reduced to observation (every informative sensor read before acting)?
    pub fn sensing_reduced(&self) -> bool {
        self.solved.refinement.is_some()
    }

    /// Is K in the almost-sure winning fixpoint (with reduced sensing, every part of K in
    /// its own refined observation)?
    pub fn is_winning(&self, k: &[u32]) -> bool {
        let kg = self.solved.kg();
        match self.solved.open_blocks(k, &[]) {
            Some(parts) => parts.iter().all(|(k, _)| self.sol.is_winning_in(&kg, k)),
            None => self.sol.is_winning_in(&kg, k),
        }
    }

    /// Is every initial knowledge set winning?
    pub fn initial_winning(&self) -> bool {
        self.solved
            .kg()
            .initial()
            .iter()
            .all(|(k, _)| self.is_winning(k))
    }

    /// Allow(K, W*), to be played uniformly (with reduced sensing, at a set spanning several
    /// refined observations, the sensors that split it most evenly).
    pub fn choices(&self, k: &[u32]) -> Vec<Move> {
        if self.solved.game.owner(k[0]) == Player::System
            && self.solved.open_blocks(k, &[]).is_some()
        {
            return if self.is_winning(k) {
                closing_sensors(&self.solved.game, k)
            } else {
                Vec::new()
            };
        }
        self.sol.allowed(k).to_vec()
    }

    /// The memory after `mv` with its result (see [`step`]; the obligation set only
    /// follows along).
    pub fn step(
        &self,
        k: &[u32],
        o: &[u32],
        mv: Option<Move>,
        obs: u32,
    ) -> Result<(Vec<u32>, Vec<u32>)> {
        self.solved.step(k, o, mv, obs)
    }
}
