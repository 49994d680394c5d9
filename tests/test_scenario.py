"""Scenario files: a corpus of bad inputs, each one clear error; valid files load as before.

Every malformed file must raise the expected SensynthError class, fast, with a one-line
message naming the file, the key path (and line where the key is written) and what is wrong.
The valid scenarios and the default load to the same Gridworld as the loader before the
schema (fingerprints recorded from it), and random valid scenarios round-trip.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import sensynth as ss
from sensynth.gridworld import Gridworld, Scenario, Wumpus
from sensynth.gridworld import scenario as scenario_module
from sensynth.gridworld.domain import MAX_GRID_CELLS, format_bytes
from sensynth.gridworld.scenario import MAX_FILE_BYTES, MAX_LISTED_CELLS, find_line, key_path
from sensynth.ltl import formula_aps
from sensynth.schema import MAX_LOCATED

SCENARIOS = Path(__file__).parent.parent / "python" / "sensynth" / "gridworld" / "scenarios"
# A bad file fails before anything large is built: the work is counted (cells enumerated,
# lines looked up, arenas built), not timed, so that a loaded machine fails no test.
#: Cells the corpus files declare, at most (BASE lists 23): none enumerates more.
CORPUS_CELLS = 100
#: Cells of the default scenario file's Wumpus ring, which Scenario.default() starts from.
DEFAULT_RING = 16


@dataclass
class Work:
    """What a load did: cells enumerated from lists and rects, line look-ups (each reads the
    text), Wumpus region cells listed (by the loader or Scenario.default) and arenas built."""

    cells: int = 0
    lines: int = 0
    region_cells: int = 0
    arenas: int = 0


@contextmanager
def counted_work() -> Iterator[Work]:
    work = Work()
    enumerate_, find, wumpus, arena = (
        scenario_module._enumerate,
        scenario_module.find_line,
        scenario_module.Wumpus,
        Gridworld.arena,
    )

    def count_cells(cells: Any) -> Any:
        out = enumerate_(cells)
        work.cells += len(out)
        return out

    def count_line(*args: Any) -> Any:
        work.lines += 1
        return find(*args)

    def count_region(region: Any, *rest: Any) -> Any:
        work.region_cells += len(region)
        return wumpus(region, *rest)

    def count_arena(self: Any, **kw: Any) -> Any:
        work.arenas += 1
        return arena(self, **kw)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(scenario_module, "_enumerate", count_cells)
        mp.setattr(scenario_module, "find_line", count_line)
        mp.setattr(scenario_module, "Wumpus", count_region)
        mp.setattr(Gridworld, "arena", count_arena)
        yield work


BASE = """\
name = "base"

[grid]
width = 7
height = 7
obstacles = [[6, 6]]

[robot]
start = [0, 0]

[regions]
r1 = [[0, 6], [1, 6]]
r2 = [[3, 3], [3, 4]]
r3 = [[6, 0], [5, 0]]

[[wumpus]]
region = { rect = [1, 1, 5, 5], border = true }
start = "unknown"
can_stay = false

[sensors]
cells = "all"

[task]
ltl = "GF(r1 & F(r2 & F r3)) & G !crash"

