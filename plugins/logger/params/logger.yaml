# logger: writes the run folder while the run goes (docs/file-formats.md, "Run folder").
# Every value here is a default; a schedule's `params:` for the logger task overrides it.

# Write every n-th true_state sample to trajectory.csv (1 = every plant step, 500 Hz).
# `kestrel verify` sweeps a capsule between consecutive rows, so keep this at 1 for flights.
trajectory_every_n: 1
# Write every n-th predicted horizon to horizons.csv (30 at a 30 Hz MPC = one per second).
horizon_every_n: 30
# Records each stream's lock-free ring holds between two writer passes; beyond that a
# record is dropped and counted (reported as dropped_* in summary.json).
trajectory_ring_capacity: 16384
command_ring_capacity: 4096
horizon_ring_capacity: 256
# How long the background writer sleeps between passes (drain the rings, append, flush),
# in wall-clock milliseconds. A killed run loses at most the records of one pass.
writer_period_ms: 5
# Solve times kept for the median / p99 in the report (one per MPC status).
max_solve_time_samples: 200000
# Direction of "forward" speed when no scene is shared; with a scene (shared
# `scene_file`), forward is the unit vector from the scene's start to its goal.
forward_direction: [1.0, 0.0, 0.0]
# Shared (schedule-wide `shared_params:`): the scene, for the start -> goal direction.
scene_file: ""
