"""Slow, obviously correct reference implementations used as oracles by the tests.

Everything here works on plain Python dicts and sets, straight from the definitions, and
shares no code with the Rust core.
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class RefGame:
    """An explicit game: owner[q] in {1, 2}, succ[q] = {action_name: dst}, accepting set."""

    owner: list[int]
    succ: list[dict[str, int]]
    accepting: set[int]
    initial: list[int]
    obs: list[int] = field(default_factory=list)

    @property
    def n(self) -> int:
        return len(self.owner)


def cpre(g: RefGame, x: set[int]) -> set[int]:
    """States where the system can force the next state into x (env dead ends included)."""
    out = set()
    for q in range(g.n):
        targets = list(g.succ[q].values())
        if g.owner[q] == 1:
            if any(t in x for t in targets):
                out.add(q)
        elif all(t in x for t in targets):
            out.add(q)
    return out


def buchi_win(g: RefGame) -> set[int]:
    """Win1 = nu Z. mu Y. (F ∩ CPre(Z)) ∪ CPre(Y), by naive iteration."""
    z = set(range(g.n))
    while True:
        y: set[int] = set()
        while True:
            y2 = (g.accepting & cpre(g, z)) | cpre(g, y)
            if y2 == y:
                break
            y = y2
        if y == z:
            return z
        z = y


def ranks(g: RefGame, win: set[int]) -> dict[int, int]:
    """Layers of the system attractor to F ∩ Win inside Win, round by round."""
    layer = {q: 0 for q in g.accepting & win}
    i = 0
    while True:
        i += 1
        x = set(layer)
        new = []
        for q in win - x:
            targets = [t for t in g.succ[q].values() if t in win]
            if g.owner[q] == 1:
                ok = any(t in x for t in targets)
            else:
                ok = all(t in x for t in targets)
            if ok:
                new.append(q)
        if not new:
            return layer
        for q in new:
            layer[q] = i


def strategy_is_winning(g: RefGame, win: set[int], ws: dict[int, str]) -> str | None:
    """Check WS on Win: no exit from Win and no cycle avoiding F (None when fine)."""
    edges: dict[int, list[int]] = {}
    for q in win:
        if g.owner[q] == 1:
            if q not in ws or ws[q] not in g.succ[q]:
                return f"system state {q} has no valid WS action"
            edges[q] = [g.succ[q][ws[q]]]
        else:
            edges[q] = list(g.succ[q].values())
        for t in edges[q]:
            if t not in win:
                return f"state {q} can leave Win1"
    # No cycle in the graph restricted to Win \ F (DFS colouring).
    rest = win - g.accepting
    color = dict.fromkeys(rest, 0)
    for root in rest:
        if color[root]:
            continue
        stack = [(root, iter(edges[root]))]
        color[root] = 1
        while stack:
            q, it = stack[-1]
            nxt = next((t for t in it if t in rest), None)
            if nxt is None:
                color[q] = 2
                stack.pop()
            elif color[nxt] == 1:
                return f"cycle avoiding F through {nxt}"
            elif color[nxt] == 0:
                color[nxt] = 1
                stack.append((nxt, iter(edges[nxt])))
    return None
