"""Offline training of what runs load pretrained, above the stages that use it (issue 42).

* :mod:`~dcte_sb3.pretrain.windows`: stage-3 windows from generated maps, with the exact
  search's plans as the teacher (offline only);
* :mod:`~dcte_sb3.pretrain.resolver`: the joint resolver's DQfD pretraining on those plans and
  DAgger rounds, and its greedy rollouts.

Not yet a part of stage 3: the resolver is measured on fresh windows
(``benchmarks/notes/2026-12-25-pretrained-resolver.md``) before a run loads it.
"""
