# dcte-run: the DCTE pipeline on a scenario. Override anything from the command line, e.g.
#   dcte-run scenario=corridor agent=paper seed=3
#   dcte-run scenario.path=my_map.yaml pipeline/plan_individually=astar
#   dcte-run -m seed=0,1,2,3,4
defaults:
  - scenario: paper3
  - agent: tuned
  - pipeline: dcte
  - tracker: grid
  - workers: local
  - _self_

seed: 0                # seeds every training, env and worker of the run: the same seed, the same plans
n_jobs: 2              # local worker processes for stages 1 and 3 (one torch thread each)
progress_bar: true     # SB3's progress bar for each training (stage 1 only when n_jobs is 1)
plot: true             # write plan.png
time_limit_s: null     # wall-clock budget of the whole run in seconds; past it the run stops
                       # at the next safe point with "timed_out": true and exit status 1
optimum_time_limit_s: 10  # CBS time for result.json's optimal_sum_of_costs (0: skip)
resume: null           # a run directory to continue, e.g. dcte-run resume=runs/paper3/dcte/<run>:
                       # its own config is used and its finished stages are read from its cache/

hydra:
  job:
    chdir: false
    config:
      override_dirname:
        exclude_keys: [scenario.path, experiment, +experiment]
  run:
    dir: ${dcte.run_dir:${resume},runs/${dcte.scenario_dir:${scenario}}/${pipeline.name}/${now:%Y-%m-%d_%H-%M-%S-%f}_seed${seed}}
  # a resumed run keeps the original .hydra/ snapshot and writes its own under .hydra/resume/
  output_subdir: ${dcte.hydra_subdir:${resume}}
  callbacks:
    # a sweep exits with its worst job's status, also when jobs ran in other processes
    sweep_exit_status:
      _target_: dcte_sb3.cli.status.SweepExitStatus
  sweep:
    dir: runs/multirun/${now:%Y-%m-%d_%H-%M-%S-%f}
    # the scenario by its name, and group overrides' slashes as dots: slashes would nest directories
    subdir: ${hydra.job.num}_${dcte.scenario_dir:${scenario}}_${dcte.dir_name:${hydra.job.override_dirname}}
