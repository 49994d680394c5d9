"""The probability of a closed loop (`verify`'s "probability"): against Storm on the exported
DRN of the same loop, against the game's value (no controller beats it), and on hand-made
loops with dead ends."""

from __future__ import annotations

import random
from pathlib import Path

import numpy as np
import pytest

import sensynth as ss
from sensynth.closed_loop_export import export_closed_loop_drn
from test_storm import random_game


@pytest.fixture(scope="module")
def sp():
    return pytest.importorskip("stormpy")


def storm_probability(sp, path) -> float:
    """Storm's probability that the loop visits F infinitely often and never a dead end."""
    model = sp.build_model_from_drn(str(path))
    op = "Pmin" if model.is_nondeterministic_model else "P"
    labels = model.labeling.get_labels()
    f = '(G !"dead_end") & (G F "F")' if "dead_end" in labels else 'G F "F"'
    prop = sp.parse_properties(f"{op}=? [{f}]")[0]
    res = sp.model_checking(model, prop, only_initial_states=True)
    return float(res.get_value(int(model.initial_states[0])))


@pytest.mark.parametrize("seed", range(120))
def test_closed_loop_probability_matches_storm(sp, tmp_path, seed):
    rng = random.Random(seed)
    try:
        game = random_game(rng)
    except ss.ModelError:
        pytest.skip("a rejected random model")
    sol = ss.solve(game)
    val = ss.values(game, solution=sol)
    for mode in ("paper", "rank", "greedy"):
        v = ss.verify(game, sol, mode=mode)
        assert v.complete and v.probability is not None
        lo, hi = v.probability
        assert 0.0 <= lo <= hi <= 1.0 and hi - lo <= 1e-8
        assert (v.almost_sure is True) is (lo == 1.0), (seed, mode, v.probability)
        # No controller, observing less than everything, beats the game's value.
        assert lo <= val.initial[1] + 1e-9, (seed, mode)
        if not sol.initial_winning:
            assert v.probability == (0.0, 0.0)
            continue
        out = export_closed_loop_drn(game, sol, tmp_path / f"{mode}.drn", mode=mode)
        storm = storm_probability(sp, out.path)
        if len(game.initial) == 1:
            assert lo - 1e-6 <= storm <= hi + 1e-6, (seed, mode, v.probability, storm)
        else:
            # Storm starts uniformly over the initial configurations; sensynth takes the worst.
            assert lo <= storm + 1e-6
    r = ss.solve_exact(game, objective="almost-sure")
    if r.almost_sure_controller is not None:
        v = ss.verify(game, controller=r)
        assert v.probability is not None
        assert (v.almost_sure is True) is (v.probability[0] == 1.0)
        if len(game.initial) == 1:
            out = export_closed_loop_drn(game, r, tmp_path / "exact.drn", mode="exact")
            storm = storm_probability(sp, out.path)
            assert v.probability[0] - 1e-6 <= storm <= v.probability[1] + 1e-6


def test_a_dead_end_counts_as_a_failure():
    # States 0 and 1 look alike; WS plays a at 0 and b at 1, but a at 1 loses, so the
    # initial belief {0, 1} is a dead end (f_P undefined, no sensor): probability 0, as the
    # play's first step is a dead end; with a sensor telling 0 from 1 it is 1.
    owner = [1, 1, 1, 1]
    src, act, dst = [0, 0, 1, 1, 2, 3], ["a", "b", "a", "b", "a", "a"], [2, 3, 3, 2, 2, 3]

    def game(sensors):
        return ss.Game.explicit(
            owner=np.array(owner),
            accepting=np.array([False, False, True, False]),
            src=np.array(src),
            action=np.array(act, dtype=object),
            dst=np.array(dst),
            sys_actions=["a", "b"],
            env_actions=[],
            initial=np.array([0, 1]),
            obs=np.array([0, 0, 1, 2]),
            sensors=sensors,
        )

    g = game([])
    v = ss.verify(g)
    assert not v.dead_end_free and v.probability == (0.0, 0.0)
    assert ss.values(g).initial == (1.0, 1.0)  # with complete information: 1
    v = ss.verify(game([ss.Sensor("zero", np.array([True, False, False, False]))]))
    assert v.dead_end_free and v.probability == (1.0, 1.0)


