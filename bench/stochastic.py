"""Random environments, side by side: each random-Wumpus product solved as a 2½-player game
(the almost-sure region) against the same product read adversarially (`game.adversarial()`,
the sure region), in one run, alternating, one fresh process per case; and the planner's
decision times on random-Wumpus games against the adversarial ones.

    python bench/stochastic.py [--repeat 3] [--cases rw7 rw16 ...] [--out FILE]

Every time is the median of --repeat runs, with min and max. By default the table replaces
the block between the markers `<!-- stochastic:begin -->` and `<!-- stochastic:end -->` of
docs/benchmarks.md (bench/run.py keeps that block when it rewrites the report); with --cases
it goes to stochastic-quick.md in the current directory.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))

from report import splice  # noqa: E402 - bench/ is on sys.path

BEGIN, END = "<!-- stochastic:begin -->", "<!-- stochastic:end -->"

# name: (scenario parameters, what it is)
CASES: dict[str, tuple[dict[str, Any], str]] = {
    "rw7": ({"size": 7, "region": "square"}, "the paper's 7×7, the Wumpus roaming r2's square"),
    "rw16": ({"size": 16, "region": "ring", "wumpuses": 3}, "win16 with random Wumpuses"),
    "rw32": ({"size": 32, "region": "ring", "wumpuses": 2}, "win32 with random Wumpuses"),
    "rw64": ({"size": 64, "ring": 16, "wumpuses": 2}, "win64 with random Wumpuses"),
}
# Planner cases: (scenario parameters, steps).
PLANNERS: dict[str, tuple[dict[str, Any], int]] = {
    "planner7-rw": ({"size": 7, "region": "square"}, 1000),
    "planner7-ring-rw": ({"size": 7, "region": "ring"}, 1000),
    "planner16-3w-rw": ({"size": 16, "region": "ring", "wumpuses": 3}, 1000),
}


def scenario(params: dict[str, Any], moves: str):
    from run import scenario_for  # bench/run.py: the same scenarios as the report of record

    return scenario_for(params).with_wumpus_moves(moves)


def spread(xs: list[float]) -> dict[str, float]:
    return {"median": statistics.median(xs), "min": min(xs), "max": max(xs)}


def alone_case(name: str, repeat: int) -> dict[str, Any]:
    """The random-Wumpus game alone: build, solve and peak memory (nothing else built)."""
    import sensynth as ss

    params, _ = CASES[name]
    builds, solves = [], []
    for _ in range(repeat):
        t = time.perf_counter()
        game = scenario(params, "random").game()
        builds.append(time.perf_counter() - t)
        t = time.perf_counter()
        sol = ss.solve(game)
        solves.append(time.perf_counter() - t)
        del sol, game  # one game at a time: the peak is that of one build and solve
    return {
        "build_s": spread(builds),
        "alone_solve_s": spread(solves),
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }


def solve_case(name: str, repeat: int) -> dict[str, Any]:
    """The same game solved as a 2½-player game and read adversarially, alternating."""
    import numpy as np

    import sensynth as ss

    params, _ = CASES[name]
    game = scenario(params, "random").game()
    adv = game.adversarial()
    rand_s, adv_s = [], []
    sol = sol_adv = None
    for _ in range(repeat):  # alternate, so that both see the same machine
        t = time.perf_counter()
        sol = ss.solve(game)
        rand_s.append(time.perf_counter() - t)
        t = time.perf_counter()
        sol_adv = ss.solve(adv)
        adv_s.append(time.perf_counter() - t)
    assert sol is not None and sol_adv is not None
    win, win_adv = sol.win, sol_adv.win
    return {
        "case": name,
        "states": game.num_states,
        "edges": game.num_edges,
        "random_states": int(np.count_nonzero(game.owner == 3)),
        "solve_s": spread(rand_s),
        "adversarial_solve_s": spread(adv_s),
        "ratio": statistics.median(rand_s) / statistics.median(adv_s),
        "win_fraction": float(np.count_nonzero(win)) / game.num_states,
        "adversarial_win_fraction": float(np.count_nonzero(win_adv)) / game.num_states,
        "initial_winning": sol.initial_winning,
        "adversarial_initial_winning": sol_adv.initial_winning,
        "sure_in_almost_sure": bool(np.all(win[win_adv])),
        "semantics": sol.semantics,
    }


def planner_case(name: str, repeat: int) -> dict[str, Any]:
    import sensynth as ss
    from sensynth.gridworld.experiment import environment_for

    params, steps = PLANNERS[name]
    out: dict[str, Any] = {"case": name}
    for moves in ("random", "adversarial"):
        sc = scenario(params, moves).with_options(steps=steps)
        game = sc.game()
        sol = ss.solve(game)
        if not sol.initial_winning:
            out[moves] = {"initial_winning": False}
            continue
        means, p99s, visits, size = [], [], [], 0
        for _ in range(repeat):
            r = ss.simulate(
                game, sol, steps=steps, seed=0, mode="paper", env=environment_for(sc, game)
            )
            s = r.summary()
            means.append(s["mean_decision_us"])
            p99s.append(s["p99_decision_us"])
            visits.append(s["f_visits"])
            size = s["max_belief"]
        out[moves] = {
            "initial_winning": True,
            "mean_us": spread(means),
            "p99_us": spread(p99s),
            "f_visits": visits[0],
            "max_belief": size,
        }
    return out


def fmt(x: dict[str, float], digits: int = 3) -> str:
    return f"{x['median']:.{digits}g} [{x['min']:.{digits}g}, {x['max']:.{digits}g}]"


def report(rows: list[dict[str, Any]], prows: list[dict[str, Any]], elapsed: float) -> str:
    load = os.getloadavg()
    lines = [
        BEGIN,
        "## Random environments (2½-player games)",
        "",
        f"`python bench/stochastic.py` ({elapsed:.0f} s; load average before the run "
        f"{load[0]:.2f}, {load[1]:.2f}, {load[2]:.2f} on {os.cpu_count()} cores). Times are "
        "medians [min, max]; the solve of each random-Wumpus product and of the same product "
        "read adversarially (`game.adversarial()`) alternate in one process. Targets: a "
        "2½-player game solves in at most 2× the adversarial time; random-Wumpus products up "
        "to the win64 size built and solved ≤ 5 s within 2 GiB; decisions within 2× of the "
        "adversarial game's.",
        "",
        "The ratio columns come from one process that solves the game and its adversarial "
        "reading in turn; build, solve alone and peak memory from another that builds and "
        "solves the 2½-player game only.",
        "",
        "| case | states | edges | solve 2½ (s) | solve adversarial (s) | ratio ≤ 2 "
        "| Win₁ 2½ | Win₁ adv. | q₀ wins 2½ / adv. | build (s) | solve alone (s) "
        "| build + solve ≤ 5 s | peak MB ≤ 2048 |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        total = r["build_s"]["median"] + r["alone_solve_s"]["median"]
        mb = r["peak_rss_mb"]
        lines.append(
            f"| {r['case']} | {r['states']:,} | {r['edges']:,} "
            f"| {fmt(r['solve_s'])} | {fmt(r['adversarial_solve_s'])} "
            f"| {'yes' if r['ratio'] <= 2 else 'no'} ({r['ratio']:.2f}) "
            f"| {100 * r['win_fraction']:.1f}% | {100 * r['adversarial_win_fraction']:.1f}% "
            f"| {'yes' if r['initial_winning'] else 'no'} / "
            f"{'yes' if r['adversarial_initial_winning'] else 'no'} "
            f"| {fmt(r['build_s'])} | {fmt(r['alone_solve_s'])} "
            f"| {'yes' if total <= 5 else 'no'} ({total:.2f}) "
            f"| {'yes' if mb <= 2048 else 'no'} ({mb:.0f}) |"
        )
    if prows:
        lines += [
            "",
            "Decisions of the paper-mode planner, 1000 steps, seed 0 (µs, medians [min, max] "
            "of the runs):",
            "",
            "| case | moves | mean | p99 | F visits | largest belief |",
            "|---|---|---|---|---|---|",
        ]
        for p in prows:
            for moves in ("random", "adversarial"):
                m = p[moves]
                if not m["initial_winning"]:
                    lines.append(f"| {p['case']} | {moves} | initial belief not winning | | | |")
                    continue
                lines.append(
                    f"| {p['case']} | {moves} | {fmt(m['mean_us'])} | {fmt(m['p99_us'])} "
                    f"| {m['f_visits']} | {m['max_belief']} |"
                )
    lines.append(END)
    return "\n".join(lines) + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--cases", nargs="*", help=f"known: {', '.join([*CASES, *PLANNERS])}")
    ap.add_argument("--out", default=None)
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    ap.add_argument("--alone-worker", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.alone_worker:
        print(json.dumps(alone_case(args.alone_worker, args.repeat)))
        return 0
    if args.worker:
        fn = solve_case if args.worker in CASES else planner_case
        print(json.dumps(fn(args.worker, args.repeat)))
        return 0
    names = args.cases or [*CASES, *PLANNERS]
    unknown = [n for n in names if n not in CASES and n not in PLANNERS]
    if unknown:
        ap.error(f"unknown case {unknown[0]!r}")
    out = (
        Path(args.out)
        if args.out
        else (Path("stochastic-quick.md") if args.cases else ROOT / "docs" / "benchmarks.md")
    )
    t0 = time.perf_counter()
    rows, prows = [], []
    for n in names:
        print(f"running {n} ...", file=sys.stderr, flush=True)
        p = subprocess.run(
            [sys.executable, __file__, "--worker", n, "--repeat", str(args.repeat)],
            capture_output=True,
            text=True,
        )
        if p.returncode != 0:
            print(p.stderr, file=sys.stderr)
            return 1
        row = json.loads(p.stdout.strip().splitlines()[-1])
        if n in CASES:
            a = subprocess.run(
                [sys.executable, __file__, "--alone-worker", n, "--repeat", str(args.repeat)],
                capture_output=True,
                text=True,
            )
            if a.returncode != 0:
                print(a.stderr, file=sys.stderr)
                return 1
            row.update(json.loads(a.stdout.strip().splitlines()[-1]))
        (rows if n in CASES else prows).append(row)
        print(json.dumps(row), flush=True)
    block = report(rows, prows, time.perf_counter() - t0)
    splice(out, block, BEGIN, END)
    if rows and not args.cases and args.out is None:
        # The figure of docs/stochastic.md belongs to the full run.
        from sensynth.plot import plot_scaling

        plot_scaling(
            [
                {
                    "edges": r["edges"],
                    "build": r["build_s"]["median"],
                    "solve, 2½-player": r["alone_solve_s"]["median"],
                    "solve, read adversarially": r["adversarial_solve_s"]["median"],
                }
                for r in rows
            ],
            ROOT / "docs" / "img" / "stochastic.png",
            x="edges",
            ys=["build", "solve, 2½-player", "solve, read adversarially"],
            title="random-Wumpus products: build and solve time",
        )
    print(block)
    return 0


if __name__ == "__main__":
    sys.exit(main())
