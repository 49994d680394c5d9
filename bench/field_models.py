"""The field's own models, run as a new user runs them: sensynth's verdicts beside stormpy's.

    python bench/field_models.py [--ihp DIR] [--paynt DIR] [--storm-tests DIR] [--time-limit 20]
                                 [--storm-timeout 30] [--only crypt3 drone4-1 ...] [--out FILE.md]

The models are not shipped with sensynth; fetch them first:

- ``--ihp``: the ``models`` folder of moves-rwth/indefinite-horizon-pomdps (the nine ATVA'20
  families: crypt, drone, grid, grid-avoid, maze2, network, nrp, refuel, samplerocks);
- ``--paynt``: the ``models`` folder of randriu/synthesis (PAYNT): its ``cassandra/pomdp``
  files are read (they carry rewards, no target, so only the reading is timed);
- ``--storm-tests``: Storm's ``resources/examples/testfiles`` (moves-rwth/storm): every DTMC,
  MDP and POMDP file there is read and asked the reachability of its first label, beside
  Storm's value (:func:`storm_test_worker`).

Each PRISM instance runs the command a user would type, in a child process with a wall-clock
limit: ``sensynth exact FILE --constants ... --property ... --time-limit S --json`` (both
verdicts; almost-sure first on these probabilistic models). Beside it, stormpy's qualitative
analysis in another child process: the iterative policy search of Junges, Jansen and Seshia
(CAV 2021) on the POMDP prepared for it (``prepare_for_qualitative_search``), whose "yes" is a
proof of an almost-sure winning policy and whose "no" is not (bounded lookahead, memoryless
policies). Times are wall-clock seconds of the whole command (building the model included).

The table goes to ``--out`` (default: stdout); ``docs/storm.md`` holds one run of it.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

# name: (file under --ihp, constants, property)
REACH = 'Pmax=? ["notbad" U "goal"]'
GOAL = 'Pmax=? [F "goal"]'
INSTANCES: dict[str, tuple[str, str, str]] = {
    "crypt3": ("crypt/crypt3.prism", "", "Pmax=? [F correct=1]"),
    "crypt4": ("crypt/crypt4.prism", "", "Pmax=? [F correct=1]"),
    "crypt5": ("crypt/crypt5.prism", "", "Pmax=? [F correct=1]"),
    "crypt6": ("crypt/crypt6.prism", "", "Pmax=? [F correct=1]"),
    "drone4-1": ("drone/drone4-1_explicit.prism", "", REACH),
    "drone4-2": ("drone/drone4-2_explicit.prism", "", REACH),
    "drone-N4-R1": ("drone/drone.prism", "N=4,R=1", REACH),
    "grid": ("grid/4x4grid.prism", "", 'Pmax=? [F "goal"]'),
    "grid-sl": ("grid/4x4grid-sl.prism", "sl=0.1", 'Pmax=? [F "goal"]'),
    "grid-avoid": ("grid-avoid/4x4grid-avoid.prism", "", 'Pmax=? [!"bad" U "goal"]'),
    "grid-avoid-sl": ("grid-avoid/4x4grid-avoid-sl.prism", "sl=0.1", 'Pmax=? [!"bad" U "goal"]'),
    "maze2": ("maze2/maze2.prism", "", REACH),
    "maze2-sl": ("maze2/maze2-sl.prism", "sl=0.1", GOAL),
    "network2": ("network/network2.prism", "K=2,T=3", "Pmax=? [F sched=0 & t=T-1 & k=K-1]"),
    "nrp-K4": ("nrp/nrp.prism", "K=4", 'Pmax=? [F "unfair"]'),
    "refuel06": ("refuel/refuel06_explicit.prism", "", REACH),
    "refuel08": ("refuel/refuel08_explicit.prism", "", REACH),
    "refuel-N6": ("refuel/refuel.prism", "N=6", REACH),
    "samplerocks04": ("samplerocks/samplerocks04_explicit.prism", "", GOAL),
    "samplerocks08": ("samplerocks/samplerocks08_explicit.prism", "", GOAL),
    "samplerocks12": ("samplerocks/samplerocks12_explicit.prism", "", GOAL),
    "samplerocks-N4": ("samplerocks/samplerocks.prism", "N=4", GOAL),
    "running-example": ("running_example.prism", "", 'Pmax=? [F "goal"]'),
}


def storm_worker(path: str, constants: str, prop_text: str, lookahead: int) -> None:
    """Child process: stormpy's qualitative policy search; prints one JSON line."""
    import stormpy
    import stormpy.pomdp

    t0 = time.perf_counter()
    program = stormpy.parse_prism_program(path)
    if constants:
        program, _ = stormpy.instantiate_constants(program, constants)
    prop = stormpy.parse_properties(prop_text, program)[0]
    options = stormpy.BuilderOptions([prop.get_raw_formula()])
    options.set_build_all_labels()
    options.set_build_choice_labels()
    model = stormpy.pomdp.make_canonic(stormpy.build_model(program, options=options))
    prepared = stormpy.pomdp.prepare_for_qualitative_search(model, prop)
    search = stormpy.pomdp.create_iterative_policy_search(prepared, prop)
    winning = bool(search.analyze_for_initial_states(lookahead))
    seconds = time.perf_counter() - t0
    print(json.dumps({"winning": winning, "seconds": seconds}), flush=True)


