# Stage 5: step the plan on the grid and confirm every robot reaches its goal without collision.
_target_: dcte_sb3.stages.execute.GridExecutor
