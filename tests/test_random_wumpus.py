"""Random Wumpuses: ``[[wumpus]] moves``, ``--wumpus-moves``, the mixed arena, and the
``semantics`` of every report (issue #20, items 1, 6 and 7).

The default scenarios are unchanged: their games, Win₁ and traces are compared with digests
recorded at ec24785, before ``moves`` existed.
"""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import sensynth as ss
from sensynth.cli import main
from sensynth.gridworld import Gridworld, Scenario, Wumpus, experiment
from sensynth.gridworld.render import describe_step
from sensynth.noisy import risk_report
from test_envs import coin_game

ROOT = Path(__file__).parent.parent
RANDOM_WUMPUS = ROOT / "examples" / "data" / "random_wumpus.toml"
TINY_GAME = Path(__file__).parent / "data" / "tiny_game.json"

MIX = """\
name = "mix"
[grid]
width = 7
height = 7
[robot]
start = [0, 0]
[regions]
r1 = [[0, 6], [1, 6]]
r2 = [[3, 3], [3, 4]]
r3 = [[6, 0], [5, 0]]
[[wumpus]]
region = { rect = [1, 1, 5, 2] }
moves = "random"
[[wumpus]]
region = { rect = [1, 4, 5, 5] }
[run]
steps = 300
"""


def digest(*arrays: np.ndarray) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:16]


def with_moves(sc: Scenario, kinds: list[str]) -> Scenario:
    w = sc.world
    return replace(
        sc, world=replace(w, wumpuses=tuple(replace(x, moves=k) for x, k in zip(w.wumpuses, kinds)))
    )


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


# -- every result of before is unchanged --------------------------------------------------------

# Recorded at ec24785 (before [[wumpus]] moves): the game (arena and automaton state, observation
# and owner per state), Win₁ (win, rank, WS) and 300-step traces (seed 3) against the uniform and
# the adversarial Wumpus policies.
BEFORE = {
    "default7": {"win": "79068f91e51a4aa1", "states": 4480, "edges": 18560, "arena": "3058a3efc79b00b1", "uniform": "7dc09b9e7a297103", "adversarial": "7b3d22a299f2db8f"},
    "default5": {"win": "383c758eb231cd27", "states": 1104, "edges": 4176, "arena": "317f33e00283b4ef", "uniform": "d9d4a27400c6e425", "adversarial": "fef02e00daa12382"},
    "square7": {"win": "e9974ea0300f8e81", "states": 7004, "edges": 33224, "arena": "7b9de02ccb0c78b8"},
    "ring8x2": {"win": "76a6c217c54249d4", "states": 13176, "edges": 60492, "arena": "e14c7625f6eb7182", "uniform": "b2d23f6aae23dc1b", "adversarial": "788e0fa38570bdf2"},
    "full6x2": {"win": "93794da4a9aa0f85", "states": 47891, "edges": 317514, "arena": "1f80c446724f73f0"},
}  # fmt: skip
DEFAULTS = {
    "default7": (7, "ring", 1),
    "default5": (5, "ring", 1),
    "square7": (7, "square", 1),
    "ring8x2": (8, "ring", 2),
    "full6x2": (6, "full", 2),
}


@pytest.mark.parametrize("name", list(BEFORE))
def test_default_scenarios_are_unchanged(name):
    size, region, k = DEFAULTS[name]
    sc = Scenario.default(size, region=region, wumpuses=k)
    assert sc.world.moves == "adversarial" and sc.semantics == "sure"
    g, sol = sc.solve()
    got = {
        "win": digest(sol.win, sol.rank, sol.strategy),
        "states": g.num_states,
        "edges": g.num_edges,
        "arena": digest(g.arena_state, g.dba_state, g.obs, g.owner),
    }
    assert not g.has_random and sol.semantics == "sure"
    if sol.initial_winning:
        for env in ("uniform", "adversarial"):
            r = experiment.run(sc.with_options(steps=300, seed=3, env=env), game=g, solution=sol)
            s = r.sim
            assert s is not None
            got[env] = digest(s.kind, s.action, s.state, s.value)
    assert got == BEFORE[name]
    # Writing "adversarial" out changes nothing either.
    assert with_moves(sc, ["adversarial"] * k).world == sc.world


def test_an_adversarial_wumpus_reads_and_writes_as_before():
    sc = Scenario.default(7)
    w = sc.world.wumpuses[0]
    assert w.moves == "adversarial" and "moves" not in repr(w)
    assert "moves" not in sc.to_toml()
    text = RANDOM_WUMPUS.read_text().replace('moves = "random"', 'moves = "adversarial"')
    # The example with an adversarial Wumpus is the recorded filled-square game.
    g = Scenario.from_text(text, source="x.toml").game()
    assert digest(g.arena_state, g.dba_state, g.obs, g.owner) == BEFORE["square7"]["arena"]


