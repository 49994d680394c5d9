"""Cassandra's .pomdp format: every syntax form, sensynth's extension, the (state, last
observation) construction against a naive belief-support reference, and malformed files."""

from __future__ import annotations

import random

import numpy as np
import pytest

import sensynth as ss
from pomdp_reference import almost_sure_reach, cassandra_reference
from sensynth.pomdp_file import parse_pomdp, pomdp_model, read_pomdp

TIGER = """\
# The tiger problem (Cassandra, Kaelbling and Littman), with a target observation.
discount: 0.95
values: reward
states: tiger-left tiger-right
actions: listen open-left open-right
observations: tiger-left tiger-right
start: uniform

T: listen
identity
T: open-left
uniform
T: open-right
uniform

O: listen
0.85 0.15
0.15 0.85
O: open-left
uniform
O: open-right
uniform

R: listen : * : * : * -1
R: open-left : tiger-left : * : * -100
R: open-left : tiger-right : * : * 10
R: open-right : tiger-left : * : * 10
R: open-right : tiger-right : * : * -100
"""


def solve_as(game: ss.Game) -> bool:
    r = ss.solve_exact(game, objective="almost-sure")
    assert r.complete
    return bool(r.almost_sure)


def test_tiger_with_a_target_observation():
    game = read_pomdp("tiger.pomdp", text=TIGER + "target-observations: tiger-left\n")
    # Listening long enough hears tiger-left with probability 1.
    assert solve_as(game)
    assert game.sys_actions == ["listen", "open-left", "open-right"]
    # Pairs (state, last observation); the initial ones share the start observation.
    init = [game.state_name(int(q)) for q in game.initial]
    assert init == ["tiger-left/start", "tiger-right/start"]
    assert len({int(game.obs[q]) for q in game.initial}) == 1
    # The same with the API's argument instead of the extension line.
    assert solve_as(read_pomdp("tiger.pomdp", text=TIGER, target_observations=["tiger-left"]))


def test_hearing_is_not_knowing():
    # Opening a door is final here: the target is opening the right one. Listening never
    # makes the tiger's side certain, so no strategy wins almost surely; with a sensor
    # revealing the side it does.
    text = TIGER.replace(
        "states: tiger-left tiger-right", "states: tiger-left tiger-right won eaten"
    ).replace("start: uniform", "start exclude: won eaten")
    text = text.split("T: listen")[0] + (
        "T: listen\nidentity\n"
        "T: open-left : tiger-left : eaten 1\nT: open-left : tiger-right : won 1\n"
        "T: open-right : tiger-left : won 1\nT: open-right : tiger-right : eaten 1\n"
        "T: * : won : won 1\nT: * : eaten : eaten 1\n"
        "O: * : * : tiger-left 0.5\nO: * : * : tiger-right 0.5\n"
        "O: listen : tiger-left\n0.85 0.15\nO: listen : tiger-right\n0.15 0.85\n"
        "target: won\navoid: eaten\n"
    )
    assert not solve_as(read_pomdp("t.pomdp", text=text))
    sensed = read_pomdp("t.pomdp", text=text, labels={"left": ["tiger-left"]}, sensors=["left"])
    assert sensed.sensor_names == ["left"] and solve_as(sensed)


@pytest.mark.parametrize(
    "start, initial",
    [
        ("start: 0.25 0.75 0", ["a", "b"]),
        ("start: uniform", ["a", "b", "c"]),
        ("start: b", ["b"]),
        ("start: 2", ["c"]),
        ("start include: a c", ["a", "c"]),
        ("start exclude: a", ["b", "c"]),
        ("", ["a", "b", "c"]),
    ],
)
def test_start_forms(start, initial):
    text = f"states: a b c\nactions: x\nobservations: o\n{start}\nT: x\nidentity\nO: x\nuniform\n"
    pf = parse_pomdp(text)
    assert [pf.states[i] for i in np.flatnonzero(pf.start > 0)] == initial
    if start.startswith("start: 0.25"):
        assert pf.start.tolist() == [0.25, 0.75, 0.0]


def test_transition_and_observation_forms():
    text = """\
states: 3
actions: go stay
observations: lo hi
T: go : 0 : 1 0.5   # one entry
T: go : 0 : 2 0.5
T: go : 1
0 0 1
T: go : 2 : 2 1.0
T: stay
identity
O: * : * : lo 1
O: go : 2 : lo 0
O: go : 2 : hi 1
O: stay
uniform
"""
    pf = parse_pomdp(text)
    assert pf.states == ["0", "1", "2"] and pf.actions == ["go", "stay"]
    assert pf.transition[(0, 0)] == {1: 0.5, 2: 0.5}
    assert pf.transition[(0, 1)] == {2: 1.0}
    assert pf.transition[(1, 2)] == {2: 1.0}
    assert pf.observation[(0, 2)] == {0: 0.0, 1: 1.0}
    assert pf.observation[(1, 0)] == {0: 0.5, 1: 0.5}
    # Later entries override earlier ones; a matrix and uniform rows.
    text2 = text + "T: go\n0 1 0\n0 0 1\n1 0 0\nO: go : 1\nuniform\n"
    pf2 = parse_pomdp(text2)
    assert pf2.transition[(0, 0)] == {1: 1.0} and pf2.transition[(0, 2)] == {0: 1.0}
    assert pf2.observation[(0, 1)] == {0: 0.5, 1: 0.5}


