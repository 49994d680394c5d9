"""Storm's models through stormpy (PRISM, JANI, DRN, model objects), the property syntax, the
bad-input errors, and closed loops exported in DRN checked by Storm against ``ss.verify``."""

from __future__ import annotations

import random
import sys
from pathlib import Path

import numpy as np
import pytest

import sensynth as ss
from pomdp_reference import almost_sure_reach, random_pomdp, to_drn
from sensynth.closed_loop_export import export_closed_loop_drn, storm_check
from sensynth.storm import parse_property, proposition_names

DATA = Path(__file__).parent / "data" / "storm"


@pytest.fixture(scope="module")
def sp():
    """stormpy, or a clean skip where it is not installed (CI installs it with .[test])."""
    return pytest.importorskip("stormpy")


def storm_value(sp, path_or_model, prop: str, constants: str | None = None) -> float:
    """Storm's own value of a property at the initial state of a PRISM file or a model."""
    import stormpy.pomdp  # noqa: F401

    if isinstance(path_or_model, (str, Path)):
        program = sp.parse_prism_program(str(path_or_model))
        if constants:
            program, _ = sp.instantiate_constants(program, constants)
        model = sp.build_model(program, sp.parse_properties(prop, program))
    else:
        model = path_or_model
    result = sp.model_checking(model, sp.parse_properties(prop)[0], only_initial_states=True)
    return float(result.get_value(int(model.initial_states[0])))


def exact(game: ss.Game) -> bool:
    r = ss.solve_exact(game, objective="almost-sure")
    assert r.complete
    return bool(r.almost_sure)


# --------------------------------------------------------------------------------------------
# The property syntax (no stormpy needed)


def test_property_forms():
    p = parse_property('"reach": Pmax=? [ "a" U "b" ]')
    assert (p.name, p.operator, p.query, p.formula.storm()) == (
        "reach",
        "Pmax",
        "=?",
        '("a") U ("b")',
    )
    assert parse_property('P>=1 [F "b"]').query == ">=1"
    assert parse_property('Pmin>=1.0 [G "a"]').operator == "Pmin"
    assert parse_property('[ F "b" ]').operator is None
    assert parse_property('GF "a"').formula.op == "G"
    # Storm's precedence: F takes everything to its right that has no U.
    f = parse_property('Pmax=? [GF "a" & G !"b"]').formula
    assert f.storm() == 'G(F(("a") & (G(!("b")))))'
    assert parse_property('P=? ["a" U "b" & "c"]').formula.storm() == '("a") U (("b") & ("c"))'
    assert parse_property('P=? [F "a" U "b"]').formula.storm() == '(F("a")) U ("b")'


@pytest.mark.parametrize(
    "text, what",
    [
        ('P=0.5 [F "a"]', "not ="),
        ('P<1.5 [F "a"]', "in [0, 1]"),
        ('R=? [F "a"]', "rewards"),
        ('Rmax=? [F "a"]', "rewards"),
        ('LRA=? ["a"]', "long-run"),
        ('T=? [F "a"]', "expected time"),
        ('Pmax=? [F<=5 "a"]', "time-bounded F"),
        ('Pmax=? ["a" U<=3 "b"]', "time-bounded U"),
        ('Pmax=? ["a" U "b" U "c"]', "not associative"),
        ('Pmax=? [F P>=1 [F "a"]]', "nested operators"),
        ('Pmax=? ["a" => "b"]', "not allowed in a path formula"),
        ('Pmax=? [F "a"] ; Pmin=? [F "b"]', "give one property"),
        ('Pmax=? [F "a"', "expected ']'"),
        ("", "empty"),
        ('filter(max, P=? [F "a"])', "filter"),
    ],
)
def test_unsupported_or_malformed_properties(text, what):
    with pytest.raises(ss.SpecError, match="property") as e:
        parse_property(text)
    assert what in str(e.value) and "\n" not in str(e.value)


