"""Noisy and delayed sensors: zero noise is today's planner, the crash rate against an exact
Markov-chain computation, validation of error models, the scenario keys."""

from __future__ import annotations

import json
from functools import cache

import numpy as np
import pytest

import sensynth as ss
from sensynth import _core
from sensynth.errors import InvalidArgumentError, ModelError
from sensynth.game import Game, Player
from sensynth.gridworld import Scenario
from sensynth.noisy import error_models, wilson_interval
from sensynth.planner import Planner
from sensynth.sim import simulate


def _key(r: ss.SimulationResult) -> tuple:
    return (
        r.kind.tolist(),
        r.action.tolist(),
        r.value.tolist(),
        r.state.tolist(),
        r.belief_size.tolist(),
        r.fallback.tolist(),
        r.stopped,
        r.initial_state,
    )


@pytest.mark.parametrize("mode", ["paper", "rank", "greedy"])
@pytest.mark.parametrize(
    "scenario",
    [Scenario.default(7), Scenario.default(5), Scenario.default(8, wumpuses=2)],
    ids=["wumpus7", "wumpus5", "two-wumpus8"],
)
def test_zero_noise_is_todays_planner(mode: str, scenario: Scenario) -> None:
    """Rates 0 and no delay: every trace equals the exact planner's, seed for seed, whether
    the zero models are declared or the weighted rule is forced on with δ = 0."""
    game, sol = scenario.solve()
    zero = game.with_sensor_errors(false_positive=0.0, false_negative=0.0, delay=0)
    assert not zero.is_noisy and len(zero.sensor_errors) == len(game.sensor_names)
    sensed = 0
    for seed in range(3):
        a = simulate(game, sol, steps=400, seed=seed, mode=mode)
        b = simulate(zero, sol, steps=400, seed=seed, mode=mode)
        forced = Planner(
            game, sol, mode=mode, seed=seed, risk=0.0, reading_budget=2**32 - 1, force_noisy=True
        )
        assert forced.is_noisy
        c = simulate(game, sol, steps=400, seed=seed, planner=forced)
        assert _key(a) == _key(b) == _key(c)
        assert c.risk_bound == 0.0 and len(c.crash_steps) == 0
        sensed += int((a.kind == 0).sum())
    assert sensed > 0


def test_noise_changes_runs_and_books_risk() -> None:
    game, sol = Scenario.default(7).solve()
    noisy = game.with_sensor_errors(false_positive=0.05, false_negative=0.05)
    assert noisy.is_noisy
    r = simulate(noisy, sol, steps=500, seed=1, risk=1e-2)
    s = r.summary()
    assert s["readings"] > 0 and s["risk_bound"] > 0
    assert s["risk_spent"] <= s["risk_bound"] + 1e-12
    decisions = int((r.kind == 1).sum())
    assert s["risk_bound"] == pytest.approx(1e-2 * decisions) or s["noisy_fallbacks"] > 0


# -- the exact crash probability of a small closed loop -------------------------------------

FP, FN, RISK, BUDGET, T = 0.2, 0.1, 0.15, 5, 14


def _door_game(delay: int = 0) -> Game:
    """A hidden bit h (states s0, s1, one observation): the action a_h is safe, a_(1-h)
    crashes (doomed state bad); after a safe action the environment redraws h uniformly.
    The sensor 'h' tells h with false-positive FP and false-negative FN."""
    # states: 0 = s0, 1 = s1 (system), 2 = ok, 3 = bad (environment)
    sysp, envp = int(Player.SYSTEM), int(Player.ENVIRONMENT)
    g = Game.explicit(
        owner=[sysp, sysp, envp, envp],
        accepting=[False, False, True, False],
        src=[0, 0, 1, 1, 2, 2, 3],
        action=[0, 1, 0, 1, 0, 1, 0],
        dst=[2, 3, 3, 2, 0, 1, 3],
        sys_actions=["a0", "a1"],
        env_actions=["r0", "r1"],
        initial=[0, 1],
        obs=[0, 0, 1, 2],
        sensors=[ss.Sensor("h", truth=np.array([False, True, False, False]))],
        doomed=[False, False, False, True],
    )
    return g.with_sensor_errors(false_positive=FP, false_negative=FN, delay=delay)


