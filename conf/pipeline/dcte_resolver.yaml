# DCTE with stage 3 by inference first: the pretrained joint resolver plans each pair's area
# (dcte_sb3/pretrain, dcte-pretrain), fine-tuned on the area where its plan fails, and only then
# a joint DQN trains from scratch. No joint search at solve time: the resolver learned from an
# exhaustive search's plans of generated maps offline (the resolver_pretrained_on_search_plans
# assist), and the trainings stop as dcte_unassisted's do.
#   dcte-run pipeline=dcte_resolver
defaults:
  - dcte_unassisted
  - override replan/parts/resolver: "on"
  - _self_

name: dcte_resolver
