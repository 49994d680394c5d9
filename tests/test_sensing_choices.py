"""f_S chooses the sensor its definition says, on random games, small and large beliefs.

The reference below is the definition, straightforwardly: depth(B) = 0 where f_P is defined,
else the least 1 + max(depth(B₁), depth(B₂)) over the sensors enabled on all of B that split
it; f_S(B) is the first split of least depth in the order (most conflicting pairs separated
in the paper's mode, most balanced otherwise; then the lowest sensor index; sensors cutting B
alike are one split, the lowest index kept). The core's search (bitmasks, per-action and
per-class masks, transposed sensor index, iterative deepening) must agree on the sensor and
the depth, on beliefs of up to 128 states (two-word masks) and past it (boxed words).
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

import sensynth as ss
from reference import fp_defined, fp_defined_rank

MODES = ("paper", "rank", "greedy")


def random_game(rng: np.random.Generator, n_sys: int, n_sensors: int) -> ss.Game:
    """A random game whose system states share two observations, with random sensors."""
    n_env = max(2, n_sys // 3)
    n = n_sys + n_env
    owner = [1] * n_sys + [2] * n_env
    sys_actions = ["a", "b", "c", "d"]
    src, act, dst = [], [], []
    for q in range(n_sys):
        for a in rng.choice(4, size=int(rng.integers(1, 5)), replace=False).tolist():
            src.append(q)
            act.append(sys_actions[a])
            dst.append(n_sys + int(rng.integers(n_env)))
    for e in range(n_env):
        for k in range(int(rng.integers(1, 3))):
            src.append(n_sys + e)
            act.append(["x", "y"][k])
            dst.append(int(rng.integers(n_sys)))
    obs = [int(rng.integers(2)) for _ in range(n_sys)] + [2 + e % 2 for e in range(n_env)]
    sensors = []
    for i in range(n_sensors):
        truth = np.flatnonzero(rng.random(n) < rng.uniform(0.2, 0.8))
        enabled = None if rng.random() < 0.6 else np.flatnonzero(rng.random(n) < 0.9)
        sensors.append(ss.Sensor(f"s{i}", truth, enabled))
    return ss.Game.explicit(
        owner=owner,
        accepting=(rng.random(n) < 0.3).tolist(),
        src=src,
        action=act,
        dst=dst,
        sys_actions=sys_actions,
        env_actions=["x", "y"],
        initial=[0],
        obs=obs,
        sensors=sensors,
    )


def kinds_game(rng: np.random.Generator, n_sys: int) -> ss.Game:
    """System states of four hidden kinds in one observation: at a state of kind k the
    action of index k is safe (some states have a second, higher one), the others lose.
    Two sensors tell the bits of the kind, a few more are random, so that large beliefs
    need a couple of sensing actions and have many splits to choose from."""
    kind = rng.integers(4, size=n_sys)
    win_env, lose_env = n_sys, n_sys + 1
    sys_actions = ["a", "b", "c", "d"]
    src, act, dst = [], [], []
    for q in range(n_sys):
        # A second safe action of a higher index: WS (the least index among equal ranks)
        # stays the kind's action.
        extra = int(rng.integers(kind[q], 4)) if rng.random() < 0.2 else int(kind[q])
        for a in range(4):
            src.append(q)
            act.append(sys_actions[a])
            dst.append(win_env if a in (kind[q], extra) else lose_env)
    for k, t in enumerate(rng.integers(n_sys, size=2).tolist()):
        src.append(win_env)
        act.append(["x", "y"][k])
        dst.append(t)
    src.append(lose_env)
    act.append("x")
    dst.append(lose_env)
    states = np.arange(n_sys)
    sensors = [
        ss.Sensor("bit0", states[kind & 1 == 1]),
        ss.Sensor("bit1", states[kind & 2 == 2]),
    ]
    for i in range(2):
        # A kind bit with a few errors: it splits about as well as the exact bit.
        flip = rng.random(n_sys) < 0.05
        sensors.append(ss.Sensor(f"noisy{i}", states[((kind >> i) & 1 == 1) ^ flip]))
    for i in range(int(rng.integers(1, 3))):
        truth = np.flatnonzero(rng.random(n_sys) < 0.5)
        enabled = None if i % 2 == 0 else np.flatnonzero(rng.random(n_sys + 2) < 0.95)
        sensors.append(ss.Sensor(f"r{i}", truth, enabled))
    return ss.Game.explicit(
        owner=[1] * n_sys + [2, 2],
        accepting=[False] * n_sys + [True, False],
        src=src,
        action=act,
        dst=dst,
        sys_actions=sys_actions,
        env_actions=["x", "y"],
        initial=[0],
        obs=[0] * n_sys + [2, 3],
        sensors=sensors,
    )


class Reference:
    """f_P's Reach and f_S by their definitions (see the module docstring)."""

    def __init__(self, game: ss.Game, sol: ss.Solution, mode: str) -> None:
        n = game.num_states
        self.mode = mode
        self.win = set(np.flatnonzero(sol.win).tolist())
        self.rank = {q: int(sol.rank[q]) for q in range(n)}
        self.ws = {q: sol.strategy_name(q) for q in range(n) if sol.strategy[q] >= 0}
        self.allow = {q: set(sol.allow(q)) for q in range(n)}
        self.succ_rank = {
            q: {a: int(sol.rank[game.successor(q, a)]) for a in game.action_names(q)}
            for q in range(n)
        }
        self.sensors = [
            (
                frozenset(np.flatnonzero(game.sensor_truth(s)).tolist()),
                frozenset(np.flatnonzero(game.sensor_enabled(s)).tolist()),
            )
            for s in game.sensor_names
        ]
        self.names = game.sensor_names
        # conflict[q, r]: WS(q) ∉ allow(r) or WS(r) ∉ allow(q).
        ok = np.array(
            [[self.ws.get(q) in self.allow[r] for r in range(n)] for q in range(n)], dtype=bool
        )
        self.conflict = ~ok | ~ok.T

    def reach(self, b: frozenset[int]) -> bool:
        if self.mode == "paper":
            return fp_defined("paper", sorted(b), self.win, self.rank, self.ws, self.allow)
        return fp_defined_rank(
            self.mode, sorted(b), self.win, self.rank, self.allow, self.succ_rank
        )

    def conflicting_pairs(self, b1: frozenset[int], b2: frozenset[int]) -> int:
        return int(self.conflict[np.ix_(sorted(b1), sorted(b2))].sum())

    def splits(self, b: frozenset[int]) -> list[tuple[int, frozenset[int], frozenset[int]]]:
        """Distinct splits of b in the order f_S tries them."""
        out: list[tuple[int, frozenset[int], frozenset[int]]] = []
        for i, (truth, enabled) in enumerate(self.sensors):
            if not b <= enabled:
                continue
            b1, b2 = b & truth, b - truth
            if b1 and b2 and all({b1, b2} != {c1, c2} for _, c1, c2 in out):
                out.append((i, b1, b2))
        if self.mode == "paper":
            key = lambda s: (-self.conflicting_pairs(s[1], s[2]), s[0])  # noqa: E731
        else:
            key = lambda s: (-min(len(s[1]), len(s[2])), s[0])  # noqa: E731
        return sorted(out, key=key)

    def answer(self, belief: list[int]) -> tuple[str | None, int | None]:
        """(sensor, depth) as ``Planner.sensing_depth`` reports it."""

        @cache
        def depth(b: frozenset[int]) -> float:
            if self.reach(b):
                return 0
            return min(
                (1 + max(depth(b1), depth(b2)) for _, b1, b2 in self.splits(b)),
                default=float("inf"),
            )

        b = frozenset(belief)
        d = depth(b)
        if d == 0:
            return None, 0
        if d == float("inf"):
            return None, None
        for i, b1, b2 in self.splits(b):
            if 1 + max(depth(b1), depth(b2)) == d:
                return self.names[i], int(d)
        raise AssertionError("a finite depth has a split reaching it")


