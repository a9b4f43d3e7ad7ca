"""``dcte-run``: the DCTE pipeline as a Hydra app (configs in ``conf/``).

    dcte-run                                 # DCTE on paper3 with the tuned agent
    dcte-run scenario=corridor agent=paper seed=3
    dcte-run scenario.path=my_case.yaml pipeline/plan_individually=astar
    dcte-run -m seed=0,1,2,3,4               # a Hydra multirun sweep

Writes ``result.json``, ``plan.png``, ``plan.gif``, TensorBoard event files and the saved models
into the run directory under ``runs/``. Exit status 0 when the plan was executed and validated, 1 when planning
failed (``result.json`` still says why), 2 for bad input (one line on stderr, no traceback), 130
when interrupted by Ctrl-C or SIGTERM (``result.json`` then has ``"interrupted": true`` and the
finished stages).
"""

from __future__ import annotations

import json
import signal
import sys
import time
import traceback
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import hydra
import torch as th
from hydra.core.hydra_config import HydraConfig
from hydra.errors import InstantiationException
from hydra.types import RunMode
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from dcte_sb3.baselines.cbs import conflict_based_search
from dcte_sb3.cli.config_errors import StartupStderr, one_line_config_errors
from dcte_sb3.cli.status import (
    EXIT_BAD_INPUT,
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_STATUS_FILE,
    EXIT_SUCCESS,
    exit_codes,
    quiet_on_broken_pipe,
)
from dcte_sb3.config import CONF_DIR
from dcte_sb3.deadline import Deadline, TimeLimitReached
from dcte_sb3.memory import PeakMemory
from dcte_sb3.pipeline.base import PipelineResult, PlanningInputError
from dcte_sb3.plans.plan import StageReport
from dcte_sb3.reports.animation import animate_plan
from dcte_sb3.reports.labels import run_label, run_variant
from dcte_sb3.reports.plot import plot_plan
from dcte_sb3.reports.results import result_record, write_result
from dcte_sb3.reports.summary import print_summary
from dcte_sb3.rl.agent import AgentConfigError
from dcte_sb3.runtime.cache import CACHE_DIR, StageCache
from dcte_sb3.runtime.context import RunContext
from dcte_sb3.runtime.workers import WorkersLost
from dcte_sb3.stages.assists import search_tag
from dcte_sb3.world import Scenario, ScenarioError


def _scenario_dir(scenario: DictConfig) -> str:
    """A run directory name for the scenario config: its file's stem, or its name."""
    if scenario.get("path") is not None:
        return Path(str(scenario.path)).stem
    return str(scenario.get("name") or "scenario")


OmegaConf.register_new_resolver("dcte.scenario_dir", _scenario_dir, replace=True)


def _dir_name(text: str) -> str:
    """``text`` as one directory name: a group override's slash (``pipeline/replan=...``)
    would otherwise nest a sweep job's directory."""
    return str(text).replace("/", ".")


OmegaConf.register_new_resolver("dcte.dir_name", _dir_name, replace=True)


def _run_dir(resume, new: str) -> str:
    """resume=<run dir> runs in that directory (see conf/config.yaml's hydra.run.dir)."""
    return str(resume) if resume else new


def _hydra_subdir(resume) -> str:
    """A resumed run keeps the run's first .hydra/ snapshot and writes its own beneath it."""
    return ".hydra/resume" if resume else ".hydra"


OmegaConf.register_new_resolver("dcte.run_dir", _run_dir, replace=True)
OmegaConf.register_new_resolver("dcte.hydra_subdir", _hydra_subdir, replace=True)
# Settings a resumed run may change: they do not change what the stages compute.
RESUME_OVERRIDABLE = ("progress_bar", "plot", "n_jobs", "workers")


class BadInput(Exception):
    """Input the run cannot use; its message is the one line shown to the user."""


def _instantiate(config: DictConfig, what: str):
    try:
        return instantiate(config, _convert_="all")
    except InstantiationException as error:
        cause = error.__cause__
        if isinstance(cause, (ScenarioError, ValueError, FileNotFoundError)):
            raise BadInput(str(cause)) from None
        detail = str(cause) if cause is not None else str(error)
        raise BadInput(f"{what}: {' '.join(detail.split())}") from None


