"""The exact partial-information solver under random nature (2½-player games, owner 3).

Almost-sure winning (POMDP semantics: a random state reaches each successor with positive
probability) against the belief-support fixpoint of tests/exact_reference.py, extended to
random states, and against a brute-force enumeration of knowledge-set-uniform strategies
(tests/stochastic_exact_reference.py) on tiny games; sure winning reads random states as an
adversary (the answer on ``game.adversarial()``); the exact controllers pass the independent
closed-loop checks and ``ss.verify`` under random nature; ``simulate_exact`` draws random
states by their probabilities; every result says which semantics it used.
"""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Callable

import numpy as np
import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

import sensynth as ss
from exact_reference import (
    ExactRefGame,
    almost_sure_region,
    almost_sure_winning,
    check_almost_sure_controller,
    check_sure_controller,
    played_sets,
    sure_winning,
)
from sensynth.cli import main
from stochastic_exact_reference import TooManyStrategies, almost_sure_by_strategies
from strategies import explicit_game

SYS_ACTIONS = ["a", "b", "c"]
ENV_ACTIONS = ["x", "y", "z"]


def random_game(
    pick: Callable[[int, int], int], max_states: int = 7, owners: tuple[int, ...] = (1, 2, 3)
) -> tuple[ExactRefGame, list[dict[str, float] | None]]:
    """A random game with random states; ``pick(lo, hi)`` draws in [lo, hi]. One or two
    observation classes per owner (wide knowledge sets, F hidden inside them), 0-3 sensors
    (some enabled only somewhere), sometimes doomed states; a random state has 1-3 moves,
    with given probabilities half of the time (the second result, per state)."""
    n = pick(2, max_states)
    owner = [owners[pick(0, len(owners) - 1)] for _ in range(n)]
    classes = pick(1, 2)
    obs = [pick(0, classes - 1) * 3 + owner[q] - 1 for q in range(n)]
    succ: list[dict[str, int]] = []
    prob: list[dict[str, float] | None] = []
    for q in range(n):
        names = SYS_ACTIONS if owner[q] == 1 else ENV_ACTIONS
        lo = {1: 2, 2: 0, 3: 1}[owner[q]]
        # Every subset of three names is a cyclic run of them.
        start, k = pick(0, 2), pick(lo, 3)
        chosen = sorted({names[(start + i) % 3] for i in range(k)})
        succ.append({a: pick(0, n - 1) for a in chosen})
        if owner[q] == 3 and pick(0, 1):
            w = [pick(1, 9) for _ in chosen]
            prob.append({a: x / sum(w) for a, x in zip(chosen, w)})
        else:
            prob.append(None)
    accepting = {q for q in range(n) if pick(0, 2)}
    o = obs[pick(0, n - 1)]
    cls = [q for q in range(n) if obs[q] == o]
    initial = sorted({cls[pick(0, len(cls) - 1)] for _ in range(pick(1, 3))})
    if pick(0, 9) == 0:
        initial = sorted(set(initial) | {pick(0, n - 1)})
    sensors: list[tuple[set[int], set[int] | None]] = []
    for _ in range(pick(0, 3)):
        truth = {q for q in range(n) if pick(0, 1)}
        enabled = None if pick(0, 1) else {q for q in range(n) if pick(0, 3)}
        sensors.append((truth, enabled))
    doomed = {q for q in range(n) if pick(0, 19) == 0}
    return ExactRefGame(owner, succ, accepting, initial, obs, sensors, doomed), prob


def to_game(g: ExactRefGame, prob: list[dict[str, float] | None] | None = None) -> ss.Game:
    return explicit_game(
        g.owner,
        g.succ,
        g.accepting,
        g.initial,
        obs=g.obs,
        sensors=g.sensors,
        doomed=g.doomed,
        prob=[None] * g.n if prob is None else prob,
    )


def adversarial(g: ExactRefGame) -> ExactRefGame:
    """The same game with every random state the environment's."""
    owner = [2 if o == 3 else o for o in g.owner]
    return ExactRefGame(owner, g.succ, g.accepting, g.initial, g.obs, g.sensors, g.doomed)


