"""Hypothesis strategies for random games."""

from __future__ import annotations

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


def to_game(g: RefGame, sensors: list[ss.Sensor] | None = None) -> ss.Game:
    src, act, dst = [], [], []
    for q, s in enumerate(g.succ):
        for a, t in s.items():
            src.append(q)
            act.append(a)
            dst.append(t)
    return ss.Game.explicit(
        owner=np.array(g.owner),
        accepting=np.array([q in g.accepting for q in range(g.n)]),
        src=np.array(src, dtype=np.int64),
        action=np.array(act, dtype=object),
        dst=np.array(dst, dtype=np.int64),
        sys_actions=SYS_ACTIONS,
        env_actions=ENV_ACTIONS,
        initial=np.array(g.initial),
        obs=np.array(g.obs) if g.obs else None,
        sensors=sensors,
    )
