# Stage 1: every robot learns its own path with PERDQN (the agent config), ignoring the others.
_target_: dcte_sb3.pipeline.individual.learn_individual_paths
_partial_: true
