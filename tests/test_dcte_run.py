"""dcte-run end to end, in a subprocess as a user runs it."""

import json
import signal
import subprocess
import sys
import time

import pytest
from conftest import default_sigint
from PIL import Image

from dcte_sb3.plans.plan import Plan
from dcte_sb3.plans.validate import plan_faults
from dcte_sb3.world import load_scenario

REQUIRED_KEYS = {
    "scenario",
    "pipeline",
    "seed",
    "success",
    "paths",
    "sum_of_costs",
    "makespan",
    "wall_time_s",
    "env_steps",
    "stages",
}


def dcte_run(tmp_path, *overrides, timeout=300):
    run_dir = tmp_path / "run"
    command = [sys.executable, "-m", "dcte_sb3.cli.run", f"hydra.run.dir={run_dir}", "progress_bar=false", *overrides]
    completed = subprocess.run(command, capture_output=True, text=True, timeout=timeout)
    return completed, run_dir


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["paper3", "corridor"])
def test_dcte_run_plans_validates_and_writes_its_outputs(tmp_path, scenario):
    completed, run_dir = dcte_run(tmp_path, f"scenario={scenario}", "n_jobs=2")
    result = json.loads((run_dir / "result.json").read_text())
    assert set(result) >= REQUIRED_KEYS
    assert completed.returncode == (0 if result["success"] else 1), completed.stderr
    assert result["success"], result["failure"]
    # the result is what an independent check accepts, and its figures are the plan's
    loaded = load_scenario(scenario)
    plan = Plan.from_lists(result["paths"])
    assert plan_faults(loaded, plan) == []
    assert result["sum_of_costs"] == plan.sum_of_costs and result["makespan"] == plan.makespan
    assert result["scenario"]["map"] == loaded.map_rows()
    assert result["env_steps"] == sum(stage["env_steps"] for stage in result["stages"]) > 0
    # two workers with torch each: their PSS together is well above a bare interpreter's
    assert 200 < result["peak_memory_mb"] < 4000
    assert {stage["name"] for stage in result["stages"]} >= {
        "decentralized_planning",
        "conflict_detection",
        "execution",
    }
    assert (run_dir / "plan.png").stat().st_size > 0
    with Image.open(run_dir / "plan.gif") as animation:
        assert animation.n_frames >= result["makespan"] + 1
    assert (run_dir / "plan.gif").stat().st_size < 400_000
    assert list((run_dir / "tensorboard").glob("stage1_robot1_1/events.out.tfevents.*"))
    assert (run_dir / "models" / "stage1_robot1.zip").is_file()
    assert "validated plan" in completed.stdout


def test_stages_swap_from_the_command_line(tmp_path):
    completed, run_dir = dcte_run(
        tmp_path, "pipeline/plan_individually=astar", "pipeline/replan=prioritized", "plot=false"
    )
    assert completed.returncode == 0, completed.stderr
    result = json.loads((run_dir / "result.json").read_text())
    assert result["sum_of_costs"] == 28 and result["env_steps"] == 0
    assert result["stages"][0]["planner"] == "astar"


def test_bad_scenario_file_is_one_line_and_exit_status_2(tmp_path):
    completed, run_dir = dcte_run(tmp_path, f"scenario.path={tmp_path / 'absent.yaml'}")
    assert completed.returncode == 2
    assert completed.stderr.strip().count("\n") == 0 and "absent.yaml: no such file" in completed.stderr
    assert "Traceback" not in completed.stderr
    assert not (run_dir / "result.json").exists()


def _without_times(record):
    """A result.json without anything measured in seconds or megabytes, nor which stage-3
    attempts trained ahead (that depends on when a worker was spare, as wall times do)."""
    if isinstance(record, dict):
        return {
            k: _without_times(v)
            for k, v in record.items()
            if "time" not in k and "memory" not in k and not k.startswith("trained_ahead")
        }
    if isinstance(record, list):
        return [_without_times(v) for v in record]
    return record


