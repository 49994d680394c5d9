"""Values of 2½-player Büchi games: the best probability of the task, as certified intervals.

``values(game)`` returns, for every state q, an interval [lo(q), hi(q)] around

    value(q) = sup_σ inf_τ Pr_q^{σ,τ}[F visited infinitely often],

random states moving by their probabilities, with hi − lo ≤ ε (default 1e-6) when the search
completes, and two memoryless strategies that certify it: the system's σ, whose value against
every adversary is at least lo, and the adversary's τ, against which no system strategy gets
more than hi. Each bound is the sound end of an interval computed on that strategy's own
Markov decision process (end components, then interval iteration), so lo ≤ value ≤ hi holds
whatever the search did; :meth:`Values.certify` evaluates both strategies again on the whole
game. Value 1 is exactly Win₁ of :func:`sensynth.solve`. On a game without random states every
value is 0 or 1 (sure winning). See docs/quantitative.md for the algorithm and its proof, and
``crates/sensynth-core/src/solve/value.rs`` for the code.
"""

from __future__ import annotations

import math
import numbers
from functools import cached_property
from typing import Any

import numpy as np

from . import _core
from .errors import BudgetError, InvalidArgumentError, SensynthError
from .game import Game, default_memory_budget
from .solve import Solution, solve

#: Default width of the intervals.
DEFAULT_EPSILON = 1e-6
#: Working memory of the solver per game state (bounds of both sides, roles, components,
#: end components, the predecessor index of the graph analysis), measured on products of
#: 5-35 million states, and per edge (that index).
BYTES_PER_STATE = 200
BYTES_PER_EDGE = 4


class Values:
    """The values of a game as intervals, with the two strategies that certify them.

    Attributes:
        game: The game the values belong to.
        solution: Its complete-information solution (Win₁ is the value-1 region).
    """

    def __init__(self, solution: Solution, core: _core.Values) -> None:
        """Pair core values with their solution (:func:`values` makes both)."""
        self.solution = solution
        self.game: Game = solution.game
        self.core = core

    @cached_property
    def lo(self) -> np.ndarray:
        """Lower bound per state (float64): σ gets at least this against every adversary."""
        return np.asarray(self.core.lo)

    @cached_property
    def hi(self) -> np.ndarray:
        """Upper bound per state (float64): against τ no system strategy gets more."""
        return np.asarray(self.core.hi)

    @cached_property
    def strategy(self) -> np.ndarray:
        """The system's action id per state (int64), -1 at states that are not the system's."""
        return np.asarray(self.core.strategy)

    @cached_property
    def adversary_strategy(self) -> np.ndarray:
        """The environment's action id per state (int64), -1 at states that are not its own."""
        return np.asarray(self.core.adversary_strategy)

    @property
    def epsilon(self) -> float:
        """The width asked for."""
        return float(self.core.epsilon)

    @property
    def complete(self) -> bool:
        """Whether hi − lo ≤ ε at every state (False when a budget stopped the search)."""
        return bool(self.core.complete)

    @property
    def initial(self) -> tuple[float, float]:
        """The interval at the initial states: the smallest lo and the smallest hi over them."""
        lo, hi = self.core.initial
        return float(lo), float(hi)

    @property
    def semantics(self) -> str:
        """``"probability"`` with random states; ``"sure"`` without (values are 0 or 1)."""
        return "probability" if self.game.has_random else "sure"

    def strategy_names(self) -> list[str | None]:
        """σ's action name per state (None where the state is not the system's)."""
        names = self.game.sys_actions
        return [None if a < 0 else names[a] for a in self.strategy.tolist()]

    def adversary_strategy_names(self) -> list[str | None]:
        """τ's action name per state (None where the state is not the environment's)."""
        names = self.game.env_actions
        return [None if a < 0 else names[a] for a in self.adversary_strategy.tolist()]

    def certify(self, *, time_limit: float | None = None) -> bool:
        """Evaluate σ and τ again on the whole game (Win₁ included), each on its own MDP.

        Returns:
            True when the fresh bounds, of width at most ε/64, confirm lo ≤ val(σ) and
            val(τ) ≤ hi at every state up to that width.

        Raises:
            SensynthError: a bound is contradicted (naming the state), or the check did not
                finish within ``time_limit`` seconds.
        """
        holds, failure, _, _, complete = self.core.certify(time_limit)
        if not complete:
            raise SensynthError(
                "Values.certify(): the re-evaluation did not reach its precision within "
                f"time_limit={time_limit}"
            )
        if not holds:
            assert failure is not None
            q = int(failure)
            raise SensynthError(
                f"Values.certify(): state {self.game.state_name(q)} (id {q}): the interval "
                f"[{self.lo[q]:.9g}, {self.hi[q]:.9g}] is not confirmed by its strategies"
            )
        return True

    def to_json(self) -> dict[str, Any]:
        """The JSON contract of ``sensynth solve --value``: lo and hi per state, ε, initial."""
        lo, hi = self.initial
        return {
            "lo": [float(x) for x in self.lo.tolist()],
            "hi": [float(x) for x in self.hi.tolist()],
            "epsilon": self.epsilon,
            "initial": [lo, hi],
            "complete": self.complete,
        }

    def __repr__(self) -> str:
        lo, hi = self.initial
        return (
            f"Values(initial=[{lo:.6g}, {hi:.6g}], epsilon={self.epsilon:g}, "
            f"complete={self.complete}, states={self.game.num_states})"
        )


