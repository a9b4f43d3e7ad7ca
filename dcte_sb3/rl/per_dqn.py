"""DQN with prioritized experience replay, as the DCTE paper trains its networks."""

from __future__ import annotations

import torch as th
from stable_baselines3 import DQN
from torch.nn import functional as F

from dcte_sb3.rl.embedding import EmbeddingDQNPolicy
from dcte_sb3.rl.factored import FactoredDQNPolicy
from dcte_sb3.rl.prioritized import PrioritizedOffPolicy


class PERDQN(PrioritizedOffPolicy, DQN):
    """:class:`stable_baselines3.DQN` that trains from a :class:`PrioritizedReplayBuffer`.

    Takes DQN's arguments. Unless ``replay_buffer_class`` says otherwise it uses the
    prioritized twin of the buffer SB3 would pick: :class:`PrioritizedReplayBuffer`,
    :class:`PrioritizedDictReplayBuffer` for ``Dict`` observations, or
    :class:`PrioritizedNStepReplayBuffer` for ``n_steps > 1`` (configure them with
    ``replay_buffer_kwargs``, e.g. ``{"alpha": 0.6, "beta0": 0.4}``); ``optimize_memory_usage``
    works as in SB3. Each gradient step weights the Huber loss by the
    importance-sampling weights, and the new absolute TD errors become the priorities, written
    back after each draw of ``batches_per_draw`` batches (default 4; 1 writes them back after
    every step, see :class:`~dcte_sb3.rl.prioritized.PrioritizedOffPolicy`). Beta is
    annealed over the ``learn()`` budget, as SB3 anneals exploration: it reaches ``final_beta`` at
    ``total_timesteps``, so a run that a callback stops early (this toolkit's early stopping)
    ends with beta below ``final_beta``. With another buffer class it is exactly :class:`DQN`.

    Logged beside DQN's ``train/loss``: ``train/beta``, ``train/mean_priority`` and
    ``train/td_error`` (mean absolute TD error of the sampled batches).

    Besides DQN's policies it knows ``"FactoredMlpPolicy"``
    (:class:`~dcte_sb3.rl.factored.FactoredDQNPolicy`) for joint actions of several robots and
    ``"EmbeddingMlpPolicy"`` (:class:`~dcte_sb3.rl.embedding.EmbeddingDQNPolicy`) for cell-index
    observations.
    """

    policy_aliases = {
        **DQN.policy_aliases,
        "FactoredMlpPolicy": FactoredDQNPolicy,
        "EmbeddingMlpPolicy": EmbeddingDQNPolicy,
    }

    def _per_sample_loss(self, replay_data, discounts) -> tuple[th.Tensor, th.Tensor]:
        """DQN's Huber loss per sample, and its absolute TD error as the priority."""
        with th.no_grad():
            next_q_values, _ = self.q_net_target(replay_data.next_observations).max(dim=1)
            target_q_values = replay_data.rewards + (1 - replay_data.dones) * discounts * next_q_values.reshape(-1, 1)
        current_q_values = th.gather(self.q_net(replay_data.observations), dim=1, index=replay_data.actions.long())
        per_sample = F.smooth_l1_loss(current_q_values, target_q_values, reduction="none")
        return per_sample, (target_q_values - current_q_values.detach()).abs_()