def reference_optimum(scenario, time_limit_s: float) -> int | None:
    """The optimal sum of costs by CBS (ignoring obstacle events), or ``None`` past the limit."""
    if time_limit_s <= 0:
        return None
    search = conflict_based_search(scenario.grid, scenario.starts, scenario.goals, time_limit_s)
    return None if search.plan is None else search.plan.sum_of_costs


def check_settings(cfg: DictConfig) -> None:
    """The top-level settings, each with its type, so a typo is bad input rather than a crash."""
    for key, kind, low in (("seed", int, None), ("n_jobs", int, 1), ("optimum_time_limit_s", (int, float), 0)):
        value = cfg.get(key)
        if isinstance(value, bool) or not isinstance(value, kind) or (low is not None and value < low):
            what = "an integer" if kind is int else "a number"
            bound = "" if low is None else f" >= {low}"
            raise BadInput(f"{key} must be {what}{bound}, got {value!r}")
    limit = cfg.get("time_limit_s")
    if limit is not None and (isinstance(limit, bool) or not isinstance(limit, (int, float)) or limit <= 0):
        raise BadInput(f"time_limit_s must be null or a number > 0, got {limit!r}")
    for key in ("progress_bar", "plot"):
        if not isinstance(cfg.get(key), bool):
            raise BadInput(f"{key} must be true or false, got {cfg.get(key)!r}")


def resume_config(cfg: DictConfig, run_dir: Path, task_overrides: list[str]) -> DictConfig:
    """The config of the run in ``run_dir``, to continue it; its interrupted result is kept aside."""
    saved = run_dir / ".hydra" / "config.yaml"
    if not saved.is_file():
        raise BadInput(f"resume: {run_dir} is not a dcte-run run directory (no .hydra/config.yaml)")
    others = [o for o in task_overrides if o.split("=", 1)[0].lstrip("+~") not in ("resume", *RESUME_OVERRIDABLE)]
    if others:
        raise BadInput(
            f"resume uses the run's own config; only {', '.join(RESUME_OVERRIDABLE)} may change, got {' '.join(others)}"
        )
    result = run_dir / "result.json"
    if result.exists():
        try:
            interrupted = json.loads(result.read_text()).get("interrupted") is True
        except (OSError, ValueError, AttributeError):
            interrupted = False
        if not interrupted:
            raise BadInput(f"resume: {run_dir} holds a finished run (its result.json was not interrupted)")
        number = 1
        while (run_dir / f"result.interrupted{number}.json").exists():
            number += 1
        result.rename(run_dir / f"result.interrupted{number}.json")
    resumed = OmegaConf.load(saved)
    for key in RESUME_OVERRIDABLE:
        resumed[key] = cfg[key]
    # The worker group is a config group: its choice in the new command, not the saved one.
    resumed.workers = cfg.workers
    resumed.resume = str(run_dir)
    return resumed


@dataclass
class _Job:
    """What every ``result.json`` of one job records besides its result: the scenario, the
    pipeline and its label, the seed, the declared assists, the time limit and the clock."""

    scenario: Scenario
    pipeline_name: str
    seed: int
    label: str
    variant: dict
    declared: dict[str, tuple[str, ...]]
    time_limit_s: float | None
    memory: PeakMemory
    #: the job's clock: from before its scenario, pipeline and workers are built
    started: float
    #: the run's workers; Ray's say how many tasks ran on each node and how long they took to start
    workers: Any = None

    def record(self, result: PipelineResult, wall_time_s: float | None = None, **extra) -> dict:
        """The run's ``result.json``; its wall time is up to now unless given."""
        return result_record(
            self.scenario,
            self.pipeline_name,
            self.seed,
            result,
            time.perf_counter() - self.started if wall_time_s is None else wall_time_s,
            label=self.label,
            variant=self.variant,
            declared_assists={stage: list(names) for stage, names in self.declared.items()},
            time_limit_s=self.time_limit_s,
            peak_memory_mb=self.memory.peak_mb,
            **_placement(self.workers),
            **extra,
        )


