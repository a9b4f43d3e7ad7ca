from collections import Counter

import pytest
from hypothesis import given
from hypothesis import strategies as st

from dcte_sb3.plans.conflicts import conflicts_by_partner, detect_conflicts
from dcte_sb3.plans.plan import Plan
from dcte_sb3.plans.splice import remove_needless_waits, revisit_cuts, splice_paths


def row_path(row, cols):
    return [(row, col) for col in cols]


def test_splice_replaces_the_window_and_shifts_the_rest():
    plan = Plan.from_lists([row_path(0, range(5)), row_path(1, range(5))])
    # robot 0 detours through row 2 between t = 1 and t = 3
    segment = ((0, 1), (1, 1), (2, 1), (2, 2), (2, 3), (1, 3), (0, 3))
    spliced = splice_paths(plan, [0], 1, 3, [segment])
    assert spliced.paths[0] == ((0, 0),) + segment + ((0, 4),)
    assert spliced.paths[1] == plan.paths[1]
    assert spliced.costs == (8, 4)


def test_splice_checks_the_segment_ends():
    plan = Plan.from_lists([row_path(0, range(5))])
    with pytest.raises(ValueError, match="must run from \\[0, 1\\] to \\[0, 3\\]"):
        splice_paths(plan, [0], 1, 3, [((0, 1), (0, 2))])
    with pytest.raises(ValueError, match="1 robots but 2 segments"):
        splice_paths(plan, [0], 1, 3, [((0, 1),), ((0, 1),)])


def test_a_robot_with_an_earlier_end_continues_its_path_from_that_step():
    # robots 0 and 1 enter row 1 at t = 1 and run it in step; robot 1's segment ends at its cell
    # of t = 2, so it follows robot 0 a step behind for the rest of the route
    plan = Plan.from_lists([[(0, 0), *row_path(1, range(6))], [(2, 0), *row_path(1, range(5))]])
    assert [c.t for c in detect_conflicts(plan)] == [1, 2, 3, 4, 5]
    lead = ((0, 0), (1, 0), (1, 1), (1, 2))
    follow = ((2, 0), (2, 0), (1, 0), (1, 1))
    spliced = splice_paths(plan, [0, 1], 0, 3, [lead, follow], ends=[3, 2])
    assert spliced.paths[1] == follow + tuple(row_path(1, range(2, 5)))
    assert spliced.paths[0] == plan.paths[0]
    assert detect_conflicts(spliced) == []
    with pytest.raises(ValueError, match="must run from \\[2, 0\\] to \\[1, 1\\]"):
        splice_paths(plan, [0, 1], 0, 3, [lead, lead], ends=[3, 2])
    with pytest.raises(ValueError, match="one end in t_start..t_end"):
        splice_paths(plan, [0, 1], 0, 3, [lead, follow], ends=[3, 4])


def test_needless_waits_and_loops_are_dropped():
    looping = [(0, 0), (0, 1), (1, 1), (0, 1), (0, 1), (0, 2), (0, 2)]
    plan = remove_needless_waits(Plan.from_lists([looping]))
    assert plan.paths[0] == ((0, 0), (0, 1), (0, 2))


def test_a_wait_that_avoids_a_conflict_is_kept():
    # robot 1 waits one step so that robot 0 passes (1, 1) first
    plan = Plan.from_lists([[(0, 1), (1, 1), (2, 1)], [(1, 0), (1, 0), (1, 1), (1, 2)]])
    assert detect_conflicts(plan) == []
    assert remove_needless_waits(plan) == plan


def test_a_robot_parked_before_the_window_gets_its_segment_at_t_start():
    # robot 0 arrives at (0, 2) at t = 2 and parks; robot 1 runs along row 0 through (0, 2) at
    # t = 5. The joint solution for steps 4..6 has robot 0 step aside at t = 5 and come back.
    plan = Plan.from_lists([row_path(0, range(3)), row_path(0, range(7, -1, -1))])
    assert [(c.kind, c.t) for c in detect_conflicts(plan)] == [("vertex", 5)]
    segment = ((0, 2), (1, 2), (0, 2))
    spliced = splice_paths(plan, [0], 4, 6, [segment])
    assert [spliced.position(0, t) for t in range(4, 7)] == list(segment)
    assert spliced.paths[0] == ((0, 0), (0, 1), (0, 2), (0, 2)) + segment
    assert detect_conflicts(spliced) == []


def test_a_cut_that_trades_one_conflict_for_another_is_refused():
    # robot 1's wait at (1, 0) lets robot 2 pass (1, 1) at t = 1, and costs a conflict with robot
    # 3 at (1, 3) at t = 4. Cutting it would trade that conflict for the one with robot 2, which a
    # joint replanning has just resolved: round after round the same conflict would come back.
    waiting = [(1, 0), (1, 0), (1, 1), (1, 2), (1, 3), (1, 4)]
    plan = Plan.from_lists([waiting, [(0, 1), (1, 1), (2, 1)], [(0, 3)] * 4 + [(1, 3), (2, 3)]])
    assert [(c.robots, c.t) for c in detect_conflicts(plan)] == [((0, 2), 4)]
    assert remove_needless_waits(plan).paths[0] == tuple(waiting)


@given(
    st.lists(st.lists(st.tuples(st.integers(0, 2), st.integers(0, 2)), min_size=1, max_size=6), min_size=2, max_size=5),
    st.data(),
)
def test_conflicts_by_partner_counts_what_detect_conflicts_lists(paths, data):
    plan = Plan(tuple(tuple(path) for path in paths))
    robot = data.draw(st.integers(0, len(paths) - 1))
    expected = Counter(
        c.robots[1] if c.robots[0] == robot else c.robots[0] for c in detect_conflicts(plan) if robot in c.robots
    )
    assert conflicts_by_partner(plan, robot) == expected


def remove_needless_waits_by_whole_plans(plan: Plan, max_passes: int = 10) -> Plan:
    """Stage 4's rule stated directly: a cut is kept when the whole trial plan gives the robot no
    conflict beyond those it had (the implementation keeps the other robots' positions instead)."""
    for _ in range(max_passes):
        changed = False
        for robot in range(plan.n_robots):
            path = plan.paths[robot]
            baseline = conflicts_by_partner(plan, robot)
            for first, second in revisit_cuts(path):
                paths = list(plan.paths)
                paths[robot] = path[: first + 1] + path[second + 1 :]
                trial = Plan(tuple(paths))
                if not conflicts_by_partner(trial, robot) - baseline:
                    plan, changed = trial, True
                    break
        if not changed:
            break
    return plan.trimmed()


@given(
    st.lists(st.lists(st.tuples(st.integers(0, 2), st.integers(0, 2)), min_size=1, max_size=8), min_size=2, max_size=5)
)
def test_needless_waits_are_dropped_as_the_rule_on_whole_plans_says(paths):
    plan = Plan(tuple(tuple(path) for path in paths))
    assert remove_needless_waits(plan) == remove_needless_waits_by_whole_plans(plan)
