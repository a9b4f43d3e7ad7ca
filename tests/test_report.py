"""dcte-report: rows, outcomes, labels, runs.csv, ladder figures and report.html."""

import csv
import importlib.util
import json
import subprocess
import sys
import xml.etree.ElementTree as ElementTree
from html.parser import HTMLParser
from pathlib import Path

import pytest
import yaml

from dcte_sb3.cli.report import main as report_main
from dcte_sb3.reports.runs import launched_jobs, load_runs, read_runs_csv
from dcte_sb3.reports.tables import RUN_COLUMNS, markdown, summarise
from dcte_sb3.stages.assists import JOINT_SEARCH, SINGLE_ROBOT_DISTANCE


def fake_result(directory, pipeline, seed, success, cost, seconds, steps, optimum=28, robots=3, **extra):
    directory.mkdir(parents=True)
    record = {
        "stages": extra.pop("stages", []),
        "scenario": {
            "name": extra.pop("scenario", "paper3"),
            "map_name": extra.pop("map", None),
            "robots": [{}] * robots,
        },
        "pipeline": pipeline,
        "seed": seed,
        "success": success,
        "sum_of_costs": cost if success else None,
        "optimal_sum_of_costs": optimum,
        "lower_bound": extra.pop("lower_bound", 27),
        "wall_time_s": seconds,
        "env_steps": steps,
        **extra,
    }
    (directory / "result.json").write_text(json.dumps(record))


def rows_of(directory, by="scenario"):
    return {(row["pipeline"], row["robots"]): row for row in summarise(load_runs([directory]).runs, by=by)}


def test_rows_give_rates_ratios_shares_at_the_optimum_and_speedups(tmp_path):
    fake_result(tmp_path / "a", "dcte", 0, True, 28, 2.0, 8000, label="dcte_unassisted")
    fake_result(tmp_path / "b", "dcte", 1, True, 30, 4.0, 9000, label="dcte_unassisted")
    fake_result(tmp_path / "c", "joint_dqn", 0, False, None, 30.0, 90000)
    fake_result(tmp_path / "d", "joint_dqn", 1, True, 28, 10.0, 40000)
    rows = rows_of(tmp_path)
    dcte, joint = rows[("dcte_unassisted", 3)], rows[("joint_dqn", 3)]
    assert dcte["success_rate"] == 1.0 and joint["success_rate"] == 0.5 and joint["failed"] == 1
    assert dcte["wall_time_median_s"] == 3.0 and dcte["sum_of_costs_median"] == 29
    assert dcte["cost_ratio_to_optimum_median"] == pytest.approx((1 + 30 / 28) / 2)
    # a median of 1.000 would not say that one run missed the optimum; these do
    assert (dcte["at_optimum"], dcte["with_optimum"]) == (1, 2)
    assert dcte["cost_ratio_to_optimum_max"] == pytest.approx(30 / 28)
    assert dcte["cost_ratio_to_lower_bound_max"] == pytest.approx(30 / 27)
    assert dcte["joint_dqn_over_dcte_wall_time"] == pytest.approx(20.0 / 3.0)  # failures count at their time
    table = markdown(list(rows.values()))
    assert "| dcte_unassisted | grid | 3 | 2 | 100% | 2 solved | 3.00 [2.00, 4.00] |" in table
    assert "| 1/2 | 1.036 [1.071] |" in table


def test_tracked_runs_stay_apart_and_their_contacts_count_over_every_segment(tmp_path):
    def tracked(*contacts):
        return [
            {
                "name": "execution",
                "executor": "pybullet",
                "track": {"robot_robot_contacts": c, "robot_obstacle_contacts": 0},
            }
            for c in contacts
        ]

    fake_result(tmp_path / "a", "dcte", 0, True, 28, 2.0, 8000)
    fake_result(tmp_path / "b", "dcte", 0, True, 28, 5.0, 8000, stages=tracked(0))
    # the tracker's record is cumulative: the last segment's counts hold the earlier ones
    fake_result(tmp_path / "c", "dcte", 1, False, None, 6.0, 8000, stages=tracked(1, 3))
    rows = {(row["pipeline"], row["executor"]): row for row in summarise(load_runs([tmp_path]).runs)}
    assert set(rows) == {("dcte", "grid"), ("dcte", "pybullet")}
    assert rows[("dcte", "grid")]["contacts"] is None and rows[("dcte", "pybullet")]["contacts"] == 3
    assert rows[("dcte", "pybullet")]["success_rate"] == 0.5


