"""How the public Python API treats bad arguments: the specification.

Every public entry point is fed bad values. The rules asserted throughout:

- a bad argument raises a documented :class:`sensynth.SensynthError` subclass, never a
  ``pyo3_runtime.PanicException`` (a ``BaseException``) nor a bare built-in error
  (``ValueError``, ``TypeError``, ``OverflowError``, ``IndexError``, ``KeyError``,
  ``UnicodeDecodeError``, ``RecursionError``, a numpy broadcast error...);
- its message is one line and names what is wrong (a fragment is asserted);
- results hold their game: a solution (or planner, or sensing cache) of one game used with
  another is an :class:`InvalidArgumentError` saying it belongs to another game, whatever the
  sizes; two separately built games are different games, and a game that differs only by its
  sensors (``with_sensors``) shares the solution;
- an exception raised inside a user's callback reaches the caller unchanged (same object).
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

import sensynth as ss
from sensynth.gridworld.scenario import Scenario
from sensynth.verify import ClosedLoopPath, PathStep

DATA = Path(__file__).parent / "data"
TINY_GAME = DATA / "tiny_game.json"
TINY_ARENA = DATA / "tiny_arena.json"

NAN = float("nan")
IAE = ss.InvalidArgumentError
# An argument whose length does not match the model may also be reported as a ModelError.
ARG = (ss.InvalidArgumentError, ss.ModelError)

# Values that are not a valid count, id or seed (an unsigned integer that fits 64 bits).
BAD_INTS = [
    pytest.param(-1, id="negative"),
    pytest.param(2**70, id="huge"),
    pytest.param(1.5, id="float"),
    pytest.param(NAN, id="nan"),
    pytest.param(True, id="bool"),
    pytest.param("3", id="string"),
]


# --- the checks -------------------------------------------------------------------------------


def describe(e: BaseException) -> str:
    kind = type(e)
    return f"{kind.__module__}.{kind.__qualname__}: {e}"


def check(call: Callable[[], Any], exc: type | tuple[type, ...], fragment: str) -> BaseException:
    """``call()`` raises ``exc`` (a SensynthError) with a one-line message matching ``fragment``."""
    with pytest.raises(BaseException) as info:
        call()
    e = info.value
    assert type(e).__name__ != "PanicException", f"a Rust panic crossed into Python: {e}"
    assert isinstance(e, ss.SensynthError), f"not a SensynthError: {describe(e)}"
    assert isinstance(e, exc), f"expected {exc}, got {describe(e)}"
    msg = str(e).strip()
    assert msg and "\n" not in msg, f"the message is not one line: {msg!r}"
    assert re.search(fragment, msg), f"{msg!r} does not name {fragment!r}"
    return e


# --- models -----------------------------------------------------------------------------------


def corridor_kwargs(first: str = "N") -> dict[str, Any]:
    """A 3-state explicit game.

    State 0 (system) moves by ``first`` only to 1 (environment, accepting), which moves by
    ``x`` to 2 (system), which moves by ``N`` or ``S`` back to 1. The sensor ``probe`` is true
    at 1 and enabled at 2 only. ``S`` is declared but not enabled at 0.
    """
    return {
        "owner": [1, 2, 1],
        "accepting": [False, True, False],
        "src": [0, 1, 2, 2],
        "action": [first, "x", "N", "S"],
        "dst": [1, 2, 1, 1],
        "sys_actions": ["N", "S"],
        "env_actions": ["x"],
        "initial": [0],
        "sensors": [ss.Sensor("probe", np.array([1]), np.array([2]))],
    }


def corridor(first: str = "N") -> ss.Game:
    return ss.Game.explicit(**corridor_kwargs(first))


def arena_kwargs() -> dict[str, Any]:
    """The README's arena."""
    return {
        "owner": [1, 2, 1],
        "src": [0, 0, 1, 1, 2],
        "action": ["go", "stay", "x", "y", "s"],
        "dst": [1, 0, 0, 2, 2],
        "sys_actions": ["go", "stay", "s"],
        "env_actions": ["x", "y"],
        "initial": [0],
        "props": ["a", "b"],
        "labels": {"a": [1], "b": [2]},
    }


@pytest.fixture(scope="module")
def m() -> SimpleNamespace:
    """Small models, built once: the tiny game file, the corridor, the 5×5 Wumpus game."""
    tiny = ss.load(TINY_GAME)
    corr = corridor()
    g5 = Scenario.default(5).game()
    run = ss.simulate(tiny, ss.solve(tiny), steps=10, seed=0, record_beliefs=True)
    return SimpleNamespace(
        tiny=tiny,
        tiny_sol=ss.solve(tiny),
        corr=corr,
        corr_sol=ss.solve(corr),
        g5=g5,
        s5=ss.solve(g5),
        arena=ss.Arena.from_arrays(**arena_kwargs()),
        aut=ss.translate("GF a"),
        run=run,
    )


def planner_at(m: SimpleNamespace, where: str) -> ss.Planner:
    """A corridor planner with belief {0} ("start"), {1} ("env") or {2} ("probe")."""
    p = ss.Planner(m.corr, m.corr_sol)
    if where == "fresh":
        return p
    p.reset(0)
    if where in ("env", "probe"):
        p.acted("N", 1)
    if where == "probe":
        p.env_moved(2)
    return p


# --- cases: (call(m), expected class, message fragment) ----------------------------------------


def case(name: str, call: Callable[[SimpleNamespace], Any], exc: Any, fragment: str) -> Any:
    return pytest.param(call, exc, fragment, id=name)


def bad_int_cases(
    name: str, make: Callable[[SimpleNamespace, Any], Any], exc: Any = IAE, fragment: str = ""
) -> list[Any]:
    return [
        case(f"{name}={p.id}", (lambda m, v=p.values[0]: make(m, v)), exc, fragment or name)
        for p in BAD_INTS
    ]


