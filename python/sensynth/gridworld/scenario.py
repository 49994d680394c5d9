"""Gridworld scenarios in TOML: the grid, regions, Wumpuses, sensors, task and run settings.

A scenario file has the tables ``[grid]`` (``width``, ``height``, ``obstacles``, or a ``map``
file with an optional ``cell`` merge factor, see :mod:`.maps`), ``[robot]``
(``start``, ``slip``: the probability that a move ends in another cell next to the aimed one),
``[regions]`` (name = cells), ``[[wumpus]]`` (``region``, ``start`` = cells or
``"unknown"``, ``can_stay``, ``moves`` = ``"adversarial"`` or ``"random"``), ``[sensors]``
(``cells`` = ``"all"`` or cells, ``radius``, and the error model: ``false_positive``,
``false_negative``, ``delay``, with per-sensor ``[sensors.overrides]``
``smell_x_y = { false_positive = ..., delay = ... }``),
``[task]`` (``ltl``) and ``[run]`` (``steps``, ``seed``, ``mode``, ``env``, ``risk``,
``reading_budget``). Cells are
``[x, y]`` lists, or ``{ rect = [x0, y0, x1, y1] }`` (inclusive) with optional
``border = true`` (only the rectangle's border) and ``exclude = [[x, y], ...]``. See
``scenarios/wumpus7.toml``, the default, and ``docs/scenarios.md`` for every key, its type,
default and range.

The schema is declared once, as pydantic models (``_ScenarioDoc`` and its parts): unknown keys
are errors, types are exact (no float for an integer, no string for a boolean, a boolean is not
an integer). A file is read in stages, each before anything larger is built:

1. bytes (at most :data:`MAX_FILE_BYTES`) → UTF-8 text → TOML document;
2. the schema, then the ``[grid] map`` file, if any (:func:`~.maps.load_map`: its header's size
   checked before its cells are read), which gives the width, height and obstacles;
3. the declared sizes, from the numbers alone: rects inside the grid, the cells all lists and
   rects declare (:data:`MAX_LISTED_CELLS`), then :func:`~.domain.size_problem` (grid cells,
   Wumpus count, arena states);
4. the cells, enumerated, and the model (:func:`~.domain.find_problem`), then the task.

Every error is one line, ``file:line: key.path: what is wrong``: the schema's are
:class:`FormatError`, the model's :class:`ModelError`, sizes :class:`BudgetError`, the task's
:class:`SpecError`. TOML parsers keep no positions for values, so the line is found by reading
the text for the key (best effort; a key that is not in the file, such as a missing one, points
at its table).
"""

from __future__ import annotations

import json
import re
import sys
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal, get_args

import numpy as np
from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    PlainValidator,
    StrictBool,
    StrictFloat,
    StrictInt,
    StrictStr,
    Tag,
    ValidationError,
)
from pydantic_core import ErrorDetails, PydanticCustomError

from ..errors import BudgetError, FormatError, InvalidArgumentError, ModelError, SpecError
from ..game import Arena, Game, product
from ..ltl import dba_problem, formula_aps
from ..noisy import per_state, truth_rows
from ..schema import (
    TOML,
    Key,
    Where,
    decode_utf8,
    describe,
    is_int,
    key_path,
    one_line,
    read_bounded,
    schema_error,
    show_key,
    suggest,
)
from ..solve import Solution, solve
from .domain import (
    ADVERSARIAL,
    MOVE_KINDS,
    Cell,
    Gridworld,
    Problem,
    Wumpus,
    find_problem,
    size_problem,
    turns_of,
)
from .maps import load_map

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

Mode = Literal["paper", "rank", "greedy"]
Env = Literal["uniform", "adversarial"]
#: How a Wumpus moves (``[[wumpus]] moves``): chosen by the environment, or at random.
Moves = Literal["adversarial", "random"]
MODES: tuple[str, ...] = get_args(Mode)
ENVS: tuple[str, ...] = get_args(Env)
WUMPUS_MOVES: tuple[str, ...] = get_args(Moves)
assert WUMPUS_MOVES == MOVE_KINDS
_RUN_OPTIONS = frozenset({"steps", "seed", "mode", "env", "risk", "reading_budget"})
#: Most physical steps a sensor answer may be late (the core's limit).
MAX_DELAY = 64
#: Default risk δ per decision of the noisy rule and its reading budget (the core's).
DEFAULT_RISK = 1e-3
DEFAULT_READING_BUDGET = 64
DEFAULT_TASK = "GF(r1 & F(r2 & F r3)) & G !crash"
#: Largest scenario file read (a hand-written scenario is a few KiB).
MAX_FILE_BYTES = 2**24
#: Most cells all cell lists and rects of a file may declare together, counted before any is
#: enumerated (four times the largest grid).
MAX_LISTED_CELLS = 2**22
#: Most simulation steps (the trace keeps several numbers per step).
MAX_STEPS = 10**9
#: Words the LTL parser reads as constants or operators, so not usable as region names.
RESERVED_NAMES = ("true", "false", "xor")


# -- the schema -----------------------------------------------------------------------------


def _cell(v: Any) -> Cell:
    if isinstance(v, list) and len(v) == 2 and all(is_int(c) for c in v):
        return (v[0], v[1])
    raise PydanticCustomError(
        "cell", "expected a cell [x, y] of two integers, got {got}", {"got": TOML.got(v)}
    )


def _rect(v: Any) -> tuple[int, int, int, int]:
    if not (isinstance(v, list) and len(v) == 4 and all(is_int(c) for c in v)):
        raise PydanticCustomError(
            "rect", "expected [x0, y0, x1, y1] of four integers, got {got}", {"got": TOML.got(v)}
        )
    x0, y0, x1, y1 = v
    if x0 > x1 or y0 > y1:
        raise PydanticCustomError(
            "rect",
            "{rect} has x0 > x1 or y0 > y1 (corners are inclusive: x0 <= x1, y0 <= y1)",
            {"rect": TOML.show(v)},
        )
    return (x0, y0, x1, y1)


