"""dcte_sb3: the DCTE multi-robot path-planning strategy as a Stable-Baselines3 plugin.

Importing the package registers the Gymnasium ids ``dcte/SingleRobotGrid-v0`` and
``dcte/JointActionGrid-v0``.

The layers, each importing only those before it:

- ``world`` (grids, scenarios, loaders), ``envs`` (the Gymnasium and PettingZoo envs), ``rl``
  (prioritized replay, PERDQN, the trainer);
- ``plans`` (plan types and exact operations), ``search`` (every exact search), ``runtime``
  (run context, workers, train-ahead, cache), ``stages`` (what each stage does), then side by
  side ``pretrain`` (offline training of what runs load pretrained) and ``pipeline`` (the
  orchestration);
- ``baselines`` (joint DQN, CBS), ``tracker`` (the pybullet LIMO executor), ``reports``
  (``result.json``, figures, ``dcte-report``), ``cli`` (the commands);
- and beside them ``config`` (where the Hydra configs live), ``deadline`` (a run's time
  budget), ``memory`` (a run's peak memory).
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