@pytest.mark.slow
def test_same_config_and_seed_give_the_same_result(tmp_path):
    records = []
    for name in ("first", "second"):
        completed, run_dir = dcte_run(tmp_path / name, "seed=3", "plot=false")
        assert completed.returncode == 0, completed.stderr
        records.append(json.loads((run_dir / "result.json").read_text()))
    assert records[0]["paths"] == records[1]["paths"]
    assert _without_times(records[0]) == _without_times(records[1])


@pytest.mark.slow
@pytest.mark.parametrize("signal_number", [signal.SIGINT, signal.SIGTERM])
def test_an_interrupted_run_records_what_it_finished(tmp_path, signal_number):
    run_dir = tmp_path / "run"
    command = [
        sys.executable,
        "-m",
        "dcte_sb3.cli.run",
        f"hydra.run.dir={run_dir}",
        "progress_bar=false",
        "scenario=warehouse",
        "n_jobs=1",
        # every robot trains exactly 8,000 steps (a few seconds): the signal comes during robot 2's
        "agent.early_stopping.patience=null",
        "agent.single_robot_timesteps=8000",
        "agent.single_robot_timesteps_per_step=0",
    ]
    process = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=default_sigint
    )
    deadline = time.monotonic() + 120
    while not list((run_dir / "models").glob("stage1_robot1.zip")) and time.monotonic() < deadline:
        time.sleep(0.2)  # wait until robot 1's training has finished and robot 2's is running
    process.send_signal(signal_number)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr
    assert "interrupted" in stderr and "Traceback" not in stderr
    result = json.loads((run_dir / "result.json").read_text())
    assert result["interrupted"] is True and result["success"] is False
    assert (run_dir / "models" / "stage1_robot1.zip").is_file()
    assert list((run_dir / "tensorboard").glob("stage1_robot1_1/events.out.tfevents.*"))


BAD_SCENARIOS = {
    "malformed.yaml": ("map: [unclosed\n", "malformed YAML"),
    "ragged.yaml": ("map: |\n  ...\n  ..\nrobots:\n  - {start: [0, 0], goal: [0, 2]}\n", "row 1 has 2 cells"),
    "unknown.yaml": ("map: |\n  .x.\nrobots:\n  - {start: [0, 0], goal: [0, 2]}\n", "unknown map character 'x'"),
    "outside.yaml": (
        "map: |\n  ...\nrobots:\n  - {start: [0, 5], goal: [0, 2]}\n",
        "robot 1 start [0, 5] is out of bounds",
    ),
    "on_obstacle.yaml": (
        "map: |\n  .@.\nrobots:\n  - {start: [0, 0], goal: [0, 1]}\n",
        "robot 1 goal [0, 1] is on an obstacle",
    ),
    "shared.yaml": (
        "map: |\n  ....\nrobots:\n  - {start: [0, 0], goal: [0, 3]}\n  - {start: [0, 1], goal: [0, 3]}\n",
        "robots 1 and 2 share the goal cell [0, 3]",
    ),
    "unreachable.yaml": ("map: |\n  .@.\nrobots:\n  - {start: [0, 0], goal: [0, 2]}\n", "unreachable"),
    "empty.yaml": ("map: |\n  ...\nrobots: []\n", "no robots"),
}


@pytest.mark.parametrize("name", BAD_SCENARIOS)
def test_bad_scenarios_exit_2_with_one_line_and_no_run_output(tmp_path, name):
    text, message = BAD_SCENARIOS[name]
    (tmp_path / name).write_text(text)
    completed, run_dir = dcte_run(tmp_path, f"scenario.path={tmp_path / name}", timeout=120)
    assert completed.returncode == 2, completed.stderr
    assert completed.stderr.strip().count("\n") == 0 and message in completed.stderr
    assert name in completed.stderr and "Traceback" not in completed.stderr
    assert not (run_dir / "result.json").exists()


def test_a_crashed_run_leaves_a_failed_result_and_its_traceback(tmp_path):
    # a stage callable that cannot take the stage's arguments: a crash inside the pipeline
    completed, run_dir = dcte_run(
        tmp_path,
        "pipeline.plan_individually._target_=builtins.divmod",
        "~pipeline.plan_individually.stop_at_shortest_path",  # else refused as bad input, before any stage
        "plot=false",
    )
    assert completed.returncode == 1
    assert "internal error: TypeError" in completed.stderr
    result = json.loads((run_dir / "result.json").read_text())
    assert result["success"] is False and result["failure"].startswith("internal error: TypeError")
    assert "Traceback" in result["error"] and "divmod" in result["error"]
    assert "divmod" in (run_dir / "error.txt").read_text()