[run]
steps = 1000
seed = 0
mode = "paper"
env = "uniform"
"""

SECOND_WUMPUS = "[[wumpus]]\nregion = [[0, 3], [0, 4]]\ncan_stay = false\n\n[sensors]"


def edit(*pairs: str, base: str = BASE) -> str:
    """BASE with each (old, new) replaced once; old must be there."""
    text = base
    for old, new in zip(pairs[::2], pairs[1::2]):
        assert old in text, old
        text = text.replace(old, new, 1)
    return text


def drop_table(name: str, base: str = BASE) -> str:
    """BASE without the table ``[name]`` (header and its keys)."""
    lines, out, skip = base.splitlines(keepends=True), [], False
    for ln in lines:
        if ln.startswith("["):
            skip = ln.strip() in (f"[{name}]", f"[[{name}]]")
        if not skip:
            out.append(ln)
    return "".join(out)


def top(line: str, base: str = BASE) -> str:
    """A top-level key, written after ``name`` (before any table)."""
    return edit('name = "base"\n', f'name = "base"\n{line}\n', base=base)


def big_grid(w: int, h: int) -> str:
    return edit("width = 7", f"width = {w}", "height = 7", f"height = {h}")


@dataclass(frozen=True)
class Case:
    id: str
    content: str | bytes
    exc: type[ss.SensynthError]
    key: str | None  # the key path the message must name
    what: str  # a fragment saying what is wrong
    at: str | None = None  # text whose (first) line the message must give


CASES = [
    # -- typos at every level: unknown keys, with a suggestion where one is close ---------
    Case(
        "top-typo",
        edit('name = "base"', 'nmae = "base"'),
        ss.FormatError,
        "nmae",
        "did you mean 'name'",
        "nmae =",
    ),
    Case(
        "table-typo",
        edit("[grid]", "[gird]"),
        ss.FormatError,
        "gird",
        "unknown table [gird] (did you mean [grid]?)",
        "[gird]",
    ),
    Case(
        "table-typo-sensors",
        edit("[sensors]", "[sensor]"),
        ss.FormatError,
        "sensor",
        "did you mean [sensors]",
        "[sensor]",
    ),
    Case(
        "table-unknown",
        BASE + "[extras]\nx = 1\n",
        ss.FormatError,
        "extras",
        "unknown table [extras] (known: name, [grid], [robot], [regions], [[wumpus]]",
        "[extras]",
    ),
    Case(
        "grid-typo",
        edit("width = 7", "widht = 7"),
        ss.FormatError,
        "grid.widht",
        "did you mean 'width'",
        "widht",
    ),
    Case(
        "grid-depth",
        edit("height = 7", "height = 7\ndepth = 3"),
        ss.FormatError,
        "grid.depth",
        "unknown key 'depth' (known: width, height, obstacles, map, cell)",
        "depth",
    ),
    Case(
        "robot-typo",
        edit("start = [0, 0]", "strat = [0, 0]"),
        ss.FormatError,
        "robot.strat",
        "did you mean 'start'",
        "strat",
    ),
    Case(
        "regions-typo",
        edit("[regions]", "[regoins]"),
        ss.FormatError,
        "regoins",
        "did you mean [regions]",
        "[regoins]",
    ),
    Case(
        "wumpus-typo",
        edit("region = {", "regoin = {"),
        ss.FormatError,
        "wumpus[0].regoin",
        "did you mean 'region'",
        "regoin",
    ),
    Case(
        "wumpus-speed",
        edit("can_stay = false", "can_stay = false\nspeed = 2"),
        ss.FormatError,
        "wumpus[0].speed",
        "unknown key 'speed' (known: region, start, can_stay, moves)",
        "speed",
    ),
    Case(
        "wumpus-moves-typo",
        edit("can_stay = false", 'can_stay = false\nmoves = "randm"'),
        ss.FormatError,
        "wumpus[0].moves",
        'expected one of "adversarial", "random", got "randm" (a string) (did you mean \'random\'?)',
        "moves =",
    ),
    Case(
        "wumpus-mover-typo",
        edit("can_stay = false", 'can_stay = false\nmovse = "random"'),
        ss.FormatError,
        "wumpus[0].movse",
        "did you mean 'moves'",
        "movse",
    ),
    Case(
        "wumpus-moves-type",
        edit("can_stay = false", "can_stay = false\nmoves = 1"),
        ss.FormatError,
        "wumpus[0].moves",
        "expected one of",
        "moves =",
    ),
    Case(
        "second-wumpus-typo",
        edit("[sensors]", SECOND_WUMPUS.replace("can_stay", "canstay")),
        ss.FormatError,
        "wumpus[1].canstay",
        "did you mean 'can_stay'",
        "canstay",
    ),
    Case(
        "rect-typo",
        edit("border = true", "bordr = true"),
        ss.FormatError,
        "wumpus[0].region.bordr",
        "in the rect table (did you mean 'border'?)",
        "region = {",
    ),
    Case(
        "rect-exclude-typo",
        edit("r1 = [[0, 6], [1, 6]]", "r1 = { rect = [0, 6, 1, 6], exlude = [] }"),
        ss.FormatError,
        "regions.r1.exlude",
        "did you mean 'exclude'",
        "r1 =",
    ),
    Case(
        "sensors-radious",
        edit('cells = "all"', 'cells = "all"\nradious = 2'),
        ss.FormatError,
        "sensors.radious",
        "did you mean 'radius'",
        "radious",
    ),
    Case(
        "task-typo",
        edit("ltl =", "formula ="),
        ss.FormatError,
        "task.formula",
        "unknown key 'formula'",
        "formula",
    ),
    Case(
        "run-stpes",
        edit("steps = 1000", "stpes = 50"),
        ss.FormatError,
        "run.stpes",
        "did you mean 'steps'",
        "stpes",
    ),
    Case(
        "run-mod",
        edit('mode = "paper"', 'mod = "paper"'),
        ss.FormatError,
        "run.mod",
        "did you mean 'mode'",
        "mod =",
    ),
    # -- wrong types --------------------------------------------------------------------
    Case(
        "grid-scalar",
        top("grid = 5", base=drop_table("grid")),
        ss.FormatError,
        "grid",
        "expected a table, got 5 (an integer)",
        "grid = 5",
    ),
    Case(
        "wumpus-ints",
        top("wumpus = [1, 2]", base=drop_table("wumpus")),
        ss.FormatError,
        "wumpus[0]",
        "expected a table, got 1 (an integer)",
        "wumpus =",
    ),
    Case(
        "wumpus-scalar",
        top("wumpus = 5", base=drop_table("wumpus")),
        ss.FormatError,
        "wumpus",
        "expected an array of [[wumpus]] tables, got 5",
        "wumpus =",
    ),
    Case(
        "robot-string",
        top('robot = "corner"', base=drop_table("robot")),
        ss.FormatError,
        "robot",
        'got "corner" (a string)',
        "robot =",
    ),
    Case(
        "regions-array",
        top("regions = [[0, 0]]", base=drop_table("regions")),
        ss.FormatError,
        "regions",
        "expected a table",
        "regions =",
    ),
    Case(
        "width-string",
        edit("width = 7", 'width = "7"'),
        ss.FormatError,
        "grid.width",
        'expected an integer, got "7" (a string)',
        "width",
    ),
    Case(
        "width-float",
        edit("width = 7", "width = 5.5"),
        ss.FormatError,
        "grid.width",
        "expected an integer, got 5.5 (a float)",
        "width",
    ),
    Case(
        "width-integral-float",
        edit("width = 7", "width = 7.0"),
        ss.FormatError,
        "grid.width",
        "got 7.0 (a float)",
        "width",
    ),
    Case(
        "height-bool",
        edit("height = 7", "height = true"),
        ss.FormatError,
        "grid.height",
        "expected an integer, got true (a boolean)",
        "height",
    ),
    Case(
        "seed-float",
        edit("seed = 0", "seed = 0.5"),
        ss.FormatError,
        "run.seed",
        "got 0.5 (a float)",
        "seed",
    ),
    Case(
        "seed-date",
        edit("seed = 0", "seed = 1979-05-27"),
        ss.FormatError,
        "run.seed",
        "(a date-time)",
        "seed",
    ),
    Case(
        "steps-exp",
        edit("steps = 1000", "steps = 1e3"),
        ss.FormatError,
        "run.steps",
        "got 1000.0 (a float)",
        "steps",
    ),
    Case(
        "can-stay-no",
        edit("can_stay = false", 'can_stay = "no"'),
        ss.FormatError,
        "wumpus[0].can_stay",
        'expected a boolean (true or false), got "no"',
        "can_stay",
    ),
    Case(
        "can-stay-int",
        edit("can_stay = false", "can_stay = 0"),
        ss.FormatError,
        "wumpus[0].can_stay",
        "got 0 (an integer)",
        "can_stay",
    ),
    Case(
        "border-yes",
        edit("border = true", 'border = "yes"'),
        ss.FormatError,
        "wumpus[0].region.border",
        "expected a boolean",
        "region = {",
    ),
    Case(
        "robot-float-cell",
        edit("start = [0, 0]", "start = [0.0, 0]"),
        ss.FormatError,
        "robot.start",
        "expected a cell [x, y] of two integers, got [0.0, 0]",
        "start = [0.0",
    ),
    Case(
        "robot-3d-cell",
        edit("start = [0, 0]", "start = [0, 0, 0]"),
        ss.FormatError,
        "robot.start",
        "got [0, 0, 0]",
        "start = [0, 0, 0]",
    ),
    Case(
        "robot-word",
        edit("start = [0, 0]", 'start = "origin"'),
        ss.FormatError,
        "robot.start",
        'got "origin" (a string)',
        "origin",
    ),
    Case(
        "obstacles-flat",
        edit("obstacles = [[6, 6]]", "obstacles = [6, 6]"),
        ss.FormatError,
        "grid.obstacles[0]",
        "expected a cell [x, y]",
        "obstacles",
    ),
    Case(
        "obstacles-word",
        edit("obstacles = [[6, 6]]", 'obstacles = "none"'),
        ss.FormatError,
        "grid.obstacles",
        "expected a list of [x, y] cells or a { rect = [...] } table",
        "obstacles",
    ),
    Case(
        "rect-short",
        edit("rect = [1, 1, 5, 5]", "rect = [1, 1, 5]"),
        ss.FormatError,
        "wumpus[0].region.rect",
        "expected [x0, y0, x1, y1]",
        "region = {",
    ),
    Case(
        "rect-inverted",
        edit("rect = [1, 1, 5, 5]", "rect = [5, 1, 1, 5]"),
        ss.FormatError,
        "wumpus[0].region.rect",
        "x0 > x1",
        "region = {",
    ),
    Case(
        "rect-missing",
        edit("{ rect = [1, 1, 5, 5], border = true }", "{ border = true }"),
        ss.FormatError,
        "wumpus[0].region.rect",
        "missing key 'rect'",
        "region = {",
    ),
    Case(
        "mode-int",
        edit('mode = "paper"', "mode = 3"),
        ss.FormatError,
        "run.mode",
        'expected one of "paper", "rank", "greedy", got 3',
        "mode",
    ),
    Case(
        "mode-unknown",
        edit('mode = "paper"', 'mode = "fast"'),
        ss.FormatError,
        "run.mode",
        'got "fast"',
        "mode",
    ),
    Case(
        "env-typo",
        edit('env = "uniform"', 'env = "adversaria"'),
        ss.FormatError,
        "run.env",
        "did you mean 'adversarial'",
        "env",
    ),
    Case(
        "ltl-int",
        edit('ltl = "GF(r1 & F(r2 & F r3)) & G !crash"', "ltl = 5"),
        ss.FormatError,
        "task.ltl",
        "expected a string, got 5",
        "ltl",
    ),
    Case(
        "ltl-empty",
        edit('ltl = "GF(r1 & F(r2 & F r3)) & G !crash"', 'ltl = ""'),
        ss.FormatError,
        "task.ltl",
        "must not be empty",
        "ltl",
    ),
    Case(
        "name-int",
        edit('name = "base"', "name = 5"),
        ss.FormatError,
        "name",
        "expected a string",
        "name",
    ),
    Case(
        "name-empty",
        edit('name = "base"', 'name = ""'),
        ss.FormatError,
        "name",
        "must not be empty",
        "name",
    ),
    Case(
        "name-newline",
        edit('name = "base"', 'name = "two\\nlines"'),
        ss.FormatError,
        "name",
        "control character",
        "name",
    ),
    Case(
        "radius-string",
        edit('cells = "all"', 'cells = "all"\nradius = "2"'),
        ss.FormatError,
        "sensors.radius",
        "expected an integer",
        "radius",
    ),
    Case(
        "radius-float",
        edit('cells = "all"', 'cells = "all"\nradius = 1.5'),
        ss.FormatError,
        "sensors.radius",
        "got 1.5 (a float)",
        "radius",
    ),
    Case(
        "sensor-cells-word",
        edit('cells = "all"', 'cells = "some"'),
        ss.FormatError,
        "sensors.cells",
        'expected "all", a list of [x, y] cells',
        "cells",
    ),
    Case(
        "wumpus-start-word",
        edit('start = "unknown"', 'start = "anywhere"'),
        ss.FormatError,
        "wumpus[0].start",
        'expected "unknown", a list',
        'start = "anywhere"',
    ),
    Case(
        "wumpus-start-int",
        edit('start = "unknown"', "start = 3"),
        ss.FormatError,
        "wumpus[0].start",
        "got 3 (an integer)",
        "start = 3",
    ),
    # -- negative and huge values ---------------------------------------------------------
    Case(
        "seed-negative",
        edit("seed = 0", "seed = -1"),
        ss.FormatError,
        "run.seed",
        "must be >= 0, got -1",
        "seed",
    ),
    Case(
        "seed-2-64",
        edit("seed = 0", "seed = 18446744073709551616"),
        ss.FormatError,
        "run.seed",
        "must be < 2^64",
        "seed",
    ),
    Case(
        "steps-negative",
        edit("steps = 1000", "steps = -5"),
        ss.FormatError,
        "run.steps",
        "must be >= 0, got -5",
        "steps",
    ),
    Case(
        "steps-huge",
        edit("steps = 1000", "steps = 10000000000"),
        ss.FormatError,
        "run.steps",
        "must be <= 1,000,000,000",
        "steps",
    ),
    Case(
        "radius-negative",
        edit('cells = "all"', 'cells = "all"\nradius = -1'),
        ss.FormatError,
        "sensors.radius",
        "must be >= 0, got -1",
        "radius",
    ),
    Case(
        "width-zero",
        edit("width = 7", "width = 0"),
        ss.FormatError,
        "grid.width",
        "must be >= 1, got 0",
        "width",
    ),
    Case(
        "height-negative",
        edit("height = 7", "height = -3"),
        ss.FormatError,
        "grid.height",
        "must be >= 1, got -3",
        "height",
    ),
    Case(
        "grid-huge",
        big_grid(10**6, 10**6),
        ss.BudgetError,
        "grid",
        "1,000,000,000,000 cells, over the limit of 1,048,576 cells",
        "[grid]",
    ),
    Case(
        "grid-beyond-int64",
        edit("width = 7", "width = 99999999999999999999999"),
        ss.BudgetError,
        "grid",
        "cells, over the limit",
        "[grid]",
    ),
    Case(
        "rect-huge",
        edit("rect = [1, 1, 5, 5]", "rect = [1, 1, 5000000, 5000000]"),
        ss.ModelError,
        "wumpus[0].region.rect",
        "reaches outside the 7x7 grid",
        "region = {",
    ),
    Case(
        "rect-negative",
        edit("rect = [1, 1, 5, 5]", "rect = [-1, 1, 5, 5]"),
        ss.ModelError,
        "wumpus[0].region.rect",
        "reaches outside",
        "region = {",
    ),
    Case(
        "configs-huge",
        edit(
            "width = 7",
            "width = 1000",
            "height = 7",
            "height = 1000",
            "rect = [1, 1, 5, 5], border = true",
            "rect = [1, 1, 999, 999]",
        ),
        ss.BudgetError,
        "wumpus",
        "32-bit state ids",
        "[[wumpus]]",
    ),
    Case(
        "too-many-wumpuses",
        edit("[sensors]", "[[wumpus]]\nregion = [[0, 3], [0, 4]]\n" * 6 + "\n[sensors]"),
        ss.BudgetError,
        "wumpus",
        "7 Wumpuses",
        "[[wumpus]]",
    ),
    Case(
        "three-wumpuses-joint",
        edit(
            "width = 7",
            "width = 100",
            "height = 7",
            "height = 100",
            "[sensors]",
            "[[wumpus]]\nregion = { rect = [10, 10, 49, 49] }\n[[wumpus]]\nregion = { rect = [50, 50, 89, 89] }\n[sensors]",
        ),
        ss.BudgetError,
        "wumpus",
        "1,600 × 1,600 cells",
        "[[wumpus]]",
    ),
    Case(
        "listed-cells-huge",
        edit(
            "width = 7",
            "width = 1024",
            "height = 7",
            "height = 1024",
            "[regions]\n",
            "[regions]\n" + "".join(f"a{i} = {{ rect = [0, 0, 1023, 1023] }}\n" for i in range(5)),
        ),
        ss.BudgetError,
        "regions.a",
        "declare 5,242,",
        "a0 =",
    ),
    # -- bytes, encodings, empty files, TOML syntax -----------------------------------------
    Case(
        "binary",
        b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR",
        ss.FormatError,
        None,
        "not UTF-8 text (byte 0x89",
    ),
    Case(
        "latin-1",
        BASE.replace('"base"', '"caf\u00e9"').encode("latin-1"),
        ss.FormatError,
        None,
        "not UTF-8 text (byte 0xe9",
    ),
    Case("utf-16", BASE.encode("utf-16"), ss.FormatError, None, "not UTF-8 text (byte 0xff"),
    Case(
        "nul-byte", BASE.replace("width = 7", "width = 7\x00"), ss.FormatError, None, "invalid TOML"
    ),
    Case("empty", "", ss.FormatError, None, "the file is empty"),
    Case("blank", "\n  \n\t\n", ss.FormatError, None, "the file is empty"),
    Case("comments-only", "# nothing here\n", ss.FormatError, "grid", "missing table [grid]"),
    Case(
        "syntax-header",
        edit("[grid]", "[grid"),
        ss.FormatError,
        None,
        "invalid TOML: Expected ']'",
        "[grid",
    ),
    Case(
        "syntax-no-value",
        edit("width = 7", "width ="),
        ss.FormatError,
        None,
        "invalid TOML",
        "width =",
    ),
    Case(
        "syntax-duplicate-key",
        edit("height = 7", "height = 7\nheight = 8"),
        ss.FormatError,
        None,
        "invalid TOML",
        "height = 8",
    ),
    Case(
        "syntax-unterminated",
        edit('ltl = "GF(r1 & F(r2 & F r3)) & G !crash"', 'ltl = "GF r1'),
        ss.FormatError,
        None,
        "invalid TOML",
        'ltl = "GF r1',
    ),
    Case("syntax-deep", "x = " + "[" * 100_000, ss.FormatError, None, "invalid TOML"),
    # -- cells and regions that do not fit the model ----------------------------------------
    Case(
        "region-outside",
        edit("r1 = [[0, 6], [1, 6]]", "r1 = [[0, 7], [1, 6]]"),
        ss.ModelError,
        "regions.r1",
        "cell (0, 7) is outside the 7x7 grid",
        "r1 =",
    ),
    Case(
        "robot-outside",
        edit("start = [0, 0]", "start = [7, 0]"),
        ss.ModelError,
        "robot.start",
        "(7, 0) is outside the 7x7 grid",
        "start = [7",
    ),
    Case(
        "robot-on-obstacle",
        edit("obstacles = [[6, 6]]", "obstacles = [[0, 0]]"),
        ss.ModelError,
        "robot.start",
        "the robot starts on obstacle (0, 0)",
        "start = [0",
    ),
    Case(
        "obstacle-outside",
        edit("obstacles = [[6, 6]]", "obstacles = [[9, 9]]"),
        ss.ModelError,
        "grid.obstacles",
        "obstacle cell (9, 9) is outside",
        "obstacles",
    ),
    Case(
        "wumpus-start-outside-region",
        edit('start = "unknown"', "start = [[0, 0]]"),
        ss.ModelError,
        "wumpus[0].start",
        "start (0, 0) is outside its region",
        "start = [[0",
    ),
    Case(
        "wumpus-on-obstacle",
        edit("obstacles = [[6, 6]]", "obstacles = [[1, 1]]"),
        ss.ModelError,
        "wumpus[0].region",
        "cell (1, 1) is an obstacle",
        "region = {",
    ),
    Case(
        "sensor-outside",
        edit('cells = "all"', "cells = [[8, 8]]"),
        ss.ModelError,
        "sensors.cells",
        "sensor cell (8, 8) is outside",
        "cells =",
    ),
    Case(
        "sensor-rect-outside",
        edit('cells = "all"', "cells = { rect = [0, 0, 7, 7] }"),
        ss.ModelError,
        "sensors.cells.rect",
        "reaches outside",
        "cells =",
    ),
    Case(
        "region-empty",
        edit("r1 = [[0, 6], [1, 6]]", "r1 = []"),
        ss.ModelError,
        "regions.r1",
        "region 'r1' is empty",
        "r1 =",
    ),
    Case(
        "wumpus-region-empty",
        edit("region = { rect = [1, 1, 5, 5], border = true }", "region = []"),
        ss.ModelError,
        "wumpus[0].region",
        "empty region",
        "region = []",
    ),
    Case(
        "rect-all-excluded",
        edit(
            "region = { rect = [1, 1, 5, 5], border = true }",
            "region = { rect = [2, 2, 2, 2], exclude = [[2, 2]] }",
        ),
        ss.ModelError,
        "wumpus[0].region",
        "empty region",
        "region = {",
    ),
    Case(
        "exclude-outside-rect",
        edit("border = true", "border = true, exclude = [[0, 0]]"),
        ss.ModelError,
        "wumpus[0].region.exclude",
        "(0, 0) is not in the rect",
        "region = {",
    ),
    Case(
        "wumpus-start-empty",
        edit('start = "unknown"', "start = []"),
        ss.ModelError,
        "wumpus[0].start",
        "no start cell",
        "start = []",
    ),
    Case("no-wumpus", drop_table("wumpus"), ss.FormatError, "wumpus", "missing [[wumpus]] tables"),
    Case(
        "wumpus-empty-array",
        top("wumpus = []", base=drop_table("wumpus")),
        ss.FormatError,
        "wumpus",
        "expected one or more [[wumpus]] tables",
        "wumpus = []",
    ),
    Case("no-robot", drop_table("robot"), ss.FormatError, "robot", "missing table [robot]"),
    Case(
        "robot-no-start",
        edit("start = [0, 0]\n", ""),
        ss.FormatError,
        "robot.start",
        "missing key 'start'",
        "[robot]",
    ),
    Case(
        "grid-no-width",
        edit("width = 7\n", ""),
        ss.FormatError,
        "grid.width",
        "missing key 'width'",
        "[grid]",
    ),
    Case(
        "cell-listed-twice",
        edit("r1 = [[0, 6], [1, 6]]", "r1 = [[0, 6], [0, 6]]"),
        ss.FormatError,
        "regions.r1",
        "cell (0, 6) is listed twice",
        "r1 =",
    ),
    Case(
        "obstacle-listed-twice",
        edit("obstacles = [[6, 6]]", "obstacles = [[6, 6], [6, 6]]"),
        ss.FormatError,
        "grid.obstacles",
        "listed twice",
        "obstacles",
    ),
    Case(
        "region-crash",
        edit("r3 = [[6, 0], [5, 0]]", "r3 = [[6, 0], [5, 0]]\ncrash = [[2, 0]]"),
        ss.ModelError,
        "regions.crash",
        "'crash' is reserved",
        "crash =",
    ),
    Case(
        "region-uppercase",
        edit("r3 = [[6, 0], [5, 0]]", "r3 = [[6, 0], [5, 0]]\nGoal = [[2, 0]]"),
        ss.FormatError,
        "regions.Goal",
        "is not a proposition",
        "Goal =",
    ),
    Case(
        "region-true",
        edit("r3 = [[6, 0], [5, 0]]", "r3 = [[6, 0], [5, 0]]\ntrue = [[2, 0]]"),
        ss.FormatError,
        "regions.true",
        "is not a proposition",
        "true =",
    ),
    Case(
        "can-stay-disagree",
        edit("[sensors]", SECOND_WUMPUS.replace("can_stay = false", "can_stay = true")),
        ss.ModelError,
        "wumpus[1].can_stay",
        "same can_stay",
        "can_stay = true",
    ),
    Case(
        "task-unknown-region",
        edit('ltl = "GF(r1 & F(r2 & F r3)) & G !crash"', 'ltl = "GF r9"'),
        ss.SpecError,
        "task.ltl",
        "unknown region 'r9'",
        "ltl =",
    ),
    Case(
        "task-syntax",
        edit('ltl = "GF(r1 & F(r2 & F r3)) & G !crash"', 'ltl = "GF (r1 &"'),
        ss.SpecError,
        "task.ltl",
        "cannot parse",
        "ltl =",
    ),
]


def line_of(content: str | bytes, at: str) -> int:
    text = content if isinstance(content, str) else content.decode("utf-8", "replace")
    return text[: text.index(at)].count("\n") + 1


@pytest.fixture(scope="module", autouse=True)
def _spot_loaded():
    formula_aps("GF a")  # Spot's first parse loads it; not part of any case's time


def test_corpus_is_large_and_ids_unique():
    assert len(CASES) >= 50
    assert len({c.id for c in CASES}) == len(CASES)


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.id)
def test_bad_scenario_gives_one_clear_error(tmp_path, case):
    path = tmp_path / "case.toml"
    if isinstance(case.content, bytes):
        path.write_bytes(case.content)
    else:
        path.write_text(case.content, encoding="utf-8")
    with counted_work() as work, pytest.raises(ss.SensynthError) as info:
        Scenario.load(path)
    msg = str(info.value)
    assert type(info.value) is case.exc, msg
    assert "\n" not in msg and "\r" not in msg, msg
    assert msg.startswith(str(path)), msg
    if case.key is not None:
        assert f": {case.key}" in msg, msg
    assert case.what in msg, msg
    if case.at is not None:
        assert msg.startswith(f"{path}:{line_of(case.content, case.at)}: "), msg
    # Sizes are checked from the declared numbers, before any cell is enumerated; nothing past
    # what the file lists is enumerated, the error is located with bounded look-ups, and
    # loading builds no arena.
    if case.exc is ss.BudgetError:
        assert work.cells == 0, f"{work.cells} cells enumerated: {msg}"
    assert work.cells <= CORPUS_CELLS, f"{work.cells} cells enumerated: {msg}"
    assert work.lines <= MAX_LOCATED + 1, f"{work.lines} line look-ups: {msg}"
    assert work.arenas == 0, msg


def test_oversized_file_is_refused_before_parsing(tmp_path):
    path = tmp_path / "big.toml"
    path.write_bytes(b"# " + b"x" * MAX_FILE_BYTES + b"\n")
    with pytest.raises(ss.BudgetError, match=r"big\.toml: the file is over 16 MiB"):
        Scenario.load(path)


def test_unreadable_paths(tmp_path):
    with pytest.raises(ss.FormatError, match="nope.toml: cannot read: No such file"):
        Scenario.load(tmp_path / "nope.toml")
    with pytest.raises(ss.FormatError, match="cannot read"):
        Scenario.load(tmp_path)


def test_from_dict_names_keys_without_lines():
    import tomllib

    doc = tomllib.loads(edit("steps = 1000", "stpes = 50"))
    with pytest.raises(ss.FormatError, match=r"^x: run\.stpes: unknown key 'stpes'"):
        Scenario.from_dict(doc, source="x")
    with pytest.raises(ss.FormatError, match=r"^scenario: expected a table, got \[1\]"):
        Scenario.from_dict([1])  # type: ignore[arg-type]


# -- the default scenario and programmatic options ------------------------------------------


def test_default_huge_size_fails_fast():
    # Refused from the layout's arithmetic: no region cell is listed but the default file's.
    with (
        counted_work() as work,
        pytest.raises(ss.BudgetError, match=r"size 100000.*10,000,000,000 cells, over the limit"),
    ):
        Scenario.default(100000)
    assert work.region_cells <= DEFAULT_RING and work.arenas == 0


@pytest.mark.parametrize(
    ("args", "exc", "match"),
    [
        (dict(size=1000, region="full"), ss.BudgetError, "32-bit state ids"),
        (dict(size=3000, region="square"), ss.BudgetError, "cells, over the limit"),
        (dict(size=64, wumpuses=7), ss.BudgetError, "7 Wumpuses"),
        (dict(size=200, wumpuses=4), ss.BudgetError, "states"),
        (dict(size=4), ss.ModelError, "too small"),
        (dict(size=True), ss.ModelError, "must be integers"),
        (dict(size=7.0), ss.ModelError, "must be integers"),
        (dict(region="donut"), ss.ModelError, "unknown region 'donut'"),
        (dict(wumpuses=0), ss.ModelError, "at least 1"),
    ],
)
def test_default_bad_arguments(args, exc, match):
    with counted_work() as work, pytest.raises(exc, match=match) as info:
        Scenario.default(**args)
    assert "\n" not in str(info.value)
    assert work.region_cells <= DEFAULT_RING and work.arenas == 0


@pytest.mark.parametrize(
    ("opts", "match"),
    [
        (dict(mode="fast"), r"run\.mode: expected one of"),
        (dict(env="hostile"), r"run\.env: expected one of"),
        (dict(steps=-1), r"run\.steps: must be >= 0"),
        (dict(seed=2**64), r"run\.seed: must be < 2\^64"),
        (dict(seed=True), r"run\.seed: expected an integer, got true"),
        (dict(steps=2.5), r"run\.steps: expected an integer, got 2\.5"),
    ],
)
def test_with_options_checked_by_the_same_schema(opts, match):
    with pytest.raises(ss.FormatError, match=match):
        Scenario.default().with_options(**opts)


def test_huge_gridworld_refused_at_construction_and_arena_budget_before_allocation(monkeypatch):
    with pytest.raises(ss.BudgetError, match="over the limit of 1,048,576 cells"):
        Gridworld(10**6, 10**6, (0, 0), (Wumpus(((1, 1),)),))
    # At the cell limit with one fixed Wumpus: valid, but its arena is refused from the sizes,
    # before any of its arrays exists (no cell listed, no component table built).
    w = Gridworld(1024, 1024, (0, 0), (Wumpus(((1, 1), (1, 2))),), sensing_radius=2)

    def no_tables(*args: Any, **kw: Any) -> Any:
        raise AssertionError("the arena's tables were built")

    monkeypatch.setattr(ss.Arena, "from_components", no_tables)
    with pytest.raises(ss.BudgetError, match=r"4,194,304 states\) needs about \d[\d.,]* GiB"):
        w.arena(max_memory=2**30)
    assert not {"free_cells", "config_cells", "_cell_index"} & set(w.__dict__)
    assert w.num_free == MAX_GRID_CELLS


def test_sizes_in_sensible_units():
    assert format_bytes(2**20) == "0.000977 GiB"
    assert format_bytes(3 * 2**30) == "3 GiB"
    assert format_bytes(1536 * 2**20) == "1.5 GiB"
    assert format_bytes(5000) == "0.00477 MiB"
    assert format_bytes(12) == "12 bytes"
    assert format_bytes(2**50) == "1,048,576 GiB"
    with pytest.raises(ss.BudgetError) as info:
        Scenario.default(16).world.arena(max_memory=1000)
    assert "0.0 GiB" not in str(info.value)
    assert "1,000 bytes" in str(info.value)


# -- locating keys --------------------------------------------------------------------------


def test_find_line_handles_tables_arrays_and_multiline_values():
    text = (
        "a = 1\n"  # 1
        "[grid]\n"  # 2
        "obstacles = [\n"  # 3
        "  [1, 1],\n"  # 4
        "  [2, 2]\n"  # 5
        "]\n"  # 6
        'width = 3 # [not] = "a header"\n'  # 7
        "[[wumpus]]\n"  # 8
        "region = [[0, 0]]\n"  # 9
        "[[wumpus]]\n"  # 10
        's = """\n'  # 11
        "[fake]\n"  # 12
        'x = 1"""\n'  # 13
        "region = { rect = [0, 0, 1, 1] }\n"  # 14
        "[wumpus.extra]\n"  # 15
        "'quoted key' = 2\n"  # 16
    )
    assert find_line(text, ("a",)) == 1
    assert find_line(text, ("grid", "obstacles", 1)) == 3
    assert find_line(text, ("grid", "width")) == 7
    assert find_line(text, ("grid", "height")) == 2
    assert find_line(text, ("wumpus", 0, "region")) == 9
    assert find_line(text, ("wumpus", 1, "region", "rect")) == 14
    assert find_line(text, ("fake",)) is None
    assert find_line(text, ("x",)) is None
    assert find_line(text, ("wumpus", 1, "extra", "quoted key")) == 16
    assert find_line(text, ("missing",)) is None
    assert key_path(("wumpus", 1, "region", "rect")) == "wumpus[1].region.rect"
    assert key_path(("regions", "a b")) == 'regions."a b"'


