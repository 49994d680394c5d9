"""The exact partial-information solution against the paper's pipeline; writes the results
section of docs/exact.md (between its RESULTS markers). Runs in a few minutes:

    PYTHONPATH=python python3 bench/exact.py [--quick]

On the default Wumpus (7×7) and a scaled one (9×9): sure and almost-sure verdicts with and
without sensing; knowledge sets and time of the exact solver (antichain and explicit)
against product + solve + verify of the paper's method; sensing actions per 1000 steps of
the exact controller against the composite one (same seeds). Then random games.
"""

from __future__ import annotations

import argparse
import re
import time
from pathlib import Path
from typing import Any

import numpy as np

import sensynth as ss
from sensynth.gridworld import Scenario

DOC = Path(__file__).resolve().parent.parent / "docs" / "exact.md"
SEEDS = range(5)
STEPS = 1000


def fmt(v: Any) -> str:
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.3g}" if abs(v) < 1000 else f"{v:,.0f}"
    if isinstance(v, int):
        return f"{v:,}"
    return str(v)


def row(cells: list[Any]) -> str:
    return "| " + " | ".join(fmt(c) for c in cells) + " |"


SENSING = {
    "as observation": {"sensing": True},
    "as moves": {"sensing": True, "sensing_reduction": False},
    "none": {"sensing": False},
}
COMPUTATIONS = {
    "sure, antichains": {"objective": "sure", "mode": "antichain"},
    "sure, explicit": {"objective": "sure", "mode": "explicit"},
    "almost sure": {"objective": "almost-sure"},
}


def wumpus(size: int, wumpuses: int, limit: float, moves: bool) -> tuple[list[str], dict[Any, Any]]:
    t0 = time.perf_counter()
    game = Scenario.default(size, wumpuses=wumpuses).game()
    t1 = time.perf_counter()
    sol = ss.solve(game)
    t2 = time.perf_counter()
    ver = ss.verify(game, sol)
    t3 = time.perf_counter()
    blind = game.with_sensors([])
    ver_blind = ss.verify(blind, sol)
    lines = [
        f"**{size}×{size}, {wumpuses} Wumpus{'es' if wumpuses > 1 else ''}** "
        f"({game.num_states:,} product states, "
        f"{len(np.unique(game.obs)):,} observations). Paper's pipeline: product "
        f"{t1 - t0:.3f} s, solve {t2 - t1:.3f} s, verify {t3 - t2:.3f} s "
        f"({ver.configurations:,} configurations); composite controller dead-end free: "
        f"{fmt(ver.dead_end_free)}, almost sure: {fmt(ver.almost_sure)}; without sensors: "
        f"dead-end free {fmt(ver_blind.dead_end_free)}, almost sure "
        f"{fmt(ver_blind.almost_sure)}.",
        "",
        "| sensing | computation | verdict | knowledge sets | largest antichain | complete | time (s) |",
        "|---|---|---|---|---|---|---|",
    ]
    found: dict[Any, Any] = {"game": game, "sol": sol}
    for sensing, skw in SENSING.items():
        if sensing == "as moves" and not moves:
            continue
        for label, kw in COMPUTATIONS.items():
            r = ss.solve_exact(game, time_limit=limit, **skw, **kw)
            verdict = r.sure if kw["objective"] == "sure" else r.almost_sure
            lines.append(
                row(
                    [
                        sensing,
                        label,
                        verdict,
                        r.knowledge_sets,
                        r.antichain_max if kw.get("mode") == "antichain" else None,
                        r.complete,
                        r.time_s,
                    ]
                )
            )
            found[(sensing, label)] = r
    return lines, found


