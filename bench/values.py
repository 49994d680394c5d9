"""Quantitative answers, side by side: sensynth's sound values (``ss.values``, ε = 1e-6)
against Storm's sound engine on the same MDPs, and against sensynth's own qualitative solve
on 2½-player products at scale. One fresh process per case; every case has a timeout.

    python bench/values.py [--gridworld DIR] [--qcomp DIR] [--repeat 3] [--quick]
                           [--cases refuel-5-4 csma-4-2 ...] [--timeout 600] [--out FILE]

Three kinds of case:

- ``prism``: a PRISM model built once by stormpy (all labels and choice labels), then
  (a) ``ss.from_storm(model, property=...)`` (timed apart: *import*) and ``ss.values(game)``
  (*values*: the whole sound solve, its qualitative solve included) and (b)
  ``stormpy.model_checking(model, prop, environment=...)`` on the same built model, with
  Storm's sound environment (``stormpy.environments.sound()``: topological min-max solver with
  soundness forced, optimistic value iteration inside, relative precision 1e-6) and with
  interval iteration at absolute precision 1e-6 (the same environment with
  ``min_max().method = INTERVAL_ITERATION``). The two runs alternate, --repeat times.
  The POMDP gridworlds (CAV'21, the ``gridworld`` folder of randriu/synthesis
  ``models/archive/gridworld`` or ``gridstorm/models/files`` of sjunges/gridworld-by-storm) are
  read as MDPs: a temporary copy with ``pomdp`` replaced by ``mdp`` and the observables
  removed, the complete-information reading (the value of the POMDP's game in sensynth is the
  same number). The QComp MDPs are the ``benchmarks/mdp`` folder of ahartmanns/qcomp; a
  property over variables is given a label in a temporary copy (sensynth reads labels only).
- ``wumpus-mdp``: a random-Wumpus scenario (no adversary: an MDP) with a slippery robot and a
  reach-avoid task; sensynth solves its own product, Storm the same product exported to its
  explicit format (.tra/.lab, an extra losing sink for doomed states and dead ends) with
  ``Pmax=? [GF "acc"]`` (LTL on the MDP), sound environment. The export and Storm's parse are
  timed apart and not compared.
- ``game``: the random-Wumpus products of bench/stochastic.py (rw7 ... rw64) with ``slip``
  and the reach-avoid task (one round of the patrol; the GF patrol has value 0 with any slip),
  ``ss.solve`` and ``ss.values`` alternating in one process: the ratio values / solve, the share
  of states with a value strictly between 0 and 1 (lo > 0 and hi < 1), peak memory.

Values are compared at the initial state (the smallest over the initial states where there
are several, as ``Values.initial`` does): Storm's value must lie in sensynth's [lo, hi]
widened by ε; ``diff`` is the largest distance from Storm's value to an end of the interval.

By default the table replaces the block between `<!-- values:begin -->` and
`<!-- values:end -->` of docs/benchmarks.md (bench/run.py keeps that block when it rewrites
the report); with --cases or --quick it goes to values-quick.md in the current directory.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))

from report import splice  # noqa: E402 - bench/ is on sys.path

BEGIN, END = "<!-- values:begin -->", "<!-- values:end -->"
EPSILON = 1e-6
MEMORY_LIMIT = 12 * 2**30  # address space of a worker
REACH_AVOID = "!crash U (r1 & (!crash U (r2 & (!crash U r3))))"

# name: (kind, parameters, quick?)
# prism: folder option, file, constants, property, extra labels, read a POMDP as an MDP
CASES: dict[str, tuple[str, dict[str, Any], bool]] = {
    "refuel-5-4": (
        "prism",
        {
            "dir": "gridworld",
            "file": "refuel.nm",
            "constants": "N=5,ENERGY=4",
            "property": 'Pmax=? ["notbad" U "goal"]',
            "pomdp": True,
        },
        True,
    ),
    "refuel-7-7": (
        "prism",
        {
            "dir": "gridworld",
            "file": "refuel.nm",
            "constants": "N=7,ENERGY=7",
            "property": 'Pmax=? ["notbad" U "goal"]',
            "pomdp": True,
        },
        True,
    ),
    "evade-7-2": (
        "prism",
        {
            "dir": "gridworld",
            "file": "evade.nm",
            "constants": "N=7,RADIUS=2",
            "property": 'Pmax=? ["notbad" U "goal"]',
            "pomdp": True,
        },
        False,
    ),
    "avoid-7-4": (
        "prism",
        {
            "dir": "gridworld",
            "file": "avoid.nm",
            "constants": "N=7,RADIUS=4",
            "property": 'Pmax=? ["notbad" U "goal"]',
            "pomdp": True,
        },
        False,
    ),
    "intercept-7-2": (
        "prism",
        {
            "dir": "gridworld",
            "file": "intercept.nm",
            "constants": "N=7,RADIUS=2",
            "property": 'Pmax=? ["notbad" U "goal"]',
            "pomdp": True,
        },
        False,
    ),
    "csma-2-2-max": (
        "prism",
        {
            "dir": "qcomp",
            "file": "csma/csma.2-2.prism",
            "constants": "",
            "property": 'Pmax=? [ !"collision_max_backoff" U "all_delivered" ]',
        },
        True,
    ),
    "csma-4-2-max": (
        "prism",
        {
            "dir": "qcomp",
            "file": "csma/csma.4-2.prism",
            "constants": "",
            "property": 'Pmax=? [ !"collision_max_backoff" U "all_delivered" ]',
        },
        False,
    ),
    "csma-4-2-min": (
        "prism",
        {
            "dir": "qcomp",
            "file": "csma/csma.4-2.prism",
            "constants": "",
            "property": 'Pmin=? [ !"collision_max_backoff" U "all_delivered" ]',
        },
        False,
    ),
    "consensus-6-2-disagree": (
        "prism",
        {
            "dir": "qcomp",
            "file": "consensus/consensus.6.prism",
            "constants": "K=2",
            "property": 'Pmax=? [ F "done_disagree" ]',
            "labels": {
                "done_disagree": "pc1=3 & pc2=3 & pc3=3 & pc4=3 & pc5=3 & pc6=3 & "
                "!(coin1=coin2 & coin2=coin3 & coin3=coin4 & coin4=coin5 & coin5=coin6)"
            },
        },
        False,
    ),
    "zeroconf-1000-4-max": (
        "prism",
        {
            "dir": "qcomp",
            "file": "zeroconf/zeroconf.prism",
            "constants": "N=1000,K=4,reset=false",
            "property": 'Pmax=? [ F "correct" ]',
            "labels": {"correct": "l=4 & ip=1"},
        },
        False,
    ),
    "zeroconf-1000-4-min": (
        "prism",
        {
            "dir": "qcomp",
            "file": "zeroconf/zeroconf.prism",
            "constants": "N=1000,K=4,reset=false",
            "property": 'Pmin=? [ F "correct" ]',
            "labels": {"correct": "l=4 & ip=1"},
        },
        False,
    ),
    "firewire_dl-3-800": (
        "prism",
        {
            "dir": "qcomp",
            "file": "firewire_dl/firewire_dl.prism",
            "constants": "delay=3,deadline=800",
            "property": 'Pmin=? [ F "done" ]',
            "labels": {"done": "s=9"},
        },
        False,
    ),
    "wlan_dl-1-80": (
        "prism",
        {
            "dir": "qcomp",
            "file": "wlan_dl/wlan_dl.1.prism",
            "constants": "deadline=80",
            "property": 'Pmin=? [ F "both_sent" ]',
            "labels": {"both_sent": "s1=12 & s2=12"},
        },
        False,
    ),
    "slippery_wumpus": (
        "wumpus-mdp",
        {"toml": "examples/data/slippery_wumpus.toml"},
        True,
    ),
    "rw7-slip0.1-mdp": (
        "wumpus-mdp",
        {"params": {"size": 7, "region": "square"}, "slip": 0.1},
        True,
    ),
    "rw16-slip0.1-mdp": (
        "wumpus-mdp",
        {"params": {"size": 16, "region": "ring", "wumpuses": 1}, "slip": 0.1},
        False,
    ),
    # 2½-player products of bench/stochastic.py's sizes, with slip and the reach-avoid task.
    "rw7-slip0.1": ("game", {"params": {"size": 7, "region": "square"}, "slip": 0.1}, True),
    "rw16-slip0.1": (
        "game",
        {"params": {"size": 16, "region": "ring", "wumpuses": 3}, "slip": 0.1},
        False,
    ),
    "rw16-slip0.5": (
        "game",
        {"params": {"size": 16, "region": "ring", "wumpuses": 3}, "slip": 0.5},
        False,
    ),
    # The Wumpus roams every cell but the goals: most states have a value strictly between 0
    # and 1. Slow (one run only, stopped at the timeout by ``time_limit``).
    "rw16-full-slip0.1": (
        "game",
        {"params": {"size": 16, "region": "full"}, "slip": 0.1, "max_repeat": 1},
        False,
    ),
    "rw32-slip0.1": (
        "game",
        {"params": {"size": 32, "region": "ring", "wumpuses": 2}, "slip": 0.1},
        False,
    ),
    "rw64-slip0.1": (
        "game",
        {"params": {"size": 64, "ring": 16, "wumpuses": 2}, "slip": 0.1},
        False,
    ),
}


def spread(xs: list[float]) -> dict[str, float]:
    return {"median": statistics.median(xs), "min": min(xs), "max": max(xs)}


# --- Storm -------------------------------------------------------------------------------


def pomdp_as_mdp(text: str) -> str:
    """A PRISM POMDP program read as an MDP: ``pomdp`` → ``mdp``, observables removed."""
    text = re.sub(r"(?ms)^\s*observables\b.*?\bendobservables\s*$", "", text)
    text = re.sub(r'(?m)^\s*observable\s+"[^"]*"\s*=.*?;\s*$', "", text)
    return re.sub(r"(?m)^\s*pomdp\s*$", "mdp", text, count=1)


def storm_environments() -> dict[str, Any]:
    """Storm's sound environment, and the same with interval iteration at absolute 1e-6."""
    import stormpy

    sound = stormpy.environments.sound()
    ii = stormpy.environments.sound()
    mm = ii.solver().min_max()
    mm.method = stormpy.environments.MinMaxMethod.INTERVAL_ITERATION
    mm.precision = stormpy.Rational("1/1000000")
    mm.relative_termination_criterion = False
    got = ii.solver().min_max()
    assert got.method == stormpy.environments.MinMaxMethod.INTERVAL_ITERATION
    assert sound.solver().force_soundness and ii.solver().force_soundness
    return {"sound": sound, "interval": ii}


