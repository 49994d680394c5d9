"""Self-checks of the exact value oracle (tests/quant_reference.py), so that it can be trusted
to check ss.values: hand examples with known values, agreement with the qualitative solver
(value 1 exactly on Win₁) and with a support-only brute force (value 0 exactly where the
system cannot win with positive probability), the one-step fixed point, determinacy, optimal
strategies, and reachability against value iteration."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import quant_reference as qr
import sensynth as ss
from stochastic_reference import StochGame, almost_sure_win
from storm_reference import mdp_choices, storm_values
from strategies import QuantCase, any_quant_games, explicit_game

F = Fraction


def test_a_chain_with_two_bsccs():
    # 0 stays with 1/2, moves to the BSCC {1, 3} (holds F state 3) with 1/8 and to the
    # rejecting BSCC {2} with 3/8: Pr_0[GF F] = (1/8) / (1 - 1/2) = 1/4. State 4 moves to 0
    # or into {1, 3} with 1/2 each: 1/2 * 1/4 + 1/2 = 5/8.
    rows = [
        {0: F(1, 2), 1: F(1, 8), 2: F(3, 8)},
        {3: F(1)},
        {2: F(1)},
        {1: F(1)},
        {0: F(1, 2), 3: F(1, 2)},
    ]
    assert qr.bsccs(rows) == [frozenset({1, 3}), frozenset({2})]
    assert qr.markov_chain_buchi(rows, {3}) == [F(1, 4), F(1), F(0), F(1), F(5, 8)]
    # F only in the transient part: visited finitely often, value 0 everywhere.
    assert qr.markov_chain_buchi(rows, {0, 4}) == [F(0)] * 5
    # Absorbing states: accepting wins, rejecting loses.
    assert qr.markov_chain_buchi([{0: F(1)}, {1: F(1)}], {0}) == [F(1), F(0)]


def test_the_same_chain_as_a_dtmc_game():
    owner = [3, 3, 3, 3, 3]
    succ = [{"x": 0, "y": 1, "z": 2}, {"x": 3}, {"x": 2}, {"x": 1}, {"x": 0, "y": 3}]
    prob = [{"x": 0.5, "y": 0.125, "z": 0.375}, None, None, None, None]
    v = qr.game_values(owner, succ, {3}, prob=prob)
    assert v == [F(1, 4), F(1), F(0), F(1), F(5, 8)]
    game = explicit_game(owner, succ, {3}, [0], prob=prob)
    assert qr.values(qr.from_game(game)) == v


# The issue's example: adversary state 0 in F loops on itself (x) or gambles on a fair coin
# (y, to random state 1) between a won state 2 (a system self-loop in F) and a lost sink 3
# (a system state without moves). Looping forever visits F infinitely often, so the
# adversary gambles: value 1/2, although the almost-sure region {2} is reached with
# probability 0 against the looping adversary.
HALF = dict(owner=[2, 3, 1, 1], succ=[{"x": 0, "y": 1}, {"x": 2, "y": 3}, {"a": 2}, {}])


def test_the_issues_half_example():
    g = qr.qgame(HALF["owner"], HALF["succ"], {0, 2})
    assert qr.values(g) == [F(1, 2), F(1, 2), F(1), F(0)]
    sigma, tau = qr.optimal_strategies(g)
    assert tau == {0: "y"}
    assert qr.value_of_system_strategy(g, sigma) == [F(1, 2), F(1, 2), F(1), F(0)]
    # Against the looping adversary the system gets 1 at 0.
    assert qr.value_against_adversary(g, {0: "x"})[0] == 1
    # Not the best probability of reaching Win₁ = {2}: the adversary keeps that at 0.
    game = explicit_game(HALF["owner"], HALF["succ"], {0, 2}, [0])
    win = set(np.flatnonzero(ss.solve(game).win).tolist())
    assert win == {2}
    as_mdp = qr.qgame([1, 3, 1, 1], HALF["succ"], {0, 2})  # the adversary as the chooser
    assert qr.reach_values(as_mdp, win, maximize=False)[0] == 0
    assert qr.reach_values(as_mdp, win, maximize=True)[0] == F(1, 2)


def test_a_pure_mdp_with_a_known_value():
    # System state 0: a -> random 1 (uniform over won 3, lost 4, lost 5: 1/3), b -> random 2
    # (won 1/4, lost 1/4, back to 0 1/2: x = 1/4 + x/2, so 1/2). Best: always b, 1/2.
    owner = [1, 3, 3, 1, 1, 1]
    succ = [{"a": 1, "b": 2}, {"x": 3, "y": 4, "z": 5}, {"x": 3, "y": 4, "z": 0}, {"a": 3}, {}, {}]
    prob = [None, None, {"x": 0.25, "y": 0.25, "z": 0.5}, None, None, None]
    g = qr.qgame(owner, succ, {3}, prob=prob)
    assert qr.values(g) == [F(1, 2), F(1, 3), F(1, 2), F(1), F(0), F(0)]
    assert qr.value_of_system_strategy(g, {0: "a", 3: "a"})[0] == F(1, 3)
    assert qr.optimal_strategies(g)[0] == {0: "b", 3: "a"}
    # Reachability of the won state agrees, as Storm's Pmax/Pmin would give it.
    assert qr.reach_values(g, {3}, maximize=True)[0] == F(1, 2)
    assert qr.reach_values(g, {3}, maximize=False)[0] == F(1, 3)


def test_dead_ends_and_doomed_states():
    # 0: system dead end (0); 1: environment dead end (1, a win); 2: a doomed system state
    # in F looping on itself (0: its moves are ignored); 3: random into 1 or 2 (1/2).
    g = qr.qgame([1, 2, 1, 3], [{}, {}, {"a": 2}, {"x": 1, "y": 2}], {2}, doomed={2})
    assert qr.values(g) == [F(0), F(1), F(0), F(1, 2)]
    # A Büchi loop, not reachability: F at 0 once, then a rejecting loop at 1.
    g = qr.qgame([1, 1], [{"a": 1}, {"a": 1}], {0})
    assert qr.values(g) == [F(0), F(0)]


def test_the_guard_refuses_big_games():
    # 13 system states with 2 moves each: 8192 strategies.
    g = qr.qgame([1] * 13, [{"a": q, "b": (q + 1) % 13} for q in range(13)], {0})
    with pytest.raises(AssertionError, match="strategy pairs exceed"):
        qr.values(g)


def test_probabilities_are_read_exactly_and_normalised():
    g = qr.qgame(
        [3, 1, 1],
        [{"x": 1, "y": 2}, {"a": 1}, {"a": 2}],
        {1},
        prob=[{"x": 0.1, "y": 0.9}, None, None],
    )
    assert sum(g.prob[0].values()) == 1
    assert qr.values(g)[0] == g.prob[0]["x"]
    assert abs(float(g.prob[0]["x"]) - 0.1) < 1e-16


@settings(max_examples=200, deadline=None)
@given(any_quant_games())
def test_the_converter_reads_a_game_back_as_described(case: QuantCase):
    assert qr.from_game(case.game()) == case.ref()


@settings(max_examples=200, deadline=None)
@given(any_quant_games())
def test_value_one_exactly_on_the_almost_sure_region(case: QuantCase):
    v = qr.values(case.ref())
    win = set(np.flatnonzero(ss.solve(case.game()).win).tolist())
    assert {q for q, x in enumerate(v) if x == 1} == win
    # And the existing brute force of the almost-sure region (support only) agrees.
    ref = StochGame(case.owner, case.succ, case.accepting, case.initial, case.doomed)
    assert almost_sure_win(ref) == win
    assert all(0 <= x <= 1 for x in v)


@settings(max_examples=200, deadline=None)
@given(any_quant_games())
def test_value_zero_exactly_where_the_system_cannot_win_with_positive_probability(
    case: QuantCase,
):
    g = case.ref()
    v = qr.values(g)
    assert {q for q, x in enumerate(v) if x > 0} == qr.positive_win(g)


@settings(max_examples=200, deadline=None)
@given(any_quant_games())
def test_values_are_a_fixed_point_of_the_one_step_operator(case: QuantCase):
    g = case.ref()
    v = qr.values(g)
    assert qr.one_step(g, v) == v


@settings(max_examples=150, deadline=None)
@given(any_quant_games())
def test_determinacy_and_optimal_strategies(case: QuantCase):
    g = case.ref()
    sys_s, env_s, m = qr.value_matrix(g)
    v = qr.values(g)
    max_min = [
        max(min(m[i][j][q] for j in range(len(env_s))) for i in range(len(sys_s)))
        for q in range(g.n)
    ]
    min_max = [
        min(max(m[i][j][q] for i in range(len(sys_s))) for j in range(len(env_s)))
        for q in range(g.n)
    ]
    assert max_min == min_max == v
    sigma, tau = qr.optimal_strategies(g)
    assert qr.value_of_system_strategy(g, sigma) == v
    assert qr.value_against_adversary(g, tau) == v
    # No strategy does better than the value, none concedes less.
    for s in sys_s[:8]:
        assert all(x <= y for x, y in zip(qr.value_of_system_strategy(g, s), v))
    for t in env_s[:8]:
        assert all(x >= y for x, y in zip(qr.value_against_adversary(g, t), v))


@settings(max_examples=100, deadline=None)
@given(any_quant_games(max_states=6), st.booleans(), st.data())
def test_reachability_against_value_iteration(case: QuantCase, maximize: bool, data):
    # An MDP: environment states become the chooser's (owner 1), dead ends stay put.
    g = qr.qgame([1 if o == 2 else o for o in case.owner], case.succ, (), (), case.prob)
    target = set(data.draw(st.sets(st.integers(0, g.n - 1))))
    exact = qr.reach_values(g, target, maximize=maximize)
    opt = max if maximize else min
    x = [0.0] * g.n  # value iteration from below converges to the reachability values
    for _ in range(3000):
        x = [
            1.0
            if q in target
            else x[q]
            if not g.succ[q]
            else sum(float(g.prob[q][a]) * x[d] for a, d in g.succ[q].items())
            if g.owner[q] == 3
            else opt(x[d] for d in g.succ[q].values())
            for q in range(g.n)
        ]
    for q in range(g.n):
        assert x[q] <= exact[q] + 1e-12
        assert float(exact[q]) - x[q] < 1e-6
    # Zero exactly where the target is out of reach (Pmax) or avoidable surely (Pmin).
    assert zero_by_graph(g, target, maximize=maximize) == {q for q in range(g.n) if exact[q] == 0}


def zero_by_graph(g: qr.QGame, target: set[int], *, maximize: bool) -> set[int]:
    """Pmax = 0: the target is out of reach along any moves. Pmin = 0: the chooser can stay
    out of it forever (the greatest set of non-target states where a random state has all
    its successors, the chooser some, a dead end none needed)."""
    z = set(range(g.n)) - target
    while True:
        keep = set()
        for q in z:
            ds = set(g.succ[q].values())
            if not ds or (ds <= z if maximize or g.owner[q] == 3 else ds & z):
                keep.add(q)
        if keep == z:
            return z
        z = keep


@pytest.mark.parametrize("maximize", [True, False], ids=["Pmax", "Pmin"])
def test_mdp_values_agree_with_storm(tmp_path, maximize: bool):
    # Random games read as MDPs: every choice state the system's (Pmax) or the adversary's
    # (Pmin); Storm's sound engine on the same MDP, for GF "acc" and for F "t".
    sp = pytest.importorskip("stormpy")
    from strategies import random_quant_game

    opt = "Pmax" if maximize else "Pmin"
    chooser = qr.SYSTEM if maximize else qr.ENVIRONMENT

    def storm(choices, labels, prop):
        return storm_values(sp, tmp_path / "m.drn", choices, labels, prop)

    mid = 0
    for seed in range(120):
        case = random_quant_game(seed)
        owner = [o if o == qr.RANDOM else chooser for o in case.owner]
        g = qr.qgame(owner, case.succ, case.accepting, case.doomed, case.prob)
        v = qr.values(g)
        mid += sum(0 < x < 1 for x in v)
        got = storm(
            mdp_choices(g, case.prob, buchi=True),
            {"acc": set(g.accepting) | {g.n}},
            f'{opt}=? [GF "acc"]',
        )
        assert got[: g.n] == pytest.approx([float(x) for x in v], abs=1e-6), seed
        target = {q for q in range(g.n) if (seed + q) % 3 == 0}
        reach = qr.reach_values(g, target, maximize=maximize)
        got = storm(mdp_choices(g, case.prob, buchi=False), {"t": target}, f'{opt}=? [F "t"]')
        assert got == pytest.approx([float(x) for x in reach], abs=1e-6), seed
    assert mid > 50  # the draws do give values strictly between 0 and 1
