"""Reinforcement learning on top of Stable-Baselines3: prioritized replay and PERDQN."""

from dcte_sb3.rl.buffers import (
    PrioritizedDictReplayBuffer,
    PrioritizedDictReplayBufferSamples,
    PrioritizedNStepReplayBuffer,
    PrioritizedReplayBuffer,
    PrioritizedReplayBufferSamples,
    PrioritizedSampling,
)
from dcte_sb3.rl.per_dqn import PERDQN
from dcte_sb3.rl.sum_tree import SumTree

__all__ = [
    "PERDQN",
    "PrioritizedDictReplayBuffer",
    "PrioritizedDictReplayBufferSamples",
    "PrioritizedNStepReplayBuffer",
    "PrioritizedReplayBuffer",
    "PrioritizedReplayBufferSamples",
    "PrioritizedSampling",
    "SumTree",
]
