# @package pipeline.replan
# Where the resolver's rollout fails on every area, roll it out again with each robot whose
# confirmed path passes through the area left out, one at a time; the cheapest valid plan is kept
# and that robot released: its conflict with the group goes to the next round
# (dcte_sb3/stages/replan/parts/release.py). Needs parts/resolver=on; no search.
release_blockers: true