def check_epsilon(epsilon: Any, context: str = "values()") -> float:
    """``epsilon`` as a float strictly between 0 and 1, or an InvalidArgumentError."""
    if isinstance(epsilon, (bool, np.bool_)) or not isinstance(epsilon, numbers.Real):
        raise InvalidArgumentError(f"{context}: epsilon must be a number, got {epsilon!r}")
    e = float(epsilon)
    if not (math.isfinite(e) and 0.0 < e < 1.0):
        raise InvalidArgumentError(
            f"{context}: epsilon must be strictly between 0 and 1, got {epsilon!r}"
        )
    return e


def values(
    game: Game,
    epsilon: float = DEFAULT_EPSILON,
    *,
    solution: Solution | None = None,
    time_limit: float | None = None,
    max_iterations: int = 100,
    max_memory: int | None = None,
) -> Values:
    """The values of ``game`` as certified intervals (in Rust, GIL released).

    Args:
        game: A game, with or without random states (a product or an explicit game).
        epsilon: The width hi − lo to reach, strictly between 0 and 1.
        solution: Its complete-information solution, if already computed (else solved here).
        time_limit: Seconds after which the search stops; the bounds stay sound and
            :attr:`Values.complete` tells whether they reached ε.
        max_iterations: Rounds of strategy improvement per side, at most.
        max_memory: Budget in bytes on the solver's working memory (default: 80% of physical
            memory), checked before any work from :data:`BYTES_PER_STATE` and
            :data:`BYTES_PER_EDGE`.

    Raises:
        InvalidArgumentError: ``epsilon`` outside (0, 1), ``time_limit`` not positive,
            ``solution`` of another game.
        BudgetError: The estimated working memory is over ``max_memory``.
    """
    eps = check_epsilon(epsilon)
    if time_limit is not None and not (
        isinstance(time_limit, numbers.Real) and math.isfinite(time_limit) and time_limit > 0
    ):
        raise InvalidArgumentError(f"values(): time_limit must be positive, got {time_limit!r}")
    budget = default_memory_budget() if max_memory is None else int(max_memory)
    need = BYTES_PER_STATE * game.num_states + BYTES_PER_EDGE * game.num_edges
    if budget is not None and need > budget:
        raise BudgetError(
            f"values(): the game's {game.num_states:,} states need about "
            f"{need / 2**30:.1f} GiB of working memory, over the budget of "
            f"{budget / 2**30:.1f} GiB (max_memory; --max-memory on the command line)"
        )
    if solution is None:
        solution = solve(game)
    elif solution.game is not game and not solution.core.game.same_play(game.core):
        raise InvalidArgumentError("values(): solution belongs to another game")
    core = _core.values(solution.core, eps, int(max_iterations), time_limit)
    return Values(solution, core)


__all__ = ["DEFAULT_EPSILON", "Values", "values"]
