from dataclasses import replace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import sensynth as ss
from sensynth.gridworld import Scenario
from strategies import to_game
from test_planner import games_with_sensors, guessing_game


def test_default_wumpus_is_dead_end_free_and_almost_sure_in_every_mode():
    g, sol = Scenario.default().solve()
    for mode in ss.planner.MODES:
        v = ss.verify(g, sol, mode=mode)
        assert v.complete and v.dead_end_free and v.almost_sure is True, mode
        assert v.configurations > 100


def test_too_few_sensors_gives_a_counterexample_that_replays():
    # Nine smell sensors around the ring: enough for the start, not for every belief met.
    cells = ((2, 0), (3, 0), (4, 1), (4, 2), (0, 3), (4, 3), (1, 4), (2, 4), (3, 4))
    sc = Scenario.default()
    few = replace(sc, world=replace(sc.world, sensor_cells=cells))
    g, sol = few.solve()
    v = ss.verify(g, sol)
    assert not v.dead_end_free and v.counterexample is not None
    cx = v.counterexample
    assert len(cx.steps) > 0
    assert ss.replay(g, cx, solution=sol)
    # Shortest: no dead end is met along the counterexample before its end.
    for k in range(len(cx.steps)):
        prefix = replace(cx, steps=cx.steps[:k])
        assert not ss.replay(g, prefix, solution=sol)


def looping_game() -> ss.Game:
    """At s0 the system may take 'a_loop' to e or 'b_goal' to f (accepting); at e the
    environment returns to s0 ('x') or goes to f ('y'). Everything is winning, both actions
    are allowed, and the fixed policy's smallest action 'a_loop' lets the environment loop
    s0 -> e -> s0 forever without visiting F."""
    # states: 0 s0 (sys), 1 e (env), 2 f (env, F)
    return ss.Game.explicit(
        owner=[1, 2, 2],
        accepting=[False, False, True],
        src=[0, 0, 1, 1, 2],
        action=["a_loop", "b_goal", "x", "y", "z"],
        dst=[1, 2, 0, 2, 0],
        sys_actions=["a_loop", "b_goal"],
        env_actions=["x", "y", "z"],
        initial=[0],
    )


def test_fixed_policy_is_caught_not_almost_sure_with_the_loop():
    g = looping_game()
    sol = ss.solve(g)
    assert sol.win.all()
    v = ss.verify(g, sol, mode="fixed")
    assert v.dead_end_free and v.complete
    assert v.almost_sure is False
    looped = {q for q, _ in v.loop_configurations}
    assert looped and not any(g.accepting[q] for q in looped)
    assert looped == {0, 1}
    assert ss.verify(g, sol, mode="paper").almost_sure is True


def test_budget_gives_incomplete():
    g, sol = Scenario.default().solve()
    v = ss.verify(g, sol, max_configurations=50)
    assert not v.complete and v.almost_sure is None and v.configurations == 50


@settings(max_examples=150)
@given(games_with_sensors())
def test_lemma_dead_end_free_implies_almost_sure_on_random_games(gs):
    g, sensors = gs
    game = to_game(g, sensors)
    sol = ss.solve(game)
    v = ss.verify(game, sol, mode="paper")
    assert v.complete
    if v.dead_end_free and not v.losing_initial:
        assert v.almost_sure is True


@settings(max_examples=80)
@given(games_with_sensors(), st.integers(0, 1000))
def test_verdict_agrees_with_simulation_and_replay(gs, seed):
    g, sensors = gs
    game = to_game(g, sensors)
    sol = ss.solve(game)
    for mode in ss.planner.MODES:
        v = ss.verify(game, sol, mode=mode)
        if v.counterexample is not None:
            assert ss.replay(game, v.counterexample, solution=sol, mode=mode)
        if v.dead_end_free and not v.losing_initial:
            for init in game.initial.tolist():
                r = ss.simulate(game, sol, steps=200, seed=seed, mode=mode, initial_state=init)
                assert r.summary()["dead_ends"] == 0


def test_sensor_design_drops_sensors_and_stays_correct():
    g = guessing_game(4, [[0, 1], [0, 2], [0], [1], [0, 1, 2]])
    sol = ss.solve(g)
    d = ss.design_sensors(g, sol)
    assert d.full_set_ok
    assert len(d.sensors) == 2 and d.cost == 2.0
    sub = g.with_sensors(d.sensors)
    v = ss.verify(sub, ss.solve(sub))
    assert v.dead_end_free and v.almost_sure
    # Costs steer the choice: make s0 and s1 expensive.
    d2 = ss.design_sensors(g, sol, costs={"s0": 10, "s1": 10})
    assert "s0" not in d2.sensors or "s1" not in d2.sensors
    with pytest.raises(ss.InvalidArgumentError, match="unknown sensor"):
        ss.design_sensors(g, sol, costs={"nope": 1})


def test_sensor_design_reports_a_failing_full_set():
    g = guessing_game(3, [[0]])
    d = ss.design_sensors(g)
    assert not d.full_set_ok
