"""sensynth: reactive synthesis with active sensing under partial observation.

The pipeline: build an :class:`Arena` (the paper's M), give an LTL task (translated by Spot to
a deterministic Büchi automaton), build the product :class:`Game`, :func:`solve` it with
complete information, then act on beliefs with a planner that senses only when it must.
"""

from . import _core, errors
from ._environment import check_environment as _check_environment
from ._environment import started_as_command as _started_as_command

# A bad SENSYNTH_* setting fails the import; the sensynth command reports it itself, as one
# line (its entry point runs after this import, see _environment).
if not _started_as_command():
    _check_environment()
from .closed_loop_export import ClosedLoopExport, export_closed_loop_drn, storm_check
from .controller import ControllerMachine, export_controller
from .errors import (
    BudgetError,
    DeadEndError,
    FormatError,
    InvalidArgumentError,
    ModelError,
    ObservationError,
    OutputError,
    SensynthError,
    SpecError,
)
from .exact import ExactController, ExactResult, simulate_exact, solve_exact
from .game import Arena, Game, Player, Sensor, SensorBank, product
from .io import load, save
from .ltl import Automaton, from_hoa, translate
from .planner import Act, Planner, Sense
from .pomdp_file import read_pomdp
from .shield import Shield
from .sim import SimulationResult, simulate
from .solve import Solution, solve
from .storm import MissingDependencyError, from_storm
from .threads import set_threads, threads
from .values import Values, values
from .verify import Verification, design_sensors, replay, verify

__version__: str = _core.__version__

__all__ = [
    "Act",
    "Arena",
    "Automaton",
    "BudgetError",
    "ClosedLoopExport",
    "ControllerMachine",
    "DeadEndError",
    "ExactController",
    "ExactResult",
    "FormatError",
    "Game",
    "InvalidArgumentError",
    "MissingDependencyError",
    "ModelError",
    "ObservationError",
    "OutputError",
    "Planner",
    "Player",
    "Sense",
    "Sensor",
    "Shield",
    "SensorBank",
    "SensynthError",
    "SimulationResult",
    "Solution",
    "Values",
    "SpecError",
    "errors",
    "from_hoa",
    "load",
    "product",
    "save",
    "set_threads",
    "simulate",
    "simulate_exact",
    "solve",
    "solve_exact",
    "threads",
    "translate",
    "values",
    "Verification",
    "design_sensors",
    "export_closed_loop_drn",
    "export_controller",
    "from_storm",
    "read_pomdp",
    "replay",
    "storm_check",
    "verify",
]
