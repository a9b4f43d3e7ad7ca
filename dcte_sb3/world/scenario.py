"""Scenarios: a grid, robots with starts and goals, a cell size, and obstacle events.

The YAML format (see ``conf/`` and the bundled files in ``dcte_sb3/world/scenarios/``)::

    name: paper3              # used in run directory names and reports
    map_name: paper3          # optional: the map's name in reports (default: the map file's
                              # stem, else the scenario's name)
    cell_size_m: 2.0          # metres per grid cell, for the physical tracker
    map: |                    # rows of equal length; '.' free, '@' or '#' obstacle
      ....
      .@@.
    robots:                   # [row, col], row 0 at the top
      - {start: [0, 0], goal: [3, 3]}
    events:                   # optional: obstacles that appear during execution
      - {t: 5, block: [[2, 3]]}

``map_file: some.map`` may replace ``map`` (a MovingAI map, relative to the YAML file), and
``scen_file: some.scen`` with ``num_robots: K`` may replace ``robots`` (the first K agents).

A robot may have its start equal to its goal, as MovingAI agents sometimes do: it is done at
t = 0, its path is its one cell and its cost is 0 (a robot's cost is the step at which it last
arrives at its goal), and it keeps its cell, so the others must pass around it or move it aside.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from dcte_sb3.world.errors import ScenarioError
from dcte_sb3.world.grid import UNREACHABLE, Cell, as_grid, distance_map, grid_to_rows, in_bounds
from dcte_sb3.world.movingai import MovingAIAgent, parse_map, parse_scen, read_text

BUNDLED_DIR = Path(__file__).with_name("scenarios")
YAML_FREE = frozenset(".")
YAML_OBSTACLE = frozenset("@#")
DEFAULT_CELL_SIZE_M = 2.0


@dataclass(frozen=True)
class Robot:
    start: Cell
    goal: Cell


@dataclass(frozen=True)
class ObstacleEvent:
    """Obstacles that appear at time step ``t`` of the execution."""

    t: int
    cells: tuple[Cell, ...]


@dataclass(frozen=True, eq=False)
class Scenario:
    """A validated multi-robot path-planning problem. Build it with :func:`make_scenario`."""

    name: str
    grid: np.ndarray
    robots: tuple[Robot, ...]
    cell_size_m: float = DEFAULT_CELL_SIZE_M
    events: tuple[ObstacleEvent, ...] = ()
    source: str = field(default="<memory>")
    map_name: str = ""
    """The map's own name (a MovingAI map's file stem), which several scenarios can share;
    the scenario's name when it has an inline map."""

    def __post_init__(self) -> None:
        if not self.map_name:
            object.__setattr__(self, "map_name", self.name)

    @property
    def n_robots(self) -> int:
        return len(self.robots)

    @property
    def starts(self) -> list[Cell]:
        return [robot.start for robot in self.robots]

    @property
    def goals(self) -> list[Cell]:
        return [robot.goal for robot in self.robots]

    def map_rows(self) -> list[str]:
        return grid_to_rows(self.grid)

    def to_dict(self) -> dict[str, Any]:
        """The scenario in the YAML format (inline map and robots), e.g. for ``result.json``."""
        return {
            "name": self.name,
            "map_name": self.map_name,
            "cell_size_m": self.cell_size_m,
            "map": self.map_rows(),
            "robots": [{"start": list(r.start), "goal": list(r.goal)} for r in self.robots],
            "events": [{"t": e.t, "block": [list(c) for c in e.cells]} for e in self.events],
        }


