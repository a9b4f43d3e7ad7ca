import numpy as np
import pytest

from dcte_sb3.envs import SpaceTimeReservations
from dcte_sb3.plans.conflicts import cluster_conflicts, detect_conflicts
from dcte_sb3.plans.plan import Conflict, Plan, arrival_time
from dcte_sb3.plans.validate import plan_faults
from dcte_sb3.search.astar import shortest_path, space_time_astar
from dcte_sb3.world import make_scenario
from dcte_sb3.world.grid import distance_map


def column(col, rows):
    return [(row, col) for row in rows]


def row_path(row, cols):
    return [(row, col) for col in cols]


def test_crossing_in_space_but_not_in_time_is_safe():
    # robot 0 passes (2, 2) at t = 2; robot 1 reaches it at t = 4 ("passes first")
    plan = Plan.from_lists([column(2, range(5)), [(2, 6), (2, 5), (2, 4), (2, 3), (2, 2), (2, 1)]])
    assert detect_conflicts(plan) == []


def test_vertex_conflict():
    plan = Plan.from_lists([column(2, range(5)), row_path(2, range(5))])
    assert detect_conflicts(plan) == [Conflict("vertex", (0, 1), 2, ((2, 2),))]


def test_swap_conflict():
    plan = Plan.from_lists([row_path(0, range(4)), row_path(0, range(3, -1, -1))])
    conflicts = detect_conflicts(plan)
    assert [c.kind for c in conflicts] == ["swap"]
    assert conflicts[0].t == 1 and set(conflicts[0].cells) == {(0, 1), (0, 2)}


def test_following_and_waiting_are_not_swaps():
    plan = Plan.from_lists([[(0, 0), (0, 1), (0, 2)], [(0, 1), (0, 2), (0, 3)]])
    assert detect_conflicts(plan) == []


def test_a_robot_parked_on_its_goal_still_occupies_it():
    plan = Plan.from_lists([[(0, 0), (0, 1)], [(1, 1), (1, 2), (1, 1), (0, 1)]])
    conflicts = detect_conflicts(plan)
    assert conflicts == [Conflict("vertex", (0, 1), 3, ((0, 1),))]


def test_chain_of_three_robots_forms_one_cluster():
    # robot 2 parks on (4, 2) at t = 2, where robot 0 arrives at t = 4
    plan = Plan.from_lists([column(2, range(5)), row_path(2, range(5)), [(4, 4), (4, 3), (4, 2)]])
    conflicts = detect_conflicts(plan)
    assert {c.robots for c in conflicts} == {(0, 1), (0, 2)}
    assert cluster_conflicts(conflicts) == [(0, 1, 2)]


def test_separate_conflicts_make_separate_clusters():
    conflicts = [Conflict("vertex", (0, 3), 1, ((0, 0),)), Conflict("swap", (1, 2), 4, ((1, 1), (1, 2)))]
    assert cluster_conflicts(conflicts) == [(0, 3), (1, 2)]


def test_costs_waits_and_makespan():
    plan = Plan.from_lists([[(0, 0), (0, 0), (0, 1), (0, 1)], [(1, 0), (1, 1), (1, 2)]])
    assert plan.costs == (2, 2) and plan.sum_of_costs == 4 and plan.makespan == 2
    assert plan.waits(0) == 1 and plan.waits(1) == 0
    assert arrival_time(((3, 3),)) == 0
    assert plan.position(1, 10) == (1, 2)


# --- the validator ---------------------------------------------------------------------------
GRID = np.zeros((4, 4), dtype=bool)
GRID[1, 1] = True
SCENARIO = make_scenario(GRID, [((0, 0), (0, 3)), ((3, 0), (3, 3))])
GOOD = [row_path(0, range(4)), row_path(3, range(4))]


def test_valid_plan_has_no_faults():
    assert plan_faults(SCENARIO, Plan.from_lists(GOOD)) == []


