import heapq
import itertools
import json
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from dcte_sb3.baselines.cbs import CBSPipeline, Constraints, conflict_based_search, constrained_astar
from dcte_sb3.baselines.joint_dqn import JointDQNPipeline
from dcte_sb3.cli.report import load_runs, markdown, summarise
from dcte_sb3.cli.report import main as report_main
from dcte_sb3.config import load_group_config
from dcte_sb3.pipeline.base import PlanningInputError
from dcte_sb3.pipeline.conflicts import detect_conflicts
from dcte_sb3.pipeline.problem import RunContext
from dcte_sb3.pipeline.validate import plan_faults
from dcte_sb3.world import ScenarioError, load_scenario, make_scenario
from dcte_sb3.world.grid import MOVES, distance_map


def exhaustive_optimum(grid, starts, goals):
    """Least sum of costs by Dijkstra over joint states.

    A robot may pass its goal and leave it again; once it settles there it stays for good and
    costs nothing more, so its cost is the step of its last arrival, as in the toolkit.
    """
    rows, cols = grid.shape

    def options(cell, goal, settled):
        if settled:
            return [(cell, True, 0)]
        result = [(cell, True, 0)] if cell == goal else []
        for d_row, d_col in MOVES:
            nxt = (cell[0] + int(d_row), cell[1] + int(d_col))
            if 0 <= nxt[0] < rows and 0 <= nxt[1] < cols and not grid[nxt]:
                result.append((nxt, False, 1))
        return result

    start = (tuple(starts), (False,) * len(starts))
    best = {start: 0}
    frontier = [(0, start)]
    while frontier:
        cost, (cells, settled) = heapq.heappop(frontier)
        if all(settled):
            return cost
        if cost > best[(cells, settled)]:
            continue
        choices = [options(c, g, s) for c, g, s in zip(cells, goals, settled)]
        for choice in itertools.product(*choices):
            nxt = tuple(c for c, _, _ in choice)
            if len(set(nxt)) < len(nxt):
                continue
            if any(nxt[i] == cells[j] and nxt[j] == cells[i] != nxt[i] for i in range(len(nxt)) for j in range(i)):
                continue
            state = (nxt, tuple(s for _, s, _ in choice))
            new_cost = cost + sum(c for _, _, c in choice)
            if new_cost < best.get(state, 1 << 30):
                best[state] = new_cost
                heapq.heappush(frontier, (new_cost, state))
    return None


@pytest.mark.parametrize(("name", "optimum"), [("paper3", 28), ("corridor", 23)])
def test_cbs_finds_the_stated_optima(name, optimum):
    scenario = load_scenario(name)
    result = conflict_based_search(scenario.grid, scenario.starts, scenario.goals)
    assert result.plan.sum_of_costs == optimum and not result.timed_out
    assert plan_faults(scenario, result.plan) == []


