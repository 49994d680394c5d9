"""The exported controller machine: the standalone module decides as the planner does, the JSON
matches the verifier's belief count, DOT is drawn only for small machines, and the CLI writes
all three files."""

from __future__ import annotations

import importlib.util
import json
import random
import subprocess
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import pytest

import sensynth as ss
import sensynth.gridworld
from reference import RefGame, buchi_win
from sensynth.cli import main
from sensynth.controller import DOT_MAX_NODES
from strategies import ENV_ACTIONS, SYS_ACTIONS, to_game

DATA = Path(__file__).parent / "data"
WUMPUS7 = Path(sensynth.gridworld.__file__).parent / "scenarios" / "wumpus7.toml"
RANDOM_WUMPUS = Path(__file__).parent.parent / "examples" / "data" / "random_wumpus.toml"
MODES = ["paper", "rank", "greedy"]


@pytest.fixture(scope="module")
def wumpus() -> tuple[ss.Game, ss.Solution]:
    return ss.gridworld.Scenario.default(7).solve()


def random_game(rng: random.Random) -> ss.Game:
    """A small game with one or two observation classes per owner and up to three sensors;
    most start inside Win₁ (in one observation class) so that the machine is not trivial."""
    n = rng.randint(3, 10)
    owner = [rng.randint(1, 2) for _ in range(n)]
    classes = rng.randint(1, 2)
    obs = [rng.randint(0, classes - 1) * 2 + owner[q] - 1 for q in range(n)]
    succ = []
    for q in range(n):
        names = SYS_ACTIONS if owner[q] == 1 else ENV_ACTIONS
        k = rng.randint(2, 4) if owner[q] == 1 else rng.randint(0, 3)
        chosen = sorted({rng.choice(names) for _ in range(k)})
        succ.append({a: rng.randint(0, n - 1) for a in chosen})
    accepting = {q for q in range(n) if rng.random() < 0.5}
    win = sorted(buchi_win(RefGame(owner, succ, accepting, [0], obs)))
    if win and rng.random() < 0.8:
        o = obs[rng.choice(win)]
        cls = [q for q in win if obs[q] == o]
        initial = sorted({rng.choice(cls) for _ in range(rng.randint(1, 4))})
    else:
        initial = sorted({rng.randint(0, n - 1) for _ in range(rng.randint(1, 4))})
    sensors = [
        ss.Sensor(f"s{i}", np.array([q for q in range(n) if rng.random() < 0.5], dtype=np.int64))
        for i in range(rng.randint(0, 3))
    ]
    return to_game(RefGame(owner, succ, accepting, initial, obs), sensors)


def planner_run(
    game: ss.Game, sol: ss.Solution, mode: str, seed: int, steps: int
) -> dict[str, Any]:
    """Drive a planner in a world loop; record, per step, its belief, its choice set and the
    input that followed (the sensor's answer, the action and observation, the observation)."""
    rng = np.random.default_rng(seed)
    q = int(game.initial[rng.integers(len(game.initial))])
    run: dict[str, Any] = {"seed": seed, "obs0": int(game.obs[q]), "steps": []}
    p = ss.Planner(game, sol, mode=mode, seed=seed)
    try:
        p.reset(state=q)
    except ss.InvalidArgumentError:
        run["reset_error"] = True
        return run
    run["reset_error"] = False
    record = run["steps"]
    for _ in range(steps):
        step: dict[str, Any] = {"belief": [int(x) for x in p.belief]}
        if game.owner[q] == ss.Player.SYSTEM:
            try:
                d = p.decide()
            except ss.DeadEndError:
                record.append(step | {"kind": "stuck"})
                break
            if isinstance(d, ss.Sense):
                value = bool(game.sensor_truth(d.sensor)[q])
                record.append(step | {"kind": "sense", "sensor": d.sensor, "value": value})
                p.sensed(d.sensor, value)
                continue
            support = p.progress_support(p.belief)
            if support is None:
                assert d.fallback
                support = p.allowed_actions(p.belief)
            q = game.successor(q, d.action)
            assert q is not None
            step |= {"kind": "act", "support": sorted(support), "action": d.action}
            record.append(step | {"obs": int(game.obs[q])})
            p.acted(d.action, int(game.obs[q]))
        else:
            acts = game.action_names(q)
            if not acts:
                break
            q = game.successor(q, acts[rng.integers(len(acts))])
            assert q is not None
            record.append(step | {"kind": "env", "obs": int(game.obs[q])})
            p.env_moved(int(game.obs[q]))
    return run


