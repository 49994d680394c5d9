"""A run as one self-contained interactive HTML page, and its per-step trace as JSON.

The page (:func:`to_html`, :func:`write_replay`) carries everything it needs: its CSS and
JavaScript (the static assets ``replay.css`` and ``replay.js`` of this package, inlined at
write time), and the trace, embedded as JSON in ``<script type="application/json"
id="sensynth-trace">``. A Content-Security-Policy meta tag forbids every network access
(``default-src 'none'``) and allows only the page's own inline script and style, by their
SHA-256 hashes, so the file opens offline from ``file://`` and cannot fetch anything.

The trace (:func:`build_trace`, the ``--trace FILE.json`` of the CLI) is ``{"steps": [...]}``
plus a header; each step holds the state *after* the step: the robot's cell, the Wumpus
cells, the belief (cells with weights, or states for a model without a grid), the sensor
asked and its answer, the action, the kind of move and its reason, and whether F was visited.
docs/replay.md states the format and the page's hooks (element ids, data attributes) as a
contract.

Belief weights (the ``weights`` of the header):

- ``"membership"`` (an adversarial environment, or noisy sensors): every cell or state the
  belief allows has weight 1; the belief is a set, not a distribution;
- ``"probability"`` (every environment move random): the Bayes filter of the run, started
  uniform on the initial belief, pushed through nature's probabilities and conditioned on
  each observation and sensing answer (the recorded belief is its support); a cell's weight is
  the probability that some Wumpus stands on it.

The winning region of the current knowledge (``winning`` of a step) is, on a grid, the set of
cells from which the robot wins whatever the belief's Wumpus placements are: the cells c such
that every state of the belief, with the robot moved to c, lies in Win₁. Without a grid it is
which of the belief's states lie in Win₁ (``in_win``).
"""

from __future__ import annotations

import base64
import hashlib
import html
import json
import stat
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import InvalidArgumentError, OutputError
from ..game import Game, Player
from ..output import atomic_write, check_target, together
from ..sim import ENVIRONMENT, SENSING, SYSTEM, SimulationResult
from ..solve import Solution, solve

if TYPE_CHECKING:
    from ..gridworld.domain import Gridworld
    from ..gridworld.experiment import ExperimentResult
    from ..gridworld.scenario import Scenario

#: The trace format's name and version (the header's ``format`` and ``version``).
FORMAT, VERSION = "sensynth-trace", 1
#: Most steps a replay or a trace holds: past it, cut the run with ``--steps``.
MAX_REPLAY_STEPS = 2000
#: Most grid cells drawn as a map (64 × 64); a larger world is shown as states.
MAX_GRID_CELLS = 64 * 64
#: Most belief states listed per step for a model without a grid (the size is always given).
MAX_LISTED_STATES = 200
#: Past this many (belief state, cell) pairs a step's winning overlay is not computed (null).
MAX_OVERLAY_PAIRS = 2_000_000
#: File name endings accepted for the page and the trace.
HTML_SUFFIXES, TRACE_SUFFIXES = (".html", ".htm"), (".json",)


@dataclass(frozen=True)
class _Source:
    """What a trace is built from: a run, its game and solution, and what is known of it."""

    sim: SimulationResult
    solution: Solution
    world: Gridworld | None
    name: str
    task: str | None
    mode: str | None
    env: str | None


