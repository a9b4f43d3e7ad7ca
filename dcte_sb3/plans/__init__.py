"""The plan types and the exact operations on plans, which every stage and pipeline shares.

- :mod:`.plan`: the small typed values the stages pass to each other (paths, plans,
  conflicts, collision areas, stage reports);
- :mod:`.problem`: :class:`PlanningProblem`, the grid and each robot's start and goal;
- :mod:`.conflicts`: stage 2, space-time conflict detection and clustering;
- :mod:`.splice`: stage 4, splicing replanned segments in, dropping needless waits and loops;
- :mod:`.validate`: the independent plan validator.

Nothing here learns or searches; it depends only on :mod:`dcte_sb3.world`.
"""
