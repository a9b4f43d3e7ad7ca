# paper3 with a new obstacle: at t = 3 a box drops onto [6, 4], on robot 1's way down column 4
# (it would pass there at t = 6). The robots stop, robot 1 replans from where it stands, and
# execution resumes (stage 6 of DCTE).
name: paper3_blocked
cell_size_m: 2.0
map: |
  ..........
  .@@....@..
  .@@....@@.
  ..........
  ..........
  .@@...@@..
  ......@@..
  ..........
  ..@@.....@
  ..........
robots:
  - {start: [0, 4], goal: [9, 4]}
  - {start: [7, 0], goal: [7, 9]}
  - {start: [4, 0], goal: [4, 9]}
events:
  - {t: 3, block: [[6, 4]]}
