//! End components of the closed loop's Markov decision process (environment choices
//! against the system's randomisation and nature's moves), for the almost-sure check.

use super::explore::Kind;

/// Members of one end component inside `cand`, or None: the classic refinement. Take the
/// strongly connected components of the candidates, drop random and deterministic
/// configurations with an edge leaving their component and adversarial ones with no edge
/// staying in it, repeat until nothing changes. O(rounds · (V + E)).
pub fn end_component_avoiding(
    kind: &[Kind],
    succ: &[Vec<u32>],
    mut cand: Vec<bool>,
) -> Option<Vec<u32>> {
    loop {
        let comp = tarjan(succ, &cand);
        let mut changed = false;
        for v in 0..cand.len() {
            if !cand[v] {
                continue;
            }
            let same = |w: &u32| cand[*w as usize] && comp[*w as usize] == comp[v];
            let keep = match kind[v] {
                Kind::Random | Kind::Deterministic => succ[v].iter().all(same),
                Kind::Adversarial => succ[v].iter().any(same),
                Kind::Win | Kind::Loss => false,
            };
            if !keep {
                cand[v] = false;
                changed = true;
            }
        }
        if !changed {
            // Every remaining configuration keeps an edge inside its component.
            let v = (0..cand.len()).find(|&v| cand[v])?;
            let c = comp[v];
            return Some(
                (0..cand.len())
                    .filter(|&w| cand[w] && comp[w] == c)
                    .map(|w| w as u32)
                    .collect(),
            );
        }
    }
}

/// Strongly connected components (iterative Tarjan) of the subgraph induced by `alive`.
fn tarjan(succ: &[Vec<u32>], alive: &[bool]) -> Vec<u32> {
    let n = succ.len();
    const UNSEEN: u32 = u32::MAX;
    let mut index = vec![UNSEEN; n];
    let mut low = vec![0u32; n];
    let mut comp = vec![UNSEEN; n];
    let mut on_stack = vec![false; n];
    let mut stack: Vec<u32> = Vec::new();
    let mut next = 0u32;
    let mut ncomp = 0u32;
    let mut call: Vec<(u32, usize)> = Vec::new();
    for root in 0..n {
        if !alive[root] || index[root] != UNSEEN {
            continue;
        }
        call.push((root as u32, 0));
        index[root] = next;
        low[root] = next;
        next += 1;
        stack.push(root as u32);
        on_stack[root] = true;
        while let Some(&mut (v, ref mut i)) = call.last_mut() {
            let vu = v as usize;
            if *i < succ[vu].len() {
                let w = succ[vu][*i] as usize;
                *i += 1;
                if !alive[w] {
                    continue;
                }
                if index[w] == UNSEEN {
                    index[w] = next;
                    low[w] = next;
                    next += 1;
                    stack.push(w as u32);
                    on_stack[w] = true;
                    call.push((w as u32, 0));
                } else if on_stack[w] {
                    low[vu] = low[vu].min(index[w]);
                }
            } else {
                call.pop();
                if let Some(&(p, _)) = call.last() {
                    low[p as usize] = low[p as usize].min(low[vu]);
                }
                if low[vu] == index[vu] {
                    while let Some(w) = stack.pop() {
                        on_stack[w as usize] = false;
                        comp[w as usize] = ncomp;
                        if w == v {
                            break;
                        }
                    }
                    ncomp += 1;
                }
            }
        }
    }
    comp
}