def storm_test_worker(path: str) -> None:
    """Child process: one of Storm's test files, read by sensynth and checked by Storm.

    The question is reachability of the file's first label other than ``init`` and
    ``deadlock``: ``P=? [F "l"]`` on a DTMC, ``Pmax=? [F "l"]`` otherwise. On a DTMC or an MDP
    sensynth's complete-information answer is exact, so it must be "yes" iff Storm's value is
    1; on a POMDP sensynth's almost-sure verdict is reported (Storm's value is not computed).
    """
    import stormpy

    import sensynth as ss
    from sensynth.storm import load_storm_model

    out: dict[str, Any] = {}
    try:
        model, _ = load_storm_model(path)
    except ss.SensynthError as e:
        print(json.dumps({"error": f"{type(e).__name__}: {str(e).split(': ', 1)[-1]}"}))
        return
    kind = str(model.model_type).split(".")[-1]
    labels = sorted(set(model.labeling.get_labels()) - {"init", "deadlock"})
    out |= {"kind": kind, "states": int(model.nr_states)}
    if not labels:
        print(json.dumps(out | {"note": "no label to ask about"}))
        return
    op = "P" if kind == "DTMC" else "Pmax"
    prop = f'{op}=? [F "{labels[0]}"]'
    out["property"] = prop
    t0 = time.perf_counter()
    try:
        game = ss.from_storm(path, property=prop)
        if kind == "POMDP":
            r = ss.solve_exact(game, objective="almost-sure", time_limit=20)
            out["sensynth"] = r.almost_sure
        else:
            out["sensynth"] = bool(ss.solve(game).initial_winning)
    except ss.SensynthError as e:
        out["sensynth_error"] = f"{type(e).__name__}: {str(e).split(': ', 1)[-1]}"
    out["sensynth_s"] = time.perf_counter() - t0
    if kind != "POMDP":
        formula = stormpy.parse_properties(prop)[0]
        result = stormpy.model_checking(model, formula, only_initial_states=True)
        values = [float(result.get_value(int(s))) for s in model.initial_states]
        out["storm_value"] = min(values)
    print(json.dumps(out), flush=True)


def storm_test_rows(folder: Path) -> list[dict[str, Any]]:
    """Every DTMC, MDP and POMDP test file of Storm's (``resources/examples/testfiles``)."""
    from sensynth.io import STORM_FORMATS, format_of

    rows = []
    for sub in ("dtmc", "mdp", "pomdp"):
        for f in sorted((folder / sub).glob("*")):
            if format_of(f) not in STORM_FORMATS:
                continue
            doc, status, wall = _child(
                [sys.executable, __file__, "--storm-test-worker", str(f)], 60
            )
            rows.append({"name": f"{sub}/{f.name}", "doc": doc, "status": status, "wall": wall})
    return rows


def _child(cmd: list[str], timeout: float) -> tuple[dict[str, Any] | None, str, float]:
    """Run ``cmd``; its last JSON line, a status, and the wall-clock seconds."""
    t0 = time.perf_counter()
    try:
        done = subprocess.run(
            cmd, capture_output=True, text=True, timeout=timeout, env=dict(os.environ)
        )
    except subprocess.TimeoutExpired:
        return None, f"timeout ({timeout:g} s)", time.perf_counter() - t0
    wall = time.perf_counter() - t0
    lines = [ln for ln in done.stdout.splitlines() if ln.startswith("{")]
    if not lines:
        err = (done.stderr.strip().splitlines() or ["no output"])[-1]
        return None, f"exit {done.returncode}: {err[:200]}", wall
    return json.loads(lines[-1]), "ok", wall


