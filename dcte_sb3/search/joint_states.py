"""Exhaustive search over a grid env's joint states.

* :func:`shortest_solution` steps the env itself: the reference a learned joint plan is measured
  against on small windows (benchmarks/stage3_windows.py, tests);
* :func:`fewest_steps_to_success` is the same breadth-first search over whole layers of joint
  states in numpy, fast enough for stage 3 to ask, before it trains on a window, whether the
  window holds any joint plan at all (tested against :func:`shortest_solution`);
* :func:`fewest_steps_plan` is that search's plan itself (an offline teacher's);
* :func:`lowest_sum_of_costs` is the lowest sum of costs any such plan can have, by which stage 3
  knows when a learned plan cannot improve any more, and :func:`lowest_cost_plan` such a plan;
* the rules they expand by, and the checks of a given plan by the same rules, are
  :mod:`~dcte_sb3.search.joint_rules`'s.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence

import numpy as np

from dcte_sb3.deadline import Deadline
from dcte_sb3.envs.grid_world import GridWorldEnv
from dcte_sb3.search.joint_rules import JointRules

#: States one step of a search may hold before it gives up.
DEFAULT_MAX_STATES = 200_000


class SearchLimitReached(RuntimeError):
    """The search would need more joint states than it was allowed: it decided nothing."""


def shortest_solution(env: GridWorldEnv) -> list[int] | None:
    """The fewest actions that take ``env`` from its reset state to success with no collision
    on the way (what a learned greedy rollout must do to count as solved), by breadth-first
    search over positions, arrivals and the clock; ``None`` when none exists within the env's
    ``max_episode_steps``. The search steps the env itself, so its dynamics, reservations and
    options are exactly the learner's. Meant for windows of a few robots and cells."""
    env.reset(seed=0)
    start = (env.positions.tobytes(), env.at_goal.tobytes(), 0)
    came_from: dict[tuple, tuple | None] = {start: None}
    frontier = deque([start])
    while frontier:
        state = frontier.popleft()
        positions, at_goal, steps = state
        if steps >= env.max_episode_steps:
            continue
        for action in range(int(env.action_space.n)):
            env._restore(np.frombuffer(positions, dtype=np.int64), np.frombuffer(at_goal, dtype=bool), steps)
            _, _, _, _, info = env.step(action)
            if np.any(info["collided"]):
                continue
            reached = (env.positions.tobytes(), env.at_goal.tobytes(), steps + 1)
            if reached in came_from:
                continue
            came_from[reached] = (state, action)
            if info["is_success"]:
                actions = []
                while came_from[reached] is not None:
                    reached, action = came_from[reached]
                    actions.append(action)
                return actions[::-1]
            frontier.append(reached)
    return None


def fewest_steps_to_success(
    env: GridWorldEnv, max_states: int = DEFAULT_MAX_STATES, deadline: Deadline | None = None
) -> int | None:
    """The fewest steps from ``env``'s reset state to success with no collision on the way, as
    :func:`shortest_solution` counts them, or ``None`` when no such plan exists within the env's
    ``max_episode_steps``: a proof that no learner can solve the env.

    It expands the set of joint states reachable at each step with every joint action at once,
    with the env's rules (walls and static reserved cells, robots sharing or swapping cells,
    vertex and swap conflicts with the reservations, robots parked on their goals). Once the
    reservations no longer change, stopping is always allowed, so the sets only grow; a set that
    stops growing there is final and the search ends early with ``None``.

    :param max_states: most joint states a step's set may hold.
    :param deadline: the run's time limit, checked before each chunk of states is expanded.
    :raises SearchLimitReached: when a set would hold more.
    :raises ~dcte_sb3.deadline.TimeLimitReached: past ``deadline``.
    """
    rules = JointRules.of(env)
    states = rules.starts[None, :]
    if rules.done(states, env.start_time).all():
        return 0
    for elapsed in range(env.max_episode_steps):
        t = env.start_time + elapsed
        reached = []
        for first in range(0, len(states), rules.chunk):
            _check(deadline)
            ok, new = rules.transitions(states[first : first + rules.chunk], t)
            reached.append(new[ok])
        following = _unique_rows(np.concatenate(reached))
        if rules.done(following, t + 1).any():
            return elapsed + 1
        if len(following) > max_states:
            raise SearchLimitReached(f"more than {max_states} joint states {elapsed + 1} steps in")
        # From the second step on, every state arrived past its reserved cells, so stopping is
        # allowed from it once the layers no longer change.
        if len(following) == 0 or (elapsed > 0 and t >= rules.static_from and len(following) == len(states)):
            return None
        states = following
    return None


