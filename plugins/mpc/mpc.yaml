# The MPC plugin's parameters (paper section V; values from the paper and the public
# avoid-mpc configuration, see ../shared/DESIGN.md). Compiled into the plugin; a
# schedule's `params:` and `--set mpc.key=value` overlay them. Units are in the names.

# ---- horizon -------------------------------------------------------------------------
horizon_s: 1.0               # T (paper: 1.0 s)
dt_s: 0.033                  # MPC step (paper: 0.033 s); N = round(T / dt) = 30
rk4_substeps: 1              # RK4 sub-steps per MPC step
# The yaw response the MPC plans with (first-order, 1/s). The point-mass model's own value
# (models/params/point_mass.yaml, 6.0, "not in the paper") is slower than a flight
# controller's attitude loop; planning with a slower yaw than the vehicle has makes the
# yaw command lead too much and the closed loop oscillate (in a simulated forest flight
# the yaw spins and the camera loses the trees ahead). 16.7 = 1 / 0.06 s, the
# attitude lag of models/quadrotor.
yaw_tau_inv_per_s: 16.7
# The sent yaw command leads the vehicle's yaw by at most this (rad). The plan's first yaw
# command leads by ~2.3x the heading error (the attitude lag is fast); beyond pi the wrapped
# command makes the vehicle's attitude loop, which turns the shortest way, turn the OTHER
# way (a 140 deg detour side switch spins the vehicle to fly backwards, camera to the
# rear). Not in the paper (its headings change slowly).
yaw_command_max_lead_rad: 1.5
input_block_steps: 1         # move blocking: this many consecutive stages share one a_cmd (1 = paper: every stage free)

# ---- task ----------------------------------------------------------------------------
goal_m: [10.0, 0.0, 1.0]     # used when the `goal` port is unconnected and no scene file is set
speed_mps: 2.0               # desired speed (shared param speed_mps overrides; paper: 2..12)
vehicle_radius_m: 0.1        # shared param vehicle_radius_m overrides
safe_distance_m: 0.15        # d_s (paper 0.15; the reference config deploys 0.2)

# ---- waypoints and obstacle queries -------------------------------------------------
edge_adjustment: true        # replace waypoints within d_s + radius of an obstacle by the nearest edge point
nearest_count: 3             # M nearest obstacle points per stage (paper: 3)
max_rounds: 3                # solve / re-query rounds per control step (re-solve while the nearest points change)
# Ipopt iterations per step over all rounds (0: none beyond max_iter per round). A budget
# of 16 cuts the p99 of a step in front of a wall by a quarter, and flies canopy seed 1003
# at 10 m/s (noisy) into a branch (docs/mpc.md "Tried and not kept").
step_iterations_max: 0
requery_tolerance_m: 0.05    # a re-query "changes" a stage when a new point is this much closer than the old ones

# ---- cost (every weight multiplies a squared error; frames in the comments) -----------
# Waypoint following, in the heading frame of the line toward the goal (forward, lateral, vertical).
waypoint_position_weight: [0.0, 10.0, 50.0]
waypoint_yaw_weight: 100.0
waypoint_velocity_weight: [0.0, 1.0, 1.0]
waypoint_accel_weight: [0.0, 1.0, 1.0]    # around hover (0, 0, g)
# Terminal: the last waypoint (world axes; x and y weights are equal so the frame does not matter).
goal_position_weight: [50.0, 50.0, 100.0]
goal_yaw_weight: 100.0
goal_velocity_weight: [1.0, 1.0, 1.0]     # toward desired speed along the goal direction
# Input smoothness around hover: (a_cmd_x, a_cmd_y, a_cmd_z, yaw_cmd); yaw_cmd around the reference yaw.
input_weight: [0.3, 0.3, 0.5, 1.0]
# Collision: lambda * sum_i sqrt((v . n_i)^2 + eps^2) * softplus(beta (r_q - |p - o_i|)),
# n_i the unit vector from the vehicle to obstacle point i; eps smooths |v . n| at its kink.
collision_weight: 1.2                      # lambda (paper)
collision_beta_per_m: 32.0                 # beta (paper)
repulsion_radius_m: 1.0                    # r_q (paper 1.0; the reference config deploys 0.5, see docs/mpc.md)
collision_speed_smoothing_mps: 0.5         # eps: smooths |v . n|; also a floor, so a vehicle at rest is still repelled

