"""Regression tests of the errors reported in issue #23: each names the value, the parameter,
the option or the file key the user wrote, the command line reports it as one line (exit 2),
and a failed command leaves no file behind."""

import os
import pickle
import shutil
import subprocess
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import sensynth as ss
from sensynth.cli import main
from sensynth.gridworld import Scenario
from sensynth.output import OutputError, check_target, together, write_text

ROOT = Path(__file__).parent.parent
DATA = Path(__file__).parent / "data"
GAME = str(DATA / "tiny_game.json")
WUMPUS7 = (ROOT / "python" / "sensynth" / "gridworld" / "scenarios" / "wumpus7.toml").read_text()


def run(capsys, argv):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def one_line_error(capsys, argv, *fragments):
    """Run the command: exit 2, nothing on stdout, one line on stderr holding ``fragments``."""
    code, out, err = run(capsys, argv)
    assert code == 2, err
    assert out == "" and err.count("\n") == 1 and "Traceback" not in err, err
    for f in fragments:
        assert f in err, (f, err)
    return err


def listing(d: Path) -> list[str]:
    return sorted(str(p.relative_to(d)) for p in d.rglob("*"))


def scenario_file(tmp_path: Path, text: str, name: str = "s.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


# --- 1. a task without a deterministic Büchi automaton names the file and task.ltl ----------------


def test_task_without_dba_names_file_and_key(tmp_path, capsys):
    text = WUMPUS7.replace('ltl = "GF(r1 & F(r2 & F r3)) & G !crash"', 'ltl = "FG r1"')
    path = scenario_file(tmp_path, text)
    line = text.splitlines().index('ltl = "FG r1"') + 1
    with pytest.raises(ss.SpecError, match=rf"^{path}:{line}: task\.ltl: 'FG r1' has no deter"):
        Scenario.load(path)
    one_line_error(capsys, ["run", str(path)], f"{path}:{line}: task.ltl:", "persistence")
    # Built in code, the scenario names the key (no file).
    with pytest.raises(ss.SpecError, match=r"^task\.ltl: 'FG r1' has no deterministic"):
        replace(Scenario.default(), task="FG r1", source=None)


# --- 2, 3. arrays name the parameter the user passed ----------------------------------------------


def arena(**change):
    args = dict(
        owner=np.array([1, 2, 1]),
        src=np.array([0, 1, 1, 2, 2]),
        action=np.array([0, 0, 1, 0, 1]),
        dst=np.array([1, 0, 0, 2, 1]),
        sys_actions=["a", "b"],
        env_actions=["x", "y"],
        initial=[0],
        props=["p", "q"],
    )
    args.update(change)
    return ss.Arena.from_arrays(**args)


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (
            dict(dst=np.array([1, 0, 0, 2, -1], dtype=np.int8)),
            r"dst\[4\] \(transition target\): state -1 does not exist",
        ),
        (
            dict(dst=np.array([1, 0, 0, 2, 2**40])),
            r"dst\[4\] \(transition target\): state 1099511627776 does not",
        ),
        (
            dict(src=np.array([0, 1, 1, 2, 7])),
            r"src\[4\] \(transition source\): state 7 does not exist",
        ),
        (dict(dst=np.array([1, 0, 0, 2])), r"dst \(transition targets\): expected length 5, got 4"),
        (dict(initial=[0, 5]), r"initial\[1\]: state 5 does not exist"),
        (
            dict(action=np.array([0, 0, 1, 0, 9])),
            r"action #9 \(action\[4\]\) is not a declared system action",
        ),
        (
            dict(action=["a", "x", "y", "x", "b"]),
            r"action\[3\] \(state 2, a system state\): unknown system action 'x'",
        ),
    ],
)
def test_arrays_name_the_parameter(change, match):
    with pytest.raises(ss.ModelError, match=match):
        arena(**change)


@pytest.mark.parametrize(
    ("labels", "match"),
    [
        (np.zeros((2, 2), bool), r"labels: expected a \(3, 2\) bool table .* got shape \(2, 2\)"),
        (np.zeros((3, 1), bool), r"labels: expected a \(3, 2\) bool table .* got shape \(3, 1\)"),
        (np.zeros(3, bool), r"labels: expected a \(3, 2\) bool table .* got shape \(3,\)"),
        (
            {"p": np.zeros(2, bool)},
            r"labels\['p'\]: expected a bool mask of length 3 .* got length 2",
        ),
    ],
)
def test_labels_of_the_wrong_shape_name_labels(labels, match):
    with pytest.raises(ss.ModelError, match=match):
        arena(labels=labels)


def test_labels_of_components_are_checked_against_their_states():
    with pytest.raises(ss.ModelError, match=r"labels: expected a \(4, 1\) bool table"):
        ss.Arena.from_components(
            sys_next=np.array([[0]]),
            env_next=np.array([[1], [0]]),
            sys_actions=["s"],
            env_actions=["e"],
            initial=[0],
            props=["p"],
            labels=np.zeros((3, 1), bool),
        )


