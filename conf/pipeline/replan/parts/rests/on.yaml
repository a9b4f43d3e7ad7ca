# @package pipeline.replan
# Rewards against stepping off a goal a robot has rested on, where the area's cheapest plan (or,
# without the search, any) keeps it there (dcte_sb3/stages/replan/parts/rests.py).
rested_leave_reward: -3.0
rested_return_reward: 0.0