def test_moves_round_trip_through_toml():
    sc = Scenario.from_text(MIX, source="mix.toml")
    assert [w.moves for w in sc.world.wumpuses] == ["random", "adversarial"]
    assert "moves='random'" in repr(sc.world.wumpuses[0])
    text = sc.to_toml()
    assert text.count('moves = "random"') == 1
    assert replace(Scenario.from_text(text, source="mix.toml"), source=sc.source) == sc


# -- errors ----------------------------------------------------------------------------------------


def test_a_misspelt_moves_is_one_line_naming_file_key_and_line(tmp_path, capsys):
    text = RANDOM_WUMPUS.read_text().replace('moves = "random"', 'moves = "randm"')
    path = tmp_path / "bad.toml"
    path.write_text(text)
    line = next(i for i, t in enumerate(text.splitlines(), 1) if t.startswith("moves"))
    with pytest.raises(ss.FormatError) as e:
        Scenario.load(path)
    msg = str(e.value)
    assert msg.startswith(f"{path}:{line}: wumpus[0].moves: ")
    assert '"adversarial", "random"' in msg and "did you mean 'random'?" in msg
    assert "\n" not in msg
    code, _, err = run_cli(capsys, "run", str(path))
    assert code == 2 and err.count("\n") == 1 and "wumpus[0].moves" in err


def test_a_random_wumpus_needs_a_move_everywhere():
    text = MIX.replace("region = { rect = [1, 1, 5, 2] }", "region = [[1, 1], [3, 1], [4, 1]]")
    with pytest.raises(ss.ModelError, match=r"mix.toml:\d+: wumpus\[0\]\.moves: .*\(1, 1\)"):
        Scenario.from_text(text, source="mix.toml")
    # With can_stay every cell has a move; an adversarial Wumpus may be stuck, as before.
    staying = text.replace("[[wumpus]]\n", "[[wumpus]]\ncan_stay = true\n")
    assert Scenario.from_text(staying, source="mix.toml").world.wumpus_can_stay
    Scenario.from_text(text.replace('moves = "random"', ""), source="mix.toml")
    with pytest.raises(ss.ModelError, match="no move from its region cell"):
        Gridworld(5, 5, (0, 0), (Wumpus(((2, 2),), moves="random"),))
    with pytest.raises(ss.ModelError, match="did you mean 'random'"):
        Gridworld(5, 5, (0, 0), (Wumpus(((2, 2), (2, 3)), moves="rnadom"),))


def test_with_wumpus_moves():
    sc = Scenario.default(7)
    assert sc.with_wumpus_moves(None) is sc
    r = sc.with_wumpus_moves("random")
    assert r.world.moves == "random" and r.semantics == "almost-sure" and sc.semantics == "sure"
    assert r.with_wumpus_moves("adversarial").world == sc.world
    with pytest.raises(ss.InvalidArgumentError, match="did you mean 'adversarial'"):
        sc.with_wumpus_moves("adversary")


# -- the arenas -----------------------------------------------------------------------------------


def offsets(a: ss.Arena) -> np.ndarray:
    return np.searchsorted(a.src, np.arange(a.num_states + 1))


def test_every_wumpus_random_is_the_two_turn_arena_with_random_turns():
    sc = Scenario.default(7, wumpuses=2)
    a = sc.arena()
    r = sc.with_wumpus_moves("random").arena()
    assert r.num_states == a.num_states and np.array_equal(r.src, a.src)
    assert np.array_equal(r.dst, a.dst) and r.env_actions == a.env_actions
    assert set(np.unique(r.owner).tolist()) == {ss.Player.SYSTEM, ss.Player.RANDOM}
    assert np.array_equal(r.owner == ss.Player.RANDOM, a.owner == ss.Player.ENVIRONMENT)
    # Uniform over each random state's enabled joint moves.
    rows = np.split(r.prob, offsets(r)[1:-1])
    for q in np.flatnonzero(r.owner == ss.Player.RANDOM)[:50]:
        assert np.allclose(rows[q], 1 / len(rows[q]))


