"""Slippery moves: ``[robot] slip = p`` (issue #27, item 7).

A robot move leads to a slip state of nature whose moves put the robot in the aimed cell
with probability 1 − p and in each of the n other cells it can reach next to the aimed one
with p / n (docs/scenarios.md, "Slippery moves"). The arena is compared with a hand-written
reference of that rule on random small grids; ``slip = 0`` keeps the arena of before, array
for array (digests recorded at bb5fd9a, before the key existed); the example
``examples/data/slippery_wumpus.toml`` has a value strictly between 0 and 1.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import replace
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import sensynth as ss
from sensynth.envs import WumpusEnv
from sensynth.errors import BudgetError, FormatError, ModelError
from sensynth.gridworld import Gridworld, Scenario, Wumpus, experiment
from sensynth.gridworld.domain import size_problem
from sensynth.gridworld.render import describe_step, draw_frame, write_gif
from sensynth.sweep import load_sweep, run_sweep
from test_random_wumpus import MIX
from test_scenario import RICH

ROOT = Path(__file__).parent.parent
RANDOM_WUMPUS = ROOT / "examples" / "data" / "random_wumpus.toml"
SLIPPERY_WUMPUS = ROOT / "examples" / "data" / "slippery_wumpus.toml"

#: The robot's moves, written out again for the reference (not imported from the domain).
DIRECTIONS = {
    "N": (0, 1),
    "NE": (1, 1),
    "E": (1, 0),
    "SE": (1, -1),
    "S": (0, -1),
    "SW": (-1, -1),
    "W": (-1, 0),
    "NW": (-1, 1),
}

#: A room the Wumpus cannot enter, walled off from the robot's (column x = 2 is a wall).
ROOM = """\
name = "room"
[grid]
width = 5
height = 4
obstacles = { rect = [2, 0, 2, 3] }
[robot]
start = [0, 0]
slip = 0.3
[regions]
a = [[0, 0]]
b = [[1, 3]]
[[wumpus]]
region = { rect = [3, 0, 4, 3] }
moves = "random"
[sensors]
cells = [[3, 0], [4, 3]]
[task]
ltl = "GF a & GF b & G !crash"
[run]
steps = 300
seed = 3
"""

#: An adversarial Wumpus shuttling in the north-east corner, away from the robot's goals.
CORNER = """\
name = "corner"
[grid]
width = 5
height = 5
[robot]
start = [0, 0]
[regions]
a = [[0, 0]]
b = [[2, 1]]
[[wumpus]]
region = [[4, 4], [4, 3]]
[task]
ltl = "GF a & GF b & G !crash"
"""

#: A corridor along y = 0 that passes the Wumpus's cell (2, 1): a move along it may slip there.
CORRIDOR = """\
name = "corridor"
[grid]
width = 5
height = 2
obstacles = [[0, 1], [1, 1], [3, 1], [4, 1]]
[robot]
start = [0, 0]
[regions]
a = [[0, 0]]
b = [[4, 0]]
[[wumpus]]
region = [[2, 1]]
can_stay = true
[task]
ltl = "GF a & GF b & G !crash"
"""

#: Arena digests at bb5fd9a (before ``slip`` existed); ``slip = 0`` must reproduce them.
ARENA_DIGESTS = {
    "default7": "aefbd4df77f23f1d",
    "random_wumpus": "c9ceef169e114153",
    "mix": "af2153b0d942f123",
    "rich": "348459530ee964a6",
    "default6_full_2w_random": "fe6dd33c1072de5e",
}


def arena_digest(a: ss.Arena) -> str:
    h = hashlib.sha256()
    for x in (a.owner, a.src, a.action, a.dst, a.prob, a.obs, a.initial, a.labels):
        h.update(np.ascontiguousarray(x).tobytes())
    h.update(repr((a.sys_actions, a.env_actions, a.props, a.sensor_names)).encode())
    return h.hexdigest()[:16]


def digest_cases() -> dict[str, Scenario]:
    return {
        "default7": Scenario.default(7),
        "random_wumpus": Scenario.load(RANDOM_WUMPUS),
        "mix": Scenario.from_text(MIX, source="mix.toml"),
        "rich": Scenario.from_text(RICH, source="rich.toml"),
        "default6_full_2w_random": Scenario.default(6, region="full", wumpuses=2).with_wumpus_moves(
            "random"
        ),
    }


def offsets(a: ss.Arena) -> np.ndarray:
    return np.searchsorted(a.src, np.arange(a.num_states + 1))


# -- slip = 0 is the arena of before ---------------------------------------------------------


@pytest.mark.parametrize("name", sorted(ARENA_DIGESTS))
def test_slip_zero_is_the_arena_of_before(name):
    sc = digest_cases()[name]
    assert sc.world.slip == 0 and sc.world.num_slip_states == 0
    assert arena_digest(sc.arena()) == ARENA_DIGESTS[name]
    assert arena_digest(sc.with_slip(0).arena()) == ARENA_DIGESTS[name]
    text = sc.to_toml().replace("[regions]", "slip = 0\n\n[regions]", 1)
    assert arena_digest(Scenario.from_text(text).arena()) == ARENA_DIGESTS[name]
    # The repr (and so the scenario fingerprints) does not mention slip at 0.
    assert "slip" not in repr(sc.world) and "slip=0.25" in repr(sc.with_slip(0.25).world)


# -- the slip arena ---------------------------------------------------------------------------


def check_slip_arena(world: Gridworld, stride: int = 1) -> None:
    """Every property the rule and the layout promise, against a hand-written reference.

    The robot's moves are followed from every ``stride``-th robot state (all by default).
    """
    a = world.arena()
    a0 = replace(world, slip=0.0).arena()
    p = world.slip
    R, K, T = world.num_free, world.num_configs, world.turns
    base = T * R * K
    assert a.num_states == world.num_states == base + world.num_slip_states
    assert a.env_actions == a0.env_actions + [f"robot:{d}" for d in DIRECTIONS]
    assert a.sys_actions == a0.sys_actions == list(DIRECTIONS)
    off, off0 = offsets(a), offsets(a0)
    obstacles = set(world.obstacles)
    free = {(x, y) for x in range(world.width) for y in range(world.height)} - obstacles
    # The turns' states keep their owners, observations and labels; slip states are random.
    assert np.array_equal(a.owner[:base], a0.owner)
    assert (a.owner[base:] == ss.Player.RANDOM).all()
    assert np.array_equal(a.obs[:base], a0.obs) and np.array_equal(a.labels[:base], a0.labels)
    # The Wumpuses' turns are untouched, edge for edge.
    lo = int(off[R * K])
    assert np.array_equal(a.src[lo : off[base]], a0.src[off0[R * K] :])
    assert np.array_equal(a.action[lo : off[base]], a0.action[off0[R * K] :])
    assert np.array_equal(a.dst[lo : off[base]], a0.dst[off0[R * K] :])
    # An observation class never mixes owners (the core checks it too), and slip classes are
    # apart from the turns' classes.
    for o in np.unique(a.obs):
        assert len(set(a.owner[a.obs == o].tolist())) == 1
    assert not set(a.obs[base:].tolist()) & set(a.obs[:base].tolist())
    # Probabilities: positive, summing to 1 at every random state (slip states included).
    for q in np.flatnonzero(a.owner == ss.Player.RANDOM):
        row = a.prob[off[q] : off[q + 1]]
        assert len(row) > 0 and (row > 0).all() and math.isclose(row.sum(), 1, abs_tol=1e-12)
    # Each robot move, followed through its slip state, against the reference.
    seen_slip = set()
    for q in range(0, R * K, stride):
        _, rc, wc = world.decode(np.array([q]))
        cell = (int(rc[0][0]), int(rc[0][1]))
        reach = {
            d: (cell[0] + dx, cell[1] + dy)
            for d, (dx, dy) in DIRECTIONS.items()
            if (cell[0] + dx, cell[1] + dy) in free
        }
        moves = {a.sys_actions[a.action[e]]: int(a.dst[e]) for e in range(off[q], off[q + 1])}
        plain = {a0.sys_actions[a0.action[e]]: int(a0.dst[e]) for e in range(off0[q], off0[q + 1])}
        assert set(moves) == set(reach) == set(plain)
        for d, s in moves.items():
            assert s >= base and a.owner[s] == ss.Player.RANDOM and s not in seen_slip
            seen_slip.add(s)
            turn, rs, ws = world.decode(np.array([s]))
            assert turn[0] == world.slip_turn and tuple(rs[0]) == cell
            assert np.array_equal(ws, wc)
            assert np.array_equal(a.labels[s], a.labels[q])  # the cell it is leaving
            # The slip cells: the other reachable cells next to the aimed one.
            aim = reach[d]
            others = [
                c
                for c in reach.values()
                if c != aim and max(abs(c[0] - aim[0]), abs(c[1] - aim[1])) == 1
            ]
            expected = {reach[d]: 1.0} if not others else {reach[d]: 1 - p}
            expected |= {c: p / len(others) for c in others}
            got = {}
            for e in range(off[s], off[s + 1]):
                t, re, we = world.decode(np.array([a.dst[e]]))
                end = (int(re[0][0]), int(re[0][1]))
                assert t[0] == 1 and np.array_equal(we, wc)  # the Wumpus turn, nobody else moved
                name = a.env_actions[a.action[e]]
                dx, dy = DIRECTIONS[name.removeprefix("robot:")]
                assert end == (cell[0] + dx, cell[1] + dy)
                got[end] = float(a.prob[e])
                if end == reach[d]:
                    assert int(a.dst[e]) == plain[d]  # the move's own cell: the plain arena's
            assert got.keys() == expected.keys()
            for c, pr in expected.items():
                assert math.isclose(got[c], pr, rel_tol=1e-12, abs_tol=1e-15)
    if stride == 1:
        assert len(seen_slip) == world.num_slip_states == a.num_states - base


@st.composite
def slippery_worlds(draw: st.DrawFn) -> Gridworld:
    w = draw(st.integers(1, 4))
    h = draw(st.integers(2 if w == 1 else 1, 4))
    cells = [(x, y) for x in range(w) for y in range(h)]
    start = draw(st.sampled_from(cells))
    rest = [c for c in cells if c != start]
    region = draw(st.lists(st.sampled_from(rest), min_size=1, max_size=3, unique=True))
    spare = [c for c in rest if c not in region]
    obstacles = draw(st.lists(st.sampled_from(spare), max_size=4, unique=True)) if spare else []
    kinds = draw(st.sampled_from([["adversarial"], ["random"], ["adversarial", "random"]]))
    wumpuses = tuple(Wumpus(tuple(region), moves=k) for k in kinds)
    slip = draw(st.sampled_from([1e-9, 0.1, 0.5, 0.999]))
    return Gridworld(
        w,
        h,
        start,
        wumpuses,
        obstacles=tuple(obstacles),
        wumpus_can_stay=True,
        slip=slip,
    )


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(slippery_worlds())
def test_the_slip_arena_is_the_rule(world):
    check_slip_arena(world)


@pytest.mark.parametrize(("name", "slip"), [("random_wumpus", 0.1), ("mix", 0.5)])
def test_the_slip_arena_of_the_examples(name, slip):
    check_slip_arena(digest_cases()[name].with_slip(slip).world, stride=17)


def test_slip_distribution_and_decode():
    world = Scenario.load(RANDOM_WUMPUS).with_slip(0.2).world
    r, m = world.robot_moves
    assert len(r) == 312 and world.num_free == 49  # 7×7: 4·42 orthogonal + 4·36 diagonal
    dist = world.slip_distribution()
    assert dist.shape == (312, 8) and np.allclose(dist.sum(axis=1), 1)
    corner = np.flatnonzero(r == 0)  # cell (0, 0): N, NE, E enabled
    assert m[corner].tolist() == [0, 1, 2]
    assert np.allclose(dist[corner][:, :3], [[0.8, 0.1, 0.1], [0.1, 0.8, 0.1], [0.1, 0.1, 0.8]])
    base = world.turns * world.num_free * world.num_configs
    turn, rc, _ = world.decode(np.array([base, base + world.num_configs * 3]))
    assert turn.tolist() == [2, 2]
    assert rc.tolist() == [[0, 0], world.free_cells[1].tolist()]  # the next cell's first move


def test_a_cell_without_another_move_keeps_the_move():
    # A 2×1 corridor: from each cell the one move (E, then W) is certain, whatever the slip.
    world = Gridworld(2, 1, (0, 0), (Wumpus(((1, 0),)),), wumpus_can_stay=True, slip=0.9)
    assert world.robot_moves[1].tolist() == [2, 6]
    assert world.slip_distribution().tolist() == [
        [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0],
    ]
    check_slip_arena(world)


# -- what slip does to the solution -----------------------------------------------------------


def test_slip_loses_the_corridor_past_the_wumpus():
    sc = Scenario.from_text(CORRIDOR, source="corridor.toml")
    g, sol = sc.solve()
    assert sol.semantics == "sure" and sol.initial_winning and sol.certify() is None
    # Each pass along the corridor may slip onto the Wumpus's cell (a move along y = 0 from
    # (1, 0), (2, 0) or (3, 0) has it as a slip cell): a crash with probability 1 in the end.
    gs, s2 = sc.with_slip(0.2).solve()
    assert s2.semantics == "almost-sure" and s2.certify() is None
    assert not s2.initial_winning
    r0 = (gs.arena_state < sc.world.num_free * sc.world.num_configs) & ~gs.doomed
    assert not (s2.win & r0).any()  # no robot state is won
    # Without the crash the task is still won almost surely: a slip only adds moves.
    g3, s3 = replace(sc, task="GF a & GF b").with_slip(0.2).solve()
    assert s3.initial_winning and s3.win.all() and s3.certify() is None


def test_slip_keeps_the_corner_world_the_robot_can_keep_away_from():
    """A slip never goes backwards: aiming away from the Wumpus, the robot stays away."""
    sc = Scenario.from_text(CORNER, source="corner.toml")
    assert sc.solve()[1].initial_winning
    g, sol = sc.with_slip(0.3).solve()
    assert sol.semantics == "almost-sure" and sol.initial_winning and sol.certify() is None
    assert ss.verify(g, sol).almost_sure


def test_slip_keeps_a_room_the_wumpus_cannot_enter():
    sc = Scenario.from_text(ROOM, source="room.toml")
    assert sc.world.slip == 0.3 and sc.semantics == "almost-sure"
    g, sol = sc.solve()
    assert sol.initial_winning and sol.certify() is None
    assert ss.verify(g, sol).almost_sure


def some_play_wins(game: ss.Game) -> np.ndarray:
    """States from which some play visits F infinitely often (every player cooperating):
    Z = the states that reach F ∩ Z in one step or more, as a greatest fixpoint."""
    src, _, dst = game.edges()
    z = np.ones(game.num_states, dtype=bool)
    while True:
        reach = np.zeros_like(z)
        frontier = game.accepting & z
        while True:  # the states with a path of one step or more into the frontier's set
            step = np.zeros_like(z)
            step[src[(frontier | reach)[dst]]] = True
            if (step <= reach).all():
                break
            reach |= step
        if (reach == z).all():
            return z
        z = reach


def test_slip_empties_the_patrol_of_the_random_wumpus():
    """GF(r1 & F(r2 & F r3)) & G !crash: every round risks a crash, so its value is 0."""
    g, sol = Scenario.load(RANDOM_WUMPUS).solve()
    assert sol.initial_winning
    g, sol = Scenario.load(RANDOM_WUMPUS).with_slip(0.1).solve()
    assert sol.certify() is None and not sol.win.any()
    # An MDP (no adversarial state) with an empty Win₁: value 0 everywhere. Yet the initial
    # states are not surely lost: some plays win (nature never slips the robot badly).
    assert not (g.owner == ss.Player.ENVIRONMENT).any()
    assert some_play_wins(g)[g.initial].all()


# -- the example whose value is strictly between 0 and 1 -------------------------------------


def positive_attractor(game: ss.Game, target: np.ndarray) -> np.ndarray:
    """States from which ``target`` is reached with positive probability against every
    adversary: a system or random state with some successor inside, an environment state
    with all of them (a reference in numpy, not the core's attractor)."""
    src, _, dst = game.edges()
    deg = np.bincount(src, minlength=game.num_states)
    env = game.owner == ss.Player.ENVIRONMENT
    inside = target.copy()
    while True:
        hits = np.bincount(src, weights=inside[dst], minlength=game.num_states)
        grown = inside | np.where(env, (hits == deg) & (deg > 0), hits > 0)
        if (grown == inside).all():
            return inside
        inside = grown


def reach_lower_bound(game: ss.Game, target: np.ndarray, tol: float = 1e-10) -> np.ndarray:
    """Value iteration from below of max_σ min_τ Pr[reach target]: a lower bound per state."""
    src, _, dst = game.edges()
    off = np.asarray(game.offsets)
    has = off[1:] > off[:-1]
    starts = off[:-1][has]
    owner = game.owner[has]
    sys_, env = owner == ss.Player.SYSTEM, owner == ss.Player.ENVIRONMENT
    prob = np.asarray(game.prob)
    v = target.astype(float)
    for _ in range(100_000):
        w = v[dst]
        step = np.zeros_like(v)
        step[has] = np.where(
            sys_,
            np.maximum.reduceat(w, starts),
            np.where(env, np.minimum.reduceat(w, starts), np.add.reduceat(prob * w, starts)),
        )
        step[target] = 1.0
        if np.abs(step - v).max() < tol:
            return step
        v = step
    raise AssertionError("value iteration did not settle")


def test_the_slippery_wumpus_has_a_value_strictly_between_0_and_1():
    sc = Scenario.load(SLIPPERY_WUMPUS)
    assert sc.world.slip == 0.2 and sc.semantics == "almost-sure"
    g, sol = sc.solve()
    assert sol.certify() is None
    # Without slip the round is won almost surely.
    g0, sol0 = sc.with_slip(0).solve()
    assert sol0.initial_winning
    # With it no initial state is almost surely won: the value is below 1 there (the game has
    # no adversarial state, a finite MDP, where value 1 is almost-sure winning).
    assert not (g.owner == ss.Player.ENVIRONMENT).any()
    assert not sol.win[g.initial].any()
    # Every initial state reaches Win₁ with positive probability: its value is above 0.
    assert positive_attractor(g, sol.win)[g.initial].all()
    # On an MDP the Büchi value is the best probability of reaching Win₁ (its end components
    # are the winning ones); from below, a sound bound: about 0.834 to 0.997.
    lo = reach_lower_bound(g, sol.win)[g.initial]
    assert 0.83 < lo.min() < 0.84 and 0.99 < lo.max() < 1


# -- runs, pictures, Gym, sweeps --------------------------------------------------------------


def test_a_slippery_run_tells_the_slips(tmp_path):
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sc = Scenario.from_text(ROOM, source="room.toml")
    r = experiment.run(sc)
    fig = r.figures()
    assert fig["slip"] == 0.3 and fig["semantics"] == "almost-sure"
    assert fig["crashes"] == 0 and fig["dead_ends"] == 0 and fig["f_visits"] > 0
    # One slip move per robot move, one Wumpus move after each (300 steps: 100 rounds).
    assert fig["environment_moves"] == 2 * fig["physical_actions"] == 200
    texts = [describe_step(r, i) for i in range(r.sim.steps)]
    assert any("robot set off" in t for t in texts)
    assert any("as it meant" in t for t in texts)
    assert any("robot slipped" in t and "(it meant" in t for t in texts)
    # A frame after the robot's choice shows it on the cell it leaves (a slip state).
    step = next(i for i, t in enumerate(texts) if "set off" in t)
    ax = plt.figure().add_subplot()
    draw_frame(ax, r, step)
    plt.close("all")
    assert write_gif(r, tmp_path / "room.gif", steps=8) == 8


def test_the_wumpus_env_slips():
    env = WumpusEnv(scenario=ROOT / "examples" / "data" / "random_wumpus.toml", slip=0.5)
    assert env.scenario.world.slip == 0.5 and env.semantics == "almost-sure"
    sc = Scenario.from_text(ROOM, source="room.toml")
    env = WumpusEnv(scenario=sc, render_mode="ansi")
    obs, info = env.reset(seed=0)
    slip_obs = 2 * sc.world.num_free  # the slip turn's classes follow the two turns'
    slipped = False
    for _ in range(40):
        obs, _, term, trunc, info = env.step(int(np.flatnonzero(info["action_mask"][:8])[0]))
        if info["applied"]:
            first = info["observations"][0]
            assert first >= slip_obs  # the slip state's observation comes first
            slipped = True
        assert not term
    assert slipped and "R" in env.render()
    with pytest.raises(ModelError, match="slip"):
        WumpusEnv(size=5, slip=1.0)


def test_check_env_on_a_slippery_wumpus():
    env = gym.make("sensynth/Wumpus-v0", size=5, slip=0.2, max_steps=30)
    check_env(env.unwrapped)


def test_a_slip_axis(tmp_path):
    # An adversarial Wumpus: the semantics is "sure" without slip, "almost-sure" with it.
    base = ROOM.replace("slip = 0.3\n", "").replace('moves = "random"\n', "")
    (tmp_path / "room.toml").write_text(base)
    sw = tmp_path / "sweep.toml"
    sw.write_text('scenario = "room.toml"\n[axes]\nslip = [0, 0.25, 1.5]\nsteps = [40]\n')
    sweep = load_sweep(sw)
    assert sweep.axes[0].kind == "scenario" and sweep.axes[0].target == ("robot", "slip")
    rows = run_sweep(sweep, workers=1)
    zero, some, bad = rows
    assert (zero["status"], zero["semantics"], zero["slip"]) == ("ok", "sure", 0)
    assert (some["status"], some["semantics"], some["initial_winning"]) == (
        "ok",
        "almost-sure",
        True,
    )
    # Two environment moves per robot move (the slip, the Wumpus), the run cut anywhere.
    assert 0 <= 2 * some["physical_actions"] - some["environment_moves"] <= 2
    assert bad["status"] == "failed" and "robot.slip: must be < 1, got 1.5" in bad["error"]
    # The dotted key is the same axis; both at once is an error.
    sw.write_text('scenario = "room.toml"\n[axes]\n"robot.slip" = [0.1]\n')
    assert load_sweep(sw).axes[0].target == ("robot", "slip")
    sw.write_text('scenario = "room.toml"\n[axes]\nslip = [0.1]\n"robot.slip" = [0.2]\n')
    with pytest.raises(FormatError, match="'robot.slip' has two axes"):
        load_sweep(sw)
    # The verify job's head has the column too.
    sw.write_text('scenario = "room.toml"\njob = "verify"\n[axes]\nslip = [0.25]\n')
    (row,) = run_sweep(load_sweep(sw), workers=1)
    assert (row["status"], row["slip"], row["semantics"]) == ("ok", 0.25, "almost-sure")
    assert row["almost_sure"] is True


# -- bad values -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("1", "robot.slip: must be < 1, got 1"),
        ("1.0", "robot.slip: must be < 1, got 1.0"),
        ("-0.1", "robot.slip: must be >= 0, got -0.1"),
        ("nan", "robot.slip: must be >= 0, got nan"),
        ("inf", "robot.slip: must be < 1, got inf"),
        ('"0.1"', 'robot.slip: expected a number in [0, 1), got "0.1" (a string)'),
        ("true", "robot.slip: expected a number in [0, 1), got true (a boolean)"),
        ("[0.1]", "robot.slip: expected a number in [0, 1), got [0.1] (an array)"),
    ],
)
def test_bad_slip_values_are_refused_in_one_line(value, message):
    text = ROOM.replace("slip = 0.3", f"slip = {value}")
    with pytest.raises(FormatError) as e:
        Scenario.from_text(text, source="room.toml")
    assert str(e.value) == f"room.toml:8: {message}"