def test_who_answers_the_question():
    assert parse_property('Pmax=? [F "a"]').quantifier("pomdp") == "system"
    assert parse_property('Pmin=? [F "a"]').quantifier("mdp") == "adversary"
    assert parse_property('P>=1 [F "a"]').quantifier("mdp") == "adversary"
    assert parse_property('P=? [F "a"]').quantifier("dtmc") == "system"
    with pytest.raises(ss.SpecError, match="needs a direction"):
        parse_property('P=? [F "a"]').quantifier("mdp")
    with pytest.raises(ss.SpecError, match=r"Pmax=\? or Pmax>=1"):
        parse_property('Pmin=? [F "a"]').quantifier("pomdp")
    with pytest.raises(ss.SpecError, match="reads as Pmin>=1"):
        parse_property('P>=1 [F "a"]').quantifier("pomdp")


def test_labels_that_are_not_propositions_are_renamed():
    names = proposition_names(["goal", "F", "l_F", "a-b", "X1", "true", "Goal"])
    assert names["goal"] == "goal" and names["l_F"] == "l_F"
    assert names["F"] == "l_F_" and names["a-b"] == "l_a_b" and names["X1"] == "l_X1"
    assert names["true"] == "l_true" and names["Goal"] == "l_Goal"
    assert len(set(names.values())) == len(names)


def test_stormpy_missing_is_one_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "stormpy", None)
    with pytest.raises(ss.MissingDependencyError, match=r"pip install 'sensynth\[storm\]'"):
        ss.from_storm(DATA / "mdp.nm", constants="N=2", property='Pmax=? [F "goal"]')
    assert issubclass(ss.MissingDependencyError, ImportError)


# --------------------------------------------------------------------------------------------
# Storm's parser agrees with ours


STORM_FORMULAS = [
    '"a" U "b"',
    'GF "a" & G !"b"',
    '"a" U "b" & "c"',
    '"a" & "b" U "c"',
    'F "a" U "b"',
    '!"a" U "b"',
    '"a" | "b" & "c"',
    'G "a" U "b"',
    'X "a" & "b"',
    'F "a" & F "b"',
    'true U "b"',
    '(F "a") & (F "b")',
    '!F "a"',
    '"a" U G "b" & "c"',
    'F ("a" U "b")',
    'G F "a" | F G "b"',
    '!"a" & F "b" | "c"',
    'X X "a"',
    'F !G "a"',
    '!!"a"',
    '("a" | !"b") U ("c" & false)',
    'G (!"a" | F "b")',
    '"a" & (G "b") U "c"',
]


@pytest.mark.parametrize("body", STORM_FORMULAS)
def test_precedence_matches_storms_parser(sp, body):
    printed = str(sp.parse_properties(f"P=? [{body}]")[0].get_raw_formula())
    inner = printed[printed.index("[") + 1 : printed.rindex("]")]
    assert parse_property(f"[{body}]").formula == parse_property(f"[{inner}]").formula


# --------------------------------------------------------------------------------------------
# Importing models


def test_mdp_questions_match_storm(sp):
    path = DATA / "mdp.nm"
    for prop in (
        'Pmax=? [F "goal"]',
        'Pmax=? ["safe" U "goal"]',
        'Pmin=? [F "goal"]',
        'P>=1 [F "goal"]',
        'Pmax=? [G "safe"]',
        'Pmin=? [G "safe"]',
        'Pmax=? [GF "even"]',
        'Pmax=? [(GF "even") & (G "safe")]',
        'Pmax=? [F "pit"]',
    ):
        game = ss.from_storm(path, constants="N=4", property=prop)
        storm_prop = prop.replace("P>=1", "Pmin=?")
        expected = storm_value(sp, path, storm_prop, "N=4") == 1.0
        assert exact(game) is expected, prop
        assert ss.solve(game).initial_winning is expected, prop  # fully observed
    game = ss.from_storm(path, constants={"N": 4}, property='Pmax=? [F "goal"]')
    assert game.sys_actions == ["jump", "right", "stay", "stuck"]
    # A probabilistic choice goes through an intermediate random state; a Dirac one not.
    assert set(game.env_actions) >= {"o0", "o1"}
    names = [game.state_name(q) for q in range(game.num_states)]
    assert "x=0:right" in names and "x=0:stay" not in names
    q0 = int(game.initial[0])
    assert game.state_name(game.successor(q0, "stay")) == "x=0"


