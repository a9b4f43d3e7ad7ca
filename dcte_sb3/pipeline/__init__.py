"""The orchestration: pipelines that run the stages in order.

- :mod:`.base`: :class:`Pipeline`, execution (stage 5), the new-obstacle loop (stage 6) and
  validation, for every pipeline (DCTE and the baselines);
- :mod:`.dcte`: the DCTE strategy, stages 1 to 4 in rounds; it names no stage-3
  implementation;
- :mod:`.recurring`: :class:`RecurringGroups`, a part of the rounds that grows a pair that
  comes back within a few rounds with the robots it went round with (``recurring_groups``).

The layers below: :mod:`dcte_sb3.stages` (what each stage does), :mod:`dcte_sb3.runtime`
(where it runs), :mod:`dcte_sb3.search` and :mod:`dcte_sb3.plans` (exact operations).
"""
