# Stage 3: the robots of a group (pipeline.max_robots at most) replan jointly with a
# joint-action PERDQN (5 actions each) inside their collision area.
_target_: dcte_sb3.pipeline.replan.replan_jointly
_partial_: true
margin: 2                          # cells and steps around the conflicts on the first attempt
growth: 1                          # added to the margin after seeds_per_area attempts
max_attempts: 3                    # joint trainings that learn no plan before the group splits
# Areas tried before the group fails. One the search proves to hold no joint plan is left
# untrained for the next larger one and is no attempt: on maze-32-32-2 at 32 robots, a robot
# resting on its goal in the one-cell bottom corridor had no plan with the passing robot within
# margins 2 to 4, whose searches failed that pair in 11 rounds running of one run; margin 5
# holds a 10-step plan (benchmarks/).
max_areas: 6
# Attempts (each with its own seed) on one area before it grows: a larger area is a harder
# learning problem. At 32 robots on maze-32-32-2 (seeds 0 to 5) 27 of 30 runs solved against 25
# with 1 (never fewer at a seed; the runs with no give-up the same), room-32-32-4 10 of 10
# either way (benchmarks/).
seeds_per_area: 2
# Trainings of one robot alone once the joint trainings are spent (0: none): over the areas
# again from the first, the group's robot whose plan alone (one robot, 5 actions) the search
# finds cheapest, the others held to their paths; areas where no robot has one are skipped.
# Only groups that would fail change. Such a robot learned where the pair did not on some of
# the stored maze windows at 32 robots, but as the retry after one failed joint training it
# took the place of joint retries that would have solved (benchmarks/).
alone_attempts: 1
# Train one robot alone first (as above) wherever the area search finds its window plan as
# cheap as the group's cheapest joint plan, in at most alone_first_max_steps steps; the group
# otherwise. It is no attempt: if it learns nothing, the group trains on the same area next.
# A run whose plan comes back to an earlier round's turns it off (robots alone giving way in
# turn to two partners, round after round).
alone_first: false
# Alone first solved 372 of 374 windows of up to 7 steps and 20 of 26 longer ones (benchmarks/).
alone_first_max_steps: 7
confirmed_paths_as: reservations   # reservations | static (the paper) | both
safety_margin: 0                   # cells around confirmed paths that are obstacles too (static)
# Env steps per robot beyond the first after which an attempt without one solved rollout ends
# and the next attempt, on a larger area, starts (null: each attempt trains its whole budget).
# Of 1,318 solved attempts in 23 stored MovingAI runs 9 first solved past 16,000 steps, while the
# 15 that failed trained 38,000 each; on maze-32-32-2 at 32 robots 16,000 solved 3 of 5 runs
# within 180 s against 2 (benchmarks/).
give_up_steps: 16000
# A window takes a group's conflicts up to this many steps after its first; later ones are the
# next round's (null: all). Two robots on one route in step conflict at every step of it: such
# windows (10 to 109 steps) failed 24 of 27 attempts in the stored MovingAI runs, where windows
# under 10 steps solved 98 %. The later robot then leaves the window a step behind the other.
max_conflict_steps: 4
# Search each area's joint states (numpy, milliseconds for a pair) before training on it: an
# area the search proves to hold no joint plan fails its attempt at once instead of after a
# whole training (13.6 s on a 3 x 5 window in a maze-32-32-2 ladder run), and a training stops
# once its greedy plan is as cheap as the area's cheapest. It never plans.
search_areas: true
# Where the first area's cheapest plan moves a robot off the goal it rested on (its arrival anew
# costs every step of the rest), first train the group's other robots alone on the whole map,
# as stage 1 does, with the resting robots' goals blocked; their new ways are kept if they add
# fewer steps than the area's plan would. On room-32-32-4 the sum of costs went from 1.080 to
# 1.040 times the lower bound at 16 robots and from 1.173 to 1.143 at 32 (no more partners
# allowed, below; 1.034 and 1.120 with one); in mazes there is rarely a way round, and plans
# stay as they were (benchmarks/). false: the area only.
reroute_around_rest: true
# How many more robots than the current paths such a way may meet and still be kept (null: any).
# At 32 robots on room-32-32-4: with 0, 17 of 36 ways were refused and the plans cost 1.143 x
# the lower bound; with 1, 1.120, the same 4 of 5 runs solved within 180 s (at seed 1 3 of 5
# with both, given the time); with 2, 3 of 5 (one out of max_rounds); with any, 0 of 5: the new
# conflicts took more rounds (benchmarks/).
reroute_more_partners: 1
# And one robot more for every this many steps the way saves against the area's plan (null:
# none): sparing a resting robot a long step aside is worth a few new short conflicts. At 32
# robots on room-32-32-4 (seeds 0 and 1) 81 of 97 ways were kept against 62 of 98, the steps
# aside fell from 440 to 238, the sum of costs from 1.113 to 1.099 x the lower bound in the
# median, all 10 runs solved either way (benchmarks/).
reroute_steps_per_partner: 4
# Judge and keep each solved greedy plan without the waits and loops it does not need (dropped
# where the plan stays valid in the area, as stage 4 does after splicing): on paper3 (2 x 20
# seeds) the median attempt took 2,000 env steps against 5,600, and 38 of 40 ended at the
# area's lowest cost against 18 (benchmarks/).
drop_needless_waits: true
# Stop a training at once when its greedy plan costs the area's known lowest: the search's, or
# without it the sum of the robots' own shortest paths (false: on its patience or budget only).
stop_at_known_cost: true
# Early-stopping patience (checks without a better plan) of a training on an area whose lowest
# cost the search found: it stops at once on a plan that cheap, so this only lets plans above
# the lowest go on learning. paper3 seed 7 (2 above the optimum with the agent's 2) reached it.
patience_above_lowest: 4
# Reward of a robot stepping off the goal it rested on before the window, besides giving its
# goal reward back (0: none), where the area's cheapest plan keeps it there. The plan pays every
# step of that rest (the robot arrives anew): such steps were 451 of the 565 above the shortest
# paths in maze-32-32-2 plans at 16 robots, and 92 with this (benchmarks/). -1 was too weak on a
# unit window (0 of 3 seeds took the other robot around), -3 took 3 of 3.
rested_leave_reward: -3.0
# The reward for stepping back onto the window start (the paper's -1; null: the agent's) where
# rested_leave_reward applies: held to their goals, resting robots leave the others to give way,
# mostly by stepping aside and back onto where they stood when the window began. On 9 such areas
# whose first attempt had given up, 4 of 27 trainings learned a plan with -1, 21 with 0; on 12
# that had been solved, 36 of 36 either way (benchmarks/).
rested_return_reward: 0.0
# Hold a group to the paths of its conflict partners that no other group replans this round
# wherever the area search finds a joint plan that is, in as few joint steps as without them
# (false: every partner is left out of the reservations). Such a partner keeps its path, and a
# plan that ignores it is in conflict again; but on maze-32-32-2 and room-32-32-4 at 32 robots
# the held areas gave up more often and whole runs solved no more (benchmarks/). A run turns it
# on for the rounds after one whose plan was an earlier round's: three robots taking turns, one
# pair a round, each pair ignoring the third.
confirm_idle_partners: false
# An attempt's initial exploration rate per joint step of its area's shortest plan (the area
# search's fewest_steps), at most the agent's (null: the agent's): 0.4 for a 4-step plan, the
# agent's 1.0 from 10 steps. The common short windows learned their plans while exploring mostly
# at random; with 0.1 stage 3 took 36 % fewer env steps on room-32-32-4 at 32 robots, the same
# sums of costs, and the long windows, which want the random steps, keep them (benchmarks/).
# Not on areas where the learner is rewarded against stepping off a rested goal: there it must
# find a detour, which it found less often exploring less.
initial_exploration_per_step: 0.1
# Where the search finds no plan in any area, jointly or for a robot alone, with the others'
# paths confirmed, leave out the one confirmed robot without whose path the first area holds the
# shortest joint plan, and go over the areas again; a later round replans that robot with the
# group (false: such a group fails untrained). On room-32-32-4 at 32 robots a pair ended a run
# so, its way held shut by a robot resting on its goal (benchmarks/).
unconfirm_blocker: true
# Also where the first area's shortest joint plan with the others confirmed takes more than this
# many joint steps (or there is none), and leaving out that one robot gives one of at most this
# many: it is left out from the first attempt (null: only where nothing trains). The joint
# learner solved 89 % of the areas whose shortest plan took 8 or 9 steps, half at 10 to 13 and
# none of 7 from 20 up; the pairs that ended room-32-32-4 runs at 32 robots waited in doors for a
# robot whose path, left out, gave a 7-step plan in the first area instead of 21 to 30 steps in a
# larger one. With 7, three maze robots took turns leaving each other out (benchmarks/).
blocker_above_steps: 9
env: {}                            # joint-env options over the agent's env and joint_env
model: {}                          # model arguments over the agent's model and joint_model
# Model arguments over model for the attempts after one whose training learned no plan, over
# the agent's joint_retry_model section (both empty: every attempt trains the same model).
retry_model: {}
