"""Proportional prioritized experience replay (Schaul et al., 2016) for Stable-Baselines3.

Transition i is sampled with probability ``P(i) = p_i**alpha / sum_k p_k**alpha``, where
``p_i = |delta_i| + epsilon`` is its last absolute TD error; a new transition gets the largest
priority seen so far, so it is replayed at least once soon. The bias this brings is corrected by
importance-sampling weights ``w_i = (N * P(i)) ** -beta / max_j w_j`` over the batch, with beta
annealed from ``beta0`` to ``final_beta`` over the training budget (:meth:`anneal_beta`).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.vec_env import VecNormalize

from dcte_sb3.rl.sum_tree import SumTree


class PrioritizedReplayBufferSamples(NamedTuple):
    """SB3's ``ReplayBufferSamples`` fields, then the IS weights and the transitions' indices."""

    observations: th.Tensor
    actions: th.Tensor
    next_observations: th.Tensor
    dones: th.Tensor
    rewards: th.Tensor
    discounts: th.Tensor | None
    weights: th.Tensor
    indices: np.ndarray


class PrioritizedReplayBuffer(ReplayBuffer):
    """A :class:`~stable_baselines3.common.buffers.ReplayBuffer` that samples by priority.

    One sum tree spans every stored transition of every env, indexed ``pos * n_envs + env``.
    Pass it to DQN-style algorithms as ``replay_buffer_class``; :class:`~dcte_sb3.PERDQN` feeds
    the TD errors back through :meth:`update_priorities` and anneals beta.

    :param buffer_size: Max number of transitions (over all envs), as in SB3.
    :param observation_space: Observation space
    :param action_space: Action space
    :param device: PyTorch device
    :param n_envs: Number of parallel environments
    :param optimize_memory_usage: Not supported; must be False.
    :param handle_timeout_termination: Treat time-limit truncations as non-terminal, as in SB3.
    :param alpha: How strongly priorities skew sampling (0 = uniform).
    :param beta0: Initial importance-sampling exponent.
    :param final_beta: Exponent reached at the end of training.
    :param epsilon: Added to every absolute TD error so no transition gets zero priority.
    """

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        device: th.device | str = "auto",
        n_envs: int = 1,
        optimize_memory_usage: bool = False,
        handle_timeout_termination: bool = True,
        alpha: float = 0.6,
        beta0: float = 0.4,
        final_beta: float = 1.0,
        epsilon: float = 1e-6,
    ) -> None:
        if optimize_memory_usage:
            raise ValueError(
                "PrioritizedReplayBuffer does not support optimize_memory_usage=True: that layout "
                "shares observation slots between transitions, which priorities cannot index"
            )
        if alpha < 0:
            raise ValueError(f"alpha must be non-negative, got {alpha}")
        if not 0.0 <= beta0 <= 1.0 or not 0.0 <= final_beta <= 1.0:
            raise ValueError(f"beta0 and final_beta must lie in [0, 1], got {beta0} and {final_beta}")
        if epsilon <= 0:
            raise ValueError(f"epsilon must be positive, got {epsilon}")
        super().__init__(
            buffer_size,
            observation_space,
            action_space,
            device=device,
            n_envs=n_envs,
            optimize_memory_usage=False,
            handle_timeout_termination=handle_timeout_termination,
        )
        self.alpha = alpha
        self.beta0 = beta0
        self.final_beta = final_beta
        self.beta = beta0
        self.epsilon = epsilon
        self.max_priority = 1.0
        self.tree = SumTree(self.buffer_size * self.n_envs)

    @property
    def n_transitions(self) -> int:
        """Number of transitions stored, over all envs."""
        return (self.buffer_size if self.full else self.pos) * self.n_envs

    @property
    def mean_priority(self) -> float:
        """Mean of the stored ``p_i ** alpha`` (0 when empty)."""
        stored = self.n_transitions
        return self.tree.total / stored if stored else 0.0

    def reset(self) -> None:
        super().reset()
        self.tree = SumTree(self.buffer_size * self.n_envs)
        self.max_priority = 1.0

    def add(
        self,
        obs: np.ndarray,
        next_obs: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        slot = self.pos
        super().add(obs, next_obs, action, reward, done, infos)
        indices = slot * self.n_envs + np.arange(self.n_envs, dtype=np.int64)
        self.tree.write(indices, np.full(self.n_envs, self.max_priority**self.alpha))

    def anneal_beta(self, progress: float) -> None:
        """Set beta for training progress in [0, 1] (0 = start: ``beta0``, 1 = end: ``final_beta``)."""
        progress = min(max(progress, 0.0), 1.0)
        self.beta = self.beta0 + progress * (self.final_beta - self.beta0)

    def sample(self, batch_size: int, env: VecNormalize | None = None) -> PrioritizedReplayBufferSamples:
        """Stratified proportional sampling: one draw from each of ``batch_size`` equal slices of the total."""
        if self.n_transitions == 0:
            raise ValueError("cannot sample from an empty PrioritizedReplayBuffer")
        total = self.tree.total
        values = (np.arange(batch_size) + np.random.random(batch_size)) * (total / batch_size)
        indices, priorities = self.tree.find(values)
        probabilities = priorities / total
        weights = (self.n_transitions * probabilities) ** -self.beta
        weights /= weights.max()
        positions, env_indices = np.divmod(indices, self.n_envs)

        next_obs = self._normalize_obs(self.next_observations[positions, env_indices, :], env)
        dones = self.dones[positions, env_indices] * (1 - self.timeouts[positions, env_indices])
        rewards = self._normalize_reward(self.rewards[positions, env_indices].reshape(-1, 1), env)
        return PrioritizedReplayBufferSamples(
            observations=self.to_torch(self._normalize_obs(self.observations[positions, env_indices, :], env)),
            actions=self.to_torch(self.actions[positions, env_indices, :]),
            next_observations=self.to_torch(next_obs),
            dones=self.to_torch(dones.reshape(-1, 1)),
            rewards=self.to_torch(rewards),
            discounts=None,
            weights=self.to_torch(weights.astype(np.float32).reshape(-1, 1)),
            indices=indices,
        )

    def update_priorities(self, indices: np.ndarray, td_errors: np.ndarray | th.Tensor) -> None:
        """Set the priorities of the transitions ``indices`` (as sampled) from their new TD errors."""
        if isinstance(td_errors, th.Tensor):
            td_errors = td_errors.detach().cpu().numpy()
        priorities = np.abs(np.asarray(td_errors, dtype=np.float64)).ravel() + self.epsilon
        largest = float(priorities.max(initial=0.0))
        if not np.isfinite(largest):
            raise ValueError("TD errors must be finite to become priorities")
        self.max_priority = max(self.max_priority, largest)
        # A transition sampled twice in one batch has one TD error, so the unchecked write is safe.
        self.tree.write(np.asarray(indices, dtype=np.int64), priorities**self.alpha)
