"""Decision times of the composite controller, per progress mode and belief size.

    python bench/decisions.py                          # the default cases, seeds 0..2
    python bench/decisions.py --cases planner16-3w planner64 --seeds 0 1 2 3
    python bench/decisions.py --json /tmp/after.json --against /tmp/before.json
    python bench/decisions.py --repeat 5          # per decision, the least of 5 timings

Runs the planner cases of ``bench/run.py`` (same scenarios, same environments, 1000 steps,
a fresh planner per run, so each run pays for its own sensing searches) in every progress
mode and prints, per case and mode, the mean, median, p99 and maximum decision time over all
seeds, with the decisions made (sensing actions, F visits, largest belief, dead ends) and a
digest of the traces; then the same times per bucket of belief size (the size of the belief
the decision was taken at).

Old and new code cannot run in one process, so a comparison is two runs: ``--json`` saves a
run, ``--against`` prints the ratios old/new next to each row and checks that the digests are
equal (same seeds, same decisions: same sensing actions, same actions, same traces).
The machine is shared: each run is repeated (``--repeat``, default 3; the repeats must decide
alike) and each decision keeps its least time over the repeats, which removes most of the
time other processes take; rerun when the ratios still disagree with each other.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))
sys.path.insert(0, str(ROOT / "tests" / "data"))

# The planner cases of the benchmark suite, and the trace digest of the recorded traces.
from make_decision_traces import trace_digest as digest  # noqa: E402

from run import CASES  # noqa: E402

MODES = ("paper", "rank", "greedy")
DEFAULT_CASES = ["planner7", "planner7-3w", "planner16", "planner16-3w", "planner32"]
BUCKETS = (1, 17, 129, 513, 2049)  # belief-size buckets: [1, 16], [17, 128], ...


def bucket_name(lo: int, hi: int | None) -> str:
    return f"{lo}–{hi - 1}" if hi is not None else f"≥ {lo}"


def stats(ns: np.ndarray) -> dict[str, float]:
    us = ns / 1e3
    if us.size == 0:
        return {"n": 0, "mean": 0.0, "p50": 0.0, "p99": 0.0, "max": 0.0}
    return {
        "n": int(us.size),
        "mean": float(us.mean()),
        "p50": float(np.percentile(us, 50)),
        "p99": float(np.percentile(us, 99)),
        "max": float(us.max()),
    }


def run_case(name: str, seeds: list[int], repeat: int) -> dict[str, Any]:
    import sensynth as ss
    from sensynth.gridworld import Scenario
    from sensynth.gridworld.experiment import environment_for

    kind, params, _ = CASES[name]
    if kind != "planner":
        raise SystemExit(f"{name} is not a planner case")
    sc = Scenario.default(
        params["size"], region=params["region"], wumpuses=params.get("wumpuses", 1)
    ).with_options(steps=params["steps"], env=params.get("env", "uniform"))
    t = time.perf_counter()
    game = sc.game()
    sol = ss.solve(game)
    build_s = time.perf_counter() - t
    env = environment_for(sc, game)
    out: dict[str, Any] = {"case": name, "states": game.num_states, "build_s": build_s}
    for mode in MODES:
        times, sizes, digests = [], [], []
        totals = {"sensing_actions": 0, "f_visits": 0, "max_belief": 0, "dead_ends": 0}
        run_s = 0.0
        for seed in seeds:
            runs = []
            for _ in range(max(1, repeat)):
                t = time.perf_counter()
                runs.append(ss.simulate(game, sol, steps=sc.steps, seed=seed, mode=mode, env=env))
                run_s += time.perf_counter() - t
            r = runs[0]
            if len({digest(x) for x in runs}) != 1:
                raise SystemExit(f"{name} {mode} seed {seed}: the repeats decided differently")
            least = np.min([x.decision_ns for x in runs], axis=0)
            s = r.summary()
            for k in ("sensing_actions", "f_visits", "dead_ends"):
                totals[k] += s[k]
            totals["max_belief"] = max(totals["max_belief"], s["max_belief"])
            # The belief a decision is taken at: the one after the previous step.
            q0 = r.initial_state
            b0 = int(np.sum(game.obs[game.initial] == game.obs[q0]))
            before = np.concatenate([[b0], r.belief_size[:-1]]).astype(np.int64)
            dec = r.kind != ss.sim.ENVIRONMENT
            times.append(least[dec].astype(np.int64))
            sizes.append(before[dec])
            digests.append(digest(r))
        ns, sz = np.concatenate(times), np.concatenate(sizes)
        buckets = []
        edges = [*BUCKETS, None]
        for lo, hi in zip(edges[:-1], edges[1:]):
            sel = (sz >= lo) & (sz < hi) if hi is not None else sz >= lo
            if sel.any():
                buckets.append({"bucket": bucket_name(lo, hi), **stats(ns[sel])})
        out[mode] = {
            **stats(ns),
            **totals,
            "run_s": run_s / max(1, repeat),
            "digest": hashlib.sha256("".join(digests).encode()).hexdigest()[:16],
            "buckets": buckets,
        }
    return out


def ratio(old: dict[str, Any] | None, new: dict[str, Any], key: str) -> str:
    if old is None or not new[key]:
        return ""
    return f" ({old[key] / new[key]:.2g}×)"


def print_rows(rows: list[dict[str, Any]], against: dict[tuple[str, str], Any]) -> bool:
    same = True
    print(
        "| case | mode | decisions | mean (µs) | p50 (µs) | p99 (µs) | max (µs) | sensing | "
        "F visits | max belief | dead ends | digest |"
    )
    print("| --- " * 12 + "|")
    for r in rows:
        for mode in MODES:
            m = r[mode]
            old = against.get((r["case"], mode))
            mark = ""
            if old is not None:
                mark = " =" if old["digest"] == m["digest"] else " **DIFFERS**"
                same &= old["digest"] == m["digest"]
            cells = [
                r["case"],
                mode,
                str(m["n"]),
                *(f"{m[k]:.3g}{ratio(old, m, k)}" for k in ("mean", "p50", "p99", "max")),
                *(str(m[k]) for k in ("sensing_actions", "f_visits", "max_belief", "dead_ends")),
                m["digest"] + mark,
            ]
            print("| " + " | ".join(cells) + " |")
    print()
    print("| case | mode | belief size | decisions | mean (µs) | p50 (µs) | p99 (µs) | max (µs) |")
    print("| --- " * 8 + "|")
    for r in rows:
        for mode in MODES:
            old = against.get((r["case"], mode))
            old_b = {b["bucket"]: b for b in old["buckets"]} if old else {}
            for b in r[mode]["buckets"]:
                ob = old_b.get(b["bucket"])
                cells = [
                    r["case"],
                    mode,
                    b["bucket"],
                    str(b["n"]),
                    *(f"{b[k]:.3g}{ratio(ob, b, k)}" for k in ("mean", "p50", "p99", "max")),
                ]
                print("| " + " | ".join(cells) + " |")
    return same


def main() -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    planner_cases = [n for n, (k, _, _) in CASES.items() if k == "planner"]
    ap.add_argument("--cases", nargs="*", default=DEFAULT_CASES, choices=planner_cases)
    ap.add_argument("--seeds", nargs="*", type=int, default=[0, 1, 2])
    ap.add_argument("--repeat", type=int, default=3, help="runs per seed (least time kept)")
    ap.add_argument("--json", help="save the run here")
    ap.add_argument("--against", help="a run saved with --json: print old/new ratios")
    args = ap.parse_args()
    rows = []
    for name in args.cases:
        print(f"running {name} ...", file=sys.stderr, flush=True)
        rows.append(run_case(name, args.seeds, args.repeat))
    against: dict[tuple[str, str], Any] = {}
    if args.against:
        prev = json.loads(Path(args.against).read_text())
        if prev["seeds"] != args.seeds:
            print(f"warning: {args.against} used seeds {prev['seeds']}", file=sys.stderr)
        against = {(r["case"], m): r[m] for r in prev["rows"] for m in MODES}
    if args.json:
        Path(args.json).write_text(json.dumps({"seeds": args.seeds, "rows": rows}, indent=1))
    print(
        f"seeds {args.seeds}, {args.repeat} repeats; times over all decisions (sensing and "
        "physical) of all seeds, each the least over the repeats"
    )
    if against:
        print(f"ratios: {args.against} / this run (higher is faster now)")
    print()
    same = print_rows(rows, against)
    if against and not same:
        print("\nthe decisions differ from the saved run", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
