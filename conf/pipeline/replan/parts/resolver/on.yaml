# @package pipeline.replan
# The pretrained joint resolver's greedy plan first on a pair's area, kept where it is valid;
# where it fails, its weights fine-tuned on the area; then the attempt trains from scratch
# (dcte_sb3/stages/replan/parts/resolver.py). It learned offline from an exhaustive search's
# plans on generated maps (dcte-pretrain); nothing searches at solve time.
resolver: shipped        # the package's artefact, or the path of one of dcte-pretrain's
fine_tune_steps: 2000    # env steps of fine-tuning before training from scratch (0: none)
