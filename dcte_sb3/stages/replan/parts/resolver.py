"""The pretrained joint resolver first (``resolver``; the ``resolver_pretrained_on_search_plans``
assist): its greedy rollout in a pair's area and in each larger area the schedule would try
(on each, with the group's idle partners held to their paths first where
``resolver_holds_idle_partners``);
where all fail, the same with one confirmed robot released (``release_blockers``,
:mod:`.release`); then a short fine-tuning of its weights on the area (``fine_tune_steps``),
before the attempt trains from scratch.

The resolver (:mod:`dcte_sb3.pretrain`) learned offline from the exact search's plans of
windows on generated maps; at solve time nothing searches. Its rollout runs in the area's env on
its canvas (the same window, obstacles and reservations, the resolver's own env options), its
greedy joint action at each step taken among those that collide with nothing in the next step
(``resolver_actions_checked_one_step_ahead``: the env's rules, one step ahead), and its plan is
kept only where it is a valid joint plan of the group's own env of that area, judged as a
training's plan is. A rollout is deterministic, so the areas are tried once per set of partners
left out of the confirmed paths. The attempt record's ``resolver`` says how many areas it tried,
what it came to (and on which larger area) and in how many milliseconds, and why the rollouts
that failed did (``failed``: ``collided``, ``out_of_steps`` or ``refused_by_group_env``); the group's
``solved_by`` says whether inference, fine-tuning or training ended it.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

from dcte_sb3.envs import JointActionGridEnv
from dcte_sb3.plans.plan import CollisionArea
from dcte_sb3.rl.agent import model_factory
from dcte_sb3.rl.callbacks import GreedyRollout
from dcte_sb3.rl.resolver import RESOLVER_ENV, ROBOTS, PretrainedResolver, load_resolver, resolver_rollout
from dcte_sb3.rl.training import train_on_grid
from dcte_sb3.search.joint_rules import is_valid_joint_plan
from dcte_sb3.stages.replan.area import Replan, rested_on_goal, window_segments
from dcte_sb3.stages.replan.parts.release import PlanWithout, released_blocker
from dcte_sb3.stages.replan.plan_check import judged

if TYPE_CHECKING:  # the loop's state, which imports this part
    from dcte_sb3.stages.replan.attempt import Attempt
    from dcte_sb3.stages.replan.loop import GroupReplanning

#: ``resolver=shipped``: the artefact the package ships
SHIPPED = "shipped"


@functools.lru_cache(maxsize=4)
def resolver_at(where: str) -> PretrainedResolver:
    """The resolver at ``where`` (a path, or ``shipped``), loaded once per process."""
    return load_resolver(None if where == SHIPPED else Path(where))


def resolve_first(group: GroupReplanning, attempt: Attempt) -> Replan | None:
    """The hook before an attempt trains: a pair's plan by the resolver's inference on the
    attempt's area and then on each larger one the schedule would try (milliseconds each,
    where a training takes seconds), else by its fine-tuning on the attempt's area, else
    ``None`` (the attempt trains as before). Once per set of partners left out of the
    confirmed paths: the same areas give the same rollouts."""
    settings = group.settings
    if settings.resolver is None or len(attempt.area.robots) != ROBOTS or attempt.probe is None:
        return None
    if attempt.unconfirmed in group.resolver_tried:
        return None
    group.resolver_tried.add(attempt.unconfirmed)
    resolver = resolver_at(settings.resolver)
    record: dict[str, Any] = {"areas": 0}
    attempt.record["resolver"] = record
    group.assists.use("resolver_pretrained_on_search_plans")
    group.assists.use("resolver_actions_checked_one_step_ahead")
    started, built = time.perf_counter(), []
    plan_without = functools.partial(_inferred, group, attempt, resolver)
    held = tuple(robot for robot in attempt.unconfirmed if robot not in group.resolver_idle)
    for index, area in _schedule_areas(group, attempt):
        plan = _held_plan(plan_without, area, held) if held != attempt.unconfirmed else None
        if plan is not None:
            record["held_partners"] = [robot + 1 for robot in attempt.unconfirmed if robot not in held]
        else:
            try:
                plan = plan_without(area, attempt.unconfirmed)
            except ValueError as error:  # an area over the canvas (and every larger one), or no joint env
                record["stopped"] = f"area {index + 1}: {error}"
                break
        record["areas"] += 1
        built.append((index, area))
        if plan is not None:
            record["inference_ms"] = round(1000 * (time.perf_counter() - started), 2)
            record["result"] = f"solved by inference on area {index + 1} in {plan.steps} local steps"
            return _replan(group, attempt, area, plan, "inference")
    record["inference_ms"] = round(1000 * (time.perf_counter() - started), 2)
    record["result"] = "inference found no valid joint plan"
    if settings.release_blockers:
        replan = _release(group, attempt, built, plan_without)
        if replan is not None:
            return replan
    if not settings.fine_tune_steps:
        return None
    return _fine_tuned(group, attempt, resolver, record)


def _schedule_areas(group: GroupReplanning, attempt: Attempt) -> Iterator[tuple[int, CollisionArea]]:
    """The attempt's area and each larger one the schedule would try after it, with their
    indices, up to the first that is no larger (grown to the map's edges)."""
    previous = None
    for index in range(group.area_index, group.settings.max_areas):
        area = attempt.area if index == group.area_index else group.area(index)
        if area == previous:
            return
        previous = area
        yield index, area


def _inferred(
    group: GroupReplanning,
    attempt: Attempt,
    resolver: PretrainedResolver,
    area: CollisionArea,
    unconfirmed: tuple[int, ...],
) -> GreedyRollout | None:
    """The resolver's rollout of ``area`` with ``unconfirmed`` left out of the confirmed paths,
    as kept: valid in the group's own env of that area, judged. ``ValueError``: no joint env."""
    env = _canvas_env(group, area, unconfirmed, resolver)
    if area is attempt.area and unconfirmed == attempt.unconfirmed:
        probe = attempt.probe
    else:
        probe = dataclasses.replace(group.window_rules, unconfirmed=unconfirmed).env(group.problem, group.plan, area)
    rested = rested_on_goal(group.plan, area)
    rollout = resolver_rollout(resolver.model, env)
    kept = _kept(probe, rested, rollout, group.settings.drop_needless_waits)
    if kept is None:  # why, tallied in the attempt's record: what the resolver has yet to learn
        why = ("collided" if rollout.collided else "out_of_steps") if not rollout.solved else "refused_by_group_env"
        failed = attempt.record["resolver"].setdefault("failed", {})
        failed[why] = failed.get(why, 0) + 1
    return kept


def _held_plan(plan_without: PlanWithout, area: CollisionArea, unconfirmed: tuple[int, ...]) -> GreedyRollout | None:
    """The resolver's kept plan of ``area`` with only ``unconfirmed`` left out of the confirmed
    paths, the group's idle partners held to theirs (``resolver_holds_idle_partners``)."""
    try:
        return plan_without(area, unconfirmed)
    except ValueError:  # a held partner's path leaves no joint env: left out as before
        return None


def _release(
    group: GroupReplanning, attempt: Attempt, areas: list[tuple[int, CollisionArea]], plan_without: PlanWithout
) -> Replan | None:
    """The pair's plan with one robot released from the confirmed paths (:mod:`.release`),
    recorded in the attempt's ``resolver`` and the group's ``released``; else ``None``."""
    record, started = attempt.record["resolver"], time.perf_counter()
    group.assists.use("robot_released_by_resolver")
    rollouts = 0

    def counted(area: CollisionArea, unconfirmed: tuple[int, ...]) -> GreedyRollout | None:
        nonlocal rollouts
        rollouts += 1
        return plan_without(area, unconfirmed)

    released = released_blocker(group.plan, areas, attempt.unconfirmed, counted)
    record["release_ms"] = round(1000 * (time.perf_counter() - started), 2)
    record["release_rollouts"] = rollouts
    if released is None:
        record["result"] = "inference found no valid joint plan, nor with any one robot released"
        return None
    group.partners = (*group.partners, released.robot)
    group.details["released"] = released.robot + 1
    group.details["unconfirmed"] = [robot + 1 for robot in group.partners]
    record["released"] = released.robot + 1
    # what kind of path blocks: one resting on its goal when the window starts, or one passing
    record["released_resting"] = bool(group.plan.costs[released.robot] <= released.area.t_start)
    record["result"] = (
        f"solved by inference on area {released.area_index + 1} in {released.plan.steps} local steps"
        f" with robot {released.robot + 1} released"
    )
    return _replan(group, attempt, released.area, released.plan, "inference")


def _canvas_env(
    group: GroupReplanning, area: CollisionArea, unconfirmed: tuple[int, ...], resolver: PretrainedResolver
) -> JointActionGridEnv:
    options = RESOLVER_ENV | {"observation_kwargs": {"size": resolver.canvas}}
    rules = dataclasses.replace(group.window_rules, options=options, unconfirmed=unconfirmed)
    return rules.env(group.problem, group.plan, area)


def _kept(
    probe: JointActionGridEnv, rested: tuple[int, ...], rollout: GreedyRollout, drop_waits: bool
) -> GreedyRollout | None:
    """The rollout as stage 3 judges it, if it is a valid joint plan of the group's env."""
    if not rollout.solved or not is_valid_joint_plan(probe, [list(step) for step in rollout.positions]):
        return None
    return judged(probe, rested, drop_waits, rollout)


def _fine_tuned(group: GroupReplanning, attempt: Attempt, resolver: PretrainedResolver, record: dict) -> Replan | None:
    """DQN from the resolver's weights on the canvas env, up to ``fine_tune_steps`` env steps
    and its first valid plan, at the agent's final exploration rate (it starts from a policy
    that nearly works) and the resolver's learning rate."""
    settings, context, agent = group.settings, group.context, group.agent
    make_env = functools.partial(_canvas_env, group, attempt.area, attempt.unconfirmed, resolver)
    card = resolver.card["config"]
    make_model = functools.partial(
        model_factory(agent),
        policy="MlpPolicy",
        policy_kwargs=resolver.model.policy_kwargs,
        exploration_initial_eps=float(agent.model.get("exploration_final_eps", 0.05)),
        learning_rate=float(card["learning_rate"]),
        gamma=float(card["gamma"]),
    )
    name = f"{group.round_name}_robots{'-'.join(str(r + 1) for r in attempt.area.robots)}_attempt{attempt.index + 1}"
    result = train_on_grid(
        make_env,
        functools.partial(_warm, make_model, resolver),
        total_timesteps=int(settings.fine_tune_steps),
        n_envs=int(agent.n_envs),
        seed=group.context.seed,
        check_freq=int(agent.early_stopping.check_freq),
        patience=0,  # the first valid plan ends it
        tensorboard_log=context.tensorboard_dir,
        tb_log_name=f"{name}_fine_tune",
        deadline=context.deadline,
        lowest_cost=attempt.lowest_cost if settings.stop_at_known_cost else None,
        refine=lambda rollout: (
            _kept(attempt.probe, attempt.rested, rollout, settings.drop_needless_waits) or replace_unsolved(rollout)
        ),
    )
    group.env_steps += result.env_steps
    record |= {"fine_tune_steps": result.env_steps, "fine_tune_s": round(result.wall_time_s, 3)}
    if result.best is None or not result.best.solved:
        record["result"] = "neither inference nor fine-tuning found a valid joint plan"
        return None
    record["result"] = f"solved by fine-tuning in {result.best.steps} local steps"
    return _replan(group, attempt, attempt.area, result.best, "fine_tuned")


def replace_unsolved(rollout: GreedyRollout) -> GreedyRollout:
    """A solved rollout of the canvas env that the group's env refuses, marked unsolved."""
    return GreedyRollout(rollout.positions, success=False, collided=rollout.collided, rested=rollout.rested)


def _warm(make_model: Any, resolver: PretrainedResolver, **kwargs: Any) -> Any:
    model = make_model(**kwargs)
    model.q_net.load_state_dict(resolver.model.q_net.state_dict())
    model.q_net_target.load_state_dict(resolver.model.q_net.state_dict())
    return model


def _replan(group: GroupReplanning, attempt: Attempt, area: CollisionArea, plan: GreedyRollout, how: str) -> Replan:
    if area != attempt.area:
        attempt.record["resolver"]["area"] = {
            "rows": list(area.rows),
            "cols": list(area.cols),
            "t": [area.t_start, area.t_end],
        }
    attempt.record["cost"] = plan.cost
    group.details["solved_by"] = how
    return Replan(area, window_segments(area, plan, wait_to_ends=group.settings.waits_on_exits), group.report(True))
