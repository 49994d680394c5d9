r"""Models of the probabilistic model checker Storm as sensynth games (see docs/storm.md).

:func:`from_storm` reads a PRISM program (``.nm``, ``.prism``), a JANI model (``.jani``), an
explicit DRN file (``.drn``) or a model object built by stormpy, with a property in Storm's
syntax, and returns the Büchi game whose (almost-sure) solution answers the property's
qualitative question "= 1?". stormpy is an optional dependency (``pip install
'sensynth[storm]'``), imported on first use only.

The mapping, in short (docs/storm.md has it in full):

- every Storm state is a state of the game; a nondeterministic choice is a system action
  named by its choice label (``#j``, the choice's index in its row group, where the choices
  of a state are unlabelled or their labels are ambiguous);
- a choice that branches probabilistically leads to an *intermediate* random state
  (:attr:`~sensynth.Player.RANDOM`) that moves by the choice's distribution (its moves are
  the environment actions ``o0``, ``o1``, ... in the order of the distribution's entries); a
  choice that is a Dirac distribution goes straight to its target, unless the same choice is
  probabilistic at another state of the same observation (then all of them go through an
  intermediate, so that the timing reveals nothing);
- a POMDP's observation is the state's observation; an intermediate's observation is
  determined by its source's observation and the choice, so beliefs stay exactly the
  POMDP's belief supports; an MDP or a DTMC is fully observed;
- a DTMC's states are random states (nature only);
- labels are propositions (intermediates carry their source's labels, a stutter, so LTL
  without ``X`` keeps its meaning); sensors reveal labels (``sensors=``).

The shared part (:class:`ExplicitModel`, :func:`game_of_model`) is used by the native reader
of Cassandra's ``.pomdp`` format too (:mod:`sensynth.pomdp_file`).
"""

from __future__ import annotations

import contextlib
import math
import re
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import FormatError, InvalidArgumentError, ModelError, SensynthError, SpecError
from .game import Arena, Game, Player, Sensor, product

#: What to install when stormpy is missing.
INSTALL_HINT = "pip install 'sensynth[storm]'"
#: File suffixes read by :func:`from_storm`.
PRISM_SUFFIXES = (".nm", ".prism", ".pm", ".sm")
JANI_SUFFIXES = (".jani",)
DRN_SUFFIXES = (".drn",)


class MissingDependencyError(SensynthError, ImportError):
    """An optional dependency (stormpy) is not installed; the message says how to install it."""


# --------------------------------------------------------------------------------------------
# stormpy, lazily


def stormpy_module() -> Any:
    """The :mod:`stormpy` module (with :mod:`stormpy.pomdp`), imported on first use.

    Raises:
        MissingDependencyError: stormpy is not installed (the message gives the pip line).
    """
    try:
        import stormpy
        import stormpy.io  # noqa: F401 - DirectEncodingParserOptions
        import stormpy.pomdp  # noqa: F401 - make_canonic
    except ImportError as e:
        raise MissingDependencyError(
            f"reading Storm models needs stormpy, which is not installed: {INSTALL_HINT}"
        ) from e
    return stormpy


@contextlib.contextmanager
def quiet_storm(sp: Any) -> Iterator[None]:
    """Silence Storm's own logging (it prints errors to stderr before raising them)."""
    dev: Any = getattr(sp, "developer", None)
    get, set_ = getattr(dev, "get_log_level", None), getattr(dev, "set_log_level", None)
    if dev is None or get is None or set_ is None:  # pragma: no cover - other stormpy versions
        yield
        return
    old = get()
    set_(dev.LogLevel.OFF)
    try:
        yield
    finally:
        set_(old)


def _storm_message(e: BaseException) -> str:
    """Storm's message of an exception, on one line, without the exception class prefixes."""
    text = str(e).strip()
    first = next((ln.strip() for ln in text.splitlines() if ln.strip()), type(e).__name__)
    # "WrongFormatException: WrongFormatException: Parsing error at 3:7: ..." -> the message.
    while True:
        m = re.match(r"^[A-Za-z]+(?:Exception|Error): (.*)$", first)
        if not m:
            break
        first = m.group(1)
    return first


# --------------------------------------------------------------------------------------------
# Properties


@dataclass(frozen=True)
class Formula:
    """A node of a path formula.

    ``op`` is one of ``label``, ``const``, ``!``, ``&``, ``|``, ``U``, ``F``, ``G``, ``X``;
    ``value`` is the label name or the constant.
    """

    op: str
    args: tuple[Formula, ...] = ()
    value: Any = None

    @property
    def is_state(self) -> bool:
        """Is it a state formula (a Boolean combination of labels)?"""
        return self.op in ("label", "const") or (
            self.op in ("!", "&", "|") and all(a.is_state for a in self.args)
        )

    def labels(self) -> list[str]:
        """The labels it mentions, in order of first appearance."""
        out: list[str] = []
        stack = [self]
        while stack:
            f = stack.pop()
            if f.op == "label" and f.value not in out:
                out.append(f.value)
            stack.extend(reversed(f.args))
        return out

    def has_next(self) -> bool:
        """Does it use the next operator ``X``?"""
        return self.op == "X" or any(a.has_next() for a in self.args)

    def storm(self) -> str:
        """The formula in Storm's syntax, fully parenthesised."""
        if self.op == "label":
            return f'"{self.value}"'
        if self.op == "const":
            return "true" if self.value else "false"
        if self.op in ("!", "F", "G", "X"):
            return f"{self.op}({self.args[0].storm()})"
        a, b = self.args
        return f"({a.storm()}) {self.op} ({b.storm()})"

    def ltl(self, names: Mapping[str, str]) -> str:
        """The formula in Spot's LTL syntax over the propositions ``names[label]``."""
        if self.op == "label":
            return names[self.value]
        if self.op == "const":
            return "1" if self.value else "0"
        if self.op in ("!", "F", "G", "X"):
            return f"{self.op}({self.args[0].ltl(names)})"
        a, b = self.args
        return f"({a.ltl(names)}) {self.op} ({b.ltl(names)})"

    def mask(self, masks: Mapping[str, np.ndarray], n: int) -> np.ndarray:
        """The states where the state formula holds (``masks[label]`` over ``n`` states)."""
        if self.op == "label":
            return np.asarray(masks[self.value], dtype=bool)
        if self.op == "const":
            return np.full(n, bool(self.value))
        if self.op == "!":
            return ~self.args[0].mask(masks, n)
        a, b = (x.mask(masks, n) for x in self.args)
        if self.op == "&":
            return a & b
        if self.op == "|":
            return a | b
        raise SpecError(f"{self.storm()} is not a state formula")  # pragma: no cover


