# @package _global_
# A held-out suite: 32 x 32 random grids with 20 % obstacles (dcte_sb3.world.random_grid), five
# instances, the first N robots of each. No default of any stage was chosen on these maps: keep
# it so, and never tune on them. The same four pipelines and time limit as the MovingAI ladders.
#   dcte-run -m +experiment=heldout_random32 scenario.num_robots=16
#   python benchmarks/ladder.py heldout_random32 --counts 16 32
defaults:
  - override /scenario: random

time_limit_s: 180
plot: false
progress_bar: false
scenario:
  size: 32
  density: 0.2

hydra:
  sweep:
    dir: runs/experiments/heldout_random32/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      pipeline: dcte,dcte_unassisted,dcte_prioritized,cbs
      scenario.num_robots: 16
      scenario.instance: range(5)
      seed: 0
