"""Finished stage outputs, kept in the run directory so ``dcte-run resume=<run dir>`` can skip them.

Each entry is one small JSON file under ``<run dir>/cache/``, written atomically the moment its
stage (or, in stage 1, its robot) finishes, so an interrupted run keeps everything it finished.
Keys carry a digest of the stage's inputs (grid, cells, seed, agent config), and stages are
deterministic for given inputs, so a resumed run that reads an entry gets the same plan as one
that never stopped.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dcte_sb3.plans.plan import CollisionArea, StageReport, as_path
from dcte_sb3.plans.plan import Path as CellPath

CACHE_DIR = "cache"


@dataclass(frozen=True)
class StageCache:
    directory: Path

    def _file(self, key: str) -> Path:
        return self.directory / f"{key}.json"

    def load(self, key: str) -> dict | None:
        """The entry stored under ``key``, or ``None``; a damaged entry counts as missing."""
        try:
            return json.loads(self._file(key).read_text())
        except (OSError, ValueError):
            return None

    def store(self, key: str, value: dict) -> None:
        self.directory.mkdir(parents=True, exist_ok=True)
        target = self._file(key)
        partial = target.with_suffix(".json.partial")
        partial.write_text(json.dumps(value))
        os.replace(partial, target)

    def __len__(self) -> int:
        return len(list(self.directory.glob("*.json"))) if self.directory.is_dir() else 0


def input_digest(*parts: Any) -> str:
    """A short fingerprint of a stage's inputs, so an entry is only reused for the same inputs."""
    hasher = hashlib.sha256()
    for part in parts:
        hasher.update(part.tobytes() if isinstance(part, np.ndarray) else repr(part).encode())
        hasher.update(b"\0")
    return hasher.hexdigest()[:12]


def describe_callable(function: Callable) -> str:
    """A stage callable as stable text (``repr`` of a partial holds a memory address)."""
    if isinstance(function, functools.partial):
        return f"{describe_callable(function.func)}{function.args!r}{sorted(function.keywords.items())!r}"
    return f"{getattr(function, '__module__', '')}.{getattr(function, '__qualname__', type(function).__name__)}"


def encode_report(report: StageReport) -> dict:
    return {
        "name": report.name,
        "wall_time_s": report.wall_time_s,
        "env_steps": report.env_steps,
        "success": report.success,
        "details": report.details,
    }


def decode_report(entry: dict) -> StageReport:
    details = dict(entry["details"]) | {"resumed": True}
    return StageReport(entry["name"], float(entry["wall_time_s"]), int(entry["env_steps"]), entry["success"], details)


def encode_path(path: CellPath | None) -> list | None:
    return None if path is None else [list(cell) for cell in path]


def decode_path(cells: Any) -> CellPath | None:
    return None if cells is None else as_path(cells)


def encode_area(area: CollisionArea) -> dict:
    return {
        "robots": list(area.robots),
        "rows": list(area.rows),
        "cols": list(area.cols),
        "t_start": area.t_start,
        "t_end": area.t_end,
        "conflict_cells": [list(cell) for cell in area.conflict_cells],
        "ends": list(area.ends),
    }


def decode_area(entry: dict) -> CollisionArea:
    return CollisionArea(
        robots=tuple(entry["robots"]),
        rows=tuple(entry["rows"]),
        cols=tuple(entry["cols"]),
        t_start=int(entry["t_start"]),
        t_end=int(entry["t_end"]),
        conflict_cells=as_path(entry["conflict_cells"]),
        ends=tuple(int(end) for end in entry.get("ends", ())),
    )
