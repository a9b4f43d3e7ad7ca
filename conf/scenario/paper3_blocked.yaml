# paper3 with a box appearing on robot 1's path at t = 3 (dcte_sb3/world/scenarios/paper3_blocked.yaml).
_target_: dcte_sb3.world.load_scenario
path: paper3_blocked
num_robots: null