@dataclass(frozen=True)
class StormProperty:
    """A parsed property.

    Attributes:
        text: The property as given.
        name: Its name (``"name": P...``), if any.
        operator: ``"P"``, ``"Pmax"``, ``"Pmin"``, or ``None`` for a bare path formula.
        query: ``"=?"`` or ``">=1"`` (a bare path formula, or a quantitative threshold:
            ``"=?"``).
        formula: The path formula.
        threshold: A quantitative bound (``P>=0.9 [...]``: ``(">=", 0.9)``), else None.
    """

    text: str
    name: str | None
    operator: str | None
    query: str
    formula: Formula
    threshold: tuple[str, float] | None = None

    def quantifier(self, kind: str) -> str:
        """Who resolves the nondeterminism for the question "= 1?" on a model of ``kind``.

        ``"system"``: does some strategy (observation-based on a POMDP) make the formula hold
        with probability 1? ``"adversary"``: does every scheduler? Storm's readings: ``Pmax``
        is the system's question, ``Pmin`` the universal one, and a lower bound without
        direction (``P>=1``) is minimised, so it is universal too.

        Raises:
            SpecError: A question the model's kind does not allow (with what to write instead).
        """
        if kind == "dtmc":
            return "system"
        op = self.operator
        if self.threshold is not None:
            if kind == "pomdp":
                raise SpecError(
                    f"property {self.text!r}: a probability bound on a POMDP is not decided "
                    "(its complete-information value only bounds the observation-based one "
                    "from above): write Pmax=? [...] for that value"
                )
            if op == "P":
                # Storm's reading: a bound holds for every scheduler, so a lower bound is
                # checked on the least probability and an upper bound on the greatest.
                return "adversary" if self.threshold[0] in (">=", ">") else "system"
            return "system" if op == "Pmax" else "adversary"
        if op is None or op == "Pmax":
            return "system"
        if op == "P" and self.query == "=?":
            raise SpecError(
                f"property {self.text!r}: P=? on a{'n MDP' if kind == 'mdp' else ' POMDP'} "
                "needs a direction, as in Storm: write Pmax=? (does some controller win?)"
                + (" or Pmin=? (does every scheduler?)" if kind == "mdp" else "")
            )
        if kind == "pomdp":
            what = "Pmin" if op == "Pmin" else "P>=1 (which Storm reads as Pmin>=1)"
            raise SpecError(
                f"property {self.text!r}: {what} on a POMDP asks whether every observation-based "
                "scheduler wins, which sensynth does not decide (its adversary sees everything); "
                "write Pmax=? or Pmax>=1 for whether some controller wins with probability 1"
            )
        return "adversary"


class _Tokens:
    """Tokens of a property: (kind, text, column) with kinds str, id, num, sym."""

    _RE = re.compile(
        r'\s*(?:(?P<str>"(?:[^"\\]|\\.)*")|(?P<num>\d+(?:\.\d*)?(?:[eE][-+]?\d+)?|\.\d+)'
        r"|(?P<id>[A-Za-z_][A-Za-z0-9_]*)|(?P<sym><=>|=>|<=|>=|=\?|[\[\](){}!&|<>=:;,?+\-*/]))"
    )

    def __init__(self, text: str, where: str) -> None:
        self.text = text
        self.where = where
        self.toks: list[tuple[str, str, int]] = []
        pos = 0
        while pos < len(text):
            if text[pos:].strip() == "":
                break
            m = self._RE.match(text, pos)
            if m is None or m.end() == pos:
                col = pos + len(text[pos:]) - len(text[pos:].lstrip()) + 1
                raise self.error(col, f"unexpected character {text[col - 1]!r}")
            kind = m.lastgroup or "sym"
            value = m.group(kind)
            self.toks.append((kind, value, m.start(kind) + 1))
            pos = m.end()
        self.i = 0

    def error(self, col: int, what: str) -> SpecError:
        return SpecError(f"{self.where} {self.text!r}: column {col}: {what}")

    def peek(self, k: int = 0) -> tuple[str, str, int]:
        j = self.i + k
        return self.toks[j] if j < len(self.toks) else ("end", "", len(self.text) + 1)

    def take(self) -> tuple[str, str, int]:
        t = self.peek()
        self.i += 1
        return t

    def expect(self, value: str) -> None:
        kind, text, col = self.take()
        if text != value or kind == "str":
            got = "the end" if kind == "end" else repr(text)
            raise self.error(col, f"expected {value!r}, got {got}")


_REWARD_OPS = ("R", "Rmax", "Rmin", "T", "Tmax", "Tmin", "LRA", "LRAmax", "LRAmin", "S", "E")
_TEMPORAL = set("FGX")