def _source(
    result: SimulationResult | ExperimentResult,
    *,
    solution: Solution | None,
    scenario: Scenario | None,
    mode: str | None,
    label: str | None = None,
) -> _Source:
    if isinstance(result, SimulationResult):
        sim = result
        sol = solution if solution is not None else solve(sim.game)
        world = None if scenario is None else scenario.world
        name = "run" if scenario is None else scenario.name
        task = None if scenario is None else str(scenario.task)
        env = None if scenario is None else scenario.env
        mode = mode if mode is not None or scenario is None else scenario.mode
    else:
        from ..gridworld.experiment import ExperimentResult

        if not isinstance(result, ExperimentResult):
            raise InvalidArgumentError(
                "replay: expected a SimulationResult or an ExperimentResult, got "
                f"{type(result).__name__}"
            )
        if result.sim is None:
            raise InvalidArgumentError(
                f"replay: {result.scenario.name}: nothing was simulated (the initial belief "
                "is not winning)"
            )
        sim, sol = result.sim, result.solution
        sc = result.scenario
        world, name, task, env = sc.world, sc.name, str(sc.task), sc.env
        mode = mode if mode is not None else sc.mode
    if sim.belief_offsets is None or len(sim.belief_offsets) == 0:
        raise InvalidArgumentError("replay: run simulate(..., record_beliefs=True)")
    if sim.steps == 0:
        raise InvalidArgumentError("replay: the run has no steps")
    if sim.steps > MAX_REPLAY_STEPS:
        raise InvalidArgumentError(
            f"replay: the run has {sim.steps:,} steps, over the replay's limit of "
            f"{MAX_REPLAY_STEPS:,}; cut it with --steps {MAX_REPLAY_STEPS} (or fewer)"
        )
    if world is not None and world.width * world.height > MAX_GRID_CELLS:
        world = None  # drawn as states: an SVG of that many cells is too slow to step through
    return _Source(sim, sol, world, name if label is None else label, task, mode, env)


# --------------------------------------------------------------------------------------------
# Beliefs.


def _initial_belief(sim: SimulationResult) -> np.ndarray:
    game = sim.game
    init = game.initial
    return np.sort(init[game.obs[init] == game.obs[sim.initial_state]])


def _is_probabilistic(game: Game) -> bool:
    """Are the belief's weights probabilities (every environment move random, exact sensors)?"""
    owner = game.owner
    return (
        bool(game.has_random)
        and not bool(np.any(owner == int(Player.ENVIRONMENT)))
        and not game.is_noisy
    )


def _posteriors(sim: SimulationResult, beliefs: list[np.ndarray]) -> list[np.ndarray]:
    """The Bayes filter's weights over ``beliefs`` (initial, then after each step).

    A system move carries each state's weight to its successor under the action taken;
    nature's move splits it by the edges' probabilities; the result is conditioned on the
    recorded belief (the observation, or the sensing answer) and normalised.
    """
    game = sim.game
    offsets = game.offsets.astype(np.int64)
    _, act, dst = game.edges()
    prob = game.prob
    kinds = sim.kind.tolist()
    actions = sim.action.tolist()
    out = [np.full(len(beliefs[0]), 1.0 / max(len(beliefs[0]), 1))]
    for i in range(sim.steps):
        prev, w, now = beliefs[i], out[i], beliefs[i + 1]
        if kinds[i] == SENSING:
            succ, mass = prev, w
        else:
            lo, hi = offsets[prev], offsets[prev + 1]
            counts = hi - lo
            idx = np.repeat(lo - np.cumsum(counts) + counts, counts) + np.arange(counts.sum())
            mass = np.repeat(w, counts)
            if kinds[i] == SYSTEM:  # deterministic: the weight follows the action taken
                mass = np.where(act[idx] == actions[i], mass, 0.0)
            else:  # nature's move (``prob`` is 0 on every other transition)
                mass = mass * prob[idx]
            succ = dst[idx]
        acc = np.zeros(len(now))
        pos = np.searchsorted(now, succ)
        ok = (pos < len(now)) & (now[np.minimum(pos, len(now) - 1)] == succ)
        np.add.at(acc, pos[ok], mass[ok])
        total = acc.sum()
        out.append(acc / total if total > 0 else np.full(len(now), 1.0 / max(len(now), 1)))
    return out


def _round(v: float) -> float:
    return float(f"{v:.4g}")


# --------------------------------------------------------------------------------------------
# The grid view.


