r"""A reader for POMDPs in Cassandra's ``.pomdp`` format (pomdp-solve), without stormpy.

The format (Anthony Cassandra's pomdp-solve) has a preamble and then entries, in any layout
of whitespace and lines (``#`` starts a comment):

- ``discount: 0.95``, ``values: reward`` (or ``cost``): read and ignored;
- ``states: 3`` or ``states: s0 s1 s2``, likewise ``actions:`` and ``observations:``;
- ``start: 0.5 0.5 0`` (a distribution), ``start: uniform``, ``start: s0`` (a state),
  ``start include: s0 s2``, ``start exclude: s1`` (uniform over the listed or the other
  states); default: uniform;
- ``T: a : s : s' p``; ``T: a : s`` then a row of |S| probabilities (or ``uniform``);
  ``T: a`` then a |S| × |S| matrix, ``identity`` or ``uniform``;
- ``O: a : s' : o p``; ``O: a : s'`` then a row of |O| probabilities (or ``uniform``);
  ``O: a`` then a |S| × |O| matrix or ``uniform`` (the probability of observing o after
  action a has led into s');
- ``R: ...`` rewards in all their forms: parsed and ignored;
- ``*`` for any action, state or observation; states, actions and observations are named
  or numbered from 0; a later entry overrides an earlier one.

sensynth's extension gives the objective (lines of the same shape, anywhere after the
preamble): ``target: s1 s2`` and ``target-observations: o1`` (the label ``"target"``),
``avoid: s3`` and ``avoid-observations: o2`` (the label ``"avoid"``). The same can be given
to :func:`read_pomdp` (``targets=``, ``avoid=``, ...), which adds to the file's.

Observations come *after* an action, into the next state: O(a, s', o). The game is built
faithfully on pairs (s, o), "in state s, having just observed o" (initial pairs (s, start)
with a common start observation): its observation is o, and from (s, o) action a leads to
(s', o') with probability T(s, a, s')·O(a, s', o'). So the system's knowledge after any
history is exactly the support of the POMDP's belief (as pairs with the last observation),
and a label of s holds at every (s, o). Only pairs reachable from the start are built. The
pair model is mapped to a game as a POMDP from Storm is (:func:`sensynth.storm.game_of_model`):
probabilistic choices go through intermediate random states.

Every error names the file and the line.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import BudgetError, FormatError, SpecError
from .game import Game
from .storm import (
    ExplicitModel,
    StormProperty,
    _property_of,
    _size,
    game_of_model,
    physical_memory_budget,
)

#: Tolerance on the sum of a probability row: 1e-5, as pomdp-solve's own parser accepts
#: (several of the field's files, written with 5 or 6 decimals, are off by a few 1e-6). A row
#: within it is scaled to sum to 1 exactly.
TOLERANCE = 1e-5
#: Bytes that one state, action or observation of a file takes while it is read (names,
#: the start distribution, the rows), for the memory budget checked before allocating.
BYTES_PER_NAME = 120
#: Bytes one stored probability takes (an entry of a row's dict).
BYTES_PER_ENTRY = 100
#: Ids are unsigned 32-bit integers in the core.
MAX_COUNT = 2**32 - 1
_COUNT = re.compile(r"[0-9]+")

_KEYWORDS = {
    "discount",
    "values",
    "states",
    "actions",
    "observations",
    "start",
    "T",
    "O",
    "R",
    "E",
    "target",
    "target-observations",
    "avoid",
    "avoid-observations",
}
_TOKEN = re.compile(r"[^\s:]+|:")
_NUMBER = re.compile(r"^[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?$")


@dataclass
class PomdpFile:
    """A parsed ``.pomdp`` file.

    Attributes:
        states, actions, observations: Names (numbers as strings when only counted).
        start: The initial distribution over the states.
        transition: (action, state) -> {next state: probability}.
        observation: (action, next state) -> {observation: probability}.
        target, avoid: States of the extension's lines (``target:``, ``avoid:``).
        target_observations, avoid_observations: Observations likewise.
        source: The file's name, for messages.
    """

    states: list[str]
    actions: list[str]
    observations: list[str]
    start: np.ndarray
    transition: dict[tuple[int, int], dict[int, float]]
    observation: dict[tuple[int, int], dict[int, float]]
    target: set[int] = field(default_factory=set)
    avoid: set[int] = field(default_factory=set)
    target_observations: set[int] = field(default_factory=set)
    avoid_observations: set[int] = field(default_factory=set)
    discount: float | None = None
    source: str = "<string>"


class _Reader:
    """Tokens with their line numbers, and the statement-level grammar."""

    def __init__(self, text: str, source: str, max_memory: int | None = None) -> None:
        self.source = source
        self.max_memory = max_memory
        self.toks: list[tuple[str, int]] = []
        for i, line in enumerate(text.splitlines(), 1):
            for tok in _TOKEN.findall(line.split("#", 1)[0]):
                self.toks.append((tok, i))
        self.i = 0

    def error(self, line: int | None, what: str) -> FormatError:
        where = f"{self.source}: line {line}" if line is not None else self.source
        return FormatError(f"{where}: {what}")

    def peek(self, k: int = 0) -> tuple[str, int] | None:
        j = self.i + k
        return self.toks[j] if j < len(self.toks) else None

    def line(self) -> int | None:
        t = self.peek()
        return t[1] if t else (self.toks[-1][1] if self.toks else None)

    def take(self, what: str) -> tuple[str, int]:
        t = self.peek()
        if t is None:
            raise self.error(self.line(), f"unexpected end of the file: expected {what}")
        self.i += 1
        return t

    def colon(self) -> None:
        tok, line = self.take("':'")
        if tok != ":":
            raise self.error(line, f"expected ':', got {tok!r}")

    def at_statement(self) -> bool:
        """Does a statement start here (a keyword, then ':' or 'include'/'exclude')?"""
        t, n = self.peek(), self.peek(1)
        if t is None:
            return True
        if t[0] not in _KEYWORDS or n is None:
            return False
        if n[0] == ":":
            return True
        return t[0] == "start" and n[0] in ("include", "exclude")

    def rest(self) -> list[tuple[str, int]]:
        """The tokens up to the next statement."""
        out: list[tuple[str, int]] = []
        while not self.at_statement():
            tok, line = self.take("a value")
            if tok == ":":
                prev = out[-1][0] if out else ":"
                raise self.error(line, f"expected a statement (states:, T:, O:, ...), got {prev!r}")
            out.append((tok, line))
        return out

    def number(self, what: str) -> tuple[float, int]:
        tok, line = self.take(what)
        if not _NUMBER.match(tok):
            raise self.error(line, f"expected {what}, got {tok!r}")
        return float(tok), line

    def count(self, key: str, tok: str, line: int) -> int:
        """A count of states, actions or observations, checked before anything is allocated."""
        n = int(tok)
        if n <= 0:
            raise self.error(line, f"{key}: the count must be positive, got {n}")
        budget = physical_memory_budget() if self.max_memory is None else self.max_memory
        if budget is not None and n * BYTES_PER_NAME > budget:
            raise BudgetError(
                f"{self.source}: line {line}: {key}: {n:,} {key} need about "
                f"{_size(n * BYTES_PER_NAME)} to read, over the memory budget of {_size(budget)}"
            )
        if n > MAX_COUNT:
            raise self.error(line, f"{key}: {n:,} is more than ids can number ({MAX_COUNT:,})")
        return n

    def entries(self, n: int, what: str, line: int) -> None:
        """Refuse ``n`` probabilities (a ``uniform`` matrix) that the memory budget cannot hold."""
        budget = physical_memory_budget() if self.max_memory is None else self.max_memory
        if budget is not None and n * BYTES_PER_ENTRY > budget:
            raise BudgetError(
                f"{self.source}: line {line}: {what} {n:,} probabilities need about "
                f"{_size(n * BYTES_PER_ENTRY)}, over the memory budget of {_size(budget)}"
            )


def _names(r: _Reader, key: str, line: int) -> list[str]:
    vals = r.rest()
    if not vals:
        raise r.error(line, f"{key}: expected a count or names")
    if len(vals) == 1 and _COUNT.fullmatch(vals[0][0]):
        n = r.count(key, vals[0][0], vals[0][1])
        return [str(i) for i in range(n)]
    names = [t for t, _ in vals]
    seen: set[str] = set()
    for t, ln in vals:
        if t in seen:
            raise r.error(ln, f"{key}: {t!r} is named twice")
        if t == "*":
            raise r.error(ln, f"{key}: '*' is not a name")
        seen.add(t)
    return names


def _ref(r: _Reader, names: list[str], what: str, tok: str, line: int) -> list[int]:
    """The ids a reference names: ``*`` (all), a name, or a number."""
    if tok == "*":
        return list(range(len(names)))
    if tok in names:
        return [names.index(tok)]
    if _COUNT.fullmatch(tok) and int(tok) < len(names):
        return [int(tok)]
    shown = ", ".join(names[:10]) + (", ..." if len(names) > 10 else "")
    raise r.error(line, f"unknown {what} {tok!r} (known: {shown})")


def _probability(r: _Reader, value: float, line: int, what: str) -> float:
    if not (0.0 <= value <= 1.0):
        raise r.error(line, f"{what}: {value} is not a probability")
    return value


def parse_pomdp(text: str, *, source: str = "<string>", max_memory: int | None = None) -> PomdpFile:
    """Parse the text of a ``.pomdp`` file (see the module docstring).

    Raises:
        FormatError: A malformed file (with the line), a row of probabilities that does not
            sum to 1 within :data:`TOLERANCE`.
        BudgetError: A count of states, actions or observations whose names alone would
            exceed ``max_memory`` bytes (default: 80% of physical memory), refused before
            they are allocated.
    """
    r = _Reader(text, source, max_memory)
    pre: dict[str, Any] = {}
    start_spec: tuple[str, list[tuple[str, int]], int] | None = None
    states: list[str] | None = None
    actions: list[str] | None = None
    observations: list[str] | None = None
    trans: dict[tuple[int, int], dict[int, float]] = {}
    trans_line: dict[tuple[int, int], int] = {}
    obsp: dict[tuple[int, int], dict[int, float]] = {}
    obs_line: dict[tuple[int, int], int] = {}
    ext: dict[str, list[tuple[str, int]]] = {}
    while r.peek() is not None:
        tok, line = r.take("a statement")
        if tok not in _KEYWORDS or not (
            r.peek() is not None
            and (r.peek()[0] == ":" or (tok == "start" and r.peek()[0] in ("include", "exclude")))  # type: ignore[index]
        ):
            raise r.error(line, f"expected a statement (states:, T:, O:, ...), got {tok!r}")
        if tok == "start":
            mode = ""
            if r.peek() is not None and r.peek()[0] in ("include", "exclude"):  # type: ignore[index]
                mode = r.take("include/exclude")[0]
            r.colon()
            if start_spec is not None:
                raise r.error(line, "start: given twice")
            start_spec = (mode, r.rest(), line)
            continue
        r.colon()
        if tok in ("discount", "values"):
            vals = r.rest()
            if len(vals) != 1:
                raise r.error(line, f"{tok}: expected one value")
            if tok == "discount":
                if not _NUMBER.match(vals[0][0]):
                    raise r.error(line, f"discount: expected a number, got {vals[0][0]!r}")
                pre["discount"] = float(vals[0][0])
            elif vals[0][0] not in ("reward", "cost"):
                raise r.error(line, f"values: expected reward or cost, got {vals[0][0]!r}")
            continue
        if tok in ("states", "actions", "observations"):
            if tok in pre:
                raise r.error(line, f"{tok}: given twice")
            pre[tok] = True
            names = _names(r, tok, line)
            if tok == "states":
                states = names
            elif tok == "actions":
                actions = names
            else:
                observations = names
            continue
        if states is None or actions is None or observations is None:
            missing = _missing(states, actions, observations)
            raise r.error(line, f"{tok}: comes before {', '.join(m + ':' for m in missing)}")
        if tok in ("target", "avoid", "target-observations", "avoid-observations"):
            ext.setdefault(tok, []).extend(r.rest())
            continue
        if tok == "T":
            _matrix_entry(r, line, "T", actions, states, states, trans, trans_line)
        elif tok == "O":
            _matrix_entry(r, line, "O", actions, states, observations, obsp, obs_line)
        elif tok in ("R", "E"):
            _reward_entry(r, line, actions, states, observations)
    if states is None or actions is None or observations is None:
        missing = _missing(states, actions, observations)
        raise r.error(None, f"no {', '.join(m + ':' for m in missing)} line")
    start = _start(r, start_spec, states)
    for a in range(len(actions)):
        for s in range(len(states)):
            _check_row(r, trans.get((a, s), {}), trans_line.get((a, s)), "T", actions[a], states[s])
            _check_row(r, obsp.get((a, s), {}), obs_line.get((a, s)), "O", actions[a], states[s])
    pf = PomdpFile(
        states=states,
        actions=actions,
        observations=observations,
        start=start,
        transition=trans,
        observation=obsp,
        discount=pre.get("discount"),
        source=source,
    )
    for key, vals in ext.items():
        names = observations if key.endswith("observations") else states
        what = "observation" if key.endswith("observations") else "state"
        ids = {i for t, ln in vals for i in _ref(r, names, what, t, ln)}
        {
            "target": pf.target,
            "avoid": pf.avoid,
            "target-observations": pf.target_observations,
            "avoid-observations": pf.avoid_observations,
        }[key].update(ids)
    return pf


def _missing(*parts: list[str] | None) -> list[str]:
    names = ("states", "actions", "observations")
    return [k for k, v in zip(names, parts) if v is None]


def _check_row(
    r: _Reader, row: dict[int, float], line: int | None, key: str, action: str, state: str
) -> None:
    total = math.fsum(row.values())
    if abs(total - 1.0) > TOLERANCE:
        # Enough digits to see how far off the sum is (``{:g}`` printed 0.999996 as 1).
        shown = f"{total:.12g}"
        what = (
            f"T: {action} : {state}: the probabilities of the next states sum to {shown}"
            if key == "T"
            else f"O: {action} : {state}: the probabilities of the observations sum to {shown}"
        )
        if line is None:
            raise r.error(None, f"{what} (no {key}: entry gives them)")
        raise r.error(line, f"{what}, not 1 (within {TOLERANCE:g})")
    if total != 1.0:
        for k in row:
            row[k] /= total


def _values(r: _Reader, count: int, what: str, line: int) -> list[tuple[float, int]]:
    """``count`` numbers (a row or a matrix), one error naming the line of a bad one."""
    vals = r.rest()
    if len(vals) != count:
        raise r.error(
            vals[len(vals) - 1][1] if vals else line,
            f"{what}: expected {count} number{'s' if count != 1 else ''}, got {len(vals)}",
        )
    out = []
    for tok, ln in vals:
        if not _NUMBER.match(tok):
            raise r.error(ln, f"{what}: expected a number, got {tok!r}")
        out.append((float(tok), ln))
    return out


def _matrix_entry(
    r: _Reader,
    line: int,
    key: str,
    actions: list[str],
    rows: list[str],
    cols: list[str],
    table: dict[tuple[int, int], dict[int, float]],
    lines: dict[tuple[int, int], int],
) -> None:
    """A ``T:`` or ``O:`` entry in any of its forms, into ``table[(action, row)]``."""
    col_kind = "state" if key == "T" else "observation"
    tok, ln = r.take("an action")
    acts = _ref(r, actions, "action", tok, ln)
    row_ids: list[int] | None = None
    col_ids: list[int] | None = None
    if r.peek() is not None and r.peek()[0] == ":":  # type: ignore[index]
        r.colon()
        tok, ln = r.take("a state")
        row_ids = _ref(r, rows, "state", tok, ln)
        if r.peek() is not None and r.peek()[0] == ":":  # type: ignore[index]
            r.colon()
            tok, ln = r.take(f"a {col_kind}")
            col_ids = _ref(r, cols, col_kind, tok, ln)
    name = f"{key}:"
    nxt = r.peek()
    word = nxt[0] if nxt is not None else None
    if col_ids is not None:
        assert row_ids is not None
        p, pl = r.number("a probability")
        _probability(r, p, pl, name)
        for a in acts:
            for s in row_ids:
                row = table.setdefault((a, s), {})
                for c in col_ids:
                    row[c] = p
                lines[(a, s)] = line
    elif row_ids is not None:
        if word == "uniform":
            r.take("uniform")
            r.entries(len(acts) * len(row_ids) * len(cols), name, line)
            row_vals = [1.0 / len(cols)] * len(cols)
        else:
            row_vals = [_probability(r, v, vl, name) for v, vl in _values(r, len(cols), name, line)]
        for a in acts:
            for s in row_ids:
                table[(a, s)] = {c: p for c, p in enumerate(row_vals) if p > 0}
                lines[(a, s)] = line
    else:
        if word == "uniform":
            r.take("uniform")
            r.entries(len(acts) * len(rows) * len(cols), name, line)
            for a in acts:
                for s in range(len(rows)):
                    table[(a, s)] = dict.fromkeys(range(len(cols)), 1.0 / len(cols))
                    lines[(a, s)] = line
            return
        if word == "identity":
            r.take("identity")
            if key != "T":
                raise r.error(nxt[1] if nxt else line, "O: identity is not defined for O")
            r.entries(len(acts) * len(rows), name, line)
            # Row by row: the dense |S| x |S| matrix of before took |S|² entries.
            for a in acts:
                for s in range(len(rows)):
                    table[(a, s)] = {s: 1.0}
                    lines[(a, s)] = line
            return
        flat = _values(r, len(rows) * len(cols), name, line)
        w = len(cols)
        matrix = [
            [_probability(r, v, vl, name) for v, vl in flat[i * w : (i + 1) * w]]
            for i in range(len(rows))
        ]
        for a in acts:
            for s, values in enumerate(matrix):
                table[(a, s)] = {c: p for c, p in enumerate(values) if p > 0}
                lines[(a, s)] = line


def _reward_entry(
    r: _Reader, line: int, actions: list[str], states: list[str], observations: list[str]
) -> None:
    """An ``R:`` entry: checked for its shape, then ignored."""
    refs = [
        (actions, "action"),
        (states, "state"),
        (states, "state"),
        (observations, "observation"),
    ]
    given = 0
    tok, ln = r.take("an action")
    _ref(r, actions, "action", tok, ln)
    given = 1
    while given < 4 and r.peek() is not None and r.peek()[0] == ":":  # type: ignore[index]
        r.colon()
        tok, ln = r.take(f"a {refs[given][1]}")
        _ref(r, refs[given][0], refs[given][1], tok, ln)
        given += 1
    count = {4: 1, 3: len(observations), 2: len(states) * len(observations)}.get(given)
    if count is None:
        raise r.error(line, "R: expected R: action : state [: state [: observation]]")
    _values(r, count, "R:", line)


def _start(
    r: _Reader, spec: tuple[str, list[tuple[str, int]], int] | None, states: list[str]
) -> np.ndarray:
    n = len(states)
    if spec is None:
        return np.full(n, 1.0 / n)
    mode, vals, line = spec
    if mode:
        if not vals:
            raise r.error(line, f"start {mode}: expected states")
        ids = {i for t, ln in vals for i in _ref(r, states, "state", t, ln)}
        chosen = ids if mode == "include" else set(range(n)) - ids
        if not chosen:
            raise r.error(line, f"start {mode}: no initial state is left")
        dist = np.zeros(n)
        dist[sorted(chosen)] = 1.0 / len(chosen)
        return dist
    if len(vals) == n and all(_NUMBER.match(t) for t, _ in vals) and (n > 1 or "." in vals[0][0]):
        dist = np.array([float(t) for t, _ in vals])
        for (_, ln), p in zip(vals, dist):
            _probability(r, p, ln, "start")
        total = math.fsum(dist)
        if abs(total - 1.0) > TOLERANCE:
            raise r.error(
                line, f"start: the probabilities sum to {total:.12g}, not 1 (within {TOLERANCE:g})"
            )
        return dist / total
    if len(vals) == 1 and not (_NUMBER.match(vals[0][0]) and not _COUNT.fullmatch(vals[0][0])):
        tok, ln = vals[0]
        if tok == "uniform":
            return np.full(n, 1.0 / n)
        (i,) = _ref(r, states, "state", tok, ln) if tok != "*" else (None,)
        if i is None:
            raise r.error(ln, "start: '*' is not a state")
        dist = np.zeros(n)
        dist[i] = 1.0
        return dist
    raise r.error(
        line,
        f"start: expected {n} probabilities, 'uniform' or a state, got {len(vals)} values",
    )


def pomdp_model(
    pf: PomdpFile,
    *,
    labels: Mapping[str, Sequence[Any]] | None = None,
    max_states: int | None = None,
    max_memory: int | None = None,
) -> ExplicitModel:
    """The pair model (s, last observation) of a parsed file (see the module docstring).

    Labels: ``"target"`` and ``"avoid"`` from the file's extension lines (each only when
    given), and ``labels`` (name -> states, by name or number).

    Raises:
        BudgetError: More than ``max_states`` pairs, or more than ``max_memory`` bytes
            (default: 80% of physical memory), found while the pairs are built.
    """
    ns, no = len(pf.states), len(pf.observations)
    start_obs = no  # the observation shared by the initial pairs
    # "target" and "avoid" are labels only where the file (or the caller) gives them: a
    # property naming one that is not given is refused as an unknown label.
    state_labels: dict[str, set[int]] = {}
    if pf.target or pf.target_observations:
        state_labels["target"] = set(pf.target)
    if pf.avoid or pf.avoid_observations:
        state_labels["avoid"] = set(pf.avoid)
    for name, states in (labels or {}).items():
        if not isinstance(name, str) or not name:
            raise SpecError(f"{pf.source}: labels: {name!r} is not a label name")
        ids: set[int] = set()
        for s in states:
            if isinstance(s, (int, np.integer)) and 0 <= int(s) < ns:
                ids.add(int(s))
            elif isinstance(s, str) and s in pf.states:
                ids.add(pf.states.index(s))
            else:
                raise SpecError(f"{pf.source}: labels[{name!r}]: unknown state {s!r}")
        state_labels.setdefault(name, set()).update(ids)
    obs_labels = {"target": pf.target_observations, "avoid": pf.avoid_observations}
    index: dict[tuple[int, int], int] = {}
    pairs: list[tuple[int, int]] = []

    def pair(s: int, o: int) -> int:
        i = index.get((s, o))
        if i is None:
            i = len(pairs)
            index[(s, o)] = i
            pairs.append((s, o))
        return i

    initial = [pair(int(s), start_obs) for s in np.flatnonzero(pf.start > 0)]
    budget = physical_memory_budget() if max_memory is None else max_memory
    row_start = [0]
    row_name: list[str] = []
    entry_start = [0]
    dst: list[int] = []
    prob: list[float] = []
    k = 0
    while k < len(pairs):
        if max_states is not None and len(pairs) > max_states:
            raise BudgetError(
                f"{pf.source}: more than {max_states:,} reachable (state, observation) pairs, "
                "over the budget (max_states)"
            )
        if budget is not None and len(dst) * 200 > budget:
            raise BudgetError(
                f"{pf.source}: the pair model needs more than {_size(len(dst) * 200)}, over "
                f"the memory budget of {_size(budget)}"
            )
        s, _ = pairs[k]
        for a, aname in enumerate(pf.actions):
            dist: dict[int, float] = {}
            for s2, p in sorted(pf.transition.get((a, s), {}).items()):
                for o2, q in sorted(pf.observation.get((a, s2), {}).items()):
                    if p * q > 0:
                        t = pair(s2, o2)
                        dist[t] = dist.get(t, 0.0) + p * q
            row_name.append(aname)
            for t, p in dist.items():
                dst.append(t)
                prob.append(p)
            entry_start.append(len(dst))
        row_start.append(len(row_name))
        k += 1
    n = len(pairs)
    masks: dict[str, np.ndarray] = {}
    for name, ids in state_labels.items():
        m = np.array([s in ids for s, _ in pairs], dtype=bool)
        if name in obs_labels:
            m |= np.array([o in obs_labels[name] for _, o in pairs], dtype=bool)
        masks[name] = m
    obs_names = [*pf.observations, "start"]
    return ExplicitModel(
        kind="pomdp",
        row_start=np.asarray(row_start, dtype=np.int64),
        row_name=row_name,
        entry_start=np.asarray(entry_start, dtype=np.int64),
        dst=np.asarray(dst, dtype=np.int64),
        prob=np.asarray(prob, dtype=np.float64),
        labels=masks,
        initial=np.asarray(initial, dtype=np.int64),
        obs=np.asarray([o for _, o in pairs], dtype=np.int64) if n else np.zeros(0, np.int64),
        state_names=[f"{pf.states[s]}/{obs_names[o]}" for s, o in pairs],
        source=pf.source,
        observation_names=obs_names,
    )


def read_pomdp(
    source: str | Path,
    *,
    text: str | None = None,
    property: str | StormProperty | None = None,  # noqa: A002 - from_storm's name
    select: str | int | None = None,
    targets: Sequence[Any] = (),
    target_observations: Sequence[Any] = (),
    avoid: Sequence[Any] = (),
    avoid_observations: Sequence[Any] = (),
    labels: Mapping[str, Sequence[Any]] | None = None,
    sensors: Sequence[str] = (),
    max_states: int | None = None,
    max_memory: int | None = None,
) -> Game:
    """The Büchi game of a Cassandra ``.pomdp`` file for an almost-sure question.

    Args:
        source: The file (or, with ``text``, its name for messages).
        text: The file's text, if it is not to be read from ``source``.
        property: A property in Storm's syntax over the labels (``"target"``, ``"avoid"``,
            ``labels``); default ``Pmax=? [!"avoid" U "target"]``, or ``Pmax=? [F "target"]``
            when nothing is to be avoided; or a property file, as :func:`sensynth.from_storm`.
        select: Which of several properties: its name or index.
        targets: Target states (by name or number), added to the file's ``target:`` lines.
        target_observations: Target observations, added to ``target-observations:``.
        avoid: States to avoid, added to ``avoid:``.
        avoid_observations: Observations to avoid, added to ``avoid-observations:``.
        labels: More labels: name -> states.
        sensors: Labels to sense, as in :func:`sensynth.from_storm`.
        max_states: Budget on the game's states (the pair model's, then the product's).
        max_memory: Budget in bytes on reading the file (default: 80% of physical memory).

    Raises:
        FormatError: A missing or malformed file (with the line).
        SpecError: No target, an unknown state or label, an unsupported property.
        BudgetError: Over ``max_states`` or ``max_memory``.
    """
    path = Path(source)
    if text is None:
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise FormatError(f"{path}: not found") from None
        except IsADirectoryError:
            raise FormatError(f"{path}: not a file") from None
        except UnicodeDecodeError as e:
            raise FormatError(f"{path}: not a text file (not UTF-8 at byte {e.start})") from None
        except OSError as e:
            raise FormatError(f"{path}: cannot read it: {e.strerror}") from None
    pf = parse_pomdp(text, source=str(source), max_memory=max_memory)
    for given, target, names, what in (
        (targets, pf.target, pf.states, "targets"),
        (avoid, pf.avoid, pf.states, "avoid"),
        (target_observations, pf.target_observations, pf.observations, "target_observations"),
        (avoid_observations, pf.avoid_observations, pf.observations, "avoid_observations"),
    ):
        if isinstance(given, (str, int)):
            given = [given]
        for x in given:
            if isinstance(x, (int, np.integer)) and not isinstance(x, bool) and 0 <= x < len(names):
                target.add(int(x))
            elif isinstance(x, str) and x in names:
                target.add(names.index(x))
            else:
                kind = "observation" if what.endswith("observations") else "state"
                raise SpecError(f"{source}: {what}: unknown {kind} {x!r}")
    model = pomdp_model(pf, labels=labels, max_states=max_states, max_memory=max_memory)
    if property is None:
        if select is not None:
            raise SpecError(f"{source}: select: no property is given to select from")
        if not (pf.target or pf.target_observations):
            raise SpecError(
                f"{source}: no target: add a 'target: STATES' or 'target-observations: OBS' "
                "line, or give targets= (on the command line --target or "
                "--target-observation), or a property"
            )
        property = (
            'Pmax=? [!"avoid" U "target"]'
            if pf.avoid or pf.avoid_observations
            else 'Pmax=? [F "target"]'
        )
    p = _property_of(property, [], str(source), select)
    return game_of_model(model, p, sensors=sensors, max_states=max_states, max_memory=max_memory)


__all__ = ["PomdpFile", "TOLERANCE", "parse_pomdp", "pomdp_model", "read_pomdp"]
