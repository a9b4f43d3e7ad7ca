# The DCTE strategy. Swap a stage from the command line, e.g.
#   dcte-run pipeline/plan_individually=astar pipeline/replan=prioritized
defaults:
  - plan_individually: per_dqn
  - replan: joint_dqn

_target_: dcte_sb3.pipeline.dcte.DCTEPipeline
name: dcte
max_rounds: 20         # rounds of conflict detection -> joint replanning -> splicing
                       # (stage 3 takes a cluster pair by pair, so dense ones need rounds)
max_event_replans: 5   # times new obstacles may send the robots back to stage 1
