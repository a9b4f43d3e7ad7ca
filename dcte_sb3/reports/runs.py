"""The runs a report is made of: every job directory under some directories, finished or not.

A job that wrote ``result.json`` is read from it. A job directory with ``error.txt`` and no
``result.json`` (a crash before the run could record one) still counts, as a crashed run, read
from its Hydra config snapshot: a success rate must never lose its failures. Sweeps leave a
``multirun.yaml`` from which :func:`launched_jobs` tells how many jobs were launched, so a report
can say when runs are missing altogether.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path

from omegaconf import OmegaConf

from dcte_sb3.reports.labels import run_label, run_variant

RESULT_FILE = "result.json"
ERROR_FILE = "error.txt"
REQUIRED = ("scenario", "pipeline", "seed", "success", "sum_of_costs", "wall_time_s", "env_steps")
#: How a run ended, in the order tables list them.
STATUSES = ("solved", "failed", "timed_out", "refused", "crashed", "interrupted")


class ReportInputError(Exception):
    """A directory or file the report cannot use; the message is the line shown."""


@dataclass(frozen=True)
class RunRecord:
    """One job's outcome, as the report's tables, figures and ``runs.csv`` use it.

    ``pipeline`` is the run's label (``dcte[replan=prioritized]``): variants stay apart.
    """

    directory: Path
    scenario: str
    map: str
    robots: int | None
    pipeline: str
    executor: str
    seed: int | None
    status: str
    sum_of_costs: int | None
    optimal_sum_of_costs: int | None
    lower_bound: int | None
    wall_time_s: float | None
    env_steps: int
    time_limit_s: float | None = None
    contacts: int | None = None
    #: the run's processes together (``dcte_sb3.memory``); ``None`` for runs that did not measure it
    peak_memory_mb: float | None = None
    #: the run's own sentence for why it did not solve (``result.json``'s ``failure``)
    failure: str | None = None

    @property
    def success(self) -> bool:
        return self.status == "solved"

    @property
    def timed_out(self) -> bool:
        return self.status == "timed_out"

    @property
    def cost_ratio(self) -> float | None:
        """Sum of costs over the optimum, for solved runs whose optimum is known."""
        if not self.success or not self.optimal_sum_of_costs:
            return None
        return self.sum_of_costs / self.optimal_sum_of_costs

    @property
    def lower_bound_ratio(self) -> float | None:
        if not self.success or not self.lower_bound:
            return None
        return self.sum_of_costs / self.lower_bound


@dataclass(frozen=True)
class RunSet:
    """The runs found, and how many jobs the sweeps among them launched (``None``: unknown)."""

    runs: list[RunRecord]
    launched: int | None

    @property
    def without_result(self) -> int:
        return sum(1 for run in self.runs if not (run.directory / RESULT_FILE).is_file())


def load_runs(directories: list[Path]) -> RunSet:
    runs: list[RunRecord] = []
    launched: int | None = 0
    for directory in directories:
        if not directory.is_dir():
            raise ReportInputError(f"{directory}: not a directory")
        for path in sorted(directory.rglob(RESULT_FILE)):
            runs.append(read_result(path))
        for error in sorted(directory.rglob(ERROR_FILE)):
            if not (error.parent / RESULT_FILE).is_file():
                runs.append(read_crashed_job(error.parent))
        sweeps = sorted(directory.rglob("multirun.yaml"))
        counts = [launched_jobs(sweep) for sweep in sweeps]
        launched = None if launched is None or None in counts or not sweeps else launched + sum(counts)
    if not runs:
        raise ReportInputError(f"no result.json under {', '.join(map(str, directories))}")
    return RunSet(runs, launched)


def _status(data: dict) -> str:
    if data["success"]:
        return "solved"
    for key, status in (("refused", "refused"), ("timed_out", "timed_out"), ("interrupted", "interrupted")):
        if data.get(key):
            return status
    return "crashed" if data.get("error") else "failed"


def read_result(path: Path) -> RunRecord:
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ReportInputError(f"{path}: not a readable JSON file ({error.__class__.__name__})") from None
    missing = [key for key in REQUIRED if not isinstance(data, dict) or key not in data]
    if missing:
        raise ReportInputError(f"{path}: not a dcte-run result (missing {', '.join(missing)})")
    scenario = data["scenario"]
    if not isinstance(scenario, dict) or "name" not in scenario or "robots" not in scenario:
        raise ReportInputError(f"{path}: not a dcte-run result (scenario has no name or robots)")
    status = _status(data)
    return RunRecord(
        directory=path.parent,
        scenario=str(scenario["name"]),
        map=str(scenario.get("map_name") or scenario["name"]),
        robots=len(scenario["robots"]),
        pipeline=str(data.get("label") or data["pipeline"]),
        seed=int(data["seed"]),
        status=status,
        sum_of_costs=data["sum_of_costs"] if status == "solved" else None,
        optimal_sum_of_costs=data.get("optimal_sum_of_costs"),
        lower_bound=data.get("lower_bound"),
        wall_time_s=float(data["wall_time_s"]),
        env_steps=int(data["env_steps"]),
        time_limit_s=data.get("time_limit_s"),
        peak_memory_mb=data.get("peak_memory_mb"),
        failure=data.get("failure") or None,
        **_execution(data.get("stages")),
    )


def _execution(stages: object) -> dict:
    """Which executor ran the plan and, for the pybullet tracker, how many contacts it saw."""
    executions = [s for s in stages or [] if isinstance(s, dict) and s.get("name") == "execution"]
    if not executions:
        return {"executor": "grid"}
    contacts = 0
    tracked = False
    for execution in executions:
        track = execution.get("track")
        if isinstance(track, dict):
            tracked = True
            contacts = int(track.get("robot_robot_contacts", 0)) + int(track.get("robot_obstacle_contacts", 0))
    return {"executor": str(executions[-1].get("executor", "grid")), "contacts": contacts if tracked else None}


def read_crashed_job(job: Path) -> RunRecord:
    """A job that crashed before writing ``result.json``, described from its config snapshot."""
    snapshot = job / ".hydra"
    config = OmegaConf.load(snapshot / "config.yaml") if (snapshot / "config.yaml").is_file() else OmegaConf.create()
    hydra = OmegaConf.load(snapshot / "hydra.yaml").hydra if (snapshot / "hydra.yaml").is_file() else None
    scenario = config.get("scenario") or {}
    pipeline = str((config.get("pipeline") or {}).get("name", "unknown"))
    if hydra is not None:
        choices = OmegaConf.to_container(hydra.runtime.choices)
        pipeline = run_label(pipeline, run_variant(pipeline, choices, list(hydra.overrides.task)))
    name = Path(str(scenario.get("path"))).stem if scenario.get("path") is not None else str(scenario.get("name"))
    robots = scenario.get("num_robots")
    return RunRecord(
        directory=job,
        scenario=name,
        map=name,
        robots=int(robots) if isinstance(robots, int) else None,
        pipeline=pipeline,
        executor=str((config.get("tracker") or {}).get("name", "grid")),
        seed=config.get("seed"),
        status="crashed",
        sum_of_costs=None,
        optimal_sum_of_costs=None,
        lower_bound=None,
        wall_time_s=None,
        env_steps=0,
        time_limit_s=config.get("time_limit_s"),
    )


def launched_jobs(multirun_yaml: Path) -> int | None:
    """How many jobs the sweep of ``multirun.yaml`` launched: the product of its sweep lists, as
    Hydra's basic sweeper forms it from ``hydra.sweeper.params`` and the command line. ``None``
    for other sweepers, or a sweep that cannot be parsed here."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import HydraException

    try:
        hydra = OmegaConf.load(multirun_yaml).hydra
        if not str(hydra.sweeper._target_).endswith("BasicSweeper"):
            return None
        params = [f"{key}={value}" for key, value in (hydra.sweeper.params or {}).items()]
        overrides = OverridesParser.create().parse_overrides(params + list(hydra.overrides.task))
        return len(BasicSweeper.split_arguments(overrides, None)[0])
    except (HydraException, OSError, ValueError, AttributeError, KeyError):
        return None


