"""Proportional prioritized experience replay (Schaul et al., 2016) for Stable-Baselines3.

Transition i is sampled with probability ``P(i) = p_i**alpha / sum_k p_k**alpha``, where
``p_i = |delta_i| + epsilon`` is its last absolute TD error; a new transition gets the largest
priority seen so far, so it is replayed at least once soon. The bias this brings is corrected by
importance-sampling weights ``w_i = (N * P(i)) ** -beta / max_j w_j`` over the batch, with beta
annealed from ``beta0`` to ``final_beta`` over the training budget (:meth:`anneal_beta`).

Three buffers, one for each of SB3's DQN replay buffers, chosen by :class:`~dcte_sb3.PERDQN` the
way SB3 chooses its own:

==================================  ==========================================================
:class:`PrioritizedReplayBuffer`      SB3's ``ReplayBuffer``, ``optimize_memory_usage`` included
:class:`PrioritizedDictReplayBuffer`  SB3's ``DictReplayBuffer``, for ``Dict`` observations
:class:`PrioritizedNStepReplayBuffer` SB3's ``NStepReplayBuffer``: n-step returns, whose TD
                                      error (the n-step one) sets the priority
==================================  ==========================================================

The last is in :mod:`dcte_sb3.rl.nstep_buffers`. Each keeps SB3's storage and adds one sum tree
over every stored transition of every env, indexed ``pos * n_envs + env``.
"""

from __future__ import annotations

from abc import abstractmethod
from typing import Any, NamedTuple

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import DictReplayBuffer, ReplayBuffer
from stable_baselines3.common.type_aliases import TensorDict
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


class PrioritizedDictReplayBufferSamples(NamedTuple):
    """SB3's ``DictReplayBufferSamples`` fields, then the IS weights and the transitions' indices."""

    observations: TensorDict
    actions: th.Tensor
    next_observations: TensorDict
    dones: th.Tensor
    rewards: th.Tensor
    discounts: th.Tensor | None
    weights: th.Tensor
    indices: np.ndarray


def _split(value: Any, n_batches: int) -> list[Any]:
    """A sample field cut into ``n_batches`` consecutive batches (views, no copies)."""
    if value is None:
        return [None] * n_batches
    if isinstance(value, dict):
        parts = {key: _split(part, n_batches) for key, part in value.items()}
        return [{key: part[batch] for key, part in parts.items()} for batch in range(n_batches)]
    if isinstance(value, np.ndarray):
        return np.split(value, n_batches)
    return list(value.chunk(n_batches))


