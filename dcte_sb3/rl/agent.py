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


def env_options(agent: DictConfig) -> dict[str, Any]:
    """The agent's ``env`` entry: keyword options of the grid envs."""
    options = OmegaConf.to_container(agent.env, resolve=True)
    assert isinstance(options, dict)
    return options


def joint_agent(
    agent: DictConfig, model: dict[str, Any] | None = None, env: dict[str, Any] | None = None
) -> tuple[DictConfig, dict[str, Any]]:
    """The agent and env options of joint-action training: ``model`` and ``env`` over the
    agent's ``joint_model`` and ``joint_env`` sections, over its ``model`` and ``env``."""
    joint = agent.copy()
    joint.model = OmegaConf.merge(agent.model, agent.get("joint_model") or {}, model or {})
    options = env_options(agent) | dict(agent.get("joint_env") or {}) | dict(env or {})
    return joint, options
