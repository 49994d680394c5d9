"""2½-player Büchi games: the solver's almost-sure region, ranks, WS and allow against a
brute-force reference over memoryless strategies (tests/stochastic_reference.py), and the
model's random states and probabilities through every way in."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import sensynth as ss
from stochastic_reference import StochGame, almost_sure_win, sure_win, wins_with
from strategies import explicit_game

SYS, ENV = ["a", "b", "c"], ["x", "y", "z"]


@st.composite
def stoch_games(draw, max_states: int = 7, max_combinations: int = 256) -> StochGame:
    """Small games with system, adversarial and random states (random states always move),
    with few enough memoryless strategies for the brute-force reference."""
    n = draw(st.integers(1, max_states))
    owner = [draw(st.sampled_from([1, 2, 3])) for _ in range(n)]
    succ = []
    for q in range(n):
        names = SYS if owner[q] == 1 else ENV
        lo = 1 if owner[q] == 3 else 0
        chosen = draw(st.lists(st.sampled_from(names), unique=True, min_size=lo, max_size=3))
        succ.append({a: draw(st.integers(0, n - 1)) for a in sorted(chosen)})
    combos = math.prod(len(s) for q, s in enumerate(succ) if owner[q] != 3 and s)
    if combos > max_combinations:
        # Trim the choices of the adversary and the system to one move each, from the end.
        for q in reversed(range(n)):
            if combos <= max_combinations:
                break
            if owner[q] != 3 and len(succ[q]) > 1:
                combos //= len(succ[q])
                succ[q] = dict([sorted(succ[q].items())[0]])
    accepting = {q for q in range(n) if draw(st.booleans())}
    doomed = {q for q in range(n) if draw(st.integers(0, 9)) == 0}
    initial = [draw(st.integers(0, n - 1))]
    return StochGame(owner, succ, accepting, initial, doomed)


def probabilities(g: StochGame, seed: int) -> list[dict[str, float] | None]:
    """Random non-uniform probabilities for the random states' moves."""
    rng = np.random.default_rng(seed)
    out: list[dict[str, float] | None] = []
    for q, s in enumerate(g.succ):
        w = rng.uniform(0.05, 1.0, len(s))
        out.append(dict(zip(s, (w / w.sum()).tolist())) if g.owner[q] == 3 else None)
    return out


def to_game(g: StochGame, prob: list[dict[str, float] | None] | None = None) -> ss.Game:
    return explicit_game(g.owner, g.succ, g.accepting, g.initial, doomed=g.doomed, prob=prob)


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(stoch_games(), st.integers(0, 2**31))
def test_almost_sure_region_matches_brute_force(g, seed):
    game = to_game(g, probabilities(g, seed) if seed % 2 else None)
    sol = ss.solve(game)
    want = almost_sure_win(g)
    assert set(np.flatnonzero(sol.win).tolist()) == want
    # The certificate (closure, ranks, WS) holds, and WS alone wins almost surely.
    assert sol.certify() is None
    ws = {q: SYS[a] for q, a in enumerate(sol.strategy.tolist()) if a >= 0}
    assert wins_with(g, ws, want)
    # allow(q): exactly the actions into the region.
    src, _, dst = game.edges()
    assert np.array_equal(sol.allowed, sol.win[dst])
    del src


@settings(max_examples=300, deadline=None)
@given(stoch_games())
def test_random_read_as_adversarial_is_sure_winning(g):
    game = to_game(g)
    adv = game.adversarial()
    assert not adv.has_random and (adv.owner == 2).sum() == sum(o != 1 for o in g.owner)
    assert set(np.flatnonzero(ss.solve(adv).win).tolist()) == sure_win(g)
    # Nature never hurts: what is won surely is won almost surely.
    assert set(np.flatnonzero(ss.solve(adv).win).tolist()) <= set(
        np.flatnonzero(ss.solve(game).win).tolist()
    )


@settings(max_examples=150, deadline=None)
@given(stoch_games())
def test_without_random_states_nothing_changes(g):
    # The same game with random states turned adversarial, built directly and by
    # adversarial(): identical Win1, ranks, WS, allow and number of layers.
    direct = to_game(
        StochGame([2 if o == 3 else o for o in g.owner], g.succ, g.accepting, g.initial, g.doomed)
    )
    a, b = ss.solve(direct), ss.solve(to_game(g).adversarial())
    for x, y in [
        (a.win, b.win),
        (a.rank, b.rank),
        (a.strategy, b.strategy),
        (a.allowed, b.allowed),
    ]:
        assert np.array_equal(x, y)
    assert a.num_layers == b.num_layers


def test_a_random_environment_is_won_where_an_adversary_wins():
    # 0 (system) -go-> 1 (nature) -> 2 (F) or back to 0; an adversary would always go back.
    g = StochGame([1, 3, 1], [{"a": 1}, {"x": 2, "y": 0}, {"a": 0}], {2}, [0])
    game = to_game(g)
    assert ss.solve(game).win.all()
    assert not ss.solve(game.adversarial()).win.any()
    assert ss.solve(game).semantics == "almost-sure"
    assert ss.solve(game.adversarial()).semantics == "sure"


