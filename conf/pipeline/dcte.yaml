# The DCTE strategy, with stage 3's joint search at solve time (labelled dcte+search; without it:
# pipeline=dcte_unassisted). Swap a stage from the command line, e.g.
#   dcte-run pipeline/plan_individually=astar pipeline/replan=prioritized
# The measurements behind the defaults: benchmarks/notes/2026-12-24-experiment-log.md.
defaults:
  - plan_individually: per_dqn
  - replan: joint_dqn
  - recurring_groups: "off"

_target_: dcte_sb3.pipeline.dcte.DCTEPipeline
name: dcte
# Rounds of conflict detection -> joint replanning -> splicing. A run that needs more fails; one
# that needs fewer is the same with any bound.
max_rounds: 30
# Robots replanned jointly at most: each round splits a cluster into disjoint groups of this
# size from its conflicts in time order, replanned side by side (5**max_robots joint actions).
max_robots: 2
max_event_replans: 5   # times new obstacles may send the robots back to stage 1
# A round's groups replan in batches of this many, side by side; each batch's plans are spliced
# in before the next batch replans, which then holds to them (null: all groups of a round at once).
groups_per_batch: null