def test_a_mix_takes_a_third_turn_and_keeps_observations_per_owner():
    sc = Scenario.from_text(MIX, source="mix.toml")
    world = sc.world
    assert (world.moves, world.turns, world.has_random) == ("mixed", 3, True)
    a = sc.arena()
    R, K = world.num_free, world.num_configs
    assert a.num_states == world.num_states == 3 * R * K
    assert a.env_actions == ["-|N", "-|E", "-|S", "-|W", "N|-", "E|-", "S|-", "W|-"]
    owner = a.owner.reshape(3, R * K)
    assert (owner[0] == 1).all() and (owner[1] == 2).all() and (owner[2] == 3).all()
    # An observation class never mixes owners (the core checks it too).
    for o in np.unique(a.obs):
        assert len(set(a.owner[a.obs == o].tolist())) == 1
    # Turn 1 moves Wumpus 1 (adversarial) only, turn 2 Wumpus 0 (random) only; the robot stays.
    act, dst, off = a.action, a.dst, offsets(a)
    for q in (R * K + 5, 2 * R * K + 7):
        t, rc, wc = world.decode(np.array([q]))
        assert off[q + 1] > off[q]
        for e in range(int(off[q]), int(off[q + 1])):
            t2, rc2, wc2 = world.decode(np.array([dst[e]]))
            assert t2[0] == (t[0] + 1) % 3 and (rc2 == rc).all()
            moved = [i for i in range(2) if (wc2[0, i] != wc[0, i]).any()]
            assert moved == [1 if t[0] == 1 else 0]
            assert a.env_actions[act[e]].split("|")[1 - moved[0]] == "-"


def test_a_mix_lies_between_the_all_adversarial_and_all_random_games():
    """On the robot's turn: sure winning of the mix read adversarially = sure winning of the
    all-adversarial two-turn game; almost-sure winning of the mix lies between it and the
    all-random game's."""
    base = Scenario.default(7, wumpuses=2)
    RK = base.world.num_free * base.world.num_configs

    def robot_turn_win(g, sol):
        m = (g.arena_state < RK) & sol.win
        return set(zip(g.arena_state[m].tolist(), g.dba_state[m].tolist()))

    adv = robot_turn_win(*with_moves(base, ["adversarial"] * 2).solve())
    rnd = robot_turn_win(*with_moves(base, ["random"] * 2).solve())
    gm, sm = with_moves(base, ["adversarial", "random"]).solve()
    assert sm.semantics == "almost-sure"
    assert robot_turn_win(gm, ss.solve(gm.adversarial())) == adv
    assert adv <= robot_turn_win(gm, sm) <= rnd


def test_a_mix_is_checked_against_the_state_budget_with_three_turns():
    from sensynth.gridworld.domain import size_problem

    p = size_problem(width=1024, height=1024, num_obstacles=0, region_sizes=[50, 30], turns=3)
    assert p is not None and "3 turns" in p.message
    assert size_problem(width=1024, height=1024, num_obstacles=0, region_sizes=[50, 30]) is None


def test_a_mix_runs_and_tells_which_wumpus_moved():
    r = experiment.run(Scenario.from_text(MIX, source="mix.toml"))
    fig = r.figures()
    assert fig["semantics"] == "almost-sure" and fig["wumpus_moves"] == "mixed"
    assert fig["crashes"] == 0 and fig["dead_ends"] == 0 and fig["f_visits"] > 0
    # Two Wumpus turns per robot move.
    assert fig["environment_moves"] in (
        2 * fig["physical_actions"],
        2 * fig["physical_actions"] - 1,
    )
    said = {describe_step(r, i).split(":")[1].split(" moved")[0] for i in range(40)}
    assert {" Wumpus 0", " Wumpus 1", " robot"} <= said


# -- the random Wumpus example: lost against an adversary, won almost surely ----------------------


def test_the_example_scenario_run_visits_f(capsys):
    code, out, _ = run_cli(capsys, "run", str(RANDOM_WUMPUS), "--json")
    fig = json.loads(out)
    assert code == 0 and fig["semantics"] == "almost-sure" and fig["wumpus_moves"] == "random"
    assert fig["initial_winning"] and fig["f_visits"] > 0
    assert fig["crashes"] == 0 and fig["collisions"] == 0 and fig["dead_ends"] == 0
    code, out, _ = run_cli(capsys, "run", str(RANDOM_WUMPUS), "--wumpus-moves", "adversarial")
    assert code == 3 and "not winning" in out
    code, out, _ = run_cli(
        capsys, "run", str(RANDOM_WUMPUS), "--json", "--wumpus-moves", "adversarial"
    )
    fig = json.loads(out)
    assert code == 3 and fig["semantics"] == "sure" and not fig["initial_winning"]
    assert {"robot": [0, 0], "wumpus": [[3, 3]]} in fig["losing_initial"]
    code, out, _ = run_cli(capsys, "run", str(RANDOM_WUMPUS), "--steps", "50")
    assert code == 0 and "random Wumpus moves: almost-sure winning" in out


