# The `dynamics` task (plugins/dynamics): the simulated vehicle. Reads `command`, integrates
# the quadrotor plant (models/quadrotor; its parameters are the `plant:` map, defaults from
# models/params/quadrotor.yaml, e.g. --set dynamics.plant.latency_s=0.03), writes
# `true_state` every job and `estimate` at estimate_rate_hz. The task's rate (500 Hz in
# executive/examples/forest.yaml) is the integration rate: one job = one task period.
estimate_rate_hz: 200            # paper VI-D: the motion-capture system runs at 200 Hz
noise_enabled: false             # Gaussian estimate noise; also on when shared `noise: stereo`
position_noise_sigma_m: 0.05     # paper VI-C: "zero-mean Gaussian noise with a standard deviation of 0.05 m" on positions
velocity_noise_sigma_mps: 0.0    # the paper perturbs positions only
start_m: [0.0, 0.0, 1.5]         # start position (world ENU) when no scene file is given
start_yaw_rad: 0.0               # start heading when no scene file is given
# Commands outside these bounds are clamped (counted); NaN/inf is rejected and the last
# good command held (counted). The reference bounds (DESIGN.md): |a_xy| <= 10 and
# a_z in [5, 15] m/s^2, gravity included.
max_horizontal_accel_mps2: 10.0
min_vertical_accel_mps2: 5.0
max_vertical_accel_mps2: 15.0
# Command watchdog: a command older than this at a job's release (its stamp t_ns to the
# release) counts as none, and the plant's own failsafe flies instead: brake to a hover,
# a = -failsafe_brake_kp_per_s * v + g e_z (clamped to the bounds above), holding the yaw
# it has. Under the shipped LET timing a 30 Hz MPC command is at most 58 ms old (one
# period plus its 25 ms deadline). (PX4's offboard-loss timeout COM_OF_LOSS_T is the
# vehicle's counterpart.)
max_command_age_s: 0.1
failsafe_brake_kp_per_s: 2.5     # the MPC's brake gain (plugins/mpc/mpc.yaml brake_kp_per_s)
# Schedule-wide shared_params this task takes (see DESIGN.md, "The flight wiring"):
scene_file: ""                   # when set, the start pose is the scene's top-level `start:` / `start_yaw_rad:`
seed: 0                          # the estimate-noise and gust generators derive from it
noise: "none"                    # "none" | "stereo" (stereo turns estimate noise on)
