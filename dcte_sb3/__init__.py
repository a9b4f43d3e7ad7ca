"""dcte_sb3: the DCTE multi-robot path-planning strategy as a Stable-Baselines3 plugin.

Importing the package registers the Gymnasium ids ``dcte/SingleRobotGrid-v0`` and
``dcte/JointActionGrid-v0``.
"""

from dcte_sb3 import envs as envs
from dcte_sb3.envs import JointActionGridEnv, SingleRobotGridEnv
from dcte_sb3.rl import (
    PERDQN,
    PERQRDQN,
    PrioritizedDictReplayBuffer,
    PrioritizedNStepReplayBuffer,
    PrioritizedReplayBuffer,
)
from dcte_sb3.world import ScenarioError, load_scenario

__version__ = "0.1.0"

__all__ = [
    "PERDQN",
    "PERQRDQN",
    "JointActionGridEnv",
    "PrioritizedDictReplayBuffer",
    "PrioritizedNStepReplayBuffer",
    "PrioritizedReplayBuffer",
    "ScenarioError",
    "SingleRobotGridEnv",
    "__version__",
    "load_scenario",
]