def test_probabilities_are_kept_normalised_and_uniform_by_default():
    g = StochGame([1, 3, 1, 1], [{"a": 1}, {"x": 2, "y": 3, "z": 0}, {"a": 0}, {"a": 3}], {2}, [0])
    uni = to_game(g)
    assert uni.prob[1:4] == pytest.approx([1 / 3] * 3)
    assert uni.prob[0] == 0 and uni.prob[4:].sum() == 0
    p = [None, {"x": 0.2, "y": 0.3, "z": 0.5 + 1e-9}, None, None]
    game = to_game(g, p)
    assert game.prob[1:4].sum() == pytest.approx(1.0, abs=1e-15)
    assert game.prob[1:4] == pytest.approx([0.2, 0.3, 0.5])


def test_save_and_load_keep_random_states_and_probabilities(tmp_path):
    g = StochGame([1, 3, 1, 3], [{"a": 1}, {"x": 2, "y": 3}, {"a": 0}, {"x": 0, "y": 2}], {2}, [0])
    game = to_game(g, [None, {"x": 0.25, "y": 0.75}, None, None])
    path = tmp_path / "g.json"
    ss.save(game, path)
    doc = json.loads(path.read_text())
    assert [s["owner"] for s in doc["states"]] == [1, 3, 1, 3]
    # Non-uniform rows carry p; uniform rows are written without it (the default).
    assert doc["transitions"][1] == [1, "x", 2, 0.25]
    assert all(len(t) == 3 for t in doc["transitions"][3:])
    back = ss.load(path)
    assert np.array_equal(back.owner, game.owner)
    assert np.array_equal(back.prob, game.prob)
    assert np.array_equal(ss.solve(back).win, ss.solve(game).win)


BAD = [
    ("not positive", [None, {"x": 0.0, "y": 1.0}, None], "must be positive"),
    ("negative", [None, {"x": -0.5, "y": 1.5}, None], "must be positive"),
    ("infinite", [None, {"x": math.inf, "y": 0.5}, None], "must be positive and finite"),
    ("does not sum", [None, {"x": 0.5, "y": 0.4}, None], "sum to 0.9, not 1"),
    (
        "on a system state",
        [{"a": 0.5}, {"x": 0.5, "y": 0.5}, None],
        "system state 0: only random states",
    ),
    ("some only", [None, {"x": 0.5}, None], "given for 1 of its 2 moves"),
]


@pytest.mark.parametrize("label,prob,fragment", BAD, ids=[b[0] for b in BAD])
def test_bad_probabilities_get_one_clear_line(label, prob, fragment):
    g = StochGame([1, 3, 1], [{"a": 1}, {"x": 2, "y": 0}, {"a": 0}], {2}, [0])
    with pytest.raises(ss.ModelError, match=fragment) as e:
        to_game(g, prob)
    assert "\n" not in str(e.value)


def test_a_random_state_without_moves_is_refused():
    g = StochGame([1, 3], [{"a": 1}, {}], {0}, [0])
    with pytest.raises(ss.ModelError, match="random state 1: it has no successors"):
        to_game(g)


def test_bad_probabilities_in_a_file_name_the_file_and_the_transition(tmp_path):
    g = StochGame([1, 3, 1], [{"a": 1}, {"x": 2, "y": 0}, {"a": 0}], {2}, [0])
    doc = ss.io.game_to_dict(to_game(g))
    doc["transitions"][1].append("half")
    path = tmp_path / "g.json"
    path.write_text(json.dumps(doc, indent=1))
    with pytest.raises(ss.FormatError, match=r"g\.json:\d+: transitions\[1\]\[3\]: a probability"):
        ss.load(path)
    doc["transitions"][1][3] = 0.5
    doc["transitions"][2].append(0.25)
    path.write_text(json.dumps(doc, indent=1))
    with pytest.raises(ss.ModelError, match=r"g\.json.*random state 1: probabilities sum to 0\.75"):
        ss.load(path)


def test_random_states_move_by_their_probabilities_in_simulation():
    # 0 (system) -> 1 (nature: to 2 with 0.9, to 3 with 0.1) -> back to 0.
    g = StochGame([1, 3, 1, 1], [{"a": 1}, {"x": 2, "y": 3}, {"a": 0}, {"a": 0}], {2, 3}, [0])
    game = to_game(g, [None, {"x": 0.9, "y": 0.1}, None, None])
    sol = ss.solve(game)
    t = ss.simulate(game, sol, steps=4000, seed=3)
    states = np.asarray(t.state)
    after = states[np.flatnonzero(t.kind == ss.sim.ENVIRONMENT)]
    share = float(np.mean(after == 2))
    assert 0.87 < share < 0.93
    again = ss.simulate(game, sol, steps=4000, seed=3)
    assert np.array_equal(np.asarray(again.state), states)