def parse_property(text: str, *, where: str = "property") -> StormProperty:
    """Parse a qualitative property in Storm's syntax.

    Accepted: ``Pmax=? [φ]``, ``Pmin=? [φ]``, ``P=? [φ]``, ``P>=1 [φ]`` (also with ``max`` or
    ``min``), a bare path formula ``[φ]`` or ``φ`` (read as ``Pmax=? [φ]``), optionally named
    (``"name": ...``). φ is LTL over labels in double quotes with ``!``, ``&``, ``|``, ``U``,
    ``F``, ``G``, ``X``, ``true``, ``false`` and parentheses, with Storm's precedence (the
    unary temporal operators take the longest formula to their right that has no ``U``;
    ``U`` binds weaker than ``&`` and ``|`` and is not associative).

    Raises:
        SpecError: A syntax error (with the column), a quantitative threshold, a reward,
            time or long-run property, a time-bounded operator, an expression atom.
    """
    if not isinstance(text, str):
        raise SpecError(f"{where}: expected a property (a string), got {text!r}")
    t = _Tokens(text, where)
    if t.peek()[0] == "end":
        raise SpecError(f"{where}: the property is empty")
    name = None
    if t.peek()[0] == "str" and t.peek(1)[1] == ":":
        name = t.take()[1][1:-1]
        t.take()
    kind, tok, col = t.peek()
    operator: str | None = None
    query = "=?"
    threshold: tuple[str, float] | None = None
    if kind == "id" and tok in ("P", "Pmax", "Pmin"):
        operator = tok
        t.take()
        k2, op, c2 = t.take()
        if op == "=?":
            pass
        elif op in (">=", ">", "<=", "<", "="):
            k3, num, c3 = t.take()
            if k3 != "num":
                raise t.error(c3, f"expected a probability after {op!r}")
            value = float(num)
            if not 0.0 <= value <= 1.0:
                raise t.error(c3, f"a probability bound must be in [0, 1], got {num}")
            if op == "=":
                raise t.error(c2, "a probability bound takes <, <=, > or >=, not =")
            if op == ">=" and value == 1.0:
                query = ">=1"
            else:
                threshold = (op, value)
        elif op == "{":
            raise t.error(c2, "reward model names belong to reward properties, not supported")
        else:
            raise t.error(c2, f"expected '=?' or '>=1' after {tok}, got {op!r}")
        t.expect("[")
        formula = _until(t)
        t.expect("]")
    elif kind == "id" and (tok in _REWARD_OPS or tok.startswith(("Rmax", "Rmin"))):
        raise t.error(
            col,
            f"{tok} properties (rewards, expected time, long-run averages) are not supported: "
            "sensynth decides qualitative P properties (probability 1)",
        )
    elif kind == "id" and tok in ("filter", "multi", "quantile"):
        raise t.error(col, f"{tok}(...) properties are not supported")
    elif tok == "[":
        t.take()
        formula = _until(t)
        t.expect("]")
    else:
        formula = _until(t)
    end = t.peek()
    if end[0] != "end":
        more = "; give one property" if end[1] == ";" else ""
        raise t.error(end[2], f"unexpected {end[1]!r} after the property{more}")
    return StormProperty(
        text=text, name=name, operator=operator, query=query, formula=formula, threshold=threshold
    )


def _bound_check(t: _Tokens, op: str) -> None:
    k, s, c = t.peek()
    if s in ("<=", "<", ">=", ">", "[", "{"):
        raise t.error(
            c,
            f"time-bounded {op} is not supported (qualitative properties are unbounded)",
        )


def _until(t: _Tokens) -> Formula:
    f = _until_inner(t)
    k, s, c = t.peek()
    if k == "sym" and s in ("=>", "<=>"):
        raise t.error(c, f"{s!r} is not allowed in a path formula (Storm's syntax); use ! and |")
    return f


def _until_inner(t: _Tokens) -> Formula:
    left = _unary(t)
    if t.peek()[1] == "U" and t.peek()[0] == "id":
        t.take()
        _bound_check(t, "U")
        right = _unary(t)
        k, s, c = t.peek()
        if s == "U" and k == "id":
            raise t.error(c, "U is not associative: use parentheses (as Storm requires)")
        return Formula("U", (left, right))
    return left


def _temporal_ops(tok: str) -> list[str] | None:
    """``GF`` -> ['G', 'F']: an identifier made of F, G, X only is a chain of operators."""
    return list(tok) if tok and set(tok) <= _TEMPORAL else None


def _unary(t: _Tokens) -> Formula:
    k, s, c = t.peek()
    ops = _temporal_ops(s) if k == "id" else None
    if ops:
        t.take()
        _bound_check(t, ops[-1])
        body = _unary(t)
        for op in reversed(ops):
            body = Formula(op, (body,))
        return body
    return _or(t)


def _or(t: _Tokens) -> Formula:
    f = _and(t)
    while t.peek()[1] == "|" and t.peek()[0] == "sym":
        t.take()
        f = Formula("|", (f, _and(t)))
    return f


def _and(t: _Tokens) -> Formula:
    f = _not(t)
    while t.peek()[1] == "&" and t.peek()[0] == "sym":
        t.take()
        f = Formula("&", (f, _not(t)))
    return f


def _not(t: _Tokens) -> Formula:
    k, s, c = t.peek()
    if k == "sym" and s == "!":
        t.take()
        return Formula("!", (_not(t),))
    return _atom(t)


def _atom(t: _Tokens) -> Formula:
    k, s, c = t.take()
    if k == "str":
        return Formula("label", value=bytes(s[1:-1], "utf-8").decode("unicode_escape"))
    if k == "id" and s in ("true", "false"):
        return Formula("const", value=s == "true")
    if k == "id" and _temporal_ops(s):
        t.i -= 1
        return _unary(t)
    if k == "sym" and s == "(":
        f = _until(t)
        t.expect(")")
        return f
    if k == "sym" and s in ("=>", "<=>"):
        raise t.error(c, f"{s!r} is not allowed in a path formula (Storm's syntax); use ! and |")
    if k == "id" and s in ("P", "Pmax", "Pmin") + _REWARD_OPS:
        raise t.error(c, "nested operators are not supported")
    if k == "id" and s in ("W", "R", "M"):
        raise t.error(c, f"{s} is not an operator of Storm's syntax")
    if k in ("id", "num"):
        raise t.error(
            c,
            f"{s!r}: only labels in double quotes are atoms here; expressions over variables "
            f'are not supported (define a label in the model: label "name" = ...;)',
        )
    if k == "end":
        raise t.error(c, "unexpected end of the property")
    raise t.error(c, f"unexpected {s!r}")


