"""Exact closed-loop verification of the composite controller, and sensor design.

:func:`verify` explores every configuration (true state, belief) that the composite strategy
can reach, branching over every environment move, every sensing answer the true state
allows and every action in the support of f_P. It reports whether the paper's Assumption 1
holds on all of them (no dead end; otherwise a shortest counterexample), and whether the task
holds almost surely against every environment behaviour (no reachable end component of the
induced Markov decision process avoids F). See docs/verification.md.

Random states (a 2½-player game, owner 3) are chance in that Markov decision process, like the
controller's randomisation: an end component keeps every branch of a random configuration
inside, so the verdict is almost-sure satisfaction over nature's and the controller's coins,
against every behaviour of the (adversarial) environment. Every :class:`Verification` says so:
``nature`` is ``"random"`` when the game has random states (``"none"`` otherwise) and
``nature_as`` maps its verdict to how random states are read in it, ``{"almost_sure":
"chance"}`` (docs/exact.md, "Random states").

:func:`design_sensors` drops sensors greedily (most expensive first) while the closed loop
stays dead-end free and almost-sure winning.
"""

from __future__ import annotations

import numbers
from collections.abc import Callable, Mapping, Sequence
from contextlib import AbstractContextManager, nullcontext
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from . import _core
from .arguments import expect
from .errors import DeadEndError, InvalidArgumentError
from .game import Game
from .planner import DEFAULT_SENSING_BUDGET, Act, Planner, Sense
from .sim import simulate
from .solve import Solution, solve

DEFAULT_MAX_CONFIGURATIONS: int = _core.DEFAULT_MAX_CONFIGURATIONS
# Path step kinds: the core's names, as the CLI and docs spell them.
_KINDS = {"sensing": "sense", "system": "act", "environment": "env"}


@dataclass(frozen=True)
class PathStep:
    """One step of a closed-loop path: ``kind`` is ``sense``, ``act`` or ``env``."""

    kind: str
    name: str
    value: bool | None
    state: int
    obs: int


@dataclass(frozen=True)
class ClosedLoopPath:
    """A run of the closed loop from a true initial state, and the belief at its end."""

    initial_state: int
    steps: list[PathStep]
    belief: list[int]


#: How :func:`verify` reads random states in its verdict (the same for every game).
VERIFY_NATURE_AS: dict[str, str] = {"almost_sure": "chance"}


def nature_of(game: Game) -> str:
    """``"random"`` when ``game`` has random states (owner 3), else ``"none"``."""
    return "random" if game.has_random else "none"


@dataclass(frozen=True)
class Verification:
    """The verdict of :func:`verify` (see the module docstring).

    ``nature`` is ``"random"`` when the game has random states, else ``"none"``;
    ``nature_as`` maps the verdict ``almost_sure`` to how random states are read in it:
    ``"chance"`` (each successor with its positive probability; the environment stays an
    adversary).
    """

    mode: str
    configurations: int
    beliefs: int
    complete: bool
    losing_initial: list[int]
    dead_end_free: bool
    dead_ends: int
    almost_sure: bool | None
    counterexample: ClosedLoopPath | None = None
    losing_loop: ClosedLoopPath | None = None
    loop_configurations: list[tuple[int, list[int]]] = field(default_factory=list)
    nature: str = "none"
    nature_as: dict[str, str] = field(default_factory=lambda: dict(VERIFY_NATURE_AS))
    #: Sound bounds [lo, hi] (width ≤ 1e-9) on the probability that the task holds in the
    #: closed loop: nature and the controller's coins by their probabilities, the worst case
    #: over the environment and the initial states; a dead end counts as a failure, an
    #: initial belief outside Win₁ as 0. None when the exploration is incomplete.
    #: ``almost_sure`` is the case probability = 1.
    probability: tuple[float, float] | None = None

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return asdict(self)


def _path(game: Game, raw: dict[str, Any] | None) -> ClosedLoopPath | None:
    if raw is None:
        return None
    names = {"sense": game.sensor_names, "act": game.sys_actions, "env": game.env_actions}
    steps = [
        PathStep(_KINDS[k], names[_KINDS[k]][i], v, int(s), int(o))
        for k, i, v, s, o in raw["steps"]
    ]
    return ClosedLoopPath(int(raw["initial_state"]), steps, [int(q) for q in raw["belief"]])


