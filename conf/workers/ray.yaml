# Stage work as Ray tasks (pip install 'dcte_sb3[ray]'): dcte-run workers=ray [workers.address=auto]
# The same seed gives the same paths as workers=local. See dcte_sb3/runtime/ray_workers.py.
_target_: dcte_sb3.runtime.ray_workers.RayWorkers
address: null          # null or local: start a local Ray; auto: join this machine's cluster; <head>:6379; ray://<head>:10001
num_cpus_per_task: 1   # CPUs Ray reserves per task (each task runs one torch thread)
num_cpus: null         # CPUs of a local Ray (null: all); ignored when joining a cluster
max_in_flight: null    # tasks submitted at once (null: all, and Ray queues what it cannot run yet)