PLANNER_CASES = [
    case("mode", lambda m: ss.Planner(m.tiny, m.tiny_sol, mode="bogus"), IAE, "bogus"),
    case("game not a Game", lambda m: ss.Planner("game"), IAE, "game"),
    case("solution not a Solution", lambda m: ss.Planner(m.tiny, "sol"), IAE, "solution"),
    *bad_int_cases("seed", lambda m, v: ss.Planner(m.tiny, m.tiny_sol, seed=v)),
    *bad_int_cases("sensing_budget", lambda m, v: ss.Planner(m.tiny, m.tiny_sol, sensing_budget=v)),
    # reset
    case("reset()", lambda m: planner_at(m, "fresh").reset(), IAE, "obs|state"),
    case("reset(state=999)", lambda m: planner_at(m, "fresh").reset(state=999), IAE, "999"),
    case("reset(state=-1)", lambda m: planner_at(m, "fresh").reset(state=-1), IAE, "-1"),
    case("reset(state=2**70)", lambda m: planner_at(m, "fresh").reset(state=2**70), IAE, "state"),
    case("reset(state=0.5)", lambda m: planner_at(m, "fresh").reset(state=0.5), IAE, "state"),
    case("reset(state='0')", lambda m: planner_at(m, "fresh").reset(state="0"), IAE, "state"),
    case("reset(state=True)", lambda m: planner_at(m, "fresh").reset(state=True), IAE, "state"),
    case(
        "reset(state=not initial)",
        lambda m: planner_at(m, "fresh").reset(state=1),
        (IAE, ss.ObservationError),
        "initial",
    ),
    case(
        "reset(obs=-1)",
        lambda m: planner_at(m, "fresh").reset(obs=-1),
        (IAE, ss.ObservationError),
        "-1",
    ),
    case(
        "reset(obs=999)",
        lambda m: planner_at(m, "fresh").reset(obs=999),
        ss.ObservationError,
        "999",
    ),
    case(
        "reset(obs=2**70)",
        lambda m: planner_at(m, "fresh").reset(obs=2**70),
        (IAE, ss.ObservationError),
        "obs|observation",
    ),
    case("reset(obs=0.5)", lambda m: planner_at(m, "fresh").reset(obs=0.5), IAE, "obs"),
    case("reset(obs='0')", lambda m: planner_at(m, "fresh").reset(obs="0"), IAE, "obs"),
    case("reset(obs=True)", lambda m: planner_at(m, "fresh").reset(obs=True), IAE, "obs"),
    case(
        "reset(obs, state) disagree",
        lambda m: planner_at(m, "fresh").reset(1, state=0),
        IAE,
        "obs",
    ),
    # decide
    case("decide() before reset", lambda m: planner_at(m, "fresh").decide(), IAE, "reset"),
    case("decide() at env turn", lambda m: planner_at(m, "env").decide(), IAE, "turn"),
    # acted
    case("acted() before reset", lambda m: planner_at(m, "fresh").acted("N", 1), IAE, "reset"),
    case("acted(unknown)", lambda m: planner_at(m, "start").acted("zz", 1), IAE, "zz"),
    case("acted(env action)", lambda m: planner_at(m, "start").acted("x", 1), IAE, "'x'"),
    case("acted(non-str)", lambda m: planner_at(m, "start").acted(0, 1), IAE, "action"),
    case(
        "acted(impossible obs)",
        lambda m: planner_at(m, "start").acted("N", 2),
        ss.ObservationError,
        "impossible",
    ),
    case(
        "acted(obs=-1)",
        lambda m: planner_at(m, "start").acted("N", -1),
        (IAE, ss.ObservationError),
        "-1",
    ),
    case(
        "acted(obs=2**70)",
        lambda m: planner_at(m, "start").acted("N", 2**70),
        (IAE, ss.ObservationError),
        "obs|observation",
    ),
    case("acted(obs=1.5)", lambda m: planner_at(m, "start").acted("N", 1.5), IAE, "obs"),
    case("acted(obs=None)", lambda m: planner_at(m, "start").acted("N", None), IAE, "obs"),
    case("acted(obs='1')", lambda m: planner_at(m, "start").acted("N", "1"), IAE, "obs"),
    case("acted() at env turn", lambda m: planner_at(m, "env").acted("N", 2), IAE, "turn"),
    # sensed
    case(
        "sensed() before reset",
        lambda m: planner_at(m, "fresh").sensed("probe", True),
        IAE,
        "reset",
    ),
    case("sensed(unknown)", lambda m: planner_at(m, "probe").sensed("nope", True), IAE, "nope"),
    case(
        "sensed(impossible answer)",
        lambda m: planner_at(m, "probe").sensed("probe", True),
        IAE,
        "cannot answer|impossible",
    ),
    case(
        "sensed(not enabled)",
        lambda m: planner_at(m, "start").sensed("probe", False),
        IAE,
        "not enabled",
    ),
    case(
        "sensed() at env turn", lambda m: planner_at(m, "env").sensed("probe", False), IAE, "turn"
    ),
    case(
        "sensed(value='no')",
        lambda m: planner_at(m, "probe").sensed("probe", "no"),
        IAE,
        "value|bool",
    ),
    # env_moved
    case("env_moved() before reset", lambda m: planner_at(m, "fresh").env_moved(2), IAE, "reset"),
    case("env_moved() at system turn", lambda m: planner_at(m, "start").env_moved(1), IAE, "turn"),
    case(
        "env_moved(impossible obs)",
        lambda m: planner_at(m, "env").env_moved(0),
        ss.ObservationError,
        "impossible",
    ),
    case(
        "env_moved(obs=999)",
        lambda m: planner_at(m, "env").env_moved(999),
        ss.ObservationError,
        "999",
    ),
    case(
        "env_moved(obs=-1)",
        lambda m: planner_at(m, "env").env_moved(-1),
        (IAE, ss.ObservationError),
        "-1",
    ),
    case("env_moved(obs=2.5)", lambda m: planner_at(m, "env").env_moved(2.5), IAE, "obs"),
    # queries at a belief
    case(
        "progress_support([])",
        lambda m: planner_at(m, "fresh").progress_support([]),
        IAE,
        "at least one state",
    ),
    case(
        "progress_support([99])",
        lambda m: planner_at(m, "fresh").progress_support([99]),
        (IAE, ss.ModelError),
        "99",
    ),
    case(
        "progress_support([-1])", lambda m: planner_at(m, "fresh").progress_support([-1]), IAE, "-1"
    ),
    case(
        "progress_support([0.5])",
        lambda m: planner_at(m, "fresh").progress_support([0.5]),
        IAE,
        "belief|state",
    ),
    case(
        "progress_support([[0]])",
        lambda m: planner_at(m, "fresh").progress_support([[0]]),
        IAE,
        "belief|1-d",
    ),
    case(
        "allowed_actions([99])",
        lambda m: planner_at(m, "fresh").allowed_actions([99]),
        (IAE, ss.ModelError),
        "99",
    ),
    case(
        "allowed_actions([-1])", lambda m: planner_at(m, "fresh").allowed_actions([-1]), IAE, "-1"
    ),
    case(
        "sensing_depth([2**40])",
        lambda m: planner_at(m, "fresh").sensing_depth([2**40]),
        (IAE, ss.ModelError),
        str(2**40),
    ),
    case(
        "sensing_depth(['a'])",
        lambda m: planner_at(m, "fresh").sensing_depth(["a"]),
        IAE,
        "belief|state",
    ),
]


@pytest.mark.parametrize(("call", "exc", "fragment"), PLANNER_CASES)
def test_planner(m, call, exc, fragment):
    check(lambda: call(m), exc, fragment)


def test_valid_boundary_values_are_accepted(m):
    # Rejecting bools and floats must not reject numpy integers, None defaults or the edges
    # of the ranges.
    p = ss.Planner(m.tiny, m.tiny_sol, seed=2**64 - 1, sensing_budget=1)
    p.reset(obs=np.uint32(0))
    p.reset(state=np.int64(0))
    assert ss.Planner(m.tiny, m.tiny_sol, seed=None) is not None
    assert m.tiny.successor(np.int64(0), "N") == 1
    assert ss.simulate(m.tiny, m.tiny_sol, steps=0).steps == 0
    r = ss.simulate(
        m.tiny, m.tiny_sol, steps=np.int64(3), seed=np.uint64(5), initial_state=np.int32(0)
    )
    assert r.steps == 3 and r.initial_state == 0
    assert ss.verify(m.tiny, m.tiny_sol, max_configurations=0).complete is False
    assert ss.product(m.arena, "GF a", max_states=None, max_memory=None).num_states > 0


def test_acting_with_a_disabled_action_says_not_enabled(m):
    e = check(lambda: planner_at(m, "start").acted("S", 1), IAE, "not enabled")
    assert "impossible" not in str(e)