@st.composite
def small_problems(draw):
    rows, cols = draw(st.integers(2, 4)), draw(st.integers(2, 4))
    grid = np.array(draw(st.lists(st.booleans(), min_size=rows * cols, max_size=rows * cols))).reshape(rows, cols)
    free = [tuple(map(int, c)) for c in np.argwhere(~grid)]
    n = draw(st.integers(1, min(3, len(free) // 2))) if len(free) >= 2 else 0
    cells = draw(st.permutations(free))[: 2 * n] if n else []
    return grid, cells[:n], cells[n:]


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(small_problems())
def test_cbs_matches_an_exhaustive_search(problem):
    grid, starts, goals = problem
    try:
        scenario = make_scenario(grid, list(zip(starts, goals)))
    except ScenarioError:
        assume(False)
    result = conflict_based_search(scenario.grid, starts, goals, time_limit_s=3)
    # CBS is complete, but its tree can grow exponentially where robots must clear a corridor
    # for each other (see the next test): a time-out is no answer, not a wrong one.
    assume(not result.timed_out)
    expected = exhaustive_optimum(scenario.grid, starts, goals)
    if expected is None:
        assert result.plan is None
        return
    assert result.plan is not None and result.plan.sum_of_costs == expected
    assert plan_faults(scenario, result.plan) == []


def test_cbs_reports_a_time_out_on_a_case_its_tree_explodes_on():
    """Found by the search above: three robots untangling a T-junction. The exhaustive search
    solves it; CBS expands tens of thousands of nodes without an answer, and says so."""
    grid = np.array([[1, 0, 1], [1, 0, 1], [0, 0, 0], [0, 1, 1]], dtype=bool)
    starts, goals = [(1, 1), (0, 1), (2, 0)], [(2, 1), (3, 0), (2, 2)]
    assert exhaustive_optimum(grid, starts, goals) is not None
    result = conflict_based_search(grid, starts, goals, time_limit_s=0.5)
    assert result.plan is None and result.timed_out and result.expanded > 100


def test_constrained_astar_respects_vertex_edge_and_goal_constraints():
    grid = np.zeros((1, 4), dtype=bool)
    distances = distance_map(grid, (0, 3))
    free = constrained_astar(grid, (0, 0), (0, 3), Constraints(), distances)
    assert free == ((0, 0), (0, 1), (0, 2), (0, 3))
    vertex = constrained_astar(grid, (0, 0), (0, 3), Constraints().add_vertex((0, 2), 2), distances)
    assert vertex[2] != (0, 2) and len(vertex) == 5
    edge = constrained_astar(grid, (0, 0), (0, 3), Constraints().add_edge((0, 0), (0, 1), 1), distances)
    assert edge[1] == (0, 0)
    late = constrained_astar(grid, (0, 0), (0, 3), Constraints().add_vertex((0, 3), 6), distances)
    assert late[-1] == (0, 3) and len(late) - 1 == 7  # it may only settle on its goal after step 6


def test_cbs_reports_a_time_out_honestly():
    scenario = load_scenario("warehouse")
    result = conflict_based_search(scenario.grid, scenario.starts, scenario.goals, time_limit_s=0.0)
    assert result.plan is None and result.timed_out


def test_cbs_pipeline_and_its_validation():
    result = CBSPipeline().run(load_scenario("corridor"), RunContext(agent=None))
    assert result.success and result.plan.sum_of_costs == 23


def test_joint_dqn_refuses_too_many_robots_and_points_to_dcte():
    context = RunContext(agent=load_group_config("agent", "tuned"))
    with pytest.raises(PlanningInputError, match="5\\*\\*8 = 390,625 joint actions.*use pipeline=dcte"):
        JointDQNPipeline(max_joint_actions=5**5).run(load_scenario("warehouse"), context)


def test_joint_dqn_solves_a_small_crossing():
    scenario = make_scenario(np.zeros((3, 3), dtype=bool), [((0, 1), (2, 1)), ((1, 0), (1, 2))])
    context = RunContext(agent=load_group_config("agent", "tuned"))
    result = JointDQNPipeline(timesteps_per_robot=10_000).run(scenario, context)
    assert result.success, result.failure
    assert detect_conflicts(result.plan) == [] and result.env_steps > 0


# --- dcte-report -----------------------------------------------------------------------------
def fake_result(directory, pipeline, seed, success, cost, seconds, steps, optimum=28, robots=3, stages=()):
    directory.mkdir(parents=True)
    record = {
        "stages": list(stages),
        "scenario": {"name": "paper3", "robots": [{}] * robots},
        "pipeline": pipeline,
        "seed": seed,
        "success": success,
        "sum_of_costs": cost if success else None,
        "optimal_sum_of_costs": optimum,
        "wall_time_s": seconds,
        "env_steps": steps,
    }
    (directory / "result.json").write_text(json.dumps(record))


def test_report_tables_ratios_and_files(tmp_path):
    fake_result(tmp_path / "a", "dcte", 0, True, 28, 2.0, 8000)
    fake_result(tmp_path / "b", "dcte", 1, True, 30, 4.0, 9000)
    fake_result(tmp_path / "c", "joint_dqn", 0, False, None, 30.0, 90000)
    fake_result(tmp_path / "d", "joint_dqn", 1, True, 28, 10.0, 40000)
    rows = {row["pipeline"]: row for row in summarise(load_runs([tmp_path]))}
    assert rows["dcte"]["success_rate"] == 1.0 and rows["joint_dqn"]["success_rate"] == 0.5
    assert rows["dcte"]["wall_time_median_s"] == 3.0 and rows["dcte"]["sum_of_costs_median"] == 29
    assert rows["dcte"]["cost_ratio_to_optimum_median"] == pytest.approx((1 + 30 / 28) / 2)
    assert rows["dcte"]["joint_dqn_over_dcte_wall_time"] == pytest.approx(20.0 / 3.0)  # failures count at their time
    assert "| dcte | grid | 3 | 2 | 100% |" in markdown(list(rows.values()))
    assert report_main([str(tmp_path)]) == 0
    assert (tmp_path / "report.csv").read_text().startswith("scenario,pipeline,executor,robots")
    assert (tmp_path / "report.png").stat().st_size > 0


def test_report_keeps_tracked_runs_apart_and_counts_their_contacts(tmp_path):
    def tracked(contacts):
        track = {"robot_robot_contacts": contacts, "robot_obstacle_contacts": 1}
        return [{"name": "execution", "executor": "pybullet", "track": track}]

    fake_result(tmp_path / "a", "dcte", 0, True, 28, 2.0, 8000)
    fake_result(tmp_path / "b", "dcte", 0, True, 28, 5.0, 8000, stages=tracked(0))
    fake_result(tmp_path / "c", "dcte", 1, False, None, 6.0, 8000, stages=tracked(2))
    rows = {(row["pipeline"], row["executor"]): row for row in summarise(load_runs([tmp_path]))}
    assert set(rows) == {("dcte", "grid"), ("dcte", "pybullet")}
    assert rows[("dcte", "grid")]["contacts"] is None and rows[("dcte", "pybullet")]["contacts"] == 4
    assert rows[("dcte", "pybullet")]["success_rate"] == 0.5
    assert "| dcte | pybullet | 3 | 2 | 50% |" in markdown(list(rows.values()))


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
def test_comparison_benchmark_smoke(tmp_path):
    completed = subprocess.run(
        [sys.executable, "benchmarks/compare.py", "smoke", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert completed.returncode == 0, completed.stderr
    assert "| dcte | grid | 2 | 1 |" in completed.stdout and "| cbs | grid | 2 | 1 | 100% |" in completed.stdout