def _posterior(n1: int, n0: int) -> tuple[float, float]:
    """(π(s0), π(s1)) after n1 answers 1 and n0 answers 0 from the uniform prior."""
    w0 = FP**n1 * (1 - FP) ** n0
    w1 = (1 - FN) ** n1 * FN**n0
    return w0 / (w0 + w1), w1 / (w0 + w1)


def _rule(n1: int, n0: int, r: int) -> str:
    """The decision rule written directly for this game: 'a0', 'a1' or 'sense'."""
    p0, p1 = _posterior(n1, n0)
    top = 0 if p0 >= p1 else 1  # ties by state id
    if max(p0, p1) >= 1 - RISK:
        return f"a{top}"  # the credible set is one state: f_P is its WS action
    if r < BUDGET:
        return "sense"  # f_S on {s0, s1}: the only sensor
    return f"a{top}"  # fallback: f_P on the heaviest state


@cache
def _crash(q: int, n1: int, n0: int, r: int, t: int) -> float:
    """P(a crash within steps t+1..T) from true state q (0, 1 system; 2 ok) and counts."""
    if t >= T:
        return 0.0
    if q == 2:  # the environment redraws h: the belief resets to uniform
        return 0.5 * _crash(0, 0, 0, 0, t + 1) + 0.5 * _crash(1, 0, 0, 0, t + 1)
    d = _rule(n1, n0, r)
    if d == "sense":
        p1 = (1 - FN) if q == 1 else FP
        return p1 * _crash(q, n1 + 1, n0, r + 1, t + 1) + (1 - p1) * _crash(
            q, n1, n0 + 1, r + 1, t + 1
        )
    return 0.0 + _crash(2, 0, 0, 0, t + 1) if d == f"a{q}" else 1.0


def test_crash_rate_matches_the_exact_markov_chain() -> None:
    """The simulated probability of a crash within T steps lies in the 99.9% interval of the
    exact one, computed by dynamic programming over (true state, answer counts, readings)."""
    exact = 0.5 * _crash(0, 0, 0, 0, 0) + 0.5 * _crash(1, 0, 0, 0, 0)
    game = _door_game()
    sol = ss.solve(game)
    runs = 4000
    crashed = 0
    for seed in range(runs):
        r = simulate(game, sol, steps=T, seed=seed, risk=RISK, reading_budget=BUDGET)
        crashed += int(len(r.crash_steps) > 0)
    lo, hi = wilson_interval(crashed, runs, z=3.29)
    assert lo <= exact <= hi, (crashed / runs, exact)
    # The union bound holds with room: one decision per two steps at most.
    assert exact <= RISK * T


def test_the_rule_takes_its_decisions_on_the_posterior() -> None:
    """Planner decisions on the door game equal the directly written rule, state by state."""
    game = _door_game()
    sol = ss.solve(game)
    for n1 in range(4):
        for n0 in range(4):
            p = Planner(game, sol, risk=RISK, reading_budget=BUDGET, seed=0)
            p.set_posterior([0, 1], list(_posterior(n1, n0)))
            d = p.decide()
            want = _rule(n1, n0, 0)
            got = "sense" if isinstance(d, ss.Sense) else d.action
            assert got == want, (n1, n0)


def test_late_answers_through_the_api() -> None:
    game = _door_game(delay=1)
    sol = ss.solve(game)
    p = Planner(game, sol, risk=RISK)
    p.reset(0)
    d = p.decide()
    assert isinstance(d, ss.Sense)
    assert p.pending == [("h", 0)]
    # Waiting: the credible set {s0, s1} has no safe action, so the rule falls back.
    with pytest.raises(InvalidArgumentError, match="late"):
        p.sensed("h", True, age=3)
    r = simulate(game, sol, steps=200, seed=2, risk=RISK)
    assert r.late_answers > 0


