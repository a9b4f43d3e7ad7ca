"""``pipeline=joint_dqn``: one PERDQN over all robots' joint actions, the paper's reference [22].

The same agent preset, early-stopping rule, executor and validator as DCTE, on the whole map
from every start to every goal in one :class:`JointActionGridEnv` (5**n joint actions). The
budget grows with the number of robots: ``timesteps_per_robot * n``. Its training stops on its
patience or budget; with ``stop_at_optimum`` also at once when its greedy plan costs the whole
problem's optimum, found by Conflict-Based Search before it trains (an assist,
``stop_at_search_optimum``), and its patience is then ``patience_above_optimum``
(``patience_from_search``): the stop rule of search-assisted DCTE's stage 3, for a like-for-like
comparison where the whole problem's search is feasible.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from dcte_sb3.baselines.cbs import conflict_based_search
from dcte_sb3.envs import JointActionGridEnv
from dcte_sb3.pipeline.base import Pipeline, PlanningInputError
from dcte_sb3.plans.plan import Plan, StageReport
from dcte_sb3.rl.agent import joint_agent, model_factory
from dcte_sb3.rl.training import train_on_grid
from dcte_sb3.stages.assists import AssistLog, env_assists, search_tag
from dcte_sb3.stages.individual import robot_seed


@dataclass
class JointDQNPipeline(Pipeline):
    """:param timesteps_per_robot: training budget per robot; the run trains ``n`` times this.
    :param max_joint_actions: largest ``5**n`` it accepts; above it the run is refused as bad
        input, pointing to DCTE, which only ever trains joint actions for a collision area.
    :param stop_at_optimum: stop the training once its greedy plan costs the optimum that CBS
        finds within ``optimum_time_limit_s`` before training; a problem whose optimum CBS does
        not find in that time is refused.
    :param patience_above_optimum: with ``stop_at_optimum``, the early-stopping patience (checks
        without a better plan) for plans above the optimum, as stage 3's ``patience_above_lowest``
        (``None``: the agent's patience)."""

    timesteps_per_robot: int = 30_000
    max_joint_actions: int = 5**5
    max_event_replans: int = 5
    stop_at_optimum: bool = False
    optimum_time_limit_s: float = 10.0
    patience_above_optimum: int | None = 4
    name: str = "joint_dqn"

    def __post_init__(self) -> None:
        if self.patience_above_optimum is not None and self.patience_above_optimum < 0:
            raise ValueError(f"patience_above_optimum must be at least 0 or null, got {self.patience_above_optimum}")

    def declared_assists(self, agent) -> dict[str, tuple[str, ...]]:
        joint, options = joint_agent(agent)
        names = env_assists(options)
        if self.stop_at_optimum and joint.early_stopping.patience is not None:
            names += ("stop_at_search_optimum",)
            if self.patience_above_optimum is not None:
                names += ("patience_from_search",)
        return {"joint_dqn": names}

    def _optimum(self, problem, assists: AssistLog) -> int | None:
        """The whole problem's optimal sum of costs by CBS, if this baseline stops at it."""
        if "stop_at_search_optimum" not in assists.declared:
            return None
        with assists.timed("stop_at_search_optimum"):
            search = conflict_based_search(problem.grid, problem.starts, problem.goals, self.optimum_time_limit_s)
        if search.plan is None:
            raise PlanningInputError(
                f"pipeline=joint_dqn with stop_at_optimum: CBS found no optimum within "
                f"optimum_time_limit_s={self.optimum_time_limit_s:g}; set pipeline.stop_at_optimum=false"
            )
        return search.plan.sum_of_costs

    def plan(self, problem, robots, keep, context, stages, areas, round_name):
        n = problem.n_robots
        if 5**n > self.max_joint_actions:
            raise PlanningInputError(
                f"pipeline=joint_dqn: {n} robots make 5**{n} = {5**n:,} joint actions, above "
                f"max_joint_actions={self.max_joint_actions:,}; use pipeline=dcte, which trains joint "
                f"actions only for the robots of a collision area"
            )
        started = time.perf_counter()
        agent, options = joint_agent(context.agent)
        assists = AssistLog(self.declared_assists(context.agent)["joint_dqn"])
        optimum = self._optimum(problem, assists)
        budget = self.timesteps_per_robot * n
        early = agent.early_stopping
        patience = early.patience
        if optimum is not None and "patience_from_search" in assists.declared:
            patience = max(int(patience), int(self.patience_above_optimum))
            assists.use("patience_from_search")
        result = train_on_grid(
            lambda: JointActionGridEnv(problem.grid, problem.starts, problem.goals, **options),
            model_factory(agent),
            total_timesteps=budget,
            n_envs=int(agent.n_envs),
            seed=robot_seed(context.seed, 10_000),
            check_freq=int(early.check_freq),
            patience=patience,
            tensorboard_log=context.tensorboard_dir,
            tb_log_name=f"{round_name.removesuffix('stage1')}joint_dqn",
            progress_bar=context.progress_bar,
            model_path=None if context.models_dir is None else str(context.models_dir / f"{round_name}_joint_dqn.zip"),
            deadline=context.deadline,
            lowest_cost=optimum,
        )
        for name in env_assists(options):
            assists.use(name)
        solved = result.best is not None
        details = {
            "planner": "joint_per_dqn" + search_tag(assists.declared),
            "robots": n,
            "joint_actions": 5**n,
            "budget": budget,
            "optimum": optimum,
            "stopped_at_optimum": result.stopped_at_lowest_cost,
            "assists": assists.to_dict(),
        }
        stages.append(StageReport("joint_dqn", time.perf_counter() - started, result.env_steps, solved, details))
        if not solved:
            return None, f"joint DQN learned no collision-free plan in {budget:,} steps"
        plan = Plan(tuple(tuple(result.best.path(robot)) for robot in range(n)))
        return plan.trimmed(), None
