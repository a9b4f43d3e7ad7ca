"""What tells runs of one pipeline apart: its stage choices and settings, as a report label.

A run with a swapped stage (``pipeline/replan=prioritized``), another agent preset or a changed
pipeline or agent setting is a variant of its pipeline, and reports must not merge it with the
plain runs: its label is ``dcte[replan=prioritized]``. Only what differs from the pipeline's own
defaults (``conf/pipeline/<name>.yaml``) and from ``conf/config.yaml``'s agent goes in.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from omegaconf import OmegaConf

from dcte_sb3.config import CONF_DIR

VARIANT_PREFIXES = ("pipeline.", "agent.")


def _default_choices(config_file) -> dict[str, str]:
    """The group choices of a config file's defaults list, with those of a sibling config it
    extends (``- dcte`` in ``dcte_unassisted.yaml``) beneath its own."""
    if not config_file.is_file():
        return {}
    defaults = OmegaConf.to_container(OmegaConf.load(config_file)).get("defaults") or []
    choices: dict[str, str] = {}
    for entry in defaults:
        if isinstance(entry, dict):
            for group, option in entry.items():
                choices[str(group).removeprefix("override ")] = str(option)
        elif entry != "_self_":
            choices = _default_choices(config_file.parent / f"{entry}.yaml") | choices
    return choices


def _stage_defaults(pipeline_name: str, choices: Mapping[str, str | None]) -> dict[str, str]:
    """The group choices a run of ``pipeline_name`` makes by default: the pipeline's own, and
    beneath them those of the stage options the run chose (``replan/parts/reroute: on`` from
    ``pipeline/replan/joint_dqn.yaml``), so that only a part switched on the command line, or
    by a stage swap the label already shows, differs."""
    own = _default_choices(CONF_DIR / "pipeline" / f"{pipeline_name}.yaml")
    nested: dict[str, str] = {}
    for group, option in choices.items():
        stage = group.removeprefix("pipeline/")
        if group.startswith("pipeline/") and "/" not in stage and option is not None:
            stage_file = CONF_DIR / "pipeline" / stage / f"{option}.yaml"
            nested |= {f"{stage}/{part}": choice for part, choice in _default_choices(stage_file).items()}
    return nested | own


def run_variant(pipeline_name: str, choices: Mapping[str, str | None], task_overrides: Sequence[str]) -> dict[str, str]:
    """The run's choices and settings that differ from ``pipeline_name``'s defaults.

    :param choices: Hydra's ``runtime.choices`` (``pipeline/replan: prioritized``, ``agent: paper``).
    :param task_overrides: the job's command-line overrides; ``pipeline.*`` and ``agent.*``
        values count (``pipeline.replan.margin=3`` gives ``replan.margin=3``).
    """
    stage_defaults = _stage_defaults(pipeline_name, choices)
    variant: dict[str, str] = {}
    for group, option in choices.items():
        if group.startswith("pipeline/") and option is not None:
            stage = group.removeprefix("pipeline/")
            if stage_defaults.get(stage) != option:
                variant[stage.rpartition("/parts/")[2] or stage] = str(option)
    agent_default = _default_choices(CONF_DIR / "config.yaml").get("agent")
    if choices.get("agent") not in (None, agent_default):
        variant["agent"] = str(choices["agent"])
    for override in task_overrides:
        key, _, value = override.lstrip("+~").partition("=")
        if key.startswith(VARIANT_PREFIXES):
            variant[key.removeprefix("pipeline.")] = value
    return dict(sorted(variant.items()))


def run_label(pipeline_name: str, variant: Mapping[str, str]) -> str:
    """``dcte`` or ``dcte[replan=prioritized]``: the name every table, figure and CSV row uses."""
    if not variant:
        return pipeline_name
    return f"{pipeline_name}[{','.join(f'{key}={value}' for key, value in variant.items())}]"
