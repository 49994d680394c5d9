"""The paper's experiment on a scenario: build, solve, simulate, and the figures to report.

A scenario whose initial belief is not winning (some initial state lies outside Win₁, so no
controller can meet the task even with complete information) is a result, not an error: the
run is solved but not simulated, and its figures say ``initial_winning: False`` and list the
losing initial states as cells (:meth:`ExperimentResult.losing_initial`).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InvalidArgumentError
from ..game import Game
from ..planner import Planner
from ..sim import SENSING, SimulationResult, simulate
from ..solve import Solution, solve
from .scenario import Scenario

#: The paper's reported figures (Section IV); None where the paper gives no number. They apply
#: only to the paper's setting (see :func:`paper_applies`).
PAPER: dict[str, Any] = {
    "states": None,
    "edges": None,
    "build_s": 40.14,
    "solve_s": 14.0,
    "steps": 1000,
    "f_visits": 14,
    "sensing_actions": None,
    "physical_actions": None,
    "max_belief": 43,
    "mean_belief": None,
    "max_belief_cells": None,
    "mean_decision_us": 855.0,
    "p99_decision_us": None,
    "dead_ends": None,
}

#: The figures a simulation produces (None when the run was not simulated).
SIMULATION_FIGURES = (
    "steps",
    "f_visits",
    "sensing_actions",
    "physical_actions",
    "environment_moves",
    "max_belief",
    "mean_belief",
    "max_belief_cells",
    "mean_belief_cells",
    "mean_decision_us",
    "p99_decision_us",
    "dead_ends",
    "crashes",
    "collisions",
    "risk_bound",
    "readings",
    "late_answers",
    "fallback_actions",
    "max_sensing_depth",
    "stopped",
)

Phase = Callable[[str], Any]


def paper_applies(scenario: Scenario) -> bool:
    """Do the paper's figures describe this scenario?

    Only the default 7×7 world (``Scenario.default(7)``, the paper's reconstruction, with its
    adversarial Wumpus) with the default run settings (1000 steps, seed 0, mode paper, uniform
    Wumpus policy) is the paper's run.
    """
    ref = Scenario.default(7)
    return (
        scenario.world == ref.world
        and scenario.task == ref.task
        and (scenario.steps, scenario.seed, scenario.mode, scenario.env)
        == (ref.steps, ref.seed, ref.mode, ref.env)
        and scenario.noise.is_exact
    )


@dataclass
class ExperimentResult:
    """What one run of a scenario produced (``sim`` is None if the model is not winnable)."""

    scenario: Scenario
    game: Game
    solution: Solution
    sim: SimulationResult | None
    build_s: float
    solve_s: float

    @property
    def initial_winning(self) -> bool:
        """Is every initial state in Win₁ (else the run was not simulated)?"""
        return self.solution.initial_winning

    def _simulated(self) -> SimulationResult:
        if self.sim is None:
            raise InvalidArgumentError(
                f"{self.scenario.name}: not simulated (the initial belief is not winning)"
            )
        return self.sim

    def initial_belief(self) -> np.ndarray:
        """The belief the run started from: the initial states the first observation allows."""
        sim = self._simulated()
        init = self.game.initial
        return init[self.game.obs[init] == self.game.obs[sim.initial_state]]

    def belief_cells(self) -> np.ndarray:
        """Per step, the number of cells a Wumpus may occupy in the belief after the step."""
        sim = self._simulated()
        world = self.scenario.world
        arena_state = self.game.arena_state
        out = np.zeros(sim.steps, dtype=np.int64)
        for i in range(sim.steps):
            out[i] = len(world.belief_cells(arena_state[sim.belief(i)]))
        return out

    def crashes(self) -> int:
        """Crashes, as the simulator counts them (``summary()["crashes"]``, docs/noisy.md).

        Steps after which the true state left Win₁ while it was inside before, or whose
        action or sensor was not enabled at the true state. The risk bound bounds these.
        """
        return int(self._simulated().summary()["crashes"])

    def collisions(self) -> int:
        """Steps after which the robot shares a cell with a Wumpus (the ``crash`` label).

        A collision leaves Win₁ (``G !crash`` is then violated), so it is a crash; a crash
        need not be a collision (a state from which the Wumpus can force one).
        """
        sim = self._simulated()
        arena = self.scenario.arena()
        crash = arena.labels[:, arena.props.index("crash")]
        return int(crash[self.game.arena_state[sim.state]].sum())

    def losing_initial(self) -> list[dict[str, Any]]:
        """The initial states outside Win₁ as cells: ``{"robot": [x, y], "wumpus": [[x, y]]}``.

        One entry per distinct placement (product states that differ only in the automaton
        state are the same placement), in state order.
        """
        arena_states = self.game.arena_state[self.solution.losing_initial]
        _, rc, wc = self.scenario.world.decode(np.unique(arena_states))
        return [{"robot": r, "wumpus": w} for r, w in zip(rc.tolist(), wc.tolist(), strict=True)]

    def figures(self) -> dict[str, Any]:
        """The reported figures (the keys of ``sensynth wumpus --json``).

        ``semantics`` is the question Win₁ answers (``"sure"``, or ``"almost-sure"`` with a
        random Wumpus or slip), ``wumpus_moves`` how the Wumpuses move (``"adversarial"``,
        ``"random"`` or ``"mixed"``) and ``slip`` the robot's slip probability (0: none).
        With slip, ``environment_moves`` counts nature's slip moves too (one per robot
        move). ``max_belief`` and ``max_belief_cells`` count the initial
        belief too. Without a simulation (the initial belief is not winning) the simulation
        figures are None and ``losing_initial`` lists the losing initial states (else it is
        empty).
        """
        fig: dict[str, Any] = {
            "scenario": self.scenario.name,
            "mode": self.scenario.mode,
            "env": self.scenario.env,
            "seed": self.scenario.seed,
            "states": self.game.num_states,
            "edges": self.game.num_edges,
            "build_s": self.build_s,
            "solve_s": self.solve_s,
            "initial_winning": self.initial_winning,
            "semantics": self.solution.semantics,
            "wumpus_moves": self.scenario.world.moves,
            "slip": self.scenario.world.slip,
            "losing_initial": [] if self.initial_winning else self.losing_initial(),
        }
        if self.sim is None:
            return fig | dict.fromkeys(SIMULATION_FIGURES)
        s = self.sim.summary()
        recorded = self.sim.belief_offsets is not None
        init = self.initial_belief()
        world, arena_state = self.scenario.world, self.game.arena_state
        init_cells = len(world.belief_cells(arena_state[init]))
        cells = self.belief_cells() if recorded else None
        return fig | {
            "steps": s["steps"],
            "f_visits": s["f_visits"],
            "sensing_actions": s["sensing_actions"],
            "physical_actions": s["physical_actions"],
            "environment_moves": s["environment_moves"],
            "max_belief": max(s["max_belief"], len(init)),
            "mean_belief": s["mean_belief"] if s["steps"] else None,
            "max_belief_cells": max(int(cells.max(initial=0)), init_cells)
            if cells is not None
            else None,
            "mean_belief_cells": float(cells.mean()) if cells is not None and cells.size else None,
            "mean_decision_us": s["mean_decision_us"] if s["steps"] else None,
            "p99_decision_us": s["p99_decision_us"] if s["steps"] else None,
            "dead_ends": s["dead_ends"],
            "crashes": s["crashes"],
            "collisions": self.collisions(),
            "risk_bound": s["risk_bound"],
            "readings": s["readings"],
            "late_answers": s["late_answers"],
            "fallback_actions": s["fallback_actions"],
            "max_sensing_depth": s["max_sensing_depth"],
            "stopped": s["stopped"],
        }


@contextmanager
def _timed(phase: Phase | None, name: str) -> Iterator[None]:
    with phase(name) if phase is not None else nullcontext():
        yield


def environment_for(scenario: Scenario, game: Game) -> str | np.ndarray:
    """The simulator's environment argument for the scenario's ``env`` setting."""
    if scenario.env == "adversarial":
        return scenario.world.distance_score(game.arena_state)
    return "uniform"


def run(
    scenario: Scenario,
    *,
    phase: Phase | None = None,
    record_beliefs: bool = True,
    game: Game | None = None,
    solution: Solution | None = None,
    planner: Planner | None = None,
    max_states: int | None = None,
    max_memory: int | None = None,
) -> ExperimentResult:
    """Build the product, solve it and simulate the composite controller.

    If the initial belief is not winning the run stops after solving (``sim`` is None).

    Args:
        scenario: The scenario (its run settings are used).
        phase: Optional context-manager factory called with each phase's name (progress).
        record_beliefs: Keep every belief (needed for belief-cell counts and the GIF).
        game: Reuse a built game (its build time is then reported as 0).
        solution: Reuse a solution.
        planner: Reuse a planner (and its sensing cache).
        max_states: Budget on product states.
        max_memory: Budget on memory, in bytes.
    """
    t0 = time.perf_counter()
    if game is None:
        with _timed(phase, "building the product game"):
            game = scenario.game(max_states=max_states, max_memory=max_memory)
    t1 = time.perf_counter()
    if solution is None:
        with _timed(phase, "solving the Büchi game"):
            solution = solve(game)
    t2 = time.perf_counter()
    if not solution.initial_winning:
        return ExperimentResult(scenario, game, solution, None, t1 - t0, t2 - t1)
    with _timed(phase, f"simulating {scenario.steps} steps"):
        sim = simulate(
            game,
            solution,
            steps=scenario.steps,
            seed=scenario.seed,
            mode=scenario.mode,
            env=environment_for(scenario, game),
            record_beliefs=record_beliefs,
            planner=planner,
            risk=scenario.risk,
            reading_budget=scenario.reading_budget,
        )
    return ExperimentResult(scenario, game, solution, sim, t1 - t0, t2 - t1)


def sensing_steps(result: ExperimentResult) -> np.ndarray:
    """Indices of the sensing steps (none if the run was not simulated)."""
    if result.sim is None:
        return np.zeros(0, dtype=np.int64)
    return np.flatnonzero(result.sim.kind == SENSING)


__all__ = [
    "PAPER",
    "SIMULATION_FIGURES",
    "ExperimentResult",
    "environment_for",
    "paper_applies",
    "run",
    "sensing_steps",
]
