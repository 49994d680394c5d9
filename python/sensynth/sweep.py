"""Experiment sweeps: the product of axes over a base scenario, run locally or on Ray.

A sweep file (TOML) names a base model, a job and the axes::

    scenario = "wumpus7.toml"       # relative to the sweep file; or
    # default = { size = 7, region = "ring", wumpuses = 1 }
    job = "run"                     # run | verify | sensors
    [axes]
    seed = [0, 1, 2, 3]
    mode = ["paper", "rank", "greedy"]
    "sensors.radius" = [1, 2]
    wumpus_moves = ["adversarial", "random"]

The sweep's points are the product of the axes, in file order (the last axis varies fastest).
An axis key is a job option (:data:`JOB_OPTIONS`), a key of the ``default`` table (``size``,
``region``, ``wumpuses``; only with a default base), ``wumpus_moves`` (how every Wumpus moves,
``"adversarial"`` or ``"random"``: ``wumpus.moves``), ``slip`` (the robot's slip probability:
``robot.slip``) or a dotted key of the scenario schema (``sensors.radius``, ``grid.width``;
``wumpus.can_stay`` sets it in every ``[[wumpus]]``). Every row that ran has a ``semantics``
column: ``"sure"``, or ``"almost-sure"`` where a Wumpus moves at random or the robot slips
(Win₁ is then the almost-sure region), and a ``slip`` column.

The schema of the sweep file is declared with pydantic and reported like the scenario
reader's (:mod:`sensynth.schema`): one line, ``file:line: key.path: what is wrong``. Values are
checked by building each point's scenario: a bad value fails its points, recorded with their
one-line error, and never stops the sweep.

Points that share the game-defining axes (every axis but the run and job options) share one
game: a worker process builds and solves it once (:func:`run_chunk` keeps a cache) and runs
the points of a chunk against it. A point is seeded from its own axis values: the ``seed``
axis if there is one, else :func:`point_seed`. The rows are therefore the same whatever the
backend and the number of workers, apart from :data:`TIMING_COLUMNS`.

Built here: the points and the rows (:func:`run_chunk`, :func:`run_sweep`); the backends
(``local``: a process pool, ``ray``: tasks on a Ray cluster) and the table's files. The CLI
(``sensynth sweep``) only parses options and prints.
"""

from __future__ import annotations

import csv
import hashlib
import io
import itertools
import json
import math
import os
import sys
import time
from collections import OrderedDict
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, StrictInt, StrictStr, ValidationError
from pydantic_core import ErrorDetails

from .errors import BudgetError, FormatError, InvalidArgumentError, SensynthError
from .schema import (
    TOML,
    Key,
    Where,
    decode_utf8,
    describe,
    one_line,
    read_bounded,
    schema_error,
    suggest,
)
from .threads import set_threads

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

Job = Literal["run", "verify", "sensors"]
JOBS = ("run", "verify", "sensors")
#: Axis keys that are options of the job (not of the game): points differing only in these
#: share a game. For ``run`` they are the scenario's run settings (``run.seed`` is ``seed``).
JOB_OPTIONS: dict[str, tuple[str, ...]] = {
    "run": ("seed", "mode", "env", "steps"),
    "verify": ("mode", "max_configurations"),
    "sensors": ("seed", "mode", "max_configurations", "steps", "seeds"),
}
#: Keys of the ``default`` table (also usable as axes with a default base).
DEFAULT_KEYS = ("size", "region", "wumpuses")
#: Axes that name a scenario key by another name: ``wumpus_moves`` sets every Wumpus's moves,
#: ``slip`` the robot's slip probability (``robot.slip``).
SCENARIO_ALIASES: dict[str, tuple[str, ...]] = {
    "wumpus_moves": ("wumpus", "moves"),
    "slip": ("robot", "slip"),
}
#: Columns that measure time: they differ between runs of the same sweep.
TIMING_COLUMNS = ("build_s", "solve_s", "mean_decision_us", "p99_decision_us", "point_s")
#: Columns every row starts with (then the axes, then the job's figures).
HEAD_COLUMNS = ("point", "status", "error", "version")
#: Most points of one sweep.
MAX_POINTS = 10**6
#: Most sweep file bytes read.
MAX_FILE_BYTES = 2**20
#: Games kept per worker process.
CACHE_GAMES = 4


# -- the sweep file ---------------------------------------------------------------------------

