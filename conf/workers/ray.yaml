# Stage work on a pool of warm Ray actors (pip install 'dcte_sb3[ray]'): dcte-run workers=ray [workers.address=auto]
# The same seed gives the same paths as workers=local. See dcte_sb3/runtime/ray_workers.py.
_target_: dcte_sb3.runtime.ray_workers.RayWorkers
address: null          # null or local: start a local Ray; auto: join this machine's cluster; <head>:6379; ray://<head>:10001
num_cpus_per_task: 1   # CPUs Ray reserves per actor (each runs one torch thread): one actor per that many CPUs
num_cpus: null         # CPUs of a local Ray (null: all); ignored when joining a cluster
max_in_flight: null    # most jobs at once, the pool's largest size (null: as many as the cluster's CPUs hold)
worker_niceness: null   # nice value of a local Ray's actors, 0 to 19 (null: Ray's 15); a cluster's nodes set their own
