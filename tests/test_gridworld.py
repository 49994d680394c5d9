import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import sensynth as ss
from sensynth.gridworld import Gridworld, Scenario, Wumpus


def world(**kw):
    args = dict(
        width=4,
        height=3,
        robot_start=(0, 0),
        wumpuses=(Wumpus(((2, 1), (3, 1), (2, 2), (3, 2))),),
        regions={"r1": ((0, 2),), "r2": ((3, 0),)},
    )
    args.update(kw)
    return Gridworld(**args)


def robot_moves(w, arena, robot, wumpus):
    s = w.state_id(0, robot, wumpus)
    lo, hi = (
        np.searchsorted(arena.src, [s, s + 1]) if np.all(np.diff(arena.src) >= 0) else (None, None)
    )
    mask = arena.src == s
    return sorted(arena.sys_actions[a] for a in arena.action[mask])


def test_robot_moves_at_borders_and_obstacles():
    w = world()
    a = w.arena()
    assert robot_moves(w, a, (0, 0), [(2, 1)]) == ["E", "N", "NE"]
    w2 = world(obstacles=((1, 1),))
    a2 = w2.arena()
    assert robot_moves(w2, a2, (0, 0), [(2, 1)]) == ["E", "N"]
    assert robot_moves(w2, a2, (1, 0), [(2, 1)]) == ["E", "NE", "NW", "W"]


def test_wumpus_confined_to_region():
    w = world()
    a = w.arena()
    env = a.owner[a.src] == 2
    _, _, before = w.decode(a.src[env])
    _, _, after = w.decode(a.dst[env])
    region = {(2, 1), (3, 1), (2, 2), (3, 2)}
    assert {tuple(c) for c in after.reshape(-1, 2).tolist()} <= region
    assert np.all(np.abs(after - before).sum(axis=-1) == 1)  # one N/S/E/W step
    # Robot cell unchanged by Wumpus moves, Wumpus unchanged by robot moves.
    _, rb, _ = w.decode(a.src[env])
    _, ra, _ = w.decode(a.dst[env])
    assert np.array_equal(rb, ra)


def test_smell_on_hand_picked_cells():
    w = world(sensor_cells=((3, 0), (0, 0), (1, 2), (0, 2)))
    g = ss.product(w.arena(), "G !crash")
    q = g.state_of(w.state_id(0, (0, 0), [(2, 1)]))
    truth = {name: bool(g.sensor_truth(name)[q]) for name in g.sensor_names}
    assert truth == {"smell_3_0": True, "smell_0_0": False, "smell_1_2": True, "smell_0_2": False}


def test_local_sensing_radius():
    w = world(sensing_radius=1)
    g = ss.product(w.arena(), "G !crash")
    q = g.state_of(w.state_id(0, (0, 0), [(2, 1)]))
    enabled = {n for n in g.sensor_names if g.sensor_enabled(n)[q]}
    assert enabled == {"smell_0_0", "smell_1_0", "smell_0_1", "smell_1_1"}


def test_initial_belief_covers_unknown_start():
    w = world()
    g = ss.product(w.arena(), "G !crash")
    assert len(g.initial) == 4
    p = ss.Planner(g)
    p.reset(state=int(g.initial[0]))
    _, _, wc = w.decode(g.arena_state[p.belief])
    assert {tuple(c) for c in wc.reshape(-1, 2).tolist()} == {(2, 1), (3, 1), (2, 2), (3, 2)}


def test_two_wumpuses_move_jointly():
    w = world(wumpuses=(Wumpus(((2, 1), (3, 1))), Wumpus(((2, 2), (3, 2)))))
    a = w.arena()
    assert w.num_configs == 4
    assert "E|W" in a.env_actions
    g = ss.product(a, "G !crash")
    assert ss.solve(g).certify() is None


def test_crash_label():
    w = world()
    a = w.arena()
    crash = a.labels[:, a.props.index("crash")]
    assert crash[w.state_id(0, (2, 1), [(2, 1)])]
    assert not crash[w.state_id(0, (2, 0), [(2, 1)])]


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        (dict(regions={"r1": ((5, 5),)}), "outside the 4x3 grid"),
        (dict(obstacles=((0, 0),)), "robot starts on obstacle"),
        (dict(wumpuses=(Wumpus(((2, 1),), start=((0, 0),)),)), "outside its region"),
        (dict(obstacles=((2, 1),)), "region cell \\(2, 1\\) is an obstacle"),
    ],
)
def test_bad_worlds(kw, match):
    with pytest.raises(ss.ModelError, match=match):
        world(**kw)


