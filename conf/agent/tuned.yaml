# The default agent. Where it differs from the paper (conf/agent/paper.yaml), the comment says
# what the knob means and the paper's value; the measurements behind each choice are in
# benchmarks/notes/2026-12-24-experiment-log.md (its stage-1, stage-3 and encoder sections).
model:                           # stage 1's model
  _target_: dcte_sb3.PERDQN
  _partial_: true
  # MlpPolicy on cell indices, looked up as an embedding instead of one-hot vectors (the same
  # network and values; dcte_sb3/rl/embedding.py)
  policy: EmbeddingMlpPolicy
  learning_rate: 0.001           # paper 0.01 (Adam, 64 units)
  gamma: 0.7                     # paper 0.9; the shaped reward already points along a shortest path
  exploration_initial_eps: 1.0   # paper constant 0.1: fully random at first, annealed to 0.05
  exploration_final_eps: 0.05
  exploration_fraction: 0.1      # share of the budget over which exploration anneals
  target_update_interval: 400    # env steps over all envs between target updates (paper 200)
  buffer_size: 20000             # paper 2000: 8 envs fill 2000 in 250 vector steps
  batch_size: 32                 # as the paper
  learning_starts: 200
  train_freq: 4                  # with 8 envs: every 32 transitions...
  gradient_steps: 4              # ...4 gradient steps, one per 8 transitions
  policy_kwargs:
    net_arch: [64]               # paper 10: a one-hot input of rows*cols needs more units
    optimizer_kwargs: {fused: true}  # torch's fused CPU Adam: the same update in one kernel
  replay_buffer_kwargs:          # prioritized replay, Schaul et al.'s proportional defaults
    alpha: 0.6                   # how much priorities count (0: uniform replay)
    beta0: 0.4                   # importance-sampling exponent at the start, annealed to 1
env:                             # stage 1's env
  # the robot's cell (one-hot network input, stored as one cell index per observation)
  observation: cell
  reward_shaping: true           # +1 per step closer, -1 per step away (a single-robot distance)
  shaping_gamma: 1.0             # discount of the shaping potential (1: plain distance differences)
joint_env:                       # stage 3's joint env, over env above
  terminate_on_collision: false  # bumping robots stay in place instead of ending the episode
  time_feature: true             # reservations make the right move depend on the clock
  # each robot sees its surroundings (walls, the other robot, reserved cells) and its goal's
  # direction
  observation: window
  park_at_goal: false            # a robot parked on its goal may step aside to let another pass
joint_model:                     # stage 3's model, over model above
  policy: MlpPolicy              # the window observation is a vector, not cell indices
  gamma: 0.9                     # as the paper
  exploration_fraction: 0.3      # stage 3 anneals exploration over 30 % of an attempt's budget
  target_update_interval: 200    # as the paper
  gradient_steps: 8              # with 8 envs: one gradient step per 4 transitions
  policy_kwargs:
    net_arch: [128]              # one hidden layer of 128 units
# over joint_model for stage 3's attempts after a training that learned no plan: twice the
# updates per transition
joint_retry_model:
  gradient_steps: 16             # with 8 envs: one gradient step per 2 transitions
n_envs: 8                        # batched envs: the per-step cost of SB3's loop is shared
# stage 1's budget per robot: this many steps plus single_robot_timesteps_per_step per step of
# its shortest path (paper: 16,000 for every robot)
single_robot_timesteps: 16000
single_robot_timesteps_per_step: 1000  # more env steps per step of the robot's shortest path
# stage 1's exploring starts: the share of training episodes that start on a random free cell no
# farther from the goal than the robot's start (greedy rollouts always start from its start)
single_robot_exploring_starts: 0.9
joint_timesteps: 30000           # stage 3's budget per attempt for a pair in a small area (it grows with the area)
early_stopping:
  check_freq: 400                # greedy rollout every 400 env steps
  patience: 2                    # stop once the path has not improved for 2 checks
