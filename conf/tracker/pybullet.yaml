# Stage 5 on a physical model: Agilex LIMO robots in pybullet (DIRECT mode, 1/240 s steps) track
# the plan in lockstep, stop when a new obstacle blocks a robot's way (stage 6), and write
# track.json (and track.gif with gif=true) into the run directory.
#   dcte-run tracker=pybullet scenario=paper3_blocked tracker.gif=true
_target_: dcte_sb3.tracker.PybulletTracker
controller:
  _target_: dcte_sb3.tracker.WaypointController
  speed_mps: 0.5           # cruise speed; the paper drove LIMO at 0.02 m/s, its top speed is 1 m/s
  max_omega: 1.5           # rad/s
  turn_in_place_rad: 0.15  # heading error above which the robot turns on the spot
control_hz: 60             # (v, omega) command rate; must divide the 240 Hz physics rate
solver_iterations: 10
position_tolerance_m: 0.1  # how close to a cell centre finishes a step
step_timeout_factor: 3.0   # a step fails after this many times its nominal duration
gif: false
gif_fps: 2.0               # frames per simulated second; the GIF plays at 4x
output_dir: ${hydra:runtime.output_dir}
