# Stage work (stage 1's robots, stage 3's groups of a round) in forked processes on this machine.
_target_: dcte_sb3.pipeline.workers.LocalWorkers
n_jobs: ${n_jobs}