def test_peak_memory_is_a_median_and_a_max_over_the_runs_that_measured_it(tmp_path):
    fake_result(tmp_path / "a", "dcte", 0, True, 28, 2.0, 8000, peak_memory_mb=900.0)
    fake_result(tmp_path / "b", "dcte", 1, True, 28, 2.0, 8000, peak_memory_mb=1500.4)
    fake_result(tmp_path / "c", "dcte", 2, True, 28, 2.0, 8000)  # a run from before it was measured
    fake_result(tmp_path / "d", "cbs", 0, True, 28, 0.1, 0)
    rows = rows_of(tmp_path)
    assert rows[("dcte", 3)]["peak_memory_median_mb"] == pytest.approx(1200.2)
    assert rows[("dcte", 3)]["peak_memory_max_mb"] == 1500.4
    table = markdown(list(rows.values()))
    assert table.splitlines()[2].endswith("| peak MB median [max] |")
    assert "| 1,200 [1,500] |" in table and "| - [-] |" in table


def test_variants_stay_apart_and_robot_counts_sort_as_numbers(tmp_path):
    for n in (16, 3, 32, 8):
        fake_result(tmp_path / f"d{n}", "dcte", 0, True, 28, 2.0, 8000, robots=n)
        fake_result(
            tmp_path / f"p{n}", "dcte", 0, True, 28, 1.0, 100, robots=n,
            label="dcte[replan=prioritized]", variant={"replan": "prioritized"},
        )  # fmt: skip
    rows = summarise(load_runs([tmp_path]).runs)
    assert [(row["robots"], row["pipeline"]) for row in rows] == [
        (n, label) for n in (3, 8, 16, 32) for label in ("dcte", "dcte[replan=prioritized]")
    ]


def test_every_way_a_run_ends_is_counted_and_a_crash_without_result_is_not_lost(tmp_path):
    sweep = tmp_path / "sweep"
    fake_result(sweep / "0", "dcte", 0, True, 28, 2.0, 8000)
    fake_result(sweep / "1", "dcte", 1, False, None, 120.0, 9000, timed_out=True, time_limit_s=120)
    fake_result(sweep / "2", "joint_dqn", 0, False, None, 0.1, 0, robots=8, refused="5**8 joint actions")
    fake_result(sweep / "3", "dcte", 2, False, None, 1.0, 10, error="Traceback ...")
    crashed = sweep / "4"
    (crashed / ".hydra").mkdir(parents=True)
    (crashed / "error.txt").write_text("Traceback (most recent call last): ...")
    config = {"scenario": {"path": "paper3", "num_robots": None}, "pipeline": {"name": "dcte"}, "seed": 3}
    (crashed / ".hydra" / "config.yaml").write_text(yaml.safe_dump(config))
    multirun = {
        "hydra": {
            "sweeper": {
                "_target_": "hydra._internal.core_plugins.basic_sweeper.BasicSweeper",
                "params": {"seed": "0,1,2"},
            },
            "overrides": {"task": ["pipeline=dcte,joint_dqn"]},
        }
    }
    (sweep / "multirun.yaml").write_text(yaml.safe_dump(multirun))
    assert launched_jobs(sweep / "multirun.yaml") == 6

    run_set = load_runs([sweep])
    assert sorted(run.status for run in run_set.runs) == ["crashed", "crashed", "refused", "solved", "timed_out"]
    assert run_set.without_result == 1 and run_set.launched == 6
    rows = rows_of(sweep)
    assert rows[("dcte", 3)]["runs"] == 3 and rows[("dcte", 3)]["success_rate"] == pytest.approx(1 / 3)
    assert rows[("dcte", None)]["crashed"] == 1  # the crash before result.json, robots unknown
    assert rows[("joint_dqn", 8)]["refused"] == 1 and rows[("joint_dqn", 8)]["wall_time_median_s"] is None

    completed = subprocess.run(
        [sys.executable, "-m", "dcte_sb3.cli.report", str(sweep)], capture_output=True, text=True, timeout=120
    )
    assert completed.returncode == 0, completed.stderr
    assert "found 5 runs (1 crashed before writing result.json) of 6 launched: 1 left no trace" in completed.stdout
    assert "1 solved, 1 timed out, 1 crashed" in completed.stdout and "1 refused" in completed.stdout


