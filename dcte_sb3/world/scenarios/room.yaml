# MovingAI benchmark map room-32-32-4 (64 rooms of 3x3 cells joined by doors) with the first six
# agents of its scenario file room-32-32-4-even-1.scen; attribution in movingai/README.md.
name: room
cell_size_m: 2.0
map_file: movingai/room-32-32-4.map
scen_file: movingai/room-32-32-4-even-1.scen
num_robots: 6
