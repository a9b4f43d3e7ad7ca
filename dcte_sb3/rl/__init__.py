"""Reinforcement learning on top of Stable-Baselines3: prioritized replay, PERDQN and PERQRDQN.

``sum_tree``, ``buffers`` and ``nstep_buffers`` (proportional prioritized replay), ``prioritized`` (what PER adds
to an SB3 algorithm), ``per_dqn`` and ``per_qrdqn`` (the algorithms), ``embedding`` and
``factored`` (Q-networks for cell indices and for joint actions), ``canvas`` (a convolutional
extractor for the ``canvas`` observation), ``resolver`` (the pretrained joint resolver's model and
artefact file), ``callbacks`` (greedy-path
evaluation, early stopping, the deadline), ``agent`` (a model from an ``agent`` config) and
``training`` (:func:`train_on_grid`, the trainer every learned stage uses).
"""

from dcte_sb3.rl.buffers import (
    PrioritizedDictReplayBuffer,
    PrioritizedDictReplayBufferSamples,
    PrioritizedReplayBuffer,
    PrioritizedReplayBufferSamples,
    PrioritizedSampling,
)
from dcte_sb3.rl.nstep_buffers import PrioritizedNStepReplayBuffer
from dcte_sb3.rl.per_dqn import PERDQN
from dcte_sb3.rl.per_qrdqn import PERQRDQN
from dcte_sb3.rl.prioritized import PrioritizedOffPolicy
from dcte_sb3.rl.sum_tree import SumTree

__all__ = [
    "PERDQN",
    "PERQRDQN",
    "PrioritizedDictReplayBuffer",
    "PrioritizedDictReplayBufferSamples",
    "PrioritizedNStepReplayBuffer",
    "PrioritizedOffPolicy",
    "PrioritizedReplayBuffer",
    "PrioritizedReplayBufferSamples",
    "PrioritizedSampling",
    "SumTree",
]
