"""Greedy-rollout evaluation and early stopping for path-learning agents, and the run's deadline."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback

from dcte_sb3.deadline import Deadline
from dcte_sb3.envs.grid_world import GridWorldEnv
from dcte_sb3.world.grid import Cell


@dataclass(frozen=True)
class GreedyRollout:
    """The deterministic policy's episode: ``positions[t][i]`` is robot i's cell at step t.

    ``rested[i]``, when given, is how many steps robot i had already rested on its goal before
    the episode (an episode that replans a window of a longer plan): if it leaves its goal, it
    arrives anew, and those steps count in its cost as well.
    """

    positions: list[list[Cell]]
    success: bool
    collided: bool
    rested: tuple[int, ...] = ()

    @property
    def solved(self) -> bool:
        """Every robot reached its goal without a collision on the way."""
        return self.success and not self.collided

    @property
    def steps(self) -> int:
        return len(self.positions) - 1

    @property
    def cost(self) -> int:
        """Sum over robots of the step from which each stays on its final cell, plus ``rested``
        of each robot that left its goal: the sum of costs of the rollout (for one robot, its
        steps)."""
        total = 0
        for robot in range(len(self.positions[0])):
            final = self.positions[-1][robot]
            arrival = len(self.positions) - 1
            while arrival > 0 and self.positions[arrival - 1][robot] == final:
                arrival -= 1
            total += arrival
            if arrival > 0 and self.rested:
                total += self.rested[robot]
        return total

    def path(self, robot: int = 0) -> list[Cell]:
        return [step[robot] for step in self.positions]


def greedy_rollout(
    model: BaseAlgorithm,
    env: GridWorldEnv,
    options: dict | None = None,
    act: Callable[[Any], int] | None = None,
    stop_at_collision: bool = False,
) -> GreedyRollout:
    """Run one episode of ``model``'s greedy policy in ``env`` (reset with seed 0 and ``options``).

    When the observation is a ``Discrete`` index (the ``cell`` observation), the greedy action of
    every index comes from batched forward passes before the episode, instead of one ``predict``
    per step: a deterministic policy's action depends on the observation alone, so the actions
    are the same, and a rollout of up to 2 x the shortest distance + 10 steps, every
    ``check_freq`` steps of a training, costs a few batched passes.

    :param act: the action for an observation, where it is not the plain greedy one (the
        resolver's, among the safe joint actions).
    :param stop_at_collision: end the episode at its first collision (it is unsolved then).

    An env whose robots all count as on their goals at its reset is solved with no step: the
    rollout is that one position. (A window of stage 3 can be such an env: each robot
    back at its cell where the window ends. The env plays on from its reset, so the episode it
    would play steps away and back, and no such episode is a valid plan:
    :func:`~dcte_sb3.search.joint_rules.is_valid_joint_plan`.)
    """
    obs, info = env.reset(seed=0, options=options)
    positions = [[tuple(map(int, cell)) for cell in info["positions"]]]
    if info["is_success"]:
        return GreedyRollout(positions=positions, success=True, collided=False)
    act = act or _greedy_policy(model, env.observation_space)
    collided = False
    while True:
        obs, _, terminated, truncated, info = env.step(act(obs))
        positions.append([tuple(map(int, cell)) for cell in info["positions"]])
        collided |= bool(np.any(info["collided"]))
        if terminated or truncated or (collided and stop_at_collision):
            return GreedyRollout(positions=positions, success=bool(info["is_success"]), collided=collided)


# Observations per batched pass: bounds the one-hot batch MlpPolicy builds from Discrete indices.
_TABLE_BATCH = 1024


def _greedy_policy(model: BaseAlgorithm, observation_space: spaces.Space) -> Callable[[Any], int]:
    """``model``'s greedy action for an observation: a table for a ``Discrete`` space, else ``predict``."""
    if not isinstance(observation_space, spaces.Discrete):
        return lambda obs: int(model.predict(obs, deterministic=True)[0])
    start = int(observation_space.start)
    indices = np.arange(start, start + int(observation_space.n))
    table = np.concatenate(
        [
            model.predict(indices[first : first + _TABLE_BATCH], deterministic=True)[0]
            for first in range(0, len(indices), _TABLE_BATCH)
        ]
    )
    return lambda obs: int(table[int(obs) - start])


def _better(rollout: GreedyRollout, than: GreedyRollout) -> bool:
    return (rollout.cost, rollout.steps) < (than.cost, than.steps)


class GreedyPathCallback(BaseCallback):
    """Every ``check_freq`` env steps, roll out the greedy policy in ``eval_env``.

    Logs ``eval/success``, ``eval/greedy_path_length`` (steps of the rollout) and
    ``eval/greedy_cost`` (its sum of costs, :attr:`GreedyRollout.cost`). A rollout counts once
    it is solved: every robot at its goal, no collision on the way (an env that does not end
    episodes at collisions can reach the goal after bumping). A solved rollout improves on the
    best one by a lower sum of costs, or the same with fewer steps: with several robots the
    steps are the slowest robot's, and a plan can keep them while another robot detours. With
    ``patience`` set, training stops once a rollout is solved and ``patience`` further checks
    have not improved on it, or at once when its sum of costs is as low as any solution's can
    be (``lowest_cost``). ``first_success_step`` and ``best`` record what was found. With
    ``refine``, a solved rollout is judged, and kept, as ``refine`` makes it (stage 3 drops the
    waits its plan does not need).

    :param eval_env: an unwrapped grid env with the task's start, goal and reservations.
    :param check_freq: env steps (summed over the vec env's envs) between checks.
    :param patience: checks without improvement after the first success before stopping;
        ``None`` trains the full budget.
    :param lowest_cost: a lower bound on any solution's sum of costs (the sum of the robots'
        shortest-path distances; for one robot, its own); with ``patience`` set, training stops
        at once when a rollout reaches it, since it cannot improve.
    :param give_up_after: env steps after which a training that has not solved a single
        rollout stops (``gave_up`` is then set); ``None`` never gives up.
    :param refine: maps a solved rollout to a solved rollout as good or better.
    """

    def __init__(
        self,
        eval_env: GridWorldEnv,
        check_freq: int = 500,
        patience: int | None = 2,
        verbose: int = 0,
        lowest_cost: int | None = None,
        give_up_after: int | None = None,
        refine: Callable[[GreedyRollout], GreedyRollout] | None = None,
    ):
        super().__init__(verbose)
        if check_freq < 1:
            raise ValueError(f"check_freq must be at least 1, got {check_freq}")
        if patience is not None and patience < 0:
            raise ValueError(f"patience must be non-negative or None, got {patience}")
        self.eval_env = eval_env
        self.check_freq = check_freq
        self.patience = patience
        self.lowest_cost = lowest_cost
        if give_up_after is not None and give_up_after < 1:
            raise ValueError(f"give_up_after must be at least 1 or None, got {give_up_after}")
        self.give_up_after = give_up_after
        self.refine = refine
        self.gave_up = False
        #: the training ended because a plan reached ``lowest_cost``, not on its patience
        self.stopped_at_lowest_cost = False
        self.best: GreedyRollout | None = None
        self.first_success_step: int | None = None
        self.checks_without_improvement = 0
        self._next_check = check_freq

    def _on_step(self) -> bool:
        if self.num_timesteps < self._next_check:
            return True
        self._next_check = self.num_timesteps + self.check_freq
        rollout = greedy_rollout(self.model, self.eval_env)
        self.logger.record("eval/success", float(rollout.solved))
        self.logger.record("eval/greedy_path_length", rollout.steps)
        self.logger.record("eval/greedy_cost", rollout.cost)
        if rollout.solved and self.refine is not None:
            rollout = self.refine(rollout)
            self.logger.record("eval/refined_cost", rollout.cost)
        if rollout.solved:
            if self.first_success_step is None:
                self.first_success_step = self.num_timesteps
            if self.best is None or _better(rollout, self.best):
                self.best = rollout
                self.checks_without_improvement = 0
            else:
                self.checks_without_improvement += 1
        optimal = self.best is not None and self.lowest_cost is not None and self.best.cost <= self.lowest_cost
        stop = (
            self.patience is not None
            and self.best is not None
            and (optimal or self.checks_without_improvement >= self.patience)
        )
        self.stopped_at_lowest_cost = stop and optimal
        if stop and self.verbose:
            best = self.best
            print(f"early stop at {self.num_timesteps} steps: greedy plan of {best.steps} steps, cost {best.cost}")
        if self.best is None and self.give_up_after is not None and self.num_timesteps >= self.give_up_after:
            self.gave_up = True
            return False
        return not stop

    def _on_training_end(self) -> None:
        final = greedy_rollout(self.model, self.eval_env)
        if final.solved and self.refine is not None:
            final = self.refine(final)
        if final.solved and (self.best is None or not _better(self.best, final)):
            self.best = final
            if self.first_success_step is None:
                self.first_success_step = self.num_timesteps


class StopAtDeadline(BaseCallback):
    """Stops ``learn()`` at the first step past ``deadline``, so a long training cannot overrun
    a run's time limit; :func:`train_on_grid` then raises :class:`TimeLimitReached`."""

    def __init__(self, deadline: Deadline, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.deadline = deadline

    def _on_step(self) -> bool:
        return not self.deadline.passed()
