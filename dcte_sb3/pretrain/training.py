"""The resolver's whole training, as ``dcte-pretrain`` runs it: windows drawn from generated
maps, DQfD rounds on the search's plans, DAgger rounds, and after each round the share of
training and fresh windows one greedy rollout solves.

Everything is drawn from the config's seed: the training windows from window seed
``2 * seed``, the fresh ones from ``2 * seed + 1`` (other maps; none is trained on), the
minibatches from one generator and the network's weights from ``th.manual_seed(seed)``. With the same config, thread
count and machine, the same weights.
"""

from __future__ import annotations

import itertools
import statistics
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import torch as th

from dcte_sb3.pretrain.resolver import (
    PretrainSettings,
    dagger_demonstrations,
    greedy_rollout,
    pretrain_steps,
    teacher_demonstrations,
)
from dcte_sb3.pretrain.windows import TEACHERS, Window, WindowFamilies, windows
from dcte_sb3.rl.per_dqn import PERDQN
from dcte_sb3.rl.resolver import new_resolver

#: what the training reports as it goes: (key, value) pairs for one logger step
Record = Callable[[dict[str, float], int], None]


@dataclass(frozen=True)
class ResolverNetwork:
    """The resolver's network.

    :param size: the canvas's side: the largest window the resolver plans in.
    :param channels: the :class:`~dcte_sb3.rl.canvas.CanvasCNN`'s convolutions.
    :param net_arch: the Q-head's hidden layers.
    """

    size: int = 11
    channels: tuple[int, ...] = (16, 32, 32)
    net_arch: tuple[int, ...] = (256,)


@dataclass(frozen=True)
class ResolverTraining:
    """What ``dcte-pretrain`` trains (``conf/pretrain.yaml``).

    :param seed: draws the windows, the minibatches and the initial weights.
    :param windows: training windows (pair windows with a joint plan).
    :param eval_windows: fresh windows measured after each round.
    :param dagger_rounds: rounds after the first that add the search's plans from where the
        resolver's own rollouts went.
    :param learning_rate: Adam's, for the DQfD steps.
    :param gamma: the TD loss's discount (the paper's 0.9, as stage 3's DQN).
    """

    seed: int = 0
    windows: int = 10000
    eval_windows: int = 300
    dagger_rounds: int = 5
    learning_rate: float = 1e-3
    gamma: float = 0.9
    masked_rollouts: bool = True
    teacher: str = "lowest_cost"
    network: ResolverNetwork = field(default_factory=ResolverNetwork)
    families: WindowFamilies = field(default_factory=WindowFamilies)
    settings: PretrainSettings = field(default_factory=PretrainSettings)

    def __post_init__(self) -> None:
        for name in ("windows", "eval_windows"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be at least 1, got {getattr(self, name)}")
        if self.dagger_rounds < 0 or self.settings.gradient_steps < 1 or self.settings.batch_size < 1:
            raise ValueError("dagger_rounds must be at least 0, and gradient_steps and batch_size at least 1")
        if self.teacher not in TEACHERS:
            raise ValueError(f"teacher must be one of {', '.join(TEACHERS)}, got {self.teacher!r}")
        if not 3 <= self.network.size <= 32:
            raise ValueError(f"network.size must be 3 to 32 cells, got {self.network.size}")

    def as_config(self) -> dict[str, Any]:
        """The config as plain values (lists for tuples), as the artefact's card holds it."""
        return _plain(asdict(self))


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {key: _plain(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(item) for item in value]
    return value


def draw_windows(
    seed: int, stream: int, count: int, training: ResolverTraining, progress: Callable[[int], None]
) -> list[Window]:
    source: Iterator[Window] = windows(
        seed=seed * 2 + stream, families=training.families, canvas=training.network.size, teacher=training.teacher
    )
    drawn = []
    for window in itertools.islice(source, count):
        drawn.append(window)
        progress(1)
    return drawn


def solved_share(model: PERDQN, sample: Sequence[Window], size: int, masked: bool) -> dict[str, float]:
    """One greedy rollout per window on a canvas of ``size`` (``masked`` or not): the share
    solved, and milliseconds per window."""
    solved, seconds = 0, []
    for window in sample:
        env = window.env(observation_kwargs={"size": size})
        started = time.perf_counter()
        rollout = greedy_rollout(model, env, masked)
        seconds.append(time.perf_counter() - started)
        solved += rollout.solved
    return {"solved": solved / len(sample), "ms_per_window": 1000 * statistics.median(seconds)}


def train_resolver(
    training: ResolverTraining, record: Record, progress: Callable[[int], None], log_interval: int = 100
) -> tuple[PERDQN, dict]:
    """The resolver and its card's measurements; ``record`` gets the losses every
    ``log_interval`` gradient steps and each round's shares solved, ``progress`` each gradient
    step and window drawn."""
    th.manual_seed(training.seed)
    rng = np.random.default_rng([training.seed, 2])
    started = time.perf_counter()
    train = draw_windows(training.seed, 0, training.windows, training, progress)
    fresh = draw_windows(training.seed, 1, training.eval_windows, training, progress)
    sampled_s = time.perf_counter() - started
    model = new_resolver(asdict(training.network), training.learning_rate, training.gamma, training.seed)
    demonstrations = teacher_demonstrations(train)
    steps = itertools.count(1)

    def on_step(losses: dict[str, float]) -> None:
        progress(1)
        step = next(steps)
        if step % log_interval == 0:
            record(losses, step)

    rounds = []
    for round_ in range(training.dagger_rounds + 1):
        if round_:
            more = dagger_demonstrations(model, train, masked=training.masked_rollouts, teacher=training.teacher)
            demonstrations.extend(more)
        pretrain_steps(model, demonstrations, training.settings, rng, on_step)
        measured = {"train/demonstrations": len(demonstrations)}
        for kind, sample in (("train", train[: training.eval_windows]), ("eval", fresh)):
            shares = solved_share(model, sample, training.network.size, training.masked_rollouts)
            measured |= {f"{kind}/{key}": value for key, value in shares.items()}
        record(measured, (round_ + 1) * training.settings.gradient_steps)
        rounds.append({"round": round_, **measured})
    wall_time_s = time.perf_counter() - started
    return model, {"rounds": rounds, "windows_sampled_s": round(sampled_s, 1), "wall_time_s": round(wall_time_s, 1)}


def total_progress(training: ResolverTraining) -> int:
    """What ``progress`` counts to: the windows drawn and every gradient step."""
    return training.windows + training.eval_windows + (training.dagger_rounds + 1) * training.settings.gradient_steps
