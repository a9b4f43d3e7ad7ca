"""Vector envs for the grid envs: SB3's ``DummyVecEnv`` without its copies, and one that steps
all its copies of an env with one batch of numpy operations.

* :class:`GridDummyVecEnv`: ``DummyVecEnv.step_wait`` returns ``deepcopy(self.buf_infos)`` so
  that an env which changes an info dict or array after returning it cannot change what the
  learner already holds. The grid envs (:class:`~dcte_sb3.envs.GridWorldEnv` and its subclasses)
  return a new info dict with new arrays at every step and never touch them again, so the copy
  only costs time: 7 % of stage 3's trainings under cProfile, 3 % of their time unprofiled, and
  no difference beyond the noise in whole runs (benchmarks/notes/2026-12-24-experiment-log.md). This class returns the
  infos themselves; everything else is ``DummyVecEnv``'s.
* :class:`GridBatchVecEnv`: a step of a grid env is a few dozen numpy calls on arrays of a few
  robots, whose per-call cost, not the arithmetic, is most of its time; stepping 8 copies one
  after the other pays it 8 times. This env steps them all in one call of
  :meth:`~dcte_sb3.envs.GridWorldEnv.advance` and encodes all observations at once
  (:meth:`~dcte_sb3.envs.observations.ObservationEncoder.encode_batch`); resets are each env's
  own, so what a reset draws (exploring starts) is drawn as before. Observations, rewards,
  dones and infos are those of ``DummyVecEnv`` step for step (tests/test_vec_env.py).

:func:`make_grid_vec_env` builds the batched one as SB3's ``make_vec_env`` builds a
``DummyVecEnv``, with SB3's ``VecMonitor`` in place of a ``Monitor`` around each env.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecMonitor
from stable_baselines3.common.vec_env.base_vec_env import VecEnvObs, VecEnvStepReturn

from dcte_sb3.envs.grid_world import GridWorldEnv


class GridDummyVecEnv(DummyVecEnv):
    """A ``DummyVecEnv`` (pass it as ``make_vec_env(..., vec_env_cls=GridDummyVecEnv)``) for envs
    that return a new info dict at every step and never change one they returned."""

    def step_wait(self) -> VecEnvStepReturn:
        # DummyVecEnv.step_wait (stable-baselines3 2.x) but for the copy of the infos
        for env_idx in range(self.num_envs):
            obs, self.buf_rews[env_idx], terminated, truncated, self.buf_infos[env_idx] = self.envs[env_idx].step(  # type: ignore[assignment]
                self.actions[env_idx]
            )
            self.buf_dones[env_idx] = terminated or truncated
            self.buf_infos[env_idx]["TimeLimit.truncated"] = truncated and not terminated
            if self.buf_dones[env_idx]:
                self.buf_infos[env_idx]["terminal_observation"] = obs
                obs, self.reset_infos[env_idx] = self.envs[env_idx].reset()
            self._save_obs(env_idx, obs)
        return self._obs_from_buf(), np.copy(self.buf_rews), np.copy(self.buf_dones), list(self.buf_infos)


class GridBatchVecEnv(GridDummyVecEnv):
    """A :class:`GridDummyVecEnv` whose copies of one grid env step together (see the module
    docstring). The envs must be unwrapped copies of one :class:`~dcte_sb3.envs.GridWorldEnv`
    subclass that keeps the base class's step and observation (``SingleRobotGridEnv``,
    ``JointActionGridEnv``) and the same grid, goals, rules and rewards; other envs step one
    after the other, as in :class:`GridDummyVecEnv` (:attr:`batched` says which). Each env's own
    state follows every step, so ``get_attr`` and ``env_method`` see what a ``DummyVecEnv``'s
    envs would."""

    def __init__(self, env_fns: list[Callable[[], GridWorldEnv]]) -> None:
        super().__init__(env_fns)
        self.batched = _steps_in_one_batch(self.envs)
        self._model = self.envs[0]
        if self.batched:
            self._take_states()

    def reset(self) -> VecEnvObs:
        observations = super().reset()
        if self.batched:
            self._take_states()
        return observations

    def step_wait(self) -> VecEnvStepReturn:
        if not self.batched:
            return super().step_wait()
        model = self._model
        actions = np.asarray(self.actions).reshape(self.num_envs)
        if (actions < 0).any() or (actions >= model.action_space.n).any():
            bad = int(actions[(actions < 0) | (actions >= model.action_space.n)][0])
            raise ValueError(f"action {bad!r} is not in {model.action_space}")
        step = model.advance(
            self._positions, model.robot_moves_batch(actions), self._at_goal, self._t, self._elapsed, self._flat_starts
        )
        rewards = step.rewards.sum(axis=1)
        if model.reward_shaping:
            potentials = model.potentials(step.positions)
            rewards = rewards + (model.shaping_gamma * potentials - self._potentials)
            self._potentials = potentials
        self._positions, self._at_goal = step.positions, step.at_goal
        self._t = self._t + 1
        self._elapsed = self._elapsed + 1
        observations = model.encoder.encode_batch(step.positions, self._t)
        dones = step.terminated | step.truncated
        infos: list[dict] = []
        for env_idx, env in enumerate(self.envs):
            env._previous_positions, env._positions = env._positions, step.positions[env_idx]
            env._at_goal = step.at_goal[env_idx]
            env._t, env._elapsed = int(self._t[env_idx]), int(self._elapsed[env_idx])
            if model.reward_shaping:
                env._current_potential = float(self._potentials[env_idx])
            info = env._info(step.collided[env_idx])
            info["TimeLimit.truncated"] = bool(step.truncated[env_idx])
            if dones[env_idx]:
                info["terminal_observation"] = observations[env_idx].copy()
                observations[env_idx], self.reset_infos[env_idx] = env.reset()
                self._take_state(env_idx)
            infos.append(info)
        return observations, rewards.astype(np.float32), dones, infos

    def _take_states(self) -> None:
        """The episode state of every env, stacked."""
        envs = self.envs
        self._positions = np.stack([env._positions for env in envs])
        self._at_goal = np.stack([env._at_goal for env in envs])
        self._t = np.array([env._t for env in envs], dtype=np.int64)
        self._elapsed = np.array([env._elapsed for env in envs], dtype=np.int64)
        self._flat_starts = np.stack([env._flat_starts for env in envs])
        self._potentials = np.array([env._current_potential for env in envs], dtype=np.float64)

    def _take_state(self, env_idx: int) -> None:
        """The episode state of env ``env_idx``, after its reset."""
        env = self.envs[env_idx]
        # new arrays, not writes into the old: the infos handed out hold views of them
        self._positions = self._positions.copy()
        self._at_goal = self._at_goal.copy()
        self._positions[env_idx], self._at_goal[env_idx] = env._positions, env._at_goal
        self._flat_starts[env_idx] = env._flat_starts
        self._t[env_idx], self._elapsed[env_idx] = env._t, env._elapsed
        self._potentials[env_idx] = env._current_potential


def _steps_in_one_batch(envs: list) -> bool:
    """Whether ``envs`` are copies of one grid env whose steps :meth:`GridWorldEnv.advance` batches."""
    first = envs[0]
    kind = type(first)
    if not isinstance(first, GridWorldEnv) or kind.step is not GridWorldEnv.step:
        return False
    if kind._observation is not GridWorldEnv._observation or kind.move_robots is not GridWorldEnv.move_robots:
        return False
    return all(type(env) is kind and _same_rules(first, env) for env in envs[1:])


def _same_rules(a: GridWorldEnv, b: GridWorldEnv) -> bool:
    """Whether two grid envs step alike from the same state (the starts aside: a reset sets them)."""
    settings = (
        "max_episode_steps",
        "terminate_on_collision",
        "terminate_on_hit",
        "park_at_goal",
        "reward_shaping",
        "shaping_gamma",
        "goal_reward",
        "move_reward",
        "collision_reward",
        "return_to_start_reward",
        "start_time",
    )
    if any(getattr(a, name) != getattr(b, name) for name in settings) or type(a.encoder) is not type(b.encoder):
        return False
    arrays = ("blocked", "goals", "goal_from", "_distances")
    if not all(np.array_equal(getattr(a, name), getattr(b, name)) for name in arrays):
        return False
    if (a.leave_goal_rewards is None) != (b.leave_goal_rewards is None) or (
        a.leave_goal_rewards is not None and not np.array_equal(a.leave_goal_rewards, b.leave_goal_rewards)
    ):
        return False
    if (a.reservations is None) != (b.reservations is None):
        return False
    return a.reservations is None or np.array_equal(a.reservations.holder, b.reservations.holder)


def make_grid_vec_env(make_env: Callable[[], GridWorldEnv], n_envs: int = 1, seed: int | None = None) -> VecEnv:
    """``n_envs`` copies of ``make_env()`` in a :class:`GridBatchVecEnv` under SB3's
    ``VecMonitor``, seeded as ``make_vec_env`` seeds a ``DummyVecEnv``: env i's action space
    with ``seed + i`` and its first reset with ``seed + i``."""

    def copy_of(rank: int) -> Callable[[], GridWorldEnv]:
        def make() -> GridWorldEnv:
            env = make_env()
            if seed is not None:
                env.action_space.seed(seed + rank)
            return env

        return make

    vec_env = GridBatchVecEnv([copy_of(rank) for rank in range(n_envs)])
    vec_env.seed(seed)
    return VecMonitor(vec_env)
