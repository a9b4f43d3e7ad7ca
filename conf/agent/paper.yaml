# The DQN settings the DCTE paper states, kept as close to the text as SB3 allows.
# Where the paper is silent, SB3's default stays (optimizer Adam, Huber loss, grad clipping 10).
model:
  _target_: dcte_sb3.PERDQN
  _partial_: true
  policy: MlpPolicy
  learning_rate: 0.01            # paper: learning rate 0.01
  gamma: 0.9                     # paper: reward decay 0.9
  # paper: e-greedy 0.9, i.e. greedy with probability 0.9 throughout: a constant rate of 0.1
  exploration_initial_eps: 0.1
  exploration_final_eps: 0.1
  exploration_fraction: 0.1      # share of the budget over which exploration anneals (constant here)
  target_update_interval: 200    # paper: target network replaced every 200 iterations
  buffer_size: 2000              # paper: memory size 2000
  batch_size: 32                 # paper: batch size 32
  learning_starts: 200
  train_freq: 1                  # one learning iteration per step
  gradient_steps: 1
  policy_kwargs:
    net_arch: [10]               # paper: one hidden layer of 10 neurons
  replay_buffer_kwargs:          # prioritized replay with Schaul et al.'s proportional defaults
    alpha: 0.6                   # how much priorities count (0: uniform replay)
    beta0: 0.4                   # importance-sampling exponent at the start, annealed to 1
env:
  observation: relative          # the paper's kind of input: position relative to the goal
  reward_shaping: false          # the paper's rewards only: +1 goal, 0 move, -1 collision or start
joint_env: {}                    # the joint env as the paper: collisions end episodes
joint_model: {}                  # the same 10-neuron network for the joint DQN
n_envs: 1
single_robot_timesteps: 16000    # paper: 16 000 training steps, for every robot
single_robot_timesteps_per_step: 0  # none per step of the shortest path: the same budget for all
joint_timesteps: 16000           # paper: 16 000 training steps for the joint replanning
early_stopping:
  check_freq: 500
  patience: null                 # the paper trains the full budget
