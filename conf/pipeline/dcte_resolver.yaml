# DCTE with stage 3 by inference first: the pretrained joint resolver plans each pair's area
# (dcte_sb3/pretrain, dcte-pretrain), first holding the group to the paths of the partners no other
# group replans, then leaving them out, then with one confirmed robot released where that alone
# gives a plan; fine-tuned on the area where all fail, and only then a joint DQN trains from
# scratch. A round's groups replan one after another (groups_per_batch: 1), each holding to the
# paths the groups before it made: a rollout takes milliseconds, so the round loses little of the
# workers' parallelism, and pairs no longer undo each other's plans in the same round. No joint
# search at solve time: the resolver learned from an exhaustive search's plans of generated maps
# offline (the resolver_pretrained_on_search_plans assist), and the trainings stop as
# dcte_unassisted's do. Chosen on the dense_tuning maps (benchmarks/notes/).
#   dcte-run pipeline=dcte_resolver
defaults:
  - dcte_unassisted
  - override replan/parts/resolver: "on"
  - override replan/parts/resolver_idle_partners: "on"
  - override replan/parts/release: "on"
  - _self_

name: dcte_resolver
groups_per_batch: 1
