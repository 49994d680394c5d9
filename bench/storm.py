"""sensynth against Storm on the POMDP gridworlds of Storm's CAV'21 benchmarks, side by side.

    python bench/storm.py MODELS_DIR [--runs 5] [--storm-timeout 120] [--lookahead 100]
                          [--instances obstacle-8 evade-6-2 ...] [--out FILE]

MODELS_DIR is a checkout's ``gridstorm/models/files`` of sjunges/gridworld-by-storm (the
models are not shipped with sensynth). For each instance (a PRISM POMDP, its constants and
the qualitative question ``Pmax=? ["notbad" U "goal"]`` = 1) the same run

- builds the POMDP with stormpy (made canonic) and imports it with ``sensynth.from_storm``;
- decides it with ``sensynth.solve_exact`` (almost-sure winning on belief supports, exact),
  the median of --runs runs after one warm-up run;
- asks Storm's qualitative analysis, the iterative policy search of Junges, Jansen and
  Seshia (CAV 2021) (``stormpy.pomdp.create_iterative_policy_search(...)
  .analyze_for_initial_states(lookahead)`` on the POMDP prepared by
  ``prepare_for_qualitative_search``), once, in a child process killed after
  --storm-timeout seconds ("timeout").

Times: the decision only (sensynth: ``solve_exact``; Storm: preparation and policy search),
both without building the model; the import of the Storm model by sensynth is reported
apart. Storm's "no" is not a proof (its search is over memoryless policies on the POMDP
with a bounded lookahead); where Storm finds a winning policy, sensynth must agree.

avoid.nm names an observable "dir" after a variable of the same name, which Storm 2.0
refuses to build; the bench reads a copy with the observables renamed (dirobs, dir2obs).

By default the table replaces the block between `<!-- storm-bench:begin -->` and
`<!-- storm-bench:end -->` in docs/storm.md; with --instances or --out it goes to FILE
(default storm-quick.md in the current directory).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "storm.md"
BEGIN, END = "<!-- storm-bench:begin -->", "<!-- storm-bench:end -->"
PROPERTY = 'Pmax=? ["notbad" U "goal"]'

# name: (file, constants)
INSTANCES: dict[str, tuple[str, str]] = {
    "obstacle-4": ("obstacle.nm", "N=4"),
    "obstacle-6": ("obstacle.nm", "N=6"),
    "obstacle-8": ("obstacle.nm", "N=8"),
    "refuel-4-4": ("refuel.nm", "N=4,ENERGY=4"),
    "refuel-6-8": ("refuel.nm", "N=6,ENERGY=8"),
    "refuel-7-7": ("refuel.nm", "N=7,ENERGY=7"),
    "rocks-4": ("rocks2.nm", "N=4"),
    "rocks-5": ("rocks2.nm", "N=5"),
    "rocks-6": ("rocks2.nm", "N=6"),
    "evade-4-1": ("evade.nm", "N=4,RADIUS=1"),
    "evade-5-2": ("evade.nm", "N=5,RADIUS=2"),
    "evade-6-2": ("evade.nm", "N=6,RADIUS=2"),
    "evade-7-2": ("evade.nm", "N=7,RADIUS=2"),
    "intercept-5-2": ("intercept.nm", "N=5,RADIUS=2"),
    "intercept-7-2": ("intercept.nm", "N=7,RADIUS=2"),
    "avoid-5-2": ("avoid.nm", "N=5,RADIUS=2"),
    "avoid-7-4": ("avoid.nm", "N=7,RADIUS=4"),
}
# The instances of the targets (each <= 1 s, evade-7-2 <= 5 s, >= 100x Storm).
TARGETS = {
    "obstacle-8": 1.0,
    "refuel-6-8": 1.0,
    "refuel-7-7": 1.0,
    "rocks-4": 1.0,
    "rocks-6": 1.0,
    "evade-6-2": 1.0,
    "evade-7-2": 5.0,
    "intercept-7-2": 1.0,
    "avoid-7-4": 1.0,
}
# Renamed observables of avoid.nm (Storm 2.0 refuses an observable named after a variable).
PATCHES = {
    "avoid.nm": [
        ('observable "dir" =', 'observable "dirobs" ='),
        ('observable "dir2" =', 'observable "dir2obs" ='),
    ]
}


def model_file(models: Path, name: str, tmp: Path) -> Path:
    """The model file to read: the checkout's, or a patched copy in ``tmp``."""
    path = models / name
    if name not in PATCHES:
        return path
    text = path.read_text(encoding="utf-8")
    for old, new in PATCHES[name]:
        text = text.replace(old, new)
    out = tmp / name
    out.write_text(text, encoding="utf-8")
    return out


