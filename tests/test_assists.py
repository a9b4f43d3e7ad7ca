"""Assists on the record: what each learned stage is told besides its rewards, and the stop rules
every reported figure rests on (the stop at a known cost, the lower bound, the deadline)."""

import numpy as np
import pytest
from hydra import compose, initialize_config_dir
from stable_baselines3.common.logger import configure

from dcte_sb3 import PERDQN
from dcte_sb3.baselines.joint_dqn import JointDQNPipeline
from dcte_sb3.config import CONF_DIR, load_group_config
from dcte_sb3.deadline import Deadline, TimeLimitReached
from dcte_sb3.envs import scenario_env
from dcte_sb3.reports.results import lower_bound
from dcte_sb3.rl import callbacks
from dcte_sb3.rl.callbacks import GreedyRollout
from dcte_sb3.stages.assists import JOINT_SEARCH, SINGLE_ROBOT_DISTANCE, AssistLog, merge_assists, search_tag
from dcte_sb3.stages.individual import stage1_assists
from dcte_sb3.stages.replan import stage3_assists
from dcte_sb3.stages.replan.settings import JointReplanSettings
from dcte_sb3.world.scenario import Robot, Scenario


def tuned():
    return load_group_config("agent", "tuned")


def test_an_assist_used_without_being_declared_is_a_bug_not_a_quiet_record():
    log = AssistLog(("joint_search_feasibility",))
    log.use("joint_search_feasibility", 0.25)
    with log.timed("joint_search_feasibility"):
        pass
    with pytest.raises(RuntimeError, match="'stop_at_search_optimum' used but not declared"):
        log.use("stop_at_search_optimum")
    with pytest.raises(ValueError, match="unknown assists"):
        AssistLog(("a_hint",))
    entry = log.to_dict()["joint_search_feasibility"]
    assert entry["uses"] == 2 and entry["time_s"] >= 0.25
    merged = merge_assists([{"assists": log.to_dict()}, {"assists": log.to_dict()}, {}])
    assert merged["joint_search_feasibility"]["uses"] == 4


def test_the_search_tag_marks_joint_searches_only():
    assert search_tag(SINGLE_ROBOT_DISTANCE) == "" and search_tag(["waits_dropped_by_plan_check"]) == ""
    assert all(search_tag([name]) == "+search" for name in JOINT_SEARCH)


STAGE1_SWITCHES = [
    ("single_robot_distance_shaping", lambda agent, settings: agent.env.__setitem__("reward_shaping", False)),
    ("single_robot_distance_horizon", lambda agent, settings: agent.env.__setitem__("max_episode_steps", 200)),
    ("single_robot_distance_budget", lambda agent, settings: agent.__setitem__("single_robot_timesteps_per_step", 0)),
    (
        "single_robot_distance_exploring_starts",
        lambda agent, settings: agent.__setitem__("single_robot_exploring_starts", 0.0),
    ),
    ("stop_at_single_robot_optimum", lambda agent, settings: settings.__setitem__("stop_at_shortest_path", False)),
    ("stop_at_single_robot_optimum", lambda agent, settings: agent.early_stopping.__setitem__("patience", None)),
]


@pytest.mark.parametrize("name, switch_off", STAGE1_SWITCHES)
def test_switching_a_stage1_assist_off_removes_its_entry(name, switch_off):
    agent, settings = tuned(), {}
    assert name in stage1_assists(agent)
    switch_off(agent, settings)
    declared = stage1_assists(agent, **settings)
    assert name not in declared and len(declared) == len(stage1_assists(tuned())) - 1


STAGE3_SWITCHES = [
    ("joint_search_feasibility", {"search_areas": False}),
    ("stop_at_search_optimum", {"stop_at_known_cost": False}),  # and the lower bound's, its fallback
    ("patience_from_search", {"patience_above_lowest": None}),
    ("exploration_from_search", {"initial_exploration_per_step": None}),
    ("robot_left_out_by_search", {"unconfirm_blocker": False}),
    ("robot_alone_by_search", {"alone_attempts": 0}),
    ("reroute_gated_by_search", {"reroute_around_rest": False}),
    ("waits_dropped_by_plan_check", {"drop_needless_waits": False}),
    ("single_robot_distance_shaping", {"env": {"reward_shaping": False}}),
]


