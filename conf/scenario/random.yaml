# A random size x size grid (the scaling suite): instance i is one map for every num_robots,
# and its robots are the first num_robots of one fixed draw (dcte_sb3.world.random_grid).
#   dcte-run scenario=random scenario.num_robots=8 scenario.instance=3
_target_: dcte_sb3.world.random_scenario
size: 16
density: 0.15
num_robots: 4
instance: 0
name: random-${.size}-i${.instance}-n${.num_robots}   # the default name, spelled out for run directories
