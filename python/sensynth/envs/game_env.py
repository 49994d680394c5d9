r"""A Gymnasium environment over any :class:`~sensynth.Game`: the agent is the system.

Model (see docs/gym.md):

- **Observation**: the system's observation id, ``Discrete(max(game.obs) + 1)``; the agent
  never sees the state.
- **Actions**: ``Discrete(A + S)``: ids ``0..A-1`` are the physical system actions
  (``game.sys_actions``), ids ``A..A+S-1`` the sensing actions (``game.sensor_names``);
  :attr:`GameEnv.action_names` lists them in that order.
- **Step**: a physical action moves the true state (if it is enabled there; else nothing
  happens), then the environment plays until it is the system's turn again: the environment
  policy at the environment's states, nature at random states (:attr:`Player.RANDOM`: a move
  drawn by the game's probabilities from the environment's generator, seeded by
  ``reset(seed=...)``; neither the agent nor the policy chooses there). A sensing
  action answers whether its formula holds at the true state (``info["sensing_answer"]``) and
  moves nothing; a sensor that is not enabled at every state of the belief answers nothing
  (``None``), since the agent cannot know whether it is enabled at the true state.
- **Reward**: the number of the step's physical moves (the agent's and the environment's) that
  land in F, so an episode's return counts its F visits as ``simulate().summary()`` does;
  ``reward_fn(state, action, next_state)`` replaces it.
- **End**: ``terminated`` when the true state is a crash (a ``crash`` proposition or predicate,
  if the game has one), doomed, or has no move, or when a callable environment policy stops;
  ``truncated`` after ``max_steps`` steps.
- **info**: ``action_mask`` (:meth:`Shield.action_mask`: allow(B) and the sensors that split
  B), ``sensing_answer``, ``observations`` (after each physical move of the step, the last one
  the returned observation; at reset the initial one first), ``belief_size``, ``applied``
  (the action had an effect), ``crash``, ``end_reason`` and ``semantics`` (the shield's
  region: ``"sure"``, or ``"almost-sure"`` on a game with random states).

The belief is tracked by a :class:`~sensynth.Shield` from the observations alone, exactly as an
agent that remembers them could; ``crash`` and ``end_reason`` speak about the true state and
are there for evaluation.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..arguments import expect, natural
from ..errors import InvalidArgumentError
from ..game import Game, Player
from ..planner import DEFAULT_SENSING_BUDGET
from ..shield import Shield
from ..solve import Solution

EnvPolicy = str | np.ndarray | Callable[[int], int | None]
RewardFn = Callable[[int, int, int], SupportsFloat]

#: Most environment moves in a row inside one step before it is truncated (an environment-only
#: cycle would never hand the turn back).
MAX_ENV_MOVES = 10_000
#: Largest side of the generic ``rgb_array`` picture, in pixels.
MAX_PICTURE = 512


class GameEnv(gym.Env[np.int64, np.int64]):
    """A :class:`~sensynth.Game` as a Gymnasium environment (see the module docstring).

    Args:
        game: The game.
        solution: Its solution (computed if omitted).
        env_policy: ``"uniform"`` (among the enabled moves), an integer score per game state
            (greedy: a successor of least score, ties broken uniformly), or a callable
            ``state -> environment action id | None`` (None ends the episode), as in
            :func:`sensynth.simulate`; it plays the environment's states only (random states
            move by their probabilities). Random choices come from ``reset(seed=...)``.
        max_steps: Steps before the episode is truncated.
        mode: Progress mode of the tracking shield (what its f_S queries aim at).
        reward_fn: ``(state, action, next_state) -> reward`` replacing the F count.
        render_mode: None, ``"ansi"`` or ``"rgb_array"``.
        sensing_budget: Node budget of one sensing search of the shield.
    """

    metadata: dict[str, Any] = {"render_modes": ["ansi", "rgb_array"], "render_fps": 4}

    def __init__(
        self,
        game: Game,
        solution: Solution | None = None,
        *,
        env_policy: EnvPolicy = "uniform",
        max_steps: int = 1000,
        mode: str = "paper",
        reward_fn: RewardFn | None = None,
        render_mode: str | None = None,
        sensing_budget: int = DEFAULT_SENSING_BUDGET,
    ) -> None:
        self.game = expect(game, Game, "GameEnv()", "game")
        self.shield = Shield(game, solution, mode=mode, sensing_budget=sensing_budget)
        self.solution = self.shield.solution
        self.max_steps = natural(max_steps, "GameEnv()", "max_steps")
        if self.max_steps < 1:
            raise InvalidArgumentError("GameEnv(): max_steps must be at least 1")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InvalidArgumentError(
                f"GameEnv(): unknown render_mode {render_mode!r} (ansi, rgb_array or None)"
            )
        self.render_mode = render_mode
        if reward_fn is not None and not callable(reward_fn):
            raise InvalidArgumentError(f"GameEnv(): reward_fn must be callable, got {reward_fn!r}")
        self.reward_fn = reward_fn
        self._policy, self._scores = self._parse_policy(env_policy)
        self.num_actions = len(game.sys_actions)
        self.num_sensors = len(game.sensor_names)
        #: Names of the actions of the action space: the physical ones, then the sensors.
        self.action_names: list[str] = [*game.sys_actions, *game.sensor_names]
        self.action_space = spaces.Discrete(self.num_actions + self.num_sensors)
        self.observation_space = spaces.Discrete(int(game.obs.max()) + 1)
        self._owner = game.owner
        self._has_random = game.has_random
        self._prob = game.prob if self._has_random else None
        #: The shield's region: "sure", or "almost-sure" on a game with random states.
        self.semantics = self.shield.semantics
        self._obs = game.obs
        self._accepting = game.accepting
        self._doomed = game.doomed
        self._offsets = game.offsets
        _, self._edge_action, self._edge_dst = game.edges()
        self._crash = game.predicate("crash") if "crash" in game.predicate_names else None
        self._truth = self.shield.sensor_tables()[0] if self.num_sensors else None
        self._state: int | None = None
        self._steps = 0
        self._end: str | None = None

    # -- the Gymnasium API -----------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.int64, dict[str, Any]]:
        """Draw the true initial state (uniformly, or ``options["state"]``) and start.

        If the initial state is the environment's, the environment moves first (those
        observations are in ``info["observations"]`` after the initial one).
        """
        super().reset(seed=seed)
        init = self.game.initial
        if options is not None and options.get("state") is not None:
            q = options["state"]
            if isinstance(q, (bool, np.bool_)) or not isinstance(q, (int, np.integer)):
                raise InvalidArgumentError(f"reset(): options['state'] must be a state id: {q!r}")
            if int(q) not in init:
                raise InvalidArgumentError(f"reset(): state {q} is not an initial state")
            q = int(q)
        else:
            q = int(init[self.np_random.integers(len(init))])
        self._steps = 0
        self._state = q
        self._end = self._end_reason(q)
        self.shield.reset(int(self._obs[q]))
        observations = [int(self._obs[q])]
        truncated = False
        if self._end is None and self._owner[q] != Player.SYSTEM:
            _, truncated = self._environment_moves(observations)
        if truncated:
            self._end = "the environment did not hand the turn back"
        return np.int64(observations[-1]), self._info(None, observations, applied=True)

    def step(
        self, action: np.int64 | int
    ) -> tuple[np.int64, SupportsFloat, bool, bool, dict[str, Any]]:
        """Play one physical or sensing action (see the module docstring)."""
        if self._state is None:
            raise InvalidArgumentError("step(): call reset() first")
        if self._end is not None:
            raise InvalidArgumentError(f"step(): the episode has ended ({self._end}); reset()")
        if (
            isinstance(action, (bool, np.bool_))
            or not isinstance(action, (int, np.integer))
            or not 0 <= int(action) < self.num_actions + self.num_sensors
        ):
            raise InvalidArgumentError(
                f"step(): action {action!r} is not in "
                f"Discrete({self.num_actions + self.num_sensors})"
            )
        a = int(action)
        before = self._state
        self._steps += 1
        answer: bool | None = None
        observations: list[int] = []
        applied = True
        landed = 0
        truncated = False
        if a < self.num_actions:
            nxt = self.game.core.successor(before, a)
            if nxt is None:
                applied = False
            else:
                q = int(nxt)
                self._state = q
                observations.append(int(self._obs[q]))
                self.shield.observe_action(a, observations[-1])
                landed += int(self._accepting[q])
                self._end = self._end_reason(q)
                if self._end is None and self._owner[q] != Player.SYSTEM:
                    moved, truncated = self._environment_moves(observations)
                    landed += moved
        else:
            i = a - self.num_actions
            if self.shield.is_enabled(i):
                assert self._truth is not None
                answer = bool(self._truth[before, i])
                self.shield.observe_sensing(i, answer)
            else:
                applied = False
        if self.reward_fn is not None:
            reward = float(self.reward_fn(before, a, self._state))
        else:
            reward = float(landed)
        terminated = self._end is not None
        if truncated:
            self._end = "the environment did not hand the turn back"
        truncated = truncated or (not terminated and self._steps >= self.max_steps)
        info = self._info(answer, observations, applied=applied)
        return np.int64(self._obs[self._state]), reward, terminated, truncated, info

    def render(self) -> Any:
        """``"ansi"``: a text picture; ``"rgb_array"``: an image; None without a render mode."""
        if self.render_mode is None:
            gym.logger.warn("render(): the environment was created without a render_mode")
            return None
        if self._state is None:
            raise InvalidArgumentError("render(): call reset() first")
        if self.render_mode == "ansi":
            return self._render_text()
        return self._render_rgb()

    # -- for subclasses and tools ----------------------------------------------------------

    @property
    def state(self) -> int | None:
        """The true state (None before the first reset); the agent is not meant to see it."""
        return self._state

    @property
    def steps(self) -> int:
        """Steps taken in the current episode."""
        return self._steps

    def _render_text(self) -> str:
        q = self._state
        assert q is not None
        who = {Player.SYSTEM: "system", Player.ENVIRONMENT: "environment"}.get(
            Player(int(self._owner[q])), "nature"
        )
        line = (
            f"step {self._steps}: state {self.game.state_name(q)} ({who}'s turn), "
            f"belief {len(self.shield.belief)} states"
        )
        return line + (f", ended: {self._end}" if self._end else "") + "\n"

    def _render_rgb(self) -> np.ndarray:
        """The states in rows: grey, the belief red, F green, the true state blue."""
        n = self.game.num_states
        side = math.ceil(math.sqrt(n))
        cell = max(1, MAX_PICTURE // side)
        colour = np.full((side * side, 3), 235, dtype=np.uint8)
        colour[:n][self._accepting] = (170, 220, 170)
        colour[self.shield.belief] = (230, 120, 120)
        assert self._state is not None
        colour[self._state] = (40, 90, 200)
        img = colour.reshape(side, side, 3)
        return np.ascontiguousarray(np.repeat(np.repeat(img, cell, axis=0), cell, axis=1))

    # -- internals -------------------------------------------------------------------------

    def _parse_policy(self, env_policy: Any) -> tuple[Any, np.ndarray | None]:
        if isinstance(env_policy, str):
            if env_policy != "uniform":
                raise InvalidArgumentError(
                    f'GameEnv(): env_policy: unknown policy {env_policy!r} ("uniform", a '
                    "score array or a callable)"
                )
            return "uniform", None
        if isinstance(env_policy, np.ndarray):
            if env_policy.ndim != 1 or env_policy.dtype.kind not in "iu":
                raise InvalidArgumentError(
                    "GameEnv(): env_policy: expected a 1-d integer score per game state, got "
                    f"{env_policy.dtype} of shape {env_policy.shape}"
                )
            if len(env_policy) != self.game.num_states:
                raise InvalidArgumentError(
                    f"GameEnv(): env_policy: {len(env_policy)} scores for "
                    f"{self.game.num_states} states"
                )
            return "greedy", env_policy.astype(np.int64)
        if callable(env_policy):
            return env_policy, None
        raise InvalidArgumentError(
            f'GameEnv(): env_policy: expected "uniform", a score array or a callable, got '
            f"{type(env_policy).__name__}"
        )

    def _environment_moves(self, observations: list[int]) -> tuple[int, bool]:
        """Play the environment and nature until the system's turn or the end.

        Returns (F landings, truncated).
        """
        q = self._state
        assert q is not None
        landed = 0
        for _ in range(MAX_ENV_MOVES):
            nxt = self._env_choice(q)
            if nxt is None:
                self._end = "the environment stopped"
                return landed, False
            q = nxt
            self._state = q
            observations.append(int(self._obs[q]))
            self.shield.observe_env(observations[-1])
            landed += int(self._accepting[q])
            self._end = self._end_reason(q)
            if self._end is not None or self._owner[q] == Player.SYSTEM:
                return landed, False
        return landed, True

    def _env_choice(self, q: int) -> int | None:
        """The next state from ``q`` (an environment or random state), or None when it stops."""
        lo, hi = int(self._offsets[q]), int(self._offsets[q + 1])
        if self._has_random and self._owner[q] == Player.RANDOM:
            # Nature: a move drawn by its probabilities (inverse CDF over the state's row).
            assert self._prob is not None
            cdf = np.cumsum(self._prob[lo:hi])
            k = int(np.searchsorted(cdf, self.np_random.random() * cdf[-1], side="right"))
            return int(self._edge_dst[lo + min(k, hi - lo - 1)])
        if self._policy == "uniform":
            return int(self._edge_dst[lo + self.np_random.integers(hi - lo)])
        if self._policy == "greedy":
            assert self._scores is not None
            dst = self._edge_dst[lo:hi]
            score = self._scores[dst]
            ties = np.flatnonzero(score == score.min())
            return int(dst[ties[self.np_random.integers(len(ties))]])
        b = self._policy(q)
        if b is None:
            return None
        nxt = None
        if isinstance(b, (int, np.integer)) and not isinstance(b, (bool, np.bool_)) and b >= 0:
            nxt = self.game.core.successor(q, int(b))
        if nxt is None:
            raise InvalidArgumentError(
                f"step(): env_policy returned {b!r}, not an environment action enabled at state {q}"
            )
        return int(nxt)

    def _end_reason(self, q: int) -> str | None:
        if self._crash is not None and self._crash[q]:
            return "crash"
        if self._doomed[q]:
            return "doomed"
        if self._offsets[q] == self._offsets[q + 1]:
            return "dead end"
        return None

    def _info(
        self, answer: bool | None, observations: list[int], *, applied: bool
    ) -> dict[str, Any]:
        q = self._state
        assert q is not None
        return {
            "action_mask": self.shield.action_mask(),
            "sensing_answer": answer,
            "observations": observations,
            "belief_size": len(self.shield.belief),
            "applied": applied,
            "crash": bool(self._crash is not None and self._crash[q]),
            "end_reason": self._end,
            "semantics": self.semantics,
        }


__all__ = ["GameEnv"]
