# A 16x16 warehouse: four bands of shelves (two racks each) with one-cell aisles between them,
# a wider central aisle at columns 7-8, and a depot along the bottom. Six robots leave the depot
# for picking spots in the aisles and two cross from the top corners to the depot, so paths meet
# in the narrow aisles and the central one.
name: warehouse
cell_size_m: 2.0
map: |
  ................
  ................
  .@@@@@@..@@@@@@.
  .@@@@@@..@@@@@@.
  ................
  .@@@@@@..@@@@@@.
  .@@@@@@..@@@@@@.
  ................
  .@@@@@@..@@@@@@.
  .@@@@@@..@@@@@@.
  ................
  .@@@@@@..@@@@@@.
  .@@@@@@..@@@@@@.
  ................
  ................
  ................
robots:
  - {start: [15, 0], goal: [4, 5]}
  - {start: [15, 3], goal: [7, 12]}
  - {start: [15, 6], goal: [1, 2]}
  - {start: [15, 9], goal: [10, 3]}
  - {start: [15, 12], goal: [4, 10]}
  - {start: [15, 15], goal: [7, 2]}
  - {start: [0, 0], goal: [13, 14]}
  - {start: [0, 15], goal: [13, 1]}
