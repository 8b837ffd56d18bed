# Kestrel on a ROS 1 vehicle (docs/ros.md): depth from a camera driver (realsense-ros:
# sensor_msgs/Image + CameraInfo), odometry from MAVROS (/mavros/local_position/odom, ENU),
# setpoints to MAVROS (/mavros/setpoint_raw/local, mavros_msgs/PositionTarget), the horizon
# and obstacle markers to rviz (plugins/ros/kestrel.rviz). Needs a ROS master:
#   kestrel run executive/examples/vehicle_ros.yaml
#
# Timing (logical execution time, 30 Hz like the paper's camera): the `ros` task hands the
# newest odometry and depth frame to the channels at 1 ms and sends the setpoint of the
# newest command; perception builds the KD-trees at 4 ms, the MPC plans at 8 ms (deadline
# 25 ms), so its command goes out at the next frame's ros job, one 33 ms frame later.
#
# The camera below is the TUM RGB-D Freiburg1 Kinect the loopback tests replay (640 x 480,
# fx 517.3, fy 516.5, cx 318.6, cy 255.3): each frame carries its CameraInfo's intrinsics to
# perception; ros.expected_* is the calibration that CameraInfo must match (a mismatch drops
# the frames, counted, and the vehicle brakes).
name: vehicle_ros
clock: real         # ROS messages arrive in real time
workers: 2
duration_s: 3600
shared_params:
  speed_mps: 2.0          # desired speed
  vehicle_radius_m: 0.1   # body sphere
tasks:
  - name: ros
    plugin: ros
    rate_hz: 30
    offset_ms: 1
    deadline_ms: 3
    priority: 10
    params:
      expected_width_px: 640
      expected_height_px: 480
      expected_fx_px: 517.3
      expected_fy_px: 516.5
      expected_cx_px: 318.6
      expected_cy_px: 255.3
  - name: perception
    plugin: perception
    rate_hz: 30
    offset_ms: 4
    deadline_ms: 4
    priority: 5
    params:
      map_pool_size: 10   # the ros task's markers hold snapshots too (latest channel + its copy)
  - name: mpc
    plugin: mpc
    rate_hz: 30
    offset_ms: 8
    deadline_ms: 25
    priority: 5
    params:
      goal_m: [6.0, 0.0, 1.5]   # world ENU; a real mission sets it per flight (--set mpc.goal_m=...)
channels:
  - {from: ros.depth, to: perception.depth, kind: latest}
  - {from: perception.obstacles, to: mpc.obstacles, kind: latest}
  - {from: perception.obstacles, to: ros.obstacles, kind: latest}
  - {from: ros.state, to: mpc.state, kind: latest}
  - {from: mpc.command, to: ros.command, kind: latest}
  - {from: mpc.horizon, to: ros.horizon, kind: fifo, capacity: 4}
