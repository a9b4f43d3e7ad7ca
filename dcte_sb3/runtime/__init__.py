"""Where and how stage work runs: the run-time layer the stages are handed.

- :mod:`.context`: :class:`RunContext`, what a run hands every stage (agent config, seed,
  workers, run directory, cache, deadline, stage 3's trainer);
- :mod:`.workers`: local workers (a process pool) and the worker protocol;
- :mod:`.ray_workers`: the same protocol on a pool of warm Ray actors (``workers=ray``);
- :mod:`.ahead`: train-ahead, a fork that trains the next attempt on a spare worker;
- :mod:`.cache`: finished stage outputs, found again by their inputs' digest.
"""
