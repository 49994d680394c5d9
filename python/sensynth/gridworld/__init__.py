"""The Wumpus gridworld domain: model, scenarios and rendering."""

from .domain import ROBOT_MOVES, WUMPUS_MOVES, Gridworld, Wumpus

__all__ = ["ROBOT_MOVES", "WUMPUS_MOVES", "Gridworld", "Wumpus"]
