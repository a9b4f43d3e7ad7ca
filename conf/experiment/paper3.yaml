# @package _global_
# The paper's comparison: DCTE against the plain joint DQN (and CBS, the optimum) on the
# three-robot case, 20 seeds.
#   dcte-run -m +experiment=paper3
#   dcte-report runs/experiments/paper3/<sweep>
defaults:
  - override /scenario: paper3

time_limit_s: 300
plot: false
progress_bar: false

hydra:
  sweep:
    dir: runs/experiments/paper3/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      pipeline: dcte,joint_dqn,cbs
      seed: range(20)
