r"""The composite controller exported as a finite-state machine over beliefs.

:func:`export_controller` explores the beliefs the composite strategy can reach in closed loop
(the core's ``controller::export``; the nodes are exactly the beliefs :func:`sensynth.verify`
counts). Each node is a belief B with whose turn it is; a system-turn node outputs what
:meth:`sensynth.Planner.decide` chooses from there:

- ``{"sense": φ}``: edges ``{"answer": v}`` to B ∩ ⟦φ⟧ (v true) or B \ ⟦φ⟧ (v false);
- ``{"act": {a: 1/k, ...}}`` (f_P's support, or allow(B) at a dead end): edges
  ``{"action": a, "obs": o}`` to Obs⁻¹(o) ∩ post(B, a);
- ``{"stuck": true}``: a dead end with allow(B) empty, no edge;

and an environment-turn node has edges ``{"obs": o}`` to Obs⁻¹(o) ∩ post(B). The machine can
be written as JSON (:meth:`ControllerMachine.to_json`, schema in docs/controller.md), as a
standalone Python module that needs neither sensynth nor numpy
(:meth:`ControllerMachine.to_python`) and, when small, as Graphviz DOT
(:meth:`ControllerMachine.to_dot`).

A machine carries its **semantics** (:attr:`ControllerMachine.semantics`, the JSON's
``"semantics"``, the module's ``SEMANTICS``): ``"sure"`` when the game has no random states
(the controller wins against every environment), ``"almost-sure"`` when it has (Win₁ is the
almost-sure region: the controller wins with probability 1 provided nature moves by the
model's probabilities, its beliefs then keep every successor of positive probability). A
random-turn node (``"turn": "random"``) is read like an environment-turn node.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any

from . import _core
from .arguments import expect, natural
from .errors import BudgetError
from .game import Game
from .output import write_text
from .planner import DEFAULT_SENSING_BUDGET
from .solve import ALMOST_SURE, Solution, solve

DEFAULT_MAX_NODES: int = _core.DEFAULT_MAX_NODES
#: Largest machine :meth:`ControllerMachine.to_dot` draws.
DOT_MAX_NODES = 500
#: The JSON document's ``format`` and ``version``.
FORMAT = "sensynth-controller"
VERSION = 1


@dataclass(frozen=True)
class ControllerEdge:
    """One edge: its input (``answer``; ``action`` and ``obs``; or ``obs`` alone) and target."""

    target: int
    answer: bool | None = None
    action: str | None = None
    obs: int | None = None


@dataclass(frozen=True)
class ControllerNode:
    """One node: a belief (game-state ids), its turn, its output and its edges.

    ``output`` is ``{"sense": name}``, ``{"act": {name: probability}}`` or ``{"stuck": True}``
    at a system turn and None at an environment turn; ``dead_end`` marks the beliefs where
    f_P and f_S are both undefined (the output is then the fallback, or stuck).
    """

    id: int
    belief: tuple[int, ...]
    turn: str
    output: Mapping[str, Any] | None
    dead_end: bool
    edges: tuple[ControllerEdge, ...]


def _edge(doc: Mapping[str, Any]) -> ControllerEdge:
    # The keys present say which input it is (the schema's three edge shapes).
    return ControllerEdge(
        target=int(doc["to"]),
        answer=doc.get("answer"),
        action=doc.get("action"),
        obs=doc.get("obs"),
    )


class ControllerMachine:
    """The composite controller of one game and mode as a machine over beliefs.

    Built by :func:`export_controller`; holds its game.
    """

    def __init__(self, game: Game, core: _core.ControllerMachine) -> None:
        self.game = game
        self.core = core
        self._doc: dict[str, Any] | None = None
        self._nodes: tuple[ControllerNode, ...] | None = None

    @property
    def mode(self) -> str:
        """The progress mode."""
        return self.core.mode

    @property
    def semantics(self) -> str:
        """``"sure"``, or ``"almost-sure"`` on a game with random states (see the module)."""
        return ALMOST_SURE if self.game.has_random else "sure"

    @property
    def num_nodes(self) -> int:
        """Number of nodes (beliefs)."""
        return int(self.core.num_nodes)

    @property
    def num_edges(self) -> int:
        """Number of edges."""
        return int(self.core.num_edges)

    def document(self) -> dict[str, Any]:
        """The JSON document as Python values (a fresh copy)."""
        return json.loads(self._json())

    def _json(self) -> str:
        # The core writes the machine; the semantics goes in after "mode" (the document's
        # keys come in a fixed order, "fingerprint" after "mode").
        text = self.core.to_json()
        cut = text.index(',"fingerprint":')
        return f'{text[:cut]},"semantics":{json.dumps(self.semantics)}{text[cut:]}'

    def _document(self) -> dict[str, Any]:
        if self._doc is None:
            self._doc = json.loads(self._json())
        return self._doc

    @property
    def nodes(self) -> tuple[ControllerNode, ...]:
        """The nodes, by id."""
        if self._nodes is None:
            self._nodes = tuple(
                ControllerNode(
                    id=int(n["id"]),
                    belief=tuple(n["belief"]),
                    turn=n["turn"],
                    output=n["output"],
                    dead_end=bool(n["dead_end"]),
                    edges=tuple(_edge(e) for e in n["edges"]),
                )
                for n in self._document()["nodes"]
            )
        return self._nodes

    @property
    def initial(self) -> dict[int, int]:
        """Initial observation → node."""
        return {int(i["obs"]): int(i["node"]) for i in self._document()["initial"]}

    @property
    def skipped_initial(self) -> dict[int, list[int]]:
        """Initial observations whose belief holds states outside Win₁ → those states."""
        return {int(s["obs"]): list(s["losing"]) for s in self._document()["skipped_initial"]}

    def to_json(self, path: str | Path | None = None) -> str:
        """The ``sensynth-controller`` JSON document (written to ``path`` if given)."""
        text = self._json()
        if path is not None:
            write_text(path, text)
        return text

    def to_python(self, path: str | Path | None = None) -> str:
        """A standalone Python module holding the machine (written to ``path`` if given).

        The module imports only :mod:`random` and :mod:`operator`; see docs/controller.md for
        its ``Controller``.
        """
        text = _python_module(self._document())
        if path is not None:
            write_text(path, text)
        return text

    def to_dot(self, path: str | Path | None = None, *, max_nodes: int = DOT_MAX_NODES) -> str:
        """The machine as Graphviz DOT (written to ``path`` if given).

        Raises:
            BudgetError: The machine has more than ``max_nodes`` nodes (too many to draw).
        """
        limit = natural(max_nodes, "to_dot()", "max_nodes")
        if self.num_nodes > limit:
            raise BudgetError(
                f"to_dot(): the controller has {self.num_nodes:,} nodes, more than the "
                f"{limit:,} a drawing can show; use to_json() or to_python()"
            )
        text = _dot(self._document())
        if path is not None:
            write_text(path, text)
        return text

    def __repr__(self) -> str:
        return (
            f"ControllerMachine(mode={self.mode!r}, nodes={self.num_nodes}, edges={self.num_edges})"
        )


def export_controller(
    game: Game,
    solution: Solution | None = None,
    *,
    mode: str = "paper",
    sensing_budget: int = DEFAULT_SENSING_BUDGET,
    max_nodes: int = DEFAULT_MAX_NODES,
) -> ControllerMachine:
    """The composite controller with progress mode ``mode`` as a machine over beliefs.

    Args:
        game: The game.
        solution: Its complete-information solution (computed if omitted).
        mode: Progress mode: ``"paper"`` (default), ``"rank"`` or ``"greedy"``.
        sensing_budget: Node budget of one sensing search.
        max_nodes: Budget on the machine's nodes.

    Raises:
        BudgetError: The machine has more than ``max_nodes`` nodes.
    """
    expect(game, Game, "export_controller()", "game")
    sol = expect(
        solution if solution is not None else solve(game),
        Solution,
        "export_controller()",
        "solution",
    )
    core = _core.export_controller(game.core, sol.core, mode, sensing_budget, max_nodes)
    return ControllerMachine(game, core)


# --------------------------------------------------------------------------------------------
# The standalone module.

_MODULE_DOC = '''"""Controller exported by sensynth {version}: mode {mode}, {nodes:,} nodes.