def simulation(found: dict[Any, Any]) -> list[str]:
    game, sol = found["game"], found["sol"]
    lines = [
        f"{len(SEEDS)} seeds of {STEPS:,} steps against the uniform Wumpus, per 1000 steps "
        "(an exact controller picks uniformly among its winning moves; with sensing as "
        "observation it reads the sensors splitting its knowledge most evenly until no "
        "sensor splits it):",
        "",
        "| controller | sensing | physical | F visits | largest belief | stopped |",
        "|---|---|---|---|---|---|",
    ]
    runs: list[tuple[str, list[dict[str, Any]], str]] = []
    for name, key, which in (
        ("exact sure, sensing as observation", ("as observation", "sure, antichains"), "sure"),
        ("exact sure, sensing as moves", ("as moves", "sure, antichains"), "sure"),
        ("exact almost sure, sensing as observation", ("as observation", "almost sure"), "as"),
    ):
        r = found.get(key)
        ctrl = None
        if r is not None:
            ctrl = r.sure_controller if which == "sure" and r.sure else None
            ctrl = r.almost_sure_controller if which == "as" and r.almost_sure else ctrl
        if ctrl is None:
            lines.append(f"| {name} | — | — | — | — | not winning or not computed |")
            continue
        ex = [ss.simulate_exact(game, ctrl, steps=STEPS, seed=s) for s in SEEDS]
        runs.append((name, ex, "max_knowledge"))
    co = [ss.simulate(game, sol, steps=STEPS, seed=s).summary() for s in SEEDS]
    runs.append(("composite (the paper's)", co, "max_belief"))
    total = STEPS * len(SEEDS)
    for name, rs, big in runs:
        lines.append(
            row(
                [
                    name,
                    1000 * sum(r["sensing_actions"] for r in rs) / total,
                    1000 * sum(r["physical_actions"] for r in rs) / total,
                    1000 * sum(r["f_visits"] for r in rs) / total,
                    max(r[big] for r in rs),
                    sum(r["stopped"] is not None for r in rs),
                ]
            )
        )
    lines += [
        "",
        "The almost-sure controller plays uniformly over its allowed moves: a random walk that "
        "reaches F with probability 1 but slowly; the sure controllers force progress by rank.",
    ]
    return lines


SCALING_SIZES = (7, 9, 12, 16, 24, 32, 48)
SCALING_LIMIT_S = 60.0
SCALING_MEMORY = 8 << 30

_CHILD = """
import json, resource, sys, time
resource.setrlimit(resource.RLIMIT_AS, ({mem}, {mem}))
import sensynth as ss
from sensynth.gridworld import Scenario
game = Scenario.default({size}).game()
r = ss.solve_exact(game, time_limit={limit}, max_sets=10**12, max_antichain=10**12, **{kw!r})
# VmHWM, not ru_maxrss: the latter keeps the parent's high-water mark across fork + exec.
hwm = [l for l in open("/proc/self/status") if l.startswith("VmHWM:")][0]
print(json.dumps(dict(complete=r.complete, sure=r.sure, almost_sure=r.almost_sure,
    sets=r.knowledge_sets, time_s=r.time_s, states=game.num_states,
    rss=int(hwm.split()[1]) * 1024)))
"""


