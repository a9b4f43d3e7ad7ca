# DCTE without a joint search at solve time: every plan comes from trainings that stop on a
# plateau of their greedy plans (the agent's patience) or their budget, never at a known optimum,
# as the joint DQN baseline's do. The learners keep the single-robot distances of the agent's
# envs (reward shaping, the episode horizon, stage 1's budget and exploring starts), which its
# result.json lists under "assists". Every stage-3 part that needs the search is off here; turning
# one on is refused (exit 2).
#   dcte-run pipeline=dcte_unassisted
defaults:
  - dcte
  - override replan/parts/blocker: "off"
  - override replan/parts/alone: "off"
  - override replan/parts/reroute: "off"
  - override replan/parts/idle_partners: "off"
  - override replan/parts/search_steering: "off"
  - _self_

name: dcte_unassisted
plan_individually:
  stop_at_shortest_path: false
replan:
  search_areas: false
  stop_at_known_cost: false
  drop_needless_waits: false       # stage 4 still drops the spliced plan's needless waits
