//! File formats written by the core.
//!
//! Both game exports (PGSolver and HOA) need every node to have a successor and must agree
//! with [`crate::solve::solve_buchi`] on who wins, so they share one rule for the nodes that
//! the game itself leaves without a usable move: [`sink_of`].

pub mod hoa;
pub mod pgsolver;

use crate::game::{Game, Player};

/// One of the two sink nodes appended after the game's states by the exports.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Sink {
    /// Node n, lost for the system: receives the system's dead ends and every doomed state.
    SysDeadEnd,
    /// Node n+1, won by the system: receives the environment's dead ends.
    EnvDeadEnd,
}

impl Sink {
    /// Node number of the sink in a game of `num_states` states.
    pub fn node(self, num_states: usize) -> usize {
        match self {
            Sink::SysDeadEnd => num_states,
            Sink::EnvDeadEnd => num_states + 1,
        }
    }

    /// The name written for the sink.
    pub fn name(self) -> &'static str {
        match self {
            Sink::SysDeadEnd => "sys_dead_end",
            Sink::EnvDeadEnd => "env_dead_end",
        }
    }
}

/// The sink that replaces all moves of `q`, or `None` if `q` keeps its own edges.
///
/// A doomed state is lost for the system whoever owns it, so it goes to
/// [`Sink::SysDeadEnd`] whatever its moves (keeping them would let the parity solver find a
/// win through it). Otherwise a state with no move is lost by its owner.
pub fn sink_of(game: &Game, q: u32) -> Option<Sink> {
    if game.is_doomed(q) {
        return Some(Sink::SysDeadEnd);
    }
    if game.graph.graph.degree(q) > 0 {
        return None;
    }
    Some(match game.owner(q) {
        // A random state always moves unless doomed (validated): lost like the system's.
        Player::System | Player::Random => Sink::SysDeadEnd,
        Player::Environment => Sink::EnvDeadEnd,
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use crate::game::{Game, Player, Sensors, TurnGraph};
    use crate::StateSet;

    /// 0 (system, in F) -a-> 1 (environment, doomed) -x-> 0: lost everywhere, yet won by
    /// the system if the doomed state kept its move.
    pub(crate) fn doomed_with_moves() -> Game {
        let graph = TurnGraph::new(
            vec![Player::System, Player::Environment],
            vec![0, 1],
            &[0],
            &[0, 1],
            &[0, 0],
            &[1, 0],
            vec!["a".into()],
            vec!["x".into()],
        )
        .unwrap();
        let mut acc = StateSet::new(2);
        acc.insert(0);
        let mut doomed = StateSet::new(2);
        doomed.insert(1);
        Game::new(graph, acc, Sensors::none(2))
            .unwrap()
            .with_doomed(doomed)
            .unwrap()
    }

    #[test]
    fn doomed_states_and_dead_ends_get_their_sinks() {
        let g = doomed_with_moves();
        assert_eq!(super::sink_of(&g, 0), None);
        assert_eq!(super::sink_of(&g, 1), Some(super::Sink::SysDeadEnd));
        assert!(!crate::solve::solve_buchi(&std::sync::Arc::new(g)).is_winning(0));
    }
}