def _placement(workers: Any) -> dict[str, Any]:
    """``result.json``'s ``tasks_per_node`` and ``workers_startup_s`` for workers that know them
    (Ray's: jobs per node, and the seconds spent starting Ray and its actors), else nothing."""
    tasks_per_node = getattr(workers, "tasks_per_node", None)
    if tasks_per_node is None:
        return {}
    return {"tasks_per_node": dict(tasks_per_node), "workers_startup_s": round(workers.startup_s, 3)}


def _job_config(cfg: DictConfig, run_dir: Path) -> tuple[DictConfig, Path, dict, list]:
    """The job's config and directory, and the config group choices and overrides its label
    comes from: a resumed run's from its first invocation."""
    hydra_config = HydraConfig.get()
    choices, task_overrides = dict(hydra_config.runtime.choices), list(hydra_config.overrides.task)
    if cfg.resume:
        run_dir = Path(str(cfg.resume))
        cfg = resume_config(cfg, run_dir, task_overrides)
        first = OmegaConf.load(run_dir / ".hydra" / "hydra.yaml").hydra
        choices, task_overrides = dict(first.runtime.choices), list(first.overrides.task)
    elif (run_dir / "result.json").exists():
        raise BadInput(f"{run_dir} already holds a run's result.json; choose another hydra.run.dir")
    return cfg, run_dir, choices, task_overrides


def _run_context(cfg: DictConfig, run_dir: Path, workers, deadline: Deadline | None) -> RunContext:
    (run_dir / "models").mkdir(parents=True, exist_ok=True)
    return RunContext(
        agent=cfg.agent,
        seed=int(cfg.seed),
        workers=workers,
        run_dir=run_dir,
        progress_bar=cfg.progress_bar,
        cache=StageCache(run_dir / CACHE_DIR),
        deadline=deadline,
    )


def _declared_assists(pipeline, agent: DictConfig) -> dict[str, tuple[str, ...]]:
    try:
        return pipeline.declared_assists(agent)
    except AgentConfigError as error:
        raise BadInput(str(error)) from None


def run(cfg: DictConfig, run_dir: Path) -> int:
    """One job: plan, execute, validate, write the outputs; returns the exit status."""
    check_settings(cfg)
    cfg, run_dir, choices, task_overrides = _job_config(cfg, run_dir)
    th.set_num_threads(1)
    th.manual_seed(cfg.seed)
    started = time.perf_counter()
    memory = PeakMemory().start()
    limit = cfg.get("time_limit_s")  # runs saved before time limits existed have none
    deadline = None if limit is None else Deadline.after(float(limit))
    scenario = _instantiate(cfg.scenario, "scenario")
    pipeline = _instantiate(cfg.pipeline, "pipeline")
    executor = _instantiate(cfg.tracker, "tracker")
    workers = _instantiate(cfg.workers, "workers")
    context = _run_context(cfg, run_dir, workers, deadline)
    variant = run_variant(pipeline.name, choices, task_overrides)
    declared = _declared_assists(pipeline, cfg.agent)
    label = run_label(pipeline.name, variant) + search_tag(name for names in declared.values() for name in names)
    job = _Job(scenario, pipeline.name, int(cfg.seed), label, variant, declared, limit, memory, started, workers)
    print(f"dcte-run: {label} on {scenario.name} ({scenario.n_robots} robots), seed {cfg.seed} -> {run_dir}")
    finished: list[StageReport] = []
    try:
        result = pipeline.run(scenario, context, executor, stages=finished)
    except PlanningInputError as error:
        # A refusal (e.g. too many joint actions) is recorded, so reports list it as refused.
        refused = PipelineResult(False, None, finished, failure=f"refused: {error}")
        write_result(run_dir, job.record(refused, refused=str(error)))
        raise BadInput(str(error)) from None
    except AgentConfigError as error:
        raise BadInput(str(error)) from None
    except TimeLimitReached as error:
        result = PipelineResult(False, None, finished, failure=str(error))
        write_result(run_dir, job.record(result, timed_out=True))
        print(f"dcte-run: {error}; finished stages recorded in {run_dir / 'result.json'}", file=sys.stderr)
        print_summary(scenario, result, time.perf_counter() - job.started)
        return EXIT_FAILED
    except WorkersLost as error:
        # A node or worker that died took its task along: the finished stages are kept, as
        # on an interruption, and resume goes on from them.
        write_result(run_dir, job.record(PipelineResult(False, None, finished, failure=str(error)), interrupted=True))
        print(f"dcte-run: {error}; continue with: dcte-run resume={run_dir}", file=sys.stderr)
        return EXIT_FAILED
    except (KeyboardInterrupt, BrokenProcessPool):
        # Ctrl-C or SIGTERM: the finished stages' TensorBoard files and models are already on
        # disk; record what was done and say the run was interrupted.
        result = PipelineResult(False, None, finished, failure="interrupted")
        write_result(run_dir, job.record(result, interrupted=True))
        print(
            f"dcte-run: interrupted; finished stages recorded in {run_dir / 'result.json'}; "
            f"continue with: dcte-run resume={run_dir}",
            file=sys.stderr,
        )
        raise KeyboardInterrupt from None  # and stop a sweep as well
    except Exception as error:
        # A crash is a failed run, not a missing one: success rates must count it.
        result = PipelineResult(False, None, finished, failure=f"internal error: {error!r}")
        write_result(run_dir, job.record(result, error=traceback.format_exc()))
        raise
    finally:
        workers.close()
        memory.stop()
    return _finish(cfg, job, result, run_dir)


