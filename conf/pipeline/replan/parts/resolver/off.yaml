# @package pipeline.replan
# Every area trains, as the paper's stage 3 does.
resolver: null
fine_tune_steps: 0
