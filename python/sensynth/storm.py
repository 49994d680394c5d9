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

from .errors import (
    BudgetError,
    FormatError,
    InvalidArgumentError,
    ModelError,
    SensynthError,
    SpecError,
)
from .game import Arena, Game, Player, Sensor, product
from .io import suffixes_of

#: What to install when stormpy is missing.
INSTALL_HINT = "pip install 'sensynth[storm]'"
#: File suffixes read by :func:`from_storm` (from the one list, :data:`sensynth.io.MODEL_FORMATS`).
PRISM_SUFFIXES = tuple(suffixes_of("prism"))
JANI_SUFFIXES = tuple(suffixes_of("jani"))
DRN_SUFFIXES = tuple(suffixes_of("drn"))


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

    ``op`` is one of ``label``, ``expr`` (an expression over the program's variables, as in
    ``F correct=1``), ``const``, ``!``, ``&``, ``|``, ``U``, ``F``, ``G``, ``X``; ``value`` is
    the label name, the expression's text or the constant.
    """

    op: str
    args: tuple[Formula, ...] = ()
    value: Any = None

    @property
    def is_state(self) -> bool:
        """Is it a state formula (a Boolean combination of labels)?"""
        return self.op in ("label", "expr", "const") or (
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

    def expressions(self) -> list[str]:
        """The expression atoms it holds (their text), in order of first appearance."""
        out: list[str] = []
        stack = [self]
        while stack:
            f = stack.pop()
            if f.op == "expr" and f.value not in out:
                out.append(f.value)
            stack.extend(reversed(f.args))
        return out

    def substitute(self, labels: Mapping[str, str]) -> Formula:
        """The formula with each expression atom replaced by the label ``labels[text]``."""
        if self.op == "expr":
            return Formula("label", value=labels[self.value])
        if not self.args:
            return self
        return Formula(self.op, tuple(a.substitute(labels) for a in self.args), self.value)

    def has_next(self) -> bool:
        """Does it use the next operator ``X``?"""
        return self.op == "X" or any(a.has_next() for a in self.args)

    def storm(self) -> str:
        """The formula in Storm's syntax, fully parenthesised."""
        if self.op == "label":
            return f'"{self.value}"'
        if self.op == "expr":
            return f"({self.value})"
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
        r"|(?P<id>[A-Za-z_][A-Za-z0-9_]*)|(?P<sym><=>|=>|<=|>=|!=|=\?|[\[\](){}!&|<>=:;,?+\-*/]))"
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


def split_properties(text: str) -> list[tuple[str, int]]:
    """The properties of a Storm property text or file, with the line each starts on.

    As Storm reads them: separated by ``;`` or by line ends (outside brackets), ``//``
    starts a comment to the end of the line, empty entries are skipped.
    """
    out: list[tuple[str, int]] = []
    cur: list[str] = []
    line, start_line, depth, i = 1, 1, 0, 0
    in_str = False

    def flush() -> None:
        piece = "".join(cur).strip()
        if piece:
            out.append((piece, start_line))
        cur.clear()

    while i < len(text):
        ch = text[i]
        if in_str:
            cur.append(ch)
            if ch == "\\" and i + 1 < len(text):
                cur.append(text[i + 1])
                i += 1
            elif ch == '"':
                in_str = False
        elif ch == '"':
            in_str = True
            if not cur:
                start_line = line
            cur.append(ch)
        elif text.startswith("//", i):
            j = text.find("\n", i)
            i = len(text) if j < 0 else j
            continue
        elif ch == ";" or (ch == "\n" and depth == 0):
            flush()
        else:
            if ch in "[(":
                depth += 1
            elif ch in "])":
                depth = max(0, depth - 1)
            if not cur and ch.isspace():
                pass
            else:
                if not cur:
                    start_line = line
                cur.append(ch)
        if ch == "\n":
            line += 1
        i += 1
    flush()
    return out


