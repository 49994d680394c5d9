"""Gridworld scenarios in TOML: the grid, regions, Wumpuses, sensors, task and run settings.

A scenario file has the tables ``[grid]`` (``width``, ``height``, ``obstacles``), ``[robot]``
(``start``), ``[regions]`` (name = cells), ``[[wumpus]]`` (``region``, ``start`` = cells or
``"unknown"``, ``can_stay``), ``[sensors]`` (``cells`` = ``"all"`` or cells, ``radius``),
``[task]`` (``ltl``) and ``[run]`` (``steps``, ``seed``, ``mode``, ``env``). Cells are
``[x, y]`` lists, or ``{ rect = [x0, y0, x1, y1] }`` (inclusive) with optional
``border = true`` (only the rectangle's border) and ``exclude = [[x, y], ...]``. See
``scenarios/wumpus7.toml``, the default.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path
from typing import Any

from ..errors import FormatError, ModelError, SpecError
from ..game import Arena, Game, product
from ..ltl import formula_aps
from ..solve import Solution, solve
from .domain import Cell, Gridworld, Wumpus

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

MODES = ("paper", "rank", "greedy")
ENVS = ("uniform", "adversarial")
DEFAULT_TASK = "GF(r1 & F(r2 & F r3)) & G !crash"


def _cells(value: Any, where: str) -> tuple[Cell, ...]:
    if isinstance(value, dict):
        unknown = set(value) - {"rect", "border", "exclude"}
        if unknown:
            raise FormatError(
                f"{where}: unknown key {sorted(unknown)[0]!r} (use rect, border, exclude)"
            )
        rect = value.get("rect")
        if not (
            isinstance(rect, list) and len(rect) == 4 and all(isinstance(v, int) for v in rect)
        ):
            raise FormatError(f"{where}.rect: expected [x0, y0, x1, y1]")
        x0, y0, x1, y1 = rect
        if x0 > x1 or y0 > y1:
            raise FormatError(f"{where}.rect: {rect} has x0 > x1 or y0 > y1")
        border = bool(value.get("border", False))
        cells = [
            (x, y)
            for x in range(x0, x1 + 1)
            for y in range(y0, y1 + 1)
            if not border or x in (x0, x1) or y in (y0, y1)
        ]
        excl = set(_cells(value.get("exclude", []), f"{where}.exclude"))
        return tuple(c for c in cells if c not in excl)
    if not isinstance(value, list):
        raise FormatError(f"{where}: expected a list of [x, y] cells or {{ rect = [...] }}")
    out = []
    for i, c in enumerate(value):
        if not (isinstance(c, list) and len(c) == 2 and all(isinstance(v, int) for v in c)):
            raise FormatError(f"{where}[{i}]: expected [x, y], got {c!r}")
        out.append((c[0], c[1]))
    return tuple(out)


def _cell(value: Any, where: str) -> Cell:
    if not (isinstance(value, list) and len(value) == 2 and all(isinstance(v, int) for v in value)):
        raise FormatError(f"{where}: expected [x, y], got {value!r}")
    return (value[0], value[1])


@dataclass(frozen=True)
class Scenario:
    """A gridworld experiment: the world, the task and how to run it."""

    name: str
    world: Gridworld
    task: str = DEFAULT_TASK
    steps: int = 1000
    seed: int = 0
    mode: str = "paper"
    env: str = "uniform"
    source: str | None = None

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise FormatError(
                f"{self._where('run.mode')}: unknown mode {self.mode!r} (known: {', '.join(MODES)})"
            )
        if self.env not in ENVS:
            known = ", ".join(ENVS)
            raise FormatError(
                f"{self._where('run.env')}: unknown environment {self.env!r} (known: {known})"
            )
        if self.steps < 0:
            raise FormatError(f"{self._where('run.steps')}: must be non-negative")
        props = set(self.world.regions) | {"crash"}
        for ap in formula_aps(self.task):
            if ap not in props:
                raise SpecError(
                    f"{self._where('task.ltl')}: unknown region {ap!r} in the task "
                    f"(known: {', '.join(sorted(props))})"
                )

    def _where(self, key: str) -> str:
        return f"{self.source}: {key}" if self.source else key

    @classmethod
    def load(cls, path: str | Path) -> Scenario:
        """Read and validate a scenario file."""
        p = Path(path)
        try:
            doc = tomllib.loads(p.read_text())
        except OSError as e:
            raise FormatError(f"{p}: cannot read: {e.strerror}") from None
        except tomllib.TOMLDecodeError as e:
            raise FormatError(f"{p}: {e}") from None
        return cls.from_dict(doc, source=str(p))

    @classmethod
    def from_dict(cls, doc: dict[str, Any], *, source: str | None = None) -> Scenario:
        """Build a scenario from a parsed TOML document."""
        pre = f"{source}: " if source else ""
        known = {"name", "grid", "robot", "regions", "wumpus", "sensors", "task", "run"}
        for k in doc:
            if k not in known:
                raise FormatError(f"{pre}unknown table {k!r} (known: {', '.join(sorted(known))})")
        try:
            grid = doc["grid"]
            width, height = int(grid["width"]), int(grid["height"])
            obstacles = _cells(grid.get("obstacles", []), f"{pre}grid.obstacles")
            robot = _cell(doc["robot"]["start"], f"{pre}robot.start")
            regions = {
                str(k): _cells(v, f"{pre}regions.{k}") for k, v in doc.get("regions", {}).items()
            }
            wdocs = doc["wumpus"]
        except KeyError as e:
            raise FormatError(f"{pre}missing key {e.args[0]!r}") from None
        if len(set(obstacles)) != len(obstacles):
            raise FormatError(f"{pre}grid.obstacles: a cell is listed twice")
        if not isinstance(wdocs, list) or not wdocs:
            raise FormatError(f"{pre}wumpus: expected one or more [[wumpus]] tables")
        wumpuses = []
        for i, w in enumerate(wdocs):
            region = _cells(w.get("region", []), f"{pre}wumpus[{i}].region")
            start = w.get("start", "unknown")
            st = None if start == "unknown" else _cells(start, f"{pre}wumpus[{i}].start")
            wumpuses.append(Wumpus(region, st))
            for c in st or ():
                if c in set(obstacles):
                    raise ModelError(f"{pre}wumpus[{i}].start: {c} is an obstacle")
        stay = any(bool(w.get("can_stay", False)) for w in wdocs)
        sens = doc.get("sensors", {})
        cells = sens.get("cells", "all")
        sensor_cells = None if cells == "all" else _cells(cells, f"{pre}sensors.cells")
        radius = sens.get("radius")
        if radius is not None and (not isinstance(radius, int) or radius < 0):
            raise FormatError(f"{pre}sensors.radius: expected a non-negative integer")
        run = doc.get("run", {})
        try:
            world = Gridworld(
                width,
                height,
                robot,
                tuple(wumpuses),
                regions=regions,
                obstacles=obstacles,
                sensor_cells=sensor_cells,
                sensing_radius=radius,
                wumpus_can_stay=stay,
            )
        except ModelError as e:
            raise ModelError(f"{pre}{e}") from None
        return cls(
            name=str(doc.get("name", Path(source).stem if source else "scenario")),
            world=world,
            task=str(doc.get("task", {}).get("ltl", DEFAULT_TASK)),
            steps=int(run.get("steps", 1000)),
            seed=int(run.get("seed", 0)),
            mode=str(run.get("mode", "paper")),
            env=str(run.get("env", "uniform")),
            source=source,
        )

    @classmethod
    def default(cls, size: int = 7, *, region: str = "ring", wumpuses: int = 1) -> Scenario:
        """The default scenario (the paper's 7×7 reconstruction), scaled to ``size``.

        For ``size`` N the Wumpus roams the square from ``a`` to ``N-1-a`` with
        ``a = max(1, N // 4)``: its border (``region="ring"``, the default layout), the whole
        square (``"square"``, about N/2 × N/2) or every cell but the goals (``"full"``). r2 is
        the middle of the square, r1 and r3 the north-west and south-east corners. With
        ``wumpuses`` k > 1 the region is cut into k contiguous parts (arcs of the ring, bands
        of rows otherwise), one per Wumpus.
        """
        text = resources.files("sensynth.gridworld").joinpath("scenarios/wumpus7.toml").read_text()
        sc = cls.from_dict(tomllib.loads(text), source="wumpus7.toml")
        if region not in ("ring", "square", "full"):
            raise ModelError(f"default scenario: unknown region {region!r} (ring, square, full)")
        if wumpuses < 1:
            raise ModelError(f"default scenario: {wumpuses} Wumpuses (at least 1)")
        if size == 7 and region == "ring" and wumpuses == 1:
            return sc
        if size < 5:
            raise ModelError(f"default scenario: size {size} is too small (at least 5)")
        a = max(1, size // 4)
        b = size - 1 - a
        m = size // 2
        regions: dict[str, tuple[Cell, ...]] = {
            "r1": ((0, size - 1), (1, size - 1)),
            "r2": ((m, m), (m, m + 1)) if m + 1 < b else ((m, m),),
            "r3": ((size - 1, 0), (size - 2, 0)),
        }
        cells: list[Cell]
        if region == "ring":
            # Perimeter order, so that consecutive cells are neighbours.
            cells = (
                [(x, a) for x in range(a, b + 1)]
                + [(b, y) for y in range(a + 1, b + 1)]
                + [(x, b) for x in range(b - 1, a - 1, -1)]
                + [(a, y) for y in range(b - 1, a, -1)]
            )
        elif region == "square":
            cells = [(x, y) for y in range(a, b + 1) for x in range(a, b + 1)]
        else:
            goals = {c for cs in regions.values() for c in cs}
            cells = [(x, y) for y in range(size) for x in range(size) if (x, y) not in goals]
        if wumpuses > len(cells):
            raise ModelError(f"default scenario: {wumpuses} Wumpuses for {len(cells)} cells")
        cut = [len(cells) * i // wumpuses for i in range(wumpuses + 1)]
        parts = tuple(Wumpus(tuple(cells[cut[i] : cut[i + 1]])) for i in range(wumpuses))
        world = replace(sc.world, width=size, height=size, regions=regions, wumpuses=parts)
        suffix = ("" if region == "ring" else f"-{region}") + (
            f"-{wumpuses}w" if wumpuses > 1 else ""
        )
        return replace(sc, name=f"wumpus{size}{suffix}", world=world, source=None)

    def with_options(self, **kw: Any) -> Scenario:
        """A copy with some run options changed (None values are ignored)."""
        return replace(self, **{k: v for k, v in kw.items() if v is not None})

    def arena(self, *, max_memory: int | None = None) -> Arena:
        """The arena, built once and kept (within the memory budget, in bytes)."""
        cached = self.__dict__.get("_arena")
        if cached is None:
            cached = self.world.arena(max_memory=max_memory)
            # The dataclass is frozen; the cache is not part of its value.
            object.__setattr__(self, "_arena", cached)
        return cached

    def game(self, *, max_states: int | None = None, max_memory: int | None = None) -> Game:
        """The product game with the task, within the state and memory budgets (bytes)."""
        arena = self.arena(max_memory=max_memory)
        return product(arena, self.task, max_states=max_states, max_memory=max_memory)

    def solve(self) -> tuple[Game, Solution]:
        """Build and solve the product game."""
        g = self.game()
        return g, solve(g)


__all__ = ["DEFAULT_TASK", "ENVS", "MODES", "Scenario"]
