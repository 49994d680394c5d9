"""The thread count of the core's parallel passes: settable, checked, and without effect on
results (the parallel product, attractor and WS/allow passes against one thread)."""

import numpy as np
import pytest

import sensynth as ss
from sensynth.gridworld import Scenario


@pytest.fixture
def restore_threads():
    yield
    ss.set_threads(None)


def solve_with(threads, make):
    ss.set_threads(threads)
    g = make()
    sol = ss.solve(g)
    return g, sol


@pytest.mark.parametrize("implicit", [False, True])
def test_results_do_not_depend_on_the_threads(monkeypatch, restore_threads, implicit):
    # 84,480 states and 431,368 edges: past the sizes at which the passes split.
    monkeypatch.setenv("SENSYNTH_PRODUCT", "implicit" if implicit else "explicit")
    make = lambda: Scenario.default(12, wumpuses=2).game()  # noqa: E731
    g1, s1 = solve_with(1, make)
    assert ss.threads() == 1
    g4, s4 = solve_with(4, make)
    assert ss.threads() == 4
    np.testing.assert_array_equal(g1.offsets, g4.offsets)
    for a, b in zip(g1.edges(), g4.edges()):
        np.testing.assert_array_equal(a, b)
    for name in ("win", "rank", "strategy"):
        np.testing.assert_array_equal(getattr(s1, name), getattr(s4, name), err_msg=name)
    assert s1.num_layers == s4.num_layers
    assert s4.certify() is None


@pytest.mark.parametrize("bad", [0, -2, 65, 2.5, "4", True])
def test_bad_thread_counts_are_errors(restore_threads, bad):
    before = ss.threads()
    with pytest.raises(ss.InvalidArgumentError, match="set_threads"):
        ss.set_threads(bad)
    assert ss.threads() == before


def test_none_restores_the_default(restore_threads):
    default = ss.threads()
    ss.set_threads(3)
    assert ss.threads() == 3
    ss.set_threads(None)
    assert ss.threads() == default


@pytest.mark.parametrize("value", ["many", "0", "100"])
def test_a_bad_environment_setting_fails_at_import(value):
    import os
    import subprocess
    import sys

    env = {**os.environ, "SENSYNTH_THREADS": value}
    r = subprocess.run(
        [sys.executable, "-c", "import sensynth"], capture_output=True, text=True, env=env
    )
    assert r.returncode != 0
    assert f'SENSYNTH_THREADS="{value}"' in r.stderr and "1 to 64" in r.stderr
