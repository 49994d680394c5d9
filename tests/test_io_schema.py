"""The JSON game format's schema: a corpus of malformed files, lines of keys, round trips.

Every malformed file must fail fast with one line naming the file, the line and the JSON path
of what is wrong (``game.json:12: states[2].owner: ...``), with the documented class: a
malformed document is a FormatError; a well-formed document of an inconsistent model is the
core's ModelError (or SpecError), prefixed with the file.
"""

import copy
import json
import re
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import sensynth as ss
import sensynth.io
from sensynth.io import find_line, game_to_dict
from sensynth.schema import MAX_LOCATED, key_path
from strategies import ENV_ACTIONS, SYS_ACTIONS, ref_games

DATA = Path(__file__).parent / "data"
GAME = json.loads((DATA / "tiny_game.json").read_text())
ARENA = json.loads((DATA / "tiny_arena.json").read_text())


# --- the corpus: documents with one fault ---------------------------------------------------


@dataclass(frozen=True)
class Doc:
    """A fault made by ``change`` in a copy of ``base``, reported at ``path``."""

    change: Callable[[dict[str, Any]], Any]
    path: tuple[str | int, ...]
    fragment: str
    exc: type = ss.FormatError
    base: str = "game"


def put(*path: str | int, value: Any) -> Callable[[dict[str, Any]], None]:
    def change(doc: dict[str, Any]) -> None:
        node: Any = doc
        for k in path[:-1]:
            node = node[k]
        node[path[-1]] = value

    return change


def drop(*path: str | int) -> Callable[[dict[str, Any]], None]:
    def change(doc: dict[str, Any]) -> None:
        node: Any = doc
        for k in path[:-1]:
            node = node[k]
        del node[path[-1]]

    return change


def rename(old: str, new: str, *path: str | int) -> Callable[[dict[str, Any]], None]:
    def change(doc: dict[str, Any]) -> None:
        node: Any = doc
        for k in path:
            node = node[k]
        node[new] = node.pop(old)

    return change


def both(*changes: Callable[[dict[str, Any]], Any]) -> Callable[[dict[str, Any]], None]:
    def change(doc: dict[str, Any]) -> None:
        for c in changes:
            c(doc)

    return change


HOA = ss.translate("GF goal").hoa

