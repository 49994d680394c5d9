"""The ``sensynth`` command line (the only module that prints).

Commands: ``solve`` a game file, ``wumpus`` (the paper's experiment), ``run`` a scenario,
``verify`` a controller, ``sensors`` (sensor design), ``export`` the controller (JSON, a
standalone Python module, DOT), ``exact`` (the exact partial-information solution) and
``sweep`` (a job over the product of axes, locally or on Ray).

Exit statuses: 0 done (a run of ``exact`` or ``verify`` stopped by its own budget is a
result: its unfinished verdicts are unknown, ``complete`` is false); 2 bad input (an option
out of range or given where it has no use, a file that cannot be read or written, a malformed
model, a budget on the model or an output exceeded), always with one line on stderr naming
the option or file and what is wrong; 3 the model is not winnable (the initial belief holds states
outside Win₁; ``run``, ``wumpus``, ``verify`` and ``sensors`` report the losing initial states
and do not simulate); 130 interrupted.

Every option is checked by type and range while the arguments are parsed, and output paths
(``--plot``, ``--gif``, ``--pgsolver``) are checked before any work starts, so a long run
never fails at its end for a mistyped file name. An option that would be ignored (given for a
file or a mode that has no use for it, or a single-valued option given twice) is refused.
Model files are read through the one suffix dispatch of :mod:`sensynth.io`
(:func:`~sensynth.io.load_model`).
"""

from __future__ import annotations

import argparse
import difflib
import json
import math
import os
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import AbstractContextManager, contextmanager, nullcontext
from pathlib import Path
from typing import Any, NoReturn

from .errors import BudgetError, InvalidArgumentError, SensynthError
from .output import OutputError, check_target, together
from .schema import key_path

#: Exit status of a model whose initial belief is not winning (a result, not an error).
EXIT_NOT_WINNABLE = 3
#: Exit status of bad input (options, files, models, budgets).
EXIT_BAD_INPUT = 2
#: Width of the text output when stdout is not a terminal (no wrapping mid-word in logs).
PIPE_WIDTH = 100
#: Largest integer an option accepts (the core's 64-bit signed range).
INT_MAX = 2**63 - 1
#: Largest grid of ``sensynth wumpus --size`` (past it the arena alone exceeds any budget).
MAX_SIZE = 256
#: Figures are rounded to this many significant digits (JSON and tables alike).
DIGITS = 4
#: The exact solver's default antichain budget (the core's; kept here so that ``--help``
#: needs no import of the core).
DEFAULT_MAX_ANTICHAIN = 200_000
#: Default budget on the nodes of ``export``'s controller machine.
DEFAULT_MAX_NODES = 1_000_000

Phase = Callable[[str], AbstractContextManager[Any]]


# --------------------------------------------------------------------------------------------
# Option types: each returns the parsed value or raises ArgumentTypeError with what is wrong
# (argparse prefixes the option's name).


def _int_at_least(lo: int, hi: int = INT_MAX) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            v = int(text.strip())
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if v < lo:
            raise argparse.ArgumentTypeError(f"must be at least {lo:,}, got {v:,}")
        if v > hi:
            raise argparse.ArgumentTypeError(f"must be at most {hi:,}, got {v:,}")
        return v

    parse.__name__ = "integer"
    return parse


def _rate(what: str, lo_open: bool = False) -> Callable[[str], float]:
    """A number in [0, 1) (or (0, 1) with ``lo_open``), for a rate or a risk."""

    def parse(text: str) -> float:
        try:
            v = float(text.strip())
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        if not math.isfinite(v) or v < 0 or v >= 1 or (lo_open and v == 0):
            interval = "(0, 1)" if lo_open else "[0, 1)"
            raise argparse.ArgumentTypeError(f"{what} must be in {interval}, got {text!r}")
        return v

    parse.__name__ = "number"
    return parse


def _epsilon(text: str) -> float:
    try:
        v = float(text.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(v) and 0 < v < 1):
        raise argparse.ArgumentTypeError(f"must be strictly between 0 and 1, got {text!r}")
    return v


