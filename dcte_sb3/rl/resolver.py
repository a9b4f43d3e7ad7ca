"""The pretrained joint resolver as a model and a file: a PERDQN for a pair on the ``canvas``
observation (:class:`~dcte_sb3.rl.canvas.CanvasCNN`), and its artefact, a zip of its Q-network's
weights, the config that trained it and that config's digest (``card.json`` beside ``q_net.pt``).

:mod:`dcte_sb3.pretrain` trains it (``dcte-pretrain``); stage 3's ``resolver`` part loads it.
The package ships one (:data:`SHIPPED`; the command that made it is in its card). Only the
Q-network goes in (stored as float16: a few MB): a loaded resolver's target network is a copy
of it, and its optimizer starts afresh, which is what fine-tuning on a window wants. An
artefact of another format, or whose weights do not fit its network, is refused with a
:class:`ResolverArtefactError` that says why.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch as th

from dcte_sb3.envs import JointActionGridEnv
from dcte_sb3.rl.callbacks import GreedyRollout, greedy_rollout
from dcte_sb3.rl.canvas import CanvasCNN
from dcte_sb3.rl.per_dqn import PERDQN
from dcte_sb3.search.joint_rules import safe_actions

#: the resolver the package ships
SHIPPED = Path(__file__).resolve().parents[1] / "pretrained" / "resolver.zip"
#: bumped when what an artefact holds changes meaning: older ones are refused
FORMAT = 1
#: robots the resolver plans for (its canvas has a cell plane and a goal plane per robot)
ROBOTS = 2
#: the joint env's options in stage 3 (conf/agent/tuned.yaml's joint_env), with the canvas input
RESOLVER_ENV = {
    "observation": "canvas",
    "reward_shaping": True,
    "terminate_on_collision": False,
    "park_at_goal": False,
}


class ResolverArtefactError(ValueError):
    """An artefact this package cannot load (missing, another format, a broken file)."""


def config_digest(config: dict[str, Any]) -> str:
    """The training config's digest: the same config, key order aside, the same digest."""
    return hashlib.sha256(json.dumps(config, sort_keys=True).encode()).hexdigest()[:16]


def new_resolver(network: dict[str, Any], learning_rate: float, gamma: float, seed: int) -> PERDQN:
    """A fresh resolver: a PERDQN on the canvas observation with a :class:`CanvasCNN`, built on
    a stand-in window (any window up to the canvas has the same spaces)."""
    return PERDQN(
        "MlpPolicy",
        stand_in_window(int(network["size"])),
        learning_rate=learning_rate,
        gamma=gamma,
        buffer_size=1000,
        seed=seed,
        policy_kwargs={
            "net_arch": list(network["net_arch"]),
            "features_extractor_class": CanvasCNN,
            "features_extractor_kwargs": {"size": int(network["size"]), "channels": tuple(network["channels"])},
        },
    )


def stand_in_window(size: int) -> JointActionGridEnv:
    """A 2 x 2 window of two robots on the resolver's canvas: only its spaces matter."""
    options = RESOLVER_ENV | {"observation_kwargs": {"size": size}}
    return JointActionGridEnv(np.zeros((2, 2), dtype=bool), [(0, 0), (1, 1)], [(1, 1), (0, 0)], **options)


@dataclass(frozen=True)
class PretrainedResolver:
    """A loaded resolver: the model (greedy actions by ``model.predict``) and its card."""

    model: PERDQN
    card: dict[str, Any]

    @property
    def canvas(self) -> int:
        return int(self.card["config"]["network"]["size"])


def save_resolver(model: PERDQN, card: dict[str, Any], path: Path) -> Path:
    """Write the artefact whole or not at all (a temporary file renamed over ``path``)."""
    path = Path(path)
    weights = io.BytesIO()
    th.save({name: tensor.half() for name, tensor in model.q_net.state_dict().items()}, weights)
    card = {"format": FORMAT, **card, "digest": config_digest(card["config"])}
    partial = path.with_name(f".{path.name}.partial")
    with zipfile.ZipFile(partial, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("card.json", json.dumps(card, indent=1, sort_keys=True))
        archive.writestr("q_net.pt", weights.getvalue())
    os.replace(partial, path)
    return path


def read_card(path: Path) -> dict[str, Any]:
    """An artefact's card, checked for its format."""
    try:
        with zipfile.ZipFile(path) as archive:
            card = json.loads(archive.read("card.json"))
    except (OSError, KeyError, zipfile.BadZipFile, json.JSONDecodeError) as error:
        raise ResolverArtefactError(f"not a resolver artefact: {path} ({error})") from None
    if card.get("format") != FORMAT:
        raise ResolverArtefactError(
            f"{path} is a resolver of format {card.get('format')}, this package reads {FORMAT}: "
            "train one with dcte-pretrain"
        )
    return card


def load_resolver(path: Path | str | None = None) -> PretrainedResolver:
    """The resolver at ``path`` (``None``: the shipped one)."""
    path = SHIPPED if path is None else Path(path)
    card = read_card(path)
    config = card["config"]
    network = config["network"]
    model = new_resolver(network, float(config["learning_rate"]), float(config["gamma"]), seed=0)
    with zipfile.ZipFile(path) as archive:
        state = th.load(io.BytesIO(archive.read("q_net.pt")), weights_only=True)
    try:
        model.q_net.load_state_dict({name: tensor.float() for name, tensor in state.items()})
    except RuntimeError as error:
        raise ResolverArtefactError(f"{path}: its weights do not fit its network {network} ({error})") from None
    model.q_net_target.load_state_dict(model.q_net.state_dict())
    model.policy.set_training_mode(False)
    return PretrainedResolver(model, card)


def resolver_rollout(model: PERDQN, env: JointActionGridEnv, masked: bool = True) -> GreedyRollout:
    """One episode of ``model``'s greedy joint actions in ``env`` from its reset; with
    ``masked``, among the joint actions that collide with nothing in the next step
    (:func:`~dcte_sb3.search.joint_rules.safe_actions`), so that the rollout fails by running
    out of steps, or where no joint action is safe. It ends at its first collision."""
    return greedy_rollout(model, env, act=greedy_action(model, env, masked), stop_at_collision=True)


def greedy_action(model: PERDQN, env: JointActionGridEnv, masked: bool) -> Callable[[np.ndarray], int]:
    """``model``'s greedy joint action for an observation of ``env``'s current state; with
    ``masked``, among those that collide with nothing in the next step (all where none is)."""
    safe = safe_actions(env) if masked else None

    def choose(obs: np.ndarray) -> int:
        with th.no_grad():
            q_values = model.q_net(th.as_tensor(obs[None], dtype=th.float32))[0].numpy()
        if safe is not None:
            allowed = safe()
            if allowed.any():
                q_values = np.where(allowed, q_values, -np.inf)
        return int(np.argmax(q_values))

    return choose
