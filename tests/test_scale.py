"""The implicit product (edges computed from the arena and the automaton) against the stored
one: the same game seen from Python (edges, exports, pickles), the same solution (Win₁, ranks,
WS, allow) and the same closed-loop runs, on gridworlds and on seeded random arenas. Also the
benchmark helpers: the winnable layouts are winnable, the baseline report parses."""

from __future__ import annotations

import pickle
import sys
from pathlib import Path

import numpy as np
import pytest

import sensynth as ss
from sensynth.gridworld import Scenario

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))

import run as bench  # noqa: E402


def build(monkeypatch: pytest.MonkeyPatch, mode: str, make):
    """The game made by ``make()`` with its product stored as ``mode`` says."""
    monkeypatch.setenv("SENSYNTH_PRODUCT", mode)
    try:
        return make()
    finally:
        monkeypatch.delenv("SENSYNTH_PRODUCT")


def solution_arrays(sol: ss.Solution) -> tuple[np.ndarray, ...]:
    return sol.win, sol.rank, sol.strategy, sol.allowed


def assert_same_game_and_solution(ex: ss.Game, im: ss.Game) -> None:
    se, si = ss.solve(ex), ss.solve(im)
    assert not se.core.implicit_product and si.core.implicit_product
    assert ex.num_states == im.num_states and ex.num_edges == im.num_edges
    np.testing.assert_array_equal(ex.offsets, im.offsets)
    for a, b in zip(ex.edges(), im.edges()):
        np.testing.assert_array_equal(a, b)
    for a, b in zip(solution_arrays(se), solution_arrays(si)):
        np.testing.assert_array_equal(a, b)
    assert si.certify() is None
    assert se.num_layers == si.num_layers
    q = int(im.initial[0])
    for act in im.action_names(q):
        assert im.successor(q, act) == ex.successor(q, act)


SCENARIOS = [
    lambda: Scenario.default(7),
    lambda: Scenario.default(7, region="full"),
    lambda: Scenario.default(7, wumpuses=2),
    lambda: Scenario.default(9, region="square"),
    lambda: bench.ring_scenario(12, 6, 2),
]


@pytest.mark.parametrize("make", SCENARIOS)
def test_implicit_gridworld_products_are_the_stored_ones(monkeypatch, make):
    ex = build(monkeypatch, "explicit", lambda: make().game())
    im = build(monkeypatch, "implicit", lambda: make().game())
    assert_same_game_and_solution(ex, im)
    assert ex.to_pgsolver() == im.to_pgsolver()
    assert ex.to_hoa() == im.to_hoa()


def random_arena(rng: np.random.Generator, n: int) -> ss.Arena:
    owner = rng.integers(1, 3, size=n)
    src, act, dst = [], [], []
    for q in range(n):
        for a in range(3):
            if rng.random() < 0.7:
                src.append(q)
                act.append(a)
                dst.append(int(rng.integers(n)))
    return ss.Arena.from_arrays(
        owner=owner,
        src=src,
        action=act,
        dst=dst,
        props=["a", "b"],
        labels=rng.random((n, 2)) < 0.4,
        sys_actions=["x", "y", "z"],
        env_actions=["u", "v", "w"],
        initial=[int(rng.integers(n))],
    )


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("task", ["GF a & G !b", "GF a & GF b", "G(a -> F b) & GF !a"])
def test_implicit_random_products_are_the_stored_ones(monkeypatch, seed, task):
    rng = np.random.default_rng(seed)
    arena = random_arena(rng, int(rng.integers(5, 300)))
    ex = build(monkeypatch, "explicit", lambda: ss.product(arena, task))
    im = build(monkeypatch, "implicit", lambda: ss.product(arena, task))
    assert_same_game_and_solution(ex, im)


def test_an_implicit_game_pickles_and_plans_like_the_stored_one(monkeypatch):
    make = lambda: Scenario.default(7, wumpuses=2).game()  # noqa: E731
    ex = build(monkeypatch, "explicit", make)
    im = build(monkeypatch, "implicit", make)
    se, si = ss.solve(ex), ss.solve(im)
    back = pickle.loads(pickle.dumps(si))
    assert not back.core.implicit_product  # a pickle stores the edges
    np.testing.assert_array_equal(back.win, si.win)
    np.testing.assert_array_equal(back.allowed, si.allowed)
    for mode in ("paper", "rank", "greedy"):
        a = ss.simulate(ex, se, steps=300, seed=3, mode=mode).summary()
        b = ss.simulate(im, si, steps=300, seed=3, mode=mode).summary()
        for k in ("sensing_actions", "f_visits", "max_belief", "dead_ends"):
            assert a[k] == b[k], (mode, k)


def test_auto_mode_keeps_small_products_stored():
    g = Scenario.default(7).game()
    assert not ss.solve(g).core.implicit_product


@pytest.mark.parametrize(
    "params",
    [{"size": 12, "ring": 6, "wumpuses": 2}, {"size": 10, "region": "ring", "wumpuses": 2}],
)
def test_benchmark_ring_layouts_are_winnable(params):
    g = bench.scenario_for(params).game()
    sol = ss.solve(g)
    assert sol.initial_winning
    assert np.count_nonzero(sol.win) > 0.5 * g.num_states


def test_the_baseline_report_parses():
    rows = bench.baseline_rows(bench.BASELINE)
    assert {"wumpus7", "wumpus64", "random1e7"} <= set(rows)
    assert all(r["build"] > 0 and r["solve"] > 0 and r["rss"] > 0 for r in rows.values())
    assert bench.baseline_rows(ROOT / "no-such-report.md") == {}


@pytest.mark.parametrize("seed", range(20))
def test_implicit_random_products_match_the_reference_solver(monkeypatch, seed):
    """Win₁ and the rank layers of implicit products (several Büchi rounds, doomed states)
    against the naive fixed point of tests/reference.py: the solver's kept environment
    counters, byte words and sorted frontiers checked independently of the stored product."""
    from reference import buchi_win, ranks, ref_game_of

    rng = np.random.default_rng(100 + seed)
    arena = random_arena(rng, int(rng.integers(5, 200)))
    task = ["GF a & G !b", "GF a & GF b", "G(a -> F b) & GF !a", "GF(a & X b) & G(b -> X !b)"][
        seed % 4
    ]
    game = build(monkeypatch, "implicit", lambda: ss.product(arena, task))
    sol = ss.solve(game)
    assert sol.core.implicit_product
    n = game.num_states
    rg = ref_game_of(game)
    win = buchi_win(rg) - {n}
    assert win == set(np.flatnonzero(sol.win).tolist())
    layer = ranks(rg, win)
    assert {q: int(sol.rank[q]) for q in win} == layer
