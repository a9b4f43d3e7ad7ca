# The DCTE strategy. Swap a stage from the command line, e.g.
#   dcte-run pipeline/plan_individually=astar pipeline/replan=prioritized
defaults:
  - plan_individually: per_dqn
  - replan: joint_dqn

_target_: dcte_sb3.pipeline.dcte.DCTEPipeline
name: dcte
# Rounds of conflict detection -> joint replanning -> splicing. A run that needs more fails; one
# that needs fewer is the same with any bound. At 20, maze-32-32-2 at 32 robots ran out of rounds
# at 139 to 178 s of its 180 (pairs that come back round after round); with 30 seed 1's even-4
# solved in 23 rounds (benchmarks/).
max_rounds: 30
# Robots replanned jointly at most: each round splits a cluster into disjoint groups of this
# size from its conflicts in time order, replanned side by side. Pairs learn reliably where
# four robots (625 joint actions) did not (benchmarks/); dense clusters then need rounds.
max_robots: 2
max_event_replans: 5   # times new obstacles may send the robots back to stage 1
# A round's groups replan in batches of this many, side by side; each batch's plans are spliced
# in before the next batch replans, which then holds to them (null: all groups of a round at once).
groups_per_batch: null
