"""``dcte-pretrain``: train the joint resolver that stage 3 tries first (``conf/pretrain.yaml``).

    dcte-pretrain                                   # the shipped resolver's config
    dcte-pretrain windows=500 dagger_rounds=0 settings.gradient_steps=200
    dcte-pretrain output=dcte_sb3/pretrained/resolver.zip   # rebuild the shipped artefact

Writes ``resolver.zip`` (:mod:`dcte_sb3.rl.resolver`: the weights, the config and its
digest, what each round measured), TensorBoard event files and ``progress.csv`` (SB3's logger:
``train/loss``, ``train/margin_loss``, ``train/td_loss`` every ``log_interval`` gradient steps; after each
round ``train/solved`` and ``eval/solved``, the shares of training and fresh windows one greedy
rollout solves) into the run directory under ``runs/pretrain/``. The same config, thread count
and machine give the same weights. Exit status 0, 2 for a bad config (one line on stderr).
"""

from __future__ import annotations

import dataclasses
import platform
import subprocess
import sys
import typing
from pathlib import Path
from typing import Any

import hydra
import torch as th
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf
from stable_baselines3.common.logger import configure
from tqdm.auto import tqdm

from dcte_sb3 import __version__
from dcte_sb3.cli.config_errors import StartupStderr, one_line_config_errors
from dcte_sb3.cli.status import EXIT_BAD_INPUT, EXIT_SUCCESS, quiet_on_broken_pipe
from dcte_sb3.config import CONF_DIR
from dcte_sb3.pretrain.training import ResolverTraining, total_progress, train_resolver
from dcte_sb3.rl.resolver import save_resolver

#: the config's keys that say how to run, not what to train (not in the digest)
RUN_KEYS = ("threads", "progress_bar", "output", "log_interval")


class BadConfig(ValueError):
    pass


# set once the app runs: a later exit is the app's, not one of Hydra's config errors
_started: list[bool] = []


def build(cls: type, values: Any, where: str = "") -> Any:
    """``cls`` (a dataclass) from ``values``, nested dataclasses and tuples included; an unknown
    key or a wrong shape is a :class:`BadConfig` naming the key."""
    if not isinstance(values, dict):
        raise BadConfig(f"{where or 'the config'} must be a mapping, got {values!r}")
    hints = typing.get_type_hints(cls)
    names = {field.name for field in dataclasses.fields(cls)}
    unknown = sorted(set(values) - names)
    if unknown:
        raise BadConfig(f"unknown key {where}{unknown[0]} (known: {', '.join(sorted(names))})")
    built = {}
    for name, value in values.items():
        hint = hints[name]
        if dataclasses.is_dataclass(hint):
            value = build(hint, value, f"{where}{name}.")
        elif typing.get_origin(hint) is tuple:
            if not isinstance(value, (list, tuple)):
                raise BadConfig(f"{where}{name} must be a list, got {value!r}")
            value = tuple(value)
        built[name] = value
    try:
        return cls(**built)
    except (TypeError, ValueError) as error:
        raise BadConfig(f"{where.rstrip('.') or 'config'}: {error}") from None


def training_of(cfg: DictConfig) -> ResolverTraining:
    values = OmegaConf.to_container(cfg, resolve=True)
    assert isinstance(values, dict)
    for key in RUN_KEYS:
        values.pop(key, None)
    return build(ResolverTraining, values)


def pretrain(cfg: DictConfig, run_dir: Path) -> Path:
    """Train, log and save; the artefact's path in the run directory."""
    training = training_of(cfg)
    threads, log_interval = int(cfg.threads), int(cfg.log_interval)
    if threads < 1 or log_interval < 1:
        raise BadConfig(f"threads and log_interval must be at least 1, got {threads} and {log_interval}")
    output = None if cfg.output is None else Path(cfg.output)
    if output is not None and not output.parent.is_dir():
        raise BadConfig(f"output: no directory {output.parent}")
    th.set_num_threads(threads)
    run_dir.mkdir(parents=True, exist_ok=True)
    logger = configure(str(run_dir), ["csv", "tensorboard"])

    def record(values: dict[str, float], step: int) -> None:
        for key, value in values.items():
            logger.record(key, value)
        logger.dump(step)

    print(f"dcte-pretrain: {training.windows} windows, {training.dagger_rounds} DAgger rounds -> {run_dir}")
    with tqdm(total=total_progress(training), disable=not cfg.progress_bar, unit="step") as bar:
        model, measured = train_resolver(training, record, bar.update, log_interval)
    logger.close()
    card = {
        "config": training.as_config(),
        "package": __version__,
        "commit": _commit(),
        "command": "dcte-pretrain " + " ".join(HydraConfig.get().overrides.task),
        "threads": threads,
        "machine": f"{platform.machine()} {platform.processor() or ''}".strip(),
        "torch": th.__version__,
        "measured": measured,
    }
    saved = save_resolver(model, card, run_dir / "resolver.zip")
    if output is not None:
        save_resolver(model, card, output)
    last = measured["rounds"][-1]
    print(
        f"dcte-pretrain: greedy rollouts solve {last['train/solved']:.0%} of training windows and "
        f"{last['eval/solved']:.0%} of fresh ones; {saved}" + (f" and {output}" if output else "")
    )
    return saved


def _commit() -> str | None:
    """The source tree's commit, where it is a git checkout (``None`` elsewhere)."""
    try:
        command = ["git", "rev-parse", "--short", "HEAD"]
        done = subprocess.run(command, cwd=Path(__file__).parent, capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return done.stdout.strip() or None


@hydra.main(config_path=str(CONF_DIR), config_name="pretrain", version_base=None)
def _app(cfg: DictConfig) -> None:
    if isinstance(sys.stderr, StartupStderr):
        sys.stderr.release()
    _started.append(True)
    try:
        pretrain(cfg, Path(HydraConfig.get().runtime.output_dir))
    except BadConfig as error:
        print(f"dcte-pretrain: {error}", file=sys.stderr)
        sys.exit(EXIT_BAD_INPUT)


@quiet_on_broken_pipe
def main() -> None:
    with one_line_config_errors("dcte-pretrain", lambda: bool(_started)):
        _app()
    sys.exit(EXIT_SUCCESS)


if __name__ == "__main__":
    main()
