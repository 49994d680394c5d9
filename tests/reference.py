"""Slow, obviously correct reference implementations used as oracles by the tests.

Everything here works on plain Python dicts and sets, straight from the definitions, and
shares no code with the Rust core.
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class RefGame:
    """An explicit game: owner[q] in {1, 2}, succ[q] = {action_name: dst}, accepting set."""

    owner: list[int]
    succ: list[dict[str, int]]
    accepting: set[int]
    initial: list[int]
    obs: list[int] = field(default_factory=list)

    @property
    def n(self) -> int:
        return len(self.owner)


def ref_game_of(game) -> RefGame:
    """A product game's edges as a RefGame (action ids as names), plus one system dead end,
    state n, that every doomed state moves to: a doomed state is lost whoever owns it (as in
    the PGSolver export)."""
    src, act, dst = game.edges()
    n = game.num_states
    succ: list[dict[str, int]] = [{} for _ in range(n + 1)]
    for s, a, d in zip(src.tolist(), act.tolist(), dst.tolist()):
        succ[s][str(a)] = d
    for q in [int(q) for q in game.doomed.nonzero()[0]]:
        succ[q]["lost"] = n
    accepting = {int(q) for q in game.accepting.nonzero()[0]}
    return RefGame(game.owner.tolist() + [1], succ, accepting, game.initial.tolist())


def cpre(g: RefGame, x: set[int]) -> set[int]:
    """States where the system can force the next state into x (env dead ends included)."""
    out = set()
    for q in range(g.n):
        targets = list(g.succ[q].values())
        if g.owner[q] == 1:
            if any(t in x for t in targets):
                out.add(q)
        elif all(t in x for t in targets):
            out.add(q)
    return out


def buchi_win(g: RefGame) -> set[int]:
    """Win1 = nu Z. mu Y. (F ∩ CPre(Z)) ∪ CPre(Y), by naive iteration."""
    z = set(range(g.n))
    while True:
        y: set[int] = set()
        while True:
            y2 = (g.accepting & cpre(g, z)) | cpre(g, y)
            if y2 == y:
                break
            y = y2
        if y == z:
            return z
        z = y


def ranks(g: RefGame, win: set[int]) -> dict[int, int]:
    """Layers of the system attractor to F ∩ Win inside Win, round by round."""
    layer = {q: 0 for q in g.accepting & win}
    i = 0
    while True:
        i += 1
        x = set(layer)
        new = []
        for q in win - x:
            targets = [t for t in g.succ[q].values() if t in win]
            if g.owner[q] == 1:
                ok = any(t in x for t in targets)
            else:
                ok = all(t in x for t in targets)
            if ok:
                new.append(q)
        if not new:
            return layer
        for q in new:
            layer[q] = i


def strategy_is_winning(g: RefGame, win: set[int], ws: dict[int, str]) -> str | None:
    """Check WS on Win: no exit from Win and no cycle avoiding F (None when fine)."""
    edges: dict[int, list[int]] = {}
    for q in win:
        if g.owner[q] == 1:
            if q not in ws or ws[q] not in g.succ[q]:
                return f"system state {q} has no valid WS action"
            edges[q] = [g.succ[q][ws[q]]]
        else:
            edges[q] = list(g.succ[q].values())
        for t in edges[q]:
            if t not in win:
                return f"state {q} can leave Win1"
    # No cycle in the graph restricted to Win \ F (DFS colouring).
    rest = win - g.accepting
    color = dict.fromkeys(rest, 0)
    for root in rest:
        if color[root]:
            continue
        stack = [(root, iter(edges[root]))]
        color[root] = 1
        while stack:
            q, it = stack[-1]
            nxt = next((t for t in it if t in rest), None)
            if nxt is None:
                color[q] = 2
                stack.pop()
            elif color[nxt] == 1:
                return f"cycle avoiding F through {nxt}"
            elif color[nxt] == 0:
                color[nxt] = 1
                stack.append((nxt, iter(edges[nxt])))
    return None


def fp_defined(mode: str, belief: list[int], win, rank, ws, allow) -> bool:
    """f_P definedness from the definitions.

    win: set; rank: dict; ws: dict q -> action; allow: dict q -> set of actions; for the rank
    modes lower(q) is computed from ``succ_rank``: dict q -> {action: rank of successor}.
    """
    if not belief or any(q not in win for q in belief):
        return False
    allow_b = set.intersection(*(set(allow[q]) for q in belief))
    if mode == "paper":
        return all(ws.get(q) in allow_b for q in belief)
    raise ValueError(mode)


def fp_defined_rank(mode: str, belief, win, rank, allow, succ_rank) -> bool:
    if not belief or any(q not in win for q in belief):
        return False
    allow_b = set.intersection(*(set(allow[q]) for q in belief))

    def lower(q):
        return {a for a in allow[q] if rank[q] == 0 or succ_rank[q][a] < rank[q]}

    if mode == "rank":
        return all(lower(q) & allow_b for q in belief)
    if mode == "greedy":
        common = set(allow_b)
        for q in belief:
            common &= lower(q)
        return bool(common)
    raise ValueError(mode)


def sensing_depth_by_tree(belief, sensors, reach) -> int | None:
    """The paper's construction, literally: build BRTree(B) as a tree (no sharing), then the
    attractor X0 = Reach, X_{i+1} = X_i ∪ {B | ∃a all children under a in X_i}.

    sensors: list of (truth set, enabled set); reach: belief (frozenset) -> bool.
    Returns the least i with the root in X_i, or None.
    """
    nodes: list[frozenset] = []
    children: list[dict[int, list[int]]] = []

    def build(b: frozenset) -> int:
        k = len(nodes)
        nodes.append(b)
        children.append({})
        if reach(b):
            return k
        for a, (truth, enabled) in enumerate(sensors):
            if not b <= enabled:
                continue
            b1, b2 = b & truth, b - truth
            if b1 and b2:
                children[k][a] = [build(b1), build(b2)]
        return k

    root = build(frozenset(belief))
    x = {k for k, b in enumerate(nodes) if reach(b)}
    i = 0
    while True:
        if root in x:
            return i
        new = {
            k
            for k in range(len(nodes))
            if k not in x and any(all(c in x for c in cs) for cs in children[k].values())
        }
        if not new:
            return None
        x |= new
        i += 1


# -- closed loop ------------------------------------------------------------------------------

# Kinds of closed-loop configurations.
RANDOM = "random"  # f_P defined, or a dead end with a fallback: one branch per action
DETERMINISTIC = "deterministic"  # f_S senses: the true state answers
ADVERSARIAL = "adversarial"  # the environment picks a move
WIN = "win"  # an environment state with no move: the play ends, won
LOSS = "loss"  # a doomed state, or a dead end whose allow(B) is empty


@dataclass
class ClosedLoopRef:
    """The closed loop of the composite controller, explored breadth first.

    ``configs`` lists the configurations (true state, belief) in discovery order; ``kind``,
    ``depth``, ``dead_end`` and ``succ`` (a list of (step, successor index) per configuration,
    a step being (kind, name, value, state)) are indexed like it.
    """

    configs: list[tuple[int, frozenset[int]]]
    kind: list[str]
    depth: list[int]
    dead_end: list[bool]
    succ: list[list[tuple[tuple[str, str, bool | None, int], int]]]
    losing_initial: list[int]
    stay_outside_f: set[int]

    @property
    def configurations(self) -> int:
        return len(self.configs)

    @property
    def beliefs(self) -> int:
        return len({b for _, b in self.configs})

    @property
    def dead_ends(self) -> int:
        return sum(self.dead_end)

    @property
    def dead_end_distance(self) -> int | None:
        """Steps from an initial configuration to the nearest dead end (None: no dead end)."""
        ds = [d for d, dead in zip(self.depth, self.dead_end) if dead]
        return min(ds) if ds else None

    @property
    def loss_reachable(self) -> bool:
        return LOSS in self.kind

    @property
    def almost_sure(self) -> bool:
        """Every environment behaviour satisfies GF F with probability one (see
        :func:`closed_loop_reference`), and every initial state can start."""
        return not self.losing_initial and not self.loss_reachable and not self.stay_outside_f

    def index(self, q: int, belief: list[int] | frozenset[int]) -> int | None:
        key = (q, frozenset(belief))
        return next((i for i, c in enumerate(self.configs) if c == key), None)

    def follow(self, initial_state: int, steps: list[tuple[str, str, bool | None, int]]) -> int:
        """The configuration reached along ``steps`` from ``initial_state``; KeyError if the
        path is not one of the closed loop."""
        start = [
            i for i, (q, _) in enumerate(self.configs) if self.depth[i] == 0 and q == initial_state
        ]
        if not start:
            raise KeyError(f"no initial configuration at state {initial_state}")
        c = start[0]
        for k, step in enumerate(steps):
            nxt = [c2 for s, c2 in self.succ[c] if s == step]
            if not nxt:
                raise KeyError(f"step {k} {step} leaves the closed loop at {self.configs[c]}")
            c = nxt[0]
        return c


def closed_loop_reference(game, sol, planner) -> ClosedLoopRef:
    """Explore the closed loop of ``planner`` on ``game`` and decide almost-sure winning.

    Only the planner's public per-belief decisions are used (``progress_support``,
    ``sensing_depth``, ``allowed_actions``); the dynamics come from the game's public arrays
    and ``successor``, the belief updates from the law in ``sensynth.planner``:
    B' = Obs(q') ∩ {T(p, a) | p ∈ B} after action a, B' = Obs(q') ∩ {T(p, σ) | p ∈ B, σ}
    after an environment move, B ∩ ⟦φ⟧ or B \\ ⟦φ⟧ after sensing φ (the true state answers).

    Initial configurations are (q₀, B₀) with B₀ = {q ∈ Q₀ | Obs(q) = Obs(q₀)}; when B₀ leaves
    Win₁, q₀ is a losing initial state and is not explored.

    Almost-sure satisfaction. Read the closed loop as a Markov decision process where the
    environment chooses at adversarial configurations and the rest is chance (random
    branches uniform, deterministic ones a single branch). The environment makes GF F fail
    with positive probability iff a losing stop is reachable, or S ≠ ∅ where S is the
    greatest set of reachable, non-terminal configurations whose true state is not in F with
    "random/deterministic: some successor, and all successors, in S; adversarial: some
    successor in S". Why: (⇐) with S ≠ ∅, fix for the environment a successor in S at each
    adversarial configuration of S; on S this is a finite Markov chain closed under its
    edges, so it has a bottom strongly connected component, which is an end component
    avoiding F; it is reached with positive probability (every explored configuration is
    reachable by a path of positive probability under suitable environment moves) and then
    never left, so F is never seen again. (⇒) if F is avoided from some point on with positive
    probability and no stop is lost, then with positive probability the set of configurations
    visited infinitely often is an end component (a classic fact about finite MDPs), it avoids
    F and holds no terminal configuration; an end component satisfies the conditions of S
    (random members keep all their successors inside, adversarial ones some), so it lies in
    the greatest such set, and S ≠ ∅. S is computed by plain iteration from the candidate set,
    removing configurations that break their condition until nothing changes (not by the
    strongly connected component refinement the Rust verifier uses).
    """
    from sensynth import BudgetError

    win = {int(q) for q in range(game.num_states) if sol.win[q]}
    owner = [int(x) for x in game.owner]
    obs = [int(x) for x in game.obs]
    accepting = [bool(x) for x in game.accepting]
    doomed = [bool(x) for x in game.doomed]
    initial = [int(q) for q in game.initial]
    moves = [
        [(name, game.successor(q, name)) for name in game.action_names(q)]
        for q in range(game.num_states)
    ]
    truth = {
        s: {int(q) for q, t in enumerate(game.sensor_truth(s)) if t} for s in game.sensor_names
    }

    decisions: dict[frozenset[int], tuple[str, object]] = {}

    def decide(b: frozenset[int]) -> tuple[str, object]:
        """('act', support) | ('sense', sensor) | ('dead', allow(B)) at a system belief."""
        if b not in decisions:
            key = sorted(b)
            support = planner.progress_support(key)
            if support is not None:
                decisions[b] = ("act", list(support))
            else:
                try:
                    sensor, depth = planner.sensing_depth(key)
                except BudgetError:
                    sensor, depth = None, None
                if sensor is not None:
                    decisions[b] = ("sense", sensor)
                else:
                    # (None, 0) would say f_P is defined, which progress_support denied.
                    assert depth is None, (key, depth)
                    decisions[b] = ("dead", list(planner.allowed_actions(key)))
        return decisions[b]

    configs: list[tuple[int, frozenset[int]]] = []
    index: dict[tuple[int, frozenset[int]], int] = {}
    depth: list[int] = []
    losing_initial = []
    for q0 in initial:
        b0 = frozenset(q for q in initial if obs[q] == obs[q0])
        if not b0 <= win:
            losing_initial.append(q0)
            continue
        if (q0, b0) not in index:
            index[(q0, b0)] = len(configs)
            configs.append((q0, b0))
            depth.append(0)

    kind: list[str] = []
    dead_end: list[bool] = []
    succ: list[list[tuple[tuple[str, str, bool | None, int], int]]] = []
    c = 0
    while c < len(configs):  # configs doubles as the BFS queue
        q, b = configs[c]
        branches: list[tuple[tuple[str, str, bool | None, int], int, frozenset[int]]] = []
        dead = False
        if owner[q] == 2:
            if doomed[q]:
                k = LOSS
            elif not moves[q]:
                k = WIN
            else:
                k = ADVERSARIAL
                post = {t for p in b for _, t in moves[p]}
                for name, t in moves[q]:
                    branches.append(
                        (("env", name, None, t), t, frozenset(x for x in post if obs[x] == obs[t]))
                    )
        else:
            what, arg = decide(b)
            if what == "sense":
                k = DETERMINISTIC
                v = q in truth[arg]
                b2 = b & truth[arg] if v else b - truth[arg]
                branches.append((("sense", arg, v, q), q, frozenset(b2)))
            else:
                dead = what == "dead"
                k = RANDOM if arg else LOSS
                for a in arg:
                    t = game.successor(q, a)
                    # allow(B) only holds actions enabled at every state of B.
                    assert t is not None, (q, sorted(b), a)
                    post = {game.successor(p, a) for p in b} - {None}
                    branches.append(
                        (("act", a, None, t), t, frozenset(x for x in post if obs[x] == obs[t]))
                    )
        kind.append(k)
        dead_end.append(dead)
        out = []
        for step, t, b2 in branches:
            assert t in b2, "the true state left the belief"
            if (t, b2) not in index:
                index[(t, b2)] = len(configs)
                configs.append((t, b2))
                depth.append(depth[c] + 1)
            out.append((step, index[(t, b2)]))
        succ.append(out)
        c += 1

    # Greatest fixed point S (see the docstring), by naive iteration.
    s = {
        i
        for i, (q, _) in enumerate(configs)
        if not accepting[q] and kind[i] in (RANDOM, DETERMINISTIC, ADVERSARIAL)
    }
    while True:
        keep = set()
        for i in s:
            targets = [t for _, t in succ[i]]
            if kind[i] == ADVERSARIAL:
                ok = any(t in s for t in targets)
            else:
                ok = bool(targets) and all(t in s for t in targets)
            if ok:
                keep.add(i)
        if keep == s:
            break
        s = keep
    return ClosedLoopRef(configs, kind, depth, dead_end, succ, losing_initial, s)