def _gib(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of GiB, got {text!r}") from None
    if not math.isfinite(v) or v <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive number of GiB, got {text!r}")
    if v * 2**30 < 1 or v * 2**30 > INT_MAX:
        raise argparse.ArgumentTypeError(f"must be between 1 byte and 8 EiB, got {text!r} GiB")
    return v


def _input_file(text: str) -> str:
    p = Path(text)
    if text == "":
        raise argparse.ArgumentTypeError("empty file name")
    if not p.exists():
        raise argparse.ArgumentTypeError(f"{text}: no such file")
    if p.is_dir():
        raise argparse.ArgumentTypeError(f"{text}: is a directory, not a file")
    if not os.access(p, os.R_OK):
        raise argparse.ArgumentTypeError(f"{text}: cannot read: permission denied")
    return text


def _output_file(text: str) -> str:
    try:
        check_target(text)
    except OutputError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return text


def _plot_file(text: str) -> str:
    from .plot import image_format

    try:
        image_format(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return _output_file(text)


def _gif_file(text: str) -> str:
    if Path(text).suffix.lower() != ".gif":
        raise argparse.ArgumentTypeError(f"{text}: the animation is a GIF; name it *.gif")
    return _output_file(text)


def _replay_file(what: str) -> Callable[[str], str]:
    def parse(text: str) -> str:
        from .viewer import check_output

        try:
            check_output(text, what)
        except OutputError as e:
            raise argparse.ArgumentTypeError(str(e)) from None
        return text

    return parse


# --------------------------------------------------------------------------------------------
# Presentation.


def _round(v: float) -> float:
    """``v`` to :data:`DIGITS` significant digits, never -0."""
    if v == 0 or not math.isfinite(v):
        return 0.0 if v == 0 else v
    return float(f"{v:.{DIGITS}g}") + 0.0


class _Exact:
    """Floats to print as they are (certified bounds: rounding could overstate them)."""

    def __init__(self, value: Any) -> None:
        self.value = value


def _json_ready(v: Any) -> Any:
    """Floats rounded (:func:`_round`), NaN/inf as null, numpy scalars as Python numbers."""
    if isinstance(v, _Exact):
        return v.value
    if isinstance(v, bool) or v is None or isinstance(v, str):
        return v
    if isinstance(v, dict):
        return {str(k): _json_ready(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_json_ready(x) for x in v]
    if hasattr(v, "tolist"):  # numpy arrays and scalars
        return _json_ready(v.tolist())
    if isinstance(v, float):
        return _round(v) if math.isfinite(v) else None
    return v


def _bytes(n: float) -> str:
    """A byte count for people (``148 MiB``)."""
    for unit, k in (("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= k:
            return f"{n / k:.3g} {unit}"
    return f"{int(n)} bytes"


def _print_json(doc: Any) -> None:
    print(json.dumps(_json_ready(doc)))


def _fmt(v: Any) -> str:
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        r = _round(v)
        if abs(r) >= 10**DIGITS:
            return f"{r:,.0f}"
        import numpy as np

        return str(np.format_float_positional(r, precision=DIGITS, fractional=False, trim="-"))
    if isinstance(v, int):
        return f"{v:,}"
    return str(v)


def _console(*, stderr: bool = False) -> Any:
    """A rich console; fixed width when the stream is not a terminal (files, pipes, CI)."""
    from rich.console import Console

    stream = sys.stderr if stderr else sys.stdout
    tty = stream.isatty()
    return Console(stderr=stderr, width=None if tty else PIPE_WIDTH, highlight=False)


def _say(con: Any, text: str) -> None:
    """One message line; never wrapped by rich (a long file name stays whole)."""
    con.print(text, soft_wrap=True)


def _phase_factory(enabled: bool) -> Phase | None:
    """Spinners with the phase's name on stderr (only when stderr is a terminal)."""
    if not enabled or not sys.stderr.isatty():
        return None
    con = _console(stderr=True)

    def phase(name: str) -> AbstractContextManager[Any]:
        return con.status(f"{name}...", spinner="dots")  # type: ignore[no-any-return]

    return phase


def _phase(phase: Phase | None, name: str) -> AbstractContextManager[Any]:
    return phase(name) if phase is not None else nullcontext()


@contextmanager
def _frame_progress(enabled: bool, total: int) -> Iterator[Callable[[int, int], None] | None]:
    """A progress bar of GIF frames on stderr (only when stderr is a terminal)."""
    if not enabled or not sys.stderr.isatty():
        yield None
        return
    from rich.progress import Progress

    with Progress(console=_console(stderr=True), transient=True) as bar:
        task = bar.add_task("rendering the animation", total=total)
        yield lambda done, _n: bar.update(task, completed=done)


def _interval(iv: Sequence[float]) -> str:
    """A certified interval for a table: the lower end rounded down, the upper end up."""
    lo, hi = float(iv[0]), float(iv[1])
    down = math.floor(lo * 1e6) / 1e6
    up = math.ceil(hi * 1e6) / 1e6
    return f"{down:.6f}" if down == up else f"[{down:.6f}, {up:.6f}]"


def _cells(cells: Sequence[Sequence[int]]) -> str:
    return " ".join(f"({x}, {y})" for x, y in cells)


def _placement(p: dict[str, Any]) -> str:
    who = "Wumpus" if len(p["wumpus"]) == 1 else "Wumpuses"
    return f"robot {_cells([p['robot']])}, {who} {_cells(p['wumpus'])}"


def _losing_lines(con: Any, items: Sequence[str], limit: int = 10) -> None:
    _say(con, f"[yellow]losing initial states ({len(items)}):[/]")
    for s in items[:limit]:
        _say(con, f"  {s}")
    if len(items) > limit:
        _say(con, f"  ... and {len(items) - limit} more (all of them with --json)")


NOT_WINNABLE = (
    "the initial belief is not winning: from these states no controller meets the task, "
    "even with complete information"
)
NOT_ALMOST_SURELY = (
    "the initial belief is not winning: from these states no controller meets the task "
    "with probability 1, even with complete information"
)


# --------------------------------------------------------------------------------------------
# Commands.


def _memory(args: argparse.Namespace) -> int | None:
    gib = getattr(args, "max_memory", None)
    return None if gib is None else int(gib * 2**30)


def _cmd_solve(args: argparse.Namespace) -> int:
    from .output import write_text
    from .solve import solve

    t0 = time.perf_counter()
    game = _load_game(args, args.file)
    t1 = time.perf_counter()
    sol = solve(game)
    t2 = time.perf_counter()
    threshold = _threshold_of(args)
    vals = _values_of(args, game, sol, threshold)
    t3 = time.perf_counter()
    verdict = _threshold_verdict(args, threshold, vals)
    if args.pgsolver:
        text = game.to_pgsolver()
        assert isinstance(text, str)
        write_text(args.pgsolver, text)
    # solve answers with complete information: on a partially observed game (a POMDP) that
    # is an upper bound, not the answer for a controller that sees only observations.
    partial = _partially_observed(game)
    observations = "ignored" if partial else "full"
    if args.json:
        doc: dict[str, Any] = {
            "states": game.num_states,
            "edges": game.num_edges,
            "build_s": t1 - t0,
            "solve_s": t2 - t1,
            "initial_winning": sol.initial_winning,
            "observations": observations,
            "semantics": sol.semantics,
            "win": [int(q) for q in sol.win.nonzero()[0]],
            "rank": sol.rank.tolist(),
            "strategy": sol.strategy_names(),
            "num_layers": sol.num_layers,
        }
        if vals is not None:
            doc["value"] = _Exact(vals.to_json())
            doc["value_s"] = t3 - t2
            doc["value_reading"] = _value_reading(partial)
            if verdict is not None:
                doc["threshold"] = verdict
        _print_json(doc)
        return 0
    from rich.table import Table

    con = _console()
    _say(con, f"Büchi game {args.file}")
    t = Table(show_header=False)
    t.add_row("states", _fmt(game.num_states))
    t.add_row("edges", _fmt(game.num_edges))
    t.add_row("winning states", _fmt(int(sol.win.sum())))
    t.add_row("rank layers", _fmt(sol.num_layers))
    t.add_row("initial states winning", _fmt(sol.initial_winning))
    t.add_row("Win₁", f"{sol.semantics} winning")
    if partial:
        t.add_row("observations", "ignored (complete information)")
    t.add_row("build (s)", _fmt(t1 - t0))
    t.add_row("solve (s)", _fmt(t2 - t1))
    if vals is not None:
        lo, hi = vals.initial
        t.add_row(
            "value at the initial states",
            f"[{lo:.9g}, {hi:.9g}]" + ("" if vals.complete else " (incomplete)"),
        )
        t.add_row("value reading", _value_reading(partial))
        if verdict is not None:
            t.add_row(f"property {verdict['property']}", _fmt(verdict["holds"]))
        t.add_row("value (s)", _fmt(t3 - t2))
    con.print(t)
    if game.num_states <= 40:
        cols = ["state", "owner", "F", "rank", "WS", "allow"]
        st = Table(*cols, *(["value"] if vals is not None else []))
        for q in range(game.num_states):
            row = [
                game.state_name(q),
                {1: "sys", 2: "env", 3: "random"}[int(game.owner[q])],
                "*" if game.accepting[q] else "",
                str(int(sol.rank[q])),
                sol.strategy_name(q) or "",
                ",".join(sol.allow(q)),
            ]
            if vals is not None:
                row.append(f"[{vals.lo[q]:.6g}, {vals.hi[q]:.6g}]")
            st.add_row(*row)
        con.print(st)
    if partial:
        _say(
            con,
            f"[yellow]{game.num_states:,} states share {_num_observations(game):,} "
            "observations; solve ignores them (it solves with complete information, an upper "
            "bound): for a controller that sees only observations, run `sensynth exact`[/]",
        )
    if not sol.initial_winning:
        _losing_lines(con, [game.state_name(int(q)) for q in sol.losing_initial])
    if args.pgsolver:
        # PGSolver has no random nodes (docs/formats.md): say what the file then asks.
        note = " (random states as the environment's: it poses the sure question)"
        _say(con, f"PGSolver game written to {args.pgsolver}{note if game.has_random else ''}")
    return 0


def _values_of(
    args: argparse.Namespace, game: Any, sol: Any, threshold: tuple[str, float] | None
) -> Any:
    """The game's values when ``--value`` is given (or the property has a threshold)."""
    from .values import values

    if getattr(args, "epsilon", None) is not None and not args.value:
        raise InvalidArgumentError("--epsilon: only with --value")
    if not (args.value or threshold is not None):
        return None
    eps = args.epsilon if args.epsilon is not None else 1e-6
    return values(game, eps, solution=sol, max_memory=_memory(args))


def _value_reading(partial: bool) -> str:
    """What the values are a probability of, in words, for tables and JSON.

    ``partial``: some states share an observation (the values then ignore it).
    """
    if partial:
        return (
            "complete information: an upper bound of what an observation-based controller "
            "reaches (the observations are ignored)"
        )
    return "complete information"


def _threshold_of(args: argparse.Namespace) -> tuple[str, float] | None:
    """The quantitative threshold of a Storm property (``P>=0.9 [...]``), if any."""
    given = getattr(args, "property", None)
    from .io import STORM_FORMATS, format_of

    if not given or format_of(args.file) not in STORM_FORMATS:
        return None
    from .storm import read_properties, select_property

    select = given[1] if len(given) > 1 else None
    return select_property(read_properties(given[0]), select, "--property").threshold


def _threshold_verdict(
    args: argparse.Namespace, threshold: tuple[str, float] | None, vals: Any
) -> dict[str, Any] | None:
    """The verdict of the threshold at the initial states, or None without a threshold."""
    if threshold is None or vals is None:
        return None
    op, bound = threshold
    lo, hi = vals.initial
    decide = {
        ">=": (lo >= bound, hi < bound),
        ">": (lo > bound, hi <= bound),
        "<=": (hi <= bound, lo > bound),
        "<": (hi < bound, lo >= bound),
    }[op]
    holds = True if decide[0] else False if decide[1] else None
    prop = " ".join(args.property)
    return {"property": prop, "holds": holds, "bound": [op, bound], "value": [lo, hi]}


def _num_observations(game: Any) -> int:
    import numpy as np

    return int(len(np.unique(game.obs)))


def _partially_observed(game: Any) -> bool:
    """Do some states share an observation (a POMDP, a gridworld with hidden parts)?"""
    return _num_observations(game) < int(game.num_states)


ROWS = [
    ("states", "product states"),
    ("edges", "product edges"),
    ("build_s", "product build (s)"),
    ("solve_s", "Büchi solve (s)"),
    ("initial_winning", "initial belief winning"),
    ("steps", "steps"),
    ("f_visits", "visits to F"),
    ("sensing_actions", "sensing actions"),
    ("physical_actions", "physical actions"),
    ("environment_moves", "environment moves"),
    ("max_belief", "max belief (game states)"),
    ("mean_belief", "mean belief (game states)"),
    ("max_belief_cells", "max belief (Wumpus cells)"),
    ("mean_decision_us", "mean decision (µs)"),
    ("p99_decision_us", "p99 decision (µs)"),
    ("max_sensing_depth", "max sensing depth"),
    ("dead_ends", "dead ends"),
    ("crashes", "crashes (left Win₁)"),
    ("collisions", "collisions (robot on a Wumpus)"),
    ("risk_bound", "risk bound"),
    ("readings", "readings"),
]


def _cmd_experiment(args: argparse.Namespace, scenario: Any) -> int:
    from .gridworld import experiment

    scenario = (
        scenario.with_options(
            steps=args.steps,
            seed=args.seed,
            mode=args.mode,
            env=args.env,
            risk=args.risk,
            reading_budget=args.reading_budget,
        )
        .with_wumpus_moves(args.wumpus_moves)
        .with_slip(args.slip)
    )
    if (args.false_positive, args.false_negative, args.delay) != (None, None, None):
        _check_rates(args, scenario)
        scenario = scenario.with_noise(
            false_positive=args.false_positive,
            false_negative=args.false_negative,
            delay=args.delay,
        )
    for flag, given in (("--risk", args.risk), ("--reading-budget", args.reading_budget)):
        # The noisy rule's options mean nothing with exact sensors: refused, not ignored.
        if given is not None and scenario.noise.is_exact:
            raise _UsageError(
                f"argument {flag}: an option of the noisy rule, and the sensors are exact "
                "(give --false-positive, --false-negative or --delay, or the scenario's "
                "[sensors] error model)"
            )
    if args.gif_steps is not None and not args.gif:
        raise _UsageError("argument --gif-steps: the frames of the animation; give --gif FILE.gif")
    gif_steps = 100 if args.gif_steps is None else args.gif_steps
    if scenario.steps == 0 and (args.plot or args.gif):
        option = "--plot" if args.plot else "--gif"
        raise _UsageError(f"argument {option}: the run has 0 steps; give --steps 1 or more")
    _check_replay(args, scenario.steps)
    result = experiment.run(
        scenario,
        phase=_phase_factory(not args.json),
        max_states=args.max_states,
        max_memory=_memory(args),
    )
    fig = result.figures()
    sim = result.sim
    winnable = sim is not None
    if sim is not None and args.plot:
        from .plot import plot_belief

        n = min(100, sim.steps)
        plot_belief(
            sim,
            args.plot,
            steps=n,
            values=result.belief_cells(),
            ylabel="possible Wumpus cells",
            title=f"{scenario.name}: belief at steps 0 to {n - 1} "
            f"of {sim.steps} (mode {scenario.mode})",
        )
    if sim is not None and args.gif:
        from .gridworld.render import write_gif

        frames = min(gif_steps, sim.steps)
        with _frame_progress(not args.json, frames) as progress:
            write_gif(result, args.gif, steps=frames, progress=progress)
    if sim is not None and (args.html or args.trace):
        from .viewer import write_replay

        write_replay(result, html=args.html, trace=args.trace)
    status = 0 if winnable else EXIT_NOT_WINNABLE
    bound = None
    if not winnable:
        # The best probability with complete information bounds what any controller that
        # sees less can reach (the composite controller cannot start outside Win₁).
        from .values import values

        with _phase(_phase_factory(not args.json), "computing the values"):
            vals = values(result.game, solution=result.solution)
        bound = vals.initial
        fig["value_upper_bound"] = _Exact(
            {"initial": list(bound), "epsilon": vals.epsilon, "complete": vals.complete}
        )
    if args.json:
        _print_json(fig)
        return status
    from rich.table import Table

    con = _console()
    paper = experiment.paper_applies(scenario)
    run_info = (
        f"mode {scenario.mode}, env {scenario.env}, seed {scenario.seed}, "
        f"{scenario.world.moves} Wumpus moves"
        + (f", slip {scenario.world.slip:g}" if scenario.world.slip else "")
        + f": {fig['semantics']} winning"
    )
    _say(con, f"{scenario.name}: {scenario.task}  ({run_info})")
    t = Table()
    t.add_column("figure")
    t.add_column("sensynth", justify="right")
    if paper:
        t.add_column("paper", justify="right")
    for key, label in ROWS:
        if not winnable and fig.get(key) is None:
            continue
        row = [label, _fmt(fig.get(key))]
        if paper:
            row.append(_fmt(experiment.PAPER.get(key)))
        t.add_row(*row)
    con.print(t)
    if not winnable:
        reason = NOT_WINNABLE if fig["semantics"] == "sure" else NOT_ALMOST_SURELY
        _say(con, f"[red]{reason}; not simulated.[/]")
        if bound is not None:
            _say(
                con,
                f"best probability of the task with complete information at the initial "
                f"belief: [{bound[0]:.6f}, {bound[1]:.6f}], an upper bound of what any "
                "observation-based controller reaches",
            )
        _losing_lines(con, [_placement(p) for p in fig["losing_initial"]])
        if args.plot or args.gif:
            _say(con, "no plot or animation written (nothing was simulated)")
        if args.html or args.trace:
            _say(con, "no replay or trace written (nothing was simulated)")
        return status
    if not paper:
        _say(con, "(the paper's figures apply only to `sensynth wumpus` with default options)")
    if fig["dead_ends"]:
        _say(
            con,
            f"[yellow]{fig['dead_ends']} dead ends:[/] beliefs where neither f_P nor f_S is "
            "defined (Assumption 1 fails); the planner fell back to a random allowed action.",
        )
    if fig["stopped"]:
        _say(con, f"[yellow]stopped early:[/] {fig['stopped']}")
    if args.plot:
        _say(con, f"belief plot written to {args.plot}")
    if args.gif:
        _say(con, f"animation written to {args.gif}")
    if args.html:
        _say(con, f"replay written to {args.html}")
    if args.trace:
        _say(con, f"trace written to {args.trace}")
    return status


def _check_replay(args: argparse.Namespace, steps: int) -> None:
    """--html and --trace against the run's steps, before any work starts."""
    from .viewer import check_replay_options

    try:
        check_replay_options(html=args.html, trace=args.trace, steps=steps)
    except InvalidArgumentError as e:
        raise _UsageError(str(e)) from None


def _check_rates(args: argparse.Namespace, scenario: Any) -> None:
    """Every sensor's rates, after --false-positive/--false-negative, sum below 1.

    The defaults those options replace and the per-sensor overrides they keep come from the
    scenario; an error names each rate by its option or by its file and key.
    """
    noise = scenario.noise
    given = {"false_positive": args.false_positive, "false_negative": args.false_negative}
    # The [sensors] defaults, then each sensor's overrides of rates (tables have no rates).
    tables = [(("sensors",), None, None)] + [
        (("sensors", "overrides", name), fp, fn)
        for name, fp, fn, _, rows in noise.overrides
        if rows is None
    ]
    for key, own_fp, own_fn in tables:
        options: list[str] = []
        rates: list[float] = []
        parts: list[str] = []
        for what, own in (("false_positive", own_fp), ("false_negative", own_fn)):
            if own is None and given[what] is not None:
                option = "--" + what.replace("_", "-")
                options.append(option)
                rates.append(given[what])
                parts.append(str(given[what]))
                continue
            value = own if own is not None else getattr(noise, what)
            rates.append(value)
            owner = key if own is not None else ("sensors",)
            place = f"{scenario.source}: " if scenario.source else ""
            parts.append(f"{value} ({place}{key_path((*owner, what))})")
        if options and sum(rates) >= 1:
            raise _UsageError(
                f"argument {'/'.join(options)}: {' + '.join(parts)} = {sum(rates)} must be "
                "below 1 (at 1 the answer says nothing, above it inverts the truth)"
            )


def _cmd_wumpus(args: argparse.Namespace) -> int:
    from .gridworld import Scenario

    with together():  # the plot and the animation, both or neither
        return _cmd_experiment(args, Scenario.default(args.size))


def _cmd_run(args: argparse.Namespace) -> int:
    from .gridworld import Scenario

    with together():  # the plot and the animation, both or neither
        return _cmd_experiment(args, Scenario.load(args.scenario))


#: The command line's flag of each option of :func:`sensynth.io.load_model`.
MODEL_FLAGS = {
    "constants": "argument --constants",
    "property": "argument --property",
    "select": "argument --property",
    "sensors": "argument --sensor",
    "targets": "argument --target",
    "target_observations": "argument --target-observation",
    "avoid": "argument --avoid",
    "avoid_observations": "argument --avoid-observation",
}


def _model_kwargs(args: argparse.Namespace) -> dict[str, Any]:
    """The model options given on the command line, as :func:`sensynth.io.load_model` takes them."""
    prop = getattr(args, "property", None)
    text, select = (None, None) if not prop else (prop[0], prop[1] if len(prop) > 1 else None)
    return {
        "constants": getattr(args, "constants", None),
        "property": text,
        "select": select,
        "sensors": list(getattr(args, "sensor", None) or []),
        "targets": list(getattr(args, "target", None) or []),
        "target_observations": list(getattr(args, "target_observation", None) or []),
        "avoid": list(getattr(args, "avoid", None) or []),
        "avoid_observations": list(getattr(args, "avoid_observation", None) or []),
    }


def _check_model_options(args: argparse.Namespace, path: str) -> None:
    """Each model option belongs to some formats: given for another file, it is refused."""
    from .io import check_options

    kw = _model_kwargs(args)
    given = {k: v is not None and v != [] and v != "" for k, v in kw.items()}
    try:
        check_options(path, given, MODEL_FLAGS)
    except SensynthError as e:
        raise _UsageError(str(e)) from None


def _load_game(args: argparse.Namespace, path: str) -> Any:
    """The game of any model file (:func:`sensynth.io.load_model`: one dispatch by suffix).

    Game and arena files (.json), scenarios (.toml), PRISM, JANI and DRN through stormpy,
    Cassandra .pomdp natively, with the command's budgets and model options.
    """
    from .io import load_model

    _check_model_options(args, path)
    return load_model(
        path, **_model_kwargs(args), max_states=args.max_states, max_memory=_memory(args)
    )


def _load_model(args: argparse.Namespace) -> tuple[Any, Any, Any]:
    """A game, its solution and its scenario (None for a game or model file).

    The file is ``args.model``.
    """
    from .io import format_of
    from .solve import solve

    path = args.model
    with _phase(_phase_factory(not args.json), "building and solving the game"):
        if format_of(path) == "scenario":
            from .gridworld import Scenario

            _check_model_options(args, path)
            scenario = Scenario.load(path)
            game = scenario.game(max_states=args.max_states, max_memory=_memory(args))
        else:
            scenario = None
            game = _load_game(args, path)
        return game, solve(game), scenario


def _losing_initial(game: Any, sol: Any, scenario: Any) -> tuple[list[Any], list[str]]:
    """The losing initial states for JSON (cells, or state ids) and as text lines."""
    if scenario is None:
        ids = [int(q) for q in sol.losing_initial]
        return ids, [game.state_name(q) for q in ids]
    import numpy as np

    _, rc, wc = scenario.world.decode(np.unique(game.arena_state[sol.losing_initial]))
    cells = [{"robot": r, "wumpus": w} for r, w in zip(rc.tolist(), wc.tolist())]
    return cells, [_placement(p) for p in cells]


def _not_winnable(
    args: argparse.Namespace, game: Any, sol: Any, scenario: Any, consequence: str
) -> int:
    """Report a model whose initial belief is not winning, and what is skipped because of it."""
    cells, lines = _losing_initial(game, sol, scenario)
    if args.json:
        _print_json({"initial_winning": False, "losing_initial": cells})
        return EXIT_NOT_WINNABLE
    con = _console()
    _say(con, f"{args.model}: initial belief winning: no")
    _say(con, f"[red]{NOT_WINNABLE}; {consequence}.[/]")
    _losing_lines(con, lines)
    return EXIT_NOT_WINNABLE


def _path_lines(game: Any, path: Any) -> list[str]:
    out = [f"initial state {game.state_name(path.initial_state)}"]
    for k, st in enumerate(path.steps):
        if st.kind == "sense":
            out.append(f"{k + 1:3d}. sense {st.name} -> {st.value}")
        else:
            who = "robot" if st.kind == "act" else "environment"
            out.append(f"{k + 1:3d}. {who} {st.name} -> {game.state_name(st.state)} (obs {st.obs})")
    names = ", ".join(game.state_name(q) for q in path.belief[:8])
    more = f" ... ({len(path.belief)} states)" if len(path.belief) > 8 else ""
    out.append(f"belief at the end: {{{names}{more}}}")
    return out


def _cmd_replay(args: argparse.Namespace) -> int:
    """A replay of any model: a scenario, a game or arena file, a Storm or Cassandra model."""
    from .sim import simulate
    from .viewer import write_replay

    if args.html is None and args.trace is None:
        raise _UsageError("give --html FILE.html, --trace FILE.json, or both")
    _check_replay(args, args.steps)
    game, sol, scenario = _load_model(args)
    if not sol.initial_winning:
        return _not_winnable(args, game, sol, scenario, "nothing simulated, no replay written")
    env: Any = "uniform"
    if scenario is not None:
        from .gridworld.experiment import environment_for

        env = environment_for(scenario, game)
    with _phase(_phase_factory(not args.json), f"simulating {args.steps} steps"):
        sim = simulate(
            game,
            sol,
            steps=args.steps,
            seed=args.seed,
            mode=args.mode,
            env=env,
            record_beliefs=True,
        )
    with together():
        doc = write_replay(
            sim,
            html=args.html,
            trace=args.trace,
            solution=sol,
            scenario=scenario,
            mode=args.mode,
            name=Path(args.model).name,
        )
    if args.json:
        _print_json({"initial_winning": True, "semantics": sol.semantics} | doc["summary"])
        return 0
    con = _console()
    for path, what in ((args.html, "replay"), (args.trace, "trace")):
        if path:
            _say(con, f"{what} of {sim.steps} steps written to {path}")
    return 0


def _losing_explanation(game: Any, r: Any) -> list[str]:
    """Why a verification is not almost sure: a loop that avoids F, or a stop on the way.

    The core's losing path ends either in an end component that avoids F (its configurations
    are listed) or at a losing stop: a configuration with no move at all (a dead end where
    the controller has nothing to play, or a doomed state). The two read differently.
    """
    path = r.losing_loop
    lines: list[str] = []
    if r.loop_configurations:
        lines.append(f"[red]{r.mode}: the environment can avoid F forever; path into the loop:[/]")
        lines += ["  " + x for x in _path_lines(game, path)]
        states = ", ".join(game.state_name(q) for q, _ in r.loop_configurations[:10])
        lines.append(f"  looping true states: {states}")
        return lines
    end = path.steps[-1].state if path.steps else path.initial_state
    where = "at the initial belief" if not path.steps else f"after {len(path.steps)} steps"
    if bool(game.doomed[end]):
        cause = f"the run can reach the doomed state {game.state_name(end)} ({where})"
    elif r.counterexample is not None and len(r.counterexample.steps) <= len(path.steps):
        cause = (
            f"the run can stop at a dead end {where}: neither f_P nor f_S is defined there "
            "(the dead end above), so no move keeps the task"
        )
    else:
        cause = f"the run can stop {where} with no move that keeps the task"
    lines.append(f"[red]{r.mode}: not almost sure: {cause}; path:[/]")
    lines += ["  " + x for x in _path_lines(game, path)]
    return lines


def _cmd_verify(args: argparse.Namespace) -> int:
    from .verify import VERIFY_NATURE_AS, nature_of, verify

    game, sol, scenario = _load_model(args)
    if not sol.initial_winning:
        if args.json:
            cells, _ = _losing_initial(game, sol, scenario)
            doc = {"initial_winning": False, "semantics": sol.semantics}
            doc |= {"losing_initial": cells, "nature": nature_of(game)}
            # The composite controller cannot start outside Win₁: it meets the task with
            # probability 0 there.
            doc["probability"] = _Exact([0.0, 0.0])
            _print_json(doc | {"nature_as": VERIFY_NATURE_AS})
            return EXIT_NOT_WINNABLE
        return _not_winnable(args, game, sol, scenario, "nothing to verify")
    modes = ["paper", "rank", "greedy"] if args.mode == "all" else [args.mode]
    phase = _phase_factory(not args.json)
    results = []
    for m in modes:
        with _phase(phase, f"verifying the closed loop (mode {m})"):
            results.append(verify(game, sol, mode=m, max_configurations=args.max_configurations))
    if args.json:
        head: dict[str, Any] = {"initial_winning": True, "semantics": sol.semantics}
        docs = []
        for r in results:
            d = head | r.to_dict()
            p = d["probability"]
            d["probability"] = None if p is None else _Exact([float(x) for x in p])
            docs.append(d)
        _print_json(docs[0] if len(docs) == 1 else {"modes": docs})
        return 0
    from rich.table import Table

    con = _console()
    _say(con, f"closed-loop verification of {args.model}")
    if game.has_random:
        _say(con, "random states move by chance: almost sure over nature and the controller")
    t = Table()
    cols = ("mode", "configurations", "beliefs", "complete", "dead-end free", "almost sure")
    for col in (*cols, "probability"):
        t.add_column(col)
    for r in results:
        t.add_row(
            r.mode,
            f"{r.configurations:,}",
            f"{r.beliefs:,}",
            _fmt(r.complete),
            _fmt(r.dead_end_free),
            _fmt(r.almost_sure),
            "—" if r.probability is None else _interval(r.probability),
        )
    con.print(t)
    for r in results:
        if r.counterexample is not None:
            _say(
                con,
                f"[red]{r.mode}: shortest path to a dead end "
                f"({r.dead_ends} dead-end configurations):[/]",
            )
            for line in _path_lines(game, r.counterexample):
                _say(con, "  " + line)
        if r.almost_sure is False and r.losing_loop is not None:
            for line in _losing_explanation(game, r):
                _say(con, line)
        if not r.complete:
            _say(
                con,
                f"[yellow]{r.mode}: incomplete: budget of "
                f"{args.max_configurations:,} configurations reached[/]",
            )
    return 0


def _cmd_sensors(args: argparse.Namespace) -> int:
    from .verify import compare_sensor_sets, design_sensors

    game, sol, scenario = _load_model(args)
    if not sol.initial_winning:
        if args.json:
            cells, _ = _losing_initial(game, sol, scenario)
            doc = {"initial_winning": False, "semantics": sol.semantics, "losing_initial": cells}
            _print_json(doc)
            return EXIT_NOT_WINNABLE
        return _not_winnable(args, game, sol, scenario, "nothing to design sensors for")
    phase = _phase_factory(not args.json)
    with _phase(phase, "designing a sensor set (verifying candidates)"):
        d = design_sensors(game, sol, mode=args.mode, max_configurations=args.max_configurations)
    fig: dict[str, Any] = {"initial_winning": True, "semantics": sol.semantics} | d.figures()
    if d.full_set_ok:
        fig["simulation"] = compare_sensor_sets(
            game,
            sol,
            d.sensors,
            mode=args.mode,
            steps=args.steps,
            seeds=args.seeds,
            on_set=lambda label: _phase(
                phase, f"simulating the {label} sensor set ({args.seeds} seeds)"
            ),
        )
    if args.json:
        _print_json(fig)
        return 0
    con = _console()
    if not d.full_set_ok:
        _say(
            con,
            "[red]the full candidate set is not enough:[/] the closed loop has a dead end "
            "or is not almost sure; see `sensynth verify`",
        )
        return 0
    _say(
        con,
        f"chosen {len(d.sensors)} of {d.candidates} sensors "
        f"(cost {_fmt(float(d.cost))}, {d.verifications} verifications):",
    )
    _say(con, "  " + ", ".join(d.sensors))
    for label, v in fig["simulation"].items():
        _say(
            con,
            f"  {label:6s}: {_fmt(v['sensing_per_1000'])} sensing actions and "
            f"{_fmt(v['f_visits_per_1000'])} F visits per 1000 steps, "
            f"{v['dead_ends']} dead ends ({args.seeds} seeds of {args.steps:,} steps)",
        )
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    from .controller import DOT_MAX_NODES, export_controller
    from .output import write_text

    if args.controller is None and args.closed_loop is None:
        raise _UsageError("give --controller OUT.json, --closed-loop OUT.drn, or both")
    if args.mode == "exact" and (args.controller or args.python or args.dot):
        raise _UsageError(
            "argument --mode: exact exports only the closed loop (--closed-loop OUT.drn)"
        )
    if (args.python or args.dot) and args.controller is None:
        flag = "--python" if args.python else "--dot"
        raise _UsageError(
            f"argument {flag}: the Python module and the drawing are of the controller; "
            "give --controller OUT.json with them"
        )
    if args.mode == "exact" and args.max_nodes is not None:
        raise _UsageError(
            "argument --max-nodes: the exact controller has no belief machine to bound; "
            "bound the closed loop with --max-configurations"
        )
    if args.closed_loop is None and args.max_configurations is not None:
        raise _UsageError("argument --max-configurations: bounds the closed loop (--closed-loop)")
    max_nodes = DEFAULT_MAX_NODES if args.max_nodes is None else args.max_nodes
    game, sol, scenario = _load_model(args)
    if not sol.initial_winning:
        return _not_winnable(args, game, sol, scenario, "no controller to export")
    if args.controller is None and args.mode == "exact":
        return _export_closed_loop(args, game, None, [])
    with _phase(_phase_factory(not args.json), f"exploring the controller (mode {args.mode})"):
        try:
            m = export_controller(game, sol, mode=args.mode, max_nodes=max_nodes)
        except BudgetError:
            raise _UsageError(
                f"argument --max-nodes: the controller has more than {max_nodes:,} nodes"
            ) from None
    if args.controller is None:
        return _export_closed_loop(args, game, m, [])
    # Every text is made before any file is written: a refused drawing writes nothing.
    texts = [(args.controller, m.to_json())]
    if args.python:
        texts.append((args.python, m.to_python()))
    if args.dot:
        if m.num_nodes > DOT_MAX_NODES:
            raise _UsageError(
                f"argument --dot: the controller has {m.num_nodes:,} nodes, too many to draw "
                f"(at most {DOT_MAX_NODES:,}); nothing written"
            )
        texts.append((args.dot, m.to_dot()))
    if args.closed_loop is not None:
        return _export_closed_loop(args, game, m, texts)
    with together():  # every file or none
        for path, text in texts:
            write_text(path, text)
    if args.json:
        _print_json(
            {
                "initial_winning": True,
                "mode": m.mode,
                "semantics": m.semantics,
                "nodes": m.num_nodes,
                "edges": m.num_edges,
                "dead_ends": sum(n.dead_end for n in m.nodes),
                "files": {path: len(text.encode()) for path, text in texts},
            }
        )
        return 0
    con = _console()
    _say(
        con,
        f"controller of {args.model} (mode {m.mode}, {m.semantics} winning): "
        f"{m.num_nodes:,} nodes (beliefs), {m.num_edges:,} edges",
    )
    for path, text in texts:
        _say(con, f"  written to {path} ({len(text.encode()):,} bytes)")
    return 0


def _export_closed_loop(
    args: argparse.Namespace, game: Any, controller: Any, texts: list[tuple[str, str]]
) -> int:
    """``export --closed-loop``: the DRN file of the closed loop, with the other files."""
    from .closed_loop_export import DEFAULT_MAX_CONFIGURATIONS, cost, export_closed_loop_drn
    from .output import write_text

    limit = args.max_configurations or DEFAULT_MAX_CONFIGURATIONS
    most, drn_bytes, memory = cost(limit, _memory(args))
    what = (
        f"exploring the closed loop (mode {args.mode}): at most {most:,} configurations, "
        f"about {_bytes(drn_bytes)} of DRN and {_bytes(memory)} of memory"
    )
    with _phase(_phase_factory(not args.json), what):
        try:
            ex = export_closed_loop_drn(
                game,
                controller if args.mode != "exact" else None,
                None,
                mode=args.mode,
                max_configurations=limit,
                max_memory=_memory(args),
            )
        except BudgetError as e:
            raise _UsageError(f"argument --max-configurations: {e}") from None
    texts = [*texts, (args.closed_loop, ex.text)]
    with together():  # every file or none
        for path, text in texts:
            write_text(path, text)
    doc = {
        "initial_winning": True,
        "mode": args.mode,
        "semantics": "almost-sure" if game.has_random else "sure",
        "closed_loop": {
            "model_type": ex.model_type,
            "states": ex.num_states,
            "choices": ex.num_choices,
            "configurations": ex.configurations,
            "property": ex.property,
            # The budget said before the exploration started, and its estimated cost.
            "max_configurations": most,
            "estimated_bytes": {"drn": drn_bytes, "memory": memory},
        },
        "files": {path: len(text.encode()) for path, text in texts},
    }
    if args.json:
        _print_json(doc)
        return 0
    con = _console()
    _say(
        con,
        f"closed loop of {args.model} (mode {args.mode}): a {ex.model_type} of "
        f"{ex.num_states:,} states ({ex.configurations:,} configurations); check it with "
        f"Storm's {ex.property}",
    )
    for path, text in texts:
        _say(con, f"  written to {path} ({len(text.encode()):,} bytes)")
    return 0


def _cmd_sweep(args: argparse.Namespace) -> int:
    from .sweep import check_out, csv_text, done_rows, load_sweep, run_sweep, write_table

    if args.address is not None and args.backend != "ray":
        raise _UsageError("argument --address: only with --backend ray")
    if args.resume and args.out is None:
        raise _UsageError("argument --resume: needs --out (the table to resume)")
    if args.out is not None:
        try:
            check_out(args.out)
        except SensynthError as e:
            raise _UsageError(f"argument --out: {e}") from None
    sweep = load_sweep(args.sweep)
    done = done_rows(sweep, args.out) if args.resume and args.out else {}

    def checkpoint(rows: list[dict[str, Any]]) -> None:
        if args.out is not None:
            write_table(args.out, sweep, rows)

    @contextmanager
    def progress_bar() -> Iterator[Callable[[Any], None] | None]:
        # Points done, failed and remaining on stderr (only when stderr is a terminal).
        if not sys.stderr.isatty():
            yield None
            return
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

        cols = (
            TextColumn("sweep"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("{task.fields[info]}"),
        )
        with Progress(*cols, console=_console(stderr=True), transient=True) as bar:
            task = bar.add_task("sweep", total=None, info="")

            def update(p: Any) -> None:
                info = f"{p.failed} failed, {p.remaining} remaining"
                bar.update(task, total=p.total, completed=p.done, info=info)

            yield update

    t0 = time.perf_counter()
    with progress_bar() as progress:
        rows = run_sweep(
            sweep,
            backend=args.backend,
            workers=args.workers,
            address=args.address,
            done=done,
            progress=progress,
            checkpoint=checkpoint,
        )
    wall = time.perf_counter() - t0
    if args.out is None:
        print(csv_text(sweep, rows), end="")
        return 0
    failed = sum(r["status"] != "ok" for r in rows)
    _say(
        _console(),
        f"{len(rows):,} points ({len(done):,} resumed, {failed:,} failed) in {_fmt(wall)} s "
        f"on {args.backend}; written to {args.out}",
    )
    return 0


# --------------------------------------------------------------------------------------------
# The parser.


def _cmd_exact(args: argparse.Namespace) -> int:
    from .exact import solve_exact

    if args.sensing_as_moves and args.no_sensing:
        raise _UsageError("argument --sensing-as-moves: there is no sensing (--no-sensing)")
    if args.mode is not None and args.objective == "almost-sure":
        raise _UsageError(
            "argument --mode: how sure winning is computed; --objective almost-sure does not "
            "compute it"
        )
    mode = "antichain" if args.mode is None else args.mode
    if args.max_antichain is not None and (mode != "antichain" or args.objective == "almost-sure"):
        why = "--mode explicit" if mode != "antichain" else "--objective almost-sure"
        raise _UsageError(
            f"argument --max-antichain: bounds the sure part's antichain, which {why} does "
            "not build"
        )
    max_antichain = args.max_antichain  # None: the default, where it applies
    game, sol, _ = _load_model(args)
    status = None
    if not args.json and sys.stderr.isatty():
        status = _console(stderr=True).status("solving exactly...", spinner="dots")
        status.start()

    def progress(phase: str, sets: int, antichain: int, seconds: float) -> bool:
        if status is not None:
            status.update(
                f"{phase}: {sets:,} knowledge sets, antichain {antichain:,}, {seconds:.0f} s"
            )
        return True

    try:
        r = solve_exact(
            game,
            sensing=not args.no_sensing,
            sensing_reduction=not args.sensing_as_moves,
            objective=args.objective,
            mode=mode,
            max_sets=args.max_sets,
            max_antichain=max_antichain,
            time_limit=args.time_limit,
            progress=progress,
        )
    finally:
        if status is not None:
            status.stop()
    doc = {"initial_winning": sol.initial_winning} | r.to_dict()
    if args.json:
        _print_json(doc)
        return 0
    from rich.table import Table

    con = _console()
    how = "without sensing"
    if r.sensing:
        how = "with sensing " + ("as observation" if r.sensing_reduced else "as moves")
    _say(con, f"exact partial-information solution of {args.model} ({how}, {r.mode})")
    if r.nature == "random":
        readings = {"adversarial": "as adversarial", "chance": "by chance"}
        said = ", ".join(f"{readings[v]} for {k.replace('_', '-')}" for k, v in r.nature_as.items())
        _say(con, f"random states: {said}")
    t = Table(show_header=False)
    complete_info = "winning with complete information"
    if r.nature == "random":
        complete_info += " (almost sure)"
    t.add_row(complete_info, _fmt(sol.initial_winning))
    sure_note = " (implied: not even almost sure)" if r.sure_implied else ""
    t.add_row("sure (deterministic, observation-based)", _fmt(r.sure) + sure_note)
    implied = " (implied by sure)" if r.almost_sure_implied else ""
    t.add_row("almost sure (randomised, observation-based)", _fmt(r.almost_sure) + implied)
    t.add_row("knowledge sets", _fmt(r.knowledge_sets))
    t.add_row("largest antichain", _fmt(r.antichain_max))
    t.add_row("complete", _fmt(r.complete))
    t.add_row("time (s)", _fmt(r.time_s))
    con.print(t)
    if not r.complete:
        answered = [
            k for k, v in (("sure", r.sure), ("almost sure", r.almost_sure)) if v is not None
        ]
        left = f"; answered: {', '.join(answered)}" if answered else ""
        _say(
            con,
            f"[yellow]incomplete: budget reached ({r.stopped}){left}; raise --max-sets, "
            "--max-antichain or --time-limit, or ask one --objective[/]",
        )
    return 0


# --------------------------------------------------------------------------------------------
# The parser.


class _UsageError(Exception):
    """Bad input found after parsing (reported like an argparse error, exit 2)."""


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line with a ``--help`` hint (exit 2)."""

    def error(self, message: str) -> NoReturn:
        message = _suggest(message)
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see `{self.prog} --help`)\n")


def _all_options() -> list[str]:
    names: set[str] = set()
    stack = [build_parser()]
    while stack:
        p = stack.pop()
        for a in p._actions:
            names.update(s for s in a.option_strings if s.startswith("--"))
            if isinstance(a, argparse._SubParsersAction):
                stack.extend(a.choices.values())
    return sorted(names)


def _suggest(message: str) -> str:
    """Add "did you mean ...?" to an "unrecognized arguments" message."""
    prefix = "unrecognized arguments: "
    if not message.startswith(prefix):
        return message
    flags = [w.split("=")[0] for w in message[len(prefix) :].split() if w.startswith("-")]
    known = _all_options()
    hints = {}
    for f in flags:
        close = difflib.get_close_matches(f, known, n=1, cutoff=0.6)
        if close:
            hints[f] = close[0]
    if not hints:
        return message
    if len(hints) == 1:
        return f"{message} (did you mean {next(iter(hints.values()))}?)"
    pairs = ", ".join(f"{v} for {k}" for k, v in hints.items())
    return f"{message} (did you mean {pairs}?)"


def _help(text: str, default: Any = None, minimum: Any = None, maximum: Any = None) -> str:
    extra = []
    if minimum is not None:
        extra.append(f"at least {minimum}")
    if maximum is not None:
        extra.append(f"at most {maximum}")
    if default is not None:
        extra.append(f"default: {default}")
    return text + (f" ({'; '.join(extra)})" if extra else "")


def _json_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print one JSON object instead of tables")


def _experiment_options(p: argparse.ArgumentParser, *, scenario_file: bool) -> None:
    def default(key: str, value: str) -> str:
        return f"the scenario's run.{key}, else {value}" if scenario_file else value

    p.add_argument(
        "--steps",
        type=_int_at_least(1),
        metavar="N",
        help=_help("steps to simulate", default("steps", "1000"), 1),
    )
    p.add_argument(
        "--seed",
        type=_int_at_least(0),
        metavar="N",
        help=_help("random seed", default("seed", "0"), 0),
    )
    p.add_argument(
        "--mode",
        choices=["paper", "rank", "greedy"],
        help=_help("progress mode", default("mode", "paper")),
    )
    p.add_argument(
        "--env",
        choices=["uniform", "adversarial"],
        help=_help("the Wumpus's policy", default("env", "uniform")),
    )
    p.add_argument(
        "--wumpus-moves",
        choices=["adversarial", "random"],
        help=_help(
            "how every Wumpus moves: chosen by the environment (sure winning) or uniformly at "
            "random (almost-sure winning); --env then drives only adversarial Wumpuses",
            "each Wumpus's moves in the scenario, else adversarial"
            if scenario_file
            else "adversarial",
        ),
    )
    p.add_argument(
        "--slip",
        type=_rate("the slip"),
        metavar="P",
        help=_help(
            "probability that a robot move ends in another free cell next to the aimed one "
            "(slippery moves: almost-sure winning)",
            "the scenario's robot.slip, else 0" if scenario_file else "0",
        ),
    )
    p.add_argument(
        "--risk",
        type=_rate("the risk"),
        metavar="DELTA",
        help=_help(
            "risk δ per decision of the noisy rule (noisy or late sensors only)",
            default("risk", "0.001"),
        )
        + "; in [0, 1)",
    )
    p.add_argument(
        "--false-positive",
        type=_rate("a false-positive rate"),
        metavar="P",
        help="every sensor's P(yes | the Wumpus is not there), in [0, 1) (default: the "
        "scenario's sensors.false_positive, else 0; per-sensor overrides are kept)",
    )
    p.add_argument(
        "--false-negative",
        type=_rate("a false-negative rate"),
        metavar="P",
        help="every sensor's P(no | the Wumpus is there), in [0, 1); with --false-positive "
        "below 1 in sum (default: the scenario's sensors.false_negative, else 0)",
    )
    p.add_argument(
        "--delay",
        type=_int_at_least(0, 64),
        metavar="D",
        help="rounds until every sensor's answer arrives, 0 to 64 (default: the scenario's "
        "sensors.delay, else 0)",
    )
    p.add_argument(
        "--reading-budget",
        type=_int_at_least(1, 2**32 - 1),
        metavar="N",
        help=_help(
            "most readings per decision of the noisy rule", default("reading_budget", "64"), 1
        ),
    )
    p.add_argument(
        "--plot",
        type=_plot_file,
        metavar="FILE.png",
        help="write the belief size over the first 100 steps to an image "
        "(.png, .pdf, .svg, .eps, .jpg, .tif, .webp)",
    )
    p.add_argument("--gif", type=_gif_file, metavar="FILE.gif", help="write an animation")
    p.add_argument(
        "--gif-steps",
        type=_int_at_least(1),
        metavar="N",
        help=_help("frames of the animation, at most the run's steps", 100, 1),
    )
    _replay_options(p)
    _json_option(p)
    _budget_options(p)


def _replay_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--html",
        type=_replay_file("html"),
        metavar="FILE.html",
        help="write the run as one self-contained interactive page (docs/replay.md)",
    )
    p.add_argument(
        "--trace",
        type=_replay_file("trace"),
        metavar="FILE.json",
        help="write the run's per-step trace as JSON, the page's data (docs/replay.md)",
    )


def _model_options(p: argparse.ArgumentParser) -> None:
    """The options of the field's model files (docs/storm.md)."""
    p.add_argument(
        "--constants",
        metavar="K=V,...",
        help="a PRISM/JANI model's undefined constants, as Storm takes them (N=6,RADIUS=2)",
    )
    p.add_argument(
        "--property",
        nargs="+",
        action=_PropertyAction,
        metavar=("PROP", "NAME"),
        help='the qualitative property, in Storm\'s syntax (Pmax=? [ "notbad" U "goal" ], '
        "Pmax=? [ F correct=1 ]), or a property file (drone.props: ';'-separated, // "
        'comments, "name": ...); then NAME, a property\'s name or index (0 is the first), '
        "picks one of several, as Storm's --prop does; default: the JANI file's only property",
    )
    p.add_argument(
        "--sensor",
        action="append",
        metavar="LABEL",
        help="a sensing action revealing whether LABEL holds (repeatable)",
    )
    for flag, what in (
        ("--target", "a target state of a Cassandra file (name or number; repeatable)"),
        ("--target-observation", "a target observation of a Cassandra file (repeatable)"),
        ("--avoid", "a state to avoid of a Cassandra file (repeatable)"),
        ("--avoid-observation", "an observation to avoid of a Cassandra file (repeatable)"),
    ):
        p.add_argument(
            flag,
            action="append",
            metavar="OBS" if "observation" in flag else "STATE",
            help=what + ', added to the file\'s own lines; labels "target" and "avoid"',
        )


class _PropertyAction(argparse.Action):
    """``--property PROP [NAME]``: at most two values."""

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,
        values: Any,
        option_string: str | None = None,
    ) -> None:
        if len(values) > 2:
            raise argparse.ArgumentError(
                self, f"expected a property (or property file) and at most a name, got {values}"
            )
        setattr(namespace, self.dest, list(values))


def _budget_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--max-states",
        type=_int_at_least(1),
        metavar="N",
        help=_help("budget on product states", "none", 1),
    )
    p.add_argument(
        "--max-memory",
        type=_gib,
        metavar="GIB",
        help="budget on memory in GiB (more than 0; default: 80%% of physical memory)",
    )


MODEL_HELP = (
    "a scenario (.toml), a game or arena file (.json), or a model file: PRISM (.nm, .pm, "
    ".prism, ...), JANI (.jani), DRN (.drn) through stormpy, Cassandra (.pomdp)"
)


def _verify_options(p: argparse.ArgumentParser, modes: list[str]) -> None:
    p.add_argument("model", type=_input_file, metavar="MODEL", help=MODEL_HELP)
    _model_options(p)
    p.add_argument("--mode", choices=modes, default="paper", help=_help("progress mode", "paper"))
    p.add_argument(
        "--max-configurations",
        type=_int_at_least(1),
        default=5_000_000,
        metavar="N",
        help=_help("budget on closed-loop configurations", "5,000,000", 1),
    )
    _budget_options(p)
    _json_option(p)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``sensynth`` command."""
    from . import __version__

    p = _Parser(
        prog="sensynth",
        description="Reactive synthesis with active sensing under partial observation.",
        epilog="Exit status: 0 done, 2 bad input (one line on stderr), 3 the model is not "
        "winnable (its initial belief holds losing states), 130 interrupted.",
        allow_abbrev=False,
    )
    p.add_argument("--version", action="version", version=f"sensynth {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    kw: dict[str, Any] = {"allow_abbrev": False}
    s = sub.add_parser(
        "solve", help="solve a game or arena file (JSON) with complete information", **kw
    )
    s.add_argument(
        "file",
        type=_input_file,
        metavar="GAME.json",
        help="a game or arena file (.json), or a model file: PRISM (.nm, .pm, .prism, ...), "
        "JANI (.jani), DRN (.drn) through stormpy, Cassandra (.pomdp)",
    )
    _model_options(s)
    s.add_argument(
        "--pgsolver",
        type=_output_file,
        metavar="OUT",
        help="also write the game in PGSolver format",
    )
    s.add_argument(
        "--value",
        action="store_true",
        help="also compute the value of every state (the best probability of the task, "
        "as certified intervals)",
    )
    s.add_argument(
        "--epsilon",
        type=_epsilon,
        metavar="E",
        help=_help("width of the value intervals (with --value)", "1e-6"),
    )
    _json_option(s)
    _budget_options(s)
    s.set_defaults(func=_cmd_solve)
    w = sub.add_parser("wumpus", help="the paper's Wumpus experiment (default scenario)", **kw)
    w.add_argument(
        "--size",
        type=_int_at_least(5, MAX_SIZE),
        default=7,
        metavar="N",
        help=_help("grid size N (an N×N grid)", 7, 5, MAX_SIZE),
    )
    _experiment_options(w, scenario_file=False)
    w.set_defaults(func=_cmd_wumpus)
    r = sub.add_parser("run", help="run a gridworld scenario file (TOML)", **kw)
    r.add_argument("scenario", type=_input_file, metavar="SCENARIO.toml", help="a scenario file")
    _experiment_options(r, scenario_file=True)
    r.set_defaults(func=_cmd_run)
    rp = sub.add_parser("replay", help="simulate any model into an HTML replay or a trace", **kw)
    rp.add_argument("model", type=_input_file, metavar="MODEL", help=MODEL_HELP)
    _model_options(rp)
    rp.add_argument(
        "--steps",
        type=_int_at_least(1),
        default=200,
        metavar="N",
        help=_help("steps to simulate", 200, 1),
    )
    rp.add_argument(
        "--seed", type=_int_at_least(0), default=0, metavar="N", help=_help("random seed", 0, 0)
    )
    rp.add_argument(
        "--mode",
        choices=["paper", "rank", "greedy"],
        default="paper",
        help=_help("progress mode", "paper"),
    )
    _replay_options(rp)
    _budget_options(rp)
    _json_option(rp)
    rp.set_defaults(func=_cmd_replay)
    v = sub.add_parser("verify", help="verify the composite controller exactly (closed loop)", **kw)
    _verify_options(v, ["paper", "rank", "greedy", "fixed", "all"])
    v.set_defaults(func=_cmd_verify)
    d = sub.add_parser(
        "sensors", help="find a small sensor set that keeps the controller correct", **kw
    )
    _verify_options(d, ["paper", "rank", "greedy"])
    d.add_argument(
        "--steps",
        type=_int_at_least(1),
        default=1000,
        metavar="N",
        help=_help("steps per simulation of the comparison", 1000, 1),
    )
    d.add_argument(
        "--seeds",
        type=_int_at_least(1, 10_000),
        default=5,
        metavar="N",
        help=_help("simulations per sensor set", 5, 1, "10,000"),
    )
    d.set_defaults(func=_cmd_sensors)
    x = sub.add_parser(
        "export", help="write the composite controller as a machine over beliefs", **kw
    )
    x.add_argument("model", type=_input_file, metavar="MODEL", help=MODEL_HELP)
    _model_options(x)
    x.add_argument(
        "--controller",
        type=_output_file,
        metavar="OUT.json",
        help="write the machine as JSON (the sensynth-controller format)",
    )
    x.add_argument(
        "--closed-loop",
        type=_output_file,
        metavar="OUT.drn",
        help="write the closed loop of the controller and the model in Storm's explicit DRN "
        "format (a DTMC, or an MDP where adversarial states remain; docs/storm.md)",
    )
    x.add_argument(
        "--python",
        type=_output_file,
        metavar="OUT.py",
        help="also write it as a standalone Python module (no sensynth, no numpy)",
    )
    x.add_argument(
        "--dot",
        type=_output_file,
        metavar="OUT.dot",
        help="also draw it in Graphviz DOT (a controller of at most 500 nodes)",
    )
    x.add_argument(
        "--mode",
        choices=["paper", "rank", "greedy", "exact"],
        default="paper",
        help=_help(
            "progress mode (exact: the exact almost-sure controller, --closed-loop only)", "paper"
        ),
    )
    x.add_argument(
        "--max-nodes",
        type=_int_at_least(1),
        metavar="N",
        help=_help(
            "budget on the controller's nodes (beliefs), for --controller and --closed-loop "
            "(not --mode exact)",
            f"{DEFAULT_MAX_NODES:,}",
            1,
        ),
    )
    x.add_argument(
        "--max-configurations",
        type=_int_at_least(1),
        metavar="N",
        help=_help(
            "budget on the closed loop's configurations (--closed-loop); --max-memory bounds "
            "it too, at about 2.8 kB per configuration",
            "1,000,000",
            1,
        ),
    )
    _budget_options(x)
    _json_option(x)
    x.set_defaults(func=_cmd_export)

    def seconds(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected a number of seconds, got {text!r}"
            ) from None
        if not math.isfinite(v) or v <= 0 or v >= 1e9:
            raise argparse.ArgumentTypeError(f"must be a positive number of seconds, got {text!r}")
        return v

    x = sub.add_parser(
        "exact", help="the exact partial-information solution (sure and almost sure)", **kw
    )
    x.add_argument("model", type=_input_file, metavar="MODEL", help=MODEL_HELP)
    _model_options(x)
    x.add_argument("--no-sensing", action="store_true", help="the system may not sense")
    x.add_argument(
        "--sensing-as-moves",
        action="store_true",
        help="keep sensing as moves of the knowledge game instead of solving with every "
        "informative sensor read before acting (same verdicts, far more knowledge sets)",
    )
    x.add_argument(
        "--objective",
        choices=["sure", "almost-sure", "both"],
        default="both",
        help=_help("what to decide", "both"),
    )
    x.add_argument(
        "--mode",
        choices=["antichain", "explicit"],
        help=_help("how sure winning is computed", "antichain"),
    )
    x.add_argument(
        "--max-sets",
        type=_int_at_least(1),
        default=2_000_000,
        metavar="N",
        help=_help("budget on knowledge sets", "2,000,000", 1),
    )
    x.add_argument(
        "--max-antichain",
        type=_int_at_least(1),
        metavar="N",
        help=_help(
            "budget on the largest antichain of the sure part (--mode antichain)",
            f"{DEFAULT_MAX_ANTICHAIN:,}",
            1,
        ),
    )
    x.add_argument(
        "--time-limit",
        type=seconds,
        metavar="S",
        help=_help("budget on time in seconds for the whole run (more than 0)", "none"),
    )
    _budget_options(x)
    _json_option(x)
    x.set_defaults(func=_cmd_exact)
    sw = sub.add_parser(
        "sweep", help="run a sweep file: a job over the product of axes (docs/sweeps.md)", **kw
    )
    sw.add_argument("sweep", type=_input_file, metavar="SWEEP.toml", help="a sweep file")
    sw.add_argument(
        "--backend",
        choices=["local", "ray"],
        default="local",
        help=_help("where the points run: a process pool or a Ray cluster", "local"),
    )
    sw.add_argument(
        "--address",
        metavar="ADDR",
        help="the Ray cluster's address (--backend ray; default: a local Ray instance)",
    )
    sw.add_argument(
        "--workers",
        type=_int_at_least(1, 4096),
        metavar="N",
        help=_help("worker processes", "the number of cores", 1, "4,096"),
    )
    sw.add_argument(
        "--out",
        type=_output_file,
        metavar="FILE.csv",
        help="write the table to FILE.csv or FILE.parquet (default: CSV on stdout)",
    )
    sw.add_argument(
        "--resume",
        action="store_true",
        help="skip the points already in --out with status ok",
    )
    sw.set_defaults(func=_cmd_sweep)
    return p


def _repeated(
    parser: argparse.ArgumentParser, argv: list[str], args: argparse.Namespace
) -> str | None:
    """A single-valued option given more than once (argparse keeps the last, silently)."""
    sub = next(
        (
            a.choices[args.command]
            for a in parser._actions
            if isinstance(a, argparse._SubParsersAction) and args.command in a.choices
        ),
        None,
    )
    if sub is None:
        return None
    single = {
        opt: a
        for a in sub._actions
        if not isinstance(a, (argparse._AppendAction, argparse._HelpAction))
        for opt in a.option_strings
    }
    seen: set[int] = set()
    for tok in argv:
        if tok == "--":
            break
        action = single.get(tok.split("=", 1)[0])
        if action is None:
            continue
        if id(action) in seen:
            return tok.split("=", 1)[0]
        seen.add(id(action))
    return None


def _input_of(args: argparse.Namespace) -> str | None:
    for key in ("file", "scenario", "model"):
        v = getattr(args, key, None)
        if isinstance(v, str):
            return v
    return None


def _budget_hint(e: BudgetError, args: argparse.Namespace) -> str:
    """The options that raise the budget ``e`` is about (the core names the budget only).

    ``--max-states`` when the user set it and the product's states are over it,
    ``--max-memory`` for a memory budget; nothing for the fixed limits (grid cells, sweep
    points, file sizes, 32-bit ids), which no option raises.
    """
    msg = str(e)
    options = []
    states = "number of product states" in msg or "(max_states)" in msg
    if getattr(args, "max_states", None) is not None and states:
        options.append("--max-states")
    if hasattr(args, "max_memory") and "memory budget" in msg:
        options.append("--max-memory")
    return f" (set with {', '.join(options)})" if options else ""


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``sensynth`` console script; returns the exit status."""
    from ._environment import check_environment

    try:
        # Importing the package left this check to the command (see sensynth._environment).
        check_environment()
    except SensynthError as e:
        print(f"sensynth: error: {_one_line(str(e))}", file=sys.stderr)
        return EXIT_BAD_INPUT
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # --help, --version and parse errors (already printed)
        return e.code if isinstance(e.code, int) else EXIT_BAD_INPUT
    twice = _repeated(parser, list(sys.argv[1:] if argv is None else argv), args)
    if twice is not None:
        prog = f"sensynth {args.command}"
        print(
            f"{prog}: error: argument {twice}: given more than once (only the last would count)"
            f" (see `{prog} --help`)",
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    try:
        return int(args.func(args))
    except _UsageError as e:
        prog = f"sensynth {args.command}"
        print(f"{prog}: error: {e} (see `{prog} --help`)", file=sys.stderr)
    except BudgetError as e:
        print(f"sensynth: error: {_one_line(str(e))}{_budget_hint(e, args)}", file=sys.stderr)
    except SensynthError as e:
        print(f"sensynth: error: {_one_line(str(e))}", file=sys.stderr)
    except UnicodeDecodeError as e:
        # The readers open models as UTF-8 text; a binary file fails while decoding.
        name = _input_of(args) or "input"
        print(
            f"sensynth: error: {name}: not a text file (byte {e.object[e.start]:#04x} at "
            f"offset {e.start} is not UTF-8)",
            file=sys.stderr,
        )
    except OSError as e:
        where = f"{e.filename}: " if e.filename else ""
        print(f"sensynth: error: {where}{_one_line(e.strerror or str(e))}", file=sys.stderr)
    except KeyboardInterrupt:
        print("sensynth: interrupted", file=sys.stderr)
        return 130
    return EXIT_BAD_INPUT


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
