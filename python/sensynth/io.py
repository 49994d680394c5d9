"""The sensynth JSON game format (see ``docs/formats.md``): reading, writing, its schema.

A file is either an explicit Büchi game (``"kind": "game"``, states carry ``accepting``) or an
arena with a specification (``"kind": "arena"``, states carry ``labels`` and the file has
``"spec"`` (LTL) or ``"hoa"``), from which the product is built. Files are written atomically.

The schema is declared once, as pydantic models (``_GameDoc``, ``_ArenaDoc`` and their parts):
unknown keys are errors with a did-you-mean, types are exact (no float or boolean for an
integer, a name is a string, ``null`` is no value), ids are in range. A file is read in stages:

1. bytes → UTF-8 text → JSON document (a duplicate key, ``NaN`` or a number too long to read
   is an error);
2. the header (``format``, ``version``, ``kind``), so that another file is named as such;
3. the schema of its kind, state ids checked against the number of states;
4. the model, built and checked by the core (its one owner), then the product for an arena.

Every error is one line. The schema's are :class:`FormatError`,
``file:line: json.path: what is wrong`` (the line is found by reading the text for the key,
best effort; a missing key points at the object that lacks it); the model's are the core's
:class:`ModelError`, the specification's :class:`SpecError` and budgets :class:`BudgetError`,
each prefixed with the file name.
"""

import difflib
import json
import os
import re
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    PlainValidator,
    StrictBool,
    StrictFloat,
    StrictInt,
    StrictStr,
    ValidationError,
    with_config,
)
from pydantic_core import ErrorDetails, PydanticCustomError
from typing_extensions import NotRequired, TypedDict

from . import _core
from .errors import FormatError, InvalidArgumentError, SensynthError, SpecError
from .game import Arena, Game, Player, Sensor, product
from .ltl import Automaton, from_hoa
from .noisy import as_truth_rows, per_state, truth_rows
from .schema import JSON, Key, Where, decode_utf8, describe, no_null, one_line
from .schema import schema_error as _schema_error

FORMAT = "sensynth-game"
VERSION = 1
#: Ids (states, observations) are unsigned 32-bit integers in the core.
MAX_ID = 2**32
#: Deepest nesting located when a document is too deeply nested for the JSON reader.
_DEEP = 200

# -- the schema ---------------------------------------------------------------------------------


def _exactly(value: Any, extra: str = "") -> Any:
    """A validator accepting ``value`` only, of its exact type (``1.0`` is not ``1``)."""

    def check(v: Any) -> Any:
        if type(v) is type(value) and v == value:
            return v
        raise PydanticCustomError(
            "exactly",
            "expected {want}, got {got}{extra}",
            {"want": JSON.show(value), "got": JSON.got(v), "extra": extra},
        )

    return PlainValidator(check)


def _hoa_text(s: str) -> str:
    # A HOA document starts with its version line; checking it here also keeps a string from
    # being read as a file name by from_hoa.
    if "HOA:" not in s:
        raise PydanticCustomError(
            "hoa",
            "expected a HOA automaton (text starting with HOA: v1), got {got}",
            {"got": JSON.show(s)},
        )
    return s


_FORBID = ConfigDict(extra="forbid")
# Validation of a list stops at its first error: a file of a million bad entries is reported
# as fast as a file of one.
_FAIL_FAST = Field(fail_fast=True)
Id = Annotated[StrictInt, Field(ge=0, lt=MAX_ID)]
# Ranges against the number of states are checked after the schema (``_check_states``).
StateIds = Annotated[list[Id], _FAIL_FAST]
Names = Annotated[list[StrictStr], _FAIL_FAST]
Format = Annotated[str, _exactly(FORMAT)]
Version = Annotated[int, _exactly(VERSION, f" (this reader knows version {VERSION})")]

# States and sensors are TypedDicts, not models: validated in Rust without a Python call per
# item (a saved product has millions of states), and optional keys stay absent.


@with_config(_FORBID)
class _GameState(TypedDict):
    owner: Annotated[StrictInt, Field(ge=1, le=3)]
    obs: NotRequired[Id]
    name: NotRequired[StrictStr]
    accepting: NotRequired[StrictBool]
    doomed: NotRequired[StrictBool]


@with_config(_FORBID)
class _ArenaState(TypedDict):
    owner: Annotated[StrictInt, Field(ge=1, le=3)]
    obs: NotRequired[Id]
    name: NotRequired[StrictStr]
    labels: NotRequired[Names]


@with_config(_FORBID)
class _Sensor(TypedDict):
    name: StrictStr
    true: NotRequired[StateIds]
    enabled: NotRequired[StateIds]
    false_positive: NotRequired[Annotated[StrictFloat | StrictInt, Field(ge=0, lt=1)]]
    false_negative: NotRequired[Annotated[StrictFloat | StrictInt, Field(ge=0, lt=1)]]
    delay: NotRequired[Annotated[StrictInt, Field(ge=0, le=64)]]
    likelihood: NotRequired[list[list[StrictFloat | StrictInt]]]


