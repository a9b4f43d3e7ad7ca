"""Offline training of what runs load pretrained, above the stages that use it (issue 42).

* :mod:`~dcte_sb3.pretrain.windows`: stage-3 windows from generated maps, with the exact
  search's plans as the teacher (offline only);
* :mod:`~dcte_sb3.pretrain.resolver`: the joint resolver's DQfD pretraining on those plans and
  DAgger rounds, and its greedy rollouts;
* :mod:`~dcte_sb3.pretrain.training`: the whole training ``dcte-pretrain`` runs, from its
  config (:class:`~dcte_sb3.pretrain.training.ResolverTraining`).

The resolver's model and file are :mod:`dcte_sb3.rl.resolver`'s (stage 3 loads it, and the
stages may not import this layer); stage 3's ``resolver`` part tries it first.
"""
