# @package pipeline.replan
# [search] One robot of the group trains alone, the others held to their paths, once the joint
# attempts are spent (dcte_sb3/stages/replan/parts/alone.py).
alone_attempts: 1
alone_first: false
alone_first_max_steps: 7
