"""LTL to deterministic Büchi automata, through Spot.

This is the only module that imports :mod:`spot` (lazily, on first use). Every automaton is
handed to the core as a HOA document, so automata from Spot, Owl or a file go through one
reader, which checks determinism and the Büchi condition again.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import _core
from .errors import FormatError, SpecError

# Manna-Pnueli classes that have a deterministic Büchi automaton: bottom, safety, guarantee,
# obligation and recurrence.
_DBA_CLASSES = {
    "B": "bottom",
    "S": "safety",
    "G": "guarantee",
    "O": "obligation",
    "R": "recurrence",
}
_CLASS_NAMES = {"P": "persistence", "T": "reactivity", **_DBA_CLASSES}


@dataclass(frozen=True)
class Automaton:
    """A complete, state-based deterministic Büchi automaton.

    Attributes:
        core: The Rust automaton.
        hoa: Its HOA text as given or produced by Spot.
        formula: The LTL formula it was translated from, if any.
    """

    core: _core.Dba
    hoa: str
    formula: str | None = None

    @property
    def aps(self) -> list[str]:
        """Atomic propositions, in letter-bit order."""
        return list(self.core.aps)

    @property
    def num_states(self) -> int:
        """Number of states (with the rejecting sink, if one was added)."""
        return int(self.core.num_states)

    @property
    def accepting(self) -> np.ndarray:
        """Accepting flag per state."""
        return np.asarray(self.core.accepting)

    @property
    def initial(self) -> int:
        """Initial state."""
        return int(self.core.initial)

    def step(self, state: int, letter: Iterable[str]) -> int:
        """δ(state, letter) for the letter given as the set of true propositions.

        Propositions the automaton does not mention are ignored.
        """
        if isinstance(letter, str):
            raise SpecError(f"step(): the letter is a set of propositions, got {letter!r}")
        # Propositions outside the automaton's alphabet do not change its letter (an arena's
        # labels may hold propositions the task does not mention).
        true = set(letter)
        bits = sum(1 << i for i, p in enumerate(self.aps) if p in true)
        return int(self.core.step(state, bits))

    def __repr__(self) -> str:
        src = f" for {self.formula!r}" if self.formula else ""
        return f"Automaton({self.num_states} states, aps={self.aps}{src})"


def _spot():  # noqa: ANN202 - the module type is spot's own
    try:
        import spot
    except ImportError as e:  # pragma: no cover - spottl is a dependency
        raise SpecError("translate(): Spot is not installed (pip install spottl)") from e
    return spot


def _syntax_error(op: str, formula: str, diagnostics: str) -> SpecError:
    """One line from Spot's multi-line caret diagnostics: the first one, which is the cause.

    Each diagnostic of Spot's parser is the input echoed after ``>>> `` (newlines and all), a
    line with carets under the offending characters, then the message. Spot prints one per
    recovery step ("unexpected end of formula", then "missing right operand", then "missing
    closing parenthesis"); the later ones describe its repairs, so only the first is kept. The
    column is 1-based and counts characters of ``formula``.
    """
    echo = f">>> {formula}\n"
    rest = diagnostics.lstrip("\n")
    carets, _, tail = rest.removeprefix(echo).partition("\n")
    if not rest.startswith(echo) or "^" not in carets:  # pragma: no cover - Spot 2.13's form
        what = " ".join(diagnostics.split()) or "syntax error"
        return SpecError(f"{op}: cannot parse {formula!r}: {what}")
    column = carets.index("^") - len(">>> ") + 1
    what = tail.partition("\n")[0].strip().removeprefix("syntax error, ")
    return SpecError(f"{op}: syntax error at column {column} in {formula!r}: {what}")


def _parse(op: str, formula: str):  # noqa: ANN202 - spot.formula
    if not isinstance(formula, str):
        raise SpecError(f"{op}: the formula must be a string, got {formula!r}")
    spot = _spot()
    try:
        return spot.formula(formula)
    except SyntaxError as e:
        raise _syntax_error(op, formula, str(e)) from None


def formula_aps(formula: str) -> list[str]:
    """The atomic propositions of an LTL formula, sorted.

    Raises:
        SpecError: The formula does not parse (one line, with the column).
    """
    f = _parse("formula_aps()", formula)
    return sorted(str(a) for a in _spot().atomic_prop_collect(f))


def _class_problem(spot, f, formula: str) -> str | None:  # noqa: ANN001 - spot's own types
    cls = spot.mp_class(f)
    if cls in _DBA_CLASSES:
        return None
    return (
        f"{formula!r} has no deterministic Büchi automaton "
        f"(it is a {_CLASS_NAMES.get(cls, cls)} property)"
    )


def dba_problem(formula: str) -> str | None:
    """Why an LTL formula has no deterministic Büchi automaton (None: it has one).

    The check :func:`translate` makes (the formula's Manna-Pnueli class), without translating:
    a file's reader uses it to report the formula at its own key.

    Raises:
        SpecError: The formula does not parse (one line, with the column).
    """
    return _class_problem(_spot(), _parse("dba_problem()", formula), formula)


def translate(formula: str, *, props: Iterable[str] | None = None) -> Automaton:
    """Translate an LTL formula into a complete, state-based DBA with Spot.

    A formula has a deterministic Büchi automaton exactly when its Manna-Pnueli class is
    bottom, safety, guarantee, obligation or recurrence; :func:`spot.mp_class` decides it.
    For those, Spot's deterministic Büchi translation is tried first. It is only a preference
    and can return a nondeterministic automaton for a recurrence formula, so the fallback is
    Spot's deterministic parity translation (always deterministic), whose acceptance is made
    Büchi on the same transition structure, which is possible because the language is a
    recurrence (Krishnan, Puri, Brayton 1994; :func:`spot.rabin_to_buchi_if_realizable`).
    See ``docs/ltl.md``.

    Args:
        formula: LTL in Spot's syntax, e.g. ``"GF(r1 & F(r2 & F r3)) & G !crash"``.
        props: The propositions the model defines; an unknown one is an error naming it.

    Returns:
        The automaton.

    Raises:
        SpecError: The formula does not parse, uses an unknown proposition, or has no
            deterministic Büchi automaton (a persistence or reactivity property such as
            ``FG a``). Every message is one line.
    """
    spot = _spot()
    f = _parse("translate()", formula)
    aps = sorted(str(a) for a in spot.atomic_prop_collect(f))
    if props is not None:
        known = list(props)
        unknown = [a for a in aps if a not in set(known)]
        if unknown:
            raise SpecError(
                f"translate(): unknown proposition {unknown[0]!r} in {formula!r} "
                f"(known: {', '.join(known) or 'none'})"
            )
    problem = _class_problem(spot, f, formula)
    if problem is not None:
        raise SpecError(f"translate(): {problem}")
    cls = spot.mp_class(f)
    aut = _dba(spot, f)
    if aut is None:  # pragma: no cover - would be a bug in Spot, or in the argument above
        raise SpecError(
            f"translate(): Spot did not find a deterministic Büchi automaton for {formula!r} "
            f"(a {_CLASS_NAMES[cls]} property)"
        )
    hoa = aut.to_str("hoa")
    return Automaton(core=_core.Dba.from_hoa(hoa), hoa=hoa, formula=formula)


def _dba(spot, f):  # noqa: ANN001, ANN202 - spot's own types
    """A complete, state-based DBA for a formula of a class with one, or None.

    The first route is Spot's 'deterministic' Büchi translation. For obligation (and so
    bottom, safety, guarantee) formulas it minimises a weak DBA and is deterministic; for a
    recurrence formula it may not be, and then the formula goes through Spot's deterministic
    parity translation: Spot's determinisation guarantees a deterministic parity automaton,
    and a deterministic Rabin-like automaton whose language is a recurrence is Büchi on the
    same structure, so ``rabin_to_buchi_if_realizable`` returns a deterministic (transition-
    based) Büchi automaton. ``sbacc`` moves the marks onto states by splitting states and
    ``complete`` adds a sink; both keep determinism.
    """
    aut = spot.translate(f, "Buchi", "deterministic", "sbacc", "complete")
    if _is_dba(spot, aut):
        return aut
    dpa = spot.translate(f, "parity", "deterministic", "complete")
    if not spot.is_deterministic(dpa):  # pragma: no cover - Spot guarantees it for parity
        return None
    tba = spot.rabin_to_buchi_if_realizable(dpa)
    if tba is None:  # pragma: no cover - a recurrence DPA is always Büchi-realizable
        return None
    aut = spot.complete(spot.sbacc(tba))
    return aut if _is_dba(spot, aut) else None


def _is_dba(spot, aut) -> bool:  # noqa: ANN001 - spot.twa_graph
    """Whether Spot's automaton is a complete, deterministic, state-based Büchi automaton.

    Acceptance ``t`` or ``f`` with no set also counts: the core's HOA reader takes both.
    """
    acc = aut.acc()
    buchi = acc.is_buchi() or (aut.num_sets() == 0 and (acc.is_t() or acc.is_f()))
    return bool(
        buchi
        and spot.is_deterministic(aut)
        and spot.is_complete(aut)
        and (aut.num_sets() == 0 or aut.prop_state_acc().is_true())
    )


def from_hoa(source: str | Path) -> Automaton:
    """Read a deterministic Büchi automaton in HOA format from a string or a file.

    Raises:
        FormatError: Malformed HOA (with the line).
        SpecError: The automaton is not deterministic or its condition is not Büchi.
    """
    if not isinstance(source, (str, Path)):
        raise FormatError(f"from_hoa(): expected HOA text or a path, got {source!r}")
    if isinstance(source, Path) or "HOA:" not in source:
        path = Path(source)
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as e:
            raise FormatError(f"from_hoa(): cannot read {path}: {e.strerror}") from None
        except UnicodeDecodeError as e:
            raise FormatError(
                f"{path}: not a text file (not UTF-8 at byte {e.start}); expected HOA"
            ) from None
        try:
            return Automaton(core=_core.Dba.from_hoa(text), hoa=text)
        except FormatError as e:
            raise FormatError(f"{path}: {e}") from None
    return Automaton(core=_core.Dba.from_hoa(source), hoa=source)


__all__ = ["Automaton", "dba_problem", "formula_aps", "from_hoa", "translate"]
