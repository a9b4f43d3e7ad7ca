"""The pretrained joint resolver: a joint-action PERDQN for a pair in any window up to the
canvas's size, pretrained on the exact search's plans as DQfD pretrains (Hester et al., 2018).

Each gradient step on a batch of the teacher's transitions adds two losses on the Q-network:
the 1-step TD loss against the target network with the paper's rewards (so that the Q-values
are ones DQN can fine-tune from), and the large-margin loss ``max_a [Q(s, a) + margin * (a !=
a_E)] - Q(s, a_E)``, which makes the teacher's action the greedy one by ``margin``. With
DAgger rounds (:func:`dagger_demonstrations`), each round rolls the resolver out greedily on its training windows and
adds, for every state it reached off the teacher's way, the search's action from there (the
teacher asked where the learner goes: DAgger, Ross et al., 2011).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import torch as th
from torch.nn import functional as F

from dcte_sb3.envs import JointActionGridEnv
from dcte_sb3.pretrain.windows import TEACHERS, Window
from dcte_sb3.rl.per_dqn import PERDQN
from dcte_sb3.rl.resolver import greedy_action
from dcte_sb3.search.joint_states import SearchLimitReached


@dataclass(frozen=True)
class PretrainSettings:
    """How the resolver learns from the teacher.

    :param gradient_steps: gradient steps per round of demonstrations.
    :param batch_size: transitions per gradient step.
    :param margin: the large-margin loss's margin (DQfD: 0.8).
    :param td_weight: the TD loss's weight beside the margin loss (DQfD: 1).
    :param target_update_interval: gradient steps between target-network copies.
    """

    gradient_steps: int = 4000
    batch_size: int = 256
    margin: float = 0.8
    td_weight: float = 1.0
    target_update_interval: int = 500


@dataclass
class Demonstrations:
    """Teacher transitions: observation, action, reward, next observation, done."""

    observations: list[np.ndarray]
    actions: list[int]
    rewards: list[float]
    next_observations: list[np.ndarray]
    dones: list[bool]

    @classmethod
    def empty(cls) -> Demonstrations:
        return cls([], [], [], [], [])

    def add_rollout(self, env: JointActionGridEnv, actions: Sequence[int]) -> None:
        """The transitions of ``actions`` from the env's current state."""
        obs = env.encoder.encode(env.positions, env.t)
        for action in actions:
            next_obs, reward, terminated, truncated, _ = env.step(int(action))
            self.observations.append(obs)
            self.actions.append(int(action))
            self.rewards.append(float(reward))
            self.next_observations.append(next_obs)
            self.dones.append(bool(terminated))
            obs = next_obs
            if terminated or truncated:
                break

    def extend(self, other: Demonstrations) -> None:
        """Add ``other``'s transitions after these."""
        for mine, theirs in zip(self._columns(), other._columns()):
            mine.extend(theirs)

    def _columns(self) -> tuple[list, ...]:
        return self.observations, self.actions, self.rewards, self.next_observations, self.dones

    def __len__(self) -> int:
        return len(self.actions)

    def tensors(self) -> tuple[th.Tensor, ...]:
        return (
            th.as_tensor(np.stack(self.observations)),
            th.as_tensor(np.asarray(self.actions, dtype=np.int64)),
            th.as_tensor(np.asarray(self.rewards, dtype=np.float32)),
            th.as_tensor(np.stack(self.next_observations)),
            th.as_tensor(np.asarray(self.dones, dtype=np.float32)),
        )


def teacher_demonstrations(windows: Sequence[Window]) -> Demonstrations:
    """Every window's teacher plan, stepped from its reset."""
    demonstrations = Demonstrations.empty()
    for window in windows:
        env = window.env()
        env.reset(seed=0)
        demonstrations.add_rollout(env, window.teacher)
    return demonstrations