class PrioritizedSampling:
    """The priority logic shared by the three buffers; they mix it in before their SB3 base.

    :param alpha: How strongly priorities skew sampling (0 = uniform).
    :param beta0: Initial importance-sampling exponent.
    :param final_beta: Exponent reached at the end of training.
    :param epsilon: Added to every absolute TD error so no transition gets zero priority.
    """

    buffer_size: int
    n_envs: int
    pos: int
    full: bool

    def _setup_priorities(self, alpha: float, beta0: float, final_beta: float, epsilon: float) -> None:
        if alpha < 0:
            raise ValueError(f"alpha must be non-negative, got {alpha}")
        if not 0.0 <= beta0 <= 1.0 or not 0.0 <= final_beta <= 1.0:
            raise ValueError(f"beta0 and final_beta must lie in [0, 1], got {beta0} and {final_beta}")
        if epsilon <= 0:
            raise ValueError(f"epsilon must be positive, got {epsilon}")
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
        super().reset()  # type: ignore[misc]
        self.tree = SumTree(self.buffer_size * self.n_envs)
        self.max_priority = 1.0

    def _slot_indices(self, slot: int) -> np.ndarray:
        return slot * self.n_envs + np.arange(self.n_envs, dtype=np.int64)

    def add(self, *args: Any, **kwargs: Any) -> None:
        slot = self.pos
        super().add(*args, **kwargs)  # type: ignore[misc]
        self.tree.write(self._slot_indices(slot), np.full(self.n_envs, self.max_priority**self.alpha))

    def anneal_beta(self, progress: float) -> None:
        """Set beta for training progress in [0, 1] (0 = start: ``beta0``, 1 = end: ``final_beta``)."""
        progress = min(max(progress, 0.0), 1.0)
        self.beta = self.beta0 + progress * (self.final_beta - self.beta0)

    def _draw(self, batch_size: int, n_batches: int = 1) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``n_batches`` batches of stratified proportional sampling, one after the other: each
        draws once from each of ``batch_size`` equal slices of the total. Returns positions, env
        indices, the tree indices and the IS weights (normalised within each batch)."""
        if self.n_transitions == 0:
            raise ValueError(f"cannot sample from an empty {type(self).__name__}")
        total = self.tree.total
        strata = np.tile(np.arange(batch_size), n_batches)
        values = (strata + np.random.random(batch_size * n_batches)) * (total / batch_size)
        indices, priorities = self.tree.find(values)
        # (N * P(i)) ** -beta over its batch maximum, which is the batch's smallest priority's
        priorities = priorities.reshape(n_batches, batch_size)
        weights = (priorities / priorities.min(axis=1, keepdims=True)) ** -self.beta
        positions, env_indices = np.divmod(indices, self.n_envs)
        return positions, env_indices, indices, weights.astype(np.float32).reshape(-1, 1)

    def sample_batches(self, batch_size: int, n_batches: int, env: VecNormalize | None = None) -> list[Any]:
        """``n_batches`` batches as :meth:`sample` returns them, all drawn from the current
        priorities and gathered in one pass, as if sampled one after the other with no
        :meth:`update_priorities` between them (:class:`~dcte_sb3.PERDQN` trains on them in turn).

        One draw and one gather make as many numpy calls as one :meth:`sample`: between torch's
        gradient steps those calls run cold, so their number is what sampling costs
        (benchmarks/per_overhead.py)."""
        samples = self._sample_drawn(*self._draw(batch_size, n_batches), env)
        if n_batches == 1:
            return [samples]
        fields = [_split(value, n_batches) for value in samples]
        return [type(samples)(*(field[batch] for field in fields)) for batch in range(n_batches)]

    def sample(self, batch_size: int, env: VecNormalize | None = None) -> Any:
        """A batch of ``batch_size`` transitions drawn by priority, with their IS weights and indices."""
        return self._sample_drawn(*self._draw(batch_size), env)

    @abstractmethod
    def _sample_drawn(
        self, positions: np.ndarray, env_indices: np.ndarray, indices: np.ndarray, weights: np.ndarray, env: Any
    ) -> Any:
        """The samples at the drawn ``positions`` and ``env_indices``, with ``weights`` and ``indices``."""

    def update_priorities(self, indices: np.ndarray, td_errors: np.ndarray | th.Tensor) -> None:
        """Set the priorities of the transitions ``indices`` (as sampled) from their new TD errors;
        for an index given more than once, the last TD error counts."""
        if isinstance(td_errors, th.Tensor):
            td_errors = td_errors.detach().cpu().numpy()
        priorities = np.abs(np.asarray(td_errors, dtype=np.float64)).ravel() + self.epsilon
        largest = float(priorities.max(initial=0.0))
        if not np.isfinite(largest):
            raise ValueError("TD errors must be finite to become priorities")
        self.max_priority = max(self.max_priority, largest)
        # A transition drawn in several batches of one draw (sample_batches) has several TD
        # errors: the last, from the latest network, wins.
        self.tree.write_last(np.asarray(indices, dtype=np.int64).ravel(), priorities**self.alpha)

    def _observations_at(
        self, positions: np.ndarray, next_positions: np.ndarray, env_indices: np.ndarray, env: VecNormalize | None
    ) -> tuple[Any, Any]:
        """Observations at ``positions`` and next observations of the transitions at
        ``next_positions`` (array storage; the Dict buffer overrides this)."""
        if self.optimize_memory_usage:
            next_obs = self.observations[(next_positions + 1) % self.buffer_size, env_indices]
        else:
            next_obs = self.next_observations[next_positions, env_indices]
        return (
            self.to_torch(self._normalize_obs(self.observations[positions, env_indices], env)),
            self.to_torch(self._normalize_obs(next_obs, env)),
        )

    def _flat_samples(
        self, positions: np.ndarray, env_indices: np.ndarray, next_positions: np.ndarray, env: VecNormalize | None
    ) -> tuple[Any, th.Tensor, Any, th.Tensor, th.Tensor]:
        """Observations, actions, next observations, dones and rewards of one-step transitions."""
        observations, next_observations = self._observations_at(positions, next_positions, env_indices, env)
        dones = self.dones[positions, env_indices] * (1 - self.timeouts[positions, env_indices])
        rewards = self._normalize_reward(self.rewards[positions, env_indices].reshape(-1, 1), env)
        return (
            observations,
            self.to_torch(self.actions[positions, env_indices]),
            next_observations,
            self.to_torch(dones.reshape(-1, 1)),
            self.to_torch(rewards),
        )


class PrioritizedReplayBuffer(PrioritizedSampling, ReplayBuffer):
    """A :class:`~stable_baselines3.common.buffers.ReplayBuffer` that samples by priority.

    Pass it to DQN-style algorithms as ``replay_buffer_class``; :class:`~dcte_sb3.PERDQN` uses it
    by default, feeds the TD errors back through :meth:`update_priorities` and anneals beta.

    With ``optimize_memory_usage=True`` (SB3's layout, half the observation memory) a
    transition's next observation is the following slot's observation. Adding at slot ``p``
    writes slot ``p + 1``'s observation, which breaks the old transition still stored there: that
    slot's priority is set to zero, so it is never sampled, until its own transition is added and
    it gets a priority again. Since only the slot about to be written can be broken this way,
    sampling can never return a stale next observation.

    :param buffer_size: Max number of transitions (over all envs), as in SB3.
    :param observation_space: Observation space
    :param action_space: Action space
    :param device: PyTorch device
    :param n_envs: Number of parallel environments
    :param optimize_memory_usage: SB3's memory-efficient layout (see above); as in SB3 it needs
        ``handle_timeout_termination=False``.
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
        super().__init__(
            buffer_size,
            observation_space,
            action_space,
            device=device,
            n_envs=n_envs,
            optimize_memory_usage=optimize_memory_usage,
            handle_timeout_termination=handle_timeout_termination,
        )
        self._setup_priorities(alpha, beta0, final_beta, epsilon)

    def add(self, *args: Any, **kwargs: Any) -> None:
        super().add(*args, **kwargs)
        if self.optimize_memory_usage:
            # slot pos (the next to be written) now holds the new next observation, not its own
            self.tree.write(self._slot_indices(self.pos), np.zeros(self.n_envs))

    def _sample_drawn(self, positions, env_indices, indices, weights, env) -> PrioritizedReplayBufferSamples:
        samples = self._flat_samples(positions, env_indices, positions, env)
        return PrioritizedReplayBufferSamples(*samples, None, self.to_torch(weights), indices)


class PrioritizedDictReplayBuffer(PrioritizedSampling, DictReplayBuffer):
    """A :class:`~stable_baselines3.common.buffers.DictReplayBuffer` that samples by priority:
    :class:`~dcte_sb3.PERDQN` picks it for ``Dict`` observation spaces (``MultiInputPolicy``),
    as SB3 picks ``DictReplayBuffer``. The arguments are :class:`PrioritizedReplayBuffer`'s;
    as in SB3, ``optimize_memory_usage`` is not supported."""

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Dict,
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
        if not isinstance(observation_space, spaces.Dict):
            raise ValueError(
                f"PrioritizedDictReplayBuffer needs a Dict observation space, got {observation_space}; "
                "use PrioritizedReplayBuffer"
            )
        if optimize_memory_usage:
            raise ValueError("PrioritizedDictReplayBuffer does not support optimize_memory_usage=True, as SB3's")
        super().__init__(
            buffer_size,
            observation_space,
            action_space,
            device=device,
            n_envs=n_envs,
            optimize_memory_usage=False,
            handle_timeout_termination=handle_timeout_termination,
        )
        self._setup_priorities(alpha, beta0, final_beta, epsilon)

    def _observations_at(
        self, positions: np.ndarray, next_positions: np.ndarray, env_indices: np.ndarray, env: VecNormalize | None
    ) -> tuple[TensorDict, TensorDict]:
        observations = self._normalize_obs({k: v[positions, env_indices] for k, v in self.observations.items()}, env)
        next_observations = self._normalize_obs(
            {k: v[next_positions, env_indices] for k, v in self.next_observations.items()}, env
        )
        return (
            {key: self.to_torch(value) for key, value in observations.items()},
            {key: self.to_torch(value) for key, value in next_observations.items()},
        )

    def _sample_drawn(self, positions, env_indices, indices, weights, env) -> PrioritizedDictReplayBufferSamples:
        samples = self._flat_samples(positions, env_indices, positions, env)
        return PrioritizedDictReplayBufferSamples(*samples, None, self.to_torch(weights), indices)
