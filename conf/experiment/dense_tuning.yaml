# @package _global_
# The dense tuning set: random 20 x 20 maps with 20 % obstacles (scenario=random_dense), like the
# dense20 ladder's but other maps (instances 100 to 104), 64 robots, one seed, 180 s a run. The
# stage-3 parts for dense maps (the resolver's idle partners and released robots, batches of
# groups) were chosen on these; dense20 (instances 0 to 9) stays the evaluation set.
#   dcte-run -m +experiment=dense_tuning
#   python benchmarks/ladder.py dense_tuning --counts 64 --pipelines dcte_resolver
defaults:
  - override /scenario: random_dense

time_limit_s: 180
plot: false
progress_bar: false

hydra:
  sweep:
    dir: runs/experiments/dense_tuning/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      pipeline: dcte_resolver,dcte_prioritized
      scenario.num_robots: 64
      scenario.instance: range(100,105)
      seed: 0
