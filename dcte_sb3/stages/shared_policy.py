"""Stage 1 by one goal-conditioned PERDQN per map, shared by every robot on it.

``learn_shared_policy_paths`` trains a PERDQN on :class:`~dcte_sb3.envs.GoalConditionedGridEnv`
(a new random start and goal every episode) and reads each robot's path off its greedy rollout
from the robot's start to the robot's goal. The trained policy is kept on disk under
``cache_dir``, named by a digest of the map (before obstacle events) and of everything that
shapes the training (the agent's model and env settings, this stage's settings, the policy
seed), so the next run on the same map, with another seed, more robots, or after an event,
trains nothing. The run's own seed is not in the digest: the policy is the map's, not the run's.

A robot whose rollout fails (it misses its goal, hits an obstacle, or meets an obstacle that
appeared since) falls back to its own training, as ``learn_individual_paths`` does it. The stage
report says which robots came from where.
"""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from pathlib import Path as FilePath
from typing import Any

from hydra.utils import get_class
from omegaconf import OmegaConf
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.env_util import make_vec_env

from dcte_sb3.envs.goal_conditioned import GoalConditionedGridEnv
from dcte_sb3.envs.vec_env import GridDummyVecEnv
from dcte_sb3.plans.plan import Path, StageReport
from dcte_sb3.plans.problem import PlanningProblem
from dcte_sb3.rl.agent import env_options, model_factory
from dcte_sb3.rl.callbacks import StopAtDeadline, greedy_rollout
from dcte_sb3.runtime.cache import input_digest
from dcte_sb3.runtime.context import RunContext
from dcte_sb3.stages.assists import AssistLog, env_assists
from dcte_sb3.stages.individual import STAGE, IndividualPaths, learn_individual_paths, stage1_assists

PLANNER = "shared_per_dqn"
#: Keys of the agent's env section that the goal-conditioned env sets itself.
OWN_OBSERVATION_KEYS = ("observation", "observation_kwargs", "time_feature")


def _policy_settings(context: RunContext, model: dict[str, Any] | None, env: dict[str, Any] | None):
    return _agent_settings(context.agent, model, env)


def _agent_settings(agent, model: dict[str, Any] | None, env: dict[str, Any] | None):
    agent = agent.copy()
    agent.model = OmegaConf.merge(agent.model, model or {})
    options = {k: v for k, v in env_options(agent).items() if k not in OWN_OBSERVATION_KEYS} | dict(env or {})
    return agent, options


def learn_shared_policy_paths(
    problem: PlanningProblem,
    robots: Sequence[int],
    context: RunContext,
    round_name: str = "stage1",
    *,
    timesteps: int = 300_000,
    cache_dir: str = "runs/shared_policies",
    policy_seed: int = 0,
    fallback: bool = True,
    env: dict[str, Any] | None = None,
    model: dict[str, Any] | None = None,
) -> IndividualPaths:
    """Paths for ``robots`` from the map's shared goal-conditioned policy; see the module docstring.

    :param timesteps: training steps of the shared policy (once per map and settings).
    :param cache_dir: where trained policies are kept, one ``<digest>.zip`` each.
    :param policy_seed: the shared policy's training seed (not the run's).
    :param fallback: train robots whose rollout fails on their own; else they fail stage 1.
    :param env: goal-conditioned env options over the agent's ``env`` (e.g. ``window_radius``).
    :param model: model arguments over the agent's ``model`` (e.g. ``policy``, ``net_arch``).
    """
    started = time.perf_counter()
    agent, options = _policy_settings(context, model, env)
    digest = input_digest(
        problem.map_grid, OmegaConf.to_container(agent.model), sorted(options.items()), timesteps, policy_seed
    )
    policy_path = FilePath(cache_dir) / f"{digest}.zip"
    trained_steps = 0
    if policy_path.is_file():
        policy = get_class(agent.model._target_).load(policy_path, device="cpu")
    else:
        policy = _train_policy(problem, agent, options, timesteps, policy_seed, context, f"{round_name}_shared_policy")
        trained_steps = int(policy.num_timesteps)
        policy_path.parent.mkdir(parents=True, exist_ok=True)
        partial = policy_path.with_suffix(".partial.zip")
        policy.save(partial)
        os.replace(partial, policy_path)  # a concurrent run never reads a half-written file
    shared_seconds = time.perf_counter() - started

    paths: dict[int, Path] = {}
    rollout_env = GoalConditionedGridEnv(problem.grid, **options)
    for robot in robots:
        start, goal = problem.starts[robot], problem.goals[robot]
        if start == goal:
            paths[robot] = (start,)
            continue
        rollout = greedy_rollout(policy, rollout_env, options={"start": start, "goal": goal})
        if rollout.solved:
            paths[robot] = tuple(rollout.path())
    own = [robot for robot in robots if robot not in paths]
    details: dict[str, Any] = {
        "planner": PLANNER,
        "shared_policy": {
            "path": str(policy_path),
            "trained": trained_steps > 0,
            "env_steps": trained_steps,
            "wall_time_s": round(shared_seconds, 3),
        },
        "from_shared_policy": sorted(robot + 1 for robot in paths),
        "own_training": sorted(robot + 1 for robot in own),
    }
    env_steps = trained_steps
    assists = AssistLog(shared_policy_assists(context.agent, fallback=fallback, env=env, model=model))
    for name in env_assists(options):
        assists.use(name)
    if own and fallback:
        individual = learn_individual_paths(problem, own, context, round_name=round_name)
        paths |= individual.paths
        env_steps += individual.report.env_steps
        details["robots"] = individual.report.details["robots"]
        for name, entry in individual.report.details["assists"].items():
            for _ in range(entry["uses"]):
                assists.use(name)
    details["assists"] = assists.to_dict()
    failed = tuple(robot for robot in robots if robot not in paths)
    details["failed"] = [robot + 1 for robot in failed]
    report = StageReport(STAGE, time.perf_counter() - started, env_steps, not failed, details)
    return IndividualPaths(paths=paths, failed=failed, report=report)


def shared_policy_assists(
    agent, fallback: bool = True, env: dict[str, Any] | None = None, model: dict[str, Any] | None = None, **_settings
) -> tuple[str, ...]:
    """The shared policy's env assists, and stage 1's for the robots that fall back to it."""
    _, options = _agent_settings(agent, model, env)
    names = list(env_assists(options))
    if fallback:
        names += [name for name in stage1_assists(agent) if name not in names]
    return tuple(names)


learn_shared_policy_paths.declared_assists = shared_policy_assists  # type: ignore[attr-defined]


def _train_policy(problem, agent, options, timesteps, seed, context: RunContext, name: str) -> BaseAlgorithm:
    if context.deadline is not None:
        context.deadline.check(name)
    vec_env = make_vec_env(
        lambda: GoalConditionedGridEnv(problem.map_grid, **options),
        n_envs=int(agent.n_envs),
        seed=seed,
        vec_env_cls=GridDummyVecEnv,
    )
    policy = model_factory(agent)(env=vec_env, seed=seed, tensorboard_log=context.tensorboard_dir)
    callback = None if context.deadline is None else StopAtDeadline(context.deadline)
    policy.learn(timesteps, callback=callback, tb_log_name=name, progress_bar=context.progress_bar)
    vec_env.close()
    if context.deadline is not None:
        context.deadline.check(name)
    return policy