def test_acting_with_a_disabled_action_in_the_gridworld_says_not_enabled(m):
    p = ss.Planner(m.g5, m.s5)
    q0 = int(m.g5.initial[0])
    p.reset(state=q0)
    belief = p.belief.tolist()
    disabled = [a for a in m.g5.sys_actions if all(m.g5.successor(q, a) is None for q in belief)]
    assert disabled, "the robot starts in a corner: some move leaves the grid"
    e = check(lambda: p.acted(disabled[0], int(m.g5.obs[q0])), IAE, "not enabled")
    assert "impossible" not in str(e)


def test_a_refused_call_leaves_the_planner_usable(m):
    p = planner_at(m, "start")
    with pytest.raises(ss.SensynthError):
        p.acted("S", 1)
    assert p.belief.tolist() == [0]
    assert p.decide() == ss.Act("N")


# --- load_cache ---------------------------------------------------------------------------------


def cache_doc(game: ss.Game, **change: Any) -> str:
    import json

    doc = json.loads(ss.Planner(game).core.cache_json())  # a valid, empty cache of `game`
    doc.update(change)
    return json.dumps(doc)


CACHE_FILES = [
    ("malformed JSON", b"{", ss.FormatError, "line|JSON|column"),
    ("binary", bytes(range(256)), ss.FormatError, "cache|UTF-8|utf-8|binary|JSON"),
    ("non-UTF-8", b'{"format": "sensynth-sensing-cache\xff"}', ss.FormatError, "UTF-8|utf-8"),
    ("a list", b"[]", ss.FormatError, "object|cache"),
    ("empty object", b"{}", ss.FormatError, "format"),
    ("wrong format", b'{"format": "sensynth-game", "version": 1}', ss.FormatError, "format"),
]


@pytest.mark.parametrize(
    ("content", "exc", "fragment"),
    [pytest.param(c, e, f, id=i) for i, c, e, f in CACHE_FILES],
)
def test_load_cache_malformed(m, tmp_path, content, exc, fragment):
    path = tmp_path / "cache.json"
    path.write_bytes(content)
    check(lambda: ss.Planner(m.corr, m.corr_sol).load_cache(path), exc, fragment)


@pytest.mark.parametrize(
    ("change", "fragment"),
    [
        pytest.param({"version": 99}, "version", id="version"),
        pytest.param({"entries": 5}, "entries", id="entries not a list"),
        pytest.param({"num_states": "3"}, "num_states", id="num_states a string"),
        pytest.param(
            {"entries": [{"belief": [10**9], "depth": 1, "sensor": "probe"}]},
            "belief|1000000000",
            id="belief state out of range",
        ),
        pytest.param(
            {"entries": [{"belief": [2], "depth": 1, "sensor": "nope"}]},
            "nope",
            id="unknown sensor",
        ),
        pytest.param({"entries": [{"belief": [2], "depth": -3}]}, "depth|sensor", id="bad entry"),
    ],
)
def test_load_cache_bad_content_is_a_format_error(m, tmp_path, change, fragment):
    path = tmp_path / "cache.json"
    path.write_text(cache_doc(m.corr, **change))
    check(lambda: ss.Planner(m.corr, m.corr_sol).load_cache(path), ss.FormatError, fragment)


@pytest.mark.parametrize("where", ["missing", "directory"])
def test_load_cache_unreadable(m, tmp_path, where):
    path = tmp_path / "nothing.json" if where == "missing" else tmp_path
    check(
        lambda: ss.Planner(m.corr, m.corr_sol).load_cache(path),
        ss.FormatError,
        re.escape(path.name),
    )


@pytest.mark.parametrize("other", ["same size", "other size"])
def test_load_cache_of_another_game(m, tmp_path, other):
    path = tmp_path / "cache.json"
    p = ss.Planner(m.corr, m.corr_sol)
    p.reset(0)
    p.decide()
    p.save_cache(path)
    g = corridor("S") if other == "same size" else m.tiny
    check(lambda: ss.Planner(g).load_cache(path), IAE, "another game")


def test_save_cache_into_a_missing_directory(m, tmp_path):
    path = tmp_path / "no" / "cache.json"
    check(
        lambda: ss.Planner(m.corr, m.corr_sol).save_cache(path),
        ss.OutputError,
        "cache.json|no",
    )


# --- results hold their game ------------------------------------------------------------------


def pair(kind: str) -> tuple[ss.Game, ss.Game]:
    """(game whose solution is used, another game)."""
    if kind == "other size":
        return Scenario.default(7).game(), Scenario.default(8).game()
    if kind == "same counts, other edges":
        return corridor("N"), corridor("S")
    if kind == "same scenario built twice":
        return Scenario.default(5).game(), Scenario.default(5).game()
    if kind == "sensor subset of another game":
        return ss.load(TINY_GAME).with_sensors([]), ss.load(TINY_GAME)
    return ss.load(TINY_GAME), ss.load(TINY_GAME)


PAIRS = [
    "other size",
    "sensor subset of another game",
    "same counts, other edges",
    "same scenario built twice",
    "same file loaded twice",
]
EMPTY_PATH = ClosedLoopPath(initial_state=0, steps=[], belief=[0])
SMALL = {"max_configurations": 1000}
USES: dict[str, Callable[[ss.Game, ss.Solution], Any]] = {
    "Planner": lambda g, s: ss.Planner(g, s),
    "simulate": lambda g, s: ss.simulate(g, s, steps=5),
    "verify": lambda g, s: ss.verify(g, s, **SMALL),
    "design_sensors": lambda g, s: ss.design_sensors(g, s, **SMALL),
    "replay": lambda g, s: ss.replay(
        g, ClosedLoopPath(int(g.initial[0]), [], [int(g.initial[0])]), solution=s
    ),
}


@pytest.mark.parametrize("kind", PAIRS)
@pytest.mark.parametrize("use", list(USES))
def test_a_solution_of_another_game_is_refused(use, kind):
    g, other = pair(kind)
    sol = ss.solve(g)
    check(lambda: USES[use](other, sol), IAE, "another game")


@pytest.mark.parametrize("which", ["tiny", "g5"])
@pytest.mark.parametrize("use", list(USES))
def test_a_game_with_fewer_sensors_shares_the_solution(m, use, which):
    g = getattr(m, which)
    sol = m.tiny_sol if which == "tiny" else m.s5
    fewer = g.with_sensors(g.sensor_names[:3])
    USES[use](fewer, sol)
    USES[use](g.with_sensors([]), sol)
    # And the other way round: a solution of the sensor subset serves the full game.
    USES[use](g, ss.solve(fewer))


@pytest.mark.parametrize("kind", PAIRS)
def test_a_planner_of_another_game_is_refused_by_simulate(kind):
    g, other = pair(kind)
    p = ss.Planner(g)
    check(lambda: ss.simulate(other, ss.solve(other), steps=5, planner=p), IAE, "another game")


# --- callbacks: exceptions propagate unchanged --------------------------------------------------


class Mine(Exception):
    """A user's own exception."""


RAISED = {
    "KeyError": lambda: KeyError("mine"),
    "custom": lambda: Mine("mine"),
    "KeyboardInterrupt": lambda: KeyboardInterrupt("mine"),
}


def thrower(err: BaseException) -> Callable[..., Any]:
    def f(*_: Any) -> Any:
        raise err

    return f


