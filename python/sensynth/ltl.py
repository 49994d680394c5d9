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
        """δ(state, letter) for the letter given as the set of true propositions."""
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


def formula_aps(formula: str) -> list[str]:
    """The atomic propositions of an LTL formula, sorted."""
    spot = _spot()
    try:
        f = spot.formula(formula)
    except SyntaxError as e:
        raise SpecError(f"translate(): cannot parse {formula!r}: {str(e).strip()}") from None
    return sorted(str(a) for a in spot.atomic_prop_collect(f))


def translate(formula: str, *, props: Iterable[str] | None = None) -> Automaton:
    """Translate an LTL formula into a complete, state-based DBA with Spot.

    Args:
        formula: LTL in Spot's syntax, e.g. ``"GF(r1 & F(r2 & F r3)) & G !crash"``.
        props: The propositions the model defines; an unknown one is an error naming it.

    Returns:
        The automaton.

    Raises:
        SpecError: The formula does not parse, uses an unknown proposition, or has no
            deterministic Büchi automaton (for example ``FG a``).
    """
    spot = _spot()
    aps = formula_aps(formula)
    if props is not None:
        known = list(props)
        unknown = [a for a in aps if a not in set(known)]
        if unknown:
            raise SpecError(
                f"translate(): unknown proposition {unknown[0]!r} in {formula!r} "
                f"(known: {', '.join(known) or 'none'})"
            )
    f = spot.formula(formula)
    aut = spot.translate(f, "BA", "deterministic", "complete", "sbacc")
    # 'deterministic' is only a preference to spot.translate: check the result.
    if not spot.is_deterministic(aut):
        cls = spot.mp_class(f)
        name = _CLASS_NAMES.get(cls, cls)
        if cls not in _DBA_CLASSES:
            raise SpecError(
                f"translate(): {formula!r} has no deterministic Büchi automaton "
                f"(it is a {name} property)"
            )
        raise SpecError(
            f"translate(): Spot did not find a deterministic Büchi automaton for {formula!r}"
        )
    hoa = aut.to_str("hoa")
    return Automaton(core=_core.Dba.from_hoa(hoa), hoa=hoa, formula=formula)


def from_hoa(source: str | Path) -> Automaton:
    """Read a deterministic Büchi automaton in HOA format from a string or a file.

    Raises:
        FormatError: Malformed HOA (with the line).
        SpecError: The automaton is not deterministic or its condition is not Büchi.
    """
    if isinstance(source, Path) or (isinstance(source, str) and "HOA:" not in source):
        path = Path(source)
        try:
            text = path.read_text()
        except OSError as e:
            raise FormatError(f"from_hoa(): cannot read {path}: {e.strerror}") from None
        try:
            return Automaton(core=_core.Dba.from_hoa(text), hoa=text)
        except FormatError as e:
            raise FormatError(f"{path}: {e}") from None
    return Automaton(core=_core.Dba.from_hoa(source), hoa=source)


__all__ = ["Automaton", "formula_aps", "from_hoa", "translate"]
