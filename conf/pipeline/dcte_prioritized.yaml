# DCTE with the classical stage 3 (prioritized planning by space-time A*) in place of the joint
# DQN: the learned stage 1, then conflicts resolved without learning. Reported as
# dcte[replan=prioritized]; the same as pipeline=dcte pipeline/replan=prioritized.
defaults:
  - dcte
  - override replan: prioritized
