# @package _global_
# The dense ladder: random 20 x 20 maps with 20 % obstacles (scenario=random_dense), 32 and 64
# robots, ten instances, one seed, 180 s a run: DCTE (with the joint search, dcte+search), DCTE
# without it, DCTE with the pretrained resolver (no joint search), DCTE with prioritized
# replanning, and CBS. An evaluation set: no default of any stage was chosen on
# these maps; keep it so.
#   dcte-run -m +experiment=dense20
#   python benchmarks/ladder.py dense20 --counts 32 64
defaults:
  - override /scenario: random_dense

time_limit_s: 180
plot: false
progress_bar: false

hydra:
  sweep:
    dir: runs/experiments/dense20/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      pipeline: dcte,dcte_unassisted,dcte_resolver,dcte_prioritized,cbs
      scenario.num_robots: 32,64
      scenario.instance: range(10)
      seed: 0