def build(path: Path, constants: str) -> tuple[Any, Any, float]:
    """The canonic stormpy POMDP, its property, and the build time."""
    import stormpy
    import stormpy.pomdp

    t0 = time.perf_counter()
    program = stormpy.parse_prism_program(str(path))
    program, _ = stormpy.instantiate_constants(program, constants)
    prop = stormpy.parse_properties(PROPERTY, program)[0]
    options = stormpy.BuilderOptions()
    options.set_build_all_labels()
    options.set_build_choice_labels()
    model = stormpy.pomdp.make_canonic(stormpy.build_model(program, options=options))
    return model, prop, time.perf_counter() - t0


def storm_worker(path: str, constants: str, lookahead: int) -> None:
    """Child process: Storm's qualitative analysis of one instance; prints a JSON line."""
    import stormpy.pomdp

    model, prop, build_s = build(Path(path), constants)
    t0 = time.perf_counter()
    prepared = stormpy.pomdp.prepare_for_qualitative_search(model, prop)
    search = stormpy.pomdp.create_iterative_policy_search(prepared, prop)
    winning = bool(search.analyze_for_initial_states(lookahead))
    seconds = time.perf_counter() - t0
    print(json.dumps({"winning": winning, "seconds": seconds, "build_s": build_s}), flush=True)


def run_storm(path: Path, constants: str, lookahead: int, timeout: float) -> dict[str, Any]:
    cmd = [sys.executable, __file__, "--storm-worker", str(path), constants, str(lookahead)]
    try:
        done = subprocess.run(
            cmd, capture_output=True, text=True, timeout=timeout, env=dict(os.environ)
        )
    except subprocess.TimeoutExpired:
        return {"winning": None, "seconds": None, "status": "timeout"}
    lines = [ln for ln in done.stdout.splitlines() if ln.startswith("{")]
    if done.returncode != 0 or not lines:
        err = (done.stderr.strip().splitlines() or ["no output"])[-1]
        return {"winning": None, "seconds": None, "status": f"error: {err[:80]}"}
    out = json.loads(lines[-1])
    out["status"] = "ok"
    return out


def run_sensynth(model: Any, path: Path, runs: int) -> dict[str, Any]:
    import sensynth as ss
    from sensynth.storm import explicit_model, game_of_model

    t0 = time.perf_counter()
    game = game_of_model(explicit_model(model, source=str(path)), PROPERTY)
    import_s = time.perf_counter() - t0
    times, verdicts, sets = [], set(), 0
    ss.solve_exact(game, objective="almost-sure")  # one warm-up run, not timed
    for _ in range(runs):
        t = time.perf_counter()
        r = ss.solve_exact(game, objective="almost-sure")
        times.append(time.perf_counter() - t)
        verdicts.add(r.almost_sure if r.complete else None)
        sets = r.knowledge_sets
    if len(verdicts) != 1:
        raise SystemExit(f"{path}: solve_exact gave different verdicts {verdicts}")
    return {
        "winning": verdicts.pop(),
        "seconds": statistics.median(times),
        "min": min(times),
        "max": max(times),
        "import_s": import_s,
        "game_states": game.num_states,
        "knowledge_sets": sets,
    }


def fmt_time(s: float | None) -> str:
    if s is None:
        return "—"
    if s < 0.01:
        return f"{s * 1000:.2f} ms"
    if s < 1:
        return f"{s * 1000:.0f} ms"
    return f"{s:.2f} s"


def verdict(v: bool | None) -> str:
    return "—" if v is None else ("yes" if v else "no")


