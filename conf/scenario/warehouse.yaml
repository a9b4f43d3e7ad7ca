# The bundled scenario 'warehouse' (dcte_sb3/world/scenarios/warehouse.yaml). Set path to any YAML or
# MovingAI .scen file instead: dcte-run scenario.path=my_case.yaml (num_robots for .scen files).
_target_: dcte_sb3.world.load_scenario
path: warehouse
num_robots: null
