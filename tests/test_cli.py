import json
from pathlib import Path

import pytest
from PIL import Image

from sensynth.cli import main

DATA = Path(__file__).parent / "data"
KEYS = [
    "states",
    "edges",
    "build_s",
    "solve_s",
    "steps",
    "f_visits",
    "sensing_actions",
    "physical_actions",
    "max_belief",
    "mean_belief",
    "mean_decision_us",
    "p99_decision_us",
    "dead_ends",
]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_solve_json(capsys):
    code, out, _ = run(capsys, "solve", str(DATA / "tiny_game.json"), "--json")
    assert code == 0
    doc = json.loads(out)
    assert doc["states"] == 4 and doc["edges"] == 5
    assert doc["initial_winning"] is True
    assert doc["win"] == [0, 1]
    assert doc["rank"] == [1, 0, -1, -1]
    assert doc["strategy"] == ["N", None, None, None]
    assert doc["build_s"] >= 0 and doc["solve_s"] >= 0


def test_solve_table_and_pgsolver(capsys, tmp_path):
    out_pg = tmp_path / "g.pg"
    code, out, _ = run(capsys, "solve", str(DATA / "tiny_arena.json"), "--pgsolver", str(out_pg))
    assert code == 0 and "initial states winning" in out
    assert out_pg.read_text().startswith("parity")


def test_errors_exit_2_with_one_line(capsys, tmp_path):
    code, out, err = run(capsys, "solve", str(tmp_path / "missing.json"))
    assert code == 2 and "missing.json" in err and err.count("\n") == 1
    bad = tmp_path / "bad.json"
    bad.write_text(
        '{"format": "sensynth-game", "version": 1, "kind": "game", "states": [{"owner": 1}], '
        '"initial": [0], "transitions": [[0, "a", 5]]}'
    )
    code, out, err = run(capsys, "solve", str(bad))
    assert code == 2 and "bad.json" in err and "state 5 does not exist" in err


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_wumpus_small_grid_json(capsys, seed):
    code, out, _ = run(
        capsys, "wumpus", "--size", "7", "--steps", "600", "--seed", str(seed), "--json"
    )
    assert code == 0
    doc = json.loads(out)
    for k in KEYS:
        assert k in doc
    assert doc["steps"] == 600
    assert doc["crashes"] == 0
    assert doc["f_visits"] >= 3
    assert doc["dead_ends"] == 0
    assert doc["sensing_actions"] + doc["physical_actions"] + doc["environment_moves"] == 600
    assert 1 <= doc["max_belief"] <= doc["states"]


def test_wumpus_modes_and_adversary(capsys):
    for mode in ("rank", "greedy"):
        code, out, _ = run(
            capsys, "wumpus", "--steps", "300", "--mode", mode, "--env", "adversarial", "--json"
        )
        assert code == 0
        doc = json.loads(out)
        assert doc["crashes"] == 0 and doc["mode"] == mode


def test_plot_and_gif(capsys, tmp_path):
    png, gif = tmp_path / "b.png", tmp_path / "b.gif"
    code, out, _ = run(
        capsys,
        "wumpus",
        "--steps",
        "120",
        "--plot",
        str(png),
        "--gif",
        str(gif),
        "--gif-steps",
        "5",
    )
    assert code == 0
    with Image.open(png) as im:
        assert im.size[0] > 100
    with Image.open(gif) as im:
        assert im.n_frames == 5


def test_run_scenario_with_too_few_sensors_reports_dead_ends(capsys, tmp_path):
    sc = tmp_path / "few.toml"
    sc.write_text(
        "[grid]\nwidth = 7\nheight = 7\n[robot]\nstart = [0, 0]\n"
        "[regions]\nr1 = [[0, 6], [1, 6]]\nr2 = [[3, 3], [3, 4]]\nr3 = [[6, 0], [5, 0]]\n"
        "[[wumpus]]\nregion = { rect = [1, 1, 5, 5], border = true }\n"
        "[sensors]\ncells = [[0, 0]]\n[run]\nsteps = 300\n"
    )
    code, out, _ = run(capsys, "run", str(sc))
    assert code == 0
    assert "dead ends" in out
    code, out, _ = run(capsys, "run", str(sc), "--json")
    assert json.loads(out)["dead_ends"] > 0


def test_run_bad_scenario_exit_2(capsys, tmp_path):
    sc = tmp_path / "bad.toml"
    sc.write_text("[grid]\nwidth = 3\n")
    code, _, err = run(capsys, "run", str(sc))
    assert code == 2 and "bad.toml" in err


def test_verify_cli_json(capsys):
    scen = (
        Path(__file__).parent.parent
        / "python"
        / "sensynth"
        / "gridworld"
        / "scenarios"
        / "wumpus7.toml"
    )
    code, out, _ = run(capsys, "verify", str(scen), "--json")
    assert code == 0
    doc = json.loads(out)
    for k in ("configurations", "dead_end_free", "almost_sure", "complete", "counterexample"):
        assert k in doc
    assert doc["dead_end_free"] and doc["almost_sure"] and doc["complete"]


def lookalike_file(tmp_path, sensors=()):
    """Two look-alike system states; only 'a' is safe at the first, only 'b' at the second."""
    g = {
        "format": "sensynth-game",
        "version": 1,
        "kind": "game",
        "states": [
            {"owner": 1, "obs": 0},
            {"owner": 1, "obs": 0},
            {"owner": 2, "obs": 1, "accepting": True},
            {"owner": 2, "obs": 2},
        ],
        "initial": [0, 1],
        "transitions": [
            [0, "a", 2],
            [0, "b", 3],
            [1, "a", 3],
            [1, "b", 2],
            [2, "x", 2],
            [3, "x", 3],
        ],
        "sensors": list(sensors),
    }
    p = tmp_path / "g.json"
    p.write_text(json.dumps(g))
    return p


def test_verify_cli_counterexample_on_a_game_file(capsys, tmp_path):
    # No sensor: a dead end at the start.
    p = lookalike_file(tmp_path)
    code, out, _ = run(capsys, "verify", str(p), "--json")
    doc = json.loads(out)
    assert code == 0 and doc["dead_end_free"] is False and doc["counterexample"] is not None
    code, out, _ = run(capsys, "verify", str(p))
    assert "shortest path to a dead end" in out


def test_sensors_cli_json(capsys, tmp_path):
    sensors = [
        {"name": "useless", "true": []},
        {"name": "which", "true": [0]},
        {"name": "which2", "true": [1]},
    ]
    p = lookalike_file(tmp_path, sensors)
    code, out, _ = run(capsys, "sensors", str(p), "--json", "--steps", "50", "--seeds", "2")
    doc = json.loads(out)
    assert code == 0 and doc["full_set_ok"] and doc["num_chosen"] == 1
    assert doc["simulation"]["chosen"]["dead_ends"] == 0
