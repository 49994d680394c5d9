//! Export of a Büchi game as a max-parity game in PGSolver format, readable by Spot and Oink.
//!
//! Node i is game state i. Owner 0 (player Even) is the system, owner 1 (Odd) the environment.
//! Priority 2 on accepting states, 1 elsewhere: Even wins a play iff the largest priority seen
//! infinitely often is even, i.e. iff F is visited infinitely often. PGSolver needs every node
//! to have a successor, so two sink nodes are appended: node n ("sys_dead_end", priority 1,
//! self loop) receives the system's dead ends, node n+1 ("env_dead_end", priority 2, self
//! loop) the environment's, and doomed states go to `sys_dead_end` whoever owns them. The
//! sinks are always present so that node numbers are stable.
//! No `start` line is written (Spot's reader rejects it): the initial states are those of the
//! game (`Game::graph.initial`).

use crate::game::{Game, Player};
use std::io::Write;

/// Write `game` in PGSolver format.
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
        use std::fmt::Write as _;
        let _ = write!(line, "{q} {prio} {owner} ");
        if g.degree(q) == 0 {
            // A doomed state is lost for the system whoever owns it.
            let sink = if owner == 0 || game.is_doomed(q) {
                n
            } else {
                n + 1
            };
            let _ = write!(line, "{sink}");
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
    writeln!(out, "{n} 1 1 {n} \"sys_dead_end\";")?;
    writeln!(out, "{} 2 0 {} \"env_dead_end\";", n + 1, n + 1)?;
    Ok(())
}