def scaling() -> list[str]:
    """The largest default Wumpus (one Wumpus on a ring) each computation decides within
    the time and memory budgets, each run in its own process (peak RSS its own)."""
    import json
    import subprocess
    import sys

    lines = [
        f"Each computation on `Scenario.default(N)` for N in {', '.join(map(str, SCALING_SIZES))}, "
        f"in its own process with a {SCALING_LIMIT_S:.0f} s time limit and an address-space "
        f"limit of {SCALING_MEMORY >> 30} GiB, no set budget; the largest N decided, and the "
        "first N that was not:",
        "",
        "| sensing | computation | largest N decided | states | knowledge sets | time (s) "
        "| peak RSS (MiB) | first N not decided |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for sensing, skw in SENSING.items():
        for label, kw in COMPUTATIONS.items():
            best, failed = None, None
            for size in SCALING_SIZES:
                code = _CHILD.format(
                    mem=SCALING_MEMORY, size=size, limit=SCALING_LIMIT_S, kw={**skw, **kw}
                )
                p = subprocess.run(
                    [sys.executable, "-c", code], capture_output=True, text=True, timeout=600
                )
                out = json.loads(p.stdout) if p.returncode == 0 and p.stdout.strip() else None
                if out is None or not out["complete"]:
                    # An allocation past the address-space limit aborts the process.
                    why = "time" if out is not None else f"memory (exit {p.returncode})"
                    failed = f"{size} ({why})"
                    break
                best = (size, out)
                print(f"  scaling {sensing} {label} {size}: {out['time_s']:.2f} s", flush=True)
            if best is None:
                lines.append(row([sensing, label, None, None, None, None, None, failed]))
                continue
            size, out = best
            lines.append(
                row(
                    [
                        sensing,
                        label,
                        size,
                        out["states"],
                        out["sets"],
                        out["time_s"],
                        out["rss"] / 2**20,
                        failed or f"none up to {SCALING_SIZES[-1]}",
                    ]
                )
            )
    return lines


def random_game(rng: np.random.Generator) -> ss.Game:
    n = int(rng.integers(3, 9))
    owner = rng.integers(1, 3, n)
    classes = int(rng.integers(1, 3))
    obs = rng.integers(0, classes, n) * 2 + owner - 1
    src, act, dst = [], [], []
    for q in range(n):
        names = ["a", "b", "c"] if owner[q] == 1 else ["x", "y", "z"]
        k = int(rng.integers(2, 4)) if owner[q] == 1 else int(rng.integers(0, 4))
        for a in rng.choice(names, size=k, replace=False):
            src.append(q)
            act.append(str(a))
            dst.append(int(rng.integers(0, n)))
    cls = np.flatnonzero(obs == obs[int(rng.integers(0, n))])
    initial = np.unique(rng.choice(cls, size=int(rng.integers(1, 4))))
    sensors = [
        ss.Sensor(f"s{i}", np.flatnonzero(rng.random(n) < 0.5), None)
        for i in range(int(rng.integers(0, 4)))
    ]
    return ss.Game.explicit(
        owner=owner,
        accepting=rng.random(n) < 0.6,
        src=np.array(src, dtype=np.int64),
        action=np.array(act, dtype=object),
        dst=np.array(dst, dtype=np.int64),
        sys_actions=["a", "b", "c"],
        env_actions=["x", "y", "z"],
        initial=initial,
        obs=obs,
        sensors=sensors,
    )


def random_games(count: int) -> list[str]:
    rng = np.random.default_rng(2024)
    verdicts: dict[tuple[bool, str], int] = {}
    times = {"antichain": 0.0, "explicit": 0.0, "almost-sure": 0.0, "paper": 0.0}
    disagree = composite_ok = exact_as = reduction_disagree = reduced = 0
    for _ in range(count):
        game = random_game(rng)
        t = time.perf_counter()
        sol = ss.solve(game)
        ver = ss.verify(game, sol) if sol.initial_winning else None
        times["paper"] += time.perf_counter() - t
        for sensing in (True, False):
            a = ss.solve_exact(game, sensing=sensing, objective="sure")
            e = ss.solve_exact(game, sensing=sensing, objective="sure", mode="explicit")
            s = ss.solve_exact(game, sensing=sensing, objective="almost-sure")
            times["antichain"] += a.time_s
            times["explicit"] += e.time_s
            times["almost-sure"] += s.time_s
            disagree += a.sure != e.sure
            if sensing:
                ma = ss.solve_exact(game, objective="sure", sensing_reduction=False)
                ms = ss.solve_exact(game, objective="almost-sure", sensing_reduction=False)
                reduced += a.sensing_reduced
                reduction_disagree += (ma.sure != a.sure) + (ms.almost_sure != s.almost_sure)
            key = (sensing, f"sure {fmt(a.sure)}, almost sure {fmt(s.almost_sure)}")
            verdicts[key] = verdicts.get(key, 0) + 1
            if sensing and ver is not None and ver.dead_end_free and ver.almost_sure:
                composite_ok += 1
                exact_as += bool(s.almost_sure)
    lines = [
        f"{count} random games (3–8 states, 1–2 observation classes per owner, F hidden "
        "inside classes, 0–3 sensors; seed 2024):",
        "",
        "| sensing | verdict | games |",
        "|---|---|---|",
    ]
    for (sensing, v), c in sorted(verdicts.items()):
        lines.append(row([sensing, v, c]))
    lines += [
        "",
        f"Antichain and explicit sure verdicts disagree on {disagree} of {2 * count} solves. "
        f"Sensing as observation applied on {reduced} of {count} games; its sure and "
        f"almost-sure verdicts disagree with sensing as moves on {reduction_disagree} of "
        f"{2 * count}. "
        f"Total time: antichains {times['antichain']:.3f} s, explicit {times['explicit']:.3f} s, "
        f"almost sure {times['almost-sure']:.3f} s; the paper's solve + verify "
        f"{times['paper']:.3f} s. The composite controller was verified dead-end free and "
        f"almost sure on {composite_ok} games; the exact almost-sure solver wins "
        f"{exact_as} of them.",
    ]
    return lines


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument(
        "--quick", action="store_true", help="7×7 only, fewer random games, no scaling runs"
    )
    args = p.parse_args()
    out = ["", f"Generated by `bench/exact.py` on {time.strftime('%Y-%m-%d')}.", ""]
    claim: list[str] = []
    cases = ((7, 1, 20.0, True),)
    if not args.quick:
        cases += (
            (9, 1, 30.0, False),
            (16, 1, 30.0, False),
            (7, 2, 30.0, False),
            (7, 3, 30.0, False),
        )
    target: list[str] = []
    for size, wumpuses, limit, moves in cases:
        lines, found = wumpus(size, wumpuses, limit, moves)
        name = f"{size}×{size}" + (f", {wumpuses} Wumpuses" if wumpuses > 1 else "")
        out += [f"### Wumpus {name}", "", *lines, ""]
        if (size, wumpuses) == (7, 1):
            out += ["#### Sensing in closed loop (7×7)", "", *simulation(found), ""]
            sure_blind = found[("none", "sure, antichains")].sure
            as_blind = found[("none", "almost sure")].almost_sure
            sure_sense = found[("as observation", "sure, antichains")].sure
            as_sense = found[("as observation", "almost sure")].almost_sure
            holds = sure_blind is False and as_blind is False
            claim = [
                "### The paper's claim",
                "",
                "The paper states that on its Wumpus no observation-based strategy wins without "
                "sensing, neither surely nor almost surely. On our default scenario "
                f"(`Scenario.default(7)`) the exact solver finds: without sensing, sure "
                f"winning {fmt(sure_blind)} and almost-sure winning {fmt(as_blind)}; with "
                f"sensing, sure winning {fmt(sure_sense)} and almost-sure winning "
                f"{fmt(as_sense)}. The claim "
                + ("**holds**." if holds else "**does not hold** (or was not decided)."),
                "",
            ]
            a, e = found[("as moves", "sure, antichains")], found[("as moves", "sure, explicit")]
            ratio = e.knowledge_sets / max(a.knowledge_sets, 1)
            target = [
                "### Antichains against explicit subset construction",
                "",
                "With sensing as moves on the 7×7 Wumpus the explicit (K, O) space exceeds "
                f"10⁵ sets: the explicit mode explored {e.knowledge_sets:,} "
                f"({'complete' if e.complete else 'incomplete: at least that many'}), the "
                f"antichain mode {a.knowledge_sets:,} elements ({ratio:.0f}× fewer"
                f"{'' if e.complete else ', at least'}). With sensing as observation the "
                "knowledge sets are nearly singletons, the explicit space is at most the "
                "product's states, and the explicit mode is the faster one.",
                "",
            ]
        print(f"wumpus {name} done", flush=True)
    out += claim + target
    if not args.quick:
        out += ["### The largest case each computation decides", "", *scaling(), ""]
    out += ["### Random games", "", *random_games(60 if args.quick else 200), ""]
    text = DOC.read_text()
    new = re.sub(
        r"(<!-- BEGIN RESULTS -->).*(<!-- END RESULTS -->)",
        lambda m: m.group(1) + "\n" + "\n".join(out) + "\n" + m.group(2),
        text,
        flags=re.S,
    )
    DOC.write_text(new)
    print("\n".join(out))


if __name__ == "__main__":
    main()