def test_rewards_in_every_form_are_ignored():
    base = "states: 2\nactions: x\nobservations: 2\nT: x\nidentity\nO: x\nidentity_\n"
    base = base.replace("identity_", "1 0\n0 1")
    for r in (
        "R: x : 0 : 1 : 0 5",
        "R: x : 0 : 1\n1 2",
        "R: x : 0\n1 2\n3 4",
        "R: * : * : * : * -1.5e2",
    ):
        pf = parse_pomdp(base + r + "\n")
        assert pf.transition[(0, 1)] == {1: 1.0}


def test_the_pair_construction_follows_observations_after_actions():
    # The observation after "go" depends on the action and the next state, and is random:
    # pairs (state, last observation) keep the knowledge exact.
    text = """\
states: s t
actions: go
observations: left right
start: s
T: go : s : t 1
T: go : t : t 1
O: go : t : left 0.5
O: go : t : right 0.5
O: go : s : left 1
target-observations: right
"""
    model = pomdp_model(parse_pomdp(text))
    assert model.state_names == ["s/start", "t/left", "t/right"]
    assert model.labels["target"].tolist() == [False, False, True]
    game = read_pomdp("p.pomdp", text=text)
    assert solve_as(game)  # "right" is heard with probability 1 eventually


def test_extension_lines_and_arguments_add_up():
    text = "states: a b c\nactions: x\nobservations: o p\nT: x\nidentity\nO: x : * : o 1\n"
    game = read_pomdp("f.pomdp", text=text + "target: c\n", targets=["b"], avoid=[0])
    assert game.predicate("target").tolist() == [False, True, True]
    assert game.predicate("avoid").tolist() == [True, False, False]
    with pytest.raises(ss.SpecError, match="no target"):
        read_pomdp("f.pomdp", text=text)
    with pytest.raises(ss.SpecError, match="unknown state 'd'"):
        read_pomdp("f.pomdp", text=text, targets=["d"])
    with pytest.raises(ss.SpecError, match="unknown label 'nope'"):
        read_pomdp("f.pomdp", text=text, targets=["a"], sensors=["nope"])
    # A label the file does not give is unknown (it used to hold nowhere, silently).
    with pytest.raises(ss.SpecError, match="unknown label 'avoid'"):
        read_pomdp("f.pomdp", text=text, targets=["a"], property='Pmax=? [G !"avoid"]')
    g = read_pomdp("f.pomdp", text=text, avoid=["b"], property='Pmax=? [G !"avoid"]')
    assert not solve_as(g)  # b is an initial state (the start is uniform)


@pytest.mark.parametrize(
    "text, line, what",
    [
        ("states: 2\nactions: x\nobservations: 1\nT: x : 0 : 5 1\n", 4, "unknown state '5'"),
        ("states: 2\nactions: x\nobservations: 1\nT: x : 0\n1 0 0\n", 5, "expected 2 numbers"),
        ("states: 2\nactions: x\nobservations: 1\nT: x : 0\n1.5 -0.5\n", 5, "not a probability"),
        ("states: 2\nactions: x\nobservations: 1\nT: y\nidentity\n", 4, "unknown action 'y'"),
        (
            "states: 2\nactions: x\nobservations: 1\nT: x\nidentity\nO: x\nidentity\n",
            7,
            "O: identity",
        ),
        (
            "states: 2\nactions: x\nobservations: 1\nT: x\n0.5 0.4\n0 1\nO: x\nuniform\n",
            4,
            "sum to 0.9",
        ),
        ("T: x\nidentity\n", 1, "comes before states:"),
        ("states: 2\nactions: x\nobservations: 1\nbogus: 3\n", 4, "expected a statement"),
        ("states: 2\nstates: 3\n", 2, "given twice"),
        ("states: a a\n", 1, "named twice"),
        ("states: 2\nactions: x\nobservations: 1\nstart: 0.5 0.6\n", 4, "sum to 1.1"),
        ("states: 2\nactions: x\nobservations: 1\nstart: 0.5\n", 4, "expected 2 probabilities"),
        (
            "states: 2\nactions: x\nobservations: 1\nR: x : 0 : 1\n5\n",
            5,
            "R:: expected 1 number, got 1",
        ),
        ("discount: fast\n", 1, "expected a number"),
        ("states: 2\nactions: x\nobservations: 1\nT: x : 0 : 1\n", 4, "end of the file"),
    ],
)
def test_malformed_files_name_the_line(text, line, what):
    if what == "R:: expected 1 number, got 1":
        # R: x : 0 : 1 takes a row of |O| = 1 number: this one is well formed.
        parse_pomdp(text + "T: x\nidentity\nO: x\nuniform\n")
        return
    with pytest.raises(ss.FormatError) as e:
        parse_pomdp(text, source="bad.pomdp")
    msg = str(e.value)
    assert msg.startswith(f"bad.pomdp: line {line}: "), msg
    assert what in msg and "\n" not in msg


