"""Declared file schemas: pydantic reports as one-line errors naming file, line and key path.

Both file readers (the JSON game format in :mod:`sensynth.io`, the scenario TOML in
:mod:`sensynth.gridworld.scenario`) declare their schema as pydantic models and report the
first error of a validation as one line, ``file:line: key.path: what is wrong``, with a
did-you-mean for an unknown key. This module holds what does not depend on the format:

- key paths (``wumpus[1].region.rect``, ``states[3].owner``) and :class:`Where`, which turns
  a key into ``file:line: key.path`` (a format finds the line by reading its own text);
- :class:`Syntax`, how a format spells values and types in messages (a TOML table is a JSON
  object);
- :func:`describe`, one pydantic error in the format's words, and :func:`schema_error`, the
  error of a whole report (the first in file order; a missing key, often the other half of a
  typo, last);
- small checks shared by the schemas (:func:`is_int`, :func:`no_null`) and UTF-8 decoding
  with the line of the first bad byte.
"""

from __future__ import annotations

import difflib
import itertools
import json
import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

from pydantic import ValidationError
from pydantic_core import ErrorDetails, PydanticCustomError

from .errors import FormatError, SensynthError

Key = tuple[str | int, ...]
E = TypeVar("E", bound=SensynthError)


# -- values, keys and types in messages -------------------------------------------------------


def is_int(v: Any) -> bool:
    """An integer, and not a boolean (``True`` is an ``int`` in Python)."""
    return isinstance(v, int) and not isinstance(v, bool)


def show_key(k: str | int) -> str:
    """One key as written in a path: bare if it is a word, else quoted."""
    if isinstance(k, int):
        return str(k)
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else json.dumps(k, ensure_ascii=False)


def key_path(key: Key) -> str:
    """A key as written in messages: ``wumpus[1].region.rect``."""
    out = ""
    for k in key:
        out += f"[{k}]" if isinstance(k, int) else ("." if out else "") + show_key(k)
    return out


#: Longest value shown in a message (longer ones end in "...").
SHOW_MAX = 60


class _Writer:
    """Pieces of a shown value, and whether enough is written to know how it is shortened."""

    def __init__(self) -> None:
        self.parts: list[str] = []
        self.size = 0

    @property
    def full(self) -> bool:
        return self.size > SHOW_MAX

    def add(self, piece: str) -> None:
        piece = piece[: SHOW_MAX + 2].replace("\n", "\\n").replace("\r", "\\r")
        self.parts.append(piece)
        self.size += len(piece)

    def text(self) -> str:
        text = "".join(self.parts)
        return text if len(text) <= SHOW_MAX else text[: SHOW_MAX - 3] + "..."


class Syntax:
    """How a file format spells values and their types in messages (here: TOML)."""

    #: The format's word for a mapping.
    table = "a table"

    def show(self, v: Any) -> str:
        """A value as the format would spell it, shortened, on one line."""
        out = _Writer()
        self._spell(v, out)
        return out.text()

    def _spell(self, v: Any, out: _Writer) -> None:
        # Written only as far as it is shown, so that a value nested a thousand deep or a
        # list of a million items costs as little as a short one.
        if isinstance(v, list):
            out.add("[")
            for i, x in enumerate(itertools.islice(v, 6)):
                if out.full:
                    return
                out.add(", " if i else "")
                self._spell(x, out)
            out.add(", ...]" if len(v) > 6 else "]")
        elif isinstance(v, dict):
            self._spell_table(v, out)
        else:
            out.add(self._scalar(v))

    def _spell_items(self, v: dict[Any, Any], out: _Writer, sep: str) -> None:
        for i, (k, x) in enumerate(itertools.islice(v.items(), 4)):
            if out.full:
                return
            out.add(f"{', ' if i else ''}{self._key(k)}{sep}")
            self._spell(x, out)

    def _spell_table(self, v: dict[Any, Any], out: _Writer) -> None:
        if not v:
            out.add("{ }")
            return
        out.add("{ ")
        self._spell_items(v, out, " = ")
        out.add(", ... }" if len(v) > 4 else " }")

    def _key(self, k: Any) -> str:
        return show_key(k)

    def _scalar(self, v: Any) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return json.dumps(v, ensure_ascii=False)
        return str(v)

    def type_name(self, v: Any) -> str:
        """The format's name of a value's type, with its article."""
        if isinstance(v, bool):
            return "a boolean"
        if isinstance(v, int):
            return "an integer"
        if isinstance(v, float):
            return "a float"
        if isinstance(v, str):
            return "a string"
        if isinstance(v, list):
            return "an array"
        if isinstance(v, dict):
            return "a table"
        return "a date-time" if hasattr(v, "isoformat") else type(v).__name__

    def got(self, v: Any) -> str:
        """A value and its type: ``1.5 (a float)``."""
        return f"{self.show(v)} ({self.type_name(v)})"