# --------------------------------------------------------------------------------------------
# The explicit model shared by the readers


@dataclass
class ExplicitModel:
    """A Storm-like model: states with choices (rows), each a distribution over states.

    Attributes:
        kind: ``"dtmc"``, ``"mdp"`` or ``"pomdp"``.
        row_start: ``num_states + 1`` offsets: the rows of state ``s`` are
            ``row_start[s]:row_start[s + 1]``.
        row_name: The name of every row (its system action).
        entry_start: ``num_rows + 1`` offsets into ``dst`` and ``prob``.
        dst: Target state of every entry.
        prob: Probability of every entry.
        labels: Label name -> bool mask over the states.
        initial: Initial states.
        obs: Observation per state (a POMDP), else None.
        state_names: Display names, or None (``s0``, ``s1``, ...).
        source: Where it came from, for messages.
    """

    kind: str
    row_start: np.ndarray
    row_name: list[str]
    entry_start: np.ndarray
    dst: np.ndarray
    prob: np.ndarray
    labels: dict[str, np.ndarray]
    initial: np.ndarray
    obs: np.ndarray | None = None
    state_names: list[str] | None = None
    source: str = "model"
    observation_names: list[str] | None = field(default=None, repr=False)

    @property
    def num_states(self) -> int:
        """Number of states."""
        return len(self.row_start) - 1

    @property
    def num_observations(self) -> int:
        """Number of observations (states, when fully observed)."""
        return self.num_states if self.obs is None else int(self.obs.max(initial=-1)) + 1

    def state_name(self, s: int) -> str:
        """Display name of state ``s``."""
        return self.state_names[s] if self.state_names is not None else f"s{s}"


#: Spot's words that are not atomic propositions.
_SPOT_WORDS = {"true", "false", "xor", "implies", "equiv", "and", "or", "not"}
_AP_RE = re.compile(r"^[a-z_][A-Za-z0-9_]*$")


def _is_ap(name: str) -> bool:
    """Does Spot read ``name`` as the atomic proposition ``name``?"""
    if not _AP_RE.match(name) or name in _SPOT_WORDS:
        return False
    try:
        import spot

        f = spot.formula(name)
        return bool(f.is_leaf() and f.kind() == spot.op_ap and str(f) == name)
    except Exception:  # pragma: no cover - spot is a dependency
        return False


def proposition_names(labels: Sequence[str]) -> dict[str, str]:
    """Label -> proposition name.

    The label itself where Spot reads it as an atomic proposition, else ``l_`` and the label
    with every character outside ``[A-Za-z0-9_]`` replaced by ``_`` (then ``_`` appended until
    it is unique).
    """
    out: dict[str, str] = {}
    taken = {lab for lab in labels if _is_ap(lab)}
    for lab in labels:
        if lab in taken and _is_ap(lab):
            out[lab] = lab
            continue
        base = "l_" + re.sub(r"[^A-Za-z0-9_]", "_", lab)
        while base in taken:
            base += "_"
        taken.add(base)
        out[lab] = base
    return out


def _label_of(model: ExplicitModel, names: Mapping[str, str], label: str, what: str) -> str:
    """The model's label meant by ``label`` (its own name or its proposition name)."""
    if label in model.labels:
        return label
    for lab, ap in names.items():
        if ap == label:
            return lab
    known = ", ".join(f'"{lab}"' for lab in sorted(model.labels)) or "none"
    raise SpecError(f"{model.source}: {what}: unknown label {label!r} (labels: {known})")


@dataclass(frozen=True)
class _Layout:
    """Game states: kept model states (``kept``) then intermediates (``(state, row)``)."""

    kept: np.ndarray
    index: np.ndarray  # model state -> game state (-1: not kept)
    inter_src: np.ndarray  # model state of each intermediate
    inter_row: np.ndarray  # row of each intermediate
    inter_of_row: np.ndarray  # row -> game state of its intermediate (-1: direct)


def _reachable(model: ExplicitModel, absorbing: np.ndarray) -> np.ndarray:
    """Model states reachable from the initial ones (absorbing states are not expanded)."""
    n = model.num_states
    seen = np.zeros(n, dtype=bool)
    seen[model.initial] = True
    frontier = np.unique(model.initial)
    rs, es, dst = model.row_start, model.entry_start, model.dst
    while len(frontier):
        nxt: list[np.ndarray] = []
        for s in frontier:
            if absorbing[s]:
                continue
            nxt.append(dst[es[rs[s]] : es[rs[s + 1]]])
        if not nxt:
            break
        cand = np.unique(np.concatenate(nxt))
        cand = cand[~seen[cand]]
        seen[cand] = True
        frontier = cand
    return np.flatnonzero(seen)


