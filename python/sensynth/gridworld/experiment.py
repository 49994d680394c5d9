"""The paper's experiment on a scenario: build, solve, simulate, and the figures to report."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..game import Game
from ..planner import Planner
from ..sim import SENSING, SimulationResult, simulate
from ..solve import Solution, solve
from .scenario import Scenario

#: The paper's reported figures (Section IV); None where the paper gives no number.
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

Phase = Callable[[str], Any]


@dataclass
class ExperimentResult:
    """What one run of a scenario produced."""

    scenario: Scenario
    game: Game
    solution: Solution
    sim: SimulationResult
    build_s: float
    solve_s: float

    def belief_cells(self) -> np.ndarray:
        """Per step, the number of cells a Wumpus may occupy in the belief."""
        world = self.scenario.world
        arena_state = self.game.arena_state
        out = np.zeros(self.sim.steps, dtype=np.int64)
        for i in range(self.sim.steps):
            out[i] = len(world.belief_cells(arena_state[self.sim.belief(i)]))
        return out

    def crashes(self) -> int:
        """Steps after which the robot shares a cell with a Wumpus."""
        arena = self.scenario.arena()
        crash = arena.labels[:, arena.props.index("crash")]
        return int(crash[self.game.arena_state[self.sim.state]].sum())

    def figures(self) -> dict[str, Any]:
        """The reported figures (the keys of ``sensynth wumpus --json``)."""
        s = self.sim.summary()
        cells = self.belief_cells() if self.sim.belief_offsets is not None else None
        return {
            "scenario": self.scenario.name,
            "mode": self.scenario.mode,
            "env": self.scenario.env,
            "seed": self.scenario.seed,
            "states": self.game.num_states,
            "edges": self.game.num_edges,
            "build_s": self.build_s,
            "solve_s": self.solve_s,
            "initial_winning": self.solution.initial_winning,
            "steps": s["steps"],
            "f_visits": s["f_visits"],
            "sensing_actions": s["sensing_actions"],
            "physical_actions": s["physical_actions"],
            "environment_moves": s["environment_moves"],
            "max_belief": s["max_belief"],
            "mean_belief": s["mean_belief"],
            "max_belief_cells": int(cells.max()) if cells is not None and cells.size else None,
            "mean_belief_cells": float(cells.mean()) if cells is not None and cells.size else None,
            "mean_decision_us": s["mean_decision_us"],
            "p99_decision_us": s["p99_decision_us"],
            "dead_ends": s["dead_ends"],
            "crashes": self.crashes(),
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
        )
    return ExperimentResult(scenario, game, solution, sim, t1 - t0, t2 - t1)


def sensing_steps(result: ExperimentResult) -> np.ndarray:
    """Indices of the sensing steps."""
    return np.flatnonzero(result.sim.kind == SENSING)


__all__ = ["PAPER", "ExperimentResult", "environment_for", "run", "sensing_steps"]