def fewest_steps_plan(
    env: GridWorldEnv,
    start: Sequence[tuple[int, int]] | None = None,
    elapsed: int = 0,
    max_states: int = DEFAULT_MAX_STATES,
) -> list[int] | None:
    """The joint actions of a plan of :func:`fewest_steps_to_success`'s length, from ``env``'s
    reset state or from the robots on the ``start`` cells ``elapsed`` steps in (the same
    layered search, each layer's states kept with the state and action they came from);
    ``None`` when none exists within ``max_episode_steps``. Where several plans are as short,
    the first in the order of the states' cells and the joint actions. An offline teacher's
    plans (:mod:`dcte_sb3.pretrain`): orders of magnitude faster than
    :func:`shortest_solution`, which steps the env itself, on windows of two robots.

    :raises SearchLimitReached: when a step's set would hold more than ``max_states`` states.
    """
    rules = JointRules.of(env)
    states = rules.starts[None, :] if start is None else rules.flat(start)[None, :]
    if rules.done(states, env.start_time + elapsed).all():
        return []
    came_from: list[tuple[np.ndarray, np.ndarray]] = []  # per layer: each state's parent and action
    for step in range(elapsed, env.max_episode_steps):
        t = env.start_time + step
        ok, new = rules.transitions(states, t)
        parent, action = np.nonzero(ok)
        reached = new[parent, action]
        following, first = np.unique(reached, axis=0, return_index=True) if len(reached) else (reached, parent)
        came_from.append((parent[first], action[first]))
        done = np.flatnonzero(rules.done(following, t + 1))
        if len(done):
            return _actions_to(int(done[0]), came_from)
        if len(following) > max_states:
            raise SearchLimitReached(f"more than {max_states} joint states {step + 1} steps in")
        if len(following) == 0 or (step > elapsed and t >= rules.static_from and len(following) == len(states)):
            return None
        states = following
    return None


def _actions_to(state: int, came_from: Sequence[tuple[np.ndarray, np.ndarray]]) -> list[int]:
    """The actions from the first layer to ``state`` of the last, by the layers' parents."""
    actions = []
    for parents, moves in reversed(came_from):
        actions.append(int(moves[state]))
        state = int(parents[state])
    return actions[::-1]


def lowest_sum_of_costs(
    env: GridWorldEnv,
    max_states: int = DEFAULT_MAX_STATES,
    rested: Sequence[int] = (),
    deadline: Deadline | None = None,
) -> int | None:
    """The lowest sum of costs of a collision-free plan to success in ``env``, as
    :attr:`~dcte_sb3.rl.callbacks.GreedyRollout.cost` counts a rollout's (each robot's cost is the
    step from which it stays on its goal, plus ``rested[i]`` if robot i starts on its goal and
    leaves it; the episode ends when all robots are on their goals at once), or ``None`` when no
    plan exists within ``max_episode_steps``.

    Dynamic programming over the steps: a state is the robots' cells plus the set of robots
    that stay on their goals from now on (a robot on its goal may join it, and then stops for
    good); every other robot pays 1 per step. Per state only the cheapest way there is kept,
    since what a state costs from then on does not depend on how it was reached, and states
    that cannot beat the best plan found (cost so far plus each robot's distance to its goal)
    are dropped. Slower than :func:`fewest_steps_to_success` (up to ``2 ** n_robots`` states per
    cell tuple, and no early end without a plan): ask that one first whether a plan exists.

    :param max_states: most states a step's set may hold.
    :param rested: per robot, steps it has already rested on its goal (see ``GreedyRollout``).
    :param deadline: the run's time limit, checked before each chunk of states is expanded.
    :raises SearchLimitReached: when a set would hold more.
    :raises ~dcte_sb3.deadline.TimeLimitReached: past ``deadline``.
    """
    rules = JointRules.of(env)
    if rules.done(rules.starts[None, :], env.start_time).all():
        return 0
    zero = np.zeros(1, dtype=np.int64)
    states, staying, cost, _ = _may_stay(rules, rules.starts[None, :], zero, zero)
    if len(rested):
        # a robot on its goal at the start that does not stay there from now on leaves it
        on_goal = (rules.starts == rules.goals) & (np.asarray(rested, dtype=np.int64) > 0)
        for robot in np.nonzero(on_goal)[0]:
            cost = cost + np.where(staying & (1 << int(robot)), 0, int(rested[robot]))
    best: int | None = None
    for elapsed in range(env.max_episode_steps):
        t = env.start_time + elapsed
        chunks = [slice(first, first + rules.chunk) for first in range(0, len(states), rules.chunk)]
        parts = []
        for c in chunks:
            _check(deadline)
            parts.append(_costed_successors(rules, states[c], staying[c], cost[c], t))
        states, staying, cost = (np.concatenate([part[n] for part in parts]) for n in range(3))
        done = rules.done(states, t + 1)
        if done.any():
            lowest = int(cost[done].min())
            best = lowest if best is None else min(best, lowest)
        # the episode ends once every robot is on its goal: such states go no further
        states, staying, cost, _ = _may_stay(rules, states[~done], staying[~done], cost[~done])
        states, staying, cost = _cheapest(states, staying, cost)
        if best is not None:
            hopeful = cost + rules.remaining(states, staying) < best
            states, staying, cost = states[hopeful], staying[hopeful], cost[hopeful]
        if len(states) == 0:
            break
        if len(states) > max_states:
            raise SearchLimitReached(f"more than {max_states} states {elapsed + 1} steps in")
    return best


