//! Export of a Büchi game as a max-parity game in PGSolver format, readable by Spot and Oink.
//!
//! Node i is game state i. Owner 0 (player Even) is the system, owner 1 (Odd) the environment;
//! PGSolver has no random nodes, so a random state is written as the environment's: the file
//! of a 2½-player game poses the question of sure winning (`Game::adversarial`).
//! Priority 2 on accepting states, 1 elsewhere: Even wins a play iff the largest priority seen
//! infinitely often is even, i.e. iff F is visited infinitely often. PGSolver needs every node
//! to have a successor, so two sink nodes are appended: node n ("sys_dead_end", priority 1,
//! self loop) receives the system's dead ends, node n+1 ("env_dead_end", priority 2, self
//! loop) the environment's. A doomed state is lost for the system whoever owns it, so its only
//! successor is `sys_dead_end`, whether or not it has moves (see [`super::sink_of`]). The
//! sinks are always present so that node numbers are stable.
//! No `start` line is written (Spot's reader rejects it): the initial states are those of the
//! game (`Game::graph.initial`).

use super::{sink_of, Sink};
use crate::game::{Game, Player};
use std::fmt::Write as _;
use std::io::Write;

/// Write `game` in PGSolver format (see the module docs). One line per node, O(|Q| + |E|).
pub fn write_pgsolver<W: Write>(game: &Game, out: &mut W) -> std::io::Result<()> {
    let n = game.num_states();
    let g = &game.graph.graph;
    writeln!(out, "parity {};", n + 1)?;
    let mut line = String::new();
    for q in 0..n as u32 {
        line.clear();
        let prio = if game.accepting.contains(q as usize) {
            2
        } else {
            1
        };
        let owner = if game.owner(q) == Player::System {
            0
        } else {
            1
        };
        let _ = write!(line, "{q} {prio} {owner} ");
        if let Some(sink) = sink_of(game, q) {
            let _ = write!(line, "{}", sink.node(n));
        } else {
            for (i, e) in g.edges(q).enumerate() {
                if i > 0 {
                    line.push(',');
                }
                let _ = write!(line, "{}", g.dst(e));
            }
        }
        writeln!(out, "{line};")?;
    }
    let (sys, env) = (Sink::SysDeadEnd, Sink::EnvDeadEnd);
    let (s, e) = (sys.node(n), env.node(n));
    writeln!(out, "{s} 1 1 {s} \"{}\";", sys.name())?;
    writeln!(out, "{e} 2 0 {e} \"{}\";", env.name())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_doomed_state_with_moves_goes_to_the_losing_sink() {
        let mut buf = Vec::new();
        write_pgsolver(&super::super::tests::doomed_with_moves(), &mut buf).unwrap();
        let text = String::from_utf8(buf).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[1], "0 2 0 1;");
        assert_eq!(lines[2], "1 1 1 2;");
        assert_eq!(lines[3], "2 1 1 2 \"sys_dead_end\";");
    }
}
