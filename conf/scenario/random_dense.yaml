# A dense random map: 20 x 20 cells, each an obstacle with probability 0.2, 64 robots on distinct
# start cells and distinct goal cells of the largest free area (dcte_sb3.world.random_grid).
# Instance i is one map for every num_robots, and its robots are the first num_robots of one
# fixed draw. The density and size of the learned MAPF solvers' "random 20x20" benchmark (POGEMA's
# maps, which this machine does not hold): the same kind of map, not the same instances.
#   dcte-run scenario=random_dense scenario.instance=3 [scenario.num_robots=32]
_target_: dcte_sb3.world.random_scenario
size: 20
density: 0.2
num_robots: 64
instance: 0
name: random-dense-${.size}-i${.instance}-n${.num_robots}