def _region_name(name: str) -> str:
    if not re.fullmatch(r"[a-z_][a-z0-9_]*", name) or name in RESERVED_NAMES:
        raise PydanticCustomError(
            "region_name",
            "region name {name} is not a proposition: use lowercase letters, digits and _, "
            "starting with a letter or _, and none of {reserved}",
            {"name": TOML.show(name), "reserved": ", ".join(RESERVED_NAMES)},
        )
    return name


def _scenario_name(name: str) -> str:
    if any(ord(ch) < 32 or ord(ch) == 127 for ch in name):
        raise PydanticCustomError(
            "name", "the name {name} has a control character", {"name": TOML.show(name)}
        )
    return name


_FORBID = ConfigDict(extra="forbid")
# Discriminator tags; they show in pydantic's error locations and are dropped from key paths.
_LIST, _RECT, _WORD = "cells:list", "cells:rect", "cells:word"


class _RectDoc(BaseModel):
    model_config = _FORBID
    rect: Annotated[tuple[int, int, int, int], PlainValidator(_rect)]
    border: StrictBool = False
    exclude: list[Annotated[Cell, PlainValidator(_cell)]] = Field(default_factory=list)


def _cells_kind(v: Any) -> str | None:
    if isinstance(v, list):
        return _LIST
    if isinstance(v, dict):
        return _RECT
    return _WORD if isinstance(v, str) else None


_CellList = Annotated[list[Annotated[Cell, PlainValidator(_cell)]], Tag(_LIST)]
_Rect = Annotated[_RectDoc, Tag(_RECT)]
Cells = Annotated[_CellList | _Rect, Discriminator(_cells_kind)]
StartCells = Annotated[
    Annotated[Literal["unknown"], Tag(_WORD)] | _CellList | _Rect, Discriminator(_cells_kind)
]
SensorCells = Annotated[
    Annotated[Literal["all"], Tag(_WORD)] | _CellList | _Rect, Discriminator(_cells_kind)
]
CellsDoc = list[Cell] | _RectDoc


class _GridDoc(BaseModel):
    model_config = _FORBID
    # Required unless a map gives them (checked after the schema, in _with_map).
    width: Annotated[StrictInt, Field(ge=1)] | None = None
    height: Annotated[StrictInt, Field(ge=1)] | None = None
    obstacles: Cells = Field(default_factory=list)
    map: Annotated[StrictStr, Field(min_length=1)] | None = None
    cell: Annotated[StrictInt, Field(ge=1, le=1024)] | None = None


def _rate(v: Any) -> float | int:
    # One check (type, then range) so that a wrong type is one error, not one per number type.
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise PydanticCustomError(
            "rate", "expected a number in [0, 1), got {got}", {"got": TOML.got(v)}
        )
    if not v >= 0:  # NaN too
        raise PydanticCustomError("rate", "must be >= 0, got {v}", {"v": TOML.show(v)})
    if not v < 1:
        raise PydanticCustomError("rate", "must be < 1, got {v}", {"v": TOML.show(v)})
    return v


#: A probability in [0, 1): an error rate, a risk, the robot's slip.
Rate = Annotated[float | int, PlainValidator(_rate)]


class _RobotDoc(BaseModel):
    model_config = _FORBID
    start: Annotated[Cell, PlainValidator(_cell)]
    slip: Rate = 0.0


class _WumpusDoc(BaseModel):
    model_config = _FORBID
    region: Cells
    start: StartCells = "unknown"
    can_stay: StrictBool = False
    moves: Moves = "adversarial"


#: A likelihood table keyed by a sensor's truth: (row if φ fails, row if φ holds).
TruthRows = tuple[tuple[float, ...], tuple[float, ...]]
Delay = Annotated[StrictInt, Field(ge=0, le=MAX_DELAY)]


Rows = list[list[StrictFloat | StrictInt]]


class _SensorErrorDoc(BaseModel):
    model_config = _FORBID
    false_positive: Rate | None = None
    false_negative: Rate | None = None
    delay: Delay | None = None
    likelihood: Rows | None = None


class _SensorsDoc(BaseModel):
    model_config = _FORBID
    cells: SensorCells = "all"
    radius: Annotated[StrictInt, Field(ge=0)] | None = None
    false_positive: Rate = 0.0
    false_negative: Rate = 0.0
    delay: Delay = 0
    likelihood: Rows | None = None
    overrides: dict[StrictStr, _SensorErrorDoc] = Field(default_factory=dict)


@dataclass(frozen=True)
class SensorNoise:
    """The sensors' error model of a scenario: defaults and per-sensor overrides.

    ``overrides`` holds (sensor name, false_positive, false_negative, delay, likelihood),
    None where the default applies. A likelihood is keyed by the sensor's truth: two rows
    (φ fails, φ holds) of k answer probabilities (:func:`sensynth.noisy.truth_rows`); it
    replaces the rates.
    """

    false_positive: float = 0.0
    false_negative: float = 0.0
    delay: int = 0
    overrides: tuple[tuple[str, float | None, float | None, int | None, TruthRows | None], ...] = ()
    likelihood: TruthRows | None = None

    @property
    def is_exact(self) -> bool:
        """No noise and no delay anywhere?"""
        rates = [(self.false_positive, self.false_negative, self.delay)] + [
            (fp or 0, fn or 0, d or 0) for _, fp, fn, d, _ in self.overrides
        ]
        tables = self.likelihood is not None or any(o[4] is not None for o in self.overrides)
        return not tables and all(r == (0, 0, 0) for r in rates)

    def apply(self, game: Game) -> Game:
        """The game with these error models (the game itself when exact)."""
        if self.is_exact:
            return game
        overrides: dict[str, dict[str, Any]] = {}
        for name, fp, fn, d, rows in self.overrides:
            entry: dict[str, Any] = {
                k: v
                for k, v in (("false_positive", fp), ("false_negative", fn), ("delay", d))
                if v is not None
            }
            if rows is None and fp is None and fn is None:
                rows = self.likelihood
            if rows is not None:
                entry["likelihood"] = per_state(np.array(rows), game.sensor_truth(name))
            overrides[name] = entry
        if self.likelihood is not None:
            for name in game.sensor_names:
                if name not in overrides:
                    overrides[name] = {
                        "likelihood": per_state(np.array(self.likelihood), game.sensor_truth(name))
                    }
        return game.with_sensor_errors(
            false_positive=self.false_positive,
            false_negative=self.false_negative,
            delay=self.delay,
            overrides=overrides,
        )


