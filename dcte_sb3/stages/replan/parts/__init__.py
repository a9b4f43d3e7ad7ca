"""Stage 3's parts: each heuristic that shapes an attempt, one module each, with the assist it
records. All but ``rests``, ``resolver`` and ``release`` need the area search (``search_areas``).

- ``blocker``: leave out the robot whose confirmed path blocks the area;
- ``alone``: let one robot of the group replan alone, the others held to their paths;
- ``reroute``: ways round the robots resting on their goals, learned as in stage 1;
- ``idle_partners``: hold the group to the paths of conflict partners no other group replans;
- ``rests``: rewards against stepping off a goal a robot has rested on;
- ``resolver``: the pretrained joint resolver's plan first (its idle partners held to their paths
  first, ``resolver_holds_idle_partners``), then its fine-tuning;
- ``release``: a confirmed robot released where the resolver plans the pair only without it.
"""