def test_the_example_scenario_verifies_almost_sure(capsys):
    code, out, _ = run_cli(capsys, "verify", str(RANDOM_WUMPUS), "--json", "--mode", "all")
    docs = json.loads(out)["modes"]
    assert code == 0 and [d["mode"] for d in docs] == ["paper", "rank", "greedy"]
    for d in docs:
        assert d["complete"] and d["dead_end_free"] and d["almost_sure"] is True, d


def test_wumpus_moves_random_wins_the_filled_square(capsys, tmp_path):
    """The paper's 7×7 world with the Wumpus on the whole square: lost, unless it is random."""
    path = tmp_path / "square.toml"
    path.write_text(Scenario.default(7, region="square").to_toml())
    code, out, _ = run_cli(capsys, "run", str(path), "--json", "--steps", "500")
    assert code == 3 and json.loads(out)["semantics"] == "sure"
    code, out, _ = run_cli(
        capsys, "run", str(path), "--json", "--steps", "500", "--wumpus-moves", "random"
    )
    fig = json.loads(out)
    assert code == 0 and fig["initial_winning"] and fig["semantics"] == "almost-sure"
    assert fig["f_visits"] > 0 and fig["crashes"] == 0
    # sensynth wumpus: the ring, winnable either way; the flag says which question.
    code, out, _ = run_cli(capsys, "wumpus", "--json", "--steps", "200", "--wumpus-moves", "random")
    fig = json.loads(out)
    assert code == 0 and fig["semantics"] == "almost-sure" and fig["wumpus_moves"] == "random"
    code, out, _ = run_cli(capsys, "wumpus", "--json", "--steps", "200")
    assert code == 0 and json.loads(out)["semantics"] == "sure"


def test_the_json_of_solve_sensors_and_export_says_its_semantics(capsys, tmp_path):
    code, out, _ = run_cli(capsys, "solve", str(TINY_GAME), "--json")
    assert code == 0 and json.loads(out)["semantics"] == "sure"
    # (A product's doomed random states have no moves, and a game file's random states must
    # move: the random Wumpus's product does not load back, so a small game stands in.)
    saved = tmp_path / "random_game.json"
    ss.save(coin_game(), saved)
    code, out, _ = run_cli(capsys, "solve", str(saved), "--json")
    doc = json.loads(out)
    assert code == 0 and doc["semantics"] == "almost-sure" and doc["initial_winning"]
    code, out, _ = run_cli(capsys, "solve", str(saved))
    assert code == 0 and "almost-sure winning" in out
    code, out, _ = run_cli(
        capsys, "sensors", str(RANDOM_WUMPUS), "--json", "--seeds", "1", "--steps", "100"
    )
    doc = json.loads(out)
    assert code == 0 and doc["semantics"] == "almost-sure" and doc["full_set_ok"]
    square = tmp_path / "square.toml"
    square.write_text(Scenario.default(7, region="square").to_toml())
    code, out, _ = run_cli(capsys, "sensors", str(square), "--json")
    assert code == 3 and json.loads(out) == {
        "initial_winning": False,
        "semantics": "sure",
        "losing_initial": json.loads(out)["losing_initial"],
    }
    c, py = tmp_path / "c.json", tmp_path / "c.py"
    code, out, _ = run_cli(
        capsys, "export", str(RANDOM_WUMPUS), "--controller", str(c), "--python", str(py), "--json"
    )
    assert code == 0 and json.loads(out)["semantics"] == "almost-sure"
    assert json.loads(c.read_text())["semantics"] == "almost-sure"
    r = subprocess.run(
        [sys.executable, "-I", "-S", "-c", "import runpy; print(runpy.run_path('c.py')['SEMANTICS'])"],
        capture_output=True, text=True, cwd=tmp_path, timeout=60,
    )  # fmt: skip
    assert r.returncode == 0 and r.stdout.strip() == "almost-sure", r.stderr


def test_the_noisy_rule_reports_its_semantics():
    sc = Scenario.load(RANDOM_WUMPUS).with_noise(false_positive=0.05).with_options(steps=300)
    r = experiment.run(sc)
    assert r.sim is not None
    fig = r.figures()
    assert fig["semantics"] == "almost-sure" and fig["risk_bound"] > 0
    rep = risk_report(r.sim.summary(), r.solution.semantics)
    assert rep["semantics"] == "almost-sure" and rep["steps"] == 300
    assert rep["crashes"] == fig["crashes"] and rep["risk_bound"] == pytest.approx(
        fig["risk_bound"]
    )
    assert rep["crash_rate_low"] - 1e-12 <= rep["crash_rate"] <= rep["crash_rate_high"]
