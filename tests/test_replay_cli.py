"""The replay on the command line: --html and --trace on run and wumpus, sensynth replay on a
game file, and options that are refused rather than ignored."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from sensynth.cli import main

EXAMPLES = Path(__file__).parent.parent / "examples" / "data"


def test_wumpus_writes_the_page_and_the_trace(tmp_path, capsys):
    html, trace = tmp_path / "w.html", tmp_path / "w.json"
    assert main(["wumpus", "--steps", "30", "--html", str(html), "--trace", str(trace)]) == 0
    doc = json.loads(trace.read_text())
    assert len(doc["steps"]) >= 30 and "robot" in doc["steps"][0]
    page = html.read_text()
    assert 'id="sensynth-trace"' in page and "default-src 'none'" in page
    out = capsys.readouterr().out
    assert f"replay written to {html}" in out


def test_run_and_replay_of_a_game_file(tmp_path, capsys):
    html = tmp_path / "r.html"
    assert (
        main(["run", str(EXAMPLES / "random_wumpus.toml"), "--steps", "20", "--html", str(html)])
        == 0
    )
    assert html.stat().st_size > 0
    page = tmp_path / "g.html"
    assert main(["replay", str(EXAMPLES / "game.json"), "--html", str(page), "--steps", "10"]) == 0
    assert 'id="sensynth-trace"' in page.read_text()


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["wumpus", "--steps", "5000", "--html", "X.html"], "--steps"),
        (["replay", "GAME"], "--html"),
        (["wumpus", "--risk", "0.01"], "--risk"),
        (["wumpus", "--reading-budget", "8"], "--reading-budget"),
    ],
)
def test_refused_in_one_line(tmp_path, capsys, argv, fragment):
    argv = [
        str(tmp_path / a)
        if a.endswith(".html")
        else str(EXAMPLES / "game.json")
        if a == "GAME"
        else a
        for a in argv
    ]
    try:
        rc = main(argv)
    except SystemExit as e:
        rc = int(e.code or 0)
    err = capsys.readouterr().err.strip()
    assert rc == 2 and fragment in err and len(err.splitlines()) == 1, err
    assert not list(tmp_path.iterdir())


def test_api_options_that_do_not_apply_are_refused():
    import numpy as np

    import sensynth as ss
    from sensynth.closed_loop_export import export_closed_loop_drn

    game = ss.load(EXAMPLES / "game.json")
    with pytest.raises(ss.InvalidArgumentError, match="max_antichain"):
        ss.solve_exact(game, mode="explicit", max_antichain=10)
    with pytest.raises(ss.InvalidArgumentError, match="max_antichain"):
        ss.solve_exact(game, objective="almost-sure", max_antichain=10)
    with pytest.raises(ss.InvalidArgumentError, match="sensing_budget"):
        export_closed_loop_drn(game, mode="exact", sensing_budget=5)
    assert np.asarray(ss.solve_exact(game, mode="explicit").complete)
