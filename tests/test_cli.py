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


def test_version(capsys):
    import sensynth

    code, out, err = run(capsys, "--version")
    assert code == 0 and out == f"sensynth {sensynth.__version__}\n" and err == ""


def test_noisy_options_reach_the_run(capsys):
    """--false-positive/--false-negative/--delay/--risk/--reading-budget make a noisy run
    whose figures (text and JSON) are the simulator's for the same game and options."""
    from sensynth.gridworld import Scenario
    from sensynth.sim import simulate

    argv = ["wumpus", "--steps", "400", "--seed", "3", "--false-positive", "0.02"]
    argv += ["--false-negative", "0.03", "--delay", "1", "--risk", "0.01"]
    argv += ["--reading-budget", "20"]
    code, out, _ = run(capsys, *argv, "--json")
    assert code == 0
    doc = json.loads(out)
    game, sol = Scenario.default(7).solve()
    noisy = game.with_sensor_errors(false_positive=0.02, false_negative=0.03, delay=1)
    s = simulate(noisy, sol, steps=400, seed=3, risk=0.01, reading_budget=20).summary()
    for k in ("crashes", "readings", "f_visits"):
        assert doc[k] == s[k], k
    assert doc["risk_bound"] == pytest.approx(s["risk_bound"], rel=1e-3)
    assert doc["risk_bound"] > 0 and doc["collisions"] <= doc["crashes"] + 1
    code, out, _ = run(capsys, *argv)
    assert code == 0
    for label in ("crashes", "risk bound", "readings", "visits to F"):
        assert label in out
    # Without noise the risk bound is 0 and the run is the exact planner's; --risk then has
    # nothing to bound, and is refused rather than ignored.
    code, out, _ = run(capsys, "wumpus", "--steps", "300", "--json")
    assert json.loads(out)["risk_bound"] == 0
    code, _, err = run(capsys, "wumpus", "--steps", "300", "--risk", "0.5", "--json")
    assert code == 2 and "--risk" in err


def test_help_names_defaults_and_minimums(capsys):
    code, out, _ = run(capsys, "wumpus", "--help")
    assert code == 0
    for fragment in ("--gif-steps", "default: 100", "--size", "at least 5", "--max-memory"):
        assert fragment in out
    for fragment in ("--risk", "--false-positive", "--false-negative", "--delay", "0 to 64"):
        assert fragment in out
    assert "--reading-budget" in out


def _floats(v):
    if isinstance(v, float):
        yield v
    elif isinstance(v, dict):
        for x in v.values():
            yield from _floats(x)
    elif isinstance(v, list):
        for x in v:
            yield from _floats(x)


def test_json_floats_rounded_to_4_significant_digits(capsys, tmp_path):
    code, out, _ = run(capsys, "wumpus", "--steps", "300", "--json")
    doc = json.loads(out)
    code2, out2, _ = run(
        capsys,
        "sensors",
        str(lookalike_file(tmp_path, [{"name": "w", "true": [0]}])),
        "--json",
        "--steps",
        "7",
        "--seeds",
        "3",
    )
    floats = list(_floats(doc)) + list(_floats(json.loads(out2)))
    assert floats
    for v in floats:
        assert float(f"{v:.4g}") == v, v
        assert not (v == 0 and str(v).startswith("-")), v
    assert "-0" not in out.replace("-0.", "")  # no negative zero


def test_max_belief_counts_the_initial_belief(capsys):
    # Robot in the corner, Wumpus anywhere on its 16-cell ring: the first belief has 16 states.
    code, out, _ = run(capsys, "wumpus", "--steps", "1", "--json")
    doc = json.loads(out)
    assert doc["max_belief"] >= 16 and doc["max_belief_cells"] == 16


def test_paper_column_only_for_the_papers_run(capsys):
    code, out, _ = run(capsys, "wumpus")
    assert code == 0 and "paper" in out.splitlines()[2]
    code, out, _ = run(capsys, "wumpus", "--steps", "200")
    assert "┃ paper" not in out and "apply only" in out
    code, out, _ = run(capsys, "wumpus", "--size", "8", "--steps", "100")
    assert "┃ paper" not in out


def test_piped_output_is_not_wrapped_mid_word(capsys, tmp_path):
    d = tmp_path / ("a-rather-long-directory-name-" * 3)
    d.mkdir()
    sc = d / "scenario-with-a-long-name.toml"
    sc.write_text(
        (
            Path(__file__).parent.parent / "python/sensynth/gridworld/scenarios/wumpus7.toml"
        ).read_text()
    )
    png = d / "belief-plot-with-a-long-name.png"
    code, out, err = run(capsys, "run", str(sc), "--steps", "50", "--plot", str(png))
    assert code == 0 and err == ""  # no progress display when stderr is not a terminal
    assert f"belief plot written to {png}\n" in out
    table = [line for line in out.splitlines() if line[:1] in "┏┃┡│└"]
    assert table and all(len(line) <= 100 for line in table)


@pytest.mark.parametrize("ext", ["svg", "pdf"])
def test_plot_formats(capsys, tmp_path, ext):
    out_file = tmp_path / f"b.{ext}"
    code, _, _ = run(capsys, "wumpus", "--steps", "30", "--plot", str(out_file))
    assert code == 0 and out_file.stat().st_size > 1000
    assert [p.name for p in tmp_path.iterdir()] == [out_file.name]


def test_plot_formats_are_written_by_matplotlib():
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.backend_bases import FigureCanvasBase

    from sensynth.plot import FORMATS

    assert set(FORMATS) <= set(FigureCanvasBase.get_supported_filetypes())


def test_gif_frames_and_titles(capsys, tmp_path):
    import re

    from sensynth.gridworld import Scenario, experiment
    from sensynth.gridworld.render import describe_step

    gif = tmp_path / "a.gif"
    code, out, err = run(capsys, "wumpus", "--steps", "40", "--gif", str(gif), "--gif-steps", "100")
    assert code == 0 and err == ""
    with Image.open(gif) as im:
        assert im.n_frames == 40  # at most the run's steps
        assert im.size[0] >= 500
    assert [p.name for p in tmp_path.iterdir()] == ["a.gif"]
    r = experiment.run(Scenario.default(7).with_options(steps=40))
    titles = [describe_step(r, i) for i in range(40)]
    pattern = re.compile(
        r"step \d+: (robot moved [a-z-]+|Wumpus moved [a-z]+|smelled at \(\d, \d\): "
        r"(no )?Wumpus near), \d+ cells? possible"
    )
    assert all(pattern.fullmatch(t) for t in titles), titles
    assert any("Wumpus moved" in t for t in titles) and any("smelled" in t for t in titles)


def test_pgsolver_written_atomically(capsys, tmp_path):
    out_pg = tmp_path / "g.pg"
    out_pg.write_text("old")
    code, out, _ = run(capsys, "solve", str(DATA / "tiny_game.json"), "--pgsolver", str(out_pg))
    assert code == 0 and out_pg.read_text().startswith("parity")
    assert [p.name for p in tmp_path.iterdir()] == ["g.pg"]
