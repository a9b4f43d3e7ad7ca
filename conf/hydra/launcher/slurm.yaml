# @package hydra.launcher
# Sweeps on a SLURM cluster through hydra-submitit-launcher (pip install -e '.[slurm]'):
#   dcte-run -m hydra/launcher=slurm hydra.launcher.partition=<yours> seed=0,1,2,3,4
# One job per run; each job seeds itself and sets one torch thread, and stage 1 uses n_jobs
# worker processes, so ask for that many CPUs. Not exercised in CI (no cluster there).
defaults:
  - submitit_slurm

timeout_min: 60           # a job's wall-clock limit in minutes
cpus_per_task: ${n_jobs}  # CPUs per job: one per local worker
mem_gb: 8                 # memory per job
nodes: 1                  # nodes per job: a run uses one machine
tasks_per_node: 1         # one dcte-run per job
partition: null           # the SLURM partition (null: the cluster's default)
array_parallelism: 64     # jobs of the sweep's array that run at once