def run_sensynth(path: Path, constants: str, prop: str, limit: float) -> dict[str, Any]:
    cmd = [sys.executable, "-m", "sensynth.cli", "exact", str(path), "--property", prop]
    if constants:
        cmd += ["--constants", constants]
    cmd += ["--time-limit", str(limit), "--json"]
    doc, status, wall = _child(cmd, limit * 2 + 60)
    return {"doc": doc, "status": status, "wall": wall}


def run_storm(path: Path, constants: str, prop: str, timeout: float) -> dict[str, Any]:
    cmd = [sys.executable, __file__, "--storm-worker", str(path), constants, prop, "100"]
    doc, status, wall = _child(cmd, timeout)
    return {"doc": doc, "status": status, "wall": wall}


def verdict(v: Any) -> str:
    return "—" if v is None else ("yes" if v else "no")


def prism_rows(ihp: Path, names: list[str], args: argparse.Namespace) -> list[dict[str, Any]]:
    rows = []
    for name in names:
        file, constants, prop = INSTANCES[name]
        path = ihp / file
        if not path.exists():
            rows.append({"name": name, "missing": True})
            continue
        s = run_sensynth(path, constants, prop, args.time_limit)
        st = run_storm(path, constants, prop, args.storm_timeout)
        row = {"name": name, "constants": constants, "property": prop, "sensynth": s, "storm": st}
        rows.append(row)
        print(f"{name}: sensynth {s['status']} {s['wall']:.1f} s, storm {st['status']}",
              file=sys.stderr, flush=True)  # fmt: skip
    return rows


def cassandra_rows(folder: Path) -> list[dict[str, Any]]:
    from sensynth.pomdp_file import parse_pomdp

    rows = []
    for f in sorted(folder.glob("*.pomdp")):
        t0 = time.perf_counter()
        try:
            pf = parse_pomdp(f.read_text(encoding="utf-8"), source=f.name)
            status = f"{len(pf.states)} states, {len(pf.actions)} actions"
        except Exception as e:  # a table row, whatever the reader says
            status = f"{type(e).__name__}: {str(e)[:80]}"
        rows.append({"name": f.name, "status": status, "seconds": time.perf_counter() - t0})
    return rows


def table(prism: list[dict[str, Any]], cassandra: list[dict[str, Any]], args: Any) -> str:
    out = [
        f"sensynth `exact --time-limit {args.time_limit:g}` beside stormpy's policy search "
        f"(lookahead 100, {args.storm_timeout:g} s); {platform.machine()}, "
        f"{os.cpu_count()} cores, Python {platform.python_version()}; wall-clock seconds of "
        "each whole command (model built each time).",
        "",
        "| instance | constants | property | sensynth sure | sensynth almost sure | "
        "complete | knowledge sets | sensynth (s) | Storm: winning policy found | Storm (s) |",
        "|---|---|---|---|---|---|---:|---:|---|---:|",
    ]
    for r in prism:
        if r.get("missing"):
            out.append(f"| {r['name']} | | | file missing | | | | | | |")
            continue
        s, st = r["sensynth"], r["storm"]
        d = s["doc"] or {}
        if s["doc"] is None:
            # The command's one-line error, without the program and file names.
            msg = s["status"].split("error: ", 1)[-1].replace(str(args.ihp) + "/", "")
            sure, almost = f"error: {msg.split(': ', 1)[-1]}", ""
            complete, sets = "", ""
        else:
            sure, almost = verdict(d.get("sure")), verdict(d.get("almost_sure"))
            complete = "yes" if d.get("complete") else f"no ({d.get('stopped')})"
            sets = f"{d.get('knowledge_sets', 0):,}"
        storm = verdict(st["doc"]["winning"]) if st["doc"] else st["status"].split(": ", 1)[-1]
        storm_s = f"{st['wall']:.2f}" if st["doc"] else ""
        out.append(
            f"| {r['name']} | {r['constants'] or '—'} | `{r['property']}` | {sure} | {almost} | "
            f"{complete} | {sets} | {s['wall']:.2f} | {storm} | {storm_s} |"
        )
    if cassandra:
        ok = sum("states" in r["status"] for r in cassandra)
        out += [
            "",
            f"Cassandra files (PAYNT's `cassandra/pomdp`): {ok} of {len(cassandra)} read "
            f"({sum(r['seconds'] for r in cassandra):.1f} s in all); they carry rewards and no "
            "target, so no verdict.",
        ]
        bad = [r for r in cassandra if "states" not in r["status"]]
        for r in bad:
            out.append(f"- {r['name']}: {r['status']}")
    disagree = [
        r["name"]
        for r in prism
        if not r.get("missing")
        and r["storm"]["doc"]
        and r["storm"]["doc"]["winning"]
        and r["sensynth"]["doc"]
        and r["sensynth"]["doc"].get("almost_sure") is False
    ]
    out += [
        "",
        "Disagreements (Storm found an almost-sure winning policy, sensynth says none): "
        + (", ".join(disagree) if disagree else "none"),
    ]
    return "\n".join(out) + "\n"


