# @package pipeline
# A pair that was a group in returns of the last within_rounds rounds is replanned with the
# robots that shared a group with either of its robots since then, up to max_robots (5**3 joint
# actions for three): three robots that undo each other's pairs round after round need one joint
# plan (dcte_sb3/pipeline/recurring.py). The resolver plans pairs only, so a grown group trains.
recurring_groups:
  _target_: dcte_sb3.pipeline.recurring.RecurringGroups
  max_robots: 3          # robots a grown group holds at most
  within_rounds: 4       # rounds back a group counts as come back
  returns: 2             # times in those rounds the pair must have been a group
