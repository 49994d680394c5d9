"""The controller decides exactly as recorded (tests/data/decision_traces.json).

The records were made by ``tests/data/make_decision_traces.py`` with the code before the
sensing search and the Reach tests were sped up; every mode must still choose the same
sensing actions and actions, leave the same sensing cache and visit the same search nodes.
"""

from __future__ import annotations

import json
import sys
from functools import cache
from pathlib import Path
from typing import Any

import pytest

DATA = Path(__file__).resolve().parent / "data"
sys.path.insert(0, str(DATA))

import make_decision_traces as rec  # noqa: E402

RECORDS = json.loads((DATA / "decision_traces.json").read_text())


@cache
def built(name: str) -> tuple[Any, Any, Any]:
    return rec.build(name)


@cache
def beliefs(name: str) -> list[list[int]]:
    return rec.scenario_beliefs(name, *built(name))


def test_the_records_match_the_generator():
    assert RECORDS["steps"] == rec.STEPS and RECORDS["query_budget"] == rec.QUERY_BUDGET
    assert sorted(RECORDS["scenarios"]) == sorted(rec.SCENARIOS)
    # The records hold every kind of answer, so that each is checked somewhere.
    kinds = {
        q[0] for r in RECORDS["scenarios"].values() for m in rec.MODES for q in r[m]["queries"]
    }
    assert kinds == {"reach", "sense", "unsolvable", "over_budget"}
    assert max(max(r["belief_sizes"], default=0) for r in RECORDS["scenarios"].values()) > 2000


@pytest.mark.parametrize("mode", rec.MODES)
@pytest.mark.parametrize("name", sorted(rec.SCENARIOS))
def test_runs_decide_as_recorded(name, mode):
    game, sol, env = built(name)
    expected = RECORDS["scenarios"][name]
    assert game.num_states == expected["states"]
    for want in expected[mode]["runs"]:
        got = rec.run_record(game, sol, env, mode, want["seed"])
        assert got == want, (name, mode, want["seed"])


@pytest.mark.parametrize("mode", rec.MODES)
@pytest.mark.parametrize("name", sorted(n for n, s in rec.SCENARIOS.items() if s[3]))
def test_sensing_queries_answer_as_recorded(name, mode):
    game, sol, _ = built(name)
    expected = RECORDS["scenarios"][name]
    bs = beliefs(name)
    # The queried beliefs come from the run of seed 0 in the paper's mode, itself checked by
    # test_runs_decide_as_recorded, and from a seeded draw.
    assert rec.beliefs_digest(bs) == expected["beliefs"]
    got = rec.query_records(game, sol, mode, bs)
    for b, g, w in zip(bs, got, expected[mode]["queries"]):
        assert g == w, (name, mode, len(b), b[:10])
