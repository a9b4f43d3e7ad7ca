# @package _global_
# The MAPF ladder on MovingAI room-32-32-4 (32 x 32, 64 rooms of 3 x 3 cells joined by doors): three pipelines x 4 to 64 robots (the first N agents) x its five
# "even" scenario files, 180 s per run. Maps and scenario files are bundled
# (dcte_sb3/world/scenarios/movingai/, attribution there).
#   dcte-run -m +experiment=movingai_room
#   dcte-report runs/experiments/movingai_room/<sweep> --by robots
# benchmarks/ladder.py runs it count by count and stops a pipeline's ladder below 50 % success.
defaults:
  - override /scenario: movingai

time_limit_s: 180
plot: false
progress_bar: false

hydra:
  sweep:
    dir: runs/experiments/movingai_room/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      pipeline: dcte,dcte_unassisted,dcte_prioritized,cbs
      scenario.num_robots: 4,8,16,32,64
      scenario.path: movingai/room-32-32-4-even-1.scen,movingai/room-32-32-4-even-2.scen,movingai/room-32-32-4-even-3.scen,movingai/room-32-32-4-even-4.scen,movingai/room-32-32-4-even-5.scen
      seed: 0