def assert_propagates(call: Callable[[], Any], err: BaseException, *, same_object: bool) -> None:
    with pytest.raises(BaseException) as info:
        call()
    got = info.value
    assert type(got) is type(err), f"the callback's {type(err).__name__} became {describe(got)}"
    assert str(got) == str(err)
    if same_object:
        assert got is err, "the callback's exception was replaced by a copy"


@pytest.mark.parametrize("raised", list(RAISED))
def test_env_callback_exception_propagates(m, raised):
    err = RAISED[raised]()
    call = lambda: ss.simulate(m.tiny, m.tiny_sol, steps=20, env=thrower(err))  # noqa: E731
    assert_propagates(call, err, same_object=False)


@pytest.mark.parametrize("raised", list(RAISED))
def test_env_callback_exception_is_the_very_object_raised(m, raised):
    err = RAISED[raised]()
    call = lambda: ss.simulate(m.tiny, m.tiny_sol, steps=20, env=thrower(err))  # noqa: E731
    assert_propagates(call, err, same_object=True)


def test_env_callback_exception_leaves_the_planner_usable(m):
    p = ss.Planner(m.tiny, m.tiny_sol)
    with pytest.raises(Mine):
        ss.simulate(m.tiny, m.tiny_sol, steps=20, planner=p, env=thrower(Mine("mine")))
    assert ss.simulate(m.tiny, m.tiny_sol, steps=20, planner=p).steps == 20


def line_successors(s: int) -> list[tuple[str, int]]:
    return [("go", (s + 1) % 4)]


SUCCESSOR_CALLBACKS = [
    "successors",
    "owner",
    "labels",
    "observe",
    "predicates",
    "sensors",
    "sensor_enabled",
]


def from_successors_with(slot: str, bad: Callable[..., Any]) -> ss.Arena:
    kw: dict[str, Any] = {
        "owner": lambda s: 1 if s % 2 == 0 else 2,
        "labels": lambda s: ["a"] if s == 0 else [],
        "props": ["a"],
        "observe": lambda s: s % 2,
        "predicates": {"even": lambda s: s % 2 == 0},
        "sensors": {"is0": lambda s: s == 0},
        "sensor_enabled": {"is0": lambda s: True},
    }
    successors = line_successors
    if slot == "successors":
        successors = bad
    elif slot in ("predicates", "sensors", "sensor_enabled"):
        kw[slot] = {next(iter(kw[slot])): bad}
    else:
        kw[slot] = bad
    return ss.Arena.from_successors([0], successors, **kw)


def test_from_successors_reference_model_builds():
    arena = from_successors_with("successors", line_successors)
    assert arena.num_states == 4


@pytest.mark.parametrize("raised", list(RAISED))
@pytest.mark.parametrize("slot", SUCCESSOR_CALLBACKS)
def test_from_successors_callback_exception_propagates(slot, raised):
    err = RAISED[raised]()
    assert_propagates(lambda: from_successors_with(slot, thrower(err)), err, same_object=True)


ENV_CALLBACK_CASES = [
    case(
        "returns 99",
        lambda m: ss.simulate(m.tiny, m.tiny_sol, steps=20, env=lambda q: 99),
        IAE,
        "99",
    ),
    case(
        "returns -1",
        lambda m: ss.simulate(m.tiny, m.tiny_sol, steps=20, env=lambda q: -1),
        IAE,
        "-1|action id",
    ),
    case(
        "returns 0.5",
        lambda m: ss.simulate(m.tiny, m.tiny_sol, steps=20, env=lambda q: 0.5),
        IAE,
        "0.5|action",
    ),
    case(
        "returns 'N'",
        lambda m: ss.simulate(m.tiny, m.tiny_sol, steps=20, env=lambda q: "N"),
        IAE,
        "'N'|action",
    ),
    case(
        "returns a disabled action",
        # env actions of the tiny game are N (at 1), x and y (at 2): x is not enabled at 1.
        lambda m: ss.simulate(m.tiny, m.tiny_sol, steps=20, env=lambda q: 1),
        IAE,
        "not enabled",
    ),
    case(
        "takes no argument",
        lambda m: ss.simulate(m.tiny, m.tiny_sol, steps=20, env=lambda: 0),
        IAE,
        "env|callback",
    ),
]


@pytest.mark.parametrize(("call", "exc", "fragment"), ENV_CALLBACK_CASES)
def test_env_callback_bad_results(m, call, exc, fragment):
    check(lambda: call(m), exc, fragment)


FROM_SUCCESSORS_CASES = [
    case("owner 4", lambda m: from_successors_with("owner", lambda s: 4), ss.ModelError, "owner"),
    case(
        "owner None",
        lambda m: from_successors_with("owner", lambda s: None),
        ss.ModelError,
        "owner",
    ),
    case(
        "successor not a pair",
        lambda m: from_successors_with("successors", lambda s: [("go",)]),
        ss.ModelError,
        "successor|pair",
    ),
    case(
        "successors returns None",
        lambda m: from_successors_with("successors", lambda s: None),
        ss.ModelError,
        "successor",
    ),
    case(
        "unhashable state",
        lambda m: from_successors_with("successors", lambda s: [("go", [s])]),
        ss.ModelError,
        "hashable",
    ),
    case(
        "two transitions for one action",
        lambda m: from_successors_with(
            "successors", lambda s: [("go", 0), ("go", 1)] if s == 0 else [("go", 0)]
        ),
        ss.ModelError,
        "two transitions|go",
    ),
    case(
        "label not in props",
        lambda m: from_successors_with("labels", lambda s: ["b"]),
        ss.ModelError,
        "'b'",
    ),
    case(
        "max_states=-1",
        lambda m: ss.Arena.from_successors([0], line_successors, owner=lambda s: 1, max_states=-1),
        IAE,
        "max_states",
    ),
    case(
        "max_states=1.5",
        lambda m: ss.Arena.from_successors([0], line_successors, owner=lambda s: 1, max_states=1.5),
        IAE,
        "max_states",
    ),
    case(
        "max_states exceeded",
        lambda m: ss.Arena.from_successors([0], line_successors, owner=lambda s: 1, max_states=2),
        ss.BudgetError,
        "2",
    ),
    case(
        "no initial state",
        lambda m: ss.Arena.from_successors([], line_successors, owner=lambda s: 1),
        ss.ModelError,
        "initial",
    ),
]


@pytest.mark.parametrize(("call", "exc", "fragment"), FROM_SUCCESSORS_CASES)
def test_from_successors_bad_models(m, call, exc, fragment):
    check(lambda: call(m), exc, fragment)


# --- Game --------------------------------------------------------------------------------------


