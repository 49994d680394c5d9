"""Simulation of the composite controller against an environment, in Rust.

A step is one sensing action, one physical system action or one environment move (as in the
paper). The environment is uniform random among its enabled moves (seeded), greedy on a score
array (for example the Wumpus's distance to the robot: the adversarial heuristic of the
gridworld), or a Python callable ``state -> action id | None``. Same seed, same trace.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _core
from .arguments import expect
from .errors import InvalidArgumentError
from .game import Game
from .planner import DEFAULT_SENSING_BUDGET, Planner
from .solve import Solution, solve

if TYPE_CHECKING:
    from .gridworld.scenario import Scenario

#: Step kinds of a trace's ``kind`` column, in code order (defined by the core).
KIND_NAMES: tuple[str, ...] = tuple(_core.STEP_KINDS)
SENSING, SYSTEM, ENVIRONMENT = (KIND_NAMES.index(k) for k in ("sensing", "system", "environment"))


@dataclass
class SimulationResult:
    """A trace as numpy arrays (one entry per step) with summary statistics.

    Attributes:
        kind: 0 sensing, 1 system action, 2 environment move.
        action: Sensor index (sensing) or action id (in the mover's namespace).
        value: Sensor answer (1/0), -1 for physical steps.
        belief_size: Number of game states in the belief after the step.
        state: True game state after the step.
        in_f: True state after the step is accepting.
        decision_ns: Decision time (ns) of sensing and system steps; 0 for the environment.
        fallback: The step was the dead-end fallback.
        sensing_phases: (depth f_S reported, sensing actions used) per sensing phase.
        dead_ends: (belief, reason) per dead end met.
        stopped: Why the run ended early, or None.
        answer: Answer index of sensing steps (drawn at the query), -1 for physical steps.
        crash_steps: Steps after which the true state left Win₁ (or whose action or sensor
            was not enabled at the true state): crashes, see docs/noisy.md.
        risk_bound: Σ of the planner's per-decision bound (δ, or the weight left out at a
            fallback); 0 on an exact game.
        risk_spent: Σ of the posterior weight left outside the sets acted on.
        late_answers: Late answers delivered.
        waits: Decisions that waited for a late answer.
        noisy_fallbacks: Decisions of the noisy rule's fallback.
    """

    game: Game
    kind: np.ndarray
    action: np.ndarray
    value: np.ndarray
    belief_size: np.ndarray
    state: np.ndarray
    in_f: np.ndarray
    decision_ns: np.ndarray
    fallback: np.ndarray
    sensing_phases: list[tuple[int, int]]
    initial_state: int
    dead_ends: list[tuple[list[int], str]] = field(default_factory=list)
    stopped: str | None = None
    belief_offsets: np.ndarray | None = None
    belief_states: np.ndarray | None = None
    answer: np.ndarray | None = None
    crash_steps: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.uint32))
    risk_bound: float = 0.0
    risk_spent: float = 0.0
    late_answers: int = 0
    waits: int = 0
    noisy_fallbacks: int = 0

    def belief(self, step: int) -> np.ndarray:
        """The belief after ``step`` (needs ``record_beliefs=True``); -1 is the initial one."""
        if (
            self.belief_offsets is None
            or self.belief_states is None
            or len(self.belief_offsets) == 0
        ):
            raise InvalidArgumentError("belief(): run simulate(..., record_beliefs=True)")
        if isinstance(step, (bool, np.bool_)) or not isinstance(step, (int, np.integer)):
            raise InvalidArgumentError(f"belief(): step must be an integer, got {step!r}")
        if step < 0:
            raise InvalidArgumentError("belief(): the initial belief is not recorded")
        if step >= self.steps:
            raise InvalidArgumentError(f"belief(): step {step} of a run of {self.steps} steps")
        lo, hi = int(self.belief_offsets[step]), int(self.belief_offsets[step + 1])
        return self.belief_states[lo:hi]

    @property
    def steps(self) -> int:
        """Number of steps."""
        return len(self.kind)

    def action_names(self) -> list[str]:
        """Per step: sensor or action name."""
        sens, sysn, envn = self.game.sensor_names, self.game.sys_actions, self.game.env_actions
        names = (sens, sysn, envn)
        return [names[k][a] for k, a in zip(self.kind.tolist(), self.action.tolist())]

    def summary(self) -> dict[str, Any]:
        """Totals of the run.

        F visits count physical moves landing in F; decision times cover sensing and system
        steps.
        """
        phys = self.kind != SENSING
        dec = self.decision_ns[self.kind != ENVIRONMENT]
        return {
            "steps": self.steps,
            "f_visits": int(np.sum(self.in_f & phys)),
            "sensing_actions": int(np.sum(self.kind == SENSING)),
            "physical_actions": int(np.sum(self.kind == SYSTEM)),
            "environment_moves": int(np.sum(self.kind == ENVIRONMENT)),
            "max_belief": int(self.belief_size.max()) if self.steps else 0,
            "mean_belief": float(self.belief_size.mean()) if self.steps else 0.0,
            "mean_decision_us": float(dec.mean() / 1e3) if dec.size else 0.0,
            "p99_decision_us": float(np.percentile(dec, 99) / 1e3) if dec.size else 0.0,
            "dead_ends": len(self.dead_ends),
            "fallback_actions": int(self.fallback.sum()),
            "max_sensing_depth": max((d for d, _ in self.sensing_phases), default=0),
            "stopped": self.stopped,
            "crashes": int(len(self.crash_steps)),
            "risk_bound": float(self.risk_bound),
            "risk_spent": float(self.risk_spent),
            "readings": int(np.sum(self.kind == SENSING)),
            "late_answers": int(self.late_answers),
            "waits": int(self.waits),
            "noisy_fallbacks": int(self.noisy_fallbacks),
        }

    def to_html(
        self,
        path: str | Path | None = None,
        *,
        scenario: Scenario | None = None,
        solution: Solution | None = None,
        mode: str | None = None,
    ) -> str:
        """The run as one self-contained interactive HTML page (see docs/replay.md).

        Needs ``record_beliefs=True``. Without ``scenario`` the page lists the belief's states
        and the step table; with the gridworld scenario of the run it draws the grid.

        Args:
            path: An ``.html`` file to write atomically as well, or None.
            scenario: The gridworld scenario the run's game came from (its world is drawn).
            solution: The game's solution (recomputed if omitted: the winning overlay).
            mode: The progress mode of the run (the scenario's by default), for the reasons.

        Returns:
            The page.

        Raises:
            InvalidArgumentError: Beliefs were not recorded, or the run is over the replay's
                step limit (``sensynth.viewer.MAX_REPLAY_STEPS``).
            OutputError: ``path`` cannot be written.
        """
        from .viewer import to_html

        return to_html(self, path, scenario=scenario, solution=solution, mode=mode)

    def _repr_html_(self) -> str | None:
        """The replay in a sandboxed iframe (Jupyter); None (the plain repr) if it has none."""
        from .viewer import MAX_REPLAY_STEPS, iframe, to_html

        if self.belief_offsets is None or not 0 < self.steps <= MAX_REPLAY_STEPS:
            return None
        return iframe(to_html(self))

    def table(self) -> dict[str, np.ndarray]:
        """The trace as a dict of columns."""
        return {
            "kind": self.kind,
            "action": self.action,
            "value": self.value,
            "belief_size": self.belief_size,
            "state": self.state,
            "in_f": self.in_f,
            "decision_ns": self.decision_ns,
            "fallback": self.fallback,
        }


def _scores(env: np.ndarray) -> np.ndarray:
    """A greedy environment's score array as int64 (integers only: no silent truncation)."""
    if env.ndim != 1 or env.dtype.kind not in "iu":
        raise InvalidArgumentError(
            f"simulate(): env: expected a 1-d integer score per game state, got {env.dtype} "
            f"of shape {env.shape}"
        )
    if env.dtype.kind == "u" and env.size and int(env.max()) > np.iinfo(np.int64).max:
        raise InvalidArgumentError("simulate(): env: a score does not fit 64-bit signed integers")
    return np.ascontiguousarray(env, dtype=np.int64)


def _check_callback(env: Callable[..., Any]) -> None:
    """The environment callback must accept one argument, the state."""
    try:
        sig = inspect.signature(env)
    except (TypeError, ValueError):  # builtins without a signature: trust them
        return
    try:
        sig.bind(0)
    except TypeError:
        raise InvalidArgumentError(
            f"simulate(): env: the callback must take one argument (the state), got {sig}"
        ) from None


def simulate(
    game: Game,
    solution: Solution | None = None,
    *,
    steps: int = 1000,
    seed: int = 0,
    mode: str = "paper",
    env: str | np.ndarray | Callable[[int], int | None] = "uniform",
    initial_state: int | None = None,
    sensing_budget: int = DEFAULT_SENSING_BUDGET,
    planner: Planner | None = None,
    record_beliefs: bool = False,
    risk: float = _core.DEFAULT_RISK,
    reading_budget: int = _core.DEFAULT_READING_BUDGET,
) -> SimulationResult:
    """Run the composite controller for ``steps`` steps.

    Args:
        game: The game.
        solution: Its solution (computed if omitted).
        steps: Number of steps.
        seed: Seed for the initial state, the environment and the planner.
        mode: Progress mode (``"paper"``, ``"rank"``, ``"greedy"``).
        env: ``"uniform"``, an int score per game state (greedy: least score first), or a
            callable ``state -> action id | None``.
        initial_state: The true initial state (default: drawn from the initial states).
        sensing_budget: Node budget of one sensing search.
        planner: Reuse a planner (and its sensing cache); its mode and seed are kept.
        record_beliefs: Keep the belief after every step (see :meth:`SimulationResult.belief`).
        risk: δ of the noisy rule (games with noisy or late sensors; see docs/noisy.md).
        reading_budget: Most readings per decision of the noisy rule.

    Raises:
        InvalidArgumentError: The initial belief holds states outside Win₁ (named).
    """
    expect(game, Game, "simulate()", "game")
    if solution is not None:
        expect(solution, Solution, "simulate()", "solution")
    if planner is not None:
        expect(planner, Planner, "simulate()", "planner")
        if not planner.core.plays(game.core):
            raise InvalidArgumentError("simulate(): the planner belongs to another game")
        p = planner
    else:
        sol = solution if solution is not None else solve(game)
        p = Planner(
            game,
            sol,
            mode=mode,
            seed=seed,
            sensing_budget=sensing_budget,
            risk=risk,
            reading_budget=reading_budget,
        )
    env_arg: Any = env
    if isinstance(env, np.ndarray):
        env_arg = _scores(env)
    elif callable(env):
        _check_callback(env)
    before = len(p.dead_ends)  # a reused planner keeps the dead ends of earlier runs
    raw = p.core.simulate(steps, seed, env_arg, initial_state, record_beliefs)
    return SimulationResult(
        game=game,
        kind=np.asarray(raw["kind"]),
        action=np.asarray(raw["action"]),
        value=np.asarray(raw["value"]),
        belief_size=np.asarray(raw["belief_size"]),
        state=np.asarray(raw["state"]),
        in_f=np.asarray(raw["in_f"]),
        decision_ns=np.asarray(raw["decision_ns"]),
        fallback=np.asarray(raw["fallback"]),
        sensing_phases=[(int(a), int(b)) for a, b in raw["sensing_phases"]],
        initial_state=int(raw["initial_state"]),
        dead_ends=p.dead_ends[before:],
        stopped=raw["stopped"],
        belief_offsets=np.asarray(raw["belief_offsets"]) if record_beliefs else None,
        belief_states=np.asarray(raw["belief_states"]) if record_beliefs else None,
        answer=np.asarray(raw["answer"]),
        crash_steps=np.asarray(raw["crash_steps"]),
        risk_bound=float(raw["risk_bound"]),
        risk_spent=float(raw["risk_spent"]),
        late_answers=int(raw["late_answers"]),
        waits=int(raw["waits"]),
        noisy_fallbacks=int(raw["noisy_fallbacks"]),
    )


__all__ = ["ENVIRONMENT", "KIND_NAMES", "SENSING", "SYSTEM", "SimulationResult", "simulate"]
