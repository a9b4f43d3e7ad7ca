"""What prioritized replay adds to a DQN-family algorithm of SB3 or sb3-contrib: the buffer choice
and the importance-weighted training loop, around each algorithm's own per-sample loss."""

from __future__ import annotations

import warnings
from abc import abstractmethod
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces

from dcte_sb3.rl.buffers import (
    PrioritizedDictReplayBuffer,
    PrioritizedReplayBuffer,
    PrioritizedSampling,
)
from dcte_sb3.rl.nstep_buffers import PrioritizedNStepReplayBuffer


class PrioritizedOffPolicy:
    """Mixed in before an SB3 off-policy algorithm class (``class PERDQN(PrioritizedOffPolicy, DQN)``).

    Unless ``replay_buffer_class`` says otherwise the algorithm gets the prioritized twin of the
    buffer SB3 would pick: :class:`PrioritizedReplayBuffer`, :class:`PrioritizedDictReplayBuffer`
    for ``Dict`` observations, or :class:`PrioritizedNStepReplayBuffer` for ``n_steps > 1``. Each
    gradient step weights the per-sample loss (:meth:`_per_sample_loss`) by the
    importance-sampling weights and writes the samples' new priorities back; beta is annealed
    over the ``learn()`` budget. With a buffer that is not prioritized, ``train`` is the
    algorithm's own.

    :param batches_per_draw: How many gradient steps' batches are drawn at once from the same
        priorities (:meth:`PrioritizedSampling.sample_batches`), their new priorities written
        back after the last of them; a transition drawn in two of them keeps the later TD
        error. 1 writes them back after every step, as Schaul et al. The sum tree's numpy calls
        run cold between torch's gradient steps, so their number, not their size, is what PER
        costs. The default 4 is one ``train`` call of the tuned preset's stage 1 (4 gradient
        steps per 32 new transitions) and two of its stage 3 (8). Measured
        (benchmarks/notes/2026-12-24-experiment-log.md): PER's throughput cost against DQN 6.9 % with 4 or more, 24.3 %
        with 1; paper3's 20 DCTE runs 19 of 20 at the optimum with 1 and with 4, 16 with 8.
    """

    def __init__(self, *args: Any, batches_per_draw: int = 4, **kwargs: Any) -> None:
        if batches_per_draw < 1:
            raise ValueError(f"batches_per_draw must be at least 1, got {batches_per_draw}")
        self.batches_per_draw = batches_per_draw
        super().__init__(*args, **kwargs)  # type: ignore[call-arg]

    # set by the SB3 algorithm this is mixed into
    replay_buffer: Any
    replay_buffer_class: Any
    replay_buffer_kwargs: dict
    observation_space: spaces.Space
    n_steps: int
    gamma: float
    policy: Any
    max_grad_norm: float | None
    _n_updates: int
    _current_progress_remaining: float
    _vec_normalize_env: Any

    def _setup_model(self) -> None:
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
            super()._setup_model()  # type: ignore[misc]

    @abstractmethod
    def _per_sample_loss(self, replay_data: Any, discounts: th.Tensor | float) -> tuple[th.Tensor, th.Tensor]:
        """The loss of each sample, shaped as the IS weights ``(batch, 1)``, with gradients, and
        its new priority before ``epsilon`` and ``alpha`` (``batch`` values, detached).

        Same shapes as the weights, so weighting adds one multiplication to the autograd graph
        and no reshapes, which every gradient step would pay for (benchmarks/per_overhead.py)."""

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        buffer = self.replay_buffer
        if not isinstance(buffer, PrioritizedSampling):
            super().train(gradient_steps, batch_size)  # type: ignore[misc]
            return
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)  # type: ignore[attr-defined]
        buffer.anneal_beta(1.0 - self._current_progress_remaining)

        optimizer = self.policy.optimizer
        # The optimizer's parameters are the online network's: the only ones with gradients.
        # SB3 clips over policy.parameters(), which walks both networks' modules at every step.
        parameters = [p for group in optimizer.param_groups for p in group["params"]]
        losses, td_errors = [], []
        for first in range(0, gradient_steps, self.batches_per_draw):
            n_batches = min(self.batches_per_draw, gradient_steps - first)
            batches = buffer.sample_batches(batch_size, n_batches, env=self._vec_normalize_env)
            new_priorities = []
            for replay_data in batches:
                # n-step samples bring their own discount, gamma ** (steps taken)
                discounts = replay_data.discounts if replay_data.discounts is not None else self.gamma
                per_sample, priorities = self._per_sample_loss(replay_data, discounts)
                loss = (replay_data.weights * per_sample).mean()
                losses.append(loss.item())
                new_priorities.append(priorities)

                optimizer.zero_grad()
                loss.backward()
                if self.max_grad_norm is not None:
                    th.nn.utils.clip_grad_norm_(parameters, self.max_grad_norm)
                optimizer.step()

            errors = th.cat(new_priorities).cpu().numpy().ravel()
            buffer.update_priorities(np.concatenate([replay_data.indices for replay_data in batches]), errors)
            td_errors.append(errors)

        self._n_updates += gradient_steps
        logger = self.logger  # type: ignore[attr-defined]
        logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        logger.record("train/loss", np.mean(losses))
        logger.record("train/td_error", np.concatenate(td_errors).mean())
        logger.record("train/beta", buffer.beta)
        logger.record("train/mean_priority", buffer.mean_priority)
