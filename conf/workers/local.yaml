# Stage work (stage 1's robots, stage 3's groups of a round) in forked processes on this machine.
_target_: dcte_sb3.runtime.workers.LocalWorkers
n_jobs: ${n_jobs}
# While a stage-3 attempt trains and another worker has no job, the group's next attempt trains
# on it, ahead, presuming that this one learns no plan: the same plans as attempts in turn (Linux;
# no effect elsewhere). false: each attempt waits for the one before it.
train_ahead: true
