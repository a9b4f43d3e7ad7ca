"""One attempt's training (the run's trainer, trained ahead by the run-time layer) and the stage report."""

from __future__ import annotations

import pathlib
import re
import shutil
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

from dcte_sb3.envs import JointActionGridEnv
from dcte_sb3.plans.plan import CollisionArea, StageReport
from dcte_sb3.rl.callbacks import GreedyRollout
from dcte_sb3.rl.training import TrainingResult, train_on_grid
from dcte_sb3.runtime.ahead import trained_ahead
from dcte_sb3.runtime.context import RunContext
from dcte_sb3.stages.assists import AssistLog
from dcte_sb3.stages.replan.area import STAGE, Replan, joint_budget


@dataclass(frozen=True)
class Training:
    """One attempt's training, as :func:`train_on_grid` runs it."""

    make_env: Callable[[], JointActionGridEnv]
    make_model: Callable[..., Any]
    agent: Any
    area: CollisionArea
    name: str
    seed: int
    patience: int | None
    lowest_cost: int | None
    give_up_after: int | None
    refine: Callable[[GreedyRollout], GreedyRollout]


def train_attempt(training: Training, context: RunContext) -> tuple[TrainingResult, Any]:
    """Train one attempt with the run's trainer, trained ahead (:func:`trained_ahead`): gives
    the result and the fork gone on ahead (``None``: none), or, in the fork itself, a presumed
    failure and ``PRESUMED``."""
    agent, name = training.agent, training.name
    train = trained_ahead(context.trainer or train_on_grid, _PRESUMED_FAILURE)
    return train(
        training.make_env,
        training.make_model,
        total_timesteps=joint_budget(int(agent.joint_timesteps), training.area),
        n_envs=int(agent.n_envs),
        seed=training.seed,
        check_freq=int(agent.early_stopping.check_freq),
        patience=training.patience,
        tensorboard_log=context.tensorboard_dir,
        tb_log_name=name,
        progress_bar=context.progress_bar,
        model_path=None if context.models_dir is None else str(context.models_dir / f"{name}.zip"),
        deadline=context.deadline,
        lowest_cost=training.lowest_cost,
        give_up_after=training.give_up_after,
        refine=training.refine,
    )


def record_training_assists(assists: AssistLog, result: TrainingResult, searched: bool) -> None:
    """One training's uses: its env's distances, the stop at a known cost if that ended it
    (the search's where the area was ``searched``), and the plan check on a learned plan."""
    for name in assists.declared:
        if name.startswith("single_robot_distance_"):
            assists.use(name)
    if result.stopped_at_lowest_cost:
        assists.use("stop_at_search_optimum" if searched else "stop_at_single_robot_lower_bound")
    if result.best is not None and "waits_dropped_by_plan_check" in assists.declared:
        assists.use("waits_dropped_by_plan_check")


def stage_report(
    started: float, env_steps: int, success: bool, details: dict[str, Any], assists: AssistLog
) -> StageReport:
    """Stage 3's report of one group, its assists as used up to now."""
    details["assists"] = assists.to_dict()
    return StageReport(STAGE, time.perf_counter() - started, env_steps, success, details)


# What a fork takes the attempt it went on ahead of to have come to (see dcte_sb3.runtime.ahead)
_PRESUMED_FAILURE = TrainingResult(model=None, best=None, env_steps=0, first_success_step=None, wall_time_s=0.0)


def with_attempt(replan: Replan, attempt: int, record: dict[str, Any], env_steps: int) -> Replan:
    """A fork's replan with the attempt it presumed failed as it was trained (``record``)."""
    details = dict(replan.report.details)
    attempts = list(details["attempts"])
    attempts[attempt] = record
    report = replace(
        replan.report, env_steps=replan.report.env_steps + env_steps, details=details | {"attempts": attempts}
    )
    return replace(replan, report=report)


def discard_later_attempts(context: RunContext, round_name: str, cluster: Sequence[int], attempt: int) -> None:
    """Remove the models and TensorBoard runs of the group's attempts after ``attempt`` (0-based),
    which a cancelled fork trained ahead: attempts in turn would not have trained them."""
    named = re.compile(rf"{re.escape(round_name)}_robots([\d-]+)_attempt(\d+)(_\d+|\.zip)")
    members = {robot + 1 for robot in cluster}
    for folder in (context.tensorboard_dir, context.models_dir):
        if folder is None or not pathlib.Path(folder).is_dir():
            continue
        for entry in pathlib.Path(folder).iterdir():
            match = named.fullmatch(entry.name)
            if match is None or int(match[2]) <= attempt + 1:
                continue
            if {int(robot) for robot in match[1].split("-")} <= members:
                shutil.rmtree(entry) if entry.is_dir() else entry.unlink()
