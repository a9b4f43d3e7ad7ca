"""Stage 1 of DCTE: every robot plans its own path, ignoring the others (decentralized).

``learn_individual_paths`` trains one PERDQN per robot in :class:`SingleRobotGridEnv`, in
the run's workers (:mod:`dcte_sb3.runtime.workers`); the greedy rollout is the path.
``astar_individual_paths`` is the classical reference with the same interface.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import torch as th
from omegaconf import DictConfig, OmegaConf

from dcte_sb3.deadline import Deadline
from dcte_sb3.envs import SingleRobotGridEnv
from dcte_sb3.plans.plan import Path, StageReport
from dcte_sb3.plans.problem import PlanningProblem
from dcte_sb3.rl.agent import AgentConfigError, check_model, env_options, model_factory
from dcte_sb3.rl.training import train_on_grid
from dcte_sb3.runtime.cache import StageCache, decode_path, encode_path, input_digest
from dcte_sb3.runtime.context import RunContext
from dcte_sb3.runtime.workers import worker_node
from dcte_sb3.search.astar import shortest_path
from dcte_sb3.stages.assists import AssistLog, env_assists
from dcte_sb3.world.grid import Cell, distance_map

STAGE = "decentralized_planning"


@dataclass(frozen=True)
class IndividualPaths:
    """Stage 1's output: a path for each robot that found one, and the robots that did not."""

    paths: dict[int, Path]
    failed: tuple[int, ...]
    report: StageReport


def robot_seed(seed: int, robot: int) -> int:
    """A seed of its own for each robot, distinct across (seed, robot) pairs."""
    return int(np.random.SeedSequence([seed, robot]).generate_state(1)[0] % (2**31))


def single_robot_budget(agent: DictConfig, shortest: int) -> int:
    """A robot's training budget: ``single_robot_timesteps`` plus
    ``single_robot_timesteps_per_step`` for each step of its shortest path.

    Steps to a first solved greedy path grow with the path's length, not with the map: about
    500 per step plus 2,000 for the tuned preset, on 32 x 32 and 64 x 64 MovingAI rooms alike
    (benchmarks/notes/2026-12-24-experiment-log.md), so a fixed budget that suits short paths fails long ones.
    """
    per_step = agent.get("single_robot_timesteps_per_step") or 0
    return int(agent.single_robot_timesteps) + int(per_step) * int(shortest)


def exploring_starts(agent: DictConfig) -> float:
    """The agent's ``single_robot_exploring_starts`` (0 if unset), checked as bad input."""
    value = agent.get("single_robot_exploring_starts")
    if value is None:
        return 0.0
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 <= value <= 1:
        raise AgentConfigError(f"agent.single_robot_exploring_starts must be a probability in [0, 1], got {value!r}")
    return float(value)


def single_robot_envs(
    agent: DictConfig, grid: np.ndarray, start: Cell, goal: Cell
) -> tuple[Callable[[], SingleRobotGridEnv], Callable[[], SingleRobotGridEnv]]:
    """The env factories of a robot's training and of its greedy rollouts, from the agent's
    ``env`` options: the training envs start an episode elsewhere with probability
    ``single_robot_exploring_starts`` (default 0), the rollouts always from ``start``.

    On a long path the greedy rollout otherwise reaches the far cells only once the near ones are
    learned (about one cell per target update, benchmarks/notes/2026-12-24-experiment-log.md); with 0.9 stage 1 took a
    third to a half of the env steps on maze-32-32-2 (benchmarks/notes/).
    """
    options = env_options(agent)
    exploring = exploring_starts(agent)

    def make_env() -> SingleRobotGridEnv:
        return SingleRobotGridEnv(grid, start, goal, exploring_starts=exploring, **options)

    def make_eval_env() -> SingleRobotGridEnv:
        return SingleRobotGridEnv(grid, start, goal, **options)

    return make_env, make_eval_env


@dataclass(frozen=True)
class _RobotJob:
    grid: np.ndarray
    start: Cell
    goal: Cell
    shortest: int
    robot: int
    agent: DictConfig
    seed: int
    tensorboard_log: str | None
    tb_log_name: str
    model_path: str | None
    progress_bar: bool
    deadline: Deadline | None
    stop_at_shortest_path: bool = True


#: a robot's training: the robot, its path (``None``: none learned), env steps, seconds,
#: whether it stopped because its greedy path was as short as the robot's distance, and the Ray
#: node it trained on (``None``: this machine's workers, or read back from the cache)
RobotResult = tuple[int, Path | None, int, float, bool, str | None]