def test_good_labels_still_build():
    a = arena(labels=np.array([[1, 0], [0, 0], [0, 1]], bool))
    assert a.num_states == 3
    assert arena(labels={"p": np.array([True, False, False]), "q": [2]}).num_states == 3


# --- 4, 10, 12. Solution: states checked, pairs checked, the deprecated verify() ------------------


@pytest.fixture(scope="module")
def solved():
    game = ss.load(GAME)
    return game, ss.solve(game)


@pytest.mark.parametrize("call", ["allow", "strategy_name"])
@pytest.mark.parametrize("q", [999, -1, 2**70])
def test_solution_accessors_name_the_state(solved, call, q):
    game, sol = solved
    n = game.num_states
    with pytest.raises(
        ss.InvalidArgumentError,
        match=rf"^{call}\(\): state {q} does not exist \(the game has {n} states\)$",
    ):
        getattr(sol, call)(q)


@pytest.mark.parametrize("q", [1.5, "0", True, None])
def test_solution_accessors_refuse_a_non_integer(solved, q):
    _, sol = solved
    with pytest.raises(ss.InvalidArgumentError, match=r"^allow\(\): state: expected a state id"):
        sol.allow(q)


def test_solution_accessors_still_answer(solved):
    game, sol = solved
    q = int(game.initial[0])
    assert sol.allow(np.int64(q)) == sol.allow(q)
    assert sol.strategy_name(q) == sol.strategy_names()[q]


def test_solution_refuses_the_core_of_another_game(solved):
    game, sol = solved
    other = ss.load(GAME)  # equal, but another game: its solution is another's
    with pytest.raises(
        ss.InvalidArgumentError, match=r"^Solution\(\): core was computed for another game"
    ):
        ss.Solution(other, sol.core)
    with pytest.raises(ss.InvalidArgumentError, match=r"^Solution\(\): game: expected a Game"):
        ss.Solution("game", sol.core)  # type: ignore[arg-type]
    with pytest.raises(ss.InvalidArgumentError, match=r"^Solution\(\): core: expected a Solution"):
        ss.Solution(game, "core")  # type: ignore[arg-type]
    # Its own game, one that differs only in its sensors, and a pickled pair are fine.
    assert ss.Solution(game, sol.core).game is game
    assert ss.Solution(game.with_sensors([]), sol.core).certify() is None
    back = pickle.loads(pickle.dumps(sol))
    assert back.certify() is None and back.win.tolist() == sol.win.tolist()


def test_verify_is_a_deprecated_alias_of_certify(solved):
    _, sol = solved
    with pytest.warns(
        DeprecationWarning, match=r"Solution\.verify\(\) is deprecated: use Solution\.certify\(\)"
    ):
        assert sol.verify() == sol.certify()


def test_labels_in_a_game_file_say_what_to_do(tmp_path, capsys):
    path = tmp_path / "g.json"
    path.write_text(
        '{"format": "sensynth-game", "version": 1, "kind": "game", "states": '
        '[{"owner": 1, "labels": ["a"], "accepting": true}], "initial": [0], '
        '"transitions": [[0, "go", 0]]}'
    )
    with pytest.raises(
        ss.FormatError,
        match=r'states\[0\]\.labels: .*remove it .*"accepting".* kind "arena" with a "spec"',
    ):
        ss.load(path)


# --- 5. a bad environment setting: one line, exit 2, from the command line ------------------------


@pytest.mark.parametrize(
    ("env", "argv"),
    [
        ({"SENSYNTH_THREADS": "0"}, ["solve", GAME]),
        ({"SENSYNTH_THREADS": "many"}, ["wumpus"]),
        ({"SENSYNTH_PRODUCT": "stored"}, ["exact", GAME]),
        ({"SENSYNTH_THREADS": "0"}, ["--version"]),
    ],
)
def test_bad_environment_setting_in_main(monkeypatch, capsys, env, argv):
    for k, v in env.items():
        monkeypatch.setenv(k, v)
    (name,) = env
    one_line_error(capsys, argv, f'sensynth: error: {name}="{env[name]}"')


def _console_script() -> str | None:
    exe = Path(sys.executable).parent / "sensynth"
    return str(exe) if exe.exists() else shutil.which("sensynth")


