"""ss.verify under random nature (2½-player games) against a separate brute-force reference.

The closed loop of the composite controller and a game with random states (owner 3) is a
Markov decision process: the environment chooses at its configurations, while the system's
randomisation (the support of f_P, or the dead-end fallback), the sensing answers (one
branch) and nature at a random state are chance, each branch with a positive probability.
The reference below, written apart from the core and from tests/reference.py, builds that
MDP explicitly in Python from the planner's public per-belief decisions and decides almost
sure satisfaction of GF F straight from the definition: for every pure memoryless adversary
(pure memoryless strategies are optimal for the adversary's co-Büchi objective in a finite
MDP), the induced finite Markov chain must reach no losing stop, and every bottom strongly
connected component it reaches must hold a configuration whose true state is in F (or be the
won stop). Nothing of the verifier's end-component refinement is used.
"""

from __future__ import annotations

import itertools
import json
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

import sensynth as ss
from sensynth.cli import main
from sensynth.errors import BudgetError
from sensynth.verify import ClosedLoopPath
from strategies import explicit_game

SYS_ACTIONS = ["a", "b", "c"]
ENV_ACTIONS = ["x", "y", "z"]
MODES = ss.planner.ALL_MODES
SENSING_BUDGETS = (3, ss.planner.DEFAULT_SENSING_BUDGET)
# Past this many memoryless adversaries a case is not enumerated (and counted as skipped).
MAX_ADVERSARIES = 4096

WIN, LOSE = -1, -2  # the two stops of the chain
# Owner mixes of the random games: balanced, mostly nature and the system, no adversary.
FAMILIES = ((1, 2, 3), (1, 1, 3, 3, 3, 2), (1, 3))


@dataclass
class StochCase:
    """owner[q] in {1, 2, 3}; succ[q] = {action: dst}; prob[q] = {action: p} for a random
    state whose probabilities are given (else uniform)."""

    owner: list[int]
    succ: list[dict[str, int]]
    prob: list[dict[str, float] | None]
    accepting: set[int]
    initial: list[int]
    obs: list[int]
    sensors: list[tuple[list[int], list[int] | None]]
    doomed: set[int]

    @property
    def n(self) -> int:
        return len(self.owner)

    def game(self) -> ss.Game:
        return explicit_game(
            self.owner,
            self.succ,
            self.accepting,
            self.initial,
            obs=self.obs,
            sensors=self.sensors,
            doomed=self.doomed,
            prob=self.prob,
        )


def random_case(pick: Callable[[int, int], int], owners: tuple[int, ...] = (1, 2, 3)) -> StochCase:
    """A random 2½-player game with partial observation and sensors; ``pick(lo, hi)`` draws
    in [lo, hi], each owner from ``owners``. Observation classes never mix owners; a random
    state has 1-3 moves, with given probabilities half of the time; most initial sets lie in
    one observation class of Win₁ (the almost-sure region), and a game with Win₁ empty is
    mostly drawn again."""
    for _ in range(3):
        case = _random_game(pick, owners)
        win = [int(q) for q in np.flatnonzero(ss.solve(case.game()).win)]
        if win:
            break
    if win and pick(0, 7):
        o = case.obs[win[pick(0, len(win) - 1)]]
        cls = [q for q in win if case.obs[q] == o]
        case.initial = sorted({cls[pick(0, len(cls) - 1)] for _ in range(pick(1, 3))})
    else:
        case.initial = sorted({pick(0, case.n - 1) for _ in range(pick(1, 3))})
    return case


