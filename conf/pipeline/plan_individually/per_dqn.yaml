# Stage 1: every robot learns its own path with PERDQN (the agent config), ignoring the others.
_target_: dcte_sb3.stages.individual.learn_individual_paths
_partial_: true
# Stop a training at once when its greedy path is as short as the robot's breadth-first distance
# to its goal (an assist, stop_at_single_robot_optimum); false: on its patience or budget only.
stop_at_shortest_path: true