def _layout(model: ExplicitModel, kept: np.ndarray, absorbing: np.ndarray) -> _Layout:
    """Which rows go through an intermediate random state (see the module docstring)."""
    n = model.num_states
    rs, es = model.row_start, model.entry_start
    nrows = len(model.row_name)
    dirac = (es[1:] - es[:-1]) == 1
    row_state = np.repeat(np.arange(n), np.diff(rs))
    dirac = dirac | absorbing[row_state]
    index = np.full(n, -1, dtype=np.int64)
    index[kept] = np.arange(len(kept))
    through = np.zeros(nrows, dtype=bool)
    if model.kind == "dtmc":
        pass  # a DTMC's states are random themselves
    elif model.obs is None:
        through = ~dirac
        through[~np.isin(row_state, kept)] = False
    else:
        # Per (observation, choice index): through an intermediate if any state of the
        # observation has that choice probabilistic.
        local = np.arange(nrows) - rs[row_state]
        keep_row = index[row_state] >= 0
        obs_row = model.obs[row_state]
        width = int(local.max(initial=0)) + 1
        key = obs_row.astype(np.int64) * width + local
        prob_keys = np.unique(key[keep_row & ~dirac])
        through = np.isin(key, prob_keys) & keep_row
    rows = np.flatnonzero(through)
    inter_of_row = np.full(nrows, -1, dtype=np.int64)
    inter_of_row[rows] = len(kept) + np.arange(len(rows))
    return _Layout(kept, index, row_state[rows], rows, inter_of_row)


def _names_check(model: ExplicitModel) -> None:
    """A POMDP's states of one observation must have the same choices (a canonic POMDP)."""
    if model.obs is None or model.kind != "pomdp":
        return
    seen: dict[int, tuple[int, tuple[str, ...]]] = {}
    for s in range(model.num_states):
        names = tuple(model.row_name[model.row_start[s] : model.row_start[s + 1]])
        o = int(model.obs[s])
        if o not in seen:
            seen[o] = (s, names)
        elif seen[o][1] != names:
            t = seen[o][0]
            raise ModelError(
                f"{model.source}: the POMDP is not canonic: states {model.state_name(t)} and "
                f"{model.state_name(s)} have observation {o} but choices "
                f"{list(seen[o][1])} and {list(names)}; make it canonic with "
                "stormpy.pomdp.make_canonic(model) (from_storm does so for files)"
            )


def game_of_model(
    model: ExplicitModel,
    prop: StormProperty | str,
    *,
    sensors: Sequence[str] = (),
    max_states: int | None = None,
) -> Game:
    """The Büchi game of ``model`` for the qualitative question "``prop`` = 1?".

    A reachability, until or invariance property whose operands are state formulas
    (``F b``, ``a U b``, ``G a``) becomes an explicit game: the states satisfying ``b`` are
    made absorbing and accepting, those satisfying neither ``a`` nor ``b`` absorbing and
    doomed (``G a``: the states outside ``a`` doomed, the others accepting). Any other LTL
    formula is translated by Spot into a deterministic Büchi automaton and the game is the
    product of the model's arena with it (:func:`sensynth.product`).

    Args:
        model: The model.
        prop: The property (Storm's syntax) or a parsed one.
        sensors: Labels to sense: each becomes a sensing action (named by the label) that
            reveals whether the label holds, enabled everywhere.
        max_states: Budget on product states (LTL properties).

    Raises:
        SpecError: An unknown label, an unsupported property (see :func:`parse_property`).
        ModelError: A POMDP that is not canonic.
    """
    p = parse_property(prop) if isinstance(prop, str) else prop
    who = p.quantifier(model.kind)
    if model.kind == "pomdp":
        _names_check(model)
    names = proposition_names(list(model.labels))
    f = p.formula
    for lab in f.labels():
        if lab not in model.labels:
            known = ", ".join(f'"{x}"' for x in sorted(model.labels)) or "none"
            raise SpecError(
                f"{model.source}: property {p.text!r}: unknown label {lab!r} (labels: {known})"
            )
    sensor_labels = []
    for s in sensors:
        if not isinstance(s, str):
            raise InvalidArgumentError(f"sensors: expected label names, got {s!r}")
        sensor_labels.append(_label_of(model, names, s, "sensors"))
    n = model.num_states
    direct = f.op in ("U", "F", "G") and all(a.is_state for a in f.args)
    absorbing = np.zeros(n, dtype=bool)
    accepting = doomed = None
    if direct:
        if f.op == "G":
            safe = f.args[0].mask(model.labels, n)
            doomed = ~safe
            accepting = safe
            absorbing = doomed
        else:
            a = f.args[0].mask(model.labels, n) if f.op == "U" else np.ones(n, dtype=bool)
            b = f.args[-1].mask(model.labels, n)
            accepting = b
            doomed = ~a & ~b
            absorbing = b | doomed
    kept = _reachable(model, absorbing)
    lay = _layout(model, kept, absorbing)
    if not direct and f.has_next() and len(lay.inter_src):
        raise SpecError(
            f"{model.source}: property {p.text!r}: X (next) is not supported on a model with "
            "probabilistic choices: each probabilistic step takes two steps of the game"
        )
    arrays = _arrays(model, lay, absorbing, who)
    game_state_of = np.concatenate([kept, lay.inter_src])  # model state each game state copies
    masks = {names[lab]: m[game_state_of] for lab, m in model.labels.items()}
    sens = [Sensor(lab, model.labels[lab][game_state_of]) for lab in sensor_labels]
    if direct:
        assert accepting is not None and doomed is not None
        return Game.explicit(
            **arrays,
            accepting=accepting[game_state_of],
            doomed=doomed[game_state_of],
            predicates=masks,
            sensors=sens,
        )
    props = list(masks)
    arena = Arena.from_arrays(**arrays, props=props, labels=masks, sensors=sens)
    return product(arena, f.ltl(names), max_states=max_states)


