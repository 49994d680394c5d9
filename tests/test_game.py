import numpy as np
import pytest

import sensynth as ss


def small_arena(**kw):
    # 0 (sys) -go-> 1 (env) -x-> 0, -y-> 2 (sys, labelled bad) -s-> 2
    args = dict(
        owner=[1, 2, 1],
        src=[0, 0, 1, 1, 2],
        action=["go", "stay", "x", "y", "s"],
        dst=[1, 0, 0, 2, 2],
        sys_actions=["go", "stay", "s"],
        env_actions=["x", "y"],
        initial=[0],
        props=["a", "b"],
        labels={"a": [1], "b": [2]},
    )
    args.update(kw)
    return ss.Arena.from_arrays(**args)


def test_hand_computed_product():
    arena = small_arena()
    aut = ss.translate("GF a", props=arena.props)
    game = ss.product(arena, aut)
    # Reachable pairs (s, h) with h' = δ(h, L(s')) computed by hand from the automaton.
    expected = set()
    h0 = aut.step(aut.initial, set())
    frontier = [(0, h0)]
    succ = {0: [1, 0], 1: [0, 2], 2: [2]}
    lab = {0: set(), 1: {"a"}, 2: {"b"}}
    while frontier:
        s, h = frontier.pop()
        if (s, h) in expected:
            continue
        expected.add((s, h))
        for t in succ[s]:
            frontier.append((t, aut.step(h, lab[t])))
    got = set(zip(game.arena_state.tolist(), game.dba_state.tolist()))
    assert got == expected
    assert game.num_states == len(expected)
    for q in range(game.num_states):
        assert game.accepting[q] == aut.accepting[game.dba_state[q]]
        assert game.owner[q] == arena.owner[game.arena_state[q]]
    q0 = game.state_of(0)
    assert game.initial.tolist() == [q0]
    q1 = game.successor(q0, "go")
    assert game.arena_state[q1] == 1
    assert game.successor(q0, "s") is None


def test_product_with_env_escape_is_losing():
    sol = ss.solve(ss.product(small_arena(), "GF a & G !b"))
    assert not sol.initial_winning
    sol2 = ss.solve(ss.product(small_arena(), "GF a | GF b"))
    assert sol2.initial_winning


def test_from_successors_matches_from_arrays():
    succ = {0: [("go", 1), ("stay", 0)], 1: [("x", 0), ("y", 2)], 2: [("s", 2)]}
    arena = ss.Arena.from_successors(
        [0],
        lambda s: succ[s],
        owner=lambda s: 2 if s == 1 else 1,
        labels=lambda s: {1: ["a"], 2: ["b"]}.get(s, []),
        props=["a", "b"],
    )
    ref = small_arena()
    g1, g2 = ss.product(arena, "GF a & G !b"), ss.product(ref, "GF a & G !b")
    assert g1.num_states == g2.num_states and g1.num_edges == g2.num_edges
    assert np.array_equal(ss.solve(g1).win, ss.solve(g2).win)
    assert arena.index_of(2) == 2


def test_observations_from_observable_predicates():
    arena = small_arena(observable=["b"])
    # Turn + b: states 0 and 2 are both system states, b tells them apart.
    assert len(set(arena.obs.tolist())) == 3
    arena2 = small_arena(observable=[])
    assert arena2.obs[0] == arena2.obs[2] != arena2.obs[1]


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        (dict(dst=[1, 0, 0, 7, 2]), "state 7 does not exist"),
        (dict(action=["go", "go", "x", "y", "s"]), "two transitions for action 'go'"),
        (dict(action=["go", "stay", "x", "y", "x"]), "unknown system action 'x'"),
        (dict(initial=[]), "initial states is empty"),
        (dict(initial=[5]), "initial\\[0\\]: state 5 does not exist"),
        (dict(obs=[0, 0, 1]), "observation 0 holds system state 0 and environment state 1"),
        (dict(owner=[1, 4, 1]), "owner must be 1"),
        (dict(labels={"c": [0]}), "'c' is not a declared proposition"),
    ],
)
def test_bad_models_are_clear_errors(kw, match):
    with pytest.raises(ss.ModelError, match=match):
        small_arena(**kw)


def test_unknown_proposition_in_product_and_budget():
    arena = small_arena()
    with pytest.raises(ss.SpecError, match="unknown proposition 'zz'.*known: a, b"):
        ss.product(arena, "GF zz")
    with pytest.raises(ss.BudgetError, match="product states"):
        ss.product(arena, "GF a", max_states=1)


def test_pgsolver_export(tmp_path):
    game = ss.product(small_arena(), "GF a")
    text = game.to_pgsolver()
    lines = text.strip().splitlines()
    assert lines[0] == f"parity {game.num_states + 1};"
    assert len(lines) == game.num_states + 3
    path = tmp_path / "g.pg"
    game.to_pgsolver(path)
    assert path.read_text() == text