class _TaskDoc(BaseModel):
    model_config = _FORBID
    ltl: Annotated[StrictStr, Field(min_length=1)] = DEFAULT_TASK


class _RunDoc(BaseModel):
    model_config = _FORBID
    steps: Annotated[StrictInt, Field(ge=0, le=MAX_STEPS)] = 1000
    seed: Annotated[StrictInt, Field(ge=0, lt=2**64)] = 0
    mode: Mode = "paper"
    env: Env = "uniform"
    risk: Rate = DEFAULT_RISK
    reading_budget: Annotated[StrictInt, Field(ge=1, lt=2**32)] = DEFAULT_READING_BUDGET


class _ScenarioDoc(BaseModel):
    model_config = _FORBID
    name: (
        Annotated[StrictStr, Field(min_length=1, max_length=200), AfterValidator(_scenario_name)]
        | None
    ) = None
    grid: _GridDoc
    robot: _RobotDoc
    regions: dict[Annotated[StrictStr, AfterValidator(_region_name)], Cells] = Field(
        default_factory=dict
    )
    wumpus: Annotated[list[_WumpusDoc], Field(min_length=1)]
    sensors: _SensorsDoc = Field(default_factory=_SensorsDoc)
    task: _TaskDoc = Field(default_factory=_TaskDoc)
    run: _RunDoc = Field(default_factory=_RunDoc)


_TABLES: dict[tuple[str, ...], type[BaseModel]] = {
    (): _ScenarioDoc,
    ("grid",): _GridDoc,
    ("robot",): _RobotDoc,
    ("wumpus",): _WumpusDoc,
    ("sensors",): _SensorsDoc,
    ("sensors", "overrides"): _SensorErrorDoc,
    ("task",): _TaskDoc,
    ("run",): _RunDoc,
}


def _is_cells_key(key: Key) -> bool:
    match key:
        case ("grid", "obstacles") | ("sensors", "cells") | ("regions", str()):
            return True
        case ("wumpus", int(), "region" | "start"):
            return True
    return False


# -- key paths, lines and one-line errors ---------------------------------------------------


_BARE_OR_QUOTED = r'[A-Za-z0-9_-]+|"(?:[^"\\]|\\.)*"|\'[^\']*\''
_DOTTED = rf"(?:{_BARE_OR_QUOTED})(?:\s*\.\s*(?:{_BARE_OR_QUOTED}))*"
_HEADER_RE = re.compile(rf"\s*(\[\[?)\s*({_DOTTED})\s*\]")
_KEY_RE = re.compile(rf"\s*({_DOTTED})\s*=")


def _key_parts(dotted: str) -> list[str]:
    parts = []
    for m in re.finditer(_BARE_OR_QUOTED, dotted):
        t = m.group(0)
        if t.startswith('"'):
            try:
                t = json.loads(t)
            except ValueError:
                t = t[1:-1]
        elif t.startswith("'"):
            t = t[1:-1]
        parts.append(t)
    return parts


def _scan_depth(line: str, depth: int, mls: str | None) -> tuple[int, str | None]:
    """Bracket depth and open multi-line string after a line (strings and comments skipped)."""
    i, n = 0, len(line)
    while i < n:
        if mls is not None:
            j = line.find(mls, i)
            if j < 0:
                return depth, mls
            i, mls = j + 3, None
            continue
        ch = line[i]
        if ch == "#":
            break
        if line.startswith('"""', i) or line.startswith("'''", i):
            mls, i = line[i : i + 3], i + 3
            continue
        if ch in "\"'":
            j = i + 1
            while j < n and line[j] != ch:
                j += 2 if ch == '"' and line[j] == "\\" else 1
            i = j + 1
            continue
        if ch in "[{":
            depth += 1
        elif ch in "]}":
            depth = max(depth - 1, 0)
        i += 1
    return depth, mls


def _key_lines(text: str) -> Iterator[tuple[int, Key]]:
    """(line number, key path) of every table header and key assignment in a TOML text."""
    arrays: dict[Key, int] = {}
    table: Key = ()
    depth, mls = 0, None

    def resolve(parts: Sequence[str]) -> Key:
        out: Key = ()
        for p in parts:
            out = (*out, p)
            if out in arrays:
                out = (*out, arrays[out])
        return out

    for lineno, line in enumerate(text.splitlines(), 1):
        if depth == 0 and mls is None:
            h = _HEADER_RE.match(line)
            m = None if h else _KEY_RE.match(line)
            if h:
                parts = _key_parts(h.group(2))
                if h.group(1) == "[[":
                    name = resolve(parts[:-1]) + (parts[-1],)
                    arrays[name] = arrays.get(name, -1) + 1
                    if arrays[name] == 0:
                        yield lineno, name  # the array as a whole starts here
                table = resolve(parts)
                yield lineno, table
                line = line[h.end() :]
                line = line[1:] if line.startswith("]") else line
            elif m:
                yield lineno, table + tuple(_key_parts(m.group(1)))
                line = line[m.end() :]
        depth, mls = _scan_depth(line, depth, mls)


def find_line(text: str, key: Key) -> int | None:
    """The line of the longest written prefix of ``key`` (its own line if it is written)."""
    best, best_len = None, 0
    for lineno, written in _key_lines(text):
        n = len(written)
        if n > best_len and key[:n] == written:
            best, best_len = lineno, n
    return best


@dataclass(frozen=True)
class _Where(Where):
    """Where errors are reported: the file name and its TOML text (for lines)."""

    anonymous = "scenario"

    def line(self, key: Key) -> int | None:
        return find_line(self.text, key) if self.text is not None else None