def _arrays(model: ExplicitModel, lay: _Layout, absorbing: np.ndarray, who: str) -> dict[str, Any]:
    """owner, src, action, dst, prob, obs, initial, names of the game of :func:`game_of_model`."""
    rs, es, dst, pr = model.row_start, model.entry_start, model.dst, model.prob
    kept, index = lay.kept, lay.index
    n_kept, n_inter = len(kept), len(lay.inter_src)
    chooser = Player.ENVIRONMENT if who == "adversary" else Player.SYSTEM
    owner = np.full(n_kept + n_inter, int(Player.RANDOM), dtype=np.int64)
    if model.kind != "dtmc":
        owner[:n_kept] = int(chooser)
    src: list[int] = []
    act: list[str] = []
    dsts: list[int] = []
    prob: list[float] = []
    outcome = [f"o{k}" for k in range(int(np.diff(es).max(initial=1)))]
    nan = math.nan

    def distribution(g: int, r: int, s: int) -> None:
        lo, hi = es[r], es[r + 1]
        if absorbing[s]:
            src.append(g)
            act.append(outcome[0])
            dsts.append(int(index[s]))
            prob.append(1.0)
            return
        for k in range(hi - lo):
            src.append(g)
            act.append(outcome[k])
            dsts.append(int(index[dst[lo + k]]))
            prob.append(float(pr[lo + k]))

    for g, s in enumerate(kept):
        if model.kind == "dtmc":
            for r in range(rs[s], rs[s + 1]):
                distribution(g, r, int(s))
            continue
        for r in range(rs[s], rs[s + 1]):
            src.append(g)
            act.append(model.row_name[r])
            prob.append(nan)
            i = lay.inter_of_row[r]
            if i >= 0:
                dsts.append(int(i))
            elif absorbing[s]:
                dsts.append(g)
            else:
                dsts.append(int(index[dst[es[r]]]))
    for i, (s, r) in enumerate(zip(lay.inter_src, lay.inter_row)):
        distribution(n_kept + i, int(r), int(s))
    chooser_actions = sorted({model.row_name[r] for s in kept for r in range(rs[s], rs[s + 1])})
    if model.kind == "dtmc":
        chooser_actions = []
    used_outcomes = outcome[: max(1, int(np.diff(es).max(initial=1)))]
    sys_actions = chooser_actions if chooser == Player.SYSTEM else []
    env_actions = list(used_outcomes)
    if chooser == Player.ENVIRONMENT:
        env_actions += [a for a in chooser_actions if a not in set(used_outcomes)]
    obs = None
    if model.obs is not None:
        o = model.obs.astype(np.int64)
        local = lay.inter_row - rs[lay.inter_src]
        width = int(local.max(initial=0)) + 1
        key = o[lay.inter_src] * width + local
        _, inter_obs = np.unique(key, return_inverse=True)
        base = int(o.max(initial=-1)) + 1
        obs = np.concatenate([o[kept], base + inter_obs.astype(np.int64)])
    names = [model.state_name(int(s)) for s in kept] + [
        f"{model.state_name(int(s))}:{model.row_name[int(r)]}"
        for s, r in zip(lay.inter_src, lay.inter_row)
    ]
    return {
        "owner": owner,
        "src": np.asarray(src, dtype=np.int64),
        "action": np.asarray(act, dtype=object),
        "dst": np.asarray(dsts, dtype=np.int64),
        "prob": np.asarray(prob, dtype=np.float64),
        "sys_actions": sys_actions,
        "env_actions": env_actions,
        "initial": index[np.unique(model.initial)],
        "obs": obs,
        "state_names": names,
    }


# --------------------------------------------------------------------------------------------
# Storm's models


def parse_constants(constants: str | Mapping[str, Any] | None) -> dict[str, str]:
    """Constants as Storm's command line gives them (``"N=6,RADIUS=2"``) or a dict -> name: text.

    Raises:
        InvalidArgumentError: A malformed definition, or one constant given twice.
    """
    if constants is None:
        return {}
    out: dict[str, str] = {}
    if isinstance(constants, str):
        for part in constants.split(","):
            if not part.strip():
                continue
            name, eq, value = part.partition("=")
            name, value = name.strip(), value.strip()
            if not eq or not re.match(r"^[A-Za-z_][A-Za-z0-9_]*$", name) or not value:
                raise InvalidArgumentError(
                    f"constants: {part.strip()!r} is not a definition NAME=VALUE "
                    "(give them as 'N=6,RADIUS=2')"
                )
            if name in out:
                raise InvalidArgumentError(f"constants: {name} is given twice")
            out[name] = value
        return out
    if isinstance(constants, Mapping):
        for name, value in constants.items():
            if not isinstance(name, str) or not re.match(r"^[A-Za-z_][A-Za-z0-9_]*$", name):
                raise InvalidArgumentError(f"constants: {name!r} is not a constant name")
            if isinstance(value, bool):
                out[name] = "true" if value else "false"
            elif isinstance(value, (int, float, np.integer, np.floating)):
                if isinstance(value, (float, np.floating)) and not math.isfinite(value):
                    raise InvalidArgumentError(f"constants: {name}={value} is not finite")
                out[name] = repr(value.item() if isinstance(value, np.generic) else value)
            elif isinstance(value, str) and value.strip():
                out[name] = value.strip()
            else:
                raise InvalidArgumentError(
                    f"constants: {name}: expected a number, a bool or an expression, got {value!r}"
                )
        return out
    raise InvalidArgumentError(
        f"constants: expected 'N=6,RADIUS=2' or a dict, got {type(constants).__name__}"
    )


def _instantiate(sp: Any, program: Any, consts: dict[str, str], where: str) -> Any:
    """``program`` (PRISM or JANI) with its undefined constants defined by ``consts``."""
    declared = {c.name: c for c in program.constants}
    unknown = [c for c in consts if c not in declared]
    if unknown:
        undefined = sorted(c.name for c in program.constants if not c.defined)
        raise InvalidArgumentError(
            f"{where}: unknown constant {unknown[0]} (the model's undefined constants: "
            f"{', '.join(undefined) or 'none'})"
        )
    defined = [c for c in consts if declared[c].defined]
    if defined:
        raise InvalidArgumentError(
            f"{where}: constant {defined[0]} is defined in the model already"
        )
    missing = [c.name for c in program.constants if not c.defined and c.name not in consts]
    if missing:
        plural = "s" if len(missing) > 1 else ""
        raise InvalidArgumentError(
            f"{where}: missing constant{plural} {', '.join(missing)} (give constants="
            f"'{','.join(m + '=...' for m in missing)}')"
        )
    if not consts:
        return program
    text = ",".join(f"{k}={v}" for k, v in consts.items())
    try:
        return sp.instantiate_constants(program, text)[0]
    except RuntimeError as e:
        raise InvalidArgumentError(f"{where}: constants {text!r}: {_storm_message(e)}") from None


