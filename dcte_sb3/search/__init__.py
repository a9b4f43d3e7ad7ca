"""Every exact search of the toolkit, in one place.

- :mod:`.astar`: a single robot's A* on the grid and its space-time A* past reserved paths
  (the classical stage 1 and prioritized stage 3);
- :mod:`.joint_states`: the exhaustive search of a window's joint states (fewest steps,
  lowest sum of costs), which steers the search-assisted stage 3;
- :mod:`.joint_rules`: the joint rules it expands by, and the checks of a given joint plan or
  next step by them;
- :mod:`.constrained_astar`: CBS's low level, a space-time A* under vertex and edge constraints.

Single-robot breadth-first distances live with the grid (:func:`dcte_sb3.world.distance_map`).
"""
