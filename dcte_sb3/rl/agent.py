"""Build the SB3 model and env options that an ``agent`` config describes."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf
from stable_baselines3.common.base_class import BaseAlgorithm


def model_factory(agent: DictConfig) -> Callable[..., BaseAlgorithm]:
    """The agent's ``model`` entry as a callable ``(env=..., seed=..., **more) -> model``."""
    return instantiate(agent.model, _convert_="all")


class AgentConfigError(ValueError):
    """The agent config cannot build a model for a stage's env: bad input, not a failure."""


def check_model(agent: DictConfig, env: Any, section: str = "agent.model") -> None:
    """Build the agent's model on ``env`` once, in this process, so that a model that does not fit
    the env (e.g. ``EmbeddingMlpPolicy`` on one-hot observations) is refused before any worker
    starts, with SB3's own message."""
    try:
        model_factory(agent)(env=env)
    except (ValueError, TypeError, KeyError, AssertionError) as error:
        # SB3 checks spaces with assert, some with a tuple of message parts as the message
        parts = error.args[0] if len(error.args) == 1 and isinstance(error.args[0], tuple) else error.args
        message = " ".join(str(part) for part in parts) or type(error).__name__
        raise AgentConfigError(f"{section}: {' '.join(message.split())}") from None


def env_options(agent: DictConfig) -> dict[str, Any]:
    """The agent's ``env`` entry: keyword options of the grid envs."""
    options = OmegaConf.to_container(agent.env, resolve=True)
    assert isinstance(options, dict)
    return options


def joint_agent(
    agent: DictConfig,
    model: dict[str, Any] | None = None,
    env: dict[str, Any] | None = None,
    *,
    retry: bool = False,
    retry_model: dict[str, Any] | None = None,
) -> tuple[DictConfig, dict[str, Any]]:
    """The agent and env options of joint-action training: ``model`` and ``env`` over the
    agent's ``joint_model`` and ``joint_env`` sections, over its ``model`` and ``env``.

    With ``retry`` (stage 3's attempts after a training that learned no plan), the agent's
    ``joint_retry_model`` section goes over ``joint_model``, and ``retry_model`` over ``model``;
    its ``joint_retry_env`` section goes over ``env``.
    """
    joint = agent.copy()
    # Hydra's configs are in struct mode: without this, a joint_model key that model lacks
    # (e.g. +agent.joint_model.batches_per_draw=1) would be refused by the merge.
    base = agent.model.copy()
    OmegaConf.set_struct(base, False)
    sections = [base, agent.get("joint_model") or {}]
    if retry:
        sections.append(agent.get("joint_retry_model") or {})
    sections.append(model or {})
    if retry:
        sections.append(retry_model or {})
    joint.model = OmegaConf.merge(*sections)
    options = env_options(agent) | dict(agent.get("joint_env") or {}) | dict(env or {})
    if retry:
        options |= dict(agent.get("joint_retry_env") or {})
    return joint, options


def model_changes(before: DictConfig, after: DictConfig) -> dict[str, Any]:
    """The model arguments of agent ``after`` that differ from those of agent ``before``."""
    changed = {key: value for key, value in after.model.items() if before.model.get(key) != value}
    container = OmegaConf.to_container(OmegaConf.create(changed), resolve=True)
    assert isinstance(container, dict)
    return container
