# @package hydra.launcher
# Sweeps on a SLURM cluster through hydra-submitit-launcher (pip install -e '.[slurm]'):
#   dcte-run -m hydra/launcher=slurm hydra.launcher.partition=<yours> seed=0,1,2,3,4
# One job per run; each job seeds itself and sets one torch thread, and stage 1 uses n_jobs
# worker processes, so ask for that many CPUs. Not exercised in CI (no cluster there).
defaults:
  - submitit_slurm

timeout_min: 60
cpus_per_task: ${n_jobs}
mem_gb: 8
nodes: 1
tasks_per_node: 1
partition: null
array_parallelism: 64
