"""A brute-force oracle for 2½-player Büchi games, straight from the definitions.

A state is almost-sure winning iff some pure memoryless system strategy wins with probability
1 against every pure memoryless adversary strategy (pure memoryless strategies suffice for
both players in 2½-player Büchi games). Fixing both makes the game a finite Markov chain in
which random states take each successor with positive probability; a play from q satisfies
Büchi(F) with probability 1 iff every bottom strongly connected component reachable from q
meets F. Dead ends: a system state without moves and a doomed state are losing sinks, an
environment state without moves is a winning sink. Nothing here is shared with the core.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

WIN, LOSE = -1, -2  # the two sinks


@dataclass
class StochGame:
    """owner[q] in {1, 2, 3}; succ[q] = {action: dst}; random states move uniformly (only
    the support matters to almost-sure questions)."""

    owner: list[int]
    succ: list[dict[str, int]]
    accepting: set[int]
    initial: list[int]
    doomed: set[int] = field(default_factory=set)

    @property
    def n(self) -> int:
        return len(self.owner)


def _chain(g: StochGame, choice: dict[int, str]) -> list[list[int]]:
    """Successor lists of the Markov chain under a choice at every system and env state."""
    out: list[list[int]] = []
    for q in range(g.n):
        if q in g.doomed:
            out.append([LOSE])
        elif not g.succ[q]:
            out.append([LOSE if g.owner[q] != 2 else WIN])
        elif g.owner[q] == 3:
            out.append(sorted(set(g.succ[q].values())))
        else:
            out.append([g.succ[q][choice[q]]])
    return out


def _reach(chain: list[list[int]], q: int) -> set[int]:
    seen, stack = {q}, [q]
    while stack:
        p = stack.pop()
        if p < 0:
            continue
        for d in chain[p]:
            if d not in seen:
                seen.add(d)
                stack.append(d)
    return seen


def _almost_sure(g: StochGame, chain: list[list[int]], q: int) -> bool:
    """Every bottom SCC reachable from q meets F (sinks: WIN meets it, LOSE does not)."""
    reach = _reach(chain, q)
    if LOSE in reach:
        return False
    for p in reach:
        if p < 0:
            continue
        # p lies in a bottom SCC iff every state it reaches reaches p back.
        rp = _reach(chain, p)
        if all(r >= 0 and p in _reach(chain, r) for r in rp if r != p) and WIN not in rp:
            if not (rp & g.accepting):
                return False
    return True


def almost_sure_win(g: StochGame) -> set[int]:
    """The almost-sure winning region, by enumerating both players' memoryless strategies."""
    sys_states = [q for q in range(g.n) if g.owner[q] == 1 and g.succ[q] and q not in g.doomed]
    env_states = [q for q in range(g.n) if g.owner[q] == 2 and g.succ[q] and q not in g.doomed]
    sys_choices = [sorted(g.succ[q]) for q in sys_states]
    env_choices = [sorted(g.succ[q]) for q in env_states]
    win: set[int] = set()
    for sigma in itertools.product(*sys_choices):
        fixed = dict(zip(sys_states, sigma))
        good = set(range(g.n)) - win
        for pi in itertools.product(*env_choices):
            if not good:
                break
            chain = _chain(g, {**fixed, **dict(zip(env_states, pi))})
            good = {q for q in good if _almost_sure(g, chain, q)}
        win |= good
    return win


def wins_with(g: StochGame, strategy: dict[int, str], region: set[int]) -> bool:
    """Does the memoryless system strategy win almost surely from every state of region,
    against every memoryless adversary?"""
    env_states = [q for q in range(g.n) if g.owner[q] == 2 and g.succ[q] and q not in g.doomed]
    env_choices = [sorted(g.succ[q]) for q in env_states]
    sys_default = {q: sorted(g.succ[q])[0] for q in range(g.n) if g.owner[q] == 1 and g.succ[q]}
    for pi in itertools.product(*env_choices):
        chain = _chain(g, {**sys_default, **strategy, **dict(zip(env_states, pi))})
        if not all(_almost_sure(g, chain, q) for q in region):
            return False
    return True


def sure_win(g: StochGame) -> set[int]:
    """Sure winning with random states read as the adversary's: nu Z. mu Y. (F ∩ CPre Z) ∪
    CPre Y, naive (doomed states lose, environment dead ends win)."""

    def cpre(x: set[int]) -> set[int]:
        out = set()
        for q in range(g.n):
            if q in g.doomed:
                continue
            t = list(g.succ[q].values())
            if g.owner[q] == 1:
                if any(d in x for d in t):
                    out.add(q)
            elif all(d in x for d in t):
                if t or g.owner[q] == 2:
                    out.add(q)
        return out

    z = set(range(g.n))
    while True:
        y: set[int] = set()
        while True:
            y2 = (g.accepting & cpre(z)) | cpre(y)
            if y2 == y:
                break
            y = y2
        if y == z:
            return z
        z = y
