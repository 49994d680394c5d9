"""sensynth benchmark suite: one command, one report (docs/benchmarks.md).

    python bench/run.py            # the full suite
    python bench/run.py --quick    # CI-sized, under two minutes
    python bench/run.py --cases wumpus7 random1e6

Every case runs in a fresh worker process, so its peak RSS is its own. Times are medians over
repeats; peers (the pure-Python reference solver of the tests, Spot's solve_parity_game on
the same game built through Spot's Python API) run in the same worker, side by side, and are
reported as ratios because this machine is shared and noisy. Peers are skipped past a size
cap, with a note.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

REF_MAX_STATES = 60_000  # the Python reference is O(n·m) with Python loops
SPOT_MAX_EDGES = 6_000_000  # Spot's arena is built edge by edge from Python
AGREE_MAX_STATES = 30_000_000  # both product representations are built for the `agrees` check
PY_LOOP_MAX_STATES = 5_000_000  # the Python-driven planner loop copies per-state arrays
BASELINE = ROOT / "bench" / "baseline-c6612d3.md"  # the report before the implicit product

# Winnable layouts. The Wumpus roaming the square around r2 (`region="square"`, the former
# flagship 32×32 and 64×64 cases) wins for the environment everywhere, and so do thicker
# rings (measured at 16×16: borders of 2, 3 or 4 cells give an empty Win₁): the Wumpus
# shadows the robot along the inside of the ring and meets it in the crossing. One cell
# wide rings are winnable whatever the number of Wumpuses on them (each on its own arc),
# so the scale comes from the joint positions of several Wumpuses: 16×16 and 32×32 use the
# default ring (side N/2) with 3 and 2 Wumpuses; 64×64 keeps the 32×32 ring (side 16) with
# 2 Wumpuses, 128×128 a ring of side 12 with 2 (47.6M states).

# name: (kind, parameters, quick?)
CASES: dict[str, tuple[str, dict[str, Any], bool]] = {
    "wumpus7": ("wumpus", {"size": 7, "region": "ring"}, True),
    "wumpus7-full": ("wumpus", {"size": 7, "region": "full"}, True),
    "wumpus7-2w": ("wumpus", {"size": 7, "region": "ring", "wumpuses": 2}, True),
    "wumpus7-3w": ("wumpus", {"size": 7, "region": "ring", "wumpuses": 3}, True),
    "wumpus16": ("wumpus", {"size": 16, "region": "square"}, True),
    "wumpus16-full": ("wumpus", {"size": 16, "region": "full"}, False),
    "wumpus16-2w": ("wumpus", {"size": 16, "region": "ring", "wumpuses": 2}, False),
    "wumpus16-3w": ("wumpus", {"size": 16, "region": "ring", "wumpuses": 3}, False),
    "wumpus32": ("wumpus", {"size": 32, "region": "square"}, False),
    "wumpus32-full": ("wumpus", {"size": 32, "region": "full"}, False),
    "wumpus64": ("wumpus", {"size": 64, "region": "square"}, False),
    "win16": ("wumpus", {"size": 16, "region": "ring", "wumpuses": 3}, True),
    "win32": ("wumpus", {"size": 32, "region": "ring", "wumpuses": 2}, False),
    "win64": ("wumpus", {"size": 64, "ring": 16, "wumpuses": 2}, False),
    "win128": ("wumpus", {"size": 128, "ring": 12, "wumpuses": 2}, False),
    "random1e4": ("random", {"n": 10_000}, True),
    "random1e5": ("random", {"n": 100_000}, True),
    "random1e6": ("random", {"n": 1_000_000}, True),
    "random1e7": ("random", {"n": 10_000_000}, False),
    "random1e6-sys70": ("random", {"n": 1_000_000, "sys": 0.7, "acc": 0.1}, True),
    "random1e7-sys70": ("random", {"n": 10_000_000, "sys": 0.7, "acc": 0.1}, False),
    "planner7": ("planner", {"size": 7, "region": "ring", "steps": 1000}, True),
    "planner7-adversarial": (
        "planner",
        {"size": 7, "region": "ring", "steps": 1000, "env": "adversarial"},
        True,
    ),
    "planner7-3w": ("planner", {"size": 7, "region": "ring", "wumpuses": 3, "steps": 1000}, False),
    "planner16": ("planner", {"size": 16, "region": "ring", "steps": 1000}, False),
    "planner16-3w": (
        "planner",
        {"size": 16, "region": "ring", "wumpuses": 3, "steps": 1000},
        False,
    ),
    "planner32": ("planner", {"size": 32, "region": "ring", "steps": 1000}, False),
    "planner64": ("planner", {"size": 64, "region": "ring", "steps": 1000}, False),
    "planner-win16": (
        "planner",
        {"size": 16, "region": "ring", "wumpuses": 3, "steps": 1000},
        True,
    ),
    "planner-win32": (
        "planner",
        {"size": 32, "region": "ring", "wumpuses": 2, "steps": 1000, "modes": ["paper"]},
        False,
    ),
    "planner-win64": (
        "planner",
        {"size": 64, "ring": 16, "wumpuses": 2, "steps": 1000, "modes": ["paper"]},
        False,
    ),
    "planner-win128": (
        "planner",
        {"size": 128, "ring": 12, "wumpuses": 2, "steps": 1000, "modes": ["paper"]},
        False,
    ),
}

#: Cases labelled as losing layouts in the report (Win₁ is empty or misses q₀ by design).
LOSING = {
    "wumpus7-full": "losing: the Wumpus may enter every cell but the goals",
    "wumpus16": "losing: the Wumpus roams r2's square",
    "wumpus16-full": "losing: the Wumpus may enter every cell but the goals",
    "wumpus32": "losing: the Wumpus roams r2's square",
    "wumpus32-full": "losing: the Wumpus may enter every cell but the goals",
    "wumpus64": "losing: the Wumpus roams r2's square",
}


def ring_scenario(size: int, side: int, wumpuses: int):
    """The default scenario on a ``size``×``size`` grid with ``wumpuses`` Wumpuses, each on
    its own arc of the ring of ``side`` cells a side centred on r2 (perimeter order)."""
    from dataclasses import replace

    from sensynth.gridworld import Scenario
    from sensynth.gridworld.domain import Wumpus

    sc = Scenario.default(size)
    a = size // 2 - side // 2
    b = a + side - 1
    cells = (
        [(x, a) for x in range(a, b + 1)]
        + [(b, y) for y in range(a + 1, b + 1)]
        + [(x, b) for x in range(b - 1, a - 1, -1)]
        + [(a, y) for y in range(b - 1, a, -1)]
    )
    cut = [len(cells) * i // wumpuses for i in range(wumpuses + 1)]
    parts = tuple(Wumpus(tuple(cells[cut[i] : cut[i + 1]])) for i in range(wumpuses))
    world = replace(sc.world, wumpuses=parts)
    return replace(sc, name=f"wumpus{size}-ring{side}-{wumpuses}w", world=world, source=None)


def scenario_for(params: dict[str, Any]):
    """The scenario of a Wumpus or planner case."""
    from sensynth.gridworld import Scenario

    if "ring" in params:
        return ring_scenario(params["size"], params["ring"], params.get("wumpuses", 1))
    return Scenario.default(
        params["size"], region=params["region"], wumpuses=params.get("wumpuses", 1)
    )


def median_time(fn: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


def random_arrays(
    n: int, seed: int = 0, sys: float | None = None, acc: float = 0.05
) -> dict[str, Any]:
    """The arguments of ``Game.explicit`` for a random game of out-degree 4 (see
    :func:`random_game`), generated with numpy."""
    rng = np.random.default_rng(seed)
    deg = 4
    if sys is None:
        owner = rng.integers(1, 3, size=n).astype(np.uint8)
    else:
        owner = np.where(rng.random(n) < sys, 1, 2).astype(np.uint8)
    src = np.repeat(np.arange(n, dtype=np.uint32), deg)
    act = np.tile(np.arange(deg, dtype=np.uint32), n)
    dst = rng.integers(0, n, size=n * deg).astype(np.uint32)
    return dict(
        owner=owner,
        accepting=rng.random(n) < acc,
        src=src,
        action=act,
        dst=dst,
        sys_actions=["a", "b", "c", "d"],
        env_actions=["w", "x", "y", "z"],
        initial=[0],
    )


def random_game(n: int, seed: int = 0, sys: float | None = None, acc: float = 0.05):
    """A random game of out-degree 4; ``sys`` is the fraction of system states (owners
    uniform when None, as in the cases of record), ``acc`` that of accepting states."""
    import sensynth as ss

    return ss.Game.explicit(**random_arrays(n, seed, sys, acc))


def reachable(game, roots) -> np.ndarray:
    off = game.offsets.astype(np.int64)
    _, _, dst = game.edges()
    seen = np.zeros(game.num_states, dtype=bool)
    frontier = np.unique(np.asarray(roots, dtype=np.int64))
    seen[frontier] = True
    while frontier.size:
        starts, counts = off[frontier], off[frontier + 1] - off[frontier]
        total = int(counts.sum())
        if total == 0:
            break
        idx = np.repeat(starts - np.concatenate([[0], np.cumsum(counts)[:-1]]), counts) + np.arange(
            total
        )
        nxt = np.unique(dst[idx])
        nxt = nxt[~seen[nxt]]
        seen[nxt] = True
        frontier = nxt.astype(np.int64)
    return seen


def spot_peer(game, sol) -> dict[str, Any]:
    if game.num_edges > SPOT_MAX_EDGES:
        return {"spot_note": f"skipped: {game.num_edges} edges > cap {SPOT_MAX_EDGES}"}
    import spot
    from spot import buddy

    src, _, dst = game.edges()
    t0 = time.perf_counter()
    a = spot.make_twa_graph(spot.make_bdd_dict())
    n = game.num_states
    a.new_states(n + 2)  # two sinks for dead ends, as in the PGSolver export
    acc = game.accepting
    deg = np.diff(game.offsets)
    sys_sink, env_sink = n, n + 1
    new_edge = a.new_edge
    t = buddy.bddtrue
    for s, d in zip(src.tolist(), dst.tolist()):
        new_edge(s, d, t, [0] if acc[s] else [])
    doomed = game.doomed
    for s in np.flatnonzero(deg == 0).tolist():
        lost = game.owner[s] == 1 or doomed[s]  # doomed states are lost whoever owns them
        new_edge(s, sys_sink if lost else env_sink, t, [0] if acc[s] else [])
    new_edge(sys_sink, sys_sink, t, [])
    new_edge(env_sink, env_sink, t, [0])
    a.set_init_state(int(game.initial[0]))
    a.set_acceptance(spot.acc_cond(1, spot.acc_code.parity_max_even(1)))
    spot.set_state_players(a, [bool(o == 1) for o in game.owner.tolist()] + [True, True])
    build = time.perf_counter() - t0
    t1 = time.perf_counter()
    spot.solve_parity_game(a)
    solve_s = time.perf_counter() - t1
    w = np.array(spot.get_state_winners(a), dtype=bool)[:n]
    reach = reachable(game, [int(game.initial[0])])
    agree = bool(np.array_equal(w[reach], sol.win[reach]))
    return {"spot_solve_s": solve_s, "spot_build_s": build, "spot_agrees": agree}


def reference_peer(game, sol) -> dict[str, Any]:
    if game.num_states > REF_MAX_STATES:
        return {"ref_note": f"skipped: {game.num_states} states > cap {REF_MAX_STATES}"}
    from reference import buchi_win, ref_game_of

    n = game.num_states
    rg = ref_game_of(game)
    t = time.perf_counter()
    win = buchi_win(rg)
    ref_s = time.perf_counter() - t
    return {"ref_solve_s": ref_s, "ref_agrees": win - {n} == set(np.flatnonzero(sol.win).tolist())}


def python_loop_us(game, sol, steps: int = 3000) -> float:
    """Mean time of one planner call (decide, sensed, acted, env_moved) driven from Python,
    the world simulated in Python too, after a first pass fills the sensing cache."""
    import sensynth as ss

    rng = np.random.default_rng(0)
    truth = {n: game.sensor_truth(n) for n in game.sensor_names}
    obs = game.obs
    planner = ss.Planner(game, sol, seed=0)
    total_calls, total_s = 0, 0.0
    for rep in range(2):
        q = int(game.initial[0])
        planner.reset(state=q)
        calls = 0
        t = time.perf_counter()
        for _ in range(steps):
            if game.owner[q] == 1:
                d = planner.decide()
                calls += 1
                if isinstance(d, ss.Sense):
                    planner.sensed(d.sensor, bool(truth[d.sensor][q]))
                    calls += 1
                    continue
                q = game.successor(q, d.action)
                planner.acted(d.action, int(obs[q]))
            else:
                acts = game.action_names(q)
                q = game.successor(q, acts[rng.integers(len(acts))])
                planner.env_moved(int(obs[q]))
            calls += 1
        if rep == 1:
            total_calls, total_s = calls, time.perf_counter() - t
    return 1e6 * total_s / total_calls


def run_case(
    name: str, repeat: int, pg_out: str | None = None, peers: bool = True
) -> dict[str, Any]:
    import sensynth as ss
    from sensynth.gridworld.experiment import environment_for

    kind, params, _ = CASES[name]
    out: dict[str, Any] = {"case": name, "kind": kind}
    if kind == "random":
        # `build` is Game.explicit from arrays already in memory (what Oink's parse of the
        # same game from a file compares with), not the numpy generation of the arrays.
        arrays = random_arrays(params["n"], sys=params.get("sys"), acc=params.get("acc", 0.05))
        build_s, game = median_time(
            lambda: ss.Game.explicit(**arrays), 1 if params["n"] >= 10**7 else repeat
        )
        del arrays
    else:
        sc = scenario_for(params)

        def build():
            return scenario_for(params).game()

        build_s, game = median_time(build, 1 if params["size"] >= 64 else repeat)
    solve_s, sol = median_time(lambda: ss.solve(game), 1 if game.num_states > 5 * 10**6 else repeat)
    win = sol.win
    out.update(
        states=game.num_states,
        edges=game.num_edges,
        build_s=build_s,
        solve_s=solve_s,
        bytes_per_edge=game.core.heap_bytes / max(1, game.num_edges),
        implicit=sol.core.implicit_product,
        initial_winning=sol.initial_winning,
        win_fraction=float(np.count_nonzero(win)) / max(1, game.num_states),
        verified=sol.certify() is None if game.num_states < 3 * 10**6 else None,
    )
    del win
    if kind == "planner":
        sc = sc.with_options(steps=params["steps"], env=params.get("env", "uniform"))
        modes = params.get("modes", ["paper", "rank", "greedy"])
        if game.num_states <= PY_LOOP_MAX_STATES:
            out["python_call_us"] = python_loop_us(game, sol)
        for mode in modes:
            r = ss.simulate(
                game, sol, steps=sc.steps, seed=0, mode=mode, env=environment_for(sc, game)
            )
            s = r.summary()
            out[mode] = {
                k: s[k]
                for k in (
                    "mean_decision_us",
                    "p99_decision_us",
                    "sensing_actions",
                    "f_visits",
                    "max_belief",
                    "dead_ends",
                )
            }
            t = time.perf_counter()
            ss.simulate(game, sol, steps=sc.steps, seed=0, mode=mode, env=environment_for(sc, game))
            out[mode]["run_s"] = time.perf_counter() - t
    elif peers:
        out.update(reference_peer(game, sol))
        out.update(spot_peer(game, sol))
    out["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    if pg_out and kind != "planner" and game.num_edges <= OINK_MAX_EDGES:
        # For the Oink peer (after the peak RSS: the text is not the case's memory).
        game.to_pgsolver(pg_out)
        np.save(pg_out + ".win.npy", sol.win)
    out["load"] = os.getloadavg()[0]
    return out


OINK_MAX_EDGES = 150_000_000  # the PGSolver text of win128 would take 2 GB
#: Oink's configurations tried on every case; the best by Oink's own total solving time
#: (which includes its preprocessing) is reported.
OINK_CONFIGS: dict[str, list[str]] = {
    "zlk": ["--zlk"],
    "zlk -w 2": ["--zlk", "-w", "2"],
    "zlkpp-std --no": ["--zlkpp-std", "--no"],
    "npp --no": ["--npp", "--no"],
    "fpj": ["--fpj"],
}
OINK_TIMEOUT_S = 300


def oink_once(oink: str, flags: list[str], pg: str, sol: str | None) -> dict[str, float]:
    """One fresh Oink process on the PGSolver file ``pg``: its parse and total solving time
    (its own report), the solution written to ``sol`` if given."""
    import re

    cmd = [oink, *flags, pg] + ([sol] if sol else [])
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=OINK_TIMEOUT_S)
    text = p.stdout + p.stderr
    got = {
        key: float(m.group(1))
        for key, pat in (
            ("parse", r"parsing took ([0-9.]+) sec"),
            ("solve", r"total solving time: ([0-9.]+) sec"),
        )
        if (m := re.search(pat, text))
    }
    if p.returncode != 0 or len(got) != 2:
        raise RuntimeError(f"{' '.join(cmd)} failed ({p.returncode}):\n{text[-2000:]}")
    return got


def oink_win(sol: str, n: int) -> np.ndarray:
    """Win₁ from an Oink solution file: the nodes below ``n`` that Even (the system) wins."""
    win = np.zeros(n, dtype=bool)
    with open(sol) as f:
        next(f)
        for line in f:
            node, winner = line.split(None, 2)[:2]
            q = int(node)
            if q < n and winner.rstrip(";") == "0":
                win[q] = True
    return win


def agree_case(name: str) -> dict[str, Any]:
    """Build the case's product both ways (edge arrays stored, and implicit) and compare the
    two solutions: Win₁, ranks, WS and allow must be identical (run in its own worker, after
    the measurement, so that the second game does not count in the case's peak memory)."""
    import sensynth as ss

    kind, params, _ = CASES[name]
    if kind == "random":
        return {"agrees": None, "agrees_note": "not a product"}
    sols = {}
    for mode in ("implicit", "explicit"):
        os.environ["SENSYNTH_PRODUCT"] = mode
        g = scenario_for(params).game()
        if g.num_states > AGREE_MAX_STATES:
            return {"agrees": None, "agrees_note": f"skipped: {g.num_states:,} states > cap"}
        sol = ss.solve(g)
        assert sol.core.implicit_product == (mode == "implicit")
        sols[mode] = (sol.win, sol.rank, sol.strategy, sol.allowed)
        del g, sol
    same = all(np.array_equal(a, b) for a, b in zip(sols["explicit"], sols["implicit"]))
    return {"agrees": bool(same)}


def baseline_rows(path: Path) -> dict[str, dict[str, float]]:
    """Build, solve and peak RSS of every game of a former report (its Games table)."""
    if not path.exists():
        return {}
    out: dict[str, dict[str, float]] = {}
    lines = path.read_text().splitlines()
    head: list[str] | None = None
    for ln in lines:
        if ln.startswith("## ") and ln != "## Games" and head is not None:
            break
        if not ln.startswith("| "):
            continue
        cells = [c.strip() for c in ln.strip("|").split("|")]
        if head is None:
            if cells[0] == "case" and "build (s)" in cells:
                head = cells
            continue
        if cells[0] == "---":
            continue
        r = dict(zip(head, cells))
        try:
            out[r["case"]] = {
                "build": float(r["build (s)"]),
                "solve": float(r["solve (s)"]),
                "rss": float(r["peak RSS (MB)"]),
            }
        except (KeyError, ValueError):
            continue
    return out


GAME_COLUMNS = [
    "case",
    "states",
    "edges",
    "build (s)",
    "solve (s)",
    "bytes/edge",
    "peak RSS (MB)",
    "reference (s)",
    "×ref",
    "Spot solve (s)",
    "×Spot",
    "Oink best",
    "Oink parse (s)",
    "Oink solve (s)",
    "×Oink",
    "build ÷ Oink parse",
    "agree",
    "Win₁ ∋ q₀",
    "Win₁ %",
    "edges",
    "agrees",
    "build+solve ×base",
    "RSS ×base",
    "load",
    "note",
]
PLANNER_COLUMNS = [
    "case",
    "states",
    "mode",
    "mean decision (µs)",
    "p99 decision (µs)",
    "run (s)",
    "sensing actions",
    "F visits",
    "max belief",
    "dead ends",
    "Python call (µs)",
]


def row(cells: list[str]) -> str:
    return "| " + " | ".join(cells) + " |"


def fmt(v: Any, digits: int = 4) -> str:
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    return str(v)


def spread(r: dict[str, Any], value: Callable[[dict[str, Any]], float]) -> list[float]:
    """``value`` of every run of the row ``r`` (the row itself for a single run)."""
    return [value(x) for x in r.get("runs") or [r]]


def fmt_runs(vals: list[float], digits: int = 4) -> str:
    """A median with its min and max over the runs."""
    m = statistics.median(vals)
    if len(vals) < 2:
        return fmt(m, digits)
    return f"{fmt(m, digits)} ({fmt(min(vals), 3)}–{fmt(max(vals), 3)})"


def oink_pairs(r: dict[str, Any]) -> list[tuple[dict[str, Any], dict[str, float]]]:
    """Each sensynth run with the Oink run (best configuration) that followed it."""
    return list(zip(r.get("runs") or [r], r.get("oink_runs") or []))


def report(rows: list[dict[str, Any]], args: argparse.Namespace, elapsed: float) -> str:
    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True
    ).stdout.strip()
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30
    cmd = (
        "python bench/run.py"
        + (" --quick" if args.quick else "")
        + (f" --cases {' '.join(args.cases)}" if args.cases else "")
        + (f" --runs {args.runs}" if args.runs != 3 else "")
        + (" --oink PATH" if args.oink else "")
    )
    loads = [x["load"] for r in rows for x in r.get("runs") or [r] if "load" in x]
    lines = [
        "# Benchmarks",
        "",
        f"Produced by `{cmd}` at commit `{commit}` on {cpu}, {os.cpu_count()} cores, "
        f"{mem:.0f} GiB, Python {platform.python_version()}; {elapsed:.0f} s in all; load "
        "average (1 min) "
        + (f"{min(loads):.1f}–{max(loads):.1f} over the runs" if loads else "not recorded")
        + f" (the `load` column: the median of the case's runs). Each case ran {args.runs} "
        "time(s), one fresh worker process per run, the runs one after the other; a figure is "
        "the median of the runs with their min–max in parentheses, each run's figure itself "
        "the median over repeats inside its worker. The reference and Spot ran in the same "
        "process, side by side. Oink (trolando/oink, built as below; the project ships none of "
        "it) ran on the same game exported to PGSolver, every configuration of "
        f"{', '.join(f'`{c}`' for c in OINK_CONFIGS)} in a fresh process right after each "
        "sensynth run, so that both see the same load; `Oink best` is the configuration with "
        "the least median total solving time (Oink's own figure, which includes its "
        "preprocessing), `Oink parse` its parse of the text file, `×Oink` Oink's solve / "
        "sensynth's, `build ÷ Oink parse` sensynth's build / Oink's parse (below 1: sensynth "
        "builds faster), and `agree` includes Oink's Win₁. "
        "`build` is the arena plus product (Wumpus) or `Game.explicit` from numpy arrays "
        "already in memory (random: the numpy generation of the arrays is not counted); "
        "`solve` is the Büchi solve alone. Ratios are peer time / "
        "sensynth time (higher is better for sensynth). `edges` says how the product keeps its "
        "edges: `stored` (CSR and reverse index) or `implicit` (computed from the arena and the "
        "automaton, docs/scale.md); `agrees` is whether the other representation, built and "
        "solved in a separate worker, gives an identical Win₁, ranks, WS and allow. "
        "`×base` columns are the figure of the report before the implicit product "
        f"(`{BASELINE.relative_to(ROOT)}`, same machine) divided by today's: above 1 is faster "
        "or smaller now. The machine is shared with other jobs, so single timings move by up "
        "to 2× between runs.",
        "",
        "## Games",
        "",
        row(GAME_COLUMNS),
        row(["---"] * len(GAME_COLUMNS)),
    ]
    base = baseline_rows(BASELINE)
    for r in rows:
        if r["kind"] == "planner":
            continue
        b = base.get(r["case"])
        ref = r.get("ref_solve_s")
        sp = r.get("spot_solve_s")
        ok = r.get("oink_solve_s")
        pairs = oink_pairs(r)
        agree = [
            x
            for x in (r.get("ref_agrees"), r.get("spot_agrees"), r.get("oink_agrees"))
            if x is not None
        ]
        lines.append(
            row(
                [
                    r["case"],
                    f"{r['states']:,}",
                    f"{r['edges']:,}",
                    fmt_runs(spread(r, lambda x: x["build_s"])),
                    fmt_runs(spread(r, lambda x: x["solve_s"])),
                    f"{r['bytes_per_edge']:.1f}",
                    f"{r['peak_rss_mb']:.0f}",
                    fmt(ref) if ref else r.get("ref_note", "—"),
                    fmt(ref / r["solve_s"], 3) if ref else "—",
                    fmt(sp) if sp else r.get("spot_note", "—"),
                    fmt(sp / r["solve_s"], 3) if sp else "—",
                    r.get("oink_config", r.get("oink_note", "—")),
                    fmt_runs([o["parse"] for _, o in pairs]) if ok else "—",
                    fmt_runs([o["solve"] for _, o in pairs]) if ok else "—",
                    fmt_runs([o["solve"] / x["solve_s"] for x, o in pairs], 3) if ok else "—",
                    fmt_runs([x["build_s"] / o["parse"] for x, o in pairs], 3) if ok else "—",
                    fmt(all(agree)) if agree else "—",
                    fmt(r["initial_winning"]),
                    f"{100 * r['win_fraction']:.1f}",
                    "—" if r["kind"] == "random" else ("implicit" if r["implicit"] else "stored"),
                    fmt(r["agrees"]) if r.get("agrees") is not None else r.get("agrees_note", "—"),
                    fmt((b["build"] + b["solve"]) / (r["build_s"] + r["solve_s"]), 3) if b else "—",
                    fmt(b["rss"] / r["peak_rss_mb"], 3) if b else "—",
                    fmt(r.get("load"), 2),
                    LOSING.get(r["case"], ""),
                ]
            )
        )
    prow = [r for r in rows if r["kind"] == "planner"]
    if prow:
        lines += [
            "",
            "## Planner (1000 steps, sensing computation included)",
            "",
            "The `planner-win*` rows run on the winnable cases of the same name (paper mode "
            "only past 16×16); `Python call` is one planner call driven from Python (skipped "
            f"past {PY_LOOP_MAX_STATES:,} states).",
            "",
            row(PLANNER_COLUMNS),
            row(["---"] * len(PLANNER_COLUMNS)),
        ]
        for r in prow:
            for mode in [m for m in ("paper", "rank", "greedy") if m in r]:
                m = r[mode]
                lines.append(
                    row(
                        [
                            r["case"],
                            f"{r['states']:,}",
                            mode,
                            fmt(m["mean_decision_us"]),
                            fmt(m["p99_decision_us"]),
                            fmt(m["run_s"]),
                            str(m["sensing_actions"]),
                            str(m["f_visits"]),
                            str(m["max_belief"]),
                            str(m["dead_ends"]),
                            fmt(r.get("python_call_us")) if mode == "paper" else "",
                        ]
                    )
                )
    lines += ["", "## Targets", "", row(["target", "measured", "met"]), row(["---"] * 3)]
    by = {r["case"]: r for r in rows}
    targets = [
        (
            "7×7 Wumpus built and solved < 50 ms",
            "wumpus7",
            lambda r: r["build_s"] + r["solve_s"],
            0.05,
            "s",
        ),
        ("10⁶-state random game solved < 0.5 s", "random1e6", lambda r: r["solve_s"], 0.5, "s"),
        ("10⁷-state random game solved < 8 s", "random1e7", lambda r: r["solve_s"], 8.0, "s"),
        (
            "winnable 64×64 Wumpus (win64) built and solved ≤ 3 s",
            "win64",
            lambda r: r["build_s"] + r["solve_s"],
            3.0,
            "s",
        ),
        (
            "winnable 64×64 Wumpus (win64) peak memory ≤ 1.5 GiB",
            "win64",
            lambda r: r["peak_rss_mb"] / 1024,
            1.5,
            "GiB",
        ),
        (
            "winnable 128×128 Wumpus (win128) built and solved ≤ 15 s",
            "win128",
            lambda r: r["build_s"] + r["solve_s"],
            15.0,
            "s",
        ),
        (
            "winnable 128×128 Wumpus (win128) peak memory ≤ 8 GiB",
            "win128",
            lambda r: r["peak_rss_mb"] / 1024,
            8.0,
            "GiB",
        ),
        (
            "winnable 64×64 planner (planner-win64) 1000 steps < 10 s (paper mode)",
            "planner-win64",
            lambda r: r["paper"]["run_s"],
            10.0,
            "s",
        ),
        (
            "winnable 128×128 planner (planner-win128) 1000 steps < 10 s (paper mode)",
            "planner-win128",
            lambda r: r["paper"]["run_s"],
            10.0,
            "s",
        ),
        (
            "32×32 Wumpus (losing layout) built and solved < 1 s",
            "wumpus32",
            lambda r: r["build_s"] + r["solve_s"],
            1.0,
            "s",
        ),
        (
            "64×64 Wumpus (losing layout) built and solved < 10 s",
            "wumpus64",
            lambda r: r["build_s"] + r["solve_s"],
            10.0,
            "s",
        ),
        (
            "64×64 Wumpus (losing layout) peak memory < 8 GiB",
            "wumpus64",
            lambda r: r["peak_rss_mb"] / 1024,
            8.0,
            "GiB",
        ),
        (
            "7×7 mean decision < 20 µs (paper mode)",
            "planner7",
            lambda r: r["paper"]["mean_decision_us"],
            20.0,
            "µs",
        ),
        (
            "810-state beliefs (planner16-3w) mean decision ≤ 20 µs (paper mode)",
            "planner16-3w",
            lambda r: r["paper"]["mean_decision_us"],
            20.0,
            "µs",
        ),
        (
            "810-state beliefs (planner16-3w) p99 decision ≤ 200 µs (paper mode)",
            "planner16-3w",
            lambda r: r["paper"]["p99_decision_us"],
            200.0,
            "µs",
        ),
        (
            "810-state beliefs (planner16-3w) p99 decision ≤ 1 ms (rank mode)",
            "planner16-3w",
            lambda r: r["rank"]["p99_decision_us"] / 1000,
            1.0,
            "ms",
        ),
        (
            "7×7 planner call from Python < 10 µs (a few µs)",
            "planner7",
            lambda r: r["python_call_us"],
            10.0,
            "µs",
        ),
        (
            "32×32 1000 steps < 10 s (paper mode)",
            "planner32",
            lambda r: r["paper"]["run_s"],
            10.0,
            "s",
        ),
    ]
    targets += [
        (
            "10⁷-state random game (random1e7) built ≤ 1 s",
            "random1e7",
            lambda r: r["build_s"],
            1.0,
            "s",
        ),
    ]
    for desc, case, value, limit, unit in targets:
        if case in by:
            vals = spread(by[case], value)
            v = statistics.median(vals)
            lines.append(row([desc, f"{fmt_runs(vals)} {unit}", "yes" if v <= limit else "**no**"]))
    # Against Oink, run by run (each sensynth run with the Oink run that followed it).
    oink_targets: list[tuple[str, str, Callable[[dict[str, Any], dict[str, float]], float]]] = [
        (
            f"{c} solved in ≤ 0.5× Oink's best total solving time",
            c,
            lambda x, o: x["solve_s"] / o["solve"],
        )
        for c in ("random1e6", "random1e7-sys70")
    ] + [
        (
            f"{r['case']} built in ≤ 0.5× Oink's parse",
            r["case"],
            lambda x, o: x["build_s"] / o["parse"],
        )
        for r in rows
        if r.get("oink_runs") and r["kind"] == "random"
    ]
    for desc, case, ratio in oink_targets:
        if case in by and by[case].get("oink_runs"):
            vals = [ratio(x, o) for x, o in oink_pairs(by[case])]
            v = statistics.median(vals)
            lines.append(row([desc, f"{fmt_runs(vals, 3)} ×", "yes" if v <= 0.5 else "**no**"]))
    lines.append("")
    if any(r["kind"] != "planner" for r in rows):
        lines += ["![scaling](img/scaling.png)", ""]
    lines += OINK_SECTION
    lines += shield_section()
    return "\n".join(lines)


