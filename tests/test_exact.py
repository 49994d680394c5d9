"""The exact partial-information solver against the naive reference (tests/exact_reference.py)
on random small games with sensors and non-observable F, its consistency laws, its
controllers, budgets, errors and the ``sensynth exact`` command."""

from __future__ import annotations

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import sensynth as ss
from exact_reference import (
    ExactRefGame,
    almost_sure_region,
    almost_sure_winning,
    check_almost_sure_controller,
    check_sure_controller,
    played_sets,
    sure_winning,
)
from sensynth.cli import main
from sensynth.gridworld import Scenario
from strategies import explicit_game

SYS_ACTIONS = ["a", "b", "c"]
ENV_ACTIONS = ["x", "y", "z"]


@st.composite
def exact_games(draw, max_states: int = 7) -> ExactRefGame:
    """Random games with 1-2 observation classes per owner (wide knowledge sets), F mixed
    inside classes, 0-3 sensors (some enabled only somewhere) and sometimes doomed states."""
    n = draw(st.integers(2, max_states))
    owner = [draw(st.sampled_from([1, 2])) for _ in range(n)]
    classes = draw(st.integers(1, 2))
    obs = [draw(st.integers(0, classes - 1)) * 2 + owner[q] - 1 for q in range(n)]
    succ = []
    for q in range(n):
        names = SYS_ACTIONS if owner[q] == 1 else ENV_ACTIONS
        lo = 2 if owner[q] == 1 else 0
        chosen = draw(st.lists(st.sampled_from(names), unique=True, min_size=lo, max_size=3))
        succ.append({a: draw(st.integers(0, n - 1)) for a in sorted(chosen)})
    accepting = {q for q in range(n) if draw(st.integers(0, 2))}
    o = obs[draw(st.integers(0, n - 1))]
    cls = [q for q in range(n) if obs[q] == o]
    initial = sorted(set(draw(st.lists(st.sampled_from(cls), min_size=1, max_size=3))))
    if draw(st.integers(0, 9)) == 0:
        initial = sorted(set(initial) | {draw(st.integers(0, n - 1))})
    sensors = []
    for _ in range(draw(st.integers(0, 3))):
        truth = {q for q in range(n) if draw(st.booleans())}
        enabled = None if draw(st.booleans()) else {q for q in range(n) if draw(st.integers(0, 3))}
        sensors.append((truth, enabled))
    doomed = {q for q in range(n) if draw(st.integers(0, 19)) == 0}
    return ExactRefGame(owner, succ, accepting, initial, obs, sensors, doomed)


@st.composite
def confusing_games(draw) -> ExactRefGame:
    """One system class and one environment class, F among the environment's states: the
    system never knows where it is, so randomising over actions often beats any
    deterministic choice (and sensors may tell states apart)."""
    ns, ne = draw(st.integers(2, 3)), draw(st.integers(2, 3))
    owner = [1] * ns + [2] * ne
    succ = [{a: ns + draw(st.integers(0, ne - 1)) for a in SYS_ACTIONS[:2]} for _ in range(ns)]
    for _ in range(ne):
        moves = draw(st.lists(st.sampled_from(ENV_ACTIONS), unique=True, min_size=1, max_size=3))
        succ.append({m: draw(st.integers(0, ns - 1)) for m in sorted(moves)})
    accepting = {ns + i for i in range(ne) if draw(st.booleans())}
    sensors = []
    if draw(st.booleans()):
        sensors.append(({q for q in range(ns) if draw(st.booleans())}, None))
    return ExactRefGame(owner, succ, accepting, list(range(ns)), [0] * ns + [1] * ne, sensors)


def games() -> st.SearchStrategy[ExactRefGame]:
    return st.one_of(exact_games(), confusing_games())


def to_game(g: ExactRefGame) -> ss.Game:
    return explicit_game(
        g.owner, g.succ, g.accepting, g.initial, obs=g.obs, sensors=g.sensors, doomed=g.doomed
    )


def ref_move(m: ss.exact.ExactMove) -> tuple[str, object]:
    return (m.kind, m.id if m.kind == "sense" else m.name)


@settings(max_examples=300)
@given(games(), st.booleans())
def test_sure_matches_reference_in_both_modes(g, sensing):
    game = to_game(g)
    expected = sure_winning(g, sensing)
    for mode in ("antichain", "explicit"):
        for reduction in (True, False):
            r = ss.solve_exact(
                game, sensing=sensing, objective="sure", mode=mode, sensing_reduction=reduction
            )
            assert r.complete and r.sure is expected, (mode, reduction)
            assert not r.sensing_reduced or (sensing and reduction)
            ctrl = r.sure_controller
            assert ctrl is not None and ctrl.kind == "sure"
            assert ctrl.sensing_reduced is r.sensing_reduced
            if expected:
                # The controller is winning in closed loop, checked independently.
                def choose(k, o, ctrl=ctrl):
                    return [ref_move(m) for m in ctrl.choices(sorted(k), sorted(o))]

                fails = check_sure_controller(g, choose, reset_on_sense=not r.sensing_reduced)
                assert fails is None, (mode, reduction, fails)