def _clean_loc(loc: Sequence[str | int]) -> tuple[Key, bool]:
    """A pydantic location as a key path (discriminator tags and ``[key]`` dropped).

    Returns the path and whether its parent is a rect table (for the keys known there).
    """
    out: Key = ()
    rect: Key | None = None
    i = 0
    while i < len(loc):
        out = (*out, loc[i])
        i += 1
        if _is_cells_key(out) and i < len(loc) and loc[i] in (_LIST, _RECT, _WORD):
            rect = out if loc[i] == _RECT else rect
            i += 1
        elif len(out) == 2 and out[0] == "regions" and i < len(loc) and loc[i] == "[key]":
            i += 1
    return out, rect is not None and out[:-1] == rect


def _known_keys(parent: Key, in_rect: bool) -> list[str]:
    if in_rect:
        return list(_RectDoc.model_fields)
    path = tuple(k for k in parent if isinstance(k, str))
    if path[:2] == ("sensors", "overrides") and len(path) == 3:
        path = path[:2]  # a sensor's table of overrides
    model = _TABLES.get(path)
    return list(model.model_fields) if model is not None else []


def _spell_top(k: str) -> str:
    """A top-level key as written: ``name``, ``[grid]``, ``[[wumpus]]``."""
    return k if k == "name" else f"[[{k}]]" if k == "wumpus" else f"[{k}]"


def _suggest(word: str, known: Sequence[str], top: bool = False) -> str:
    """A did-you-mean for a close match, else the list of what is known."""
    if not top:
        return suggest(word, known)
    return suggest(
        word,
        known,
        spell=lambda k: repr(k) if k == "name" else _spell_top(k),
        spell_known=_spell_top,
    )


def _describe(err: ErrorDetails, key: Key, in_rect: bool) -> str:
    """What a pydantic error says, in TOML words, on one line."""
    t, v = err["type"], err.get("input")
    if t == "extra_forbidden":
        name = str(key[-1])
        known = _known_keys(key[:-1], in_rect)
        if isinstance(v, dict) and len(key) == 1:
            return f"unknown table [{show_key(name)}]" + _suggest(name, known, top=True)
        where = " in the rect table" if in_rect else ""
        return f"unknown key {name!r}{where}" + _suggest(name, known, top=len(key) == 1)
    if t == "missing":
        name = str(key[-1])
        if key == ("wumpus",):
            return "missing [[wumpus]] tables (at least one Wumpus)"
        if _TABLES.get((name,)) is not None and len(key) == 1:
            return f"missing table [{name}]"
    if t == "list_type" and key == ("wumpus",):
        return f"expected an array of [[wumpus]] tables, got {TOML.got(v)}"
    if t in ("union_tag_not_found", "union_tag_invalid") or (
        t == "literal_error" and _is_cells_key(key)
    ):
        if key == ("sensors", "cells"):
            cells = '"all", a list of [x, y] cells or a { rect = [...] } table'
        elif key[:1] == ("wumpus",) and key[-1] == "start":
            cells = '"unknown", a list of [x, y] cells or a { rect = [...] } table'
        else:
            cells = "a list of [x, y] cells or a { rect = [...] } table"
        return f"expected {cells}, got {TOML.got(v)}"
    if t == "too_short" and key == ("wumpus",):
        return "expected one or more [[wumpus]] tables, got none"
    return describe(err, key, syntax=TOML)


def _schema_error(e: ValidationError, where: _Where, table: Key = ()) -> FormatError:
    """The first (in file order) of a pydantic report, as one FormatError line."""
    return schema_error(e, where, _describe, _clean_loc, table)


# -- reading ----------------------------------------------------------------------------------


def _decode(data: bytes, source: str) -> str:
    return decode_utf8(data, source, "a scenario is a UTF-8 TOML file")


def _parse(text: str, source: str | None) -> dict[str, Any]:
    src = source or "scenario"
    if not text.strip():
        raise FormatError(
            f"{src}: the file is empty (a scenario needs [grid], [robot] and [[wumpus]])"
        )
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        msg = str(e)
        m = re.search(r"\(at line (\d+), column (\d+)\)$", msg)
        if m:
            msg = msg[: m.start()].rstrip() + f" (column {m.group(2)})"
            raise FormatError(one_line(f"{src}:{m.group(1)}: invalid TOML: {msg}")) from None
        raise FormatError(one_line(f"{src}: invalid TOML: {msg}")) from None
    except RecursionError:
        raise FormatError(f"{src}: invalid TOML: arrays or tables nested too deeply") from None


# -- from the document to the model -----------------------------------------------------------


def _with_map(doc: _ScenarioDoc, where: _Where) -> _ScenarioDoc:
    """The document with ``[grid]``'s width, height and obstacles, from its map if it has one.

    The map's path is relative to the scenario file (to the working directory for a text
    without a file name). ``width``/``height`` written beside a map must agree with it.
    """
    g = doc.grid
    if g.map is None:
        if g.cell is not None:
            raise where.error(
                FormatError, ("grid", "cell"), "cell merges a map's pixels: it needs grid.map"
            )
        for name in ("width", "height"):
            if getattr(g, name) is None:
                raise where.error(
                    FormatError, ("grid", name), f"missing key {name!r} (or give a map file)"
                )
        return doc
    if "obstacles" in g.model_fields_set:
        raise where.error(
            FormatError,
            ("grid", "obstacles"),
            "obstacles come from the map: leave grid.obstacles out when grid.map is given",
        )
    base = Path(where.source).parent if where.source else Path.cwd()
    path = base / g.map
    if not path.is_file():
        what = (
            "is a directory, not a map file"
            if path.is_dir()
            else "is not a regular file"
            if path.exists()
            else "not found"
        )
        raise where.error(FormatError, ("grid", "map"), f"map file {str(path)!r} {what}")
    m = load_map(path, cell=1 if g.cell is None else g.cell)
    for name, found in (("width", m.width), ("height", m.height)):
        given = getattr(g, name)
        if given is not None and given != found:
            raise where.error(
                FormatError,
                ("grid", name),
                f"{name} {given} disagrees with the map {g.map!r}, whose {name} is {found} "
                "cells (leave it out, or make it agree)",
            )
    grid = g.model_copy(update=dict(width=m.width, height=m.height, obstacles=list(m.obstacles)))
    return doc.model_copy(update=dict(grid=grid))