DOCS: dict[str, Doc] = {
    # typos, at every level, with their did-you-mean
    "typo transitions": Doc(
        rename("transitions", "transitons"), ("transitons",), r"did you mean 'transitions'\?"
    ),
    "typo initial": Doc(rename("initial", "intial"), ("intial",), r"did you mean 'initial'\?"),
    "typo sensors": Doc(rename("sensors", "sensor"), ("sensor",), r"did you mean 'sensors'\?"),
    "typo predicates": Doc(
        put("predicate", value={"p": [0]}), ("predicate",), r"did you mean 'predicates'\?"
    ),
    "typo states": Doc(rename("states", "stats"), ("stats",), r"did you mean 'states'\?"),
    "typo format": Doc(
        rename("format", "fromat"), ("format",), r"missing key 'format' \(is 'fromat' a misspel"
    ),
    "typo version": Doc(
        rename("version", "versoin"), ("version",), r"missing key 'version' \(is 'versoin'"
    ),
    "typo kind": Doc(rename("kind", "knid"), ("kind",), r"missing key 'kind' \(is 'knid'"),
    "typo owner": Doc(
        rename("owner", "ownr", "states", 2), ("states", 2, "ownr"), r"did you mean 'owner'\?"
    ),
    "typo obs": Doc(rename("obs", "ob", "states", 1), ("states", 1, "ob"), r"did you mean 'obs'"),
    "typo accepting": Doc(
        rename("accepting", "acepting", "states", 3),
        ("states", 3, "acepting"),
        r"did you mean 'accepting'\?",
    ),
    "typo name": Doc(rename("name", "nmae", "states", 0), ("states", 0, "nmae"), "'name'"),
    "typo doomed": Doc(put("states", 1, "doomd", value=True), ("states", 1, "doomd"), "'doomed'"),
    "typo sensor true": Doc(
        rename("true", "ture", "sensors", 0), ("sensors", 0, "ture"), r"did you mean 'true'\?"
    ),
    "typo sensor enabled": Doc(
        rename("enabled", "enabeld", "sensors", 0), ("sensors", 0, "enabeld"), "'enabled'"
    ),
    "typo labels": Doc(
        rename("labels", "label", "states", 1), ("states", 1, "label"), "'labels'", base="arena"
    ),
    "typo props": Doc(put("prop", value=["goal"]), ("prop",), "'props'", base="arena"),
    "typo spec": Doc(rename("spec", "specs"), ("specs",), r"did you mean 'spec'\?", base="arena"),
    "unknown key far from any": Doc(
        put("colour", value="red"), ("colour",), r"unknown key 'colour' \(known: format, version"
    ),
    "unknown state key": Doc(
        put("states", 0, "color", value=1), ("states", 0, "color"), r"known: owner, obs, name"
    ),
    # keys of the other kind
    "labels in a game": Doc(
        put("states", 0, "labels", value=["a"]), ("states", 0, "labels"), 'kind "arena" files'
    ),
    "spec in a game": Doc(put("spec", value="GF a"), ("spec",), 'belongs to kind "arena"'),
    "accepting in an arena": Doc(
        put("states", 0, "accepting", value=True),
        ("states", 0, "accepting"),
        'kind "game" files',
        base="arena",
    ),
    "doomed in an arena": Doc(
        put("states", 0, "doomed", value=True), ("states", 0, "doomed"), "game", base="arena"
    ),
    # the header
    "format other": Doc(
        put("format", value="sensynth-sensing-cache"), ("format",), 'expected "sensynth-game"'
    ),
    "format a number": Doc(put("format", value=1), ("format",), r"got 1 \(an integer\)"),
    "version 2": Doc(put("version", value=2), ("version",), "knows version 1"),
    "version 1.0": Doc(put("version", value=1.0), ("version",), r"got 1\.0 \(a float\)"),
    "version true": Doc(put("version", value=True), ("version",), r"got true \(a boolean\)"),
    "version a string": Doc(put("version", value="1"), ("version",), r'got "1" \(a string\)'),
    "kind misspelt": Doc(put("kind", value="gmae"), ("kind",), r"did you mean 'game'\?"),
    "kind a number": Doc(put("kind", value=1), ("kind",), r'expected one of "game", "arena"'),
    # states
    "states null": Doc(put("states", value=None), ("states",), "expected an array of state obj"),
    "states an object": Doc(put("states", value={}), ("states",), r"got \{\} \(an object\)"),
    "states empty": Doc(put("states", value=[]), ("states",), "non-empty array of state objects"),
    "state a number": Doc(put("states", 1, value=5), ("states", 1), "expected an object"),
    "owner missing": Doc(drop("states", 3, "owner"), ("states", 3, "owner"), "missing key 'owner'"),
    "owner 1.0": Doc(put("states", 0, "owner", value=1.0), ("states", 0, "owner"), r"1\.0"),
    "owner true": Doc(put("states", 0, "owner", value=True), ("states", 0, "owner"), "true"),
    "owner 4": Doc(put("states", 0, "owner", value=4), ("states", 0, "owner"), "must be 1 .* 2"),
    "owner 0": Doc(put("states", 1, "owner", value=0), ("states", 1, "owner"), "environment"),
    "owner a string": Doc(put("states", 0, "owner", value="1"), ("states", 0, "owner"), "string"),
    "owner null": Doc(put("states", 0, "owner", value=None), ("states", 0, "owner"), "null"),
    "obs 0.5": Doc(put("states", 0, "obs", value=0.5), ("states", 0, "obs"), r"0\.5 \(a float"),
    "obs -1": Doc(put("states", 0, "obs", value=-1), ("states", 0, "obs"), "must be >= 0"),
    "obs 2**32": Doc(put("states", 0, "obs", value=2**32), ("states", 0, "obs"), r"< 2\^32"),
    "obs 10**20": Doc(put("states", 0, "obs", value=10**20), ("states", 0, "obs"), r"< 2\^32"),
    "obs true": Doc(put("states", 0, "obs", value=True), ("states", 0, "obs"), "boolean"),
    "obs null": Doc(put("states", 0, "obs", value=None), ("states", 0, "obs"), "leave the key out"),
    "name a number": Doc(put("states", 0, "name", value=5), ("states", 0, "name"), "a string"),
    "name a list": Doc(put("states", 0, "name", value=["a"]), ("states", 0, "name"), "an array"),
    "accepting 1": Doc(
        put("states", 0, "accepting", value=1), ("states", 0, "accepting"), "true or false"
    ),
    "accepting a string": Doc(
        put("states", 0, "accepting", value="true"), ("states", 0, "accepting"), "a string"
    ),
    "doomed 0": Doc(put("states", 0, "doomed", value=0), ("states", 0, "doomed"), "boolean"),
    "labels a string": Doc(
        put("states", 1, "labels", value="goal"),
        ("states", 1, "labels"),
        "expected an array of proposition names",
        base="arena",
    ),
    "label a number": Doc(
        put("states", 1, "labels", value=[1]), ("states", 1, "labels", 0), "a string", base="arena"
    ),
    # initial
    "initial missing": Doc(drop("initial"), ("initial",), "missing key 'initial'"),
    "initial a number": Doc(put("initial", value=0), ("initial",), "an array of state ids"),
    "initial empty": Doc(put("initial", value=[]), ("initial",), "non-empty array of state ids"),
    "initial 0.5": Doc(put("initial", value=[0.5]), ("initial", 0), r"state id .* 0\.5"),
    "initial a string id": Doc(put("initial", value=["0"]), ("initial", 0), "a string"),
    "initial true": Doc(put("initial", value=[True]), ("initial", 0), "a boolean"),
    "initial null id": Doc(put("initial", value=[None]), ("initial", 0), "null"),
    "initial -1": Doc(put("initial", value=[-1]), ("initial", 0), "state -1 does not exist"),
    "initial 4 of 4": Doc(
        put("initial", value=[0, 4]), ("initial", 1), r"state 4 does not exist \(the file has 4"
    ),
    # transitions
    "transitions 5": Doc(put("transitions", value=5), ("transitions",), "an array of .*src"),
    "transitions null": Doc(put("transitions", value=None), ("transitions",), "leave the key"),
    "transition short": Doc(
        put("transitions", 1, value=[0, "N"]), ("transitions", 1), r'\[src, "action", dst\]'
    ),
    "transition empty": Doc(put("transitions", 0, value=[]), ("transitions", 0), r"got \[\]"),
    "transition long": Doc(
        put("transitions", 0, value=[0, "N", 1, 0.5, 2]), ("transitions", 0), "dst"
    ),
    "transition an object": Doc(
        put("transitions", 0, value={"src": 0}), ("transitions", 0), "an object"
    ),
    "transition action a number": Doc(
        put("transitions", 2, 1, value=5), ("transitions", 2, 1), "action name"
    ),
    "transition action null": Doc(
        put("transitions", 2, 1, value=None), ("transitions", 2, 1), "null"
    ),
    "transition src a float": Doc(
        put("transitions", 3, 0, value=2.0), ("transitions", 3, 0), r"2\.0 \(a float"
    ),
    "transition src a string": Doc(
        put("transitions", 3, 0, value="2"), ("transitions", 3, 0), "a string"
    ),
    "transition to 9": Doc(
        put("transitions", 0, 2, value=9), ("transitions", 0, 2), "state 9 does not exist"
    ),
    "transition to 10**20": Doc(
        put("transitions", 0, 2, value=10**20), ("transitions", 0, 2), "does not exist"
    ),
    "transition from -1": Doc(
        put("transitions", 4, 0, value=-1), ("transitions", 4, 0), "state -1"
    ),
    # sensors
    "sensors 5": Doc(put("sensors", value=5), ("sensors",), "an array of sensor objects"),
    "sensors null": Doc(put("sensors", value=None), ("sensors",), "null"),
    "sensor a string": Doc(put("sensors", 0, value="s"), ("sensors", 0), "expected an object"),
    "sensor without name": Doc(
        drop("sensors", 0, "name"), ("sensors", 0, "name"), "missing key 'name'"
    ),
    "sensor name a number": Doc(put("sensors", 0, "name", value=5), ("sensors", 0, "name"), "str"),
    "sensor true 'all'": Doc(
        put("sensors", 0, "true", value="all"), ("sensors", 0, "true"), "array of state ids"
    ),
    "sensor true 1.5": Doc(
        put("sensors", 0, "true", value=[1.5]), ("sensors", 0, "true", 0), "state id"
    ),
    "sensor true 5": Doc(
        put("sensors", 0, "true", value=[1, 5]), ("sensors", 0, "true", 1), "state 5 does not"
    ),
    "sensor enabled null": Doc(
        put("sensors", 0, "enabled", value=None), ("sensors", 0, "enabled"), "leave the key out"
    ),
    "sensor enabled 2**32": Doc(
        put("sensors", 0, "enabled", value=[2**32]), ("sensors", 0, "enabled", 0), "state 42949"
    ),
    # predicates
    "predicates a list": Doc(put("predicates", value=[0]), ("predicates",), "predicate name ->"),
    "predicate a number": Doc(
        put("predicates", value={"p": 5}), ("predicates", "p"), "an array of state ids"
    ),
    "predicate 0.5": Doc(
        put("predicates", value={"p q": [0.5]}), ("predicates", "p q", 0), "state id"
    ),
    "predicate state 9": Doc(
        put("predicates", value={"p": [0, 9]}), ("predicates", "p", 1), "state 9 does not exist"
    ),
    # arena keys
    "props null": Doc(put("props", value=None), ("props",), "leave the key out", base="arena"),
    "props 5": Doc(put("props", value=5), ("props",), "array of proposition names", base="arena"),
    "props not strings": Doc(put("props", value=[1]), ("props", 0), "a string", base="arena"),
    "props duplicate": Doc(
        put("props", value=["goal", "goal"]), ("props", 1), "listed twice", base="arena"
    ),
    "spec a number": Doc(put("spec", value=5), ("spec",), "expected a string", base="arena"),
    "spec null": Doc(put("spec", value=None), ("spec",), "null", base="arena"),
    "hoa a number": Doc(
        both(drop("spec"), put("hoa", value=5)), ("hoa",), "expected a string", base="arena"
    ),
    "hoa a file name": Doc(
        both(drop("spec"), put("hoa", value="spec.hoa")), ("hoa",), "HOA automaton", base="arena"
    ),
    "spec and hoa": Doc(put("hoa", value=HOA), ("hoa",), "either 'spec' .* not both", base="arena"),
    "hoa malformed": Doc(
        both(drop("spec"), put("hoa", value="HOA: v1\nStates: x\n--BODY--\n--END--")),
        ("hoa",),
        "HOA",
        base="arena",
    ),
    # strings that are not Unicode
    "name a lone surrogate": Doc(
        put("states", 0, "name", value="\ud800"), ("states", 0, "name"), "lone surrogate"
    ),
    "action a lone surrogate": Doc(
        put("transitions", 0, 1, value="N\udfff"), ("transitions", 0, 1), "lone surrogate"
    ),
}

