"""``report.html``: one self-contained page with the tables, the figures and a link to every run.

Figures are embedded as base64 PNG, so the page can be mailed or opened from anywhere; run links
are relative to the page, so it keeps working when the sweep directory moves with it. The markup is
well-formed XML (every element closed, every attribute quoted, text escaped), which a test
checks with a strict parser.
"""

from __future__ import annotations

import base64
import os
from html import escape
from pathlib import Path

from dcte_sb3.reports.runs import RunSet
from dcte_sb3.reports.tables import HEADER, markdown_row

STYLE = """
body { font-family: sans-serif; margin: 2em; color: #222; }
table { border-collapse: collapse; margin-bottom: 1.5em; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: right; }
th { background: #f0f0f0; }
td:first-child, th:first-child { text-align: left; }
.solved { color: #1a7f37; } .failed, .crashed, .timed_out { color: #b42318; }
img { max-width: 100%; border: 1px solid #ddd; margin: 0.5em 0; }
"""


def _cells(markdown_line: str) -> list[str]:
    return [cell.strip() for cell in markdown_line.strip().strip("|").split("|")]


def _table(header: list[str], body: list[list[str]]) -> list[str]:
    lines = ["<table>", "<tr>" + "".join(f"<th>{escape(cell)}</th>" for cell in header) + "</tr>"]
    for cells in body:
        lines.append("<tr>" + "".join(f"<td>{cell}</td>" for cell in cells) + "</tr>")
    lines.append("</table>")
    return lines


def _image(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return f'<img src="data:image/png;base64,{data}" alt="{escape(path.stem)}"/>'


def write_html(run_set: RunSet, rows: list[dict], figures: list[Path], path: Path, summary: str) -> Path:
    """Write the page to ``path``; ``summary`` is the line about runs found and launched."""
    out = path.parent
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en">',
        '<head><meta charset="utf-8"/><title>dcte-report</title>',
        f"<style>{STYLE}</style></head>",
        "<body>",
        "<h1>dcte-report</h1>",
        f"<p>{escape(summary)}</p>",
    ]
    for figure in figures:
        parts.append(f"<h2>{escape(figure.stem.replace('_', ' '))}</h2>")
        parts.append(_image(figure))
    header = _cells(HEADER)
    for section in dict.fromkeys(row["section"] for row in rows):
        parts.append(f"<h2>{escape(str(section))}</h2>")
        body = [[escape(cell) for cell in _cells(markdown_row(row))] for row in rows if row["section"] == section]
        parts += _table(header, body)
    parts.append("<h2>runs</h2>")
    body = []
    for run in sorted(run_set.runs, key=lambda r: (r.map, r.scenario, r.robots or 0, r.pipeline, r.seed or 0)):
        link = Path(os.path.relpath(run.directory.resolve(), out.resolve())).as_posix()
        cost = "-" if run.sum_of_costs is None else str(run.sum_of_costs)
        wall = "-" if run.wall_time_s is None else f"{run.wall_time_s:.2f}"
        body.append(
            [
                f'<a href="{escape(link, quote=True)}/">{escape(run.directory.name)}</a>',
                escape(run.scenario),
                escape(str(run.robots)),
                escape(run.pipeline),
                escape(run.executor),
                escape(str(run.seed)),
                f'<span class="{run.status}">{escape(run.status.replace("_", " "))}</span>',
                cost,
                wall,
            ]
        )
    parts += _table(["run", "scenario", "robots", "pipeline", "executor", "seed", "outcome", "SoC", "wall s"], body)
    parts += ["</body>", "</html>", ""]
    path.write_text("\n".join(parts), encoding="utf-8")
    return path