@pytest.mark.parametrize("name, off", STAGE3_SWITCHES)
def test_switching_a_stage3_assist_off_removes_its_entry(name, off):
    assert name in stage3_assists(tuned())
    declared = stage3_assists(tuned(), **off)
    assert name not in declared
    # the search off takes every part that needs it along; the stop off, both known costs
    removed = {"joint_search_feasibility": 7, "stop_at_search_optimum": 2}.get(name, 1)
    assert len(declared) == len(stage3_assists(tuned())) - removed
    assert "idle_partners_by_search" in stage3_assists(tuned(), confirm_idle_partners=True)


def composed_pipeline(*overrides):
    """``pipeline`` as dcte-run composes it, its stage-3 parts' groups included."""
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base=None):
        return compose("config", overrides=list(overrides)).pipeline


def test_the_unassisted_settings_leave_only_single_robot_distances():
    preset = composed_pipeline("pipeline=dcte_unassisted")
    replan = {key: value for key, value in preset.replan.items() if not key.startswith("_")}
    JointReplanSettings(**replan)
    assert set(stage3_assists(tuned(), **replan)) <= set(SINGLE_ROBOT_DISTANCE)
    assert "stop_at_single_robot_lower_bound" not in stage3_assists(tuned(), **replan)
    assert set(stage1_assists(tuned(), **preset.plan_individually)) <= set(SINGLE_ROBOT_DISTANCE)
    assert "stop_at_single_robot_optimum" not in stage1_assists(tuned(), **preset.plan_individually)


def test_the_resolver_preset_searches_nothing_at_solve_time_and_says_what_its_parts_use():
    preset = composed_pipeline("pipeline=dcte_resolver")
    replan = {key: value for key, value in preset.replan.items() if not key.startswith("_")}
    JointReplanSettings(**replan)
    declared = set(stage3_assists(tuned(), **replan))
    assert not declared & set(JOINT_SEARCH) and search_tag(declared) == ""
    assert {"resolver_pretrained_on_search_plans", "robot_released_by_resolver"} <= declared
    assert preset.groups_per_batch == 1 and replan["resolver_holds_idle_partners"]


#: every stage-3 part that needs the search, switched off
SEARCH_PARTS_OFF = {
    "alone_attempts": 0,
    "alone_first": False,
    "reroute_around_rest": False,
    "unconfirm_blocker": False,
    "confirm_idle_partners": False,
    "initial_exploration_per_step": None,
    "patience_above_lowest": None,
}


@pytest.mark.parametrize(
    "part",
    [
        {"alone_attempts": 1},
        {"alone_first": True},
        {"reroute_around_rest": True},
        {"unconfirm_blocker": True},
        {"confirm_idle_partners": True},
        {"initial_exploration_per_step": 0.1},
        {"patience_above_lowest": 4},
    ],
)
def test_a_part_that_needs_the_search_refuses_to_build_without_it(part):
    name, value = next(iter(part.items()))
    assert set(SEARCH_PARTS_OFF) == set(JointReplanSettings().search_parts())
    unassisted = {"search_areas": False} | SEARCH_PARTS_OFF
    with pytest.raises(ValueError, match=f"search_areas=false: {name}={value} need") as refused:
        JointReplanSettings(**unassisted | part)
    assert "pipeline=dcte_unassisted" in str(refused.value) and "\n" not in str(refused.value)
    JointReplanSettings(**unassisted)
    JointReplanSettings(search_areas=True, **part)


def test_the_joint_dqn_declares_its_stop_at_the_optimum_only_when_asked():
    plain, at_optimum = JointDQNPipeline(), JointDQNPipeline(stop_at_optimum=True)
    assert "stop_at_search_optimum" not in plain.declared_assists(tuned())["joint_dqn"]
    assert "stop_at_search_optimum" in at_optimum.declared_assists(tuned())["joint_dqn"]
    paper = load_group_config("agent", "paper")  # trains its whole budget: no stop to declare
    assert "stop_at_search_optimum" not in at_optimum.declared_assists(paper)["joint_dqn"]
    # search-assisted DCTE's stop rule: the longer patience for plans above the optimum, declared
    assert "patience_from_search" in at_optimum.declared_assists(tuned())["joint_dqn"]
    assert "patience_from_search" not in plain.declared_assists(tuned())["joint_dqn"]
    short = JointDQNPipeline(stop_at_optimum=True, patience_above_optimum=None)
    assert "patience_from_search" not in short.declared_assists(tuned())["joint_dqn"]
    with pytest.raises(ValueError, match="patience_above_optimum must be at least 0"):
        JointDQNPipeline(patience_above_optimum=-1)


