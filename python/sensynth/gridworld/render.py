"""Drawing the gridworld and animating runs.

A frame shows the grid, regions, robot, true Wumpus, the belief's cells shaded, and the
sensing query with its answer.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..sim import ENVIRONMENT, SENSING, SYSTEM
from .experiment import ExperimentResult

REGION_COLOURS = ["#9ecae1", "#a1d99b", "#fdd0a2", "#dadaeb", "#fcbba1", "#c7e9c0"]


def draw_frame(ax, result: ExperimentResult, step: int) -> None:  # noqa: ANN001 - matplotlib Axes
    """Draw the state after ``step`` on a matplotlib axes."""
    from matplotlib.patches import Rectangle

    world = result.scenario.world
    game = result.game
    ax.clear()
    ax.set_xlim(-0.5, world.width - 0.5)
    ax.set_ylim(-0.5, world.height - 0.5)
    ax.set_aspect("equal")
    ax.set_xticks(range(world.width))
    ax.set_yticks(range(world.height))
    ax.tick_params(labelsize=6)
    for k, (name, cells) in enumerate(sorted(world.regions.items())):
        for x, y in cells:
            ax.add_patch(Rectangle((x - 0.5, y - 0.5), 1, 1, color=REGION_COLOURS[k % 6], zorder=0))
            ax.text(x, y + 0.32, name, ha="center", va="center", fontsize=6, zorder=1)
    for w in world.wumpuses:
        for x, y in w.region:
            ax.add_patch(
                Rectangle((x - 0.5, y - 0.5), 1, 1, fill=False, ls="--", lw=0.6, ec="grey")
            )
    for x, y in world.obstacles:
        ax.add_patch(Rectangle((x - 0.5, y - 0.5), 1, 1, color="black"))
    belief = result.sim.belief(step)
    for x, y in world.belief_cells(game.arena_state[belief]).tolist():
        ax.add_patch(Rectangle((x - 0.5, y - 0.5), 1, 1, color="red", alpha=0.25, zorder=1))
    q = int(result.sim.state[step])
    _, rc, wc = world.decode(np.array([game.arena_state[q]]))
    ax.plot(rc[0, 0], rc[0, 1], "o", color="tab:blue", ms=10, zorder=3)
    ax.text(rc[0, 0], rc[0, 1], "R", color="white", ha="center", va="center", fontsize=7, zorder=4)
    for x, y in wc[0].tolist():
        ax.plot(x, y, "s", color="darkred", ms=9, zorder=3)
        ax.text(x, y, "W", color="white", ha="center", va="center", fontsize=7, zorder=4)
    kind = int(result.sim.kind[step])
    name = result.sim.action_names()[step] if step < result.sim.steps else ""
    if kind == SENSING:
        xs, ys = name.split("_")[1:]
        ans = bool(result.sim.value[step])
        ax.add_patch(
            Rectangle(
                (int(xs) - 0.5, int(ys) - 0.5), 1, 1, fill=False, ec="purple", lw=2.2, zorder=5
            )
        )
        title = f"step {step}: sense {name} -> {ans}"
    elif kind == SYSTEM:
        title = f"step {step}: robot {name}"
    elif kind == ENVIRONMENT:
        title = f"step {step}: Wumpus {name}"
    else:
        title = f"step {step}"
    ax.set_title(f"{title}  |B|={len(belief)}", fontsize=8)


def write_gif(result: ExperimentResult, path: str | Path, *, steps: int = 100, fps: int = 4) -> int:
    """Animate the first ``steps`` steps of a run into a GIF; returns the frame count."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from PIL import Image

    n = min(steps, result.sim.steps)
    if n == 0:
        raise ValueError("write_gif(): the run has no steps")
    fig, ax = plt.subplots(figsize=(4, 4.2), dpi=80)
    frames = []
    try:
        for i in range(n):
            draw_frame(ax, result, i)
            fig.canvas.draw()
            rgba = np.asarray(fig.canvas.buffer_rgba())  # type: ignore[attr-defined]
            frames.append(
                Image.fromarray(rgba[..., :3].copy()).convert("P", palette=Image.Palette.ADAPTIVE)
            )
    finally:
        plt.close(fig)
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    frames[0].save(
        tmp, format="GIF", save_all=True, append_images=frames[1:], duration=int(1000 / fps), loop=0
    )
    tmp.replace(path)
    return n


__all__ = ["draw_frame", "write_gif"]