def read_runs_csv(path: Path) -> list[RunRecord]:
    """The runs of a ``runs.csv`` that ``dcte-report`` wrote, as records the tables take: a
    committed CSV gives back the tables made from its runs (``benchmarks/results_tables.py``)."""

    def number(value: str, kind=float):
        return None if value in ("", "None") else kind(value)

    try:
        with Path(path).open(newline="") as handle:
            rows = list(csv.DictReader(handle))
        return [
            RunRecord(
                directory=Path(row["run_dir"]),
                scenario=row["scenario"],
                map=row["map"],
                robots=number(row["robots"], int),
                pipeline=row["pipeline"],
                executor=row["executor"],
                seed=number(row["seed"], int),
                status=row["status"],
                sum_of_costs=number(row["sum_of_costs"], int),
                optimal_sum_of_costs=number(row["optimal_sum_of_costs"], int),
                lower_bound=number(row["lower_bound"], int),
                wall_time_s=number(row["wall_time_s"]),
                env_steps=int(row["env_steps"]),
                time_limit_s=number(row.get("time_limit_s", "")),
                peak_memory_mb=number(row["peak_memory_mb"]),
                failure=row.get("failure") or None,
            )
            for row in rows
        ]
    except (OSError, KeyError, ValueError) as error:
        raise ReportInputError(f"{path}: not a runs.csv of dcte-report ({error.__class__.__name__}: {error})") from None