def one_robot_rollout(cost: int) -> GreedyRollout:
    return GreedyRollout([[(0, col)] for col in range(cost + 1)], success=True, collided=False)


@pytest.mark.parametrize("cost, stops", [(6, False), (5, False), (4, True)])
def test_a_training_stops_at_the_known_lowest_cost_and_not_one_step_above_it(monkeypatch, paper3, cost, stops):
    env = scenario_env(paper3, "single", 0)
    model = PERDQN("MlpPolicy", env, learning_starts=10**6)
    model.set_logger(configure(None, []))
    monkeypatch.setattr(callbacks, "greedy_rollout", lambda model, env: one_robot_rollout(cost))
    callback = callbacks.GreedyPathCallback(env, check_freq=1, patience=2, lowest_cost=4)
    callback.init_callback(model)
    callback.num_timesteps = 1
    assert callback._on_step() is not stops
    assert callback.stopped_at_lowest_cost is stops
    # above the lowest, the patience decides: two more checks without a better plan
    if not stops:
        for _ in range(2):
            callback.num_timesteps += 1
            going_on = callback._on_step()
        assert going_on is False and callback.stopped_at_lowest_cost is False


def test_the_lower_bound_takes_the_detour_a_wall_forces():
    # a wall between start and goal: Manhattan distance 2, the way round 8
    grid = np.zeros((4, 3), dtype=bool)
    grid[0:3, 1] = True
    scenario = Scenario(name="detour", grid=grid, robots=(Robot(start=(0, 0), goal=(0, 2)),))
    assert lower_bound(scenario) == 8


def test_a_deadline_passes_when_its_time_is_up_and_check_says_where(monkeypatch):
    now = [1000.0]
    monkeypatch.setattr("dcte_sb3.deadline.time.time", lambda: now[0])
    deadline = Deadline.after(5)
    assert not deadline.passed() and deadline.remaining_s() == pytest.approx(5.0)
    deadline.check("stage1")
    now[0] += 4.999
    assert not deadline.passed()
    now[0] += 0.001
    assert deadline.passed()
    with pytest.raises(TimeLimitReached, match="time_limit_s=5 reached in stage3_round2") as reached:
        deadline.check("stage3_round2")
    assert reached.value.where == "stage3_round2" and reached.value.limit_s == 5.0


@pytest.mark.parametrize(
    "part, option, settings",
    [
        ("alone", "off", {"alone_attempts": 0, "alone_first": False}),
        ("alone", "first", {"alone_attempts": 1, "alone_first": True}),
        ("reroute", "off", {"reroute_around_rest": False}),
        ("blocker", "off", {"unconfirm_blocker": False}),
        ("idle_partners", "on", {"confirm_idle_partners": True}),
        ("rests", "off", {"rested_leave_reward": 0.0}),
        ("search_steering", "off", {"initial_exploration_per_step": None, "patience_above_lowest": None}),
    ],
)
def test_each_stage_3_part_is_switched_by_its_own_group(part, option, settings):
    default = composed_pipeline().replan
    switched = composed_pipeline(f"pipeline/replan/parts/{part}={option}").replan
    assert {key: switched[key] for key in settings} == settings
    assert any(default[key] != value for key, value in settings.items())
    # the other knobs stay, and the settings build
    assert {k: v for k, v in switched.items() if k not in settings} == {
        k: v for k, v in default.items() if k not in settings
    }
    JointReplanSettings(**{k: v for k, v in switched.items() if not k.startswith("_")})


def test_a_part_switched_on_without_the_search_is_refused_naming_both():
    replan = composed_pipeline("pipeline=dcte_unassisted", "pipeline/replan/parts/reroute=on").replan
    with pytest.raises(ValueError, match="search_areas=false: reroute_around_rest=True need") as refused:
        JointReplanSettings(**{k: v for k, v in replan.items() if not k.startswith("_")})
    assert "\n" not in str(refused.value) and "(pipeline/replan/parts/reroute=off)" in str(refused.value)
