# @package _global_
# A CI-sized ladder: 8 x 8 random grids, 2 and 3 robots, one instance and seed, every pipeline
# with tiny stage budgets, 30 s per run. It exercises the whole experiment path (sweep,
# time limit, refusal-free ladder, dcte-report figures) in about a minute.
#   dcte-run -m +experiment=smoke
defaults:
  - override /scenario: random

time_limit_s: 30
plot: false
progress_bar: false
n_jobs: 1
scenario:
  size: 8
agent:
  single_robot_timesteps: 6000
  joint_timesteps: 2000

hydra:
  sweep:
    dir: runs/experiments/smoke/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      pipeline: dcte,dcte_unassisted,joint_dqn,cbs
      scenario.num_robots: 2,3
      scenario.instance: 0
      seed: 0