def verify(
    game: Game,
    solution: Solution | None = None,
    *,
    mode: str = "paper",
    sensing_budget: int = DEFAULT_SENSING_BUDGET,
    max_configurations: int = DEFAULT_MAX_CONFIGURATIONS,
    controller: Any = None,
) -> Verification:
    """Verify the composite controller with progress mode ``mode`` (exact, not sampled).

    With ``controller`` (an :class:`~sensynth.exact.ExactController`, or the
    :class:`~sensynth.exact.ExactResult` holding one) the exact controller is verified
    instead, on the same terms: it randomises uniformly over its choices, its dead ends are
    configurations where it has none, and ``mode`` is ``exact-sure`` or ``exact-almost-sure``.
    Past ``max_configurations`` the result has ``complete=False`` and ``almost_sure=None``.
    """
    expect(game, Game, "verify()", "game")
    if controller is not None:
        from .exact import controller_of

        ctrl = controller_of(game, controller, "verify()")
        if mode != "paper" or sensing_budget != DEFAULT_SENSING_BUDGET:
            what = f"mode={mode!r}" if mode != "paper" else f"sensing_budget={sensing_budget!r}"
            raise InvalidArgumentError(
                f"verify(): {what} is an option of the composite controller; an exact "
                "controller has neither (its mode is exact-sure or exact-almost-sure)"
            )
        if solution is not None:
            raise InvalidArgumentError(
                "verify(): give a solution (the composite controller) or an exact controller, "
                "not both"
            )
        return _verification(game, ctrl.core.verify(max_configurations))
    given = solution if solution is not None else solve(game)
    sol = expect(given, Solution, "verify()", "solution")
    return _verification(
        game, _core.verify(game.core, sol.core, mode, sensing_budget, max_configurations)
    )


def _verification(game: Game, raw: dict[str, Any]) -> Verification:
    return Verification(
        mode=raw["mode"],
        configurations=int(raw["configurations"]),
        beliefs=int(raw["beliefs"]),
        complete=bool(raw["complete"]),
        losing_initial=[int(q) for q in raw["losing_initial"]],
        dead_end_free=bool(raw["dead_end_free"]),
        dead_ends=int(raw["dead_ends"]),
        almost_sure=raw["almost_sure"],
        counterexample=_path(game, raw["counterexample"]),
        losing_loop=_path(game, raw["losing_loop"]),
        loop_configurations=[(int(q), [int(x) for x in b]) for q, b in raw["loop_configurations"]],
        nature=nature_of(game),
        probability=None if raw["probability"] is None else tuple(raw["probability"]),
    )


def replay(
    game: Game,
    path: ClosedLoopPath,
    *,
    solution: Solution | None = None,
    mode: str = "paper",
    sensing_budget: int = DEFAULT_SENSING_BUDGET,
) -> bool:
    """Drive a :class:`Planner` along ``path``; True iff it then meets a dead end.

    Each sensing step must be what the planner asks for, each action must be in the support
    of f_P (or of the dead-end fallback), and each observation must be the one recorded.
    """
    expect(path, ClosedLoopPath, "replay()", "path")
    sol = solution if solution is not None else solve(game)
    p = Planner(game, sol, mode=mode, sensing_budget=sensing_budget)
    p.reset(state=path.initial_state)
    for k, step in enumerate(path.steps):
        if step.kind == "sense":
            d = p.decide()
            if not isinstance(d, Sense) or d.sensor != step.name:
                raise InvalidArgumentError(f"replay(): step {k}: the planner chose {d}, not {step}")
            p.sensed(step.name, bool(step.value))
        elif step.kind == "act":
            support = p.progress_support(p.belief)
            if support is None:
                support = p.allowed_actions(p.belief)
            if step.name not in support:
                raise InvalidArgumentError(
                    f"replay(): step {k}: {step.name} is not a planner choice"
                )
            p.acted(step.name, step.obs)
        elif step.kind == "env":
            p.env_moved(step.obs)
        else:
            raise InvalidArgumentError(f"replay(): step {k}: unknown kind {step.kind!r}")
    if game.owner[int(p.belief[0])] != 1:
        return False  # the path ends at the environment's turn: no decision to take
    before = len(p.dead_ends)
    try:
        d = p.decide()
    except DeadEndError:  # a dead end without fallback
        return len(p.dead_ends) > before
    return len(p.dead_ends) > before and isinstance(d, Act)


