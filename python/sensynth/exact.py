"""The exact partial-information solution, side by side with the paper's composite method.

The system sees only observations; its *knowledge* K is the set of states consistent with
what it saw (the update law of :class:`sensynth.Planner`'s belief). At a system turn it
takes a sensing action enabled on all of K (the answer is the sensor's truth at the true
state; no state changes, the environment gets no turn) or a physical action enabled at
every state of K; the environment resolves the rest and the true state stays hidden. The
objective is that the *true* play visits F infinitely often (F need not be observable).

:func:`solve_exact` decides, for every initial state,

- **sure** winning with deterministic observation-based strategies: the knowledge game
  with Miyano–Hayashi obligation sets (which consistent histories still owe a visit to F),
  solved on antichains of maximal (K, O) pairs (``mode="antichain"``, after Chatterjee,
  Doyen, Henzinger and Raskin 2007) or by explicit subset construction
  (``mode="explicit"``);
- **almost-sure** winning with randomised observation-based strategies: the belief-support
  fixpoint of the same paper on the reachable knowledge sets.

With sensing, both are solved by default on the game in which every informative sensor is
read before each physical action (sensing as observation: same verdicts, since sensing is
free and a system that knows more can simulate one that knows less; far fewer knowledge
sets), where sensor availability is constant on the refined observations
(``sensing_reduction``; the result's ``sensing_reduced`` says whether it applied).

Each comes with a finite controller (:class:`ExactController`); :func:`simulate_exact`
runs one against the uniform environment. See docs/exact.md for the algorithms and proofs.

Random states (owner 3, a 2½-player game) are read differently by the two questions. Sure
winning reads them as the environment's: an adversary (the answer is that of
``game.adversarial()``). Almost-sure winning reads them as chance, under POMDP semantics:
nature takes each successor with a positive probability, so in the belief-support fixpoint a
random knowledge set is safe only when all its outcomes are, and a random configuration
joins the positive attractor as soon as one successor does; the environment stays an
adversary. Every :class:`ExactResult` says so: ``nature`` is ``"random"`` when the game has
random states (``"none"`` otherwise) and ``nature_as`` maps each verdict it was asked for to
how random states are read in it, ``"adversarial"`` (``sure``) or ``"chance"``
(``almost_sure``); docs/exact.md, "Random states".
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _core
from .arguments import expect, natural
from .errors import InvalidArgumentError
from .game import Game

if TYPE_CHECKING:
    from .verify import Verification

#: Default budget on knowledge sets (explicit nodes, antichain elements).
DEFAULT_MAX_SETS: int = _core.DEFAULT_MAX_SETS
#: Default budget on closed-loop configurations of :meth:`ExactController.verify`.
DEFAULT_MAX_CONFIGURATIONS: int = _core.DEFAULT_MAX_CONFIGURATIONS
#: Default budget on the size of one antichain.
DEFAULT_MAX_ANTICHAIN: int = _core.DEFAULT_MAX_ANTICHAIN
OBJECTIVES = ("sure", "almost-sure", "both")
MODES = ("antichain", "explicit")
#: How each verdict reads random states: sure winning as an adversary, almost-sure winning
#: as chance (POMDP semantics).
NATURE_AS: dict[str, str] = {"sure": "adversarial", "almost_sure": "chance"}

#: ``progress(phase, sets, largest_antichain, seconds)``; return False to stop.
ProgressCallback = Callable[[str, int, int, float], "bool | None"]


@dataclass(frozen=True)
class ExactMove:
    """A move of the controller: ``kind`` is ``"sense"`` (a sensor) or ``"act"``."""

    kind: str
    name: str
    id: int


class ExactController:
    """An exact winning strategy as a finite controller over knowledge sets.

    A ``"sure"`` controller's memory is (K, O): the knowledge set and its obligation set
    (start with the states of K₀ outside F); any of its choices keeps the play sure-winning. An
    ``"almost-sure"`` controller's memory is K; play its choices uniformly.
    """

    def __init__(self, game: Game, core: _core.ExactController) -> None:
        self.game = game
        self.core = core

    @property
    def kind(self) -> str:
        """``"sure"`` or ``"almost-sure"``."""
        return self.core.kind

    @property
    def sensing(self) -> bool:
        """May the controller sense?"""
        return self.core.sensing

    @property
    def sensing_reduced(self) -> bool:
        """Was it solved with sensing as observation?

        Its choices at a knowledge set that a sensor still splits are then the sensors
        splitting it most evenly.
        """
        return self.core.sensing_reduced

    def _move(self, kind: str, i: int) -> ExactMove:
        names = self.game.sensor_names if kind == "sense" else self.game.sys_actions
        return ExactMove(kind, names[i], i)

    def choices(self, knowledge: Any, obligation: Any = None) -> list[ExactMove]:
        """The winning moves at a system knowledge set (empty where it is losing)."""
        raw = self.core.choices(
            np.asarray(knowledge), None if obligation is None else np.asarray(obligation)
        )
        return [self._move(k, int(i)) for k, i in raw]

    def is_winning(self, knowledge: Any, obligation: Any = None) -> bool:
        """Is the knowledge set (with its obligation set, for a sure controller) winning?"""
        return self.core.is_winning(
            np.asarray(knowledge), None if obligation is None else np.asarray(obligation)
        )

    def step(
        self, knowledge: Any, obligation: Any, move: ExactMove | None, result: int
    ) -> tuple[list[int], list[int]]:
        """The memory after ``move`` (None: an environment move) with ``result``.

        ``result`` is the observation after a physical move, 1/0 a sensing answer.
        """
        kind, i = (None, 0) if move is None else (move.kind, move.id)
        k, o = self.core.step(np.asarray(knowledge), np.asarray(obligation), kind, i, result)
        return list(k), list(o)

    def verify(self, max_configurations: int = DEFAULT_MAX_CONFIGURATIONS) -> Verification:
        """Verify this controller in closed loop: ``sensynth.verify(game, controller=self)``."""
        from .verify import verify

        return verify(self.game, controller=self, max_configurations=max_configurations)

    def __repr__(self) -> str:
        return f"ExactController({self.kind}, sensing={self.sensing})"


def nature_as_of(objective: str) -> dict[str, str]:
    """The verdicts of ``objective`` and how each reads random states (:data:`NATURE_AS`)."""
    keys = {"sure": ["sure"], "almost-sure": ["almost_sure"]}.get(objective, list(NATURE_AS))
    return {k: NATURE_AS[k] for k in keys}


@dataclass(frozen=True)
class ExactResult:
    """The verdicts of :func:`solve_exact` (None: not computed, or incomplete).

    ``sure_implied``: ``sure`` is False because almost-sure winning is lost (a sure win would
    be an almost-sure one), so the sure part was not run; ``order``: the parts in the order
    they ran. ``nature`` is ``"random"`` when the game has random states, else ``"none"``;
    ``nature_as`` maps each verdict asked for (``sure``, ``almost_sure``) to how random
    states are read in it: ``"adversarial"`` (sure: as the environment's) or ``"chance"``
    (almost sure: each successor with a positive probability).
    """

    sure: bool | None
    almost_sure: bool | None
    sensing: bool
    objective: str
    mode: str
    knowledge_sets: int
    antichain_max: int
    complete: bool
    time_s: float
    stopped: str | None
    almost_sure_implied: bool
    sensing_reduced: bool
    sure_controller: ExactController | None
    almost_sure_controller: ExactController | None
    nature: str = "none"
    nature_as: dict[str, str] = field(default_factory=lambda: dict(NATURE_AS))
    sure_implied: bool = False
    order: tuple[str, ...] = ()

    @property
    def controller(self) -> ExactController | None:
        """The sure controller if sure winning, else the almost-sure one, else any."""
        if self.sure and self.sure_controller is not None:
            return self.sure_controller
        return self.almost_sure_controller or self.sure_controller

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (the CLI's keys)."""
        skip = ("sure_controller", "almost_sure_controller")
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name not in skip}
        out["order"] = list(self.order)
        return out