@pytest.mark.parametrize(
    ("paths", "fragment"),
    [
        ([[(0, 0), (0, 2), (0, 3)], GOOD[1]], "robot 1: jump from [0, 0] to [0, 2]"),
        ([[(0, 0), (1, 0), (1, 1), (1, 2), (0, 2), (0, 3)], GOOD[1]], "robot 1: step 2 cell [1, 1] is an obstacle"),
        ([[(0, 0), (-1, 0), (0, 0), (0, 1), (0, 2), (0, 3)], GOOD[1]], "off the map"),
        ([GOOD[0][:-1], GOOD[1]], "robot 1: ends at [0, 2], not its goal [0, 3]"),
        ([GOOD[0], [(2, 0), (3, 0), (3, 1), (3, 2), (3, 3)]], "robot 2: starts at [2, 0]"),
        ([GOOD[0]], "the plan has 1 paths for 2 robots"),
    ],
)
def test_validator_catches_broken_paths(paths, fragment):
    faults = plan_faults(SCENARIO, Plan.from_lists(paths))
    assert any(fragment in fault for fault in faults), faults


def test_validator_catches_vertex_and_swap_conflicts():
    scenario = make_scenario(np.zeros((3, 3), dtype=bool), [((0, 1), (2, 1)), ((1, 0), (1, 2))])
    vertex = Plan.from_lists([column(1, range(3)), row_path(1, range(3))])
    assert plan_faults(scenario, vertex) == ["robots 1 and 2: vertex conflict at step 1 in [1, 1]"]
    # two robots trading cells in one step never share a cell: only the swap check can see it
    scenario = make_scenario(np.zeros((1, 4), dtype=bool), [((0, 0), (0, 2)), ((0, 2), (0, 0))])
    swap = Plan.from_lists([[(0, 0), (0, 0), (0, 1), (0, 2)], [(0, 2), (0, 1), (0, 0)]])
    assert plan_faults(scenario, swap) == ["robots 1 and 2: swap conflict between steps 1 and 2 over [0, 0] and [0, 1]"]


def test_an_empty_path_is_a_fault_and_the_other_robots_are_still_checked():
    scenario = make_scenario(np.zeros((3, 3), dtype=bool), [((0, 1), (2, 1)), ((1, 0), (1, 2)), ((2, 2), (0, 2))])
    # robots 1 and 3 trade cells [1, 1] and [2, 1] between steps 1 and 2
    plan = Plan.from_lists([column(1, range(3)), [], [(2, 2), (2, 1), (1, 1), (0, 1), (0, 2)]])
    assert plan_faults(scenario, plan) == [
        "robot 2: empty path",
        "robots 1 and 3: swap conflict between steps 1 and 2 over [1, 1] and [2, 1]",
    ]


# --- A* and space-time A* --------------------------------------------------------------------
def test_shortest_path_has_bfs_length(paper3):
    for spec in paper3.robots:
        path = shortest_path(paper3.grid, spec.start, spec.goal)
        assert path[0] == spec.start and path[-1] == spec.goal
        assert len(path) - 1 == distance_map(paper3.grid, spec.goal)[spec.start]


def test_space_time_astar_waits_for_a_reserved_cell():
    grid = np.zeros((1, 3), dtype=bool)
    reservations = SpaceTimeReservations.from_cells([(0, (0, 1)), (1, (0, 1))], grid.shape)
    path = space_time_astar(grid, (0, 0), (0, 2), reservations)
    assert path == ((0, 0), (0, 0), (0, 1), (0, 2))  # one wait: (0, 1) is free from t = 2


def test_space_time_astar_refuses_swaps_and_respects_parked_robots():
    grid = np.zeros((2, 3), dtype=bool)
    confirmed = [[(0, 2), (0, 1), (0, 0)]]
    reservations = SpaceTimeReservations.from_paths(confirmed, grid.shape)
    path = space_time_astar(grid, (0, 1), (0, 2), reservations)  # head-on with the confirmed robot
    assert path is not None and path[-1] == (0, 2) and (1, 1) in path  # it must step aside
    assert detect_conflicts(Plan.from_lists([confirmed[0], list(path)])) == []
    assert space_time_astar(grid, (1, 0), (0, 0), reservations) is None  # (0, 0) is taken for good


def test_space_time_astar_waits_until_the_goal_is_free_for_good():
    grid = np.zeros((2, 2), dtype=bool)
    reservations = SpaceTimeReservations.from_cells([(3, (0, 1))], grid.shape)
    path = space_time_astar(grid, (0, 0), (0, 1), reservations)
    assert len(path) - 1 >= 4 and path[-1] == (0, 1)