class JsonSyntax(Syntax):
    """JSON spelling: objects, ``null``, quoted keys."""

    table = "an object"

    def _spell_table(self, v: dict[Any, Any], out: _Writer) -> None:
        out.add("{")
        self._spell_items(v, out, ": ")
        out.add(", ...}" if len(v) > 4 else "}")

    def _key(self, k: Any) -> str:
        return json.dumps(k, ensure_ascii=False)

    def _scalar(self, v: Any) -> str:
        return "null" if v is None else super()._scalar(v)

    def got(self, v: Any) -> str:  # noqa: D102
        return "null" if v is None else super().got(v)

    def type_name(self, v: Any) -> str:  # noqa: D102
        if v is None:
            return "null"
        return "an object" if isinstance(v, dict) else super().type_name(v)


TOML = Syntax()
JSON = JsonSyntax()


def bound(n: int) -> str:
    """A bound as written in messages: ``2^32`` for large powers of two, else ``1,000``."""
    if n >= 2**16 and n & (n - 1) == 0:
        return f"2^{n.bit_length() - 1}"
    return f"{n:,}"


def suggest(
    word: str,
    known: Sequence[str],
    *,
    spell: Callable[[str], str] = repr,
    spell_known: Callable[[str], str] = str,
) -> str:
    """A did-you-mean for a close match, else the list of what is known."""
    close = difflib.get_close_matches(word, known, n=1, cutoff=0.7)
    if close:
        return f" (did you mean {spell(close[0])}?)"
    shown = [spell_known(k) for k in known]
    return f" (known: {', '.join(shown)})" if known else ""


def one_line(text: str) -> str:
    """Whitespace runs (newlines included) as single spaces; lone surrogates escaped."""
    # A JSON escape can spell a lone surrogate (\ud800), which no stream can print.
    text = text.encode("utf-8", "backslashreplace").decode("utf-8")
    return " ".join(text.split())


# -- where an error is ------------------------------------------------------------------------


@dataclass(frozen=True)
class Where:
    """Where errors are reported: the file name and its text (for lines), either may be None.

    A format subclasses it to find the line of a key in its text (:meth:`line`).
    """

    source: str | None
    text: str | None = None

    #: What is named when there is neither a file name nor a key.
    anonymous = "document"

    def line(self, key: Key) -> int | None:
        """The line of ``key`` in the text (None: unknown)."""
        return None

    def at(self, key: Key, line: int | None = None) -> str:
        """``file:line: key.path`` (the parts that are known)."""
        if line is None and self.text is not None and key:
            line = self.line(key)
        head = self.source or ""
        if head and line is not None:
            head = f"{head}:{line}"
        path = key_path(key)
        return ": ".join(p for p in (head, path) if p) or self.anonymous

    def error(self, cls: type[E], key: Key, message: str, line: int | None = None) -> E:
        """An error of class ``cls`` at ``key``, on one line."""
        return cls(one_line(f"{self.at(key, line)}: {message}"))


# -- pydantic errors --------------------------------------------------------------------------

_BOUNDS = {
    "greater_than_equal": ("ge", ">="),
    "greater_than": ("gt", ">"),
    "less_than_equal": ("le", "<="),
    "less_than": ("lt", "<"),
}


def describe(
    err: ErrorDetails,
    key: Key,
    *,
    syntax: Syntax,
    known: Sequence[str] = (),
    where: str = "",
) -> str:
    """What a pydantic error says, in the format's words, on one line.

    Args:
        err: One error of a pydantic report.
        key: Its key path.
        syntax: The format's spelling of values.
        known: The keys known in the mapping holding ``key`` (for an unknown key).
        where: Words naming that mapping (``" in the rect table"``), for an unknown key.
    """
    t, v, ctx = err["type"], err.get("input"), err.get("ctx") or {}
    name = str(key[-1]) if key else ""
    if t == "extra_forbidden":
        return f"unknown key {name!r}{where}" + suggest(name, known)
    if t == "missing":
        return f"missing key {name!r}"
    expected = {
        "int_type": "an integer",
        "bool_type": "a boolean (true or false)",
        "string_type": "a string",
        "list_type": "an array",
        "tuple_type": "an array",
        "dict_type": syntax.table,
        "model_type": syntax.table,
        "model_attributes_type": syntax.table,
    }
    if t in expected:
        return f"expected {expected[t]}, got {syntax.got(v)}"
    if t == "literal_error":
        options = re.findall(r"'([^']*)'", str(ctx.get("expected", "")))
        hint = suggest(v, options) if isinstance(v, str) else ""
        hint = "" if hint.startswith(" (known") else hint
        got = syntax.got(v)
        return f"expected one of {', '.join(json.dumps(o) for o in options)}, got {got}{hint}"
    if t in _BOUNDS:
        arg, op = _BOUNDS[t]
        return f"must be {op} {bound(int(ctx[arg]))}, got {syntax.show(v)}"
    if t in ("string_too_short", "too_short"):
        return f"must not be empty, got {syntax.show(v)}"
    if t == "string_too_long":
        return f"is longer than {ctx.get('max_length')} characters"
    return str(err["msg"])