# -- valid scenarios load as before ---------------------------------------------------------


def fingerprint(sc: Scenario) -> str:
    parts = (sc.world, sc.name, sc.task, sc.steps, sc.seed, sc.mode, sc.env)
    return hashlib.sha256(repr(parts).encode()).hexdigest()[:16]


# Recorded with the loader before the schema (commit 94d0bfc).
FILE_FINGERPRINTS = {"wumpus7.toml": "75eac06edb4fa4e2"}
DEFAULT_FINGERPRINTS = {
    (7, "ring", 1): "75eac06edb4fa4e2",
    (5, "ring", 1): "6a2cbdecc406b6d7",
    (8, "ring", 1): "6bd923a782efa0c1",
    (9, "square", 1): "eb334434a41b7b9b",
    (10, "full", 1): "96ab267c245b1856",
    (12, "ring", 3): "e2e468a870483a15",
    (11, "square", 2): "21d6f95d214d964c",
    (16, "ring", 1): "e22c74a273e1143d",
    (64, "ring", 1): "07f2a365a6a3f4cd",
    (6, "full", 2): "91862c17908a8d89",
}
RICH = """\
name = "rich"
[grid]
width = 9
height = 6
obstacles = [[4, 0], [4, 1], [8, 5]]
[robot]
start = [0, 0]
[regions]
home = [[0, 0]]
far = { rect = [6, 3, 7, 5], exclude = [[7, 5]] }
[[wumpus]]
region = { rect = [1, 2, 5, 5], border = true, exclude = [[1, 2]] }
start = [[3, 2], [5, 5]]
can_stay = true
[[wumpus]]
region = [[6, 0], [7, 0], [7, 1]]
can_stay = true
[sensors]
cells = { rect = [0, 0, 8, 2] }
radius = 2
[task]
ltl = "GF home & GF far & G !crash"
[run]
steps = 50
seed = 7
mode = "rank"
env = "adversarial"
"""


