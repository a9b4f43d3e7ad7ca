# Stage 3: the robots of a group (pipeline.max_robots at most) replan jointly with a
# joint-action PERDQN (5 actions each) inside their collision area. Each knob's full meaning is in
# JointReplanSettings (dcte_sb3/pipeline/replan/settings.py); the measurements behind the defaults
# are in benchmarks/notes/2026-12-24-experiment-log.md. Knobs marked [search] need search_areas:
# without it they must be off (0, false or null), else the run is refused.
_target_: dcte_sb3.pipeline.replan.replan_jointly
_partial_: true
margin: 2                          # cells and steps around the conflicts on the first attempt
growth: 1                          # added to the margin after seeds_per_area attempts
max_attempts: 3                    # joint trainings that learn no plan before the group splits
max_areas: 6                       # areas tried (each larger) before the group fails
seeds_per_area: 2                  # attempts, each with its own seed, on one area before it grows
# [search] trainings of one robot alone once the joint ones are spent (0: none): the robot whose
# plan alone the search finds cheapest, the group's others held to their paths
alone_attempts: 1
# [search] train one robot alone first where the search finds its plan as cheap as the group's,
# in at most alone_first_max_steps steps; it is no attempt
alone_first: false
alone_first_max_steps: 7
confirmed_paths_as: reservations   # reservations | static (the paper) | both
safety_margin: 0                   # cells around confirmed paths that are obstacles too (static)
# An attempt with no solved greedy rollout after this many env steps per robot beyond the first
# ends, and the next one starts (null: each attempt trains its whole budget).
give_up_steps: 16000
# A window takes a group's conflicts up to this many steps after its first; later ones are the
# next round's (null: all of them).
max_conflict_steps: 4
# Search each area's joint states exhaustively before training on it (a joint search at solve
# time: the run is labelled +search). An area it proves to hold no joint plan is skipped untrained,
# and its lowest sum of costs is the known cost a training may stop at. It never plans.
search_areas: true
# [search] where the first area's cheapest plan moves a robot off the goal it rested on, first
# train the group's other robots a way round on the whole map, as stage 1 trains (false: the area only)
reroute_around_rest: true
# [search] how many more robots than the current paths such a way may meet and be kept (null: any)
reroute_more_partners: 1
# [search] and one robot more for every this many steps the way saves against the area's plan (null: none)
reroute_steps_per_partner: 4
# Judge and keep each solved greedy plan without the waits and loops a validity check finds it
# does not need (false: as learned; stage 4 still drops the spliced plan's).
drop_needless_waits: true
# Stop a training at once when its greedy plan costs the area's known lowest: the search's, or
# without it the sum of the robots' own shortest paths (false: on its patience or budget only).
stop_at_known_cost: true
# [search] the patience (checks without a better plan) of a training whose area's lowest cost the
# search found, if longer than the agent's (null: the agent's)
patience_above_lowest: 4
# Reward for a robot stepping off the goal it rested on before the window, besides giving its goal
# reward back (0: none), where the area's cheapest plan (or, without the search, any) keeps it there.
rested_leave_reward: -3.0
# The reward for stepping back onto the window start in those attempts (null: the agent's, the
# paper's -1).
rested_return_reward: 0.0
# [search] hold a group to the paths of its conflict partners that no other group replans this
# round, where the search finds a plan as short with them (false: every partner is left out)
confirm_idle_partners: false
# [search] an attempt's initial exploration rate per joint step of its area's shortest plan, at
# most the agent's (null: the agent's)
initial_exploration_per_step: 0.1
# [search] where the search finds no plan in any area with the others' paths confirmed, leave out
# the one confirmed robot without whose path the first area holds the shortest joint plan
unconfirm_blocker: true
# [search] also leave that robot out from the first attempt where the first area's shortest plan
# takes more than this many joint steps and leaving it out gives one of at most this many
# (null: only where nothing trains)
blocker_above_steps: 9
env: {}                            # joint-env options over the agent's env and joint_env
model: {}                          # model arguments over the agent's model and joint_model
# Model arguments over model for the attempts after one whose training learned no plan, over
# the agent's joint_retry_model section (both empty: every attempt trains the same model).
retry_model: {}
