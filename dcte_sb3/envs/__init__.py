"""Gymnasium environments of the toolkit, registered as ``dcte/SingleRobotGrid-v0``,
``dcte/JointActionGrid-v0``, ``dcte/GoalConditionedGrid-v0`` and ``dcte/HindsightGoalGrid-v0`` when
:mod:`dcte_sb3` is imported.

``grid_world`` (the world both envs step; ``grid_inputs`` checks its inputs, ``rendering``
draws it), ``single_robot`` (stage 1's env), ``joint_action``
(stage 3's) with ``codec`` (the paper's joint-action codec), ``goal_conditioned`` (a map's
navigation task), ``observations`` (the encoders), ``reservations`` (confirmed paths as
obstacles), ``vec_env`` (vector envs), ``parallel`` (PettingZoo) and ``factory``
(:func:`scenario_env`)."""

from gymnasium.envs.registration import register, registry

from dcte_sb3.envs.codec import (
    decode_joint_action,
    decode_joint_actions,
    encode_joint_action,
    encode_joint_actions,
)
from dcte_sb3.envs.factory import ENV_KINDS, scenario_env
from dcte_sb3.envs.goal_conditioned import GoalConditionedGridEnv, HindsightGoalGridEnv
from dcte_sb3.envs.grid_world import GridWorldEnv
from dcte_sb3.envs.joint_action import JointActionGridEnv
from dcte_sb3.envs.observations import ENCODERS, GridLayout, ObservationEncoder
from dcte_sb3.envs.parallel import GridParallelEnv, parallel_env
from dcte_sb3.envs.reservations import SpaceTimeReservations, path_footprint
from dcte_sb3.envs.single_robot import SingleRobotGridEnv
from dcte_sb3.envs.vec_env import GridBatchVecEnv, GridDummyVecEnv, make_grid_vec_env

ENV_IDS = {
    "dcte/SingleRobotGrid-v0": "dcte_sb3.envs.single_robot:SingleRobotGridEnv",
    "dcte/JointActionGrid-v0": "dcte_sb3.envs.joint_action:JointActionGridEnv",
    "dcte/GoalConditionedGrid-v0": "dcte_sb3.envs.goal_conditioned:GoalConditionedGridEnv",
    "dcte/HindsightGoalGrid-v0": "dcte_sb3.envs.goal_conditioned:HindsightGoalGridEnv",
}
for _env_id, _entry_point in ENV_IDS.items():
    if _env_id not in registry:
        # The envs truncate episodes themselves (max_episode_steps option), so no TimeLimit here.
        register(id=_env_id, entry_point=_entry_point, disable_env_checker=True)

__all__ = [
    "ENCODERS",
    "ENV_KINDS",
    "ENV_IDS",
    "GoalConditionedGridEnv",
    "GridBatchVecEnv",
    "GridDummyVecEnv",
    "GridLayout",
    "GridParallelEnv",
    "GridWorldEnv",
    "HindsightGoalGridEnv",
    "JointActionGridEnv",
    "ObservationEncoder",
    "SingleRobotGridEnv",
    "SpaceTimeReservations",
    "decode_joint_action",
    "decode_joint_actions",
    "encode_joint_action",
    "encode_joint_actions",
    "make_grid_vec_env",
    "parallel_env",
    "path_footprint",
    "scenario_env",
]
