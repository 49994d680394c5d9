"""A naive reference for almost-sure reachability in small POMDPs, on belief supports.

Independent of sensynth's game construction: it works on the POMDP itself (states with an
observation each, actions per state, distributions) and on Cassandra files (pairs of a state
and the last observation, built here again). Target states are absorbing; a support holding
an avoid state (not a target) is lost. The fixpoint of Chatterjee, Doyen, Henzinger and
Raskin on the reachable supports: safety (an allowed action has all its outcomes in W), then
the positive attractor to the targets on (state, support) configurations, until stable.
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field


@dataclass
class RefPomdp:
    """obs[s]; rows[s] = [(action, {s2: p})]; target/avoid sets; initial states."""

    obs: list[int]
    rows: list[list[tuple[str, dict[int, float]]]]
    initial: list[int]
    target: set[int] = field(default_factory=set)
    avoid: set[int] = field(default_factory=set)

    @property
    def n(self) -> int:
        return len(self.obs)


def _succ(g: RefPomdp, s: int, a: str) -> dict[int, float] | None:
    if s in g.target:
        return {s: 1.0}
    for name, dist in g.rows[s]:
        if name == a:
            return dist
    return None


def _actions(g: RefPomdp, b: frozenset[int]) -> list[str]:
    s0 = min(b)
    return [a for a, _ in g.rows[s0] if all(_succ(g, s, a) is not None for s in b)]


def _outcomes(g: RefPomdp, b: frozenset[int], a: str) -> dict[int, frozenset[int]]:
    by_obs: dict[int, set[int]] = {}
    for s in b:
        for t, p in _succ(g, s, a).items():  # type: ignore[union-attr]
            if p > 0:
                by_obs.setdefault(g.obs[t], set()).add(t)
    return {o: frozenset(v) for o, v in by_obs.items()}


def almost_sure_reach(g: RefPomdp) -> bool:
    """Can an observation-based randomised strategy reach a target with probability 1 (never
    meeting an avoid state), from every initial state?"""
    by_obs: dict[int, set[int]] = {}
    for s in g.initial:
        by_obs.setdefault(g.obs[s], set()).add(s)
    start = [frozenset(v) for v in by_obs.values()]
    graph: dict[frozenset[int], dict[str, dict[int, frozenset[int]]]] = {}
    todo = list(start)
    while todo:
        b = todo.pop()
        if b in graph:
            continue
        graph[b] = {a: _outcomes(g, b, a) for a in _actions(g, b)}
        for outs in graph[b].values():
            todo.extend(outs.values())
    w = {b for b in graph if not (b & (g.avoid - g.target))}
    while True:
        changed = True
        while changed:
            changed = False
            for b in list(w):
                if not any(all(x in w for x in outs.values()) for outs in graph[b].values()):
                    w.discard(b)
                    changed = True
        allowed = {
            b: [a for a, outs in graph[b].items() if all(x in w for x in outs.values())] for b in w
        }
        x = {(s, b) for b in w for s in b if s in g.target}
        grown = True
        while grown:
            grown = False
            for b in w:
                for s in b:
                    if (s, b) in x:
                        continue
                    for a in allowed[b]:
                        outs = graph[b][a]
                        if any(
                            p > 0 and (t, outs[g.obs[t]]) in x
                            for t, p in _succ(g, s, a).items()  # type: ignore[union-attr]
                        ):
                            x.add((s, b))
                            grown = True
                            break
        bad = {b for b in w if any((s, b) not in x for s in b)}
        if not bad:
            return all(b in w for b in start)
        w -= bad


def random_pomdp(rng: random.Random, *, states: int = 5, obs: int = 2) -> RefPomdp:
    """A small random POMDP: the states of an observation offer the same actions (a, b or
    both); distributions of one to three successors; a target, sometimes an avoid state."""
    n = rng.randint(2, states)
    o = [rng.randrange(obs) for _ in range(n)]
    acts = {k: rng.choice([["a"], ["b"], ["a", "b"]]) for k in range(obs)}
    rows = []
    for s in range(n):
        row = []
        for a in acts[o[s]]:
            succ = rng.sample(range(n), rng.randint(1, min(3, n)))
            weights = [rng.choice([1, 2, 3]) for _ in succ]
            total = sum(weights)
            row.append((a, {t: w / total for t, w in zip(succ, weights)}))
        rows.append(row)
    target = {rng.randrange(n)}
    avoid = {rng.randrange(n)} - target if rng.random() < 0.5 else set()
    initial = sorted(set(rng.sample(range(n), rng.randint(1, 2))))
    return RefPomdp(obs=o, rows=rows, initial=initial, target=target, avoid=avoid)


def to_drn(g: RefPomdp) -> str:
    """The POMDP as a DRN file (labels target, avoid; actions named a, b)."""
    lines = [
        "@type: POMDP",
        "@parameters",
        "",
        "@reward_models",
        "",
        "@nr_states",
        str(g.n),
        "@nr_choices",
        str(sum(len(r) for r in g.rows)),
        "@model",
    ]
    for s in range(g.n):
        labels = [
            lab
            for lab, on in (
                ("init", s in g.initial),
                ("target", s in g.target),
                ("avoid", s in g.avoid),
            )
            if on
        ]
        lines.append(f"state {s} {{{g.obs[s]}}} " + " ".join(labels))
        for a, dist in g.rows[s]:
            lines.append(f"\taction {a}")
            for t, p in sorted(dist.items()):
                lines.append(f"\t\t{t} : {p!r}")
    return "\n".join(lines) + "\n"


def cassandra_reference(
    states: int,
    actions: list[str],
    observations: int,
    start: list[int],
    trans: dict[tuple[str, int], dict[int, float]],
    obsp: dict[tuple[str, int], dict[int, float]],
    target: set[int],
    avoid: set[int],
) -> RefPomdp:
    """The (state, last observation) POMDP of a Cassandra model (start observation: -1)."""
    index: dict[tuple[int, int], int] = {}
    pairs: list[tuple[int, int]] = []

    def pair(s: int, o: int) -> int:
        if (s, o) not in index:
            index[(s, o)] = len(pairs)
            pairs.append((s, o))
        return index[(s, o)]

    initial = [pair(s, -1) for s in start]
    rows: list[list[tuple[str, dict[int, float]]]] = []
    k = 0
    while k < len(pairs):
        s, _ = pairs[k]
        row = []
        for a in actions:
            dist: dict[int, float] = {}
            for s2, p in trans[(a, s)].items():
                for o2, q in obsp[(a, s2)].items():
                    if p * q > 0:
                        t = pair(s2, o2)
                        dist[t] = dist.get(t, 0.0) + p * q
            row.append((a, dist))
        rows.append(row)
        k += 1
    return RefPomdp(
        obs=[o if o >= 0 else observations for _, o in pairs],
        rows=rows,
        initial=initial,
        target={i for i, (s, _) in enumerate(pairs) if s in target},
        avoid={i for i, (s, _) in enumerate(pairs) if s in avoid},
    )
