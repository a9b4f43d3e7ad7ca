"""``dcte-report DIR...``: compare pipelines over the runs under some directories (sweeps).

    dcte-report runs/multirun/2026-12-12_10-00-00-000000 [--out report_dir] [--by robots]

Prints how many runs it found against how many the sweeps launched, then one Markdown table per
section (a scenario, or with ``--by robots`` a map), robot counts in numeric order: a row per
pipeline label (``dcte``, ``dcte[replan=prioritized]``, ...) and executor with its runs, success
rate and outcomes (solved, failed, timed out, refused, crashed, interrupted), wall time and env
steps, sum of costs against the optimum (share at the optimum, median and worst ratio) and the
lower bound, how many times faster than the joint DQN DCTE is, and the tracker's contacts.
A crashed job that left only ``error.txt`` counts as a crashed run.

Writes into ``--out`` (default: the first directory): ``report.csv`` (the rows), ``runs.csv``
(one row per run), ``report.png`` (wall time per pipeline), for runs over several robot counts
``success_rate.png`` and ``runtime.png`` (one panel per map, the time limit drawn), and
``report.html``, one self-contained page with all of it and a link to every run's directory.
Exit status 0, or 2 for bad input (no results, or a file that is not one).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from dcte_sb3.cli.status import EXIT_BAD_INPUT, EXIT_SUCCESS, quiet_on_broken_pipe
from dcte_sb3.reports.figures import WALL_TIME_FIGURE, is_ladder, plot_ladder, plot_wall_times
from dcte_sb3.reports.html import write_html
from dcte_sb3.reports.runs import ReportInputError, RunSet, load_runs
from dcte_sb3.reports.tables import RUN_COLUMNS, markdown, run_rows, summarise, write_csv


def found_line(run_set: RunSet) -> str:
    """``found 40 runs (2 crashed before writing result.json) of 42 launched``."""
    found = len(run_set.runs)
    text = f"found {found} run{'s' if found != 1 else ''}"
    if run_set.without_result:
        text += f" ({run_set.without_result} crashed before writing result.json)"
    if run_set.launched is not None:
        text += f" of {run_set.launched} launched"
        if run_set.launched > found:
            text += f": {run_set.launched - found} left no trace"
    return text


def write_report(run_set: RunSet, by: str, out: Path) -> list[Path]:
    """Every file of the report into ``out``; returns the paths written."""
    out.mkdir(parents=True, exist_ok=True)
    rows = summarise(run_set.runs, by=by)
    written = [out / "report.csv", out / "runs.csv"]
    write_csv(rows, written[0])
    write_csv(run_rows(run_set.runs, relative_to=out), written[1], RUN_COLUMNS)
    figures = [plot_wall_times(run_set.runs, out / WALL_TIME_FIGURE)]
    if is_ladder(run_set.runs):
        figures = [*plot_ladder(run_set.runs, out), *figures]
    written += figures
    written.append(write_html(run_set, rows, figures, out / "report.html", found_line(run_set)))
    return written


@quiet_on_broken_pipe
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="dcte-report", description=__doc__.splitlines()[0])
    parser.add_argument("directories", nargs="+", type=Path, help="directories holding result.json files")
    parser.add_argument("--out", type=Path, default=None, help="where the report's files go")
    parser.add_argument(
        "--by", choices=["scenario", "robots"], default="scenario", help="a table per scenario, or per map"
    )
    args = parser.parse_args(argv)
    try:
        run_set = load_runs(args.directories)
    except ReportInputError as error:
        print(f"dcte-report: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(found_line(run_set) + "\n")
    print(markdown(summarise(run_set.runs, by=args.by)))
    written = write_report(run_set, args.by, args.out or args.directories[0])
    print("wrote " + ", ".join(str(path) for path in written))
    return EXIT_SUCCESS


if __name__ == "__main__":
    sys.exit(main())
