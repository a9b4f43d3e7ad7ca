# @package pipeline.replan
# [search] Ways round the robots resting on their goals, trained on the whole map before the
# area (dcte_sb3/stages/replan/parts/reroute.py).
reroute_around_rest: true
reroute_more_partners: 1
reroute_steps_per_partner: 4