def describe_sound() -> str:
    import stormpy

    mm = stormpy.environments.sound().solver().min_max()
    return (
        f"{str(mm.method).split('.')[-1].lower()}, precision {float(mm.precision):g} "
        f"({'relative' if mm.relative_termination_criterion else 'absolute'})"
    )


def storm_check(model: Any, prop: Any, env: Any, states: list[int]) -> tuple[float, float, list]:
    """Seconds of one check, the smallest value over ``states`` and Storm's bounds there."""
    import stormpy

    t = time.perf_counter()
    res = stormpy.model_checking(model, prop, environment=env)
    seconds = time.perf_counter() - t
    vals = [(float(res.get_value(q)), q) for q in states]
    v, q = min(vals)
    b = res[q]
    lower, upper = getattr(b, "lower", None), getattr(b, "upper", None)
    bounds = [None if lower is None else float(lower), None if upper is None else float(upper)]
    return seconds, v, bounds


# --- workers -----------------------------------------------------------------------------


def prism_case(name: str, p: dict[str, Any], folders: dict[str, Path], repeat: int) -> dict:
    import stormpy

    import sensynth as ss

    folder = folders.get(p["dir"])
    if folder is None:
        return {"status": f"skipped: no --{p['dir']} folder"}
    src = folder / p["file"]
    if not src.is_file():
        return {"status": f"skipped: {src} not found"}
    text = src.read_text(encoding="utf-8")
    if p.get("pomdp"):
        text = pomdp_as_mdp(text)
    for label, expr in p.get("labels", {}).items():
        text += f'\nlabel "{label}" = {expr};\n'
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / Path(p["file"]).name
        path.write_text(text, encoding="utf-8")
        t = time.perf_counter()
        program = stormpy.parse_prism_program(str(path), prism_compatibility=True)
        if p["constants"]:
            program, _ = stormpy.instantiate_constants(program, p["constants"])
        prop = stormpy.parse_properties(p["property"], program)[0]
        options = stormpy.BuilderOptions()
        options.set_build_all_labels()
        options.set_build_choice_labels()
        model = stormpy.build_model(program, options=options)
        build_s = time.perf_counter() - t
    t = time.perf_counter()
    game = ss.from_storm(model, property=p["property"])
    import_s = time.perf_counter() - t
    init = [int(q) for q in model.initial_states]
    row = {
        "states": int(model.nr_states),
        "choices": int(model.nr_choices),
        "transitions": int(model.nr_transitions),
        "game_states": game.num_states,
        "build_s": build_s,
        "import_s": import_s,
    }
    return row | compare(game, model, prop, init, repeat)


