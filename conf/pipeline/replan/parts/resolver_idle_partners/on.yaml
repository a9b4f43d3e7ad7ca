# @package pipeline.replan
# On each area the resolver's rollout first holds the group to the paths of its conflict partners
# that no other group replans this round (those of earlier batches among them); where that gives
# no valid plan they are left out as before. Needs parts/resolver=on; no search.
resolver_holds_idle_partners: true