# ---- input bounds (specific thrust INCLUDING gravity: hover = (0, 0, 9.81)) ---------
accel_xy_max_mps2: 10.0      # |a_xy| <= 10 (reference)
accel_z_min_mps2: 5.0        # a_z >= 5 (reference)
accel_z_max_mps2: 15.0       # a_z <= 15 (reference)
# false: the box |a_x|, |a_y| <= max in the NLP and the sent command clamped to the disc;
# true: also the disc a_x^2 + a_y^2 <= max^2 as N inequality constraints (~2x the
# iterations and time, docs/mpc.md).
exact_xy_bound: false
# The most forward acceleration (along the heading, beyond the drag feed-forward) a sent
# command asks for while the vehicle moves forward. The camera is body-fixed: accelerating
# forward at a tilts it down by atan(a / g), and past its vertical half field of view
# (36.9 deg at 640 x 480, fy 320) the level view ahead is gone; at 10 m/s^2 (45 deg) a
# branch at the vehicle's height is not in the image. 4.6 = g tan 25 deg keeps the horizon
# 12 deg inside the image. >= accel_xy_max_mps2 switches it off (the reference).
accel_forward_max_mps2: 4.6

# ---- fallback brake: a = -kp v - kd (a - g e_z) + g e_z, clamped to the bounds ----------
# The reference's kp = 0.3 1/s decelerates 0.3 v (a 15 m stopping distance from 4.5 m/s):
# the vehicle drifts into the trunk it brakes for (docs/mpc.md). 2.5 1/s asks for the
# 10 m/s^2 bound above 4 m/s: from 12 m/s it stops in ~10 m, inside the 20 m depth range.
brake_kp_per_s: 2.5          # reference: 0.3
brake_kd: 0.3                # reference: 0.3

# ---- detour heading (not in the paper; docs/mpc.md "Detour heading") -------------------
# The waypoints run from the vehicle toward the goal. When that corridor is blocked (an
# obstacle point closer than detour_clearance_m to the line within the lookahead), they
# run along the nearest free heading instead (goal heading +- k * step, up to max), and the
# detour keeps its side (left/right) unless the other side needs a smaller deviation by
# more than the switch penalty: no more swinging side to side in front of a trunk, and no
# hovering in the local minimum where the repulsion balances the goal pull.
detour_enabled: true
detour_lookahead_s: 1.0           # corridor length = max(detour_min_lookahead_m, speed * this) (s)
detour_min_lookahead_m: 5.0       # (m)
# corridor half-width: min distance to obstacle points (m). 0.6 passes every gt/noisy cell
# at 3..12 m/s but lets the vehicle into a 1.3 m gap at 2 m/s where the repulsion (r_q 1.0)
# holds it until the timeout; 0.8 passes all of 2..12 (docs/mpc.md).
detour_clearance_m: 0.8
detour_step_rad: 0.0873           # candidate heading spacing (rad; 5 deg)
detour_max_rad: 1.22              # largest deviation from the goal heading (rad; 70 deg)
detour_switch_penalty_rad: 0.35   # hysteresis: the other side must be this much closer to the goal heading (rad; 20 deg)
detour_sample_m: 0.2              # spacing of the corridor test points along a heading (m)
# 3-D detour: after detour_pitch_blocked_steps steps in a row without any free horizontal
# heading up to detour_max_rad (a beam or a wall across the course, close ahead), the
# cheapest free climb or descent (pitch k * step up to max, with a heading offset as above;
# cost |pitch| + |offset|, climbing first at equal cost) whose corridor ends within
# escape_altitude_min_m .. escape_altitude_max_m (and the scene bounds' top - 0.5 m); the
# choice is held while nothing is free. Not sooner: the camera sees little above and below
# the line, so climbing corridors look free of what was seen (with "free heading deviates
# more than 10 deg" as the trigger, 4 of 7 reference forest flights changed; with 6 steps
# s2_v5_stereo did, with 15 none). 0 = horizontal only.
detour_pitch_step_rad: 0.1745     # (rad; 10 deg)
detour_pitch_max_rad: 0.785       # (rad; 45 deg: over a beam 1.5 m ahead)
detour_pitch_blocked_steps: 15    # (MPC steps; 0.5 s at 30 Hz)

# ---- rotor drag feed-forward (not in the paper's MPC; docs/mpc.md "Drag feed-forward") ---
# The condensed NLP needs the drag-free (affine) model; the plant has rotor drag
# R D R^T v, so without this the vehicle settles at ~0.7 x the desired speed. The command sent is the
# plan's first input plus this drag estimate (body-frame D, 1/s, the plant's values in
# models/params/quadrotor.yaml), and the measured thrust minus it is what the plan starts
# from, so the model the plan uses sees a drag-free vehicle. [0, 0, 0] = off.
drag_compensation_per_s: [0.35, 0.35, 0.10]
# ---- staleness (not in the paper): inputs older than this, measured from their capture /
# stamp time to the job's release, are not planned from; the MPC brakes (counted, warned).
# Under the shipped LET timing a snapshot is 8 ms old (camera release -> MPC release) and
# up to ~41 ms when perception skips a frame; the 200 Hz estimate at most ~5 ms old.
max_snapshot_age_s: 0.1      # 3 camera frames at 30 Hz
max_state_age_s: 0.05        # 10 estimate periods at 200 Hz
warning_interval_s: 1.0      # rate limit of the fallback warning (also limited by Diagnostics)

