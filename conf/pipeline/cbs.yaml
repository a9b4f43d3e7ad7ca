# Conflict-Based Search (Sharon et al., 2015): optimal sum of costs, within a time limit.
_target_: dcte_sb3.baselines.cbs.CBSPipeline
name: cbs
time_limit_s: null     # null: all the run's time_limit_s leaves (30 s in a run without one)
max_nodes: 200000
max_event_replans: 5
