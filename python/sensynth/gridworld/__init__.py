"""The Wumpus gridworld domain: model, scenarios, experiments and rendering."""

from .domain import ROBOT_MOVES, WUMPUS_MOVES, Gridworld, Wumpus
from .scenario import Scenario

__all__ = ["ROBOT_MOVES", "WUMPUS_MOVES", "Gridworld", "Scenario", "Wumpus"]