@pytest.mark.parametrize("value", [1, 1.0, -0.5, float("nan"), float("inf"), True, "0.1", None])
def test_bad_slip_values_are_refused_by_the_model(value):
    sc = Scenario.from_text(ROOM, source="room.toml")
    if value is None:
        assert sc.with_slip(None) is sc
        return
    with pytest.raises(ModelError, match=r"with_slip\(.*\): slip .* is not a probability"):
        sc.with_slip(value)
    with pytest.raises(ModelError, match=r"gridworld: slip .* is not a probability in \[0, 1\)"):
        replace(sc.world, slip=value)


def test_the_slip_states_count_in_the_state_budget():
    p = size_problem(
        width=1024, height=1024, num_obstacles=0, region_sizes=[500], slip_moves=8 * 1024 * 1024
    )
    assert p is not None and p.is_budget and "robot moves" in p.message
    assert size_problem(width=1024, height=1024, num_obstacles=0, region_sizes=[500]) is None
    big = Scenario.default(64)
    with pytest.raises(BudgetError, match="over the memory budget"):
        big.with_slip(0.1).world.arena(max_memory=10**6)


def test_slip_round_trips_through_toml():
    sc = Scenario.from_text(ROOM, source="room.toml")
    back = Scenario.from_text(sc.to_toml(), source="room.toml")
    assert back == sc and back.world.slip == 0.3
    assert "slip" not in Scenario.default(5).to_toml()