class _HeaderDoc(BaseModel):
    """The keys that say what a file is, read before the rest."""

    model_config = ConfigDict(extra="allow")
    format: Format
    version: Version
    kind: Literal["game", "arena"]


class _DocBase(BaseModel):
    # Subclasses narrow ``kind`` and ``states``; fields keep this order (the documented one).
    model_config = _FORBID
    format: Format
    version: Version
    kind: str
    states: Sequence[_GameState | _ArenaState]
    initial: Annotated[StateIds, Field(min_length=1)]
    transitions: Annotated[list[tuple[Id, StrictStr, Id]], _FAIL_FAST] = Field(default_factory=list)
    sensors: Annotated[list[_Sensor], _FAIL_FAST] = Field(default_factory=list)
    predicates: dict[StrictStr, StateIds] = Field(default_factory=dict)


class _GameDoc(_DocBase):
    kind: Literal["game"]
    states: Annotated[list[_GameState], Field(min_length=1), _FAIL_FAST]


class _ArenaDoc(_DocBase):
    kind: Literal["arena"]
    states: Annotated[list[_ArenaState], Field(min_length=1), _FAIL_FAST]
    props: Names = Field(default_factory=list)
    spec: Annotated[StrictStr | None, BeforeValidator(no_null)] = None
    hoa: Annotated[
        Annotated[StrictStr, AfterValidator(_hoa_text)] | None, BeforeValidator(no_null)
    ] = None


_DOCS: dict[str, tuple[type[_DocBase], type[_GameState] | type[_ArenaState]]] = {
    "game": (_GameDoc, _GameState),
    "arena": (_ArenaDoc, _ArenaState),
}

# What each list or object holds, for type errors ("expected an array of state ids").
_HOLDS = {
    ("states",): "an array of state objects",
    ("states", 0, "labels"): "an array of proposition names",
    ("initial",): "an array of state ids",
    ("transitions",): 'an array of [src, "action", dst] (or [src, "action", dst, p]) transitions',
    ("sensors",): "an array of sensor objects",
    ("sensors", 0, "true"): "an array of state ids",
    ("sensors", 0, "enabled"): "an array of state ids",
    ("predicates",): "an object: predicate name -> array of state ids",
    ("predicates", ""): "an array of state ids",
    ("props",): "an array of proposition names",
}
_STATE_ID_KEYS = {
    ("initial", 0),
    ("transitions", 0, 0),
    ("transitions", 0, 2),
    ("sensors", 0, "true", 0),
    ("sensors", 0, "enabled", 0),
    ("predicates", "", 0),
}


def _shape(key: Key) -> Key:
    """A key with indices as 0 and predicate names as "" (for the tables above).

    The position in a transition is kept: ``transitions[7][2]`` is ``("transitions", 0, 2)``.
    """
    out = tuple(0 if isinstance(k, int) else k for k in key)
    if out[:1] == ("predicates",) and len(out) > 1:
        return ("predicates", "", *out[2:])
    # A transition's positions differ: [src, action, dst].
    return (*out[:2], key[2]) if out[:1] == ("transitions",) and len(out) == 3 else out


def _num_states(raw: dict[str, Any]) -> int | None:
    """The number of states, for messages about state ids (None: ``states`` is no array)."""
    states = raw["states"] if "states" in raw else None
    return len(states) if isinstance(states, list) else None


def _keys(cls: type[Any]) -> tuple[list[str], set[str]]:
    """The keys of a model or TypedDict, and those that are optional."""
    if issubclass(cls, BaseModel):
        fields = cls.model_fields
        return list(fields), {k for k, f in fields.items() if not f.is_required()}
    # (This module does not postpone annotations, so that a TypedDict knows its NotRequired.)
    return list(cls.__annotations__), set(cls.__optional_keys__)


def _holder(kind: str, parent: Key) -> type[Any] | None:
    """The model or TypedDict of the object at ``parent`` in a file of this kind."""
    doc, state = _DOCS[kind]
    holders: dict[Key, type[Any]] = {(): doc, ("states", 0): state, ("sensors", 0): _Sensor}
    return holders.get(_shape(parent))


#: What to do instead, for a key of the other kind that files used to carry.
_OTHER_KIND_HINTS = {
    ("game", "labels"): (
        '; remove it (earlier versions ignored it; F is given by "accepting"), or make the '
        'file kind "arena" with a "spec" (the game is then built from the labels)'
    ),
}


