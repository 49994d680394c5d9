"""An exact, brute-force oracle for the values of 2½-player Büchi games (issue #27).

Written to be obviously right, not fast; it shares no code with the core or with
python/sensynth (the converter :func:`from_game` only reads a game's public arrays).

The model. State q is owned by the system (1, the maximiser), the environment (2, the
minimiser) or nature (3: it moves to each successor with its probability, uniform unless
given). ``succ[q] = {action: dst}``. A doomed state is lost for the system whoever owns it,
its moves ignored. A state without moves is lost by the player who must move there: a system
dead end has value 0, an environment dead end value 1 (random states always move). The
objective is Büchi: F visited infinitely often, and

    value(q) = sup_σ inf_τ Pr_q^{σ,τ}[GF F].

Why enumeration is enough. Turn-based stochastic parity games, Büchi games among them, have
pure memoryless optimal strategies for both players, and they are optimal from every state at
once (Chatterjee, Jurdziński and Henzinger, SODA 2004; Zielonka, FoSSaCS 2004): there are σ*
and τ* with Pr_q^{σ*,τ}[GF F] ≥ value(q) ≥ Pr_q^{σ,τ*}[GF F] for all strategies σ, τ and all
states q. Fixing a pure memoryless σ and τ makes the game a finite Markov chain. Write
C(σ, τ)(q) for its value at q. Then, for every memoryless σ, min_τ C(σ, τ)(q) ≤ C(σ, τ*)(q) ≤
value(q), and min_τ C(σ*, τ)(q) ≥ value(q). So the pointwise maximum over memoryless σ of the
pointwise minimum over memoryless τ is the value at every state. The minimum over memoryless
τ alone is enough against a fixed σ, since an MDP (the game with σ fixed) has a pure
memoryless optimal strategy too. :func:`values` also checks at run time that one σ and one τ
attain the bounds at every state together (the uniform optimal strategies the theorem
promises), so a wrong chain evaluation is likely to trip an assertion.

The Markov chain value. In a finite chain, almost every run ends in a bottom strongly
connected component (BSCC) and visits all of its states infinitely often. So Pr_q[GF F] is the
probability of reaching a BSCC that holds an F state. It is 1 inside such a BSCC, 0 in the
others and wherever none of them is reachable, and elsewhere the unique solution of
x_q = Σ_r P(q, r) x_r. It is unique because those states are transient, so I − P restricted to
them is invertible. It is solved by Gaussian elimination over Fractions.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

SYSTEM, ENVIRONMENT, RANDOM = 1, 2, 3

#: The most pure memoryless strategy pairs (system × environment) the oracle will enumerate.
MAX_PAIRS = 4096

Strategy = dict[int, str]  # state -> action name, at the states of one player
Row = dict[int, Fraction]  # successor -> probability, one row of a Markov chain


@dataclass(frozen=True)
class QGame:
    """A 2½-player Büchi game in the reference description.

    ``prob[q]`` holds the exact, normalised probabilities of a random state's moves (uniform
    where none were given), and is empty at every other state.
    """

    owner: tuple[int, ...]
    succ: tuple[dict[str, int], ...]
    accepting: frozenset[int]
    doomed: frozenset[int]
    prob: tuple[dict[str, Fraction], ...]

    @property
    def n(self) -> int:
        return len(self.owner)


def qgame(
    owner: Sequence[int],
    succ: Sequence[dict[str, int]],
    accepting: Iterable[int],
    doomed: Iterable[int] = (),
    prob: Sequence[dict[str, Any] | None] | None = None,
) -> QGame:
    """The game of a description as tests/strategies.py's ``explicit_game`` takes it.

    A random state's given probabilities (floats or Fractions) are read exactly and divided
    by their exact sum, so float weights that sum to 1 only up to rounding still make a
    distribution. Where none are given the moves are uniform.
    """
    n = len(owner)
    assert len(succ) == n, "quant_reference: owner and succ differ in length"
    acc, dm = frozenset(accepting), frozenset(doomed)
    rows: list[dict[str, Fraction]] = []
    for q in range(n):
        assert owner[q] in (SYSTEM, ENVIRONMENT, RANDOM), f"state {q}: owner {owner[q]}"
        assert all(0 <= d < n for d in succ[q].values()), f"state {q}: successor out of range"
        given = None if prob is None else prob[q]
        if owner[q] != RANDOM:
            assert not given, f"state {q}: probabilities on a state that is not random"
            rows.append({})
            continue
        assert succ[q] or q in dm, f"random state {q} has no moves"
        if given is None:
            rows.append({a: Fraction(1, len(succ[q])) for a in succ[q]})
        else:
            assert set(given) == set(succ[q]), f"state {q}: probabilities for other moves"
            w = {a: Fraction(p) for a, p in given.items()}
            assert all(x > 0 for x in w.values()), f"state {q}: a probability is not positive"
            total = sum(w.values())
            rows.append({a: x / total for a, x in w.items()})
    return QGame(tuple(owner), tuple(dict(s) for s in succ), acc, dm, tuple(rows))


def from_game(game: Any) -> QGame:
    """The reference description of an ``ss.Game``, from its public arrays only.

    Action ids are turned back into names: a system state's ids index ``game.sys_actions``,
    an environment or random state's ``game.env_actions``.
    """
    owner = [int(o) for o in game.owner.tolist()]
    src, act, dst = game.edges()
    p = game.prob.tolist()
    succ: list[dict[str, int]] = [{} for _ in owner]
    prob: list[dict[str, float] | None] = [None] * len(owner)
    for e, (s, a, d) in enumerate(zip(src.tolist(), act.tolist(), dst.tolist())):
        names = game.sys_actions if owner[s] == SYSTEM else game.env_actions
        succ[s][names[a]] = int(d)
        if owner[s] == RANDOM:
            row = prob[s]
            if row is None:
                row = prob[s] = {}
            row[names[a]] = p[e]
    accepting = [int(q) for q in game.accepting.nonzero()[0]]
    doomed = [int(q) for q in game.doomed.nonzero()[0]]
    return qgame(owner, succ, accepting, doomed, prob)


# --- Markov chains -------------------------------------------------------------------------


def _reach(rows: Sequence[Row], q: int) -> set[int]:
    """The states reachable from q (q included) along positive-probability steps."""
    seen, stack = {q}, [q]
    while stack:
        p = stack.pop()
        for r, x in rows[p].items():
            if x > 0 and r not in seen:
                seen.add(r)
                stack.append(r)
    return seen


def bsccs(rows: Sequence[Row]) -> list[frozenset[int]]:
    """The bottom SCCs of a chain: q lies in one iff every state it reaches reaches q back,
    and then the BSCC is the set of states q reaches."""
    reach = [_reach(rows, q) for q in range(len(rows))]
    out: set[frozenset[int]] = set()
    for q in range(len(rows)):
        if all(q in reach[r] for r in reach[q]):
            out.add(frozenset(reach[q]))
    return sorted(out, key=min)


def solve_linear(a: list[list[Fraction]], b: list[Fraction]) -> list[Fraction]:
    """The solution of a x = b for a square, invertible a, by Gauss-Jordan elimination over
    Fractions (exact; any non-zero pivot will do)."""
    n = len(a)
    m = [list(a[i]) + [b[i]] for i in range(n)]
    for c in range(n):
        piv = next((r for r in range(c, n) if m[r][c] != 0), None)
        assert piv is not None, "solve_linear: singular system"
        m[c], m[piv] = m[piv], m[c]
        inv = 1 / m[c][c]
        m[c] = [x * inv for x in m[c]]
        for r in range(n):
            if r != c and m[r][c] != 0:
                f = m[r][c]
                m[r] = [x - f * y for x, y in zip(m[r], m[c])]
    return [m[i][n] for i in range(n)]


def markov_chain_buchi(rows: Sequence[Row], accepting: Iterable[int]) -> list[Fraction]:
    """Pr_q[GF F] in a finite Markov chain, for every state q.

    Args:
        rows: ``rows[q] = {r: P(q, r)}``, each row a distribution (sums to 1 exactly). An
            absorbing state is a row ``{q: 1}``: accepting if q is in F (a winning sink),
            rejecting otherwise (a losing sink).
        accepting: The set F.
    """
    n, acc = len(rows), set(accepting)
    for q, row in enumerate(rows):
        assert sum(row.values()) == 1 and all(x >= 0 for x in row.values()), f"row {q}"
    good: set[int] = set()  # states of accepting BSCCs
    in_bscc: set[int] = set()
    for b in bsccs(rows):
        in_bscc |= b
        if b & acc:
            good |= b
    value = [Fraction(0)] * n
    for q in good:
        value[q] = Fraction(1)
    # Transient states that reach an accepting BSCC; every other transient state is 0.
    maybe = [q for q in range(n) if q not in in_bscc and _reach(rows, q) & good]
    idx = {q: i for i, q in enumerate(maybe)}
    a = [[Fraction(int(i == j)) for j in range(len(maybe))] for i in range(len(maybe))]
    b = [Fraction(0)] * len(maybe)
    for q in maybe:
        for r, x in rows[q].items():
            if r in idx:
                a[idx[q]][idx[r]] -= x
            elif r in good:
                b[idx[q]] += x
    for q, x in zip(maybe, solve_linear(a, b)):
        value[q] = x
    return value


# --- Games under fixed strategies ----------------------------------------------------------


def choice_states(g: QGame, player: int) -> list[int]:
    """The states where ``player`` chooses: owned by it, not doomed, with a move."""
    return [q for q in range(g.n) if g.owner[q] == player and q not in g.doomed and g.succ[q]]


def strategies(g: QGame, player: int) -> list[Strategy]:
    """Every pure memoryless strategy of ``player`` (one action per choice state)."""
    qs = choice_states(g, player)
    return [dict(zip(qs, c)) for c in itertools.product(*(sorted(g.succ[q]) for q in qs))]


def num_strategies(g: QGame, player: int) -> int:
    return math.prod(len(g.succ[q]) for q in choice_states(g, player))


def _guard(g: QGame) -> None:
    pairs = num_strategies(g, SYSTEM) * num_strategies(g, ENVIRONMENT)
    assert pairs <= MAX_PAIRS, (
        f"quant_reference: {pairs} pure memoryless strategy pairs exceed {MAX_PAIRS}; "
        "draw a smaller game"
    )


def chain(g: QGame, choice: Strategy) -> tuple[list[Row], set[int]]:
    """The Markov chain of the game under a choice at every system and environment choice
    state, with two extra absorbing states: n wins (accepting), n + 1 loses. Returns its
    rows and its accepting set."""
    win, lose = g.n, g.n + 1
    rows: list[Row] = []
    for q in range(g.n):
        if q in g.doomed:
            rows.append({lose: Fraction(1)})
        elif not g.succ[q]:
            rows.append({win if g.owner[q] == ENVIRONMENT else lose: Fraction(1)})
        elif g.owner[q] == RANDOM:
            row: Row = {}
            for a, d in g.succ[q].items():
                row[d] = row.get(d, Fraction(0)) + g.prob[q][a]
            rows.append(row)
        else:
            rows.append({g.succ[q][choice[q]]: Fraction(1)})
    rows.append({win: Fraction(1)})
    rows.append({lose: Fraction(1)})
    return rows, set(g.accepting) | {win}


def chain_values(g: QGame, sigma: Strategy, tau: Strategy) -> list[Fraction]:
    """C(σ, τ): Pr_q[GF F] for every state q under the two pure memoryless strategies."""
    for player, s in ((SYSTEM, sigma), (ENVIRONMENT, tau)):
        for q in choice_states(g, player):
            assert s.get(q) in g.succ[q], f"state {q}: {s.get(q)!r} is not one of its moves"
    rows, acc = chain(g, {**sigma, **tau})
    return markov_chain_buchi(rows, acc)[: g.n]


def _pointwise(op: Any, vectors: Iterable[list[Fraction]]) -> list[Fraction]:
    return [op(col) for col in zip(*vectors)]


def mdp_buchi(g: QGame, fixed: Strategy, *, fixed_player: int) -> list[Fraction]:
    """The value of the MDP left when ``fixed_player`` plays the pure memoryless ``fixed``:
    the other player optimises (the environment minimises, the system maximises) over its
    pure memoryless strategies, enough in an MDP."""
    _guard(g)
    if fixed_player == SYSTEM:
        return _pointwise(min, (chain_values(g, fixed, t) for t in strategies(g, ENVIRONMENT)))
    assert fixed_player == ENVIRONMENT, f"fixed_player {fixed_player}"
    return _pointwise(max, (chain_values(g, s, fixed) for s in strategies(g, SYSTEM)))


def value_of_system_strategy(g: QGame, sigma: Strategy) -> list[Fraction]:
    """What σ guarantees from each state: min over adversary strategies of Pr[GF F]."""
    return mdp_buchi(g, sigma, fixed_player=SYSTEM)


def value_against_adversary(g: QGame, tau: Strategy) -> list[Fraction]:
    """The most any system strategy gets against τ from each state."""
    return mdp_buchi(g, tau, fixed_player=ENVIRONMENT)


def value_matrix(g: QGame) -> tuple[list[Strategy], list[Strategy], list[list[list[Fraction]]]]:
    """Every system strategy σ_i, every adversary strategy τ_j and C(σ_i, τ_j)."""
    _guard(g)
    sys_s, env_s = strategies(g, SYSTEM), strategies(g, ENVIRONMENT)
    return sys_s, env_s, [[chain_values(g, s, t) for t in env_s] for s in sys_s]


def values(g: QGame) -> list[Fraction]:
    """The value of every state: pointwise max over σ of pointwise min over τ (see the module
    docstring for why that is the value). Asserts that one σ and one τ are optimal from every
    state together, as the theorem promises, so that the max-min and the min-max agree."""
    _, _, m = value_matrix(g)
    guaranteed = [_pointwise(min, row) for row in m]  # min_τ C(σ, τ), per σ
    conceded = [_pointwise(max, col) for col in zip(*m)]  # max_σ C(σ, τ), per τ
    v = _pointwise(max, guaranteed)
    assert v in guaranteed, "quant_reference: no system strategy is optimal everywhere"
    assert v in conceded, "quant_reference: no adversary strategy is optimal everywhere"
    return v


def game_values(
    owner: Sequence[int],
    succ: Sequence[dict[str, int]],
    accepting: Iterable[int],
    doomed: Iterable[int] = (),
    prob: Sequence[dict[str, Any] | None] | None = None,
) -> list[Fraction]:
    """:func:`values` of the game of a description (as :func:`qgame` reads it)."""
    return values(qgame(owner, succ, accepting, doomed, prob))


def optimal_strategies(g: QGame) -> tuple[Strategy, Strategy]:
    """A system strategy and an adversary strategy that are optimal from every state."""
    sys_s, env_s, m = value_matrix(g)
    v = values(g)
    sigma = next(s for s, row in zip(sys_s, m) if _pointwise(min, row) == v)
    tau = next(t for t, col in zip(env_s, zip(*m)) if _pointwise(max, col) == v)
    return sigma, tau


def one_step(g: QGame, x: Sequence[Fraction]) -> list[Fraction]:
    """The one-step operator: max over moves at system states, min at environment states,
    the average at random states; 0 at doomed states and system dead ends, 1 at environment
    dead ends. The values are a fixed point of it (not its only one)."""
    out: list[Fraction] = []
    for q in range(g.n):
        if q in g.doomed:
            out.append(Fraction(0))
        elif not g.succ[q]:
            out.append(Fraction(int(g.owner[q] == ENVIRONMENT)))
        elif g.owner[q] == SYSTEM:
            out.append(max(x[d] for d in g.succ[q].values()))
        elif g.owner[q] == ENVIRONMENT:
            out.append(min(x[d] for d in g.succ[q].values()))
        else:
            out.append(sum((g.prob[q][a] * x[d] for a, d in g.succ[q].items()), Fraction(0)))
    return out


# --- Qualitative questions by graph reasoning only (no probabilities) ----------------------


def positive_win(g: QGame) -> set[int]:
    """The states from which some pure memoryless σ wins with positive probability against
    every pure memoryless τ: under (σ, τ), Pr_q[GF F] > 0 iff q reaches a BSCC holding an F
    state (or the winning sink). Only the support of the chain is looked at."""
    _guard(g)
    out: set[int] = set()
    for s in strategies(g, SYSTEM):
        good = set(range(g.n))
        for t in strategies(g, ENVIRONMENT):
            rows, acc = chain(g, {**s, **t})
            accepting_bottoms: set[int] = set()
            for b in bsccs(rows):
                if b & acc:
                    accepting_bottoms |= b
            good = {q for q in good if _reach(rows, q) & accepting_bottoms}
        out |= good
    return out


# --- Reachability on MDPs (one chooser and nature), as Storm's Pmax/Pmin -------------------


def reach_values(g: QGame, target: Iterable[int], *, maximize: bool) -> list[Fraction]:
    """Pmax or Pmin of eventually reaching ``target``, on an MDP: every state that is not
    random belongs to the one chooser (owner 1 or 2, both read as the same player). A state
    without moves stays put forever (Storm's deadlock self-loop); doomed marks are ignored.
    Pure memoryless strategies are optimal for both, so they are enumerated. Each chain is
    evaluated with the target states made accepting and absorbing, so GF target there is
    reaching the target."""
    tgt = set(target)
    chooser = [q for q in range(g.n) if g.owner[q] != RANDOM and g.succ[q]]
    count = math.prod(len(g.succ[q]) for q in chooser)
    assert count <= MAX_PAIRS, f"quant_reference: {count} strategies exceed {MAX_PAIRS}"
    vectors = []
    for c in itertools.product(*(sorted(g.succ[q]) for q in chooser)):
        choice = dict(zip(chooser, c))
        rows: list[Row] = []
        for q in range(g.n):
            if q in tgt or not g.succ[q]:
                rows.append({q: Fraction(1)})
            elif g.owner[q] == RANDOM:
                row: Row = {}
                for a, d in g.succ[q].items():
                    row[d] = row.get(d, Fraction(0)) + g.prob[q][a]
                rows.append(row)
            else:
                rows.append({g.succ[q][choice[q]]: Fraction(1)})
        vectors.append(markov_chain_buchi(rows, tgt))
    return _pointwise(max if maximize else min, vectors)