# A consistent document of an inconsistent model: the core's class, prefixed with the file.
MODEL_DOCS: dict[str, tuple[Callable[[dict[str, Any]], Any], type, str, str]] = {
    "two transitions for one action": (
        put("transitions", value=[[0, "N", 1], [0, "N", 2]]),
        ss.ModelError,
        "two transitions for action 'N'",
        "game",
    ),
    "an observation mixing owners": (
        put("states", 1, "obs", value=0),
        ss.ModelError,
        "observation 0 holds system state 0 and environment state 1",
        "game",
    ),
    "two sensors of one name": (
        put("sensors", value=[{"name": "s", "true": [1]}, {"name": "s", "true": [2]}]),
        ss.ModelError,
        "'s'",
        "game",
    ),
    "spec naming an unknown proposition": (
        put("spec", value="GF nowhere"),
        ss.SpecError,
        "unknown proposition 'nowhere'",
        "arena",
    ),
    "spec with no deterministic Büchi automaton": (
        put("spec", value="FG goal"),
        ss.SpecError,
        "no deterministic Büchi",
        "arena",
    ),
}


def text_of(doc: dict[str, Any]) -> str:
    return json.dumps(doc, indent=1)


def line_of(doc: dict[str, Any], path: tuple[str | int, ...]) -> int | None:
    """The line of ``path`` in ``text_of(doc)``, found by writing a mark in its place."""
    marked = copy.deepcopy(doc)
    node: Any = marked
    try:
        for k in path[:-1]:
            node = node[k]
        node[path[-1]]  # noqa: B018 (the path must be written)
    except (KeyError, IndexError, TypeError):
        return None
    mark = "\u2603mark\u2603"
    node[path[-1]] = mark
    # (Split at newlines only: JSON text breaks lines nowhere else, str.splitlines() does.)
    for i, line in enumerate(json.dumps(marked, indent=1, ensure_ascii=False).split("\n"), 1):
        if mark in line:
            return i
    return None


