"""Storm's quantitative properties: the values of sensynth against Storm's own numbers on the
same models (PRISM files and random DRN MDPs), thresholds answered yes or no with the value
beside, and the JSON contract of `sensynth solve --value`."""

from __future__ import annotations

import json
import random
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import sensynth as ss
from sensynth.cli import main

DATA = Path(__file__).parent / "data" / "storm"
EPS = 1e-6


@pytest.fixture(scope="module")
def sp():
    return pytest.importorskip("stormpy")


def storm_value(sp, path: Path, prop: str, constants: str | None = None) -> float:
    """Storm's value at the initial state, by its sound engine."""
    if path.suffix == ".drn":
        model = sp.build_model_from_drn(str(path))
    else:
        program = sp.parse_prism_program(str(path))
        if constants:
            program, _ = sp.instantiate_constants(program, constants)
        model = sp.build_model(program, sp.parse_properties(prop, program))
    res = sp.model_checking(
        model, sp.parse_properties(prop)[0], environment=sp.environments.sound()
    )
    return float(res.get_value(int(model.initial_states[0])))


def initial_interval(game: ss.Game, eps: float = EPS) -> tuple[float, float]:
    v = ss.values(game, eps)
    assert v.complete
    assert v.certify()
    return v.initial


@pytest.mark.parametrize(
    "prop",
    [
        'Pmax=? [F "goal"]',
        'Pmin=? [F "goal"]',
        'Pmax=? ["safe" U "goal"]',
        'Pmin=? ["safe" U "goal"]',
        'Pmax=? [F "pit"]',
        'Pmin=? [F "pit"]',
        'Pmax=? [G "safe"]',
        'Pmin=? [G "safe"]',
        'Pmax=? [GF "even"]',
    ],
)
def test_prism_mdp_values_match_storm(sp, prop):
    for n in (3, 4, 6):
        game = ss.from_storm(DATA / "mdp.nm", constants=f"N={n}", property=prop)
        lo, hi = initial_interval(game)
        want = storm_value(sp, DATA / "mdp.nm", prop, f"N={n}")
        assert lo - 2 * EPS <= want <= hi + 2 * EPS, (prop, n, lo, hi, want)


@pytest.mark.parametrize("prop", ['P=? [F "right"]', 'P=? [G "inside"]', 'P=? [F "left"]'])
def test_prism_dtmc_values_match_storm(sp, prop):
    game = ss.from_storm(DATA / "dtmc.pm", property=prop)
    lo, hi = initial_interval(game)
    want = storm_value(sp, DATA / "dtmc.pm", prop)
    assert lo - 2 * EPS <= want <= hi + 2 * EPS


def random_drn(rng: random.Random, n: int, mdp: bool) -> str:
    """A random MDP (or DTMC) in DRN with labels goal and bad; state 0 initial."""
    kind = "MDP" if mdp else "DTMC"
    rows = []
    for _q in range(n):
        k = rng.choice([1, 1, 2, 3]) if mdp else 1
        choices = []
        for _ in range(k):
            m = rng.choice([1, 2, 2, 3])
            succ = rng.sample(range(n), min(m, n))
            w = [rng.randint(1, 8) for _ in succ]
            choices.append([(d, x, sum(w)) for d, x in zip(succ, w)])
        rows.append(choices)
    goal = {q for q in range(n) if rng.random() < 0.2}
    bad = {q for q in range(n) if rng.random() < 0.2} - goal
    out = [f"@type: {kind}", "@parameters", "", "@reward_models", "", "@nr_states", str(n)]
    out += ["@nr_choices", str(sum(len(c) for c in rows)), "@model"]
    for q, cs in enumerate(rows):
        labels = (["init"] if q == 0 else []) + (["goal"] if q in goal else [])
        labels += ["bad"] if q in bad else []
        out.append(f"state {q} " + " ".join(labels))
        for i, row in enumerate(cs):
            out.append(f"\taction {i}")
            out += [f"\t\t{d} : {x}/{t}" for d, x, t in row]
    return "\n".join(out) + "\n"


@pytest.mark.parametrize("seed", range(40))
def test_random_drn_values_match_storm(sp, tmp_path, seed):
    rng = random.Random(seed)
    mdp = seed % 4 != 0
    path = tmp_path / "m.drn"
    path.write_text(random_drn(rng, rng.randint(2, 30), mdp))
    props = ['Pmax=? [F "goal"]', 'Pmin=? [F "goal"]', 'Pmax=? [!"bad" U "goal"]']
    props += ['Pmin=? [!"bad" U "goal"]', 'Pmax=? [G !"bad"]', 'Pmin=? [G !"bad"]']
    if not mdp:
        props = ['P=? [F "goal"]', 'P=? [!"bad" U "goal"]', 'P=? [G !"bad"]']
    for prop in props:
        try:
            game = ss.from_storm(path, property=prop)
        except ss.SpecError as e:  # a label no state carries
            assert "unknown label" in str(e)
            continue
        lo, hi = initial_interval(game)
        want = storm_value(sp, path, prop)
        assert lo - 2 * EPS <= want <= hi + 2 * EPS, (prop, lo, hi, want)