# ---- Ipopt ---------------------------------------------------------------------------
ipopt:
  max_iter: 10               # paper: 10
  tol: 1.0e-4                # Ipopt scaled NLP error; 1e-6 takes 29 % more iterations for the same flight (docs/mpc.md)
  acceptable_tol: 1.0e-3     # Ipopt acceptable_tol: stop at this error after acceptable_iter iterations
  mu_strategy: monotone      # monotone | adaptive
  mu_init: 1.0e-3            # barrier start when warm-started (cold starts use 0.1)
  warm_start: true           # shifted previous solution, primal AND dual
  warm_start_duals: true     # false: primal only (as the reference does), for comparison
  warm_start_bound_push: 1.0e-6       # Ipopt: how far a warm start is pushed inside the bounds
  warm_start_mult_bound_push: 1.0e-6  # Ipopt: the same for the bound multipliers
  # The KKT solver: ma27 (Kestrel's dense solver) or mumps. ma27 is a Cholesky, or a
  # Bunch-Kaufman L D L^T when indefinite, behind the HSL MA27 interface Ipopt loads at run
  # time (not HSL's code; plugins/mpc/dense_ma27.hpp): the KKT matrix is 90 x 90 and dense,
  # and MUMPS' sparse bookkeeping on it was ~85 % of a step. mumps: MUMPS with the mumps_*
  # options below (docs/mpc.md "KKT solver").
  linear_solver: ma27
  mumps_mem_percent: 5       # MUMPS workspace increase on a pivot shortfall
  mumps_pivot_order: 5       # 0 AMD, 2 AMF, 3 SCOTCH, 4 PORD, 5 METIS, 6 QAMD, 7 auto
  mumps_scaling: 0           # 0: no scaling (the reference scaling 77 costs time on this tiny dense KKT)
  print_level: 0             # Ipopt console output (0 silent .. 12)
  mumps_permuting_scaling: 0 # 0: no maximum-transversal permutation/scaling (measured, docs/mpc.md)
  min_refinement_steps: 0    # iterative refinement only when the residual asks for it
  max_refinement_steps: 10   # iterative refinement steps at most
  reoptimize: true           # ReOptimizeTNLP after the first solve (same structure, reuses setup)
  # With reoptimize: Ipopt's warm_start_same_structure on the re-solves, so MUMPS keeps its
  # analysis from the first solve instead of redoing it per solve (docs/mpc.md). NOT the
  # same answers: MUMPS' analysis also uses the matrix values (its MC64 scaling/permutation),
  # so re-using the first one changes rounding; 56 of the 300 protocol flights differ in
  # their last digits (same outcomes) for ~1 % less flight CPU. Off: flights as in docs/results.md.
  same_structure: false
  # Ipopt 3.11 times every phase with getrusage() system calls (~12 % of the solve time in
  # bench_mpc) and has no option to stop it; false makes its CpuTime()/SysTime() read 0
  # (plugins/mpc/mpc_planner.cpp). Only its timing statistics and max_cpu_time use them.
  cpu_timers: false