GAME_CASES = [
    case("successor(999)", lambda m: m.tiny.successor(999, "N"), IAE, "999"),
    case("successor(-1)", lambda m: m.tiny.successor(-1, "N"), IAE, "-1"),
    case("successor(2**70)", lambda m: m.tiny.successor(2**70, "N"), IAE, "state"),
    case("successor(0.5)", lambda m: m.tiny.successor(0.5, "N"), IAE, "state"),
    case("successor('0')", lambda m: m.tiny.successor("0", "N"), IAE, "state"),
    case("successor(unknown action)", lambda m: m.tiny.successor(0, "nope"), IAE, "nope"),
    case("successor(env action at sys state)", lambda m: m.tiny.successor(0, "x"), IAE, "'x'"),
    case("successor(action id)", lambda m: m.tiny.successor(0, 0), IAE, "action"),
    case("successor(999) product", lambda m: m.g5.successor(999_999, "N"), IAE, "999999"),
    case("action_names(999)", lambda m: m.tiny.action_names(999), IAE, "999"),
    case("action_names(-1)", lambda m: m.tiny.action_names(-1), IAE, "-1"),
    case("state_name(999)", lambda m: m.tiny.state_name(999), IAE, "999"),
    case("state_name(999) unnamed", lambda m: m.corr.state_name(999), IAE, "999"),
    case("action_id(player 4)", lambda m: m.tiny.action_id(4, "N"), IAE, "4|player"),
    case("with_sensors(unknown)", lambda m: m.tiny.with_sensors(["nope"]), IAE, "nope"),
    case(
        "with_sensors(duplicate)",
        lambda m: m.tiny.with_sensors(["is_good", "is_good"]),
        (IAE, ss.ModelError),
        "is_good",
    ),
    case("sensor_truth(unknown)", lambda m: m.tiny.sensor_truth("nope"), IAE, "nope"),
    case("predicate(unknown)", lambda m: m.g5.predicate("nope"), IAE, "nope"),
    case("states_of(999_999) product", lambda m: m.g5.state_of(999_999), IAE, "999999"),
    case(
        "to_pgsolver(missing dir)",
        lambda m: m.tiny.to_pgsolver(Path("/nonexistent-dir/x.pg")),
        ss.OutputError,
        "x.pg|nonexistent",
    ),
    case(
        "save(missing dir)",
        lambda m: ss.save(m.tiny, Path("/nonexistent-dir/x.json")),
        ss.OutputError,
        "x.json|nonexistent",
    ),
]


@pytest.mark.parametrize(("call", "exc", "fragment"), GAME_CASES)
def test_game(m, call, exc, fragment):
    check(lambda: call(m), exc, fragment)


def explicit_with(**change: Any) -> ss.Game:
    return ss.Game.explicit(**{**corridor_kwargs(), **change})


def arena_with(**change: Any) -> ss.Arena:
    return ss.Arena.from_arrays(**{**arena_kwargs(), **change})


def bank(names: tuple[str, ...], n: int = 3, **kw: Any) -> ss.SensorBank:
    return ss.SensorBank(
        names,
        kw.get("truth", np.zeros((len(names), n), dtype=bool)),
        kw.get("truth_key", np.arange(n, dtype=np.uint32)),
    )


MODEL_CASES = [
    # Game.explicit (the corridor has 3 states and 4 edges)
    ("src shorter", lambda: explicit_with(src=[0, 1, 2]), "src|length|entries"),
    ("dst longer", lambda: explicit_with(dst=[1, 2, 1, 1, 1]), "dst|length|entries"),
    ("action shorter", lambda: explicit_with(action=["N", "x", "N"]), "action|length|entries"),
    ("owner 2-d", lambda: explicit_with(owner=[[1, 2, 1]]), "owner"),
    ("src 2-d", lambda: explicit_with(src=[[0, 1], [2, 2]]), "src"),
    ("src float", lambda: explicit_with(src=[0.0, 1.0, 2.0, 2.0]), "src"),
    ("dst negative", lambda: explicit_with(dst=[1, 2, 1, -1]), "dst|-1"),
    ("dst missing state", lambda: explicit_with(dst=[1, 2, 1, 9]), "9"),
    ("src missing state", lambda: explicit_with(src=[0, 1, 2, 9]), "9"),
    ("src huge", lambda: explicit_with(src=[0, 1, 2, 2**40]), "src|large|" + str(2**40)),
    ("owner 0", lambda: explicit_with(owner=[0, 2, 1]), "owner"),
    ("owner 4", lambda: explicit_with(owner=[1, 4, 1]), "owner"),
    ("owner shorter", lambda: explicit_with(owner=[1, 2]), "owner|state|length"),
    ("initial empty", lambda: explicit_with(initial=[]), "initial"),
    ("initial missing state", lambda: explicit_with(initial=[9]), "9"),
    ("initial negative", lambda: explicit_with(initial=[-1]), "initial|-1"),
    ("initial float", lambda: explicit_with(initial=[0.5]), "initial"),
    ("initial 2-d", lambda: explicit_with(initial=[[0]]), "initial"),
    ("obs shorter", lambda: explicit_with(obs=[0, 1]), "obs"),
    ("obs float", lambda: explicit_with(obs=[0.0, 1.0, 2.0]), "obs"),
    ("obs huge", lambda: explicit_with(obs=[0, 1, 2**40]), "obs"),
    ("obs mixes turns", lambda: explicit_with(obs=[0, 0, 1]), "turn|mix|system|environment"),
    ("accepting shorter", lambda: explicit_with(accepting=[True, False]), "accepting"),
    ("accepting missing state", lambda: explicit_with(accepting=[99]), "99"),
    ("doomed shorter", lambda: explicit_with(doomed=[True]), "doomed"),
    ("state_names shorter", lambda: explicit_with(state_names=["a"]), "state_names|name"),
    (
        "duplicate system action",
        lambda: explicit_with(sys_actions=["N", "N", "S"]),
        "'N'|duplicate|twice",
    ),
    ("duplicate env action", lambda: explicit_with(env_actions=["x", "x"]), "'x'|duplicate|twice"),
    ("action id out of range", lambda: explicit_with(action=[0, 0, 0, 7]), "7"),
    ("undeclared action", lambda: explicit_with(action=["N", "x", "N", "Q"]), "'Q'"),
    (
        "two transitions for (state, action)",
        lambda: explicit_with(src=[0, 1, 2, 2], action=["N", "x", "N", "N"]),
        "two transitions|N",
    ),
    (
        "duplicate sensor names",
        lambda: explicit_with(sensors=[ss.Sensor("s", [1]), ss.Sensor("s", [2])]),
        "'s'",
    ),
    ("duplicate sensor names in a bank", lambda: explicit_with(sensors=bank(("s", "s"))), "'s'"),
    ("sensor truth shorter", lambda: explicit_with(sensors=[ss.Sensor("s", [True])]), "'s'|truth"),
    ("sensor truth missing state", lambda: explicit_with(sensors=[ss.Sensor("s", [99])]), "99"),
    (
        "bank truth_key out of range",
        lambda: explicit_with(sensors=bank(("s",), truth_key=np.array([0, 1, 7], dtype=np.uint32))),
        "truth_key|7",
    ),
    (
        "bank truth_key shorter",
        lambda: explicit_with(sensors=bank(("s",), truth_key=np.array([0], dtype=np.uint32))),
        "truth_key|truth keys",
    ),
    # Arena.from_arrays (the README arena: 3 states, props a and b)
    ("arena duplicate props", lambda: arena_with(props=["a", "a"], labels=None), "'a'"),
    ("arena predicate named like a prop", lambda: arena_with(predicates={"a": [0]}), "'a'"),
    ("arena labels name an undeclared prop", lambda: arena_with(labels={"c": [1]}), "'c'"),
    (
        "arena labels table of the wrong shape",
        lambda: arena_with(labels=np.zeros((3, 5), bool)),
        "labels",
    ),
    ("arena labels missing state", lambda: arena_with(labels={"a": [7]}), "7"),
    ("arena observable unknown", lambda: arena_with(observable=["nope"]), "nope"),
    (
        "arena sensor on an unknown predicate",
        lambda: arena_with(sensors=[ss.Sensor("s", "nope")]),
        "nope",
    ),
    (
        "arena duplicate sensor names",
        lambda: arena_with(sensors=[ss.Sensor("s", "a"), ss.Sensor("s", "b")]),
        "'s'",
    ),
    ("arena duplicate sensor names in a bank", lambda: arena_with(sensors=bank(("s", "s"))), "'s'"),
    ("arena predicate mask shorter", lambda: arena_with(predicates={"p": [True]}), "'p'"),
    ("arena src shorter", lambda: arena_with(src=[0, 0, 1, 1]), "src|length|entries"),
    ("arena src 2-d", lambda: arena_with(src=[[0, 0, 1, 1, 2]]), "src"),
    ("arena dst float", lambda: arena_with(dst=[1.0, 0.0, 0.0, 2.0, 2.0]), "dst"),
    ("arena owner 4", lambda: arena_with(owner=[1, 4, 1]), "owner"),
    ("arena initial empty", lambda: arena_with(initial=[]), "initial"),
    ("arena initial missing state", lambda: arena_with(initial=[5]), "5"),
    ("arena obs mixes turns", lambda: arena_with(obs=[0, 0, 1]), "turn|mix|system|environment"),
    # Arena.from_components
    (
        "components initial missing state",
        lambda: ss.Arena.from_components(
            sys_next=[[0]], env_next=[[0]], sys_actions=["a"], env_actions=["b"], initial=[5]
        ),
        "5",
    ),
    (
        "components 1-d table",
        lambda: ss.Arena.from_components(
            sys_next=[0], env_next=[[0]], sys_actions=["a"], env_actions=["b"], initial=[0]
        ),
        "sys_next",
    ),
    (
        "components float table",
        lambda: ss.Arena.from_components(
            sys_next=[[0.5]], env_next=[[0]], sys_actions=["a"], env_actions=["b"], initial=[0]
        ),
        "sys_next",
    ),
]


