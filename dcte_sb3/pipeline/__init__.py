"""The orchestration: pipelines that run the stages in order.

- :mod:`.base`: :class:`Pipeline`, execution (stage 5), the new-obstacle loop (stage 6) and
  validation, for every pipeline (DCTE and the baselines);
- :mod:`.dcte`: the DCTE strategy, stages 1 to 4 in rounds; it names no stage-3
  implementation.

The layers below: :mod:`dcte_sb3.stages` (what each stage does), :mod:`dcte_sb3.runtime`
(where it runs), :mod:`dcte_sb3.search` and :mod:`dcte_sb3.plans` (exact operations).
"""
