"""Stored against implicit products, side by side: build and solve time and peak memory of
benchmark cases with ``SENSYNTH_PRODUCT=explicit`` and ``=implicit``.

    python bench/product_modes.py                      # the cases of the threshold sweep
    python bench/product_modes.py --cases win32 --rounds 3

Each (case, mode) runs in its own worker process, so its peak RSS is its own; the two modes
alternate, ``--rounds`` times, and the table keeps the minimum time of each (the machine is
shared: the minimum is the least disturbed run). Used to choose ``IMPLICIT_MIN_EDGES``
(docs/scale.md); prints a Markdown table.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent
SWEEP = ["wumpus16-full", "win16", "wumpus32", "win32", "wumpus32-full", "win64", "wumpus64"]


def measure(case: str, mode: str) -> dict[str, Any]:
    """Arena, product and solve times (wall) and peak RSS of one case built as ``mode``."""
    os.environ["SENSYNTH_PRODUCT"] = mode
    sys.path.insert(0, str(ROOT))
    import run
    import sensynth as ss
    from sensynth.game import product

    _, params, _ = run.CASES[case]
    sc = run.scenario_for(params)
    t = time.perf_counter()
    arena = sc.arena()
    a = time.perf_counter() - t
    t = time.perf_counter()
    game = product(arena, sc.task)
    p = time.perf_counter() - t
    t = time.perf_counter()
    sol = ss.solve(game)
    s = time.perf_counter() - t
    assert sol.core.implicit_product == (mode == "implicit")
    return {
        "case": case,
        "mode": mode,
        "edges": game.num_edges,
        "arena_s": a,
        "product_s": p,
        "solve_s": s,
        "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }


def main() -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--cases", nargs="*", default=SWEEP)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--worker", nargs=2, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        print(json.dumps(measure(*args.worker)))
        return 0
    best: dict[tuple[str, str], dict[str, Any]] = {}
    for case in args.cases:
        for _ in range(args.rounds):
            for mode in ("explicit", "implicit"):
                p = subprocess.run(
                    [sys.executable, __file__, "--worker", case, mode],
                    capture_output=True,
                    text=True,
                )
                if p.returncode != 0:
                    print(p.stderr, file=sys.stderr)
                    return 1
                r = json.loads(p.stdout.strip().splitlines()[-1])
                print(json.dumps(r), file=sys.stderr, flush=True)
                b = best.get((case, mode))
                if b is None or r["product_s"] + r["solve_s"] < b["product_s"] + b["solve_s"]:
                    best[(case, mode)] = r
    print(
        "| case | edges | stored: product + solve (s) | RSS (MB) "
        "| implicit: product + solve (s) | RSS (MB) | time implicit/stored |"
    )
    print("|---|---:|---|---:|---|---:|---:|")
    for case in args.cases:
        e, i = best[(case, "explicit")], best[(case, "implicit")]
        te, ti = e["product_s"] + e["solve_s"], i["product_s"] + i["solve_s"]
        print(
            f"| {case} | {e['edges']:,} | {e['product_s']:.3g} + {e['solve_s']:.3g} "
            f"| {e['rss_mb']:.0f} | {i['product_s']:.3g} + {i['solve_s']:.3g} "
            f"| {i['rss_mb']:.0f} | {ti / te:.2f} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
