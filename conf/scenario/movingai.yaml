# A MovingAI benchmark scenario file shipped with the package (dcte_sb3/world/scenarios/movingai/,
# attribution there) and the number of its agents to take, from the first:
#   dcte-run scenario=movingai scenario.path=movingai/maze-32-32-2-even-3.scen scenario.num_robots=32
_target_: dcte_sb3.world.load_scenario
path: movingai/room-32-32-4-even-1.scen
num_robots: 16
