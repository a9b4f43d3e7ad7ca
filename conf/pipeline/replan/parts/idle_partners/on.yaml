# @package pipeline.replan
# [search] The group held to the paths of its conflict partners that no other group replans
# (dcte_sb3/stages/replan/parts/idle_partners.py).
confirm_idle_partners: true
