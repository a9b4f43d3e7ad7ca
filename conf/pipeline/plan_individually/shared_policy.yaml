# Stage 1 by one goal-conditioned PERDQN per map, shared by all robots: trained once over random
# start and goal pairs and kept in cache_dir, so later runs on the same map train nothing; a
# robot whose greedy rollout fails trains on its own (dcte_sb3.stages.shared_policy).
#   dcte-run pipeline/plan_individually=shared_policy
_target_: dcte_sb3.stages.shared_policy.learn_shared_policy_paths
_partial_: true
timesteps: 300000          # the policy's training budget (env steps over all its random tasks)
cache_dir: runs/shared_policies
policy_seed: 0             # the policy's own seed: runs with any seed share it
fallback: true             # robots the policy fails train on their own
env:
  observation: local       # cell index, goal offset and a 5 x 5 window of walls
  window_radius: 2         # the window's cells on each side of the robot
model:                     # over the agent's model
  policy: MultiInputPolicy # SB3's policy for dict observations
  gamma: 0.9               # discount factor
  exploration_fraction: 0.3  # share of the budget over which exploration anneals
  buffer_size: 100000      # replay buffer size in transitions
  batch_size: 64           # transitions per gradient step
  learning_starts: 1000    # env steps before the first update
  target_update_interval: 500  # env steps between target network updates
  policy_kwargs:
    net_arch: [256, 256]   # two hidden layers of 256 units