@dataclass
class Work:
    """What a failed load did: line look-ups (each reads the text) and models built."""

    lines: int = 0
    builds: int = 0


@contextmanager
def counted_work() -> Iterator[Work]:
    work = Work()
    find, builder = sensynth.io.find_line, ss._core.ModelBuilder

    def count_line(*args: Any) -> Any:
        work.lines += 1
        return find(*args)

    def count_build(*args: Any) -> Any:
        work.builds += 1
        return builder(*args)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(sensynth.io, "find_line", count_line)
        mp.setattr(ss._core, "ModelBuilder", count_build)
        yield work


def check_error(
    call: Callable[[], Any], exc: type | tuple[type, ...], head: str, fragment: str
) -> str:
    with counted_work() as work, pytest.raises(ss.SensynthError) as info:
        call()
    e = info.value
    msg = str(e)
    assert isinstance(e, exc), f"expected {exc}, got {type(e).__name__}: {msg}"
    assert msg and "\n" not in msg and msg == msg.strip(), f"not one line: {msg!r}"
    assert msg.startswith(head), f"{msg!r} does not start with {head!r}"
    assert re.search(fragment, msg), f"{msg!r} does not say {fragment!r}"
    # Fast whatever the file's size (counted, not timed): the first error is located with a
    # bounded number of line look-ups, however many the report holds, and a malformed
    # document is refused before any model is built (a model's error is its one build's).
    assert work.lines <= MAX_LOCATED + 1, f"{work.lines} line look-ups: {msg}"
    builds = 0 if isinstance(e, ss.FormatError) else 1
    assert work.builds <= builds, f"{work.builds} models built: {msg}"
    return msg


