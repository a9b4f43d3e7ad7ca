"""The DCTE pipeline, stage by stage.

======================  ======================================================================
module                  stage
======================  ======================================================================
``individual``          1. each robot plans alone (PERDQN, or A*)
``conflicts``           2. central space-time conflict detection and clustering
``replan``              3. joint replanning in collision areas (joint PERDQN, or space-time A*)
``splice``              4. splicing the new segments in, dropping needless waits and loops
``execute``             5. executing the plan (the grid executor; the tracker plugs in here)
``base``                5 and 6: execution, the new-obstacle loop and validation for every pipeline
``dcte``                the DCTE strategy over stages 1 to 4
``validate``            the independent plan validator
``plan``, ``problem``   the small typed values the stages pass to each other
======================  ======================================================================
"""