@settings(max_examples=300)
@given(games(), st.booleans())
def test_almost_sure_matches_reference(g, sensing):
    game = to_game(g)
    expected = almost_sure_winning(g, sensing)
    r = ss.solve_exact(game, sensing=sensing, objective="almost-sure", sensing_reduction=False)
    assert r.complete and r.sure is None and not r.sensing_reduced
    assert r.almost_sure is expected
    ctrl = r.almost_sure_controller
    assert ctrl is not None and ctrl.kind == "almost-sure"
    w, allowed = almost_sure_region(g, sensing)
    # The controller's choices at every winning set its own play reaches.
    for k in played_sets(g, w, allowed):
        if g.owner[min(k)] == 1:
            got = {ref_move(m) for m in ctrl.choices(sorted(k))}
            assert got == {m for m, _ in allowed[k]}
    # With sensing as observation (the default): the same verdict, and a controller that
    # reads until its knowledge is closed, then plays the refined game's Allow.
    reduced = ss.solve_exact(game, sensing=sensing, objective="almost-sure")
    assert reduced.complete and reduced.almost_sure is expected
    for res in (r, reduced):
        c = res.almost_sure_controller
        if res.almost_sure:
            fails = check_almost_sure_controller(
                g, lambda k, c=c: [ref_move(m) for m in c.choices(sorted(k))]
            )
            assert fails is None, (res.sensing_reduced, fails)


@settings(max_examples=200)
@given(games())
def test_consistency_laws(g):
    game = to_game(g)
    r = {s: ss.solve_exact(game, sensing=s, objective="sure") for s in (True, False)}
    a = {s: ss.solve_exact(game, sensing=s, objective="almost-sure") for s in (True, False)}
    for s in (True, False):
        # Sure implies almost sure.
        assert not r[s].sure or a[s].almost_sure
    # Sensing only adds moves.
    assert r[True].sure or not r[False].sure
    assert a[True].almost_sure or not a[False].almost_sure
    # Losing with complete information is losing with partial information. (A doomed
    # state is lost for the system; the complete-information solver agrees.)
    if not ss.solve(game).initial_winning:
        assert not r[True].sure and not a[True].almost_sure
    # With objective "both" a sure win answers almost sure, else both are computed.
    b = ss.solve_exact(game, sensing=True, objective="both")
    assert b.sure is r[True].sure and b.almost_sure is a[True].almost_sure
    assert b.almost_sure_implied is bool(b.sure)


@settings(max_examples=200)
@given(games())
def test_verified_composite_controller_implies_exact_almost_sure(g):
    game = to_game(g)
    sol = ss.solve(game)
    if not sol.initial_winning:
        return
    v = ss.verify(game, sol)
    if v.complete and v.dead_end_free and v.almost_sure:
        r = ss.solve_exact(game, sensing=True, objective="almost-sure")
        assert r.almost_sure is True


def test_hidden_f_needs_the_breakpoint():
    # One observation for states 0 and 1; the environment alternates 0 ↔ 1 or stays; F =
    # {0}. A play may stay in 1 forever, so no strategy wins; a subset construction that
    # counted a knowledge set touching F as accepting would say it wins.
    g = ExactRefGame(
        owner=[2, 2],
        succ=[{"x": 1}, {"x": 0, "y": 1}],
        accepting={0},
        initial=[0, 1],
        obs=[0, 0],
    )
    game = to_game(g)
    for mode in ("antichain", "explicit"):
        assert ss.solve_exact(game, objective="sure", mode=mode).sure is False
    assert ss.solve_exact(game, objective="almost-sure").almost_sure is False
    # Without the self-loop every play alternates and visits F every other step.
    g.succ[1] = {"x": 0}
    game = to_game(g)
    for mode in ("antichain", "explicit"):
        assert ss.solve_exact(game, objective="sure", mode=mode).sure is True


