# The `ros` task (plugins/ros): Kestrel as a ROS 1 node beside a depth-camera driver
# (realsense-ros) and MAVROS (docs/ros.md). Units in names. Override in a schedule's
# `params:` or with --set ros.key=value.

node_name: kestrel                 # the ROS node's name (its namespace comes from ROS_NAMESPACE)

# ---- in ----
depth_topic: /camera/depth/image_rect_raw          # sensor_msgs/Image, 16UC1 (mm) or 32FC1 (m)
camera_info_topic: /camera/depth/camera_info       # sensor_msgs/CameraInfo (the intrinsics)
# odometry_source: odometry -> nav_msgs/Odometry on odometry_topic;
#                  pose_twist -> geometry_msgs/PoseStamped + TwistStamped on the two topics
odometry_source: odometry
odometry_topic: /mavros/local_position/odom        # MAVROS: ENU world, twist in the child (body) frame
pose_topic: /mavros/local_position/pose
twist_topic: /mavros/local_position/velocity_local # TwistStamped in the world frame
# Twist of nav_msgs/Odometry is in child_frame_id (REP-105; MAVROS: base_link): rotated to
# world here. Set false when a driver publishes the twist in the world frame.
odometry_twist_in_body: true
# Expected frame ids; a message with another frame id is dropped and counted. Empty: any.
world_frame_id: map                # MAVROS local_position: "map"
body_frame_id: base_link
camera_frame_id: ""                # the depth image's optical frame; empty: any

# The camera mount (body <- camera): rotation_body_from_camera and
# translation_body_from_camera_m at the end of this file; every frame carries it.

# The camera's calibration. Each depth frame carries its CameraInfo's intrinsics to
# perception; a CameraInfo that
# disagrees by more than intrinsics_tolerance_px (or in size) makes the depth frames stale:
# they are dropped and counted, never used with the wrong camera model.
expected_width_px: 640
expected_height_px: 480
expected_fx_px: 320.0
expected_fy_px: 320.0
expected_cx_px: 320.0
expected_cy_px: 240.0
intrinsics_tolerance_px: 0.5
max_image_width_px: 1280           # preallocated image buffers are this big
max_image_height_px: 720
image_buffers: 4                   # depth images in flight between the ROS thread and the task
image_pool_size: 8                 # depth images held downstream (perception, channels)
pose_match_ms: 50                  # a depth frame takes the odometry nearest its stamp, within this

# ---- safety (as on the MAVLink link, plugins/mavlink) ----
odometry_timeout_ms: 100           # odometry older than this: brake
depth_timeout_ms: 200              # no depth frame within this: brake
command_timeout_ms: 100            # no MPC command within this (a silent planner): brake
# End the run (outcome "inputs_silent", exit 0) once odometry, after it started, has been
# silent this long: for replaying bags and the tests. 0: never (on a vehicle: keep braking).
stop_after_silence_s: 0

# ---- out ----
setpoint_topic: /mavros/setpoint_raw/local         # mavros_msgs/PositionTarget (ENU; MAVROS converts to NED)
path_topic: /kestrel/horizon                       # nav_msgs/Path, the MPC's predicted horizon
markers_topic: /kestrel/markers                    # visualization_msgs/MarkerArray
vehicle_radius_m: 0.1              # the vehicle sphere marker (shared vehicle_radius_m replaces it)
max_marker_points: 2000            # obstacle points per MarkerArray (subsampled beyond)
markers_rate_hz: 10                # markers are heavy; the path goes out with every command
publish_queue: 16                  # setpoints waiting for the ROS thread
# A bag of the run's ROS inputs and outputs (what the node takes and publishes), written on
# the ROS thread; `kestrel run ... --record FILE.bag` sets it. Empty: no recording.
record_bag: ""

# The camera mount: body <- camera optical frame (the frame's mount, which perception uses).
# The columns are the camera axes in the body frame (FLU), row-major: camera x = -body y,
# camera y = -body z, camera z (optical axis) = body x (as plugins/camera/camera.yaml).
rotation_body_from_camera: [0, 0, 1,
                            -1, 0, 0,
                            0, -1, 0]
translation_body_from_camera_m: [0.0, 0.0, 0.0]   # mounting offset of the optical centre (m)