OINK_SECTION = [
    "## Oink",
    "",
    "`--oink PATH` runs [Oink](https://github.com/trolando/oink) as a peer; the project ships "
    "nothing of it. Build it outside the project, in release mode, from a checkout of the "
    "public repository. It needs CMake, a C++17 compiler and the Boost development packages "
    "(on Debian: `apt-get install cmake libboost-filesystem-dev libboost-iostreams-dev "
    "libboost-regex-dev libboost-system-dev libboost-random-dev`, or `libboost-all-dev`), and "
    "Lace, which its CMakeLists.txt fetches with FetchContent at a pinned tag. The pin "
    "matters: Lace 2 changed its API, and Oink's sources match the tag they pin (v2.0.3 at "
    "the commit that moved to Lace 2, v1.4.1 before it). With network access:",
    "",
    "```",
    "git clone https://github.com/trolando/oink && cd oink && git checkout fea7cfa^",
    "cmake -B build -DCMAKE_BUILD_TYPE=Release && cmake --build build --target solve -j",
    "python bench/run.py --oink oink/build/oink",
    "```",
    "",
    "The command-line solver is the CMake target `solve`, whose binary is `build/oink` (the "
    "target `oink` is the library alone). Without network access, check out the pinned Lace "
    "tag next to Oink and point FetchContent at it: "
    "`cmake -B build -DCMAKE_BUILD_TYPE=Release -DFETCHCONTENT_SOURCE_DIR_LACE=../lace`. "
    "The figures here were measured with Oink at `fea7cfa^` (the last commit on Lace 1, "
    "PMTL added; the solvers used here are unchanged since) built against Lace v1.4.1. "
    "Oink reads the PGSolver export of each game (`Game.to_pgsolver`, docs/formats.md: "
    "Even is the system, priority 2 on accepting states, two sink nodes); its parse and "
    "total solving time are its own figures (`parsing took`, `total solving time`), and its "
    "Win₁ (the nodes below n that Even wins, from the solution file of the first run) is "
    "compared with sensynth's.",
    "",
]


