"""Stage-3 windows for the pretrained joint resolver, made as a run's first round makes them.

A window comes from a generated map (:mod:`dcte_sb3.world.generated`: rooms, mazes, random
obstacles; never the benchmarks' maps), ``robots`` robots on distinct starts and goals of its
largest free area, each on a shortest path of its own (:func:`~dcte_sb3.search.astar.shortest_path`, ties
broken at random, as stage 1's learned paths break them), and one conflict between two of them: its collision area
(:func:`~dcte_sb3.stages.replan.area.collision_area`, stage 3's margin and conflict steps) and
the window's joint env (:func:`~dcte_sb3.stages.replan.area.window_env`), the other robots'
paths as reservations. The exact search gives the window's teacher plan, offline: the fewest
joint steps to success (:func:`~dcte_sb3.search.joint_states.fewest_steps_plan`) or the lowest
sum of costs (:func:`~dcte_sb3.search.joint_states.lowest_cost_plan`). Windows larger
than the resolver's canvas, and windows with no joint plan, are drawn again.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dcte_sb3.envs import JointActionGridEnv
from dcte_sb3.plans.conflicts import detect_conflicts
from dcte_sb3.plans.plan import CollisionArea, Plan
from dcte_sb3.plans.problem import PlanningProblem
from dcte_sb3.rl.resolver import RESOLVER_ENV
from dcte_sb3.search.astar import shortest_path
from dcte_sb3.search.joint_states import SearchLimitReached, fewest_steps_plan, lowest_cost_plan
from dcte_sb3.stages.replan.area import collision_area, window_env
from dcte_sb3.world.generated import maze_map, random_map, room_map
from dcte_sb3.world.random_grid import largest_free_area

#: the teachers by name: the exact search's plan of the fewest joint steps, or of the lowest
#: sum of costs; each ``(env, start=None, elapsed=0) -> actions or None``
TEACHERS: dict[str, Callable[..., list[int] | None]] = {
    "fewest_steps": fewest_steps_plan,
    "lowest_cost": lowest_cost_plan,
}


@dataclass(frozen=True)
class WindowFamilies:
    """Which maps windows come from, each family drawn as often as the others.

    :param sizes: the maps' sides.
    :param densities: random maps' obstacle probabilities (drawn uniformly in this range).
    :param rooms: the room maps' room sides.
    :param corridors: the maze maps' corridor widths.
    :param robots: robots per map (drawn uniformly in this range, inclusive).
    """

    sizes: tuple[int, ...] = (16, 20, 24, 32)
    densities: tuple[float, float] = (0.1, 0.3)
    rooms: tuple[int, ...] = (3, 4, 5)
    corridors: tuple[int, ...] = (1, 2)
    robots: tuple[int, int] = (8, 32)


@dataclass(frozen=True)
class Window:
    """One window: its joint env's inputs and the teacher's joint actions from its reset."""

    grid: np.ndarray
    starts: tuple[tuple[int, int], ...]
    goals: tuple[tuple[int, int], ...]
    reservations: Any
    max_episode_steps: int
    teacher: tuple[int, ...]
    family: str
    options: dict[str, Any] = field(default_factory=lambda: dict(RESOLVER_ENV))

    def env(self, **options: Any) -> JointActionGridEnv:
        """The window's joint env (its options over :data:`RESOLVER_ENV`)."""
        settings = self.options | {"max_episode_steps": self.max_episode_steps} | options
        return JointActionGridEnv(self.grid, self.starts, self.goals, reservations=self.reservations, **settings)


def generated_map(rng: np.random.Generator, families: WindowFamilies) -> tuple[str, np.ndarray]:
    """A map of a family drawn at random: its family's name and its grid."""
    size = int(rng.choice(families.sizes))
    family = ("random", "room", "maze")[int(rng.integers(3))]
    if family == "room":
        return family, room_map(size, int(rng.choice(families.rooms)), rng)
    if family == "maze":
        return family, maze_map(size, int(rng.choice(families.corridors)), rng)
    return family, random_map(size, float(rng.uniform(*families.densities)), rng)


def _problem_and_plan(rng: np.random.Generator, families: WindowFamilies) -> tuple[str, PlanningProblem, Plan] | None:
    family, grid = generated_map(rng, families)
    cells = np.argwhere(largest_free_area(grid))
    robots = int(rng.integers(families.robots[0], families.robots[1] + 1))
    if len(cells) < 2 * robots:
        return None
    starts = [tuple(map(int, cell)) for cell in cells[rng.permutation(len(cells))[:robots]]]
    goals = [tuple(map(int, cell)) for cell in cells[rng.permutation(len(cells))[:robots]]]
    # one connected free area: every goal is reachable from every start
    paths = tuple(shortest_path(grid, start, goal, rng) for start, goal in zip(starts, goals))
    return family, PlanningProblem(grid, tuple(starts), tuple(goals)), Plan(paths)


def sample_windows(
    rng: np.random.Generator,
    families: WindowFamilies = WindowFamilies(),
    canvas: int = 11,
    margin: int = 2,
    per_map: int = 4,
    teacher: str = "fewest_steps",
) -> list[Window]:
    """The windows of up to ``per_map`` pairs in conflict on one drawn map and plan (fewer where
    a pair's window is over ``canvas`` cells a side, has no joint env, or no joint plan), each
    with the plan of the named :data:`TEACHERS`."""
    drawn = _problem_and_plan(rng, families)
    if drawn is None:
        return []
    family, problem, plan = drawn
    conflicts = detect_conflicts(plan)
    pairs = list(dict.fromkeys(tuple(sorted(conflict.robots)) for conflict in conflicts))
    found = []
    for index in rng.permutation(len(pairs))[:per_map]:
        area = collision_area(problem, plan, pairs[index], conflicts, margin, max_conflict_steps=4)
        if max(area.shape) <= canvas:
            window = _taught(family, problem, plan, area, TEACHERS[teacher])
            if window is not None:
                found.append(window)
    return found


def _taught(
    family: str, problem: PlanningProblem, plan: Plan, area: CollisionArea, teach: Callable[..., list[int] | None]
) -> Window | None:
    try:
        env = window_env(problem, plan, area, RESOLVER_ENV)
    except ValueError:
        return None
    try:
        teacher = teach(env)
    except SearchLimitReached:
        return None
    if teacher is None:
        return None
    starts = tuple(tuple(map(int, cell)) for cell in env.starts)
    goals = tuple(tuple(map(int, cell)) for cell in env.goals)
    return Window(env.grid, starts, goals, env.reservations, env.max_episode_steps, tuple(teacher), family)


def windows(
    seed: int, families: WindowFamilies = WindowFamilies(), canvas: int = 11, teacher: str = "fewest_steps"
) -> Iterator[Window]:
    """Windows without end, reproducible from ``seed``, taught by the named :data:`TEACHERS`."""
    rng = np.random.default_rng([seed, 42])
    while True:
        yield from sample_windows(rng, families, canvas, teacher=teacher)