def _random_game(pick: Callable[[int, int], int], owners: tuple[int, ...]) -> StochCase:
    n = pick(3, 8)
    owner = [owners[pick(0, len(owners) - 1)] for _ in range(n)]
    classes = pick(1, 2)
    obs = [pick(0, classes - 1) * 3 + owner[q] - 1 for q in range(n)]
    succ: list[dict[str, int]] = []
    prob: list[dict[str, float] | None] = []
    for q in range(n):
        names = SYS_ACTIONS if owner[q] == 1 else ENV_ACTIONS
        k = {1: pick(2, 4), 2: pick(0, 3), 3: pick(1, 3)}[owner[q]]
        chosen = sorted({names[pick(0, 2)] for _ in range(k)})
        succ.append({a: pick(0, n - 1) for a in chosen})
        if owner[q] == 3 and pick(0, 1):
            w = [pick(1, 9) for _ in chosen]
            prob.append({a: x / sum(w) for a, x in zip(chosen, w)})
        else:
            prob.append(None)
    accepting = {q for q in range(n) if pick(0, 2) == 0}
    doomed = {q for q in range(n) if pick(0, 11) == 0}
    sensors = []
    for _ in range(pick(0, 2)):
        truth = [q for q in range(n) if pick(0, 1)]
        enabled = None if pick(0, 2) else [q for q in range(n) if pick(0, 3)]
        sensors.append((truth, enabled))
    return StochCase(owner, succ, prob, accepting, [0], obs, sensors, doomed)


# -- the reference ----------------------------------------------------------------------------

Step = tuple[str, str, "bool | None", int]


@dataclass
class Loop:
    """The explicit closed-loop MDP: configurations (true state, belief) in discovery order,
    their kind (``chance``, ``adversary``, ``win``, ``loss``), whether the system is at a dead
    end there, and their (step, successor) branches."""

    configs: list[tuple[int, frozenset[int]]]
    kind: list[str]
    dead_end: list[bool]
    succ: list[list[tuple[Step, int]]]
    losing_initial: list[int]
    initial: list[int]
    depth: list[int]

    def follow(self, initial_state: int, steps: list[Step]) -> int:
        c = next(i for i in self.initial if self.configs[i][0] == initial_state)
        for s in steps:
            c = next(d for st_, d in self.succ[c] if st_ == s)
        return c


def explore(case: StochCase, game: ss.Game, planner: ss.Planner) -> Loop:
    """The closed loop from the planner's decisions and the dynamics of ``case`` (the
    belief law: after a system action a, B' = Obs(q') ∩ {T(p, a) | p ∈ B}; after an
    environment or random move, B' = Obs(q') ∩ {T(p, σ) | p ∈ B, σ}; after sensing φ,
    B ∩ ⟦φ⟧ or B \\ ⟦φ⟧ as the true state answers)."""
    win = set(np.flatnonzero(planner.solution.win).tolist())
    truth = {f"s{i}": set(t) for i, (t, _) in enumerate(case.sensors)}
    decisions: dict[frozenset[int], tuple[str, object]] = {}

    def decide(b: frozenset[int]) -> tuple[str, object]:
        if b not in decisions:
            key = sorted(b)
            support = planner.progress_support(key)
            if support is not None:
                decisions[b] = ("act", support)
            else:
                try:
                    sensor, _ = planner.sensing_depth(key)
                except BudgetError:
                    sensor = None
                if sensor is not None:
                    decisions[b] = ("sense", sensor)
                else:
                    decisions[b] = ("dead", planner.allowed_actions(key))
        return decisions[b]

    configs: list[tuple[int, frozenset[int]]] = []
    index: dict[tuple[int, frozenset[int]], int] = {}
    losing_initial = []
    for q0 in case.initial:
        b0 = frozenset(q for q in case.initial if case.obs[q] == case.obs[q0])
        if not b0 <= win:
            losing_initial.append(q0)
        elif (q0, b0) not in index:
            index[(q0, b0)] = len(configs)
            configs.append((q0, b0))
    initial = list(range(len(configs)))
    depth = [0] * len(configs)
    kind: list[str] = []
    dead_end: list[bool] = []
    succ: list[list[tuple[Step, int]]] = []
    c = 0
    while c < len(configs):
        q, b = configs[c]
        branches: list[tuple[Step, int, frozenset[int]]] = []
        dead = False
        if case.owner[q] != 1:
            if q in case.doomed:
                k = "loss"
            elif not case.succ[q]:
                assert case.owner[q] == 2, "a random state must move"
                k = "win"
            else:
                k = "adversary" if case.owner[q] == 2 else "chance"
                post = {t for p in b for t in case.succ[p].values()}
                for name, t in case.succ[q].items():
                    b2 = frozenset(x for x in post if case.obs[x] == case.obs[t])
                    branches.append((("env", name, None, t), t, b2))
        else:
            # allow(B) keeps the belief in Win₁, which holds no doomed state.
            assert q not in case.doomed, (q, sorted(b))
            what, arg = decide(b)
            if what == "sense":
                k = "chance"
                v = q in truth[str(arg)]
                b2 = b & truth[str(arg)] if v else b - truth[str(arg)]
                branches.append((("sense", str(arg), v, q), q, frozenset(b2)))
            else:
                dead = what == "dead"
                actions = list(arg)  # type: ignore[call-overload]
                k = "chance" if actions else "loss"
                for a in actions:
                    t = case.succ[q][a]
                    post = {case.succ[p][a] for p in b if a in case.succ[p]}
                    b2 = frozenset(x for x in post if case.obs[x] == case.obs[t])
                    branches.append((("act", a, None, t), t, b2))
        kind.append(k)
        dead_end.append(dead)
        out = []
        for step, t, b2 in branches:
            if (t, b2) not in index:
                index[(t, b2)] = len(configs)
                configs.append((t, b2))
                depth.append(depth[c] + 1)
            out.append((step, index[(t, b2)]))
        succ.append(out)
        c += 1
    return Loop(configs, kind, dead_end, succ, losing_initial, initial, depth)


