"""Plots of runs (matplotlib, imported lazily, Agg backend)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .sim import SENSING, SimulationResult


def _plt():  # noqa: ANN202 - matplotlib's module
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: str | Path) -> None:  # noqa: ANN001 - matplotlib Figure
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp" + path.suffix)
    fig.savefig(tmp, dpi=120, bbox_inches="tight")
    tmp.replace(path)


def plot_belief(
    sim: SimulationResult,
    path: str | Path,
    *,
    steps: int = 100,
    values: np.ndarray | None = None,
    ylabel: str = "belief size (game states)",
    title: str | None = None,
) -> None:
    """The paper's Figure 3: belief size over the first ``steps`` steps, sensing marked.

    Args:
        sim: The run.
        path: Output image (PNG).
        steps: How many steps to show.
        values: What to plot per step (default: the belief size in game states).
        ylabel: The y-axis label.
        title: The title.
    """
    plt = _plt()
    n = min(steps, sim.steps)
    y = (sim.belief_size if values is None else np.asarray(values))[:n]
    x = np.arange(n)
    fig, ax = plt.subplots(figsize=(7, 3))
    try:
        ax.step(x, y, where="post", color="tab:blue", lw=1.2, label=ylabel)
        s = np.flatnonzero(sim.kind[:n] == SENSING)
        ax.scatter(s, y[s], color="tab:red", s=14, zorder=3, label="sensing action")
        ax.set_xlabel("step")
        ax.set_ylabel(ylabel)
        ax.set_title(title or f"belief over the first {n} steps")
        ax.legend(fontsize=7, loc="upper right")
        ax.grid(alpha=0.3)
        _save(fig, path)
    finally:
        plt.close(fig)


def plot_histograms(data: dict[str, Sequence[float]], path: str | Path, *, title: str) -> None:
    """One histogram panel per statistic (for the statistics over seeds)."""
    plt = _plt()
    fig, axes = plt.subplots(1, len(data), figsize=(3.2 * len(data), 2.8))
    axes = np.atleast_1d(axes)
    try:
        for ax, (name, vals) in zip(axes, data.items()):
            ax.hist(vals, bins=20, color="tab:blue", alpha=0.8)
            ax.set_title(name, fontsize=9)
            ax.tick_params(labelsize=7)
        fig.suptitle(title, fontsize=10)
        fig.tight_layout()
        _save(fig, path)
    finally:
        plt.close(fig)


def plot_scaling(
    rows: Sequence[dict[str, float]], path: str | Path, *, x: str, ys: Sequence[str], title: str
) -> None:
    """Log-log lines of ``ys`` against ``x``."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 3.5))
    try:
        for key in ys:
            pts = [(r[x], r[key]) for r in rows if r.get(key) is not None and r.get(x)]
            if pts:
                xs, vs = zip(*sorted(pts))
                ax.loglog(xs, vs, "o-", label=key)
        ax.set_xlabel(x)
        ax.set_ylabel("seconds")
        ax.set_title(title)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
        _save(fig, path)
    finally:
        plt.close(fig)


__all__ = ["plot_belief", "plot_histograms", "plot_scaling"]