# Owner mixes: balanced, no adversary, mostly the system and nature.
FAMILIES = ((1, 2, 3), (1, 3), (1, 1, 3, 3, 2))


@st.composite
def games(draw) -> tuple[ExactRefGame, list[dict[str, float] | None]]:
    owners = draw(st.sampled_from(FAMILIES))
    return random_game(lambda lo, hi: draw(st.integers(lo, hi)), owners=owners)


def ref_move(m: ss.exact.ExactMove) -> tuple[str, object]:
    return (m.kind, m.id if m.kind == "sense" else m.name)


def check_almost_sure(g: ExactRefGame, game: ss.Game, sensing: bool) -> bool:
    """Compare the almost-sure verdicts, allowed moves and controllers with the reference;
    return the verdict."""
    expected = almost_sure_winning(g, sensing)
    r = ss.solve_exact(game, sensing=sensing, objective="almost-sure", sensing_reduction=False)
    assert r.complete and r.sure is None and r.almost_sure is expected
    assert r.nature == ("random" if 3 in g.owner else "none")
    assert r.nature_as == {"almost_sure": "chance"}
    ctrl = r.almost_sure_controller
    assert ctrl is not None
    w, allowed = almost_sure_region(g, sensing)
    # The controller's choices at every winning set its own play reaches.
    for k in played_sets(g, w, allowed):
        if g.owner[min(k)] == 1:
            assert {ref_move(m) for m in ctrl.choices(sorted(k))} == {m for m, _ in allowed[k]}
    reduced = ss.solve_exact(game, sensing=sensing, objective="almost-sure")
    assert reduced.complete and reduced.almost_sure is expected
    for res in (r, reduced):
        c = res.almost_sure_controller
        assert c is not None
        v = ss.verify(game, controller=c)
        assert v.complete and v.nature == r.nature and (not v.losing_initial) is expected
        if expected:
            # The controller wins in closed loop, checked independently and by ss.verify.
            fails = check_almost_sure_controller(
                g, lambda k, c=c: [ref_move(m) for m in c.choices(sorted(k))]
            )
            assert fails is None, (res.sensing_reduced, fails)
            assert v.dead_end_free and v.almost_sure is True
    return expected


@settings(max_examples=250, deadline=None)
@given(games(), st.booleans())
def test_almost_sure_matches_the_fixpoint_reference(case, sensing):
    g, prob = case
    expected = check_almost_sure(g, to_game(g, prob), sensing)
    event(f"almost sure: {expected}")


@settings(max_examples=200, deadline=None)
@given(games(), st.booleans())
def test_sure_reads_nature_as_an_adversary(case, sensing):
    g, prob = case
    game = to_game(g, prob)
    expected = sure_winning(adversarial(g), sensing)
    assert sure_winning(g, sensing) is expected  # the reference reads owner 3 so already
    for mode in ("antichain", "explicit"):
        for reduction in (True, False):
            kw = {"sensing": sensing, "objective": "sure", "mode": mode}
            r = ss.solve_exact(game, sensing_reduction=reduction, **kw)
            a = ss.solve_exact(game.adversarial(), sensing_reduction=reduction, **kw)
            assert r.complete and r.sure is expected and a.sure is expected, (mode, reduction)
            assert r.nature_as == {"sure": "adversarial"}
            assert a.nature == "none"
            if expected:
                ctrl = r.sure_controller
                assert ctrl is not None

                def choose(k, o, ctrl=ctrl):
                    return [ref_move(m) for m in ctrl.choices(sorted(k), sorted(o))]

                fails = check_sure_controller(g, choose, reset_on_sense=not r.sensing_reduced)
                assert fails is None, (mode, reduction, fails)
                v = ss.verify(game, controller=ctrl)
                assert v.dead_end_free and v.almost_sure is True