def make_scenario(  # noqa: C901 (one check per kind of bad input, each with its own message)
    grid: object,
    robots: Iterable[tuple[Cell, Cell]] | Iterable[Robot],
    *,
    name: str = "scenario",
    cell_size_m: float = DEFAULT_CELL_SIZE_M,
    events: Iterable[ObstacleEvent] = (),
    source: str = "<memory>",
    map_name: str = "",
) -> Scenario:
    """Validate and build a :class:`Scenario`; raise :class:`ScenarioError` on any fault.

    Robots are numbered from 1 in messages, as in the paper's figures.
    """
    try:
        array = as_grid(grid)
    except ValueError as error:
        raise ScenarioError(f"{source}: {error}") from None
    array.flags.writeable = False
    parsed_list = []
    for number, entry in enumerate(robots, start=1):
        start, goal = (entry.start, entry.goal) if isinstance(entry, Robot) else entry
        try:
            parsed_list.append(Robot(_cell(start), _cell(goal)))
        except ValueError as error:
            raise ScenarioError(f"{source}: robot {number}: {error}") from None
    parsed = tuple(parsed_list)
    if not parsed:
        raise ScenarioError(f"{source}: the scenario has no robots")
    if not cell_size_m > 0:
        raise ScenarioError(f"{source}: cell_size_m must be positive, got {cell_size_m}")
    height, width = array.shape
    for number, robot in enumerate(parsed, start=1):
        for role, cell in (("start", robot.start), ("goal", robot.goal)):
            if not in_bounds(array.shape, cell):
                raise ScenarioError(
                    f"{source}: robot {number} {role} {list(cell)} is out of bounds for a {height}x{width} map"
                )
            if array[cell]:
                raise ScenarioError(f"{source}: robot {number} {role} {list(cell)} is on an obstacle")
    for role in ("start", "goal"):
        seen: dict[Cell, int] = {}
        for number, robot in enumerate(parsed, start=1):
            cell = getattr(robot, role)
            if cell in seen:
                raise ScenarioError(f"{source}: robots {seen[cell]} and {number} share the {role} cell {list(cell)}")
            seen[cell] = number
    for number, robot in enumerate(parsed, start=1):
        if distance_map(array, robot.start)[robot.goal] == UNREACHABLE:
            raise ScenarioError(
                f"{source}: robot {number} goal {list(robot.goal)} is unreachable from its start {list(robot.start)}"
            )
    checked_events = tuple(sorted(events, key=lambda e: e.t))
    goals = {robot.goal: number for number, robot in enumerate(parsed, start=1)}
    for event in checked_events:
        if event.t < 0:
            raise ScenarioError(f"{source}: event time t={event.t} is negative")
        for cell in event.cells:
            if not in_bounds(array.shape, cell):
                raise ScenarioError(
                    f"{source}: event at t={event.t} blocks {list(cell)}, out of bounds for a {height}x{width} map"
                )
            if cell in goals:
                raise ScenarioError(f"{source}: event at t={event.t} blocks robot {goals[cell]} goal {list(cell)}")
    return Scenario(
        name=str(name),
        grid=array,
        robots=parsed,
        cell_size_m=float(cell_size_m),
        events=checked_events,
        source=source,
        map_name=str(map_name),
    )


def bundled_scenarios() -> list[str]:
    """Names of the scenarios shipped with the package."""
    return sorted(path.stem for path in BUNDLED_DIR.glob("*.yaml"))


def load_scenario(path: str | Path, num_robots: int | None = None) -> Scenario:
    """Load a scenario from a bundled name (``paper3``), a YAML file, or a MovingAI ``.scen`` file.

    :param path: a bundled scenario name (see :func:`bundled_scenarios`), a file path, or a path
        inside the bundled scenarios folder (``movingai/room-32-32-4-even-1.scen``: the MovingAI
        maps and scenario files shipped with the package). A ``.scen`` file takes its map from
        the ``.map`` file it names, in its own folder.
    :param num_robots: for ``.scen`` files (and YAML files with ``scen_file``): how many of its
        agents to take, from the first; overrides the YAML's ``num_robots``.
    """
    text_path = str(path)
    candidate = Path(text_path)
    if candidate.suffix == "" and text_path in bundled_scenarios():
        candidate = BUNDLED_DIR / f"{text_path}.yaml"
    elif not candidate.exists() and not candidate.is_absolute() and (BUNDLED_DIR / candidate).is_file():
        candidate = BUNDLED_DIR / candidate  # a bundled file, e.g. movingai/room-32-32-4-even-2.scen
    elif not candidate.exists() and candidate.suffix == "":
        raise ScenarioError(
            f"{text_path}: no such file, and not a bundled scenario (bundled: {', '.join(bundled_scenarios())})"
        )
    suffix = candidate.suffix.lower()
    if suffix in (".yaml", ".yml"):
        return _load_yaml(candidate, num_robots)
    if suffix == ".scen":
        if num_robots is None:
            raise ScenarioError(f"{candidate}: loading a .scen file needs num_robots (how many of its agents)")
        return _load_scen(candidate, num_robots)
    if suffix == ".map":
        raise ScenarioError(f"{candidate}: a .map file has no robots; load its .scen file or a YAML with map_file")
    raise ScenarioError(f"{candidate}: unknown scenario file type {suffix!r} (expected .yaml, .yml or .scen)")


