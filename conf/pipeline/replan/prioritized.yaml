# Stage 3 by prioritized planning: the cluster's robots, in order, take space-time A* paths
# around all paths already fixed (for ablations and as a reference).
_target_: dcte_sb3.stages.replan.replan_prioritized
_partial_: true
