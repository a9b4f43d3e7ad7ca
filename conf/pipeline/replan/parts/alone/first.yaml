# @package pipeline.replan
# [search] As alone=on, and a robot alone also trains first where the search finds its plan as
# cheap as the group's (alone_first).
alone_attempts: 1
alone_first: true
alone_first_max_steps: 7
