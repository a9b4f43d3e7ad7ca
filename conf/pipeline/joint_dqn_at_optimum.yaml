# The joint DQN baseline under search-assisted DCTE's stop rule: its training also stops once its
# greedy plan costs the whole problem's optimum, which CBS finds before it trains. Labelled
# joint_dqn+search. Only where the whole problem's search is feasible (paper3, a few robots).
#   dcte-run pipeline=joint_dqn_at_optimum
defaults:
  - joint_dqn
  - _self_

stop_at_optimum: true