@pytest.mark.parametrize(
    "overrides",
    [
        ("scenario=warehouse", "n_jobs=2"),  # stage-1 trainings in worker processes
        ("pipeline=joint_dqn", "agent.early_stopping.patience=null"),  # one long training here
    ],
    ids=["stage-1 workers", "joint DQN training"],
)
def test_a_run_past_its_time_limit_stops_in_time_and_says_so(tmp_path, overrides):
    started = time.monotonic()
    completed, run_dir = dcte_run(tmp_path, "time_limit_s=3", "plot=false", *overrides)
    elapsed = time.monotonic() - started
    assert completed.returncode == 1, completed.stderr
    assert "time limit time_limit_s=3 reached" in completed.stderr and "Traceback" not in completed.stderr
    result = json.loads((run_dir / "result.json").read_text())
    assert result["success"] is False and result["timed_out"] is True and result["time_limit_s"] == 3
    assert result["failure"].startswith("time limit time_limit_s=3 reached in ")
    assert 3.0 <= result["wall_time_s"] < 4.5
    assert elapsed < 20  # start-up and imports included


def test_joint_dqn_over_too_many_robots_is_bad_input_and_recorded_as_refused(tmp_path):
    completed, run_dir = dcte_run(tmp_path, "pipeline=joint_dqn", "scenario=warehouse", timeout=120)
    assert completed.returncode == 2
    assert "use pipeline=dcte" in completed.stderr and "Traceback" not in completed.stderr
    result = json.loads((run_dir / "result.json").read_text())
    assert result["success"] is False and "use pipeline=dcte" in result["refused"]


def test_a_swapped_stage_is_labelled_as_a_variant(tmp_path):
    completed, run_dir = dcte_run(
        tmp_path, "pipeline/plan_individually=astar", "pipeline.max_robots=3", "plot=false", timeout=120
    )
    assert completed.returncode == 0, completed.stderr
    result = json.loads((run_dir / "result.json").read_text())
    assert result["pipeline"] == "dcte"
    # stage 3 is the default, search-assisted one
    assert result["label"] == "dcte[max_robots=3,plan_individually=astar]+search"
    assert result["lower_bound"] == 27 and result["optimal_sum_of_costs"] == 28  # paper3: 3 x 9, one wait


def test_an_earlier_run_is_never_overwritten(tmp_path):
    completed, run_dir = dcte_run(tmp_path, "pipeline=cbs", "plot=false", timeout=120)
    assert completed.returncode == 0
    before = (run_dir / "result.json").read_text()
    again, _ = dcte_run(tmp_path, "pipeline=cbs", "plot=false", timeout=120)
    assert again.returncode == 2 and "already holds" in again.stderr
    assert (run_dir / "result.json").read_text() == before


@pytest.mark.parametrize(
    "override, message",
    [
        (
            "scenario=nope",
            "Could not find 'scenario/nope'; Available options in 'scenario': corridor, movingai, paper3",
        ),
        ("nokey=3", "Could not override 'nokey'"),
        ("seed=[", "no viable alternative at input '['"),
        ("+scenario.foo=1", "scenario: load_scenario() got an unexpected keyword argument 'foo'"),
        ("seed=abc", "seed must be an integer, got 'abc'"),
        ("n_jobs=0", "n_jobs must be an integer >= 1, got 0"),
        ("time_limit_s=-1", "time_limit_s must be null or a number > 0, got -1"),
        ("plot=maybe", "plot must be true or false"),
        ("tracker.control_hz=70", "tracker control_hz must divide 240"),
        ("agent.env.observation=onehot", "agent.model (stage 1): EmbeddingMlpPolicy needs Discrete"),
        ("pipeline.replan.give_up_steps=0", "give_up_steps must be at least 1 or null, got 0"),
        (
            "agent.single_robot_exploring_starts=2",
            "agent.single_robot_exploring_starts must be a probability in [0, 1], got 2",
        ),
        ("pipeline.replan.max_conflict_steps=-1", "max_conflict_steps must be at least 0 or null, got -1"),
        ("pipeline.replan.blocker_above_steps=-1", "blocker_above_steps must be at least 0 or null, got -1"),
        ("pipeline.replan.rested_return_reward=1", "rested_return_reward must be at most 0 or null, got 1"),
        ("workers.train_ahead=maybe", "train_ahead must be true or false, got 'maybe'"),
        ("agent.model.policy=CnnPolicy", "agent.model (stage 1): NatureCNN must be used with a gym.spaces.Box"),
    ],
)
def test_config_errors_are_one_line_and_exit_2(tmp_path, override, message):
    extra = ("tracker=pybullet",) if override.startswith("tracker.") else ()
    completed, run_dir = dcte_run(tmp_path, override, *extra, timeout=120)
    assert completed.returncode == 2, completed.stderr
    assert completed.stderr.strip().count("\n") == 0, completed.stderr
    assert completed.stderr.startswith("dcte-run: ") and message in completed.stderr
    assert not (run_dir / "result.json").exists()


