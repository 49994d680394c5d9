r"""The closed loop of a controller and its game in Storm's explicit DRN format.

:func:`export_closed_loop_drn` builds every configuration the controller can reach in
closed loop with the game (the configurations :func:`sensynth.verify` explores, with the same
branching rules) and writes them as a Markov chain (DTMC), or as a Markov decision process
(MDP) when adversarial states remain: the controller's randomisation and nature's moves
are probabilistic, the adversary's choices are the MDP's nondeterminism. Storm then checks
the task on it independently of sensynth:

- a DTMC: ``P=? [GF "F"]``; an MDP: ``Pmin=? [GF "F"]``; the value at the initial state is 1
  exactly where :func:`sensynth.verify` reports ``almost_sure=True``.

Configurations:

- ``mode="paper"``, ``"rank"``, ``"greedy"``: (game state, belief) under the composite
  controller (its machine, :func:`sensynth.export_controller`): a sensing action goes to the
  answer the true state gives, a physical action is drawn from f_P's support with its
  probability (at a dead end the fallback's), a stuck belief is a losing stop;
- ``mode="exact"``: (game state, knowledge set, obligation set) under an exact controller
  (:func:`sensynth.solve_exact`), uniform over its choices; no choice is a losing stop;
- an environment configuration has one MDP choice per move, a random one moves by the
  game's probabilities; a doomed state is a losing stop, an environment state without
  moves a winning stop.

Labels: the model's own labels (the game's predicates: a Storm model's labels, an arena's
propositions), on every configuration as its true state's, so that Storm can check the
property as the user wrote it (``P=? ["notbad" U "goal"]``, ``Pmin`` on an MDP; a name the
export uses itself, or that is no identifier, is left out); ``init``; ``F`` on
configurations whose true state is accepting and on winning
stops; ``won`` on winning stops, ``lost`` on losing stops (each absorbing); ``dead_end`` on
the composite controller's dead ends (Assumption 1 fails there). With several initial
configurations (or an initial belief that leaves Win₁) the file starts in an extra state
that moves uniformly to each initial configuration (a shared ``lost`` state for those that
cannot start); every initial state of the game has positive probability, so the value is 1
iff it is from each. A loop without any accepting configuration gets an unreachable state
labelled ``F`` (Storm knows a label only from the states that carry it).
"""

from __future__ import annotations

import re
from collections import deque
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from . import _core
from .arguments import expect, natural
from .controller import ControllerMachine, export_controller
from .errors import BudgetError, FormatError, InvalidArgumentError, ModelError
from .game import Game, Player
from .output import write_text
from .planner import DEFAULT_SENSING_BUDGET
from .solve import Solution, solve

#: Progress modes of the composite controller, and ``"exact"``.
MODES = ("paper", "rank", "greedy", "exact")
#: Default budget on configurations.
DEFAULT_MAX_CONFIGURATIONS = 1_000_000
#: Memory one configuration takes while the loop is explored and written (its key, its
#: choices, its lines of text), measured on the exact controller of the obstacle family
#: (709k configurations in 1.9 GB); the composite controller's take less.
BYTES_PER_CONFIGURATION = 2_800
#: DRN text per configuration, measured likewise (148 MB for 709k configurations).
DRN_BYTES_PER_CONFIGURATION = 210