@pytest.mark.parametrize("how", ["script", "module"])
@pytest.mark.parametrize(
    ("name", "value", "argv"),
    [
        ("SENSYNTH_THREADS", "0", ["solve", GAME]),
        ("SENSYNTH_THREADS", "many", ["wumpus"]),
        ("SENSYNTH_PRODUCT", "stored", ["exact", GAME]),
        ("SENSYNTH_THREADS", "0", ["--version"]),
    ],
)
def test_bad_environment_setting_in_a_process(how, name, value, argv):
    if how == "script":
        script = _console_script()
        if script is None:
            pytest.skip("no sensynth console script next to this interpreter")
        cmd = [script, *argv]
    else:
        cmd = [sys.executable, "-m", "sensynth.cli", *argv]
    env = {**os.environ, name: value}
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=120)
    assert p.returncode == 2, p.stderr
    assert p.stderr.startswith(f'sensynth: error: {name}="{value}": expected ')
    assert p.stderr.count("\n") == 1 and "Traceback" not in p.stderr and p.stdout == ""


def test_importing_the_library_still_raises():
    env = {**os.environ, "SENSYNTH_PRODUCT": "stored"}
    p = subprocess.run(
        [sys.executable, "-c", "import sensynth"], capture_output=True, text=True, env=env
    )
    assert p.returncode == 1
    assert 'InvalidArgumentError: SENSYNTH_PRODUCT="stored"' in p.stderr


# --- 6. a failed command leaves nothing behind ----------------------------------------------------


def unwritable(name: str) -> str:
    """A path that passes the up-front checks (even for root) but cannot be created."""
    for parent in ("/sys", "/proc"):
        path = f"{parent}/{name}"
        try:
            check_target(path)
        except OutputError:
            continue
        try:
            fd, tmp = tempfile.mkstemp(dir=parent)
        except OSError:
            return path
        os.close(fd)
        os.unlink(tmp)
    pytest.skip("no directory that refuses new files even to this user")