def _file_error(path: Path, e: BaseException) -> FormatError:
    msg = _storm_message(e)
    m = re.search(r"[Pp]arsing error (?:in line|at) (\d+)(?::(\d+))?:?\s*(.*)", msg)
    if m:
        col = f", column {m.group(2)}" if m.group(2) else ""
        rest = m.group(3).strip() or "syntax error"
        return FormatError(f"{path}: line {m.group(1)}{col}: {rest}")
    return FormatError(f"{path}: {msg}")


def load_storm_model(
    source: Any, *, constants: str | Mapping[str, Any] | None = None
) -> tuple[Any, list[Any]]:
    """The stormpy sparse model of a file (or the model itself), and the file's properties.

    A PRISM or JANI file is built with all its labels and choice labels, its constants
    instantiated; a POMDP is made canonic (``stormpy.pomdp.make_canonic``). A DRN file is read
    as it is. JANI files carry properties; the others none.

    Raises:
        MissingDependencyError: stormpy is not installed.
        FormatError: A missing or malformed file (with the line Storm reports).
        InvalidArgumentError: A missing, unknown or already defined constant.
        ModelError: A model type sensynth does not read (CTMC, Markov automaton, game).
    """
    sp = stormpy_module()
    if not isinstance(source, (str, Path)):
        if constants:
            raise InvalidArgumentError("constants: a built model has no constants to define")
        return source, []
    path = Path(source)
    if not path.is_file():
        raise FormatError(f"{path}: not found" if not path.exists() else f"{path}: not a file")
    suffix = path.suffix.lower()
    consts = parse_constants(constants)
    with quiet_storm(sp):
        props: list[Any] = []
        try:
            if suffix in DRN_SUFFIXES:
                if consts:
                    raise InvalidArgumentError(f"{path}: a DRN file has no constants to define")
                options = sp.io.DirectEncodingParserOptions()
                options.build_choice_labeling = True  # the actions' names
                return _canonic(sp, sp.build_model_from_drn(str(path), options=options), path), []
            if suffix in JANI_SUFFIXES:
                program, props = sp.parse_jani_model(str(path))
            elif suffix in PRISM_SUFFIXES:
                program = sp.parse_prism_program(str(path), prism_compatibility=True)
            else:
                raise FormatError(
                    f"{path}: unknown model format {suffix or '(no suffix)'} (PRISM .nm/.prism, "
                    "JANI .jani, DRN .drn)"
                )
        except RuntimeError as e:
            raise _file_error(path, e) from None
        if suffix not in JANI_SUFFIXES:
            _check_prism_type(sp, program, path)
        program = _instantiate(sp, program, consts, str(path))
        options = sp.BuilderOptions()
        options.set_build_all_labels()
        options.set_build_choice_labels()
        try:
            model = sp.build_model(program, options=options)
        except RuntimeError as e:
            raise ModelError(f"{path}: Storm cannot build the model: {_storm_message(e)}") from None
        model = _canonic(sp, model, path)
    return model, list(props)


def _canonic(sp: Any, model: Any, path: Path) -> Any:
    """A POMDP made canonic (Storm orders each observation's choices alike)."""
    if not model.is_partially_observable:
        return model
    try:
        return sp.pomdp.make_canonic(model)
    except RuntimeError as e:
        raise ModelError(
            f"{path}: the POMDP cannot be made canonic (the states of an observation must "
            f"offer the same actions): {_storm_message(e)}"
        ) from None


def _check_prism_type(sp: Any, program: Any, path: Path) -> None:
    kind = str(program.model_type).split(".")[-1].upper()
    if kind not in ("DTMC", "MDP", "POMDP"):
        raise ModelError(
            f"{path}: a {kind} is not supported (sensynth reads DTMCs, MDPs and POMDPs)"
        )


def explicit_model(model: Any, *, source: str = "model") -> ExplicitModel:
    """The :class:`ExplicitModel` of a stormpy sparse DTMC, MDP or POMDP.

    Raises:
        ModelError: Another model type, or a model with parameters or intervals.
    """
    stormpy_module()  # a model object without stormpy is no model: say what to install

    def flag(name: str) -> bool:
        v = getattr(model, name, False)
        return bool(v() if callable(v) else v)

    kind = str(getattr(model, "model_type", "")).split(".")[-1].upper()
    if not flag("is_sparse_model") or kind not in ("DTMC", "MDP", "POMDP"):
        what = kind or type(model).__name__
        raise ModelError(
            f"{source}: a {what} is not supported (sensynth reads sparse DTMCs, MDPs and POMDPs "
            "built by stormpy)"
        )
    if flag("has_parameters") or flag("supports_uncertainty"):
        raise ModelError(f"{source}: parametric and interval models are not supported")
    n = int(model.nr_states)
    tm = model.transition_matrix
    if kind == "DTMC":
        row_start = np.arange(n + 1, dtype=np.int64)
    else:
        row_start = np.asarray(list(model.nondeterministic_choice_indices), dtype=np.int64)
    nrows = int(row_start[-1])
    counts = np.zeros(nrows, dtype=np.int64)
    dst: list[int] = []
    prob: list[float] = []
    for r in range(nrows):
        k = 0
        for e in tm.get_row(r):
            v = float(e.value)
            if v > 0:
                dst.append(int(e.column))
                prob.append(v)
                k += 1
        counts[r] = k
    entry_start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    row_labels: list[list[str]] = [[] for _ in range(nrows)]
    if kind != "DTMC" and model.has_choice_labeling():
        cl = model.choice_labeling
        for lab in sorted(cl.get_labels()):
            for r in _bits(cl.get_choices(lab)):
                row_labels[r].append(lab)
    labels = {}
    for lab in sorted(model.labeling.get_labels()):
        mask = np.zeros(n, dtype=bool)
        mask[list(_bits(model.labeling.get_states(lab)))] = True
        labels[lab] = mask
    obs = np.asarray(list(model.observations), dtype=np.int64) if kind == "POMDP" else None
    row_name = _choice_names(row_start, row_labels, obs)
    return ExplicitModel(
        kind=kind.lower(),
        row_start=row_start,
        row_name=row_name,
        entry_start=entry_start,
        dst=np.asarray(dst, dtype=np.int64),
        prob=np.asarray(prob, dtype=np.float64),
        labels=labels,
        initial=np.asarray(list(model.initial_states), dtype=np.int64),
        obs=obs,
        source=source,
    )