def storm_test_table(rows: list[dict[str, Any]]) -> str:
    """Storm's test files: what sensynth read, its verdict, Storm's value."""
    if not rows:
        return ""
    out = [
        "",
        "Storm's own test files (`resources/examples/testfiles/{dtmc,mdp,pomdp}`): reachability "
        "of the first label; on a DTMC or MDP sensynth's answer must be yes iff Storm's value "
        "is 1.",
        "",
        "| file | type | states | property | sensynth | Storm's value | agree |",
        "|---|---|---:|---|---|---:|---|",
    ]
    agree = disagree = 0
    for r in rows:
        d = r["doc"]
        if d is None:
            out.append(f"| {r['name']} | | | | {r['status']} | | |")
            continue
        if "error" in d:
            out.append(f"| {r['name']} | | | | refused: {d['error'][:110]} | | |")
            continue
        verdict_ = d.get("sensynth")
        shown = d.get("sensynth_error") or ("—" if verdict_ is None else verdict(verdict_))
        value = d.get("storm_value")
        same = ""
        if value is not None and verdict_ is not None:
            ok = verdict_ == (value >= 1 - 1e-9)
            agree += ok
            disagree += not ok
            same = "yes" if ok else "**no**"
        out.append(
            f"| {r['name']} | {d.get('kind', '')} | {d.get('states', '')} | "
            f"`{d.get('property', d.get('note', ''))}` | {shown} | "
            f"{'' if value is None else f'{value:.6g}'} | {same} |"
        )
    out += ["", f"Agreements with Storm's value: {agree}; disagreements: {disagree}."]
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Run the instances; print (or write) the table."""
    raw = sys.argv[1:] if argv is None else argv
    if raw[:1] == ["--storm-test-worker"]:
        storm_test_worker(raw[1])
        return 0
    if raw[:1] == ["--storm-worker"]:
        storm_worker(raw[1], raw[2], raw[3], int(raw[4]))
        return 0
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ihp", type=Path, help="indefinite-horizon-pomdps/models")
    p.add_argument("--paynt", type=Path, help="randriu/synthesis models folder")
    p.add_argument("--time-limit", type=float, default=20.0, help="sensynth's --time-limit")
    p.add_argument("--storm-timeout", type=float, default=30.0, help="Storm's wall-clock limit")
    p.add_argument("--storm-tests", type=Path, help="Storm's resources/examples/testfiles folder")
    p.add_argument("--only", nargs="+", choices=sorted(INSTANCES), help="these instances only")
    p.add_argument("--out", type=Path, help="write the table here (default: stdout)")
    args = p.parse_args(raw)
    prism = [] if args.ihp is None else prism_rows(args.ihp, args.only or list(INSTANCES), args)
    cassandra = []
    if args.paynt is not None:
        cassandra = cassandra_rows(args.paynt / "cassandra" / "pomdp")
    tests = [] if args.storm_tests is None else storm_test_rows(args.storm_tests)
    if args.out is not None:
        raw_rows = {"prism": prism, "cassandra": cassandra, "storm_tests": tests}
        args.out.with_suffix(".json").write_text(json.dumps(raw_rows, indent=1), encoding="utf-8")
    text = table(prism, cassandra, args) + storm_test_table(tests)
    if args.out is None:
        print(text, end="")
    else:
        args.out.write_text(text, encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
