"""The Gymnasium environments and the shield wrapper."""

from functools import cache
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import sensynth as ss
from sensynth.envs import WUMPUS_ID, GameEnv, ShieldWrapper, WumpusEnv
from sensynth.gridworld import Scenario
from test_shield import hidden_bit_game

SCENARIO = Path(__file__).parent.parent / "python/sensynth/gridworld/scenarios/wumpus7.toml"


@cache
def wumpus() -> tuple[ss.Game, ss.Solution]:
    return Scenario.default(7).solve()


def random_episodes(env, episodes, *, seed=0):
    """A uniformly random agent: (crashes, steps, return, interventions) over the episodes."""
    rng = np.random.default_rng(seed)
    crashes = steps = interventions = 0
    ret = 0.0
    for ep in range(episodes):
        env.reset(seed=ep)
        while True:
            _, r, term, trunc, info = env.step(int(rng.integers(env.action_space.n)))
            steps += 1
            ret += float(r)
            if term or trunc:
                crashes += info["crash"]
                interventions += info.get("shield_interventions", 0)
                break
    return crashes, steps, ret, interventions


# -- conformance ----------------------------------------------------------------------------


def test_check_env_on_an_explicit_game():
    """check_env with every render mode: the game is registered for the test to have a spec."""
    game = hidden_bit_game()
    gym.register(id="sensynth-test/HiddenBit-v0", entry_point=lambda **kw: GameEnv(game, **kw))
    try:
        for mode in (None, "ansi", "rgb_array"):
            env = gym.make("sensynth-test/HiddenBit-v0", render_mode=mode, max_steps=50)
            check_env(env.unwrapped)
    finally:
        del gym.registry["sensynth-test/HiddenBit-v0"]


@pytest.mark.parametrize("mode", [None, "ansi", "rgb_array"])
def test_check_env_on_the_registered_wumpus(mode):
    env = gym.make(WUMPUS_ID, render_mode=mode)
    assert isinstance(env.unwrapped, WumpusEnv)
    check_env(env.unwrapped)


def test_make_with_the_module_prefix_and_keywords():
    env = gym.make("sensynth.envs:sensynth/Wumpus-v0", size=5, env_policy="adversarial")
    base = env.unwrapped
    assert base.scenario.world.width == 5 and base.env_policy_name == "adversarial"
    env = gym.make(WUMPUS_ID, scenario=str(SCENARIO), mode="rank", max_steps=3)
    assert env.unwrapped.shield.mode == "rank"
    env.reset(seed=0)
    ends = [env.step(8)[3] for _ in range(3)]  # smell_0_0 three times
    assert ends == [False, False, True]


# -- spaces, encoding, steps ----------------------------------------------------------------


def test_spaces_and_action_encoding():
    env = WumpusEnv()
    game = env.game
    a, s = len(game.sys_actions), len(game.sensor_names)
    assert env.action_space == gym.spaces.Discrete(a + s)
    assert env.observation_space == gym.spaces.Discrete(int(game.obs.max()) + 1)
    assert env.action_names[:a] == game.sys_actions == ["N", "NE", "E", "SE", "S", "SW", "W", "NW"]
    assert env.action_names[a:] == game.sensor_names
    obs, info = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    assert set(info) == {
        "action_mask",
        "sensing_answer",
        "observations",
        "belief_size",
        "applied",
        "crash",
        "end_reason",
        "semantics",
    }
    assert info["semantics"] == "sure" == env.shield.semantics
    assert info["action_mask"].dtype == np.int8 and info["action_mask"].shape == (a + s,)


def test_a_sensing_step_answers_at_the_true_state_and_moves_nothing():
    env = WumpusEnv()
    obs, info = env.reset(seed=2)
    q = env.state
    a = env.action_names.index("smell_2_2")
    obs2, r, term, trunc, info2 = env.step(a)
    assert env.state == q and obs2 == obs and r == 0.0 and not term and not trunc
    assert info2["sensing_answer"] == bool(env.game.sensor_truth("smell_2_2")[q])
    assert info2["observations"] == [] and info2["applied"]
    assert info2["belief_size"] < info["belief_size"]
    assert q in env.shield.belief


