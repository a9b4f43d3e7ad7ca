"""What DCTE is compared with: ``joint_dqn`` (a plain joint-action PERDQN over all robots, the
paper's reference) and ``cbs`` (Conflict-Based Search, optimal; its low level is in
:mod:`dcte_sb3.search.constrained_astar`)."""