@pytest.mark.parametrize(
    ("build", "fragment"), [pytest.param(b, f, id=i) for i, b, f in MODEL_CASES]
)
def test_bad_models_are_model_errors(build, fragment):
    check(build, ss.ModelError, fragment)


# --- specifications and the product ------------------------------------------------------------


SPEC_CASES = [
    case(
        "translate unknown prop",
        lambda m: ss.translate("GF nope", props=["a"]),
        ss.SpecError,
        "nope",
    ),
    case("translate parse error", lambda m: ss.translate("GF (a"), ss.SpecError, "parse|GF"),
    case("translate no DBA", lambda m: ss.translate("FG a"), ss.SpecError, "deterministic"),
    case("translate non-string", lambda m: ss.translate(5), (ss.SpecError, IAE), "5|formula"),
    case(
        "from_hoa garbage",
        lambda m: ss.from_hoa("HOA: v1\nStates: x\n--BODY--\n"),
        ss.FormatError,
        "line|States",
    ),
    case(
        "from_hoa missing file",
        lambda m: ss.from_hoa(Path("/nonexistent-dir/a.hoa")),
        ss.FormatError,
        "a.hoa",
    ),
    case(
        "from_hoa binary file",
        lambda m: ss.from_hoa(Path(ss._core.__file__)),  # the compiled extension: binary
        ss.FormatError,
        "_core.*not a text file",
    ),
    case("Automaton.step(999)", lambda m: m.aut.step(999, []), IAE, "999"),
    case("Automaton.step(-1)", lambda m: m.aut.step(-1, []), IAE, "-1"),
    case("product unknown prop", lambda m: ss.product(m.arena, "GF nope"), ss.SpecError, "nope"),
    case(
        "product automaton over unknown prop",
        lambda m: ss.product(m.arena, ss.translate("GF zz")),
        ss.SpecError,
        "zz",
    ),
    case(
        "product spec not a formula",
        lambda m: ss.product(m.arena, 5),
        (ss.SpecError, IAE),
        "spec|5",
    ),
    case("product arena not an Arena", lambda m: ss.product("arena", "GF a"), IAE, "arena"),
    case(
        "product max_states exceeded",
        lambda m: ss.product(m.arena, "GF a", max_states=1),
        ss.BudgetError,
        "1",
    ),
    *bad_int_cases("max_states", lambda m, v: ss.product(m.arena, "GF a", max_states=v)),
    *bad_int_cases("max_memory", lambda m, v: ss.product(m.arena, "GF a", max_memory=v)),
    *bad_int_cases(
        "scenario max_states",
        lambda m, v: Scenario.default(5).game(max_states=v),
        fragment="max_states",
    ),
]


@pytest.mark.parametrize(("call", "exc", "fragment"), SPEC_CASES)
def test_specs_and_products(m, call, exc, fragment):
    check(lambda: call(m), exc, fragment)


# --- simulate, SimulationResult, verify, design_sensors, replay ---------------------------------


def sim(m: SimpleNamespace, **kw: Any) -> Any:
    return ss.simulate(m.tiny, m.tiny_sol, **{"steps": 10, **kw})