# -- validation -------------------------------------------------------------------------------


def test_error_models_are_validated() -> None:
    game = _door_game(0)
    with pytest.raises(InvalidArgumentError, match=r"not in \[0, 1\)"):
        game.with_sensor_errors(false_positive=1.0)
    with pytest.raises(InvalidArgumentError, match="below 1"):
        game.with_sensor_errors(false_positive=0.6, false_negative=0.4)
    with pytest.raises(InvalidArgumentError, match=r"unknown sensor 'hh'.*known: h"):
        game.with_sensor_errors(overrides={"hh": {"false_positive": 0.1}})
    with pytest.raises(InvalidArgumentError, match="unknown key 'false_postive'"):
        game.with_sensor_errors(overrides={"h": {"false_postive": 0.1}})
    with pytest.raises(InvalidArgumentError, match="sums to"):
        game.with_sensor_errors(overrides={"h": {"likelihood": np.full((4, 2), 0.6)}})
    with pytest.raises(InvalidArgumentError, match="delay"):
        game.with_sensor_errors(delay=1000)
    with pytest.raises(InvalidArgumentError, match="risk"):
        Planner(game, ss.solve(game), risk=1.5)
    ok = game.with_sensor_errors(
        overrides={"h": {"likelihood": np.array([[0.7, 0.2, 0.1]] * 2 + [[1.0, 0, 0]] * 2)}}
    )
    assert ok.sensor_errors[0]["answers"] == 3
    assert [m.false_positive for m in error_models(["x", "y"], false_positive=0.1)] == [0.1] * 2


def test_scenario_keys(tmp_path) -> None:
    base = Scenario.default(7).to_toml()
    text = base.replace(
        "[task]", "[sensors.overrides]\nsmell_3_3 = { false_positive = 0.1, delay = 1 }\n\n[task]"
    ).replace('cells = "all"', 'cells = "all"\nfalse_positive = 0.02\nfalse_negative = 0.01')
    sc = Scenario.from_text(text, source="n.toml")
    assert sc.noise.false_positive == 0.02 and sc.noise.overrides[0][0] == "smell_3_3"
    assert Scenario.from_text(sc.to_toml(), source="n.toml") == sc
    game = sc.game()
    errs = game.sensor_errors
    i = game.sensor_names.index("smell_3_3")
    assert errs[i]["delay"] == 1 and errs[i]["false_positive"] == 0.1
    assert errs[0]["false_negative"] == 0.01
    with pytest.raises(ModelError, match="did you mean 'smell_3_3'"):
        Scenario.from_text(text.replace("smell_3_3 =", "smel_3_3 ="), source="n.toml")
    with pytest.raises(ModelError, match="below 1"):
        Scenario.from_text(text.replace("false_negative = 0.01", "false_negative = 0.99"))


def test_json_game_format_keeps_error_models(tmp_path) -> None:
    game = _door_game(delay=2)
    path = tmp_path / "door.json"
    ss.save(game, path)
    back = ss.load(path)
    assert back.sensor_errors == game.sensor_errors
    text = path.read_text().replace('"delay": 2', '"delay": 99')
    path.write_text(text)
    with pytest.raises(ss.SensynthError, match="delay"):
        ss.load(path)


# -- delays count rounds ----------------------------------------------------------------------