def compare(game: Any, model: Any, prop: Any, init: list[int], repeat: int) -> dict[str, Any]:
    """ss.values on the game and Storm's two sound checks on the model, alternating."""
    import sensynth as ss

    envs = storm_environments()
    times: dict[str, list[float]] = {"values": [], "sound": [], "interval": []}
    storm: dict[str, Any] = {}
    ss.values(game, epsilon=EPSILON)  # one warm-up run of each, not timed
    for env in envs.values():
        storm_check(model, prop, env, init)
    res = None
    for _ in range(repeat):
        t = time.perf_counter()
        res = ss.values(game, epsilon=EPSILON)
        times["values"].append(time.perf_counter() - t)
        for key, env in envs.items():
            s, v, b = storm_check(model, prop, env, init)
            times[key].append(s)
            storm[key] = {"value": v, "bounds": b}
    assert res is not None
    lo, hi = (float(x) for x in res.initial)
    out: dict[str, Any] = {"lo": lo, "hi": hi, "complete": bool(res.complete)}
    out["max_width"] = float((res.hi - res.lo).max())
    for key in ("values", "sound", "interval"):
        out[f"{key}_s"] = spread(times[key])
    for key, s in storm.items():
        v = s["value"]
        out[f"{key}_value"] = v
        out[f"{key}_bounds"] = s["bounds"]
        out[f"{key}_diff"] = max(abs(v - lo), abs(v - hi))
        out[f"{key}_contained"] = lo - EPSILON <= v <= hi + EPSILON
        # equal within ε: Storm's value within ε of both ends (each tool's ε)
        out[f"{key}_agrees"] = out[f"{key}_diff"] <= 2 * EPSILON
    out["ratio"] = out["values_s"]["median"] / out["sound_s"]["median"]
    out["ratio_interval"] = out["values_s"]["median"] / out["interval_s"]["median"]
    out["status"] = "ok"
    return out