def read_properties(source: str | Path, *, where: str = "property") -> list[StormProperty]:
    """The properties of a property file (``drone.props``) or of a text holding several.

    ``source`` is read as a file when it names one (as Storm's ``--prop`` does), else taken as
    the text. Each property is parsed by :func:`parse_property` (names kept).

    Raises:
        FormatError: An unreadable file.
        SpecError: A property that does not parse (naming the file and its line), a constant
            definition (give constants with ``constants=``), no property at all.
    """
    text = str(source)
    name = where
    if _is_property_file(source):
        path = Path(source)
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError as e:
            raise FormatError(f"{path}: not a text file (not UTF-8 at byte {e.start})") from None
        except OSError as e:
            raise FormatError(f"{path}: cannot read: {e.strerror or e}") from None
        name = str(path)
    out = []
    for piece, line in split_properties(text):
        at = f"{name}: line {line}: property" if name != where else where
        if re.match(r"^const\b", piece):
            raise SpecError(
                f"{at} {piece!r}: constant definitions in a property file are not read; "
                "give the model's constants with --constants (constants=)"
            )
        out.append(parse_property(piece, where=at))
    if not out:
        raise SpecError(f"{name}: no property in it")
    return out


def _is_property_file(source: Any) -> bool:
    if isinstance(source, Path):
        return True
    if not isinstance(source, str) or "\n" in source or len(source) > 4096 or not source:
        return False
    try:
        return Path(source).is_file()
    except OSError:
        return False


def select_property(
    props: Sequence[StormProperty], select: str | int | None, where: str
) -> StormProperty:
    """One of several properties: by name, by index (0 is the first), or the only one.

    Raises:
        InvalidArgumentError: No choice among several, an unknown name, an index out of range.
    """
    names = [p.name for p in props]
    listing = ", ".join(f"{i}: {n!r}" if n else f"{i}" for i, n in enumerate(names))
    if select is None:
        if len(props) == 1:
            return props[0]
        raise InvalidArgumentError(
            f"{where}: {len(props)} properties ({listing}); choose one by name or index"
        )
    if isinstance(select, str) and select in names:
        return props[names.index(select)]
    index: int | None = None
    if isinstance(select, (int, np.integer)) and not isinstance(select, bool):
        index = int(select)
    elif isinstance(select, str) and re.fullmatch(r"[0-9]+", select.strip()):
        index = int(select)
    if index is not None and 0 <= index < len(props):
        return props[index]
    raise InvalidArgumentError(f"{where}: no property {select!r} (properties: {listing})")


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


#: Symbols that may occur inside an expression atom (``correct=1``, ``x+y<=N``, ``max(a,b)=2``).
_EXPR_SYMS = {"+", "-", "*", "/", "=", "!=", "<", "<=", ">", ">=", "(", ")", ",", "?", ":"}


