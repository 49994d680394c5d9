"""A naive, obviously correct reference for the exact partial-information solver.

Pure Python on frozensets, straight from the definitions in docs/exact.md, sharing no code
with the Rust core: the knowledge game, the explicit subset construction with obligation
sets (Miyano–Hayashi breakpoints) and a Büchi solve by the textbook νZ.μY iteration for
sure winning; the belief-support fixpoint on configurations (q, K) for almost-sure winning;
and two semantic checks of controllers (sure: no reachable stuck configuration and no
reachable cycle avoiding F; almost sure: no reachable set where the environment can avoid F
forever). Small games only.

Random states (owner 3, a 2½-player game) take each of their moves with a positive
probability; only the support matters here. Sure winning reads them as the environment's
(an adversary); almost-sure winning under POMDP semantics reads them as chance: in the
belief-support fixpoint a random knowledge set is unsafe when any outcome is (like the
environment's) and a random configuration joins the positive attractor when *some*
successor is in it; in the closed-loop check a random configuration keeps every branch, like
the system's randomisation.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

Knowledge = frozenset[int]
Move = tuple[str, object]  # ("sense", sensor index) or ("act", action name)


@dataclass
class ExactRefGame:
    """owner[q] in {1, 2, 3} (3: random, moving to each successor with positive
    probability); succ[q] = {action: dst}; sensors = [(truth set, enabled set or None for
    everywhere)]."""

    owner: list[int]
    succ: list[dict[str, int]]
    accepting: set[int]
    initial: list[int]
    obs: list[int]
    sensors: list[tuple[set[int], set[int] | None]] = field(default_factory=list)
    doomed: set[int] = field(default_factory=set)

    @property
    def n(self) -> int:
        return len(self.owner)


def initial_sets(g: ExactRefGame) -> list[Knowledge]:
    """One initial knowledge set per observation of the initial states."""
    by_obs: dict[int, set[int]] = {}
    for q in g.initial:
        by_obs.setdefault(g.obs[q], set()).add(q)
    return [frozenset(v) for _, v in sorted(by_obs.items())]


def moves(g: ExactRefGame, k: Knowledge, sensing: bool) -> list[Move]:
    """Informative sensors enabled on all of K, then actions enabled at every state of K."""
    out: list[Move] = []
    if sensing:
        for i, (truth, enabled) in enumerate(g.sensors):
            if enabled is not None and not k <= enabled:
                continue
            if k & truth and k - truth:
                out.append(("sense", i))
    actions = set.intersection(*(set(g.succ[q]) for q in k))
    out.extend(("act", a) for a in sorted(actions))
    return out


def group_by_obs(g: ExactRefGame, pairs: Iterable[tuple[int, int]], base: Knowledge):
    """Successor pairs (source, target) grouped into (K', O') by the target's observation."""
    groups: dict[int, tuple[set[int], set[int]]] = {}
    for q, t in pairs:
        kk, oo = groups.setdefault(g.obs[t], (set(), set()))
        kk.add(t)
        if q in base and t not in g.accepting:
            oo.add(t)
    return [(frozenset(a), frozenset(b)) for _, (a, b) in sorted(groups.items())]


def outcomes(
    g: ExactRefGame, k: Knowledge, o: Knowledge, move: Move | None, reset_on_sense: bool = True
):
    """Outcomes (K', O') of a move (None: the environment's turn); O = ∅ resets to K (at a
    sensing action only if ``reset_on_sense``: the law of the game with sensing as
    observation keeps a breakpoint through the reads)."""
    base = o if o or (move is not None and move[0] == "sense" and not reset_on_sense) else k
    if move is not None and move[0] == "sense":
        truth = g.sensors[int(move[1])][0]  # type: ignore[call-overload]
        parts = [(k & truth, base & truth), (k - truth, base - truth)]
        return [(frozenset(a), frozenset(b)) for a, b in parts if a]
    if move is None:
        pairs = [(q, t) for q in k for t in g.succ[q].values()]
    else:
        pairs = [(q, g.succ[q][str(move[1])]) for q in k]
    return group_by_obs(g, pairs, base)