@pytest.mark.slow
def test_a_resumed_run_reuses_finished_stages_and_matches_an_uninterrupted_one(tmp_path):
    overrides = ["n_jobs=1", "plot=false"]
    run_dir = tmp_path / "run"
    command = [sys.executable, "-m", "dcte_sb3.cli.run", f"hydra.run.dir={run_dir}", "progress_bar=false", *overrides]
    process = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=default_sigint
    )
    deadline = time.monotonic() + 120
    # robot 1 is finished once its resume-cache entry exists; its model file is written a moment earlier
    while not list((run_dir / "cache").glob("stage1_robot1_*.json")) and time.monotonic() < deadline:
        time.sleep(0.2)
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 130 and f"dcte-run resume={run_dir}" in stderr
    interrupted = json.loads((run_dir / "result.json").read_text())

    resumed = subprocess.run(
        [sys.executable, "-m", "dcte_sb3.cli.run", f"resume={run_dir}", "progress_bar=false"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert resumed.returncode == 0, resumed.stderr
    result = json.loads((run_dir / "result.json").read_text())
    assert result["success"] and result["resumed"] is True
    assert 1 in result["stages"][0]["resumed_robots"]
    # the interrupted record is kept beside the new one, and the first config snapshot too
    assert json.loads((run_dir / "result.interrupted1.json").read_text()) == interrupted
    assert (run_dir / ".hydra" / "config.yaml").is_file() and (run_dir / ".hydra" / "resume").is_dir()

    reference, reference_dir = dcte_run(tmp_path / "reference", *overrides)
    assert reference.returncode == 0, reference.stderr
    expected = json.loads((reference_dir / "result.json").read_text())
    for key in ("paths", "sum_of_costs", "makespan", "env_steps", "collision_areas"):
        assert result[key] == expected[key], key


def test_resume_refuses_what_it_cannot_continue(tmp_path):
    finished, run_dir = dcte_run(tmp_path, "pipeline/plan_individually=astar", "pipeline/replan=prioritized")
    assert finished.returncode == 0, finished.stderr
    cases = {
        f"resume={tmp_path / 'nowhere'}": "is not a dcte-run run directory",
        f"resume={run_dir}": "holds a finished run",
    }
    for override, message in cases.items():
        completed = subprocess.run(
            [sys.executable, "-m", "dcte_sb3.cli.run", override], capture_output=True, text=True, timeout=120
        )
        assert completed.returncode == 2 and message in completed.stderr, completed.stderr
        assert completed.stderr.strip().count("\n") == 0
    completed = subprocess.run(
        [sys.executable, "-m", "dcte_sb3.cli.run", f"resume={run_dir}", "seed=3"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert completed.returncode == 2 and "only progress_bar, plot, n_jobs, workers may change" in completed.stderr
    assert json.loads((run_dir / "result.json").read_text())["success"]  # untouched


@pytest.mark.parametrize("launcher", ["basic", "joblib", "submitit_local"])
def test_a_sweep_exits_with_its_worst_jobs_status(tmp_path, launcher):
    """Also with joblib and submitit, whose jobs run in processes the parent cannot read codes from."""
    (tmp_path / "case.yaml").write_text("map: |\n  ....\nrobots:\n  - {start: [0, 0], goal: [0, 3]}\n")

    def sweep(name, *overrides):
        command = [
            sys.executable, "-m", "dcte_sb3.cli.run", "-m", f"hydra/launcher={launcher}",
            f"hydra.sweep.dir={tmp_path / name}", "pipeline=cbs", "plot=false", "progress_bar=false", *overrides,
        ]  # fmt: skip
        return subprocess.run(command, capture_output=True, text=True, timeout=300)

    good = sweep("good", f"scenario.path={tmp_path / 'case.yaml'}", "seed=0,1")
    assert good.returncode == 0, good.stderr
    assert [path.read_text() for path in sorted((tmp_path / "good").rglob("exit_status"))] == ["0\n", "0\n"]
    results = [json.loads(path.read_text()) for path in sorted((tmp_path / "good").rglob("result.json"))]
    assert [(result["seed"], result["success"]) for result in results] == [(0, True), (1, True)]
    mixed = sweep("mixed", f"scenario.path={tmp_path / 'case.yaml'},{tmp_path / 'absent.yaml'}")
    assert mixed.returncode == 2, mixed.stderr


def test_one_line_keeps_the_message_and_the_options_and_drops_the_search_path():
    from dcte_sb3.cli.config_errors import one_line

    hydra_text = (
        "In 'config': Could not find 'scenario/nope'\n\nAvailable options in 'scenario':\n\tcorridor\n\tpaper3\n"
        "Config search path:\n\tprovider=hydra, path=pkg://hydra.conf\n\n"
        "Set the environment variable HYDRA_FULL_ERROR=1 for a complete stack trace.\n"
    )
    assert one_line(hydra_text) == (
        "In 'config': Could not find 'scenario/nope'; Available options in 'scenario': corridor, paper3"
    )


MAP_1X4 = "type octile\nheight 1\nwidth 4\nmap\n....\n"
SCEN_1X4 = "version 1\n0\tm.map\t4\t1\t0\t0\t3\t0\t3\n"
BAD_FILES = {
    "wrong_header": (
        {"m.map": "type octile\nwidth 4\nheight 1\nmap\n....\n", "m.scen": SCEN_1X4},
        "m.scen",
        "the MovingAI header must be 'type', 'height', 'width', 'map' in that order",
    ),
    "scen_misfit": (
        {"m.map": MAP_1X4, "m.scen": "version 1\n0\tm.map\t8\t8\t0\t0\t3\t0\t3\n"},
        "m.scen",
        "agent map size 8x8 does not fit the 1x4 map",
    ),
    "not_utf8": ({"bad.yaml": b"map: \xff\xfe\n"}, "bad.yaml", "cannot be read"),
    "a_directory": ({}, "folder.yaml", "cannot be read"),
}


@pytest.mark.parametrize("name", BAD_FILES)
def test_bad_movingai_and_unreadable_files_exit_2_with_one_line(tmp_path, name):
    files, target, message = BAD_FILES[name]
    for file_name, content in files.items():
        path = tmp_path / file_name
        path.write_bytes(content) if isinstance(content, bytes) else path.write_text(content)
    if name == "a_directory":
        (tmp_path / target).mkdir()
    completed, run_dir = dcte_run(tmp_path, f"scenario.path={tmp_path / target}", "scenario.num_robots=1", timeout=120)
    assert completed.returncode == 2, completed.stderr
    assert completed.stderr.strip().count("\n") == 0 and message in completed.stderr, completed.stderr
    assert not (run_dir / "result.json").exists()


def test_the_unassisted_preset_refuses_a_part_that_needs_the_search(tmp_path):
    completed, run_dir = dcte_run(tmp_path, "pipeline=dcte_unassisted", "pipeline.replan.alone_attempts=1", timeout=120)
    assert completed.returncode == 2 and completed.stderr.count("\n") == 1, completed.stderr
    assert "search_areas=false: alone_attempts=1 need(s) the joint search at solve time" in completed.stderr
    assert not (run_dir / "result.json").exists()
