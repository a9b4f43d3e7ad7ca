"""The stage-3 cases the test files share: the corridor window, a robot resting where another
passes, the agent they train, and a trainer that learns nothing."""

import numpy as np

from dcte_sb3.config import load_group_config
from dcte_sb3.plans.conflicts import detect_conflicts
from dcte_sb3.plans.plan import Plan
from dcte_sb3.plans.problem import PlanningProblem
from dcte_sb3.rl.callbacks import GreedyRollout
from dcte_sb3.rl.training import TrainingResult
from dcte_sb3.stages.replan import collision_area

# A one-cell corridor with a siding above (1, 3). Robot 1 sits on its goal (1, 3), right under
# the siding; robot 2 runs the corridor west to east through it; robot 3's confirmed path drops
# through (1, 5) at t = 2 and 3. Robot 1 must step into the siding and back while robot 2
# passes and keeps clear of robot 3.
ROWS = ["@@@.@.@", ".......", "@@@@@.@"]
UP, DOWN = 0, 1
GRID = np.array([[cell == "@" for cell in row] for row in ROWS])
PARKED = ((1, 3),)
EAST = tuple((1, col) for col in range(7))
CROSSING = ((0, 5), (0, 5), (1, 5), (2, 5))


def corridor():
    plan = Plan((PARKED, EAST, CROSSING))
    problem = PlanningProblem(GRID, (PARKED[0], EAST[0], CROSSING[0]), (PARKED[-1], EAST[-1], CROSSING[-1]))
    return problem, plan


def agent(**joint_env):
    preset = load_group_config("agent", "tuned")
    preset.joint_timesteps = 15000
    for key, value in joint_env.items():
        preset.joint_env[key] = value
    return preset


def learns_nothing(models=None, envs=None):
    """A ``train_on_grid`` that learns no plan, appending each training's model to ``models``
    and its env to ``envs``."""

    def training(make_env, make_model, **kwargs):
        env = make_env()
        if models is not None:
            models.append(make_model(env=env))
        if envs is not None:
            envs.append(env)
        return TrainingResult(None, None, 100, None, 0.0)

    return training


# A lane (row 1) with a siding above (0, 2) and, below, a loop around a wall. Robot 1 arrived on
# its goal (1, 2) at t = 1 and rests there; robot 2 waits at (1, 0) until t = 9 (as a spliced
# plan can) and then runs the lane east through robot 1's goal at t = 11. Inside the window
# robot 1 stepping into the siding and back (arrival 3, robot 2 in 4: 7) is cheaper than robot 2
# taking the loop (8); in the whole plan it is not, since robot 1 then arrives at t = 12, not 1.
LOOP_ROWS = ["@@.@@", ".....", ".@@@.", "....."]
LOOP = np.array([[cell == "@" for cell in row] for row in LOOP_ROWS])
RESTING = ((0, 2), (1, 2))
PASSING = ((1, 0),) * 10 + ((1, 1), (1, 2), (1, 3), (1, 4))
SIDING = [(1, 2), (0, 2), (0, 2), (1, 2), (1, 2)]
LANE_EAST = [(1, 0), (1, 1), (1, 2), (1, 3), (1, 4)]
AROUND_THE_WALL = [(1, 0), (2, 0), (3, 0), (3, 1), (3, 2), (3, 3), (3, 4), (2, 4), (1, 4)]


def resting_and_passing():
    plan = Plan((RESTING, PASSING))
    problem = PlanningProblem(LOOP, (RESTING[0], PASSING[0]), (RESTING[-1], PASSING[-1]))
    return problem, plan


def joint(*paths):
    horizon = max(len(path) for path in paths)
    padded = [list(path) + [path[-1]] * (horizon - len(path)) for path in paths]
    return GreedyRollout(positions=[list(step) for step in zip(*padded)], success=True, collided=False)


def replan_area(problem, plan):
    return collision_area(problem, plan, (0, 1), detect_conflicts(plan), margin=2)


# The corridor with one siding, (0, 3), and robot 3 parked in it for good. Robot 1 rests on its
# goal (1, 3) under the siding and robot 2 runs the corridor west to east through it: with robot
# 3's path confirmed the pair's window holds no joint plan (no siding to step into); without it,
# robot 1 steps up and back while robot 2 passes.
BLOCKED_ROWS = ["@@@.@@@", ".......", "@@@@@@@"]
BLOCKED = np.array([[cell == "@" for cell in row] for row in BLOCKED_ROWS])
IN_THE_SIDING = ((0, 3),)


def blocked_siding():
    plan = Plan((PARKED, EAST, IN_THE_SIDING))
    starts, goals = (PARKED[0], EAST[0], IN_THE_SIDING[0]), (PARKED[-1], EAST[-1], IN_THE_SIDING[-1])
    return PlanningProblem(BLOCKED, starts, goals), plan


# The corridor with robot 3 crossing it later, through (1, 5) at t = 5, where robot 2 runs into
# it: robot 3 is the pair's conflict partner. A joint plan holds to its path (robot 2 follows it
# through (1, 5) a step later) as well as one that leaves it out.
CROSSING_LATE = ((0, 5),) * 5 + ((1, 5), (2, 5))


def corridor_crossed_late():
    plan = Plan((PARKED, EAST, CROSSING_LATE))
    starts, goals = (PARKED[0], EAST[0], CROSSING_LATE[0]), (PARKED[-1], EAST[-1], CROSSING_LATE[-1])
    return PlanningProblem(GRID, starts, goals), plan