def _expression(t: _Tokens) -> str:
    """An expression atom over the program's variables, up to ``&``, ``|``, ``U``, ``]``, ``)``.

    Its text is handed to Storm, which parses it against the program (see :func:`from_storm`).
    """
    parts: list[str] = []
    depth = 0
    while True:
        k, s, c = t.peek()
        if k == "end" or k == "str":
            break
        if k == "id" and (s == "U" or s in ("true", "false") and not parts):
            break
        if k == "sym":
            if s not in _EXPR_SYMS or (s == ")" and depth == 0) or (s == ":" and depth == 0):
                break
            depth += {"(": 1, ")": -1}.get(s, 0)
        t.take()
        parts.append(s)
    if depth != 0:
        raise t.error(t.peek()[2], "unbalanced parentheses in an expression")
    return " ".join(parts)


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
        t.i -= 1
        return Formula("expr", value=_expression(t))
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
    max_memory: int | None = None,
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
        max_states: Budget on the game's states: the explicit game's (checked before it is
            built), or the product's (LTL properties).
        max_memory: Budget in bytes on the product's memory (LTL properties; default: 80%
            of physical memory).

    Raises:
        SpecError: An unknown label, an unsupported property (see :func:`parse_property`),
            an expression atom (only a PRISM or JANI program has variables).
        ModelError: A POMDP that is not canonic.
        BudgetError: Over ``max_states``.
    """
    p = parse_property(prop) if isinstance(prop, str) else prop
    who = p.quantifier(model.kind)
    if model.kind == "pomdp":
        _names_check(model)
    names = proposition_names(list(model.labels))
    f = p.formula
    exprs = f.expressions()
    if exprs:
        raise SpecError(
            f"{model.source}: property {p.text!r}: {exprs[0]!r} is an expression over "
            "variables, which only a PRISM or JANI program has (a DRN or Cassandra file, or a "
            'built model, has labels only): write a label in double quotes ("goal")'
        )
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
    num_states = len(kept) + len(lay.inter_src)
    if max_states is not None and num_states > max_states:
        raise BudgetError(
            f"{model.source}: the game has {num_states:,} states ({len(kept):,} of the model, "
            f"{len(lay.inter_src):,} intermediate), over the budget of {max_states:,} "
            "(max_states)"
        )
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
    return product(arena, f.ltl(names), max_states=max_states, max_memory=max_memory)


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


def _format(path: Path) -> str:
    from .io import format_of

    return format_of(path)


def drn_header(path: Path) -> dict[str, Any]:
    """What a DRN file declares and lists: read once, line by line, before Storm reads it.

    Returns ``type``, ``nr_states``, ``nr_choices`` (None when not declared) and ``listed``
    (the number of ``state`` lines) with ``max_id``.

    Raises:
        FormatError: Not a DRN file (no ``@type`` line before ``@model``), a count that is
            not a number.
    """
    head: dict[str, Any] = {"type": None, "nr_states": None, "nr_choices": None}
    listed, max_id, key = 0, -1, None
    in_model = False
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            for n, raw in enumerate(f, 1):
                line = raw.strip()
                if in_model:
                    if line.startswith("state "):
                        parts = line.split()
                        listed += 1
                        if len(parts) > 1 and parts[1].isdecimal() and parts[1].isascii():
                            max_id = max(max_id, int(parts[1]))
                    continue
                if not line or line.startswith("//"):
                    continue
                if line == "@model":
                    in_model = True
                    continue
                if line.startswith("@type:"):
                    head["type"] = line.split(":", 1)[1].strip()
                    key = None
                elif line in ("@nr_states", "@nr_choices"):
                    key = line[1:]
                elif line.startswith("@"):
                    key = None
                elif key is not None:
                    if not (line.isdecimal() and line.isascii()):
                        raise FormatError(
                            f"{path}: line {n}: @{key}: expected a count, got {line!r}"
                        )
                    head[key] = int(line)
                    key = None
    except OSError as e:
        raise FormatError(f"{path}: cannot read: {e.strerror or e}") from None
    if head["type"] is None:
        raise FormatError(f"{path}: not a DRN file (no '@type:' line before '@model')")
    head["listed"] = listed
    head["max_id"] = max_id
    return head


def _read_drn(sp: Any, path: Path) -> Any:
    """A DRN file through Storm, its declared counts checked against what it lists."""
    head = drn_header(path)
    declared = head["nr_states"]
    if declared is not None and head["listed"] != declared:
        raise FormatError(
            f"{path}: @nr_states declares {declared:,} states but the file lists "
            f"{head['listed']:,} ('state' lines)"
        )
    if declared is not None and head["max_id"] >= declared:
        raise FormatError(
            f"{path}: state {head['max_id']} is listed but @nr_states declares {declared:,} "
            f"states (ids 0 to {declared - 1})"
        )
    options = sp.io.DirectEncodingParserOptions()
    # Storm builds choice labels (the actions' names) only when @nr_choices is declared;
    # without it the choices are named by their index (#0, #1, ...), as for unlabelled ones.
    options.build_choice_labeling = head["nr_choices"] is not None
    try:
        model = sp.build_model_from_drn(str(path), options=options)
    except RuntimeError as e:
        raise _file_error(path, e) from None
    return _canonic(sp, model, path)


def _parse_program(sp: Any, path: Path) -> tuple[Any, list[Any]]:
    """A PRISM or JANI file parsed (not built), its model type checked; JANI's properties."""
    fmt = _format(path)
    props: list[Any] = []
    try:
        if fmt == "jani":
            program, props = sp.parse_jani_model(str(path))
        else:
            program = sp.parse_prism_program(str(path), prism_compatibility=True)
    except RuntimeError as e:
        raise _file_error(path, e) from None
    if fmt != "jani":
        _check_prism_type(sp, program, path)
    return program, list(props)


