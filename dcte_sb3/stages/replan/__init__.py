"""Stage 3 of DCTE: the robots of one conflict group replan jointly inside a collision area.

The package in layers, each importing only those above it:

- :mod:`.settings`: :class:`JointReplanSettings`, every knob documented once;
- :mod:`.area`: the collision area, its window env with the confirmed paths, its budget;
- :mod:`.search`: the area's exhaustive joint search and what it steers (a search at solve time);
- :mod:`.plan_check`, :mod:`.training`: a solved plan judged without needless waits; one
  attempt's training, train-ahead, the stage report;
- :mod:`.parts`: the heuristics, one module each (the blocking robot, a robot alone, ways round
  resting robots, idle partners held, rest rewards);
- :mod:`.attempt`: one attempt from its area to its outcome, calling the parts;
- :mod:`.loop`: :func:`replan_jointly`, the loop over attempts, and its state;
- :mod:`.prioritized`: :func:`replan_prioritized`, the classical alternative.

The names below are the stage's interface; ``conf/pipeline/replan/*.yaml`` build them from here.
"""

from dcte_sb3.stages.replan.area import (
    REFERENCE_AREA_CELLS,
    STAGE,
    Replan,
    WindowRules,
    collision_area,
    confirmed_obstacles,
    conflict_partners,
    joint_budget,
    rested_on_goal,
    window_env,
    window_extra,
)
from dcte_sb3.stages.replan.loop import joint_after_a_return, replan_jointly, stage3_assists
from dcte_sb3.stages.replan.parts.reroute import reroute_passers
from dcte_sb3.stages.replan.plan_check import without_needless_waits
from dcte_sb3.stages.replan.prioritized import replan_prioritized
from dcte_sb3.stages.replan.settings import JointReplanSettings

__all__ = [
    "REFERENCE_AREA_CELLS",
    "STAGE",
    "JointReplanSettings",
    "Replan",
    "WindowRules",
    "collision_area",
    "confirmed_obstacles",
    "conflict_partners",
    "joint_after_a_return",
    "joint_budget",
    "replan_jointly",
    "replan_prioritized",
    "reroute_passers",
    "rested_on_goal",
    "stage3_assists",
    "window_env",
    "window_extra",
    "without_needless_waits",
]