def _reach(chain: dict[int, list[int]], roots: list[int]) -> set[int]:
    seen, stack = set(roots), list(roots)
    while stack:
        p = stack.pop()
        for d in chain.get(p, []):
            if d not in seen:
                seen.add(d)
                stack.append(d)
    return seen


def adversaries(loop: Loop) -> int:
    """The number of pure memoryless adversaries (choices at adversary configurations)."""
    return int(np.prod([len(loop.succ[c]) for c, k in enumerate(loop.kind) if k == "adversary"]))


def almost_sure_by_enumeration(case: StochCase, loop: Loop) -> tuple[bool, str | None]:
    """Is GF F almost sure against every adversary? Enumerate the pure memoryless
    adversaries; under each the closed loop is a finite Markov chain (support only); it
    fails iff it reaches the losing stop or a bottom SCC without F. Returns the verdict
    (initial states losing included) and why some adversary wins (``losing stop`` or
    ``end component``), None if none does."""
    adv = [c for c, k in enumerate(loop.kind) if k == "adversary"]
    for pick in itertools.product(*(range(len(loop.succ[c])) for c in adv)):
        choice = dict(zip(adv, pick))
        chain: dict[int, list[int]] = {WIN: [WIN], LOSE: [LOSE]}
        for c, k in enumerate(loop.kind):
            if k == "win":
                chain[c] = [WIN]
            elif k == "loss":
                chain[c] = [LOSE]
            elif k == "adversary":
                chain[c] = [loop.succ[c][choice[c]][1]]
            else:
                chain[c] = [d for _, d in loop.succ[c]]
        reach = _reach(chain, loop.initial)
        if LOSE in reach:
            return False, "losing stop"
        for p in reach:
            rp = _reach(chain, [p])
            bottom = all(p in _reach(chain, [r]) for r in rp)
            if (
                bottom
                and WIN not in rp
                and not any(r >= 0 and loop.configs[r][0] in case.accepting for r in rp)
            ):
                return False, "end component"
    return not loop.losing_initial, None


# -- the comparison ---------------------------------------------------------------------------


def steps_of(path: ClosedLoopPath) -> list[Step]:
    return [(s.kind, s.name, s.value, s.state) for s in path.steps]