@settings(max_examples=150, deadline=None)
@given(games())
def test_consistency_laws(case):
    g, prob = case
    game = to_game(g, prob)
    sure = {s: ss.solve_exact(game, sensing=s, objective="sure").sure for s in (True, False)}
    almost = {
        s: ss.solve_exact(game, sensing=s, objective="almost-sure").almost_sure
        for s in (True, False)
    }
    adv = {
        s: ss.solve_exact(game.adversarial(), sensing=s, objective="almost-sure").almost_sure
        for s in (True, False)
    }
    for s in (True, False):
        assert not sure[s] or almost[s]  # sure ⇒ almost sure
        assert not adv[s] or almost[s]  # an adversary is worse than chance
    assert almost[True] or not almost[False]  # sensing only adds moves
    # Losing with complete information (the almost-sure region) is losing here.
    if not ss.solve(game).initial_winning:
        assert not almost[True] and not sure[True]
    both = ss.solve_exact(game, objective="both")
    assert both.sure is sure[True] and both.almost_sure is almost[True]
    assert both.nature_as == {"sure": "adversarial", "almost_sure": "chance"}


def test_seeded_games_match_both_references_and_nature_matters():
    """Hundreds of seeded games, with and without sensing: the fixpoint reference on all,
    the strategy enumeration where it fits; nature's reading must change the verdict often."""
    seen: Counter[str] = Counter()
    for seed in range(800):
        rng = np.random.default_rng(seed)
        pick = lambda lo, hi, rng=rng: int(rng.integers(lo, hi + 1))  # noqa: E731
        small = seed % 2 == 0
        owners = FAMILIES[seed % 3]
        g, prob = random_game(pick, max_states=5 if small else 7, owners=owners)
        game = to_game(g, prob)
        for sensing in (True, False):
            verdict = check_almost_sure(g, game, sensing)
            seen[f"almost sure {verdict}"] += 1
            if verdict != almost_sure_winning(adversarial(g), sensing):
                seen["nature decides"] += 1
            if small:
                try:
                    assert almost_sure_by_strategies(g, sensing) is verdict, (seed, sensing)
                    seen[f"enumerated {verdict}"] += 1
                except TooManyStrategies:
                    seen["too many strategies"] += 1
            if verdict and not sure_winning(g, sensing):
                seen["almost sure, not sure"] += 1
    assert seen["almost sure True"] >= 300 and seen["almost sure False"] >= 300, seen
    assert seen["nature decides"] >= 80, seen
    assert seen["almost sure, not sure"] >= 80, seen
    assert seen["enumerated True"] >= 300 and seen["enumerated False"] >= 120, seen
    assert seen["too many strategies"] <= 40, seen


# -- hand-made games --------------------------------------------------------------------------


def test_hidden_f_under_nature():
    # Random states 0 and 1 share an observation; F = {0}. 0 moves to 1; 1 to 0 or to
    # itself. An adversary stays at 1 forever (not sure); nature leaves it with probability 1.
    g = ExactRefGame(
        owner=[3, 3], succ=[{"x": 1}, {"x": 0, "y": 1}], accepting={0}, initial=[0, 1], obs=[0, 0]
    )
    game = to_game(g)
    for mode in ("antichain", "explicit"):
        assert ss.solve_exact(game, objective="sure", mode=mode).sure is False
    r = ss.solve_exact(game, objective="both")
    assert r.sure is False and r.almost_sure is True and not r.almost_sure_implied
    # 1 only to itself: the knowledge {0, 1} touches F at every step, yet a play from 1
    # never visits it; an observable-F reading would call it won.
    g.succ = [{"x": 0, "y": 1}, {"x": 1}]
    game = to_game(g)
    assert ss.solve_exact(game, objective="both").almost_sure is False
    assert almost_sure_winning(g, True) is False


