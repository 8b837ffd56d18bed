# Kestrel on the vehicle: a 4-core Intel N100 companion computer wired to a PX4 autopilot
# over MAVLink (docs/vehicle.md). The autopilot flies (its own estimator, position and
# attitude loops); Kestrel sends setpoints and reads the vehicle's state back.
#
# HIL / SITL arrangement: the simulated camera renders the scene file from the state the
# link receives, so a whole flight runs against an autopilot in its own simulator (PX4
# SITL, or the stand-in of tests/plugins/mavlink/vehicle_flight.sh):
#   kestrel run executive/examples/vehicle_mavlink.yaml --scene course.yaml --speed 4 \
#       --clock real
# On the vehicle a camera driver publishing msg::DepthFrame takes the camera task's place
# (the depth-source contract, docs/vehicle.md). Without an autopilot, the link's own
# loopback autopilot flies it in simulated time (the budget of this schedule):
#   kestrel budget executive/examples/vehicle_mavlink.yaml --speed 4 \
#       --set mavlink.transport=loopback
#
# Frame: the link runs at 300 Hz and the 30 Hz frame is exactly 10 link periods
# (period_ms 33.33333 = 10 x 3.333333 ms; rate_hz 30 would be 33 333 333 ns and drift 3 ns a
# frame off the link), so the chain meets the link on its releases:
#   camera renders at 1 ms (deadline 5), perception builds the KD-trees at 6 (deadline
#   4.5); the link job at 10 ms publishes the newest vehicle state, visible at its 0.5 ms
#   deadline; the MPC releases then, at 10.5 ms, and its command becomes visible at its
#   deadline, 33.33333 ms: the instant of the next frame's first link release, which
#   (commits before releases) sends the setpoint in that same job.
# State in -> setpoint out is then the state's age at the 10 ms link release (at most one
# autopilot stream period), 0.5 ms to the MPC's release, the MPC's 22.83 ms, and the I/O
# thread's wake (<= io_poll_ms 1 ms): within one MPC period + 5 ms (docs/vehicle.md).
# The link's step takes microseconds; brake setpoints go out every link period.
#
# Workers on the N100's 4 cores: 0 the link (and the dispatcher), 1 camera + perception,
# 2 the MPC, 3 the monitors and the logger. SCHED_FIFO priorities deadline-monotonic (the
# shorter the deadline, the higher), so where workers share a core (fewer cores than
# workers, or other load) the link's 0.5 ms job preempts a 22 ms MPC solve instead of
# waiting behind it: link 90 (dispatcher 91), its I/O thread 89 (it does the sending),
# camera + perception 80, monitors + logger 75, MPC 70. With mlockall, when the process
# may (`setcap cap_sys_nice,cap_ipc_lock+ep kestrel`, or root); without the privilege the
# run warns once and goes on.
name: vehicle_mavlink
clock: real
workers: 4
realtime:
  worker_priorities: [90, 80, 70, 75]
  mlockall: true
  cpu_affinity: [0, 1, 2, 3]
  dispatcher_cpu: 0
duration_s: 60
shared_params:
  scene_file: ""          # set by --scene (the HIL scene the camera renders)
  speed_mps: 4.0          # desired speed
  seed: 1
  noise: none
  vehicle_radius_m: 0.1
tasks:
  - name: mavlink
    plugin: mavlink
    period_ms: 3.333333   # 300 Hz: 3 333 333 ns
    deadline_ms: 0.5
    priority: 10
    worker: 0
    params:               # plugins/mavlink/mavlink.yaml: transport, ports, output mode, safety
      io_fifo_priority: 89
  - name: camera
    plugin: camera
    period_ms: 33.33333   # 30 Hz frame = 10 link periods exactly
    offset_ms: 1
    deadline_ms: 5
    priority: 5
    worker: 1
    params: {}
  - name: perception
    plugin: perception
    period_ms: 33.33333
    offset_ms: 6
    deadline_ms: 4.5
    priority: 5
    worker: 1
    params: {}
  - name: mpc
    plugin: mpc
    period_ms: 33.33333
    offset_ms: 10.5
    deadline_ms: 22.83333  # ends at 33.33333 ms: the next frame's first link release
    priority: 5
    worker: 2
    params: {}
  # On the vehicle the monitor is the flight's referee only in HIL (the scene is known);
  # it ends the run at the goal (`reached`) or on a contact.
  - name: collision_monitor
    plugin: collision_monitor
    rate_hz: 100
    priority: 1
    worker: 3
    params: {}
  - name: logger
    plugin: logger
    rate_hz: 100
    priority: 0
    worker: 3
    params: {}
channels:
  - {from: mavlink.state, to: camera.state, kind: latest}
  - {from: mavlink.state, to: mpc.state, kind: latest}
  - {from: mavlink.state, to: collision_monitor.state, kind: fifo, capacity: 16}
  - {from: mavlink.state, to: logger.true_state, kind: fifo, capacity: 64}
  - {from: camera.depth, to: perception.depth, kind: latest}
  - {from: camera.depth, to: mavlink.depth, kind: latest}
  - {from: perception.obstacles, to: mpc.obstacles, kind: latest}
  - {from: mpc.command, to: mavlink.command, kind: latest}
  - {from: mpc.horizon, to: mavlink.horizon, kind: latest}
  - {from: mpc.command, to: logger.command, kind: fifo, capacity: 8}
  - {from: mpc.status, to: logger.status, kind: fifo, capacity: 8}
  - {from: mpc.horizon, to: logger.horizon, kind: fifo, capacity: 8}
