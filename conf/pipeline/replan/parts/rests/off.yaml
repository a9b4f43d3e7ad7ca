# @package pipeline.replan
# No reward for resting robots beyond the agent's.
rested_leave_reward: 0.0
rested_return_reward: 0.0
