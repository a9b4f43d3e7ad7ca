"""The world: ``grid`` (geometry, moves, breadth-first distances), ``scenario`` (scenarios,
robots, obstacle events, the YAML loader), ``movingai`` (the MovingAI formats),
``random_grid`` (the random suites), ``generated`` (rooms, mazes and random maps from a seed) and
``errors`` (:class:`ScenarioError`)."""

from dcte_sb3.world.errors import ScenarioError
from dcte_sb3.world.grid import ACTION_NAMES, MOVES, STOP, Cell, distance_map
from dcte_sb3.world.random_grid import random_scenario
from dcte_sb3.world.scenario import (
    ObstacleEvent,
    Robot,
    Scenario,
    bundled_scenarios,
    load_scenario,
    make_scenario,
    scenario_from_dict,
)

__all__ = [
    "ACTION_NAMES",
    "MOVES",
    "STOP",
    "Cell",
    "ObstacleEvent",
    "Robot",
    "Scenario",
    "ScenarioError",
    "bundled_scenarios",
    "distance_map",
    "load_scenario",
    "make_scenario",
    "random_scenario",
    "scenario_from_dict",
]