def buchi(nodes, owner_of, choices_of, accepting, lost) -> set:
    """Win = νZ. μY. (Acc ∩ CPre(Z)) ∪ CPre(Y) on a game whose nodes have choices (lists
    of outcome lists); a system node needs one choice with all outcomes in the set, an
    environment node (one choice) all outcomes."""

    def cpre(n, x) -> bool:
        return any(all(m in x for m in outs) for outs in choices_of(n))

    z = {n for n in nodes if not lost(n)}
    while True:
        y: set = set()
        while True:
            y2 = {n for n in z if (accepting(n) and cpre(n, z)) or cpre(n, y)}
            if y2 == y:
                break
            y = y2
        if y == z:
            return z
        z = y


def sure_winning(g: ExactRefGame, sensing: bool) -> bool:
    """Sure winning by explicit subset construction over (K, O) and a Büchi solve."""
    start = [(k, frozenset(q for q in k if q not in g.accepting)) for k in initial_sets(g)]
    graph: dict[tuple[Knowledge, Knowledge], list[list]] = {}
    todo = list(start)
    while todo:
        node = todo.pop()
        if node in graph:
            continue
        k, o = node
        if k & g.doomed:
            graph[node] = []
            continue
        mvs = moves(g, k, sensing) if g.owner[min(k)] == 1 else [None]
        graph[node] = [outcomes(g, k, o, m) for m in mvs]
        for outs in graph[node]:
            todo.extend(outs)
    win = buchi(
        graph,
        None,
        lambda n: graph[n],
        lambda n: not n[1],
        lambda n: bool(n[0] & g.doomed),
    )
    return all(s in win for s in start)


def knowledge_graph(g: ExactRefGame, sensing: bool):
    """Reachable knowledge sets and their moves' outcomes (knowledge only)."""
    graph: dict[Knowledge, list[tuple[Move | None, list[Knowledge]]]] = {}
    todo = initial_sets(g)
    while todo:
        k = todo.pop()
        if k in graph:
            continue
        if k & g.doomed:
            graph[k] = []
            continue
        mvs = moves(g, k, sensing) if g.owner[min(k)] == 1 else [None]
        graph[k] = [(m, [a for a, _ in outcomes(g, k, frozenset(), m)]) for m in mvs]
        for _, outs in graph[k]:
            todo.extend(outs)
    return graph


def config_successors(g: ExactRefGame, q: int, k: Knowledge, move: Move | None, outs):
    """The successor configurations of (q, K) under a move (None: the environment's)."""
    if move is not None and move[0] == "sense":
        return [(q, a) for a in outs if q in a]
    targets = g.succ[q].values() if move is None else [g.succ[q][str(move[1])]]
    return [(t, a) for t in targets for a in outs if t in a]


def almost_sure_region(g: ExactRefGame, sensing: bool) -> tuple[set[Knowledge], dict]:
    """The belief-support fixpoint: the winning knowledge sets and their allowed moves."""
    graph = knowledge_graph(g, sensing)
    w = {k for k in graph if not k & g.doomed}
    while True:
        allowed: dict[Knowledge, list] = {}
        changed = True
        while changed:
            changed = False
            for k in list(w):
                ok = [(m, outs) for m, outs in graph[k] if all(a in w for a in outs)]
                allowed[k] = ok
                # Environment and random sets alike: every outcome occurs.
                if (g.owner[min(k)] == 1 and not ok) or (
                    g.owner[min(k)] != 1 and len(ok) < len(graph[k])
                ):
                    w.discard(k)
                    changed = True
        x = {
            (q, k) for k in w for q in k if q in g.accepting or (g.owner[q] == 2 and not g.succ[q])
        }
        grown = True
        while grown:
            grown = False
            for k in w:
                for q in k:
                    if (q, k) in x:
                        continue
                    if g.owner[q] == 1:
                        join = any(
                            any(c in x for c in config_successors(g, q, k, m, outs))
                            for m, outs in allowed[k]
                        )
                    else:
                        m, outs = graph[k][0]
                        succ = config_successors(g, q, k, None, outs)
                        if g.owner[q] == 3:  # nature takes each successor with p > 0
                            join = any(c in x for c in succ)
                        else:
                            join = bool(succ) and all(c in x for c in succ)
                    if join:
                        x.add((q, k))
                        grown = True
        bad = {k for k in w if any((q, k) not in x for q in k)}
        if not bad:
            return w, allowed
        w -= bad


def almost_sure_winning(g: ExactRefGame, sensing: bool) -> bool:
    w, _ = almost_sure_region(g, sensing)
    return all(k in w for k in initial_sets(g))


