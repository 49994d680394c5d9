"""A brute-force reference for almost-sure winning under partial observation with random
states (POMDP semantics, 2½-player games), by enumerating strategies rather than by the
belief-support fixpoint of tests/exact_reference.py and the core.

The strategies enumerated are the *knowledge-set-uniform* ones: at each system knowledge set
K (the set of states consistent with the observations, the law of exact_reference.outcomes)
play uniformly over a non-empty set A(K) of its moves. They suffice: if some randomised
observation-based strategy wins almost surely, uniform play over Allow(K, W*) does
(Chatterjee, Doyen, Henzinger and Raskin 2007; docs/exact.md), and that strategy is of this
form. The search assigns A(K) only to the knowledge sets reachable under the assignment so
far (depth first), so each candidate is one strategy on its own reachable sets.

Each candidate is checked in closed loop, from the definition: configurations (q, K) with q
the true state, the system's choices and nature's moves chance (every branch has a positive
probability), the environment an adversary. The play is lost with positive probability
against some adversary iff a losing stop (a doomed state; never a dead end here: A(K) only
holds moves enabled on K) is reachable or there is a non-empty set S of reachable
configurations outside F, closed in the sense "chance configurations: all successors in S,
adversarial ones: some successor in S" (the adversary then keeps the play in S forever with
probability 1 once there: fix a successor in S at each adversarial configuration; a bottom
component of the resulting chain inside S is reached with positive probability). The
greatest such S is computed by plain iteration.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator

from exact_reference import (
    ExactRefGame,
    Knowledge,
    Move,
    config_successors,
    initial_sets,
    moves,
    outcomes,
)

Strategy = dict[Knowledge, tuple[Move, ...]]


class TooManyStrategies(Exception):
    """The enumeration met its budget."""


def _nonempty_subsets(items: list[Move]) -> Iterator[tuple[Move, ...]]:
    for r in range(len(items), 0, -1):
        yield from itertools.combinations(items, r)


def _outs(g: ExactRefGame, k: Knowledge, m: Move | None) -> list[Knowledge]:
    return [a for a, _ in outcomes(g, k, frozenset(), m)]


def _frontier(g: ExactRefGame, sensing: bool, sigma: Strategy) -> Knowledge | None | bool:
    """The first reachable system knowledge set without a choice under ``sigma`` (None: every
    reachable one has one; False: a reachable set holds a doomed state or a system set has no
    move at all, so every extension loses)."""
    seen: set[Knowledge] = set()
    todo = list(initial_sets(g))
    while todo:
        k = todo.pop()
        if k in seen:
            continue
        seen.add(k)
        if k & g.doomed:
            return False
        if g.owner[min(k)] == 1:
            if k not in sigma:
                if not moves(g, k, sensing):
                    return False
                return k
            for m in sigma[k]:
                todo.extend(_outs(g, k, m))
        else:
            todo.extend(_outs(g, k, None))
    return None


def wins_almost_surely(g: ExactRefGame, sigma: Strategy) -> bool:
    """Does the knowledge-set-uniform strategy ``sigma`` (defined on every system knowledge
    set it reaches) win almost surely from every initial configuration?"""
    start = [(q, k) for k in initial_sets(g) for q in k]
    succ: dict[tuple[int, Knowledge], list[tuple[int, Knowledge]]] = {}
    todo = list(start)
    while todo:
        c = todo.pop()
        if c in succ:
            continue
        q, k = c
        if q in g.doomed:
            return False
        out: list[tuple[int, Knowledge]] = []
        if g.owner[q] == 1:
            for m in sigma[k]:
                out.extend(config_successors(g, q, k, m, _outs(g, k, m)))
        else:
            out.extend(config_successors(g, q, k, None, _outs(g, k, None)))
        succ[c] = out
        todo.extend(out)
    # Stops: an environment state without moves (won). A random state always moves.
    s = {c for c in succ if c[0] not in g.accepting and succ[c]}
    while True:
        keep = {
            c
            for c in s
            if (any if g.owner[c[0]] == 2 else all)(d in s for d in succ[c])  # type: ignore[operator]
        }
        if keep == s:
            return not s
        s = keep


def almost_sure_by_strategies(g: ExactRefGame, sensing: bool, budget: int = 20_000) -> bool:
    """Is some knowledge-set-uniform strategy almost-sure winning? Raises
    :class:`TooManyStrategies` past ``budget`` candidates."""
    tried = 0

    def search(sigma: Strategy) -> bool:
        nonlocal tried
        k = _frontier(g, sensing, sigma)
        if k is False:
            return False
        if k is None:
            tried += 1
            if tried > budget:
                raise TooManyStrategies
            return wins_almost_surely(g, sigma)
        assert isinstance(k, frozenset)
        for choice in _nonempty_subsets(moves(g, k, sensing)):
            sigma[k] = choice
            if search(sigma):
                return True
            del sigma[k]
        return False

    return search({})
