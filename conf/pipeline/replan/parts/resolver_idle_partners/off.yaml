# @package pipeline.replan
# The resolver's rollouts leave every conflict partner out of the confirmed paths.
resolver_holds_idle_partners: false
