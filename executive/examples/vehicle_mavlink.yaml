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
# (the depth-source contract, docs/vehicle.md).
#
# Frame (33 ms): camera renders at 0 (deadline 6 ms), perception builds the KD-trees from
# it (offset 6, deadline 6), the MPC plans (offset 12, deadline 21), so frame -> command
# is one frame as in forest.yaml. The link runs at 200 Hz (its step takes microseconds):
# the newest vehicle state every 5 ms, the MPC's command sent once per command (30 Hz),
# brake setpoints every 5 ms when a safety check fails. State in -> setpoint out is then
# the state's wait for the MPC's release (<= 5 ms + 1), the MPC's deadline (21 ms) and
# the wait for the link's next release (<= 5 ms).
#
# Workers on the N100's 4 cores: 0 the link (and the dispatcher), 1 camera + perception,
# 2 the MPC, 3 the monitors and the logger. SCHED_FIFO 80 and mlockall when the process
# may (`setcap cap_sys_nice,cap_ipc_lock+ep kestrel`, or root); without the privilege the
# run warns once and goes on.
name: vehicle_mavlink
clock: real
workers: 4
realtime: {fifo_priority: 80, mlockall: true, cpu_affinity: [0, 1, 2, 3], dispatcher_cpu: 0}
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
    rate_hz: 200
    deadline_ms: 1
    priority: 10
    worker: 0
    params: {}            # plugins/mavlink/mavlink.yaml: transport, ports, output mode, safety
  - name: camera
    plugin: camera
    rate_hz: 30
    offset_ms: 0
    deadline_ms: 6
    priority: 5
    worker: 1
    params: {}
  - name: perception
    plugin: perception
    rate_hz: 30
    offset_ms: 6
    deadline_ms: 6
    priority: 5
    worker: 1
    params: {}
  - name: mpc
    plugin: mpc
    rate_hz: 30
    offset_ms: 12
    deadline_ms: 21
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
