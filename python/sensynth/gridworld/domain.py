"""The Wumpus gridworld (the paper's Section IV), built vectorised with numpy.

Model:

- **Grid**: W×H cells ``(x, y)``, ``x`` to the east and ``y`` to the north, with obstacles and
  named regions.
- **States**: ``(turn, robot cell, Wumpus cells)``; the robot (system) and the Wumpuses
  (environment) move in turn, never concurrently. With several Wumpuses they move together in
  the environment's turn.
- **Wumpus moves**: each Wumpus is ``"adversarial"`` (the default: the environment chooses
  its move, and Win₁ is the sure-winning region) or ``"random"`` (it moves uniformly over its
  enabled moves: a 2½-player game, and Win₁ is the almost-sure region). With every Wumpus
  random the environment's turn is random (``Arena.from_components(..., env_random=True)``).
  A mix takes a third turn: the environment moves the adversarial Wumpuses (turn 1), then
  nature moves the random ones (turn 2), then the robot (turn 0); the joint moves are then
  named with ``-`` for the Wumpuses that do not move in that turn (``N|-``, ``-|E``).
- **Actions**: the robot moves to one of the 8 neighbouring cells (``N, NE, E, SE, S, SW, W,
  NW``) if it stays on the grid and off obstacles; each Wumpus moves ``N/S/E/W`` (optionally
  ``stay``) inside its own region. A joint Wumpus move is named ``N|E`` (one part a Wumpus).
- **Slippery moves** (``slip`` p > 0): the robot's move leads to a *slip* state of nature
  (:attr:`Player.RANDOM`, the robot and the Wumpuses still where they were) that puts the
  robot in the aimed cell with probability 1 − p and, with probability p, uniformly in one
  of the *slip cells*: the cells of the robot's other enabled moves that are next to the
  aimed cell (for ``N``: ``NW, NE, W, E``; for ``NE``: ``N, E``; never backwards), all the
  mass on the aimed cell when there is none (:meth:`Gridworld.slip_distribution`).
  Nature's moves there are named ``robot:D``, D the direction from the robot's cell to
  where it ends; then the Wumpuses' turn follows as without slip. With ``slip = 0`` (the
  default) there are no slip states and the arena is the one of before, array for array.
- **Propositions**: one per named region (the robot is in it) and ``crash`` (the robot shares
  a cell with a Wumpus).
- **Observation**: the robot's own cell and the turn, never a Wumpus. A slip state is
  observed as (slip turn, the cell the robot moved from): its own classes, one owner.
- **Sensors**: ``smell_x_y`` holds iff some Wumpus is within Chebyshev distance 1 of
  ``(x, y)``; enabled everywhere, or only where ``(x, y)`` is within ``radius`` of the robot
  (local sensing).
- **Task** (default): ``GF(r1 & F(r2 & F r3)) & G !crash``.

The arena's state id is ``turn * R * K + r * K + w`` where ``r`` indexes the R free cells and
``w`` the K joint Wumpus configurations (mixed radix over each Wumpus's region cells); there
are T = 2 turns, 3 with adversarial and random Wumpuses mixed. With slip, the slip states
follow: ``T * R * K + e * K + w``, ``e`` indexing the E enabled robot moves (free cell,
move) in that order (:attr:`Gridworld.robot_moves`).

Validation has one owner, :func:`find_problem`: the constructor raises what it finds, and the
scenario loader calls it first to name the file's key. Sizes are checked from the declared
numbers (:func:`size_problem`: grid cells, Wumpus count, the 2·R·K arena states) before any
cell list or array is built, so a huge world fails in microseconds, not after gigabytes.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from functools import cached_property
from typing import Any

import numpy as np

from ..errors import BudgetError, ModelError, SensynthError
from ..game import Arena, SensorBank
from ..schema import suggest

Cell = tuple[int, int]

#: Most grid cells a world may have (1024 × 1024). The smallest arena on such a grid already
#: has two million states; the 64×64 case (25M product states) is the largest benchmarked.
MAX_GRID_CELLS = 2**20
#: Most Wumpuses: a joint move is one of 4^k (5^k with ``stay``) per environment state.
MAX_WUMPUSES = 6
#: Most arena states: ids are ``u32`` and ``u32::MAX`` is reserved.
MAX_STATES = 2**32 - 2

ROBOT_MOVES: dict[str, Cell] = {
    "N": (0, 1),
    "NE": (1, 1),
    "E": (1, 0),
    "SE": (1, -1),
    "S": (0, -1),
    "SW": (-1, -1),
    "W": (-1, 0),
    "NW": (-1, 1),
}
WUMPUS_MOVES: dict[str, Cell] = {"N": (0, 1), "E": (1, 0), "S": (0, -1), "W": (-1, 0)}
#: How a Wumpus moves: chosen by the environment (an adversary) or at random (uniformly).
ADVERSARIAL, RANDOM = "adversarial", "random"
MOVE_KINDS: tuple[str, ...] = (ADVERSARIAL, RANDOM)
#: The part of a joint move's name for a Wumpus that does not move in that turn (a mix).
STILL = "-"
#: Prefix of nature's moves at a slip state: ``robot:NE`` puts the robot north-east of the
#: cell it moved from.
SLIP_PREFIX = "robot:"


def format_bytes(n: int | float) -> str:
    """Bytes in GiB with three significant digits (MiB or bytes when under a MiB): never 0.0."""
    gib = n / 2**30
    if gib >= 1000:
        return f"{gib:,.0f} GiB"
    if n >= 2**20:
        return f"{gib:.3g} GiB"
    if n >= 2**10:
        return f"{n / 2**20:.3g} MiB"
    return f"{int(n):,} bytes"


@dataclass(frozen=True)
class Problem:
    """What is wrong with a gridworld, found before it is built.

    ``field`` is a path in the :class:`Gridworld`'s own terms: ``("regions", "r1")``,
    ``("wumpuses", 1, "region")``, ``("robot_start",)``, ``()`` for the grid as a whole.
    ``message`` speaks in grid terms (cells ``(x, y)``, never state ids).
    """

    field: tuple[str | int, ...]
    message: str
    is_budget: bool = False

    def error(self, where: str) -> SensynthError:
        """The exception to raise: a BudgetError for a size, a ModelError otherwise."""
        cls = BudgetError if self.is_budget else ModelError
        return cls(f"{where}: {self.message}")


def size_problem(
    *,
    width: int,
    height: int,
    num_obstacles: int,
    region_sizes: Sequence[int],
    can_stay: bool = False,
    turns: int = 2,
    slip_moves: int = 0,
) -> Problem | None:
    """The first size over a budget, from declared sizes alone (nothing is enumerated).

    Checks, in order: grid cells ``W·H`` against :data:`MAX_GRID_CELLS`, the Wumpus count
    against :data:`MAX_WUMPUSES`, and the arena states ``turns·R·K + E·K`` against
    :data:`MAX_STATES`, with ``R = W·H - num_obstacles``, ``K`` the product of
    ``region_sizes`` (``turns`` is 2, or 3 with adversarial and random Wumpuses mixed) and
    ``E = slip_moves`` the enabled robot moves, one slip state each per configuration (0
    without slip). Callers that only know bounds pass lower bounds, so that nothing valid is
    rejected.
    """
    cells = width * height
    if cells > MAX_GRID_CELLS:
        return Problem(
            (),
            f"a {width} × {height} grid has {cells:,} cells, over the limit of "
            f"{MAX_GRID_CELLS:,} cells",
            is_budget=True,
        )
    k = len(region_sizes)
    if k > MAX_WUMPUSES:
        moves = 5 if can_stay else 4
        return Problem(
            ("wumpuses",),
            f"{k} Wumpuses ({moves}^{k} = {moves**k:,} joint moves per turn), over the limit "
            f"of {MAX_WUMPUSES} Wumpuses",
            is_budget=True,
        )
    configs = math.prod(max(n, 0) for n in region_sizes)
    free = max(cells - num_obstacles, 0)
    states = (turns * free + slip_moves) * configs
    if states > MAX_STATES:
        per = " × ".join(f"{n:,}" for n in region_sizes)
        slips = f" + {slip_moves:,} robot moves × {configs:,} (slip states)" if slip_moves else ""
        return Problem(
            ("wumpuses",),
            f"the arena would have {turns} turns × {free:,} free cells × {configs:,} Wumpus "
            f"configurations ({per} cells){slips} = {states:,} states, over the "
            f"{MAX_STATES:,} that 32-bit state ids allow",
            is_budget=True,
        )
    return None


def _outside(cells: Sequence[Cell], width: int, height: int) -> Cell | None:
    for x, y in cells:
        if not (0 <= x < width and 0 <= y < height):
            return (x, y)
    return None


def find_problem(
    *,
    width: int,
    height: int,
    robot_start: Cell,
    wumpuses: Sequence[Wumpus],
    regions: Mapping[str, Sequence[Cell]],
    obstacles: Sequence[Cell],
    sensor_cells: Sequence[Cell] | None,
    sensing_radius: int | None,
    wumpus_can_stay: bool,
    slip: float = 0.0,
) -> Problem | None:
    """The first thing wrong with a gridworld of these fields, or None.

    The one place the model is validated: :class:`Gridworld` raises what this returns, and the
    scenario loader calls it before building one, to point at the file's key. Sizes come first
    (:func:`size_problem`, on distinct cells), so a huge world is refused before any loop over
    its cells.
    """
    if width < 1 or height < 1:
        return Problem((), f"size {width}x{height} must be positive")
    grid = f"the {width}x{height} grid"
    p = size_problem(width=width, height=height, num_obstacles=0, region_sizes=[])
    if p is not None:
        return p
    if not wumpuses:
        return Problem(("wumpuses",), "at least one Wumpus is needed")
    c = _outside(obstacles, width, height)
    if c is not None:
        return Problem(("obstacles",), f"obstacle cell {c} is outside {grid}")
    obst = set(obstacles)
    if _outside([robot_start], width, height) is not None:
        return Problem(("robot_start",), f"robot start cell {robot_start} is outside {grid}")
    if robot_start in obst:
        return Problem(("robot_start",), f"the robot starts on obstacle {robot_start}")
    for name, cells in regions.items():
        if name == "crash":
            return Problem(("regions", name), "'crash' is reserved for the crash proposition")
        if not cells:
            return Problem(("regions", name), f"region {name!r} is empty")
        c = _outside(cells, width, height)
        if c is not None:
            return Problem(("regions", name), f"region {name!r} cell {c} is outside {grid}")
    for i, w in enumerate(wumpuses):
        if not w.region:
            return Problem(("wumpuses", i, "region"), f"Wumpus {i} has an empty region")
        c = _outside(w.region, width, height)
        if c is not None:
            return Problem(
                ("wumpuses", i, "region"), f"Wumpus {i} region cell {c} is outside {grid}"
            )
        for c in w.region:
            if c in obst:
                return Problem(
                    ("wumpuses", i, "region"), f"Wumpus {i} region cell {c} is an obstacle"
                )
        if w.start is not None and not w.start:
            return Problem(("wumpuses", i, "start"), f"Wumpus {i} has no start cell")
        region = set(w.region)
        for c in w.start or ():
            if c not in region:
                return Problem(
                    ("wumpuses", i, "start"), f"Wumpus {i} start {c} is outside its region"
                )
        if w.moves not in MOVE_KINDS:
            return Problem(
                ("wumpuses", i, "moves"),
                f"Wumpus {i} moves {w.moves!r} is not a way to move"
                + suggest(str(w.moves), MOVE_KINDS),
            )
        if w.moves == RANDOM and not wumpus_can_stay:
            # Nature must always have a move (a random state without one is no model).
            for x, y in w.region:
                if not any((x + dx, y + dy) in region for dx, dy in WUMPUS_MOVES.values()):
                    return Problem(
                        ("wumpuses", i, "moves"),
                        f"Wumpus {i} moves at random but has no move from its region cell "
                        f"{(x, y)} (no neighbouring cell of its region): give it one, or let "
                        "the Wumpuses stay (can_stay = true)",
                    )
    if sensor_cells is not None:
        c = _outside(sensor_cells, width, height)
        if c is not None:
            return Problem(("sensor_cells",), f"sensor cell {c} is outside {grid}")
        seen: set[Cell] = set()
        for c in sensor_cells:
            cell = (c[0], c[1])
            if cell in seen:
                return Problem(("sensor_cells",), f"sensor cell {cell} is listed twice")
            seen.add(cell)
    if sensing_radius is not None and sensing_radius < 0:
        return Problem(("sensing_radius",), f"sensing radius {sensing_radius} is negative")
    if isinstance(slip, bool) or not isinstance(slip, (int, float)) or not 0 <= slip < 1:
        # NaN fails the comparison too.
        return Problem(
            ("slip",),
            f"slip {slip!r} is not a probability in [0, 1) (the chance that a move ends in "
            "another cell next to the aimed one)",
        )
    return size_problem(
        width=width,
        height=height,
        num_obstacles=len(obst),
        region_sizes=[len(set(w.region)) for w in wumpuses],
        can_stay=wumpus_can_stay,
        turns=turns_of([w.moves for w in wumpuses]),
        slip_moves=count_robot_moves(width, height, obst) if slip > 0 else 0,
    )


def count_robot_moves(width: int, height: int, obstacles: set[Cell] | Sequence[Cell]) -> int:
    """E: the enabled robot moves, pairs (free cell, move) whose target is a free grid cell.

    Vectorised over the grid (one shifted comparison per move), so it costs O(8·W·H) and no
    Python loop per cell; :func:`find_problem` calls it for the slip states' budget.
    """
    free = np.ones((width, height), dtype=bool)
    for x, y in obstacles:
        free[x, y] = False
    total = 0
    for dx, dy in ROBOT_MOVES.values():
        # Cells (x, y) with (x + dx, y + dy) inside the grid: a window of each array.
        src = free[max(0, -dx) : width - max(0, dx), max(0, -dy) : height - max(0, dy)]
        dst = free[max(0, dx) : width - max(0, -dx), max(0, dy) : height - max(0, -dy)]
        total += int(np.count_nonzero(src & dst))
    return total


def turns_of(moves: Sequence[str]) -> int:
    """Turns of the arena of Wumpuses moving so: 3 for a mix of adversarial and random, else 2."""
    return 3 if len(set(moves)) > 1 else 2


@dataclass(frozen=True)
class Wumpus:
    """A Wumpus: its region, where it may start (None: anywhere in it) and how it moves.

    ``moves`` is ``"adversarial"`` (the environment chooses each move) or ``"random"``
    (uniform over its enabled moves).
    """

    region: tuple[Cell, ...]
    start: tuple[Cell, ...] | None = None
    moves: str = ADVERSARIAL

    def __repr__(self) -> str:
        # The default leaves the repr of every adversarial Wumpus as it was (fingerprints).
        extra = "" if self.moves == ADVERSARIAL else f", moves={self.moves!r}"
        return f"Wumpus(region={self.region!r}, start={self.start!r}{extra})"


@dataclass(frozen=True)
class Gridworld:
    """A gridworld with one robot and one or more Wumpuses (see the module docstring)."""

    width: int
    height: int
    robot_start: Cell
    wumpuses: tuple[Wumpus, ...]
    regions: dict[str, tuple[Cell, ...]] = field(default_factory=dict)
    obstacles: tuple[Cell, ...] = ()
    sensor_cells: tuple[Cell, ...] | None = None
    sensing_radius: int | None = None
    wumpus_can_stay: bool = False
    #: Probability p that a robot move ends in another free cell next to the aimed one (< 1).
    slip: float = 0.0

    def __post_init__(self) -> None:
        problem = find_problem(
            width=self.width,
            height=self.height,
            robot_start=self.robot_start,
            wumpuses=self.wumpuses,
            regions=self.regions,
            obstacles=self.obstacles,
            sensor_cells=self.sensor_cells,
            sensing_radius=self.sensing_radius,
            wumpus_can_stay=self.wumpus_can_stay,
            slip=self.slip,
        )
        if problem is not None:
            raise problem.error("gridworld")

    def __repr__(self) -> str:
        # Without slip the repr is the dataclass's of before (the scenario fingerprints).
        parts = [f"{f.name}={getattr(self, f.name)!r}" for f in fields(self) if f.name != "slip"]
        if self.slip:
            parts.append(f"slip={self.slip!r}")
        return f"{type(self).__qualname__}({', '.join(parts)})"

    # -- indexing -------------------------------------------------------------------------

    @cached_property
    def free_cells(self) -> np.ndarray:
        """(R, 2) array of the cells the robot may occupy."""
        obst = set(self.obstacles)
        cells = [
            (x, y) for y in range(self.height) for x in range(self.width) if (x, y) not in obst
        ]
        return np.array(cells, dtype=np.int64).reshape(-1, 2)

    @cached_property
    def _cell_index(self) -> np.ndarray:
        idx = np.full((self.width, self.height), -1, dtype=np.int64)
        fc = self.free_cells
        idx[fc[:, 0], fc[:, 1]] = np.arange(len(fc))
        return idx

    @cached_property
    def _wumpus_cells(self) -> list[np.ndarray]:
        return [
            np.array(sorted(set(w.region)), dtype=np.int64).reshape(-1, 2) for w in self.wumpuses
        ]

    @cached_property
    def _wumpus_lookup(self) -> list[dict[Cell, int]]:
        return [{(x, y): j for j, (x, y) in enumerate(c.tolist())} for c in self._wumpus_cells]

    @property
    def num_free(self) -> int:
        """R: number of free cells (counted, not enumerated)."""
        return self.width * self.height - len(set(self.obstacles))

    @cached_property
    def _radix(self) -> np.ndarray:
        sizes = [len(c) for c in self._wumpus_cells]
        r = np.ones(len(sizes), dtype=np.int64)
        for i in range(len(sizes) - 2, -1, -1):
            r[i] = r[i + 1] * sizes[i + 1]
        return r

    @property
    def num_configs(self) -> int:
        """K: number of joint Wumpus configurations (exact, not a 64-bit product)."""
        return math.prod(len(set(w.region)) for w in self.wumpuses)

    @cached_property
    def config_cells(self) -> np.ndarray:
        """(K, k, 2): the cell of each Wumpus in each joint configuration."""
        k = len(self.wumpuses)
        w = np.arange(self.num_configs)
        out = np.zeros((self.num_configs, k, 2), dtype=np.int64)
        for i in range(k):
            local = (w // self._radix[i]) % len(self._wumpus_cells[i])
            out[:, i, :] = self._wumpus_cells[i][local]
        return out

    @property
    def moves(self) -> str:
        """How the Wumpuses move: ``"adversarial"``, ``"random"`` (all alike) or ``"mixed"``."""
        kinds = {w.moves for w in self.wumpuses}
        return kinds.pop() if len(kinds) == 1 else "mixed"

    @property
    def has_random(self) -> bool:
        """Does the arena have random states (a Wumpus moving at random, or slip)?"""
        return self.slip > 0 or any(w.moves == RANDOM for w in self.wumpuses)

    @property
    def turns(self) -> int:
        """Turns of the arena: 2 (robot, Wumpuses), or 3 for a mix (robot, adversarial, random).

        The slip states, if any, are not counted: they follow the turns' states
        (:attr:`slip_turn`).
        """
        return turns_of([w.moves for w in self.wumpuses])

    @property
    def slip_turn(self) -> int:
        """The turn :meth:`decode` gives a slip state: :attr:`turns`, after the others."""
        return self.turns

    @cached_property
    def robot_targets(self) -> np.ndarray:
        """(R, 8): the free-cell index each robot move (``ROBOT_MOVES`` order) reaches.

        -1 where the move leaves the grid or hits an obstacle (the move is not enabled).
        """
        fc = self.free_cells
        tx = fc[:, 0:1] + np.array([d[0] for d in ROBOT_MOVES.values()])[None, :]
        ty = fc[:, 1:2] + np.array([d[1] for d in ROBOT_MOVES.values()])[None, :]
        inside = (tx >= 0) & (tx < self.width) & (ty >= 0) & (ty < self.height)
        tgt = np.full(tx.shape, -1, dtype=np.int64)
        tgt[inside] = self._cell_index[tx[inside], ty[inside]]
        return tgt

    @cached_property
    def robot_moves(self) -> tuple[np.ndarray, np.ndarray]:
        """(free-cell index, move index) of the E enabled robot moves, in that order.

        Slip state ``e`` (of each configuration) is the ``e``-th of them: the robot has
        chosen that move from that cell.
        """
        r, a = np.nonzero(self.robot_targets >= 0)
        return r.astype(np.int64), a.astype(np.int64)

    @property
    def num_slip_states(self) -> int:
        """E·K slip states with slip, else 0."""
        return len(self.robot_moves[0]) * self.num_configs if self.slip > 0 else 0

    @property
    def num_states(self) -> int:
        """Number of arena states, turns·R·K plus the E·K slip states (none without slip)."""
        return self.turns * self.num_free * self.num_configs + self.num_slip_states

    def slip_distribution(self) -> np.ndarray:
        """(E, 8): where a slip state puts the robot, per move direction from its cell.

        Row ``e``, the robot on cell c aiming move d, is a distribution over the directions
        of ``ROBOT_MOVES``: 1 − p on d and p spread evenly over the *slip directions*, the
        other moves d' enabled at c whose cells are next to the aimed one (``max |d' − d|``
        is 1: for an orthogonal d the two diagonals beside it and the two perpendiculars,
        for a diagonal d its two orthogonal parts); 1 on d when there is no slip direction.
        """
        r, a = self.robot_moves
        enabled = self.robot_targets[r] >= 0  # (E, 8)
        deltas = np.array(list(ROBOT_MOVES.values()))
        beside = np.abs(deltas[None, :, :] - deltas[a][:, None, :]).max(axis=2) == 1
        slips = enabled & beside
        n = slips.sum(axis=1)
        share = np.where(n > 0, self.slip / np.maximum(n, 1), 0.0)
        dist = np.where(slips, share[:, None], 0.0)
        dist[np.arange(len(a)), a] = np.where(n > 0, 1.0 - self.slip, 1.0)
        return dist

    def state_id(self, turn: int, robot: Cell, wumpus: Sequence[Cell]) -> int:
        """Arena state id of (turn 0 robot / 1 Wumpus, robot cell, Wumpus cells)."""
        r = int(self._cell_index[robot[0], robot[1]])
        if r < 0:
            raise ModelError(f"gridworld: robot cell {robot} is not free")
        w = 0
        for i, c in enumerate(wumpus):
            local = self._wumpus_lookup[i].get((int(c[0]), int(c[1])))
            if local is None:
                raise ModelError(f"gridworld: {tuple(c)} is not in Wumpus {i}'s region")
            w += local * int(self._radix[i])
        return (turn * self.num_free + r) * self.num_configs + w

    def decode(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(turn, robot cell (n, 2), Wumpus cells (n, k, 2)) of arena state ids.

        A slip state decodes to :attr:`slip_turn` and the cell the robot moved from (it has
        not arrived anywhere yet).
        """
        s = np.asarray(states, dtype=np.int64)
        k_ = self.num_configs
        w = s % k_
        r = (s // k_) % self.num_free
        turn = s // (k_ * self.num_free)
        if self.slip > 0:
            base = self.turns * self.num_free
            slipping = s // k_ >= base
            if slipping.any():
                e = s[slipping] // k_ - base
                r = r.copy()
                r[slipping] = self.robot_moves[0][e]
                turn = np.where(slipping, self.slip_turn, turn)
        return turn, self.free_cells[r], self.config_cells[w]

    @property
    def sensor_list(self) -> list[Cell]:
        """The cells that can be smelled."""
        if self.sensor_cells is not None:
            return list(self.sensor_cells)
        return [(x, y) for y in range(self.height) for x in range(self.width)]

    # -- the arena ------------------------------------------------------------------------

    def _move_deltas(self) -> list[Cell]:
        return list(WUMPUS_MOVES.values()) + ([(0, 0)] if self.wumpus_can_stay else [])

    def _movers(self) -> tuple[list[int], list[int]]:
        """(adversarial, random) Wumpus indices."""
        adv = [i for i, w in enumerate(self.wumpuses) if w.moves != RANDOM]
        return adv, [i for i, w in enumerate(self.wumpuses) if w.moves == RANDOM]

    def env_action_names(self) -> list[str]:
        """Joint Wumpus move names (the environment's namespace, which nature shares).

        One part per Wumpus (``N|E``); for a mix, the adversarial turn's moves first, then
        the random turn's, with :data:`STILL` for the Wumpuses that do not move in the turn.
        With slip, nature's moves at the slip states follow: ``robot:N`` … ``robot:NW``
        (:data:`SLIP_PREFIX`).
        """
        slips = [SLIP_PREFIX + d for d in ROBOT_MOVES] if self.slip > 0 else []
        return self._wumpus_action_names() + slips

    def _wumpus_action_names(self) -> list[str]:
        moves = list(WUMPUS_MOVES) + (["stay"] if self.wumpus_can_stay else [])
        k = len(self.wumpuses)
        if self.moves != "mixed":
            return ["|".join(c) for c in itertools.product(moves, repeat=k)]
        names = []
        for group in self._movers():
            for combo in itertools.product(moves, repeat=len(group)):
                parts = [STILL] * k
                for i, m in zip(group, combo, strict=True):
                    parts[i] = m
                names.append("|".join(parts))
        return names

    def _wumpus_step(self, movers: Sequence[int] | None = None) -> np.ndarray:
        """(K, moves^m): the joint configuration after each joint move of the ``movers``.

        ``movers`` are the Wumpuses that move (default: all), the others keep their cells;
        -1 where a move is not enabled.
        """
        deltas = self._move_deltas()
        k = len(self.wumpuses)
        movers = list(range(k)) if movers is None else list(movers)
        nm = len(deltas)
        per: list[np.ndarray] = []  # per Wumpus: (n_i, nm) next local index or -1
        for cells in self._wumpus_cells:
            lookup = {tuple(c): j for j, c in enumerate(cells.tolist())}
            t = np.full((len(cells), nm), -1, dtype=np.int64)
            for j, (x, y) in enumerate(cells.tolist()):
                for m, (dx, dy) in enumerate(deltas):
                    t[j, m] = lookup.get((x + dx, y + dy), -1)
            per.append(t)
        w = np.arange(self.num_configs)
        local = [(w // self._radix[i]) % len(self._wumpus_cells[i]) for i in range(k)]
        fixed = sum((local[i] * self._radix[i] for i in range(k) if i not in movers), 0 * w)
        out = np.zeros((self.num_configs, nm ** len(movers)), dtype=np.int64)
        out += fixed[:, None]
        valid = np.ones((self.num_configs, nm ** len(movers)), dtype=bool)
        for a, combo in enumerate(itertools.product(range(nm), repeat=len(movers))):
            for i, m in zip(movers, combo, strict=True):
                nxt = per[i][local[i], m]
                valid[:, a] &= nxt >= 0
                out[:, a] += np.maximum(nxt, 0) * self._radix[i]
        out[~valid] = -1
        return out

    def estimated_arena_bytes(self) -> int:
        """Peak bytes of building the arena, from the sizes alone (nothing is allocated).

        Per state: the numpy arrays and the Rust CSR (about 30 bytes and 4 per move) and one
        label byte per proposition; the joint Wumpus step table (K × moves^k); the smell
        sensors' distance temporaries (about 40 bytes per sensor, configuration and Wumpus)
        and, with a sensing radius, per sensor and free cell.
        """
        R, K, k = self.num_free, self.num_configs, len(self.wumpuses)
        nm = len(WUMPUS_MOVES) + (1 if self.wumpus_can_stay else 0)
        if self.moves == "mixed" or self.slip > 0:
            # Explicit edge arrays (numpy, then the core's): about 64 bytes per edge. There
            # are at most 8 slip states per robot state, each with at most 5 moves (the
            # aimed cell and 4 slip cells).
            adv, rnd = self._movers()
            wumpus = nm ** len(adv) + nm ** len(rnd) if self.moves == "mixed" else nm**k
            slip_states = 8 * R * K if self.slip > 0 else 0
            n = self.turns * R * K + slip_states
            edges = R * K * (len(ROBOT_MOVES) + wumpus) + 5 * slip_states
            arena = n * (30 + len(self.regions) + 1) + 64 * edges
            step = 9 * K * wumpus
        else:
            moves = len(ROBOT_MOVES) + nm**k
            n = 2 * R * K
            arena = n * (30 + 8 * moves // 2 + len(self.regions) + 1)
            step = 9 * K * nm**k
        s = len(self.sensor_cells) if self.sensor_cells is not None else self.width * self.height
        sensors = 40 * s * K * k + (40 * s * R if self.sensing_radius is not None else 0)
        return arena + step + sensors

    def arena(self, *, max_memory: int | None = None) -> Arena:
        """Build the arena (all states, vectorised; ids and edges as uint32).

        Raises:
            BudgetError: The build would need more than ``max_memory`` bytes (default: 80%
                of physical memory), estimated before anything is allocated.
        """
        from ..game import default_memory_budget

        R, K, T = self.num_free, self.num_configs, self.turns
        budget = max_memory if max_memory is not None else default_memory_budget()
        need = self.estimated_arena_bytes()
        if budget is not None and need > budget:
            raise BudgetError(
                f"gridworld: the arena ({T} turns × {R:,} free cells × {K:,} Wumpus "
                f"configurations = {T * R * K:,} states) needs about {format_bytes(need)}, over "
                f"the memory budget of {format_bytes(budget)}"
            )
        fc = self.free_cells
        n = T * R * K
        u32 = np.uint32
        # Robot moves: (R, 8) target free-cell index or -1; Wumpus moves: (K, A_env).
        tgt = self.robot_targets
        # Per (robot cell, configuration) facts, then tiled over the turns.
        props = sorted(self.regions) + ["crash"]
        labels = np.zeros((T, R, K, len(props)), dtype=bool)
        for j, name in enumerate(sorted(self.regions)):
            in_region = np.zeros((self.width, self.height), dtype=bool)
            cells = np.array(self.regions[name]).reshape(-1, 2)
            in_region[cells[:, 0], cells[:, 1]] = True
            labels[:, :, :, j] = in_region[fc[:, 0], fc[:, 1]][None, :, None]
        cc = self.config_cells  # (K, k, 2)
        crash_rw = np.zeros((R, K), dtype=bool)
        for i in range(cc.shape[1]):
            wr = self._cell_index[cc[:, i, 0], cc[:, i, 1]]  # free-cell index of Wumpus i
            crash_rw[wr, np.arange(K)] = True
        labels[:, :, :, -1] = crash_rw[None, :, :]
        # Observation (turn, robot cell), robot cell and configuration of every state.
        # Observation (turn, robot cell): a class never mixes owners, one owner per turn.
        obs = np.empty(n, dtype=u32)
        obs.reshape(T * R, K)[:] = np.arange(T * R, dtype=u32)[:, None]
        r_of = np.empty(n, dtype=u32)
        r_of.reshape(T, R, K)[:] = np.arange(R, dtype=u32)[None, :, None]
        w_of = np.empty(n, dtype=u32)
        w_of.reshape(T * R, K)[:] = np.arange(K, dtype=u32)[None, :]
        labels2 = labels.reshape(n, len(props))
        if self.slip > 0:
            # Slip states: the robot still on the cell it moved from (its labels there, the
            # crash included), observed as (slip turn, that cell).
            origin = self.robot_moves[0]
            num_e = len(origin)
            slip_r = np.repeat(origin, K).astype(u32)
            slip_w = np.tile(np.arange(K, dtype=u32), num_e)
            obs = np.concatenate([obs, (T * R + slip_r).astype(u32)])
            r_of = np.concatenate([r_of, slip_r])
            w_of = np.concatenate([w_of, slip_w])
            at = np.repeat(origin * K, K) + np.tile(np.arange(K, dtype=np.int64), num_e)
            labels2 = np.concatenate([labels2, labels[0].reshape(R * K, -1)[at]])
        sensors = self.sensor_bank(r_of, w_of)
        common: dict[str, Any] = {
            "sys_actions": list(ROBOT_MOVES),
            "env_actions": self.env_action_names(),
            "initial": self.initial_states(),
            "props": props,
            "labels": labels2,
            "obs": obs,
            "sensors": sensors,
        }
        if self.moves != "mixed" and self.slip == 0:
            return Arena.from_components(
                sys_next=tgt,
                env_next=self._wumpus_step(),
                env_random=self.moves == RANDOM,
                **common,
            )
        owner, src, action, dst, prob = self._explicit_edges(tgt)
        return Arena.from_arrays(owner=owner, src=src, action=action, dst=dst, prob=prob, **common)

    def _explicit_edges(self, tgt: np.ndarray) -> tuple[Any, ...]:
        """(owner, src, action, dst, prob) of a mix's or a slippery arena (numpy, no loop).

        ``prob`` is None without slip (every random state is then uniform).

        Turn 0 (system) ``(r, w)`` → turn 1 ``(r', w)`` by a robot move, or with slip → the
        slip state ``(e, w)`` of the move; a slip state → turn 1 ``(r'', w)`` by nature's
        ``robot:D`` moves of positive probability (:meth:`slip_distribution`). Then, for a
        mix, turn 1 (environment) → turn 2 ``(r, w')`` by a joint move of the adversarial
        Wumpuses and turn 2 (random) → turn 0 ``(r, w'')`` by one of the random ones,
        uniformly; otherwise turn 1 (the environment's, or random) → turn 0 by a joint move
        of all. Edges come in state order, each state's in action order.
        """
        R, K, T = self.num_free, self.num_configs, self.turns
        r = np.arange(R, dtype=np.int64)[:, None, None]
        w = np.arange(K, dtype=np.int64)[None, :, None]
        src, act, dst, prob = [], [], [], []

        def block(
            here: np.ndarray,
            there: np.ndarray,
            a0: int,
            p: np.ndarray | None = None,
            moves: np.ndarray | None = None,
        ) -> None:
            # State ids broadcast to (rows, K, moves); there < 0 where a move is not enabled.
            # The moves' action ids are a0 + their column, or a0 + ``moves``.
            ok = there >= 0
            a = a0 + (np.arange(ok.shape[2]) if moves is None else moves)
            src.append(np.broadcast_to(here, ok.shape)[ok].astype(np.uint32))
            act.append(np.broadcast_to(a, ok.shape)[ok].astype(np.uint32))
            dst.append(np.broadcast_to(there, ok.shape)[ok].astype(np.uint32))
            prob.append(
                np.full(int(ok.sum()), np.nan) if p is None else np.broadcast_to(p, ok.shape)[ok]
            )

        def ids(turn: int, next_r: np.ndarray, next_w: np.ndarray) -> np.ndarray:
            return np.where((next_r >= 0) & (next_w >= 0), (turn * R + next_r) * K + next_w, -1)

        def compact(table: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            # A (rows, moves) table, -1 where a move is not enabled → the enabled moves first,
            # in move order, padded with -1 to the most any row has, and their move indices:
            # the 64 joint moves of three Wumpuses are mostly disabled, and the (rows, K,
            # moves) arrays below shrink as much.
            on = table >= 0
            width = int(on.sum(axis=1).max(initial=1))
            way = np.argsort(~on, axis=1, kind="stable")[:, :width]
            return np.take_along_axis(table, way, axis=1), way

        slip_base = T * R * K
        if self.slip > 0:
            # The robot's move leads to its slip state: e = the move's index among the enabled.
            e_of = np.full(tgt.shape, -1, dtype=np.int64)
            e_of[tgt >= 0] = np.arange(int((tgt >= 0).sum()))
            block(
                (0 * R + r) * K + w,
                np.where(e_of[:, None, :] >= 0, slip_base + e_of[:, None, :] * K + w, -1),
                0,
            )
        else:
            block((0 * R + r) * K + w, ids(1, tgt[:, None, :], w), 0)  # the configuration stays
        if self.moves == "mixed":
            adv, rnd = self._movers()
            adv_step = self._wumpus_step(adv)
            step, way = compact(adv_step)  # the adversarial Wumpuses move, the robot stays
            block((1 * R + r) * K + w, ids(2, r, step[None]), 0, moves=way[None])
            step, way = compact(self._wumpus_step(rnd))  # then the random ones
            block((2 * R + r) * K + w, ids(0, r, step[None]), adv_step.shape[1], moves=way[None])
            owners = [1, 2, 3]
        else:
            step, way = compact(self._wumpus_step())
            block((1 * R + r) * K + w, ids(0, r, step[None]), 0, moves=way[None])
            owners = [1, 3 if self.moves == RANDOM else 2]
        owner = np.repeat(np.array(owners, dtype=np.uint8), R * K)
        if self.slip > 0:
            origin = self.robot_moves[0]
            e = np.arange(len(origin), dtype=np.int64)[:, None, None]
            # Only the directions of positive probability are moves of a slip state.
            dist = self.slip_distribution()
            ends, way = compact(np.where(dist > 0, tgt[origin], -1))  # (E, at most 5)
            p = np.take_along_axis(dist, way, axis=1)[:, None, :]
            a0 = len(self._wumpus_action_names())
            block(slip_base + e * K + w, ids(1, ends[:, None, :], w), a0, p, way[:, None, :])
            owner = np.concatenate([owner, np.full(len(origin) * K, 3, dtype=np.uint8)])
        edges = (owner, np.concatenate(src), np.concatenate(act), np.concatenate(dst))
        return (*edges, np.concatenate(prob) if self.slip > 0 else None)

    def initial_states(self) -> np.ndarray:
        """Arena ids of the initial states: robot at its start, each Wumpus anywhere allowed."""
        starts = [w.start if w.start is not None else w.region for w in self.wumpuses]
        ids = [self.state_id(0, self.robot_start, combo) for combo in itertools.product(*starts)]
        return np.array(sorted(set(ids)), dtype=np.int64)

    def sensor_bank(self, r_of: np.ndarray, w_of: np.ndarray) -> SensorBank:
        """Smell sensors keyed by the Wumpus configuration (truth) and robot cell (enabled)."""
        cells = np.array(self.sensor_list, dtype=np.int64).reshape(-1, 2)
        cc = self.config_cells  # (K, k, 2)
        # Sensor i holds in configuration c iff some Wumpus is in the 3×3 block around the
        # sensor's cell: scatter each Wumpus's 9 neighbour cells through a cell → sensor table
        # (K·k·9 writes instead of an (S, K, k, 2) array of distances).
        sensor_at = np.full((self.width, self.height), -1, dtype=np.int64)
        sensor_at[cells[:, 0], cells[:, 1]] = np.arange(len(cells))
        truth = np.zeros((len(cells), len(cc)), dtype=bool)
        configs = np.arange(len(cc))
        for i in range(cc.shape[1]):
            for dx in (-1, 0, 1):
                for dy in (-1, 0, 1):
                    x, y = cc[:, i, 0] + dx, cc[:, i, 1] + dy
                    inside = (x >= 0) & (x < self.width) & (y >= 0) & (y < self.height)
                    sid = np.full(len(cc), -1, dtype=np.int64)
                    sid[inside] = sensor_at[x[inside], y[inside]]
                    hit = sid >= 0
                    truth[sid[hit], configs[hit]] = True
        names = tuple(f"smell_{x}_{y}" for x, y in cells.tolist())
        enabled = None
        if self.sensing_radius is not None:
            # A radius past the grid enables everything; clamped, it fits numpy's integers.
            r = min(self.sensing_radius, self.width + self.height)
            fc = self.free_cells.astype(np.int32)
            c32 = cells.astype(np.int32)
            enabled = np.abs(c32[:, None, 0] - fc[None, :, 0]) <= r  # (S, R), one axis at a time
            enabled &= np.abs(c32[:, None, 1] - fc[None, :, 1]) <= r
        return SensorBank(
            names=names,
            truth=truth,
            truth_key=np.asarray(w_of, dtype=np.uint32),
            enabled=enabled,
            enable_key=None if enabled is None else np.asarray(r_of, dtype=np.uint32),
        )

    def distance_score(self, arena_states: np.ndarray) -> np.ndarray:
        """Manhattan distance from the robot to the nearest Wumpus, per arena state."""
        _, rc, wc = self.decode(arena_states)
        return np.min(np.abs(wc - rc[:, None, :]).sum(axis=-1), axis=-1).astype(np.int64)

    def belief_cells(self, arena_states: np.ndarray) -> np.ndarray:
        """The distinct cells any Wumpus may occupy in a belief, (m, 2)."""
        _, _, wc = self.decode(arena_states)
        return np.unique(wc.reshape(-1, 2), axis=0)


__all__ = [
    "ADVERSARIAL",
    "MAX_GRID_CELLS",
    "MAX_STATES",
    "MAX_WUMPUSES",
    "MOVE_KINDS",
    "RANDOM",
    "ROBOT_MOVES",
    "STILL",
    "WUMPUS_MOVES",
    "Gridworld",
    "Problem",
    "Wumpus",
    "find_problem",
    "format_bytes",
    "size_problem",
    "turns_of",
]