def _learn_one(job: _RobotJob) -> RobotResult:
    th.set_num_threads(1)
    make_env, make_eval_env = single_robot_envs(job.agent, job.grid, job.start, job.goal)
    early = job.agent.early_stopping
    result = train_on_grid(
        make_env,
        model_factory(job.agent),
        make_eval_env=make_eval_env,
        total_timesteps=single_robot_budget(job.agent, job.shortest),
        n_envs=int(job.agent.n_envs),
        seed=job.seed,
        check_freq=int(early.check_freq),
        patience=early.patience,
        tensorboard_log=job.tensorboard_log,
        tb_log_name=job.tb_log_name,
        progress_bar=job.progress_bar,
        model_path=job.model_path,
        deadline=job.deadline,
        lowest_cost=job.shortest if job.stop_at_shortest_path else None,
    )
    path = tuple(result.best.path()) if result.best is not None else None
    return job.robot, path, result.env_steps, result.wall_time_s, result.stopped_at_lowest_cost, worker_node()


@dataclass(frozen=True)
class RobotTask:
    """What one robot learns: a path on ``grid`` from ``start`` to ``goal``, ``shortest`` steps
    away (its breadth-first distance there)."""

    grid: np.ndarray
    start: Cell
    goal: Cell
    shortest: int


def _robot_job(
    task: RobotTask,
    robot: int,
    context: RunContext,
    seed: int,
    name: str,
    progress_bar: bool,
    stop_at_shortest_path: bool = True,
) -> _RobotJob:
    """One robot's training job with the run's agent, logs, models directory and deadline."""
    return _RobotJob(
        grid=task.grid,
        start=task.start,
        goal=task.goal,
        shortest=task.shortest,
        robot=robot,
        agent=context.agent,
        seed=seed,
        tensorboard_log=context.tensorboard_dir,
        tb_log_name=name,
        model_path=None if context.models_dir is None else str(context.models_dir / f"{name}.zip"),
        progress_bar=progress_bar,
        deadline=context.deadline,
        stop_at_shortest_path=stop_at_shortest_path,
    )


def learn_one_path(
    grid: np.ndarray, start: Cell, goal: Cell, shortest: int, context: RunContext, seed: int, name: str
) -> tuple[Path | None, int, float]:
    """One robot's greedy path learned alone on ``grid``, as stage 1 learns it, in this process:
    the path (``None`` if none was learned), the env steps and the seconds it trained."""
    job = _robot_job(RobotTask(grid, start, goal, shortest), 0, context, seed, name, progress_bar=False)
    _, path, steps, seconds, _, _ = _learn_one(job)
    return path, steps, seconds


def _cache_key(job: _RobotJob, round_name: str) -> str:
    agent = OmegaConf.to_container(job.agent)
    # a stop rule of the default leaves the key as it was, so earlier runs' caches stay valid
    stop = () if job.stop_at_shortest_path else ("no_stop_at_shortest_path",)
    digest = input_digest(job.grid, job.start, job.goal, job.seed, agent, *stop)
    return f"{round_name}_robot{job.robot + 1}_{digest}"


def stage1_assists(agent: DictConfig, stop_at_shortest_path: bool = True, **_settings) -> tuple[str, ...]:
    """What stage 1's learners are told besides their rewards (:mod:`dcte_sb3.stages.assists`):
    the env's single-robot distances, the budget from the robot's distance, exploring starts
    chosen by distance, and the stop at the distance (with early stopping on)."""
    names = list(env_assists(env_options(agent)))
    if agent.get("single_robot_timesteps_per_step"):
        names.append("single_robot_distance_budget")
    if exploring_starts(agent) > 0:
        names.append("single_robot_distance_exploring_starts")
    if stop_at_shortest_path and agent.early_stopping.patience is not None:
        names.append("stop_at_single_robot_optimum")
    return tuple(names)


def _cached_results(jobs: Sequence[_RobotJob], cache: StageCache, keys: dict[int, str]) -> list[RobotResult]:
    """The results of the ``jobs`` whose trainings a cache entry holds (a resumed run's)."""
    results = []
    for job in jobs:
        entry = cache.load(keys[job.robot])
        if entry is not None:
            stopped = bool(entry.get("stopped_at_shortest_path", False))
            path = decode_path(entry["path"])
            results.append((job.robot, path, entry["env_steps"], entry["wall_time_s"], stopped, None))
    return results


