# Stage 3: the robots of a group (pipeline.max_robots at most) replan jointly with a
# joint-action PERDQN (5 actions each) inside their collision area.
_target_: dcte_sb3.pipeline.replan.replan_jointly
_partial_: true
margin: 2                          # cells and steps around the conflicts on the first attempt
growth: 1                          # added to the margin after seeds_per_area attempts
max_attempts: 3
# Attempts (each with its own seed) on one area before it grows. In the first MovingAI ladder
# runs both groups whose first training failed failed again with a new seed on the same area,
# and one of them then solved on the larger one: so the area grows at each retry.
seeds_per_area: 1
confirmed_paths_as: reservations   # reservations | static (the paper) | both
safety_margin: 0                   # cells around confirmed paths that are obstacles too (static)
env: {}                            # joint-env options over the agent's env and joint_env
model: {}                          # model arguments over the agent's model and joint_model
