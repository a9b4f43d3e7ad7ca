# @package _global_
# The paper's comparison on the three-robot case, 20 seeds, each DCTE beside the joint DQN under
# the same stop rule: DCTE with its joint search (dcte+search) and the joint DQN stopped at CBS's
# optimum (joint_dqn+search); unassisted DCTE and the plain joint DQN, both stopping on a plateau
# or their budget; and CBS, the optimum.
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
      pipeline: dcte,joint_dqn_at_optimum,dcte_unassisted,joint_dqn,cbs
      seed: range(20)
