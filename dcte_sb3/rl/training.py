"""Train one agent on one grid task and keep its best greedy path."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, CallbackList

from dcte_sb3.deadline import Deadline, TimeLimitReached
from dcte_sb3.envs.grid_world import GridWorldEnv
from dcte_sb3.envs.vec_env import make_grid_vec_env
from dcte_sb3.rl.callbacks import GreedyPathCallback, GreedyRollout, StopAtDeadline


@dataclass(frozen=True)
class TrainingResult:
    """``best`` is the shortest successful greedy rollout seen, or ``None``; ``gave_up`` says
    that training stopped at ``give_up_after`` without one, ``stopped_at_lowest_cost`` that it
    stopped because a plan reached ``lowest_cost``."""

    model: BaseAlgorithm
    best: GreedyRollout | None
    env_steps: int
    first_success_step: int | None
    wall_time_s: float
    gave_up: bool = False
    stopped_at_lowest_cost: bool = False


def train_on_grid(
    make_env: Callable[[], GridWorldEnv],
    make_model: Callable[..., BaseAlgorithm],
    *,
    total_timesteps: int,
    n_envs: int = 1,
    seed: int = 0,
    check_freq: int = 500,
    patience: int | None = 2,
    tensorboard_log: str | None = None,
    tb_log_name: str = "run",
    progress_bar: bool = False,
    model_path: str | None = None,
    deadline: Deadline | None = None,
    lowest_cost: int | None = None,
    give_up_after: int | None = None,
    refine: Callable[[GreedyRollout], GreedyRollout] | None = None,
    make_eval_env: Callable[[], GridWorldEnv] | None = None,
    callback: BaseCallback | None = None,
) -> TrainingResult:
    """Train ``make_model(env=..., seed=...)`` on ``n_envs`` copies of ``make_env()``.

    Greedy rollouts on a separate env every ``check_freq`` steps give the path: ``make_eval_env()``,
    by default ``make_env()`` (another where the training episodes start elsewhere); with
    ``patience`` set, training stops early once that path stops improving. ``model_path``, if
    given, is where the trained model is saved (SB3's ``save``). Past ``deadline`` training
    stops at the next step and :class:`TimeLimitReached` is raised, naming ``tb_log_name``.
    ``lowest_cost`` (a lower bound on any solution's sum of costs) ends training early once a
    greedy plan reaches it (see :class:`GreedyPathCallback`); ``give_up_after`` ends it once that
    many steps have passed without any solved rollout; ``refine`` maps each solved rollout to the
    one that is judged and kept. ``callback`` is called as well, after this function's own.
    """
    start = time.perf_counter()
    if deadline is not None:
        deadline.check(tb_log_name)
    vec_env = make_grid_vec_env(make_env, n_envs=n_envs, seed=seed)
    model = make_model(env=vec_env, seed=seed, tensorboard_log=tensorboard_log)
    greedy = GreedyPathCallback(
        (make_eval_env or make_env)(),
        check_freq=check_freq,
        patience=patience,
        lowest_cost=lowest_cost,
        give_up_after=give_up_after,
        refine=refine,
    )
    callbacks: list[BaseCallback] = [greedy] if deadline is None else [greedy, StopAtDeadline(deadline)]
    if callback is not None:
        callbacks.append(callback)
    model.learn(total_timesteps, callback=CallbackList(callbacks), tb_log_name=tb_log_name, progress_bar=progress_bar)
    vec_env.close()
    if deadline is not None and deadline.passed():
        raise TimeLimitReached(deadline.limit_s, tb_log_name)
    if model_path is not None:
        model.save(model_path)
    return TrainingResult(
        model=model,
        best=greedy.best,
        env_steps=int(model.num_timesteps),
        first_success_step=greedy.first_success_step,
        wall_time_s=time.perf_counter() - start,
        gave_up=greedy.gave_up,
        stopped_at_lowest_cost=greedy.stopped_at_lowest_cost,
    )
