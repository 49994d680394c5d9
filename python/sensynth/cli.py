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
    game = load(args.file, max_states=args.max_states)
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
    s.add_argument("--max-states", type=int, default=None, help="product state budget")
    s.set_defaults(func=_cmd_solve)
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