def solve_exact(
    game: Game,
    *,
    sensing: bool = True,
    objective: str = "both",
    mode: str = "antichain",
    max_sets: int = DEFAULT_MAX_SETS,
    max_antichain: int | None = None,
    time_limit: float | None = None,
    progress: ProgressCallback | None = None,
    sensing_reduction: bool = True,
) -> ExactResult:
    """Decide sure and/or almost-sure winning under partial observation (see module docs).

    Random states are adversarial for ``sure`` and chance for ``almost_sure`` (the result's
    ``nature`` and ``nature_as`` say so). Past a budget the result has ``complete=False``
    and the unfinished verdicts are None.

    With ``objective="both"`` the two parts run one after the other, each with its own
    ``max_sets`` and ``max_antichain`` (the antichain bounds the sure part only), so that one
    that gives up leaves the other its answer. On a game with random states (a probabilistic
    model, whose questions are almost-sure ones) almost-sure winning runs first, and when it
    is lost so is sure winning (``sure_implied``); otherwise sure winning runs first, and a
    sure win answers almost-sure too (``almost_sure_implied``). A ``time_limit`` bounds the
    whole call: the first part gets at most three quarters of it, the second what is left.
    ``sensing_reduction=False`` keeps sensing as moves of the knowledge game (the unreduced
    construction, for comparison).
    """
    expect(game, Game, "solve_exact()", "game")
    for name, flag in (("sensing", sensing), ("sensing_reduction", sensing_reduction)):
        if not isinstance(flag, (bool, np.bool_)):
            raise InvalidArgumentError(f"solve_exact(): {name}: expected a bool, got {flag!r}")
    if objective not in OBJECTIVES:
        raise InvalidArgumentError(
            f"solve_exact(): objective {objective!r} is not one of {', '.join(OBJECTIVES)}"
        )
    if mode not in MODES:
        raise InvalidArgumentError(f"solve_exact(): mode {mode!r} is not one of {', '.join(MODES)}")
    natural(max_sets, "solve_exact()", "max_sets")
    if max_antichain is None:
        max_antichain = DEFAULT_MAX_ANTICHAIN
    elif mode == "explicit" or objective == "almost-sure":
        # Refused rather than ignored: only the antichain search of sure winning has one.
        raise InvalidArgumentError(
            "solve_exact(): max_antichain bounds the antichain search of sure winning "
            f"(mode 'antichain', objective 'sure' or 'both'), not mode {mode!r} with "
            f"objective {objective!r}"
        )
    natural(max_antichain, "solve_exact()", "max_antichain")
    if time_limit is not None:
        if isinstance(time_limit, bool) or not isinstance(time_limit, (int, float)):
            raise InvalidArgumentError(
                f"solve_exact(): time_limit: expected seconds, got {time_limit!r}"
            )
        if not math.isfinite(time_limit) or time_limit <= 0:
            raise InvalidArgumentError(
                f"solve_exact(): time_limit must be a positive number of seconds, got {time_limit}"
            )
    if progress is not None and not callable(progress):
        raise InvalidArgumentError("solve_exact(): progress must be callable")

    def run(part: str, limit: float | None) -> Any:
        return _core.solve_exact(
            game.core,
            bool(sensing),
            part,
            mode,
            max_sets,
            max_antichain,
            None if limit is None else float(limit),
            progress,
            bool(sensing_reduction),
        )

    start = time.perf_counter()
    if objective != "both":
        parts = [(objective, run(objective, time_limit))]
    else:
        first, second = ("almost-sure", "sure") if game.has_random else ("sure", "almost-sure")
        r1 = run(first, None if time_limit is None else 0.75 * float(time_limit))
        parts = [(first, r1)]
        settled = (first == "sure" and r1.sure is True) or (
            first == "almost-sure" and r1.almost_sure is False
        )
        if not settled:
            left = None
            if time_limit is not None:
                # At least a moment: a small second part still answers within its first tick.
                left = max(float(time_limit) - (time.perf_counter() - start), 1e-3)
            parts.append((second, run(second, left)))
    got = dict(parts)
    rs, ra = got.get("sure"), got.get("almost-sure")
    sure = None if rs is None else rs.sure
    almost_sure = None if ra is None else ra.almost_sure
    almost_sure_implied = objective == "both" and sure is True and ra is None
    sure_implied = objective == "both" and almost_sure is False and rs is None
    if almost_sure_implied:
        almost_sure = True
    if sure_implied:
        sure = False
    stops = [f"{part}: {r.stopped}" for part, r in parts if r.stopped]
    if objective != "both" and stops:
        stops = [parts[0][1].stopped]
    sc = None if rs is None else rs.sure_controller
    ac = None if ra is None else ra.almost_sure_controller
    return ExactResult(
        sure=sure,
        almost_sure=almost_sure,
        sensing=bool(sensing),
        objective=objective,
        mode=mode,
        knowledge_sets=sum(int(r.knowledge_sets) for _, r in parts),
        antichain_max=max(int(r.antichain_max) for _, r in parts),
        complete=all(bool(r.complete) for _, r in parts),
        time_s=time.perf_counter() - start if len(parts) > 1 else float(parts[0][1].time_s),
        stopped="; ".join(stops) if stops else None,
        almost_sure_implied=almost_sure_implied,
        sensing_reduced=any(bool(r.sensing_reduced) for _, r in parts),
        sure_controller=None if sc is None else ExactController(game, sc),
        almost_sure_controller=None if ac is None else ExactController(game, ac),
        nature="random" if game.has_random else "none",
        nature_as=nature_as_of(objective),
        sure_implied=sure_implied,
        order=tuple(part for part, _ in parts),
    )


