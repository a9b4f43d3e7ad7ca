"""Where the Hydra configs live, and plain loading of one config group entry."""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig, OmegaConf

#: ``conf/`` at the top of the source tree; the package is installed from it in editable mode.
CONF_DIR = Path(__file__).resolve().parents[1] / "conf"


def load_group_config(group: str, name: str) -> DictConfig:
    """``conf/<group>/<name>.yaml`` as an OmegaConf object, e.g. ``load_group_config("agent", "paper")``."""
    path = CONF_DIR / group / f"{name}.yaml"
    if not path.is_file():
        available = sorted(p.stem for p in (CONF_DIR / group).glob("*.yaml"))
        raise FileNotFoundError(f"no config {group}/{name}.yaml in {CONF_DIR} (available: {', '.join(available)})")
    config = OmegaConf.load(path)
    assert isinstance(config, DictConfig)
    return config
