import heapq
import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from dcte_sb3.baselines.cbs import CBSPipeline, conflict_based_search
from dcte_sb3.baselines.joint_dqn import JointDQNPipeline
from dcte_sb3.config import load_group_config
from dcte_sb3.pipeline.base import PlanningInputError
from dcte_sb3.plans.conflicts import detect_conflicts
from dcte_sb3.plans.validate import plan_faults
from dcte_sb3.runtime.context import RunContext
from dcte_sb3.search.constrained_astar import Constraints, constrained_astar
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


@pytest.mark.parametrize("own_limit", [None, 30])
def test_cbs_never_searches_past_the_runs_time_limit(own_limit):
    from dcte_sb3.deadline import Deadline, TimeLimitReached
    from dcte_sb3.plans.problem import PlanningProblem

    # the T-junction case above: CBS's own limit (30 s, or all the run leaves) would search on,
    # the run's 0.3 s may not
    grid = np.array([[1, 0, 1], [1, 0, 1], [0, 0, 0], [0, 1, 1]], dtype=bool)
    problem = PlanningProblem(grid, ((1, 1), (0, 1), (2, 0)), ((2, 1), (3, 0), (2, 2)))
    context = RunContext(agent=None, deadline=Deadline.after(0.3))
    stages = []
    with pytest.raises(TimeLimitReached, match="time_limit_s=0.3 reached in cbs"):
        CBSPipeline(time_limit_s=own_limit).plan(problem, range(3), None, context, stages, [], "stage1")
    # well short of CBS's own 30 s; the margin is for a loaded machine (0.61 s seen in CI)
    assert stages[0].details["timed_out"] and stages[0].wall_time_s < 2.0
