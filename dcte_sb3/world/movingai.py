"""Readers for the MovingAI benchmark formats (Sturtevant 2012; Stern et al. 2019).

``.map``: a header ``type octile`` / ``height H`` / ``width W`` / ``map`` and then H rows of W
characters; ``.`` ``G`` ``S`` are passable, ``@`` ``O`` ``T`` ``W`` blocked.
``.scen``: ``version 1`` and then one agent per line with 9 tab-separated fields: bucket, map file,
map width, map height, start x, start y, goal x, goal y, optimal length; x is the column, y the row.
Every malformed input raises :class:`~dcte_sb3.world.scenario.ScenarioError` naming file and line.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dcte_sb3.world.errors import ScenarioError
from dcte_sb3.world.grid import Cell

PASSABLE = frozenset(".GS")
BLOCKED = frozenset("@OTW")


@dataclass(frozen=True)
class MovingAIAgent:
    """One line of a ``.scen`` file, converted to (row, col) cells."""

    map_name: str
    width: int
    height: int
    start: Cell
    goal: Cell
    line: int


def read_text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as error:
        raise ScenarioError(f"{path}: cannot be read ({error.__class__.__name__}: {error})") from None


def parse_map(text: str, source: str) -> np.ndarray:
    """Parse the text of a MovingAI ``.map`` file into a bool grid (True = obstacle)."""
    lines = text.splitlines()
    header: dict[str, str] = {}
    for number, line in enumerate(lines[:4], start=1):
        key, _, value = line.strip().partition(" ")
        header[key] = value.strip()
        if key not in ("type", "height", "width", "map"):
            raise ScenarioError(
                f"{source}: line {number}: expected the MovingAI header "
                f"'type', 'height', 'width', 'map', got {line.strip()!r}"
            )
    if list(header) != ["type", "height", "width", "map"]:
        raise ScenarioError(f"{source}: the MovingAI header must be 'type', 'height', 'width', 'map' in that order")
    try:
        height, width = int(header["height"]), int(header["width"])
    except ValueError:
        raise ScenarioError(f"{source}: height and width must be integers") from None
    if height <= 0 or width <= 0:
        raise ScenarioError(f"{source}: height and width must be positive, got {height}x{width}")
    rows = [line.rstrip("\r\n") for line in lines[4:] if line.strip()]
    if len(rows) != height:
        raise ScenarioError(f"{source}: header says height {height} but the map has {len(rows)} rows")
    grid = np.zeros((height, width), dtype=bool)
    for row_index, row in enumerate(rows):
        if len(row) != width:
            raise ScenarioError(f"{source}: map row {row_index} has {len(row)} characters, header says width {width}")
        for col_index, char in enumerate(row):
            if char in BLOCKED:
                grid[row_index, col_index] = True
            elif char not in PASSABLE:
                raise ScenarioError(f"{source}: unknown map character {char!r} at cell [{row_index}, {col_index}]")
    return grid


def parse_scen(text: str, source: str) -> list[MovingAIAgent]:
    """Parse the text of a MovingAI ``.scen`` file."""
    lines = text.splitlines()
    if not lines or not lines[0].strip().lower().startswith("version"):
        raise ScenarioError(f"{source}: line 1: a MovingAI scenario starts with 'version 1'")
    agents = []
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        fields = line.split("\t") if "\t" in line else line.split()
        if len(fields) != 9:
            raise ScenarioError(f"{source}: line {number}: expected 9 fields, got {len(fields)}")
        try:
            width, height, sx, sy, gx, gy = (int(field) for field in fields[2:8])
            float(fields[8])
        except ValueError:
            raise ScenarioError(f"{source}: line {number}: map size and coordinates must be integers") from None
        agents.append(
            MovingAIAgent(
                map_name=fields[1].strip(), width=width, height=height, start=(sy, sx), goal=(gy, gx), line=number
            )
        )
    return agents