def _size(doc: _ScenarioDoc) -> tuple[int, int]:
    """(width, height), which :func:`_with_map` has made known."""
    w, h = doc.grid.width, doc.grid.height
    if w is None or h is None:  # pragma: no cover - _with_map raised already
        raise FormatError("grid: missing width or height")
    return w, h


def _rect_size(r: _RectDoc) -> int:
    x0, y0, x1, y1 = r.rect
    w, h = x1 - x0 + 1, y1 - y0 + 1
    return w * h - (max(w - 2, 0) * max(h - 2, 0) if r.border else 0)


def _declared(cells: CellsDoc) -> tuple[int, int]:
    """(declared, at least) cells: a list's length, a rect's area (minus what it excludes)."""
    if isinstance(cells, _RectDoc):
        n = _rect_size(cells)
        return n, max(n - len(cells.exclude), 0)
    return len(cells), len(cells)


def _enumerate(cells: CellsDoc) -> tuple[Cell, ...]:
    if not isinstance(cells, _RectDoc):
        return tuple(cells)
    x0, y0, x1, y1 = cells.rect
    excl = set(cells.exclude)
    return tuple(
        (x, y)
        for x in range(x0, x1 + 1)
        for y in range(y0, y1 + 1)
        if (not cells.border or x in (x0, x1) or y in (y0, y1)) and (x, y) not in excl
    )


def _cell_fields(doc: _ScenarioDoc) -> list[tuple[Key, CellsDoc]]:
    out: list[tuple[Key, CellsDoc]] = [(("grid", "obstacles"), doc.grid.obstacles)]
    out += [(("regions", name), cells) for name, cells in doc.regions.items()]
    for i, w in enumerate(doc.wumpus):
        out.append((("wumpus", i, "region"), w.region))
        if not isinstance(w.start, str):
            out.append((("wumpus", i, "start"), w.start))
    if not isinstance(doc.sensors.cells, str):
        out.append((("sensors", "cells"), doc.sensors.cells))
    return out


def _check_declared(doc: _ScenarioDoc, where: _Where) -> None:
    """Stage 3: every size from the declared numbers, before any cell is enumerated."""
    width, height = _size(doc)
    fields = _cell_fields(doc)
    p = size_problem(width=width, height=height, num_obstacles=0, region_sizes=[])
    if p is not None:
        raise where.error(BudgetError, ("grid",), p.message)
    for key, cells in fields:
        if isinstance(cells, _RectDoc):
            x0, y0, x1, y1 = cells.rect
            if x0 < 0 or y0 < 0 or x1 >= width or y1 >= height:
                raise where.error(
                    ModelError,
                    (*key, "rect"),
                    f"rect {TOML.show(list(cells.rect))} reaches outside the {width}x{height} grid "
                    f"(x in 0..{width - 1}, y in 0..{height - 1})",
                )
            for c in cells.exclude:
                if not (x0 <= c[0] <= x1 and y0 <= c[1] <= y1):
                    raise where.error(
                        ModelError, (*key, "exclude"), f"cell {c} is not in the rect to exclude it"
                    )
    declared = [(_declared(c)[0], k) for k, c in fields]
    total = sum(n for n, _ in declared)
    if total > MAX_LISTED_CELLS:
        n, key = max(declared, key=lambda d: d[0])
        raise where.error(
            BudgetError,
            key,
            f"the file's cell lists and rects declare {total:,} cells in all ({n:,} here), "
            f"over the limit of {MAX_LISTED_CELLS:,} cells",
        )
    p = size_problem(
        width=width,
        height=height,
        num_obstacles=_declared(doc.grid.obstacles)[0],
        region_sizes=[_declared(w.region)[1] for w in doc.wumpus],
        can_stay=any(w.can_stay for w in doc.wumpus),
        turns=turns_of([w.moves for w in doc.wumpus]),
    )
    if p is not None:
        raise where.error(BudgetError, _doc_key(p.field), p.message)


def _doc_key(field: tuple[str | int, ...]) -> Key:
    """A :class:`Problem` field (Gridworld terms) as the scenario file's key."""
    head = field[0] if field else None
    names: dict[str | int | None, Key] = {
        None: ("grid",),
        "width": ("grid", "width"),
        "height": ("grid", "height"),
        "obstacles": ("grid", "obstacles"),
        "robot_start": ("robot", "start"),
        "slip": ("robot", "slip"),
        "sensor_cells": ("sensors", "cells"),
        "sensing_radius": ("sensors", "radius"),
        "wumpus_can_stay": ("wumpus", 0, "can_stay"),
    }
    if head == "wumpuses":
        return ("wumpus", *field[1:])
    if head == "regions":
        return field
    return names.get(head, ("grid",))


def _check_lists(doc: _ScenarioDoc, where: _Where) -> None:
    """An explicit cell list names each cell once (a repeat is a slip, never meant)."""
    for key, cells in _cell_fields(doc):
        listed = cells.exclude if isinstance(cells, _RectDoc) else cells
        seen: set[Cell] = set()
        for c in listed:
            if c in seen:
                sub = (*key, "exclude") if isinstance(cells, _RectDoc) else key
                raise where.error(FormatError, sub, f"cell {c} is listed twice")
            seen.add(c)


def _task_problem(task: str, regions: Mapping[str, object]) -> str | None:
    """What is wrong with a task over these regions (parse error, unknown proposition, no DBA)."""
    try:
        aps = formula_aps(task)
    except SpecError as e:
        # formula_aps() reports a syntax error in one line, with the column.
        return f"cannot parse the task: {str(e).removeprefix('formula_aps(): ')}"
    props = set(regions) | {"crash"}
    for ap in aps:
        if ap not in props:
            return f"unknown region {ap!r} in the task (known: {', '.join(sorted(props))})"
    # The product needs a deterministic Büchi automaton: a task without one (FG r1) is
    # reported here, at its key, not when the game is built.
    return dba_problem(task)


