"""The independent plan validator every pipeline must pass before it may report success."""

from __future__ import annotations

from collections.abc import Sequence

from dcte_sb3.plans.plan import Plan
from dcte_sb3.world.grid import in_bounds
from dcte_sb3.world.scenario import ObstacleEvent, Scenario


def plan_faults(scenario: Scenario, plan: Plan, events: Sequence[ObstacleEvent] = ()) -> list[str]:
    """Everything wrong with ``plan`` for ``scenario``; an empty list means the plan is valid.

    Checked: one path per robot, each from the robot's start to its goal, moves of one cell or
    a wait, no cell outside the map or on an obstacle, and no vertex or swap conflict. Obstacles
    of ``events`` (those that appeared during execution) count from their step ``t`` on.
    """
    appeared: dict[tuple[int, int], int] = {}
    for event in events:
        for cell in event.cells:
            appeared[cell] = min(appeared.get(cell, event.t), event.t)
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
            elif cell in appeared and t >= appeared[cell]:
                faults.append(f"robot {robot}: step {t} cell {list(cell)} is an obstacle since step {appeared[cell]}")
        for t, (a, b) in enumerate(zip(path, path[1:])):
            if abs(a[0] - b[0]) + abs(a[1] - b[1]) > 1:
                faults.append(f"robot {robot}: jump from {list(a)} to {list(b)} between steps {t} and {t + 1}")
    return faults + _conflict_faults(plan)


def _conflict_faults(plan: Plan) -> list[str]:
    """Vertex and swap conflicts, found with plain loops on purpose: the validator shares no
    code with the pipeline's vectorised conflict detection, so a bug there cannot hide here."""
    faults: list[str] = []
    # An empty path (reported above) has no cell to compare; the others are still checked.
    robots = [robot for robot in range(plan.n_robots) if plan.paths[robot]]
    if not robots:
        return faults
    for t in range(plan.horizon + 1):
        holders: dict[tuple[int, int], int] = {}
        for robot in robots:
            cell = plan.position(robot, t)
            if cell in holders:
                faults.append(
                    f"robots {holders[cell] + 1} and {robot + 1}: vertex conflict at step {t} in {list(cell)}"
                )
            holders.setdefault(cell, robot)
        if t == plan.horizon:
            break
        moves = {}
        for robot in robots:
            a, b = plan.position(robot, t), plan.position(robot, t + 1)
            if a != b:
                if (b, a) in moves:
                    other = moves[(b, a)]
                    faults.append(
                        f"robots {other + 1} and {robot + 1}: swap conflict between steps {t} and {t + 1} "
                        f"over {list(b)} and {list(a)}"
                    )
                moves[(a, b)] = robot
    return faults
