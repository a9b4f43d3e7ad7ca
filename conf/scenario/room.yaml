# The bundled scenario 'room' (dcte_sb3/world/scenarios/room.yaml). Set path to any YAML or
# MovingAI .scen file instead: dcte-run scenario.path=my_case.yaml (num_robots for .scen files).
_target_: dcte_sb3.world.load_scenario
path: room
num_robots: null