def test_a_physical_step_lets_the_environment_reply():
    env = WumpusEnv()
    obs, _ = env.reset(seed=0)
    obs2, _, _, _, info = env.step(env.action_names.index("N"))
    assert len(info["observations"]) == 2 and info["observations"][-1] == obs2
    assert env.game.owner[env.state] == ss.Player.SYSTEM
    assert info["sensing_answer"] is None


def test_a_disabled_action_changes_nothing():
    env = WumpusEnv()
    obs, info = env.reset(seed=0)  # the robot starts in the south-west corner
    q = env.state
    obs2, r, term, _, info2 = env.step(env.action_names.index("S"))
    assert env.state == q and obs2 == obs and not info2["applied"] and not term
    assert info2["belief_size"] == info["belief_size"]


def test_the_mask_is_the_shields_and_the_belief_holds_the_true_state():
    game, sol = wumpus()
    env = GameEnv(game, sol, max_steps=300)
    rng = np.random.default_rng(5)
    _, info = env.reset(seed=5)
    ref = ss.Shield(game, sol)
    ref.reset(info["observations"][0])
    for _ in range(300):
        assert env.state in env.shield.belief
        np.testing.assert_array_equal(info["action_mask"], ref.action_mask())
        mask = info["action_mask"]
        a = int(rng.choice(np.flatnonzero(mask))) if mask.any() else 0
        _, _, term, trunc, info = env.step(a)
        if a < env.num_actions:
            ref.observe_action(a, info["observations"][0])
            for o in info["observations"][1:]:
                ref.observe_env(o)
        elif info["sensing_answer"] is not None:
            ref.observe_sensing(a - env.num_actions, info["sensing_answer"])
        assert not info["crash"]  # the masked agent is shielded
        if term or trunc:
            break


def test_reset_and_steps_are_deterministic_under_a_seed():
    def trace(seed):
        env = WumpusEnv(env_policy="uniform")
        env.reset(seed=seed)
        rng = np.random.default_rng(0)
        out = []
        for _ in range(60):
            obs, r, term, trunc, info = env.step(int(rng.integers(env.action_space.n)))
            out.append((obs, r, env.state))
            if term or trunc:
                break
        return out

    assert trace(11) == trace(11)
    assert trace(11) != trace(12)


# -- reward and termination -----------------------------------------------------------------


def test_the_reward_counts_landings_in_f():
    game = hidden_bit_game()
    env = GameEnv(game, max_steps=50)
    env.reset(seed=0, options={"state": 0})
    _, r, term, _, info = env.step(0)  # L from bit0: into "good" (F), then the env moves on
    assert r == 1.0 and not term and info["observations"][0] == 1
    env.reset(seed=0, options={"state": 0})
    _, r, term, _, info = env.step(1)  # R from bit0: into "bad", doomed
    assert r == 0.0 and term and info["end_reason"] == "doomed"


def test_a_reward_function_replaces_the_count():
    calls = []

    def reward(state, action, next_state):
        calls.append((state, action, next_state))
        return -1

    env = GameEnv(hidden_bit_game(), reward_fn=reward)
    env.reset(seed=0, options={"state": 1})
    _, r, *_ = env.step(2)  # sense "bit"
    assert r == -1.0 and calls == [(1, 2, 1)]


def test_a_crash_terminates():
    env = WumpusEnv()
    env.reset(seed=0)
    game = env.game
    # Walk the robot onto the true Wumpus cell by peeking at the true state (a test only).
    world = env.scenario.world
    for _ in range(200):
        _, rc, wc = world.decode(np.array([game.arena_state[env.state]]))
        d = np.sign(wc[0][0] - rc[0])
        name = {
            (0, 1): "N",
            (1, 1): "NE",
            (1, 0): "E",
            (1, -1): "SE",
            (0, -1): "S",
            (-1, -1): "SW",
            (-1, 0): "W",
            (-1, 1): "NW",
        }[tuple(int(v) for v in d)]
        _, _, term, _, info = env.step(env.action_names.index(name))
        if term:
            break
    assert term and info["crash"] and info["end_reason"] == "crash"
    with pytest.raises(ss.InvalidArgumentError, match="the episode has ended"):
        env.step(0)