def cost(max_configurations: int, max_memory: int | None = None) -> tuple[int, int, int]:
    """What an export may cost before it starts: (configurations, DRN bytes, memory bytes).

    The configurations are ``max_configurations``, or fewer when ``max_memory`` bytes (default:
    80% of physical memory) hold fewer at :data:`BYTES_PER_CONFIGURATION` each.
    """
    from .storm import physical_memory_budget

    budget = physical_memory_budget() if max_memory is None else int(max_memory)
    most = int(max_configurations)
    if budget is not None:
        most = max(1, min(most, budget // BYTES_PER_CONFIGURATION))
    return most, most * DRN_BYTES_PER_CONFIGURATION, most * BYTES_PER_CONFIGURATION


@dataclass(frozen=True)
class ClosedLoopExport:
    """What :func:`export_closed_loop_drn` wrote.

    Attributes:
        text: The DRN document.
        model_type: ``"DTMC"`` or ``"MDP"``.
        num_states: States of the DRN model.
        num_choices: Choices (rows) of the DRN model.
        configurations: Closed-loop configurations (without the extra start and lost states).
        mode: The controller exported.
        property: The property for Storm, ``P=? [GF "F"]`` or ``Pmin=? [GF "F"]``.
        labels: Label -> DRN states carrying it.
        path: Where it was written, if anywhere.
        renamed: The model's labels written under another name, because the export uses
            theirs (``{"lost": "model_lost"}``).
    """

    text: str
    model_type: str
    num_states: int
    num_choices: int
    configurations: int
    mode: str
    property: str
    labels: dict[str, list[int]] = field(repr=False)
    path: Path | None = None
    renamed: dict[str, str] = field(default_factory=dict)


class _Loop:
    """The explored closed loop: per configuration its label set and its choices."""

    def __init__(self, max_configurations: int, max_memory: int | None = None) -> None:
        self.index: dict[tuple[Any, ...], int] = {}
        # One copy of each knowledge or obligation set, shared by its configurations.
        self.sets: dict[tuple[int, ...], tuple[int, ...]] = {}
        self.asked = max_configurations
        max_configurations, _, _ = cost(max_configurations, max_memory)
        self.memory = max_memory
        self.keys: list[tuple[Any, ...]] = []
        self.queue: deque[int] = deque()
        self.max = max_configurations
        # choices[c]: list of distributions {successor id: probability}.
        self.choices: list[list[dict[int, Any]]] = []
        self.labels: list[set[str]] = []

    def intern(self, key: tuple[Any, ...]) -> int:
        i = self.index.get(key)
        if i is None:
            if len(self.keys) >= self.max:
                by = "max_configurations"
                if self.max < self.asked:
                    by = f"the memory budget, at about {BYTES_PER_CONFIGURATION:,} bytes each"
                raise BudgetError(
                    f"export_closed_loop_drn(): the closed loop has more than {self.max:,} "
                    f"configurations ({by}); nothing written"
                )
            i = len(self.keys)
            self.index[key] = i
            self.keys.append(key)
            self.choices.append([])
            self.labels.append(set())
            self.queue.append(i)
        return i


def _environment(
    game: Game, loop: _Loop, c: int, q: int, succ_key: Any, offsets: np.ndarray, dst: np.ndarray
) -> None:
    """Branches of an environment or random configuration (``succ_key(edge, q2)``)."""
    if game.doomed[q]:
        loop.labels[c].add("lost")
        return
    lo, hi = int(offsets[q]), int(offsets[q + 1])
    if hi == lo:
        loop.labels[c].update(("won", "F"))
        return
    if game.owner[q] == Player.RANDOM:
        dist: dict[int, Any] = {}
        for e in range(lo, hi):
            t = loop.intern(succ_key(e, int(dst[e])))
            dist[t] = dist.get(t, 0.0) + float(game.prob[e])
        loop.choices[c].append(dist)
    else:
        for e in range(lo, hi):
            t = loop.intern(succ_key(e, int(dst[e])))
            loop.choices[c].append({t: 1})


def _composite(game: Game, machine: ControllerMachine, loop: _Loop) -> list[int | None]:
    """Explore (q, node) under the composite controller; the initial ids (None: lost)."""
    nodes = machine.nodes
    offsets = game.offsets
    _, _, dst = game.edges()
    edges: list[dict[Any, int]] = []
    for n in nodes:
        table: dict[Any, int] = {}
        for e in n.edges:
            if e.answer is not None:
                table[("answer", bool(e.answer))] = e.target
            elif e.action is not None:
                table[("act", e.action, int(e.obs))] = e.target  # type: ignore[arg-type]
            else:
                table[("obs", int(e.obs))] = e.target  # type: ignore[arg-type]
        edges.append(table)
    truth = {name: game.sensor_truth(name) for name in game.sensor_names}
    obs = game.obs
    initial_node = machine.initial
    skipped = machine.skipped_initial
    initial: list[int | None] = []
    for q0 in np.unique(game.initial):
        o = int(obs[q0])
        if o in skipped or o not in initial_node:
            initial.append(None)
        else:
            initial.append(loop.intern((int(q0), initial_node[o])))
    while loop.queue:
        c = loop.queue.popleft()
        q, node_id = (int(x) for x in loop.keys[c])
        node = nodes[node_id]
        if game.accepting[q]:
            loop.labels[c].add("F")
        if node.dead_end:
            loop.labels[c].add("dead_end")
        if node.turn != "system":
            table = edges[node_id]

            def key(e: int, q2: int, table: dict[Any, int] = table) -> tuple[Any, ...]:
                return (q2, table[("obs", int(obs[q2]))])

            _environment(game, loop, c, q, key, offsets, dst)
            continue
        out = node.output or {}
        if "sense" in out:
            v = bool(truth[out["sense"]][q])
            t = loop.intern((q, edges[node_id][("answer", v)]))
            loop.choices[c].append({t: 1})
        elif "act" in out:
            dist: dict[int, Any] = {}
            for a, p in out["act"].items():
                q2 = game.successor(q, a)
                if q2 is None:  # pragma: no cover - allow(B) holds a's enabled at B
                    raise InvalidArgumentError(f"the controller plays {a!r}, disabled at {q}")
                t = loop.intern((q2, edges[node_id][("act", a, int(obs[q2]))]))
                dist[t] = dist.get(t, 0.0) + float(p)
            loop.choices[c].append(dist)
        else:  # stuck
            loop.labels[c].add("lost")
    return initial


def _exact(game: Game, ctrl: Any, loop: _Loop) -> list[int | None]:
    """Explore (q, K, O) under an exact controller; the initial ids (None: lost)."""
    offsets = game.offsets
    _, _, dst = game.edges()
    obs = game.obs
    sure = ctrl.kind == "sure"
    truth = {i: game.sensor_truth(name) for i, name in enumerate(game.sensor_names)}

    def share(ids: Any) -> tuple[int, ...]:
        t = tuple(int(x) for x in ids)
        return loop.sets.setdefault(t, t)

    initial: list[int | None] = []
    init = np.unique(game.initial)
    for q0 in init:
        k0 = sorted(int(q) for q in init if obs[q] == obs[q0])
        o0 = [q for q in k0 if not game.accepting[q]] if sure else []
        if not ctrl.is_winning(k0, o0 if sure else None):
            initial.append(None)
        else:
            initial.append(loop.intern((int(q0), tuple(k0), tuple(o0))))
    while loop.queue:
        c = loop.queue.popleft()
        q, k, o = loop.keys[c]
        if game.accepting[q]:
            loop.labels[c].add("F")
        if game.owner[q] != Player.SYSTEM:

            def key(e: int, q2: int, k: Any = k, o: Any = o) -> tuple[Any, ...]:
                k2, o2 = ctrl.step(list(k), list(o), None, int(obs[q2]))
                return (q2, share(k2), share(o2) if sure else ())

            _environment(game, loop, c, q, key, offsets, dst)
            continue
        if game.doomed[q]:
            loop.labels[c].add("lost")
            continue
        moves = ctrl.choices(list(k), list(o) if sure else None)
        if not moves:
            loop.labels[c].update(("lost", "dead_end"))
            continue
        p = Fraction(1, len(moves))
        dist: dict[int, Any] = {}
        for mv in moves:
            if mv.kind == "sense":
                v = bool(truth[mv.id][q])
                k2, o2 = ctrl.step(list(k), list(o), mv, int(v))
                q2 = q
            else:
                q2 = game.successor(q, mv.name)
                if q2 is None:  # pragma: no cover - the controller's actions are enabled on K
                    raise InvalidArgumentError(f"the controller plays {mv.name!r}, disabled at {q}")
                k2, o2 = ctrl.step(list(k), list(o), mv, int(obs[q2]))
            t = loop.intern((q2, share(k2), share(o2) if sure else ()))
            dist[t] = dist.get(t, 0) + p
        loop.choices[c].append(dist)
    return initial


def _number(p: Any) -> str:
    if isinstance(p, Fraction):
        return str(p.numerator) if p.denominator == 1 else f"{p.numerator}/{p.denominator}"
    if isinstance(p, int):
        return str(p)
    return repr(float(p))


def export_closed_loop_drn(
    game: Game,
    controller: Any = None,
    path: str | Path | None = None,
    *,
    mode: str = "paper",
    sensing_budget: int | None = None,
    max_configurations: int = DEFAULT_MAX_CONFIGURATIONS,
    max_memory: int | None = None,
    max_nodes: int | None = None,
) -> ClosedLoopExport:
    """Write the closed loop of a controller with ``game`` in Storm's DRN format.

    Args:
        game: The game.
        controller: For ``mode`` ``"paper"``, ``"rank"`` or ``"greedy"``: the game's
            :class:`~sensynth.Solution` (computed if None) or a
            :class:`~sensynth.ControllerMachine` of that mode; for ``"exact"``: an
            :class:`~sensynth.ExactResult` or :class:`~sensynth.exact.ExactController`
            (None: ``solve_exact(game, objective="almost-sure")``'s).
        path: Where to write the file (atomically); None: only return the text.
        mode: The controller: a progress mode of the composite controller, or ``"exact"``.
        sensing_budget: Node budget of one sensing search (composite controller; default
            :data:`~sensynth.planner.DEFAULT_SENSING_BUDGET`; refused with ``"exact"``).
        max_configurations: Budget on the closed loop's configurations.
        max_memory: Budget in bytes on the export (default: 80% of physical memory): it
            lowers the configurations' budget to what it holds (:func:`cost`).
        max_nodes: Budget on the composite controller's machine (built here from a
            solution; default that of :func:`sensynth.export_controller`).

    Returns:
        What was written (the text, the model type, the property to check with Storm).

    Raises:
        InvalidArgumentError: An unknown mode, a controller of another kind or game, an exact
            result that holds no controller.
        BudgetError: More than ``max_configurations`` configurations (or machine nodes).
    """
    expect(game, Game, "export_closed_loop_drn()", "game")
    if mode not in MODES:
        raise InvalidArgumentError(
            f"export_closed_loop_drn(): mode {mode!r} is not one of {', '.join(MODES)}"
        )
    budget = natural(max_configurations, "export_closed_loop_drn()", "max_configurations")
    if max_memory is not None:
        natural(max_memory, "export_closed_loop_drn()", "max_memory")
    loop = _Loop(budget, max_memory)
    if mode == "exact":
        from .exact import ExactController, ExactResult, controller_of, solve_exact

        if max_nodes is not None:
            raise InvalidArgumentError(
                "export_closed_loop_drn(): max_nodes bounds the composite controller's "
                "machine; the exact controller has none (bound max_configurations)"
            )
        if sensing_budget is not None:
            raise InvalidArgumentError(
                "export_closed_loop_drn(): sensing_budget bounds the composite controller's "
                "sensing search; the exact controller has none"
            )

        given = controller
        if given is None:
            given = solve_exact(game, objective="almost-sure")
        if not isinstance(given, (ExactController, ExactResult)):
            raise InvalidArgumentError(
                "export_closed_loop_drn(): mode 'exact' takes an ExactResult or an "
                f"ExactController, got {type(given).__name__}"
            )
        ctrl = controller_of(game, given, "export_closed_loop_drn()")
        initial = _exact(game, ctrl, loop)
        name = f"exact-{ctrl.kind}"
    else:
        if isinstance(controller, ControllerMachine):
            machine = controller
            if machine.mode != mode:
                raise InvalidArgumentError(
                    f"export_closed_loop_drn(): the machine is of mode {machine.mode!r}, "
                    f"not {mode!r}"
                )
            if not machine.game.core.same_play(game.core):
                raise InvalidArgumentError(
                    "export_closed_loop_drn(): the machine belongs to another game"
                )
        else:
            sol = solve(game) if controller is None else controller
            expect(sol, Solution, "export_closed_loop_drn()", "controller")
            extra = {} if max_nodes is None else {"max_nodes": max_nodes}
            budget_s = DEFAULT_SENSING_BUDGET if sensing_budget is None else sensing_budget
            machine = export_controller(game, sol, mode=mode, sensing_budget=budget_s, **extra)
        initial = _composite(game, machine, loop)
        name = mode
    return _write(game, loop, initial, name, path)


_LABEL = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def _own_labels(game: Game, reserved: set[str]) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """The game's named predicates (a model's labels) that DRN can carry, and the renamed.

    Keyed by DRN name. A name the export uses itself (``F``, ``won``, ``lost``,
    ``dead_end``) is written as ``model_<name>``; Storm's ``init`` and a name that is no
    identifier are left out.
    """
    out: dict[str, np.ndarray] = {}
    renamed: dict[str, str] = {}
    for name in game.predicate_names:
        # Storm's own init label is the export's: the initial configurations.
        if name == "init" or not _LABEL.fullmatch(name):
            continue
        drn = name
        if name in reserved:
            drn = f"model_{name}"
            while drn in reserved or drn in game.predicate_names:
                drn = f"model_{drn}"
            renamed[name] = drn
        out[drn] = np.asarray(game.predicate(name), dtype=bool)
    return out, renamed


def _write(
    game: Game, loop: _Loop, initial: list[int | None], mode: str, path: str | Path | None
) -> ClosedLoopExport:
    n = len(loop.keys)
    # DRN ids: the configurations, then (when needed) a start state and a lost state.
    need_start = len(initial) != 1 or initial[0] is None
    need_lost = any(i is None for i in initial)
    # Storm knows a label only from the states carrying it: a loop without F gets an
    # unreachable F state, so that the property names a label of the file.
    need_f = not any("F" in labs for labs in loop.labels)
    # The model's own labels (a Storm model's "goal", an arena's propositions), as the true
    # state's, so that Storm can check the property as the user wrote it.
    own, renamed = _own_labels(game, {"init", "F", "won", "lost", "dead_end"})
    # Likewise for the model's labels that no configuration carries.
    carried = {name for name, mask in own.items() if any(mask[int(k[0])] for k in loop.keys)}
    undeclared = sorted(set(own) - carried)
    need_f = need_f or bool(undeclared)
    start = n if need_start else None
    lost = n + (1 if need_start else 0) if need_lost else None
    spare = n + int(need_start) + int(need_lost) if need_f else None
    total = n + int(need_start) + int(need_lost) + int(need_f)
    adversarial = any(len(ch) > 1 for ch in loop.choices)
    model_type = "MDP" if adversarial else "DTMC"
    labels: dict[str, list[int]] = {"init": [], "F": [], "won": [], "lost": [], "dead_end": []}
    labels |= {name: [] for name in own}
    rows: list[str] = []
    num_choices = 0

    def state(i: int, labs: set[str], choices: list[dict[int, Any]], comment: str) -> None:
        nonlocal num_choices
        for lab in sorted(labs):
            labels[lab].append(i)
        head = f"state {i}" + "".join(f" {lab}" for lab in _ordered(labs))
        rows.append(head)
        rows.append(f"//{comment}")
        if not choices:
            choices = [{i: 1}]  # a stop is absorbing
        for j, dist in enumerate(choices):
            rows.append(f"\taction {j}")
            num_choices += 1
            for t in sorted(dist):
                rows.append(f"\t\t{t} : {_number(dist[t])}")

    init_ids = [i for i in initial if i is not None]
    for c in range(n):
        labs = set(loop.labels[c])
        if not need_start and c == init_ids[0]:
            labs.add("init")
        q = loop.keys[c][0]
        labs.update(name for name, mask in own.items() if mask[int(q)])
        state(c, labs, loop.choices[c], f"[{game.state_name(int(q))}] {_memory(loop.keys[c])}")
    if start is not None:
        k = len(initial)
        dist: dict[int, Any] = {}
        for i in initial:
            t = lost if i is None else i
            assert t is not None
            dist[t] = dist.get(t, 0) + Fraction(1, k)
        state(start, {"init"}, [dist], "start: every initial state of the game")
    if lost is not None:
        state(lost, {"lost"}, [], "an initial belief that leaves the winning region")
    if spare is not None:
        spare_labels = set(undeclared) | (
            {"F"} if not any("F" in x for x in loop.labels) else set()
        )
        state(spare, spare_labels, [], "unreachable: declares labels no configuration carries")
    head = [
        f"// Closed loop of sensynth's {mode} controller with a game of {game.num_states} "
        f"states (sensynth {_core.__version__})",
        f"// {n} configurations; labels: F (accepting state, or won), won, lost, dead_end"
        + (f"; the model's: {', '.join(own)}" if own else "")
        + (
            " (renamed: " + ", ".join(f"{a} as {b}" for a, b in renamed.items()) + ")"
            if renamed
            else ""
        ),
        f'// Check with Storm: {"Pmin" if adversarial else "P"}=? [GF "F"] is 1 at the '
        "initial state iff the task holds almost surely",
        f"@type: {model_type}",
        "@parameters",
        "",
        "@reward_models",
        "",
        "@nr_states",
        str(total),
        "@nr_choices",
        str(num_choices),
        "@model",
    ]
    text = "\n".join(head + rows) + "\n"
    out = Path(path) if path is not None else None
    if out is not None:
        write_text(out, text)
    prop = f'{"Pmin" if adversarial else "P"}=? [GF "F"]'
    return ClosedLoopExport(
        text=text,
        model_type=model_type,
        num_states=total,
        num_choices=num_choices,
        configurations=n,
        mode=mode,
        property=prop,
        labels={k: v for k, v in labels.items()},
        path=out,
        renamed=renamed,
    )


def _ordered(labs: set[str]) -> list[str]:
    order = ["init", "F", "won", "lost", "dead_end"]
    return [lab for lab in order if lab in labs] + sorted(labs - set(order))


def _memory(key: Any) -> str:
    if len(key) == 2:
        return f"node {key[1]}"
    _, k, o = key
    return f"K={list(k)}" + (f" O={list(o)}" if o else "")


def storm_check(path: str | Path) -> bool:
    """Storm's verdict on an exported closed loop (needs stormpy).

    Is the probability of ``GF "F"`` 1 at the initial state (``Pmin`` on an MDP)?

    Raises:
        MissingDependencyError: stormpy is not installed.
        FormatError: A missing file, a file that is not DRN or not a closed loop (no label
            ``F``), or one Storm cannot read (its message, with the file).
    """
    from .storm import _file_error, _storm_message, drn_header, quiet_storm, stormpy_module

    sp = stormpy_module()
    p = Path(path)
    if not p.is_file():
        raise FormatError(
            f"storm_check(): {p}: " + ("not found" if not p.exists() else "not a file")
        )
    drn_header(p)  # a DRN file, or a FormatError naming it
    with quiet_storm(sp):
        try:
            model = sp.build_model_from_drn(str(p))
        except RuntimeError as e:
            raise _file_error(p, e) from None
        if "F" not in model.labeling.get_labels():
            raise FormatError(f"storm_check(): {p}: no label F (not a closed loop of sensynth)")
        nondet = model.is_nondeterministic_model
        prop = sp.parse_properties(f'{"Pmin" if nondet else "P"}=? [GF "F"]')[0]
        try:
            result = sp.model_checking(model, prop, only_initial_states=True)
        except RuntimeError as e:  # pragma: no cover - Storm checks what it built
            raise ModelError(f"storm_check(): {p}: {_storm_message(e)}") from None
        values = [float(result.get_value(int(s))) for s in model.initial_states]
    return all(abs(v - 1.0) < 1e-9 for v in values)


__all__ = [
    "ClosedLoopExport",
    "DEFAULT_MAX_CONFIGURATIONS",
    "MODES",
    "export_closed_loop_drn",
    "storm_check",
]
