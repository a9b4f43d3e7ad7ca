"""benchmarks/RESULTS.md against the per-run CSVs it is made of: every table regenerates."""

import csv
import importlib.util
from pathlib import Path

from dcte_sb3.reports.labels import run_variant

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"


def results_tables():
    spec = importlib.util.spec_from_file_location("results_tables", BENCHMARKS / "results_tables.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_table_of_the_results_page_regenerates_from_its_committed_csv():
    module = results_tables()
    csvs = sorted(module.DATA.glob("*.csv"))
    assert csvs, "benchmarks/data/ holds no runs.csv"
    assert module.missing_tables() == []


def test_a_changed_run_changes_its_table(tmp_path):
    module = results_tables()
    source = sorted(module.DATA.glob("*.csv"))[0]
    with source.open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    rows[0]["wall_time_s"] = "9999.5"
    changed = tmp_path / source.name
    with changed.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    page = tmp_path / "RESULTS.md"
    page.write_text(module.PAGE.read_text())
    assert module.missing_tables(page, tmp_path) == [source.name]


def test_a_preset_that_extends_dcte_is_no_variant_of_it():
    choices = {"pipeline/plan_individually": "per_dqn", "pipeline/replan": "joint_dqn", "pipeline": "dcte_unassisted"}
    assert run_variant("dcte_unassisted", choices, []) == {}
    assert run_variant("dcte", choices | {"pipeline/replan": "prioritized"}, []) == {"replan": "prioritized"}


def test_a_stage_3_part_switched_off_is_a_variant_and_its_defaults_are_not():
    parts = {"blocker": "on", "alone": "on", "reroute": "on", "idle_partners": "off", "rests": "on"}
    choices = {"pipeline/plan_individually": "per_dqn", "pipeline/replan": "joint_dqn"}
    choices |= {f"pipeline/replan/parts/{part}": option for part, option in parts.items()}
    assert run_variant("dcte", choices, []) == {}
    assert run_variant("dcte", choices | {"pipeline/replan/parts/reroute": "off"}, []) == {"reroute": "off"}
    # the unassisted preset's own parts are off: only a part turned back on is a variant
    unassisted = choices | {f"pipeline/replan/parts/{part}": "off" for part in ("blocker", "alone", "reroute")}
    assert run_variant("dcte_unassisted", unassisted, []) == {}
    assert run_variant("dcte_unassisted", unassisted | {"pipeline/replan/parts/alone": "on"}, []) == {"alone": "on"}


def test_failures_are_counted_by_reason(tmp_path):
    module = results_tables()
    source = sorted(module.DATA.glob("*.csv"))[0]
    with source.open(newline="") as handle:
        rows = list(csv.DictReader(handle))[:3]
    for row, (status, failure) in zip(rows, [("failed", "no plan"), ("failed", "no plan"), ("timed_out", "")]):
        row |= {"status": status, "success": "False", "failure": failure} | {k: rows[0][k] for k in ("map", "robots")}
        row["pipeline"] = "dcte+search"
    path = tmp_path / "runs.csv"
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    table = module.failures(path).splitlines()
    assert [line.rsplit("|", 3)[1:3] for line in table[2:]] == [[" 2 ", " no plan "], [" 1 ", " timed out "]]


def test_speed_ups_are_paired_seed_by_seed_under_one_stop_rule(tmp_path):
    module = results_tables()
    source = sorted(module.DATA.glob("*.csv"))[0]
    with source.open(newline="") as handle:
        template = list(csv.DictReader(handle))[0]
    times = {("dcte_unassisted", 0): 2.0, ("joint_dqn", 0): 10.0, ("dcte_unassisted", 1): 4.0, ("joint_dqn", 1): 8.0}
    times |= {("dcte+search", 0): 1.0, ("joint_dqn", 2): 1.0}  # no partner under its own stop rule
    rows = [
        template
        | {"pipeline": pipeline, "seed": str(seed), "wall_time_s": str(wall)}
        | {"success": "True", "timed_out": "False", "status": "solved", "failure": ""}
        for (pipeline, seed), wall in times.items()
    ]
    path = tmp_path / "runs.csv"
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(template))
        writer.writeheader()
        writer.writerows(rows)
    lines = module.paired(path).splitlines()
    assert len(lines) == 3, lines
    assert lines[2] == "| unassisted | dcte_unassisted | joint_dqn | 2 | 3.50 [2.00, 5.00] | 3.00 |"