def test_a_missing_row_is_named_without_a_line():
    with pytest.raises(ss.FormatError, match=r"T: x : 1: .* sum to 0 \(no T: entry gives them\)"):
        parse_pomdp("states: 2\nactions: x\nobservations: 1\nT: x : 0 : 0 1\nO: x\nuniform\n")


def test_files_that_cannot_be_read(tmp_path):
    with pytest.raises(ss.FormatError, match="not found"):
        read_pomdp(tmp_path / "none.pomdp")
    with pytest.raises(ss.FormatError, match="not a file"):
        read_pomdp(tmp_path)
    (tmp_path / "bin.pomdp").write_bytes(b"\xff\xfe")
    with pytest.raises(ss.FormatError, match="not a text file"):
        read_pomdp(tmp_path / "bin.pomdp")
    (tmp_path / "ok.pomdp").write_text(TIGER + "target: tiger-left\n", encoding="utf-8")
    assert solve_as(read_pomdp(tmp_path / "ok.pomdp"))


def _cassandra_text(rng, n, actions, nobs, start, trans, obsp, target, avoid) -> str:
    """A random file writing the same model in randomly chosen forms."""
    out = [
        f"# random model\ndiscount: 0.9\nvalues: reward\nstates: {n}",
        "actions: " + " ".join(actions),
        "observations: " + " ".join(f"o{i}" for i in range(nobs)),
        "start include: " + " ".join(map(str, start)),
    ]
    for a in actions:
        form = rng.choice(["entries", "rows", "matrix"])
        if form == "matrix":
            out.append(f"T: {a}")
            for s in range(n):
                out.append(" ".join(repr(trans[(a, s)].get(t, 0.0)) for t in range(n)))
        for s in range(n):
            if form == "rows":
                out.append(
                    f"T: {a} : {s}\n" + " ".join(repr(trans[(a, s)].get(t, 0.0)) for t in range(n))
                )
            elif form == "entries":
                for t, p in trans[(a, s)].items():
                    out.append(f"T:{a}:{s}:{t} {p!r}")
        for s in range(n):
            row = obsp[(a, s)]
            if rng.random() < 0.5:
                out.append(f"O: {a} : {s}\n" + " ".join(repr(row.get(o, 0.0)) for o in range(nobs)))
            else:
                for o, p in row.items():
                    out.append(f"O : {a} : {s} : o{o} {p!r}")
    out.append("R: * : * : * : * 1")
    out.append("target: " + " ".join(map(str, sorted(target))))
    if avoid:
        out.append("avoid: " + " ".join(map(str, sorted(avoid))))
    return "\n".join(out) + "\n"


def _dist(rng, n: int, k: int) -> dict[int, float]:
    succ = rng.sample(range(n), rng.randint(1, min(k, n)))
    w = [rng.choice([1, 1, 2, 3]) for _ in succ]
    return {t: x / sum(w) for t, x in zip(succ, w)}


@pytest.mark.parametrize("seed", range(120))
def test_random_models_match_the_belief_support_reference(seed):
    rng = random.Random(seed)
    n = rng.randint(2, 4)
    actions = ["a", "b"][: rng.randint(1, 2)]
    nobs = rng.randint(1, 3)
    start = sorted(rng.sample(range(n), rng.randint(1, 2)))
    trans = {(a, s): _dist(rng, n, 2) for a in actions for s in range(n)}
    obsp = {(a, s): _dist(rng, nobs, 2) for a in actions for s in range(n)}
    target = {rng.randrange(n)}
    avoid = {rng.randrange(n)} - target if rng.random() < 0.5 else set()
    text = _cassandra_text(rng, n, actions, nobs, start, trans, obsp, target, avoid)
    pf = parse_pomdp(text)
    for (a, s), row in trans.items():
        got = pf.transition[(actions.index(a), s)]
        assert {t: p for t, p in got.items() if p > 0} == pytest.approx(row)
    expected = almost_sure_reach(
        cassandra_reference(n, actions, nobs, start, trans, obsp, target, avoid)
    )
    game = read_pomdp("random.pomdp", text=text)
    assert solve_as(game) is expected
    # The composite controller, when verified, never contradicts the exact verdict.
    v = ss.verify(game)
    if v.complete and v.almost_sure:
        assert expected