#: Most errors of one report ordered by line (the rest only counted): finding lines reads
#: the text, and a report can hold an error per key of a large object.
MAX_LOCATED = 100


def schema_error(
    e: ValidationError,
    where: Where,
    describe_one: Callable[[ErrorDetails, Key, Any], str],
    clean_loc: Callable[[Sequence[str | int]], tuple[Key, Any]],
    table: Key = (),
    errors: Sequence[ErrorDetails] | None = None,
) -> FormatError:
    """The first (in file order) error of a pydantic report, as one :class:`FormatError` line.

    Args:
        e: The report.
        where: The file.
        describe_one: ``(error, key, extra)`` → what is wrong (see :func:`describe`).
        clean_loc: A pydantic location → ``(key, extra)``, the key path as the file writes it
            and anything ``describe_one`` needs to know about it.
        table: Prefix of every key (when a part of the document was validated alone).
        errors: The report's errors, if the format rewrote them (default: ``e.errors()``).
    """
    errors = e.errors() if errors is None else errors
    # A missing key is often the other half of a typo (``widht``): report what is written
    # first, in file order, and what is missing last.
    found: list[tuple[bool, float, int, Key, Any, int | None, ErrorDetails]] = []
    for i, err in enumerate(errors[:MAX_LOCATED]):
        key, extra = clean_loc(err["loc"])
        key = table + key
        line = where.line(key) if where.text is not None else None
        missing = err["type"] == "missing"
        found.append((missing, math.inf if line is None else line, i, key, extra, line, err))
    found.sort(key=lambda f: f[:3])
    *_, key, extra, line, err = found[0]
    msg = describe_one(err, key, extra)
    more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
    return FormatError(one_line(f"{where.at(key, line)}: {msg}{more}"))


def no_null(v: Any) -> Any:
    """A before-validator: an optional key is left out for its default, never ``null``."""
    if v is None:
        raise PydanticCustomError(
            "null", "null is not a value here (leave the key out for its default)"
        )
    return v


# -- bytes ------------------------------------------------------------------------------------


def decode_utf8(data: bytes, source: str, hint: str, *, head: str = "not UTF-8 text") -> str:
    """UTF-8 text (a BOM dropped), or a FormatError at the line of the first bad byte.

    Args:
        data: The file's bytes.
        source: The file's name.
        hint: What the file should be (``"a scenario is a UTF-8 TOML file"``).
        head: What the message says first.
    """
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data[: e.start].count(b"\n") + 1
        col = e.start - (data.rfind(b"\n", 0, e.start) + 1) + 1
        raise FormatError(
            f"{source}:{line}: {head} (byte 0x{data[e.start]:02x} at column {col}); {hint}"
        ) from None


def read_bounded(path: str | Path, limit: int, what: str | None = None) -> bytes:
    """The bytes of a file of at most ``limit`` bytes, read no further.

    The one bounded reader of the scenario, sweep and map readers; ``what`` names the file in
    messages ("the image").

    Raises:
        FormatError: It cannot be read (named, with the reason).
        BudgetError: It is larger than ``limit``.
    """
    from .errors import BudgetError, FormatError

    p = Path(path)
    try:
        with p.open("rb") as f:
            data = f.read(limit + 1)
    except OSError as e:
        the = f" the {what}" if what else ""
        raise FormatError(f"{p}: cannot read{the}: {e.strerror or e}") from None
    if len(data) > limit:
        raise BudgetError(f"{p}: the {what or 'file'} is over {limit // 2**20} MiB")
    return data


__all__ = [
    "read_bounded",
    "JSON",
    "TOML",
    "JsonSyntax",
    "Key",
    "Syntax",
    "Where",
    "bound",
    "decode_utf8",
    "describe",
    "is_int",
    "key_path",
    "no_null",
    "one_line",
    "schema_error",
    "show_key",
    "suggest",
]