def test_export_writes_every_file_or_none(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    bad = unwritable("c.py")
    one_line_error(capsys, ["export", GAME, "--controller", "c.json", "--python", bad], bad)
    assert listing(tmp_path) == []
    # The same files, all writable: all written.
    code, _, _ = run(capsys, ["export", GAME, "--controller", "c.json", "--python", "c.py"])
    assert code == 0 and listing(tmp_path) == ["c.json", "c.py"]


def test_run_writes_plot_and_animation_or_neither(tmp_path, capsys):
    bad = unwritable("a.gif")
    plot = tmp_path / "p.png"
    one_line_error(capsys, ["wumpus", "--steps", "3", "--plot", str(plot), "--gif", bad], bad)
    assert listing(tmp_path) == []


def test_together_puts_every_file_in_place_at_the_end(tmp_path):
    a, b = tmp_path / "a.txt", tmp_path / "b.txt"
    a.write_text("old")
    with together():
        write_text(a, "new a")
        write_text(b, "new b")
        assert a.read_text() == "old" and not b.exists()  # nothing in place yet
        with together():  # a nested block joins the outer one
            write_text(tmp_path / "c.txt", "c")
        assert not (tmp_path / "c.txt").exists()
    assert (a.read_text(), b.read_text()) == ("new a", "new b")
    assert listing(tmp_path) == ["a.txt", "b.txt", "c.txt"]


@pytest.mark.parametrize(
    "exc", [OutputError("x: cannot write"), RuntimeError("boom"), KeyboardInterrupt()]
)
def test_together_failure_leaves_every_target_as_it_was(tmp_path, exc):
    a = tmp_path / "a.txt"
    a.write_text("old")
    with pytest.raises(type(exc)), together():
        write_text(a, "new")
        write_text(tmp_path / "b.txt", "b")
        raise exc
    assert a.read_text() == "old"
    assert listing(tmp_path) == ["a.txt"]  # no b.txt, no temporary file


def test_together_writes_special_files_at_the_end(tmp_path):
    with together():
        write_text("/dev/null", "ignored")
        write_text(tmp_path / "a.txt", "a")
    assert listing(tmp_path) == ["a.txt"]


# --- 7. budget errors name what raises the limit, or nothing --------------------------------------


def test_sweep_points_budget_names_no_option(tmp_path, capsys):
    values = ", ".join(str(i) for i in range(1001))
    path = tmp_path / "big.toml"
    path.write_text(
        f'default = {{ size = 5 }}\njob = "run"\n[axes]\nseed = [{values}]\n"run.steps" = [{values}]\n'
    )
    err = one_line_error(capsys, ["sweep", str(path)], "1,002,001 points, over 1,000,000")
    assert "--max" not in err and "set with" not in err


def test_map_cell_budget_names_no_option(tmp_path, capsys):
    (tmp_path / "m.map").write_text("type octile\nheight 2000\nwidth 2000\nmap\n")
    text = WUMPUS7.replace("width = 7\nheight = 7\nobstacles = []", 'map = "m.map"')
    path = scenario_file(tmp_path, text)
    for argv in (["run", str(path)], ["run", str(path), "--max-states", "10"]):
        err = one_line_error(capsys, argv, "4,000,000 cells, over the limit of 1,048,576")
        assert "--max" not in err and "set with" not in err


def test_product_budgets_still_name_their_options(capsys):
    one_line_error(
        capsys,
        ["solve", str(DATA / "tiny_arena.json"), "--max-states", "1"],
        "(set with --max-states)",
    )
    err = one_line_error(capsys, ["wumpus", "--max-memory", "0.000001"], "(set with --max-memory)")
    assert "--max-states" not in err


# --- 8. rates that sum to 1 or more name where each came from -------------------------------------


NOISY = WUMPUS7.replace(
    'cells = "all"        # smell(x, y) for every cell', 'cells = "all"\nfalse_negative = 0.5'
)


def test_rates_from_the_command_line_name_the_options(tmp_path, capsys):
    path = scenario_file(tmp_path, WUMPUS7)
    err = one_line_error(
        capsys,
        ["run", str(path), "--false-positive", "0.6", "--false-negative", "0.5"],
        "argument --false-positive/--false-negative: 0.6 + 0.5 = 1.1 must be below 1",
    )
    assert "wumpus7" not in err and ": t:" not in err


def test_a_rate_from_the_file_names_the_file_and_key(tmp_path, capsys):
    path = scenario_file(tmp_path, NOISY)
    one_line_error(
        capsys,
        ["run", str(path), "--false-positive", "0.6"],
        f"argument --false-positive: 0.6 + 0.5 ({path}: sensors.false_negative) = 1.1",
    )
    over = NOISY.replace(
        "[task]", "[sensors.overrides]\nsmell_1_1 = { false_positive = 0.45 }\n\n[task]"
    )
    path = scenario_file(tmp_path, over.replace("false_negative = 0.5\n", ""), "o.toml")
    one_line_error(
        capsys,
        ["run", str(path), "--false-negative", "0.6"],
        f"argument --false-negative: 0.45 ({path}: sensors.overrides.smell_1_1.false_positive) + 0.6",
    )


def test_rates_all_from_the_file_name_the_file_and_keys(tmp_path, capsys):
    path = scenario_file(
        tmp_path,
        NOISY.replace("false_negative = 0.5", "false_negative = 0.5\nfalse_positive = 0.6"),
    )
    one_line_error(
        capsys,
        ["run", str(path)],
        f"{path}:",
        "sensors.false_positive: false_positive + false_negative = 1.1",
    )


def test_rates_below_one_still_run(tmp_path, capsys):
    path = scenario_file(tmp_path, NOISY)
    code, out, _ = run(
        capsys, ["run", str(path), "--false-positive", "0.4", "--steps", "3", "--json"]
    )
    assert code == 0 and '"steps": 3' in out


# --- 9. a map that is a directory -----------------------------------------------------------------


def test_map_directory_is_named_a_directory(tmp_path):
    (tmp_path / "maps").mkdir()
    text = WUMPUS7.replace("width = 7\nheight = 7\nobstacles = []", 'map = "maps"')
    path = scenario_file(tmp_path, text)
    with pytest.raises(
        ss.FormatError, match=r"grid\.map: map file '.*maps' is a directory, not a map file"
    ):
        Scenario.load(path)
    with pytest.raises(ss.FormatError, match=r"grid\.map: map file '.*nope\.map' not found"):
        Scenario.load(scenario_file(tmp_path, text.replace('"maps"', '"nope.map"'), "n.toml"))


# --- 11. no stray files at the top of the checkout ------------------------------------------------


CHECK_TREE = ROOT / ".ci" / "check-tree"


def _git(*args: str, cwd: Path) -> None:
    subprocess.run(["git", *args], cwd=cwd, check=True, capture_output=True)


def test_check_tree_refuses_a_leftover(tmp_path):
    if not CHECK_TREE.exists() or shutil.which("git") is None:
        pytest.skip("not in a checkout with .ci/check-tree and git")
    _git("init", "-q", cwd=tmp_path)
    for name in ("README.md", "Cargo.toml", "new_rank.txt"):
        (tmp_path / name).write_text("x\n")
    (tmp_path / "python").mkdir()
    (tmp_path / "python" / "m.py").write_text("x\n")
    _git("add", ".", cwd=tmp_path)
    p = subprocess.run([str(CHECK_TREE), str(tmp_path)], capture_output=True, text=True)
    assert p.returncode == 1
    assert "new_rank.txt" in p.stderr and "README.md" not in p.stderr and "python" not in p.stderr
    _git("rm", "-q", "--cached", "new_rank.txt", cwd=tmp_path)
    p = subprocess.run([str(CHECK_TREE), str(tmp_path)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr


def test_this_checkout_has_no_leftovers():
    if not CHECK_TREE.exists() or not (ROOT / ".git").exists() or shutil.which("git") is None:
        pytest.skip("not in a git checkout")
    p = subprocess.run([str(CHECK_TREE)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