def _describe(err: ErrorDetails, key: Key, kind: str, n: int | None) -> str:
    """What a pydantic error says, in JSON words, on one line."""
    t, v = err["type"], err.get("input")
    shape = _shape(key)
    holder = _holder(kind, key[:-1])
    known, optional = _keys(holder) if holder is not None else ([], set())
    if t == "extra_forbidden":
        name = str(key[-1])
        other = "arena" if kind == "game" else "game"
        in_other = _holder(other, key[:-1])
        if in_other is not None and name in _keys(in_other)[0]:
            return (
                f"unknown key {name!r}: it belongs to kind {json.dumps(other)} files "
                f"(this file is kind {json.dumps(kind)})" + _OTHER_KIND_HINTS.get((kind, name), "")
            )
        return describe(err, key, syntax=JSON, known=known)
    if t == "missing" and isinstance(v, dict):
        # The other half of a typo: a written key close to the missing one.
        written = [k for k in v if k not in known]
        close = difflib.get_close_matches(str(key[-1]), written, n=1, cutoff=0.7)
        if close:
            return f"missing key {key[-1]!r} (is {close[0]!r} a misspelling of it?)"
    if v is None and t.endswith("_type") and key and key[-1] in optional:
        return "null is not a value here (leave the key out for its default)"
    if shape == ("transitions", 0) and t in ("tuple_type", "too_long", "transition"):
        return f'expected [src, "action", dst] or [src, "action", dst, p], got {JSON.got(v)}'
    if shape == ("states", 0, "owner") and t in _OWNER_ERRORS:
        return f"must be 1 (system), 2 (environment) or 3 (random), got {JSON.got(v)}"
    if t in ("list_type", "dict_type") and shape in _HOLDS:
        return f"expected {_HOLDS[shape]}, got {JSON.got(v)}"
    if t == "too_short" and shape in _HOLDS:
        return f"expected a non-empty {_HOLDS[shape].removeprefix('an ')}, got []"
    if shape in _STATE_ID_KEYS and t in ("greater_than_equal", "less_than"):
        of = f" (the file has {n} states)" if n is not None else ""
        return f"state {JSON.show(v)} does not exist{of}"
    if shape in _STATE_ID_KEYS and t == "int_type":
        return f"expected a state id (an integer), got {JSON.got(v)}"
    if shape == ("transitions", 0, 1) and t == "string_type":
        return f"expected an action name (a string), got {JSON.got(v)}"
    return describe(err, key, syntax=JSON)


_OWNER_ERRORS = ("int_type", "greater_than_equal", "less_than_equal")


def _errors(e: ValidationError) -> list[ErrorDetails]:
    """A pydantic report with each short transition as one error, at the transition."""
    out: list[ErrorDetails] = []
    short: set[tuple[Any, ...]] = set()
    for err in e.errors():
        loc = err["loc"]
        if len(loc) == 3 and loc[0] == "transitions" and err["type"] == "missing":
            if loc[:2] in short:
                continue
            short.add(loc[:2])
            err = ErrorDetails(type="transition", loc=loc[:2], msg=err["msg"], input=err["input"])
        out.append(err)
    return out


def _clean_loc(loc: Sequence[str | int]) -> tuple[Key, None]:
    return tuple(loc), None


# -- lines of JSON keys ---------------------------------------------------------------------------

_TOKEN = re.compile(
    r'[ \t\r\n]*(?:("(?:[^"\\]|\\.)*")|([{}\[\]:,])|(-?\d[\d.eE+-]*)|([A-Za-z-]+))', re.S
)
_CONSTANTS = ("NaN", "Infinity", "-Infinity")
#: Digits Python reads in an integer (its conversion limit, 4300 by default).
_MAX_DIGITS = 4300


def _scan(text: str) -> Iterator[tuple[str, int, Key]]:
    """Events of a JSON text: ``(what, line, key)`` at every key and array item.

    ``what`` is ``"key"`` (an object key), ``"item"`` (an array item or the top level),
    ``"duplicate"`` (a key its object already has), ``"constant"`` (``NaN``, ``Infinity``),
    ``"long number"`` (over :data:`_MAX_DIGITS` digits) or ``"deep"`` (nested over
    :data:`_DEEP` levels, after which the scan stops). Malformed text ends the scan.
    """
    # Per open container: the keys seen (an object) or None (an array); ``path`` holds the
    # current key of each object and the current index of each array.
    seen: list[set[str] | None] = []
    path: list[str | int] = []
    line, pos, end = 1, 0, len(text)
    expect_key = False
    while pos < end:
        m = _TOKEN.match(text, pos)
        if m is None or m.lastindex is None:
            return
        group = m.lastindex
        line += text.count("\n", pos, m.start(group))
        pos = m.end()
        tok = m.group(group)
        if group == 1 and expect_key:
            try:
                k = json.loads(tok)
            except ValueError:
                return
            keys = seen[-1]
            assert keys is not None
            path[-1] = k
            yield ("duplicate" if k in keys else "key"), line, tuple(path)
            keys.add(k)
            expect_key = False
            continue
        if group != 2 or tok in "{[":
            # A value starts: an array's next item, or the top level.
            if not seen:
                yield "item", line, ()
            elif seen[-1] is None:
                path[-1] = int(path[-1]) + 1
                yield "item", line, tuple(path)
        if group == 3 and len(tok.lstrip("-")) > _MAX_DIGITS:
            yield "long number", line, tuple(path)
        elif group == 4 and tok in _CONSTANTS:
            yield "constant", line, tuple(path)
        elif tok in ("{", "["):
            if len(seen) >= _DEEP:
                yield "deep", line, tuple(path)
                return
            seen.append(set() if tok == "{" else None)
            path.append("" if tok == "{" else -1)
            expect_key = tok == "{"
        elif tok in ("}", "]"):
            if not seen:
                return
            seen.pop()
            path.pop()
            expect_key = False
        elif tok == ",":
            expect_key = bool(seen) and seen[-1] is not None


