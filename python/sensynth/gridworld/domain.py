"""The Wumpus gridworld (the paper's Section IV), built vectorised with numpy.

Model:

- **Grid**: W×H cells ``(x, y)``, ``x`` to the east and ``y`` to the north, with obstacles and
  named regions.
- **States**: ``(turn, robot cell, Wumpus cells)``; the robot (system) and the Wumpuses
  (environment) move in turn, never concurrently. With several Wumpuses they move together in
  the environment's turn.
- **Actions**: the robot moves to one of the 8 neighbouring cells (``N, NE, E, SE, S, SW, W,
  NW``) if it stays on the grid and off obstacles; each Wumpus moves ``N/S/E/W`` (optionally
  ``stay``) inside its own region. A joint Wumpus move is named ``N|E`` (one part a Wumpus).
- **Propositions**: one per named region (the robot is in it) and ``crash`` (the robot shares
  a cell with a Wumpus).
- **Observation**: the robot's own cell and the turn, never a Wumpus.
- **Sensors**: ``smell_x_y`` holds iff some Wumpus is within Chebyshev distance 1 of
  ``(x, y)``; enabled everywhere, or only where ``(x, y)`` is within ``radius`` of the robot
  (local sensing).
- **Task** (default): ``GF(r1 & F(r2 & F r3)) & G !crash``.

The arena's state id is ``turn * R * K + r * K + w`` where ``r`` indexes the R free cells and
``w`` the K joint Wumpus configurations (mixed radix over each Wumpus's region cells).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..errors import ModelError
from ..game import Arena, SensorBank

Cell = tuple[int, int]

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


@dataclass(frozen=True)
class Wumpus:
    """A Wumpus: the cells it may roam and where it may start (None: anywhere in its region)."""

    region: tuple[Cell, ...]
    start: tuple[Cell, ...] | None = None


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

    def __post_init__(self) -> None:
        if self.width < 1 or self.height < 1:
            raise ModelError(f"gridworld: size {self.width}x{self.height} must be positive")
        obst = set(self.obstacles)
        for c in self.obstacles:
            self._check_cell(c, "obstacle")
        self._check_cell(self.robot_start, "robot start")
        if self.robot_start in obst:
            raise ModelError(f"gridworld: the robot starts on obstacle {self.robot_start}")
        if not self.wumpuses:
            raise ModelError("gridworld: at least one Wumpus is needed")
        for name, cells in self.regions.items():
            if not cells:
                raise ModelError(f"gridworld: region {name!r} is empty")
            for c in cells:
                self._check_cell(c, f"region {name!r}")
            if name == "crash":
                raise ModelError("gridworld: 'crash' is reserved for the crash proposition")
        for i, w in enumerate(self.wumpuses):
            if not w.region:
                raise ModelError(f"gridworld: Wumpus {i} has an empty region")
            for c in w.region:
                self._check_cell(c, f"Wumpus {i} region")
                if c in obst:
                    raise ModelError(f"gridworld: Wumpus {i} region cell {c} is an obstacle")
            for c in w.start or ():
                if c not in set(w.region):
                    raise ModelError(f"gridworld: Wumpus {i} start {c} is outside its region")
        for c in self.sensor_cells or ():
            self._check_cell(c, "sensor")

    def _check_cell(self, c: Cell, what: str) -> None:
        x, y = c
        if not (0 <= x < self.width and 0 <= y < self.height):
            raise ModelError(
                f"gridworld: {what} cell {tuple(c)} is outside the {self.width}x{self.height} grid"
            )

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
        """R: number of free cells."""
        return len(self.free_cells)

    @cached_property
    def _radix(self) -> np.ndarray:
        sizes = [len(c) for c in self._wumpus_cells]
        r = np.ones(len(sizes), dtype=np.int64)
        for i in range(len(sizes) - 2, -1, -1):
            r[i] = r[i + 1] * sizes[i + 1]
        return r

    @property
    def num_configs(self) -> int:
        """K: number of joint Wumpus configurations."""
        return int(np.prod([len(c) for c in self._wumpus_cells]))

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
    def num_states(self) -> int:
        """Number of arena states, 2·R·K."""
        return 2 * self.num_free * self.num_configs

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
        """(turn, robot cell (n, 2), Wumpus cells (n, k, 2)) of arena state ids."""
        s = np.asarray(states, dtype=np.int64)
        k_ = self.num_configs
        w = s % k_
        r = (s // k_) % self.num_free
        turn = s // (k_ * self.num_free)
        return turn, self.free_cells[r], self.config_cells[w]

    @property
    def sensor_list(self) -> list[Cell]:
        """The cells that can be smelled."""
        if self.sensor_cells is not None:
            return list(self.sensor_cells)
        return [(x, y) for y in range(self.height) for x in range(self.width)]

    # -- the arena ------------------------------------------------------------------------

    def env_action_names(self) -> list[str]:
        """Joint Wumpus move names."""
        moves = list(WUMPUS_MOVES) + (["stay"] if self.wumpus_can_stay else [])
        return ["|".join(c) for c in itertools.product(moves, repeat=len(self.wumpuses))]

    def _wumpus_step(self) -> np.ndarray:
        """(K, A_env): the joint configuration after each joint move, -1 where not enabled."""
        deltas = list(WUMPUS_MOVES.values()) + ([(0, 0)] if self.wumpus_can_stay else [])
        k = len(self.wumpuses)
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
        out = np.zeros((self.num_configs, nm**k), dtype=np.int64)
        valid = np.ones((self.num_configs, nm**k), dtype=bool)
        for a, combo in enumerate(itertools.product(range(nm), repeat=k)):
            for i, m in enumerate(combo):
                nxt = per[i][local[i], m]
                valid[:, a] &= nxt >= 0
                out[:, a] += np.maximum(nxt, 0) * self._radix[i]
        out[~valid] = -1
        return out

    def estimated_arena_bytes(self) -> int:
        """Peak bytes of building the arena (per-state numpy arrays and the Rust CSR)."""
        R, K = self.num_free, self.num_configs
        moves = len(ROBOT_MOVES) + len(WUMPUS_MOVES) ** len(self.wumpuses)
        return 2 * R * K * (30 + 8 * moves // 2)

    def arena(self, *, max_memory: int | None = None) -> Arena:
        """Build the arena (all states, vectorised; ids and edges as uint32).

        Raises:
            BudgetError: The build would need more than ``max_memory`` bytes (default: 80%
                of physical memory), estimated before anything is allocated.
        """
        from ..errors import BudgetError
        from ..game import default_memory_budget

        R, K = self.num_free, self.num_configs
        if 2 * R * K >= 2**32 - 1:
            raise ModelError(f"gridworld: {2 * R * K} states do not fit 32-bit ids")
        budget = max_memory if max_memory is not None else default_memory_budget()
        need = self.estimated_arena_bytes()
        if budget is not None and need > budget:
            raise BudgetError(
                f"gridworld: the arena ({2 * R * K:,} states) needs about {need / 2**30:.1f} GiB, "
                f"over the memory budget of {budget / 2**30:.1f} GiB"
            )
        fc = self.free_cells
        n = 2 * R * K
        u32 = np.uint32
        # Robot moves: (R, 8) target free-cell index or -1; Wumpus moves: (K, A_env).
        tx = fc[:, 0:1] + np.array([d[0] for d in ROBOT_MOVES.values()])[None, :]
        ty = fc[:, 1:2] + np.array([d[1] for d in ROBOT_MOVES.values()])[None, :]
        inside = (tx >= 0) & (tx < self.width) & (ty >= 0) & (ty < self.height)
        tgt = np.full(tx.shape, -1, dtype=np.int64)
        tgt[inside] = self._cell_index[tx[inside], ty[inside]]
        step = self._wumpus_step()
        # Per (robot cell, configuration) facts, then tiled over the two turns.
        props = sorted(self.regions) + ["crash"]
        labels = np.zeros((2, R, K, len(props)), dtype=bool)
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
        obs = np.empty(n, dtype=u32)
        obs.reshape(2 * R, K)[:] = np.arange(2 * R, dtype=u32)[:, None]
        r_of = np.empty(n, dtype=u32)
        r_of.reshape(2, R, K)[:] = np.arange(R, dtype=u32)[None, :, None]
        w_of = np.empty(n, dtype=u32)
        w_of.reshape(2 * R, K)[:] = np.arange(K, dtype=u32)[None, :]
        return Arena.from_components(
            sys_next=tgt,
            env_next=step,
            sys_actions=list(ROBOT_MOVES),
            env_actions=self.env_action_names(),
            initial=self.initial_states(),
            props=props,
            labels=labels.reshape(n, len(props)),
            obs=obs,
            sensors=self.sensor_bank(r_of, w_of),
        )

    def initial_states(self) -> np.ndarray:
        """Arena ids of the initial states: robot at its start, each Wumpus anywhere allowed."""
        starts = [w.start if w.start is not None else w.region for w in self.wumpuses]
        ids = [self.state_id(0, self.robot_start, combo) for combo in itertools.product(*starts)]
        return np.array(sorted(set(ids)), dtype=np.int64)

    def sensor_bank(self, r_of: np.ndarray, w_of: np.ndarray) -> SensorBank:
        """Smell sensors keyed by the Wumpus configuration (truth) and robot cell (enabled)."""
        cells = np.array(self.sensor_list, dtype=np.int64).reshape(-1, 2)
        cc = self.config_cells  # (K, k, 2)
        dist = np.max(np.abs(cc[None, :, :, :] - cells[:, None, None, :]), axis=-1)  # (S, K, k)
        truth = np.any(dist <= 1, axis=-1)
        names = tuple(f"smell_{x}_{y}" for x, y in cells.tolist())
        enabled = None
        if self.sensing_radius is not None:
            fc = self.free_cells
            d_rs = np.max(np.abs(fc[None, :, :] - cells[:, None, :]), axis=-1)  # (S, R)
            enabled = d_rs <= self.sensing_radius
        return SensorBank(
            names=names,
            truth=truth,
            truth_key=w_of.astype(np.uint32),
            enabled=enabled,
            enable_key=None if enabled is None else r_of.astype(np.uint32),
        )

    def distance_score(self, arena_states: np.ndarray) -> np.ndarray:
        """Manhattan distance from the robot to the nearest Wumpus, per arena state."""
        _, rc, wc = self.decode(arena_states)
        return np.min(np.abs(wc - rc[:, None, :]).sum(axis=-1), axis=-1).astype(np.int64)

    def belief_cells(self, arena_states: np.ndarray) -> np.ndarray:
        """The distinct cells any Wumpus may occupy in a belief, (m, 2)."""
        _, _, wc = self.decode(arena_states)
        return np.unique(wc.reshape(-1, 2), axis=0)


__all__ = ["ROBOT_MOVES", "WUMPUS_MOVES", "Gridworld", "Wumpus"]