def wumpus_scenario(p: dict[str, Any]):
    from sensynth.gridworld import Scenario

    if "toml" in p:
        return Scenario.load(ROOT / p["toml"])
    from run import scenario_for  # bench/run.py: the same scenarios as the report of record

    sc = scenario_for(p["params"]).with_wumpus_moves("random")
    return replace(sc, task=REACH_AVOID).with_slip(p["slip"])


def export_explicit(game: Any, stem: str) -> tuple[str, str]:
    """The game (no environment state) as Storm's explicit MDP (.tra, .lab), written with
    numpy: a choice per distinct successor of a system state, one choice per random state
    (its edges to one successor merged), doomed states and dead ends (lost) moving to an extra
    sink n; labels ``init`` (the game's initial states) and ``acc`` (its F)."""
    import numpy as np

    owner = np.asarray(game.owner)
    n = len(owner)
    if np.any(owner == 2):
        raise SystemExit("export_explicit(): the game has environment states (not an MDP)")
    src, _, dst = (np.asarray(a, dtype=np.int64) for a in game.edges())
    prob = np.asarray(game.prob, dtype=float)
    deg = np.bincount(src, minlength=n)
    stop = np.asarray(game.doomed, dtype=bool) | (deg == 0)
    keep = ~stop[src]
    src, dst, prob = src[keep], dst[keep], prob[keep]
    key = src * (n + 1) + dst
    u, inv = np.unique(key, return_inverse=True)
    p = np.zeros(len(u))
    np.add.at(p, inv, prob)
    s, d = u // (n + 1), u % (n + 1)
    rand = owner[s] == 3
    p = np.where(rand, p, 1.0)
    choice = np.where(rand, 0, np.arange(len(s)) - np.searchsorted(s, s))
    sinks = np.flatnonzero(stop)
    s = np.concatenate([s, sinks, [n]])
    c = np.concatenate([choice, np.zeros(len(sinks) + 1, dtype=np.int64)])
    d = np.concatenate([d, np.full(len(sinks), n), [n]])
    p = np.concatenate([p, np.ones(len(sinks) + 1)])
    o = np.lexsort((d, c, s))
    tra, lab = stem + ".tra", stem + ".lab"
    with open(tra, "w") as f:
        f.write("mdp\n")
        np.savetxt(f, np.rec.fromarrays([s[o], c[o], d[o], p[o]]), fmt=["%d", "%d", "%d", "%.17g"])
    labs: dict[int, list[str]] = {}
    for q in np.asarray(game.initial).tolist():
        labs.setdefault(q, []).append("init")
    for q in np.flatnonzero(np.asarray(game.accepting, dtype=bool)).tolist():
        labs.setdefault(q, []).append("acc")
    with open(lab, "w") as f:
        f.write("#DECLARATION\ninit acc\n#END\n")
        f.write("".join(f"{q} {' '.join(v)}\n" for q, v in sorted(labs.items())))
    return tra, lab