_WS = re.compile(r"[ \t\r\n]*")
_DECODER = json.JSONDecoder()


def find_line(text: str, key: Key) -> int | None:
    """The line of ``key`` in a JSON text, else of its longest written prefix (best effort).

    The line of an object's key is that of the key, of an array's item that of its first
    character. Only the containers on the path are read token by token; every other value
    is skipped by the C decoder, so that a key at the end of a large file is found fast.
    """
    line, counted = 1, 0

    def line_at(p: int) -> int:
        nonlocal line, counted
        line += text.count("\n", counted, p)
        counted = p
        return line

    def ws(p: int) -> int:
        return _WS.match(text, p).end()  # type: ignore[union-attr]

    try:
        pos = ws(0)
        best = line_at(pos)
        for want in key:
            if isinstance(want, str) and text.startswith("{", pos):
                pos = ws(pos + 1)
                while not text.startswith("}", pos):
                    at = pos
                    name, pos = json.decoder.scanstring(text, pos + 1)  # type: ignore[attr-defined]
                    pos = ws(ws(pos) + 1)  # the colon
                    if name == want:
                        best = line_at(at)
                        break
                    pos = ws(_DECODER.raw_decode(text, pos)[1])
                    pos = ws(pos + 1) if text.startswith(",", pos) else pos
                else:
                    return best
            elif isinstance(want, int) and text.startswith("[", pos):
                pos = ws(pos + 1)
                i = 0
                while not text.startswith("]", pos):
                    if i == want:
                        best = line_at(pos)
                        break
                    pos = ws(_DECODER.raw_decode(text, pos)[1])
                    pos = ws(pos + 1) if text.startswith(",", pos) else pos
                    i += 1
                else:
                    return best
            else:
                return best
        return best
    except (ValueError, IndexError, RecursionError):
        return best


def _lone_surrogate(doc: Any) -> tuple[Key, str] | None:
    """The key path of the first string (or key) holding a lone surrogate, and the string."""
    stack: list[tuple[Key, Any]] = [((), doc)]
    while stack:
        key, v = stack.pop()
        if isinstance(v, str):
            try:
                v.encode("utf-8")
            except UnicodeEncodeError:
                return key, v
        elif isinstance(v, dict):
            for k in v:
                try:
                    k.encode("utf-8")
                except UnicodeEncodeError:
                    return (*key, k), k
            stack.extend(((*key, k), x) for k, x in reversed(v.items()))
        elif isinstance(v, list):
            stack.extend(((*key, i), x) for i, x in reversed(list(enumerate(v))))
    return None


# An escape of a surrogate code point: a pair spells a character, a lone one nothing.
_SURROGATE_ESCAPE = re.compile(r"\\u[dD][89a-fA-F]")


def _first(text: str, what: str) -> tuple[int | None, Key]:
    for w, line, key in _scan(text):
        if w == what:
            return line, key
    return None, ()


@dataclass(frozen=True)
class _Where(Where):
    """Where errors are reported: the file name and its JSON text (for lines)."""

    anonymous = "game file"

    def line(self, key: Key) -> int | None:
        return find_line(self.text, key) if self.text is not None else None


# -- reading --------------------------------------------------------------------------------------


class _DuplicateKey(Exception):
    pass


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    d = dict(pairs)
    if len(d) != len(pairs):
        raise _DuplicateKey
    return d


def _reject_constant(name: str) -> Any:
    raise FormatError(name)


def _path_arg(path: Any, op: str) -> str:
    if not isinstance(path, (str, os.PathLike)):
        raise InvalidArgumentError(
            f"{op}(): path must be a str or os.PathLike, got {path!r} ({type(path).__name__})"
        )
    return os.fsdecode(path)


def _budget_arg(v: Any, name: str, op: str) -> None:
    if v is None:
        return
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 0 <= v < 2**64:
        raise InvalidArgumentError(
            f"{op}(): {name} must be a non-negative integer below 2^64 or None, got {v!r}"
        )


def _parse(text: str, where: _Where) -> Any:
    """Stage 1: the JSON document (one FormatError line for every way it is not JSON)."""
    p = where.source or where.anonymous

    def located(what: str, msg: str) -> FormatError:
        line, key = _first(text, what)
        return where.error(FormatError, key, msg, line)

    if not text.strip():
        raise FormatError(f"{p}: the file is empty (expected a {FORMAT} JSON object)")
    try:
        return json.loads(text, object_pairs_hook=_no_duplicates, parse_constant=_reject_constant)
    except json.JSONDecodeError as e:
        msg = f"{p}:{e.lineno}: invalid JSON at line {e.lineno}, column {e.colno}: {e.msg}"
        raise FormatError(one_line(msg)) from None
    except _DuplicateKey:
        line, key = _first(text, "duplicate")
        name = str(key[-1]) if key else "?"
        raise where.error(FormatError, key, f"the key {name!r} is written twice", line) from None
    except FormatError as e:
        msg = f"{e} is not a JSON number (JSON has no NaN or infinity)"
        raise located("constant", msg) from None
    except RecursionError:
        line, key = _first(text, "deep")
        msg = f"the JSON document is nested too deeply (over {_DEEP} levels)"
        raise where.error(FormatError, key[:3], msg, line) from None
    except ValueError:
        # Python's limit on the digits of an integer (no id needs more than ten).
        raise located("long number", f"a number of over {_MAX_DIGITS} digits") from None