@pytest.mark.parametrize("path", sorted(SCENARIOS.glob("*.toml")), ids=lambda p: p.name)
def test_shipped_scenarios_load_as_before(path):
    assert path.name in FILE_FINGERPRINTS, "record a fingerprint for a new scenario file"
    assert fingerprint(Scenario.load(path)) == FILE_FINGERPRINTS[path.name]


def test_wumpus7_is_the_papers_world():
    ring = tuple((x, y) for x in range(1, 6) for y in range(1, 6) if x in (1, 5) or y in (1, 5))
    expected = Gridworld(
        7,
        7,
        (0, 0),
        (Wumpus(ring),),
        regions={"r1": ((0, 6), (1, 6)), "r2": ((3, 3), (3, 4)), "r3": ((6, 0), (5, 0))},
    )
    sc = Scenario.load(SCENARIOS / "wumpus7.toml")
    assert sc.world == expected
    assert (sc.name, sc.steps, sc.seed, sc.mode, sc.env) == ("wumpus7", 1000, 0, "paper", "uniform")
    assert Scenario.default() == replace(sc, source="wumpus7.toml")


@pytest.mark.parametrize(("args", "fp"), DEFAULT_FINGERPRINTS.items(), ids=str)
def test_default_scenarios_unchanged(args, fp):
    size, region, k = args
    assert fingerprint(Scenario.default(size, region=region, wumpuses=k)) == fp