def _replay(game: Game, sol: ss.Solution, r: ss.SimulationResult, *, shift: int, **kw) -> bool:
    """Replay trace ``r`` through a fresh planner with the reference delay semantics — the
    answer of a query made at the system turn of round t is reported at the system turn of
    round t + d (+ ``shift``), before its first decision — and check that every decision is
    the trace's. A round is one system action and the environment's moves after it."""
    p = Planner(game, sol, seed=kw["seed"], risk=kw["risk"])
    p.reset(state=r.initial_state)
    names, acts, obs = game.sensor_names, game.sys_actions, game.obs
    delays = [e["delay"] for e in game.sensor_errors]
    rounds, late, turn = 0, [], True
    for i in range(r.steps):
        k, a = int(r.kind[i]), int(r.action[i])
        if k != 2 and turn:
            for item in [x for x in late if x[0] <= rounds]:
                late.remove(item)
                p.sensed(names[item[1]], int(item[2]), age=rounds - item[3])
            turn = False
        if k == 2:
            p.env_moved(int(obs[r.state[i]]))
            turn = True
            continue
        d = p.decide()
        if k == 0:
            if not isinstance(d, ss.Sense) or d.sensor != names[a]:
                return False
            if delays[a] == 0:
                p.sensed(names[a], int(r.answer[i]))
            else:
                late.append((rounds + delays[a] + shift, a, int(r.answer[i]), rounds))
        else:
            if not isinstance(d, ss.Act) or d.action != acts[a]:
                return False
            p.acted(acts[a], int(obs[r.state[i]]))
            rounds += 1
            turn = True
    return True


@pytest.mark.parametrize("delay", [1, 2])
def test_late_answers_arrive_d_rounds_after_the_query(delay: int) -> None:
    """The simulator hands a d-late answer to the planner at the system turn d rounds after
    its query: a replay with exactly that timing reproduces every decision of the trace, and
    a replay one round early or late does not (on some seed)."""
    game, sol = Scenario.default(5).solve()
    g = game.with_sensor_errors(false_positive=0.02, false_negative=0.02, delay=delay)
    off = 0
    for seed in range(4):
        kw = {"seed": seed, "risk": 1e-2}
        r = simulate(g, sol, steps=300, **kw)
        assert r.late_answers > 0
        assert _replay(g, sol, r, shift=0, **kw), seed
        off += int(not _replay(g, sol, r, shift=1, **kw))
        if delay > 1:
            off += int(not _replay(g, sol, r, shift=-1, **kw))
    assert off > 0


def test_delays_one_and_two_differ() -> None:
    """d = 1 and d = 2 are different runs (the second answer comes a round later)."""
    game, sol = Scenario.default(7).solve()
    runs = [
        [
            _key(simulate(game.with_sensor_errors(delay=d), sol, steps=400, seed=s, risk=1e-3))
            for s in range(3)
        ]
        for d in (1, 2)
    ]
    assert runs[0] != runs[1]


def test_pending_ages_count_rounds() -> None:
    game = _door_game(delay=2)
    sol = ss.solve(game)
    p = Planner(game, sol, risk=RISK)
    p.reset(0)
    asked = 0
    d = p.decide()
    while isinstance(d, ss.Sense):  # a batch: the noisy sensor is asked several times
        asked += 1
        d = p.decide()
    assert asked >= 1 and p.pending == [("h", 0)] * asked
    p.acted(d.action, int(game.obs[2 if d.action == "a0" else 3]))
    assert p.pending == [("h", 1)] * asked  # one system action: one round


# -- likelihood tables in files ---------------------------------------------------------------

ROWS = [[0.7, 0.2, 0.1], [0.1, 0.3, 0.6]]