def shield_section() -> list[str]:
    """The shield's per-step overhead, from the report of ``bench/shield.py`` (its own run)."""
    path = ROOT / "docs" / "shield.md"
    if not path.exists():
        return []
    keep = [
        ln
        for ln in path.read_text().splitlines()
        if ln.startswith(("| |", "|---", "| time per step", "| ratio to no shield"))
    ]
    return [
        "## The belief-support shield",
        "",
        "Per-step time of `sensynth/Wumpus-v0` with and without `ShieldWrapper`, measured side "
        "by side by `python bench/shield.py` (details in [shield.md](shield.md)):",
        "",
        *keep,
        "",
    ]


def merge_runs(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """One row for several runs of a case: numbers are the runs' medians (recursively in the
    planner's per-mode figures), anything else the first run's; the runs are kept."""

    def merge(vals: list[Any]) -> Any:
        v0 = vals[0]
        if isinstance(v0, dict):
            return {k: merge([v[k] for v in vals if k in v]) for k in v0}
        if isinstance(v0, (int, float)) and not isinstance(v0, bool):
            if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
                m = statistics.median(vals)
                return m if isinstance(v0, float) else v0
        return v0

    out = merge(runs)
    out["runs"] = runs
    return out


def measure_case(name: str, repeat: int, runs: int, oink: str | None) -> dict[str, Any]:
    """``runs`` fresh workers of the case, each followed by every Oink configuration in a
    fresh process (alternating, so that both see the same load)."""
    import shutil
    import tempfile

    tmp = Path(tempfile.mkdtemp(prefix="sensynth-bench-"))
    pg = tmp / "game.pg"
    rows: list[dict[str, Any]] = []
    oink_runs: dict[str, list[dict[str, float]]] = {c: [] for c in OINK_CONFIGS}
    oink_errors: dict[str, str] = {}
    try:
        for r in range(runs):
            cmd = [sys.executable, __file__, "--worker", name, "--repeat", str(repeat)]
            if oink and r == 0:
                cmd += ["--pg-out", str(pg)]
            if r > 0:
                # The in-process peers (reference, Spot) run in the first run only.
                cmd += ["--no-peers"]
            p = subprocess.run(cmd, capture_output=True, text=True)
            if p.returncode != 0:
                raise RuntimeError(p.stderr)
            rows.append(json.loads(p.stdout.strip().splitlines()[-1]))
            if not (oink and pg.exists()):
                continue
            for cfg, flags in OINK_CONFIGS.items():
                if cfg in oink_errors:
                    continue
                sol = str(tmp / f"{len(oink_runs[cfg])}-{cfg.replace(' ', '_')}.sol")
                try:
                    got = oink_once(oink, flags, str(pg), sol if r == 0 else None)
                except (RuntimeError, subprocess.TimeoutExpired) as e:
                    oink_errors[cfg] = str(e).splitlines()[0][:200]
                    continue
                got["load"] = os.getloadavg()[0]
                oink_runs[cfg].append(got)
        row = merge_runs(rows)
        if oink and not pg.exists() and row["kind"] != "planner":
            row["oink_note"] = f"skipped: {row['edges']:,} edges > cap {OINK_MAX_EDGES:,}"
        done = {c: v for c, v in oink_runs.items() if len(v) == runs}
        if done:
            best = min(done, key=lambda c: statistics.median(x["solve"] for x in done[c]))
            win = np.load(str(pg) + ".win.npy")
            sol = tmp / f"0-{best.replace(' ', '_')}.sol"
            row.update(
                oink_config=best,
                oink_runs=done[best],
                oink_parse_s=statistics.median(x["parse"] for x in done[best]),
                oink_solve_s=statistics.median(x["solve"] for x in done[best]),
                oink_all={c: statistics.median(x["solve"] for x in v) for c, v in done.items()},
                oink_agrees=bool(np.array_equal(oink_win(str(sol), len(win)), win)),
            )
        if oink_errors:
            row["oink_errors"] = oink_errors
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return row


def main() -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--quick", action="store_true", help="the CI-sized subset")
    ap.add_argument("--cases", nargs="*", help=f"cases to run (known: {', '.join(CASES)})")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument(
        "--out",
        default=None,
        help="report file (default: docs/benchmarks.md, the report of record; with --quick or "
        "--cases: benchmarks-quick.md in the current directory, so a partial run never "
        "overwrites the record)",
    )
    ap.add_argument(
        "--runs",
        type=int,
        default=3,
        help="fresh worker processes per case, one after the other (default 3); the report "
        "gives the median of the runs with their min and max",
    )
    ap.add_argument(
        "--oink",
        metavar="PATH",
        help="an Oink binary (trolando/oink, built as docs/benchmarks.md says): run as a peer "
        "on each game exported to PGSolver, every configuration in a fresh process after each "
        "sensynth run, the best one reported",
    )
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    ap.add_argument("--pg-out", help=argparse.SUPPRESS)
    ap.add_argument("--no-peers", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--agree-worker", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        print(json.dumps(run_case(args.worker, args.repeat, args.pg_out, not args.no_peers)))
        return 0
    if args.agree_worker:
        print(json.dumps(agree_case(args.agree_worker)))
        return 0
    if args.out is None:
        partial = args.quick or bool(args.cases)
        args.out = "benchmarks-quick.md" if partial else str(ROOT / "docs" / "benchmarks.md")
    names = args.cases or [n for n, (_, _, q) in CASES.items() if q or not args.quick]
    unknown = [n for n in names if n not in CASES]
    if unknown:
        ap.error(f"unknown case {unknown[0]!r} (known: {', '.join(CASES)})")
    repeat = min(args.repeat, 3) if args.quick else args.repeat
    rows = []
    t0 = time.perf_counter()
    for n in names:
        print(f"running {n} ...", file=sys.stderr, flush=True)
        try:
            row = measure_case(n, repeat, max(1, args.runs), args.oink)
        except RuntimeError as e:
            print(e, file=sys.stderr)
            return 1
        if row["kind"] != "planner":
            a = subprocess.run(
                [sys.executable, __file__, "--agree-worker", n], capture_output=True, text=True
            )
            if a.returncode != 0:
                print(a.stderr, file=sys.stderr)
                return 1
            row.update(json.loads(a.stdout.strip().splitlines()[-1]))
        rows.append(row)
        print(json.dumps(row), flush=True)
    elapsed = time.perf_counter() - t0
    text = report(rows, args, elapsed)
    out = Path(args.out)
    # Keep the blocks that bench/stochastic.py and bench/values.py write into the same report.
    old = out.read_text() if out.exists() else ""
    for block in ("stochastic", "values"):
        begin, end = f"<!-- {block}:begin -->", f"<!-- {block}:end -->"
        if begin in old and end in old:
            kept = old[old.index(begin) : old.index(end) + len(end)]
            text = text.rstrip("\n") + "\n\n" + kept + "\n"
    out.write_text(text)
    games = [r for r in rows if r["kind"] != "planner"]
    if games and Path(args.out).resolve() == (ROOT / "docs" / "benchmarks.md").resolve():
        # The figure belongs to the report of record: a partial run leaves it alone.
        from sensynth.plot import plot_scaling

        plot_scaling(
            [
                {
                    "edges": r["edges"],
                    "build": r["build_s"],
                    "solve": r["solve_s"],
                    "spot solve": r.get("spot_solve_s"),
                    "reference solve": r.get("ref_solve_s"),
                }
                for r in games
            ],
            ROOT / "docs" / "img" / "scaling.png",
            x="edges",
            ys=["build", "solve", "spot solve", "reference solve"],
            title="build and solve time against game size",
        )
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