@dataclass(frozen=True)
class _Edges:
    """The transitions of a document as arrays.

    Sources, action names, targets, and the probabilities of random states' moves (NaN where
    none is given, None if none is).
    """

    src: np.ndarray
    action: np.ndarray
    dst: np.ndarray
    prob: np.ndarray | None = None

    @classmethod
    def of(cls, doc: "_DocBase", prob: np.ndarray | None = None) -> "_Edges":
        t = doc.transitions
        return cls(
            np.fromiter((x[0] for x in t), dtype=np.int64, count=len(t)),
            np.array([x[1] for x in t], dtype=object),
            np.fromiter((x[2] for x in t), dtype=np.int64, count=len(t)),
            prob,
        )


def _split_probabilities(raw: dict[str, Any], where: "_Where") -> np.ndarray | None:
    """Take the probabilities (a 4th element) off the transitions of ``raw``, in place.

    The rest of a transition is then checked by the schema as before; a probability must be
    a number in (0, 1] (whether the state is random, and that its moves sum to 1, the core
    checks). None when no transition has one.
    """
    trans = raw.get("transitions")
    if not isinstance(trans, list):
        return None
    prob: np.ndarray | None = None
    for i, t in enumerate(trans):
        if not (isinstance(t, list) and len(t) == 4):
            continue
        p = t[3]
        if isinstance(p, bool) or not isinstance(p, (int, float)) or not 0 < p <= 1:
            raise where.error(
                FormatError,
                ("transitions", i, 3),
                f"a probability must be a number in (0, 1], got {JSON.got(p)}",
            )
        if prob is None:
            prob = np.full(len(trans), np.nan)
        prob[i] = float(p)
        trans[i] = t[:3]
    return prob


def _read(path: Any, op: str) -> tuple[_Where, _DocBase, _Edges]:
    """Stages 1 to 3: the validated document of a file."""
    p = _path_arg(path, op)
    try:
        data = Path(p).read_bytes()
    except OSError as e:
        raise FormatError(f"{p}: cannot read: {e.strerror or e}") from None
    text = decode_utf8(data, p, f"a {FORMAT} file is UTF-8 JSON", head="not a text file, not UTF-8")
    where = _Where(p, text)
    raw = _parse(text, where)
    if _SURROGATE_ESCAPE.search(text):
        bad = _lone_surrogate(raw)
        if bad is not None:
            key, string = bad
            raise where.error(
                FormatError,
                key,
                f"the string {json.dumps(string)} holds a lone surrogate (not Unicode text)",
            )
    if not isinstance(raw, dict):
        line = text[: len(text) - len(text.lstrip())].count("\n") + 1
        raise FormatError(
            f"{p}:{line}: expected a JSON object at the top level, got {JSON.type_name(raw)}"
        )
    n = _num_states(raw)
    prob = _split_probabilities(raw, where)
    kind = "game"
    try:
        kind = _HeaderDoc.model_validate(raw).kind
        doc = _DOCS[kind][0].model_validate(raw)
    except ValidationError as e:
        raise _schema_error(
            e, where, lambda err, key, _: _describe(err, key, kind, n), _clean_loc, (), _errors(e)
        ) from None
    edges = _Edges.of(doc, prob)
    _check_states(doc, edges, where)
    return where, doc, edges


def _first_at_least(ids: np.ndarray, n: int) -> int | None:
    bad = np.flatnonzero(ids >= n)
    return int(bad[0]) if bad.size else None


