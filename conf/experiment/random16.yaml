# @package _global_
# The random scaling suite: 16 x 16 grids with 15 % obstacles, 2 to 8 robots, five instances
# (instance i is one map for every robot count) and three seeds, DCTE against the plain joint DQN
# and CBS. The joint DQN refuses more than 5 robots (5**n joint actions): those runs are
# recorded as refused.
#   dcte-run -m +experiment=random16
#   dcte-report runs/experiments/random16/<sweep> --by robots
defaults:
  - override /scenario: random

time_limit_s: 300
plot: false
progress_bar: false

hydra:
  sweep:
    dir: runs/experiments/random16/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      pipeline: dcte,dcte_unassisted,joint_dqn,cbs
      scenario.num_robots: 2,4,6,8
      scenario.instance: 0,1,2,3,4
      seed: 0,1,2
