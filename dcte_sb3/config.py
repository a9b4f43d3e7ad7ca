"""Where the Hydra configs live, and plain loading of one config group entry."""

from __future__ import annotations

import sys
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

_SOURCE_CONF = Path(__file__).resolve().parents[1] / "conf"
_INSTALLED_CONF = Path(sys.prefix) / "share" / "dcte_sb3" / "conf"

#: ``conf/`` at the top of the source tree (editable installs), else the copy a wheel installs.
CONF_DIR = _SOURCE_CONF if (_SOURCE_CONF / "config.yaml").is_file() else _INSTALLED_CONF


def load_group_config(group: str, name: str) -> DictConfig:
    """``conf/<group>/<name>.yaml`` as an OmegaConf object, e.g. ``load_group_config("agent", "paper")``.

    An entry that extends others of its group (``defaults: [tuned, _self_]``, as
    ``agent/qrdqn.yaml`` does) is merged over them, as Hydra composes it, and so are the options
    of its nested groups that write into it (``parts/reroute: "on"`` in ``pipeline/replan/joint_dqn.yaml``,
    whose files say ``# @package pipeline.replan``); other groups' choices are left out.
    """
    path = CONF_DIR / group / f"{name}.yaml"
    if not path.is_file():
        available = sorted(p.stem for p in (CONF_DIR / group).glob("*.yaml"))
        raise FileNotFoundError(f"no config {group}/{name}.yaml in {CONF_DIR} (available: {', '.join(available)})")
    config = OmegaConf.load(path)
    assert isinstance(config, DictConfig)
    defaults = config.pop("defaults", [])
    bases = [load_group_config(group, str(entry)) for entry in defaults if isinstance(entry, str) and entry != "_self_"]
    bases += [part for entry in defaults if isinstance(entry, DictConfig) for part in _parts_of(group, entry)]
    merged = OmegaConf.merge(*bases, config)
    assert isinstance(merged, DictConfig)
    return merged


def _parts_of(group: str, entry: DictConfig) -> list[DictConfig]:
    """The options a defaults entry chooses from groups nested in ``group`` whose files write
    into ``group``'s own package (``# @package pipeline.replan``)."""
    found = []
    for sub, option in entry.items():
        path = CONF_DIR / group / str(sub) / f"{option}.yaml"
        if path.is_file() and path.read_text().startswith(f"# @package {group.replace('/', '.')}\n"):
            part = OmegaConf.load(path)
            assert isinstance(part, DictConfig)
            found.append(part)
    return found