class _Grid:
    """Cells of states and the winning overlay on a gridworld."""

    def __init__(self, world: Gridworld, game: Game, solution: Solution) -> None:
        self.world, self.game = world, game
        self.win = np.asarray(solution.win, dtype=bool)
        self.arena_state = game.arena_state.astype(np.int64)
        self.dba_state = game.dba_state.astype(np.int64)
        self.num_dba = int(self.dba_state.max(initial=0)) + 1
        keys = self.arena_state * self.num_dba + self.dba_state
        self.order = np.argsort(keys, kind="stable")
        self.keys = keys[self.order]
        self.free = np.asarray(world.free_cells, dtype=np.int64)
        self.delta = self._automaton_table(game)

    def _automaton_table(self, game: Game) -> tuple[np.ndarray, np.ndarray] | None:
        """δ(h, L(s)) for every automaton state h and arena state s, as (letter of s, table).

        None for a game without its arena and automaton (the automaton state is then kept).
        """
        arena, aut = game.arena, game.automaton
        if arena is None or aut is None:
            return None
        labels = np.asarray(arena.labels, dtype=bool)
        props = list(arena.props)
        cols = [props.index(p) for p in aut.aps if p in props]
        bits = (labels[:, cols].astype(np.int64) << np.arange(len(cols), dtype=np.int64)).sum(1)
        letters, letter_of = np.unique(bits, return_inverse=True)
        names = [p for p in aut.aps if p in props]
        table = np.array(
            [
                [
                    aut.step(h, [names[i] for i in range(len(names)) if (int(b) >> i) & 1])
                    for b in letters
                ]
                for h in range(aut.num_states)
            ],
            dtype=np.int64,
        )
        return letter_of.astype(np.int64), table

    def robot_and_wumpus(self, q: int) -> tuple[list[int], list[list[int]]]:
        _, rc, wc = self.world.decode(np.array([self.arena_state[q]]))
        return [int(v) for v in rc[0]], [[int(a), int(b)] for a, b in wc[0].tolist()]

    def belief(self, states: np.ndarray, weights: np.ndarray | None) -> dict[str, Any]:
        """Cells any Wumpus may occupy, with their weight (1, or the probability)."""
        _, _, wc = self.world.decode(self.arena_state[states])
        n, k = wc.shape[0], wc.shape[1]
        flat = wc.reshape(-1, 2)
        cell_id = flat[:, 1] * self.world.width + flat[:, 0]
        owner = np.repeat(np.arange(n), k)
        # One count per (state, cell): two Wumpuses on one cell count once.
        pairs = np.unique(owner * (self.world.width * self.world.height) + cell_id)
        p_state, p_cell = np.divmod(pairs, self.world.width * self.world.height)
        cells = np.unique(p_cell)
        w: list[float]
        if weights is None:
            w = [1] * len(cells)
        else:
            acc = np.zeros(len(cells))
            np.add.at(acc, np.searchsorted(cells, p_cell), weights[p_state])
            w = [_round(float(v)) for v in acc]
        xy = [[int(c % self.world.width), int(c // self.world.width)] for c in cells.tolist()]
        return {"size": int(n), "cells": xy, "weights": w}

    def winning(self, states: np.ndarray) -> list[list[int]] | None:
        """Cells c such that every belief state, the robot arriving on c, lies in Win₁.

        For a belief state (s, h) the robot on c is the arena state s_c (same turn, same
        Wumpus cells) with the automaton state δ(h, L(s_c)): the task's progress as if the
        robot had just entered c. A pair the product never reaches is not winning.
        """
        world = self.world
        n_free = len(self.free)
        if len(states) * n_free > MAX_OVERLAY_PAIRS:
            return None
        k = world.num_configs
        a = self.arena_state[states]
        turn, w = a // (k * n_free), a % k
        cand = (turn[:, None] * n_free + np.arange(n_free)[None, :]) * k + w[:, None]
        h = np.broadcast_to(self.dba_state[states][:, None], cand.shape)
        if self.delta is not None:
            letter_of, table = self.delta
            h = table[h, letter_of[cand]]
        keys = cand * self.num_dba + h
        pos = np.searchsorted(self.keys, keys)
        found = self.keys[np.minimum(pos, len(self.keys) - 1)] == keys
        ids = self.order[np.minimum(pos, len(self.keys) - 1)]
        ok = found & self.win[ids]
        cells = self.free[np.all(ok, axis=0)]
        return [[int(x), int(y)] for x, y in cells.tolist()]


# --------------------------------------------------------------------------------------------
# The trace.


def _listed(
    game: Game, states: np.ndarray, weights: np.ndarray | None, win: np.ndarray
) -> dict[str, Any]:
    shown = states[:MAX_LISTED_STATES]
    out: dict[str, Any] = {
        "size": int(len(states)),
        "states": [game.state_name(int(q)) for q in shown],
        "weights": [1] * len(shown)
        if weights is None
        else [_round(float(v)) for v in weights[:MAX_LISTED_STATES]],
    }
    out["in_win"] = [bool(win[int(q)]) for q in shown]
    return out


def _mover(sim: SimulationResult) -> list[str]:
    """The move of each step: sensing, progress, fallback or environment."""
    kinds, fallback = sim.kind.tolist(), sim.fallback.tolist()
    names = {SENSING: "sensing", SYSTEM: "progress", ENVIRONMENT: "environment"}
    return [
        "fallback" if k == SYSTEM and f else names.get(k, "environment")
        for k, f in zip(kinds, fallback, strict=True)
    ]


def _sensing_depths(sim: SimulationResult) -> list[int | None]:
    """f_S's worst-case depth for each sensing step, from the run's sensing phases.

    A phase is a run of consecutive sensing steps; when the phases do not match the runs one
    to one (noisy or late sensors) the depth is not known (None).
    """
    kinds = sim.kind.tolist()
    runs: list[list[int]] = []
    for i, k in enumerate(kinds):
        if k == SENSING:
            if runs and runs[-1][-1] == i - 1:
                runs[-1].append(i)
            else:
                runs.append([i])
    out: list[int | None] = [None] * len(kinds)
    if len(runs) == len(sim.sensing_phases):
        for run, (depth, _) in zip(runs, sim.sensing_phases, strict=True):
            for j, i in enumerate(run):
                out[i] = max(depth - j, 1)
    return out


def _reason(
    move: str,
    mode: str | None,
    sensor: str | None,
    depth: int | None,
    support: list[str] | None,
    ranks: tuple[int, int] | None,
    noisy: bool = False,
) -> str:
    """One sentence: why the step's move was made (docs/replay.md, ``reason``)."""
    rank_text = (
        ""
        if ranks is None
        else (
            f"rank of the belief {ranks[0]}"
            if ranks[0] == ranks[1]
            else f"ranks of the belief {ranks[0]} to {ranks[1]}"
        )
    )
    f_p = "f_P" if mode is None else f"f_P ({mode})"
    if move == "sensing":
        more = "" if depth is None else f", at most {depth} sensing action"
        if depth is not None:
            more += f"{'s' if depth != 1 else ''} to go"
        if noisy:  # docs/noisy.md: the risk-bounded rule decides on the credible set
            return f"noisy rule: {f_p} undefined on the credible set; f_S asks {sensor}"
        return f"{f_p} undefined at the belief; f_S asks {sensor}{more}"
    if move == "progress":
        parts = [f"{f_p} defined on the credible set" if noisy else f"{f_p} defined at the belief"]
        if support is not None:
            parts.append(f"chosen from {{{', '.join(support)}}}")
        if rank_text:
            parts.append(rank_text)
        return "; ".join(parts)
    if move == "fallback":
        return "dead end: neither f_P nor f_S defined; a random allowed action"
    if move == "nature":
        return "nature's move, drawn by its probabilities"
    return "the environment's move"


def build_trace(
    result: SimulationResult | ExperimentResult,
    *,
    solution: Solution | None = None,
    scenario: Scenario | None = None,
    mode: str | None = None,
    name: str | None = None,
) -> dict[str, Any]:
    """The per-step trace of a run, as the JSON-ready document ``--trace`` writes.

    Args:
        result: A gridworld run (:func:`sensynth.gridworld.experiment.run`) or a simulation
            (:func:`sensynth.simulate` with ``record_beliefs=True``).
        solution: The run's solution (a simulation's is recomputed if omitted).
        scenario: The gridworld scenario of a simulation (its world gives the map).
        mode: The progress mode the run used (a scenario's by default), for the reasons.
        name: The run's name in the page (the scenario's, else ``"run"``), e.g. a file name.

    Returns:
        ``{"format", "version", "model", "summary", "initial", "steps"}`` (docs/replay.md).

    Raises:
        InvalidArgumentError: Nothing was simulated, beliefs were not recorded, or the run has
            more than :data:`MAX_REPLAY_STEPS` steps (the message says how to cut it).
    """
    src = _source(result, solution=solution, scenario=scenario, mode=mode, label=name)
    sim, sol, game = src.sim, src.solution, src.sim.game
    beliefs = [_initial_belief(sim)] + [np.asarray(sim.belief(i)) for i in range(sim.steps)]
    probabilistic = _is_probabilistic(game)
    weights: list[np.ndarray] | list[None] = (
        _posteriors(sim, beliefs) if probabilistic else [None] * len(beliefs)
    )
    win = np.asarray(sol.win, dtype=bool)
    rank = np.asarray(sol.rank, dtype=np.int64)
    grid = None if src.world is None else _Grid(src.world, game, sol)
    from ..planner import Planner

    # Only to ask f_P's support; building it checks that the solution belongs to the game.
    planner = Planner(game, sol, mode=src.mode or "paper", seed=0)

    def where(q: int, b: int) -> dict[str, Any]:
        states, w = beliefs[b], weights[b]
        if grid is not None:
            robot, wumpus = grid.robot_and_wumpus(q)
            return {
                "robot": robot,
                "wumpus": wumpus,
                "belief": grid.belief(states, w),
                "winning": grid.winning(states),
            }
        return {"state": game.state_name(q), "belief": _listed(game, states, w, win)}

    moves = _mover(sim)
    noisy = bool(game.is_noisy)
    depths = _sensing_depths(sim)
    owner = game.owner
    previous = [int(sim.initial_state), *sim.state.tolist()[:-1]]
    kinds, values = sim.kind.tolist(), sim.value.tolist()
    states, in_f = sim.state.tolist(), sim.in_f.tolist()
    names = sim.action_names()
    steps: list[dict[str, Any]] = []
    f_visits = 0
    for i in range(sim.steps):
        kind = kinds[i]
        sensor = names[i] if kind == SENSING else None
        before = beliefs[i]
        support = None
        ranks = None
        if kind == SYSTEM and moves[i] == "progress":
            if src.mode is not None and not noisy:
                support = planner.progress_support(before)
            r = rank[before]
            ranks = (int(r.min()), int(r.max())) if r.size else None
        visited = bool(in_f[i]) and kind != SENSING
        f_visits += visited
        step: dict[str, Any] = {
            "step": i,
            "kind": ("sensing", "system", "environment")[kind],
            "move": moves[i],
            "action": names[i],
            "sensor": sensor,
            "answer": None if sensor is None else bool(values[i]),
            "reason": _reason(
                "nature"
                if kind == ENVIRONMENT and owner[previous[i]] == Player.RANDOM
                else moves[i],
                src.mode,
                sensor,
                depths[i],
                support,
                ranks,
                noisy,
            ),
        }
        step |= where(int(states[i]), i + 1)
        step |= {"f_visited": visited, "f_visits": f_visits}
        steps.append(step)
    summary = sim.summary()
    for timing in ("mean_decision_us", "p99_decision_us"):
        summary.pop(timing)  # not reproducible: the trace is the same for the same seed
    summary = {k: (_round(v) if isinstance(v, float) else v) for k, v in summary.items()}
    model: dict[str, Any] = {
        "kind": "grid" if src.world is not None else "game",
        "name": src.name,
        "task": src.task,
        "mode": src.mode,
        "env": src.env,
        "semantics": sol.semantics,
        "weights": "probability" if probabilistic else "membership",
        "states": int(game.num_states),
    }
    if src.world is not None:
        world = src.world
        model["grid"] = {
            "width": world.width,
            "height": world.height,
            "obstacles": [list(c) for c in world.obstacles],
            "regions": {k: [list(c) for c in v] for k, v in sorted(world.regions.items())},
            "wumpus_regions": [[list(c) for c in w.region] for w in world.wumpuses],
        }
    return {
        "format": FORMAT,
        "version": VERSION,
        "model": model,
        "summary": summary,
        "initial": where(int(sim.initial_state), 0),
        "steps": steps,
    }


# --------------------------------------------------------------------------------------------
# The page.


def trace_json(trace: Mapping[str, Any]) -> str:
    r"""The trace as JSON text: what ``--trace`` writes and, byte for byte, what the page embeds.

    ``<``, ``>``, ``&``, U+2028 and U+2029 are written as ``\u`` escapes (the same JSON
    value), so the text can sit inside a ``<script>`` element as it is.
    """
    return _script_safe(
        json.dumps(trace, ensure_ascii=False, separators=(",", ":"), allow_nan=False)
    )


def _script_safe(text: str) -> str:
    """JSON text that can sit inside a ``<script>`` element and still parse the same.

    ``<``, ``>`` and ``&`` become JSON escapes (no ``</script>``, no ``<!--``); U+2028 and
    U+2029 too, for older parsers.
    """
    return (
        text.replace("<", "\\u003c")
        .replace(">", "\\u003e")
        .replace("&", "\\u0026")
        .replace("\u2028", "\\u2028")
        .replace("\u2029", "\\u2029")
    )


def _asset(name: str) -> str:
    return resources.files(__name__).joinpath(name).read_text(encoding="utf-8")


def _sha256(text: str) -> str:
    return "sha256-" + base64.b64encode(hashlib.sha256(text.encode("utf-8")).digest()).decode()


def _page(trace: Mapping[str, Any]) -> str:
    css, js = _asset("replay.css"), _asset("replay.js")
    template = _asset("replay.html")
    model = trace["model"]
    title = f"sensynth replay: {model['name']}"
    csp = (
        "default-src 'none'; "
        f"script-src '{_sha256(js)}'; style-src '{_sha256(css)}'; "
        "base-uri 'none'; form-action 'none'"
    )
    parts = {
        # Only quotes ' of the policy's own grammar: escaped as text, the attribute stays "-quoted.
        "CSP": html.escape(csp, quote=False).replace('"', "&quot;"),
        "TITLE": html.escape(title),
        "STYLE": css,
        "DATA": trace_json(trace),
        "SCRIPT": js,
    }
    # One pass over the template: a replaced part is never searched for another's marker.
    out: list[str] = []
    rest = template
    while True:
        start = rest.find("{{")
        if start < 0:
            out.append(rest)
            break
        end = rest.index("}}", start)
        out.append(rest[:start])
        out.append(parts[rest[start + 2 : end]])
        rest = rest[end + 2 :]
    return "".join(out)


def to_html(
    result: SimulationResult | ExperimentResult,
    path: str | Path | None = None,
    *,
    solution: Solution | None = None,
    scenario: Scenario | None = None,
    mode: str | None = None,
    name: str | None = None,
) -> str:
    """The replay page of a run; written atomically to ``path`` if given.

    Args:
        result: A gridworld run or a simulation with recorded beliefs.
        path: An ``.html`` file to write (atomically), or None.
        solution: The run's solution (a simulation's is recomputed if omitted).
        scenario: The gridworld scenario of a simulation (its world gives the map).
        mode: The progress mode the run used, for the reasons.
        name: The run's name in the page (the scenario's, else ``"run"``).

    Returns:
        The page, one self-contained HTML document.

    Raises:
        InvalidArgumentError: See :func:`build_trace`.
        OutputError: ``path`` cannot be written (see :func:`check_output`).
    """
    if path is not None:
        check_output(path, "html")
    page = _page(build_trace(result, solution=solution, scenario=scenario, mode=mode, name=name))
    if path is not None:
        atomic_write(path, lambda f: f.write(page), binary=False)
    return page


def iframe(page: str, *, height: int = 640) -> str:
    """The page inside a sandboxed ``<iframe srcdoc>`` (for a notebook's ``_repr_html_``)."""
    return (
        f'<iframe sandbox="allow-scripts" srcdoc="{html.escape(page, quote=True)}" '
        f'style="width: 100%; height: {int(height)}px; border: 0" '
        'title="sensynth replay"></iframe>'
    )


# --------------------------------------------------------------------------------------------
# For the command line.


def check_output(path: str | Path, what: str) -> Path:
    """Check a replay output path before any work starts; returns it as a Path.

    Args:
        path: The file.
        what: ``"html"`` (a page: ``.html`` or ``.htm``) or ``"trace"`` (``.json``).

    Raises:
        OutputError: A wrong name ending, a directory, a special file (a FIFO, a device:
            the page is a file to open later), or a directory that is missing or not
            writable; one line naming the path.
    """
    suffixes = HTML_SUFFIXES if what == "html" else TRACE_SUFFIXES
    p = Path(path)
    try:
        st = p.stat()
    except OSError:
        st = None
    if st is not None and not stat.S_ISREG(st.st_mode) and not stat.S_ISDIR(st.st_mode):
        raise OutputError(f"{p}: not a regular file (a replay is written to a file)")
    if p.suffix.lower() not in suffixes:
        kind = "the replay is an HTML page" if what == "html" else "the trace is JSON"
        raise OutputError(f"{path!s}: {kind}; name it *{suffixes[0]}")
    return check_target(p)


def check_replay_options(
    *,
    html: str | Path | None,
    trace: str | Path | None,
    steps: int,
    conflicts: Mapping[str, bool] | None = None,
) -> None:
    """Check ``--html`` and ``--trace`` against the other options, before any work starts.

    Args:
        html: The ``--html`` file, or None.
        trace: The ``--trace`` file, or None.
        steps: The steps the run will simulate.
        conflicts: Options given that leave no trace to show (option name -> given).

    Raises:
        InvalidArgumentError: An option without a trace, 0 steps, more steps than
            :data:`MAX_REPLAY_STEPS` (naming ``--steps``), or both outputs on one path.
        OutputError: An output path that cannot be written (:func:`check_output`).
    """
    given = [(o, v) for o, v in (("--html", html), ("--trace", trace)) if v is not None]
    if not given:
        return
    option = given[0][0]
    for other, on in (conflicts or {}).items():
        if on:
            raise InvalidArgumentError(
                f"argument {option}: {other} leaves no trace to show; drop one of them"
            )
    if steps < 1:
        raise InvalidArgumentError(
            f"argument {option}: the run has 0 steps; give --steps 1 or more"
        )
    if steps > MAX_REPLAY_STEPS:
        raise InvalidArgumentError(
            f"argument {option}: a replay holds at most {MAX_REPLAY_STEPS:,} steps, the run has "
            f"{steps:,}; give --steps {MAX_REPLAY_STEPS} or fewer"
        )
    if html is not None:
        check_output(html, "html")
    if trace is not None:
        check_output(trace, "trace")
    if html is not None and trace is not None and Path(html).resolve() == Path(trace).resolve():
        raise InvalidArgumentError(f"argument --trace: {trace} is also the --html file")


def write_replay(
    result: SimulationResult | ExperimentResult,
    *,
    html: str | Path | None = None,
    trace: str | Path | None = None,
    solution: Solution | None = None,
    scenario: Scenario | None = None,
    mode: str | None = None,
    name: str | None = None,
) -> dict[str, Any]:
    """Write a run's replay page and/or its trace, both or neither (atomically).

    Args:
        result: A gridworld run or a simulation with recorded beliefs.
        html: The page (``.html``), or None.
        trace: The trace (``.json``), or None.
        solution: The run's solution (a simulation's is recomputed if omitted).
        scenario: The gridworld scenario of a simulation (its world gives the map).
        mode: The progress mode the run used, for the reasons.
        name: The run's name in the page (the scenario's, else ``"run"``).

    Returns:
        The trace written (and embedded in the page).

    Raises:
        InvalidArgumentError: See :func:`build_trace`.
        OutputError: A file cannot be written (neither is then left behind).
    """
    for path, what in ((html, "html"), (trace, "trace")):
        if path is not None:
            check_output(path, what)
    doc = build_trace(result, solution=solution, scenario=scenario, mode=mode, name=name)
    with together():
        if trace is not None:
            text = trace_json(doc)
            atomic_write(trace, lambda f: f.write(text), binary=False)
        if html is not None:
            page = _page(doc)
            atomic_write(html, lambda f: f.write(page), binary=False)
    return doc


__all__ = [
    "FORMAT",
    "MAX_GRID_CELLS",
    "MAX_REPLAY_STEPS",
    "VERSION",
    "build_trace",
    "check_output",
    "check_replay_options",
    "iframe",
    "to_html",
    "trace_json",
    "write_replay",
]
