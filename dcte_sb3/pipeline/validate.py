"""The independent plan validator every pipeline must pass before it may report success."""

from __future__ import annotations

from dcte_sb3.pipeline.conflicts import detect_conflicts
from dcte_sb3.pipeline.plan import Plan
from dcte_sb3.world.grid import in_bounds
from dcte_sb3.world.scenario import Scenario


def plan_faults(scenario: Scenario, plan: Plan) -> list[str]:
    """Everything wrong with ``plan`` for ``scenario``; an empty list means the plan is valid.

    Checked: one path per robot, each from the robot's start to its goal, moves of one cell or
    a wait, no cell outside the map or on an obstacle, and no vertex or swap conflict.
    """
    faults: list[str] = []
    if plan.n_robots != scenario.n_robots:
        return [f"the plan has {plan.n_robots} paths for {scenario.n_robots} robots"]
    for robot, (path, spec) in enumerate(zip(plan.paths, scenario.robots), start=1):
        if not path:
            faults.append(f"robot {robot}: empty path")
            continue
        if path[0] != spec.start:
            faults.append(f"robot {robot}: starts at {list(path[0])}, not its start {list(spec.start)}")
        if path[-1] != spec.goal:
            faults.append(f"robot {robot}: ends at {list(path[-1])}, not its goal {list(spec.goal)}")
        for t, cell in enumerate(path):
            if not in_bounds(scenario.grid.shape, cell):
                faults.append(f"robot {robot}: step {t} cell {list(cell)} is off the map")
            elif scenario.grid[cell]:
                faults.append(f"robot {robot}: step {t} cell {list(cell)} is an obstacle")
        for t, (a, b) in enumerate(zip(path, path[1:])):
            if abs(a[0] - b[0]) + abs(a[1] - b[1]) > 1:
                faults.append(f"robot {robot}: jump from {list(a)} to {list(b)} between steps {t} and {t + 1}")
    if not faults:
        for conflict in detect_conflicts(plan):
            i, j = (robot + 1 for robot in conflict.robots)
            cells = " and ".join(str(list(cell)) for cell in conflict.cells)
            faults.append(f"robots {i} and {j}: {conflict.kind} conflict at step {conflict.t} in {cells}")
    return faults
