# @package pipeline.replan
# No robot is left out of the confirmed paths.
unconfirm_blocker: false
blocker_above_steps: 9
