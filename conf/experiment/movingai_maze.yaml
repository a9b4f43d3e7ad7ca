# @package _global_
# The MAPF ladder on MovingAI maze-32-32-2 (32 x 32, corridors two cells wide): three pipelines x 4 to 64 robots (the first N agents) x its five
# "even" scenario files, 180 s per run. Maps and scenario files are bundled
# (dcte_sb3/world/scenarios/movingai/, attribution there).
#   dcte-run -m +experiment=movingai_maze
#   dcte-report runs/experiments/movingai_maze/<sweep> --by robots
# benchmarks/ladder.py runs it count by count and stops a pipeline's ladder below 50 % success.
defaults:
  - override /scenario: movingai

time_limit_s: 180
plot: false
progress_bar: false

hydra:
  sweep:
    dir: runs/experiments/movingai_maze/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      pipeline: dcte,dcte_unassisted,dcte_prioritized,cbs
      scenario.num_robots: 4,8,16,32,64
      scenario.path: movingai/maze-32-32-2-even-1.scen,movingai/maze-32-32-2-even-2.scen,movingai/maze-32-32-2-even-3.scen,movingai/maze-32-32-2-even-4.scen,movingai/maze-32-32-2-even-5.scen
      seed: 0