def test_default_scenario_layout_needs_sensing_but_wins_with_complete_information():
    sc = Scenario.default()
    g, sol = sc.solve()
    assert sol.initial_winning
    # Every path into r2 crosses the Wumpus's ring.
    ring = set(sc.world.wumpuses[0].region)
    assert all(c not in ring for c in sc.world.regions["r2"])
    nosense = sc.with_options()
    from dataclasses import replace

    blind = replace(nosense, world=replace(sc.world, sensor_cells=()))
    from sensynth.gridworld import experiment

    r = experiment.run(blind.with_options(steps=300))
    assert r.figures()["dead_ends"] > 0


def test_scenario_files(tmp_path):
    good = Scenario.default()
    assert good.world.width == 7 and good.mode == "paper"
    bad = tmp_path / "bad.toml"
    bad.write_text(
        "[grid]\nwidth = 5\nheight = 5\n[robot]\nstart = [0, 0]\n[regions]\nr1 = [[9, 9]]\n"
        '[[wumpus]]\nregion = { rect = [1, 1, 3, 3] }\n[task]\nltl = "GF r1"\n'
    )
    with pytest.raises(ss.ModelError, match="bad.toml.*outside the 5x5 grid"):
        Scenario.load(bad)
    bad.write_text(
        "[grid]\nwidth = 5\nheight = 5\n[robot]\nstart = [0, 0]\n[regions]\nr1 = [[0, 4]]\n"
        '[[wumpus]]\nregion = { rect = [1, 1, 3, 3] }\n[task]\nltl = "GF r9"\n'
    )
    with pytest.raises(ss.SpecError, match="unknown region 'r9'"):
        Scenario.load(bad)
    bad.write_text("[grid\n")
    with pytest.raises(ss.FormatError, match="bad.toml"):
        Scenario.load(bad)
    bad.write_text(
        "[grid]\nwidth = 5\nheight = 5\nobstacles = [[1, 1], [1, 1]]\n[robot]\nstart = [0, 0]\n"
        "[[wumpus]]\nregion = [[2, 2]]\n"
    )
    with pytest.raises(ss.FormatError, match="listed twice"):
        Scenario.load(bad)


def test_arena_memory_budget_checked_before_building():
    w = Scenario.default(64).world
    with pytest.raises(ss.BudgetError, match=r"needs about .* GiB, over the memory budget"):
        w.arena(max_memory=2**20)
    sc = Scenario.default(16)
    with pytest.raises(ss.BudgetError, match="product states"):
        sc.game(max_states=10)


@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_smell_and_sensing_radius_match_their_definitions(data):
    """Every smell sensor holds iff a Wumpus is within one cell (Chebyshev) of its cell, and
    is enabled iff the robot is within the sensing radius, on random worlds and sensor sets."""
    width = data.draw(st.integers(2, 6))
    height = data.draw(st.integers(2, 6))
    cells = [(x, y) for x in range(width) for y in range(height)]
    regions = [
        data.draw(st.lists(st.sampled_from(cells[1:]), min_size=1, max_size=4, unique=True))
        for _ in range(data.draw(st.integers(1, 2)))
    ]
    sensors = data.draw(
        st.none() | st.lists(st.sampled_from(cells), min_size=1, max_size=6, unique=True)
    )
    radius = data.draw(st.none() | st.integers(0, 7))
    w = Gridworld(
        width=width,
        height=height,
        robot_start=(0, 0),
        wumpuses=tuple(Wumpus(tuple(r)) for r in regions),
        regions={"r1": ((0, 0),)},
        sensor_cells=None if sensors is None else tuple(sensors),
        sensing_radius=radius,
    )
    g = ss.product(w.arena(), "G !crash")
    _, robot, wumpus = w.decode(g.arena_state)
    for name in g.sensor_names:
        x, y = (int(v) for v in name.split("_")[1:])
        cheb = np.max(np.abs(wumpus - np.array([x, y])), axis=-1)  # (n, k)
        assert np.array_equal(g.sensor_truth(name), np.any(cheb <= 1, axis=-1)), name
        near = np.max(np.abs(robot - np.array([x, y])), axis=-1) <= (
            radius if radius is not None else width + height
        )
        assert np.array_equal(g.sensor_enabled(name), near), name


def test_a_sensor_cell_listed_twice_is_an_error():
    with pytest.raises(ss.ModelError, match=r"sensor cell \(1, 1\) is listed twice"):
        world(sensor_cells=((1, 1), (0, 0), (1, 1))).arena()