def _expression_labels(
    sp: Any, program: Any, expressions: Sequence[str], where: str
) -> tuple[list[Any], dict[str, str]]:
    """Storm's formulas that make its builder label each expression, and the labels' names.

    Storm labels the states satisfying an atomic expression of a formula it is asked to
    preserve, under the expression's own printed form (``(correct = 1)``).
    """
    formulas: list[Any] = []
    names: dict[str, str] = {}
    for text in expressions:
        try:
            prop = sp.parse_properties(f"P=? [F {text}]", program)[0]
        except RuntimeError as e:
            raise SpecError(
                f"{where}: property: {text!r} is not an expression over the model's variables "
                f"and constants (Storm: {_storm_message(e)})"
            ) from None
        formula = prop.get_raw_formula()
        names[text] = str(formula.subformula.subformula)
        formulas.append(formula)
    return formulas, names


def _build_program(sp: Any, program: Any, path: Path, formulas: Sequence[Any] = ()) -> Any:
    """Build a PRISM or JANI program with every label, choice label and state valuation.

    Building the state valuations makes Storm refuse a value outside its variable's range
    (an update ``x' = x + 1`` at the top of ``[0..2]``) instead of building a state with it.
    Storm's full exploration checks (``set_exploration_checks``) would catch that too, but
    they also refuse the field's own models whose probabilities sum to 1 only in exact
    arithmetic (fifteen times 1/15 in doubles: the ATVA'20 grid family), which Storm's
    command line builds.
    """
    if formulas:
        # One formula would also make its targets terminal (Storm's BuilderOptions does so
        # for a single formula), changing the model for LTL; two copies keep it whole.
        options = sp.BuilderOptions([*formulas, *formulas[:1]])
    else:
        options = sp.BuilderOptions()
    options.set_build_all_labels()
    options.set_build_choice_labels()
    options.set_build_state_valuations()
    try:
        model = sp.build_model(program, options=options)
    except RuntimeError as e:
        raise ModelError(f"{path}: Storm cannot build the model: {_storm_message(e)}") from None
    return _canonic(sp, model, path)


def _check_path(path: Path) -> None:
    if not path.is_file():
        raise FormatError(f"{path}: not found" if not path.exists() else f"{path}: not a file")
    fmt = _format(path)
    if fmt not in ("prism", "jani", "drn"):
        suffix = path.suffix or "(no suffix)"
        raise FormatError(
            f"{path}: unknown model format {suffix} (Storm's files: "
            f"{', '.join(suffixes_of('prism', 'jani', 'drn'))})"
        )


