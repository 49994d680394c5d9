"""Drawing the gridworld and animating runs.

A frame shows the grid, regions, robot, true Wumpus, the belief's cells shaded, and the
sensing query with its answer; a legend names the colours and the title says what happened
("step 50: Wumpus moved west, 10 cells possible").

The animation draws the static parts (grid, regions, legend) once into a background and, per
frame, restores it and draws only the moving artists (belief shading as one collection, robot,
Wumpus, sensed cell, title): re-creating and redrawing the whole axes every frame cost about
70 ms a frame.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..output import atomic_write
from ..sim import ENVIRONMENT, SENSING, SYSTEM
from .domain import SLIP_PREFIX
from .experiment import ExperimentResult

REGION_COLOURS = ["#9ecae1", "#a1d99b", "#fdd0a2", "#dadaeb", "#fcbba1", "#c7e9c0"]
BELIEF_RGBA = (0.86, 0.08, 0.08, 0.28)
DIRECTIONS = {
    "N": "north",
    "NE": "north-east",
    "E": "east",
    "SE": "south-east",
    "S": "south",
    "SW": "south-west",
    "W": "west",
    "NW": "north-west",
}


def _moved(who: str, name: str) -> str:
    parts = name.split("|")
    if "-" in parts:
        # A mix's joint move: "-" (domain.STILL) for the Wumpuses that do not move in the
        # turn; the others are named by index, as in the scenario's errors.
        movers = [i for i, p in enumerate(parts) if p != "-"]
        parts = [parts[i] for i in movers]
        who = ("Wumpus " if len(movers) == 1 else "Wumpuses ") + ", ".join(map(str, movers))
    if all(p == "stay" for p in parts):
        return f"{who} stayed"
    words = [DIRECTIONS.get(p, "nowhere" if p == "stay" else p) for p in parts]
    return f"{who} moved {', '.join(words)}"


def _sensed(name: str, value: bool) -> str:
    bits = name.split("_")
    if len(bits) == 3 and bits[0] == "smell" and all(b.lstrip("-").isdigit() for b in bits[1:]):
        near = "Wumpus near" if value else "no Wumpus near"
        return f"smelled at ({bits[1]}, {bits[2]}): {near}"
    return f"sensed {name}: {'yes' if value else 'no'}"


def _slipped(name: str, meant: str | None) -> str:
    # Nature's move at a slip state: where the robot ended, against the move it chose.
    went = name.removeprefix(SLIP_PREFIX)
    if went == meant:
        return f"robot ended {DIRECTIONS.get(went, went)}, as it meant"
    what = f"robot slipped {DIRECTIONS.get(went, went)}"
    return what if meant is None else f"{what} (it meant {DIRECTIONS.get(meant, meant)})"


def describe_step(result: ExperimentResult, step: int) -> str:
    """A plain sentence for what happened at ``step`` and how many cells remain possible.

    With slip a robot move takes two steps: the move chosen (``robot set off east``, the
    robot still drawn where it was) and where nature put it (``robot slipped north (it meant
    east)`` or ``robot ended east, as it meant``).
    """
    sim = result.sim
    if sim is None:
        return "not simulated"
    kind = int(sim.kind[step])
    names = (sim.game.sensor_names, sim.game.sys_actions, sim.game.env_actions)
    name = names[kind][int(sim.action[step])]
    slippery = result.scenario.world.slip > 0
    if kind == SENSING:
        what = _sensed(name, bool(sim.value[step]))
    elif kind == SYSTEM:
        what = f"robot set off {DIRECTIONS.get(name, name)}" if slippery else _moved("robot", name)
    elif kind == ENVIRONMENT and slippery and name.startswith(SLIP_PREFIX):
        # The step before a slip state's move is the robot's own (nothing comes between).
        before = step - 1 if step > 0 and int(sim.kind[step - 1]) == SYSTEM else None
        meant = None if before is None else sim.game.sys_actions[int(sim.action[before])]
        what = _slipped(name, meant)
    elif kind == ENVIRONMENT:
        what = _moved("Wumpus" if len(result.scenario.world.wumpuses) == 1 else "Wumpuses", name)
    else:
        what = name
    cells = len(result.scenario.world.belief_cells(result.game.arena_state[sim.belief(step)]))
    return f"step {step}: {what}, {cells} cell{'s' if cells != 1 else ''} possible"


class _Frame:
    """The artists of one axes, drawn once and updated per step."""

    def __init__(
        self, ax: Any, result: ExperimentResult, *, legend: bool, animated: bool = False
    ) -> None:
        from matplotlib.collections import PolyCollection
        from matplotlib.lines import Line2D
        from matplotlib.patches import Patch, Rectangle

        self.result = result
        world = result.scenario.world
        self.world = world
        ax.clear()
        ax.set_xlim(-0.5, world.width - 0.5)
        ax.set_ylim(-0.5, world.height - 0.5)
        ax.set_aspect("equal")
        ax.set_xticks(range(world.width))
        ax.set_yticks(range(world.height))
        ax.tick_params(labelsize=8, length=0)
        # Cell borders as a light grid between the ticks.
        ax.set_xticks(np.arange(-0.5, world.width), minor=True)
        ax.set_yticks(np.arange(-0.5, world.height), minor=True)
        ax.grid(which="minor", color="#dddddd", lw=0.6)
        ax.tick_params(which="minor", length=0)
        handles: list[Any] = []
        small = world.width > 12
        for k, (name, cells) in enumerate(sorted(world.regions.items())):
            colour = REGION_COLOURS[k % len(REGION_COLOURS)]
            for x, y in cells:
                ax.add_patch(Rectangle((x - 0.5, y - 0.5), 1, 1, color=colour, zorder=0))
                if not small:
                    ax.text(x, y + 0.33, name, ha="center", va="center", fontsize=7, zorder=1)
            handles.append(Patch(color=colour, label=f"region {name}"))
        for w in world.wumpuses:
            for x, y in w.region:
                ax.add_patch(
                    Rectangle((x - 0.5, y - 0.5), 1, 1, fill=False, ls="--", lw=0.7, ec="grey")
                )
        handles.append(Patch(fill=False, ls="--", ec="grey", label="Wumpus region"))
        for x, y in world.obstacles:
            ax.add_patch(Rectangle((x - 0.5, y - 0.5), 1, 1, color="black"))
        if world.obstacles:
            handles.append(Patch(color="black", label="obstacle"))
        # One square per cell in one collection; a frame only changes their face colours.
        gx, gy = np.meshgrid(np.arange(world.width), np.arange(world.height), indexing="xy")
        corners = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])
        centres = np.stack([gx.ravel(), gy.ravel()], axis=1).astype(float)
        self.shade = np.zeros((world.height * world.width, 4))
        self.belief_img = PolyCollection(
            centres[:, None, :] + corners[None, :, :],
            facecolors=self.shade,
            edgecolors="none",
            zorder=1,
        )
        ax.add_collection(self.belief_img)
        handles.append(Patch(color=BELIEF_RGBA, label="possible Wumpus cell"))
        (self.robot,) = ax.plot([], [], "o", color="tab:blue", ms=13, zorder=3)
        self.robot_text = ax.text(
            0, 0, "R", color="white", ha="center", va="center", fontsize=8, zorder=4
        )
        handles.append(Line2D([], [], marker="o", ls="", color="tab:blue", ms=9, label="robot (R)"))
        self.wumpus_marks = []
        for _ in world.wumpuses:
            (mark,) = ax.plot([], [], "s", color="darkred", ms=12, zorder=3)
            text = ax.text(0, 0, "W", color="white", ha="center", va="center", fontsize=8, zorder=4)
            self.wumpus_marks.append((mark, text))
        handles.append(
            Line2D([], [], marker="s", ls="", color="darkred", ms=9, label="true Wumpus (W)")
        )
        self.query = Rectangle((0, 0), 1, 1, fill=False, ec="purple", lw=2.4, zorder=5)
        self.query.set_visible(False)
        ax.add_patch(self.query)
        handles.append(Patch(fill=False, ec="purple", lw=2, label="sensed cell"))
        self.title = ax.set_title("", fontsize=10)
        self.moving = [
            self.belief_img,
            self.robot,
            self.robot_text,
            *(a for pair in self.wumpus_marks for a in pair),
            self.query,
            self.title,
        ]
        # Animated artists are left out of a full draw and drawn on a restored background.
        for a in self.moving:
            a.set_animated(animated)
        if legend:
            ax.legend(
                handles=handles,
                loc="upper center",
                bbox_to_anchor=(0.5, -0.06),
                ncol=3,
                fontsize=7.5,
                frameon=False,
            )

    def update(self, step: int) -> None:
        """Show the state after ``step``."""
        result, world = self.result, self.world
        sim = result.sim
        if sim is None:
            raise ValueError("draw_frame(): the run was not simulated")
        game = result.game
        self.shade[...] = 0
        cells = world.belief_cells(game.arena_state[sim.belief(step)])
        if len(cells):
            self.shade[cells[:, 1] * world.width + cells[:, 0]] = BELIEF_RGBA
        self.belief_img.set_facecolor(self.shade)  # type: ignore[arg-type]
        _, rc, wc = world.decode(np.array([game.arena_state[int(sim.state[step])]]))
        rx, ry = (int(v) for v in rc[0])
        self.robot.set_data([rx], [ry])
        self.robot_text.set_position((rx, ry))
        for (mark, text), (x, y) in zip(self.wumpus_marks, wc[0].tolist()):
            mark.set_data([x], [y])
            text.set_position((x, y))
        self.query.set_visible(False)
        if int(sim.kind[step]) == SENSING:
            bits = sim.game.sensor_names[int(sim.action[step])].split("_")
            if len(bits) == 3 and all(b.lstrip("-").isdigit() for b in bits[1:]):
                self.query.set_xy((int(bits[1]) - 0.5, int(bits[2]) - 0.5))
                self.query.set_visible(True)
        self.title.set_text(describe_step(result, step))


def draw_frame(ax: Any, result: ExperimentResult, step: int) -> None:
    """Draw the state after ``step`` on a matplotlib axes (with its legend)."""
    _Frame(ax, result, legend=True).update(step)


def write_gif(
    result: ExperimentResult,
    path: str | Path,
    *,
    steps: int = 100,
    fps: int = 4,
    progress: Callable[[int, int], None] | None = None,
) -> int:
    """Animate the first ``steps`` steps of a run into a GIF; returns the frame count.

    Args:
        result: The run (with recorded beliefs).
        path: The GIF file, written atomically (see :mod:`sensynth.output`).
        steps: Frames to draw (at most the run's steps).
        fps: Frames per second.
        progress: Called with (frames done, frames in all) after each frame.

    Raises:
        ValueError: The run has no steps (or was not simulated).
        OutputError: The file cannot be written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from PIL import Image

    n = 0 if result.sim is None else min(steps, result.sim.steps)
    if n <= 0:
        raise ValueError("write_gif(): the run has no steps")
    fig, ax = plt.subplots(figsize=(6, 6.8), dpi=90)
    frames = []
    try:
        frame = _Frame(ax, result, legend=True, animated=True)
        fig.subplots_adjust(left=0.07, right=0.97, top=0.94, bottom=0.17)
        canvas: Any = fig.canvas
        canvas.draw()
        background = canvas.copy_from_bbox(fig.bbox)
        for i in range(n):
            frame.update(i)
            canvas.restore_region(background)
            for a in frame.moving:
                if a.get_visible():
                    ax.draw_artist(a)
            rgba = np.asarray(canvas.buffer_rgba())
            # Fast octree quantisation: about 2 ms a frame against 16 ms for median cut.
            frames.append(
                Image.fromarray(rgba[..., :3]).quantize(
                    colors=64, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE
                )
            )
            if progress is not None:
                progress(i + 1, n)
    finally:
        plt.close(fig)

    def save(f: Any) -> None:
        frames[0].save(
            f,
            format="GIF",
            save_all=True,
            append_images=frames[1:],
            duration=int(1000 / fps),
            loop=0,
        )

    atomic_write(path, save, binary=True)
    return n


__all__ = ["describe_step", "draw_frame", "write_gif"]
