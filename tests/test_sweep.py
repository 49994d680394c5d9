"""Sweeps: the same rows whatever the backend and workers, failed points, resume, file errors."""

import csv
import importlib.util

import pytest

import sensynth
from sensynth.cli import main
from sensynth.errors import FormatError
from sensynth.sweep import (
    TIMING_COLUMNS,
    csv_text,
    load_sweep,
    point_seed,
    run_sweep,
    without_timing,
)

SMALL = """\
default = { size = 5 }
job = "run"
[axes]
seed = [0, 1]
mode = ["paper", "greedy"]
"run.steps" = [50]
"""


def write(tmp_path, text, name="sweep.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def table(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def untimed_csv(sweep, rows):
    return csv_text(sweep, without_timing(rows))


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    sweep = load_sweep(write(tmp_path_factory.mktemp("small"), SMALL))
    return sweep, run_sweep(sweep, workers=1)


def test_small_sweep_rows(small):
    sweep, rows = small
    assert sweep.num_points == 4
    assert [r["point"] for r in rows] == [0, 1, 2, 3]
    assert [(r["seed"], r["mode"]) for r in rows] == [
        (0, "paper"),
        (0, "greedy"),
        (1, "paper"),
        (1, "greedy"),
    ]
    for r in rows:
        assert r["status"] == "ok" and r["error"] == ""
        assert r["version"] == sensynth.__version__
        assert r["steps"] == 50 and r["initial_winning"] is True
        assert r["semantics"] == "sure" and r["wumpus_moves"] == "adversarial"
        assert set(TIMING_COLUMNS) <= set(r)
    # Points that share the game share its build and solve figures.
    assert len({(r["states"], r["build_s"], r["solve_s"]) for r in rows}) == 1


def test_two_workers_same_rows_as_one(small):
    sweep, rows = small
    again = run_sweep(sweep, workers=2)
    assert untimed_csv(sweep, again) == untimed_csv(sweep, rows)


def test_ray_same_rows_as_local(small):
    ray = pytest.importorskip("ray")
    sweep, rows = small
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        got = run_sweep(sweep, backend="ray", workers=2)
    finally:
        ray.shutdown()
    assert untimed_csv(sweep, got) == untimed_csv(sweep, rows)
    # Each distinct game was built and solved once and shipped through the object store: every
    # row of one game reports the one build's time, whichever worker ran it.
    by_game: dict[str, set[float]] = {}
    for p, r in zip(sweep.points(), got):
        by_game.setdefault(sweep.game_key(p), set()).add(r["build_s"])
    assert all(len(times) == 1 for times in by_game.values()), by_game


def test_seed_from_the_point_without_a_seed_axis(tmp_path):
    sweep = load_sweep(
        write(tmp_path, 'default = { size = 5 }\n[axes]\nmode = ["paper", "rank"]\nsteps = [20]\n')
    )
    rows = run_sweep(sweep, workers=1)
    for p, r in zip(sweep.points(), rows):
        assert r["seed"] == point_seed(p)
    assert rows[0]["seed"] != rows[1]["seed"]


def test_failing_point_is_recorded_not_fatal(tmp_path):
    sweep = load_sweep(
        write(
            tmp_path,
            'default = { size = 5 }\n[axes]\n"sensors.radius" = [1, -1]\n'
            'mode = ["paper", "bogus"]\nsteps = [20]\n',
        )
    )
    rows = run_sweep(sweep, workers=2)
    status = [(r["sensors.radius"], r["mode"], r["status"]) for r in rows]
    assert status == [
        (1, "paper", "ok"),
        (1, "bogus", "failed"),
        (-1, "paper", "failed"),
        (-1, "bogus", "failed"),
    ]
    assert "sensors.radius: must be >= 0, got -1" in rows[2]["error"]
    assert "sweep.toml" in rows[2]["error"]
    assert "bogus" in rows[1]["error"]
    assert all("\n" not in r["error"] for r in rows)


def test_cli_writes_csv_and_resumes(tmp_path, capsys):
    out = tmp_path / "out.csv"
    half = write(tmp_path, SMALL.replace("seed = [0, 1]", "seed = [0]"), "half.toml")
    full = write(tmp_path, SMALL, "full.toml")
    assert main(["sweep", str(half), "--workers", "1", "--out", str(out)]) == 0
    first = table(out)
    assert len(first) == 2
    capsys.readouterr()
    assert main(["sweep", str(full), "--workers", "2", "--out", str(out), "--resume"]) == 0
    said = capsys.readouterr().out
    assert "4 points (2 resumed, 0 failed)" in said
    resumed = table(out)
    assert [r["point"] for r in resumed] == ["0", "1", "2", "3"]
    # The resumed points keep their rows, timings included.
    assert resumed[:2] == first
    fresh = tmp_path / "fresh.csv"
    assert main(["sweep", str(full), "--workers", "1", "--out", str(fresh)]) == 0

    def untimed(rows):
        return [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows]

    assert untimed(table(fresh)) == untimed(resumed)


def test_resume_reruns_failed_points(tmp_path, capsys):
    out = tmp_path / "out.csv"
    sw = write(tmp_path, 'default = { size = 5 }\n[axes]\nsteps = [20]\nmode = ["paper", "x"]\n')
    assert main(["sweep", str(sw), "--workers", "1", "--out", str(out)]) == 0
    assert main(["sweep", str(sw), "--workers", "1", "--out", str(out), "--resume"]) == 0
    assert "2 points (1 resumed, 1 failed)" in capsys.readouterr().out


def test_csv_on_stdout_without_out(tmp_path, capsys):
    sw = write(
        tmp_path, 'default = { size = 5 }\njob = "verify"\n[axes]\nmode = ["paper", "rank"]\n'
    )
    assert main(["sweep", str(sw), "--workers", "1"]) == 0
    rows = list(csv.DictReader(capsys.readouterr().out.splitlines()))
    assert [(r["mode"], r["status"], r["almost_sure"]) for r in rows] == [
        ("paper", "ok", "true"),
        ("rank", "ok", "true"),
    ]


ERRORS = [
    (
        "unknown-key",
        'jobs = "run"\n[axes]\nseed = [0]\n',
        ":1: jobs: unknown key 'jobs' (did you mean 'job'?)",
    ),
    (
        "bad-axis",
        "[axes]\nsead = [0]\n",
        ":2: axes.sead: unknown axis 'sead' for job 'run' (did you mean 'seed'?)",
    ),
    (
        "non-list-axis",
        "[axes]\nseed = 3\n",
        ":2: axes.seed: an axis is an array of values, got 3 (an integer)",
    ),
    ("empty-axis", "[axes]\nseed = []\n", ":2: axes.seed: must not be empty"),
    (
        "bad-job",
        'job = "runn"\n',
        ':1: job: expected one of "run", "verify", "sensors", got "runn"',
    ),
    (
        "bad-dotted",
        '[axes]\n"sensors.radious" = [1]\n',
        "axes.\"sensors.radious\": bad scenario key: 'radious' is not a key of [sensors] (did you mean 'radius'?)",
    ),
    (
        "bad-default",
        "default = { sise = 5 }\n",
        ":1: default.sise: unknown key 'sise' in the default table (did you mean 'size'?)",
    ),
    (
        "two-moves-axes",
        '[axes]\nwumpus_moves = ["random"]\n"wumpus.moves" = ["random"]\n',
        ":2: axes.wumpus_moves: 'wumpus.moves' has two axes",
    ),
    (
        "both-bases",
        'scenario = "x.toml"\ndefault = {}\n',
        ":2: default: give either scenario or default, not both",
    ),
]


@pytest.mark.parametrize("text, fragment", [c[1:] for c in ERRORS], ids=[c[0] for c in ERRORS])
def test_sweep_file_errors_are_one_line(tmp_path, capsys, text, fragment):
    sw = write(tmp_path, text)
    with pytest.raises(FormatError) as e:
        load_sweep(sw)
    assert str(e.value).startswith(str(sw)) and fragment in str(e.value), str(e.value)
    assert main(["sweep", str(sw)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and fragment in err, err


def test_option_errors(tmp_path, capsys):
    sw = write(tmp_path, SMALL)
    assert main(["sweep", str(sw), "--address", "x:1"]) == 2
    assert "--address: only with --backend ray" in capsys.readouterr().err
    assert main(["sweep", str(sw), "--resume"]) == 2
    assert "--resume: needs --out" in capsys.readouterr().err
    assert main(["sweep", str(sw), "--out", str(tmp_path / "t.txt")]) == 2
    assert "*.csv or *.parquet" in capsys.readouterr().err
    if importlib.util.find_spec("pyarrow") is None:
        assert main(["sweep", str(sw), "--out", str(tmp_path / "t.parquet")]) == 2
        assert "pip install pyarrow" in capsys.readouterr().err


MOVES = """\
default = { size = 7, region = "square" }
job = "JOB"
[axes]
wumpus_moves = ["adversarial", "random", "randm"]
"""


def test_a_wumpus_moves_axis_and_the_semantics_column(tmp_path, capsys):
    sw = write(tmp_path, MOVES.replace("JOB", "run") + "steps = [300]\n")
    sweep = load_sweep(sw)
    assert [a.kind for a in sweep.axes] == ["scenario", "job"]
    assert sweep.axes[0].target == ("wumpus", "moves")
    rows = run_sweep(sweep, workers=1)
    adv, rnd, bad = rows
    # The filled 5×5 square is lost against an adversarial Wumpus, won almost surely against a
    # random one.
    assert (adv["status"], adv["semantics"], adv["initial_winning"]) == ("ok", "sure", False)
    assert (rnd["status"], rnd["semantics"], rnd["initial_winning"]) == ("ok", "almost-sure", True)
    assert rnd["f_visits"] > 0 and rnd["crashes"] == 0 and adv["f_visits"] is None
    assert bad["status"] == "failed" and "wumpus[0].moves" in bad["error"]
    assert "did you mean 'random'" in bad["error"] and "\n" not in bad["error"]
    # The CSV has the column.
    assert main(["sweep", str(sw), "--workers", "1"]) == 0
    table = list(csv.DictReader(capsys.readouterr().out.splitlines()))
    assert [r["semantics"] for r in table] == ["sure", "almost-sure", ""]
    assert [r["wumpus_moves"] for r in table] == ["adversarial", "random", "randm"]


def test_the_semantics_column_of_verify_and_sensors_jobs(tmp_path):
    for job in ("verify", "sensors"):
        text = MOVES.replace("JOB", job).replace(', "randm"', "")
        if job == "sensors":
            text += "steps = [50]\nseeds = [1]\n"
        rows = run_sweep(load_sweep(write(tmp_path, text, f"{job}.toml")), workers=1)
        assert [(r["status"], r["semantics"], r["initial_winning"]) for r in rows] == [
            ("ok", "sure", False),
            ("ok", "almost-sure", True),
        ], job
        if job == "verify":
            assert rows[1]["almost_sure"] is True and rows[1]["dead_end_free"] is True