_FORBID = ConfigDict(extra="forbid")


class _DefaultDoc(BaseModel):
    model_config = _FORBID
    size: Annotated[StrictInt, Field(ge=5, le=256)] = 7
    region: Literal["ring", "square", "full"] = "ring"
    wumpuses: Annotated[StrictInt, Field(ge=1)] = 1


class _SweepDoc(BaseModel):
    model_config = _FORBID
    scenario: Annotated[StrictStr, Field(min_length=1)] | None = None
    default: _DefaultDoc | None = None
    job: Job = "run"
    axes: dict[StrictStr, Annotated[list[Any], Field(min_length=1)]] = Field(default_factory=dict)


@dataclass(frozen=True)
class _Where(Where):
    anonymous = "sweep"

    def line(self, key: Key) -> int | None:
        from .gridworld.scenario import find_line

        return find_line(self.text, key) if self.text is not None else None


def _describe(err: ErrorDetails, key: Key, _extra: Any) -> str:
    parent = key[:-1]
    known: list[str] = []
    if parent == ():
        known = list(_SweepDoc.model_fields)
    elif parent == ("default",):
        known = list(_DefaultDoc.model_fields)
    where = " in the default table" if parent == ("default",) else ""
    if err["type"] == "list_type" and len(key) == 2 and key[0] == "axes":
        return f"an axis is an array of values, got {TOML.got(err.get('input'))}"
    return describe(err, key, syntax=TOML, known=known, where=where)


def _clean_loc(loc: Sequence[str | int]) -> tuple[Key, None]:
    return tuple(loc), None


@dataclass(frozen=True)
class Axis:
    """One axis: its key as written, its values, and what it sets."""

    key: str
    values: tuple[Any, ...]
    #: ``"job"`` (a job or run option), ``"default"`` (a default-table key) or ``"scenario"``.
    kind: str
    #: The option's name (``run.seed`` is ``seed``) or the scenario key's parts.
    target: tuple[str, ...]


@dataclass(frozen=True)
class Sweep:
    """A validated sweep file: the base model, the job and the axes (in file order)."""

    source: str
    job: str
    axes: tuple[Axis, ...]
    #: The base scenario's path (None: the default scenario with :attr:`default`).
    scenario: str | None = None
    default: Mapping[str, Any] = field(default_factory=dict)

    @property
    def num_points(self) -> int:
        """The number of points (the product of the axes' lengths)."""
        return math.prod(len(a.values) for a in self.axes)

    def points(self) -> Iterator[dict[str, Any]]:
        """The points in order: axis key → value (the last axis varies fastest)."""
        keys = [a.key for a in self.axes]
        for values in itertools.product(*(a.values for a in self.axes)):
            yield dict(zip(keys, values))

    def game_key(self, point: Mapping[str, Any]) -> str:
        """The game-defining part of a point, as text (points with one key share a game)."""
        return json.dumps(
            [[a.key, point[a.key]] for a in self.axes if a.kind != "job"], sort_keys=True
        )


def _scenario_key(parts: list[str]) -> str | None:
    """What is wrong with a dotted scenario key, or None."""
    from .gridworld.scenario import _TABLES, _ScenarioDoc

    top = list(_ScenarioDoc.model_fields)
    if parts[0] not in top:
        return f"{parts[0]!r} is not a key of the scenario" + suggest(parts[0], top)
    if len(parts) == 1:
        return None
    if parts[0] == "regions":
        return None if len(parts) == 2 else "a region is set whole (regions.NAME)"
    model = _TABLES.get((parts[0],))
    if model is None:
        return f"{parts[0]!r} is not a table of the scenario"
    known = list(model.model_fields)
    if parts[1] not in known:
        return f"{parts[1]!r} is not a key of [{parts[0]}]" + suggest(parts[1], known)
    if len(parts) > 2:
        return f"{parts[1]!r} is set whole ({parts[0]}.{parts[1]})"
    return None