def lowest_cost_plan(
    env: GridWorldEnv,
    start: Sequence[tuple[int, int]] | None = None,
    elapsed: int = 0,
    max_states: int = DEFAULT_MAX_STATES,
) -> list[int] | None:
    """The joint actions of a plan of :func:`lowest_sum_of_costs`'s cost (its dynamic
    programming, each kept state with the state and action it came from), from ``env``'s reset
    state or from the robots on the ``start`` cells ``elapsed`` steps in; ``None`` when none
    exists within ``max_episode_steps``. An offline teacher's plans (:mod:`dcte_sb3.pretrain`).

    :raises SearchLimitReached: when a step's set would hold more than ``max_states`` states.
    """
    rules = JointRules.of(env)
    first = rules.starts[None, :] if start is None else rules.flat(start)[None, :]
    if rules.done(first, env.start_time + elapsed).all():
        return []
    zero = np.zeros(1, dtype=np.int64)
    states, staying, cost, _ = _may_stay(rules, first, zero, zero)
    came_from: list[tuple[np.ndarray, np.ndarray]] = []  # per step: each kept state's parent and action
    best: tuple[int, int, int, int] | None = None  # cost, step, parent, action
    for step in range(elapsed, env.max_episode_steps):
        ok, new = rules.transitions(states, env.start_time + step)
        stays = (staying[:, None] >> np.arange(states.shape[1])) & 1 == 1
        ok &= ~(stays[:, None, :] & (rules.offsets != 0)[None]).any(axis=2)
        parent, action = np.nonzero(ok)
        reached, paid = new[parent, action], cost[parent] + (~stays[parent]).sum(axis=1)
        done = rules.done(reached, env.start_time + step + 1)
        if done.any():
            i = np.flatnonzero(done)[np.argmin(paid[done])]
            if best is None or paid[i] < best[0]:
                best = (int(paid[i]), len(came_from), int(parent[i]), int(action[i]))
        states, staying, cost, origin = _may_stay(rules, reached[~done], staying[parent][~done], paid[~done])
        kept = _cheapest_rows(states, staying, cost)
        if best is not None:
            kept = kept[cost[kept] + rules.remaining(states[kept], staying[kept]) < best[0]]
        came_from.append((parent[~done][origin][kept], action[~done][origin][kept]))
        states, staying, cost = states[kept], staying[kept], cost[kept]
        if len(states) == 0:
            break
        if len(states) > max_states:
            raise SearchLimitReached(f"more than {max_states} states {step + 1} steps in")
    if best is None:
        return None
    _, layer, parent, action = best
    return _actions_to(parent, came_from[:layer]) + [action]


def _cheapest_rows(states: np.ndarray, staying: np.ndarray, cost: np.ndarray) -> np.ndarray:
    """The row of each distinct (cells, staying robots) with its lowest cost (the first of equals)."""
    if len(states) == 0:
        return np.arange(0)
    _, inverse = np.unique(np.column_stack([states, staying]), axis=0, return_inverse=True)
    inverse = inverse.ravel()
    order = np.lexsort((cost, inverse))
    return order[np.r_[True, inverse[order][1:] != inverse[order][:-1]]]


def _costed_successors(
    rules: JointRules, states: np.ndarray, staying: np.ndarray, cost: np.ndarray, t: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The states of :func:`lowest_sum_of_costs` one step on: every robot not staying pays 1."""
    ok, new = rules.transitions(states, t)
    stays = (staying[:, None] >> np.arange(states.shape[1])) & 1 == 1
    # a robot that stays on its goal from now on stops, whatever else it could do
    ok &= ~(stays[:, None, :] & (rules.offsets != 0)[None]).any(axis=2)
    parent = np.nonzero(ok)[0]
    return new[ok], staying[parent], cost[parent] + (~stays[parent]).sum(axis=1)


def _may_stay(
    rules: JointRules, states: np.ndarray, staying: np.ndarray, cost: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Each state, and a copy of it for every way its robots on their goals may choose to stay;
    last, the row each comes from."""
    origin = np.arange(len(states))
    for robot in range(states.shape[1]):
        bit = 1 << robot
        may = (states[:, robot] == rules.goals[robot]) & (staying & bit == 0)
        states = np.concatenate([states, states[may]])
        staying = np.concatenate([staying, staying[may] | bit])
        cost = np.concatenate([cost, cost[may]])
        origin = np.concatenate([origin, origin[may]])
    return states, staying, cost, origin


def _cheapest(states: np.ndarray, staying: np.ndarray, cost: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One row per distinct (cells, staying robots), with the lowest cost it was reached at."""
    if len(states) == 0:
        return states, staying, cost
    keys, inverse = np.unique(np.column_stack([states, staying]), axis=0, return_inverse=True)
    lowest = np.full(len(keys), np.iinfo(np.int64).max)
    np.minimum.at(lowest, inverse.ravel(), cost)
    return keys[:, :-1], keys[:, -1], lowest


def _check(deadline: Deadline | None) -> None:
    # A search over three robots' states can take minutes: the run's time limit must hold in it.
    if deadline is not None:
        deadline.check("an exhaustive search of a joint env")


def _unique_rows(rows: np.ndarray) -> np.ndarray:
    return np.unique(rows, axis=0) if len(rows) else rows
