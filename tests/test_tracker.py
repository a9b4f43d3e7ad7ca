"""The pybullet LIMO tracker: the controller, the robot model, tracking, contacts, stage 6."""

import json
import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import default_sigint

from dcte_sb3.baselines.cbs import conflict_based_search
from dcte_sb3.plans.plan import Plan
from dcte_sb3.plans.problem import PlanningProblem
from dcte_sb3.tracker import PybulletTracker, WaypointController, track_plan
from dcte_sb3.tracker.limo import AXLE_FRICTION_SCALE
from dcte_sb3.world import ObstacleEvent, scenario_from_dict


def problem_of(rows, robots, cell_size_m=2.0):
    grid = np.array([[ch == "@" for ch in row] for row in rows])
    return PlanningProblem(grid, tuple(tuple(s) for s, _ in robots), tuple(tuple(g) for _, g in robots), cell_size_m)


# --- the (v, omega) law, without a simulator ---------------------------------------------------


def test_controller_turns_in_place_toward_a_waypoint_behind_it():
    controller = WaypointController()
    v, omega = controller.command((0.0, 0.0, 0.0), (0.0, 0.0), (0.0, -2.0))  # facing +x, target at -y
    assert v == 0.0 and omega == pytest.approx(-controller.max_omega)


def test_controller_drives_at_cruise_speed_when_aligned_and_slows_at_the_end():
    controller = WaypointController(speed_mps=0.5)
    v, omega = controller.command((0.0, 0.0, 0.0), (0.0, 0.0), (2.0, 0.0))
    assert v == pytest.approx(0.5) and omega == pytest.approx(0.0)
    v_near, _ = controller.command((1.9, 0.0, 0.0), (0.0, 0.0), (2.0, 0.0))
    assert 0 < v_near < 0.5


def test_controller_steers_back_to_the_segment_and_backs_up_after_an_overshoot():
    controller = WaypointController()
    _, omega = controller.command((1.0, 0.2, 0.0), (0.0, 0.0), (4.0, 0.0))  # left of the line
    assert omega < 0
    v, _ = controller.command((2.1, 0.0, 0.0), (0.0, 0.0), (2.0, 0.0))  # just past the end
    assert v < 0


