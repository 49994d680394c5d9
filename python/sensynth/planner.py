r"""The belief-based composite controller: progress strategy f_P plus active sensing f_S.

Belief update law (B is the set of game states the play may be in):

- ``reset(obs)``: B₀ = {q₀ ∈ Q₀ | Obs(q₀) = obs};
- ``acted(a, obs)``: B' = obs ∩ {T(q, a) | q ∈ B};
- ``env_moved(obs)``: B' = obs ∩ {T(q, σ) | q ∈ B, σ ∈ Σ₂};
- ``sensed(φ, v)``: B' = B ∩ ⟦φ⟧ if v else B \ ⟦φ⟧.

At a system turn :meth:`Planner.decide` returns a :class:`Sense` query while f_P(B) is
undefined (f_S picks the sensor that reaches a belief where f_P is defined with the fewest
sensing actions in the worst case), then an :class:`Act`. Use it with an outside simulator
or a real robot; :func:`sensynth.simulate` runs it in Rust.

On a game with noisy or delayed sensors (:meth:`sensynth.Game.with_sensor_errors`) the
planner also keeps a posterior over B and decides by the risk-bounded rule of
docs/noisy.md: act with f_P on the credible set (the smallest part of B holding 1 − ``risk``
of the posterior), else sense with f_S on it, within ``reading_budget`` readings per
decision. ``sensed(φ, answer, age=d)`` applies an answer that arrives d rounds late (a round:
one system action and the environment's moves up to the next system turn).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from . import _core
from .arguments import expect
from .errors import FormatError, InvalidArgumentError
from .game import Game
from .solve import Solution, solve

MODES: tuple[str, ...] = tuple(_core.MODES)
#: All modes, with the test-only "fixed" (smallest allowed action; not almost sure in general).
ALL_MODES: tuple[str, ...] = (*MODES, *_core.TEST_MODES)
DEFAULT_SENSING_BUDGET: int = _core.DEFAULT_SENSING_BUDGET

#: Decision: apply sensing action ``sensor``; ``depth`` more sensing actions suffice at worst.
Sense = _core.Sense
#: Decision: apply physical action ``action`` (``fallback``: chosen at a dead end).
Act = _core.Act


class Planner:
    """Online planner over a solved game (the paper's PlanningWithSensingActions).

    Args:
        game: The game.
        solution: Its complete-information solution (computed if omitted).
        mode: Progress mode: ``"paper"`` (default), ``"rank"`` or ``"greedy"``
            (see docs/progress.md).
        seed: Seed of the planner's random choices.
        sensing_budget: Node budget of one sensing search.
        risk: δ, the posterior weight a decision may leave outside the set it acts on
            (noisy games only).
        reading_budget: Most readings between two physical actions (noisy games only).
        env_weights: The environment's model for the posterior: a weight per game edge
            (default: uniform over the enabled moves).
        force_noisy: Run the weighted rule even when every sensor is exact (for comparisons).
    """

    def __init__(
        self,
        game: Game,
        solution: Solution | None = None,
        *,
        mode: str = "paper",
        seed: int | None = 0,
        sensing_budget: int = DEFAULT_SENSING_BUDGET,
        risk: float = _core.DEFAULT_RISK,
        reading_budget: int = _core.DEFAULT_READING_BUDGET,
        env_weights: Any = None,
        force_noisy: bool = False,
    ) -> None:
        self.game = expect(game, Game, "Planner()", "game")
        self.solution = expect(
            solution if solution is not None else solve(game), Solution, "Planner()", "solution"
        )
        self.mode = mode
        self._sys = game.sys_actions
        self._sensors = game.sensor_names
        self._sensor_ix = {n: i for i, n in enumerate(self._sensors)}
        self._act_ix = {n: i for i, n in enumerate(self._sys)}
        # The core checks that the solution belongs to this game.
        if isinstance(risk, bool) or not isinstance(risk, (int, float, np.floating)):
            raise InvalidArgumentError(f"Planner(): risk must be a number, got {risk!r}")
        weights = None
        if env_weights is not None:
            weights = np.ascontiguousarray(env_weights, dtype=np.float64)
            if weights.ndim != 1:
                raise InvalidArgumentError("Planner(): env_weights must be 1-d (one per edge)")
        self.core = _core.Planner(
            game.core,
            self.solution.core,
            mode,
            seed,
            sensing_budget,
            float(risk),
            reading_budget,
            weights,
            bool(force_noisy),
        )

    def reset(self, obs: Any = None, *, state: Any = None) -> None:
        """Start a run from an observation (or from the observation of a true state)."""
        if obs is None and state is None:
            raise InvalidArgumentError("reset(): give obs or state")
        if state is not None:
            self.game.core.state_name(state)  # the core checks the state id
            if state not in self.game.initial:
                raise InvalidArgumentError(f"reset(): state {state} is not an initial state")
            if obs is not None and int(self.game.obs[state]) != obs:
                raise InvalidArgumentError(
                    f"reset(): state {state} does not have observation {obs}"
                )
            obs = int(self.game.obs[state])
        self.core.reset(obs)  # the core checks the observation

    def decide(self) -> Sense | Act:
        """The next decision at a system turn: a :class:`Sense` or an :class:`Act`."""
        return self.core.decide()

    def sensed(self, sensor: str, value: bool | int, *, age: int = 0) -> None:
        """Report the answer of a sensing action, queried ``age`` rounds ago.

        A round is one physical system action followed by the environment's moves up to the
        next system turn: an answer of delay d to a query made at a system turn is reported
        at the system turn d rounds later with ``age=d`` (docs/noisy.md).

        The answer is a bool, or an answer index of a likelihood table.
        """
        ix = self._sensor_ix.get(sensor)
        if ix is None:
            raise InvalidArgumentError(f"sensed(): unknown sensor {sensor!r}")
        if isinstance(value, (bool, np.bool_)):
            answer = int(bool(value))
        elif isinstance(value, (int, np.integer)) and value >= 0:
            answer = int(value)
        else:
            raise InvalidArgumentError(
                f"sensed(): the answer must be a bool or an answer index, got {value!r}"
            )
        if isinstance(age, bool) or not isinstance(age, (int, np.integer)) or age < 0:
            raise InvalidArgumentError(f"sensed(): age must be a natural number, got {age!r}")
        self.core.sensed_answer(ix, answer, int(age))

    @property
    def is_noisy(self) -> bool:
        """Does the planner run the noisy rule (some sensor is noisy or late)?"""
        return bool(self.core.is_noisy)

    @property
    def posterior(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(states, weights) of the posterior over the belief; None on an exact game."""
        p = self.core.posterior
        return None if p is None else (np.asarray(p[0]), np.asarray(p[1]))

    def set_posterior(self, states: Any, weights: Any) -> None:
        """Start from an explicit posterior (weights are normalised)."""
        self.core.set_posterior(states, [float(w) for w in weights])

    @property
    def ledger(self) -> dict[str, Any] | None:
        """Risk taken so far: decisions, risk_bound, risk_spent, fallbacks, waits, readings."""
        return self.core.ledger

    @property
    def pending(self) -> list[tuple[str, int]]:
        """Late answers awaited: (sensor, rounds since the query)."""
        return [(self._sensors[s], int(a)) for s, a in self.core.pending]

    def acted(self, action: str, obs: int) -> None:
        """Report the physical action taken and the observation that followed."""
        ix = self._act_ix.get(action)
        if ix is None:
            raise InvalidArgumentError(
                f"acted(): unknown system action {action!r} (known: {', '.join(self._sys)})"
            )
        self.core.acted(ix, obs)

    def env_moved(self, obs: int) -> None:
        """Report that the environment moved, and the observation that followed."""
        self.core.env_moved(obs)

    @property
    def belief(self) -> np.ndarray:
        """The current belief as sorted game-state ids."""
        return np.asarray(self.core.belief)

    def belief_names(self) -> list[str]:
        """The current belief as state names."""
        return [self.game.state_name(int(q)) for q in self.belief]

    @property
    def dead_ends(self) -> list[tuple[list[int], str]]:
        """Dead ends met so far: (belief, reason)."""
        return list(self.core.dead_ends)

    def progress_support(self, belief: np.ndarray | list[int]) -> list[str] | None:
        """The actions f_P chooses from at a belief, or None where f_P is undefined."""
        r = self.core.progress_support(belief)
        return None if r is None else [self._sys[a] for a in r]

    def allowed_actions(self, belief: np.ndarray | list[int]) -> list[str]:
        """allow(B): the actions that keep every state of the belief in Win₁."""
        ids = self.core.allowed_actions(belief)
        return [self._sys[a] for a in ids]

    def sensing_depth(self, belief: np.ndarray | list[int]) -> tuple[str | None, int | None]:
        """f_S at a belief: the sensor to use and the worst-case number of sensing actions.

        Returns (None, 0) where f_P is defined and (None, None) where no sensing strategy
        exists.

        Raises:
            BudgetError: The search met the node budget.
        """
        from .errors import BudgetError

        a = self.core.sensing_query(belief)
        if isinstance(a, _core.SensingAnswer.Reach):
            return None, 0
        if isinstance(a, _core.SensingAnswer.Sense):
            return a.sensor, int(a.depth)
        if isinstance(a, _core.SensingAnswer.Unsolvable):
            return None, None
        nodes = a.nodes if isinstance(a, _core.SensingAnswer.OverBudget) else 0
        states = np.asarray(belief).tolist()
        shown = ", ".join(map(str, states[:20])) + (", ..." if len(states) > 20 else "")
        raise BudgetError(
            f"no sensing strategy within budget ({nodes} nodes visited) at belief [{shown}]"
        )

    @property
    def cache_size(self) -> int:
        """Number of beliefs whose sensing answer is cached."""
        return int(self.core.cache_size)

    def save_cache(self, path: str | Path) -> None:
        """Save the sensing cache as a library of precomputed strategies (JSON)."""
        import json

        from .io import write_json

        write_json(json.loads(self.core.cache_json()), path)

    def load_cache(self, path: str | Path) -> int:
        """Load a sensing library saved by :meth:`save_cache`; returns the entries read."""
        try:
            text = Path(path).read_text(encoding="utf-8")
        except OSError as e:
            raise FormatError(f"load_cache(): cannot read {path}: {e.strerror}") from None
        except UnicodeDecodeError:
            raise FormatError(f"load_cache(): {path}: not UTF-8 text") from None
        return int(self.core.load_cache_json(text))


__all__ = ["MODES", "Act", "Planner", "Sense"]