def test_nature_halves_the_probability():
    # 0 (system): a leads to a coin 1 (½ to the accepting loop 2, ½ to the losing loop 3).
    g = ss.Game.explicit(
        owner=np.array([1, 3, 1, 1]),
        accepting=np.array([False, False, True, False]),
        src=np.array([0, 1, 1, 2, 3]),
        action=np.array(["a", "x", "y", "a", "a"], dtype=object),
        dst=np.array([1, 2, 3, 2, 3]),
        sys_actions=["a"],
        env_actions=["x", "y"],
        initial=np.array([0]),
        prob=np.array([np.nan, 0.5, 0.5, np.nan, np.nan]),
    )
    sol = ss.solve(g)
    assert not sol.initial_winning
    v = ss.verify(g, sol)
    assert v.probability == (0.0, 0.0)  # the composite controller cannot start
    assert ss.values(g).initial == (0.5, 0.5)


def test_a_dead_end_behind_a_coin(sp, tmp_path):
    # 0 plays a into the coin 1: ½ to the accepting loop 2, ½ to the adversary 3, which
    # moves to 4 or 5, alike to the robot: WS plays a at 4 and b at 5, each losing at the
    # other, so {4, 5} is a dead end. The task holds with probability ½ in closed loop,
    # 1 with complete information.
    g = ss.Game.explicit(
        owner=np.array([1, 3, 1, 2, 1, 1, 1, 1]),
        accepting=np.array([False, False, True, False, False, False, True, False]),
        src=np.array([0, 1, 1, 2, 3, 3, 4, 4, 5, 5, 6, 7]),
        action=np.array(list("axyaxyababaa"), dtype=object),
        dst=np.array([1, 2, 3, 2, 4, 5, 6, 7, 7, 6, 6, 7]),
        sys_actions=["a", "b"],
        env_actions=["x", "y"],
        initial=np.array([0]),
        obs=np.array([0, 1, 2, 3, 4, 4, 5, 6]),
        prob=np.array([np.nan, 0.5, 0.5] + [np.nan] * 9),
    )
    sol = ss.solve(g)
    assert sol.initial_winning and ss.values(g).initial == (1.0, 1.0)
    v = ss.verify(g, sol)
    assert not v.dead_end_free and v.almost_sure is False
    assert v.probability is not None and abs(v.probability[0] - 0.5) <= 1e-9
    out = export_closed_loop_drn(g, sol, tmp_path / "coin.drn")
    assert abs(storm_probability(sp, out.path) - 0.5) <= 1e-6


@pytest.mark.parametrize("peek", [0, 1])
@pytest.mark.parametrize("mode", ["paper", "exact"])
def test_exported_loops_carry_the_models_labels(sp, tmp_path, peek, mode):
    # Storm checks the user's own property on the exported loop: it equals verify's
    # probability (the loop is dead-end free or the controller exact).
    prop = 'Pmax=? [!"lost" U "won"]'
    game = ss.from_storm(
        Path(__file__).parent / "data" / "storm" / "pomdp.nm",
        constants=f"PEEK={peek}",
        property=prop,
    )
    if mode == "exact":
        r = ss.solve_exact(game, objective="almost-sure")
        if r.almost_sure_controller is None:
            pytest.skip("no almost-sure controller")
        v = ss.verify(game, controller=r)
        out = export_closed_loop_drn(game, r, tmp_path / "loop.drn", mode="exact")
    else:
        v = ss.verify(game)
        if not v.dead_end_free or not ss.solve(game).initial_winning:
            pytest.skip("a dead end: the export plays the fallback there")
        out = export_closed_loop_drn(game, None, tmp_path / "loop.drn")
    # The export's own stop labels are called won and lost: the model's are renamed.
    assert {"won": "model_won", "lost": "model_lost"}.items() <= out.renamed.items()
    assert {"model_won", "model_lost", "prize1"} <= set(out.labels)
    model = sp.build_model_from_drn(str(out.path))
    op = "Pmin" if model.is_nondeterministic_model else "P"
    theirs = f'{op}=? [!"model_lost" U "model_won"]'
    res = sp.model_checking(model, sp.parse_properties(theirs)[0], only_initial_states=True)
    storm = float(res.get_value(int(model.initial_states[0])))
    assert v.probability is not None
    assert v.probability[0] - 1e-6 <= storm <= v.probability[1] + 1e-6
    if v.almost_sure:
        assert abs(storm - 1.0) <= 1e-9
