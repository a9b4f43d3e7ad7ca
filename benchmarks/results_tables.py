"""The tables of benchmarks/RESULTS.md, made again from the per-run CSVs under benchmarks/data/.

Each table of the results page is ``dcte-report``'s table of one sitting's runs; the sitting's
``runs.csv`` is committed as ``benchmarks/data/<table>.csv``. This script prints the table of a
CSV, so that a reader can check every count and median of the page against its runs
(``tests/test_results_page.py`` does so for every CSV):

    python benchmarks/results_tables.py benchmarks/data/2026-12-24-paper3.csv [--by scenario|robots]
    python benchmarks/results_tables.py --failures benchmarks/data/2026-12-24-movingai_maze.csv
    python benchmarks/results_tables.py --paired benchmarks/data/2026-12-24-paper3.csv
    python benchmarks/results_tables.py --check   # every CSV's table is on the page, as printed

``--paired`` gives the joint DQN's wall time over DCTE's seed by seed, under each stop rule
(``dcte+search`` against ``joint_dqn+search``, ``dcte_unassisted`` against ``joint_dqn``): the
median and range of the per-seed ratios, and the ratio of the medians beside it.
``--failures`` counts the unsolved runs by map, robots, pipeline and the run's own sentence for
why (``runs.csv``'s ``failure``; a run that timed out says so), the reasons the page gives.
"""

from __future__ import annotations

import argparse
import statistics
import sys
from collections import Counter
from pathlib import Path

from dcte_sb3.reports.runs import ReportInputError, read_runs_csv
from dcte_sb3.reports.tables import markdown, summarise

HERE = Path(__file__).resolve().parent
DATA = HERE / "data"
PAGE = HERE / "RESULTS.md"
#: How each CSV's table is grouped on the page: by map, unless its name says by scenario.
BY_SCENARIO = ("paper3",)


def grouping(csv_path: Path) -> str:
    return "scenario" if any(word in csv_path.stem for word in BY_SCENARIO) else "robots"


def table(csv_path: Path, by: str | None = None) -> str:
    """The markdown table of the runs in ``csv_path``, as dcte-report prints it."""
    return markdown(summarise(read_runs_csv(csv_path), by=by or grouping(csv_path))).strip()


def failures(csv_path: Path) -> str:
    """A markdown table of the unsolved runs of ``csv_path``, counted by map, robots, pipeline and
    reason, in that order; ``""`` if every run solved."""
    counts = Counter(
        (run.map, run.robots, run.pipeline, run.failure or run.status.replace("_", " "))
        for run in read_runs_csv(csv_path)
        if not run.success
    )
    if not counts:
        return ""
    rows = ["| map | robots | pipeline | runs | why |", "|---|---|---|---|---|"]
    for (map_name, robots, pipeline, why), runs in sorted(counts.items(), key=lambda item: (*item[0][:3], -item[1])):
        rows.append(f"| {map_name} | {robots} | {pipeline} | {runs} | {why.replace('|', '/')} |")
    return "\n".join(rows)


#: DCTE and the joint DQN under the same stop rule, as dcte-report pairs them
STOP_RULE_PAIRS = (
    ("dcte+search", "joint_dqn+search", "stopped at a known optimum"),
    ("dcte_unassisted", "joint_dqn", "unassisted"),
    # the resolver's trainings stop as dcte_unassisted's do; it learned from a search offline
    ("dcte_resolver", "joint_dqn", "unassisted, stage 3 by the pretrained resolver"),
)


def paired(csv_path: Path) -> str:
    """A markdown table of the joint DQN's wall time over DCTE's, per seed on the same scenario
    and robots, for each stop rule; both runs of a seed must have solved to count."""
    runs = read_runs_csv(csv_path)
    times = {(run.scenario, run.robots, run.pipeline, run.seed): run.wall_time_s for run in runs if run.success}
    rows = ["| stop rule | DCTE | joint DQN | seeds | per-seed ratio median [min, max] | ratio of medians |"]
    rows.append("|---|---|---|---|---|---|")
    for dcte, joint, rule in STOP_RULE_PAIRS:
        keys = [key for key in times if key[2] == dcte and (key[0], key[1], joint, key[3]) in times]
        if not keys:
            continue
        ratios = [times[(k[0], k[1], joint, k[3])] / times[k] for k in keys]
        medians = statistics.median(times[(k[0], k[1], joint, k[3])] for k in keys) / statistics.median(
            times[k] for k in keys
        )
        rows.append(
            f"| {rule} | {dcte} | {joint} | {len(keys)} | {statistics.median(ratios):.2f} "
            f"[{min(ratios):.2f}, {max(ratios):.2f}] | {medians:.2f} |"
        )
    return "\n".join(rows) if len(rows) > 2 else ""


def missing_tables(page: Path = PAGE, data: Path = DATA) -> list[str]:
    """The CSVs whose table, or paired speed-ups where it has both DCTE and the joint DQN, are
    not on ``page`` as this script prints them."""
    text = page.read_text()
    return [
        csv_path.name
        for csv_path in sorted(data.glob("*.csv"))
        if table(csv_path) not in text or paired(csv_path) not in text
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("csv", nargs="?", type=Path, help="a runs.csv (default with --check: every one in data/)")
    parser.add_argument("--by", choices=("scenario", "robots"), default=None)
    parser.add_argument("--failures", action="store_true", help="the unsolved runs of the CSV, by reason")
    parser.add_argument("--paired", action="store_true", help="joint DQN over DCTE wall time, seed by seed")
    parser.add_argument("--check", action="store_true", help="check that RESULTS.md holds every CSV's table")
    args = parser.parse_args(argv)
    try:
        if args.check:
            missing = missing_tables()
            for name in missing:
                print(f"results_tables.py: the table of {name} is not on {PAGE.name} as printed", file=sys.stderr)
            return 1 if missing else 0
        if args.csv is None:
            parser.error("give a runs.csv, or --check")
        if args.paired:
            print(paired(args.csv) or "no seed has both a DCTE and a joint DQN run that solved")
        elif args.failures:
            print(failures(args.csv) or "every run solved")
        else:
            print(table(args.csv, args.by))
    except ReportInputError as error:
        print(f"results_tables.py: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