@pytest.mark.parametrize("name", list(DOCS))
def test_malformed_document(tmp_path, name):
    case = DOCS[name]
    doc = copy.deepcopy(GAME if case.base == "game" else ARENA)
    case.change(doc)
    path = tmp_path / "game.json"
    path.write_text(text_of(doc))
    line = line_of(doc, case.path)
    if line is None:  # a missing key: the line of the object that lacks it
        line = line_of(doc, case.path[:-1]) if len(case.path) > 1 else 1
    head = f"{path}:{line}: {key_path(case.path)}: "
    check_error(lambda: ss.load(path), case.exc, head, case.fragment)


@pytest.mark.parametrize("name", list(MODEL_DOCS))
def test_inconsistent_model(tmp_path, name):
    change, exc, fragment, base = MODEL_DOCS[name]
    doc = copy.deepcopy(GAME if base == "game" else ARENA)
    change(doc)
    path = tmp_path / "model.json"
    path.write_text(text_of(doc))
    check_error(lambda: ss.load(path), exc, f"{path}", fragment)


def test_spec_errors_name_the_key(tmp_path):
    doc = copy.deepcopy(ARENA)
    doc["spec"] = "GF nowhere"
    path = tmp_path / "a.json"
    path.write_text(text_of(doc))
    head = f"{path}:{line_of(doc, ('spec',))}: spec: "
    check_error(lambda: ss.load(path), ss.SpecError, head, "nowhere")


# --- the corpus: texts that are not a document ---------------------------------------------


def game_text(**change: Any) -> bytes:
    return json.dumps({**GAME, **change}).encode()


