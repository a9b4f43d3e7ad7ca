"""QR-DQN (sb3-contrib) with prioritized experience replay."""

from __future__ import annotations

import torch as th
from sb3_contrib import QRDQN

from dcte_sb3.rl.prioritized import PrioritizedOffPolicy


class PERQRDQN(PrioritizedOffPolicy, QRDQN):
    """:class:`sb3_contrib.QRDQN` that trains from the prioritized buffers, as :class:`~dcte_sb3.PERDQN`.

    Takes QRDQN's arguments. Each sample's quantile Huber loss (summed over the current
    quantiles, averaged over the target ones, as sb3-contrib's ``quantile_huber_loss``) is
    weighted by its importance-sampling weight, and that loss is also the sample's new priority:
    for a distributional learner it measures how far the predicted return distribution is from
    its target, which a distance between means would miss. With a buffer that is not prioritized
    it is exactly :class:`QRDQN`.
    """

    def _per_sample_loss(self, replay_data, discounts) -> tuple[th.Tensor, th.Tensor]:
        batch_size = replay_data.rewards.shape[0]
        with th.no_grad():
            next_quantiles = self.quantile_net_target(replay_data.next_observations)
            next_actions = next_quantiles.mean(dim=1, keepdim=True).argmax(dim=2, keepdim=True)
            next_actions = next_actions.expand(batch_size, self.n_quantiles, 1)
            next_quantiles = next_quantiles.gather(dim=2, index=next_actions).squeeze(dim=2)
            target_quantiles = replay_data.rewards + (1 - replay_data.dones) * discounts * next_quantiles
        actions = replay_data.actions[..., None].long().expand(batch_size, self.n_quantiles, 1)
        current_quantiles = self.quantile_net(replay_data.observations).gather(dim=2, index=actions).squeeze(dim=2)
        # sb3-contrib's quantile_huber_loss, reduced per sample instead of over the batch
        midpoints = th.arange(self.n_quantiles, dtype=th.float, device=current_quantiles.device) + 0.5
        cum_prob = midpoints / self.n_quantiles
        delta = target_quantiles.unsqueeze(-2) - current_quantiles.unsqueeze(-1)
        huber = th.where(delta.abs() > 1, delta.abs() - 0.5, delta**2 * 0.5)
        loss = th.abs(cum_prob.view(1, -1, 1) - (delta.detach() < 0).float()) * huber
        per_sample = loss.sum(dim=-2).mean(dim=-1, keepdim=True)
        return per_sample, per_sample.detach()
