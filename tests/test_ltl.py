import itertools

import pytest

import sensynth as ss


def _spot():
    import spot

    return spot


@pytest.mark.parametrize(
    "formula",
    ["GF a", "G !b", "GF(r1 & F(r2 & F r3)) & G !crash", "F a", "a U b", "GF a & GF b", "true"],
)
def test_spot_automaton_is_complete_deterministic_state_based_buchi(formula):
    spot = _spot()
    aut = ss.translate(formula)
    parsed = spot.automaton(aut.hoa)
    assert spot.is_deterministic(parsed)
    assert spot.is_complete(parsed)
    assert parsed.prop_state_acc().is_true() or parsed.num_sets() == 0
    assert parsed.acc().is_buchi() or parsed.num_sets() == 0
    # Our table agrees with Spot on the language of many random lasso words.
    aps = aut.aps
    letters = [frozenset(c) for r in range(len(aps) + 1) for c in itertools.combinations(aps, r)]
    for prefix in itertools.product(letters, repeat=2):
        for cycle in itertools.product(letters, repeat=min(2, len(letters))):
            word = spot.parse_word(
                ";".join(_lit(a, aps) for a in prefix)
                + ";cycle{"
                + ";".join(_lit(a, aps) for a in cycle)
                + "}"
            )
            expected = parsed.intersects(word.as_automaton())
            assert _accepts(aut, list(prefix), list(cycle)) == expected


def _lit(letter, aps):
    if not aps:
        return "1"
    return "&".join(p if p in letter else f"!{p}" for p in aps)


def _accepts(aut, prefix, cycle):
    h = aut.initial
    for a in prefix:
        h = aut.step(h, a)
    # Iterate the cycle until the automaton state at its start repeats.
    seen = {}
    visits = []
    while h not in seen:
        seen[h] = len(visits)
        acc = False
        for a in cycle:
            h = aut.step(h, a)
            acc |= bool(aut.accepting[h])
        visits.append(acc)
    return any(visits[seen[h] :])


def test_no_dba_is_a_clear_error():
    with pytest.raises(ss.SpecError, match="no deterministic Büchi automaton.*persistence"):
        ss.translate("FG a")


def test_unknown_proposition_names_it_and_the_known_ones():
    with pytest.raises(ss.SpecError, match=r"unknown proposition 'c'.*known: a, b"):
        ss.translate("GF c", props=["a", "b"])


def test_parse_error():
    with pytest.raises(ss.SpecError, match="cannot parse"):
        ss.translate("G (a &")


HOA_ND = """HOA: v1
States: 2
Start: 0
AP: 1 "a"
Acceptance: 1 Inf(0)
--BODY--
State: 0
[0] 0
[t] 1
State: 1 {0}
[t] 1
--END--
"""


def test_hoa_rejects_nondeterminism_and_non_buchi():
    with pytest.raises(ss.SpecError, match="not deterministic"):
        ss.from_hoa(HOA_ND)
    with pytest.raises(ss.SpecError, match="not a Büchi"):
        ss.from_hoa(HOA_ND.replace("1 Inf(0)", "2 Inf(0)&Inf(1)"))
    with pytest.raises(ss.FormatError, match="HOA line"):
        ss.from_hoa(
            "HOA: v1\nStates: 1\nStart: 0\nAcceptance: 1 Inf(0)\n--BODY--\nState: 0\n[0 1\n--END--\n"
        )


def test_hoa_from_spot_roundtrip_and_file(tmp_path):
    aut = ss.translate("GF a")
    p = tmp_path / "a.hoa"
    p.write_text(aut.hoa)
    b = ss.from_hoa(p)
    assert b.num_states == aut.num_states and b.aps == aut.aps
    with pytest.raises(ss.FormatError, match="cannot read"):
        ss.from_hoa(tmp_path / "missing.hoa")


def test_transition_based_hoa_from_spot():
    spot = _spot()
    tba = spot.translate("GF a & GF b", "Buchi", "deterministic", "complete")
    aut = ss.from_hoa(tba.to_str("hoa"))
    # GF a & GF b: a then b then a... must accept; only a forever must not.
    assert _accepts(aut, [], [frozenset({"a"}), frozenset({"b"})])
    assert not _accepts(aut, [], [frozenset({"a"})])