def test_dtmc_questions_match_storm(sp):
    for prop in (
        'P=? [F "right"]',
        'P=? [F ("right" | "left")]',
        'P=? [G "inside"]',
        'Pmax=? [GF "left" | GF "right"]',
    ):
        game = ss.from_storm(DATA / "dtmc.pm", property=prop)
        assert (game.owner == ss.Player.RANDOM).all()
        expected = storm_value(sp, DATA / "dtmc.pm", prop.replace("Pmax", "P")) == 1.0
        assert exact(game) is expected and ss.solve(game).initial_winning is expected, prop


def pomdp_storm_value(sp, path: Path, constants: str, prop: str) -> float:
    """Storm's value of a POMDP property by belief unfolding (exact when it completes)."""
    import stormpy.pomdp

    program = sp.parse_prism_program(str(path))
    program, _ = sp.instantiate_constants(program, constants)
    p = sp.parse_properties(prop, program)[0]
    options = sp.BuilderOptions()
    options.set_build_all_labels()
    options.set_build_choice_labels()
    model = stormpy.pomdp.make_canonic(sp.build_model(program, options=options))
    r = stormpy.pomdp.verify_with_belief_unfolding(model, p)
    assert r.completed_exploration
    return float(r.value)


def test_pomdp_observations_and_sensors(sp):
    path = DATA / "pomdp.nm"
    prop = 'Pmax=? [F "won"]'
    peek = ss.from_storm(path, constants="PEEK=1", property=prop)
    assert exact(peek) is True
    assert pomdp_storm_value(sp, path, "PEEK=1", prop) == 1.0  # Storm agrees
    guess = ss.from_storm(path, constants="PEEK=0", property=prop)
    assert ss.solve(guess).initial_winning is True  # knowing the prize, it wins
    assert exact(guess) is False  # not seeing it, it must guess
    assert pomdp_storm_value(sp, path, "PEEK=0", prop) == 0.5
    # Sensing the label prize1 (the paper's Γ) makes it win.
    sensed = ss.from_storm(path, constants="PEEK=0", property=prop, sensors=["prize1"])
    assert sensed.sensor_names == ["prize1"] and exact(sensed) is True
    # Observation classes never mix the states with the intermediates, and an intermediate's
    # observation is determined by its source's observation and the choice.
    owner, obs = sensed.owner, sensed.obs
    for o in set(obs.tolist()):
        assert len(set(owner[obs == o].tolist())) == 1
    seen: dict[tuple[int, str], int] = {}
    for q in range(sensed.num_states):
        if owner[q] == ss.Player.SYSTEM:
            for a in sensed.action_names(q):
                r = sensed.successor(q, a)
                if owner[r] == ss.Player.RANDOM:
                    assert seen.setdefault((int(obs[q]), a), int(obs[r])) == int(obs[r])
    # After "place", the knowledge is both prize states: the belief support of the POMDP.
    q0 = int(sensed.initial[0])
    r = sensed.successor(q0, "place")
    assert owner[r] == ss.Player.RANDOM and len(sensed.action_names(r)) == 2
    kids = [sensed.successor(r, a) for a in sensed.action_names(r)]
    assert obs[kids[0]] == obs[kids[1]]


def test_labels_renamed_and_usable(sp):
    game = ss.from_storm(
        DATA / "pomdp.nm", constants="PEEK=1", property='Pmax=? [F "F"]', sensors=["F"]
    )
    assert "l_F" in game.predicate_names and game.sensor_names == ["F"]
    ltl = ss.from_storm(
        DATA / "pomdp.nm", constants="PEEK=1", property='Pmax=? [(GF "won") | (F "F")]'
    )
    assert "l_F" in ltl.arena.props and exact(ltl) is True


def test_unlabelled_choices_are_named_by_index(sp):
    game = ss.from_storm(DATA / "unlabelled.nm", property='Pmax=? [F "two"]')
    assert game.sys_actions == ["#0", "#1"]
    assert exact(game) is True
    assert storm_value(sp, DATA / "unlabelled.nm", 'Pmax=? [F "two"]') == 1.0


