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


def fp_defined(mode: str, belief: list[int], win, rank, ws, allow) -> bool:
    """f_P definedness from the definitions.

    win: set; rank: dict; ws: dict q -> action; allow: dict q -> set of actions; for the rank
    modes lower(q) is computed from ``succ_rank``: dict q -> {action: rank of successor}.
    """
    if not belief or any(q not in win for q in belief):
        return False
    allow_b = set.intersection(*(set(allow[q]) for q in belief))
    if mode == "paper":
        return all(ws.get(q) in allow_b for q in belief)
    raise ValueError(mode)


def fp_defined_rank(mode: str, belief, win, rank, allow, succ_rank) -> bool:
    if not belief or any(q not in win for q in belief):
        return False
    allow_b = set.intersection(*(set(allow[q]) for q in belief))

    def lower(q):
        return {a for a in allow[q] if rank[q] == 0 or succ_rank[q][a] < rank[q]}

    if mode == "rank":
        return all(lower(q) & allow_b for q in belief)
    if mode == "greedy":
        common = set(allow_b)
        for q in belief:
            common &= lower(q)
        return bool(common)
    raise ValueError(mode)


def sensing_depth_by_tree(belief, sensors, reach) -> int | None:
    """The paper's construction, literally: build BRTree(B) as a tree (no sharing), then the
    attractor X0 = Reach, X_{i+1} = X_i ∪ {B | ∃a all children under a in X_i}.

    sensors: list of (truth set, enabled set); reach: belief (frozenset) -> bool.
    Returns the least i with the root in X_i, or None.
    """
    nodes: list[frozenset] = []
    children: list[dict[int, list[int]]] = []

    def build(b: frozenset) -> int:
        k = len(nodes)
        nodes.append(b)
        children.append({})
        if reach(b):
            return k
        for a, (truth, enabled) in enumerate(sensors):
            if not b <= enabled:
                continue
            b1, b2 = b & truth, b - truth
            if b1 and b2:
                children[k][a] = [build(b1), build(b2)]
        return k

    root = build(frozenset(belief))
    x = {k for k, b in enumerate(nodes) if reach(b)}
    i = 0
    while True:
        if root in x:
            return i
        new = {
            k
            for k in range(len(nodes))
            if k not in x and any(all(c in x for c in cs) for cs in children[k].values())
        }
        if not new:
            return None
        x |= new
        i += 1