def _finish(cfg: DictConfig, job: _Job, result: PipelineResult, run_dir: Path) -> int:
    """A finished run's ``result.json``, figures and summary; its exit status."""
    wall_time = time.perf_counter() - job.started
    optimum = reference_optimum(job.scenario, float(cfg.optimum_time_limit_s))
    agent = OmegaConf.to_container(cfg.agent)
    record = job.record(result, wall_time, optimal_sum_of_costs=optimum, resumed=bool(cfg.resume), agent=agent)
    write_result(run_dir, record)
    scenario = job.scenario
    if cfg.plot:
        status = "validated" if result.success else f"FAILED: {result.failure}"
        title = f"{scenario.name} - {job.label}, seed {cfg.seed} ({status})"
        plot_plan(scenario, result.plan, result.areas, run_dir / "plan.png", result.applied_events, title=title)
        if result.plan is not None:
            animate_plan(scenario, result.plan, result.areas, run_dir / "plan.gif", result.applied_events)
    print_summary(scenario, result, wall_time)
    return EXIT_SUCCESS if result.success else EXIT_FAILED


def _interrupt(signum, frame) -> None:
    raise KeyboardInterrupt


@hydra.main(config_path=str(CONF_DIR), config_name="config", version_base=None)
def _app(cfg: DictConfig) -> None:
    if isinstance(sys.stderr, StartupStderr):
        sys.stderr.release()
    hydra_config = HydraConfig.get()
    run_dir = Path(hydra_config.runtime.output_dir)
    signal.signal(signal.SIGTERM, _interrupt)
    try:
        code = run(cfg, run_dir)
    except BadInput as error:
        print(f"dcte-run: {error}", file=sys.stderr)
        code = EXIT_BAD_INPUT
    except Exception as error:  # noqa: BLE001 - one broken job must not end a whole sweep
        run_dir.mkdir(parents=True, exist_ok=True)
        (run_dir / "error.txt").write_text(traceback.format_exc())
        print(f"dcte-run: internal error: {error!r} (traceback in {run_dir / 'error.txt'})", file=sys.stderr)
        code = EXIT_FAILED
    exit_codes.append(code)
    if hydra_config.mode == RunMode.MULTIRUN:
        # Launchers that run jobs in other processes (joblib, submitit) hand the parent no exit
        # status: each job leaves its own for SweepExitStatus.
        Path(hydra_config.runtime.output_dir, EXIT_STATUS_FILE).write_text(f"{code}\n")


@quiet_on_broken_pipe
def main() -> None:
    try:
        # Hydra exits with 1 after printing a config error (unknown group option, bad
        # override) before any job ran: that is bad input.
        with one_line_config_errors("dcte-run", lambda: bool(exit_codes)):
            _app()
    except KeyboardInterrupt:
        sys.exit(EXIT_INTERRUPTED)
    sys.exit(max(exit_codes, default=EXIT_SUCCESS))


if __name__ == "__main__":
    main()
