"""docs/configuration.md against conf/ and the settings dataclasses it is made from."""

import dataclasses
import shutil

from dcte_sb3.cli import config_reference
from dcte_sb3.config import CONF_DIR
from dcte_sb3.stages.replan.settings import JointReplanSettings


def test_the_configuration_reference_is_up_to_date():
    assert config_reference.PAGE.read_text() == config_reference.page(), (
        "docs/configuration.md is out of date: python -m dcte_sb3.cli.config_reference > docs/configuration.md"
    )
    assert config_reference.main(["--check"]) == 0


def test_every_knob_on_the_page_says_what_it_means():
    rows = [line for line in config_reference.page().splitlines() if line.startswith("| `")]
    assert len(rows) > 150
    assert [row for row in rows if row.endswith("|  |")] == []


def test_stage_3_knobs_mean_what_their_settings_dataclass_says():
    text = config_reference.page()
    docs = config_reference._field_docstrings(JointReplanSettings)
    for field in dataclasses.fields(JointReplanSettings):
        meaning = config_reference._one_line(docs[field.name])
        assert f"| `pipeline.replan.{field.name}` |" in text
        assert meaning in text, field.name


def test_yaml_comments_on_the_line_aligned_under_it_or_above_it():
    description, knobs = config_reference.read_yaml_knobs(
        "# An option.\n"
        "#   dcte-run group=option\n"
        "defaults:\n"
        "  - base\n"
        "a: 1        # on the line\n"
        "            # and under it\n"
        "# above it\n"
        "b: x\n"
        "section:    # a section\n"
        "  c: [1, 2]\n"
        "  _private: null\n"
    )
    assert description == "An option.\n  dcte-run group=option"
    assert config_reference._description(description) == [
        "An option.",
        "",
        "```bash",
        "dcte-run group=option",
        "```",
        "",
    ]
    assert [(k.key, k.default, k.meaning) for k in knobs] == [
        ("a", "1", "on the line and under it"),
        ("b", "x", "above it"),
        ("section", "", "a section"),
        ("section.c", "[1, 2]", ""),
    ]


def test_a_changed_comment_changes_the_page(tmp_path):
    conf = tmp_path / "conf"
    shutil.copytree(CONF_DIR, conf)
    path = conf / "pipeline" / "dcte.yaml"
    path.write_text(path.read_text().replace("max_rounds: 30", "max_rounds: 31"))
    changed = config_reference.page(conf)
    assert changed != config_reference.page()
    assert "| `pipeline.max_rounds` | `31` |" in changed


def test_a_wheel_installs_every_config_group():
    import configparser

    setup = configparser.ConfigParser()
    setup.read(CONF_DIR.parent / "setup.cfg")
    installed = {value.strip() for value in setup["options.data_files"].values()}
    groups = {path.parent.relative_to(CONF_DIR.parent) for path in CONF_DIR.rglob("*.yaml")}
    assert {f"{group}/*.yaml" for group in groups} <= installed
