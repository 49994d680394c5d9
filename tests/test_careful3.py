"""The careful user, third round (issue #31): bad input to the readers and exports, and the
traits of the field's own models, each on a small model written here.

Every test fails without its fix: the input used to be accepted, to raise a bare Python
error, to leave files behind, to be ignored, or to hide an answer.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

import sensynth as ss
from sensynth import cli
from sensynth.cli import main
from sensynth.io import MODEL_FORMATS, format_of, load_model
from sensynth.pomdp_file import parse_pomdp, read_pomdp
from sensynth.storm import PRISM_SUFFIXES, read_properties, split_properties

stormpy = pytest.importorskip("stormpy")

DATA = Path(__file__).parent / "data" / "storm"
EXAMPLES = Path(__file__).parent.parent / "examples" / "data"
POMDP = str(DATA / "pomdp.nm")
WON = 'Pmax=? [ F "won" ]'

#: A DTMC in PRISM's own suffix for DTMCs (.pm): a fair coin, then done.
DICE = """dtmc
module die
  s : [0..3] init 0;
  [] s=0 -> 0.5 : (s'=1) + 0.5 : (s'=2);
  [] s=1 -> (s'=3);
  [] s=2 -> (s'=3);
  [] s=3 -> true;
endmodule
label "done" = s=3;
"""

#: An MDP whose update leaves x's range [0..2] (x reaches 3).
OUT_OF_RANGE = """mdp
module m
  x : [0..2] init 0;
  [a] x<3 -> (x'=x+1);
endmodule
label "goal" = x=2;
"""

#: A stochastic multi-player game (stormpy's enum has no name for its type).
SMG = """smg
player p1 m1 endplayer
player p2 m2 endplayer
module m1
  x : [0..1] init 0;
  [a] x=0 -> (x'=1);
endmodule
module m2
  y : [0..1] init 0;
  [b] y=0 -> (y'=1);
endmodule
label "goal" = x=1;
"""

#: A Markov automaton (PRISM's .ma suffix).
MA = """ma
module m
  x : [0..1] init 0;
  [a] x=0 -> (x'=1);
  <> x=1 -> 2 : (x'=0);
endmodule
label "goal" = x=1;
"""

DRN_HEAD = "@type: {kind}\n@parameters\n\n@reward_models\n\n@nr_states\n{n}\n{choices}@model\n"


def drn(kind: str, n: int, body: str, choices: int | None = None) -> str:
    ch = "" if choices is None else f"@nr_choices\n{choices}\n"
    return DRN_HEAD.format(kind=kind, n=n, choices=ch) + body


#: Two listed states of an MDP: 0 chooses between reaching the goal 1 and staying.
MDP_BODY = (
    "state 0 init\n\taction 0\n\t\t1 : 1\n\taction 1\n\t\t0 : 1\n"
    "state 1 goal\n\taction 0\n\t\t1 : 1\n"
)


def write(tmp_path: Path, name: str, text: str) -> str:
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def run(capsys, *argv: str) -> tuple[int, str, str]:
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err.strip()


def run_json(capsys, *argv: str) -> tuple[int, dict, str]:
    rc, out, err = run(capsys, *argv, "--json")
    return rc, (json.loads(out) if out.strip() else {}), err


def one_line_2(rc: int, err: str, *fragments: str) -> None:
    assert rc == 2, err
    assert len(err.splitlines()) == 1, err
    assert "Traceback" not in err
    for f in fragments:
        assert f in err, err


# --------------------------------------------------------------------------------------------
# Inputs accepted that should be refused


def test_a_prism_update_out_of_its_range_is_refused(tmp_path, capsys):
    path = write(tmp_path, "range.nm", OUT_OF_RANGE)
    with pytest.raises(ss.ModelError, match="Value 3 is out of range for variable x"):
        ss.from_storm(path, property='Pmax=? [F "goal"]')
    rc, _, err = run(capsys, "solve", path, "--property", 'Pmax=? [F "goal"]')
    one_line_2(rc, err, "range.nm", "out of range")


#: Fifteen branches of 1/15: they sum to 1 in exact arithmetic only (the ATVA'20 grids).
FIFTEENTHS = (
    "dtmc\nmodule m\n  x : [0..15] init 0;\n  [] x=0 -> "
    + " + ".join(f"1/15 : (x'={i})" for i in range(1, 16))
    + ';\n  [] x>0 -> true;\nendmodule\nlabel "goal" = x>0;\n'
)


def test_probabilities_summing_to_one_only_exactly_still_build(tmp_path):
    # Storm's exploration checks would refuse this model; the range check must not.
    game = ss.from_storm(write(tmp_path, "f.pm", FIFTEENTHS), property='P=? [F "goal"]')
    assert ss.solve(game).initial_winning is True


def test_a_drn_file_declaring_more_states_than_it_lists_is_refused(tmp_path, capsys):
    path = write(tmp_path, "short.drn", drn("MDP", 3, MDP_BODY, choices=3))
    with pytest.raises(ss.FormatError, match="declares 3 states but the file lists 2"):
        ss.from_storm(path, property='Pmax=? [F "goal"]')
    rc, _, err = run(capsys, "solve", path, "--property", 'Pmax=? [F "goal"]')
    one_line_2(rc, err, "short.drn", "@nr_states")
    # A state id past the declared count is refused too.
    body = MDP_BODY.replace("state 1 goal", "state 5 goal").replace("1 : 1", "5 : 1")
    with pytest.raises(ss.FormatError, match="state 5 is listed"):
        ss.from_storm(write(tmp_path, "ids.drn", drn("MDP", 2, body, 3)), property="F true")


def test_constants_on_a_cassandra_file_are_refused(tmp_path, capsys):
    path = write(tmp_path, "t.pomdp", TINY_POMDP)
    rc, _, err = run(capsys, "exact", path, "--constants", "N=3")
    one_line_2(rc, err, "--constants: only for", ".pm", "t.pomdp")
    with pytest.raises(ss.InvalidArgumentError, match="constants: only for"):
        load_model(path, constants="N=3")


def test_max_nodes_reaches_the_closed_loop_or_is_refused(tmp_path, capsys):
    out = tmp_path / "loop.drn"
    args = [POMDP, "--constants", "PEEK=1", "--property", WON, "--sensor", "prize1"]
    rc, _, err = run(capsys, "export", *args, "--closed-loop", str(out), "--max-nodes", "1")
    one_line_2(rc, err, "--max-nodes", "more than 1 nodes")
    assert not out.exists()
    rc, _, err = run(
        capsys, "export", *args, "--closed-loop", str(out), "--mode", "exact", "--max-nodes", "9"
    )
    one_line_2(rc, err, "--max-nodes", "exact")
    assert not out.exists()


@pytest.mark.parametrize("flag", ["--python", "--dot"])
def test_closed_loop_with_python_or_dot_but_no_controller_is_refused(tmp_path, capsys, flag):
    out, extra = tmp_path / "loop.drn", tmp_path / "extra"
    args = [POMDP, "--constants", "PEEK=1", "--property", WON, "--sensor", "prize1"]
    rc, _, err = run(capsys, "export", *args, "--closed-loop", str(out), flag, str(extra))
    one_line_2(rc, err, flag, "--controller")
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------------------------
# Python errors instead of sensynth errors

TINY_POMDP = """states: 2
actions: go
observations: o
T: go
identity
O: go : * : o 1
target: 1
"""


def test_an_absurd_cassandra_count_is_a_budget_error_before_allocating(tmp_path, capsys):
    text = TINY_POMDP.replace("states: 2", "states: 100000000000")
    with pytest.raises(ss.BudgetError, match="100,000,000,000 states need about"):
        parse_pomdp(text, source="big.pomdp")
    path = write(tmp_path, "big.pomdp", text)
    rc, _, err = run(capsys, "exact", path)
    one_line_2(rc, err, "big.pomdp", "line 1", "memory budget")
    # A count that ids cannot number is a format error, whatever the budget.
    with pytest.raises(ss.FormatError, match="more than ids can number"):
        parse_pomdp(TINY_POMDP.replace("states: 2", "states: 99999999999999"), max_memory=2**62)
    # The budget is the caller's when given.
    with pytest.raises(ss.BudgetError, match="memory budget of"):
        parse_pomdp(TINY_POMDP.replace("states: 2", "states: 2000"), max_memory=1000)


@pytest.mark.parametrize("digit", ["²", "٣", "３"])
def test_a_non_ascii_digit_is_a_name_not_a_count(digit):
    # Python's isdigit() holds for these and int() refuses them: the file was a ValueError.
    text = TINY_POMDP.replace("states: 2", f"states: {digit}").replace("target: 1\n", "")
    assert parse_pomdp(text).states == [digit]
    with pytest.raises(ss.FormatError, match="line 7: unknown state '1'"):
        parse_pomdp(TINY_POMDP.replace("states: 2", f"states: {digit}"), source="d.pomdp")
    # Nor is it a state's number.
    with pytest.raises(ss.FormatError, match="unknown state"):
        parse_pomdp(TINY_POMDP.replace("target: 1", f"target: {digit}"), source="d.pomdp")


@pytest.mark.parametrize("prob", [["half", 0.5, None], [[0.5], 0.5, None], [{}, 0.5, None]])
def test_non_numeric_probabilities_are_an_invalid_argument(prob):
    with pytest.raises(ss.InvalidArgumentError, match="prob: expected a number"):
        ss.Game.explicit(
            owner=[3, 1],
            src=[0, 0, 1],
            action=["x", "y", "s"],
            dst=[1, 1, 1],
            prob=prob,
            sys_actions=["s"],
            env_actions=["x", "y"],
            initial=[0],
            accepting=[1],
        )


def test_storm_check_on_a_missing_or_foreign_file_is_a_format_error(tmp_path):
    with pytest.raises(ss.FormatError, match="not found"):
        ss.storm_check(tmp_path / "missing.drn")
    with pytest.raises(ss.FormatError, match="not a DRN file"):
        ss.storm_check(write(tmp_path, "x.drn", "hello\n"))
    with pytest.raises(ss.FormatError, match="no label F"):
        ss.storm_check(write(tmp_path, "m.drn", drn("MDP", 2, MDP_BODY, 3)))


# --------------------------------------------------------------------------------------------
# Files left behind: all or nothing, with /dev/full in each position

FULL = "/dev/full"


@pytest.mark.skipif(not os.path.exists(FULL), reason="no /dev/full")
@pytest.mark.parametrize("position", ["--controller", "--python", "--dot", "--closed-loop"])
def test_export_writes_every_output_or_none(tmp_path, capsys, position):
    targets = {
        "--controller": tmp_path / "c.json",
        "--python": tmp_path / "c.py",
        "--dot": tmp_path / "c.dot",
        "--closed-loop": tmp_path / "c.drn",
    }
    argv = ["export", POMDP, "--constants", "PEEK=1", "--property", WON, "--sensor", "prize1"]
    for flag, path in targets.items():
        argv += [flag, FULL if flag == position else str(path)]
    rc, _, err = run(capsys, *argv)
    one_line_2(rc, err, FULL)
    assert list(tmp_path.iterdir()) == []  # no output, no temporary file


@pytest.mark.skipif(not os.path.exists(FULL), reason="no /dev/full")
def test_together_writes_a_special_target_before_any_rename(tmp_path):
    from sensynth.output import OutputError, together, write_text

    with pytest.raises(OutputError, match="/dev/full"), together():
        write_text(tmp_path / "a.txt", "a")
        write_text(FULL, "b")
        write_text(tmp_path / "c.txt", "c")
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------------------------
# 1. The default objective no longer hides the answer


def test_almost_sure_is_answered_when_the_sure_part_gives_up(capsys):
    game = ss.load(EXAMPLES / "game.json")  # no random states: sure runs first
    r = ss.solve_exact(game, max_antichain=1)
    assert r.sure is None and r.almost_sure is True
    assert not r.complete and r.stopped.startswith("sure: antichain of 1")
    assert r.order == ("sure", "almost-sure")
    rc, doc, _ = run_json(capsys, "exact", str(EXAMPLES / "game.json"), "--max-antichain", "1")
    assert rc == 0 and doc["sure"] is None and doc["almost_sure"] is True
    assert doc["complete"] is False


def test_almost_sure_runs_first_on_a_probabilistic_model():
    game = ss.from_storm(POMDP, constants="PEEK=1", property=WON)
    r = ss.solve_exact(game, max_antichain=1)
    assert r.order[0] == "almost-sure" and r.almost_sure is True and r.sure is None
    # Lost almost surely: sure winning is lost too, and is not computed.
    game = ss.from_storm(POMDP, constants="PEEK=0", property=WON)
    r = ss.solve_exact(game)
    assert r.order == ("almost-sure",) and r.sure_implied
    assert (r.sure, r.almost_sure, r.complete) == (False, False, True)


def test_the_antichain_limit_is_an_option(capsys):
    assert cli.DEFAULT_MAX_ANTICHAIN == ss.exact.DEFAULT_MAX_ANTICHAIN
    game = str(EXAMPLES / "game.json")
    rc, _, err = run(capsys, "exact", game, "--max-antichain", "5", "--mode", "explicit")
    one_line_2(rc, err, "--max-antichain", "--mode explicit")
    rc, _, err = run(capsys, "exact", game, "--max-antichain", "5", "--objective", "almost-sure")
    one_line_2(rc, err, "--max-antichain")


# --------------------------------------------------------------------------------------------
# 2. solve says that it ignores the observations


def test_solve_on_a_pomdp_says_the_observations_are_ignored(capsys):
    args = ["solve", POMDP, "--constants", "PEEK=0", "--property", WON]
    rc, doc, _ = run_json(capsys, *args)
    assert rc == 0 and doc["initial_winning"] is True and doc["observations"] == "ignored"
    rc, out, _ = run(capsys, *args)
    assert "sensynth exact" in out and "ignored" in out
    rc, doc, _ = run_json(capsys, "solve", str(DATA / "mdp.nm"), "--constants", "N=3",
                          "--property", 'Pmax=? [F "goal"]')  # fmt: skip
    assert doc["observations"] == "full"


# --------------------------------------------------------------------------------------------
# 3. Files that Storm reads


def test_one_suffix_list_for_the_cli_and_the_readers(tmp_path, capsys):
    for suffix in (".pm", ".sm", ".ma", ".nm", ".prism"):
        assert format_of(f"m{suffix}") == "prism" and suffix in PRISM_SUFFIXES
    assert MODEL_FORMATS[".pomdp"] == "cassandra" and format_of("x.JSON") == "json"
    pm = write(tmp_path, "dice.pm", DICE)
    rc, doc, _ = run_json(capsys, "solve", pm, "--property", 'P=? [F "done"]')
    assert rc == 0 and doc["initial_winning"] is True
    # Without --property: the property is missing, not "invalid JSON".
    rc, _, err = run(capsys, "solve", pm)
    one_line_2(rc, err, "dice.pm", "no property")
    rc, _, err = run(capsys, "solve", write(tmp_path, "a.ma", MA), "--property", 'P=? [F "goal"]')
    one_line_2(rc, err, "a.ma", "model type MA")
    rc, _, err = run(capsys, "solve", str(DATA / "ctmc.sm"), "--property", 'P=? [F "a"]')
    one_line_2(rc, err, "ctmc.sm", "model type CTMC")


def test_a_drn_file_without_nr_choices_is_read(tmp_path):
    game = ss.from_storm(write(tmp_path, "m.drn", drn("MDP", 2, MDP_BODY)), property='F "goal"')
    assert ss.solve(game).initial_winning is True
    assert game.sys_actions == ["#0", "#1"]  # no choice labels without @nr_choices


def test_cassandra_rows_off_by_a_few_millionths_are_read(tmp_path):
    text = TINY_POMDP.replace("T: go\nidentity", "T: go\n0.499998 0.499998\n0.000004 0.999998")
    game = read_pomdp("r.pomdp", text=text)
    assert ss.solve(game).initial_winning is True
    far = TINY_POMDP.replace("T: go\nidentity", "T: go\n0.4999 0.4999\n0 1")
    with pytest.raises(ss.FormatError, match=r"sum to 0\.9998, not 1 \(within 1e-05\)"):
        read_pomdp("r.pomdp", text=far)


PROPS = """// reaching the end, two ways
"done": P=? [ F "done" ];  // by its label
"var": P=? [ F s=3 ];
// and a third, unnamed
P>=1 [ F s>=1 ]
"""


def test_a_property_file_with_names_and_comments(tmp_path, capsys):
    pm, props = write(tmp_path, "dice.pm", DICE), write(tmp_path, "dice.props", PROPS)
    assert [line for _, line in split_properties(PROPS)] == [2, 3, 5]
    assert [p.name for p in read_properties(props)] == ["done", "var", None]
    for which in ("done", "var", "2", 1):
        assert ss.solve(ss.from_storm(pm, property=props, select=which)).initial_winning
    with pytest.raises(ss.InvalidArgumentError, match="3 properties .*choose one"):
        ss.from_storm(pm, property=props)
    with pytest.raises(ss.InvalidArgumentError, match="no property 'nope'"):
        ss.from_storm(pm, property=props, select="nope")
    rc, doc, _ = run_json(capsys, "solve", pm, "--property", props, "var")
    assert rc == 0 and doc["initial_winning"] is True
    rc, _, err = run(capsys, "solve", pm, "--property", props)
    one_line_2(rc, err, "3 properties")
    # The text of several properties works too.
    game = ss.from_storm(pm, property='P=? [F "done"]; P=? [G "done"]', select=1)
    assert ss.solve(game).initial_winning is False
    with pytest.raises(ss.SpecError, match="line 1: property .*constant definitions"):
        read_properties(write(tmp_path, "c.props", "const int K = 3;\nP=? [F s=K]\n"))


def test_expression_atoms_are_evaluated_by_storm(tmp_path):
    pm = write(tmp_path, "dice.pm", DICE)
    for prop, want in [
        ("P=? [F s=3]", True),
        ("P=? [F s=1]", False),
        ('P=? [!"done" U (s=3 | s=1)]', True),
        ("P=? [G s<=3]", True),
        ("P=? [GF s!=3]", False),  # LTL through the product
    ]:
        assert ss.solve(ss.from_storm(pm, property=prop)).initial_winning is want, prop
    with pytest.raises(ss.SpecError, match="'t = 3' is not an expression over the model"):
        ss.from_storm(pm, property="P=? [F t=3]")
    # A DRN file has labels only: the reason is said.
    drn_path = write(tmp_path, "m.drn", drn("MDP", 2, MDP_BODY, 3))
    with pytest.raises(ss.SpecError, match="only a PRISM or JANI program has"):
        ss.from_storm(drn_path, property="Pmax=? [F x=1]")


# --------------------------------------------------------------------------------------------
# 4. A PRISM SMG


def test_a_prism_smg_is_one_line_and_exit_2(tmp_path, capsys):
    path = write(tmp_path, "game.prism", SMG)
    with pytest.raises(ss.ModelError, match="SMG"):
        ss.from_storm(path, property='Pmax=? [F "goal"]')
    rc, _, err = run(capsys, "solve", path, "--property", 'Pmax=? [F "goal"]')
    one_line_2(rc, err, "game.prism", "SMG", "DTMCs, MDPs and POMDPs")


# --------------------------------------------------------------------------------------------
# 5. Budgets on model files


def test_max_memory_is_checked_on_model_files(tmp_path, capsys):
    mdp = str(DATA / "mdp.nm")
    with pytest.raises(ss.BudgetError, match="over the memory budget"):
        ss.from_storm(mdp, constants="N=3", property='Pmax=? [F "goal"]', max_memory=1000)
    rc, _, err = run(
        capsys, "solve", mdp, "--constants", "N=3", "--property", 'Pmax=? [F "goal"]',
        "--max-memory", "0.000001",
    )  # fmt: skip
    one_line_2(rc, err, "memory budget", "--max-memory")
    path = write(tmp_path, "t.pomdp", TINY_POMDP.replace("states: 2", "states: 5000"))
    rc, _, err = run(capsys, "exact", path, "--max-memory", "0.0001")
    one_line_2(rc, err, "t.pomdp", "memory budget")


def test_max_states_is_checked_on_the_explicit_game_of_a_model_file(capsys):
    mdp = str(DATA / "mdp.nm")
    with pytest.raises(ss.BudgetError, match="over the budget of 5"):
        ss.from_storm(mdp, constants="N=3", property='Pmax=? [F "goal"]', max_states=5)
    rc, _, err = run(
        capsys, "solve", mdp, "--constants", "N=3", "--property", 'Pmax=? [F "goal"]',
        "--max-states", "5",
    )  # fmt: skip
    one_line_2(rc, err, "--max-states")
    with pytest.raises(ss.BudgetError, match="pairs"):
        read_pomdp("t.pomdp", text=TINY_POMDP, max_states=1)


def test_an_exhausted_exact_budget_is_a_result_as_the_readme_says(capsys):
    rc, doc, _ = run_json(capsys, "exact", str(EXAMPLES / "game.json"), "--max-sets", "1")
    assert rc == 0 and doc["complete"] is False and doc["stopped"]
    readme = (Path(__file__).parent.parent / "README.md").read_text()
    assert "an `exact` or `verify` run that stops at its own budget" in readme


# --------------------------------------------------------------------------------------------
# 6. Cassandra targets


def test_cassandra_targets_and_avoid_on_the_command_line(tmp_path, capsys):
    path = write(tmp_path, "t.pomdp", TINY_POMDP.replace("target: 1\n", ""))
    rc, _, err = run(capsys, "exact", path)
    one_line_2(rc, err, "no target", "--target")
    rc, doc, _ = run_json(capsys, "exact", path, "--target", "1")
    assert rc == 0 and doc["almost_sure"] is False  # identity: state 0 never reaches 1
    rc, doc, _ = run_json(capsys, "exact", path, "--target-observation", "o")
    assert rc == 0 and doc["almost_sure"] is True
    rc, doc, _ = run_json(capsys, "exact", path, "--target", "0", "--target", "1")
    assert rc == 0 and doc["almost_sure"] is True
    rc, _, err = run(capsys, "exact", path, "--target", "7")
    one_line_2(rc, err, "unknown state '7'")
    # A property naming a label that nothing gives is refused, not answered "no".
    rc, _, err = run(capsys, "exact", path, "--property", 'Pmax=? [F "target"]')
    one_line_2(rc, err, "unknown label 'target'")
    rc, _, err = run(capsys, "solve", str(EXAMPLES / "game.json"), "--avoid", "1")
    one_line_2(rc, err, "--avoid: only for .pomdp")


# --------------------------------------------------------------------------------------------
# 7. The explanation of a losing verification


GUESS = {
    "format": "sensynth-game",
    "version": 1,
    "kind": "game",
    # 0 and 1 look alike; 0 must play a, 1 must play b: a dead end at the initial belief.
    "states": [
        {"owner": 1, "obs": 0},
        {"owner": 1, "obs": 0},
        {"owner": 1, "obs": 1, "accepting": True},
        {"owner": 1, "obs": 2},
    ],
    "initial": [0, 1],
    "transitions": [[0, "a", 2], [0, "b", 3], [1, "a", 3], [1, "b", 2], [2, "a", 2], [3, "a", 3]],
}


def test_verify_names_a_dead_end_at_the_initial_belief_not_an_empty_loop(tmp_path, capsys):
    path = write(tmp_path, "guess.json", json.dumps(GUESS))
    rc, out, _ = run(capsys, "verify", path)
    assert rc == 0
    assert "looping true states" not in out and "avoid F forever" not in out
    assert "dead end at the initial belief" in " ".join(out.split())


# --------------------------------------------------------------------------------------------
# 8. Names, the DRN route, the closed loop's cost


def test_states_are_named_by_their_variable_values(capsys):
    game = ss.from_storm(POMDP, constants="PEEK=1", property=WON)
    names = {game.state_name(q) for q in range(game.num_states)}
    assert "!placed, prize=0, opened=0, seen=0" in names
    assert "placed, prize=1, opened=1, seen=0" in names  # a true Boolean keeps its name
    rc, out, _ = run(capsys, "solve", str(DATA / "mdp.nm"), "--constants", "N=3",
                     "--property", 'Pmax=? [F "goal"]')  # fmt: skip
    assert "x=0" in out and "s0" not in out


def test_the_drn_route_keeps_the_verdicts_and_the_action_names(tmp_path):
    sp = ss.storm.stormpy_module()
    model, _ = ss.storm.load_storm_model(POMDP, constants="PEEK=1")
    out = tmp_path / "pomdp.drn"
    sp.io.export_to_drn(model, str(out))
    a = ss.from_storm(POMDP, constants="PEEK=1", property=WON)
    b = ss.from_storm(out, property=WON)
    assert a.sys_actions == b.sys_actions and a.num_states == b.num_states
    for g in (a, b):
        r = ss.solve_exact(g, objective="almost-sure")
        assert r.almost_sure is True


def test_the_closed_loop_export_is_budgeted_and_its_cost_said(tmp_path, capsys):
    from sensynth.closed_loop_export import cost

    assert cost(1000, 2_800 * 10) == (10, 2_100, 28_000)
    out = tmp_path / "loop.drn"
    args = ["export", POMDP, "--constants", "PEEK=1", "--property", WON, "--sensor", "prize1"]
    for mode in ("exact", "paper"):
        rc, _, err = run(
            capsys, *args, "--closed-loop", str(out), "--mode", mode, "--max-configurations", "2"
        )
        one_line_2(rc, err, "--max-configurations", "more than 2 configurations")
        assert not out.exists()
    rc, _, err = run(capsys, *args, "--closed-loop", str(out), "--max-memory", "0.00001")
    one_line_2(rc, err, "memory budget")
    rc, _, err = run(capsys, *args, "--controller", str(tmp_path / "c.json"),
                     "--max-configurations", "9")  # fmt: skip
    one_line_2(rc, err, "--max-configurations", "--closed-loop")


# --------------------------------------------------------------------------------------------
# Found on the way: more options that were silently ignored, readers that disagreed


def test_gif_steps_without_a_gif_is_refused(capsys):
    rc, _, err = run(capsys, "wumpus", "--gif-steps", "5", "--steps", "3")
    one_line_2(rc, err, "--gif-steps", "--gif")


def test_solve_reads_a_scenario_as_every_command_does(capsys):
    scenario = Path(ss.__file__).parent / "gridworld" / "scenarios" / "wumpus7.toml"
    rc, doc, _ = run_json(capsys, "solve", str(scenario))
    assert rc == 0 and doc["initial_winning"] is True


def test_pgsolver_says_how_it_wrote_random_states(tmp_path, capsys):
    out = tmp_path / "g.pg"
    rc, text, _ = run(capsys, "solve", str(DATA / "mdp.nm"), "--constants", "N=3",
                      "--property", 'Pmax=? [F "goal"]', "--pgsolver", str(out))  # fmt: skip
    assert rc == 0 and out.exists() and "sure question" in text


def test_a_uniform_or_identity_matrix_is_budgeted_not_built_dense():
    # T: a identity on |S| states took |S|² entries; T: a uniform is checked before it is built.
    big = TINY_POMDP.replace("states: 2", "states: 20000").replace("target: 1", "target: 19999")
    pf = parse_pomdp(big)
    assert pf.transition[(0, 7)] == {7: 1.0}
    with pytest.raises(ss.BudgetError, match="line 4: T: 400,000,000 probabilities"):
        parse_pomdp(big.replace("T: go\nidentity", "T: go\nuniform"), max_memory=10**9)


def test_verify_refuses_composite_options_with_an_exact_controller():
    game = ss.load(EXAMPLES / "game.json")
    r = ss.solve_exact(game, objective="almost-sure")
    assert ss.verify(game, controller=r).almost_sure is True
    with pytest.raises(ss.InvalidArgumentError, match="mode='rank' is an option of the composite"):
        ss.verify(game, controller=r, mode="rank")
    with pytest.raises(ss.InvalidArgumentError, match="sensing_budget=5"):
        ss.verify(game, controller=r, sensing_budget=5)


def test_max_memory_reaches_the_product_of_an_ltl_property(tmp_path):
    # The model itself is tiny; the product with GF's automaton is what the budget refuses.
    pm = write(tmp_path, "dice.pm", DICE)
    game = ss.from_storm(pm, property='P=? [GF "done"]', max_memory=2**30)
    assert ss.solve(game).initial_winning is True
    with pytest.raises(ss.BudgetError, match="memory budget"):
        ss.storm.game_of_model(
            ss.storm.explicit_model(ss.storm.load_storm_model(pm)[0], source=pm),
            'P=? [GF "done"]',
            max_memory=64,
        )
