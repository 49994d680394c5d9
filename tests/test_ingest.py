"""Ingestion of explicit games and arenas from numpy arrays (issue #22).

Ids that fit 32 bits (owner codes a byte) skip the int64 detour, and edges already in CSR
order (sources non-decreasing, each source's actions increasing) are checked in one pass and
moved into the graph; everything else takes the general path. Every path must build the same
model and report the same error for the same bad input.
"""

from __future__ import annotations

import numpy as np
import pytest

import sensynth as ss

SYS = ["a", "b", "c"]
ENV = ["x", "y"]


def random_arrays(rng: np.random.Generator, n: int, p_random: float = 0.0):
    """A random game's arrays in CSR order (random states uniform)."""
    owner = rng.integers(1, 3, size=n)
    owner[rng.random(n) < p_random] = 3
    src, act, dst = [], [], []
    for q in range(n):
        k = len(SYS) if owner[q] == 1 else len(ENV)
        acts = np.flatnonzero(rng.random(k) < 0.7)
        if owner[q] == 3 and len(acts) == 0:
            acts = np.array([0])
        for a in acts:
            src.append(q)
            act.append(int(a))
            dst.append(int(rng.integers(0, n)))
    return dict(
        owner=np.asarray(owner, dtype=np.uint8),
        src=np.asarray(src, dtype=np.uint32),
        action=np.asarray(act, dtype=np.uint32),
        dst=np.asarray(dst, dtype=np.uint32),
    )


def variants(arrays: dict[str, np.ndarray], rng: np.random.Generator):
    """The same edges as every path sees them: CSR order in uint32, shuffled in uint32,
    int64 and int32 arrays, Python lists."""
    perm = rng.permutation(len(arrays["src"]))
    shuffled = {k: (v if k == "owner" else v[perm]) for k, v in arrays.items()}
    yield "uint32 sorted", arrays
    yield "uint32 shuffled", shuffled
    yield "int64", {k: v.astype(np.int64) for k, v in arrays.items()}
    yield "int32 shuffled", {k: v.astype(np.int32) for k, v in shuffled.items()}
    yield "uint16", {k: v.astype(np.uint16) for k, v in arrays.items()}
    yield "lists", {k: v.tolist() for k, v in arrays.items()}


def game_of(arrays, **kw):
    args = dict(sys_actions=SYS, env_actions=ENV, initial=[0], accepting=[0])
    args.update(arrays)
    args.update(kw)
    return ss.Game.explicit(**args)


def solution_of(game):
    sol = ss.solve(game)
    return (sol.win.tobytes(), sol.rank.tobytes(), sol.strategy.tobytes(), sol.allowed.tobytes())


@pytest.mark.parametrize("p_random", [0.0, 0.3])
def test_every_path_builds_the_same_game(p_random):
    rng = np.random.default_rng(3)
    for n in [1, 2, 7, 60, 400]:
        arrays = random_arrays(rng, n, p_random)
        acc = rng.random(n) < 0.3
        want = None
        for name, v in variants(arrays, rng):
            g = game_of(v, accepting=acc)
            got = (
                [x.tolist() for x in g.edges()],
                g.offsets.tolist(),
                g.owner.tolist(),
                g.prob.tolist() if g.has_random else None,
                solution_of(g),
            )
            if want is None:
                want = got
            assert got == want, f"n {n}: {name}"


def test_large_sorted_game_builds_as_the_general_path():
    # Past the size where the checks and the reverse index run in parallel.
    rng = np.random.default_rng(8)
    n, deg = 200_000, 2
    arrays = dict(
        owner=rng.integers(1, 3, size=n).astype(np.uint8),
        src=np.repeat(np.arange(n, dtype=np.uint32), deg),
        action=np.tile(np.arange(deg, dtype=np.uint32), n),
        dst=rng.integers(0, n, size=n * deg).astype(np.uint32),
    )
    acc = rng.random(n) < 0.05
    fast = game_of(arrays, accepting=acc)
    perm = rng.permutation(n * deg)
    slow = game_of(
        {k: (v if k == "owner" else v[perm].astype(np.int64)) for k, v in arrays.items()},
        accepting=acc,
    )
    for a, b in zip(fast.edges(), slow.edges()):
        assert np.array_equal(a, b)
    assert solution_of(fast) == solution_of(slow)


def test_arena_from_arrays_takes_the_same_paths():
    rng = np.random.default_rng(4)
    arrays = random_arrays(rng, 50)
    want = None
    for name, v in variants(arrays, rng):
        a = ss.Arena.from_arrays(sys_actions=SYS, env_actions=ENV, initial=[0], **v)
        got = [a.src.tolist(), a.action.tolist(), a.dst.tolist(), a.owner.tolist()]
        if want is None:
            want = got
        assert got == want, name


def base_arrays():
    # 0 (sys) -a-> 1, -b-> 2; 1 (env) -x-> 0; 2 (sys) -a-> 2; 3 (random) -x-> 0, -y-> 1
    return dict(
        owner=np.array([1, 2, 1, 3], dtype=np.uint8),
        src=np.array([0, 0, 1, 2, 3, 3], dtype=np.uint32),
        action=np.array([0, 1, 0, 0, 0, 1], dtype=np.uint32),
        dst=np.array([1, 2, 0, 2, 0, 1], dtype=np.uint32),
    )


def edit(**changes):
    def f(a):
        for k, (i, v) in changes.items():
            a[k] = a[k].astype(np.int64)
            a[k][i] = v
        return a

    return f


BAD = {
    "target out of range": edit(dst=(3, 4)),
    "source out of range": edit(src=(5, 4)),
    "negative target": edit(dst=(1, -1)),
    "action out of range": edit(action=(2, 2)),
    "duplicate transition": edit(action=(1, 0)),
    "owner code": edit(owner=(2, 4)),
    "owner code zero": edit(owner=(0, 0)),
    "unsorted duplicate": lambda a: {
        **a,
        "src": a["src"][[2, 0, 1, 3, 4, 5]],
        "action": np.array([0, 0, 0, 0, 0, 1])[[2, 0, 1, 3, 4, 5]],
        "dst": a["dst"][[2, 0, 1, 3, 4, 5]],
    },
    "random state without moves": lambda a: {
        **a,
        "src": a["src"][:4],
        "action": a["action"][:4],
        "dst": a["dst"][:4],
    },
    "length mismatch": lambda a: {**a, "dst": a["dst"][:5]},
    "empty initial": lambda a: {**a, "initial": []},
    "bad probability": lambda a: {**a, "prob": np.array([np.nan] * 4 + [0.7, 0.7])},
}


@pytest.mark.parametrize("what", sorted(BAD))
def test_bad_input_reports_the_same_error_on_every_path(what):
    messages = set()
    for dtype in [np.uint32, np.int64, np.uint8, None]:
        a = BAD[what](base_arrays())
        conv = {}
        for k, v in a.items():
            if k in ("owner", "src", "action", "dst") and dtype is not None:
                v = np.asarray(v)
                if dtype is not np.int64 and (v.min(initial=0) < 0 or v.max(initial=0) > 255):
                    v = v.astype(np.int64)  # negative ids stay int64 (they would wrap)
                else:
                    v = v.astype(dtype)
            elif dtype is None and isinstance(v, np.ndarray):
                v = v.tolist()
            conv[k] = v
        args = dict(initial=[0])
        args.update(conv)
        with pytest.raises(ss.ModelError) as e:
            game_of(args)
        messages.add(str(e.value))
    assert len(messages) == 1, messages