DEEP = 100_000
RAW: dict[str, tuple[bytes, str, str]] = {
    # name: (content, expected head after the file name, fragment)
    "empty": (b"", ": ", "the file is empty"),
    "only whitespace": (b"  \n\t\n", ": ", "the file is empty"),
    "an array": (b"[]", ":1: ", "expected a JSON object at the top level, got an array"),
    "a string": (b'\n"game"', ":2: ", "top level, got a string"),
    "a number": (b"5", ":1: ", "top level, got an integer"),
    "null": (b"null", ":1: ", "top level, got null"),
    "binary": (bytes(range(256)) * 4, ":2: ", r"not a text file, not UTF-8 \(byte 0x80"),
    "latin-1": (
        game_text().replace(b'"start"', '"d\u00e9part"'.encode("latin-1")),
        ":1: ",
        "not UTF-8 .*byte 0xe9",
    ),
    "UTF-16": (game_text().decode().encode("utf-16"), ":1: ", "byte 0xff at column 1"),
    "truncated": (game_text()[:-10], ":1: ", "invalid JSON at line 1, column"),
    "trailing comma": (b'{"format": "sensynth-game",\n}', ":2: ", "invalid JSON at line 2"),
    "a comment": (b'{\n// a game\n"format": 1}', ":2: ", "invalid JSON at line 2"),
    "single quotes": (b"{'format': 1}", ":1: ", "enclosed in double quotes"),
    "nested 100000 deep": (b"[" * DEEP + b"]" * DEEP, ":1: ", "nested too deeply"),
    "nested 100000 deep in states": (
        game_text(states=[]).replace(b'"states": []', b'"states": ' + b"[" * DEEP + b"]" * DEEP),
        ":1: states",
        "nested too deeply",
    ),
    "objects nested 100000 deep": (
        b'{"a": ' * DEEP + b"0" + b"}" * DEEP,
        ":1: a.a.a: ",
        "nested too deeply",
    ),
    "a predicate nested 900 deep": (
        game_text(predicates={}).replace(
            b'"predicates": {}', b'"predicates": {"p": ' + b"[" * 900 + b"]" * 900 + b"}"
        ),
        ":1: predicates.p[0]: ",
        r"expected a state id \(an integer\), got \[\[\[",
    ),
    "NaN": (game_text().replace(b'"version": 1', b'"version": NaN'), ":1: version: ", "NaN is"),
    "Infinity": (
        game_text().replace(b'"obs": 0', b'"obs": Infinity'),
        ":1: states[0].obs: ",
        "JSON has no NaN or infinity",
    ),
    "1e400": (
        game_text().replace(b'"obs": 1', b'"obs": 1e400'),
        ":1: states[1].obs: ",
        r"got inf \(a float\)",
    ),
    "-Infinity": (
        game_text().replace(b'"obs": 3', b'"obs": -Infinity'),
        ":1: states[3].obs: ",
        "-Infinity is not a JSON number",
    ),
    "a 5000-digit number": (
        game_text().replace(b'"obs": 2', b'"obs": ' + b"9" * 5000),
        ":1: states[2].obs: ",
        "over 4300 digits",
    ),
    "duplicate top-level key": (
        b'{"format": "sensynth-game",\n "version": 1,\n "version": 1}',
        ":3: version: ",
        "the key 'version' is written twice",
    ),
    "duplicate key in a state": (
        game_text().replace(b'"owner": 2, "obs": 1', b'"owner": 2, "obs": 1, "owner": 1'),
        ":1: states[1].owner: ",
        "written twice",
    ),
    "a lone surrogate in a predicate name": (
        game_text(predicates={"\ud800": [0]}),
        ":1: predicates",
        "lone surrogate",
    ),
}


@pytest.mark.parametrize("name", list(RAW))
def test_not_a_document(tmp_path, name):
    content, head, fragment = RAW[name]
    path = tmp_path / "game.json"
    path.write_bytes(content)
    check_error(lambda: ss.load(path), ss.FormatError, f"{path}{head}", fragment)


