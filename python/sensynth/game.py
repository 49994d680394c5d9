"""Arenas, games and the product G = M ⋉ A_φ.

An :class:`Arena` is the paper's M: states owned by the system (player 1), the environment
(player 2, an adversary) or nature (:attr:`Player.RANDOM`, code 3: it moves to each successor
with a positive probability, uniform unless ``prob`` gives them; a 2½-player game), two action
namespaces (the system's, and the one the environment and nature share), a deterministic
partial transition function, a *set* of initial states, atomic propositions, named predicates,
an observation per state and sensing actions. The core owns and validates the model (built
once through its model builder); the Python objects are views with numpy arrays and names.
A :class:`Game` is a Büchi game: either the product of an arena with a deterministic Büchi
automaton (built in Rust, reachable part only) or an explicit game read from a file.

The turn is observable: an observation class never mixes states of two owners.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from enum import IntEnum
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from . import _core
from .arguments import expect, natural, optional_natural
from .errors import InvalidArgumentError, ModelError
from .ltl import Automaton, translate


class Player(IntEnum):
    """Who moves at a state (the numbers are the paper's players)."""

    SYSTEM = _core.SYSTEM
    ENVIRONMENT = _core.ENVIRONMENT
    #: Nature: moves to each successor with its probability (uniform unless given).
    RANDOM = _core.RANDOM


@dataclass(frozen=True)
class Sensor:
    """A sensing action: it reveals whether a formula ⟦φ⟧ holds and is enabled on Γ.

    Attributes:
        name: Sensor name, e.g. ``"smell_2_2"``.
        truth: Bool mask over arena states where the formula holds, or a predicate name.
        enabled: Bool mask of the states where it may be used, a predicate name, or ``None``
            for everywhere.
    """

    name: str
    truth: Any
    enabled: Any = None


@dataclass(frozen=True)
class SensorBank:
    """Sensors in factored form, compact for thousands of sensors.

    Sensor ``i`` holds at state ``s`` iff ``truth[i, truth_key[s]]`` and is enabled at ``s``
    iff ``enabled[i, enable_key[s]]`` (``enabled is None``: everywhere). In the gridworld
    the truth key is the Wumpus cell and the enable key the robot cell.
    """

    names: tuple[str, ...]
    truth: np.ndarray
    truth_key: np.ndarray
    enabled: np.ndarray | None = None
    enable_key: np.ndarray | None = None

    @property
    def num_sensors(self) -> int:
        """Number of sensors."""
        return len(self.names)

    def truth_at(self, i: int) -> np.ndarray:
        """Truth mask of sensor ``i`` over the states."""
        return self.truth[i][self.truth_key]

    def enabled_at(self, i: int) -> np.ndarray:
        """Enabled mask of sensor ``i`` over the states."""
        if self.enabled is None or self.enable_key is None:
            return np.ones(len(self.truth_key), dtype=bool)
        return self.enabled[i][self.enable_key]


def _prob_arg(prob: Any) -> Any:
    """``prob`` for the core: None, or a float array (NaN where none is given)."""
    if prob is None:
        return None
    try:
        p = np.asarray(prob)
        return p if p.dtype.kind in "fiu" else np.asarray(prob, dtype=np.float64)
    except (TypeError, ValueError):
        # One line naming the parameter and the first value that is no number (not numpy's
        # "could not convert string to float").
        bad = next((v for v in _flat(prob) if not _is_number(v)), prob)
        raise InvalidArgumentError(
            f"prob: expected a number (or NaN) per transition, got {bad!r}"
        ) from None


def _flat(values: Any) -> list[Any]:
    try:
        return list(values)
    except TypeError:
        return [values]


def _is_number(v: Any) -> bool:
    if v is None or isinstance(v, (bool, np.bool_)):
        return v is None
    try:
        float(v)
    except (TypeError, ValueError):
        return False
    return True


def _length(values: Any) -> int | None:
    """The length of a 1-d array-like (None for anything else: the core reports it)."""
    try:
        a = np.asarray(values)
    except (TypeError, ValueError):
        return None
    return len(a) if a.ndim == 1 else None


def _spec(
    *,
    sys_actions: Sequence[str],
    env_actions: Sequence[str],
    initial: Any,
    props: Sequence[str] = (),
    labels: Any = None,
    obs: Any = None,
    observable: Sequence[str] | None = None,
    predicates: Mapping[str, Any] | None = None,
    sensors: Sequence[Sensor] | SensorBank | None = None,
    state_names: Sequence[str] | None = None,
    num_states: int | None = None,
) -> _core.ModelBuilder:
    """The core's model builder with every part but the transitions (which the caller sets).

    The core validates the whole model once, when it is built; only the shape of ``labels``
    is checked here (against ``num_states`` when the caller knows it), since the core sees
    its columns one proposition at a time.
    """
    b = _core.ModelBuilder(list(sys_actions), list(env_actions))
    b.initial(np.atleast_1d(np.asarray(initial)))
    props_l = list(props)
    if isinstance(labels, Mapping):
        undeclared = [p for p in labels if p not in props_l]
        if undeclared:
            raise ModelError(f"labels: {undeclared[0]!r} is not a declared proposition")
        for p in props_l:
            mask = labels.get(p, np.zeros(0, dtype=np.int64))
            m = mask if isinstance(mask, str) else np.asarray(mask)
            if (
                num_states is not None
                and isinstance(m, np.ndarray)
                and m.dtype == bool
                and m.ndim == 1
                and len(m) != num_states
            ):
                raise ModelError(
                    f"labels[{p!r}]: expected a bool mask of length {num_states} (one per "
                    f"state), got length {len(m)}"
                )
            b.prop(p, mask)
    else:
        table = None if labels is None else np.asarray(labels)
        rows = "states" if num_states is None else str(num_states)
        if table is not None and (
            table.ndim != 2
            or table.shape[1] != len(props_l)
            or (num_states is not None and table.shape[0] != num_states)
        ):
            raise ModelError(
                f"labels: expected a ({rows}, {len(props_l)}) bool table (a row per state, a "
                f"column per proposition), got shape {table.shape}"
            )
        for j, p in enumerate(props_l):
            b.prop(p, np.zeros(0, dtype=np.int64) if table is None else table[:, j])
    for name, mask in (predicates or {}).items():
        b.predicate(name, mask)
    if obs is not None:
        b.observations(obs)
    elif observable is not None:
        b.observable(list(observable))
    if isinstance(sensors, SensorBank):
        if sensors.names:
            b.sensor_table(
                list(sensors.names),
                np.asarray(sensors.truth),
                sensors.truth_key,
                None if sensors.enabled is None else np.asarray(sensors.enabled),
                sensors.enable_key,
            )
    else:
        for sen in sensors or []:
            b.sensor(sen.name, sen.truth, sen.enabled)
    if state_names is not None:
        b.state_names([str(n) for n in state_names])
    return b


class _TurnModel:
    """The views an arena and a game share, all read from the core object ``core``.

    Owners, observations, initial states, edges, action and sensor names.
    """

    core: Any

    @property
    def num_states(self) -> int:
        """Number of states."""
        return int(self.core.num_states)

    @property
    def num_edges(self) -> int:
        """Number of transitions."""
        return int(self.core.num_edges)

    @cached_property
    def owner(self) -> np.ndarray:
        """Owner per state (1 system, 2 environment, 3 random)."""
        return _frozen(self.core.owner)

    @cached_property
    def prob(self) -> np.ndarray:
        """Probability of every transition (CSR order).

        A random state's moves carry theirs (uniform unless given; they sum to 1 per state),
        every other transition 0.
        """
        return _frozen(self.core.prob)

    @property
    def has_random(self) -> bool:
        """Does some state move at random (a 2½-player model)?"""
        return bool(np.any(self.owner == Player.RANDOM))

    @cached_property
    def obs(self) -> np.ndarray:
        """Observation id per state."""
        return _frozen(self.core.obs)

    @cached_property
    def initial(self) -> np.ndarray:
        """Initial state ids."""
        return _frozen(self.core.initial)

    @cached_property
    def _edges(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s, a, d = self.core.edges()
        return _frozen(s), _frozen(a), _frozen(d)

    @property
    def sys_actions(self) -> list[str]:
        """System action names."""
        return list(self.core.sys_actions)

    @property
    def env_actions(self) -> list[str]:
        """Environment action names."""
        return list(self.core.env_actions)

    @property
    def sensor_names(self) -> list[str]:
        """Sensing action names."""
        return list(self.core.sensor_names)


def _frozen(a: Any) -> np.ndarray:
    """A read-only numpy view (the core owns the model; views must not pretend otherwise)."""
    arr = np.asarray(a)
    arr.setflags(write=False)
    return arr


class Arena(_TurnModel):
    """A labelled turn-based arena M, owned by the core; this object is a view of it.

    Build one with :meth:`from_arrays` (numpy, any size), :meth:`from_components` (a robot
    against its environment, generated in Rust) or :meth:`from_successors` (a Python
    successor function over hashable states, for small models).
    """

    def __init__(self, core: _core.Arena, *, states: list[Hashable] | None = None) -> None:
        self.core = core
        #: The Python state values of an arena enumerated by :meth:`from_successors`.
        self.states = states
        self._index = {s: i for i, s in enumerate(states)} if states is not None else None

    @property
    def props(self) -> list[str]:
        """Proposition names."""
        return list(self.core.props)

    @cached_property
    def labels(self) -> np.ndarray:
        """``(num_states, len(props))`` bool table of the propositions."""
        return np.asarray(self.core.labels)

    @property
    def predicates(self) -> dict[str, np.ndarray]:
        """Named predicates (state masks)."""
        return {n: np.asarray(self.core.mask(n)) for n in self.core.predicate_names}

    def mask(self, name: str) -> np.ndarray:
        """The state mask of a proposition or predicate."""
        return np.asarray(self.core.mask(name))

    @property
    def src(self) -> np.ndarray:
        """Transition sources (CSR order)."""
        return self._edges[0]

    @property
    def action(self) -> np.ndarray:
        """Transition action ids, in the namespace of the source's owner."""
        return self._edges[1]

    @property
    def dst(self) -> np.ndarray:
        """Transition targets."""
        return self._edges[2]

    @classmethod
    def from_arrays(
        cls,
        *,
        owner: Any,
        src: Any,
        action: Any,
        dst: Any,
        sys_actions: Sequence[str],
        env_actions: Sequence[str],
        initial: Any,
        props: Sequence[str] = (),
        labels: Any = None,
        obs: Any = None,
        observable: Sequence[str] | None = None,
        predicates: Mapping[str, Any] | None = None,
        sensors: Sequence[Sensor] | SensorBank | None = None,
        state_names: Sequence[str] | None = None,
        prob: Any = None,
    ) -> Arena:
        """Build an arena from numpy arrays.

        Args:
            owner: Per state, 1 (system), 2 (environment) or 3 (random).
            src: Edge sources.
            action: Edge actions: ids in the namespace of the source's owner (random states
                use the environment's), or names.
            dst: Edge targets.
            sys_actions: System action names.
            env_actions: Environment action names.
            initial: Initial state ids.
            props: Proposition names.
            labels: ``(num_states, len(props))`` bool table, or a dict prop -> mask.
            obs: Observation id per state. Default: derived from ``observable``, else every
                state is its own observation (complete information).
            observable: Names of props or predicates whose values (with the turn) make the
                observation.
            predicates: Named state masks (also usable as sensor formulas).
            sensors: Sensing actions, as :class:`Sensor` objects or a :class:`SensorBank`.
            state_names: Optional names for display.
            prob: Probability of each transition of a random state (NaN elsewhere, or where
                a random state is uniform); a random state's probabilities are all given or
                none, positive, and sum to 1 within 1e-6 (then normalised).

        Raises:
            ModelError: Inconsistent arrays, a transition to a missing state, two transitions
                for one (state, action), an undeclared action, an observation mixing turns,
                an empty initial set, a name declared twice, a probability that is not
                positive, on a state that is not random, or that does not sum to 1, a random
                state without moves.
        """
        b = _spec(
            sys_actions=sys_actions,
            env_actions=env_actions,
            initial=initial,
            props=props,
            labels=labels,
            obs=obs,
            observable=observable,
            predicates=predicates,
            sensors=sensors,
            state_names=state_names,
            num_states=_length(owner),
        )
        b.edges(owner, src, action, dst, _prob_arg(prob))
        return cls(b.build_arena())

    @classmethod
    def from_components(
        cls,
        *,
        sys_next: Any,
        env_next: Any,
        sys_actions: Sequence[str],
        env_actions: Sequence[str],
        initial: Any,
        props: Sequence[str] = (),
        labels: Any = None,
        obs: Any = None,
        observable: Sequence[str] | None = None,
        predicates: Mapping[str, Any] | None = None,
        sensors: Sequence[Sensor] | SensorBank | None = None,
        state_names: Sequence[str] | None = None,
        env_random: bool = False,
    ) -> Arena:
        """An arena of a system component and an environment component that move in turn.

        The system component has R states and moves by ``sys_next[r, a]``, the environment
        component has K states and moves by ``env_next[w, b]`` (-1: not enabled). State
        ``turn * R * K + r * K + w`` is the system's turn (turn 0) or the environment's
        (turn 1): a system move changes ``r`` and hands the turn over, an environment move
        changes ``w``. The transitions are generated in Rust, so arenas of hundreds of millions
        of transitions cost no Python arrays; the other arguments are as in
        :meth:`from_arrays`. With ``env_random`` the environment's turn states are random
        (:attr:`Player.RANDOM`): its component moves uniformly over its enabled moves.
        """
        sn, en = np.asarray(sys_next), np.asarray(env_next)
        if sn.ndim != 2 or en.ndim != 2:
            raise ModelError("from_components(): sys_next and env_next must be 2-d tables")
        if sn.shape[1] != len(sys_actions) or en.shape[1] != len(env_actions):
            raise ModelError(
                f"from_components(): tables of shape {sn.shape} and {en.shape} do not match "
                f"{len(sys_actions)} system and {len(env_actions)} environment actions"
            )
        b = _spec(
            sys_actions=sys_actions,
            env_actions=env_actions,
            initial=initial,
            props=props,
            labels=labels,
            obs=obs,
            observable=observable,
            predicates=predicates,
            sensors=sensors,
            state_names=state_names,
            num_states=2 * sn.shape[0] * en.shape[0],
        )
        b.components(sn.shape[0], en.shape[0], sn.ravel(), en.ravel(), bool(env_random))
        return cls(b.build_arena())

    @classmethod
    def from_successors(
        cls,
        initial: Iterable[Hashable],
        successors: Callable[[Any], Iterable[tuple[str, Any]]],
        *,
        owner: Callable[[Any], int],
        labels: Callable[[Any], Iterable[str]] | None = None,
        props: Sequence[str] | None = None,
        observe: Callable[[Any], Hashable] | None = None,
        predicates: Mapping[str, Callable[[Any], bool]] | None = None,
        sensors: Mapping[str, Callable[[Any], bool]] | None = None,
        sensor_enabled: Mapping[str, Callable[[Any], bool]] | None = None,
        sys_actions: Sequence[str] | None = None,
        env_actions: Sequence[str] | None = None,
        max_states: int = 1_000_000,
    ) -> Arena:
        """Enumerate the reachable part of a model given by Python functions (small models).

        Args:
            initial: Initial states (hashable).
            successors: ``state -> [(action_name, next_state), ...]``.
            owner: ``state -> 1 | 2 | 3`` (or :class:`Player`); a random state (3) moves
                uniformly.
            labels: ``state -> propositions true there``.
            props: All proposition names (default: those seen in ``labels``).
            observe: ``state -> observation`` (hashable); default: complete information.
            predicates: Named predicates ``state -> bool``.
            sensors: Sensing actions ``name -> (state -> bool)`` (the sensed formula).
            sensor_enabled: Optional ``name -> (state -> bool)`` enabling sets.
            sys_actions: System action names (default: those used at system states).
            env_actions: Environment action names (default: those used at env states).
            max_states: Enumeration budget.
        """
        from .errors import BudgetError

        budget = natural(max_states, "from_successors()", "max_states")
        states: list[Hashable] = []
        index: dict[Hashable, int] = {}

        def intern(s: Hashable) -> int:
            try:
                i = index.get(s)
            except TypeError:
                raise ModelError(
                    f"from_successors(): state {s!r} is not hashable (states must be hashable)"
                ) from None
            if i is None:
                if len(states) >= budget:
                    raise BudgetError(f"from_successors(): more than {budget} states (max_states)")
                i = len(states)
                index[s] = i
                states.append(s)
            return i

        def moves(s: Hashable) -> list[tuple[str, Hashable]]:
            out = successors(s)  # an exception raised here is the caller's, unchanged
            if out is None or isinstance(out, (str, bytes)):
                raise ModelError(
                    f"from_successors(): successors({s!r}) returned {out!r}, "
                    "not a list of (action, state) pairs"
                )
            pairs = list(out)
            for m in pairs:
                if not (isinstance(m, tuple) and len(m) == 2):
                    raise ModelError(
                        f"from_successors(): successors({s!r}) gave {m!r}, "
                        "not an (action, state) pair"
                    )
            return pairs

        def owner_of(s: Hashable) -> int:
            o = owner(s)
            if o not in (Player.SYSTEM, Player.ENVIRONMENT, Player.RANDOM) or isinstance(o, bool):
                raise ModelError(
                    f"from_successors(): owner({s!r}) returned {o!r}; "
                    "owner must be 1 (system), 2 (environment) or 3 (random)"
                )
            return int(o)

        init = [intern(s) for s in initial]
        edges: list[tuple[int, str, int]] = []
        k = 0
        while k < len(states):
            s = states[k]
            for a, t in moves(s):
                edges.append((k, str(a), intern(t)))
            k += 1
        own = np.array([owner_of(s) for s in states], dtype=np.int64)
        used_sys = sorted({a for (q, a, _) in edges if own[q] == Player.SYSTEM})
        used_env = sorted({a for (q, a, _) in edges if own[q] != Player.SYSTEM})
        lab_sets = [set(labels(s)) if labels else set() for s in states]
        props_l = list(props) if props is not None else sorted(set().union(*lab_sets))
        for st, ls in zip(states, lab_sets):
            extra = sorted(str(x) for x in ls if x not in props_l)
            if extra:
                raise ModelError(
                    f"from_successors(): labels({st!r}) names {extra[0]!r}, "
                    "which is not a declared proposition"
                )
        lab = np.array([[p in ls for p in props_l] for ls in lab_sets], dtype=bool).reshape(
            len(states), len(props_l)
        )
        obs = None
        if observe is not None:
            keys: dict[Hashable, int] = {}
            obs = np.array(
                [keys.setdefault(observe(s), len(keys)) for s in states], dtype=np.uint32
            )
        preds = {n: np.array([bool(f(s)) for s in states]) for n, f in (predicates or {}).items()}
        sens = [
            Sensor(
                name,
                np.array([bool(f(s)) for s in states]),
                None
                if not sensor_enabled or name not in sensor_enabled
                else np.array([bool(sensor_enabled[name](s)) for s in states]),
            )
            for name, f in (sensors or {}).items()
        ]
        arena = cls.from_arrays(
            owner=own,
            src=np.array([e[0] for e in edges], dtype=np.int64),
            action=np.array([e[1] for e in edges], dtype=object),
            dst=np.array([e[2] for e in edges], dtype=np.int64),
            sys_actions=list(sys_actions) if sys_actions is not None else used_sys,
            env_actions=list(env_actions) if env_actions is not None else used_env,
            initial=np.array(init, dtype=np.int64),
            props=props_l,
            labels=lab,
            obs=obs,
            predicates=preds,
            sensors=sens,
            state_names=[repr(s) for s in states],
        )
        return cls(arena.core, states=states)

    def index_of(self, state: Hashable) -> int:
        """Id of a state given by its id or (for :meth:`from_successors`) by its value."""
        if self._index is not None and state in self._index:
            return self._index[state]
        if isinstance(state, (int, np.integer)) and 0 <= int(state) < self.num_states:
            return int(state)
        raise InvalidArgumentError(f"index_of(): {state!r} is not a state of this arena")

    def state_name(self, s: int) -> str:
        """Display name of state ``s``."""
        return str(self.core.state_name(s))

    def __repr__(self) -> str:
        return (
            f"Arena({self.num_states} states, {self.num_edges} transitions, "
            f"props={self.props}, {len(self.sensor_names)} sensors)"
        )


class Game(_TurnModel):
    """A turn-based Büchi game, owned by the core: a product M ⋉ A_φ or an explicit game.

    Arrays (owner, observation, accepting, edges, arena and automaton state of each state)
    are read-only numpy views computed once from the core.
    """

    def __init__(
        self,
        core: _core.Game,
        *,
        arena: Arena | None = None,
        automaton: Automaton | None = None,
    ) -> None:
        self.core = core
        self.arena = arena
        self.automaton = automaton

    @classmethod
    def explicit(
        cls,
        *,
        owner: Any,
        accepting: Any,
        src: Any,
        action: Any,
        dst: Any,
        sys_actions: Sequence[str],
        env_actions: Sequence[str],
        initial: Any,
        obs: Any = None,
        sensors: Sequence[Sensor] | SensorBank | None = None,
        state_names: Sequence[str] | None = None,
        doomed: Any = None,
        predicates: Mapping[str, Any] | None = None,
        prob: Any = None,
    ) -> Game:
        """An explicit Büchi game (no arena, no automaton): states carry ``accepting``.

        ``doomed`` marks states lost for the system whoever owns them (as a product marks the
        states whose automaton is in a rejecting sink); ``predicates`` are named state masks
        (usable as sensor formulas, kept by :func:`sensynth.save`); ``owner`` and ``prob``
        are as in :meth:`Arena.from_arrays` (3: a random state, moving by ``prob``).
        """
        b = _spec(
            sys_actions=sys_actions,
            env_actions=env_actions,
            initial=initial,
            obs=obs,
            predicates=predicates,
            sensors=sensors,
            state_names=state_names,
        )
        b.edges(owner, src, action, dst, _prob_arg(prob))
        return cls(b.build_game(accepting, doomed))

    def adversarial(self) -> Game:
        """The same game with every random state read as the environment's.

        Its solution answers the question of sure winning (what :func:`sensynth.solve`
        answers on a game without random states).
        """
        core = self.core.adversarial()
        arena = None if core.arena is None else Arena(core.arena)
        return Game(core, arena=arena, automaton=self.automaton)

    @cached_property
    def accepting(self) -> np.ndarray:
        """Accepting (F) mask."""
        return _frozen(self.core.accepting)

    @cached_property
    def doomed(self) -> np.ndarray:
        """States lost for the system whoever owns them.

        A product marks those whose automaton state is a rejecting sink, and does not expand
        them.
        """
        return _frozen(self.core.doomed)

    @cached_property
    def offsets(self) -> np.ndarray:
        """CSR offsets: the edges of ``q`` are ``offsets[q]:offsets[q+1]``."""
        return _frozen(self.core.offsets)

    def edges(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(src, action, dst)`` of every edge in CSR order (actions are namespace ids)."""
        return self._edges

    @cached_property
    def arena_state(self) -> np.ndarray:
        """Arena state of each state (identity for an explicit game)."""
        a = self.core.arena_state
        return np.arange(self.num_states, dtype=np.uint32) if a is None else _frozen(a)

    @cached_property
    def dba_state(self) -> np.ndarray:
        """Automaton state of each state (zeros for an explicit game)."""
        d = self.core.dba_state
        return np.zeros(self.num_states, dtype=np.uint32) if d is None else _frozen(d)

    def action_names(self, q: int) -> list[str]:
        """Names of the actions enabled at ``q``."""
        self.core.state_name(q)  # the core checks the state id
        names = self.sys_actions if self.owner[q] == Player.SYSTEM else self.env_actions
        _, a, _ = self._edges
        return [names[i] for i in a[self.offsets[q] : self.offsets[q + 1]]]

    def action_id(self, player: Player | int, name: str) -> int:
        """Id of action ``name`` in ``player``'s namespace."""
        if player not in (Player.SYSTEM, Player.ENVIRONMENT, Player.RANDOM) or isinstance(
            player, bool
        ):
            raise InvalidArgumentError(
                "action_id(): player must be 1 (system), 2 (environment) or 3 (random), "
                f"got {player!r}"
            )
        names = self.sys_actions if int(player) == Player.SYSTEM else self.env_actions
        try:
            return names.index(name)
        except ValueError:
            who = "system" if int(player) == Player.SYSTEM else "environment"
            raise InvalidArgumentError(
                f"unknown {who} action {name!r} (known: {', '.join(names)})"
            ) from None

    def successor(self, q: int, action: str) -> int | None:
        """``T(q, action)`` or ``None`` where the action is not enabled."""
        self.core.state_name(q)  # the core checks the state id
        r = self.core.successor(q, self.action_id(int(self.owner[q]), action))
        return None if r is None else int(r)

    def states_of(self, arena_state: Hashable) -> np.ndarray:
        """All game states whose arena state is ``arena_state`` (an id or a state value)."""
        if self.arena is not None:
            s = self.arena.index_of(arena_state)
        elif isinstance(arena_state, (int, np.integer)):
            s = int(arena_state)
        else:
            raise InvalidArgumentError(f"states_of(): {arena_state!r} is not a state id")
        return np.flatnonzero(self.arena_state == s)

    def state_of(self, arena_state: Hashable, dba_state: int | None = None) -> int:
        """The game state for an arena state (and automaton state, if several exist)."""
        cands = self.states_of(arena_state)
        if dba_state is not None:
            cands = cands[self.dba_state[cands] == dba_state]
        if len(cands) == 0:
            raise InvalidArgumentError(
                f"state_of(): no reachable game state for {arena_state!r}"
                + ("" if dba_state is None else f" with automaton state {dba_state}")
            )
        if len(cands) > 1:
            raise InvalidArgumentError(
                f"state_of(): {arena_state!r} occurs with automaton states "
                f"{sorted(int(h) for h in self.dba_state[cands])}; pass dba_state"
            )
        return int(cands[0])

    def state_name(self, q: int) -> str:
        """Display name: its given name, or ``(arena state name, automaton state)``."""
        return str(self.core.state_name(q))

    def predicate(self, name: str) -> np.ndarray:
        """A proposition or named predicate over the game states (lifted from the arena)."""
        return np.asarray(self.core.predicate(name))

    @property
    def predicate_names(self) -> list[str]:
        """Names usable with :meth:`predicate`."""
        return list(self.core.predicate_names)

    def sensor_truth(self, name: str) -> np.ndarray:
        """Truth mask of a sensor over the game states."""
        return np.asarray(self.core.sensor_truth(self._sensor_index(name)))

    def sensor_enabled(self, name: str) -> np.ndarray:
        """Enabled mask of a sensor over the game states."""
        return np.asarray(self.core.sensor_enabled(self._sensor_index(name)))

    def _sensor_index(self, name: str) -> int:
        names = self.sensor_names
        if name not in names:
            raise InvalidArgumentError(f"unknown sensor {name!r} (known: {', '.join(names[:20])})")
        return names.index(name)

    def with_sensors(self, names: Sequence[str]) -> Game:
        """The same game with only the named sensing actions (in the given order).

        The result shares this game's play: a solution of one serves the other.
        """
        keep = [self._sensor_index(n) for n in names]
        return Game(self.core.with_sensors(keep), arena=self.arena, automaton=self.automaton)

    def with_sensor_errors(
        self,
        *,
        false_positive: float = 0.0,
        false_negative: float = 0.0,
        delay: int = 0,
        overrides: Mapping[str, Any] | None = None,
    ) -> Game:
        """The same game with noisy or delayed sensors (see :mod:`sensynth.noisy`).

        Every sensor gets the given rates and delay; ``overrides`` maps sensor names to an
        :class:`~sensynth.noisy.ErrorModel` or a mapping of its fields (``false_positive``,
        ``false_negative``, ``delay``, ``likelihood``: a states × answers table). The result
        shares this game's play: a solution of one serves the other.

        Raises:
            InvalidArgumentError: An unknown sensor name (did-you-mean), a rate outside
                [0, 1), rates summing to 1 or more, a likelihood row not summing to 1.
        """
        from .noisy import error_models

        models = error_models(
            self.sensor_names,
            false_positive=false_positive,
            false_negative=false_negative,
            delay=delay,
            overrides=overrides,
        )
        core = _core.with_sensor_errors(self.core, [m.as_core() for m in models])
        return Game(core, arena=self.arena, automaton=self.automaton)

    @property
    def sensor_errors(self) -> list[dict[str, Any]]:
        """The error model of every sensor (empty when none was declared)."""
        return list(_core.sensor_errors(self.core))

    @property
    def is_noisy(self) -> bool:
        """Has a sensor a non-zero error rate, a likelihood table or a delay?"""
        return any(
            e["table"] is not None
            or e["delay"] > 0
            or e["false_positive"] > 0
            or e["false_negative"] > 0
            for e in self.sensor_errors
        )

    def to_pgsolver(self, path: str | Path | None = None) -> str | None:
        """The game as a PGSolver max-parity game (see docs/formats.md); to ``path`` if given."""
        text = str(self.core.to_pgsolver())
        if path is None:
            return text
        from .output import write_text

        write_text(path, text)
        return None

    def to_hoa(self, path: str | Path | None = None) -> str | None:
        """The game in HOA with Spot's game extension (docs/formats.md); to ``path`` if given."""
        text = str(self.core.to_hoa())
        if path is None:
            return text
        from .output import write_text

        write_text(path, text)
        return None

    def __repr__(self) -> str:
        kind = "product" if self.core.is_product else "explicit"
        return f"Game({kind}, {self.num_states} states, {self.num_edges} edges)"


def default_memory_budget() -> int | None:
    """Bytes a game may take by default: 80% of the machine's physical memory."""
    try:
        import os

        return int(0.8 * os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover - non-POSIX
        return None


def product(
    arena: Arena,
    spec: str | Automaton,
    *,
    max_states: int | None = None,
    max_memory: int | None = None,
) -> Game:
    """The reachable product game G = M ⋉ A_φ.

    Args:
        arena: The arena M.
        spec: An LTL formula over the arena's propositions, or an :class:`Automaton`.
        max_states: Budget on product states (:class:`BudgetError` past it).
        max_memory: Budget in bytes on the game's memory (default: 80% of physical
            memory); checked after the reachability pass, before the game is allocated.

    Raises:
        SpecError: Unknown proposition, or no deterministic Büchi automaton.
        BudgetError: More than ``max_states`` product states, or over the memory budget.
    """
    expect(arena, Arena, "product()", "arena")
    if not isinstance(spec, (str, Automaton)):
        raise InvalidArgumentError(
            f"product(): spec: expected an LTL formula (str) or an Automaton, got {spec!r}"
        )
    states = optional_natural(max_states, "product()", "max_states")
    memory = optional_natural(max_memory, "product()", "max_memory")
    aut = translate(spec, props=arena.props) if isinstance(spec, str) else spec
    budget = memory if memory is not None else default_memory_budget()
    core = _core.Game.product(arena.core, aut.core, states, budget)
    return Game(core, arena=arena, automaton=aut)


__all__ = ["Arena", "Game", "Player", "Sensor", "SensorBank", "product"]