def test_next_is_refused_with_intermediate_states(sp):
    with pytest.raises(ss.SpecError, match="X \\(next\\) is not supported"):
        ss.from_storm(DATA / "mdp.nm", constants="N=4", property='Pmax=? [GF ("goal" & X "goal")]')
    # Without intermediate states (a DTMC's states are random themselves) X is fine.
    for prop, want in (
        ('P=? [F ("left" & X "left")]', False),
        ('P=? [F (("left" | "right") & X ("left" | "right"))]', True),
    ):
        game = ss.from_storm(DATA / "dtmc.pm", property=prop)
        assert exact(game) is want
        assert (storm_value(sp, DATA / "dtmc.pm", prop) == 1.0) is want


def test_drn_jani_and_model_objects(sp, tmp_path):
    import stormpy.io

    program = sp.parse_prism_program(str(DATA / "mdp.nm"))
    program, _ = sp.instantiate_constants(program, "N=4")
    options = sp.BuilderOptions()
    options.set_build_all_labels()
    options.set_build_choice_labels()
    model = sp.build_model(program, options=options)
    prop = 'Pmax=? ["safe" U "goal"]'
    want = exact(ss.from_storm(DATA / "mdp.nm", constants="N=4", property=prop))
    assert exact(ss.from_storm(model, property=prop)) is want
    drn = tmp_path / "mdp.drn"
    stormpy.io.export_to_drn(model, str(drn))
    g = ss.from_storm(drn, property=prop)
    assert exact(g) is want and g.sys_actions == ["jump", "right", "stay", "stuck"]
    jani_model, _ = program.to_jani([])
    jani = tmp_path / "mdp.jani"
    stormpy.io.export_jani_to_file(jani, jani_model, [sp.parse_properties(prop, program)[0]])
    assert exact(ss.from_storm(jani)) is want  # its only property
    two = tmp_path / "two.jani"
    named = sp.parse_properties(f'"reach": {prop}; "safe": Pmax=? [G "safe"]', program)
    stormpy.io.export_jani_to_file(two, jani_model, named)
    with pytest.raises(
        ss.InvalidArgumentError, match=r"2 properties \(0: 'reach', 1: 'safe'\); choose one"
    ):
        ss.from_storm(two)
    assert exact(ss.from_storm(two, property="reach")) is want
    assert exact(ss.from_storm(two, property="safe")) is True
    with pytest.raises(ss.InvalidArgumentError, match="no constants"):
        ss.from_storm(drn, constants="N=4", property=prop)
    with pytest.raises(ss.InvalidArgumentError, match="no constants"):
        ss.from_storm(model, constants="N=4", property=prop)


def test_a_pomdp_object_must_be_canonic(sp, tmp_path):
    text = (
        "@type: POMDP\n@parameters\n\n@reward_models\n\n@nr_states\n3\n@nr_choices\n5\n@model\n"
        "state 0 {0} init\n\taction a\n\t\t2 : 1\n\taction b\n\t\t1 : 1\n"
        "state 1 {0}\n\taction b\n\t\t2 : 1\n\taction a\n\t\t1 : 1\n"
        "state 2 {1} goal\n\taction a\n\t\t2 : 1\n"
    )
    path = tmp_path / "nc.drn"
    path.write_text(text)
    import stormpy.io

    options = stormpy.io.DirectEncodingParserOptions()
    options.build_choice_labeling = True
    model = sp.build_model_from_drn(str(path), options=options)
    with pytest.raises(ss.ModelError, match=r"not canonic.*stormpy.pomdp.make_canonic\(model\)"):
        ss.from_storm(model, property='Pmax=? [F "goal"]')
    # The file is made canonic on reading.
    assert exact(ss.from_storm(path, property='Pmax=? [F "goal"]')) is True


@pytest.mark.parametrize("seed", range(60))
def test_random_pomdps_in_drn_match_the_reference(sp, tmp_path, seed):
    g = random_pomdp(random.Random(seed))
    path = tmp_path / "p.drn"
    path.write_text(to_drn(g))
    prop = 'Pmax=? [!"avoid" U "target"]' if g.avoid else 'Pmax=? [F "target"]'
    game = ss.from_storm(path, property=prop)
    assert exact(game) is almost_sure_reach(g)