def test_lines_in_a_hand_written_file(tmp_path):
    text = (
        '{"format": "sensynth-game", "version": 1, "kind": "game",\n'  # 1
        ' "states": [\n'  # 2
        '  {"owner": 1},\n'  # 3
        '  {"owner": 2,\n'  # 4
        '   "obss": 1}\n'  # 5
        " ],\n"  # 6
        ' "initial": [0]}\n'  # 7
    )
    path = tmp_path / "hand.json"
    path.write_text(text)
    check_error(lambda: ss.load(path), ss.FormatError, f"{path}:5: states[1].obss: ", "'obs'")
    path.write_text(text.replace('"obss": 1', '"obs": 1.5'))
    check_error(lambda: ss.load(path), ss.FormatError, f"{path}:5: states[1].obs: ", "float")
    path.write_text(text.replace('{"owner": 1}', "{}"))
    check_error(lambda: ss.load(path), ss.FormatError, f"{path}:3: states[0].owner: ", "missing")


# --- large files fail fast -------------------------------------------------------------------


@pytest.mark.parametrize(
    "change",
    [
        pytest.param(
            lambda d: d.update(transitions=[[0.5, "N", 1]] * 300_000), id="300k bad transitions"
        ),
        pytest.param(
            lambda d: d["states"][0].update({f"k{i}": i for i in range(100_000)}),
            id="100k unknown keys in a state",
        ),
        pytest.param(
            lambda d: d.update(predicates={f"p{i}": [0.5] for i in range(20_000)}),
            id="20k bad predicates",
        ),
        pytest.param(
            lambda d: d.update(
                states=[{"owner": 1}] * 200_000, transitions=[[0, "N", 1]] * 5 + [[0, "N", 10**6]]
            ),
            id="a bad id after 200k states",
        ),
    ],
)
def test_large_malformed_files_fail_fast(tmp_path, change):
    doc = copy.deepcopy(GAME)
    change(doc)
    path = tmp_path / "big.json"
    path.write_text(json.dumps(doc))
    check_error(lambda: ss.load(path), ss.FormatError, f"{path}:1: ", ".")


# --- arguments ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("call", "fragment"),
    [
        (lambda: ss.load(123), "load.*path.*123"),
        (lambda: ss.load(None), "None"),
        (lambda: ss.load(DATA / "tiny_arena.json", max_states=-1), "max_states"),
        (lambda: ss.load(DATA / "tiny_arena.json", max_states=1.5), "max_states"),
        (lambda: ss.load(DATA / "tiny_arena.json", max_memory=True), "max_memory"),
        (lambda: ss.io.load_arena(123), "load_arena"),
    ],
)
def test_bad_arguments(call, fragment):
    check_error(call, ss.InvalidArgumentError, "load", fragment)


def test_a_game_file_is_not_an_arena_file():
    with pytest.raises(ss.FormatError, match=r'tiny_game\.json:1: kind: expected "arena"'):
        ss.io.load_arena(DATA / "tiny_game.json")


def test_missing_file_and_directory(tmp_path):
    check_error(lambda: ss.load(tmp_path / "no.json"), ss.FormatError, str(tmp_path), "cannot read")
    check_error(lambda: ss.load(tmp_path), ss.FormatError, str(tmp_path), "cannot read")


# --- lines of keys ---------------------------------------------------------------------------


json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.text(max_size=5),
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=4), inner, max_size=4)
    ),
    max_leaves=20,
)


def paths(v: Any, prefix: tuple[str | int, ...] = ()) -> list[tuple[str | int, ...]]:
    out = [prefix]
    if isinstance(v, dict):
        for k, x in v.items():
            out += paths(x, (*prefix, k))
    elif isinstance(v, list):
        for i, x in enumerate(v):
            out += paths(x, (*prefix, i))
    return out


@settings(max_examples=300)
@given(st.dictionaries(st.text(max_size=4), json_values, max_size=5), st.data())
def test_find_line_agrees_with_the_layout(doc, data):
    text = text_of(doc)
    path = data.draw(st.sampled_from(paths(doc)))
    expected = line_of(doc, path) if path else 1
    assert find_line(text, path) == expected


def test_find_line_of_a_missing_key_is_its_object():
    text = '{"a": 1,\n "b": {\n  "c": [1,\n   2]},\n "d": 3}'
    assert find_line(text, ("b", "c", 1)) == 4
    assert find_line(text, ("b", "x")) == 2
    assert find_line(text, ("b", "c", 7)) == 3
    assert find_line(text, ("e",)) == 1
    assert find_line(text, ("d",)) == 5


# --- round trips -----------------------------------------------------------------------------

