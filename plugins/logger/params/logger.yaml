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

# points.bin (docs/file-formats.md, "Run folder"): per obstacle map (perception frame) the
# frame's obstacle points (at most 64 x 48; the map's keyframes are earlier frames, in
# earlier records) and the map's edge points, each evenly decimated to at most this many
# points per frame (0: none of that kind). 512 + 512: ~2.6 MB per 10 s of flight.
points_max_obstacle: 512    # points per frame
points_max_edge: 512        # points per frame
# Write every n-th obstacle map (1 = every perception frame, 30 Hz; 0 = no points.bin).
points_every_n: 1
# Frames buffered (preallocated) between two writer passes; beyond that a frame is dropped
# and counted (dropped_point_frames).
points_ring_frames: 16
# depth.bin: every n-th depth image (0 = none; 10 = 3 Hz with the 30 Hz camera), every
# depth_stride_px-th pixel of every depth_stride_px-th row (2: 640x480 -> 320x240), in
# millimetres. `kestrel export RUN --format mcap --depth-images` exports them.
depth_every_n: 0
depth_stride_px: 2          # pixels
# Largest written image (after the stride), in pixels: the size of each preallocated
# slot; a larger image is skipped and counted (depth_frames_too_large).
depth_max_pixels: 307200    # pixels (640 x 480)
depth_ring_frames: 4        # images buffered between two writer passes (as points_ring_frames)