SIM_CASES = [
    *bad_int_cases("steps", lambda m, v: sim(m, steps=v)),
    *bad_int_cases("seed", lambda m, v: sim(m, seed=v)),
    *bad_int_cases("sensing_budget", lambda m, v: sim(m, sensing_budget=v)),
    case("initial_state=999", lambda m: sim(m, initial_state=999), IAE, "999"),
    *[
        case(
            f"initial_state={p.id}",
            (lambda m, v=p.values[0]: sim(m, initial_state=v)),
            IAE,
            "initial_state|initial",
        )
        for p in BAD_INTS
    ],
    case("initial_state not initial", lambda m: sim(m, initial_state=1), IAE, "initial"),
    case("mode", lambda m: sim(m, mode="bogus"), IAE, "bogus"),
    case("env='nonsense'", lambda m: sim(m, env="nonsense"), IAE, "nonsense"),
    case("env=5", lambda m: sim(m, env=5), IAE, "env"),
    case("env=None", lambda m: sim(m, env=None), IAE, "env"),
    case("env array shorter", lambda m: sim(m, env=np.zeros(3, dtype=np.int64)), ARG, "env"),
    case("env array longer", lambda m: sim(m, env=np.zeros(40, dtype=np.int64)), ARG, "env"),
    case("env array 2-d", lambda m: sim(m, env=np.zeros((4, 2), dtype=np.int64)), IAE, "env"),
    case("env array float", lambda m: sim(m, env=np.full(4, 0.5)), IAE, "env"),
    case("env array NaN", lambda m: sim(m, env=np.full(4, NAN)), IAE, "env"),
    case("env array strings", lambda m: sim(m, env=np.array(["a"] * 4)), IAE, "env"),
    case(
        "env array uint64 huge",
        lambda m: sim(m, env=np.full(4, 2**63, dtype=np.uint64)),
        IAE,
        "env",
    ),
    case("game not a Game", lambda m: ss.simulate("game", m.tiny_sol), IAE, "game"),
    case("solution not a Solution", lambda m: ss.simulate(m.tiny, "sol"), IAE, "solution"),
    # SimulationResult
    case("belief(10**6)", lambda m: m.run.belief(10**6), IAE, "1000000"),
    case("belief(steps)", lambda m: m.run.belief(m.run.steps), IAE, "10"),
    case("belief(0.5)", lambda m: m.run.belief(0.5), IAE, "step|0.5"),
    case("belief('0')", lambda m: m.run.belief("0"), IAE, "step|'0'"),
    case("belief unrecorded", lambda m: sim(m).belief(0), IAE, "record_beliefs"),
    # verify
    case("verify mode", lambda m: ss.verify(m.tiny, m.tiny_sol, mode="bogus"), IAE, "bogus"),
    *bad_int_cases(
        "max_configurations", lambda m, v: ss.verify(m.tiny, m.tiny_sol, max_configurations=v)
    ),
    *bad_int_cases(
        "verify sensing_budget",
        lambda m, v: ss.verify(m.tiny, m.tiny_sol, sensing_budget=v),
        fragment="sensing_budget",
    ),
    case("verify game not a Game", lambda m: ss.verify("game"), IAE, "game"),
    case("verify solution not a Solution", lambda m: ss.verify(m.tiny, 5), IAE, "solution"),
    # design_sensors
    case("costs NaN", lambda m: ss.design_sensors(m.tiny, m.tiny_sol, costs=[NAN]), IAE, "cost"),
    case(
        "costs NaN by name",
        lambda m: ss.design_sensors(m.tiny, m.tiny_sol, costs={"is_good": NAN}),
        IAE,
        "is_good|cost",
    ),
    case(
        "costs negative", lambda m: ss.design_sensors(m.tiny, m.tiny_sol, costs=[-1.0]), IAE, "cost"
    ),
    case("costs shorter", lambda m: ss.design_sensors(m.g5, m.s5, costs=[1.0]), ARG, "cost"),
    case(
        "costs longer",
        lambda m: ss.design_sensors(m.tiny, m.tiny_sol, costs=[1.0, 2.0]),
        ARG,
        "cost",
    ),
    case(
        "costs unknown sensor",
        lambda m: ss.design_sensors(m.tiny, m.tiny_sol, costs={"nope": 1.0}),
        IAE,
        "nope",
    ),
    case(
        "costs strings", lambda m: ss.design_sensors(m.tiny, m.tiny_sol, costs=["x"]), IAE, "cost"
    ),
    case(
        "costs string by name",
        lambda m: ss.design_sensors(m.tiny, m.tiny_sol, costs={"is_good": "x"}),
        IAE,
        "is_good|cost",
    ),
    case("costs a number", lambda m: ss.design_sensors(m.tiny, m.tiny_sol, costs=3.0), IAE, "cost"),
    case(
        "design mode", lambda m: ss.design_sensors(m.tiny, m.tiny_sol, mode="bogus"), IAE, "bogus"
    ),
    *bad_int_cases(
        "design max_configurations",
        lambda m, v: ss.design_sensors(m.tiny, m.tiny_sol, max_configurations=v),
        fragment="max_configurations",
    ),
    # replay
    case(
        "replay mode",
        lambda m: ss.replay(m.tiny, EMPTY_PATH, solution=m.tiny_sol, mode="bogus"),
        IAE,
        "bogus",
    ),
    case(
        "replay path not a path",
        lambda m: ss.replay(m.tiny, "nonsense", solution=m.tiny_sol),
        IAE,
        "path",
    ),
    case(
        "replay initial state 999",
        lambda m: ss.replay(m.tiny, ClosedLoopPath(999, [], [0]), solution=m.tiny_sol),
        IAE,
        "999",
    ),
    case(
        "replay unknown step kind",
        lambda m: ss.replay(
            m.tiny, ClosedLoopPath(0, [PathStep("jump", "N", None, 1, 1)], [1]), solution=m.tiny_sol
        ),
        IAE,
        "jump",
    ),
    case(
        "replay unknown action",
        lambda m: ss.replay(
            m.tiny, ClosedLoopPath(0, [PathStep("act", "zz", None, 1, 1)], [1]), solution=m.tiny_sol
        ),
        IAE,
        "zz",
    ),
    case(
        "replay impossible observation",
        lambda m: ss.replay(
            m.tiny, ClosedLoopPath(0, [PathStep("act", "N", None, 1, 3)], [1]), solution=m.tiny_sol
        ),
        ss.ObservationError,
        "impossible|3",
    ),
]


@pytest.mark.parametrize(("call", "exc", "fragment"), SIM_CASES)
def test_simulate_verify_design_replay(m, call, exc, fragment):
    check(lambda: call(m), exc, fragment)


# --- files -------------------------------------------------------------------------------------


def game_doc(**change: Any) -> str:
    import json

    doc = json.loads(TINY_GAME.read_text())
    doc.update(change)
    return json.dumps(doc)


def arena_doc(**change: Any) -> str:
    import json

    doc = json.loads(TINY_ARENA.read_text())
    doc.update(change)
    return json.dumps(doc)


def state0(**change: Any) -> list[dict[str, Any]]:
    import json

    states = json.loads(TINY_GAME.read_text())["states"]
    states[0].update(change)
    return states


@dataclass(frozen=True)
class FileCase:
    content: bytes
    exc: Any
    fragment: str


FILE_CASES = {
    "binary": FileCase(bytes(range(256)) * 4, ss.FormatError, ""),
    "non-UTF-8": FileCase(
        game_doc(format="sensynth-game").encode() + b"\xff\xfe", ss.FormatError, "UTF-8|utf-8"
    ),
    "nested 100000 deep": FileCase(
        b"[" * 100_000 + b"]" * 100_000, ss.FormatError, "deep|nest|depth"
    ),
    "nested object 100000 deep": FileCase(
        b'{"format": "sensynth-game", "version": 1, "kind": "game", "states": '
        + b"[" * 100_000
        + b"]" * 100_000
        + b"}",
        ss.FormatError,
        "deep|nest|depth",
    ),
    "empty": FileCase(b"", ss.FormatError, "line|empty"),
    "top-level list": FileCase(b"[]", ss.FormatError, "object"),
    "version 2": FileCase(game_doc(version=2).encode(), ss.FormatError, "version"),
    "obs 10**20": FileCase(game_doc(states=state0(obs=10**20)).encode(), ss.FormatError, "obs"),
    "obs 2**32": FileCase(
        game_doc(states=state0(obs=2**32)).encode(), (ss.FormatError, ss.ModelError), "obs"
    ),
    "obs float": FileCase(game_doc(states=state0(obs=0.5)).encode(), ss.FormatError, "obs"),
    "owner 1.0": FileCase(game_doc(states=state0(owner=1.0)).encode(), ss.FormatError, "owner"),
    "owner 4": FileCase(game_doc(states=state0(owner=4)).encode(), ss.FormatError, "owner"),
    "accepting 1": FileCase(
        game_doc(states=state0(accepting=1)).encode(), ss.FormatError, "accepting"
    ),
    "name a number": FileCase(game_doc(states=state0(name=5)).encode(), ss.FormatError, "name"),
    "sensors 5": FileCase(game_doc(sensors=5).encode(), ss.FormatError, "sensors"),
    "sensors null": FileCase(game_doc(sensors=None).encode(), ss.FormatError, "sensors"),
    "sensor true 5": FileCase(
        game_doc(sensors=[{"name": "s", "true": [5]}]).encode(), ss.FormatError, "true|5"
    ),
    "duplicate sensor names": FileCase(
        game_doc(sensors=[{"name": "s", "true": [1]}, {"name": "s", "true": [2]}]).encode(),
        ss.ModelError,
        "'s'",
    ),
    "states null": FileCase(game_doc(states=None).encode(), ss.FormatError, "states"),
    "initial 0.5": FileCase(game_doc(initial=[0.5]).encode(), ss.FormatError, "initial"),
    "initial not a list": FileCase(game_doc(initial=0).encode(), ss.FormatError, "initial"),
    "transitions 5": FileCase(game_doc(transitions=5).encode(), ss.FormatError, "transitions"),
    "transition to 10**20": FileCase(
        game_doc(transitions=[[0, "N", 10**20]]).encode(), ss.FormatError, "transitions"
    ),
    "unknown key": FileCase(game_doc(transitons=[]).encode(), ss.FormatError, "transitons"),
    "props null": FileCase(arena_doc(props=None).encode(), ss.FormatError, "props"),
    "props 5": FileCase(arena_doc(props=5).encode(), ss.FormatError, "props"),
    "props not strings": FileCase(arena_doc(props=[1]).encode(), ss.FormatError, "props"),
    "props duplicate": FileCase(
        arena_doc(props=["goal", "goal"]).encode(), (ss.FormatError, ss.ModelError), "goal"
    ),
    "spec unknown prop": FileCase(arena_doc(spec="GF nope").encode(), ss.SpecError, "nope"),
    "spec not a string": FileCase(arena_doc(spec=5).encode(), ss.FormatError, "spec"),
    "hoa not a string": FileCase(arena_doc(hoa=5, spec=None).encode(), ss.FormatError, "hoa|spec"),
    "labels not a list": FileCase(
        arena_doc(states=[{"owner": 1, "labels": "goal"}], transitions=[]).encode(),
        ss.FormatError,
        "labels",
    ),
}


