r"""Noisy and delayed sensors: error models, and the statistics of a run against its bound.

A sensor's error model gives the distribution of its answer at each state: a false-positive
rate (P(answer true | φ fails)) and a false-negative rate (P(answer false | φ holds)), or more
generally a likelihood table of k answers per state; answers to repeated queries in the same
state are independent. An answer may arrive ``delay`` rounds after the query (a round: one
system action and the environment's moves up to the next system turn).

On a game with such a sensor the planner keeps a posterior over its belief (the support stays
exact: an answer removes only the states where its likelihood is 0) and acts with f_P on the
credible set, the smallest set of the support holding 1 − δ of the posterior, sensing with
f_S on it otherwise (see docs/noisy.md for the rule, its fallback and the guarantee: under
the model, at most δ per decision of being unsafe for the true state, T·δ over T decisions).
With every rate 0 and no delay the planner is the exact composite strategy, decision for
decision.

On a game with random states the rule runs on the almost-sure region (Win₁ of
:func:`sensynth.solve`, whose :attr:`~sensynth.Solution.semantics` is ``"almost-sure"``): the
posterior moves random states by the game's own probabilities and only the environment's
states by ``env_weights``; a crash is still a step leaving Win₁, so the bound is on leaving
the almost-sure region. The reports of the rule's figures (``risk_bound``, ``crashes``: the
experiment's figures, ``sensynth run --json``, a sweep's table; :func:`risk_report`) carry
that ``semantics``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _core
from .errors import InvalidArgumentError
from .schema import suggest

#: Default risk δ per decision.
DEFAULT_RISK: float = _core.DEFAULT_RISK
#: Default reading budget per decision.
DEFAULT_READING_BUDGET: int = _core.DEFAULT_READING_BUDGET
#: Largest delay, in rounds.
MAX_DELAY: int = _core.MAX_DELAY
#: Most answers of a likelihood table (the core checks it too).
MAX_ANSWERS: int = 64


@dataclass(frozen=True)
class ErrorModel:
    """One sensor's error model.

    Attributes:
        false_positive: P(answer true | the formula fails), in [0, 1).
        false_negative: P(answer false | the formula holds), in [0, 1); the two sum below 1.
        delay: Rounds between the query and its answer (a round: one system action and the
            environment's moves after it).
        likelihood: Instead of the rates, a (states × k) table: P(answer j | state q) (rows
            sum to 1; states that read the same truth key share a row).
    """

    false_positive: float = 0.0
    false_negative: float = 0.0
    delay: int = 0
    likelihood: np.ndarray | None = None

    def as_core(self) -> dict[str, Any]:
        """The dict the core reads."""
        for what, v in (
            ("false_positive", self.false_positive),
            ("false_negative", self.false_negative),
        ):
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
                raise InvalidArgumentError(f"{what}: expected a number, got {v!r}")
        if isinstance(self.delay, bool) or not isinstance(self.delay, (int, np.integer)):
            raise InvalidArgumentError(f"delay: expected an integer, got {self.delay!r}")
        if not 0 <= self.delay <= MAX_DELAY:
            raise InvalidArgumentError(f"delay {self.delay} is not in [0, {MAX_DELAY}]")
        table = None
        if self.likelihood is not None:
            table = np.ascontiguousarray(self.likelihood, dtype=np.float64)
        return {
            "false_positive": float(self.false_positive),
            "false_negative": float(self.false_negative),
            "delay": int(self.delay),
            "likelihood": table,
        }

    @property
    def is_exact(self) -> bool:
        """Perfect and instantaneous?"""
        return (
            self.likelihood is None
            and self.false_positive == 0
            and self.false_negative == 0
            and self.delay == 0
        )


def _model(v: ErrorModel | Mapping[str, Any], base: ErrorModel, name: str) -> ErrorModel:
    if isinstance(v, ErrorModel):
        return v
    if not isinstance(v, Mapping):
        raise InvalidArgumentError(
            f"sensor {name!r}: expected an ErrorModel or a mapping, got {type(v).__name__}"
        )
    known = ("false_positive", "false_negative", "delay", "likelihood")
    for k in v:
        if k not in known:
            raise InvalidArgumentError(
                f"sensor {name!r}: unknown key {k!r}" + suggest(str(k), known)
            )
    return ErrorModel(
        false_positive=v.get("false_positive", base.false_positive),
        false_negative=v.get("false_negative", base.false_negative),
        delay=v.get("delay", base.delay),
        likelihood=v.get("likelihood", base.likelihood),
    )


def error_models(
    sensor_names: list[str],
    *,
    false_positive: float = 0.0,
    false_negative: float = 0.0,
    delay: int = 0,
    overrides: Mapping[str, ErrorModel | Mapping[str, Any]] | None = None,
) -> list[ErrorModel]:
    """One error model per sensor: the defaults, with per-sensor overrides by name.

    Raises:
        InvalidArgumentError: An override names an unknown sensor (with a did-you-mean).
    """
    base = ErrorModel(false_positive, false_negative, delay)
    out = {n: base for n in sensor_names}
    for name, v in (overrides or {}).items():
        if name not in out:
            raise InvalidArgumentError(
                f"unknown sensor {name!r} in the error overrides"
                + suggest(str(name), sensor_names[:50])
            )
        out[name] = _model(v, base, name)
    return [out[n] for n in sensor_names]


def truth_rows(value: Any) -> np.ndarray:
    """A likelihood table keyed by the sensor's truth, as written in files.

    Two rows,
    ``[[P(0 | φ fails), ..., P(k-1 | φ fails)], [P(0 | φ holds), ..., P(k-1 | φ holds)]]``
    (for a yes/no sensor answer 0 is "no" and 1 "yes": rates fp, fn are
    ``[[1 - fp, fp], [fn, 1 - fn]]``). Returned as a (2, k) float array.

    Raises:
        InvalidArgumentError: Not two rows of one length k in [2, 64] of numbers in [0, 1]
            each summing to 1 (within 1e-9); the message is one line.
    """
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise InvalidArgumentError(
            "likelihood: expected two rows, [[P(answer | false)...], [P(answer | true)...]]"
        )
    rows = []
    for name, row in zip(("false", "true"), value, strict=True):
        if not isinstance(row, (list, tuple)) or any(
            isinstance(p, bool) or not isinstance(p, (int, float)) for p in row
        ):
            raise InvalidArgumentError(f"likelihood: the row for {name} must be a list of numbers")
        rows.append([float(p) for p in row])
    k = len(rows[0])
    if len(rows[1]) != k:
        raise InvalidArgumentError(
            f"likelihood: the rows have {k} and {len(rows[1])} answers (one length k)"
        )
    if not 2 <= k <= MAX_ANSWERS:
        raise InvalidArgumentError(f"likelihood: {k} answers (2 to {MAX_ANSWERS})")
    for name, row in zip(("false", "true"), rows, strict=True):
        bad = [p for p in row if not 0.0 <= p <= 1.0]
        if bad:
            raise InvalidArgumentError(
                f"likelihood: the row for {name} has {bad[0]!r}, not a probability in [0, 1]"
            )
        if abs(sum(row) - 1.0) > 1e-9:
            raise InvalidArgumentError(
                f"likelihood: the row for {name} sums to {sum(row):.12g}, not 1"
            )
    return np.array(rows, dtype=np.float64)


def per_state(rows: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """A (2, k) truth-keyed table as one row per state (``truth``: the sensor's truth)."""
    return rows[np.asarray(truth, dtype=bool).astype(np.intp)]


def as_truth_rows(table: np.ndarray, truth: np.ndarray) -> list[list[float]] | None:
    """The two truth-keyed rows of a per-state table.

    None when the rows are not a function of the sensor's truth. A truth value no state has
    gets the other's row (no state reads it: the per-state table is the same).
    """
    truth = np.asarray(truth, dtype=bool)
    out: list[list[float] | None] = []
    for t in (False, True):
        sel = table[truth == t]
        if len(sel) and not np.all(sel == sel[0]):
            return None
        out.append([float(p) for p in sel[0]] if len(sel) else None)
    if out[0] is None and out[1] is None:
        return None
    return [r if r is not None else (out[1] or out[0]) for r in out]  # type: ignore[misc]


def wilson_interval(successes: int, trials: int, z: float = 1.959964) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion (95% by default)."""
    if trials <= 0:
        return 0.0, 1.0
    p = successes / trials
    d = 1 + z * z / trials
    c = (p + z * z / (2 * trials)) / d
    h = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / d
    return max(0.0, c - h), min(1.0, c + h)


def crash_rate(crashes: int, steps: int, *, per: int = 1000) -> tuple[float, float, float]:
    """Crashes per ``per`` steps with its 95% Wilson interval: (rate, low, high)."""
    lo, hi = wilson_interval(crashes, steps)
    return (per * crashes / steps if steps else 0.0), per * lo, per * hi


def risk_report(summary: Mapping[str, Any], semantics: str, *, per: int = 1000) -> dict[str, Any]:
    """The noisy rule's figures of a run, and the region they speak of.

    Args:
        summary: ``SimulationResult.summary()`` of the run.
        semantics: ``Solution.semantics`` of its game: ``"sure"``, or ``"almost-sure"`` (a
            crash is then a step leaving the almost-sure region).
        per: Steps the crash rate is counted per.

    Returns:
        ``semantics``, ``steps``, ``crashes``, ``crash_rate`` with its 95% interval
        (``crash_rate_low``, ``crash_rate_high``, per ``per`` steps), ``risk_bound`` and
        ``risk_spent``.
    """
    crashes, steps = int(summary["crashes"]), int(summary["steps"])
    rate, lo, hi = crash_rate(crashes, steps, per=per)
    return {
        "semantics": semantics,
        "steps": steps,
        "crashes": crashes,
        "crash_rate": rate,
        "crash_rate_low": lo,
        "crash_rate_high": hi,
        "risk_bound": float(summary["risk_bound"]),
        "risk_spent": float(summary.get("risk_spent", 0.0)),
    }


__all__ = [
    "DEFAULT_READING_BUDGET",
    "DEFAULT_RISK",
    "MAX_ANSWERS",
    "MAX_DELAY",
    "ErrorModel",
    "crash_rate",
    "as_truth_rows",
    "error_models",
    "per_state",
    "risk_report",
    "truth_rows",
    "wilson_interval",
]