def pretrain_steps(
    model: PERDQN,
    demonstrations: Demonstrations,
    settings: PretrainSettings,
    rng: np.random.Generator,
    on_step: Callable[[dict[str, float]], None] | None = None,
) -> None:
    """``settings.gradient_steps`` DQfD steps on the Q-network of ``model``; ``on_step`` gets
    each step's losses (``train/loss``, ``train/margin_loss``, ``train/td_loss``)."""
    observations, actions, rewards, next_observations, dones = demonstrations.tensors()
    policy, gamma = model.policy, float(model.gamma)
    policy.set_training_mode(True)
    for step in range(settings.gradient_steps):
        batch = th.as_tensor(rng.integers(len(actions), size=settings.batch_size))
        q_values = model.q_net(observations[batch])
        chosen = q_values.gather(1, actions[batch, None]).squeeze(1)
        margins = th.full_like(q_values, settings.margin).scatter_(1, actions[batch, None], 0.0)
        margin_loss = ((q_values + margins).max(dim=1).values - chosen).mean()
        with th.no_grad():
            next_q = model.q_net_target(next_observations[batch]).max(dim=1).values
            target = rewards[batch] + (1.0 - dones[batch]) * gamma * next_q
        td_loss = F.smooth_l1_loss(chosen, target)
        loss = margin_loss + settings.td_weight * td_loss
        policy.optimizer.zero_grad()
        loss.backward()
        th.nn.utils.clip_grad_norm_(policy.parameters(), model.max_grad_norm)
        policy.optimizer.step()
        if (step + 1) % settings.target_update_interval == 0:
            model.q_net_target.load_state_dict(model.q_net.state_dict())
        if on_step is not None:
            losses = {"train/loss": loss, "train/margin_loss": margin_loss, "train/td_loss": td_loss}
            on_step({key: value.item() for key, value in losses.items()})
    policy.set_training_mode(False)


@dataclass(frozen=True)
class Rollout:
    """A greedy rollout in a window: whether it solved it, its cost (each robot's last arrival
    at its goal, summed), and the states it passed (positions, at-goal flags, elapsed steps)."""

    solved: bool
    cost: int | None
    states: tuple[tuple[np.ndarray, np.ndarray, int], ...]


def greedy_rollout(model: PERDQN, env: JointActionGridEnv, masked: bool = False) -> Rollout:
    """The resolver's greedy actions in ``env`` from its reset, to success, its step limit or a
    collision; with ``masked``, among the joint actions that collide with nothing in the next
    step, as stage 3 rolls it out (:func:`~dcte_sb3.rl.resolver.resolver_rollout`)."""
    obs, _ = env.reset(seed=0)
    states = [(env.positions, env.at_goal, 0)]
    choose = greedy_action(model, env, masked)
    # the last step each robot stood off its goal (-1: never): its cost is one step more
    away = np.where((env.positions == env.goals).all(axis=1), -1, 0)
    for step in range(1, env.max_episode_steps + 1):
        obs, _, terminated, truncated, info = env.step(choose(obs))
        if np.any(info["collided"]):
            return Rollout(False, None, tuple(states))
        away[~(env.positions == env.goals).all(axis=1)] = step
        states.append((env.positions, env.at_goal, step))
        if info["is_success"]:
            return Rollout(True, int((away + 1).sum()), tuple(states))
        if terminated or truncated:
            break
    return Rollout(False, None, tuple(states))


def teacher_from(
    env: JointActionGridEnv, state: tuple[np.ndarray, np.ndarray, int], teacher: str = "fewest_steps"
) -> list[int] | None:
    """The named teacher's plan (:data:`~dcte_sb3.pretrain.windows.TEACHERS`) from ``state`` of
    ``env`` (``None``: none, or too many joint states to decide)."""
    try:
        return TEACHERS[teacher](env, start=state[0], elapsed=state[2])
    except SearchLimitReached:
        return None


def dagger_demonstrations(
    model: PERDQN, windows: Sequence[Window], per_window: int = 4, masked: bool = False, teacher: str = "fewest_steps"
) -> Demonstrations:
    """Demonstrations from the states the resolver's greedy rollouts reach: at up to
    ``per_window`` states of each rollout that failed, the search's plan from there."""
    demonstrations = Demonstrations.empty()
    for window in windows:
        env = window.env()
        rollout = greedy_rollout(model, env, masked)
        if rollout.solved:
            continue
        for state in rollout.states[1 : per_window + 1]:
            actions = teacher_from(env, state, teacher)
            if actions:
                env._restore(*state)
                demonstrations.add_rollout(env, actions)
    return demonstrations