def _check_states(doc: _DocBase, edges: _Edges, where: _Where) -> None:
    """Stage 3: every state id names a state (the first bad one in file order is reported)."""
    n = len(doc.states)
    found: list[tuple[Key, int]] = []

    def check(key: Key, ids: Sequence[int]) -> None:
        k = _first_at_least(np.asarray(ids, dtype=np.int64), n)
        if k is not None:
            found.append(((*key, k), ids[k]))

    check(("initial",), doc.initial)
    ends = np.stack([edges.src, edges.dst], axis=1).ravel()
    k = _first_at_least(ends, n)
    if k is not None:
        found.append((("transitions", k // 2, 0 if k % 2 == 0 else 2), int(ends[k])))
    for i, s in enumerate(doc.sensors):
        for part in ("true", "enabled"):
            if part in s:
                check(("sensors", i, part), s[part])  # type: ignore[literal-required]
    for name, ids in doc.predicates.items():
        check(("predicates", name), ids)
    if found:
        lines = [where.line(key) for key, _ in found]
        order = sorted(range(len(found)), key=lambda i: (lines[i] is None, lines[i] or 0, i))
        key, v = found[order[0]]
        raise where.error(
            FormatError,
            key,
            f"state {v} does not exist (the file has {n} states)",
            lines[order[0]],
        )


@contextmanager
def _in_file(where: _Where, spec_key: str | None = None) -> Iterator[None]:
    """Prefix the message of a library error raised inside with the file name.

    With ``spec_key``, a specification's error also names that key (``file:3: spec: ...``).
    """
    try:
        yield
    except SensynthError as e:
        spec = spec_key is not None and isinstance(e, (SpecError, FormatError))
        at = where.at((spec_key,)) if spec and spec_key is not None else where.at(())
        raise type(e)(one_line(f"{at}: {e}")) from None


def _model_args(doc: _DocBase, edges: _Edges) -> dict[str, Any]:
    """The keyword arguments shared by ``Arena.from_arrays`` and ``Game.explicit``."""
    states = doc.states
    owner = np.array([s["owner"] for s in states], dtype=np.uint8)
    # A player's actions are the names used at its states, in the order of first use.
    at_sys = owner[edges.src] == int(Player.SYSTEM)
    # (Random states name their moves in the environment's namespace.)
    sys_actions = list(dict.fromkeys(edges.action[at_sys].tolist()))
    env_actions = list(dict.fromkeys(edges.action[~at_sys].tolist()))
    # Absent optional keys take their documented defaults: obs i, name "i", everywhere.
    return {
        "owner": owner,
        "src": edges.src,
        "action": edges.action,
        "dst": edges.dst,
        "prob": edges.prob,
        "sys_actions": sys_actions,
        "env_actions": env_actions,
        "initial": np.array(doc.initial, dtype=np.int64),
        "obs": np.array([s.get("obs", i) for i, s in enumerate(states)], dtype=np.int64),
        "sensors": [
            Sensor(
                s["name"],
                np.array(s.get("true", []), dtype=np.int64),
                np.array(s["enabled"], dtype=np.int64) if "enabled" in s else None,
            )
            for s in doc.sensors
        ],
        "state_names": [s.get("name", str(i)) for i, s in enumerate(states)],
        "predicates": {name: np.array(ids, dtype=np.int64) for name, ids in doc.predicates.items()},
    }


def _arena(doc: _ArenaDoc, edges: _Edges, where: _Where) -> tuple[Arena, str | Automaton, str]:
    """Stage 4 of an arena file: the arena, its spec and the spec's key (for errors)."""
    if doc.spec is not None and doc.hoa is not None:
        raise where.error(FormatError, ("hoa",), "give either 'spec' (LTL) or 'hoa', not both")
    if doc.spec is None and doc.hoa is None:
        raise where.error(FormatError, (), "an arena file needs 'spec' (LTL) or 'hoa'", 1)
    props: dict[str, None] = dict.fromkeys(doc.props)
    if len(props) != len(doc.props):
        dup = next(x for i, x in enumerate(doc.props) if x in doc.props[:i])
        k = doc.props.index(dup, doc.props.index(dup) + 1)
        raise where.error(FormatError, ("props", k), f"proposition {dup!r} is listed twice")
    labels = [s.get("labels", []) for s in doc.states]
    for ls in labels:
        props.update(dict.fromkeys(ls))
    names = list(props)
    col = {q: j for j, q in enumerate(names)}
    lab = np.zeros((len(doc.states), len(names)), dtype=bool)
    for i, ls in enumerate(labels):
        lab[i, [col[x] for x in ls]] = True
    spec_key = "spec" if doc.spec is not None else "hoa"
    spec: str | Automaton
    if doc.hoa is not None:
        with _in_file(where, spec_key):
            spec = from_hoa(doc.hoa)
    else:
        spec = str(doc.spec)
    with _in_file(where):
        arena = Arena.from_arrays(**_model_args(doc, edges), props=names, labels=lab)
    return arena, spec, spec_key


def load_arena(path: str | Path) -> tuple[Arena, str | Automaton]:
    """Read a ``kind: "arena"`` file: the arena and its spec (LTL string or Automaton).

    Raises:
        FormatError: Malformed file, or a game file (one line: file, line, JSON path).
        ModelError: Inconsistent model.
        SpecError: Bad HOA automaton.
    """
    where, doc, edges = _read(path, "load_arena")
    if not isinstance(doc, _ArenaDoc):
        raise where.error(FormatError, ("kind",), 'expected "arena", got "game"')
    arena, spec, _ = _arena(doc, edges, where)
    return arena, spec


def load(path: str | Path, *, max_states: int | None = None, max_memory: int | None = None) -> Game:
    """Read a game file; for ``kind: "arena"`` build the product with its spec.

    Raises:
        InvalidArgumentError: ``path`` is not a path, or a budget is not a count.
        FormatError: Malformed file (one line: file, line, JSON path, what is wrong).
        ModelError: Inconsistent model.
        SpecError: Bad specification.
        BudgetError: The product is over ``max_states`` states or ``max_memory`` bytes.
    """
    _budget_arg(max_states, "max_states", "load")
    _budget_arg(max_memory, "max_memory", "load")
    where, doc, edges = _read(path, "load")
    if isinstance(doc, _ArenaDoc):
        arena, spec, spec_key = _arena(doc, edges, where)
        with _in_file(where, spec_key):
            return product(arena, spec, max_states=max_states, max_memory=max_memory)
    assert isinstance(doc, _GameDoc)
    with _in_file(where):
        game = Game.explicit(
            **_model_args(doc, edges),
            accepting=np.array([s.get("accepting", False) for s in doc.states], dtype=bool),
            doomed=np.array([s.get("doomed", False) for s in doc.states], dtype=bool),
        )
    noisy: dict[str, dict[str, Any]] = {}
    for i, s in enumerate(doc.sensors):
        keys = ("false_positive", "false_negative", "delay")
        entry: dict[str, Any] = {k: s[k] for k in keys if k in s}  # type: ignore[literal-required]
        if "likelihood" in s:
            if "false_positive" in s or "false_negative" in s:
                raise where.error(
                    FormatError,
                    ("sensors", i, "likelihood"),
                    "give either false_positive/false_negative or likelihood, not both",
                )
            try:
                rows = truth_rows(s["likelihood"])
            except InvalidArgumentError as e:
                raise where.error(FormatError, ("sensors", i, "likelihood"), str(e)) from None
            entry["likelihood"] = per_state(rows, game.sensor_truth(s["name"]))
        if entry:
            noisy[s["name"]] = entry
    if noisy:
        with _in_file(where, "sensors"):
            game = game.with_sensor_errors(overrides=noisy)
    return game


# -- every model file, by suffix --------------------------------------------------------------

#: The model files sensynth reads, by suffix: the one list that every reader and the command
#: line dispatch on (a suffix means the same format everywhere). PRISM's own suffixes
#: (``.pm`` DTMC, ``.nm`` MDP, ``.sm`` CTMC, ``.ma`` Markov automaton, ``.prism`` any) all go
#: to the PRISM reader, which then says which model types it supports.
MODEL_FORMATS: dict[str, str] = {
    ".json": "json",
    ".toml": "scenario",
    ".nm": "prism",
    ".pm": "prism",
    ".sm": "prism",
    ".ma": "prism",
    ".smg": "prism",
    ".prism": "prism",
    ".jani": "jani",
    ".drn": "drn",
    ".pomdp": "cassandra",
}
#: The formats read through stormpy.
STORM_FORMATS = ("prism", "jani", "drn")
#: The formats of the field's model files (the options ``constants``, ``property``,
#: ``sensors`` apply to them only).
FIELD_FORMATS = (*STORM_FORMATS, "cassandra")


def format_of(path: str | Path) -> str:
    """The format of a model file by its suffix (:data:`MODEL_FORMATS`); ``"json"`` otherwise.

    A file with another suffix is read as a sensynth JSON game or arena file, as before.
    """
    return MODEL_FORMATS.get(Path(path).suffix.lower(), "json")


def suffixes_of(*formats: str) -> list[str]:
    """The suffixes of ``formats``, in :data:`MODEL_FORMATS` order (for messages)."""
    return [s for s, f in MODEL_FORMATS.items() if f in formats]


#: The options of :func:`load_model` that only some formats take, and those formats.
OPTION_FORMATS: dict[str, tuple[str, ...]] = {
    "constants": ("prism", "jani"),
    "property": FIELD_FORMATS,
    "select": FIELD_FORMATS,
    "sensors": FIELD_FORMATS,
    "targets": ("cassandra",),
    "target_observations": ("cassandra",),
    "avoid": ("cassandra",),
    "avoid_observations": ("cassandra",),
}


def check_options(
    path: str | Path, given: dict[str, bool], names: dict[str, str] | None = None
) -> None:
    """Refuse an option given for a file whose format has no use for it (never ignore it).

    Args:
        path: The model file.
        given: Option (a key of :data:`OPTION_FORMATS`) -> was it given?
        names: How to name each option in the message (the command line's flags).

    Raises:
        InvalidArgumentError: The first option given that the format does not take.
    """
    fmt = format_of(path)
    for option, is_given in given.items():
        formats = OPTION_FORMATS[option]
        if is_given and fmt not in formats:
            name = (names or {}).get(option, option)
            raise InvalidArgumentError(
                f"{name}: only for {', '.join(suffixes_of(*formats))} files, not {path} "
                f"(a {fmt} file)"
            )


def load_model(
    path: str | Path,
    *,
    constants: Any = None,
    property: Any = None,  # noqa: A002 - from_storm's name
    select: str | int | None = None,
    sensors: Sequence[str] = (),
    targets: Sequence[Any] = (),
    target_observations: Sequence[Any] = (),
    avoid: Sequence[Any] = (),
    avoid_observations: Sequence[Any] = (),
    max_states: int | None = None,
    max_memory: int | None = None,
) -> Game:
    """The game of any model file, dispatched by its suffix (:func:`format_of`).

    JSON game and arena files go to :func:`load`, scenarios to
    :meth:`sensynth.gridworld.Scenario.load`, PRISM, JANI and DRN to
    :func:`sensynth.from_storm`, Cassandra files to :func:`sensynth.read_pomdp`. An option
    that the file's format has no use for is refused, never ignored.

    Raises:
        InvalidArgumentError: An option the format does not take (named, with the formats
            that take it).
        FormatError, ModelError, SpecError, BudgetError: As the format's reader raises them.
    """
    check_options(
        path,
        {
            "constants": constants not in (None, "", {}),
            "property": property is not None,
            "select": select is not None,
            "sensors": bool(sensors),
            "targets": bool(targets),
            "target_observations": bool(target_observations),
            "avoid": bool(avoid),
            "avoid_observations": bool(avoid_observations),
        },
    )
    fmt = format_of(path)
    if fmt in STORM_FORMATS:
        from .storm import from_storm

        return from_storm(
            path,
            constants=constants,
            property=property,
            select=select,
            sensors=sensors,
            max_states=max_states,
            max_memory=max_memory,
        )
    if fmt == "cassandra":
        from .pomdp_file import read_pomdp

        return read_pomdp(
            path,
            property=property,
            select=select,
            targets=targets,
            target_observations=target_observations,
            avoid=avoid,
            avoid_observations=avoid_observations,
            sensors=sensors,
            max_states=max_states,
            max_memory=max_memory,
        )
    if fmt == "scenario":
        from .gridworld import Scenario

        game: Game = Scenario.load(path).game(max_states=max_states, max_memory=max_memory)
        return game
    return load(path, max_states=max_states, max_memory=max_memory)


# -- writing --------------------------------------------------------------------------------------


def game_to_dict(game: Game) -> dict[str, Any]:
    """The explicit ``kind: "game"`` document of a game (products included)."""
    src, act, dst = game.edges()
    owner = game.owner
    sysn, envn = game.sys_actions, game.env_actions
    states: list[dict[str, Any]] = [
        {"owner": int(o), "obs": int(ob), "accepting": bool(a), "name": game.state_name(q)}
        for q, (o, ob, a) in enumerate(
            zip(owner.tolist(), game.obs.tolist(), game.accepting.tolist())
        )
    ]
    for q in np.flatnonzero(game.doomed).tolist():
        states[q]["doomed"] = True
    trans: list[list[Any]] = [
        [s, (sysn if owner[s] == Player.SYSTEM else envn)[a], d]
        for s, a, d in zip(src.tolist(), act.tolist(), dst.tolist())
    ]
    if game.has_random:
        # A random state's probabilities are written unless they are uniform (the default).
        prob, offsets = game.prob, game.offsets
        for q in np.flatnonzero(owner == Player.RANDOM).tolist():
            lo, hi = int(offsets[q]), int(offsets[q + 1])
            row = prob[lo:hi]
            if hi > lo and not np.all(row == row[0]):
                for e in range(lo, hi):
                    trans[e].append(float(prob[e]))
    predicates = {
        name: np.flatnonzero(game.predicate(name)).tolist() for name in game.predicate_names
    }
    sensors = []
    for name in game.sensor_names:
        en = game.sensor_enabled(name)
        entry: dict[str, Any] = {
            "name": name,
            "true": np.flatnonzero(game.sensor_truth(name)).tolist(),
        }
        if not en.all():
            entry["enabled"] = np.flatnonzero(en).tolist()
        sensors.append(entry)
    for i, (entry, err) in enumerate(zip(sensors, game.sensor_errors, strict=False)):
        if err["table"] is not None:
            truth = game.sensor_truth(entry["name"])
            table = _core.sensor_likelihoods(game.core, i)
            rows = as_truth_rows(table, truth)
            if rows is None:
                raise InvalidArgumentError(
                    f"save(): sensor {entry['name']!r} has a likelihood table that is not a "
                    "function of its truth (the JSON format keys tables by the truth)"
                )
            entry["likelihood"] = rows
            if err["delay"]:
                entry["delay"] = err["delay"]
            continue
        for key in ("false_positive", "false_negative", "delay"):
            if err[key]:
                entry[key] = err[key]
    return {
        "format": FORMAT,
        "version": VERSION,
        "kind": "game",
        "states": states,
        "initial": game.initial.tolist(),
        "transitions": trans,
        "sensors": sensors,
        **({"predicates": predicates} if predicates else {}),
    }


def write_text(text: str, path: str | Path) -> None:
    """Write text atomically (see :mod:`sensynth.output`).

    Raises:
        OutputError: The path is a directory or cannot be written (named in the message).
    """
    from .output import write_text as atomic_write_text

    atomic_write_text(path, text)


def write_json(doc: dict[str, Any], path: str | Path) -> None:
    """Write JSON atomically (see :func:`write_text`)."""
    write_text(json.dumps(doc), path)


def save(game: Game, path: str | Path) -> None:
    """Write ``game`` as an explicit ``kind: "game"`` file."""
    write_json(game_to_dict(game), path)


__all__ = [
    "MODEL_FORMATS",
    "find_line",
    "format_of",
    "game_to_dict",
    "load",
    "load_arena",
    "load_model",
    "save",
    "write_json",
    "write_text",
]