def test_feature_rich_file_unchanged(tmp_path):
    path = tmp_path / "rich.toml"
    path.write_text(RICH)
    sc = Scenario.load(path)
    assert fingerprint(sc) == "30d997a556a8c322"
    assert replace(Scenario.from_text(sc.to_toml()), source=sc.source) == sc


# -- random valid scenarios round-trip ------------------------------------------------------


def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return "{ " + ", ".join(f"{k} = {toml_value(x)}" for k, x in v.items()) + " }"


def expand(spec) -> tuple:
    """The cells a cell spec stands for (the oracle: rects by x, then y)."""
    if isinstance(spec, list):
        return tuple(tuple(c) for c in spec)
    x0, y0, x1, y1 = spec["rect"]
    border, excl = spec.get("border", False), {tuple(c) for c in spec.get("exclude", [])}
    return tuple(
        (x, y)
        for x in range(x0, x1 + 1)
        for y in range(y0, y1 + 1)
        if (not border or x in (x0, x1) or y in (y0, y1)) and (x, y) not in excl
    )


@st.composite
def cell_spec(draw, w, h, allowed):
    """A list or rect spec whose cells are all in ``allowed`` (non-empty)."""
    allowed = sorted(allowed)
    if draw(st.booleans()):
        x0, x1 = sorted(draw(st.lists(st.integers(0, w - 1), min_size=2, max_size=2)))
        y0, y1 = sorted(draw(st.lists(st.integers(0, h - 1), min_size=2, max_size=2)))
        spec = {"rect": [x0, y0, x1, y1]}
        if draw(st.booleans()):
            spec["border"] = draw(st.booleans())
        cells = expand(spec)
        bad = [list(c) for c in cells if c not in set(allowed)]
        if bad or draw(st.booleans()):
            extra = draw(st.lists(st.sampled_from(cells), unique=True, max_size=2))
            spec["exclude"] = bad + [list(c) for c in extra if list(c) not in bad]
        if expand(spec):
            return spec
    cells = draw(st.lists(st.sampled_from(allowed), min_size=1, max_size=6, unique=True))
    return [list(c) for c in cells]


