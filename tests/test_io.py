import json
from pathlib import Path

import numpy as np
import pytest

import sensynth as ss

DATA = Path(__file__).parent / "data"


def test_load_explicit_game():
    g = ss.load(DATA / "tiny_game.json")
    assert g.num_states == 4 and g.num_edges == 5
    assert g.state_name(2) == "trap"
    assert g.sys_actions == ["N", "S"] and g.env_actions == ["N", "x", "y"]
    assert g.sensor_names == ["is_good"]
    assert g.sensor_truth("is_good").tolist() == [False, True, False, False]
    assert g.sensor_enabled("is_good").tolist() == [True, True, False, False]
    sol = ss.solve(g)
    assert sol.win.tolist() == [True, True, False, False]
    assert sol.strategy_name(0) == "N"


def test_load_arena_builds_product():
    g = ss.load(DATA / "tiny_arena.json")
    sol = ss.solve(g)
    assert sol.initial_winning
    assert sol.allow(int(g.initial[0])) == ["go"]


def test_roundtrip(tmp_path):
    g = ss.load(DATA / "tiny_arena.json")
    path = tmp_path / "g.json"
    ss.save(g, path)
    h = ss.load(path)
    assert h.num_states == g.num_states and h.num_edges == g.num_edges
    assert np.array_equal(ss.solve(h).win, ss.solve(g).win)
    doc = json.loads(path.read_text())
    assert doc["kind"] == "game" and doc["format"] == "sensynth-game"


def _write(tmp_path, doc):
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(doc) if not isinstance(doc, str) else doc)
    return p


BASE = json.loads((DATA / "tiny_game.json").read_text())


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (
            lambda d: d.update(transitions=[[0, "N", 9]]),
            r"transitions\[0\]\[2\]: state 9 does not exist",
        ),
        (lambda d: d.update(initial=[]), "initial: expected a non-empty array of state ids"),
        (lambda d: d["states"][0].update(owner=4), r"states\[0\]\.owner"),
        (lambda d: d.update(format="other"), "format"),
        (lambda d: d.update(kind="pond"), "kind"),
        (lambda d: d.update(transitions=[[0, 1]]), r"transitions\[0\]"),
        (lambda d: d["sensors"][0].update(true=[42]), r"sensors\[0\]\.true\[0\]: state 42"),
    ],
)
def test_bad_files(tmp_path, change, match):
    doc = json.loads(json.dumps(BASE))
    change(doc)
    with pytest.raises(ss.FormatError, match=match) as e:
        ss.load(_write(tmp_path, doc))
    assert "bad.json" in str(e.value)


def test_malformed_json_reports_line(tmp_path):
    with pytest.raises(ss.FormatError, match=r"bad\.json:2: invalid JSON at line 2, column 15: "):
        ss.load(_write(tmp_path, '{"format": "sensynth-game",\n "version": 1,,}'))


def test_mixed_observation_in_file(tmp_path):
    doc = json.loads(json.dumps(BASE))
    doc["states"][1]["obs"] = 0
    with pytest.raises(
        ss.ModelError, match="observation 0 holds system state 0 and environment state 1"
    ):
        ss.load(_write(tmp_path, doc))


def test_arena_file_errors(tmp_path):
    doc = json.loads((DATA / "tiny_arena.json").read_text())
    doc["spec"] = "GF nowhere"
    with pytest.raises(ss.SpecError, match="unknown proposition 'nowhere'"):
        ss.load(_write(tmp_path, doc))
    doc["spec"] = "FG goal"
    with pytest.raises(ss.SpecError, match="no deterministic Büchi"):
        ss.load(_write(tmp_path, doc))
    del doc["spec"]
    with pytest.raises(ss.FormatError, match="needs 'spec'"):
        ss.load(_write(tmp_path, doc))
    doc["hoa"] = ss.translate("GF goal").hoa
    assert ss.solve(ss.load(_write(tmp_path, doc))).initial_winning


def test_duplicate_transition_in_a_file_is_a_model_error_naming_the_file(tmp_path):
    # One class per fault: the same duplicate is a ModelError from JSON, Python or Rust.
    doc = json.loads((DATA / "tiny_game.json").read_text())
    doc["transitions"] = [[0, "N", 1], [0, "N", 2]]
    path = tmp_path / "dup.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(ss.ModelError, match=r"dup\.json: .*two transitions for action 'N'"):
        ss.load(path)