# The replay in a bare interpreter: it checks first that neither sensynth nor numpy imports.
REPLAY = r"""
import json
import sys

sys.path.insert(0, sys.argv[1])
for name in ("sensynth", "numpy"):
    try:
        __import__(name)
    except ImportError:
        pass
    else:
        raise SystemExit(f"{name} is importable in the replay interpreter")


def replay(exported, run):
    c = exported.Controller(seed=run["seed"])
    if run["reset_error"]:
        try:
            c.reset(run["obs0"])
        except ValueError:
            return 1
        raise SystemExit(f"reset({run['obs0']}) accepted a losing initial belief")
    c.reset(run["obs0"])
    for i, st in enumerate(run["steps"]):
        where = f"{exported.__name__} seed {run['seed']} step {i}"
        if list(c.belief()) != st["belief"]:
            raise SystemExit(f"{where}: belief {c.belief()} != planner's {st['belief']}")
        kind = st["kind"]
        if kind == "stuck":
            try:
                c.choices()
            except RuntimeError:
                return i + 1
            raise SystemExit(f"{where}: the planner is stuck, the machine offers {c.choices()}")
        if kind == "env":
            c.env_moved(st["obs"])
            continue
        got = c.choices()
        if kind == "sense":
            if got != ("sense", st["sensor"]) or c.decide() != got:
                raise SystemExit(f"{where}: machine {got}, planner senses {st['sensor']}")
            c.sensed(st["sensor"], st["value"])
            continue
        k = len(st["support"])
        if got[0] != "act" or sorted(got[1]) != st["support"]:
            raise SystemExit(f"{where}: machine {got}, planner acts in {st['support']}")
        if any(abs(p - 1 / k) > 1e-12 for p in got[1].values()):
            raise SystemExit(f"{where}: probabilities {got[1]} are not uniform")
        if c.decide()[1] not in got[1]:
            raise SystemExit(f"{where}: decide() left the support")
        c.acted(st["action"], st["obs"])
    return len(run["steps"])


checked = 0
for name, runs in json.load(open(sys.argv[2])).items():
    exported = __import__(name)
    checked += sum(replay(exported, run) for run in runs)
print(checked)
"""


