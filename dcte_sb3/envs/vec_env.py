"""SB3's ``DummyVecEnv`` for the grid envs, without its deep copy of every step's infos.

``DummyVecEnv.step_wait`` returns ``deepcopy(self.buf_infos)`` so that an env which changes an
info dict or array after returning it cannot change what the learner already holds. The grid
envs (:class:`~dcte_sb3.envs.GridWorldEnv` and its subclasses) return a new info dict with new
arrays at every step and never touch them again, so the copy only costs time: 7 % of stage 3's
trainings under cProfile, 3 % of their time unprofiled, and no difference beyond the noise in
whole runs (benchmarks/README.md). This class returns the infos themselves; everything else is
``DummyVecEnv``'s.
"""

from __future__ import annotations

import numpy as np
from stable_baselines3.common.vec_env import DummyVecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvStepReturn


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
