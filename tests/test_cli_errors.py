"""The command line's bad-input corpus: every case exits 2 (3 for an unwinnable model) with one
short line on stderr that names the option or file and what is wrong, no traceback, and no
file left behind."""

import os
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from sensynth.cli import main
from sensynth.output import OutputError, atomic_write, write_text

ROOT = Path(__file__).parent.parent
DATA = Path(__file__).parent / "data"
GAME = str(DATA / "tiny_game.json")
SCENARIO = str(ROOT / "python" / "sensynth" / "gridworld" / "scenarios" / "wumpus7.toml")

LOSING = (ROOT / "python" / "sensynth" / "gridworld" / "scenarios" / "wumpus7.toml").read_text()
# The robot starts on the Wumpus's ring: the Wumpus may start on the robot's cell.
LOSING = LOSING.replace("start = [0, 0]", "start = [1, 1]")


@pytest.fixture
def files(tmp_path):
    """A directory with the bad inputs the cases refer to as {tmp}/NAME."""
    (tmp_path / "adir").mkdir()
    (tmp_path / "adir.png").mkdir()
    (tmp_path / "adir.gif").mkdir()
    blob = bytes(range(256))[::-1] * 8  # starts with 0xff: never UTF-8
    (tmp_path / "bin.json").write_bytes(blob)
    (tmp_path / "bin.toml").write_bytes(blob)
    (tmp_path / "empty.json").write_text("")
    (tmp_path / "empty.toml").write_text("")
    (tmp_path / "broken.toml").write_text("[grid\nwidth = 7\n")
    (tmp_path / "badmode.toml").write_text(LOSING.replace('mode = "paper"', 'mode = "fast"'))
    (tmp_path / "nosteps.toml").write_text(
        LOSING.replace("start = [1, 1]", "start = [0, 0]").replace("steps = 1000", "steps = 0")
    )
    (tmp_path / "lose.toml").write_text(LOSING)
    return tmp_path


def listing(d: Path) -> list[str]:
    return sorted(str(p.relative_to(d)) for p in d.rglob("*"))


def run(capsys, argv):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


