"""The belief-support shield: allow(B) against a reference, safety, queries and bad input."""

import os
import subprocess
import sys
from functools import cache

import numpy as np
import pytest

import sensynth as ss
from sensynth.gridworld import Scenario


def hidden_bit_game() -> ss.Game:
    """Two system states that look alike; the safe action depends on a hidden bit.

    bit0 --L--> good, bit0 --R--> bad, bit1 the other way round; good (accepting) lets the
    environment pick the next bit; bad is doomed. allow({bit0, bit1}) is empty: only sensing
    ``bit`` makes a move safe.
    """
    return ss.Game.explicit(
        owner=[1, 1, 2, 2],
        accepting=[2],
        src=[0, 0, 1, 1, 2, 2, 3],
        action=["L", "R", "L", "R", "x", "y", "x"],
        dst=[2, 3, 3, 2, 0, 1, 3],
        sys_actions=["L", "R"],
        env_actions=["x", "y"],
        initial=[0, 1],
        obs=[0, 0, 1, 2],
        sensors=[ss.Sensor("bit", [1])],
        state_names=["bit0", "bit1", "good", "bad"],
        doomed=[3],
    )


@cache
def wumpus() -> tuple[ss.Game, ss.Solution]:
    return Scenario.default(7).solve()


def reference_allow(sol: ss.Solution, belief) -> list[str]:
    """allow(B) = ∩ allow(q), from the solution's per-state allow (a slow independent oracle)."""
    sets = [set(sol.allow(int(q))) for q in belief]
    common = set.intersection(*sets) if sets else set()
    return [a for a in sol.game.sys_actions if a in common]


def test_hidden_bit_needs_the_query():
    game = hidden_bit_game()
    sh = ss.Shield(game)
    sh.reset(0)
    assert sh.allowed() == [] and sh.allowed_ids() == ()
    assert sh.query() == "bit"
    assert sh.useful_sensors() == ["bit"]
    assert sh.action_mask().tolist() == [0, 0, 1]
    assert sh.action_mask().dtype == np.int8
    sh.observe_sensing("bit", True)
    assert sh.belief.tolist() == [1]
    assert sh.allowed() == ["R"] and sh.is_safe("R") and not sh.is_safe(0)
    assert sh.query() is None  # nothing to restore
    assert sh.useful_sensors() == []  # a singleton is not split
    sh.observe_action("R", 1)
    assert sh.belief.tolist() == [2]
    sh.observe_env(0)
    assert sh.belief.tolist() == [0, 1]


def test_allowed_matches_the_reference_and_keeps_the_play_in_win():
    """A random agent that plays only allowed actions (and random useful sensors) on the Wumpus.

    At every system turn allowed() equals ∩ allow(q) over the belief, the true state is in the
    belief, and the true state never leaves Win₁.
    """
    game, sol = wumpus()
    rng = np.random.default_rng(3)
    win = sol.win
    sensors = game.sensor_names
    truth = {n: game.sensor_truth(n) for n in sensors}
    checked = 0
    for episode in range(20):
        sh = ss.Shield(game, sol)
        q = int(game.initial[rng.integers(len(game.initial))])
        sh.reset(int(game.obs[q]))
        for _ in range(120):
            assert q in sh.belief and win[q]
            if game.owner[q] == ss.Player.SYSTEM:
                allowed = sh.allowed()
                assert allowed == reference_allow(sol, sh.belief)
                checked += 1
                useful = sh.useful_sensors()
                if useful and (not allowed or rng.random() < 0.5):
                    s = useful[rng.integers(len(useful))]
                    sh.observe_sensing(s, bool(truth[s][q]))
                    continue
                assert allowed, f"episode {episode}: empty allow(B) with nothing to sense"
                a = allowed[rng.integers(len(allowed))]
                q = game.successor(q, a)
                sh.observe_action(a, int(game.obs[q]))
            else:
                acts = game.action_names(q)
                q = game.successor(q, acts[rng.integers(len(acts))])
                sh.observe_env(int(game.obs[q]))
    assert checked > 500


def test_action_mask_is_allow_and_the_splitting_sensors():
    game, sol = wumpus()
    sh = ss.Shield(game, sol)
    sh.reset(int(game.obs[game.initial[0]]))
    b = sh.belief
    m = sh.action_mask()
    a = len(game.sys_actions)
    assert [game.sys_actions[i] for i in np.flatnonzero(m[:a])] == reference_allow(sol, b)
    for i, name in enumerate(game.sensor_names):
        t = game.sensor_truth(name)[b]
        splits = bool(t.any() and not t.all()) and bool(game.sensor_enabled(name)[b].all())
        assert m[a + i] == splits, name
    m[:] = 0  # a copy: the shield's cached mask is untouched
    assert sh.action_mask().any()


def test_query_is_f_s_where_allow_is_empty():
    game = hidden_bit_game()
    sh = ss.Shield(game, mode="rank")
    sh.reset(0)
    planner = ss.Planner(game, sh.solution, mode="rank")
    assert sh.query() == planner.sensing_depth(sh.belief)[0]


