# The default agent: chosen by measurement on paper3's single robots (benchmarks/notes/2026-12-24-experiment-log.md) to
# learn the optimal path reliably and fast on a 2-core machine. Differences from the paper:
model:
  _target_: dcte_sb3.PERDQN
  _partial_: true
  # MlpPolicy on cell indices without the one-hot vectors: 1.6 times the steps per second on
  # room-64-64-8, the same network and values (dcte_sb3/rl/embedding.py, benchmarks/)
  policy: EmbeddingMlpPolicy
  learning_rate: 0.001           # paper 0.01: with Adam and 64 units, 0.01 oscillates
  # paper 0.9: with progress shaping every step's reward already points along a shortest path,
  # and with 0.9 the greedy path grew about one cell per target update (presumably while the
  # values of looping at its end fall); 0.7 took 19 % fewer env steps to stage 1's paths
  # on maze-32-32-2 and 22 % on room-64-64-8, the same costs (benchmarks/). 0.99 was no better.
  gamma: 0.7
  exploration_initial_eps: 1.0   # paper constant 0.1: start fully random, anneal over 10 %
  exploration_final_eps: 0.05
  # of the budget: with progress shaping the greedy policy already heads for the goal, and a
  # long random phase only wanders; 0.3 took 1.7 times as long on room-64-64-8 (benchmarks/)
  exploration_fraction: 0.1
  # paper 200 (SB3 counts env steps over all envs): 400 took 10 % fewer env steps to stage 1's
  # paths on 12 robots x 4 seeds of room-64-64-8 and maze-32-32-2 (benchmarks/)
  target_update_interval: 400
  buffer_size: 20000             # paper 2000: 8 envs fill 2000 in 250 vector steps
  batch_size: 32                 # as the paper
  learning_starts: 200
  train_freq: 4                  # with 8 envs: every 32 transitions...
  gradient_steps: 4              # ...4 gradient steps, one per 8 transitions (1 per 32 failed)
  policy_kwargs:
    net_arch: [64]               # paper 10: a one-hot input of rows*cols needs more units
    # torch's fused CPU Adam: the same update in one kernel, 28 % less time per gradient step
    optimizer_kwargs: {fused: true}
  replay_buffer_kwargs:
    alpha: 0.6
    beta0: 0.4
env:
  # onehot's network input (paper-like relative: 10 of 40 warehouse runs, benchmarks/), stored
  # as one cell index per observation: on 64 x 64 maps one-hot floats filled ~650 MB per buffer
  observation: cell
  reward_shaping: true           # +1 per step closer, -1 per step away (see SingleRobotGridEnv)
  shaping_gamma: 1.0
joint_env:                       # stage 3's joint env, over env above
  # Bumping robots stay in place instead of ending the episode: in a probe on the corridor
  # case this turned 0 of 3 seeds into 3 of 3.
  terminate_on_collision: false
  time_feature: true             # reservations make the right move depend on the clock
  # Each robot sees its surroundings (walls, the other robot, reserved cells) and its goal's
  # direction: on a dense-cluster pair with reservations (benchmarks/) one-hot cells failed
  # 3 seeds of 3, the window solved all three.
  observation: window
  park_at_goal: false            # a robot parked on its goal may step aside to let another pass
joint_model:                     # stage 3's model, over model above
  policy: MlpPolicy              # the window observation is a vector, not cell indices
  gamma: 0.9                     # as the paper: stage 3's windows were measured with it
  exploration_fraction: 0.3      # as measured for stage 3 (benchmarks/stage3_windows.py)
  target_update_interval: 200    # as measured for stage 3
  gradient_steps: 8              # with 8 envs: one gradient step per 4 transitions
  policy_kwargs:
    net_arch: [128]
# over joint_model for stage 3's attempts after a training that learned no plan: twice the
# updates per transition. On maze-32-32-2 at 32 robots such retries solved 18 of 22 against 12
# of 31 with 8 (benchmarks/); the common windows, solved at once, do not pay for them.
joint_retry_model:
  gradient_steps: 16
n_envs: 8                        # batched envs: the per-step cost of SB3's loop is shared
# Stage 1's budget per robot: 16,000 steps plus 1,000 per step of its shortest path (1.5 to 4
# times what the preset needed to a first solved path on MovingAI rooms; paper: 16,000 for all)
single_robot_timesteps: 16000
single_robot_timesteps_per_step: 1000
# Stage 1's exploring starts: 9 of 10 training episodes start on a random free cell no farther
# from the goal than the robot's start (the greedy rollouts from its start). On a long path the
# far cells were otherwise reached only once the near ones were learned: a third to a half of
# the env steps on maze-32-32-2 (benchmarks/).
single_robot_exploring_starts: 0.9
joint_timesteps: 30000
early_stopping:
  check_freq: 400                # greedy rollout every 400 env steps
  patience: 2                    # stop once the path has not improved for 2 checks
