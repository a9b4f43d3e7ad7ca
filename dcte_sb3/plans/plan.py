"""The small typed values the DCTE stages pass to each other: paths, plans and conflicts.

A path is robot i's cell at every step, ``path[t] = (row, col)`` from its start (t = 0) to its
goal; after its last step a robot stays on its goal (the MAPF convention), which is what
:meth:`Plan.position` returns past the end.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

from dcte_sb3.world.grid import Cell

Path = tuple[Cell, ...]


def as_path(cells: Sequence[Sequence[int]]) -> Path:
    return tuple((int(cell[0]), int(cell[1])) for cell in cells)


def arrival_time(path: Path) -> int:
    """The step at which the robot last arrives at its final cell (0 if it never moves)."""
    goal = path[-1]
    t = len(path) - 1
    while t > 0 and path[t - 1] == goal:
        t -= 1
    return t


@dataclass(frozen=True)
class Plan:
    """One path per robot, robot 0 first."""

    paths: tuple[Path, ...]

    @classmethod
    def from_lists(cls, paths: Sequence[Sequence[Sequence[int]]]) -> Plan:
        return cls(tuple(as_path(path) for path in paths))

    @property
    def n_robots(self) -> int:
        return len(self.paths)

    @property
    def horizon(self) -> int:
        """Number of steps until the last robot's path ends."""
        return max(len(path) for path in self.paths) - 1

    def position(self, robot: int, t: int) -> Cell:
        path = self.paths[robot]
        return path[min(t, len(path) - 1)]

    @property
    def costs(self) -> tuple[int, ...]:
        return tuple(arrival_time(path) for path in self.paths)

    @property
    def sum_of_costs(self) -> int:
        """Per robot, the step at which it last arrives at its goal, summed."""
        return sum(self.costs)

    @property
    def makespan(self) -> int:
        return max(self.costs)

    def waits(self, robot: int) -> int:
        """Steps before arrival at which robot ``robot`` stays where it was."""
        path = self.paths[robot][: arrival_time(self.paths[robot]) + 1]
        return sum(a == b for a, b in zip(path, path[1:]))

    def trimmed(self) -> Plan:
        """The same plan without the waits on the goal at the end of each path."""
        return Plan(tuple(path[: arrival_time(path) + 1] for path in self.paths))

    def to_lists(self) -> list[list[list[int]]]:
        """JSON-friendly ``paths[i][t] = [row, col]``."""
        return [[list(cell) for cell in path] for path in self.paths]


@dataclass(frozen=True)
class Conflict:
    """Two robots in one cell at step ``t`` (vertex), or trading cells between ``t`` and ``t + 1`` (swap)."""

    kind: Literal["vertex", "swap"]
    robots: tuple[int, int]
    t: int
    cells: tuple[Cell, ...]


@dataclass(frozen=True)
class CollisionArea:
    """Where and when a cluster of robots replans jointly.

    The window is the grid rectangle ``rows[0]:rows[1]``, ``cols[0]:cols[1]`` (end exclusive)
    and the steps ``t_start..t_end`` of the current plan; each robot's segment runs from its
    cell at ``t_start`` (local start) to its cell at its end step (local goal): ``t_end``, or
    ``ends[k]`` for ``robots[k]`` when ``ends`` is given. An end before ``t_end`` cuts a robot
    that shares its ``t_end`` cell with another earlier on its path, so that it follows the
    other out of the window instead of meeting it there.
    """

    robots: tuple[int, ...]
    rows: tuple[int, int]
    cols: tuple[int, int]
    t_start: int
    t_end: int
    conflict_cells: tuple[Cell, ...]
    ends: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        if self.ends and (
            len(self.ends) != len(self.robots) or not all(self.t_start <= end <= self.t_end for end in self.ends)
        ):
            raise ValueError(
                f"ends must give one step in t_start..t_end ({self.t_start}..{self.t_end}) per robot, got {self.ends}"
            )

    @property
    def robot_ends(self) -> tuple[int, ...]:
        """The step of the current plan where each robot's segment ends (its local goal)."""
        return self.ends or (self.t_end,) * len(self.robots)

    @property
    def origin(self) -> Cell:
        return self.rows[0], self.cols[0]

    @property
    def shape(self) -> tuple[int, int]:
        return self.rows[1] - self.rows[0], self.cols[1] - self.cols[0]

    def contains(self, cell: Cell) -> bool:
        return self.rows[0] <= cell[0] < self.rows[1] and self.cols[0] <= cell[1] < self.cols[1]

    def to_local(self, cell: Cell) -> Cell:
        return cell[0] - self.rows[0], cell[1] - self.cols[0]

    def to_global(self, cell: Cell) -> Cell:
        return cell[0] + self.rows[0], cell[1] + self.cols[0]


@dataclass(frozen=True)
class StageReport:
    """What one stage call cost; ``details`` holds stage-specific JSON-friendly figures."""

    name: str
    wall_time_s: float
    env_steps: int = 0
    success: bool = True
    details: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "wall_time_s": round(self.wall_time_s, 4),
            "env_steps": self.env_steps,
            "success": self.success,
            **self.details,
        }
