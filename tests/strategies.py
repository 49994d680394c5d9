"""Hypothesis strategies for random games."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from hypothesis import strategies as st

import sensynth as ss
from quant_reference import QGame, qgame
from reference import RefGame

SYS_ACTIONS = ["a", "b", "c"]
ENV_ACTIONS = ["x", "y", "z"]


@st.composite
def ref_games(draw, max_states: int = 12, max_obs: int | None = None) -> RefGame:
    n = draw(st.integers(1, max_states))
    owner = [draw(st.sampled_from([1, 2])) for _ in range(n)]
    succ = []
    for q in range(n):
        names = SYS_ACTIONS if owner[q] == 1 else ENV_ACTIONS
        chosen = draw(st.lists(st.sampled_from(names), unique=True, max_size=3))
        succ.append({a: draw(st.integers(0, n - 1)) for a in sorted(chosen)})
    accepting = {q for q in range(n) if draw(st.booleans())}
    initial = sorted(set(draw(st.lists(st.integers(0, n - 1), min_size=1, max_size=3))))
    if max_obs is None:
        obs = list(range(n))
    else:
        # Observations never mix owners: system classes and environment classes apart.
        obs = [draw(st.integers(0, max_obs - 1)) * 2 + (owner[q] - 1) for q in range(n)]
    return RefGame(owner, succ, accepting, initial, obs)


def explicit_game(
    owner: Sequence[int],
    succ: Sequence[dict[str, int]],
    accepting: Iterable[int],
    initial: Sequence[int],
    *,
    obs: Sequence[int] | None = None,
    sensors: Sequence[tuple[Iterable[int], Iterable[int] | None]]
    | ss.SensorBank
    | list[ss.Sensor]
    | None = None,
    doomed: Iterable[int] = (),
    prob: Sequence[dict[str, float] | None] | None = None,
) -> ss.Game:
    """The explicit game of a reference description: succ[q] = {action: dst}; sensors as
    (truth, enabled) id sets (or ss.Sensor objects); prob[q] = {action: p} for a random state
    whose probabilities are given (None: uniform)."""
    src, act, dst, p = [], [], [], []
    for q, s in enumerate(succ):
        for a, t in s.items():
            src.append(q)
            act.append(a)
            dst.append(t)
            pq = None if prob is None else prob[q]
            p.append(np.nan if pq is None else pq.get(a, np.nan))
    n = len(owner)
    acc, dm = set(accepting), set(doomed)
    sens = sensors
    if sensors is not None and not isinstance(sensors, ss.SensorBank):
        sens = [
            s
            if isinstance(s, ss.Sensor)
            else ss.Sensor(
                f"s{i}",
                np.array(sorted(s[0]), dtype=np.int64),
                None if s[1] is None else np.array(sorted(s[1]), dtype=np.int64),
            )
            for i, s in enumerate(sensors)
        ]
    return ss.Game.explicit(
        owner=np.array(owner),
        accepting=np.array([q in acc for q in range(n)]),
        src=np.array(src, dtype=np.int64),
        action=np.array(act, dtype=object),
        dst=np.array(dst, dtype=np.int64),
        sys_actions=SYS_ACTIONS,
        env_actions=ENV_ACTIONS,
        initial=np.array(initial),
        obs=np.array(obs) if obs else None,
        sensors=sens,
        doomed=np.array([q in dm for q in range(n)]),
        prob=None if prob is None else np.array(p, dtype=np.float64),
    )


def to_game(g: RefGame, sensors: list[ss.Sensor] | None = None) -> ss.Game:
    return explicit_game(g.owner, g.succ, g.accepting, g.initial, obs=g.obs, sensors=sensors)


@dataclass(frozen=True)
class QuantCase:
    """A small 2½-player Büchi game for the quantitative tests, in the description
    ``explicit_game`` and tests/quant_reference.py both take."""

    owner: list[int]
    succ: list[dict[str, int]]
    accepting: set[int]
    initial: list[int]
    doomed: set[int]
    prob: list[dict[str, float] | None] | None

    def game(self) -> ss.Game:
        return explicit_game(
            self.owner, self.succ, self.accepting, self.initial, doomed=self.doomed, prob=self.prob
        )

    def ref(self) -> QGame:
        return qgame(self.owner, self.succ, self.accepting, self.doomed, self.prob)


@st.composite
def quant_games(draw, max_states: int = 7, max_pairs: int = 256) -> QuantCase:
    """Small games with system, adversarial and random states, with at most ``max_pairs``
    pure memoryless strategy pairs (for the brute-force oracle). A random state's moves are
    uniform or dyadic (k/16, exact in a float), so the float game and the exact game agree."""
    # Random states are drawn twice as often and mostly branch, and most games end in a won
    # sink (a system self-loop in F) and a lost one (a system dead end), so that values
    # strictly between 0 and 1 are common.
    sinks = draw(st.integers(0, 3)) > 0
    n = draw(st.integers(1, max_states - 2 if sinks else max_states))
    total = n + 2 if sinks else n
    owner = [draw(st.sampled_from([3, 1, 2, 3])) for _ in range(n)] + [1, 1][: total - n]
    succ = []
    for q in range(n):
        names = SYS_ACTIONS if owner[q] == 1 else ENV_ACTIONS
        lo = (1 if draw(st.integers(0, 3)) == 0 else 2) if owner[q] == 3 else 0
        chosen = draw(st.permutations(names))[: draw(st.integers(lo, 3))]
        # With the sinks, one move in three goes to one of them.
        far = [n, n + 1] if sinks else []
        succ.append(
            {
                a: draw(
                    st.sampled_from(far)
                    if far and draw(st.integers(0, 2)) == 0
                    else st.integers(0, n - 1)
                )
                for a in sorted(chosen)
            }
        )
    if sinks:
        succ += [{"a": n}, {}]
    pairs = math.prod(len(s) for q, s in enumerate(succ) if owner[q] != 3 and s)
    for q in reversed(range(n)):
        # Trim choices to one move each, from the end, until the oracle can enumerate them.
        if pairs <= max_pairs:
            break
        if owner[q] != 3 and len(succ[q]) > 1:
            pairs //= len(succ[q])
            succ[q] = dict([sorted(succ[q].items())[0]])
    accepting = {q for q in range(n) if draw(st.integers(0, 2)) == 0} | ({n} if sinks else set())
    doomed = {q for q in range(n) if draw(st.integers(0, 9)) == 0}
    initial = sorted(set(draw(st.lists(st.integers(0, total - 1), min_size=1, max_size=2))))
    prob: list[dict[str, float] | None] | None = None
    if draw(st.booleans()):
        prob = []
        for q in range(total):
            k = len(succ[q])
            if owner[q] != 3 or draw(st.booleans()):
                prob.append(None)
                continue
            cuts = sorted(
                draw(st.lists(st.integers(1, 15), unique=True, min_size=k - 1, max_size=k - 1))
            )
            parts = [b - a for a, b in zip([0, *cuts], [*cuts, 16])]
            prob.append({a: w / 16 for a, w in zip(sorted(succ[q]), parts)})
    return QuantCase(owner, succ, accepting, initial, doomed, prob)


def random_quant_game(seed: int, max_states: int = 7, max_pairs: int = 256) -> QuantCase:
    """A game like :func:`quant_games` draws, from a seed (numpy): up to ``max_states``
    states and the two sinks, broader than hypothesis's own search (which mutates a few
    games), and no less reproducible."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, max_states + 1))  # and the two sinks
    owner = [int(rng.choice([1, 2, 3])) for _ in range(n)] + [1, 1]
    succ: list[dict[str, int]] = []
    pairs = 1
    for q in range(n):
        names = SYS_ACTIONS if owner[q] == 1 else ENV_ACTIONS
        lo = (1 if rng.integers(4) == 0 else 2) if owner[q] == 3 else int(rng.integers(8) > 0)
        k = int(rng.integers(lo, 4))
        if owner[q] != 3 and pairs * max(k, 1) > max_pairs:
            k = min(k, 1)
        pairs *= max(k, 1) if owner[q] != 3 else 1
        moves = sorted(rng.permutation(names)[:k].tolist())
        succ.append(
            {
                a: n + int(rng.integers(2)) if rng.integers(3) == 0 else int(rng.integers(n))
                for a in moves
            }
        )
    succ += [{"a": n}, {}]
    accepting = {q for q in range(n) if rng.integers(3) == 0} | {n}
    doomed = {q for q in range(n) if rng.integers(15) == 0}
    initial = sorted({int(x) for x in rng.integers(0, n + 2, size=int(rng.integers(1, 3)))})
    prob: list[dict[str, float] | None] | None = None
    if rng.integers(2):
        prob = []
        for q in range(n + 2):
            k = len(succ[q])
            if owner[q] != 3 or rng.integers(2):
                prob.append(None)
                continue
            cuts = sorted(rng.choice(np.arange(1, 16), size=k - 1, replace=False).tolist())
            parts = [b - a for a, b in zip([0, *cuts], [*cuts, 16])]
            prob.append({a: w / 16 for a, w in zip(sorted(succ[q]), parts)})
    return QuantCase(owner, succ, accepting, initial, doomed, prob)


def any_quant_games(max_states: int = 7) -> st.SearchStrategy[QuantCase]:
    """Either kind: hypothesis's own draws (they shrink) or seeded numpy draws (broader)."""
    return st.one_of(
        quant_games(max_states),
        st.integers(0, 2**32 - 1).map(lambda s: random_quant_game(s, max_states)),
    )