def test_randomisation_beats_determinism():
    # The system does not know whether it is in 0 or 1 (one observation). In 0 action a
    # reaches F, in 1 action b does; the wrong action returns to {0, 1} unseen. No
    # deterministic observation-based strategy is sure winning (the environment picks the
    # state the strategy is wrong about), but playing a and b at random is almost sure.
    g = ExactRefGame(
        owner=[1, 1, 2, 2],
        succ=[{"a": 2, "b": 3}, {"a": 3, "b": 2}, {"x": 0, "y": 1}, {"x": 0, "y": 1}],
        accepting={2},
        initial=[0, 1],
        obs=[0, 0, 1, 1],
    )
    game = to_game(g)
    assert sure_winning(g, False) is False and almost_sure_winning(g, False) is True
    assert ss.solve_exact(game, objective="sure").sure is False
    r = ss.solve_exact(game, objective="both")
    assert r.sure is False and r.almost_sure is True and not r.almost_sure_implied
    # A sensor telling 0 from 1 makes it sure.
    g.sensors = [({0}, None)]
    assert ss.solve_exact(to_game(g), objective="sure").sure is True


@pytest.fixture(scope="module")
def wumpus() -> ss.Game:
    return Scenario.default(7).game()


def test_wumpus_needs_sensing(wumpus):
    with_sensing = ss.solve_exact(wumpus, sensing=True, objective="sure")
    assert with_sensing.complete and with_sensing.sure is True
    without = ss.solve_exact(wumpus, sensing=False, objective="both")
    assert without.complete and without.sure is False and without.almost_sure is False
    explicit = ss.solve_exact(wumpus, sensing=False, objective="sure", mode="explicit")
    assert explicit.sure is False
    run = ss.simulate_exact(wumpus, with_sensing, steps=300, seed=1)
    assert run["stopped"] is None and run["steps"] == 300 and run["f_visits"] > 0


def test_wumpus_almost_sure_with_sensing_as_observation(wumpus):
    r = ss.solve_exact(wumpus, sensing=True, objective="almost-sure")
    assert r.complete and r.sensing_reduced and r.almost_sure is True
    # The smell sensors locate the Wumpus: the refined game is the complete-information
    # product, one knowledge set per state.
    assert r.knowledge_sets <= wumpus.num_states
    # Uniform play over Allow is a slow random walk towards F, but never stuck.
    run = ss.simulate_exact(wumpus, r, steps=5000, seed=0)
    assert run["stopped"] is None and run["f_visits"] > 0 and run["sensing_actions"] > 0
    assert run["max_knowledge"] > 1  # it reads only where the Wumpus is not located yet
    assert ss.simulate_exact(wumpus, r, steps=5000, seed=0) == run


@settings(max_examples=150)
@given(games(), st.booleans(), st.booleans())
def test_verify_runs_exact_controllers_like_the_composite(g, sensing, reduction):
    """``ss.verify(game, controller=...)`` explores the exact controller's closed loop: a
    winning controller verifies dead-end free and almost sure, as the independent
    reference's closed-loop checks say."""
    game = to_game(g)
    r = ss.solve_exact(game, sensing=sensing, objective="both", sensing_reduction=reduction)
    for ctrl, kind in ((r.sure_controller, "exact-sure"), (r.almost_sure_controller, None)):
        if ctrl is None:
            continue
        v = ss.verify(game, controller=ctrl)
        assert v.mode == (kind or "exact-almost-sure") and v.complete
        assert v == ctrl.verify()
        winning = r.sure if kind else r.almost_sure
        assert (not v.losing_initial) is bool(winning)
        if winning:
            assert v.dead_end_free and v.almost_sure is True
        if ctrl.kind == "almost-sure" and r.almost_sure:
            fails = check_almost_sure_controller(
                g, lambda k, c=ctrl: [ref_move(m) for m in c.choices(sorted(k))]
            )
            assert fails is None


def test_exact_and_composite_verified_and_simulated_on_the_same_terms(wumpus):
    sol = ss.solve(wumpus)
    composite = ss.verify(wumpus, sol)
    r = ss.solve_exact(wumpus, objective="sure")
    exact = ss.verify(wumpus, controller=r)
    for v in (composite, exact):
        assert v.complete and v.dead_end_free and v.almost_sure is True
    assert exact.mode == "exact-sure" and composite.mode == "paper"
    run = ss.simulate_exact(wumpus, r, steps=2000, seed=5)
    assert run == ss.simulate_exact(wumpus, r, steps=2000, seed=5)
    assert run != ss.simulate_exact(wumpus, r, steps=2000, seed=6)
    summary = ss.simulate(wumpus, sol, steps=2000, seed=5).summary()
    for key in ("sensing_actions", "physical_actions", "f_visits"):
        assert key in summary and key in run
    with pytest.raises(ss.InvalidArgumentError, match="not both"):
        ss.verify(wumpus, sol, controller=r)
    with pytest.raises(ss.InvalidArgumentError, match="another game"):
        ss.verify(Scenario.default(8).game(), controller=r)


