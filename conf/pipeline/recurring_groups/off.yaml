# @package pipeline
# Each round's groups as split from its conflicts, whatever the rounds before them.
recurring_groups: null
