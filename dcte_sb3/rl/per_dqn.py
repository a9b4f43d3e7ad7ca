"""DQN with prioritized experience replay, as the DCTE paper trains its networks."""

from __future__ import annotations

import warnings

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3 import DQN
from torch.nn import functional as F

from dcte_sb3.rl.buffers import (
    PrioritizedDictReplayBuffer,
    PrioritizedNStepReplayBuffer,
    PrioritizedReplayBuffer,
    PrioritizedSampling,
)


class PERDQN(DQN):
    """:class:`stable_baselines3.DQN` that trains from a :class:`PrioritizedReplayBuffer`.

    Takes DQN's arguments. Unless ``replay_buffer_class`` says otherwise it uses the
    prioritized twin of the buffer SB3 would pick: :class:`PrioritizedReplayBuffer`,
    :class:`PrioritizedDictReplayBuffer` for ``Dict`` observations, or
    :class:`PrioritizedNStepReplayBuffer` for ``n_steps > 1`` (configure them with
    ``replay_buffer_kwargs``, e.g. ``{"alpha": 0.6, "beta0": 0.4}``); ``optimize_memory_usage``
    works as in SB3. Each gradient step weights the Huber loss by the
    importance-sampling weights and writes the new absolute TD errors back as priorities. Beta is
    annealed over the ``learn()`` budget, as SB3 anneals exploration: it reaches ``final_beta`` at
    ``total_timesteps``, so a run that a callback stops early (this toolkit's early stopping)
    ends with beta below ``final_beta``. With another buffer class it is exactly :class:`DQN`.

    Logged beside DQN's ``train/loss``: ``train/beta``, ``train/mean_priority`` and
    ``train/td_error`` (mean absolute TD error of the sampled batches).
    """

    def _setup_model(self) -> None:
        # The prioritized twin of the buffer SB3's OffPolicyAlgorithm would pick.
        chosen_here = self.replay_buffer_class is None
        if chosen_here:
            if isinstance(self.observation_space, spaces.Dict):
                if self.n_steps > 1:
                    raise ValueError("n-step returns are not supported for Dict observation spaces (as in SB3)")
                self.replay_buffer_class = PrioritizedDictReplayBuffer
            elif self.n_steps > 1:
                self.replay_buffer_class = PrioritizedNStepReplayBuffer
                self.replay_buffer_kwargs = {"n_steps": self.n_steps, "gamma": self.gamma, **self.replay_buffer_kwargs}
            else:
                self.replay_buffer_class = PrioritizedReplayBuffer
        configured = self.replay_buffer_kwargs.get("n_steps") == self.n_steps
        with warnings.catch_warnings():
            if chosen_here or (self.replay_buffer_class is PrioritizedNStepReplayBuffer and configured):
                # SB3 warns that n_steps is ignored with a custom buffer class: here it is not
                # (also when a saved model is loaded, which brings its buffer class along).
                warnings.filterwarnings("ignore", message=".*n_steps=.* is ignored because a custom")
            super()._setup_model()

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        buffer = self.replay_buffer
        if not isinstance(buffer, PrioritizedSampling):
            super().train(gradient_steps, batch_size)
            return
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        buffer.anneal_beta(1.0 - self._current_progress_remaining)

        losses, td_errors = [], []
        for _ in range(gradient_steps):
            replay_data = buffer.sample(batch_size, env=self._vec_normalize_env)
            # n-step samples bring their own discount, gamma ** (steps taken)
            discounts = replay_data.discounts if replay_data.discounts is not None else self.gamma
            with th.no_grad():
                next_q_values, _ = self.q_net_target(replay_data.next_observations).max(dim=1)
                target_q_values = replay_data.rewards + (1 - replay_data.dones) * discounts * next_q_values.reshape(
                    -1, 1
                )
            current_q_values = th.gather(self.q_net(replay_data.observations), dim=1, index=replay_data.actions.long())
            elementwise = F.smooth_l1_loss(current_q_values, target_q_values, reduction="none")
            loss = (replay_data.weights * elementwise).mean()
            losses.append(loss.item())

            self.policy.optimizer.zero_grad()
            loss.backward()
            th.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
            self.policy.optimizer.step()

            errors = (target_q_values - current_q_values).detach().abs().cpu().numpy().ravel()
            buffer.update_priorities(replay_data.indices, errors)
            td_errors.append(errors.mean())

        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/loss", np.mean(losses))
        self.logger.record("train/td_error", np.mean(td_errors))
        self.logger.record("train/beta", buffer.beta)
        self.logger.record("train/mean_priority", buffer.mean_priority)