# Names are one line: no surrogates, no control characters (the core refuses those).
names = st.text(st.characters(blacklist_categories=("Cs", "Cc")), max_size=6)


@st.composite
def games(draw: Any) -> ss.Game:
    g = draw(ref_games(max_states=10, max_obs=draw(st.sampled_from([None, 3]))))
    n = g.n
    src, act, dst = [], [], []
    for q, succ in enumerate(g.succ):
        for a, t in succ.items():
            src.append(q)
            act.append(a)
            dst.append(t)
    masks = st.lists(st.booleans(), min_size=n, max_size=n).map(np.array)
    sensors = [
        ss.Sensor(f"s{i}", draw(masks), draw(st.none() | masks))
        for i in range(draw(st.integers(0, 3)))
    ]
    predicates = {draw(names): draw(masks) for _ in range(draw(st.integers(0, 2)))}
    return ss.Game.explicit(
        owner=np.array(g.owner),
        accepting=np.array([q in g.accepting for q in range(n)]),
        src=np.array(src, dtype=np.int64),
        action=np.array(act, dtype=object),
        dst=np.array(dst, dtype=np.int64),
        sys_actions=SYS_ACTIONS,
        env_actions=ENV_ACTIONS,
        initial=np.array(g.initial),
        obs=np.array(g.obs),
        sensors=sensors,
        state_names=draw(st.none() | st.lists(names, min_size=n, max_size=n)),
        doomed=draw(masks),
        predicates=predicates,
    )


def canonical(doc: dict[str, Any]) -> dict[str, Any]:
    # Action ids follow first use in a file, so a state's transitions may come in another order.
    return {**doc, "transitions": sorted(doc["transitions"])}


@settings(max_examples=150)
@given(games())
def test_save_then_load_round_trips(tmp_path_factory, game):
    path = tmp_path_factory.mktemp("rt") / "g.json"
    ss.save(game, path)
    back = ss.load(path)
    assert canonical(game_to_dict(back)) == canonical(game_to_dict(game))
    assert back.predicate_names == game.predicate_names
    for name in game.sensor_names:
        assert np.array_equal(back.sensor_enabled(name), game.sensor_enabled(name))
    assert np.array_equal(ss.solve(back).win, ss.solve(game).win)
    # A file read back writes the same file.
    ss.save(back, path)
    assert game_to_dict(ss.load(path)) == game_to_dict(back)


def test_product_round_trips(tmp_path):
    g = ss.load(DATA / "tiny_arena.json")
    path = tmp_path / "p.json"
    ss.save(g, path)
    back = ss.load(path)
    assert canonical(game_to_dict(back)) == canonical(game_to_dict(g))
    assert np.array_equal(back.doomed, g.doomed)


def test_corpus_size():
    assert len(DOCS) + len(MODEL_DOCS) + len(RAW) >= 50


# --- random faults -----------------------------------------------------------------------------

fault_values = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(2**70), 2**70)
    | st.floats()
    | st.sampled_from(["", "N", "x", "goal", "GF goal", "HOA: v1", "\ud800"])
    | st.text(max_size=4),
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=3), inner, max_size=3)
    ),
    max_leaves=8,
)


@settings(max_examples=400)
@given(st.sampled_from(["game", "arena"]), st.data())
def test_random_faults_are_one_line_errors(tmp_path_factory, base, data):
    doc = copy.deepcopy(GAME if base == "game" else ARENA)
    where = data.draw(st.sampled_from(paths(doc)))
    value = data.draw(fault_values)
    node: Any = doc
    for k in where:
        node = node[k]
    if isinstance(node, dict) and data.draw(st.booleans()):
        node[data.draw(st.sampled_from(["owner", "obs", "labels", "spec", "hoa", "x"]))] = value
    elif where:
        parent: Any = doc
        for k in where[:-1]:
            parent = parent[k]
        parent[where[-1]] = value
    path = tmp_path_factory.mktemp("fault") / "f.json"
    path.write_text(json.dumps(doc))
    try:
        ss.load(path)
    except (ss.FormatError, ss.ModelError, ss.SpecError, ss.BudgetError) as e:
        msg = str(e)
        assert "\n" not in msg and msg.startswith(str(path)), msg
        msg.encode("utf-8")  # printable