def random_arena(seed: int) -> ss.Arena:
    """A random arena with system, adversarial and random states and non-uniform
    probabilities (every state moves; random states use the environment's names)."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 30))
    owner = rng.integers(1, 4, size=n)
    src, act, dst, prob = [], [], [], []
    for q in range(n):
        k = int(rng.integers(1, 4))
        names = SYS if owner[q] == 1 else ENV
        w = rng.uniform(0.1, 1.0, k)
        for j in range(k):
            src.append(q)
            act.append(names[j])
            dst.append(int(rng.integers(0, n)))
            prob.append(w[j] / w.sum() if owner[q] == 3 else math.nan)
    return ss.Arena.from_arrays(
        owner=owner,
        src=src,
        action=np.array(act, dtype=object),
        dst=dst,
        sys_actions=SYS,
        env_actions=ENV,
        initial=[0],
        props=["p", "q"],
        labels=rng.random((n, 2)) < 0.4,
        prob=prob,
    )


@pytest.mark.parametrize("mode", ["explicit", "implicit"])
@pytest.mark.parametrize("seed", range(12))
def test_a_product_carries_its_arenas_probabilities(monkeypatch, mode, seed):
    monkeypatch.setenv("SENSYNTH_PRODUCT", mode)
    arena = random_arena(seed)
    game = ss.product(arena, "GF p & G(q -> F !q)")
    # A product row keeps its arena row's order: edge k of (s, h) is edge k of s.
    a_off = arena.core.edges()[0]  # sources, CSR order
    starts = np.searchsorted(a_off, np.arange(arena.num_states))
    s = game.arena_state
    for q in range(game.num_states):
        lo, hi = game.offsets[q], game.offsets[q + 1]
        if hi > lo:
            first = starts[s[q]]
            assert np.array_equal(game.prob[lo:hi], arena.prob[first : first + hi - lo])
    assert np.array_equal(game.owner, arena.owner[s])
    sol = ss.solve(game)
    assert sol.certify() is None


def test_explicit_and_implicit_products_solve_alike(monkeypatch):
    for seed in range(20):
        arena = random_arena(100 + seed)
        out = []
        for mode in ("explicit", "implicit"):
            monkeypatch.setenv("SENSYNTH_PRODUCT", mode)
            sol = ss.solve(ss.product(arena, "GF p & GF q"))
            out.append((sol.win, sol.rank, sol.strategy))
        for a, b in zip(*out):
            assert np.array_equal(a, b)


def test_from_successors_takes_random_states():
    # A robot at 0 tries to reach 2 through a coin (state 1).
    succ = {0: [("go", 1)], 1: [("heads", 2), ("tails", 0)], 2: [("stay", 0)]}
    arena = ss.Arena.from_successors(
        [0],
        lambda s: succ[s],
        owner=lambda s: 3 if s == 1 else 1,
        labels=lambda s: ["goal"] if s == 2 else [],
    )
    assert arena.has_random and arena.owner.tolist() == [1, 3, 1]
    game = ss.product(arena, "GF goal")
    assert ss.solve(game).initial_winning
    assert not ss.solve(game.adversarial()).initial_winning


def test_large_random_games_solve_alike_on_any_number_of_threads():
    # Past the attractor's parallel frontier (2^14) and the initial-word split (2^16).
    rng = np.random.default_rng(5)
    n, deg = 200_000, 3
    owner = rng.choice(np.array([1, 2, 3], dtype=np.uint8), size=n, p=[0.8, 0.1, 0.1])
    src = np.repeat(np.arange(n, dtype=np.uint32), deg)
    act = np.tile(np.arange(deg, dtype=np.uint32), n)
    dst = rng.integers(0, n, size=n * deg).astype(np.uint32)
    game = ss.Game.explicit(
        owner=owner,
        accepting=rng.random(n) < 0.05,
        doomed=rng.random(n) < 0.01,
        src=src,
        action=act,
        dst=dst,
        sys_actions=SYS,
        env_actions=ENV,
        initial=[0],
    )
    try:
        out = []
        for t in (1, 2):
            ss.set_threads(t)
            sol = ss.solve(game)
            out.append((sol.win, sol.rank, sol.strategy, sol.allowed))
    finally:
        ss.set_threads(None)
    for a, b in zip(*out):
        assert np.array_equal(a, b)
    assert 0 < out[0][0].sum() < n


def test_a_saved_product_with_doomed_random_states_loads(tmp_path):
    # The product does not expand doomed states: a doomed random state has no moves, which
    # is fine (it is lost whatever it does); any other random state must move.
    for seed in range(8):
        game = ss.product(random_arena(200 + seed), "G !p & GF q")
        doomed_random = game.doomed & (game.owner == 3)
        path = tmp_path / f"g{seed}.json"
        ss.save(game, path)
        back = ss.load(path)
        assert np.array_equal(back.doomed, game.doomed)
        assert np.array_equal(back.owner, game.owner)
        assert np.array_equal(ss.solve(back).win, ss.solve(game).win)
        if doomed_random.any():
            break
    else:
        pytest.fail("no product with a doomed random state among the seeds")