# (id, argv with {tmp}, fragments stderr must hold)
CASES = [
    # Integer options: type and range.
    ("seed-negative", ["wumpus", "--seed", "-1"], ["--seed", "at least 0", "-1"]),
    ("seed-word", ["wumpus", "--seed", "abc"], ["--seed", "integer", "abc"]),
    ("seed-huge", ["wumpus", "--seed", "9" * 30], ["--seed", "at most"]),
    ("steps-negative", ["wumpus", "--steps", "-1"], ["--steps", "at least 1"]),
    ("steps-zero", ["wumpus", "--steps", "0"], ["--steps", "at least 1"]),
    ("steps-float", ["wumpus", "--steps", "1.5"], ["--steps", "integer"]),
    ("run-steps-negative", ["run", SCENARIO, "--steps", "-1"], ["--steps", "at least 1"]),
    ("max-states-negative", ["wumpus", "--max-states", "-1"], ["--max-states", "at least 1"]),
    ("max-states-zero", ["solve", GAME, "--max-states", "0"], ["--max-states", "at least 1"]),
    (
        "max-configurations-negative",
        ["verify", SCENARIO, "--max-configurations", "-1"],
        ["--max-configurations", "at least 1"],
    ),
    (
        "max-configurations-zero",
        ["sensors", GAME, "--max-configurations", "0"],
        ["--max-configurations", "at least 1"],
    ),
    ("sensors-steps-negative", ["sensors", GAME, "--steps", "-10"], ["--steps", "at least 1"]),
    ("sensors-steps-zero", ["sensors", GAME, "--steps", "0"], ["--steps", "at least 1"]),
    ("sensors-seeds-zero", ["sensors", GAME, "--seeds", "0"], ["--seeds", "at least 1"]),
    ("gif-steps-zero", ["wumpus", "--gif-steps", "0"], ["--gif-steps", "at least 1"]),
    # Noisy sensors: rates and risk in [0, 1), delay and reading budget integers in range.
    ("risk-one", ["wumpus", "--risk", "1"], ["--risk", "in [0, 1)", "'1'"]),
    ("risk-negative", ["wumpus", "--risk", "-0.1"], ["--risk", "in [0, 1)"]),
    ("risk-word", ["run", SCENARIO, "--risk", "low"], ["--risk", "number", "low"]),
    ("risk-nan", ["wumpus", "--risk", "nan"], ["--risk", "in [0, 1)"]),
    ("fp-one", ["wumpus", "--false-positive", "1.0"], ["--false-positive", "in [0, 1)"]),
    ("fn-word", ["run", SCENARIO, "--false-negative", "x"], ["--false-negative", "number"]),
    (
        "rates-sum",
        ["wumpus", "--false-positive", "0.6", "--false-negative", "0.5"],
        ["below 1"],
    ),
    ("delay-negative", ["wumpus", "--delay", "-1"], ["--delay", "at least 0"]),
    ("delay-huge", ["wumpus", "--delay", "65"], ["--delay", "at most 64"]),
    ("delay-float", ["run", SCENARIO, "--delay", "1.5"], ["--delay", "integer"]),
    (
        "reading-budget-zero",
        ["wumpus", "--reading-budget", "0"],
        ["--reading-budget", "at least 1"],
    ),
    ("size-zero", ["wumpus", "--size", "0"], ["--size", "at least 5"]),
    ("size-negative", ["wumpus", "--size", "-3"], ["--size", "at least 5"]),
    ("size-too-small", ["wumpus", "--size", "4"], ["--size", "at least 5"]),
    ("size-exponent", ["wumpus", "--size", "1e3"], ["--size", "integer", "1e3"]),
    ("size-too-large", ["wumpus", "--size", "100000"], ["--size", "at most 256"]),
    # Memory budget: a positive finite number of GiB.
    ("max-memory-nan", ["wumpus", "--max-memory", "nan"], ["--max-memory", "positive"]),
    ("max-memory-inf", ["wumpus", "--max-memory", "inf"], ["--max-memory", "positive"]),
    ("max-memory-negative", ["wumpus", "--max-memory", "-1"], ["--max-memory", "positive"]),
    ("max-memory-zero", ["verify", SCENARIO, "--max-memory", "0"], ["--max-memory", "positive"]),
    ("max-memory-word", ["solve", GAME, "--max-memory", "lots"], ["--max-memory", "lots"]),
    # Choices.
    ("mode-unknown", ["wumpus", "--mode", "fast"], ["--mode", "invalid choice", "fast"]),
    ("env-unknown", ["run", SCENARIO, "--env", "nice"], ["--env", "invalid choice", "nice"]),
    ("verify-mode-unknown", ["verify", SCENARIO, "--mode", "x"], ["--mode", "invalid choice"]),
    # Output paths.
    ("plot-unknown-format", ["wumpus", "--plot", "{tmp}/out.xyz"], ["--plot", "out.xyz", ".xyz"]),
    ("plot-no-extension", ["wumpus", "--plot", "{tmp}/out"], ["--plot", "no file extension"]),
    ("plot-directory", ["wumpus", "--plot", "{tmp}/adir.png"], ["--plot", "adir.png", "directory"]),
    (
        "plot-missing-directory",
        ["wumpus", "--plot", "{tmp}/nodir/p.png"],
        ["--plot", "nodir", "does not exist"],
    ),
    ("gif-not-gif", ["wumpus", "--gif", "{tmp}/anim.png"], ["--gif", "anim.png", ".gif"]),
    ("gif-directory", ["wumpus", "--gif", "{tmp}/adir.gif"], ["--gif", "adir.gif", "directory"]),
    (
        "gif-missing-directory",
        ["run", SCENARIO, "--gif", "{tmp}/nodir/a.gif"],
        ["--gif", "nodir", "does not exist"],
    ),
    (
        "gif-parent-is-a-file",
        ["wumpus", "--gif", "{tmp}/empty.json/a.gif"],
        ["--gif", "empty.json", "not a directory"],
    ),
    ("pgsolver-directory", ["solve", GAME, "--pgsolver", "{tmp}/adir"], ["--pgsolver", "adir"]),
    (
        "pgsolver-missing-directory",
        ["solve", GAME, "--pgsolver", "{tmp}/nodir/g.pg"],
        ["--pgsolver", "does not exist"],
    ),
    (
        "plot-empty-run",
        ["run", "{tmp}/nosteps.toml", "--plot", "{tmp}/p.png"],
        ["--plot", "0 steps"],
    ),
    # Input files.
    ("solve-missing", ["solve", "{tmp}/missing.json"], ["missing.json", "no such file"]),
    ("run-missing", ["run", "{tmp}/missing.toml"], ["missing.toml", "no such file"]),
    ("verify-missing", ["verify", "{tmp}/missing.toml"], ["missing.toml", "no such file"]),
    ("sensors-missing", ["sensors", "{tmp}/missing.json"], ["missing.json", "no such file"]),
    ("solve-directory", ["solve", "{tmp}/adir"], ["adir", "directory"]),
    ("run-directory", ["run", "{tmp}/adir"], ["adir", "directory"]),
    ("verify-directory", ["verify", "{tmp}/adir"], ["adir", "directory"]),
    ("solve-binary", ["solve", "{tmp}/bin.json"], ["bin.json", "not a text file"]),
    ("verify-binary", ["verify", "{tmp}/bin.json"], ["bin.json", "not a text file"]),
    ("run-binary", ["run", "{tmp}/bin.toml"], ["bin.toml", "not UTF-8"]),
    ("sensors-binary", ["sensors", "{tmp}/bin.toml"], ["bin.toml", "not UTF-8"]),
    ("solve-empty", ["solve", "{tmp}/empty.json"], ["empty.json"]),
    ("run-empty", ["run", "{tmp}/empty.toml"], ["empty.toml", "grid"]),
    ("run-broken-toml", ["run", "{tmp}/broken.toml"], ["broken.toml", "line"]),
    ("run-bad-mode", ["run", "{tmp}/badmode.toml"], ["badmode.toml", "run.mode", "fast"]),
    ("run-empty-name", ["run", ""], ["empty file name"]),
    # Budgets exceeded: the option that sets the budget is named.
    ("state-budget", ["wumpus", "--max-states", "10"], ["budget of 10", "--max-states"]),
    ("memory-budget", ["wumpus", "--max-memory", "0.000001"], ["memory budget", "--max-memory"]),
    # Commands and flags.
    ("unknown-command", ["frob"], ["invalid choice", "frob"]),
    ("no-command", [], ["required", "COMMAND"]),
    ("typo-flag", ["wumpus", "--sed", "3"], ["--sed", "did you mean --seed?"]),
    ("two-typos", ["wumpus", "--stps", "3", "--gif-step", "4"], ["--steps for --stps"]),
    ("abbreviation", ["wumpus", "--st", "3"], ["unrecognized", "--st"]),
    ("missing-value", ["wumpus", "--plot"], ["--plot", "expected one argument"]),
    ("missing-file", ["solve"], ["required", "GAME.json"]),
    ("missing-model", ["verify"], ["required", "MODEL"]),
    ("flag-of-other-command", ["solve", GAME, "--gif", "a.gif"], ["unrecognized", "--gif"]),
    ("json-with-value", ["wumpus", "--json=yes"], ["--json", "ignored explicit argument"]),
]