def _build(doc: _ScenarioDoc, where: _Where) -> Gridworld:
    """Stage 4: the cells, enumerated, and the model checked by its one owner."""
    stays = {w.can_stay for w in doc.wumpus}
    if len(stays) > 1:
        i = next(i for i, w in enumerate(doc.wumpus) if w.can_stay != doc.wumpus[0].can_stay)
        raise where.error(
            ModelError,
            ("wumpus", i, "can_stay"),
            "every Wumpus must have the same can_stay (the model has one setting for all)",
        )
    wumpuses = tuple(
        Wumpus(
            _enumerate(w.region),
            None if isinstance(w.start, str) else _enumerate(w.start),
            w.moves,
        )
        for w in doc.wumpus
    )
    fields: dict[str, Any] = dict(
        width=_size(doc)[0],
        height=_size(doc)[1],
        robot_start=doc.robot.start,
        wumpuses=wumpuses,
        regions={name: _enumerate(c) for name, c in doc.regions.items()},
        obstacles=_enumerate(doc.grid.obstacles),
        sensor_cells=None if isinstance(doc.sensors.cells, str) else _enumerate(doc.sensors.cells),
        sensing_radius=doc.sensors.radius,
        wumpus_can_stay=stays.pop(),
        slip=float(doc.robot.slip),
    )
    problem: Problem | None = find_problem(**fields)
    if problem is not None:
        key = _doc_key(problem.field)
        if key == ("grid", "obstacles") and doc.grid.map is not None:
            key = ("grid", "map")
        raise where.error(BudgetError if problem.is_budget else ModelError, key, problem.message)
    return Gridworld(**fields)


def _world_fields(w: Gridworld) -> dict[str, Any]:
    """The fields of a gridworld, by name (what :func:`find_problem` takes)."""
    return {f: getattr(w, f) for f in Gridworld.__dataclass_fields__}


def _toml_rows(rows: TruthRows) -> str:
    return "[" + ", ".join("[" + ", ".join(repr(p) for p in r) + "]" for r in rows) + "]"


def _noise(doc: _ScenarioDoc, world: Gridworld, where: _Where) -> SensorNoise:
    """The sensors' error model, checked against the world's sensors.

    Override names must be sensors of the world, and each sensor's rates sum below 1 (at 1
    an answer says nothing, above it inverts).
    """
    sd = doc.sensors
    names = [f"smell_{x}_{y}" for x, y in world.sensor_list]
    known = set(names)
    overrides = []
    for name, o in sd.overrides.items():
        key: Key = ("sensors", "overrides", name)
        if name not in known:
            raise where.error(
                ModelError, key, f"unknown sensor {name!r}" + suggest(name, names[:50])
            )
        rows = _rows(o.likelihood, (*key, "likelihood"), where)
        if rows is not None and (o.false_positive is not None or o.false_negative is not None):
            raise where.error(
                ModelError, key, "give either false_positive/false_negative or likelihood"
            )
        overrides.append(
            (
                name,
                None if o.false_positive is None else float(o.false_positive),
                None if o.false_negative is None else float(o.false_negative),
                o.delay,
                rows,
            )
        )
        if rows is not None:
            continue
        fp = sd.false_positive if o.false_positive is None else o.false_positive
        fn = sd.false_negative if o.false_negative is None else o.false_negative
        if fp + fn >= 1:
            raise where.error(
                ModelError,
                key,
                f"false_positive + false_negative = {fp + fn} must be below 1 "
                "(at 1 the answer says nothing, above it inverts the truth)",
            )
    if sd.false_positive + sd.false_negative >= 1:
        raise where.error(
            ModelError,
            ("sensors", "false_positive"),
            f"false_positive + false_negative = {sd.false_positive + sd.false_negative} must "
            "be below 1 (at 1 the answer says nothing, above it inverts the truth)",
        )
    rows = _rows(sd.likelihood, ("sensors", "likelihood"), where)
    if rows is not None and (sd.false_positive or sd.false_negative):
        raise where.error(
            ModelError,
            ("sensors", "likelihood"),
            "give either false_positive/false_negative or likelihood",
        )
    return SensorNoise(
        float(sd.false_positive), float(sd.false_negative), sd.delay, tuple(overrides), rows
    )


def _rows(value: list[list[float | int]] | None, key: Key, where: _Where) -> TruthRows | None:
    """A truth-keyed likelihood table of the scenario, checked (one-line error at ``key``)."""
    if value is None:
        return None
    try:
        rows = truth_rows(value)
    except InvalidArgumentError as e:
        raise where.error(ModelError, key, str(e).removeprefix("likelihood: ")) from None
    return (tuple(rows[0].tolist()), tuple(rows[1].tolist()))