def controller_of(game: Game, controller: Any, context: str) -> ExactController:
    """The exact controller given, or held by an :class:`ExactResult`, of ``game``."""
    expect(game, Game, context, "game")
    ctrl = controller.controller if isinstance(controller, ExactResult) else controller
    if ctrl is None:
        raise InvalidArgumentError(f"{context}: the result holds no controller")
    expect(ctrl, ExactController, context, "controller")
    if not ctrl.game.core.same_play(game.core):
        raise InvalidArgumentError(f"{context}: the controller belongs to another game")
    return ctrl


def simulate_exact(
    game: Game,
    controller: ExactController | ExactResult,
    *,
    steps: int = 1000,
    seed: int = 0,
) -> dict[str, Any]:
    """Run an exact controller against the uniform environment for ``steps`` steps.

    The run is simulated in the core; the same seed gives the same run. The initial state is
    drawn uniformly among the initial states; a random state moves by its probabilities. A
    step is one sensing action, one physical action or one environment (or random) move, as
    in :func:`sensynth.simulate`; the controller picks uniformly among its choices. Returns
    totals and figures per 1000 steps comparable with ``simulate(...).summary()``
    (``f_visits`` counts moves landing in F).
    """
    ctrl = controller_of(game, controller, "simulate_exact()")
    natural(steps, "simulate_exact()", "steps")
    natural(seed, "simulate_exact()", "seed")
    run = ctrl.core.simulate(steps, seed)
    counts = {
        key: int(run[key])
        for key in ("sensing_actions", "physical_actions", "environment_moves", "f_visits")
    }
    done = int(run["steps"])
    per = {f"{key}_per_1000": 1000 * v / done if done else 0.0 for key, v in counts.items()}
    max_k, stopped = int(run["max_knowledge"]), run["stopped"]
    return {"steps": done, **counts, **per, "max_knowledge": max_k, "stopped": stopped}


__all__ = [
    "DEFAULT_MAX_ANTICHAIN",
    "DEFAULT_MAX_SETS",
    "ExactController",
    "ExactMove",
    "ExactResult",
    "simulate_exact",
    "solve_exact",
]