def test_budgets_make_results_incomplete(wumpus):
    r = ss.solve_exact(wumpus, sensing=True, objective="sure", mode="explicit", max_sets=50)
    assert not r.complete and r.sure is None and "50 knowledge sets" in str(r.stopped)
    r = ss.solve_exact(
        wumpus, sensing=True, objective="sure", max_antichain=3, sensing_reduction=False
    )
    assert not r.complete and r.sure is None
    calls = []

    def stop(phase: str, sets: int, antichain: int, seconds: float) -> bool:
        calls.append(phase)
        return False

    r = ss.solve_exact(
        wumpus, sensing=True, objective="almost-sure", progress=stop, sensing_reduction=False
    )
    assert not r.complete and r.almost_sure is None and calls
    assert r.stopped == "stopped by the caller"


def test_controller_memory_update():
    g = ExactRefGame(
        owner=[1, 1, 2, 2],
        succ=[{"a": 2, "b": 3}, {"a": 3, "b": 2}, {"x": 0, "y": 1}, {"x": 0, "y": 1}],
        accepting={2},
        initial=[0, 1],
        obs=[0, 0, 1, 1],
        sensors=[({0}, None)],
    )
    game = to_game(g)
    ctrl = ss.solve_exact(game, objective="sure").sure_controller
    assert ctrl is not None
    assert [m.name for m in ctrl.choices([0, 1], [0, 1])] == ["s0"]
    k, o = ctrl.step([0, 1], [0, 1], ctrl.choices([0, 1], [0, 1])[0], 1)
    assert (k, o) == ([0], [0])
    assert [m.name for m in ctrl.choices(k, o)] == ["a"]


@pytest.mark.parametrize(
    ("call", "fragment"),
    [
        (lambda g: ss.solve_exact(g, objective="surely"), "objective 'surely'"),
        (lambda g: ss.solve_exact(g, mode="fast"), "mode 'fast'"),
        (lambda g: ss.solve_exact(g, max_sets=-1), "max_sets"),
        (lambda g: ss.solve_exact(g, time_limit=0), "time_limit"),
        (lambda g: ss.solve_exact(g, sensing="yes"), "sensing"),
        (lambda g: ss.solve_exact("game"), "game"),
        (lambda g: ss.solve_exact(g).controller.choices([0, 2]), "different observations"),
        (lambda g: ss.solve_exact(g).controller.choices([]), "at least one state"),
        (lambda g: ss.solve_exact(g).controller.choices([9]), "9"),
    ],
)
def test_bad_input_is_a_one_line_error(call, fragment):
    g = to_game(
        ExactRefGame(
            owner=[1, 1, 2, 2],
            succ=[{"a": 2}, {"a": 3}, {"x": 0}, {"x": 1}],
            accepting={2},
            initial=[0, 1],
            obs=[0, 0, 1, 1],
        )
    )
    with pytest.raises(ss.SensynthError, match=fragment):
        call(g)


def test_cli_exact_json(tmp_path, capsys):
    path = tmp_path / "g.json"
    g = ExactRefGame(
        owner=[1, 1, 2, 2],
        succ=[{"a": 2, "b": 3}, {"a": 3, "b": 2}, {"x": 0, "y": 1}, {"x": 0, "y": 1}],
        accepting={2},
        initial=[0, 1],
        obs=[0, 0, 1, 1],
    )
    ss.save(to_game(g), path)
    assert main(["exact", str(path), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["sure"] is False and doc["almost_sure"] is True and doc["complete"] is True
    assert set(doc) >= {"sure", "almost_sure", "sensing", "knowledge_sets", "antichain_max"}
    assert main(["exact", str(path), "--json", "--objective", "sure", "--no-sensing"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["almost_sure"] is None and doc["sensing"] is False
    assert main(["exact", str(path), "--max-sets", "1", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["complete"] is False and doc["sure"] is None
    assert main(["exact", str(path)]) == 0
    assert "almost sure" in capsys.readouterr().out


def test_cli_exact_bad_options(tmp_path, capsys):
    path = tmp_path / "g.json"
    ss.save(
        to_game(ExactRefGame(owner=[1], succ=[{"a": 0}], accepting={0}, initial=[0], obs=[0])),
        path,
    )
    assert main(["exact", str(path), "--time-limit", "0"]) == 2
    assert "--time-limit" in capsys.readouterr().err
    assert main(["exact", str(path), "--objective", "never"]) == 2
    assert main(["exact", str(tmp_path / "missing.json")]) == 2
    assert "no such file" in capsys.readouterr().err
