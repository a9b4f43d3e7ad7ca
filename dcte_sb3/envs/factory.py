"""One way to build any of the grid envs for a scenario and a subset of its robots."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from dcte_sb3.envs.joint_action import JointActionGridEnv
from dcte_sb3.envs.parallel import GridParallelEnv
from dcte_sb3.envs.single_robot import SingleRobotGridEnv
from dcte_sb3.world.scenario import Scenario

ENV_KINDS = {"single": SingleRobotGridEnv, "joint": JointActionGridEnv, "parallel": GridParallelEnv}


def scenario_env(
    scenario: Scenario, kind: str = "joint", robots: int | Sequence[int] | None = None, **options: Any
) -> SingleRobotGridEnv | JointActionGridEnv | GridParallelEnv:
    """The ``kind`` env (``single``, ``joint`` or ``parallel``) on ``scenario``'s map for ``robots``
    (0-based indices; default all, and for ``single`` exactly one). ``options`` go to the env.

    >>> scenario_env(load_scenario("paper3"), "joint", [0, 2]).action_space
    Discrete(25)
    """
    if kind not in ENV_KINDS:
        raise ValueError(f"unknown env kind {kind!r}; choose one of {', '.join(ENV_KINDS)}")
    indices = (
        list(range(scenario.n_robots)) if robots is None else [robots] if isinstance(robots, int) else list(robots)
    )
    for index in indices:
        if not 0 <= index < scenario.n_robots:
            raise IndexError(f"scenario {scenario.name!r} has robots 0..{scenario.n_robots - 1}, not {index}")
    chosen = [scenario.robots[index] for index in indices]
    if kind == "single":
        if len(chosen) != 1:
            raise ValueError(f"a single-robot env takes one robot, got {len(chosen)}; pass robots=<index>")
        return SingleRobotGridEnv(scenario.grid, chosen[0].start, chosen[0].goal, **options)
    return ENV_KINDS[kind](scenario.grid, [r.start for r in chosen], [r.goal for r in chosen], **options)