def _load_yaml(path: Path, num_robots: int | None) -> Scenario:
    source = str(path)
    try:
        data = yaml.safe_load(read_text(path))
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise ScenarioError(f"{source}: malformed YAML{where}: {getattr(error, 'problem', error)}") from None
    if not isinstance(data, dict):
        raise ScenarioError(f"{source}: a scenario file must be a YAML mapping, got {type(data).__name__}")
    known = {"name", "map_name", "cell_size_m", "map", "map_file", "robots", "scen_file", "num_robots", "events"}
    unknown = sorted(set(map(str, data)) - known)
    if unknown:
        raise ScenarioError(f"{source}: unknown key(s) {', '.join(unknown)} (known: {', '.join(sorted(known))})")
    name = data.get("name", path.stem)

    if ("map" in data) == ("map_file" in data):
        raise ScenarioError(f"{source}: give exactly one of 'map' and 'map_file'")
    if "map" in data:
        grid = _parse_yaml_map(data["map"], source)
        map_name = str(name)
    else:
        map_path = path.parent / str(data["map_file"])
        grid = parse_map(read_text(map_path), str(map_path))
        map_name = map_path.stem

    if ("robots" in data) == ("scen_file" in data):
        raise ScenarioError(f"{source}: give exactly one of 'robots' and 'scen_file'")
    if "robots" in data:
        robots = _parse_yaml_robots(data["robots"], source)
    else:
        count = num_robots if num_robots is not None else data.get("num_robots")
        if not isinstance(count, int) or isinstance(count, bool):
            raise ScenarioError(f"{source}: 'scen_file' needs an integer 'num_robots'")
        scen_path = path.parent / str(data["scen_file"])
        robots = _scen_robots(scen_path, parse_scen(read_text(scen_path), str(scen_path)), count, grid)

    events = _parse_yaml_events(data.get("events") or [], source)
    return make_scenario(
        grid,
        robots,
        name=name,
        cell_size_m=_cell_size(data, source),
        events=events,
        source=source,
        map_name=str(data.get("map_name") or map_name),
    )


def scenario_from_dict(data: object, source: str = "<memory>") -> Scenario:
    """The inverse of :meth:`Scenario.to_dict` (an inline map and robots, as in ``result.json``)."""
    if not isinstance(data, dict) or not {"map", "robots"} <= set(data):
        raise ScenarioError(f"{source}: a scenario needs 'map' and 'robots'")
    return make_scenario(
        _parse_yaml_map(data["map"], source),
        _parse_yaml_robots(data["robots"], source),
        name=str(data.get("name", "scenario")),
        cell_size_m=_cell_size(data, source),
        events=_parse_yaml_events(data.get("events") or [], source),
        source=source,
        map_name=str(data.get("map_name", "")),
    )


def _cell_size(data: dict, source: str) -> float:
    cell_size = data.get("cell_size_m", DEFAULT_CELL_SIZE_M)
    if not isinstance(cell_size, (int, float)) or isinstance(cell_size, bool):
        raise ScenarioError(f"{source}: cell_size_m must be a number, got {cell_size!r}")
    return float(cell_size)


def _load_scen(path: Path, num_robots: int) -> Scenario:
    agents = parse_scen(read_text(path), str(path))
    if not agents:
        raise ScenarioError(f"{path}: the scenario has no agents")
    map_path = path.parent / agents[0].map_name
    grid = parse_map(read_text(map_path), str(map_path))
    robots = _scen_robots(path, agents, num_robots, grid)
    return make_scenario(grid, robots, name=path.stem, source=str(path), map_name=map_path.stem)