def wumpus_mdp_case(name: str, p: dict[str, Any], repeat: int) -> dict[str, Any]:
    import numpy as np
    import stormpy

    t = time.perf_counter()
    game = wumpus_scenario(p).game()
    build_s = time.perf_counter() - t
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        tra, lab = export_explicit(game, str(Path(tmp) / name))
        export_s = time.perf_counter() - t
        t = time.perf_counter()
        model = stormpy.build_model_from_explicit(tra, lab)
        parse_s = time.perf_counter() - t
    prop = stormpy.parse_properties('Pmax=? [GF "acc"]')[0]
    row = {
        "states": int(model.nr_states),
        "choices": int(model.nr_choices),
        "transitions": int(model.nr_transitions),
        "game_states": game.num_states,
        "random_states": int(np.count_nonzero(np.asarray(game.owner) == 3)),
        "build_s": build_s,
        "import_s": export_s + parse_s,
    }
    return row | compare(game, model, prop, [int(q) for q in np.asarray(game.initial)], repeat)


def game_case(name: str, p: dict[str, Any], repeat: int, timeout: float) -> dict[str, Any]:
    import numpy as np

    import sensynth as ss

    t = time.perf_counter()
    sc = wumpus_scenario(p)
    game = sc.game()
    build_s = time.perf_counter() - t
    solve_s, values_s = [], []
    res = sol = None
    repeat = min(repeat, p.get("max_repeat", repeat))
    for _ in range(repeat):  # alternate, so that both see the same machine
        t = time.perf_counter()
        sol = ss.solve(game)
        solve_s.append(time.perf_counter() - t)
        t = time.perf_counter()
        res = ss.values(game, epsilon=EPSILON, time_limit=timeout)
        values_s.append(time.perf_counter() - t)
        print(
            json.dumps({"progress": name, "solve_s": solve_s[-1], "values_s": values_s[-1]}),
            file=sys.stderr,
            flush=True,
        )
    assert res is not None and sol is not None
    lo, hi = res.lo, res.hi
    return {
        "states": game.num_states,
        "edges": game.num_edges,
        "random_states": int(np.count_nonzero(np.asarray(game.owner) == 3)),
        "environment_states": int(np.count_nonzero(np.asarray(game.owner) == 2)),
        "build_s": build_s,
        "runs": repeat,
        "solve_s": spread(solve_s),
        "values_s": spread(values_s),
        "ratio": statistics.median(values_s) / statistics.median(solve_s),
        "strict_share": float(np.count_nonzero((lo > 0) & (hi < 1))) / game.num_states,
        "win_share": float(np.count_nonzero(sol.win)) / game.num_states,
        "lo": float(res.initial[0]),
        "hi": float(res.initial[1]),
        "complete": bool(res.complete),
        "max_width": float((hi - lo).max()),
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "status": "ok",
    }