def test_truncation_at_max_steps():
    env = WumpusEnv(max_steps=2)
    env.reset(seed=0)
    assert env.step(8)[3] is False
    assert env.step(8)[3] is True


def test_env_policies():
    game, sol = wumpus()
    seen = []

    def first(q):
        seen.append(q)
        return int(game.edges()[1][game.offsets[q]])

    env = GameEnv(game, sol, env_policy=first)
    env.reset(seed=0)
    env.step(0)
    assert seen and game.owner[seen[0]] == ss.Player.ENVIRONMENT
    scores = np.zeros(game.num_states, dtype=np.int64)
    GameEnv(game, sol, env_policy=scores).reset(seed=0)
    env = GameEnv(game, sol, env_policy=lambda q: None)
    env.reset(seed=0)
    *_, term, _, info = env.step(0)
    assert term and info["end_reason"] == "the environment stopped"
    env = GameEnv(game, sol, env_policy=lambda q: 99)
    env.reset(seed=0)
    with pytest.raises(ss.InvalidArgumentError, match="env_policy returned 99"):
        env.step(0)


def test_the_adversarial_wumpus_closes_in():
    """Greedy on the distance: after the robot's move the Wumpus never moves away from it."""
    env = WumpusEnv(env_policy="adversarial")
    world, game = env.scenario.world, env.game
    env.reset(seed=3)
    dist = world.distance_score(game.arena_state)
    for _ in range(10):
        before = env.state
        env.step(env.action_names.index("N"))
        mid = game.successor(before, "N")
        if mid is None:
            break
        assert dist[env.state] <= min(
            dist[d] for d in game.edges()[2][game.offsets[mid] : game.offsets[mid + 1]]
        )


@pytest.mark.parametrize(
    "make, fragment",
    [
        (lambda: GameEnv("g"), "GameEnv(): game: expected a Game"),
        (lambda: GameEnv(hidden_bit_game(), env_policy="lazy"), "unknown policy 'lazy'"),
        (
            lambda: GameEnv(hidden_bit_game(), env_policy=np.zeros(3, dtype=int)),
            "3 scores for 4 states",
        ),
        (lambda: GameEnv(hidden_bit_game(), env_policy=np.zeros(4)), "integer score"),
        (lambda: GameEnv(hidden_bit_game(), env_policy=3), "got int"),
        (lambda: GameEnv(hidden_bit_game(), max_steps=0), "max_steps must be at least 1"),
        (lambda: GameEnv(hidden_bit_game(), render_mode="human"), "unknown render_mode 'human'"),
        (lambda: GameEnv(hidden_bit_game(), reward_fn=1), "reward_fn must be callable"),
        (lambda: WumpusEnv(size=5, scenario=str(SCENARIO)), "give size or scenario, not both"),
        (lambda: WumpusEnv(env_policy="lazy"), "unknown env_policy 'lazy'"),
        (lambda: WumpusEnv(scenario=3), "expected a TOML path or a Scenario"),
    ],
)
def test_bad_construction(make, fragment):
    with pytest.raises(ss.InvalidArgumentError) as e:
        make()
    assert fragment in str(e.value)


def test_bad_steps():
    env = GameEnv(hidden_bit_game())
    with pytest.raises(ss.InvalidArgumentError, match="call reset"):
        env.step(0)
    env.reset(seed=0)
    for bad in (3, -1, 1.0, True, "L"):
        with pytest.raises(ss.InvalidArgumentError, match="is not in Discrete"):
            env.step(bad)
    with pytest.raises(ss.InvalidArgumentError, match="not an initial state"):
        env.reset(options={"state": 2})


