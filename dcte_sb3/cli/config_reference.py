"""The configuration reference, ``docs/configuration.md``, made from ``conf/`` and the settings
dataclasses that the configs build.

    python -m dcte_sb3.cli.config_reference > docs/configuration.md   # write it again
    python -m dcte_sb3.cli.config_reference --check                   # exit 1 if it is out of date

Every config group, every option in it, and every knob of an option with its default and its
meaning. A knob means what its structured config says, where the option's ``_target_`` is one
of this package's dataclasses or a function that names its settings dataclass (``settings``,
as :func:`~dcte_sb3.stages.replan.replan_jointly` does): the field's docstring or the
``:param`` line of the docstring. Elsewhere a knob means what the YAML comment on its line, or
the comment block just above it, says. ``tests/test_config_reference.py`` fails when the page
is not what this module makes, so a knob's meaning is written once, in the code or the config.
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import importlib
import inspect
import re
import sys
import textwrap
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from dcte_sb3.config import CONF_DIR

PAGE = Path(__file__).resolve().parents[2] / "docs" / "configuration.md"
#: What the page calls each group, in the page's order; other groups follow by name.
GROUP_ORDER = ("scenario", "agent", "pipeline", "pipeline/plan_individually", "pipeline/replan")
_COMMENT = re.compile(r"\s+#\s?")
_PACKAGE = re.compile(r"^# @package (\S+)", re.M)
_ROLE = re.compile(r":\w+:`(~?)([\w.]+)`")
_PARAM = re.compile(r":param (\w+):(.*?)(?=\n\s*:\w|\Z)", re.S)


@dataclass(frozen=True)
class Knob:
    """One setting of an option: its dotted key under the option's package, its default as the
    config writes it (empty for a section), and what it means."""

    key: str
    default: str
    meaning: str


@dataclass(frozen=True)
class Option:
    """One YAML file of a group: what it is (its leading comment) and its knobs."""

    name: str
    description: str
    knobs: tuple[Knob, ...]
    #: the ``# @package`` its header names (``""`` for ``_global_``), ``None``: its group's
    package: str | None


def _one_line(text: str) -> str:
    """A docstring or comment as one line of markdown (reST roles and literals as code)."""
    text = _ROLE.sub(lambda m: f"`{m.group(2).rsplit('.', 1)[-1] if m.group(1) else m.group(2)}`", text)
    return " ".join(textwrap.dedent(text).replace("``", "`").split())


def read_yaml_knobs(text: str) -> tuple[str, list[Knob]]:
    """The leading comment and the knobs of one config file, with their comments (the comment on
    a knob's line and the lines aligned under it, or the comment block just above it)."""
    description: list[str] = []
    knobs: list[Knob] = []
    stack: list[tuple[int, str]] = []
    block: list[str] = []
    inline_column: int | None = None
    for line in text.splitlines():
        stripped = line.strip()
        if not stripped:
            block, inline_column = [], None
            continue
        if stripped.startswith("#"):
            comment = stripped.lstrip("#").removeprefix(" ").rstrip()
            if comment.startswith("@package"):
                continue
            if inline_column is not None and line.index("#") == inline_column:
                knobs[-1] = dataclasses.replace(knobs[-1], meaning=f"{knobs[-1].meaning} {comment.strip()}")
            elif not knobs and not stack:
                description.append(comment)
            else:
                block.append(comment.strip())
            continue
        indent = len(line) - len(line.lstrip())
        knob, inline_column = _knob_line(line, stripped, indent, stack, block)
        block = []
        if knob is not None:
            knobs.append(knob)
    return "\n".join(description), knobs


def _knob_line(
    line: str, stripped: str, indent: int, stack: list[tuple[int, str]], block: list[str]
) -> tuple[Knob | None, int | None]:
    """The knob on a ``key: value  # comment`` line (``None`` for a list item or the defaults
    list), with the column of its comment; ``stack`` holds the enclosing sections."""
    while stack and stack[-1][0] >= indent:
        stack.pop()
    if stripped.startswith("- ") or ":" not in stripped:
        return None, None
    key, _, rest = stripped.partition(":")
    value, *comment = _COMMENT.split(rest, maxsplit=1)
    column = line.index("#", len(line) - len(rest)) if comment else None
    path = ".".join([name for _, name in stack] + [key])
    if not value.strip():
        stack.append((indent, key))
    if key == "defaults" or (key.startswith("_") and key != "_target_") or path.startswith("defaults."):
        return None, column
    meaning = comment[0].strip() if comment else " ".join(block)
    return Knob(path, value.strip(), _one_line(meaning)), column


def structured_meanings(target: str) -> dict[str, tuple[str, str | None]]:
    """``{knob: (meaning, default)}`` from the settings of this package's ``_target_``: a
    dataclass's field docstrings and ``:param`` lines, a function's ``:param`` lines; ``{}``
    for a target outside the package or that cannot be imported."""
    if not target.startswith("dcte_sb3."):
        return {}
    module_name, _, attribute = target.rpartition(".")
    try:
        obj = getattr(importlib.import_module(module_name), attribute)
    except (ImportError, AttributeError):
        return {}
    settings = getattr(obj, "settings", obj)
    meanings = {name: (_one_line(text), None) for name, text in _params(settings).items()}
    meanings = _upstream_arguments(settings) | meanings
    if dataclasses.is_dataclass(settings):
        defaults = {
            field.name: repr(field.default)
            for field in dataclasses.fields(settings)
            if field.default is not dataclasses.MISSING and field.init  # not a config key otherwise
        }
        docs = {name: _one_line(text) for name, text in _field_docstrings(settings).items()}
        for name, default in defaults.items():
            meaning = docs.get(name) or meanings.get(name, ("", None))[0]
            meanings[name] = (meaning, _yaml_literal(default))
    return meanings


def _params(obj: object) -> dict[str, str]:
    """The ``:param name: text`` entries of ``obj``'s docstring and its own package's bases'."""
    found: dict[str, str] = {}
    owners = inspect.getmro(obj) if inspect.isclass(obj) else (obj,)
    for owner in owners:
        if not getattr(owner, "__module__", "").startswith("dcte_sb3"):
            continue
        for name, text in _PARAM.findall(inspect.getdoc(owner) or ""):
            found.setdefault(name, text)
    return found


def _upstream_arguments(obj: object) -> dict[str, tuple[str, None]]:
    """For a class that extends another library's (PERDQN extends SB3's DQN), each argument of
    that library's class, named as its argument there: its meaning is that library's to document."""
    found: dict[str, tuple[str, None]] = {}
    for owner in inspect.getmro(obj) if inspect.isclass(obj) else ():
        library = getattr(owner, "__module__", "").split(".")[0]
        if library in ("dcte_sb3", "builtins", "abc", "typing"):
            continue
        for name in inspect.signature(owner.__init__).parameters:
            if name not in ("self", "args", "kwargs"):
                found.setdefault(name, (f"argument `{name}` of {library}'s `{owner.__name__}`", None))
    return found


def _field_docstrings(cls: type) -> dict[str, str]:
    """The string right under each annotated field of a dataclass's source."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    body = tree.body[0].body  # type: ignore[attr-defined]
    found = {}
    for field, after in zip(body, body[1:]):
        if (
            isinstance(field, ast.AnnAssign)
            and isinstance(field.target, ast.Name)
            and isinstance(after, ast.Expr)
            and isinstance(after.value, ast.Constant)
            and isinstance(after.value.value, str)
        ):
            found[field.target.id] = after.value.value
    return found


def _yaml_literal(python_repr: str) -> str:
    return {"None": "null", "True": "true", "False": "false"}.get(python_repr, python_repr.strip("'"))


def with_structured_meanings(knobs: list[Knob]) -> list[Knob]:
    """The knobs with their meanings from the structured configs of their sections' targets,
    and the settings' knobs the file leaves at their defaults."""
    targets = {knob.key.rpartition(".")[0]: knob.default for knob in knobs if knob.key.endswith("_target_")}
    out = list(knobs)
    for section, target in targets.items():
        prefix = f"{section}." if section else ""
        meanings = structured_meanings(target)
        written = {knob.key for knob in knobs}
        for index, knob in enumerate(out):
            name = knob.key.removeprefix(prefix)
            if knob.key.startswith(prefix) and name in meanings and meanings[name][0]:
                out[index] = dataclasses.replace(knob, meaning=meanings[name][0])
        out += [
            Knob(prefix + name, default, meaning)
            for name, (meaning, default) in meanings.items()
            if default is not None and prefix + name not in written and not name.startswith("_")
        ]
    return out


def read_option(path: Path) -> Option:
    text = path.read_text()
    description, knobs = read_yaml_knobs(text)
    header = _PACKAGE.search(text)
    package = None if header is None else header[1].removeprefix("_global_")
    return Option(path.stem, description, tuple(with_structured_meanings(knobs)), package)


def _filled(options: dict[str, list[tuple[str, Option]]]) -> dict[str, list[tuple[str, Option]]]:
    """Each knob without a meaning of its own takes the one that another option gives the same
    full key (``pipeline=dcte_unassisted`` sets ``pipeline.replan.search_areas``, whose meaning
    is ``pipeline/replan=joint_dqn``'s)."""
    known: dict[str, str] = {}
    for entries in options.values():
        for package, option in entries:
            for knob in option.knobs:
                if knob.meaning:
                    known.setdefault(_full_key(package, knob.key), knob.meaning)
    return {
        group: [
            (
                package,
                dataclasses.replace(
                    option,
                    knobs=tuple(
                        knob
                        if knob.meaning
                        else dataclasses.replace(knob, meaning=known.get(_full_key(package, knob.key), ""))
                        for knob in option.knobs
                    ),
                ),
            )
            for package, option in entries
        ]
        for group, entries in options.items()
    }


def _full_key(package: str, key: str) -> str:
    return f"{package}.{key}" if package else key


def groups(conf: Path = CONF_DIR) -> list[str]:
    """The config groups in the page's order: ``GROUP_ORDER``, each followed by the groups nested
    in it (``pipeline/replan/parts/...``), then the rest by name."""
    found = sorted({str(path.parent.relative_to(conf)) for path in conf.rglob("*.yaml") if path.parent != conf})

    def parent(group: str) -> str | None:
        prefixes = [entry for entry in GROUP_ORDER if group.startswith(f"{entry}/")]
        return max(prefixes, key=len) if prefixes else None

    ordered: list[str] = []
    for group in GROUP_ORDER:
        nested = [g for g in found if g not in GROUP_ORDER and parent(g) == group]
        ordered += ([group] if group in found else []) + nested
    return ordered + [group for group in found if group not in ordered]


def _description(comment: str) -> list[str]:
    """An option's leading comment as markdown: its prose as one paragraph, its example
    commands (the indented lines) as a code block."""
    lines = comment.splitlines()
    commands = [line.strip() for line in lines if line.startswith(" ")]
    prose = _one_line(" ".join(line for line in lines if not line.startswith(" ")))
    out = [prose or "(no description)", ""]
    if commands:
        out += ["```bash", *commands, "```", ""]
    return out


def _cell(text: str) -> str:
    return text.replace("|", "\\|") if text else ""


def _table(knobs: tuple[Knob, ...] | list[Knob], package: str) -> Iterator[str]:
    yield "| knob | default | meaning |"
    yield "|---|---|---|"
    for knob in knobs:
        if not knob.default and not knob.meaning:
            continue  # a section whose knobs follow
        key = f"{package}.{knob.key}" if package else knob.key
        default = f"`{_cell(knob.default)}`" if knob.default else ""
        yield f"| `{key}` | {default} | {_cell(knob.meaning)} |"


_HEADER = """# Configuration reference

Made by `python -m dcte_sb3.cli.config_reference > docs/configuration.md` from `conf/` and the
settings dataclasses the configs build; do not edit it by hand (`tests/test_config_reference.py`
fails when it is out of date). Choose an option with `group=option` (`+experiment=option`), and
set a knob by its key as listed, e.g. `dcte-run pipeline/replan=prioritized` or
`dcte-run pipeline.replan.margin=3`. Knobs marked [search] need the joint search at solve time
(`pipeline.replan.search_areas`); the evidence for each default is in `benchmarks/notes/`.
"""


def page(conf: Path = CONF_DIR) -> str:
    """The whole reference as markdown."""
    description, knobs = read_yaml_knobs((conf / "config.yaml").read_text())
    options = {"": [("", Option("config", description, tuple(knobs), ""))]}
    for group in groups(conf):
        package = group.replace("/", ".")
        options[group] = [
            (package if option.package is None else option.package, option)
            for option in map(read_option, sorted((conf / group).glob("*.yaml")))
        ]
    options = _filled(options)
    _, top = options.pop("")[0]
    lines = [_HEADER, "## Top level (`conf/config.yaml`)", "", *_description(top.description)]
    lines += _table([knob for knob in top.knobs if not knob.key.startswith("hydra")], "")
    for group, entries in options.items():
        chooser = f"+{group}" if group == "experiment" else group
        lines += ["", f"## `{group}`", "", f"`dcte-run {chooser}=<option>`, one of:", ""]
        for package, option in entries:
            lines += [f"### `{group}={option.name}`", "", *_description(option.description)]
            lines += _option_body(option, package)
    lines += _pretrain_section(conf)
    return "\n".join(lines).rstrip() + "\n"


def _pretrain_section(conf: Path) -> list[str]:
    """``dcte-pretrain``'s own config, a page of its own in ``conf/``."""
    description, knobs = read_yaml_knobs((conf / "pretrain.yaml").read_text())
    lines = ["", "## `dcte-pretrain` (`conf/pretrain.yaml`)", "", *_description(description)]
    return lines + list(_table([knob for knob in knobs if not knob.key.startswith("hydra")], ""))


def _option_body(option: Option, package: str) -> list[str]:
    """What an option builds and sweeps, and the table of its knobs."""
    lines = []
    targets = [knob.default for knob in option.knobs if knob.key == "_target_"]
    if targets:
        lines += [f"Builds `{targets[0]}`.", ""]
    sweeps = [knob for knob in option.knobs if knob.key.startswith("hydra.sweeper.params.") and knob.default]
    if sweeps:
        swept = "; ".join(f"`{k.key.removeprefix('hydra.sweeper.params.')}` over `{k.default}`" for k in sweeps)
        lines += [f"Sweeps {swept}.", ""]
    knobs = [
        knob if not knob.key.endswith("._target_") else replace_meaning(knob, "what this section builds")
        for knob in option.knobs
        if knob.key != "_target_" and not knob.key.startswith("hydra.sweep") and knob.key != "hydra"
    ]
    table = list(_table(knobs, package))
    return [*lines, *(table if len(table) > 2 else ["No knobs of its own."]), ""]


def replace_meaning(knob: Knob, meaning: str) -> Knob:
    return knob if knob.meaning else dataclasses.replace(knob, meaning=meaning)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help=f"exit 1 if {PAGE.name} is not what this makes")
    args = parser.parse_args(argv)
    text = page()
    if args.check:
        if not PAGE.is_file() or PAGE.read_text() != text:
            print(
                f"config_reference: {PAGE} is out of date; "
                "write it again with python -m dcte_sb3.cli.config_reference > docs/configuration.md",
                file=sys.stderr,
            )
            return 1
        return 0
    sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
