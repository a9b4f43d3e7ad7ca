"""Prioritized replay of n-step returns: SB3's ``NStepReplayBuffer`` sampled by priority
(:mod:`dcte_sb3.rl.buffers` has the one-step buffers and the sampling they share)."""

from __future__ import annotations

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import NStepReplayBuffer

from dcte_sb3.rl.buffers import PrioritizedReplayBufferSamples, PrioritizedSampling


class PrioritizedNStepReplayBuffer(PrioritizedSampling, NStepReplayBuffer):
    """SB3's :class:`~stable_baselines3.common.buffers.NStepReplayBuffer` sampled by priority:
    each sample is SB3's n-step transition from the sampled slot (its return over up to
    ``n_steps`` rewards, cut at the first termination or truncation, the next observation and
    done flag at its end, and ``discounts = gamma ** steps`` for the bootstrap), so ``n_steps``
    means what it means in SB3 and the TD error that sets a priority is the n-step one.
    :class:`~dcte_sb3.PERDQN` picks it for ``n_steps > 1``. The arguments are
    :class:`PrioritizedReplayBuffer`'s plus SB3's ``n_steps`` and ``gamma``; as in SB3,
    ``optimize_memory_usage`` is not supported."""

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        device: th.device | str = "auto",
        n_envs: int = 1,
        optimize_memory_usage: bool = False,
        handle_timeout_termination: bool = True,
        n_steps: int = 3,
        gamma: float = 0.99,
        alpha: float = 0.6,
        beta0: float = 0.4,
        final_beta: float = 1.0,
        epsilon: float = 1e-6,
    ) -> None:
        if optimize_memory_usage:
            raise ValueError("PrioritizedNStepReplayBuffer does not support optimize_memory_usage=True, as SB3's")
        if n_steps < 1:
            raise ValueError(f"n_steps must be at least 1, got {n_steps}")
        super().__init__(
            buffer_size,
            observation_space,
            action_space,
            device=device,
            n_envs=n_envs,
            handle_timeout_termination=handle_timeout_termination,
            n_steps=n_steps,
            gamma=gamma,
        )
        self._setup_priorities(alpha, beta0, final_beta, epsilon)

    def _sample_drawn(self, positions, env_indices, indices, weights, env) -> PrioritizedReplayBufferSamples:
        # As SB3: the slot before pos is the newest; treat it as truncated (if not done) while
        # sampling, so that no n-step window runs on into the oldest transitions behind it.
        newest = self.pos - 1
        saved = self.timeouts[newest].copy()
        self.timeouts[newest] = np.logical_or(saved, np.logical_not(self.dones[newest]))
        try:
            steps = (positions[:, None] + np.arange(self.n_steps)) % self.buffer_size
            ended = np.logical_or(self.dones[steps, env_indices[:, None]], self.timeouts[steps, env_indices[:, None]])
            last = np.where(ended.any(axis=1), ended.argmax(axis=1), self.n_steps - 1)
            taken = np.arange(self.n_steps) <= last[:, None]
            rewards = self._normalize_reward(self.rewards[steps, env_indices[:, None]], env)
            returns = (rewards * self.gamma ** np.arange(self.n_steps, dtype=np.float32) * taken).sum(axis=1)
            discounts = (self.gamma ** taken.sum(axis=1)).astype(np.float32).reshape(-1, 1)
            ends = (positions + last) % self.buffer_size
            observations, next_observations = self._observations_at(positions, ends, env_indices, env)
            dones = self.dones[ends, env_indices] * (1.0 - self.timeouts[ends, env_indices])
        finally:
            self.timeouts[newest] = saved
        return PrioritizedReplayBufferSamples(
            observations=observations,
            actions=self.to_torch(self.actions[positions, env_indices]),
            next_observations=next_observations,
            dones=self.to_torch(dones.astype(np.float32).reshape(-1, 1)),
            rewards=self.to_torch(returns.astype(np.float32).reshape(-1, 1)),
            discounts=self.to_torch(discounts),
            weights=self.to_torch(weights),
            indices=indices,
        )
