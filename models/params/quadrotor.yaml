# The simulated plant (models/quadrotor): the vehicle the MPC flies in simulation. It is
# deliberately NOT the MPC's point-mass model (models/params/point_mass.yaml): thrust is
# along the body z axis with limits, the attitude lags the command, rotors add drag and
# the command arrives late. Units are in the names. Overridable per run with
#   --set dynamics.plant.<key>=<value>
mass_kg: 0.73                   # paper VI-D: the real platform weighs 0.73 kg. Informational: the model is per unit mass (specific thrust)
gravity_mps2: 9.81             # standard gravity
thrust_to_weight: 2.9           # paper VI-D: gravity-to-maximum-thrust ratio 0.35 -> 1 / 0.35 = 2.86, rounded as in DESIGN.md
min_thrust_to_weight: 0.05      # assumed: idling motors keep a small floor of thrust (never zero, never negative)
tau_attitude_s: 0.06            # assumed, issue 3 range 50-80 ms: attitude loop of a small racing-class quadrotor (Betaflight angle mode)
tau_thrust_s: 0.03              # assumed: motor + ESC spin-up of 3-5 inch props, 20-40 ms
tilt_max_rad: 1.047             # 60 deg: what the flight controller allows; above the 45.5 deg a |a_xy| = 10 command needs at hover thrust
drag_per_s: [0.35, 0.35, 0.10]  # linear rotor drag D = diag(dx, dy, dz), body frame, per unit mass; assumed, the order of the
                                # coefficients identified for small quadrotors (Faessler et al., RA-L 2018, ~0.3-0.6 1/s horizontally)
latency_s: 0.02                 # issue 3: flight computer -> FCU link and FCU loop delay, applied to every command
substep_s: 0.002                # RK4 sub-step (500 Hz): 15x below the fastest lag (30 ms); CVODE test: error < 1e-6
wind_enabled: false             # the paper's simulations fly in still air
wind_mean_mps: [0.0, 0.0, 0.0]  # steady wind, world frame (used when wind_enabled)
gust_sigma_mps: 0.5             # gusts: per-axis Ornstein-Uhlenbeck process, stationary std. deviation (assumed light breeze)
gust_tau_s: 2.0                 # gust correlation time (assumed)