def test_a_losing_initial_belief_allows_nothing_and_has_no_query():
    game = ss.Game.explicit(
        owner=[1, 1, 2],
        accepting=[2],
        src=[0, 1, 2],
        action=["a", "a", "x"],
        dst=[2, 1, 0],
        sys_actions=["a"],
        env_actions=["x"],
        initial=[0, 1],
        obs=[0, 0, 1],
    )
    sh = ss.Shield(game)
    sh.reset(0)  # the planner would refuse this belief; the shield tracks it
    assert sh.belief.tolist() == [0, 1]
    assert sh.allowed() == [] and sh.query() is None


def test_a_solution_of_another_game_is_refused():
    with pytest.raises(ss.InvalidArgumentError):
        ss.Shield(hidden_bit_game(), ss.solve(hidden_bit_game()))


@pytest.mark.parametrize(
    "call, exc, fragment",
    [
        (lambda sh: sh.reset("0"), ss.InvalidArgumentError, "reset(): obs must be"),
        (lambda sh: sh.reset(True), ss.InvalidArgumentError, "reset(): obs must be"),
        (lambda sh: sh.reset(1), ss.ObservationError, "no initial state has observation 1"),
        (
            lambda sh: sh.observe_action("Z", 1),
            ss.InvalidArgumentError,
            "unknown system action 'Z'",
        ),
        (
            lambda sh: sh.observe_action(7, 1),
            ss.InvalidArgumentError,
            "action id 7 is out of range",
        ),
        (lambda sh: sh.observe_action(1.0, 1), ss.InvalidArgumentError, "expected an action name"),
        (lambda sh: sh.observe_action("L", 0), ss.ObservationError, "impossible"),
        (
            lambda sh: sh.observe_sensing("nose", True),
            ss.InvalidArgumentError,
            "unknown sensor 'nose'",
        ),
        (lambda sh: sh.observe_sensing(3, True), ss.InvalidArgumentError, "sensor index 3"),
        (lambda sh: sh.observe_sensing("bit", 1), ss.InvalidArgumentError, "must be a bool"),
        (lambda sh: sh.observe_env(1), ss.InvalidArgumentError, "not"),
        (lambda sh: sh.is_safe("Z"), ss.InvalidArgumentError, "is_safe(): unknown system action"),
        (lambda sh: sh.is_enabled("Z"), ss.InvalidArgumentError, "is_enabled(): unknown sensor"),
    ],
)
def test_bad_input(call, exc, fragment):
    sh = ss.Shield(hidden_bit_game())
    sh.reset(0)
    with pytest.raises(exc) as e:
        call(sh)
    assert fragment in str(e.value)
    sh.observe_sensing("bit", False)  # the refused call left the shield usable
    assert sh.allowed() == ["L"]


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        ({"game": "g"}, "Shield(): game: expected a Game"),
        ({"mode": "bold"}, "unknown progress mode"),
    ],
)
def test_bad_construction(kwargs, fragment):
    args = {"game": hidden_bit_game()} | kwargs
    with pytest.raises(ss.InvalidArgumentError) as e:
        ss.Shield(args.pop("game"), **args)
    assert fragment in str(e.value)


def test_calls_before_reset_say_so():
    sh = ss.Shield(hidden_bit_game())
    with pytest.raises(ss.InvalidArgumentError, match="reset"):
        sh.allowed()


_BLOCK_GYMNASIUM = (
    "import sys\n"
    "class Block:\n"
    "    def find_spec(self, name, path=None, target=None):\n"
    "        if name == 'gymnasium' or name.startswith('gymnasium.'):\n"
    "            raise ImportError('blocked for the test')\n"
    "sys.meta_path.insert(0, Block())\n"
)


def test_sensynth_imports_without_gymnasium():
    code = _BLOCK_GYMNASIUM + (
        "import sensynth\n"
        "assert 'gymnasium' not in sys.modules\n"
        "print(sensynth.Shield.__name__)\n"
        "try:\n"
        "    import sensynth.envs\n"
        "except ImportError as e:\n"
        "    print(e)\n"
    )
    r = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        # The interpreter running the tests has sensynth installed (editable or not).
        env=dict(os.environ),
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    assert "Shield" in r.stdout
    assert "pip install 'sensynth[gym]'" in r.stdout


def test_the_shield_says_its_semantics():
    game, sol = wumpus()
    s = ss.Shield(game, sol)
    assert s.semantics == sol.semantics == "sure" and "semantics='sure'" in repr(s)
    # A random Wumpus: the shield keeps the play in the almost-sure region.
    rs = Scenario.default(7).with_wumpus_moves("random")
    rgame, rsol = rs.solve()
    r = ss.Shield(rgame, rsol)
    assert r.semantics == rsol.semantics == "almost-sure" and "semantics='almost-sure'" in repr(r)
    assert r.solution is rsol
    # On the 5×5 square the adversarial Wumpus wins: its shield allows nothing at the start,
    # the random one's allows moves (the initial belief is almost surely winning).
    sq = Scenario.default(7, region="square")
    shields = {m: ss.Shield(*sq.with_wumpus_moves(m).solve()) for m in ("adversarial", "random")}
    for m, sh in shields.items():
        game = sh.game
        sh.reset(int(game.obs[game.initial[0]]))
        assert (sh.allowed() != [] or sh.query() is not None) == (m == "random")
