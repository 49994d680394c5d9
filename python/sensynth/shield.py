r"""A belief-support shield: the actions that keep every state of the belief in Win₁.

The shield tracks the belief B from what it is told, with the planner's update law
(:class:`~sensynth.planner.Planner` owns it):

- ``reset(obs)``: B₀ = {q₀ ∈ Q₀ | Obs(q₀) = obs} (losing initial states are kept: the shield
  then allows nothing, it does not refuse to start);
- ``observe_action(a, obs)``: B' = obs ∩ {T(q, a) | q ∈ B};
- ``observe_env(obs)``: B' = obs ∩ {T(q, σ) | q ∈ B, σ ∈ Σ₂} (after the environment's move
  or nature's, at a random state);
- ``observe_sensing(φ, v)``: B' = B ∩ ⟦φ⟧ if v else B \ ⟦φ⟧.

:meth:`Shield.allowed` is allow(B) = ∩_{q∈B} allow(q), the system actions whose successor is in
Win₁ from every state the play may be in. Why that is a shield: if the true state q is in
B ⊆ Win₁ and the system only plays actions of allow(B), its successor is in Win₁; an
environment state of Win₁ has all its successors in Win₁ and sensing does not move the state,
so the play never leaves Win₁ (a crash, or any other violation of a safety part of the task,
lies outside it). Where allow(B) is empty, :meth:`Shield.query` names the sensing action f_S
would take next (:meth:`Planner.sensing_depth`): f_S reaches, with the fewest sensing actions
in the worst case, a belief where f_P is defined, and there allow(B) is not empty.

The shield never chooses a progress action: any agent (a learner, a teleoperator) picks among
:meth:`Shield.allowed`. :class:`sensynth.envs.ShieldWrapper` applies it to a Gymnasium agent.

**Semantics.** On a game with random states (a 2½-player game) Win₁ is the almost-sure
winning region, and so is what the shield keeps the play in: a random state of Win₁ has every
successor of positive probability in Win₁ (the argument above holds as it is), but staying in
Win₁ then guarantees the task only with probability 1, nature moving by the model's
probabilities. :attr:`Shield.semantics` says which (``"sure"`` or ``"almost-sure"``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .arguments import expect
from .errors import InvalidArgumentError, ObservationError
from .game import Game
from .planner import DEFAULT_SENSING_BUDGET, Planner
from .solve import Solution

#: Beliefs whose allow(B) and action mask are kept (the cache is emptied when full).
CACHE_ENTRIES = 2**16


class Shield:
    """A belief-support shield over a solved game (see the module docstring).

    Args:
        game: The game.
        solution: Its complete-information solution (computed if omitted).
        mode: Progress mode of f_P, whose domain f_S's queries aim at (``"paper"``, ``"rank"``,
            ``"greedy"``); :meth:`allowed` does not depend on it.
        sensing_budget: Node budget of one sensing search.
    """

    def __init__(
        self,
        game: Game,
        solution: Solution | None = None,
        *,
        mode: str = "paper",
        sensing_budget: int = DEFAULT_SENSING_BUDGET,
    ) -> None:
        self.game = expect(game, Game, "Shield()", "game")
        self.planner = Planner(game, solution, mode=mode, seed=0, sensing_budget=sensing_budget)
        self.solution = self.planner.solution
        self.mode = mode
        #: The region the shield keeps the play in: ``"sure"`` winning, or ``"almost-sure"``
        #: winning on a game with random states (:attr:`sensynth.Solution.semantics`).
        self.semantics: str = self.solution.semantics
        self.num_actions = len(game.sys_actions)
        self.num_sensors = len(game.sensor_names)
        self._act_ix = {n: i for i, n in enumerate(game.sys_actions)}
        self._sensor_ix = {n: i for i, n in enumerate(game.sensor_names)}
        self._tables: tuple[np.ndarray, np.ndarray] | None = None
        # allow(B) ids and the action mask per belief (beliefs recur: a Wumpus run revisits few).
        self._cache: dict[bytes, tuple[tuple[int, ...], np.ndarray, np.ndarray]] = {}

    # -- what the shield is told -----------------------------------------------------------

    def reset(self, obs: int) -> None:
        """Start from an observation: B₀ = the initial states with observation ``obs``."""
        if isinstance(obs, (bool, np.bool_)) or not isinstance(obs, (int, np.integer)):
            raise InvalidArgumentError(f"reset(): obs must be an observation id, got {obs!r}")
        init = self.game.initial
        b0 = init[self.game.obs[init] == obs]
        if len(b0) == 0:
            raise ObservationError(f"reset(): no initial state has observation {obs}")
        self.planner.core.set_belief(b0)

    def observe_action(self, action: str | int, obs: int) -> None:
        """The system played ``action`` (a name or an id) and then observed ``obs``."""
        self.planner.core.acted(self._action_id(action, "observe_action()"), obs)

    def observe_env(self, obs: int) -> None:
        """The environment (or nature, at a random state) moved; the system observed ``obs``."""
        self.planner.core.env_moved(obs)

    def observe_sensing(self, sensor: str | int, value: bool) -> None:
        """Sensing action ``sensor`` (a name or an index) answered ``value``."""
        ix = self._sensor_id(sensor, "observe_sensing()")
        if not isinstance(value, (bool, np.bool_)):
            raise InvalidArgumentError(
                f"observe_sensing(): the answer must be a bool, got {value!r}"
            )
        self.planner.core.sensed(ix, bool(value))

    # -- what it answers -------------------------------------------------------------------

    @property
    def belief(self) -> np.ndarray:
        """The current belief as sorted game-state ids."""
        return self.planner.belief

    def allowed(self) -> list[str]:
        """allow(B): the system actions that keep every state of the belief in Win₁."""
        names = self.game.sys_actions
        return [names[a] for a in self._entry()[0]]

    def allowed_ids(self) -> tuple[int, ...]:
        """allow(B) as action ids (ascending)."""
        return self._entry()[0]

    def is_safe(self, action: str | int) -> bool:
        """Is ``action`` (a name or an id) in allow(B)?"""
        return self._action_id(action, "is_safe()") in self._entry()[0]

    def query(self) -> str | None:
        """The sensing action that restores allow(B), or None.

        None where allow(B) is not empty (nothing to restore), and where no sensing strategy
        reaches a belief with a defined f_P (for example when B holds a state outside Win₁):
        then :meth:`allowed` stays empty whatever is sensed.

        Raises:
            BudgetError: The sensing search met the node budget.
        """
        if self._entry()[0]:
            return None
        sensor, _ = self.planner.sensing_depth(self.belief)
        return sensor

    def is_enabled(self, sensor: str | int) -> bool:
        """Is ``sensor`` (a name or an index) enabled at every state of the belief?

        Only then may it be used: the answer revises every state of B.
        """
        return bool(self._entry()[2][self._sensor_id(sensor, "is_enabled()")])

    def useful_sensors(self) -> list[str]:
        """The sensors enabled at every state of the belief whose answer would split it."""
        m = self._entry()[1][self.num_actions :]
        names = self.game.sensor_names
        return [names[i] for i in np.flatnonzero(m)]

    def action_mask(self) -> np.ndarray:
        """An int8 mask over the actions then the sensors: allow(B) and :meth:`useful_sensors`.

        Entry ``a < num_actions`` is 1 when system action ``a`` is in allow(B); entry
        ``num_actions + i`` is 1 when sensor ``i`` is enabled at every state of B and some
        states of B satisfy it and some do not.
        """
        return self._entry()[1].copy()

    def sensor_tables(self) -> tuple[np.ndarray, np.ndarray]:
        """(truth, enabled): read-only ``(num_states, num_sensors)`` bool tables of the sensors.

        Built on first use, ``2 · num_states · num_sensors`` bytes.
        """
        if self._tables is None:
            n, names = self.game.num_states, self.game.sensor_names
            truth = np.zeros((n, len(names)), dtype=bool)
            enabled = np.zeros((n, len(names)), dtype=bool)
            for i, name in enumerate(names):
                truth[:, i] = self.game.sensor_truth(name)
                enabled[:, i] = self.game.sensor_enabled(name)
            truth.setflags(write=False)
            enabled.setflags(write=False)
            self._tables = (truth, enabled)
        return self._tables

    def __repr__(self) -> str:
        return (
            f"Shield({self.game!r}, mode={self.mode!r}, semantics={self.semantics!r}, "
            f"{self.num_actions} actions, {self.num_sensors} sensors)"
        )

    # -- internals -------------------------------------------------------------------------

    def _entry(self) -> tuple[tuple[int, ...], np.ndarray, np.ndarray]:
        b = self.planner.belief
        key = b.tobytes()
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        allowed = tuple(sorted(int(a) for a in self.planner.core.allowed_actions(b)))
        mask = np.zeros(self.num_actions + self.num_sensors, dtype=np.int8)
        mask[list(allowed)] = 1
        on_belief = np.zeros(self.num_sensors, dtype=bool)
        if self.num_sensors:
            truth, enabled = self.sensor_tables()
            t = truth[b]
            on_belief = enabled[b].all(axis=0)
            mask[self.num_actions :] = t.any(axis=0) & ~t.all(axis=0) & on_belief
        mask.setflags(write=False)
        on_belief.setflags(write=False)
        if len(self._cache) >= CACHE_ENTRIES:
            self._cache.clear()
        entry = (allowed, mask, on_belief)
        self._cache[key] = entry
        return entry

    def _action_id(self, action: Any, where: str) -> int:
        if isinstance(action, str):
            ix = self._act_ix.get(action)
            if ix is None:
                known = ", ".join(self.game.sys_actions)
                raise InvalidArgumentError(
                    f"{where}: unknown system action {action!r} (known: {known})"
                )
            return ix
        if isinstance(action, (int, np.integer)) and not isinstance(action, (bool, np.bool_)):
            if 0 <= int(action) < self.num_actions:
                return int(action)
            raise InvalidArgumentError(
                f"{where}: action id {int(action)} is out of range ({self.num_actions} actions)"
            )
        raise InvalidArgumentError(f"{where}: expected an action name or id, got {action!r}")

    def _sensor_id(self, sensor: Any, where: str) -> int:
        if isinstance(sensor, str):
            ix = self._sensor_ix.get(sensor)
            if ix is None:
                raise InvalidArgumentError(f"{where}: unknown sensor {sensor!r}")
            return ix
        if isinstance(sensor, (int, np.integer)) and not isinstance(sensor, (bool, np.bool_)):
            if 0 <= int(sensor) < self.num_sensors:
                return int(sensor)
            raise InvalidArgumentError(
                f"{where}: sensor index {int(sensor)} is out of range ({self.num_sensors} sensors)"
            )
        raise InvalidArgumentError(f"{where}: expected a sensor name or index, got {sensor!r}")


__all__ = ["Shield"]