@pytest.mark.parametrize("name", list(FILE_CASES))
def test_load_bad_files(tmp_path, name):
    c = FILE_CASES[name]
    path = tmp_path / "game.json"
    path.write_bytes(c.content)
    e = check(lambda: ss.load(path), c.exc, c.fragment)
    assert "game.json" in str(e), f"the message does not name the file: {e}"


@pytest.mark.parametrize("where", ["missing", "directory"])
def test_load_unreadable(tmp_path, where):
    path = tmp_path / "nothing.json" if where == "missing" else tmp_path
    check(lambda: ss.load(path), ss.FormatError, re.escape(path.name))


LOAD_ARG_CASES = [
    case("load(123)", lambda m: ss.load(123), (ss.FormatError, IAE), "123|path"),
    case("load(None)", lambda m: ss.load(None), (ss.FormatError, IAE), "None|path"),
    *bad_int_cases(
        "load max_states", lambda m, v: ss.load(TINY_ARENA, max_states=v), fragment="max_states"
    ),
    case("load max_memory=-1", lambda m: ss.load(TINY_ARENA, max_memory=-1), IAE, "max_memory"),
]


@pytest.mark.parametrize(("call", "exc", "fragment"), LOAD_ARG_CASES)
def test_load_arguments(m, call, exc, fragment):
    check(lambda: call(m), exc, fragment)


# --- gridworld scenarios -----------------------------------------------------------------------


def scenario_toml(tmp_path: Path, text: bytes) -> Path:
    path = tmp_path / "s.toml"
    path.write_bytes(text)
    return path


GRID = (
    b"[grid]\nwidth = 5\nheight = 5\n[robot]\nstart = [0, 0]\n[regions]\nr1 = [[4, 4]]\n"
    b'[[wumpus]]\nregion = [[2, 2], [2, 3]]\n[task]\nltl = "GF r1"\n'
)

SCENARIO_CASES = [
    case("default(7.5)", lambda m: Scenario.default(7.5), (ss.ModelError, IAE), "7.5|size"),
    case("default('7')", lambda m: Scenario.default("7"), (ss.ModelError, IAE), "'7'|size"),
    case("default(3)", lambda m: Scenario.default(3), ss.ModelError, "3"),
    case("default(-1)", lambda m: Scenario.default(-1), ss.ModelError, "-1"),
    case("default(region)", lambda m: Scenario.default(7, region="bogus"), ss.ModelError, "bogus"),
    case("default(wumpuses=0)", lambda m: Scenario.default(7, wumpuses=0), ss.ModelError, "0"),
    case(
        "default(wumpuses=1.5)",
        lambda m: Scenario.default(7, wumpuses=1.5),
        (ss.ModelError, IAE),
        "1.5|wumpus",
    ),
    case(
        "with_options(mode)",
        lambda m: Scenario.default(5).with_options(mode="bogus"),
        ss.FormatError,
        "bogus",
    ),
    case(
        "with_options(steps=-1)",
        lambda m: Scenario.default(5).with_options(steps=-1),
        ss.FormatError,
        "steps",
    ),
    case(
        "with_options(steps=1.5)",
        lambda m: Scenario.default(5).with_options(steps=1.5),
        (ss.FormatError, IAE),
        "steps",
    ),
    case(
        "with_options(seed=-1)",
        lambda m: Scenario.default(5).with_options(seed=-1),
        (ss.FormatError, IAE),
        "seed",
    ),
    case(
        "with_options(unknown)",
        lambda m: Scenario.default(5).with_options(bogus=1),
        (ss.FormatError, IAE),
        "bogus",
    ),
    case("from_dict(empty)", lambda m: Scenario.from_dict({}), ss.FormatError, "grid"),
    case(
        "from_dict(width 'x')",
        lambda m: Scenario.from_dict(
            {"grid": {"width": "x", "height": 5}, "robot": {"start": [0, 0]}, "wumpus": [{}]}
        ),
        ss.FormatError,
        "width",
    ),
    case(
        "load missing", lambda m: Scenario.load("/nonexistent-dir/s.toml"), ss.FormatError, "s.toml"
    ),
]


@pytest.mark.parametrize(("call", "exc", "fragment"), SCENARIO_CASES)
def test_scenarios(m, call, exc, fragment):
    check(lambda: call(m), exc, fragment)


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        pytest.param(bytes(range(256)), "s.toml", id="binary"),
        pytest.param(GRID + b"# \xff\xfe\n", "s.toml", id="non-UTF-8"),
        pytest.param(GRID + b'[run]\nsteps = "x"\n', "steps", id="steps a string"),
        pytest.param(GRID + b"[run]\nseed = 1.5\n", "seed", id="seed a float"),
        pytest.param(GRID + b"[sensors]\nradius = 1.5\n", "radius", id="radius a float"),
        pytest.param(GRID.replace(b"width = 5", b"width = -5"), "width|size", id="negative width"),
    ],
)
def test_scenario_files(tmp_path, text, fragment):
    path = scenario_toml(tmp_path, text)
    check(lambda: Scenario.load(path), (ss.FormatError, ss.ModelError), fragment)


def test_scenario_reference_file_loads(tmp_path):
    assert Scenario.load(scenario_toml(tmp_path, GRID)).world.width == 5


def test_automaton_step_ignores_propositions_outside_its_alphabet(m):
    # A letter is the set of true propositions of the model; the task need not mention all.
    assert m.aut.step(0, ["nope"]) == m.aut.step(0, [])
