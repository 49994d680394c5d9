//! An independent check of a [`Solution`]: what it claims about the winning side, read off the
//! game edge by edge without reusing the solver.
//!
//! Checked: Win₁ is closed under environment moves; every system state of Win₁ has a WS move
//! that stays in Win₁; ranks are defined exactly on Win₁ with rank 0 exactly on F ∩ Win₁; WS
//! strictly lowers the rank outside W₀ and every environment move does too; `allowed` is
//! exactly the set of edges into Win₁; the complement of Win₁ is closed under system moves and
//! every environment state there has a move staying outside (or is doomed: lost by definition). Together: WS is sure-winning from
//! Win₁ (no cycle under WS avoids F, and no play leaves Win₁).

use crate::game::{Game, Player};
use crate::solve::{Solution, NO_ACTION, NO_RANK};

/// Return the first violated property, if any.
pub fn verify_solution(game: &Game, sol: &Solution) -> Result<(), String> {
    let g = &game.graph.graph;
    for q in 0..game.num_states() as u32 {
        let qi = q as usize;
        let win = sol.win.contains(qi);
        let r = sol.rank[qi];
        if win != (r != NO_RANK) {
            return Err(format!("state {q}: rank {r} but winning={win}"));
        }
        if win && game.is_doomed(q) {
            return Err(format!("doomed state {q} is in Win1"));
        }
        if win && (r == 0) != game.accepting.contains(qi) {
            return Err(format!(
                "state {q}: rank 0 must be exactly the accepting winning states"
            ));
        }
        for e in g.edges(q) {
            if sol.allowed.contains(e) != sol.win.contains(g.dst(e) as usize) {
                return Err(format!(
                    "state {q}: edge {e} allowed flag disagrees with Win1"
                ));
            }
        }
        match (game.owner(q), win) {
            (Player::System, true) => {
                let a = sol.strategy[qi];
                if a == NO_ACTION {
                    return Err(format!("system state {q} in Win1 has no strategy action"));
                }
                let Some(d) = game.successor(q, a) else {
                    return Err(format!(
                        "system state {q}: strategy action {a} is not enabled"
                    ));
                };
                if !sol.win.contains(d as usize) {
                    return Err(format!("system state {q}: strategy leaves Win1"));
                }
                if r > 0 && sol.rank[d as usize] >= r {
                    return Err(format!(
                        "system state {q}: strategy does not lower rank {r}"
                    ));
                }
            }
            (Player::Environment, true) => {
                for e in g.edges(q) {
                    let d = g.dst(e) as usize;
                    if !sol.win.contains(d) {
                        return Err(format!("environment state {q} can leave Win1"));
                    }
                    if r > 0 && sol.rank[d] >= r {
                        return Err(format!(
                            "environment state {q}: a move does not lower rank {r}"
                        ));
                    }
                }
            }
            (Player::System, false) => {
                if sol.strategy[qi] != NO_ACTION {
                    return Err(format!(
                        "system state {q} outside Win1 has a strategy action"
                    ));
                }
                if g.edges(q).any(|e| sol.win.contains(g.dst(e) as usize)) {
                    return Err(format!("system state {q} outside Win1 can move into Win1"));
                }
            }
            (Player::Environment, false) => {
                if !game.is_doomed(q) && !g.edges(q).any(|e| !sol.win.contains(g.dst(e) as usize)) {
                    return Err(format!(
                        "environment state {q} outside Win1 cannot stay outside"
                    ));
                }
            }
        }
    }
    Ok(())
}