def _scen_robots(path: Path, agents: list[MovingAIAgent], count: int, grid: np.ndarray) -> list[Robot]:
    if count < 1:
        raise ScenarioError(f"{path}: num_robots must be at least 1, got {count}")
    if count > len(agents):
        raise ScenarioError(f"{path}: num_robots is {count} but the file has only {len(agents)} agents")
    height, width = grid.shape
    robots = []
    for agent in agents[:count]:
        if (agent.height, agent.width) != (height, width):
            raise ScenarioError(
                f"{path}: line {agent.line}: agent map size {agent.height}x{agent.width} "
                f"does not fit the {height}x{width} map"
            )
        robots.append(Robot(agent.start, agent.goal))
    return robots


def _parse_yaml_map(value: object, source: str) -> np.ndarray:
    if isinstance(value, str):
        rows = [row.strip() for row in value.strip("\n").splitlines()]
    elif isinstance(value, list) and all(isinstance(row, str) for row in value):
        rows = [row.strip() for row in value]
    else:
        raise ScenarioError(f"{source}: 'map' must be a block of rows or a list of row strings")
    rows = [row for row in rows if row]
    if not rows:
        raise ScenarioError(f"{source}: 'map' is empty")
    width = len(rows[0])
    for index, row in enumerate(rows):
        if len(row) != width:
            raise ScenarioError(f"{source}: map row {index} has {len(row)} cells, row 0 has {width}")
    grid = np.zeros((len(rows), width), dtype=bool)
    for r, row in enumerate(rows):
        for c, char in enumerate(row):
            if char in YAML_OBSTACLE:
                grid[r, c] = True
            elif char not in YAML_FREE:
                raise ScenarioError(f"{source}: unknown map character {char!r} at cell [{r}, {c}]")
    return grid


def _parse_yaml_robots(value: object, source: str) -> list[Robot]:
    if not isinstance(value, list):
        raise ScenarioError(f"{source}: 'robots' must be a list of {{start, goal}} entries")
    robots = []
    for number, entry in enumerate(value, start=1):
        if not isinstance(entry, dict) or set(entry) != {"start", "goal"}:
            raise ScenarioError(f"{source}: robot {number} must be a mapping with exactly 'start' and 'goal'")
        cells = []
        for role in ("start", "goal"):
            try:
                cells.append(_cell(entry[role]))
            except ValueError:
                raise ScenarioError(
                    f"{source}: robot {number} {role} must be [row, col] integers, got {entry[role]!r}"
                ) from None
        robots.append(Robot(*cells))
    return robots


def _parse_yaml_events(value: object, source: str) -> list[ObstacleEvent]:
    if not isinstance(value, list):
        raise ScenarioError(f"{source}: 'events' must be a list of {{t, block}} entries")
    events = []
    for number, entry in enumerate(value, start=1):
        if not isinstance(entry, dict) or set(entry) != {"t", "block"}:
            raise ScenarioError(f"{source}: event {number} must be a mapping with exactly 't' and 'block'")
        t = entry["t"]
        if not isinstance(t, int) or isinstance(t, bool):
            raise ScenarioError(f"{source}: event {number} time t must be an integer, got {t!r}")
        block = entry["block"]
        if not isinstance(block, list) or not block:
            raise ScenarioError(f"{source}: event {number} 'block' must be a non-empty list of [row, col]")
        try:
            cells = tuple(_cell(cell) for cell in block)
        except ValueError:
            raise ScenarioError(f"{source}: event {number} 'block' must hold [row, col] integer pairs") from None
        events.append(ObstacleEvent(t, cells))
    return events


def _cell(value: object) -> Cell:
    """``[row, col]`` of integers as a tuple; anything else raises ``ValueError``."""
    if not isinstance(value, (list, tuple, np.ndarray)) or len(value) != 2:
        raise ValueError(f"a cell is [row, col], got {value!r}")
    row, col = value
    for item in (row, col):
        if isinstance(item, bool) or not isinstance(item, (int, np.integer)):
            raise ValueError(f"a cell is [row, col] of integers, got {value!r}")
    return int(row), int(col)