def _cost(c: Any) -> float:
    if isinstance(c, bool) or not isinstance(c, numbers.Real):
        raise InvalidArgumentError(f"design_sensors(): a cost must be a number, got {c!r}")
    return float(c)


@dataclass(frozen=True)
class SensorDesign:
    """The outcome of :func:`design_sensors`."""

    sensors: list[str]
    cost: float
    full_set_ok: bool
    verifications: int
    candidates: int

    def figures(self) -> dict[str, Any]:
        """The design as the figures of ``sensynth sensors --json``."""
        return {
            "candidates": self.candidates,
            "chosen": self.sensors,
            "num_chosen": len(self.sensors),
            "cost": self.cost,
            "full_set_ok": self.full_set_ok,
            "verifications": self.verifications,
        }


def compare_sensor_sets(
    game: Game,
    solution: Solution,
    chosen: Sequence[str],
    *,
    mode: str = "paper",
    steps: int = 1000,
    seeds: int = 5,
    first_seed: int = 0,
    on_set: Callable[[str], AbstractContextManager[Any]] | None = None,
) -> dict[str, dict[str, float]]:
    """Simulate the full and the chosen sensor set on the same seeds.

    Returns, for ``"full"`` and ``"chosen"``: sensing actions and F visits per 1000 steps and
    the dead ends over the runs. ``on_set(label)`` may wrap each set's runs (a progress
    display).
    """
    out: dict[str, dict[str, float]] = {}
    total = steps * seeds
    for label, g in (("full", game), ("chosen", game.with_sensors(list(chosen)))):
        with on_set(label) if on_set is not None else nullcontext():
            counts = [
                simulate(g, solution, steps=steps, seed=s, mode=mode).summary()
                for s in range(first_seed, first_seed + seeds)
            ]
        out[label] = {
            "sensing_per_1000": 1000 * sum(c["sensing_actions"] for c in counts) / total,
            "f_visits_per_1000": 1000 * sum(c["f_visits"] for c in counts) / total,
            "dead_ends": sum(c["dead_ends"] for c in counts),
        }
    return out


def design_sensors(
    game: Game,
    solution: Solution | None = None,
    *,
    mode: str = "paper",
    costs: Mapping[str, float] | Sequence[float] | None = None,
    sensing_budget: int = DEFAULT_SENSING_BUDGET,
    max_configurations: int = DEFAULT_MAX_CONFIGURATIONS,
) -> SensorDesign:
    """Greedy sensor design with re-verification (see the module docstring).

    Args:
        game: The game with the candidate sensors.
        solution: Its solution.
        mode: Progress mode the design must work for.
        costs: Cost per sensor (by name or in order); default 1 each.
        sensing_budget: Node budget of one sensing search.
        max_configurations: Budget of each verification.
    """
    expect(game, Game, "design_sensors()", "game")
    sol = expect(
        solution if solution is not None else solve(game), Solution, "design_sensors()", "solution"
    )
    names = game.sensor_names
    if costs is not None and not isinstance(costs, (Mapping, Sequence, np.ndarray)):
        raise InvalidArgumentError(
            f"design_sensors(): costs: expected a list or a dict of numbers, got {costs!r}"
        )
    if costs is None:
        cost_list = [1.0] * len(names)
    elif isinstance(costs, Mapping):
        unknown = [k for k in costs if k not in names]
        if unknown:
            raise InvalidArgumentError(f"design_sensors(): unknown sensor {unknown[0]!r} in costs")
        cost_list = [_cost(costs.get(n, 1.0)) for n in names]
    else:
        cost_list = [_cost(c) for c in costs]
    keep, cost, ok, n = _core.design_sensors(
        game.core, sol.core, mode, cost_list, sensing_budget, max_configurations
    )
    return SensorDesign([names[i] for i in keep], float(cost), bool(ok), int(n), len(names))


__all__ = [
    "ClosedLoopPath",
    "PathStep",
    "SensorDesign",
    "Verification",
    "compare_sensor_sets",
    "design_sensors",
    "replay",
    "verify",
]
