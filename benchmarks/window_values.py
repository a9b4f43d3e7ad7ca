"""Which plan stage 3's rewards make best on a window: the optimal values of its joint env.

    python benchmarks/window_values.py [--cases room32x32 ...] [--match TEXT] [--gamma 0.9]
                                       [--agent tuned] [--env terminate_on_hit=true ...]

For each window of ``stage3_windows.py`` (same cases and names), value iteration over the joint
env's states (robots' cells, which are on their goals, the step) gives the optimal discounted
return under the env's rewards, with the learner's discount (``--gamma``, default the agent's
``joint_model.gamma``), and the greedy plan of those values: its joint steps, whether it ends
with every robot on its goal and whether any robot collided on the way (a reserved robot that
runs into a robot is one). The exhaustive search's shortest collision-free plan is beside it,
with its discounted return. Where the optimal plan collides or takes longer than the shortest,
no amount of training makes the learner's greedy plan the shortest: its rewards rank another
plan higher. Pure Python over every state: seconds for a pair in 5 x 5 cells, too slow for the
larger areas (``--max-states``).
"""

from __future__ import annotations

import argparse
import functools
import sys
import time
from pathlib import Path

import numpy as np
import yaml

sys.path.insert(0, str(Path(__file__).parent))

from stage3_windows import CASES, window_cases, window_joint_env  # noqa: E402

from dcte_sb3.config import load_group_config  # noqa: E402
from dcte_sb3.rl.agent import joint_agent  # noqa: E402
from dcte_sb3.search.joint_states import shortest_solution  # noqa: E402


class TooManyStates(RuntimeError):
    pass


def optimal_values(env, gamma: float, max_states: int):
    """``q(state, action)``, the optimal action values of ``env`` (memoized), and its start state."""
    n_actions = int(env.action_space.n)
    limit = env.max_episode_steps

    @functools.cache
    def value(state) -> float:
        if state[2] >= limit:
            return 0.0
        if value.cache_info().currsize > max_states:
            raise TooManyStates(f"more than {max_states:,} states")
        return max(q(state, action) for action in range(n_actions))

    @functools.cache
    def q(state, action: int) -> float:
        positions, at_goal, elapsed = state
        env._restore(np.array(positions).reshape(-1, 2), np.array(at_goal), elapsed)
        _, reward, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            return float(reward)
        return float(reward) + gamma * value(state_of(env, elapsed + 1))

    env.reset(seed=0)
    return q, state_of(env, 0)


def state_of(env, elapsed: int):
    return tuple(env.positions.ravel().tolist()), tuple(env.at_goal.tolist()), elapsed


def rollout(env, actions, gamma: float) -> tuple[float, bool, bool]:
    """Discounted return of ``actions`` from the start, whether every robot ends on its goal,
    and whether any robot collided."""
    env.reset(seed=0)
    total, discount, collided, info = 0.0, 1.0, False, {"is_success": False}
    for action in actions:
        _, reward, terminated, truncated, info = env.step(action)
        total += discount * reward
        discount *= gamma
        collided |= bool(np.any(info["collided"]))
        if terminated or truncated:
            break
    return total, bool(info["is_success"]), collided


def greedy_plan(env, q, start, gamma: float) -> list[int]:
    n_actions = int(env.action_space.n)
    state, actions = start, []
    env.reset(seed=0)
    while True:
        action = max(range(n_actions), key=lambda a: q(state, a))
        actions.append(action)
        env._restore(np.array(state[0]).reshape(-1, 2), np.array(state[1]), state[2])
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            return actions
        state = state_of(env, state[2] + 1)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", nargs="+", default=list(CASES))
    parser.add_argument("--match", help="only the windows whose name holds this text")
    parser.add_argument("--agent", default="tuned", help="the agent preset whose joint env and gamma are used")
    parser.add_argument("--gamma", type=float, help="the discount (default: the agent's joint_model.gamma)")
    parser.add_argument("--env", nargs="*", default=[], metavar="KEY=VALUE", help="joint-env options over the agent's")
    parser.add_argument("--max-states", type=int, default=2_000_000)
    args = parser.parse_args()
    agent = load_group_config("agent", args.agent)
    for item in args.env:
        key, sep, value = item.partition("=")
        if not sep:
            parser.error(f"--env takes KEY=VALUE, got {item!r}")
        agent.joint_env[key] = yaml.safe_load(value)
    _, options = joint_agent(agent)
    gamma = float(agent.joint_model.gamma if args.gamma is None else args.gamma)
    try:
        cases = window_cases(args.cases, args.match)
    except ValueError as error:
        parser.error(str(error))
    print(f"gamma {gamma}, joint env {options}\n")
    print("| window | shortest plan: steps, return | optimal plan: steps, return | on goals | collided |")
    print("|---|---|---|---|---|")
    for name, problem, plan, group, margin in cases:
        env = window_joint_env(problem, plan, group, margin, options)
        shortest = shortest_solution(env)
        short = "none" if shortest is None else f"{len(shortest)}, {rollout(env, shortest, gamma)[0]:.2f}"
        try:
            q, start = optimal_values(env, gamma, args.max_states)
            best = greedy_plan(env, q, start, gamma)
        except TooManyStates as error:
            print(f"| {name} | {short} | {error} | | |", flush=True)
            continue
        value, on_goals, collided = rollout(env, best, gamma)
        print(f"| {name} | {short} | {len(best)}, {value:.2f} | {on_goals} | {collided} |", flush=True)


if __name__ == "__main__":
    started = time.perf_counter()
    main()
    print(f"\n{time.perf_counter() - started:,.0f} s")