def _axis(key: str, values: list[Any], doc: _SweepDoc, where: _Where) -> Axis:
    options = JOB_OPTIONS[doc.job]
    parts = key.split(".")
    if parts[0] == "run" and len(parts) == 2 and doc.job == "run" and parts[1] in options:
        return Axis(key, tuple(values), "job", (parts[1],))
    if key in options:
        return Axis(key, tuple(values), "job", (key,))
    if key in SCENARIO_ALIASES:
        return Axis(key, tuple(values), "scenario", SCENARIO_ALIASES[key])
    if key in DEFAULT_KEYS:
        if doc.scenario is not None:
            raise where.error(
                FormatError,
                ("axes", key),
                f"{key!r} is a key of the default scenario; this sweep's base is "
                f"the scenario file {doc.scenario!r}",
            )
        return Axis(key, tuple(values), "default", (key,))
    if len(parts) == 1:
        from .gridworld.scenario import _ScenarioDoc

        known = [*options, *SCENARIO_ALIASES, *(DEFAULT_KEYS if doc.scenario is None else ())]
        if key not in _ScenarioDoc.model_fields:
            raise where.error(
                FormatError,
                ("axes", key),
                f"unknown axis {key!r} for job {doc.job!r}"
                + suggest(key, known)
                + " (or a dotted scenario key such as sensors.radius)",
            )
    problem = _scenario_key(parts)
    if problem is not None:
        raise where.error(FormatError, ("axes", key), f"bad scenario key: {problem}")
    return Axis(key, tuple(values), "scenario", tuple(parts))


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep file; every error is one line naming the file and key.

    The base scenario file is loaded once here, so that an error in it is the sweep's error.

    Raises:
        FormatError: Not UTF-8, not TOML, not the schema, an unknown axis.
        BudgetError: Too many points.
    """
    from .gridworld import Scenario

    p = Path(path)
    data = read_bounded(p, MAX_FILE_BYTES)
    text = decode_utf8(data, str(p), "a sweep is a UTF-8 TOML file")
    where = _Where(str(p), text)
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise FormatError(one_line(f"{p}: not TOML: {e}")) from None
    try:
        doc = _SweepDoc.model_validate(raw)
    except ValidationError as e:
        raise schema_error(e, where, _describe, _clean_loc) from None
    if doc.scenario is not None and doc.default is not None:
        raise where.error(FormatError, ("default",), "give either scenario or default, not both")
    axes = tuple(_axis(k, v, doc, where) for k, v in doc.axes.items())
    targets = [(a.kind == "scenario", a.target) for a in axes]
    for a in axes:
        if targets.count((a.kind == "scenario", a.target)) > 1:
            name = ".".join(a.target) if a.kind == "scenario" else a.target[0]
            raise where.error(FormatError, ("axes", a.key), f"{name!r} has two axes")
    n = math.prod(len(a.values) for a in axes)
    if n > MAX_POINTS:
        raise where.error(BudgetError, ("axes",), f"{n:,} points, over {MAX_POINTS:,}")
    scenario = None
    if doc.scenario is not None:
        base = p.parent / doc.scenario
        Scenario.load(base)  # the base's own errors are the sweep's
        scenario = str(base.resolve())  # workers may run elsewhere (another cwd)
    default = (doc.default or _DefaultDoc()).model_dump() if scenario is None else {}
    return Sweep(str(p), doc.job, axes, scenario, default)


# -- one point --------------------------------------------------------------------------------


def point_seed(point: Mapping[str, Any]) -> int:
    """A point's seed from its axis values alone (when the sweep has no ``seed`` axis)."""
    text = json.dumps(sorted(point.items()), sort_keys=True, default=str)
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:8], "big") >> 1


