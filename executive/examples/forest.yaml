# The default flight: the paper's 30 Hz perception -> MPC loop over a simulated quadrotor
# in a procedural forest (docs/flight.md). Run it with
#   kestrel run executive/examples/forest.yaml --forest-seed 1 --speed 7
# (--scene FILE flies a given scene; --noise stereo adds depth and position noise).
#
# Timing (logical execution time): camera renders at the frame's start (deadline 4 ms: the
# simulated render's p99 is ~3 ms, ~3.3 ms with stereo noise), perception builds the
# KD-trees from that frame (offset 4 ms, deadline 4 ms), the MPC plans from them (offset
# 8 ms, deadline 25 ms), so frame -> command takes one 33 ms frame like the paper's real
# system. The plant runs at 500 Hz and samples the newest command.
name: forest
clock: sim          # lockstep simulated time: faster than real time and bit-reproducible
workers: 1
# Worker layout for `--workers 2` (real clock on a 2-core machine; under sim the layout
# changes nothing, LET makes the outputs independent of which worker ran a job):
#   worker 0: the 500 Hz plant loop (dynamics, collision monitor, logger), microseconds
#             per job, so the 2 ms deadlines never wait behind a solve;
#   worker 1: the 30 Hz frame chain camera -> perception -> MPC. Their LET windows
#             (0-4, 4-8, 8-33 ms of each frame) do not overlap, so one thread runs them
#             back to back without delaying any of them.
# Real clock only: SCHED_FIFO priorities per worker (the dispatcher runs one above the
# highest), the plant loop's worker above the frame chain's (its 2 ms deadlines preempt a
# solve wherever the two threads meet on a core: other load, fewer free cores), and
# mlockall so no page of the process is faulted in (or out) during the flight. Without
# CAP_SYS_NICE / an rtprio limit (CAP_IPC_LOCK / a memlock limit) the run says so once and
# goes on. Left unpinned: the kernel's real-time balancing puts a woken worker on whichever
# core runs lower-priority work, where a pinned one could only wait for its own core
# (an interrupt, the dispatcher).
realtime:
  worker_priorities: [80, 70]
  mlockall: true
# A run past these ends "degraded" (exit 1), never "reached": under the real clock a
# miss or a skipped release means the run was not the deterministic one.
limits: {max_deadline_misses: 0, max_skipped_releases: 0, min_job_fraction: 0.9}
# Upper bound of the flight; `kestrel run` with a scene sets it from the course length
# and the speed (the collision monitor's timeout, 3 x length / speed + 10 s, plus 1 s).
duration_s: 60
shared_params:
  scene_file: ""          # set by --scene / --forest-seed
  speed_mps: 7.0          # desired speed (paper: 2..12)
  seed: 1                 # every random generator derives from it
  noise: none             # none | stereo (depth noise + 0.05 m position noise)
  vehicle_radius_m: 0.1   # body sphere (paper: about 0.1 m)
tasks:
  - name: dynamics
    plugin: dynamics
    rate_hz: 500
    priority: 10
    worker: 0
    params: {}
  - name: camera
    plugin: camera
    rate_hz: 30
    offset_ms: 0
    deadline_ms: 4
    priority: 5
    worker: 1
    params: {}
  - name: perception
    plugin: perception
    rate_hz: 30
    offset_ms: 4
    deadline_ms: 4
    priority: 5
    worker: 1
    params: {}
  - name: mpc
    plugin: mpc
    rate_hz: 30
    offset_ms: 8
    deadline_ms: 25
    priority: 5
    worker: 1
    params: {}
  - name: collision_monitor
    plugin: collision_monitor
    rate_hz: 500
    priority: 1
    worker: 0
    params: {}
  # The logger runs at the plant's rate (the wiring table says 50 Hz): at 50 Hz the last
  # plant states before the monitor's stop (up to 18 ms, the contact among them) would
  # still be in the channel when the run ends, and `kestrel verify` would miss the contact
  # the monitor saw. Its step is a few microseconds.
  - name: logger
    plugin: logger
    rate_hz: 500
    priority: 0
    worker: 0
    params: {}
channels:
  - {from: dynamics.true_state, to: camera.state, kind: latest}
  - {from: camera.depth, to: perception.depth, kind: latest}
  - {from: perception.obstacles, to: mpc.obstacles, kind: latest}
  - {from: dynamics.estimate, to: mpc.state, kind: latest}
  - {from: mpc.command, to: dynamics.command, kind: latest}
  - {from: dynamics.true_state, to: collision_monitor.state, kind: fifo, capacity: 16}
  - {from: dynamics.true_state, to: logger.true_state, kind: fifo, capacity: 64}
  - {from: mpc.command, to: logger.command, kind: fifo, capacity: 8}
  - {from: mpc.status, to: logger.status, kind: fifo, capacity: 8}
  - {from: mpc.horizon, to: logger.horizon, kind: fifo, capacity: 8}
  # points.bin (and depth.bin with --set logger.depth_every_n=N): the logger copies what
  # it keeps in its step and drops the handle, so it holds no map or image slot longer
  # than the MPC's and perception's own latest channels do.
  - {from: perception.obstacles, to: logger.obstacles, kind: latest}
  - {from: camera.depth, to: logger.depth, kind: latest}