def replay_standalone(tmp_path: Path, cases: list[tuple[str, list[dict[str, Any]]]]) -> int:
    """Replay each case's runs on its module text in one isolated interpreter without
    site-packages (so sensynth and numpy are not importable); returns the steps checked."""
    out = tmp_path / "out"
    out.mkdir(exist_ok=True)
    for k, (module, _) in enumerate(cases):
        (out / f"exported_{k}.py").write_text(module, encoding="utf-8")
    (tmp_path / "replay.py").write_text(REPLAY, encoding="utf-8")
    runs = {f"exported_{k}": r for k, (_, r) in enumerate(cases)}
    (tmp_path / "runs.json").write_text(json.dumps(runs), encoding="utf-8")
    r = subprocess.run(
        [
            sys.executable,
            "-I",
            "-S",
            str(tmp_path / "replay.py"),
            str(out),
            str(tmp_path / "runs.json"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        env={"PYTHONPATH": str(out)},
        cwd=tmp_path,
    )
    assert r.returncode == 0, r.stderr + r.stdout
    return int(r.stdout)


def load_module(tmp_path: Path, text: str) -> ModuleType:
    path = tmp_path / "standalone_controller.py"
    path.write_text(text, encoding="utf-8")
    spec = importlib.util.spec_from_file_location("standalone_controller", path)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


# --------------------------------------------------------------------------------------------
# (a) The standalone module against the planner.


def test_standalone_module_decides_as_the_planner_on_the_wumpus(wumpus, tmp_path):
    game, sol = wumpus
    m = ss.export_controller(game, sol, mode="paper")
    runs = [planner_run(game, sol, "paper", seed, 400) for seed in range(6)]
    assert sum(len(r["steps"]) for r in runs) == 6 * 400
    assert any(s["kind"] == "sense" for r in runs for s in r["steps"])
    assert replay_standalone(tmp_path, [(m.to_python(), runs)]) == 6 * 400


def test_the_replay_catches_a_machine_that_decides_otherwise(wumpus, tmp_path):
    game, sol = wumpus
    text = ss.export_controller(game, sol, mode="paper").to_python()
    runs = [planner_run(game, sol, "paper", 0, 50)]
    first = runs[0]["steps"][0]
    assert first["kind"] == "sense"
    wrong = text.replace(f"('sense', {first['sensor']!r})", "('sense', 'smell_6_6')", 1)
    assert wrong != text
    with pytest.raises(AssertionError, match="machine"):
        replay_standalone(tmp_path, [(wrong, runs)])


@pytest.mark.parametrize("mode", MODES)
def test_standalone_module_decides_as_the_planner_on_random_games(mode, tmp_path):
    rng = random.Random(MODES.index(mode))
    cases = []
    for _ in range(60):
        game = random_game(rng)
        sol = ss.solve(game)
        m = ss.export_controller(game, sol, mode=mode)
        cases.append((m.to_python(), [planner_run(game, sol, mode, seed, 40) for seed in range(3)]))
    checked = replay_standalone(tmp_path, cases)
    resets = sum(r["reset_error"] for _, runs in cases for r in runs)
    steps = sum(len(r["steps"]) for _, runs in cases for r in runs)
    # Every recorded step and every refused start was checked.
    assert checked == steps + resets and steps > 1000 and resets > 0


def test_the_machine_carries_its_semantics(wumpus, tmp_path):
    game, sol = wumpus
    m = ss.export_controller(game, sol, mode="greedy")
    assert m.semantics == m.document()["semantics"] == "sure"
    sure = tmp_path / "sure"
    sure.mkdir()
    mod = load_module(sure, m.to_python())
    assert mod.SEMANTICS == "sure" and "Semantics sure" in (mod.__doc__ or "")
    assert "greedy, sure winning" in m.to_dot(max_nodes=1000)
    # A random Wumpus: the almost-sure region, random turns read like the environment's.
    rgame, rsol = ss.gridworld.Scenario.load(RANDOM_WUMPUS).solve()
    r = ss.export_controller(rgame, rsol)
    text = r.to_json()
    doc = json.loads(text)
    assert r.semantics == doc["semantics"] == rsol.semantics == "almost-sure"
    assert list(doc)[:5] == ["format", "version", "mode", "semantics", "fingerprint"]
    assert doc == r.document() and '"semantics":"almost-sure"' in text
    assert {n["turn"] for n in doc["nodes"]} == {"system", "random"}
    assert all(n["output"] is None for n in doc["nodes"] if n["turn"] == "random")
    module = r.to_python()
    mod = load_module(tmp_path, module)
    assert mod.SEMANTICS == "almost-sure" and "probability 1" in (mod.__doc__ or "")
    # The standalone module decides as the planner on it too (nature moving uniformly).
    runs = [planner_run(rgame, rsol, "paper", seed, 300) for seed in range(3)]
    assert any(s["kind"] == "env" for run in runs for s in run["steps"])
    assert replay_standalone(tmp_path, [(module, runs)]) == 900


def test_standalone_module_refuses_inputs_it_does_not_have(wumpus, tmp_path):
    game, sol = wumpus
    mod = load_module(tmp_path, ss.export_controller(game, sol).to_python())
    c = mod.Controller(seed=3)
    with pytest.raises(ValueError, match="reset"):
        c.decide()
    with pytest.raises(ValueError, match="observation 97 is not an initial observation"):
        c.reset(97)
    with pytest.raises(ValueError, match="integer id"):
        c.reset(True)
    c.reset(int(game.obs[game.initial[0]]))
    kind, sensor = c.decide()
    assert kind == "sense" and c.choices() == (kind, sensor)
    with pytest.raises(ValueError, match="did not ask for sensor 'nope'.*expects sensor"):
        c.sensed("nope", True)
    with pytest.raises(ValueError, match="must be a bool"):
        c.sensed(sensor, 1)
    with pytest.raises(ValueError, match="not a choice"):
        c.acted("N", 0)
    with pytest.raises(ValueError, match="system's turn"):
        c.env_moved(0)
    c.sensed(sensor, False)
    while c.choices()[0] == "sense":
        c.sensed(c.choices()[1], False)
    kind, dist = c.choices()
    assert kind == "act" and abs(sum(dist.values()) - 1) < 1e-12
    action = c.decide()[1]
    with pytest.raises(ValueError, match=f"observation 10000 is impossible after '{action}'"):
        c.acted(action, 10_000)
    assert mod.MODE == "paper" and mod.SENSORS == tuple(game.sensor_names)


def test_seeded_decisions_repeat(tmp_path):
    game = ss.load(DATA / "tiny_game.json")
    mod = load_module(tmp_path, ss.export_controller(game).to_python())
    a, b = mod.Controller(seed=5), mod.Controller(seed=5)
    a.reset(0)
    b.reset(0)
    assert a.decide() == b.decide() == ("act", "N")


# --------------------------------------------------------------------------------------------
# (b) JSON.


@pytest.mark.parametrize("mode", ["paper", "greedy"])
def test_json_round_trips_and_counts_the_verified_beliefs(wumpus, mode, tmp_path):
    game, sol = wumpus
    m = ss.export_controller(game, sol, mode=mode)
    path = tmp_path / "c.json"
    text = m.to_json(path)
    doc = json.loads(path.read_text(encoding="utf-8"))
    assert doc == json.loads(text) == m.document()
    assert doc["format"] == "sensynth-controller" and doc["version"] == 1 and doc["mode"] == mode
    assert doc["sensors"] == game.sensor_names and doc["actions"] == game.sys_actions
    assert doc["observations"] == sorted(set(game.obs.tolist()))
    assert len(doc["nodes"]) == m.num_nodes == ss.verify(game, sol, mode=mode).beliefs
    assert sum(len(n["edges"]) for n in doc["nodes"]) == m.num_edges
    # The typed view holds what the file says.
    for n, view in zip(doc["nodes"], m.nodes):
        assert view.belief == tuple(n["belief"]) and view.output == n["output"]
        assert [e.target for e in view.edges] == [e["to"] for e in n["edges"]]


def test_json_schema_shapes(wumpus):
    game, sol = wumpus
    doc = ss.export_controller(game, sol).document()
    assert set(doc) == {
        "format", "version", "mode", "semantics", "fingerprint", "num_states", "sensors",
        "actions", "observations", "initial", "skipped_initial", "nodes",
    }  # fmt: skip
    assert doc["semantics"] == "sure"
    shapes = set()
    for i, n in enumerate(doc["nodes"]):
        assert n["id"] == i
        assert set(n) == {"id", "belief", "turn", "output", "dead_end", "edges"}
        assert n["belief"] == sorted(set(n["belief"])) and n["belief"]
        out = n["output"]
        if n["turn"] == "environment":
            assert out is None
        elif "act" in out:
            assert set(out["act"]) <= set(doc["actions"])
            assert abs(sum(out["act"].values()) - 1) < 1e-12
        else:
            assert out.keys() in ({"sense"}, {"stuck"})
        for e in n["edges"]:
            shapes.add(tuple(sorted(e)))
            assert 0 <= e["to"] < len(doc["nodes"])
            if "obs" in e:
                assert e["obs"] in doc["observations"]
    assert shapes == {("answer", "to"), ("action", "obs", "to"), ("obs", "to")}


@pytest.mark.parametrize("mode", MODES)
def test_node_count_is_the_verified_belief_count_on_random_games(mode):
    rng = random.Random(100 + MODES.index(mode))
    skipped = 0
    for _ in range(60):
        game = random_game(rng)
        sol = ss.solve(game)
        m = ss.export_controller(game, sol, mode=mode)
        v = ss.verify(game, sol, mode=mode)
        assert m.num_nodes == v.beliefs
        losing_obs = {int(game.obs[q]) for q in v.losing_initial}
        assert set(m.skipped_initial) == losing_obs
        skipped += bool(losing_obs)
    assert skipped > 0


def test_unwinnable_initial_beliefs_are_skipped_and_listed(tmp_path):
    # The tiny game started in "trap" (state 2) too: its initial belief {2} is outside Win₁.
    doc = json.loads((DATA / "tiny_game.json").read_text())
    doc["initial"] = [0, 2]
    path = tmp_path / "two_starts.json"
    path.write_text(json.dumps(doc))
    m = ss.export_controller(ss.load(path))
    assert m.initial == {0: 0} and m.skipped_initial == {2: [2]}
    assert m.document()["skipped_initial"] == [{"obs": 2, "belief": [2], "losing": [2]}]


def test_bad_arguments_are_one_line_errors(wumpus):
    game, sol = wumpus
    tiny = ss.load(DATA / "tiny_game.json")
    with pytest.raises(ss.InvalidArgumentError, match="export_controller\\(\\): game"):
        ss.export_controller("game.json")  # type: ignore[arg-type]
    with pytest.raises(ss.InvalidArgumentError, match="another game"):
        ss.export_controller(tiny, sol)
    with pytest.raises(ss.InvalidArgumentError, match="max_nodes"):
        ss.export_controller(tiny, max_nodes=-1)
    with pytest.raises(ss.SensynthError, match="mode"):
        ss.export_controller(tiny, mode="best")
    with pytest.raises(ss.BudgetError, match="node count exceeds the budget of 100"):
        ss.export_controller(game, sol, max_nodes=100)


# --------------------------------------------------------------------------------------------
# (c) DOT.


def test_dot_for_a_small_game_and_refused_past_the_size(wumpus, tmp_path):
    m = ss.export_controller(ss.load(DATA / "tiny_game.json"))
    path = tmp_path / "c.dot"
    text = m.to_dot(path)
    assert path.read_text(encoding="utf-8") == text
    assert text.startswith("digraph controller {") and text.rstrip().endswith("}")
    assert 'n0 [label="0: N 1\\n|B| = 1"];' in text
    assert 'n0 -> n1 [label="N / obs 1"];' in text
    assert 'n1 -> n0 [label="obs 0"];' in text
    game, sol = wumpus
    big = ss.export_controller(game, sol)
    assert big.num_nodes > DOT_MAX_NODES
    with pytest.raises(ss.BudgetError, match="8,997 nodes, more than the 500") as e:
        big.to_dot(tmp_path / "big.dot")
    assert "\n" not in str(e.value) and not (tmp_path / "big.dot").exists()
    small = ss.export_controller(game, sol, mode="greedy")
    assert small.to_dot(max_nodes=1000).count(" -> ") == small.num_edges + len(small.initial)


# --------------------------------------------------------------------------------------------
# (d) CLI.


def test_cli_writes_all_three_files(capsys, tmp_path):
    out = {k: tmp_path / f"c.{k}" for k in ("json", "py", "dot")}
    code = main(
        [
            "export",
            str(DATA / "tiny_game.json"),
            "--controller",
            str(out["json"]),
            "--python",
            str(out["py"]),
            "--dot",
            str(out["dot"]),
        ]
    )
    stdout, _ = capsys.readouterr()
    assert code == 0 and "2 nodes (beliefs), 2 edges" in stdout
    assert json.loads(out["json"].read_text())["format"] == "sensynth-controller"
    assert "class Controller" in out["py"].read_text()
    assert out["dot"].read_text().startswith("digraph")


def test_cli_wumpus_json_summary(capsys, tmp_path):
    c, py = tmp_path / "w.json", tmp_path / "w.py"
    code = main(
        ["export", str(WUMPUS7), "--controller", str(c), "--python", str(py), "--mode", "greedy"]
        + ["--json"]
    )
    doc = json.loads(capsys.readouterr().out)
    assert code == 0 and doc["mode"] == "greedy" and doc["nodes"] == 915
    assert doc["files"] == {str(c): c.stat().st_size, str(py): py.stat().st_size}


def test_cli_errors_exit_2_on_one_line(capsys, tmp_path):
    c = tmp_path / "c.json"
    code = main(["export", str(WUMPUS7), "--controller", str(c), "--dot", str(tmp_path / "d")])
    err = capsys.readouterr().err
    assert code == 2 and "--dot" in err and "8,997 nodes" in err and err.count("\n") == 1
    assert not c.exists()  # nothing written
    code = main(["export", str(WUMPUS7), "--controller", str(c), "--max-nodes", "10"])
    err = capsys.readouterr().err
    assert code == 2 and "--max-nodes" in err and "more than 10 nodes" in err
    code = main(["export", str(WUMPUS7)])
    assert code == 2 and "--controller" in capsys.readouterr().err
    code = main(["export", str(WUMPUS7), "--controller", str(tmp_path / "no" / "c.json")])
    assert code == 2 and "does not exist" in capsys.readouterr().err


def test_cli_unwinnable_model_exit_3(capsys, tmp_path):
    game = {
        "format": "sensynth-game",
        "version": 1,
        "kind": "game",
        "states": [{"owner": 1, "obs": 0, "accepting": False}],
        "initial": [0],
        "transitions": [],
    }
    path = tmp_path / "lost.json"
    path.write_text(json.dumps(game))
    code = main(["export", str(path), "--controller", str(tmp_path / "c.json")])
    out = capsys.readouterr().out
    assert code == 3 and "initial belief winning: no" in out
    assert not (tmp_path / "c.json").exists()