@st.composite
def scenario_docs(draw):
    w, h = draw(st.integers(1, 7)), draw(st.integers(1, 7))
    grid = [(x, y) for x in range(w) for y in range(h)]
    k = draw(st.integers(1, 2))
    stay = draw(st.booleans())
    wumpuses = []
    for _ in range(k):
        region = draw(cell_spec(w, h, grid))
        wd = {"region": region}
        if draw(st.booleans()):
            cells = expand(region)
            wd["start"] = [
                list(c)
                for c in draw(st.lists(st.sampled_from(cells), min_size=1, max_size=3, unique=True))
            ]
        if stay or draw(st.booleans()):
            wd["can_stay"] = stay
        wumpuses.append(wd)
    used = {c for wd in wumpuses for c in expand(wd["region"])}
    robot = draw(st.sampled_from(grid))
    free_for_obstacles = [c for c in grid if c not in used and c != robot]
    obstacles = (
        draw(st.lists(st.sampled_from(free_for_obstacles), unique=True, max_size=4))
        if free_for_obstacles
        else []
    )
    names = draw(
        st.lists(st.sampled_from(["r1", "goal", "_x", "a_b2", "home"]), unique=True, max_size=3)
    )
    regions = {n: draw(cell_spec(w, h, grid)) for n in names}
    doc = {
        "grid": {"width": w, "height": h, "obstacles": [list(c) for c in obstacles]},
        "robot": {"start": list(robot)},
        "regions": regions,
        "wumpus": wumpuses,
    }
    if draw(st.booleans()):
        doc["name"] = draw(
            st.text(st.characters(exclude_categories=("Cc", "Cs")), min_size=1, max_size=12)
        )
    sensors = {}
    if draw(st.booleans()):
        sensors["cells"] = draw(st.one_of(st.just("all"), cell_spec(w, h, grid)))
    if draw(st.booleans()):
        sensors["radius"] = draw(st.integers(0, 10))
    doc["sensors"] = sensors
    task = " & ".join([f"GF {n}" for n in names] + ["G !crash"])
    doc["task"] = {"ltl": task}
    run = {
        "steps": draw(st.integers(0, 10**6)),
        "seed": draw(st.integers(0, 2**64 - 1)),
        "mode": draw(st.sampled_from(["paper", "rank", "greedy"])),
        "env": draw(st.sampled_from(["uniform", "adversarial"])),
    }
    doc["run"] = {key: v for key, v in run.items() if draw(st.booleans())}
    return doc


