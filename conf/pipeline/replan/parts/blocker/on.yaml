# @package pipeline.replan
# [search] The robot left out of the confirmed paths where its path blocks the group
# (dcte_sb3/stages/replan/parts/blocker.py).
unconfirm_blocker: true
blocker_above_steps: 9