def check(case: StochCase, game: ss.Game, sol: ss.Solution, mode: str, budget: int) -> str:
    """Compare one verification with the reference; return the reference's verdict kind
    (``skipped`` when there are too many adversaries to enumerate)."""
    planner = ss.Planner(game, sol, mode=mode, sensing_budget=budget)
    loop = explore(case, game, planner)
    v = ss.verify(game, sol, mode=mode, sensing_budget=budget)
    assert v.complete and v.nature == ("random" if 3 in case.owner else "none")
    assert v.configurations == len(loop.configs), mode
    assert v.beliefs == len({b for _, b in loop.configs})
    assert v.losing_initial == loop.losing_initial
    assert v.dead_ends == sum(loop.dead_end)
    # The counterexample: a shortest path to a dead end, that the planner replays.
    assert (v.counterexample is None) == (not any(loop.dead_end))
    if v.counterexample is not None:
        cx = v.counterexample
        end = loop.follow(cx.initial_state, steps_of(cx))
        assert loop.dead_end[end] and sorted(loop.configs[end][1]) == cx.belief
        assert len(cx.steps) == min(d for d, e in zip(loop.depth, loop.dead_end) if e)
        if budget == ss.planner.DEFAULT_SENSING_BUDGET:  # replay() plans with the default
            assert ss.replay(game, cx, solution=sol, mode=mode)
    if v.losing_loop is not None:
        # A path of the closed loop into configurations that avoid F forever (or a stop).
        end = loop.follow(v.losing_loop.initial_state, steps_of(v.losing_loop))
        if loop.kind[end] != "loss":
            members = {loop.configs.index((q, frozenset(b))) for q, b in v.loop_configurations}
            assert end in members
            assert all(loop.configs[c][0] not in case.accepting for c in members)
            if len(members) < 20:  # the verdict lists at most 20: then it is the whole one
                for c in members:
                    inside = [d in members for _, d in loop.succ[c]]
                    assert all(inside) if loop.kind[c] == "chance" else any(inside)
    if adversaries(loop) > MAX_ADVERSARIES:
        return "skipped"
    want, witness = almost_sure_by_enumeration(case, loop)
    assert v.almost_sure is want, (mode, loop.kind)
    assert (v.losing_loop is None) == (witness is None)
    if loop.losing_initial:
        return "losing initial state"
    # Does reading nature as chance matter here? The same loop with every random
    # configuration read as the adversary's.
    as_adversary = Loop(
        loop.configs,
        [
            "adversary" if k == "chance" and case.owner[q] == 3 else k
            for (q, _), k in zip(loop.configs, loop.kind)
        ],
        loop.dead_end,
        loop.succ,
        loop.losing_initial,
        loop.initial,
        loop.depth,
    )
    verdict = "almost sure" if want else f"not almost sure: {witness}"
    if any(case.owner[q] == 3 for q, _ in v.loop_configurations):
        verdict += " through nature"
    if adversaries(as_adversary) <= MAX_ADVERSARIES:
        if almost_sure_by_enumeration(case, as_adversary)[0] != want:
            return verdict + ", only by chance"
    return verdict


@st.composite
def cases(draw) -> StochCase:
    owners = draw(st.sampled_from(FAMILIES))
    return random_case(lambda lo, hi: draw(st.integers(lo, hi)), owners)


@settings(max_examples=150, deadline=None)
@given(cases(), st.sampled_from(MODES), st.sampled_from(SENSING_BUDGETS))
def test_verify_matches_the_enumeration_reference(case, mode, budget):
    game = case.game()
    event(check(case, game, ss.solve(game), mode, budget))


def test_seeded_random_loops_match_and_cover_every_verdict():
    seen: Counter[str] = Counter()
    for seed in range(600):
        rng = np.random.default_rng(seed)
        pick = lambda lo, hi, rng=rng: int(rng.integers(lo, hi + 1))  # noqa: E731
        case = random_case(pick, FAMILIES[seed % len(FAMILIES)])
        game = case.game()
        sol = ss.solve(game)
        for mode in MODES:
            seen[check(case, game, sol, mode, SENSING_BUDGETS[seed % 2])] += 1
    total = sum(seen.values())
    assert seen["skipped"] < 0.05 * total, seen
    for kind in (
        "almost sure, only by chance",
        "almost sure",
        "not almost sure: losing stop",
        "not almost sure: end component",
        "not almost sure: end component through nature",
        "losing initial state",
    ):
        assert seen[kind] >= 10, (kind, seen)


# -- hand-made loops --------------------------------------------------------------------------


def nature_loop(owner: int, p_stay: float | None = None) -> ss.Game:
    """System state 0 acts to state 1 (owner ``owner``), which moves back to 0 (``x``) or
    to itself (``y``); F = {0}. An adversary stays at 1 forever; nature leaves it with
    probability 1."""
    prob = None
    if owner == 3 and p_stay is not None:
        prob = np.array([np.nan, 1 - p_stay, p_stay])
    return ss.Game.explicit(
        owner=np.array([1, owner]),
        accepting=np.array([True, False]),
        src=np.array([0, 1, 1]),
        action=np.array(["a", "x", "y"], dtype=object),
        dst=np.array([1, 0, 1]),
        sys_actions=["a"],
        env_actions=["x", "y"],
        initial=np.array([0]),
        prob=prob,
    )