def load_storm_model(
    source: Any, *, constants: str | Mapping[str, Any] | None = None
) -> tuple[Any, list[Any]]:
    """The stormpy sparse model of a file (or the model itself), and the file's properties.

    A PRISM or JANI file is built with all its labels, choice labels and state valuations,
    its constants instantiated and exploration checks on; a POMDP is made canonic
    (``stormpy.pomdp.make_canonic``). A DRN file is read as it is, after its declared state
    count is checked against the states it lists. JANI files carry properties; the others
    none.

    Raises:
        MissingDependencyError: stormpy is not installed.
        FormatError: A missing or malformed file (with the line Storm reports).
        InvalidArgumentError: A missing, unknown or already defined constant.
        ModelError: A model type sensynth does not read (CTMC, Markov automaton, game), an
            update out of its variable's range.
    """
    sp = stormpy_module()
    if not isinstance(source, (str, Path)):
        if constants:
            raise InvalidArgumentError("constants: a built model has no constants to define")
        return source, []
    path = Path(source)
    _check_path(path)
    consts = parse_constants(constants)
    with quiet_storm(sp):
        if _format(path) == "drn":
            if consts:
                raise InvalidArgumentError(f"{path}: a DRN file has no constants to define")
            return _read_drn(sp, path), []
        program, props = _parse_program(sp, path)
        program = _instantiate(sp, program, consts, str(path))
        return _build_program(sp, program, path), props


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


#: Model types of PRISM's language, by the keyword that starts a program.
_PRISM_KINDS = {
    "dtmc": "DTMC",
    "probabilistic": "DTMC",
    "mdp": "MDP",
    "nondeterministic": "MDP",
    "ctmc": "CTMC",
    "stochastic": "CTMC",
    "ctmdp": "CTMDP",
    "ma": "MA (Markov automaton)",
    "pomdp": "POMDP",
    "pta": "PTA (probabilistic timed automaton)",
    "popta": "POPTA",
    "smg": "SMG (stochastic multi-player game)",
    "csg": "CSG (concurrent stochastic game)",
    "tsg": "TSG",
}


def _check_prism_type(sp: Any, program: Any, path: Path) -> None:
    try:
        kind = str(program.model_type).split(".")[-1].upper()
    except ValueError:
        # stormpy's enum lacks some of Storm's types (an SMG is "8 is not a valid
        # PrismModelType"): name it from the program's text.
        kind = "game"
        try:
            text = path.read_text(encoding="utf-8", errors="replace")
            text = re.sub(r"//[^\n]*", "", text)
            m = re.search(r"\b(" + "|".join(_PRISM_KINDS) + r")\b", text)
            if m:
                kind = _PRISM_KINDS[m.group(1)]
        except OSError:  # pragma: no cover - it was just parsed
            pass
    if kind not in ("DTMC", "MDP", "POMDP"):
        raise ModelError(
            f"{path}: model type {kind} is not supported (sensynth reads DTMCs, MDPs and POMDPs)"
        )


#: Bytes per transition and per state that the conversion of a Storm model into a game takes
#: (Python lists while reading, the state names, then the game's arrays): the peak measured
#: with tracemalloc was 750 bytes per transition on drone4-2 and 360 on samplerocks08
#: (ATVA'20), names included.
BYTES_PER_TRANSITION = 500
BYTES_PER_STATE = 1000


def physical_memory_budget() -> int | None:
    """80% of physical memory in bytes (the games' default budget), if the system says."""
    from .game import default_memory_budget

    return default_memory_budget()


def check_model_memory(
    num_states: int, num_transitions: int, max_memory: int | None, where: str
) -> None:
    """Refuse a model whose conversion would exceed the memory budget, before converting.

    Raises:
        BudgetError: The estimate is over ``max_memory`` (default: 80% of physical memory).
    """
    budget = physical_memory_budget() if max_memory is None else int(max_memory)
    if budget is None:
        return
    need = num_states * BYTES_PER_STATE + num_transitions * BYTES_PER_TRANSITION
    if need > budget:
        raise BudgetError(
            f"{where}: the model has {num_states:,} states and {num_transitions:,} transitions; "
            f"reading it needs about {_size(need)}, over the memory budget of {_size(budget)}"
        )


