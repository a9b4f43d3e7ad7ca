# Stage 3: the robots of a conflict cluster replan jointly with a joint-action PERDQN
# (5 actions each) inside their collision area.
_target_: dcte_sb3.pipeline.replan.replan_jointly
_partial_: true
margin: 2                          # cells and steps around the conflicts on the first attempt
growth: 1                          # added to the margin at each retry
max_attempts: 3
max_robots: 4                      # 5**4 = 625 joint actions at most
confirmed_paths_as: reservations   # reservations | static (the paper) | both
safety_margin: 0                   # cells around confirmed paths that are obstacles too (static)
env: {}                            # joint-env options over the agent's env and joint_env
model: {}                          # model arguments over the agent's model and joint_model