def beliefs(rng: np.random.Generator, game: ss.Game, sol: ss.Solution, count: int):
    """Random sub-beliefs of the system observation classes, inside Win₁ or not, some of
    them cut further by up to two random sensor answers (as after sensing)."""
    sys_states = np.flatnonzero(game.owner == 1)
    names = game.sensor_names
    for k in range(count):
        cls = sys_states[game.obs[sys_states] == k % 2]
        if cls.size == 0:
            cls = sys_states
        if k % 3:
            cls = cls[sol.win[cls]]
        b = cls[rng.random(cls.size) < rng.uniform(0.3, 1.0)]
        for _ in range(int(rng.integers(3)) if names else 0):
            truth = game.sensor_truth(names[int(rng.integers(len(names)))])[b]
            cut = b[truth == (rng.random() < 0.5)]
            b = cut if cut.size else b
        if b.size:
            yield sorted(int(q) for q in b)


@pytest.mark.parametrize("mode", MODES)
def test_small_random_games_choose_as_the_definition(mode):
    rng = np.random.default_rng(11)
    checked = {"sense": 0, "reach": 0, "unsolvable": 0}
    for _ in range(120):
        game = random_game(rng, int(rng.integers(2, 14)), int(rng.integers(0, 6)))
        sol = ss.solve(game)
        ref = Reference(game, sol, mode)
        shared = ss.Planner(game, sol, mode=mode)
        for b in beliefs(rng, game, sol, 6):
            want = ref.answer(b)
            # A fresh planner searches; the shared one may answer from its cache.
            assert ss.Planner(game, sol, mode=mode).sensing_depth(b) == want, b
            assert shared.sensing_depth(b) == want, b
            checked["reach" if want[1] == 0 else "unsolvable" if want[1] is None else "sense"] += 1
    assert min(checked.values()) >= 10, checked


@pytest.mark.parametrize("mode", MODES)
def test_large_beliefs_choose_as_the_definition(mode):
    """Beliefs past 128 states (boxed masks) and below it, with a few sensors so that the
    reference's revision DAG stays small."""
    rng = np.random.default_rng(5)
    sizes = []
    chosen: set[str] = set()
    for g in range(6):
        n = int(rng.integers(150, 320))
        game = kinds_game(rng, n) if g % 2 == 0 else random_game(rng, n, int(rng.integers(3, 6)))
        sol = ss.solve(game)
        ref = Reference(game, sol, mode)
        for b in beliefs(rng, game, sol, 10):
            want = ref.answer(b)
            assert ss.Planner(game, sol, mode=mode).sensing_depth(b) == want, len(b)
            sizes.append(len(b))
            if want[0] is not None and len(b) > 128:
                chosen.add(want[0])
    assert max(sizes) > 128 and min(sizes) <= 128
    # On large beliefs, several sensors are chosen (the order between them is exercised).
    assert len(chosen) >= 2, chosen