def test_nature_resolves_what_randomisation_cannot_alone():
    # The system (states 0, 1, one observation) must guess: in 0, a reaches F (state 4),
    # b the doomed state 5; in 1 the reverse. Nature (state 3) picks 0 or 1 unseen.
    # Randomising loses (a wrong guess reaches the doomed state with positive probability);
    # a sensor that tells 0 from 1 wins surely.
    g = ExactRefGame(
        owner=[1, 1, 2, 3, 2, 2],
        succ=[{"a": 4, "b": 5}, {"a": 5, "b": 4}, {}, {"x": 0, "y": 1}, {"x": 3}, {}],
        accepting={4},
        initial=[3],
        obs=[0, 0, 1, 2, 4, 5],
        doomed={5},
    )
    game = to_game(g, [None, None, None, {"x": 0.9, "y": 0.1}, None, None])
    assert ss.solve_exact(game, objective="both").almost_sure is False
    g.sensors = [({0}, None)]
    game = to_game(g)
    r = ss.solve_exact(game, objective="both")
    # With random states almost-sure winning runs first (#31), then sure winning.
    assert r.sure is True and r.almost_sure is True and r.order == ("almost-sure", "sure")


def biased_coin(p: float) -> ss.Game:
    """Random state 0 goes to 1 (F) with probability p, else to 2; the system at 1 and 2
    (one observation) plays a back to 0."""
    return ss.Game.explicit(
        owner=np.array([3, 1, 1]),
        accepting=np.array([False, True, False]),
        src=np.array([0, 0, 1, 2]),
        action=np.array(["x", "y", "a", "a"], dtype=object),
        dst=np.array([1, 2, 0, 0]),
        sys_actions=["a"],
        env_actions=["x", "y"],
        initial=np.array([0]),
        obs=np.array([0, 1, 1]),
        prob=np.array([p, 1 - p, np.nan, np.nan]),
    )


@pytest.mark.parametrize("p", [0.9, 0.5, 0.2])
def test_simulate_exact_draws_nature_by_its_probabilities(p):
    game = biased_coin(p)
    r = ss.solve_exact(game, objective="both")
    assert r.sure is False and r.almost_sure is True
    run = ss.simulate_exact(game, r, steps=20_000, seed=3)
    assert run["stopped"] is None and run["environment_moves"] == 10_000
    # Every nature move lands in F with probability p: within 5 standard deviations.
    n = run["environment_moves"]
    assert abs(run["f_visits"] - p * n) < 5 * (n * p * (1 - p)) ** 0.5, run
    assert ss.verify(game, controller=r).almost_sure is True


def test_semantics_fields(tmp_path, capsys):
    game = biased_coin(0.7)
    r = ss.solve_exact(game, objective="both")
    d = r.to_dict()
    assert d["nature"] == "random"
    assert d["nature_as"] == {"sure": "adversarial", "almost_sure": "chance"}
    assert ss.solve_exact(game.adversarial()).nature == "none"
    path = tmp_path / "coin.json"
    ss.save(game, str(path))
    assert main(["exact", str(path), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["sure"] is False and doc["almost_sure"] is True
    assert doc["nature"] == "random" and doc["nature_as"] == d["nature_as"]
    assert main(["exact", str(path), "--json", "--objective", "almost-sure"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["nature_as"] == {"almost_sure": "chance"}
    assert main(["exact", str(path)]) == 0
    out = capsys.readouterr().out
    assert "random states" in out and "adversarial" in out


def test_a_product_with_random_arena_states():
    # The biased coin as an arena with the task GF goal: the product's random states move
    # by their arena states' probabilities.
    arena = ss.Arena.from_arrays(
        owner=np.array([3, 1, 1]),
        src=np.array([0, 0, 1, 2]),
        action=np.array(["x", "y", "a", "a"], dtype=object),
        dst=np.array([1, 2, 0, 0]),
        sys_actions=["a"],
        env_actions=["x", "y"],
        initial=np.array([0]),
        props=["goal"],
        labels=np.array([[False], [True], [False]]),
        obs=np.array([0, 1, 1]),
        prob=np.array([0.8, 0.2, np.nan, np.nan]),
    )
    game = ss.product(arena, "G F goal")
    assert game.has_random
    r = ss.solve_exact(game, objective="both")
    assert r.sure is False and r.almost_sure is True and r.nature == "random"
    run = ss.simulate_exact(game, r, steps=20_000, seed=1)
    n = run["environment_moves"]
    assert n == 10_000 and abs(run["f_visits"] - 0.8 * n) < 5 * (n * 0.16) ** 0.5, run
    assert ss.solve_exact(game.adversarial(), objective="both").almost_sure is False