def test_a_ladder_gets_runs_csv_both_figures_and_a_page_that_parses(tmp_path):
    sweep = tmp_path / "sweep"
    for n in (4, 8, 16):
        for seed in (0, 1):
            for map_name in ("room-32-32-4", "maze-32-32-2"):
                fake_result(
                    sweep / f"{map_name}_{n}_{seed}", "cbs", seed, n < 16, 28, 0.1 * n, 0, robots=n,
                    map=map_name, scenario=f"{map_name}-even-{seed + 1}", time_limit_s=60, timed_out=n == 16,
                    failure="CBS reached the time limit, 60 s" if n == 16 else None,
                )  # fmt: skip
    out = tmp_path / "report"
    assert report_main([str(sweep), "--out", str(out), "--by", "robots"]) == 0
    with (out / "runs.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert tuple(rows[0]) == RUN_COLUMNS
    assert len(rows) == len(list(sweep.rglob("result.json"))) == 12
    assert {row["timed_out"] for row in rows if row["robots"] == "16"} == {"True"}
    assert {row["failure"] for row in rows} == {"CBS reached the time limit, 60 s", ""}
    again = read_runs_csv(out / "runs.csv")  # and the CSV gives back the runs and their tables
    assert [run.failure for run in again] == [row["failure"] or None for row in rows]
    assert markdown(summarise(again, by="robots")) == markdown(summarise(load_runs([sweep]).runs, by="robots"))
    for figure in ("success_rate.png", "runtime.png", "report.png"):
        assert (out / figure).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

    page = (out / "report.html").read_text()
    root = ElementTree.fromstring(page.removeprefix("<!DOCTYPE html>\n"))  # strict: well-formed or raises
    assert root.tag == "html"
    images = [img.get("src") for img in root.iter("img")]
    assert len(images) == 3 and all(src.startswith("data:image/png;base64,") for src in images)
    links = [a.get("href") for a in root.iter("a")]
    assert len(links) == 12 and all((out / link).resolve().is_dir() for link in links)
    HTMLParser().feed(page)  # and an HTML parser takes it too


@pytest.mark.parametrize(
    ("content", "message"),
    [("{not json", "not a readable JSON file"), ('{"seed": 1}', "not a dcte-run result (missing scenario")],
)
def test_report_refuses_what_is_not_a_result(tmp_path, content, message):
    (tmp_path / "x").mkdir()
    (tmp_path / "x" / "result.json").write_text(content)
    completed = subprocess.run(
        [sys.executable, "-m", "dcte_sb3.cli.report", str(tmp_path)], capture_output=True, text=True, timeout=60
    )
    assert completed.returncode == 2 and message in completed.stderr
    assert completed.stderr.count("\n") == 1 and "Traceback" not in completed.stderr


def test_report_on_an_empty_directory(tmp_path, capsys):
    assert report_main([str(tmp_path)]) == 2
    assert "no result.json" in capsys.readouterr().err


@pytest.mark.slow
def test_the_smoke_experiment_runs_end_to_end_as_a_ladder(tmp_path):
    completed = subprocess.run(
        [sys.executable, "benchmarks/ladder.py", "smoke", "--counts", "2", "3", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert completed.returncode == 0, completed.stderr
    assert "found 8 runs of 8 launched" in completed.stdout
    assert "| cbs | grid | 2 | 1 | 100% | 1 solved |" in completed.stdout
    for label in ("dcte+search", "dcte_unassisted", "joint_dqn"):
        assert f"| {label} | grid | 3 | 1 |" in completed.stdout
    for name in ("runs.csv", "success_rate.png", "runtime.png", "report.html"):
        assert (tmp_path / "report" / name).is_file()
    records = [json.loads(path.read_text()) for path in tmp_path.rglob("result.json")]
    assert {r["time_limit_s"] for r in records} == {30} and all(r["lower_bound"] > 0 for r in records)
    # what the learners were told follows the pipeline: joint searches only where labelled so
    for record in records:
        declared = {name for names in record["declared_assists"].values() for name in names}
        assert set(record["assists"]) <= declared  # what was used, stage by stage
        assert bool(declared & set(JOINT_SEARCH)) == record["label"].endswith("+search"), record["label"]
        if record["label"] == "dcte_unassisted":
            assert set(record["assists"]) <= declared <= set(SINGLE_ROBOT_DISTANCE) and record["assists"]
            assert "stop_at_single_robot_optimum" not in declared


def load_ladder():
    spec = importlib.util.spec_from_file_location("ladder", Path(__file__).parents[1] / "benchmarks" / "ladder.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_ladders_overrides_after_its_pipelines_stay_overrides():
    args = load_ladder().parse_args(
        ["movingai_room", "--counts", "32", "--pipelines", "dcte", "cbs", "time_limit_s=180", "seed=1", "--out", "x"]
    )
    assert args.counts == [32] and args.pipelines == ["dcte", "cbs"]
    assert args.overrides == ["time_limit_s=180", "seed=1"]


def test_the_ladder_refuses_an_unknown_pipeline_in_one_line(capsys):
    assert load_ladder().main(["smoke", "--pipelines", "dcte", "dcte_fast"]) == 2
    error = capsys.readouterr().err
    assert error.startswith("ladder.py: no pipeline 'dcte_fast' (available: cbs, dcte,") and error.count("\n") == 1


def test_the_ladder_stops_on_a_sweep_refused_as_bad_input(tmp_path, capsys):
    assert load_ladder().main(["smoke", "--counts", "2", "3", "--out", str(tmp_path), "seed=0,time_limit_s=9"]) == 2
    out = capsys.readouterr().out
    assert "scenario.num_robots=2" in out and "scenario.num_robots=3" not in out
    assert not (tmp_path / "report").exists()


def test_a_dcte_row_beside_a_refused_joint_dqn_has_no_speed_up(tmp_path):
    fake_result(tmp_path / "d", "dcte", 0, True, 60, 5.0, 9000, robots=8, label="dcte_unassisted")
    fake_result(tmp_path / "j", "joint_dqn", 0, False, None, 0.1, 0, robots=8, refused="5**8 joint actions")
    rows = {row["pipeline"]: row for row in summarise(load_runs([tmp_path]).runs)}
    assert rows["dcte_unassisted"]["joint_dqn_over_dcte_wall_time"] is None and rows["joint_dqn"]["refused"] == 1


def test_dcte_is_timed_against_the_joint_dqn_with_its_own_stop_rule(tmp_path):
    fake_result(tmp_path / "s", "dcte", 0, True, 28, 1.0, 900, label="dcte+search")
    fake_result(tmp_path / "u", "dcte", 0, True, 28, 4.0, 9000, label="dcte_unassisted")
    fake_result(tmp_path / "js", "joint_dqn", 0, True, 28, 3.0, 30000, label="joint_dqn+search")
    fake_result(tmp_path / "ju", "joint_dqn", 0, True, 28, 20.0, 90000)
    fake_result(tmp_path / "old", "dcte", 0, True, 28, 2.0, 900)  # from before assists were recorded
    rows = {row["pipeline"]: row for row in summarise(load_runs([tmp_path]).runs)}
    assert rows["dcte+search"]["joint_dqn_over_dcte_wall_time"] == pytest.approx(3.0)  # not 20 / 1
    assert rows["dcte_unassisted"]["joint_dqn_over_dcte_wall_time"] == pytest.approx(5.0)
    assert rows["dcte"]["joint_dqn_over_dcte_wall_time"] is None
