"""The Wumpus gridworld as a Gymnasium environment, registered as ``sensynth/Wumpus-v0``.

A :class:`~sensynth.envs.GameEnv` over a scenario's product game (the default one of
``Scenario.default(size)`` or a TOML file): the robot is the agent, its observation is its own
cell and the turn, its actions are the 8 moves then one ``smell_x_y`` per sensed cell, and the
Wumpus moves inside ``step`` (uniformly, or greedily towards the robot with
``env_policy="adversarial"``, the gridworld's adversarial heuristic). A random Wumpus
(``[[wumpus]] moves = "random"``, or ``wumpus_moves="random"``) moves uniformly whatever the
policy, drawn from the seeded generator, and the shield keeps the almost-sure region. A
slippery robot (``[robot] slip = p``, or ``slip=p``) ends its move in another cell next to
the aimed one with probability p, drawn inside ``step`` like the Wumpus's random moves; the
step's
``info["observations"]`` then holds the slip state's observation before the one of the cell
the robot ended in.
``render_mode="ansi"`` draws the grid as text, ``"rgb_array"`` as an image (numpy only: the
matplotlib frames of :mod:`sensynth.gridworld.render` draw recorded runs and cost tens of
milliseconds a frame).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InvalidArgumentError
from ..gridworld.render import BELIEF_RGBA, REGION_COLOURS
from ..gridworld.scenario import ENVS, Scenario
from .game_env import GameEnv, RewardFn

#: Pixels per cell of the ``rgb_array`` picture.
CELL_PX = 24


def _rgb(hex_colour: str) -> tuple[int, int, int]:
    h = hex_colour.lstrip("#")
    return int(h[0:2], 16), int(h[2:4], 16), int(h[4:6], 16)


class WumpusEnv(GameEnv):
    """The Wumpus gridworld for a learning agent (see the module docstring).

    Args:
        size: The default scenario's size (``Scenario.default(size)``; 7 if neither ``size``
            nor ``scenario`` is given).
        scenario: A scenario TOML file (or a :class:`Scenario`) instead of the default.
        mode: Progress mode of the tracking shield; default: the scenario's ``run.mode``.
        env_policy: ``"uniform"`` or ``"adversarial"``; default: the scenario's ``run.env``
            (it drives the adversarial Wumpuses only).
        wumpus_moves: ``"adversarial"`` or ``"random"`` for every Wumpus; default: each
            Wumpus's ``moves`` in the scenario.
        slip: The robot's slip probability, in [0, 1); default: the scenario's
            ``[robot] slip``.
        max_steps: Steps before the episode is truncated.
        reward_fn: As in :class:`GameEnv`.
        render_mode: None, ``"ansi"`` or ``"rgb_array"``.
    """

    def __init__(
        self,
        *,
        size: int | None = None,
        scenario: str | Path | Scenario | None = None,
        mode: str | None = None,
        env_policy: str | None = None,
        wumpus_moves: str | None = None,
        slip: float | None = None,
        max_steps: int = 1000,
        reward_fn: RewardFn | None = None,
        render_mode: str | None = None,
    ) -> None:
        if size is not None and scenario is not None:
            raise InvalidArgumentError("WumpusEnv(): give size or scenario, not both")
        if scenario is None:
            sc = Scenario.default(7 if size is None else size)
        elif isinstance(scenario, Scenario):
            sc = scenario
        elif isinstance(scenario, (str, Path)):
            sc = Scenario.load(scenario)
        else:
            raise InvalidArgumentError(
                f"WumpusEnv(): scenario: expected a TOML path or a Scenario, got "
                f"{type(scenario).__name__}"
            )
        sc = sc.with_wumpus_moves(wumpus_moves).with_slip(slip)
        mode = sc.mode if mode is None else mode  # the planner checks it
        policy = sc.env if env_policy is None else env_policy
        if policy not in ENVS:
            raise InvalidArgumentError(
                f"WumpusEnv(): unknown env_policy {policy!r} (known: {', '.join(ENVS)})"
            )
        game, solution = sc.solve()
        arg: Any = "uniform"
        if policy == "adversarial":
            arg = sc.world.distance_score(game.arena_state)
        self.scenario = sc
        self.env_policy_name = policy
        super().__init__(
            game,
            solution,
            env_policy=arg,
            max_steps=max_steps,
            mode=mode,
            reward_fn=reward_fn,
            render_mode=render_mode,
        )

    def _cells(self) -> tuple[tuple[int, int], list[tuple[int, int]], np.ndarray]:
        """(robot cell, true Wumpus cells, possible Wumpus cells (m, 2)) now."""
        assert self.state is not None
        world = self.scenario.world
        arena_state = self.game.arena_state
        _, rc, wc = world.decode(np.array([arena_state[self.state]]))
        robot = (int(rc[0][0]), int(rc[0][1]))
        wumpus = [(int(x), int(y)) for x, y in wc[0].tolist()]
        return robot, wumpus, world.belief_cells(arena_state[self.shield.belief])

    def _render_text(self) -> str:
        """The grid as text, north up, and a legend of the regions.

        R robot, W Wumpus, X both, ? possible Wumpus cell, # obstacle, a letter per region
        (named on the last line), . elsewhere.
        """
        world = self.scenario.world
        robot, wumpus, possible = self._cells()
        grid = [["." for _ in range(world.width)] for _ in range(world.height)]
        names = sorted(world.regions)
        for k, name in enumerate(names):
            for x, y in world.regions[name]:
                grid[y][x] = chr(ord("a") + k % 26)
        for x, y in world.obstacles:
            grid[y][x] = "#"
        for x, y in possible.tolist():
            grid[y][x] = "?"
        for x, y in wumpus:
            grid[y][x] = "W"
        grid[robot[1]][robot[0]] = "X" if robot in wumpus else "R"
        rows = ["".join(row) for row in reversed(grid)]
        legend = " ".join(f"{chr(ord('a') + k % 26)}={n}" for k, n in enumerate(names))
        head = f"step {self.steps}: {len(possible)} possible Wumpus cells" + (
            f", ended: {self._end}" if self._end else ""
        )
        return "\n".join([head, *rows, legend]) + "\n"

    def _render_rgb(self) -> np.ndarray:
        """The grid, north up, in the colours of :mod:`sensynth.gridworld.render`."""
        world = self.scenario.world
        robot, wumpus, possible = self._cells()
        w, h = world.width, world.height
        cells = np.full((h, w, 3), 255.0)
        for k, name in enumerate(sorted(world.regions)):
            colour = _rgb(REGION_COLOURS[k % len(REGION_COLOURS)])
            for x, y in world.regions[name]:
                cells[y, x] = colour
        alpha = BELIEF_RGBA[3]
        shade = np.array(BELIEF_RGBA[:3]) * 255.0
        for x, y in possible.tolist():
            cells[y, x] = (1 - alpha) * cells[y, x] + alpha * shade
        for x, y in world.obstacles:
            cells[y, x] = 0.0
        img = np.repeat(np.repeat(cells[::-1], CELL_PX, axis=0), CELL_PX, axis=1)
        # Cell borders, then the agents as filled marks inside their cells.
        img[::CELL_PX, :] = 200.0
        img[:, ::CELL_PX] = 200.0
        yy, xx = np.mgrid[0:CELL_PX, 0:CELL_PX]
        c = (CELL_PX - 1) / 2
        disc = (yy - c) ** 2 + (xx - c) ** 2 <= (CELL_PX * 0.38) ** 2
        square = (np.abs(yy - c) <= CELL_PX * 0.33) & (np.abs(xx - c) <= CELL_PX * 0.33)

        def mark(cell: tuple[int, int], shape: np.ndarray, colour: tuple[int, int, int]) -> None:
            row = (h - 1 - cell[1]) * CELL_PX
            col = cell[0] * CELL_PX
            img[row : row + CELL_PX, col : col + CELL_PX][shape] = colour

        for cell in wumpus:
            mark(cell, square, (139, 0, 0))
        mark(robot, disc, (31, 119, 180))
        return np.ascontiguousarray(img.astype(np.uint8))


__all__ = ["WumpusEnv"]