# ---- stuck state and escape (not in the paper; docs/mpc.md "Stuck state and escape") ----
# No progress toward the goal (distance not below the best by escape_progress_min_m) for
# escape_stuck_window_s -> back off along the flown path, then try the cheapest untried
# sidestep / height change with a straight run toward the goal; after escape_max_attempts
# the run ends "no_passage" (exit 1). Engages only when stuck: other flights are unchanged.
escape_enabled: true
escape_stuck_window_s: 3.0        # (s)
escape_progress_min_m: 1.0        # (m)
# Path length flown back past the best point (m). 4: in a U pocket the best point is at
# its back wall, and 2 m back (then 4, 8, 16) every way is still inside it; from 4 m (then
# 8, 16) one round of dropped ways less (dead_end at 7 m/s, noisy, sweep seeds 1-3: 24 of
# 30 reached against 18 of 30 with 2 m, docs/results.md).
escape_backoff_m: 4.0
escape_backoff_timeout_s: 3.0     # (s)
# Backing off, the MPC's target runs this far of flown path (breadcrumbs every 0.5 m) ahead
# of the breadcrumb nearest the vehicle, not straight across to the back-off point: the
# camera stays on the goal, so what lies off the path behind the vehicle may not be in the
# map (wall seed 1009 at 5 m/s: a straight 10.6 m back-off cut across to a post). Round a
# 90 deg corner the vehicle cuts lookahead / (2 sqrt 2) off the path (0.53 m).
escape_backoff_lookahead_m: 1.5   # (m)
# Backing off, a way with |sidestep| + |height change| <= this seen free is taken at once,
# not only at the back-off's end: a back-off retracing a slide along a wall passes, close
# up and in view, the window the slide passed (noisy wall seed 1001 at 5 m/s: 1.3 m in
# front of it at 9 s and again at 15 s; the back-off ended 4 m beside it). 1.5 m: after a
# 3-D detour's climb the slide and its back-off run above the window (noisy wall seed 1003
# at 5 m/s passed it at 3.2 m height; 1 m does not reach down to it), while a 2 m climb
# next to the wall runs above what the camera sees of it (36.9 deg half field of view:
# +-1.5 m at 2 m; gt wall seeds 1000, 1001, 1003, 1005, 1007 at 5 m/s took one). 0: off.
escape_backoff_way_max_m: 1.5     # (m)
# ... from this far (straight line) from where the back-off began on: where it stopped,
# braking hard next to the wall, the camera sees little of it (wall seed 1008 at 7 m/s:
# a way through the wall 0.9 m away looked free there, and then seven more).
escape_backoff_way_after_m: 2.0   # (m)
escape_attempt_m: 5.0             # straight run toward the goal after the approach point (m)
escape_attempt_timeout_s: 2.0     # slack over the attempt's path at escape speed (s)
escape_speed_mps: 2.0             # approach legs: sidesteps, height changes (m/s)
# Back along the flown path (known free) and on an attempt's straight run (seen free, re-
# tested each step): faster than a sidestep into space the camera saw only at its edge. At
# 2 m/s throughout, dead_end seed 1003 at 5 m/s spent 15.6 s on four back-offs out of a
# 9.3 m pocket and ran out of the escape's 24 s on the 20 m run round it.
escape_backoff_speed_mps: 3.0     # (m/s)
escape_run_speed_mps: 4.0         # (m/s)
escape_max_attempts: 5
escape_clearance_m: 0.45          # corridor half-width of a way (obstacle-point distance, m)
escape_lateral_max_m: 8.0         # largest sidestep (m)
escape_lateral_step_m: 0.4        # (m)
escape_height_step_m: 0.5         # (m)
escape_climb_m: 3.0               # largest climb (m)
escape_altitude_min_m: 0.6        # lowest approach height (m)
escape_altitude_max_m: 5.5        # highest (m); also <= the scene bounds' top - 0.5 m
escape_tried_radius_m: 1.5        # a way whose end lies this close to a tried one's is tried (m)
escape_sample_m: 0.2              # test point spacing along a way (m)
escape_backoff_growth: 2.0        # each further back-off of one escape goes this many times further (out of a pocket)
escape_max_time_s: 24.0           # stuck detection -> "no passage" at the latest (s)
escape_give_up_margin_s: 1.0      # "no passage" this long before the flight's time limit (s)
# Backing off and on the straight run the camera looks at the goal (the keyframes keep the
# wall that stopped the vehicle). An approach leg (the sidestep) more than this off the
# goal direction and longer than the minimum is flown looking along it: looking at the goal
# it runs 90 deg off the camera (half field of view 45 deg) into walls never seen (dead_end
# at 10 m/s, noisy: a 4 m sidestep into the pocket's side wall). While the leg is flown it
# is re-tested against the map each step; seen blocked, the next way is tried.
escape_look_along_rad: 0.6        # (rad; 34 deg)
escape_look_along_min_m: 1.0      # (m)
# On the straight run, its next escape_attempt_m is re-tested each step against this
# clearance (the vehicle radius: the line runs into a point; 0.3 m ended runs through a
# window passed off-centre, wall seeds 1002/1007 at 5 m/s, no_passage): a wall
# across it (the top of a pocket's wall above what the camera saw before climbing) ends the
# attempt at once, and the next way is tried from there. The blocking point of a leg seen
# blocked is remembered: later ways keep their clearance from it.
escape_run_blocked_m: 0.1         # (m; the vehicle radius)
# The MPC's repulsion radius r_q while an attempt (approach leg and straight run) is flown.
# A free way keeps escape_clearance_m from every point; with r_q 1.0 m the wall at 7 m/s
# (scene seed 1000) stopped the vehicle 0.6 m in front of the window on a free line through
# it (the frame 0.65..0.95 m away on four sides), with 0.45 m it flew through. = the
# escape's clearance: the corridor of a free way feels no repulsion; a plan is still braked
# below radius + d_s (0.25 m).
escape_repulsion_radius_m: 0.45   # (m)
# The flight's time limit, as the collision monitor derives it (its timeout_factor and
# timeout_margin_s: keep them equal): |goal - start| / speed_mps * factor + margin.
escape_flight_limit_factor: 3.0
escape_flight_limit_margin_s: 10.0  # (s)
