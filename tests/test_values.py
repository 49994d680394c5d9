"""ss.values (issue #27): certified value intervals of 2½-player Büchi games, against the
exact brute-force oracle tests/quant_reference.py on random games, by hand on the issue's ½
example, a pure MDP and a pure DTMC, and bad input.

The contract checked: lo ≤ value ≤ hi at every state with hi − lo ≤ ε, value 1 exactly on
ss.solve's almost-sure region, a system strategy that guarantees lo and an adversary
strategy that concedes no more than hi (both evaluated exactly, from action ids read
through the game's action names), the interval at the initial states, and certify().
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import quant_reference as qr
import sensynth as ss
from storm_reference import mdp_choices, storm_values
from strategies import QuantCase, any_quant_games, explicit_game, random_quant_game

F = Fraction
STRATEGY_SLACK = 1e-12  # float rounding allowed when comparing a strategy's exact value
# Containment is checked up to a few ulps: where a game's probabilities are not exact in
# binary (uniform thirds are 0.333...3 three times, summing to 1 only after rounding), its
# exact value depends on how the rounding is read (the oracle divides by the exact sum; the
# core may take the last move as 1 minus the others) and is only defined to about 1e-16.
# test_bounds_are_rounded_outwards checks strict containment where the probabilities are
# exact floats.
ROUNDING_SLACK = F(1, 10**15)
STORM_SLACK = 2e-6  # Storm's sound engine: within its default precision 1e-6 (relative)


def strategy_of(game: ss.Game, ids: np.ndarray, player: int) -> qr.Strategy:
    """A result's strategy (action ids per state) as the oracle's state -> action name.

    Checks its shape on the way: an action enabled at every choice state of ``player`` (a
    state it owns, not doomed, with a move), -1 at every state of another owner and at
    ``player``'s dead ends; a doomed state's entry is free (its moves do not matter)."""
    g = qr.from_game(game)
    names = game.sys_actions if player == qr.SYSTEM else game.env_actions
    assert ids.dtype == np.int64 and ids.shape == (game.num_states,)
    choose = set(qr.choice_states(g, player))
    out: qr.Strategy = {}
    for q, a in enumerate(ids.tolist()):
        if q in choose:
            assert 0 <= a < len(names) and names[a] in g.succ[q], f"state {q}: action id {a}"
            out[q] = names[a]
        elif q not in g.doomed or g.owner[q] != player:
            assert a == -1, f"state {q} (owner {g.owner[q]}): {a}, not -1"
    return out


def check_values(
    game: ss.Game,
    res: ss.Values,
    exact: list[Fraction],
    epsilon: float,
    *,
    slack: Fraction = ROUNDING_SLACK,
) -> None:
    """Every promise of a result, against the exact values (containment up to ``slack``)."""
    n = game.num_states
    assert isinstance(res, ss.Values)
    assert res.game is game
    assert res.epsilon == epsilon
    for a in (res.lo, res.hi):
        assert a.dtype == np.float64 and a.shape == (n,)
    lo, hi = res.lo.tolist(), res.hi.tolist()
    for q in range(n):
        # Exact comparisons: a float converts to a Fraction without rounding.
        assert F(lo[q]) - slack <= exact[q] <= F(hi[q]) + slack, (
            f"state {q}: {exact[q]} not in [{lo[q]}, {hi[q]}]"
        )
        assert 0 <= lo[q] <= hi[q] <= 1
        assert hi[q] - lo[q] <= epsilon, f"state {q}: width {hi[q] - lo[q]} > {epsilon}"
    assert res.complete is True
    # Value 1 exactly on the almost-sure region (lo = 1 there, lo ≤ value < 1 elsewhere).
    win = ss.solve(game).win
    assert np.array_equal(res.lo == 1, win)
    assert (res.hi[win] == 1).all()
    # The initial interval: the smallest lo and the smallest hi over the initial states.
    init = game.initial
    assert tuple(res.initial) == (res.lo[init].min(), res.hi[init].min())
    # The two strategies, evaluated exactly on their own one-player MDPs.
    g = qr.from_game(game)
    sigma = strategy_of(game, res.strategy, qr.SYSTEM)
    tau = strategy_of(game, res.adversary_strategy, qr.ENVIRONMENT)
    got = qr.value_of_system_strategy(g, sigma)
    conceded = qr.value_against_adversary(g, tau)
    for q in range(n):
        assert float(got[q]) >= lo[q] - STRATEGY_SLACK, f"state {q}: σ gets {got[q]} < lo {lo[q]}"
        assert float(conceded[q]) <= hi[q] + STRATEGY_SLACK, (
            f"state {q}: τ concedes {conceded[q]} > hi {hi[q]}"
        )
    assert res.certify() is True


@settings(max_examples=300, deadline=None)
@given(any_quant_games(), st.sampled_from([1e-6, 1e-6, 1e-3, 0.25]))
def test_intervals_hold_the_exact_values_on_random_games(case: QuantCase, epsilon: float):
    game = case.game()
    res = ss.values(game) if epsilon == 1e-6 else ss.values(game, epsilon=epsilon)
    slack = F(0) if binary_exact(case) else ROUNDING_SLACK
    check_values(game, res, qr.values(case.ref()), epsilon, slack=slack)


def binary_exact(case: QuantCase) -> bool:
    """Are all of the game's probabilities exact floats (given ones are k/16, uniform ones
    over 1, 2 or 4 moves), so that the game is exactly the one described?"""
    return all(
        o != qr.RANDOM or len(s) in (1, 2, 4) or (case.prob is not None and case.prob[q])
        for q, (o, s) in enumerate(zip(case.owner, case.succ))
    )


@pytest.mark.parametrize("seed", range(40))
def test_strategies_keep_their_promises_on_bigger_games(tmp_path, seed: int):
    # Up to 40 states and no limit on the strategies, too many to enumerate: each strategy
    # is evaluated on its own MDP by Storm's sound engine (Pmin against σ, Pmax against τ).
    # val(σ) ≤ value ≤ val(τ), so lo ≤ val(σ) and val(τ) ≤ hi with hi − lo ≤ ε certify the
    # interval up to Storm's precision.
    sp = pytest.importorskip("stormpy")
    case = random_quant_game(10_000 + seed, max_states=40, max_pairs=2**62)
    game = case.game()
    res = ss.values(game)
    n, g = game.num_states, qr.from_game(game)
    assert (res.hi - res.lo <= 1e-6).all() and res.complete is True
    assert np.array_equal(res.lo == 1, ss.solve(game).win)
    acc = {"acc": set(g.accepting) | {n}}
    sigma = strategy_of(game, res.strategy, qr.SYSTEM)
    tau = strategy_of(game, res.adversary_strategy, qr.ENVIRONMENT)
    path = tmp_path / "m.drn"
    got = storm_values(
        sp, path, mdp_choices(g, case.prob, buchi=True, fixed=sigma), acc, 'Pmin=? [GF "acc"]'
    )
    conceded = storm_values(
        sp, path, mdp_choices(g, case.prob, buchi=True, fixed=tau), acc, 'Pmax=? [GF "acc"]'
    )
    for q in range(n):
        assert got[q] >= res.lo[q] - STORM_SLACK, f"state {q}: σ gets {got[q]} < lo {res.lo[q]}"
        assert conceded[q] <= res.hi[q] + STORM_SLACK, f"state {q}: τ concedes {conceded[q]}"
    assert res.certify() is True


def test_the_issues_half_example():
    # Adversary state 0 in F loops (x) or gambles (y) on a fair coin between a won state 2
    # and a lost sink 3: value 1/2, though Win₁ = {2} is reached with probability 0 against
    # the looping adversary.
    owner, succ = [2, 3, 1, 1], [{"x": 0, "y": 1}, {"x": 2, "y": 3}, {"a": 2}, {}]
    game = explicit_game(owner, succ, {0, 2}, [0])
    res = ss.values(game)
    check_values(game, res, [F(1, 2), F(1, 2), F(1), F(0)], 1e-6)
    assert res.initial[0] <= 0.5 <= res.initial[1]
    # Gambling is the only adversary move that concedes no more than 1/2 + ε.
    assert res.adversary_strategy[0] == game.env_actions.index("y")
    assert res.strategy.tolist() == [-1, -1, game.sys_actions.index("a"), -1]


def test_a_pure_mdp():
    # No environment state: system state 0 picks a (1/3) or b (1/4 won, 1/4 lost, 1/2 back:
    # 1/2); the best is b.
    owner = [1, 3, 3, 1, 1, 1]
    succ = [{"a": 1, "b": 2}, {"x": 3, "y": 4, "z": 5}, {"x": 3, "y": 4, "z": 0}, {"a": 3}, {}, {}]
    prob = [None, None, {"x": 0.25, "y": 0.25, "z": 0.5}, None, None, None]
    game = explicit_game(owner, succ, {3}, [0], prob=prob)
    res = ss.values(game)
    check_values(game, res, [F(1, 2), F(1, 3), F(1, 2), F(1), F(0), F(0)], 1e-6)
    assert res.strategy[0] == game.sys_actions.index("b")
    assert (res.adversary_strategy == -1).all()


def test_a_pure_dtmc():
    # Only random states: 0 stays with 1/2, enters the accepting BSCC {1, 3} with 1/8 and
    # the rejecting {2} with 3/8 (1/4); 4 goes to 0 or 3 (5/8).
    owner = [3, 3, 3, 3, 3]
    succ = [{"x": 0, "y": 1, "z": 2}, {"x": 3}, {"x": 2}, {"x": 1}, {"x": 0, "y": 3}]
    prob = [{"x": 0.5, "y": 0.125, "z": 0.375}, None, None, None, None]
    game = explicit_game(owner, succ, {3}, [0, 4], prob=prob)
    res = ss.values(game)
    check_values(game, res, [F(1, 4), F(1), F(0), F(1), F(5, 8)], 1e-6)
    assert (res.strategy == -1).all() and (res.adversary_strategy == -1).all()
    assert res.initial[0] <= 0.25 <= res.initial[1]


def test_bounds_are_rounded_outwards():
    # Values that are not floats, strictly contained, on probabilities exact in binary (so
    # the game is exactly the one described): 1/3 at state 0 (1/4 won, 1/2 lost, 1/4 again:
    # v = 1/4 + v/4) and 2/3 at state 1 (1/2 won, 1/4 lost, 1/4 again). The nearest float to
    # 1/3 lies below it and the nearest to 2/3 above it: lo must round down, hi up.
    owner = [3, 3, 1, 1]
    succ = [{"x": 2, "y": 3, "z": 0}, {"x": 2, "y": 3, "z": 1}, {"a": 2}, {}]
    prob = [{"x": 0.25, "y": 0.5, "z": 0.25}, {"x": 0.5, "y": 0.25, "z": 0.25}, None, None]
    game = explicit_game(owner, succ, {2}, [0, 1], prob=prob)
    exact = [F(1, 3), F(2, 3), F(1), F(0)]
    assert qr.game_values(owner, succ, {2}, prob=prob) == exact
    check_values(game, ss.values(game), exact, 1e-6, slack=F(0))


@pytest.mark.parametrize("epsilon", [0.0, -1e-6, 1.0, 1.5, math.nan])
def test_bad_epsilon_is_refused_with_one_clear_line(epsilon: float):
    game = explicit_game([1], [{"a": 0}], {0}, [0])
    with pytest.raises(ss.InvalidArgumentError, match="epsilon") as e:
        ss.values(game, epsilon=epsilon)
    assert isinstance(e.value, ValueError)
    assert "\n" not in str(e.value)