def test_a_wrong_scenario_file_is_the_loaders_error(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[grid]\nwidth = 0\n")
    with pytest.raises(ss.FormatError):
        WumpusEnv(scenario=str(bad))


# -- rendering ------------------------------------------------------------------------------


def test_ansi_and_rgb_pictures():
    env = WumpusEnv(render_mode="ansi")
    env.reset(seed=0)
    text = env.render()
    rows = text.splitlines()
    assert rows[0].startswith("step 0: 16 possible Wumpus cells")
    assert rows[7] == "R....cc" and rows[-1] == "a=r1 b=r2 c=r3"
    env = WumpusEnv(render_mode="rgb_array")
    env.reset(seed=0)
    img = env.render()
    assert img.dtype == np.uint8 and img.shape == (7 * 24, 7 * 24, 3)
    env = GameEnv(hidden_bit_game(), render_mode="ansi")
    env.reset(seed=0, options={"state": 0})
    assert env.render() == "step 0: state bit0 (system's turn), belief 2 states\n"
    env = GameEnv(hidden_bit_game(), render_mode="rgb_array")
    env.reset(seed=0)
    assert env.render().shape == (512, 512, 3)


# -- the shield wrapper ---------------------------------------------------------------------


def test_the_shield_prevents_every_crash_of_a_random_agent():
    """The measured claim of docs/shield.md, on fewer episodes (bench/shield.py has 10^4)."""
    crashes, _, _, _ = random_episodes(WumpusEnv(max_steps=200), 150)
    shielded, steps, _, interventions = random_episodes(
        ShieldWrapper(WumpusEnv(max_steps=200)), 150
    )
    assert crashes > 20
    assert shielded == 0 and steps == 150 * 200 and interventions > 0


def test_the_wrappers_mask_equals_the_environments():
    env = ShieldWrapper(WumpusEnv(max_steps=100))
    rng = np.random.default_rng(1)
    _, info = env.reset(seed=1)
    for _ in range(100):
        np.testing.assert_array_equal(info["action_mask"], env.unwrapped.shield.action_mask())
        _, _, term, trunc, info = env.step(int(rng.integers(env.action_space.n)))
        if term or trunc:
            break


def test_mask_replaces_by_sensing_and_override_queries_first():
    game = hidden_bit_game()
    env = ShieldWrapper(GameEnv(game, max_steps=20), on_unsafe="mask")
    _, info = env.reset(seed=0)
    assert info["shield_interventions"] == 0 and info["action_mask"].tolist() == [0, 0, 1]
    _, _, _, _, info = env.step(0)  # L is unsafe on {bit0, bit1}: replaced by sensing
    assert info["shield_action"] == 2 and info["shield_interventions"] == 1
    assert info["sensing_answer"] is not None and info["shield_queries"] == []
    env = ShieldWrapper(GameEnv(game, max_steps=20), on_unsafe="override")
    for seed in range(6):
        env.reset(seed=seed)
        _, r, term, _, info = env.step(0)
        assert info["shield_queries"] == ["bit"]
        assert info["shield_action"] in (0, 1) and r == 1.0 and not term
        assert info["shield_interventions"] in (1, 2)  # the query, and L replaced if unsafe


def test_the_wrapper_is_deterministic_and_survives_gym_make():
    def run(seed):
        env = ShieldWrapper(gym.make(WUMPUS_ID, max_steps=80))
        return random_episodes(env, 3, seed=seed)

    assert run(4) == run(4)


def test_a_wrapper_needs_a_game_env():
    with pytest.raises(ss.InvalidArgumentError, match="expected a sensynth GameEnv"):
        ShieldWrapper(gym.make("CartPole-v1"))
    with pytest.raises(ss.InvalidArgumentError, match="unknown on_unsafe 'block'"):
        ShieldWrapper(WumpusEnv(), on_unsafe="block")


# -- random states (2½-player games) ----------------------------------------------------------

RANDOM_WUMPUS = Path(__file__).parent.parent / "examples" / "data" / "random_wumpus.toml"


def coin_game() -> ss.Game:
    """The system plays ``a`` to a random state that moves to ``heads`` (accepting) with
    probability 0.8 and to ``tails`` with 0.2; both hand the turn back to the system."""
    return ss.Game.explicit(
        owner=[1, 3, 1, 1],
        accepting=[2],
        src=[0, 1, 1, 2, 3],
        action=["a", "h", "t", "a", "a"],
        dst=[1, 2, 3, 1, 1],
        prob=[np.nan, 0.8, 0.2, np.nan, np.nan],
        sys_actions=["a"],
        env_actions=["h", "t"],
        initial=[0],
        obs=[0, 1, 2, 3],
        state_names=["start", "coin", "heads", "tails"],
    )


def test_random_states_move_by_their_probabilities_never_by_the_policy():
    game = coin_game()

    def policy(q):
        raise AssertionError(f"the policy was asked to move the random state {q}")

    def run(seed):
        env = GameEnv(game, env_policy=policy, max_steps=4000)
        _, info = env.reset(seed=seed)
        assert info["semantics"] == "almost-sure" == env.semantics == env.shield.semantics
        seen = []
        for _ in range(4000):
            _, r, term, trunc, info = env.step(0)
            seen.append(info["observations"][-1])
            assert r == (info["observations"][-1] == 2)
            if term or trunc:
                break
        return seen

    seen = run(5)
    assert seen == run(5) and seen != run(6)  # seeded: same seed, same trace
    heads = sum(o == 2 for o in seen) / len(seen)
    assert len(seen) == 4000 and abs(heads - 0.8) < 0.03  # 0.8 ± 4.7σ


def test_the_agent_cannot_act_at_a_random_state():
    env = GameEnv(coin_game())
    env.reset(seed=0)
    _, _, _, _, info = env.step(0)
    # The step hands the turn back only at a system state: the coin was tossed inside it.
    assert env.game.owner[env.state] == ss.Player.SYSTEM and len(info["observations"]) == 2
    ansi = GameEnv(coin_game(), render_mode="ansi")
    ansi.reset(seed=0, options={"state": 0})
    assert "system's turn" in ansi.render()


def test_the_wumpus_env_samples_a_random_wumpus_seeded_whatever_the_policy():
    def trace(seed, policy):
        env = WumpusEnv(scenario=RANDOM_WUMPUS, env_policy=policy, max_steps=300)
        _, info = env.reset(seed=seed)
        assert info["semantics"] == "almost-sure"
        rng = np.random.default_rng(1)
        out = []
        while True:
            mask = info["action_mask"]
            a = int(rng.choice(np.flatnonzero(mask))) if mask.any() else 0
            obs, r, term, trunc, info = env.step(a)
            out.append((int(obs), float(r), env.state))
            if term or trunc:
                assert not info["crash"]
                return out

    a = trace(3, "uniform")
    assert a == trace(3, "uniform") and a != trace(4, "uniform")
    # A random Wumpus is never the policy's: the adversarial heuristic changes nothing.
    assert a == trace(3, "adversarial")


def test_the_wumpus_env_overrides_the_wumpus_moves():
    env = WumpusEnv(size=5, wumpus_moves="random")
    assert env.semantics == "almost-sure" and env.game.has_random
    assert env.scenario.world.moves == "random"
    assert WumpusEnv(scenario=RANDOM_WUMPUS, wumpus_moves="adversarial").semantics == "sure"
    with pytest.raises(ss.InvalidArgumentError, match="did you mean 'random'"):
        WumpusEnv(size=5, wumpus_moves="randon")


def test_a_mix_asks_the_policy_at_the_adversarial_turn_only():
    sc = Scenario.from_text(
        RANDOM_WUMPUS.read_text().replace(
            "region = { rect = [1, 1, 5, 5] }", "region = { rect = [1, 1, 5, 2] }"
        )
        + '\n[[wumpus]]\nregion = { rect = [1, 4, 5, 5] }\nmoves = "adversarial"\n',
        source="mix.toml",
    )
    assert sc.world.moves == "mixed"
    game, sol = sc.solve()
    asked = []

    def policy(q):
        asked.append(q)
        return int(game.edges()[1][game.offsets[q]])

    env = GameEnv(game, sol, env_policy=policy, max_steps=200)
    _, info = env.reset(seed=0)
    for _ in range(200):
        mask = info["action_mask"]
        _, _, term, trunc, info = env.step(int(np.flatnonzero(mask)[0]))
        if term or trunc:
            break
    assert asked and all(game.owner[q] == ss.Player.ENVIRONMENT for q in asked)
    assert info["semantics"] == "almost-sure"
