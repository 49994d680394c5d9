"""The ``sensynth`` command line (the only module that prints).

Commands: ``solve`` a game file, ``wumpus`` (the paper's experiment), ``run`` a scenario,
``verify`` a controller and ``sensors`` (sensor design). Errors of the library exit with
status 2 and one line naming the file and what is wrong.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from typing import Any

from .errors import SensynthError


def _cmd_solve(args: argparse.Namespace) -> int:
    from .io import load
    from .solve import solve

    t0 = time.perf_counter()
    game = load(args.file, max_states=args.max_states, max_memory=_memory(args))
    t1 = time.perf_counter()
    sol = solve(game)
    t2 = time.perf_counter()
    if args.pgsolver:
        game.to_pgsolver(args.pgsolver)
    if args.json:
        doc: dict[str, Any] = {
            "states": game.num_states,
            "edges": game.num_edges,
            "build_s": t1 - t0,
            "solve_s": t2 - t1,
            "initial_winning": sol.initial_winning,
            "win": [int(q) for q in sol.win.nonzero()[0]],
            "rank": sol.rank.tolist(),
            "strategy": sol.strategy_names(),
            "num_layers": sol.num_layers,
        }
        print(json.dumps(doc))
        return 0
    from rich.console import Console
    from rich.table import Table

    con = Console()
    t = Table(title=f"Büchi game {args.file}", show_header=False)
    t.add_row("states", str(game.num_states))
    t.add_row("edges", str(game.num_edges))
    t.add_row("winning states", str(int(sol.win.sum())))
    t.add_row("rank layers", str(sol.num_layers))
    t.add_row("initial states winning", "yes" if sol.initial_winning else "no")
    t.add_row("build (s)", f"{t1 - t0:.4f}")
    t.add_row("solve (s)", f"{t2 - t1:.4f}")
    con.print(t)
    if game.num_states <= 40:
        st = Table("state", "owner", "F", "rank", "WS", "allow")
        for q in range(game.num_states):
            st.add_row(
                game.state_name(q),
                "sys" if game.owner[q] == 1 else "env",
                "*" if game.accepting[q] else "",
                str(int(sol.rank[q])),
                sol.strategy_name(q) or "",
                ",".join(sol.allow(q)),
            )
        con.print(st)
    if not sol.initial_winning:
        names = ", ".join(game.state_name(int(q)) for q in sol.losing_initial[:10])
        con.print(f"[yellow]losing initial states:[/] {names}")
    return 0


def _phase_factory(enabled: bool):  # noqa: ANN202 - returns a context-manager factory
    """Spinners with elapsed time on stderr, one per phase (only on a terminal)."""
    if not enabled or not sys.stderr.isatty():
        return None
    from rich.console import Console

    con = Console(stderr=True)

    def phase(name: str):  # noqa: ANN202
        return con.status(f"{name}...", spinner="dots")

    return phase


def _fmt(v: Any) -> str:
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.4g}" if abs(v) < 1000 else f"{v:,.0f}"
    return str(v)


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
    ("crashes", "crashes"),
]


def _cmd_experiment(args: argparse.Namespace, scenario: Any) -> int:
    from .gridworld import experiment

    scenario = scenario.with_options(steps=args.steps, seed=args.seed, mode=args.mode, env=args.env)
    result = experiment.run(
        scenario,
        phase=_phase_factory(not args.json),
        max_states=args.max_states,
        max_memory=_memory(args),
    )
    fig = result.figures()
    if args.plot:
        from .plot import plot_belief

        plot_belief(
            result.sim,
            args.plot,
            values=result.belief_cells(),
            ylabel="possible Wumpus cells",
            title=f"{scenario.name}: belief over the first 100 steps (mode {scenario.mode})",
        )
    if args.gif:
        from .gridworld.render import write_gif

        write_gif(result, args.gif, steps=args.gif_steps)
    if args.json:
        print(json.dumps(fig))
        return 0
    from rich.console import Console
    from rich.table import Table

    con = Console()
    run_info = f"mode {scenario.mode}, env {scenario.env}, seed {scenario.seed}"
    t = Table(title=f"{scenario.name}: {scenario.task}  ({run_info})")
    t.add_column("figure")
    t.add_column("sensynth", justify="right")
    t.add_column("paper", justify="right")
    for key, label in ROWS:
        t.add_row(label, _fmt(fig.get(key)), _fmt(experiment.PAPER.get(key)))
    con.print(t)
    if fig["dead_ends"]:
        con.print(
            f"[yellow]{fig['dead_ends']} dead ends:[/] beliefs where neither f_P nor f_S is "
            "defined (Assumption 1 fails); the planner fell back to a random allowed action."
        )
    if fig["stopped"]:
        con.print(f"[yellow]stopped early:[/] {fig['stopped']}")
    if args.plot:
        con.print(f"belief plot written to {args.plot}")
    if args.gif:
        con.print(f"animation written to {args.gif}")
    return 0


def _cmd_wumpus(args: argparse.Namespace) -> int:
    from .gridworld import Scenario

    return _cmd_experiment(args, Scenario.default(args.size))


def _cmd_run(args: argparse.Namespace) -> int:
    from .gridworld import Scenario

    return _cmd_experiment(args, Scenario.load(args.scenario))


def _memory(args: argparse.Namespace) -> int | None:
    gib = getattr(args, "max_memory", None)
    return None if gib is None else int(gib * 2**30)


def _load_model(args: argparse.Namespace) -> tuple[Any, Any]:
    """A game and its solution from a scenario (.toml) or a game file (.json)."""
    from .io import load
    from .solve import solve

    path = args.model
    if path.endswith(".toml"):
        from .gridworld import Scenario

        game = Scenario.load(path).game(max_states=args.max_states, max_memory=_memory(args))
    else:
        game = load(path, max_states=args.max_states, max_memory=_memory(args))
    return game, solve(game)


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


def _cmd_verify(args: argparse.Namespace) -> int:
    from .verify import verify

    game, sol = _load_model(args)
    modes = ["paper", "rank", "greedy"] if args.mode == "all" else [args.mode]
    results = [verify(game, sol, mode=m, max_configurations=args.max_configurations) for m in modes]
    if args.json:
        docs = [r.to_dict() for r in results]
        print(json.dumps(docs[0] if len(docs) == 1 else {"modes": docs}))
        return 0
    from rich.console import Console
    from rich.table import Table

    con = Console()
    t = Table(title=f"closed-loop verification of {args.model}")
    for col in ("mode", "configurations", "beliefs", "complete", "dead-end free", "almost sure"):
        t.add_column(col)
    for r in results:
        t.add_row(
            r.mode,
            f"{r.configurations:,}",
            f"{r.beliefs:,}",
            _fmt(r.complete),
            _fmt(r.dead_end_free),
            _fmt(r.almost_sure),
        )
    con.print(t)
    for r in results:
        if r.losing_initial:
            names = ", ".join(game.state_name(q) for q in r.losing_initial[:10])
            con.print(
                f"[yellow]{r.mode}: initial states whose initial belief leaves Win1:[/] {names}"
            )
        if r.counterexample is not None:
            con.print(
                f"[red]{r.mode}: shortest path to a dead end "
                f"({r.dead_ends} dead-end configurations):[/]"
            )
            for line in _path_lines(game, r.counterexample):
                con.print("  " + line)
        if r.almost_sure is False and r.losing_loop is not None:
            con.print(f"[red]{r.mode}: the environment can avoid F forever; path into the loop:[/]")
            for line in _path_lines(game, r.losing_loop):
                con.print("  " + line)
            states = ", ".join(game.state_name(q) for q, _ in r.loop_configurations[:10])
            con.print(f"  looping true states: {states}")
        if not r.complete:
            con.print(
                f"[yellow]{r.mode}: incomplete: budget of "
                f"{args.max_configurations:,} configurations reached[/]"
            )
    return 0


def _cmd_sensors(args: argparse.Namespace) -> int:
    from .sim import simulate
    from .verify import design_sensors

    game, sol = _load_model(args)
    d = design_sensors(game, sol, mode=args.mode, max_configurations=args.max_configurations)
    fig: dict[str, Any] = {
        "candidates": d.candidates,
        "chosen": d.sensors,
        "num_chosen": len(d.sensors),
        "cost": d.cost,
        "full_set_ok": d.full_set_ok,
        "verifications": d.verifications,
    }
    if d.full_set_ok:
        sub = game.with_sensors(d.sensors)
        per = {}
        for label, g in (("full", game), ("chosen", sub)):
            counts = [
                simulate(g, sol, steps=args.steps, seed=s, mode=args.mode).summary()
                for s in range(args.seeds)
            ]
            per[label] = {
                "sensing_per_1000": 1000
                * sum(c["sensing_actions"] for c in counts)
                / (args.steps * args.seeds),
                "f_visits_per_1000": 1000
                * sum(c["f_visits"] for c in counts)
                / (args.steps * args.seeds),
                "dead_ends": sum(c["dead_ends"] for c in counts),
            }
        fig["simulation"] = per
    if args.json:
        print(json.dumps(fig))
        return 0
    from rich.console import Console

    con = Console()
    if not d.full_set_ok:
        con.print(
            "[red]the full candidate set is not enough:[/] the closed loop has a dead end "
            "or is not almost sure; see `sensynth verify`"
        )
        return 0
    con.print(
        f"chosen {len(d.sensors)} of {d.candidates} sensors "
        f"(cost {d.cost:g}, {d.verifications} verifications):"
    )
    con.print("  " + ", ".join(d.sensors))
    for label, v in fig["simulation"].items():
        con.print(
            f"  {label:6s}: {v['sensing_per_1000']:.1f} sensing actions and "
            f"{v['f_visits_per_1000']:.1f} "
            f"F visits per 1000 steps, {v['dead_ends']} dead ends ({args.seeds} seeds)"
        )
    return 0


def _experiment_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--steps", type=int, default=None, help="steps to simulate (default: scenario)")
    p.add_argument("--seed", type=int, default=None, help="random seed (default: scenario)")
    p.add_argument(
        "--mode", choices=["paper", "rank", "greedy"], default=None, help="progress mode"
    )
    p.add_argument("--env", choices=["uniform", "adversarial"], default=None, help="Wumpus policy")
    p.add_argument("--plot", metavar="FILE.png", help="belief size over the first 100 steps")
    p.add_argument("--gif", metavar="FILE.gif", help="animation of the run")
    p.add_argument("--gif-steps", type=int, default=100, help="steps in the animation")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    _budget_options(p)


def _budget_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--max-states", type=int, default=None, help="product state budget")
    p.add_argument(
        "--max-memory",
        type=float,
        default=None,
        metavar="GIB",
        help="memory budget in GiB (default: 80%% of physical memory)",
    )


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``sensynth`` command."""
    p = argparse.ArgumentParser(
        prog="sensynth",
        description="Reactive synthesis with active sensing under partial observation.",
    )
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("solve", help="solve a game or arena file (JSON) with complete information")
    s.add_argument("file")
    s.add_argument("--json", action="store_true", help="print one JSON object")
    s.add_argument("--pgsolver", metavar="OUT", help="also export the game in PGSolver format")
    _budget_options(s)
    s.set_defaults(func=_cmd_solve)
    w = sub.add_parser("wumpus", help="the paper's Wumpus experiment (default scenario)")
    w.add_argument("--size", type=int, default=7, help="grid size N (N×N)")
    _experiment_options(w)
    w.set_defaults(func=_cmd_wumpus)
    r = sub.add_parser("run", help="run a gridworld scenario file (TOML)")
    r.add_argument("scenario")
    _experiment_options(r)
    r.set_defaults(func=_cmd_run)
    v = sub.add_parser("verify", help="verify the composite controller exactly (closed loop)")
    v.add_argument("model", help="a scenario (.toml) or a game file (.json)")
    v.add_argument("--mode", choices=["paper", "rank", "greedy", "fixed", "all"], default="paper")
    v.add_argument("--max-configurations", type=int, default=5_000_000)
    _budget_options(v)
    v.add_argument("--json", action="store_true", help="print one JSON object")
    v.set_defaults(func=_cmd_verify)
    d = sub.add_parser("sensors", help="find a small sensor set that keeps the controller correct")
    d.add_argument("model", help="a scenario (.toml) or a game file (.json)")
    d.add_argument("--mode", choices=["paper", "rank", "greedy"], default="paper")
    d.add_argument("--max-configurations", type=int, default=5_000_000)
    _budget_options(d)
    d.add_argument("--steps", type=int, default=1000, help="steps per simulation of the comparison")
    d.add_argument("--seeds", type=int, default=5, help="simulations per sensor set")
    d.add_argument("--json", action="store_true", help="print one JSON object")
    d.set_defaults(func=_cmd_sensors)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``sensynth`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except SensynthError as e:
        print(f"sensynth: error: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"sensynth: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