def _toml_str(s: str) -> str:
    out = []
    for ch in s:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ord(ch) < 32 or ord(ch) == 127:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_cells(cells: Sequence[Cell]) -> str:
    return "[" + ", ".join(f"[{x}, {y}]" for x, y in cells) + "]"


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
    risk: float = DEFAULT_RISK
    reading_budget: int = DEFAULT_READING_BUDGET
    noise: SensorNoise = SensorNoise()

    def __post_init__(self) -> None:
        where = _Where(self.source)
        try:
            _RunDoc.model_validate(
                dict(
                    steps=self.steps,
                    seed=self.seed,
                    mode=self.mode,
                    env=self.env,
                    risk=self.risk,
                    reading_budget=self.reading_budget,
                )
            )
        except ValidationError as e:
            raise _schema_error(e, where, ("run",)) from None
        problem = _task_problem(self.task, self.world.regions)
        if problem is not None:
            raise where.error(SpecError, ("task", "ltl"), problem)

    @classmethod
    def load(cls, path: str | Path) -> Scenario:
        """Read and validate a scenario file; every error is one line naming file, key, line.

        Raises:
            FormatError: Not UTF-8, not TOML, or not the schema (unknown key, wrong type,
                out of range).
            ModelError: Cells outside the grid, on obstacles, an empty region...
            BudgetError: The file or the world it declares is too large (checked before
                anything is enumerated).
            SpecError: The task does not parse, names an unknown region or has no
                deterministic Büchi automaton.
        """
        p = Path(path)
        data = read_bounded(p, MAX_FILE_BYTES)
        return cls.from_text(_decode(data, str(p)), source=str(p))

    @classmethod
    def from_text(cls, text: str, *, source: str | None = None) -> Scenario:
        """Build a scenario from TOML text (``source`` names it in errors)."""
        return cls._from_doc(_parse(text, source), _Where(source, text))

    @classmethod
    def from_dict(cls, doc: dict[str, Any], *, source: str | None = None) -> Scenario:
        """Build a scenario from a parsed TOML document (errors name keys, not lines)."""
        return cls._from_doc(doc, _Where(source))

    @classmethod
    def _from_doc(cls, raw: Any, where: _Where) -> Scenario:
        try:
            doc = _ScenarioDoc.model_validate(raw)
        except ValidationError as e:
            raise _schema_error(e, where) from None
        doc = _with_map(doc, where)
        _check_declared(doc, where)
        _check_lists(doc, where)
        world = _build(doc, where)
        noise = _noise(doc, world, where)
        problem = _task_problem(doc.task.ltl, world.regions)
        if problem is not None:
            raise where.error(SpecError, ("task", "ltl"), problem)
        stem = Path(where.source).stem if where.source else "scenario"
        return cls(
            name=doc.name if doc.name is not None else stem,
            world=world,
            task=doc.task.ltl,
            steps=doc.run.steps,
            seed=doc.run.seed,
            mode=doc.run.mode,
            env=doc.run.env,
            risk=float(doc.run.risk),
            reading_budget=doc.run.reading_budget,
            noise=noise,
            source=where.source,
        )

    def to_toml(self) -> str:
        """The scenario as a TOML file that loads back to an equal scenario (cells listed)."""
        w = self.world
        out = [f"name = {_toml_str(self.name)}", "", "[grid]"]
        out += [f"width = {w.width}", f"height = {w.height}"]
        out += [f"obstacles = {_toml_cells(w.obstacles)}", "", "[robot]"]
        out.append(f"start = [{w.robot_start[0]}, {w.robot_start[1]}]")
        if w.slip:
            out.append(f"slip = {w.slip!r}")
        out += ["", "[regions]"]
        out += [f"{name} = {_toml_cells(cells)}" for name, cells in w.regions.items()]
        for wu in w.wumpuses:
            start = '"unknown"' if wu.start is None else _toml_cells(wu.start)
            out += ["", "[[wumpus]]", f"region = {_toml_cells(wu.region)}", f"start = {start}"]
            out.append(f"can_stay = {'true' if w.wumpus_can_stay else 'false'}")
            if wu.moves != ADVERSARIAL:
                out.append(f"moves = {_toml_str(wu.moves)}")
        cells = '"all"' if w.sensor_cells is None else _toml_cells(w.sensor_cells)
        out += ["", "[sensors]", f"cells = {cells}"]
        if w.sensing_radius is not None:
            out.append(f"radius = {w.sensing_radius}")
        n = self.noise
        if n != SensorNoise():
            if n.likelihood is None:
                out += [
                    f"false_positive = {n.false_positive!r}",
                    f"false_negative = {n.false_negative!r}",
                ]
            else:
                out.append(f"likelihood = {_toml_rows(n.likelihood)}")
            out.append(f"delay = {n.delay}")
        if n.overrides:
            out += ["", "[sensors.overrides]"]
            for name, fp, fn, d, rows in n.overrides:
                parts = [
                    f"{k} = {v!r}"
                    for k, v in (("false_positive", fp), ("false_negative", fn), ("delay", d))
                    if v is not None
                ]
                if rows is not None:
                    parts.append(f"likelihood = {_toml_rows(rows)}")
                out.append(f"{_toml_str(name)} = {{ {', '.join(parts)} }}")
        out += ["", "[task]", f"ltl = {_toml_str(self.task)}", "", "[run]"]
        out += [f"steps = {self.steps}", f"seed = {self.seed}"]
        out += [f"mode = {_toml_str(self.mode)}", f"env = {_toml_str(self.env)}"]
        if (self.risk, self.reading_budget) != (DEFAULT_RISK, DEFAULT_READING_BUDGET):
            out += [f"risk = {self.risk!r}", f"reading_budget = {self.reading_budget}"]
        out.append("")
        return "\n".join(out)

    @classmethod
    def default(cls, size: int = 7, *, region: str = "ring", wumpuses: int = 1) -> Scenario:
        """The default scenario (the paper's 7×7 reconstruction), scaled to ``size``.

        For ``size`` N the Wumpus roams the square from ``a`` to ``N-1-a`` with
        ``a = max(1, N // 4)``: its border (``region="ring"``, the default layout), the whole
        square (``"square"``, about N/2 × N/2) or every cell but the goals (``"full"``). r2 is
        the middle of the square, r1 and r3 the north-west and south-east corners. With
        ``wumpuses`` k > 1 the region is cut into k contiguous parts (arcs of the ring, bands
        of rows otherwise), one per Wumpus. Sizes are checked before any cell list is built.
        """
        options = [f"size {size!r}"] + [f"region {region!r}"] * (region != "ring")
        options += [f"{wumpuses!r} Wumpuses"] * (wumpuses != 1)
        where = f"default scenario ({', '.join(options)})"
        if not is_int(size) or not is_int(wumpuses):
            raise ModelError(f"{where}: size and wumpuses must be integers")
        if region not in ("ring", "square", "full"):
            raise ModelError(f"{where}: unknown region {region!r} (ring, square, full)")
        if wumpuses < 1:
            raise ModelError(f"{where}: {wumpuses} Wumpuses (at least 1)")
        text = resources.files("sensynth.gridworld").joinpath("scenarios/wumpus7.toml").read_text()
        sc = cls.from_text(text, source="wumpus7.toml")
        if size == 7 and region == "ring" and wumpuses == 1:
            return sc
        if size < 5:
            raise ModelError(f"{where}: size {size} is too small (at least 5)")
        a = max(1, size // 4)
        b = size - 1 - a
        m = size // 2
        regions: dict[str, tuple[Cell, ...]] = {
            "r1": ((0, size - 1), (1, size - 1)),
            "r2": ((m, m), (m, m + 1)) if m + 1 < b else ((m, m),),
            "r3": ((size - 1, 0), (size - 2, 0)),
        }
        goals = {c for cs in regions.values() for c in cs}
        # The region's size from the layout's arithmetic, so that the budgets are checked
        # before its cells are listed (a ring of 4(b - a) cells, a square, all but the goals).
        num_cells = {"ring": 4 * (b - a), "square": (b - a + 1) ** 2}.get(
            region, size * size - len(goals)
        )
        if wumpuses > num_cells:
            raise ModelError(f"{where}: {wumpuses} Wumpuses for {num_cells} cells")
        cut = [num_cells * i // wumpuses for i in range(wumpuses + 1)]
        p = size_problem(
            width=size,
            height=size,
            num_obstacles=0,
            region_sizes=[cut[i + 1] - cut[i] for i in range(wumpuses)],
        )
        if p is not None:
            raise p.error(where)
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
            cells = [(x, y) for y in range(size) for x in range(size) if (x, y) not in goals]
        parts = tuple(Wumpus(tuple(cells[cut[i] : cut[i + 1]])) for i in range(wumpuses))
        world = replace(sc.world, width=size, height=size, regions=regions, wumpuses=parts)
        suffix = ("" if region == "ring" else f"-{region}") + (
            f"-{wumpuses}w" if wumpuses > 1 else ""
        )
        return replace(sc, name=f"wumpus{size}{suffix}", world=world, source=None)

    def with_options(self, **kw: Any) -> Scenario:
        """A copy with some run options changed (None values are ignored).

        Raises:
            InvalidArgumentError: An option that is not a run option (``steps``, ``seed``,
                ``mode``, ``env``).
        """
        unknown = sorted(set(kw) - _RUN_OPTIONS)
        if unknown:
            raise InvalidArgumentError(
                f"with_options(): unknown option {unknown[0]!r} "
                f"(run options: {', '.join(sorted(_RUN_OPTIONS))})"
            )
        return replace(self, **{k: v for k, v in kw.items() if v is not None})

    def with_wumpus_moves(self, moves: str | None) -> Scenario:
        """A copy in which every Wumpus moves so (``"adversarial"`` or ``"random"``).

        None keeps the scenario's own ``[[wumpus]] moves``.

        Raises:
            InvalidArgumentError: ``moves`` is neither (with a did-you-mean).
            ModelError: A random Wumpus would have a region cell without a move.
        """
        if moves is None:
            return self
        if moves not in WUMPUS_MOVES:
            raise InvalidArgumentError(
                f"with_wumpus_moves(): unknown moves {moves!r}" + suggest(str(moves), WUMPUS_MOVES)
            )
        w = self.world
        world = replace(w, wumpuses=tuple(replace(x, moves=moves) for x in w.wumpuses))
        return replace(self, world=world)

    def with_slip(self, slip: float | None) -> Scenario:
        """A copy whose robot slips with probability ``slip`` (``[robot] slip``).

        None keeps the scenario's own ``slip``.

        Raises:
            ModelError: ``slip`` is not a number in [0, 1) (NaN and booleans are not).
            BudgetError: The slip states would take the arena over the state budget.
        """
        if slip is None:
            return self
        problem = find_problem(**{**_world_fields(self.world), "slip": slip})
        if problem is not None:
            raise problem.error(f"with_slip({slip!r})")
        return replace(self, world=replace(self.world, slip=float(slip)))

    @property
    def semantics(self) -> str:
        """The question its solution answers: almost-sure with random states, else sure.

        Random states come from a Wumpus moving at random or from ``slip`` > 0.

        ``"almost-sure"`` or ``"sure"``, as :attr:`sensynth.Solution.semantics` of its game.
        """
        return "almost-sure" if self.world.has_random else "sure"

    def with_noise(
        self,
        *,
        false_positive: float | None = None,
        false_negative: float | None = None,
        delay: int | None = None,
    ) -> Scenario:
        """A copy whose sensors' default error model is changed.

        None keeps a value; the per-sensor overrides are kept; rates replace a default
        likelihood table.

        Raises:
            ModelError: The rates sum to 1 or more, or are outside [0, 1), or the delay is
                outside [0, 64].
        """
        n = self.noise
        fp = n.false_positive if false_positive is None else float(false_positive)
        fn = n.false_negative if false_negative is None else float(false_negative)
        d = n.delay if delay is None else int(delay)
        for what, r in (("false_positive", fp), ("false_negative", fn)):
            if not 0 <= r < 1:
                raise ModelError(f"{self.name}: sensors.{what} {r} is not in [0, 1)")
        if fp + fn >= 1:
            raise ModelError(
                f"{self.name}: false_positive + false_negative = {fp + fn} must be below 1 "
                "(at 1 the answer says nothing, above it inverts the truth)"
            )
        if not 0 <= d <= MAX_DELAY:
            raise ModelError(f"{self.name}: sensors.delay {d} is not in [0, {MAX_DELAY}]")
        rates = false_positive is not None or false_negative is not None
        likelihood = None if rates else n.likelihood
        return replace(
            self,
            noise=replace(n, false_positive=fp, false_negative=fn, delay=d, likelihood=likelihood),
        )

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
        game = product(arena, self.task, max_states=max_states, max_memory=max_memory)
        return self.noise.apply(game)

    def solve(self) -> tuple[Game, Solution]:
        """Build and solve the product game."""
        g = self.game()
        return g, solve(g)


__all__ = [
    "DEFAULT_TASK",
    "ENVS",
    "MAX_FILE_BYTES",
    "MAX_LISTED_CELLS",
    "MAX_STEPS",
    "MODES",
    "RESERVED_NAMES",
    "Scenario",
    "SensorNoise",
    "WUMPUS_MOVES",
    "find_line",
    "key_path",
]
