"""The stages of DCTE and their variants, each a function of a problem and a run context.

- :mod:`.individual`: stage 1, each robot learns its own path (PERDQN), or A*;
- :mod:`.shared_policy`: stage 1 by one goal-conditioned policy per map;
- :mod:`.replan`: stage 3, the robots of a conflict group replan jointly (joint PERDQN), or
  by prioritized space-time A*;
- :mod:`.execute`: stage 5, executing the plan on the grid (the pybullet tracker plugs in here);
- :mod:`.assists`: what a learned stage is told beyond its own experience, on the record.

Stages 2 and 4 are exact operations on plans and live in :mod:`dcte_sb3.plans`.
"""
