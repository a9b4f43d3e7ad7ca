# The bundled scenario 'paper3' (dcte_sb3/world/scenarios/paper3.yaml). Set path to any YAML or
# MovingAI .scen file instead: dcte-run scenario.path=my_case.yaml (num_robots for .scen files).
_target_: dcte_sb3.world.load_scenario
path: paper3
num_robots: null
