# @package pipeline.replan
# The group never splits: only joint trainings.
alone_attempts: 0
alone_first: false
alone_first_max_steps: 7
