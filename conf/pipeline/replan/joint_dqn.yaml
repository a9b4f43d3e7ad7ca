# Stage 3: the robots of a group (pipeline.max_robots at most) replan jointly with a
# joint-action PERDQN (5 actions each) inside their collision area. Each knob's full meaning is in
# JointReplanSettings (dcte_sb3/stages/replan/settings.py; docs/configuration.md); the
# measurements behind the defaults are in benchmarks/notes/2026-12-24-experiment-log.md.
# Each heuristic is a part switched by its own group, e.g.
#   dcte-run pipeline/replan/parts/reroute=off pipeline/replan/parts/alone=first
# Parts marked [search] need search_areas: with it off they must be off, else the run is refused.
defaults:
  - parts/blocker: "on"
  - parts/alone: "on"
  - parts/reroute: "on"
  - parts/idle_partners: "off"
  - parts/rests: "on"
  - parts/search_steering: "on"
  - parts/resolver: "off"
  - parts/release: "off"
  - parts/resolver_idle_partners: "off"
  - _self_

_target_: dcte_sb3.stages.replan.replan_jointly
_partial_: true
margin: 2                          # cells and steps around the conflicts on the first attempt
growth: 1                          # added to the margin after seeds_per_area attempts
max_attempts: 3                    # joint trainings that learn no plan before the group splits
max_areas: 6                       # areas tried (each larger) before the group fails
seeds_per_area: 2                  # attempts, each with its own seed, on one area before it grows
confirmed_paths_as: reservations   # reservations | static (the paper) | both
safety_margin: 0                   # cells around confirmed paths that are obstacles too (static)
# Which windows hold a robot's exit to its end step (it counts as reached only once no confirmed
# path passes it by then): none, unmoved (windows whose robots all end where they start, whose
# plan of no step waits there to the end steps) or all.
hold_local_goals: none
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
# Judge and keep each solved greedy plan without the waits and loops a validity check finds it
# does not need (false: as learned; stage 4 still drops the spliced plan's).
drop_needless_waits: true
# Stop a training at once when its greedy plan costs the area's known lowest: the search's, or
# without it the sum of the robots' own shortest paths (false: on its patience or budget only).
stop_at_known_cost: true
env: {}                            # joint-env options over the agent's env and joint_env
model: {}                          # model arguments over the agent's model and joint_model
# Model arguments over model for the attempts after one whose training learned no plan, over
# the agent's joint_retry_model section (both empty: every attempt trains the same model).
retry_model: {}
