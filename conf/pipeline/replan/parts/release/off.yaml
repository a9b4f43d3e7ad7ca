# @package pipeline.replan
# A pair that the resolver plans only with a confirmed robot left out keeps looking (fine-tuning,
# training) with every confirmed path held to.
release_blockers: false
