"""Hypothesis strategies for random games."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np
from hypothesis import strategies as st

import sensynth as ss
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