@dataclass
class Run:
    returncode: int
    stdout: str
    stderr: str


@pytest.fixture
def cli(capsys):
    def run(*args: str) -> Run:
        try:
            rc = main(list(args))
        except SystemExit as e:  # argparse's errors
            rc = int(e.code or 0)
        out = capsys.readouterr()
        return Run(rc, out.out, out.err)

    return run


def test_solve_value_json_contract(cli, tmp_path):
    prop = 'Pmax=? [F "pit"]'
    r = cli(
        "solve", str(DATA / "mdp.nm"), "--constants", "N=4", "--property", prop, "--value",
        "--epsilon", "1e-8", "--json",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    v = doc["value"]
    assert set(v) >= {"lo", "hi", "epsilon", "initial"}
    assert v["epsilon"] == 1e-8
    assert len(v["lo"]) == len(v["hi"]) == doc["states"] == len(doc["rank"])
    lo, hi = np.array(v["lo"]), np.array(v["hi"])
    assert np.all(lo <= hi) and np.all(hi - lo <= 1e-8)
    win = np.zeros(doc["states"], dtype=bool)
    win[doc["win"]] = True
    assert np.all(lo[win] == 1.0) and np.all(lo[~win] < 1.0)
    game = ss.from_storm(DATA / "mdp.nm", constants="N=4", property=prop)
    init = [int(q) for q in game.initial]
    assert v["initial"] == [min(lo[init]), min(hi[init])]
    assert abs(v["initial"][0] - 0.75) <= 1e-8  # jump at 0 (pit ½), else at 1... see mdp.nm


def test_solve_value_table_and_exit_code(cli):
    r = cli("solve", str(DATA / "mdp.nm"), "--constants", "N=4", "--property",
            'Pmax=? [F "pit"]', "--value")  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "value at the initial states" in r.stdout and "[0.75" in r.stdout


def test_thresholds_answered_with_the_value(cli):
    cases = [
        ('P>=0.5 [F "pit"]', False),  # Storm: for all schedulers, so the least (0)
        ('P<0.8 [F "pit"]', True),  # the greatest is 0.75
        ('P<0.7 [F "pit"]', False),
        ('Pmax>0.7 [F "pit"]', True),
        ('Pmin<=0 [F "pit"]', True),
    ]
    for prop, holds in cases:
        r = cli("solve", str(DATA / "mdp.nm"), "--constants", "N=4", "--property", prop, "--json")
        assert r.returncode == 0, (prop, r.stderr)
        doc = json.loads(r.stdout)
        assert doc["threshold"]["holds"] is holds, (prop, doc["threshold"])
        assert doc["threshold"]["value"] == doc["value"]["initial"]


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["--value", "--epsilon", "0"], "--epsilon"),
        (["--value", "--epsilon", "1"], "--epsilon"),
        (["--value", "--epsilon", "nan"], "--epsilon"),
        (["--epsilon", "0.01"], "--epsilon: only with --value"),
    ],
)
def test_solve_value_bad_input(cli, args, fragment):
    r = cli("solve", str(DATA / "mdp.nm"), "--constants", "N=4", "--property",
            'Pmax=? [F "pit"]', *args)  # fmt: skip
    assert r.returncode == 2
    assert fragment in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_bad_thresholds_refused():
    for prop, fragment in [
        ('P=0.5 [F "pit"]', "not ="),
        ('P>=1.5 [F "pit"]', "in [0, 1]"),
        ('Rmax=? [F "pit"]', "not supported"),
    ]:
        with pytest.raises(ss.SpecError, match=fragment.replace("[", r"\[")):
            ss.from_storm(DATA / "mdp.nm", constants="N=4", property=prop)


def test_pomdp_value_is_labelled_an_upper_bound(cli):
    r = cli("solve", str(DATA / "pomdp.nm"), "--constants", "PEEK=0", "--property",
            'Pmax=? [F "won"]', "--value", "--json")  # fmt: skip
    if r.returncode == 2 and "won" in r.stderr:
        pytest.skip("label differs")  # pragma: no cover
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert "upper bound" in doc["value_reading"]


def test_values_refuse_a_game_over_the_memory_budget():
    game = ss.from_storm(DATA / "mdp.nm", constants="N=4", property='Pmax=? [F "pit"]')
    with pytest.raises(ss.BudgetError, match="max_memory"):
        ss.values(game, max_memory=100)
