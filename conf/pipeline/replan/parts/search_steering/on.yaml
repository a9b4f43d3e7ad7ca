# @package pipeline.replan
# [search] A training's initial exploration and patience from its area's search
# (dcte_sb3/stages/replan/search.py).
initial_exploration_per_step: 0.1
patience_above_lowest: 4
