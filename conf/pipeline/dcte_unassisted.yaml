# DCTE without a joint search at solve time: every plan comes from trainings that stop on a
# plateau of their greedy plans (the agent's patience) or their budget, never at a known optimum,
# as the joint DQN baseline's do. The learners keep the single-robot distances of the agent's
# envs (reward shaping, the episode horizon, stage 1's budget and exploring starts), which its
# result.json lists under "assists". Every stage-3 part that needs the search is off here; turning
# one on is refused (exit 2). dcte-run pipeline=dcte_unassisted
defaults:
  - dcte
  - _self_

name: dcte_unassisted
plan_individually:
  stop_at_shortest_path: false
replan:
  search_areas: false
  stop_at_known_cost: false
  drop_needless_waits: false       # stage 4 still drops the spliced plan's needless waits
  patience_above_lowest: null
  initial_exploration_per_step: null
  alone_attempts: 0
  alone_first: false
  reroute_around_rest: false
  unconfirm_blocker: false
  confirm_idle_partners: false
