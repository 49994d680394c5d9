"""The command line on the field's model files: PRISM through stormpy, Cassandra .pomdp, the
model options, and the closed loop exported for Storm and checked by it."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import sensynth as ss
from sensynth.cli import main
from test_pomdp_file import TIGER

pytest.importorskip("stormpy")

DATA = Path(__file__).parent / "data" / "storm"
MDP = str(DATA / "mdp.nm")
POMDP = str(DATA / "pomdp.nm")
REACH = 'Pmax=? [ !"pit" U "goal" ]'
WON = 'Pmax=? [ F "won" ]'


def run_json(capsys, *argv: str) -> tuple[int, dict]:
    rc = main([*argv, "--json"])
    out = capsys.readouterr().out
    return rc, json.loads(out) if out.strip() else {}


def test_solve_a_prism_mdp_with_constants(capsys):
    rc, doc = run_json(capsys, "solve", MDP, "--constants", "N=4", "--property", REACH)
    assert rc == 0 and doc["initial_winning"] is True
    assert doc["semantics"] == "almost-sure"
    game = ss.from_storm(MDP, constants="N=4", property=REACH)
    assert doc["states"] == game.num_states
    assert doc["win"] == [int(q) for q in ss.solve(game).win.nonzero()[0]]


def test_exact_on_a_pomdp_reports_both_verdicts(capsys):
    rc, doc = run_json(capsys, "exact", POMDP, "--constants", "PEEK=1", "--property", WON)
    assert rc == 0
    assert doc["almost_sure"] is True and doc["sure"] is False
    assert doc["complete"] is True and doc["nature"] == "random"
    assert {"time_s", "knowledge_sets"} <= set(doc)


def test_verify_and_sensors_on_a_pomdp_with_a_label_sensor(capsys):
    args = [POMDP, "--constants", "PEEK=1", "--property", WON, "--sensor", "prize1"]
    rc, doc = run_json(capsys, "verify", *args)
    assert rc == 0 and doc["almost_sure"] is True and doc["semantics"] == "almost-sure"
    rc, doc = run_json(capsys, "sensors", *args, "--seeds", "1", "--steps", "50")
    assert rc == 0 and doc["semantics"] == "almost-sure"


@pytest.mark.parametrize("mode", ["paper", "rank", "greedy", "exact"])
def test_export_closed_loop_is_checked_by_storm(tmp_path, capsys, mode):
    out = tmp_path / "loop.drn"
    rc, doc = run_json(
        capsys,
        "export",
        POMDP,
        "--constants",
        "PEEK=1",
        "--property",
        WON,
        "--sensor",
        "prize1",
        "--closed-loop",
        str(out),
        "--mode",
        mode,
    )
    assert rc == 0 and out.exists()
    assert doc["closed_loop"]["model_type"] in ("DTMC", "MDP")
    # Storm's own verdict on the file: 1 exactly where verify says almost sure.
    assert ss.storm_check(out) is True


def test_export_writes_the_controller_and_the_closed_loop_together(tmp_path, capsys):
    c, d = tmp_path / "c.json", tmp_path / "c.drn"
    rc, doc = run_json(
        capsys,
        "export",
        MDP,
        "--constants",
        "N=3",
        "--property",
        REACH,
        "--controller",
        str(c),
        "--closed-loop",
        str(d),
    )
    assert rc == 0 and set(doc["files"]) == {str(c), str(d)}
    assert json.loads(c.read_text())["semantics"] == "almost-sure"


def test_a_cassandra_file_on_the_command_line(tmp_path, capsys):
    path = tmp_path / "tiger.pomdp"
    path.write_text(TIGER + "target-observations: tiger-left\n")
    rc, doc = run_json(capsys, "exact", str(path), "--objective", "almost-sure")
    assert rc == 0 and doc["almost_sure"] is True


BAD = [
    (["solve", "GAME", "--constants", "N=3"], "--constants: only for .nm, .pm"),
    (["verify", "GAME", "--sensor", "a"], "--sensor: only for .nm, .pm"),
    (["solve", MDP, "--property", REACH], "constant"),
    (["solve", MDP, "--constants", "N=3", "--property", 'Pmax=? [ F "nowhere" ]'], "nowhere"),
    (["export", MDP, "--constants", "N=3"], "--controller OUT.json, --closed-loop OUT.drn"),
    (
        ["export", MDP, "--constants", "N=3", "--controller", "X", "--mode", "exact"],
        "exact exports only the closed loop",
    ),
]


@pytest.mark.parametrize("argv,fragment", BAD, ids=[b[1][:30] for b in BAD])
def test_bad_model_input_is_one_line_and_exit_2(tmp_path, capsys, argv, fragment):
    game = Path(__file__).parent.parent / "examples" / "data" / "game.json"
    argv = [str(game) if a == "GAME" else str(tmp_path / "c.json") if a == "X" else a for a in argv]
    rc = main(argv)
    err = capsys.readouterr().err.strip()
    assert rc == 2, err
    assert fragment in err and len(err.splitlines()) == 1
    assert not (tmp_path / "c.json").exists()