def to_toml(doc) -> str:
    lines = [f"name = {toml_value(doc['name'])}"] if "name" in doc else []
    for table in ("grid", "robot", "regions"):
        lines.append(f"[{table}]")
        lines += [f"{key} = {toml_value(v)}" for key, v in doc[table].items()]
    for wd in doc["wumpus"]:
        lines.append("[[wumpus]]")
        lines += [f"{key} = {toml_value(v)}" for key, v in wd.items()]
    for table in ("sensors", "task", "run"):
        lines.append(f"[{table}]")
        lines += [f"{key} = {toml_value(v)}" for key, v in doc[table].items()]
    return "\n".join(lines) + "\n"


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenario_docs())
def test_random_valid_scenarios_round_trip(doc):
    sc = Scenario.from_text(to_toml(doc), source="random.toml")
    g = doc["grid"]
    sens = doc["sensors"]
    cells = sens.get("cells", "all")
    expected = Gridworld(
        g["width"],
        g["height"],
        tuple(doc["robot"]["start"]),
        tuple(
            Wumpus(expand(wd["region"]), expand(wd["start"]) if "start" in wd else None)
            for wd in doc["wumpus"]
        ),
        regions={n: expand(s) for n, s in doc["regions"].items()},
        obstacles=expand(g["obstacles"]),
        sensor_cells=None if cells == "all" else expand(cells),
        sensing_radius=sens.get("radius"),
        wumpus_can_stay=any(wd.get("can_stay", False) for wd in doc["wumpus"]),
    )
    assert sc.world == expected
    run = doc["run"]
    assert sc.name == doc.get("name", "random")
    assert (sc.steps, sc.seed, sc.mode, sc.env) == (
        run.get("steps", 1000),
        run.get("seed", 0),
        run.get("mode", "paper"),
        run.get("env", "uniform"),
    )
    again = Scenario.from_text(sc.to_toml(), source="random.toml")
    assert again == sc


MUTATION_CHARS = list('0123456789[]{}=.,"-\n #xyzabt')


@st.composite
def mutated(draw, text: str) -> str:
    chars = list(text)
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(chars) - 1))
        op = draw(st.sampled_from(["del", "ins", "swap"]))
        if op == "del":
            del chars[i]
        elif op == "ins":
            chars.insert(i, draw(st.sampled_from(MUTATION_CHARS)))
        else:
            j = draw(st.integers(0, len(chars) - 1))
            chars[i], chars[j] = chars[j], chars[i]
    return "".join(chars)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated(BASE))
def test_mutated_files_load_or_give_one_line_error(text):
    with counted_work() as work:
        try:
            Scenario.from_text(text, source="m.toml")
        except ss.SensynthError as e:
            msg = str(e)
            assert "\n" not in msg and msg.startswith("m.toml"), msg
    # Whatever the mutation declares, the loader enumerates within its budget and builds no
    # arena.
    assert work.cells <= MAX_LISTED_CELLS and work.arenas == 0