def flatten(doc: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested tables as dotted keys: ``{"simulation": {"full": {...}}}`` → ``simulation.full.*``."""
    out: dict[str, Any] = {}
    for k, v in doc.items():
        name = f"{prefix}{k}"
        if isinstance(v, Mapping) and v:
            out.update(flatten(v, name + "."))
        else:
            out[name] = v
    return out


@dataclass
class _Game:
    scenario: Any
    game: Any
    solution: Any
    build_s: float
    solve_s: float

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        # A solved game travels as its scenario's TOML and its pickled solution (which carries
        # the game): built and solved once, shipped to every worker that needs it.
        return (_restore_game, (self.scenario.to_toml(), self.solution, self.build_s, self.solve_s))


def _restore_game(toml_text: str, solution: Any, build_s: float, solve_s: float) -> _Game:
    from .gridworld import Scenario

    sc = Scenario.from_text(toml_text, source="<shipped scenario>")
    object.__setattr__(sc, "_arena", solution.game.arena)  # the cache the scenario keeps
    return _Game(sc, solution.game, solution, build_s, solve_s)


_CACHE: OrderedDict[str, _Game | SensynthError] = OrderedDict()


def _set(doc: dict[str, Any], parts: tuple[str, ...], value: Any) -> None:
    if parts[0] == "wumpus" and len(parts) == 2:
        for w in doc.get("wumpus") or []:
            if isinstance(w, dict):
                w[parts[1]] = value
        return
    table = doc
    for k in parts[:-1]:
        sub = table.get(k)
        if not isinstance(sub, dict):
            sub = table[k] = {}
        table = sub
    table[parts[-1]] = value


def _build_game(spec: Mapping[str, Any], values: Mapping[str, Any]) -> _Game:
    """The scenario of a game-defining point, its game and solution (timed)."""
    from .gridworld import Scenario
    from .solve import solve

    axes = {a.key: a for a in spec["axes"]}
    sets = [(axes[k].target, v) for k, v in values.items() if axes[k].kind == "scenario"]
    if spec["scenario"] is not None:
        sc = Scenario.load(spec["scenario"])
    else:
        kw = dict(spec["default"])
        kw.update({k: v for k, v in values.items() if axes[k].kind == "default"})
        sc = Scenario.default(kw["size"], region=kw["region"], wumpuses=kw["wumpuses"])
    if sets:
        doc = tomllib.loads(sc.to_toml())
        for parts, v in sets:
            _set(doc, parts, v)
        sc = Scenario.from_dict(doc, source=spec["source"])
    t0 = time.perf_counter()
    game = sc.game()
    t1 = time.perf_counter()
    sol = solve(game)
    t2 = time.perf_counter()
    return _Game(sc, game, sol, t1 - t0, t2 - t1)


def _game(spec: Mapping[str, Any], key: str, values: Mapping[str, Any]) -> _Game:
    """The cached game of ``key`` (built at most once per process while it is cached)."""
    cache_key = f"{spec['source']}\0{key}"
    hit = _CACHE.get(cache_key)
    if hit is None:
        try:
            hit = _build_game(spec, values)
        except SensynthError as e:
            hit = e
        _CACHE[cache_key] = hit
        while len(_CACHE) > CACHE_GAMES:
            _CACHE.popitem(last=False)
    _CACHE.move_to_end(cache_key)
    if isinstance(hit, SensynthError):
        raise hit
    return hit


def _int_option(opts: Mapping[str, Any], name: str, default: int, lo: int) -> int:
    v = opts.get(name, default)
    if not isinstance(v, int) or isinstance(v, bool) or v < lo:
        raise InvalidArgumentError(f"{name}: expected an integer, at least {lo}, got {v!r}")
    return v


def _mode(opts: Mapping[str, Any], known: Sequence[str]) -> str:
    m = opts.get("mode", "paper")
    if m not in known:
        raise InvalidArgumentError(
            f"mode: expected one of {', '.join(known)}, got {m!r}"
            + (suggest(m, known) if isinstance(m, str) else "")
        )
    return str(m)


def _losing_initial(g: _Game) -> list[dict[str, Any]]:
    from .gridworld.experiment import ExperimentResult

    return ExperimentResult(g.scenario, g.game, g.solution, None, 0, 0).losing_initial()


def _job(job: str, g: _Game, opts: Mapping[str, Any], seed: int) -> dict[str, Any]:
    """The job's figures for one point: the fields of its ``--json`` output."""
    from .gridworld import experiment

    if job == "run":
        run_opts = {k: opts[k] for k in ("mode", "env", "steps") if k in opts}
        sc = g.scenario.with_options(seed=seed, **run_opts)
        r = experiment.run(sc, game=g.game, solution=g.solution)
        return r.figures() | {"build_s": g.build_s, "solve_s": g.solve_s}
    world = g.scenario.world
    head = {"semantics": g.solution.semantics, "wumpus_moves": world.moves, "slip": world.slip}
    if not g.solution.initial_winning:
        return {"initial_winning": False} | head | {"losing_initial": _losing_initial(g)}
    max_conf = _int_option(opts, "max_configurations", 5_000_000, 1)
    if job == "verify":
        from .verify import verify

        mode = _mode(opts, ("paper", "rank", "greedy", "fixed"))
        v = verify(g.game, g.solution, mode=mode, max_configurations=max_conf)
        return {"initial_winning": True} | head | v.to_dict()
    from .verify import compare_sensor_sets, design_sensors

    mode = _mode(opts, ("paper", "rank", "greedy"))
    steps = _int_option(opts, "steps", 1000, 1)
    seeds = _int_option(opts, "seeds", 5, 1)
    d = design_sensors(g.game, g.solution, mode=mode, max_configurations=max_conf)
    fig: dict[str, Any] = {"initial_winning": True} | head | d.figures()
    if d.full_set_ok:
        fig["simulation"] = compare_sensor_sets(
            g.game, g.solution, d.sensors, mode=mode, steps=steps, seeds=seeds, first_seed=seed
        )
    return fig


def _failed(e: BaseException) -> str:
    return one_line(str(e)) or type(e).__name__


def build_game(
    spec: Mapping[str, Any], key: str, values: Mapping[str, Any]
) -> _Game | SensynthError:
    """Build and solve the game ``key`` (a Ray task): the solved game, or the error."""
    _use_threads(spec)
    try:
        return _game(spec, key, values)
    except SensynthError as e:
        return e


def run_chunk(
    spec: Mapping[str, Any],
    key: str,
    points: Sequence[tuple[int, dict[str, Any]]],
    prebuilt: _Game | SensynthError | None = None,
) -> list[dict[str, Any]]:
    """Rows of some points that share the game ``key`` (a worker's task).

    Args:
        spec: The sweep as plain data (:func:`_spec`): picklable, shipped to workers.
        key: The points' game key (:meth:`Sweep.game_key`).
        points: ``(index, point)`` pairs.
        prebuilt: The game, already built and solved elsewhere (Ray ships it through the
            object store), or the one-line error of building it.
    """
    from . import __version__

    _use_threads(spec)
    if prebuilt is not None:
        cache_key = f"{spec['source']}\0{key}"
        _CACHE[cache_key] = prebuilt
        _CACHE.move_to_end(cache_key)

    job = spec["job"]
    kinds = {a.key: a for a in spec["axes"]}
    rows = []
    for i, point in points:
        t0 = time.perf_counter()
        row: dict[str, Any] = {"point": i, **point, "version": __version__}
        opts = {kinds[k].target[0]: v for k, v in point.items() if kinds[k].kind == "job"}
        seed = opts.pop("seed", None)
        if seed is None:
            seed = point_seed(point)
        try:
            g = _game(spec, key, {k: v for k, v in point.items() if kinds[k].kind != "job"})
            figures = flatten(_job(job, g, opts, seed))
            row |= {"status": "ok", "error": ""}
            row |= {k: v for k, v in figures.items() if k not in point}
        except (SensynthError, ValueError, TypeError) as e:
            row |= {"status": "failed", "error": _failed(e)}
        row["point_s"] = time.perf_counter() - t0
        rows.append(row)
    return rows


def _use_threads(spec: Mapping[str, Any]) -> None:
    """A worker's share of the cores for the core's parallel passes (see run_sweep)."""
    if spec.get("threads") is not None:
        set_threads(spec["threads"])


def _spec(sweep: Sweep) -> dict[str, Any]:
    return {
        "source": sweep.source,
        "job": sweep.job,
        "axes": sweep.axes,
        "scenario": sweep.scenario,
        "default": dict(sweep.default),
    }


# -- the table --------------------------------------------------------------------------------


def _cell(v: Any) -> str:
    """A value as a CSV cell: lists and tables as JSON, None empty, booleans lowercase."""
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, tuple, dict)):
        return json.dumps(v, sort_keys=True)
    if isinstance(v, float):
        return repr(v)
    return str(v)


