# Two robots swap ends of a one-cell-wide corridor that has a single siding above its middle.
# Their shortest paths run head-on along row 1 (a swap conflict), so one robot must step into
# the siding [0, 5] and wait there while the other passes: a wait or side-step is unavoidable.
name: corridor
cell_size_m: 2.0
map: |
  @@@@@.@@@@@
  ...........
robots:
  - {start: [1, 0], goal: [1, 10]}
  - {start: [1, 10], goal: [1, 0]}
