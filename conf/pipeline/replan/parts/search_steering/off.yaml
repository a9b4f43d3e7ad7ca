# @package pipeline.replan
# The agent's exploration and patience for every training.
initial_exploration_per_step: null
patience_above_lowest: null
