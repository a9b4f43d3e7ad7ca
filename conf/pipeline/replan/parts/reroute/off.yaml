# @package pipeline.replan
# The area only: no ways round resting robots.
reroute_around_rest: false
reroute_more_partners: 1
reroute_steps_per_partner: 4