def check_sure_controller(
    g: ExactRefGame,
    choices: Callable[[Knowledge, Knowledge], list[Move]],
    reset_on_sense: bool = True,
) -> str | None:
    """The closed loop of a sure controller (every choice, every environment move): None if
    no stuck or doomed configuration is reachable and every cycle lands in F by a physical
    move; else what fails. The controller's memory follows :func:`outcomes`."""
    start = [
        (q, k, frozenset(s for s in k if s not in g.accepting)) for k in initial_sets(g) for q in k
    ]
    edges: dict[tuple, list[tuple[tuple, bool]]] = {}
    todo = list(start)
    while todo:
        c = todo.pop()
        if c in edges:
            continue
        q, k, o = c
        if q in g.doomed:
            return f"doomed state {q} reachable"
        out: list[tuple[tuple, bool]] = []
        if g.owner[q] == 1:
            mvs = choices(k, o)
            if not mvs:
                return f"stuck at {sorted(k)}"
            for m in mvs:
                for k2, o2 in outcomes(g, k, o, m, reset_on_sense):
                    if m[0] == "sense":
                        if q in k2:
                            out.append(((q, k2, o2), False))
                    else:
                        t = g.succ[q][str(m[1])]
                        if t in k2:
                            out.append(((t, k2, o2), t in g.accepting))
        else:
            for k2, o2 in outcomes(g, k, o, None):
                for t in g.succ[q].values():
                    if t in k2:
                        out.append(((t, k2, o2), t in g.accepting))
        edges[c] = out
        todo.extend(d for d, _ in out)
    # A cycle of edges none of which lands in F: depth-first search for a back edge.
    colour: dict[tuple, int] = {}
    for s in edges:
        if s in colour:
            continue
        stack = [(s, iter(edges[s]))]
        colour[s] = 1
        while stack:
            node, it = stack[-1]
            nxt = next(it, None)
            if nxt is None:
                colour[node] = 2
                stack.pop()
                continue
            d, good = nxt
            if good:
                continue
            if colour.get(d) == 1:
                return f"a cycle avoiding F through state {d[0]}"
            if d not in colour:
                colour[d] = 1
                stack.append((d, iter(edges[d])))
    return None


def check_almost_sure_controller(
    g: ExactRefGame, choices: Callable[[Knowledge], list[Move]]
) -> str | None:
    """The closed loop of a randomised controller as a Markov decision process of the
    environment: None if no losing stop is reachable and the environment has no reachable
    set where it can stay forever outside F (system and random branches all inside, an
    environment branch inside)."""
    start = [(q, k) for k in initial_sets(g) for q in k]
    succ: dict[tuple, list[tuple]] = {}
    todo = list(start)
    while todo:
        c = todo.pop()
        if c in succ:
            continue
        q, k = c
        if q in g.doomed:
            return f"doomed state {q} reachable"
        out = []
        if g.owner[q] == 1:
            mvs = choices(k)
            if not mvs:
                return f"stuck at {sorted(k)}"
            for m in mvs:
                outs = [a for a, _ in outcomes(g, k, frozenset(), m)]
                out.extend(config_successors(g, q, k, m, outs))
        else:
            outs = [a for a, _ in outcomes(g, k, frozenset(), None)]
            out.extend(config_successors(g, q, k, None, outs))
        succ[c] = out
        todo.extend(out)
    trap = {c for c in succ if c[0] not in g.accepting and succ[c]}
    changed = True
    while changed:
        changed = False
        for c in list(trap):
            inside = [d in trap for d in succ[c]]
            keep = any(inside) if g.owner[c[0]] == 2 else all(inside)
            if not keep:
                trap.discard(c)
                changed = True
    if trap:
        return f"the environment can avoid F from state {min(trap)[0]}"
    return None


def played_sets(g, w, allowed):
    """The winning knowledge sets a controller's own play reaches: from the winning initial
    sets by allowed moves (the solver need not explore the other winning sets, those
    reachable only through lost sets or through moves that are never allowed)."""
    played = {k for k in initial_sets(g) if k in w}
    todo = list(played)
    while todo:
        for _, outs in allowed[todo.pop()]:
            for a in outs:
                if a not in played:
                    played.add(a)
                    todo.append(a)
    return played