@pytest.mark.parametrize("argv, fragments", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input_one_line_exit_2(capsys, files, argv, fragments):
    argv = [a.replace("{tmp}", str(files)) for a in argv]
    before = listing(files)
    code, out, err = run(capsys, argv)
    assert code == 2, err
    assert out == ""
    assert err.count("\n") == 1 and err.endswith("\n"), err
    # Short: at most two mentions of the (long) temporary directory and a sentence.
    assert len(err) < 160 + 2 * len(str(files)), err
    assert "Traceback" not in err
    assert err.startswith("sensynth")
    for f in fragments:
        assert f in err, (f, err)
    assert listing(files) == before


def test_corpus_is_large_enough():
    assert len(CASES) >= 40
    assert len({c[0] for c in CASES}) == len(CASES)


def test_parse_errors_hint_help(capsys):
    _, _, err = run(capsys, ["wumpus", "--seed", "-1"])
    assert "sensynth wumpus --help" in err
    assert "usage:" not in err


def test_steps_error_is_blamed_on_the_option_not_the_scenario(capsys):
    _, _, err = run(capsys, ["wumpus", "--steps", "-1"])
    assert "--steps" in err and "run.steps" not in err and "wumpus7.toml" not in err


@pytest.mark.parametrize("json_flag", [[], ["--json"]])
@pytest.mark.parametrize("command", ["run", "verify", "sensors"])
def test_unwinnable_model_exit_3_without_an_error(capsys, files, command, json_flag):
    code, out, err = run(capsys, [command, str(files / "lose.toml"), *json_flag])
    assert code == 3
    assert err == ""
    assert "Traceback" not in out and "Win1" not in out
    if json_flag:
        assert '"initial_winning": false' in out
        assert '"losing_initial": [{"robot": [1, 1], "wumpus": [[1, 1]]}]' in out
    else:
        assert "robot (1, 1), Wumpus (1, 1)" in out


def test_unwinnable_writes_no_plot_or_gif(capsys, files):
    before = listing(files)
    code, out, _ = run(
        capsys,
        [
            "run",
            str(files / "lose.toml"),
            "--plot",
            str(files / "p.png"),
            "--gif",
            str(files / "a.gif"),
        ],
    )
    assert code == 3 and "not simulated" in out
    assert listing(files) == before


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["verify", "{tmp}/bin.json"], "not a text file"),
        (["wumpus", "--seed", "-1"], "--seed"),
        (["frob"], "invalid choice"),
        (["wumpus", "--plot", "{tmp}/adir.png"], "directory"),
    ],
)
def test_no_traceback_reaches_the_terminal(files, argv, fragment):
    argv = [a.replace("{tmp}", str(files)) for a in argv]
    env = dict(os.environ)  # the interpreter running the tests has sensynth installed
    p = subprocess.run(
        [sys.executable, "-m", "sensynth.cli", *argv],
        capture_output=True,
        text=True,
        env=env,
        timeout=60,
    )
    assert p.returncode == 2
    assert "Traceback" not in p.stderr
    assert p.stderr.count("\n") == 1 and fragment in p.stderr
    assert p.stdout == ""