def test_bad_input_is_one_clear_line(sp, tmp_path):
    cases = [
        (
            lambda: ss.from_storm(DATA / "mdp.nm", property='Pmax=? [F "goal"]'),
            ss.InvalidArgumentError,
            "missing constant N (give constants='N=...')",
        ),
        (
            lambda: ss.from_storm(
                DATA / "mdp.nm", constants="N=4,M=2", property='Pmax=? [F "goal"]'
            ),
            ss.InvalidArgumentError,
            "unknown constant M",
        ),
        (
            lambda: ss.from_storm(
                DATA / "mdp.nm", constants="N=4,slip=0.1", property='Pmax=? [F "goal"]'
            ),
            ss.InvalidArgumentError,
            "slip is defined in the model already",
        ),
        (
            lambda: ss.from_storm(DATA / "mdp.nm", constants="N", property='Pmax=? [F "goal"]'),
            ss.InvalidArgumentError,
            "not a definition NAME=VALUE",
        ),
        (
            lambda: ss.from_storm(DATA / "mdp.nm", constants="N=4", property='Pmax=? [F "nope"]'),
            ss.SpecError,
            "unknown label 'nope'",
        ),
        (
            lambda: ss.from_storm(
                DATA / "mdp.nm", constants="N=4", property='Pmax=? [F "goal"]', sensors=["nope"]
            ),
            ss.SpecError,
            "sensors: unknown label 'nope'",
        ),
        (
            lambda: ss.from_storm(
                DATA / "pomdp.nm", constants="PEEK=1", property='P>=0.5 [F "won"]'
            ),
            ss.SpecError,
            "a probability bound on a POMDP",
        ),
        (
            lambda: ss.from_storm(DATA / "mdp.nm", constants="N=4", property='R=? [F "goal"]'),
            ss.SpecError,
            "not supported",
        ),
        (
            lambda: ss.from_storm(DATA / "mdp.nm", constants="N=4", property='P=? [F "goal"]'),
            ss.SpecError,
            "needs a direction",
        ),
        (
            lambda: ss.from_storm(
                DATA / "pomdp.nm", constants="PEEK=1", property='Pmin=? [F "won"]'
            ),
            ss.SpecError,
            "observation-based",
        ),
        (
            lambda: ss.from_storm(DATA / "mdp.nm", constants="N=4", property='Pmax=? [FG "goal"]'),
            ss.SpecError,
            "no deterministic Büchi automaton",
        ),
        (
            lambda: ss.from_storm(DATA / "mdp.nm", constants="N=4"),
            ss.InvalidArgumentError,
            "no property given",
        ),
        (
            lambda: ss.from_storm(DATA / "ctmc.sm", property='P=? [F "a"]'),
            ss.ModelError,
            "model type CTMC is not supported",
        ),
        (
            lambda: ss.from_storm(DATA / "malformed.nm", property='Pmax=? [F "a"]'),
            ss.FormatError,
            "malformed.nm: line 6",
        ),
        (
            lambda: ss.from_storm(tmp_path / "none.nm", property='Pmax=? [F "a"]'),
            ss.FormatError,
            "not found",
        ),
        (
            lambda: ss.from_storm(DATA / "dtmc.pm", property=3),
            ss.InvalidArgumentError,
            "expected a string",
        ),
        (
            lambda: ss.from_storm(other, property='Pmax=? [F "a"]'),
            ss.FormatError,
            "unknown model format .txt",
        ),
    ]
    other = tmp_path / "model.txt"
    other.write_text("x")
    for make, cls, what in cases:
        with pytest.raises(cls) as e:
            make()
        msg = str(e.value)
        assert what in msg and "\n" not in msg, msg


# --------------------------------------------------------------------------------------------
# Closed loops checked by Storm