def point_id(sweep: Sweep, point: Mapping[str, Any]) -> tuple[str, ...]:
    """A point as its axis cells (how ``--resume`` finds it in a table)."""
    return tuple(_cell(point[a.key]) for a in sweep.axes)


def columns(sweep: Sweep, rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """The table's columns: point, the axes, status, error, version, then the figures."""
    head = ["point", *(a.key for a in sweep.axes), "status", "error", "version"]
    seen = dict.fromkeys(head)
    for r in rows:
        seen.update(dict.fromkeys(r))
    return list(seen)


def check_out(path: str) -> str:
    """The table's format from its name (``csv`` or ``parquet``); parquet needs pyarrow."""
    suffix = Path(path).suffix.lower()
    if suffix == ".csv":
        return "csv"
    if suffix == ".parquet":
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            raise InvalidArgumentError(
                f"{path}: a parquet table needs pyarrow (pip install pyarrow), or name it *.csv"
            ) from None
        return "parquet"
    raise InvalidArgumentError(f"{path}: the table is *.csv or *.parquet")


def csv_text(sweep: Sweep, rows: Sequence[Mapping[str, Any]]) -> str:
    """The rows as CSV text (one header line, one line per row)."""
    cols = columns(sweep, rows)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        w.writerow([_cell(r.get(c)) for c in cols])
    return buf.getvalue()


def write_table(path: str, sweep: Sweep, rows: Sequence[Mapping[str, Any]]) -> None:
    """Write the rows to ``path`` (CSV or parquet by its name), atomically."""
    from .output import atomic_write, write_text

    if check_out(path) == "csv":
        write_text(path, csv_text(sweep, rows))
        return
    import pyarrow as pa
    import pyarrow.parquet as pq

    cols = columns(sweep, rows)
    data = {c: [_cell(r.get(c)) if c not in ("point",) else r.get(c) for r in rows] for c in cols}
    table = pa.table(data)
    atomic_write(path, lambda f: pq.write_table(table, f), binary=True)


def read_table(path: str) -> list[dict[str, str]]:
    """The rows of a table written by :func:`write_table` (cells as text)."""
    fmt = check_out(path)
    if not Path(path).exists():
        return []
    if fmt == "csv":
        with open(path, newline="", encoding="utf-8") as f:
            return list(csv.DictReader(f))
    import pyarrow.parquet as pq

    return [{k: _cell(v) for k, v in r.items()} for r in pq.read_table(path).to_pylist()]


def done_rows(sweep: Sweep, path: str) -> dict[tuple[str, ...], dict[str, str]]:
    """The rows of ``path`` with status ok, by point (for ``--resume``)."""
    rows = read_table(path)
    if rows:
        missing = [a.key for a in sweep.axes if a.key not in rows[0]]
        if missing or "status" not in rows[0]:
            name = missing[0] if missing else "status"
            raise FormatError(f"{path}: not this sweep's table (no column {name!r})")
    out = {}
    for r in rows:
        if r.get("status") == "ok":
            out[tuple(r[a.key] for a in sweep.axes)] = r
    return out


# -- running ----------------------------------------------------------------------------------


@dataclass
class Progress:
    """Counts of a running sweep, passed to the progress callback."""

    total: int
    done: int = 0
    failed: int = 0

    @property
    def remaining(self) -> int:
        """Points not yet done."""
        return self.total - self.done


def _chunks(
    sweep: Sweep, todo: Sequence[tuple[int, dict[str, Any]]], workers: int
) -> list[tuple[str, list[tuple[int, dict[str, Any]]]]]:
    """Tasks: points grouped by game, each group cut so every worker gets several tasks."""
    groups: dict[str, list[tuple[int, dict[str, Any]]]] = {}
    for i, p in todo:
        groups.setdefault(sweep.game_key(p), []).append((i, p))
    size = max(1, math.ceil(len(todo) / (4 * max(1, workers))))
    size = min(size, 50)
    return [(k, g[j : j + size]) for k, g in groups.items() for j in range(0, len(g), size)]


def _local(spec: dict[str, Any], tasks: list[Any], workers: int) -> Iterator[list[dict[str, Any]]]:
    with ProcessPoolExecutor(max_workers=workers) as pool:
        pending = {pool.submit(run_chunk, spec, k, pts) for k, pts in tasks}
        try:
            while pending:
                finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                for f in finished:
                    yield f.result()
        finally:
            for f in pending:
                f.cancel()


def _ray(
    spec: dict[str, Any], tasks: list[Any], workers: int, address: str | None
) -> Iterator[list[dict[str, Any]]]:
    try:
        import ray
    except ImportError:
        raise InvalidArgumentError(
            "--backend ray needs Ray: pip install 'sensynth[ray]' (or 'ray>=2.9')"
        ) from None
    started = not ray.is_initialized()
    if started:
        kw: dict[str, Any] = {
            "include_dashboard": False,
            "log_to_driver": False,
            "logging_level": "WARNING",
        }
        if address is None:
            kw["num_cpus"] = workers
        ray.init(address=address, **kw)
    try:
        remote = ray.remote(num_cpus=1)(run_chunk)
        builder = ray.remote(num_cpus=1)(build_game)
        spec_ref: Any = ray.put(spec)
        kinds = {a.key: a.kind for a in spec["axes"]}
        # Each distinct game is built and solved once, by a task whose result (the solved
        # game) stays in the object store and is handed to every chunk of its points.
        games: dict[str, Any] = {}
        for k, pts in tasks:
            if k not in games:
                values = {a: v for a, v in pts[0][1].items() if kinds[a] != "job"}
                games[k] = builder.remote(spec_ref, k, values)
        # One task per chunk of one game's points; at most 2 per worker in flight.
        queue = list(tasks)
        pending: list[Any] = []
        while queue or pending:
            while queue and len(pending) < 2 * workers:
                k, pts = queue.pop(0)
                pending.append(remote.remote(spec_ref, k, pts, games[k]))
            ready, pending = ray.wait(pending, num_returns=1)
            for ref in ready:
                yield ray.get(ref)
    finally:
        if started:
            ray.shutdown()


def run_sweep(
    sweep: Sweep,
    *,
    backend: str = "local",
    workers: int | None = None,
    address: str | None = None,
    done: Mapping[tuple[str, ...], Mapping[str, Any]] | None = None,
    progress: Callable[[Progress], None] | None = None,
    checkpoint: Callable[[list[dict[str, Any]]], None] | None = None,
    checkpoint_s: float = 30.0,
) -> list[dict[str, Any]]:
    """Run every point not in ``done``; the rows of all points, in point order.

    Args:
        sweep: The sweep.
        backend: ``local`` (a process pool) or ``ray`` (a Ray cluster; a local instance
            when ``address`` is None).
        workers: Worker processes (local) or tasks in flight per two (Ray); default: cores.
        address: The Ray cluster's address (``ray`` only).
        done: Rows already computed, by :func:`point_id` (their points are skipped).
        progress: Called with the counts after each finished task.
        checkpoint: Called with the rows so far (in point order) every ``checkpoint_s``
            seconds and when the sweep stops, finished or not.
        checkpoint_s: Seconds between checkpoints.
    """
    if backend not in ("local", "ray"):
        raise InvalidArgumentError(f"run_sweep(): unknown backend {backend!r} (local, ray)")
    workers = workers or os.cpu_count() or 1
    done = done or {}
    rows: dict[int, dict[str, Any]] = {}
    todo = []
    for i, p in enumerate(sweep.points()):
        old = done.get(point_id(sweep, p))
        if old is None:
            todo.append((i, p))
        else:
            rows[i] = dict(old) | {"point": i}
    state = Progress(total=len(todo))
    if progress is not None:
        progress(state)
    tasks = _chunks(sweep, todo, workers)
    spec = _spec(sweep)
    # Each worker process gets its share of the cores for the core's parallel passes (a Ray
    # task asks for one CPU), so that workers × threads does not oversubscribe the machine.
    spec["threads"] = 1 if backend == "ray" else min(64, max(1, (os.cpu_count() or 1) // workers))
    stream = (
        _local(spec, tasks, workers) if backend == "local" else _ray(spec, tasks, workers, address)
    )

    def ordered() -> list[dict[str, Any]]:
        return [rows[i] for i in sorted(rows)]

    last = time.monotonic()
    try:
        for chunk in stream:
            for r in chunk:
                rows[r["point"]] = r
                state.done += 1
                state.failed += r["status"] != "ok"
            if progress is not None:
                progress(state)
            if checkpoint is not None and time.monotonic() - last > checkpoint_s:
                checkpoint(ordered())
                last = time.monotonic()
    finally:
        if checkpoint is not None:
            checkpoint(ordered())
    return ordered()


def without_timing(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The rows without :data:`TIMING_COLUMNS` (what is the same in every run of a sweep)."""
    return [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows]


__all__ = [
    "DEFAULT_KEYS",
    "JOBS",
    "JOB_OPTIONS",
    "SCENARIO_ALIASES",
    "TIMING_COLUMNS",
    "Axis",
    "Progress",
    "Sweep",
    "check_out",
    "columns",
    "csv_text",
    "done_rows",
    "flatten",
    "load_sweep",
    "point_id",
    "point_seed",
    "read_table",
    "run_chunk",
    "run_sweep",
    "without_timing",
    "write_table",
]