def table(rows: list[dict[str, Any]], args: argparse.Namespace) -> str:
    import stormpy

    import sensynth as ss

    lines = [
        f"Run of `python bench/storm.py` on {platform.machine()} ({os.cpu_count()} cores), "
        f"sensynth {ss.__version__}, stormpy {stormpy.__version__}; sensynth: median of "
        f'{args.runs} runs of `solve_exact(game, objective="almost-sure")` after a warm-up run; '
        "Storm: one run of "
        f"the iterative policy search (lookahead {args.lookahead}), killed after "
        f"{args.storm_timeout:g} s. Question: `{PROPERTY}` = 1 from the initial state.",
        "",
        "| instance | constants | POMDP states | observations | game states | sensynth | "
        "sensynth time | Storm | Storm time | Storm / sensynth | import |",
        "|---|---|---:|---:|---:|---|---:|---|---:|---:|---:|",
    ]
    for r in rows:
        s, st = r["sensynth"], r["storm"]
        if st["status"] == "ok":
            storm_v, storm_t = verdict(st["winning"]), fmt_time(st["seconds"])
            ratio = f"{st['seconds'] / s['seconds']:,.0f}×" if s["seconds"] > 0 else "—"
        elif st["status"] == "timeout":
            storm_v, storm_t = "timeout", f"> {args.storm_timeout:g} s"
            ratio = f"> {args.storm_timeout / s['seconds']:,.0f}×"
        else:
            storm_v, storm_t, ratio = st["status"], "—", "—"
        lines.append(
            f"| {r['name']} | {r['constants']} | {r['states']:,} | {r['observations']:,} | "
            f"{s['game_states']:,} | {verdict(s['winning'])} | {fmt_time(s['seconds'])} | "
            f"{storm_v} | {storm_t} | {ratio} | {fmt_time(s['import_s'])} |"
        )
    lines += [
        "",
        "POMDP states and observations are Storm's (canonic); game states are the sensynth "
        "game's (Storm's states and one random state per probabilistic choice); import is "
        "`from_storm`'s mapping of the built model to the game.",
    ]
    return "\n".join(lines) + "\n"


def check(rows: list[dict[str, Any]]) -> list[str]:
    problems = []
    for r in rows:
        s, st = r["sensynth"], r["storm"]
        if st["status"] == "ok" and st["winning"] and s["winning"] is not True:
            problems.append(
                f"{r['name']}: Storm finds a winning policy, sensynth says {s['winning']}"
            )
        target = TARGETS.get(r["name"])
        if target is not None and s["seconds"] > target:
            problems.append(f"{r['name']}: sensynth took {s['seconds']:.3f} s (target {target} s)")
        if target is not None and st["status"] == "ok" and st["seconds"] < 100 * s["seconds"]:
            problems.append(f"{r['name']}: less than 100x faster than Storm")
    return problems


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--storm-worker"]:
        storm_worker(argv[1], argv[2], int(argv[3]))
        return 0
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("models", type=Path, help="gridworld-by-storm's gridstorm/models/files")
    ap.add_argument("--runs", type=int, default=5, help="sensynth runs per instance (median)")
    ap.add_argument("--storm-timeout", type=float, default=120.0, help="seconds per instance")
    ap.add_argument("--lookahead", type=int, default=100, help="Storm's policy-search lookahead")
    ap.add_argument("--instances", nargs="+", choices=sorted(INSTANCES), default=None)
    ap.add_argument("--out", type=Path, default=None, help="write the table here")
    ap.add_argument("--json", type=Path, default=None, help="also write the raw results")
    args = ap.parse_args(argv)
    if not (args.models / "evade.nm").is_file():
        ap.error(f"{args.models}: no evade.nm (expected gridstorm/models/files)")
    names = args.instances or list(INSTANCES)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            file, constants = INSTANCES[name]
            path = model_file(args.models, file, Path(tmp))
            model, _, build_s = build(path, constants)
            s = run_sensynth(model, path, args.runs)
            st = run_storm(path, constants, args.lookahead, args.storm_timeout)
            row = {
                "name": name,
                "constants": constants,
                "states": int(model.nr_states),
                "observations": int(model.nr_observations),
                "build_s": build_s,
                "sensynth": s,
                "storm": st,
            }
            rows.append(row)
            print(
                f"{name:15} states {row['states']:7,} sensynth {verdict(s['winning']):3} "
                f"{fmt_time(s['seconds']):>9}  Storm {st['status']:8} "
                f"{verdict(st.get('winning')):3} {fmt_time(st.get('seconds')):>9}",
                flush=True,
            )
    text = table(rows, args)
    if args.json is not None:
        args.json.write_text(json.dumps(rows, indent=1), encoding="utf-8")
    if args.instances or args.out:
        out = args.out or Path("storm-quick.md")
        out.write_text(text, encoding="utf-8")
        print(f"wrote {out}")
    else:
        doc = DOC.read_text(encoding="utf-8")
        if BEGIN not in doc or END not in doc:
            raise SystemExit(f"{DOC}: no {BEGIN} ... {END} block")
        a, b = doc.index(BEGIN) + len(BEGIN), doc.index(END)
        DOC.write_text(doc[:a] + "\n" + text + doc[b:], encoding="utf-8")
        print(f"wrote the table into {DOC}")
    problems = check(rows)
    for p in problems:
        print("TARGET MISSED:", p)
    return 1 if problems else 0


if __name__ == "__main__":
    raise SystemExit(main())