@pytest.mark.parametrize("bad", [{"speed_mps": 0}, {"max_omega": -1}, {"turn_in_place_rad": 2.0}])
def test_controller_refuses_bad_settings(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        WaypointController(**bad)


def test_tracker_refuses_a_control_rate_that_does_not_divide_the_physics_rate():
    with pytest.raises(ValueError, match="control_hz"):
        PybulletTracker(control_hz=70)


# --- the LIMO model --------------------------------------------------------------------------


def _turn_rate_in_place(axle_friction_scale):
    """Fraction of a commanded 0.5 rad/s a LIMO turns at on the spot over 2 s, and its drift (m)."""
    import pybullet
    from pybullet_utils.bullet_client import BulletClient

    from dcte_sb3.tracker.limo import Limo

    bullet = BulletClient(connection_mode=pybullet.DIRECT)
    try:
        bullet.setGravity(0, 0, -9.81)
        bullet.setPhysicsEngineParameter(enableConeFriction=0)
        bullet.createMultiBody(0, bullet.createCollisionShape(pybullet.GEOM_PLANE))
        robot = Limo(bullet, 0.0, 0.0, axle_friction_scale=axle_friction_scale)
        for _ in range(60):
            bullet.stepSimulation()
        robot.drive(0.0, 0.5)
        turned, previous = 0.0, robot.pose()[2]
        for _ in range(480):  # 2 s
            bullet.stepSimulation()
            yaw = robot.pose()[2]
            turned += (yaw - previous + math.pi) % (2 * math.pi) - math.pi
            previous = yaw
        x, y, _ = robot.pose()
    finally:
        bullet.disconnect()
    return turned / 2.0 / 0.5, math.hypot(x, y)


def test_isotropic_wheel_friction_keeps_a_skid_steer_limo_from_turning():
    """The known skid-steer pitfall: with the same friction along the axle as along the rolling
    direction, a body whose wheelbase exceeds its track does not turn on the spot."""
    rate, _ = _turn_rate_in_place(axle_friction_scale=1.0)
    assert abs(rate) < 0.05


def test_limo_turns_in_place_at_most_of_the_commanded_rate():
    """The fix: low friction along the axle (the bundled model's default)."""
    rate, drift = _turn_rate_in_place(axle_friction_scale=AXLE_FRICTION_SCALE)
    assert rate > 0.8
    assert drift < 0.05  # in place


# --- tracking --------------------------------------------------------------------------------


def test_paper3_optimal_plan_is_tracked_without_contact(paper3):
    plan = conflict_based_search(paper3.grid, paper3.starts, paper3.goals, 10).plan
    execution, record = track_plan(PlanningProblem.from_scenario(paper3), plan)
    assert execution.success and record.success
    assert all(r.reached_goal for r in record.robots)
    assert record.robot_robot_contacts == record.robot_obstacle_contacts == 0
    tolerance = PybulletTracker().position_tolerance_m
    assert all(r.max_cross_track_error_m < 2 * tolerance for r in record.robots)
    assert 0 < record.min_robot_distance_m < 2 * paper3.cell_size_m
    assert record.plan_steps == plan.horizon
    assert max(r.time_to_goal_s for r in record.robots) == pytest.approx(record.sim_time_s, abs=1e-3)
    assert execution.executed.trimmed() == plan.trimmed()


def test_robots_keep_to_the_plan_time_steps():
    """A robot that waits in the plan is still on its cell while the other finishes its step."""
    problem = problem_of(["....", "...."], [((0, 0), (0, 2)), ((1, 0), (1, 1))])
    plan = Plan.from_lists([[[0, 0], [0, 1], [0, 2]], [[1, 0], [1, 0], [1, 1]]])
    _, record = track_plan(problem, plan)
    first, second = record.robots
    assert record.success
    # robot 2 waits out step 1, so it arrives with robot 1's second step, not before
    assert second.time_to_goal_s == pytest.approx(first.time_to_goal_s, abs=1e-6)


def test_a_plan_through_an_obstacle_stops_short_of_it_and_fails():
    problem = problem_of(["..@.."], [((0, 0), (0, 4))])
    plan = Plan.from_lists([[[0, 0], [0, 1], [0, 2], [0, 3], [0, 4]]])
    execution, record = track_plan(problem, plan)
    assert not record.success and not execution.success
    assert record.failures == ["robot 1: way to [0, 2] blocked at step 1"]
    assert record.interruptions == [{"t": 1, "robots": [1], "detected_by": ["lidar"]}]
    assert record.robot_obstacle_contacts == 0 and not record.robots[0].reached_goal


def test_a_corridor_narrower_than_limo_is_a_robot_obstacle_contact():
    # 0.2 m cells: the corridor is 0.2 m wide and LIMO 0.22 m
    problem = problem_of(["@@@@", "....", "@@@@"], [((1, 0), (1, 3))], cell_size_m=0.2)
    plan = Plan.from_lists([[[1, 0], [1, 1], [1, 2], [1, 3]]])
    execution, record = track_plan(problem, plan, tracker=PybulletTracker(position_tolerance_m=0.05))
    assert record.robot_obstacle_contacts >= 1 and not record.success and not execution.success
    assert any("touched obstacle" in c for c in execution.collisions)


def test_a_head_on_swap_is_a_robot_robot_contact():
    problem = problem_of(["...."], [((0, 1), (0, 2)), ((0, 2), (0, 1))])
    plan = Plan.from_lists([[[0, 1], [0, 2]], [[0, 2], [0, 1]]])
    _, record = track_plan(problem, plan, tracker=PybulletTracker(step_timeout_factor=1.0))
    assert record.robot_robot_contacts >= 1 and not record.success
    assert record.min_robot_distance_m == 0.0


def test_a_new_box_on_the_next_cell_is_seen_by_the_lidar():
    problem = problem_of(["....."], [((0, 0), (0, 4))])
    plan = Plan.from_lists([[[0, 0], [0, 1], [0, 2], [0, 3], [0, 4]]])
    events = [ObstacleEvent(1, ((0, 3),))]
    tracker = PybulletTracker()
    execution = tracker(problem, plan, events)
    # the box is two cells ahead at t=1; the robot goes on until it is next, at t=2
    assert execution.interrupted_at == 2
    assert execution.executed.paths[0][-1] == (0, 2)
    assert execution.applied_events == (ObstacleEvent(1, ((0, 3),)),)
    assert tracker.record.interruptions == [{"t": 2, "robots": [1], "detected_by": ["lidar"]}]
    # with nowhere to replan, dcte-track's mode reports the block as a failure
    _, record = track_plan(problem, plan, events)
    assert not record.success and "blocked" in record.failures[0]


def test_tracking_continues_the_same_simulation_after_an_interruption():
    problem = problem_of(["...", "...", "..."], [((0, 0), (0, 2))])
    tracker = PybulletTracker()
    first = tracker(problem, Plan.from_lists([[[0, 0], [0, 1], [0, 2]]]), [ObstacleEvent(1, ((0, 2),))])
    assert first.interrupted_at == 1
    time_before = tracker.record.sim_time_s
    grid = problem.grid.copy()
    grid[0, 2] = True
    detour = PlanningProblem(grid, ((0, 1),), ((1, 2),), problem.cell_size_m)
    second = tracker(detour, Plan.from_lists([[[0, 1], [1, 1], [1, 2]]]), [], time_offset=1)
    assert second.success
    assert tracker.record.plan_steps == 3 and tracker.record.sim_time_s > time_before


# --- through the commands ----------------------------------------------------------------------


@pytest.mark.parametrize(
    "stages",
    [
        pytest.param(["pipeline/plan_individually=astar", "pipeline/replan=prioritized"], id="classical"),
        pytest.param(["n_jobs=2"], id="learned", marks=pytest.mark.slow),
    ],
)
def test_dcte_run_with_the_pybullet_tracker_replans_around_a_new_obstacle(tmp_path, stages):
    run_dir = tmp_path / "run"
    command = [
        sys.executable, "-m", "dcte_sb3.cli.run", f"hydra.run.dir={run_dir}", "scenario=paper3_blocked",
        "tracker=pybullet", "plot=false", "progress_bar=false", *stages,
    ]  # fmt: skip
    completed = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert completed.returncode == 0, completed.stderr
    result = json.loads((run_dir / "result.json").read_text())
    track = json.loads((run_dir / "track.json").read_text())
    assert result["success"] and result["replans_after_events"] == 1
    assert track["success"] and track["interruptions"][0]["robots"] == [1]
    assert track["plan_steps"] == result["makespan"]
    assert [s["executor"] for s in result["stages"] if s["name"] == "execution"] == ["pybullet"] * 2
    assert "pybullet LIMO tracking" in completed.stdout


def _dcte_track(*args):
    command = [sys.executable, "-m", "dcte_sb3.cli.track", *map(str, args)]
    return subprocess.run(command, capture_output=True, text=True, timeout=300)


@pytest.fixture
def result_file(tmp_path, paper3):
    plan = conflict_based_search(paper3.grid, paper3.starts, paper3.goals, 10).plan
    path = tmp_path / "result.json"
    path.write_text(
        json.dumps({"scenario": paper3.to_dict(), "pipeline": "cbs", "paths": plan.to_lists(), "applied_events": []})
    )
    return path


def test_dcte_track_writes_track_json_and_a_gif(result_file):
    completed = _dcte_track(result_file, "--gif", result_file.parent / "run.gif")
    assert completed.returncode == 0, completed.stderr
    track = json.loads((result_file.parent / "track.json").read_text())
    assert track["success"] and len(track["robots"]) == 3
    from PIL import Image

    with Image.open(result_file.parent / "run.gif") as gif:
        assert gif.format == "GIF" and gif.n_frames > 10


def test_dcte_track_fails_a_plan_the_validator_rejects(result_file):
    data = json.loads(result_file.read_text())
    data["paths"][0] = data["paths"][0][:-1]  # robot 1 stops one cell short of its goal
    result_file.write_text(json.dumps(data))
    completed = _dcte_track(result_file)
    assert completed.returncode == 1
    track = json.loads((result_file.parent / "track.json").read_text())
    assert not track["success"] and any(f.startswith("plan: ") for f in track["failures"])


@pytest.mark.parametrize(
    "content, message",
    [
        (None, "no such file"),
        ("{not json", "not a readable JSON file"),
        ('{"a": 1}', "not a dcte-run result"),
        ('{"scenario": {"map": "..", "robots": []}, "pipeline": "x", "paths": []}', "has no robots"),
        ("no paths", "no paths to track"),
        ("wrong start", "does not begin at its start"),
        ("existing out", "exists; pass --overwrite"),
    ],
)
def test_dcte_track_bad_input_is_one_line_and_exit_2(result_file, content, message):
    if content is None:
        result_file.unlink()
    elif content == "no paths":
        data = json.loads(result_file.read_text())
        result_file.write_text(json.dumps({**data, "paths": None, "failure": "planning failed"}))
    elif content == "wrong start":
        data = json.loads(result_file.read_text())
        data["paths"][1][0] = [0, 0]
        result_file.write_text(json.dumps(data))
    elif content == "existing out":
        (result_file.parent / "track.json").write_text("{}")
    else:
        result_file.write_text(content)
    completed = _dcte_track(result_file)
    assert completed.returncode == 2, completed.stderr
    assert completed.stderr.strip().count("\n") == 0 and message in completed.stderr
    assert "Traceback" not in completed.stderr
    if content == "existing out":
        assert (result_file.parent / "track.json").read_text() == "{}"


def test_scenario_round_trips_through_its_dict(paper3):
    loaded = scenario_from_dict(paper3.to_dict())
    assert loaded.map_rows() == paper3.map_rows() and loaded.robots == paper3.robots
    assert loaded.cell_size_m == paper3.cell_size_m and loaded.events == paper3.events


def test_the_same_plan_tracks_the_same_way_twice():
    problem = problem_of(["....", ".@..", "...."], [((0, 0), (2, 3)), ((2, 0), (1, 2))])
    plan = Plan.from_lists([[[0, 0], [0, 1], [0, 2], [0, 3], [1, 3], [2, 3]], [[2, 0], [2, 1], [2, 2], [1, 2]]])
    first, second = (track_plan(problem, plan)[1].to_dict() for _ in range(2))
    for record in (first, second):
        record.pop("wall_time_s"), record.pop("real_time_factor")
    assert first == second and first["success"]


def test_dcte_track_interrupted_writes_nothing(result_file):
    command = [sys.executable, "-m", "dcte_sb3.cli.track", str(result_file), "--speed", "0.02"]
    process = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=default_sigint
    )
    # Tracking at the paper's 0.02 m/s takes minutes: interrupt it once pybullet is loaded (a
    # fixed sleep raced the imports on a loaded machine, and a signal during them is no test).
    maps = Path(f"/proc/{process.pid}/maps")
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and process.poll() is None and "pybullet" not in maps.read_text():
        time.sleep(0.2)
    time.sleep(1)
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130 and "interrupted" in stderr and "Traceback" not in stderr
    assert not (result_file.parent / "track.json").exists()