def _size(n: float) -> str:
    """A byte count for people: ``1.5 GiB``, ``320 MiB``, ``12 KiB``, ``80 bytes``."""
    for unit, k in (("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= k:
            return f"{n / k:.3g} {unit}"
    return f"{int(n)} bytes"


def _valuation_names(model: Any) -> list[str] | None:
    """A name per state from its PRISM variable values (``x=3, y=1``), if Storm kept them."""
    has = getattr(model, "has_state_valuations", None)
    if not callable(has) or not has():
        return None
    sv = model.state_valuations
    n = int(model.nr_states)
    raw = [sv.to_string(s, pretty=False).strip("[]").split("\t") for s in range(n)]
    if not raw:
        return []
    width = len(raw[0])
    # The names come from the pretty form of the first states (one call per state more only
    # until every position is named). Storm prints a true Boolean as an empty token there: its
    # name comes from a state where it is false ("!name"), else from the variables that no
    # other position names.
    names: list[str | None] = [None] * width
    for s in range(n):
        for j, tok in enumerate(sv.to_string(s).strip("[]").split("\t")[:width]):
            tok = tok.lstrip("& ").strip()
            if names[j] is None and tok:
                names[j] = tok.lstrip("!").split("=")[0]
        if all(x is not None for x in names):
            break
    if any(x is None for x in names):
        known = {x for x in names if x is not None}
        rest = sorted(v.name for v in sv.get_all_variables() if v.name not in known)
        for j in range(width):
            if names[j] is None and rest:
                names[j] = rest.pop(0)
    out = []
    for s in range(n):
        parts = []
        for j, value in enumerate(raw[s][:width]):
            name = names[j] or f"v{j}"
            if value == "true":
                parts.append(name)
            elif value == "false":
                parts.append(f"!{name}")
            else:
                parts.append(f"{name}={value}")
        out.append(", ".join(parts))
    return out


def explicit_model(
    model: Any, *, source: str = "model", max_memory: int | None = None
) -> ExplicitModel:
    """The :class:`ExplicitModel` of a stormpy sparse DTMC, MDP or POMDP.

    States are named by their variable values (``x=3, y=1``) where Storm kept them (a PRISM
    or JANI program), else ``s0``, ``s1``, ...

    Raises:
        ModelError: Another model type, or a model with parameters or intervals.
        BudgetError: The conversion would need more than ``max_memory`` bytes (default: 80%
            of physical memory), refused before it starts.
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
    check_model_memory(n, int(model.nr_transitions), max_memory, source)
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
    if kind != "DTMC":
        empty = np.flatnonzero(np.diff(row_start) == 0)
        if len(empty):
            raise ModelError(
                f"{source}: state {int(empty[0])} has no choice (a deadlock; {len(empty):,} "
                "such states): every state of an MDP or POMDP needs one"
            )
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
        state_names=_valuation_names(model),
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


def _property_of(
    prop: Any, props: list[Any], where: str, select: str | int | None = None
) -> StormProperty:
    """The property asked for: given (text, file, parsed), else the model file's own."""
    if prop is None:
        if not props:
            raise InvalidArgumentError(
                f"{where}: no property given (e.g. property='Pmax=? [F \"goal\"]', or a "
                "property file)"
            )
        parsed = [
            parse_property(
                (f'"{_storm_property_name(p)}": ' if _storm_property_name(p) else "")
                + str(p.get_raw_formula()),
                where=f"{where}: property",
            )
            for p in props
        ]
        return select_property(parsed, select, f"{where}: the file's properties")
    if isinstance(prop, StormProperty):
        if select is not None:
            raise InvalidArgumentError(f"{where}: select: the property is given already")
        return prop
    if isinstance(prop, str) and select is None:
        for p in props:  # a JANI property by name
            if _storm_property_name(p) == prop:
                return parse_property(str(p.get_raw_formula()), where=f"{where}: property")
    if isinstance(prop, (str, Path)):
        many = read_properties(prop)
        return select_property(many, select, f"property {str(prop)!r}")
    if hasattr(prop, "get_raw_formula"):
        return parse_property(str(prop.get_raw_formula()), where=f"{where}: property")
    raise InvalidArgumentError(f"property: expected a string, got {type(prop).__name__}")


def from_storm(
    source: Any,
    *,
    constants: str | Mapping[str, Any] | None = None,
    property: Any = None,  # noqa: A002 - the issue's name for it
    select: str | int | None = None,
    sensors: Sequence[str] = (),
    max_states: int | None = None,
    max_memory: int | None = None,
) -> Game:
    """The Büchi game of a Storm model for the qualitative question "property = 1?".

    Args:
        source: A PRISM (``.nm``, ``.pm``, ``.prism``, ...), JANI (``.jani``) or DRN
            (``.drn``) file, or a sparse DTMC, MDP or POMDP built by stormpy (a POMDP must be
            canonic).
        constants: The model's undefined constants, as Storm's command line gives them
            (``"N=6,RADIUS=2"``) or a dict.
        property: A property in Storm's syntax (see :func:`parse_property`), e.g.
            ``'Pmax=? ["notbad" U "goal"]'`` or ``'Pmax=? [F correct=1]'`` (expressions over
            the program's variables, PRISM and JANI only); a property file or a text of
            several (``;``, ``//`` comments, ``"name": ...``, as Storm reads them, see
            :func:`read_properties`); for a JANI file, optionally the name of one of its
            properties (its only one by default).
        select: Which of several properties: its name or its index (0 is the first).
        sensors: Labels to sense (the paper's Γ): each becomes a sensing action named by the
            label that reveals whether it holds, enabled everywhere.
        max_states: Budget on the game's states (checked for every property, before the
            game is built).
        max_memory: Budget in bytes on reading the model (default: 80% of physical
            memory); checked once Storm has built it, before sensynth converts it. Storm's
            own build is not bounded.

    Returns:
        The game: ``sensynth.solve`` gives its (almost-sure) solution, ``solve_exact`` decides
        it under partial observation, ``verify`` checks a controller in closed loop.

    Raises:
        MissingDependencyError: stormpy is not installed.
        FormatError: A missing or malformed file.
        InvalidArgumentError: A missing or unknown constant, no property, an unknown
            property name or index.
        SpecError: An unsupported property, an unknown label or variable.
        ModelError: An unsupported model type, a POMDP that is not canonic, an update out of
            its variable's range.
        BudgetError: Over ``max_states`` or ``max_memory``.
    """
    where = str(source) if isinstance(source, (str, Path)) else "model"
    if isinstance(source, (str, Path)) and _format(Path(source)) in ("prism", "jani"):
        sp = stormpy_module()
        path = Path(source)
        _check_path(path)
        consts = parse_constants(constants)
        with quiet_storm(sp):
            program, props = _parse_program(sp, path)
            program = _instantiate(sp, program, consts, str(path))
            p = _property_of(property, props, where, select)
            formulas, labels = _expression_labels(sp, program, p.formula.expressions(), where)
            model = _build_program(sp, program, path, formulas)
        if labels:
            missing = [e for e, lab in labels.items() if lab not in model.labeling.get_labels()]
            if missing:  # pragma: no cover - Storm labels every preserved expression
                raise SpecError(f"{where}: property: Storm did not label {missing[0]!r}")
            p = StormProperty(
                text=p.text,
                name=p.name,
                operator=p.operator,
                query=p.query,
                formula=p.formula.substitute(labels),
            )
    else:
        model, props = load_storm_model(source, constants=constants)
        p = _property_of(property, props, where, select)
    em = explicit_model(model, source=where, max_memory=max_memory)
    return game_of_model(em, p, sensors=sensors, max_states=max_states, max_memory=max_memory)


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
    "read_properties",
    "select_property",
    "split_properties",
    "stormpy_module",
]