The composite controller (progress strategy plus active sensing) of a game of {states:,}
states (fingerprint {fingerprint}) as a finite-state machine over the {nodes:,} beliefs it
can reach, with {edges:,} edges. {semantics_doc}
Standalone: the Python standard library only. Observations are the game's observation ids.

    c = Controller(seed=0)
    c.reset(obs)               # the first observation
    c.decide()                 # ("sense", sensor) or ("act", action), sampled
    c.choices()                # ("sense", sensor) or ("act", {{action: probability}})
    c.sensed(sensor, answer)   # the answer (a bool) of the sensing action asked for
    c.acted(action, obs)       # the action taken and the observation that followed
    c.env_moved(obs)           # at an environment turn: the observation after its move

An input the machine does not have raises ValueError naming it; decide() and choices() at a
belief where the controller has no move (a dead end with no allowed action) raise
RuntimeError.
"""
'''

_MODULE_CODE = '''

def _obs(obs, context):
    if isinstance(obs, bool):
        raise ValueError(f"{context}: an observation is an integer id, got {obs!r}")
    try:
        return operator.index(obs)
    except TypeError:
        raise ValueError(f"{context}: an observation is an integer id, got {obs!r}") from None


def _describe(node):
    out = OUTPUT[node]
    if out is None:
        return "an environment move (call env_moved(obs))"
    if out[0] == "sense":
        return f"sensor {out[1]!r} (call sensed({out[1]!r}, answer))"
    if out[0] == "act":
        return "one of the actions " + ", ".join(map(repr, out[1])) + " (call acted(action, obs))"
    return "nothing: the controller has no move here"


class Controller:
    """The exported controller; ``seed`` seeds the choice among equally good actions."""

    def __init__(self, seed=0):
        self._rng = random.Random(seed)
        self._node = None

    @property
    def node(self):
        """The current node (None before reset())."""
        return self._node

    def belief(self):
        """The current belief: the game-state ids the play may be in."""
        return BELIEFS[self._at("belief()")]

    def _at(self, context):
        if self._node is None:
            raise ValueError(f"{context}: call reset(obs) first")
        return self._node

    def _system(self, context):
        node = self._at(context)
        if OUTPUT[node] is None:
            raise ValueError(
                f"{context}: it is the environment's turn (node {node}); call env_moved(obs)"
            )
        return node

    def reset(self, obs):
        """Start a run at the initial belief of observation ``obs``."""
        obs = _obs(obs, "reset()")
        node = INITIAL.get(obs)
        if node is None:
            if obs in SKIPPED_INITIAL:
                raise ValueError(
                    f"reset(): the initial belief of observation {obs} holds states from which "
                    "the task cannot be won; the controller does not start there"
                )
            known = ", ".join(map(str, sorted(INITIAL)))
            raise ValueError(
                f"reset(): observation {obs} is not an initial observation (initial: {known})"
            )
        self._node = node

    def choices(self):
        """("sense", sensor) or ("act", {action: probability}) at the current node."""
        return self._choices("choices()")

    def _choices(self, context):
        node = self._system(context)
        out = OUTPUT[node]
        if out[0] == "stuck":
            raise RuntimeError(
                f"{context}: dead end at node {node}: no progress action, no sensing "
                "strategy and no allowed action"
            )
        if out[0] == "sense":
            return ("sense", out[1])
        return ("act", dict(out[1]))

    def decide(self):
        """("sense", sensor) or ("act", action), the action drawn from choices()."""
        kind, what = self._choices("decide()")
        if kind == "sense":
            return (kind, what)
        names = list(what)
        return ("act", self._rng.choices(names, weights=[what[a] for a in names])[0])

    def sensed(self, sensor, value):
        """The sensing action ``sensor`` answered ``value`` (a bool)."""
        node = self._system("sensed()")
        out = OUTPUT[node]
        if out[0] != "sense" or out[1] != sensor:
            raise ValueError(
                f"sensed(): the controller did not ask for sensor {sensor!r}; it expects "
                + _describe(node)
            )
        if not isinstance(value, bool):
            raise ValueError(f"sensed(): the answer must be a bool, got {value!r}")
        target = EDGES[node].get(value)
        if target is None:
            raise ValueError(
                f"sensed(): sensor {sensor!r} cannot answer {value} at this belief (node {node})"
            )
        self._node = target

    def acted(self, action, obs):
        """The system applied ``action`` and then observed ``obs``."""
        node = self._system("acted()")
        out = OUTPUT[node]
        if out[0] != "act" or action not in out[1]:
            raise ValueError(
                f"acted(): {action!r} is not a choice of the controller here; it expects "
                + _describe(node)
            )
        obs = _obs(obs, "acted()")
        target = EDGES[node].get((action, obs))
        if target is None:
            raise ValueError(
                f"acted(): observation {obs} is impossible after {action!r} from this belief "
                f"(node {node})"
            )
        self._node = target

    def env_moved(self, obs):
        """The environment moved and the system observed ``obs``."""
        node = self._at("env_moved()")
        if OUTPUT[node] is not None:
            raise ValueError(
                f"env_moved(): it is the system's turn (node {node}); it expects "
                + _describe(node)
            )
        obs = _obs(obs, "env_moved()")
        target = EDGES[node].get(obs)
        if target is None:
            raise ValueError(
                f"env_moved(): observation {obs} is impossible after an environment move from "
                f"this belief (node {node})"
            )
        self._node = target
'''


_SEMANTICS_DOC = {
    "sure": "Semantics sure: the task is met against every\nenvironment behaviour.",
    "almost-sure": "Semantics almost-sure: the game has random\nstates, and the task is met "
    "with probability 1 provided they move by the\nmodel's probabilities (env_moved() "
    "takes their observations too).",
}


def _py_output(out: Mapping[str, Any] | None) -> Any:
    if out is None:
        return None
    if "sense" in out:
        return ("sense", out["sense"])
    if "act" in out:
        return ("act", dict(out["act"]))
    return ("stuck", None)


def _py_key(e: Mapping[str, Any]) -> Any:
    if "answer" in e:
        return bool(e["answer"])
    if "action" in e:
        return (e["action"], int(e["obs"]))
    return int(e["obs"])


def _table(name: str, comment: str, rows: list[Any]) -> str:
    body = "".join(f"    {r!r},\n" for r in rows)
    return f"#: {comment}\n{name} = (\n{body})\n"


def _python_module(doc: dict[str, Any]) -> str:
    nodes = doc["nodes"]
    parts = [
        _MODULE_DOC.format(
            version=_core.__version__,
            mode=doc["mode"],
            nodes=len(nodes),
            edges=sum(len(n["edges"]) for n in nodes),
            states=doc["num_states"],
            fingerprint=doc["fingerprint"],
            semantics_doc=_SEMANTICS_DOC[doc["semantics"]],
        ),
        "\nimport operator\nimport random\n\n",
        f"FORMAT = {doc['format']!r}\nVERSION = {doc['version']!r}\nMODE = {doc['mode']!r}\n",
        '#: What the controller guarantees: "sure" (against every environment) or\n'
        '#: "almost-sure" (with probability 1, nature moving by the model\'s probabilities).\n',
        f"SEMANTICS = {doc['semantics']!r}\n",
        f"FINGERPRINT = {doc['fingerprint']!r}\n",
        f"SENSORS = {tuple(doc['sensors'])!r}\nACTIONS = {tuple(doc['actions'])!r}\n",
        f"OBSERVATIONS = {tuple(doc['observations'])!r}\n",
        "#: Initial observation -> node.\n",
        f"INITIAL = { ({int(i['obs']): int(i['node']) for i in doc['initial']})!r}\n",
        "#: Initial observations whose belief holds states outside Win1 (not exported).\n",
        f"SKIPPED_INITIAL = {tuple(int(s['obs']) for s in doc['skipped_initial'])!r}\n\n",
        _table(
            "OUTPUT",
            'Node -> ("sense", sensor), ("act", {action: probability}), ("stuck", None), '
            "or None at an environment turn.",
            [_py_output(n["output"]) for n in nodes],
        ),
        "\n",
        _table(
            "EDGES",
            "Node -> {input: node}; the input is the answer (a bool) after sensing, "
            "(action, obs) after acting, obs after an environment move.",
            [{_py_key(e): int(e["to"]) for e in n["edges"]} for n in nodes],
        ),
        "\n",
        _table(
            "BELIEFS", "Node -> its belief (game-state ids).", [tuple(n["belief"]) for n in nodes]
        ),
        _MODULE_CODE,
    ]
    return "".join(parts)


# --------------------------------------------------------------------------------------------
# DOT.


def _dot_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _dot_output(out: Mapping[str, Any] | None) -> str:
    if out is None:
        return "environment"
    if "sense" in out:
        return f"sense {out['sense']}"
    if "act" in out:
        return ", ".join(
            f"{a} {Fraction(p).limit_denominator(1000)}" for a, p in out["act"].items()
        )
    return "stuck"


def _dot_input(e: Mapping[str, Any]) -> str:
    if "answer" in e:
        return "true" if e["answer"] else "false"
    if "action" in e:
        return f"{e['action']} / obs {e['obs']}"
    return f"obs {e['obs']}"


def _dot(doc: dict[str, Any]) -> str:
    lines = [
        "digraph controller {",
        f"  // mode {doc['mode']}, {doc['semantics']} winning",
        "  rankdir=LR;",
        '  node [shape=box, fontname="Helvetica"];',
        '  edge [fontname="Helvetica"];',
    ]
    for i in doc["initial"]:
        obs = i["obs"]
        lines.append(f"  start{obs} [shape=point];")
        lines.append(f'  start{obs} -> n{i["node"]} [label="obs {obs}"];')
    for n in doc["nodes"]:
        # Two lines: the output, then the belief's size ("\n" is DOT's line break).
        label = _dot_string(f"{n['id']}: {_dot_output(n['output'])}")[:-1]
        label += f'\\n|B| = {len(n["belief"])}"'
        attrs = [f"label={label}"]
        if n["output"] is None:
            attrs.append("shape=ellipse")
        if n["dead_end"]:
            attrs.append('style=filled, fillcolor="#f4cccc"')
        lines.append(f"  n{n['id']} [{', '.join(attrs)}];")
        for e in n["edges"]:
            lines.append(f"  n{n['id']} -> n{e['to']} [label={_dot_string(_dot_input(e))}];")
    lines.append("}")
    return "\n".join(lines) + "\n"


__all__ = [
    "DEFAULT_MAX_NODES",
    "DOT_MAX_NODES",
    "ControllerEdge",
    "ControllerMachine",
    "ControllerNode",
    "export_controller",
]