def test_pgsolver_agrees_with_spot():
    import spot

    game = ss.product(small_arena(), "GF a & G !b")
    sol = ss.solve(game)
    arena_ = spot.automaton(game.to_pgsolver())  # Spot reads PGSolver files
    spot.solve_parity_game(arena_)
    w = spot.get_state_winners(arena_)
    q0 = int(game.initial[0])
    assert bool(w[q0] == 0) == bool(sol.win[q0])


def test_memory_budget_is_a_clear_error():
    with pytest.raises(
        ss.BudgetError,
        match=r"the product game \(.* states, .* edges\) needs about .*, over the memory budget",
    ):
        ss.product(small_arena(), "GF a", max_memory=10)
    assert ss.product(small_arena(), "GF a", max_memory=10**6).num_states > 0


def test_predicates_are_lifted_to_the_product():
    arena = small_arena(predicates={"home": [0]})
    game = ss.product(arena, "GF a")
    assert game.predicate("home").tolist() == (game.arena_state == 0).tolist()
    assert game.predicate("b").tolist() == (game.arena_state == 2).tolist()
    with pytest.raises(
        ss.InvalidArgumentError, match="unknown proposition or predicate 'zz'.*known: a, b, home"
    ):
        game.predicate("zz")


def test_product_marks_rejecting_sinks_doomed_and_keeps_them_through_files(tmp_path):
    game = ss.product(small_arena(), "GF a & G !b")
    doomed = game.doomed
    assert doomed.any()
    # The states after a violation of G !b are doomed and unexpanded.
    assert all(game.arena_state[q] == 2 for q in np.flatnonzero(doomed))
    assert all(len(game.action_names(int(q))) == 0 for q in np.flatnonzero(doomed))
    sol = ss.solve(game)
    assert not sol.win[doomed].any() and sol.certify() is None
    path = tmp_path / "g.json"
    ss.save(game, path)
    again = ss.load(path)
    assert np.array_equal(again.doomed, doomed)
    assert np.array_equal(ss.solve(again).win, sol.win)


def test_pgsolver_with_doomed_environment_states_agrees_with_spot():
    import spot

    # 0 (sys) -go-> 1 (env, doomed, no moves); 0 -ok-> 2 (env, accepting) -x-> 0.
    game = ss.Game.explicit(
        owner=[1, 2, 2],
        accepting=[False, False, True],
        src=[0, 0, 2],
        action=["go", "ok", "x"],
        dst=[1, 2, 0],
        sys_actions=["go", "ok"],
        env_actions=["x"],
        initial=[0],
        doomed=[1],
    )
    sol = ss.solve(game)
    assert sol.win.tolist() == [True, False, True]
    a = spot.automaton(game.to_pgsolver())
    spot.solve_parity_game(a)
    w = spot.get_state_winners(a)  # False: player Even (the system) wins
    assert [not bool(w[q]) for q in range(3)] == sol.win.tolist()


@pytest.mark.parametrize("r, k", [(5, 4), (1, 1), (400, 300)])  # the last: rows in parallel
def test_components_arena_equals_the_same_arena_from_arrays(r, k):
    rng = np.random.default_rng(5 + r)
    sys_next = rng.integers(-1, r, size=(r, 3))
    env_next = rng.integers(-1, k, size=(k, 2))
    n = 2 * r * k
    # Row by row as the components define them: system state x·K + w moves by sys_next[x]
    # to R·K + x'·K + w, environment state R·K + x·K + w by env_next[w] to x·K + w'.
    x, w, a = np.meshgrid(np.arange(r), np.arange(k), np.arange(3), indexing="ij")
    ok = sys_next[x, a] >= 0
    src = list((x * k + w)[ok])
    act = list(a[ok])
    dst = list((r * k + sys_next[x, a] * k + w)[ok])
    x, w, b = np.meshgrid(np.arange(r), np.arange(k), np.arange(2), indexing="ij")
    ok = env_next[w, b] >= 0
    src += list((r * k + x * k + w)[ok])
    act += list(b[ok])
    dst += list((x * k + env_next[w, b])[ok])
    labels = rng.random((n, 2)) < 0.3
    common = dict(
        sys_actions=["a", "b", "c"],
        env_actions=["x", "y"],
        initial=[0, 1],
        props=["p", "q"],
        labels=labels,
    )
    a1 = ss.Arena.from_components(sys_next=sys_next, env_next=env_next, **common)
    a2 = ss.Arena.from_arrays(
        owner=np.repeat([1, 2], r * k), src=src, action=act, dst=dst, **common
    )
    for arr1, arr2 in zip(a1.core.edges(), a2.core.edges()):
        assert np.array_equal(arr1, arr2)
    g1, g2 = ss.product(a1, "GF p & G !q"), ss.product(a2, "GF p & G !q")
    assert np.array_equal(ss.solve(g1).win, ss.solve(g2).win)
    bad = sys_next.copy()
    bad[0, 0] = r
    with pytest.raises(ss.ModelError, match=f"system moves table.*state {r} does not exist"):
        ss.Arena.from_components(sys_next=bad, env_next=env_next, **common)
