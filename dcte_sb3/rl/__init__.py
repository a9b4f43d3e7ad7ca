"""Reinforcement learning on top of Stable-Baselines3: prioritized replay, PERDQN and PERQRDQN."""

from dcte_sb3.rl.buffers import (
    PrioritizedDictReplayBuffer,
    PrioritizedDictReplayBufferSamples,
    PrioritizedNStepReplayBuffer,
    PrioritizedReplayBuffer,
    PrioritizedReplayBufferSamples,
    PrioritizedSampling,
)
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