def _bits(bv: Any) -> Iterator[int]:
    """The set bits of a Storm BitVector."""
    size = bv.size()
    i = bv.get_next_set_index(0)
    while i < size:
        yield i
        i = bv.get_next_set_index(i + 1)


def _choice_names(
    row_start: np.ndarray, row_labels: list[list[str]], obs: np.ndarray | None
) -> list[str]:
    """A name per row.

    Its labels (joined by ``+``), or ``#j`` for every choice of a state (of every state of
    its observation, for a POMDP) whose choices are not all labelled with distinct names.
    """
    n = len(row_start) - 1
    named = ["+".join(labs) for labs in row_labels]

    def ok(s: int) -> bool:
        rows = named[row_start[s] : row_start[s + 1]]
        return (
            all(rows)
            and len(set(rows)) == len(rows)
            and not any(re.match(r"^#\d+$", x) for x in rows)
        )

    good = np.array([ok(s) for s in range(n)], dtype=bool)
    if obs is not None and n:
        bad_obs = np.unique(obs[~good])
        good &= ~np.isin(obs, bad_obs)
    out = list(named)
    for s in np.flatnonzero(~good):
        for j, r in enumerate(range(row_start[s], row_start[s + 1])):
            out[r] = f"#{j}"
    return out


def _storm_property_name(p: Any) -> str | None:
    get = getattr(p, "get_name", None)
    return str(get()) if callable(get) else getattr(p, "name", None)


def _property_of(prop: Any, props: list[Any], where: str) -> StormProperty:
    if prop is None:
        if len(props) == 1:
            text = str(props[0].get_raw_formula())
            return parse_property(text, where=f"{where}: property")
        if props:
            names = ", ".join(repr(_storm_property_name(p)) for p in props)
            raise InvalidArgumentError(
                f"{where}: the file has properties {names}; choose one (property=NAME)"
            )
        raise InvalidArgumentError(
            f"{where}: no property given (e.g. property='Pmax=? [F \"goal\"]')"
        )
    if isinstance(prop, StormProperty):
        return prop
    if isinstance(prop, str):
        for p in props:  # a JANI property by name
            if _storm_property_name(p) == prop:
                return parse_property(str(p.get_raw_formula()), where=f"{where}: property")
        return parse_property(prop)
    if hasattr(prop, "get_raw_formula"):
        return parse_property(str(prop.get_raw_formula()), where=f"{where}: property")
    raise InvalidArgumentError(f"property: expected a string, got {type(prop).__name__}")


def from_storm(
    source: Any,
    *,
    constants: str | Mapping[str, Any] | None = None,
    property: Any = None,  # noqa: A002 - the issue's name for it
    sensors: Sequence[str] = (),
    max_states: int | None = None,
) -> Game:
    """The Büchi game of a Storm model for the qualitative question "property = 1?".

    Args:
        source: A PRISM (``.nm``, ``.prism``), JANI (``.jani``) or DRN (``.drn``) file, or a
            sparse DTMC, MDP or POMDP built by stormpy (a POMDP must be canonic).
        constants: The model's undefined constants, as Storm's command line gives them
            (``"N=6,RADIUS=2"``) or a dict.
        property: A property in Storm's syntax (see :func:`parse_property`), e.g.
            ``'Pmax=? ["notbad" U "goal"]'`` or ``'Pmax=? [GF "a" & G !"b"]'``; for a JANI
            file, optionally the name of one of its properties (its only one by default).
        sensors: Labels to sense (the paper's Γ): each becomes a sensing action named by the
            label that reveals whether it holds, enabled everywhere.
        max_states: Budget on the product's states (LTL properties).

    Returns:
        The game: ``sensynth.solve`` gives its (almost-sure) solution, ``solve_exact`` decides
        it under partial observation, ``verify`` checks a controller in closed loop.

    Raises:
        MissingDependencyError: stormpy is not installed.
        FormatError: A missing or malformed file.
        InvalidArgumentError: A missing or unknown constant, no property.
        SpecError: An unsupported property, an unknown label.
        ModelError: An unsupported model type, a POMDP that is not canonic.
    """
    model, props = load_storm_model(source, constants=constants)
    where = str(source) if isinstance(source, (str, Path)) else "model"
    p = _property_of(property, props, where)
    em = explicit_model(model, source=where)
    return game_of_model(em, p, sensors=sensors, max_states=max_states)


__all__ = [
    "ExplicitModel",
    "Formula",
    "INSTALL_HINT",
    "MissingDependencyError",
    "StormProperty",
    "explicit_model",
    "from_storm",
    "game_of_model",
    "load_storm_model",
    "parse_constants",
    "parse_property",
    "proposition_names",
    "stormpy_module",
]
