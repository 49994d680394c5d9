"""Games as Storm MDPs (DRN text), so that Storm's sound engine can check the oracle and a
strategy's value on games too big to enumerate. Only the text is written here; the callers
import stormpy (pytest.importorskip), which stays optional."""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction
from pathlib import Path
from typing import Any

import quant_reference as qr

F = Fraction


def mdp_choices(
    g: qr.QGame,
    prob: Sequence[dict[str, float] | None] | None,
    *,
    buchi: bool,
    fixed: qr.Strategy | None = None,
) -> list[list[dict[int, Fraction]]]:
    """The choices (distributions) of every state of the game read as an MDP: a choice per
    move of every choice state, but only the fixed one at the states of ``fixed`` (so that
    one player is left to choose). Random states' probabilities come from the description
    ``prob`` (uniform where None), not from the oracle's normalised copy. For Büchi, with
    the oracle's two sinks as states n (winning) and n + 1: doomed states and system dead
    ends move to n + 1, environment dead ends to n. For reachability (as reach_values reads
    it), a dead end loops on itself and doomed marks are ignored."""
    win, lose = g.n, g.n + 1
    rows: list[list[dict[int, Fraction]]] = []
    for q in range(g.n):
        if buchi and q in g.doomed:
            rows.append([{lose: F(1)}])
        elif not g.succ[q]:
            stop = q if not buchi else win if g.owner[q] == qr.ENVIRONMENT else lose
            rows.append([{stop: F(1)}])
        elif g.owner[q] == qr.RANDOM:
            given = None if prob is None else prob[q]
            row: dict[int, Fraction] = {}
            for a, d in g.succ[q].items():
                x = F(1, len(g.succ[q])) if given is None else F(given[a])
                row[d] = row.get(d, F(0)) + x
            rows.append([row])
        elif fixed is not None and q in fixed:
            rows.append([{g.succ[q][fixed[q]]: F(1)}])
        else:
            rows.append([{d: F(1)} for d in sorted(set(g.succ[q].values()))])
    return rows + [[{win: F(1)}], [{lose: F(1)}]] if buchi else rows


def drn(choices: list[list[dict[int, Fraction]]], labels: dict[str, set[int]]) -> str:
    """A Storm DRN MDP with these choices (state 0 initial), probabilities as exact
    fractions."""
    out = ["@type: MDP", "@parameters", "", "@reward_models", "", "@nr_states"]
    out += [str(len(choices)), "@nr_choices", str(sum(len(c) for c in choices)), "@model"]
    for q, cs in enumerate(choices):
        names = (["init"] if q == 0 else []) + [k for k, s in labels.items() if q in s]
        out.append(f"state {q} " + " ".join(names))
        for i, row in enumerate(cs):
            out.append(f"\taction {i}")
            out += [f"\t\t{d} : {x.numerator}/{x.denominator}" for d, x in sorted(row.items())]
    return "\n".join(out) + "\n"


def storm_values(
    sp: Any,
    path: Path,
    choices: list[list[dict[int, Fraction]]],
    labels: dict[str, set[int]],
    prop: str,
) -> list[float]:
    """Storm's value of ``prop`` at every state of the MDP, by its sound engine."""
    path.write_text(drn(choices, labels))
    model = sp.build_model_from_drn(str(path))
    res = sp.model_checking(
        model, sp.parse_properties(prop)[0], environment=sp.environments.sound()
    )
    return list(res.get_value_vector())