def worker(name: str, args: argparse.Namespace) -> dict[str, Any]:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))
    kind, p, _ = CASES[name]
    folders = {k: v for k, v in (("gridworld", args.gridworld), ("qcomp", args.qcomp)) if v}
    if kind == "prism":
        out = prism_case(name, p, folders, args.repeat)
    elif kind == "wumpus-mdp":
        out = wumpus_mdp_case(name, p, args.repeat)
    else:
        out = game_case(name, p, args.repeat, args.timeout)
    out.setdefault("peak_rss_mb", resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)
    return out


def run_case(name: str, args: argparse.Namespace) -> dict[str, Any]:
    cmd = [
        sys.executable,
        __file__,
        "--worker",
        name,
        "--repeat",
        str(args.repeat),
        "--timeout",
        str(args.timeout),
    ]
    for opt in ("gridworld", "qcomp"):
        if getattr(args, opt):
            cmd += [f"--{opt}", str(getattr(args, opt))]
    load = os.getloadavg()[0]
    # The worker's own budget: every repeat may take up to the timeout, and the build.
    budget = args.timeout * (args.repeat + 1)
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=budget)
    except subprocess.TimeoutExpired:
        return {"status": f"timeout (> {budget:g} s)", "load": load}
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith("{")]
    if p.returncode != 0 or not lines:
        errs = p.stderr.strip().splitlines() or ["no output"]
        # The line that says what went wrong: a Rust panic's message, else the last line.
        keys = ("panicked at", "memory allocation", "Error", "error")
        err = next((ln for ln in reversed(errs) if any(k in ln for k in keys)), errs[-1])
        if "panicked at" in err and errs.index(err) + 1 < len(errs):
            err = err + " " + errs[errs.index(err) + 1]
        if "MemoryError" in p.stderr or "memory allocation" in p.stderr or p.returncode in (-6, -9):
            return {
                "status": f"out of memory (> {MEMORY_LIMIT / 2**30:g} GiB): {err[:80]}",
                "load": load,
            }
        return {"status": f"error: {err[:120]}", "load": load}
    out = json.loads(lines[-1])
    out["load"] = load
    return out


# --- report ------------------------------------------------------------------------------


def fmt(x: dict[str, float] | None) -> str:
    if not x:
        return "—"
    return f"{x['median']:.3g} ({x['min']:.3g}–{x['max']:.3g})"


def val(x: float) -> str:
    return f"{x:.7g}"