def random_game(rng: random.Random, *, observed: bool = False) -> ss.Game:
    """A small 2½-player game: system, environment and random states, partial observation
    (classes of one owner; every state its own with ``observed``), sensors, doomed states."""
    n = rng.randint(3, 7)
    owner = [rng.choice([1, 1, 2, 3]) for _ in range(n)]
    owner[0] = 1
    obs_of = {1: rng.sample([0, 1], rng.randint(1, 2)), 2: [2, 3], 3: [4, 5]}
    obs = [rng.choice(obs_of[o]) for o in owner]
    src, act, dst, prob = [], [], [], []
    sys_names, env_names = ["a", "b"], ["x", "y"]
    for q in range(n):
        names = sys_names if owner[q] == 1 else env_names
        k = rng.randint(1 if owner[q] != 2 else 0, 2)
        targets = [rng.randrange(n) for _ in range(k)]
        ws = [rng.randint(1, 3) for _ in targets]
        for i, t in enumerate(targets):
            src.append(q)
            act.append(names[i])
            dst.append(t)
            prob.append(ws[i] / sum(ws) if owner[q] == 3 else float("nan"))
    accepting = [rng.random() < 0.4 for _ in range(n)]
    doomed = [rng.random() < 0.15 and q != 0 for q in range(n)]
    sensors = [
        ss.Sensor(f"s{i}", np.array([rng.random() < 0.5 for _ in range(n)]))
        for i in range(rng.randint(0, 2))
    ]
    initial = sorted({0, *([rng.randrange(n)] if rng.random() < 0.3 else [])})
    return ss.Game.explicit(
        owner=np.array(owner),
        accepting=np.array(accepting),
        src=np.array(src),
        action=np.array(act, dtype=object),
        dst=np.array(dst),
        sys_actions=sys_names,
        env_actions=env_names,
        initial=np.array(initial),
        obs=None if observed else np.array(obs),
        sensors=sensors,
        doomed=np.array(doomed),
        prob=np.array(prob),
    )


@pytest.mark.parametrize("seed", range(150))
def test_exported_closed_loops_agree_with_verify(sp, tmp_path, seed):
    rng = random.Random(seed)
    try:
        game = random_game(rng)
    except ss.ModelError:
        pytest.skip("a rejected random model (e.g. an initial doomed state)")
    sol = ss.solve(game)
    exact_as = ss.solve_exact(game, objective="almost-sure").almost_sure
    for mode in ("paper", "rank", "greedy"):
        v = ss.verify(game, sol, mode=mode)
        assert not v.almost_sure or exact_as  # a verified controller is a winning one
        out = export_closed_loop_drn(game, sol, tmp_path / f"{mode}.drn", mode=mode)
        assert v.complete
        assert storm_check(out.path) is bool(v.almost_sure), (seed, mode, out.text)
        assert out.model_type == ("MDP" if out.property.startswith("Pmin") else "DTMC")
    r = ss.solve_exact(game, objective="almost-sure")
    if r.almost_sure_controller is not None:
        v = ss.verify(game, controller=r)
        out = export_closed_loop_drn(game, r, tmp_path / "exact.drn", mode="exact")
        assert storm_check(out.path) is bool(v.almost_sure), (seed, "exact", out.text)
        assert not r.almost_sure or v.almost_sure  # the exact controller wins a.s.
    # Fully observed, the exact almost-sure verdict is the complete-information one.
    observed = random_game(random.Random(seed), observed=True)
    assert exact(observed) is ss.solve(observed).initial_winning
    s = ss.solve_exact(game, objective="sure")
    if s.sure_controller is not None:
        v = ss.verify(game, controller=s.sure_controller)
        out = export_closed_loop_drn(game, s.sure_controller, tmp_path / "sure.drn", mode="exact")
        assert storm_check(out.path) is bool(v.almost_sure), (seed, "sure", out.text)


def test_export_of_an_imported_model(sp, tmp_path):
    game = ss.from_storm(DATA / "pomdp.nm", constants="PEEK=1", property='Pmax=? [F "won"]')
    r = ss.solve_exact(game, objective="almost-sure")
    out = export_closed_loop_drn(game, r, tmp_path / "loop.drn", mode="exact")
    assert out.model_type == "DTMC" and storm_check(out.path)
    assert out.labels["F"] and out.labels["init"] == [out.labels["init"][0]]
    # The composite controller: not a.s. here (it opens a door before knowing), as verify says.
    v = ss.verify(game)
    out = export_closed_loop_drn(game, None, tmp_path / "paper.drn")
    assert storm_check(out.path) is bool(v.almost_sure)
    model = sp.build_model_from_drn(str(out.path))
    assert model.nr_states == out.num_states
    text = out.path.read_text()
    assert text.startswith("// Closed loop") and "@type: " + out.model_type in text


