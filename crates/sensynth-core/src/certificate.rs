//! The certificate check of a [`Solution`]: what it claims about the winning side, read off the
//! game edge by edge without reusing the solver.
//!
//! Checked: Win₁ is closed under environment and random moves; every system state of Win₁ has
//! a WS move that stays in Win₁; ranks are defined exactly on Win₁ with rank 0 exactly on
//! F ∩ Win₁; outside W₀, WS strictly lowers the rank, every environment move does too, and
//! some move of every random state does; `allowed` is exactly the set of edges into Win₁; the
//! complement of Win₁ is closed under system moves and every environment or random state there
//! has a move staying outside (or is doomed: lost by definition). Together: WS is
//! sure-winning from Win₁ when no state is random (no cycle under WS avoids F, and no play
//! leaves Win₁), and almost-sure winning otherwise (no play leaves Win₁, and from every state
//! F is reached within m moves with probability at least p_min^m, whatever the environment
//! does, so it is visited infinitely often with probability 1).

use crate::game::{Game, Player};
use crate::solve::Solution;

/// Check `sol` against its game; the first violated property, if any.
pub fn check_solution(sol: &Solution) -> Result<(), String> {
    let game: &Game = sol.game();
    let g = &game.graph.graph;
    // Ranks outside Win₁ compare as infinite.
    let rank = |q: u32| sol.rank(q).unwrap_or(u32::MAX);
    for q in 0..game.num_states() as u32 {
        let qi = q as usize;
        let win = sol.win.contains(qi);
        if win != sol.rank(q).is_some() {
            return Err(format!(
                "state {q}: rank {:?} but winning={win}",
                sol.rank(q)
            ));
        }
        let r = rank(q);
        if win && game.is_doomed(q) {
            return Err(format!("doomed state {q} is in Win1"));
        }
        if win && (r == 0) != game.accepting.contains(qi) {
            return Err(format!(
                "state {q}: rank 0 must be exactly the accepting winning states"
            ));
        }
        for (e, _, d) in g.out(q) {
            if sol.allowed.contains(e) != sol.win.contains(d as usize) {
                return Err(format!(
                    "state {q}: edge {e} allowed flag disagrees with Win1"
                ));
            }
        }
        match (game.owner(q), win) {
            (Player::System, true) => {
                let Some(a) = sol.strategy(q) else {
                    return Err(format!("system state {q} in Win1 has no strategy action"));
                };
                let Some(d) = game.successor(q, a) else {
                    return Err(format!(
                        "system state {q}: strategy action {a} is not enabled"
                    ));
                };
                if !sol.win.contains(d as usize) {
                    return Err(format!("system state {q}: strategy leaves Win1"));
                }
                if r > 0 && rank(d) >= r {
                    return Err(format!(
                        "system state {q}: strategy does not lower rank {r}"
                    ));
                }
            }
            (Player::Environment, true) => {
                for (_, _, d) in g.out(q) {
                    let d = d as usize;
                    if !sol.win.contains(d) {
                        return Err(format!("environment state {q} can leave Win1"));
                    }
                    if r > 0 && rank(d as u32) >= r {
                        return Err(format!(
                            "environment state {q}: a move does not lower rank {r}"
                        ));
                    }
                }
            }
            (Player::Random, true) => {
                if g.out(q).any(|(_, _, d)| !sol.win.contains(d as usize)) {
                    return Err(format!("random state {q} can leave Win1"));
                }
                if r > 0 && !g.out(q).any(|(_, _, d)| rank(d) < r) {
                    return Err(format!("random state {q}: no move lowers rank {r}"));
                }
            }
            (Player::System, false) => {
                if sol.strategy(q).is_some() {
                    return Err(format!(
                        "system state {q} outside Win1 has a strategy action"
                    ));
                }
                // A doomed state is lost whatever its moves (an explicit game may give it some).
                if !game.is_doomed(q) && g.out(q).any(|(_, _, d)| sol.win.contains(d as usize)) {
                    return Err(format!("system state {q} outside Win1 can move into Win1"));
                }
            }
            (p @ (Player::Environment | Player::Random), false) => {
                if !game.is_doomed(q) && !g.out(q).any(|(_, _, d)| !sol.win.contains(d as usize)) {
                    return Err(format!(
                        "{} state {q} outside Win1 cannot stay outside",
                        p.name()
                    ));
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::game::{Actions, Mask, ModelSpec, Observations, SensorsSpec, Transitions};
    use crate::solve::solve_buchi;
    use std::sync::Arc;

    #[test]
    fn catches_an_altered_solution() {
        // 0 (system) -> 1 (environment, accepting) -> 0, and 0 -> 2 (a losing sink).
        let spec = ModelSpec {
            transitions: Transitions::Edges {
                owner: vec![1, 2, 1],
                src: vec![0, 0, 1, 2],
                action: Actions::Ids(vec![0, 1, 0, 0]),
                dst: vec![1, 2, 0, 2],
                prob: None,
            },
            sys_actions: vec!["a".into(), "b".into()],
            env_actions: vec!["x".into()],
            initial: vec![0],
            props: vec![],
            predicates: vec![],
            observations: Observations::Complete,
            sensors: SensorsSpec::List(vec![]),
            state_names: None,
        };
        let g = Arc::new(spec.build_game(&Mask::Ids(vec![1]), None).unwrap());
        let sol = solve_buchi(&g);
        assert_eq!(check_solution(&sol), Ok(()));
        let mut w = (*sol).clone();
        w.win.insert(2);
        assert!(check_solution(&sol.with_winning(w)).is_err());
        let mut w = (*sol).clone();
        w.win.remove(1);
        assert!(check_solution(&sol.with_winning(w)).is_err());
    }
}