def test_an_end_component_keeps_every_branch_of_a_random_state():
    adversarial = nature_loop(2)
    sol = ss.solve(adversarial)
    assert not sol.initial_winning
    for p in (None, 0.5, 0.999):
        g = nature_loop(3, p)
        v = ss.verify(g, ss.solve(g))
        assert v.complete and v.almost_sure is True and v.losing_loop is None
        assert v.nature == "random" and v.nature_as == {"almost_sure": "chance"}
    # The adversarial reading of the same game is lost with complete information already.
    assert not ss.solve(nature_loop(3).adversarial()).initial_winning


def test_an_end_component_through_nature_avoiding_f_is_found():
    # 0 (system): a -> 1, b -> 2 (F, back to 0); 1 (random): x -> 0, y -> 3; 3: a -> 1.
    # The fixed policy (smallest allowed action) plays a at 0: nature keeps the play in
    # {0, 1, 3} with probability 1, an end component holding the random state with all its
    # branches. The other modes randomise over the progress support and win.
    g = ss.Game.explicit(
        owner=np.array([1, 3, 1, 1]),
        accepting=np.array([False, False, True, False]),
        src=np.array([0, 0, 1, 1, 2, 3]),
        action=np.array(["a", "b", "x", "y", "a", "a"], dtype=object),
        dst=np.array([1, 2, 0, 3, 0, 1]),
        sys_actions=["a", "b"],
        env_actions=["x", "y"],
        initial=np.array([0]),
        prob=np.array([np.nan, np.nan, 0.25, 0.75, np.nan, np.nan]),
    )
    sol = ss.solve(g)
    v = ss.verify(g, sol, mode="fixed")
    assert v.almost_sure is False and v.dead_end_free
    assert sorted(q for q, _ in v.loop_configurations) == [0, 1, 3]
    assert v.losing_loop is not None and v.losing_loop.steps == []
    for mode in ("paper", "rank", "greedy"):
        assert ss.verify(g, sol, mode=mode).almost_sure is True


def test_semantics_field_without_random_states():
    g = ss.Game.explicit(
        owner=np.array([1, 2]),
        accepting=np.array([True, False]),
        src=np.array([0, 1]),
        action=np.array(["a", "x"], dtype=object),
        dst=np.array([1, 0]),
        sys_actions=["a"],
        env_actions=["x"],
        initial=np.array([0]),
    )
    v = ss.verify(g, ss.solve(g))
    assert v.almost_sure is True and v.nature == "none"
    d = v.to_dict()
    assert d["nature"] == "none" and d["nature_as"] == {"almost_sure": "chance"}


def test_verify_cli_json_reports_the_semantics(tmp_path, capsys):
    path = tmp_path / "loop.json"
    ss.save(nature_loop(3, 0.9), str(path))
    assert main(["verify", str(path), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["almost_sure"] is True
    assert doc["nature"] == "random" and doc["nature_as"] == {"almost_sure": "chance"}
    assert main(["verify", str(path)]) == 0
    out = capsys.readouterr().out
    assert "random states" in out
    # Not winnable: nature reaches the system's dead end 2 with positive probability. The
    # JSON still says how nature was read.
    lost = ss.Game.explicit(
        owner=np.array([1, 3, 1]),
        accepting=np.array([True, False, False]),
        src=np.array([0, 1, 1]),
        action=np.array(["a", "x", "y"], dtype=object),
        dst=np.array([1, 0, 2]),
        sys_actions=["a"],
        env_actions=["x", "y"],
        initial=np.array([0]),
    )
    path = tmp_path / "lost.json"
    ss.save(lost, str(path))
    assert main(["verify", str(path), "--json"]) != 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["initial_winning"] is False and doc["losing_initial"] == [0]
    assert doc["nature"] == "random" and doc["nature_as"] == {"almost_sure": "chance"}


@pytest.mark.parametrize("mode", MODES)
def test_every_mode_on_the_hand_made_loop(mode):
    g = nature_loop(3, 0.7)
    v = ss.verify(g, ss.solve(g), mode=mode)
    assert v.complete and v.almost_sure is True
