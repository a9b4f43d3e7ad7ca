"""One row per run or window, as the benchmarks commit them under ``data/``: a CSV of dicts."""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path


def write_rows(path: Path, rows: Sequence[dict]) -> None:
    """``rows`` (dicts with the same keys) as a CSV at ``path``, its folder made if need be."""
    if not rows:
        raise ValueError(f"no rows to write to {path}")
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
