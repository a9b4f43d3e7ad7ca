"""Rewards against stepping off a goal a robot has rested on (``rested_leave_reward``,
``rested_return_reward``).
"""

from __future__ import annotations

from typing import Any

from dcte_sb3.stages.replan.settings import JointReplanSettings


def rest_rewards(
    settings: JointReplanSettings, rested: tuple[int, ...], record: dict[str, Any], learned_nothing: bool
) -> dict[str, Any]:
    """The joint-env options that charge a robot for stepping off a goal it has rested on
    (``rested_leave_reward``, ``rested_return_reward``), as recorded; ``{}`` where none apply.
    Where the cheapest plan moves a resting robot anyway (a one-cell corridor), stepping off is
    what the learner must do, and is not held against it; nor once an attempt with the reward
    has ``learned_nothing``, since a plan that steps off beats none."""
    if (
        not settings.rested_leave_reward
        or not any(rested)
        or record.get("resting_robots_stay") is False
        or learned_nothing
    ):
        return {}
    rewards = {"leave_goal_rewards": [settings.rested_leave_reward if r else 0.0 for r in rested]}
    if settings.rested_return_reward is not None:
        rewards["return_to_start_reward"] = settings.rested_return_reward
    record |= rewards
    return rewards
