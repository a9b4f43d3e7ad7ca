# Stage 1 by A*: every robot's shortest path alone (for ablations and as a reference).
_target_: dcte_sb3.stages.individual.astar_individual_paths
_partial_: true