def test_json_likelihood_tables_round_trip(tmp_path) -> None:
    """A three-answer table keyed by the truth loads as that per-state table, and saves back."""
    game = _door_game(0)
    path = tmp_path / "door.json"
    ss.save(game, path)
    doc = json.loads(path.read_text())
    doc["sensors"][0].pop("false_positive")
    doc["sensors"][0].pop("false_negative")
    doc["sensors"][0]["likelihood"] = ROWS
    doc["sensors"][0]["delay"] = 1
    path.write_text(json.dumps(doc))
    g = ss.load(path)
    err = g.sensor_errors[0]
    assert err["answers"] == 3 and err["delay"] == 1
    truth = g.sensor_truth("h")
    for q in range(g.num_states):
        for j in range(3):
            want = ROWS[int(truth[q])][j]
            assert _core.sensor_likelihood(g.core, 0, q, j) == pytest.approx(want)
    ss.save(g, tmp_path / "back.json")
    assert json.loads((tmp_path / "back.json").read_text())["sensors"][0]["likelihood"] == ROWS
    assert ss.load(tmp_path / "back.json").sensor_errors == g.sensor_errors


@pytest.mark.parametrize(
    ("rows", "message"),
    [
        ([[0.5, 0.5]], "expected two rows"),
        ([[0.5, 0.5], [0.2, 0.3, 0.5]], "one length k"),
        ([[0.5, 0.6], [0.5, 0.5]], "row for false sums to 1.1"),
        ([[1.5, -0.5], [0.5, 0.5]], "not a probability"),
        ([[1.0], [1.0]], "1 answers"),
    ],
)
def test_json_likelihood_errors(tmp_path, rows, message) -> None:
    path = tmp_path / "door.json"
    ss.save(_door_game(0), path)
    doc = json.loads(path.read_text())
    doc["sensors"][0].pop("false_positive")
    doc["sensors"][0].pop("false_negative")
    doc["sensors"][0]["likelihood"] = rows
    path.write_text(json.dumps(doc))
    with pytest.raises(ss.FormatError, match=message) as e:
        ss.load(path)
    assert "\n" not in str(e.value) and "sensors" in str(e.value)
    doc["sensors"][0]["false_positive"] = 0.1
    doc["sensors"][0]["likelihood"] = ROWS
    path.write_text(json.dumps(doc))
    with pytest.raises(ss.FormatError, match="either"):
        ss.load(path)


def test_scenario_likelihood_tables() -> None:
    base = Scenario.default(5).to_toml()
    text = base.replace(
        "[task]",
        "[sensors.overrides]\nsmell_1_1 = { likelihood = [[0.9, 0.1], [0.2, 0.8]], delay = 2 }"
        "\n\n[task]",
    ).replace('cells = "all"', 'cells = "all"\nlikelihood = [[0.95, 0.05], [0.1, 0.9]]')
    sc = Scenario.from_text(text, source="n.toml")
    assert sc.noise.likelihood == ((0.95, 0.05), (0.1, 0.9))
    assert Scenario.from_text(sc.to_toml(), source="n.toml") == sc
    game = sc.game()
    i = game.sensor_names.index("smell_1_1")
    truth = game.sensor_truth("smell_1_1")
    q1, q0 = int(np.flatnonzero(truth)[0]), int(np.flatnonzero(~truth)[0])
    assert _core.sensor_likelihood(game.core, i, q1, 1) == pytest.approx(0.8)
    assert _core.sensor_likelihood(game.core, i, q0, 1) == pytest.approx(0.1)
    assert _core.sensor_likelihood(game.core, 0, q0, 1) == pytest.approx(0.05)
    assert game.sensor_errors[i]["delay"] == 2
    # Rates from the table: the same posterior law as the equivalent rates.
    rated = Scenario.default(5).game().with_sensor_errors(false_positive=0.05, false_negative=0.1)
    assert _core.sensor_likelihood(rated.core, 0, q0, 1) == pytest.approx(0.05)
    with pytest.raises(ModelError, match=r"sensors\.likelihood.*sums to") as e:
        Scenario.from_text(text.replace("[0.1, 0.9]]\n", "[0.1, 0.8]]\n"), source="n.toml")
    assert "\n" not in str(e.value)
    with pytest.raises(ModelError, match="either"):
        Scenario.from_text(
            text.replace("{ likelihood", "{ false_positive = 0.1, likelihood"),
            source="n.toml",
        )