def storm_check_text(tmp_path: Path, text: str) -> bool:
    pytest.importorskip("stormpy")
    path = tmp_path / "text.drn"
    path.write_text(text)
    return storm_check(path)


def test_export_arguments(tmp_path):
    game = ss.read_pomdp(
        "t.pomdp",
        text="states: 2\nactions: x\nobservations: 1\nT: x\nuniform\nO: x\nuniform\ntarget: 0\n",
    )
    with pytest.raises(ss.InvalidArgumentError, match="mode 'best' is not one of"):
        export_closed_loop_drn(game, mode="best")
    with pytest.raises(ss.InvalidArgumentError, match="takes an ExactResult"):
        export_closed_loop_drn(game, ss.solve(game), mode="exact")
    machine = ss.export_controller(game, mode="rank")
    with pytest.raises(ss.InvalidArgumentError, match="of mode 'rank', not 'paper'"):
        export_closed_loop_drn(game, machine)
    out = export_closed_loop_drn(game, machine, mode="rank")
    lines = out.text.splitlines()
    assert out.path is None and sum(ln.startswith("state ") for ln in lines) == out.num_states
    assert out.configurations > 0 and storm_check_text(tmp_path, out.text)
    with pytest.raises(ss.BudgetError, match="max_configurations"):
        export_closed_loop_drn(game, max_configurations=1)


@pytest.mark.parametrize("nature", [False, True])
def test_a_dead_end_whose_fallback_cycles(sp, tmp_path, nature):
    # States 0 and 1 look alike. WS plays a at 0 (into F) and b at 1 (into F), but a at 1
    # leads to the losing sink 4, so allow({0, 1}) = {b} lacks WS(0): a dead end, whose
    # fallback plays b. From 0, b leads to 3, from which the adversary returns to {0, 1}
    # (to 0): the play can avoid F forever; verify and Storm agree, not a.s. When 3 is
    # nature's and its only move is to 0, the belief becomes {0} and WS wins: a.s.
    owner = [1, 1, 1, 3 if nature else 2, 1]
    src = [0, 0, 1, 1, 2, 3, 4] + ([] if nature else [3])
    act = ["a", "b", "a", "b", "a", "x", "a"] + ([] if nature else ["y"])
    dst = [2, 3, 4, 2, 2, 0, 4] + ([] if nature else [1])
    prob = [np.nan] * 5 + [1.0 if nature else np.nan, np.nan] + ([] if nature else [np.nan])
    game = ss.Game.explicit(
        owner=np.array(owner),
        accepting=np.array([False, False, True, False, False]),
        src=np.array(src),
        action=np.array(act, dtype=object),
        dst=np.array(dst),
        sys_actions=["a", "b"],
        env_actions=["x", "y"],
        initial=np.array([0, 1]),
        obs=np.array([0, 0, 1, 3, 2]),
        prob=np.array(prob),
    )
    v = ss.verify(game)
    assert v.complete and not v.dead_end_free and v.almost_sure is nature
    out = export_closed_loop_drn(game, None, tmp_path / "loop.drn")
    assert out.model_type == ("DTMC" if nature else "MDP")
    assert out.labels["dead_end"] and storm_check(out.path) is nature
    # A sensor telling 0 from 1 removes the dead end: then both say almost sure.
    sensed = ss.Game.explicit(
        owner=np.array(owner),
        accepting=np.array([False, False, True, False, False]),
        src=np.array(src),
        action=np.array(act, dtype=object),
        dst=np.array(dst),
        sys_actions=["a", "b"],
        env_actions=["x", "y"],
        initial=np.array([0, 1]),
        obs=np.array([0, 0, 1, 3, 2]),
        prob=np.array(prob),
        sensors=[ss.Sensor("zero", np.array([True, False, False, False, False]))],
    )
    v = ss.verify(sensed)
    out = export_closed_loop_drn(sensed, None, tmp_path / "sensed.drn")
    assert v.almost_sure is True and storm_check(out.path)
    r = ss.solve_exact(game, objective="almost-sure")
    assert r.almost_sure is nature  # adversarially, a risks the sink and b alone can cycle
