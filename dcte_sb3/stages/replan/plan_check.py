"""A solved greedy plan judged without the waits and loops a validity check finds it does not need
(the ``waits_dropped_by_plan_check`` assist).
"""

from __future__ import annotations

from dataclasses import replace

from dcte_sb3.envs import JointActionGridEnv
from dcte_sb3.plans.splice import revisit_cuts
from dcte_sb3.rl.callbacks import GreedyRollout
from dcte_sb3.search.joint_rules import is_valid_joint_plan


def judged(env: JointActionGridEnv, rested: tuple[int, ...], drop_waits: bool, rollout: GreedyRollout) -> GreedyRollout:
    """A solved rollout of ``env`` as stage 3 judges it: costed with ``rested``
    (:func:`rested_on_goal`), and without its needless waits if ``drop_waits``."""
    rollout = replace(rollout, rested=rested)
    return without_needless_waits(env, rollout) if drop_waits else rollout


def without_needless_waits(env: JointActionGridEnv, rollout: GreedyRollout) -> GreedyRollout:
    """``rollout`` (a solved one of ``env``) with waits and loops dropped, one robot's at a time,
    longest first, wherever the joint plan stays valid in ``env`` (:func:`is_valid_joint_plan`:
    the robots that arrive earlier then wait on their goals) and gets cheaper, until none can go."""
    paths = [rollout.path(robot) for robot in range(env.n_robots)]
    cost = rollout.cost
    improved = True
    while improved:
        improved = False
        for robot in range(env.n_robots):
            for first, second in revisit_cuts(paths[robot]):
                trial = paths[:robot] + [paths[robot][: first + 1] + paths[robot][second + 1 :]] + paths[robot + 1 :]
                shorter = _joint_positions(trial, env, rollout.rested)
                if shorter is not None and shorter.cost < cost and is_valid_joint_plan(env, shorter.positions):
                    paths, cost, improved = [shorter.path(k) for k in range(env.n_robots)], shorter.cost, True
                    break
    return GreedyRollout([list(step) for step in zip(*paths)], success=True, collided=False, rested=rollout.rested)


def _joint_positions(
    paths: list[list[tuple[int, int]]], env: JointActionGridEnv, rested: tuple[int, ...] = ()
) -> GreedyRollout | None:
    """Per-robot paths as one episode: each robot waits on its last cell once its path ends, and
    the episode ends at the first step with every robot on its goal (``None`` if there is none)."""
    horizon = max(len(path) for path in paths)
    padded = [path + [path[-1]] * (horizon - len(path)) for path in paths]
    goals = [tuple(map(int, goal)) for goal in env.goals]
    counts = [int(step) - env.start_time for step in env.goal_from]
    end = next(
        (
            t
            for t in range(horizon)
            if all(path[t] == goal and t >= first for path, goal, first in zip(padded, goals, counts))
        ),
        None,
    )
    if end is None:
        return None
    steps = [list(step) for step in zip(*(path[: end + 1] for path in padded))]
    return GreedyRollout(positions=steps, success=True, collided=False, rested=rested)