def report(rows: list[tuple[str, dict[str, Any]]], args: argparse.Namespace, elapsed: float) -> str:
    import platform

    import stormpy

    import sensynth as ss

    mdp = [(n, r) for n, r in rows if CASES[n][0] != "game"]
    games = [(n, r) for n, r in rows if CASES[n][0] == "game"]
    lines = [
        BEGIN,
        "## Quantitative answers (values)",
        "",
        f"`python bench/values.py{' --quick' if args.quick else ''} --repeat {args.repeat}` "
        f"({elapsed:.0f} s in all) on {platform.machine()} ({os.cpu_count()} cores, shared), "
        f"sensynth {ss.__version__}, stormpy {stormpy.__version__}; `load` is the 1-minute "
        "load average when the case's worker started. One fresh process per case; times are "
        f"medians (min–max) of {args.repeat} runs inside it (MDPs: after one warm-up run of "
        "each tool), sensynth and Storm alternating. "
        f"ε = {EPSILON:g}; timeout {args.timeout:g} s per run, {MEMORY_LIMIT / 2**30:g} GiB "
        "of address space per worker. Models: `--gridworld` is the `models/archive/gridworld` "
        "folder of randriu/synthesis (the CAV'21 POMDP gridworlds, also in "
        "sjunges/gridworld-by-storm), `--qcomp` the `benchmarks/mdp` folder of "
        "ahartmanns/qcomp (the QComp benchmark set); neither ships with sensynth.",
        "",
        "### MDPs: sensynth against Storm's sound engine, same built model",
        "",
        "`values` is `ss.values(game, epsilon=1e-6)` (the qualitative solve included; the "
        "import of the Storm model into a game, `import`, apart); `Storm sound` is "
        "`stormpy.model_checking(model, prop, environment=stormpy.environments.sound())` "
        f"({describe_sound()}, soundness forced), `Storm II` the same environment with "
        "interval iteration at absolute precision 1e-6. Target: values ≤ 0.5× Storm, values "
        "equal within ε. `agrees`: Storm's value (both settings) is within 2ε (each tool's ε) "
        "of both lo and hi; `in [lo, hi]`: it lies in [lo − ε, hi + ε] (sensynth's interval "
        "holds it, tight or not); `diff` the largest distance from Storm's sound value to lo or "
        "hi. POMDP gridworlds are "
        "read as MDPs (observables dropped); `rw*-mdp` and `slippery_wumpus` are sensynth's "
        "random-Wumpus products (no adversary) exported to Storm's explicit format, checked "
        'with `Pmax=? [GF "acc"]`; `import` there is the export and Storm\'s parse.',
        "",
        "| case | property | states | choices | sensynth [lo, hi] at q₀ | complete | Storm sound "
        "| agrees / in [lo, hi] | diff | values (s) | Storm sound (s) | Storm II (s) | values ÷ Storm sound "
        "≤ 0.5 | values ÷ Storm II | build (s) | import (s) | load |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for n, r in mdp:
        kind, p, _ = CASES[n]
        prop = p.get("property", 'Pmax=? [GF "acc"]')
        if r.get("status") != "ok":
            lines.append(
                f"| {n} | `{prop}` | {r.get('status')} |" + " |" * 13 + f" {r['load']:.1f} |"
            )
            continue
        agrees = r["sound_agrees"] and r["interval_agrees"]
        contained = r["sound_contained"] and r["interval_contained"]
        lines.append(
            f"| {n} | `{prop}` | {r['states']:,} | {r['choices']:,} "
            f"| [{val(r['lo'])}, {val(r['hi'])}] | {'yes' if r['complete'] else 'no'} "
            f"| {val(r['sound_value'])} | {'yes' if agrees else 'no'} / {'yes' if contained else 'no'} | {r['sound_diff']:.2g} "
            f"| {fmt(r['values_s'])} | {fmt(r['sound_s'])} | {fmt(r['interval_s'])} "
            f"| {'yes' if r['ratio'] <= 0.5 else 'no'} ({r['ratio']:.2f}) "
            f"| {r['ratio_interval']:.2f} | {r['build_s']:.3g} | {r['import_s']:.3g} "
            f"| {r['load']:.1f} |"
        )
    ok = [r for _, r in mdp if r.get("status") == "ok"]
    if ok:
        tv = sum(r["values_s"]["median"] for r in ok)
        ts = sum(r["sound_s"]["median"] for r in ok)
        ti = sum(r["interval_s"]["median"] for r in ok)
        lines += [
            "",
            f"Total over the {len(ok)} MDP cases run: values {tv:.3g} s, Storm sound {ts:.3g} s, "
            f"Storm II {ti:.3g} s: values ÷ Storm sound = {tv / ts:.2f} (target ≤ 0.5), "
            f"÷ Storm II = {tv / ti:.2f}; agreeing within ε: "
            f"{sum(r['sound_agrees'] and r['interval_agrees'] for r in ok)} of {len(ok)}; Storm's "
            f"value inside sensynth's interval: "
            f"{sum(r['sound_contained'] and r['interval_contained'] for r in ok)} of {len(ok)}; "
            f"complete (hi − lo ≤ ε everywhere): {sum(r['complete'] for r in ok)} of {len(ok)}.",
        ]
    if games:
        lines += [
            "",
            "### 2½-player products at scale: values against the qualitative solve",
            "",
            "bench/stochastic.py's random-Wumpus products with a slippery robot (`slip`) and "
            f"the reach-avoid task `{REACH_AVOID}` (the GF patrol has value 0 with any slip), "
            "`ss.solve(game)` and `ss.values(game, epsilon=1e-6)` alternating in one process. "
            "`0 < v < 1` is the share of states with lo > 0 and hi < 1 (every state of the "
            "product is reachable); target ≥ 10%. `build` includes the slip arena (numpy). "
            "Target: values ÷ solve ≤ 5. A random Wumpus leaves no environment state: these "
            "products are MDPs too (`environment states` 0), solved by the game solver. `runs` "
            "below --repeat: a slow case run once; `complete` no at the timeout means "
            "`values(..., time_limit=timeout)` stopped with sound but wider bounds.",
            "",
            "| case | runs | states | edges | environment states | solve (s) | values (s) | values ÷ solve ≤ 5 | 0 < v < 1 "
            "≥ 10% | Win₁ | [lo, hi] at q₀ | complete | max hi − lo | build (s) | peak MB | load |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for n, r in games:
            if r.get("status") != "ok":
                lines.append(f"| {n} | | {r.get('status')} |" + " |" * 12 + f" {r['load']:.1f} |")
                continue
            share = r["strict_share"]
            lines.append(
                f"| {n} | {r['runs']} | {r['states']:,} | {r['edges']:,} "
                f"| {r['environment_states']:,} | {fmt(r['solve_s'])} "
                f"| {fmt(r['values_s'])} | {'yes' if r['ratio'] <= 5 else 'no'} "
                f"({r['ratio']:.1f}) | {'yes' if share >= 0.1 else 'no'} ({100 * share:.1f}%) "
                f"| {100 * r['win_share']:.1f}% | [{val(r['lo'])}, {val(r['hi'])}] "
                f"| {'yes' if r['complete'] else 'no'} | {r['max_width']:.2g} "
                f"| {r['build_s']:.3g} | {r['peak_rss_mb']:.0f} | {r['load']:.1f} |"
            )
    lines.append(END)
    return "\n".join(lines) + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument(
        "--gridworld",
        type=Path,
        default=None,
        help="folder of refuel.nm, evade.nm, ... (randriu/synthesis "
        "models/archive/gridworld or gridworld-by-storm gridstorm/models/files)",
    )
    ap.add_argument(
        "--qcomp", type=Path, default=None, help="ahartmanns/qcomp's benchmarks/mdp folder"
    )
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--timeout", type=float, default=600.0, help="seconds per run")
    ap.add_argument("--quick", action="store_true", help="the small cases only")
    ap.add_argument("--cases", nargs="*", help=f"known: {', '.join(CASES)}")
    ap.add_argument("--out", default=None)
    ap.add_argument("--json", type=Path, default=None, help="also write the raw results")
    ap.add_argument(
        "--from-json",
        type=Path,
        default=None,
        help="re-render the table from the raw results of --json (no run)",
    )
    ap.add_argument("--elapsed", type=float, default=None, help=argparse.SUPPRESS)
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        print(json.dumps(worker(args.worker, args)), flush=True)
        return 0
    if args.from_json is not None:
        raw = json.loads(args.from_json.read_text(encoding="utf-8"))
        meta = raw.get("meta", {}) if "rows" in raw else {}
        got = raw["rows"] if "rows" in raw else raw
        for k in ("repeat", "timeout", "quick"):
            if k in meta:
                setattr(args, k, meta[k])
        elapsed = meta.get("elapsed", args.elapsed or 0.0)
        block = report(list(got.items()), args, elapsed)
        out = Path(args.out) if args.out else ROOT / "docs" / "benchmarks.md"
        splice(out, block, BEGIN, END)
        print(block)
        return 0
    names = args.cases or [n for n, (_, _, quick) in CASES.items() if quick or not args.quick]
    unknown = [n for n in names if n not in CASES]
    if unknown:
        ap.error(f"unknown case {unknown[0]!r}")
    partial = bool(args.cases) or args.quick
    out = (
        Path(args.out)
        if args.out
        else (Path("values-quick.md") if partial else ROOT / "docs" / "benchmarks.md")
    )
    t0 = time.perf_counter()
    rows = []
    for n in names:
        print(f"running {n} ...", file=sys.stderr, flush=True)
        row = run_case(n, args)
        rows.append((n, row))
        print(json.dumps({"case": n, **row}), flush=True)
    elapsed = time.perf_counter() - t0
    block = report(rows, args, elapsed)
    if args.json is not None:
        meta = {
            "repeat": args.repeat,
            "timeout": args.timeout,
            "quick": args.quick,
            "elapsed": elapsed,
        }
        args.json.write_text(
            json.dumps({"meta": meta, "rows": dict(rows)}, indent=1), encoding="utf-8"
        )
    splice(out, block, BEGIN, END)
    print(block)
    print(f"wrote {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
