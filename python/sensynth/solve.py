"""The complete-information solution of a Büchi game.

``solve(game)`` returns Win₁, the canonical rank layers W₀…W_m of the final attractor, a
memoryless sure-winning strategy WS consistent with the ranks and allow(q) (the actions whose
successor is in Win₁). On a game with random states (a 2½-player game) Win₁ is the
almost-sure winning region and WS an almost-sure winning strategy, with positive-probability
progress (:attr:`Solution.semantics`). See ``crates/sensynth-core/src/solve/buchi.rs`` for
the algorithm and docs/stochastic.md for the proofs.
"""

from __future__ import annotations

import numbers
import warnings
from functools import cached_property
from typing import Any

import numpy as np

from . import _core
from .arguments import expect
from .errors import InvalidArgumentError
from .game import Game, Player

#: :attr:`Solution.semantics` of a game without random states: Win₁ is sure winning.
SURE = "sure"
#: :attr:`Solution.semantics` of a game with random states: Win₁ is almost-sure winning.
ALMOST_SURE = "almost-sure"


class Solution:
    """Win₁, ranks, WS and allow of a game, as numpy arrays with named lookups.

    A solution holds the game it was computed for (the core checks that every later use is
    with that game, or with one that differs from it only in its sensors).
    """

    def __init__(self, game: Game, core: _core.Solution) -> None:
        """Pair a core solution with its game (:func:`solve` makes both).

        Args:
            game: The game ``core`` was computed for, or one that differs from it only in its
                sensors.
            core: The core's solution.

        Raises:
            InvalidArgumentError: ``game`` is not a Game, ``core`` not a core solution, or
                ``core`` was computed for another game.
        """
        expect(game, Game, "Solution()", "game")
        expect(core, _core.Solution, "Solution()", "core")
        if not core.game.same_play(game.core):
            raise InvalidArgumentError(
                "Solution(): core was computed for another game than game "
                "(solve(game) makes the pair)"
            )
        self.game = game
        self.core = core

    def _state(self, q: Any, context: str) -> int:
        """``q`` as a state id of the game, or an error naming the call and the state."""
        if isinstance(q, (bool, np.bool_)) or not isinstance(q, numbers.Integral):
            raise InvalidArgumentError(
                f"{context}: state: expected a state id (an integer), got {q!r}"
            )
        v = int(q)
        n = self.game.num_states
        if not 0 <= v < n:
            raise InvalidArgumentError(
                f"{context}: state {v} does not exist (the game has {n} states)"
            )
        return v

    @cached_property
    def win(self) -> np.ndarray:
        """Bool mask of Win₁."""
        return np.asarray(self.core.win)

    @cached_property
    def rank(self) -> np.ndarray:
        """Rank layer per state, -1 outside Win₁."""
        return np.asarray(self.core.rank)

    @cached_property
    def strategy(self) -> np.ndarray:
        """WS action id per state, -1 where undefined (environment states, outside Win₁)."""
        return np.asarray(self.core.strategy)

    @cached_property
    def allowed(self) -> np.ndarray:
        """Per edge (CSR order of ``game.edges()``): does it lead into Win₁?"""
        return np.asarray(self.core.allowed)

    @property
    def num_layers(self) -> int:
        """Number of rank layers m + 1."""
        return int(self.core.num_layers)

    @property
    def semantics(self) -> str:
        """The question Win₁ answers: ``"sure"``, or ``"almost-sure"`` with random states.

        Almost sure: the task holds with probability 1 against every environment, nature
        moving by its probabilities (:attr:`Game.has_random`).
        """
        return ALMOST_SURE if self.game.has_random else SURE

    @property
    def initial_winning(self) -> bool:
        """Is every initial state in Win₁?"""
        return bool(np.all(self.win[self.game.initial]))

    @property
    def losing_initial(self) -> np.ndarray:
        """Initial states outside Win₁."""
        init = self.game.initial
        return init[~self.win[init]]

    def layers(self) -> list[np.ndarray]:
        """W₀, …, W_m as arrays of state ids."""
        order = np.argsort(self.rank, kind="stable")
        r = self.rank[order]
        keep = r >= 0
        order, r = order[keep], r[keep]
        bounds = np.searchsorted(r, np.arange(self.num_layers + 1))
        return [order[bounds[i] : bounds[i + 1]] for i in range(self.num_layers)]

    def strategy_name(self, q: int) -> str | None:
        """Name of WS(q), or None.

        Raises:
            InvalidArgumentError: ``q`` is not a state of the game.
        """
        a = int(self.strategy[self._state(q, "strategy_name()")])
        return None if a < 0 else self.game.sys_actions[a]

    def strategy_names(self) -> list[str | None]:
        """WS action name per state (None where undefined)."""
        names = self.game.sys_actions
        return [None if a < 0 else names[a] for a in self.strategy.tolist()]

    def allow(self, q: int) -> list[str]:
        """Names of the system actions (allow(q)) at ``q`` whose successor is in Win₁.

        Raises:
            InvalidArgumentError: ``q`` is not a state of the game.
        """
        q = self._state(q, "allow()")
        if self.game.owner[q] != Player.SYSTEM:
            return []
        lo, hi = int(self.game.offsets[q]), int(self.game.offsets[q + 1])
        _, a, _ = self.game.edges()
        names = self.game.sys_actions
        return [names[a[e]] for e in range(lo, hi) if self.allowed[e]]

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        """Pickle the solution with its game (a product's arena and automaton included).

        Unpickled, ``solution.game`` is the restored game, and the two belong together as
        before (a game pickled on its own is another game).
        """
        aut = self.game.automaton
        return (
            _restore,
            (
                bytes(self.core.to_bytes()),
                None if aut is None else aut.hoa,
                getattr(aut, "formula", None),
            ),
        )

    def certify(self) -> str | None:
        """The certificate check of the solution against its game, independent of the solver.

        Returns None, or the first violated property.
        """
        return self.core.certify()

    def verify(self) -> str | None:
        """Deprecated: the old name of :meth:`certify`, which it calls.

        Renamed so as not to be confused with :func:`sensynth.verify`, the closed-loop
        verification. Returns None, or the first violated property.
        """
        warnings.warn(
            "Solution.verify() is deprecated: use Solution.certify() (the same check)",
            DeprecationWarning,
            stacklevel=2,
        )
        return self.certify()

    def __repr__(self) -> str:
        return (
            f"Solution({int(self.win.sum())}/{self.game.num_states} winning, "
            f"{self.num_layers} layers, initial_winning={self.initial_winning})"
        )


def _restore(data: bytes, hoa: str | None, formula: str | None) -> Solution:
    from .game import Arena
    from .ltl import Automaton

    core = _core.Solution.from_bytes(data)
    g = core.game
    arena = Arena(g.arena) if g.is_product and g.arena is not None else None
    aut = None if hoa is None else Automaton(core=_core.Dba.from_hoa(hoa), hoa=hoa, formula=formula)
    return Solution(Game(g, arena=arena, automaton=aut), core)


def solve(game: Game) -> Solution:
    """Solve the Büchi game ``game`` with complete information (in Rust, GIL released)."""
    return Solution(game, _core.solve_buchi(game.core))


__all__ = ["ALMOST_SURE", "SURE", "Solution", "solve"]
