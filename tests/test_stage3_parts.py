"""Stage 3's parts on their own (dcte_sb3/stages/replan/parts/, search.py): each called as the
loop calls it, on the corridor case of test_stage3_windows.py, with no trainer and no patching."""

import functools
from dataclasses import replace

import pytest
from stage3_cases import agent, corridor

from dcte_sb3.plans.conflicts import detect_conflicts
from dcte_sb3.rl.agent import joint_agent
from dcte_sb3.stages.replan import WindowRules, collision_area, conflict_partners, rested_on_goal, window_env
from dcte_sb3.stages.replan.area import segment_cost
from dcte_sb3.stages.replan.parts.alone import alone_in_area
from dcte_sb3.stages.replan.parts.idle_partners import hold_idle_partners
from dcte_sb3.stages.replan.parts.rests import rest_rewards
from dcte_sb3.stages.replan.search import exploration_from_search, patience_from_search
from dcte_sb3.stages.replan.settings import JointReplanSettings


def the_window(**joint_env):
    problem, plan = corridor()
    conflicts = detect_conflicts(plan)
    area = collision_area(problem, plan, (0, 1), conflicts, margin=2)
    _, options = joint_agent(agent(**joint_env))
    return problem, plan, area, options, conflict_partners((0, 1), conflicts)


def test_the_robot_alone_is_the_one_with_a_plan_around_the_others_held_paths():
    problem, plan, area, options, partners = the_window()
    rested = rested_on_goal(plan, area)
    alone = alone_in_area(problem, plan, area, WindowRules(options, unconfirmed=tuple(partners)), rested)
    # robot 2 cannot pass robot 1 held on its goal in a one-cell corridor; robot 1 can step aside
    assert alone is not None and alone.record["robot"] == 1 and alone.area.robots == (0,)
    assert alone.rested == (rested[0],) and alone.record["fewest_steps"] >= 2
    held = segment_cost(plan, 1, area.t_start, area.robot_ends[1], 0)  # robot 2's segment as it is
    assert held == area.robot_ends[1] - area.t_start
    assert alone.record["window_cost"] == alone.lowest_cost + held
    # with robot 2 alone in the window (robot 1 held on its goal) the search finds nothing
    only_robot_2 = replace(area, robots=(1,), ends=(area.robot_ends[1],) if area.ends else ())
    assert (
        alone_in_area(problem, plan, only_robot_2, WindowRules(options, unconfirmed=tuple(partners)), (rested[1],))
        is None
    )


def test_idle_partners_are_held_only_where_the_plan_stays_as_short():
    problem, plan, area, options, _ = the_window()
    rested = rested_on_goal(plan, area)
    area_env = functools.partial(window_env, problem, plan, area)
    # robot 3 crosses the window: held to its path, the pair's plan takes 4 joint steps
    held = hold_idle_partners(area_env, WindowRules(options, unconfirmed=(2,)), (2,), rested, fewest_steps=4)
    assert held is not None and held.unconfirmed == () and held.record["fewest_steps"] == 4
    assert hold_idle_partners(area_env, WindowRules(options, unconfirmed=(2,)), (2,), rested, fewest_steps=3) is None
    assert hold_idle_partners(area_env, WindowRules(options, unconfirmed=(2,)), (), rested, fewest_steps=4) is None
    assert hold_idle_partners(area_env, WindowRules(options, unconfirmed=(2,)), (2,), rested, fewest_steps=None) is None


def test_rest_rewards_apply_where_the_cheapest_plan_keeps_the_resting_robot_on_its_goal():
    settings = JointReplanSettings()
    record = {}
    rewards = rest_rewards(settings, (1, 0), record, learned_nothing=False)
    assert rewards == {"leave_goal_rewards": [-3.0, 0.0], "return_to_start_reward": 0.0} and record == rewards
    assert rest_rewards(settings, (1, 0), {"resting_robots_stay": False}, learned_nothing=False) == {}
    assert rest_rewards(settings, (1, 0), {}, learned_nothing=True) == {}
    assert rest_rewards(settings, (0, 0), {}, learned_nothing=False) == {}
    assert rest_rewards(JointReplanSettings(rested_leave_reward=0.0), (1, 0), {}, learned_nothing=False) == {}


@pytest.mark.parametrize("fewest, expected", [(4, 0.4), (20, 1.0), (None, None), (0, None)])
def test_the_search_sets_the_initial_exploration_from_the_fewest_joint_steps(fewest, expected):
    record = {}
    eps = exploration_from_search(JointReplanSettings(), agent(), fewest, record)
    assert eps == pytest.approx(expected) if expected is not None else eps is None
    assert record.get("exploration_initial_eps") == (None if expected is None else pytest.approx(expected))
    assert exploration_from_search(JointReplanSettings(initial_exploration_per_step=None), agent(), 4, {}) is None
    assert exploration_from_search(JointReplanSettings(), agent(), 4, {"leave_goal_rewards": [-3.0]}) is None


def test_the_search_lengthens_the_patience_only_where_it_found_the_lowest_cost():
    settings = JointReplanSettings()
    assert patience_from_search(settings, 2, {"lowest_cost": 8}) == 4
    assert patience_from_search(settings, 6, {"lowest_cost": 8}) == 6
    assert patience_from_search(settings, 2, {"lowest_cost": None}) is None
    assert patience_from_search(settings, None, {"lowest_cost": 8}) is None
    assert patience_from_search(JointReplanSettings(patience_above_lowest=None), 2, {"lowest_cost": 8}) is None