def learn_individual_paths(
    problem: PlanningProblem,
    robots: Sequence[int],
    context: RunContext,
    round_name: str = "stage1",
    stop_at_shortest_path: bool = True,
) -> IndividualPaths:
    """Train each robot in ``robots`` alone and return its greedy path.

    :param stop_at_shortest_path: a training stops at once when its greedy path is as short as
        the robot's breadth-first distance to its goal, which it cannot beat (an assist:
        ``stop_at_single_robot_optimum``); ``False``: it stops on its patience or budget only.
    """
    start = time.perf_counter()
    paths: dict[int, Path] = {}
    jobs = []
    progress_bar = context.progress_bar and context.workers.runs_in_process
    for robot in robots:
        if problem.starts[robot] == problem.goals[robot]:
            paths[robot] = (problem.starts[robot],)
            continue
        cells = (problem.starts[robot], problem.goals[robot])
        task = RobotTask(problem.grid, *cells, int(distance_map(problem.grid, cells[1])[cells[0]]))
        seed, name = robot_seed(context.seed, robot), f"{round_name}_robot{robot + 1}"
        jobs.append(_robot_job(task, robot, context, seed, name, progress_bar, stop_at_shortest_path))
    cache = context.cache
    keys = {} if cache is None else {job.robot: _cache_key(job, round_name) for job in jobs}
    results = [] if cache is None else _cached_results(jobs, cache, keys)
    resumed = [result[0] + 1 for result in results]
    jobs = [job for job in jobs if job.robot + 1 not in resumed]

    def finished(job: _RobotJob, result: RobotResult) -> None:
        results.append(result)
        if cache is not None:
            robot, path, steps, seconds, stopped, _ = result
            entry = {"path": encode_path(path), "env_steps": steps, "wall_time_s": seconds}
            cache.store(keys[robot], entry | {"stopped_at_shortest_path": stopped})

    # Longest shortest path first: a robot's training takes about 300 env steps per step of it
    # (MovingAI maps), and the workers then end together instead of one training the last
    # long robot alone (2 to 4 s of room-64-64-8's 16-robot stage 1 on two workers).
    jobs.sort(key=lambda job: job.shortest, reverse=True)
    if jobs:
        first = jobs[0]
        make_env, _ = single_robot_envs(context.agent, first.grid, first.start, first.goal)
        check_model(context.agent, make_env(), "agent.model (stage 1)")
    context.workers.run(_learn_one, jobs, finished, context.run_dir)
    env_steps = 0
    per_robot = {}
    # no agent: every robot starts on its goal, and nothing learns
    assists = AssistLog(() if context.agent is None else stage1_assists(context.agent, stop_at_shortest_path))
    for robot, path, steps, seconds, stopped, node in sorted(results, key=lambda result: result[0]):
        env_steps += steps
        per_robot[str(robot + 1)] = {"env_steps": steps, "wall_time_s": round(seconds, 3)}
        if node is not None:
            per_robot[str(robot + 1)]["node"] = node
        if path is not None:
            paths[robot] = path
        for name in assists.declared:
            if name != "stop_at_single_robot_optimum" or stopped:
                assists.use(name)
    details = {"planner": "per_dqn", "robots": per_robot, "assists": assists.to_dict()}
    if resumed:
        details["resumed_robots"] = sorted(resumed)
    return _stage_output(robots, paths, start, env_steps, details)


def astar_individual_paths(
    problem: PlanningProblem, robots: Sequence[int], context: RunContext, round_name: str = "stage1"
) -> IndividualPaths:
    """The same stage by A*: each robot's shortest path alone."""
    start = time.perf_counter()
    paths = {}
    for robot in robots:
        path = shortest_path(problem.grid, problem.starts[robot], problem.goals[robot])
        if path is not None:
            paths[robot] = path
    return _stage_output(robots, paths, start, 0, {"planner": "astar"})


def _stage_output(
    robots: Sequence[int], paths: dict[int, Path], started: float, env_steps: int, details: dict
) -> IndividualPaths:
    failed = tuple(robot for robot in robots if robot not in paths)
    report = StageReport(
        name=STAGE,
        wall_time_s=time.perf_counter() - started,
        env_steps=env_steps,
        success=not failed,
        details=details | {"failed": [robot + 1 for robot in failed]},
    )
    return IndividualPaths(paths=paths, failed=failed, report=report)


learn_individual_paths.declared_assists = stage1_assists  # type: ignore[attr-defined]
