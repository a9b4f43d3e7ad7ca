# The tuned preset with QR-DQN (sb3-contrib) in place of DQN, on the same prioritized replay:
#   dcte-run agent=qrdqn
# Each action's return is learnt as 25 quantiles instead of one mean; benchmarks/notes/2026-12-24-experiment-log.md
# compares it with PERDQN on stage 1 and stage 3.
defaults:
  - tuned
  - _self_

model:
  _target_: dcte_sb3.PERQRDQN
  policy: MlpPolicy              # sb3-contrib's QR-DQN policies have no cell embedding
  policy_kwargs:
    n_quantiles: 25              # quantiles of the return distribution each Q-value is made of