def test_unwinnable_in_a_subprocess(files):
    env = dict(os.environ)  # the interpreter running the tests has sensynth installed
    p = subprocess.run(
        [sys.executable, "-m", "sensynth.cli", "run", str(files / "lose.toml")],
        capture_output=True,
        text=True,
        env=env,
        timeout=60,
    )
    assert p.returncode == 3 and p.stderr == ""
    assert "initial belief winning" in p.stdout and "robot (1, 1)" in p.stdout


# --- sensynth.output -----------------------------------------------------------------------


def test_atomic_write_replaces_and_keeps_permissions(tmp_path):
    target = tmp_path / "a.txt"
    target.write_text("old")
    write_text(target, "new")
    assert target.read_text() == "new"
    assert listing(tmp_path) == ["a.txt"]
    mode = stat.S_IMODE(target.stat().st_mode)
    assert mode & 0o044, oct(mode)  # not mkstemp's private 0600


@pytest.mark.parametrize("exc", [RuntimeError("boom"), KeyboardInterrupt()])
def test_atomic_write_failure_leaves_nothing(tmp_path, exc):
    target = tmp_path / "a.bin"
    target.write_bytes(b"old")

    def write(f):
        f.write(b"partial")
        raise exc

    with pytest.raises(type(exc)):
        atomic_write(target, write, binary=True)
    assert target.read_bytes() == b"old"
    assert listing(tmp_path) == ["a.bin"]


def test_atomic_write_refuses_directories_and_missing_directories(tmp_path):
    (tmp_path / "d").mkdir()
    with pytest.raises(OutputError, match="is a directory"):
        write_text(tmp_path / "d", "x")
    with pytest.raises(OutputError, match="does not exist"):
        write_text(tmp_path / "no" / "x.txt", "x")
    assert listing(tmp_path) == ["d"]


def test_atomic_write_writes_special_files_directly(tmp_path):
    write_text("/dev/null", "ignored")  # no temporary file in /dev, no rename over the device
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    reader = subprocess.Popen(["cat", str(fifo)], stdout=subprocess.PIPE)
    write_text(fifo, "through the pipe")
    assert reader.communicate(timeout=10)[0] == b"through the pipe"
    assert stat.S_ISFIFO(fifo.stat().st_mode)
    assert listing(tmp_path) == ["pipe"]


# Known bugs of the scenario reader (gridworld/scenario.py, not the CLI): values of the wrong
# type reach int() or the core unchecked.
def test_scenario_width_not_an_integer(capsys, tmp_path):
    sc = tmp_path / "w.toml"
    sc.write_text(LOSING.replace("width = 7", 'width = "seven"'))
    code, _, err = run(capsys, ["run", str(sc)])
    assert code == 2 and "grid.width" in err


def test_scenario_negative_seed(capsys, tmp_path):
    sc = tmp_path / "s.toml"
    sc.write_text(
        LOSING.replace("start = [1, 1]", "start = [0, 0]").replace("seed = 0", "seed = -4")
    )
    code, _, err = run(capsys, ["run", str(sc), "--steps", "5"])
    assert code == 2 and "run.seed" in err


def test_scenario_fractional_steps(capsys, tmp_path):
    sc = tmp_path / "s.toml"
    sc.write_text(
        LOSING.replace("start = [1, 1]", "start = [0, 0]").replace("steps = 1000", "steps = 1.5")
    )
    code, _, err = run(capsys, ["run", str(sc)])
    assert code == 2 and "run.steps" in err
