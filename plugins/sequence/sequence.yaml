# The `sequence` player (plugins/sequence/sequence_player.hpp): plays a recorded depth + pose
# sequence into a schedule for `kestrel replay` (docs/replay.md). Units in the names.
source: ""                 # the sequence: a TUM RGB-D or 7-Scenes folder, a run folder, a .bag
layout: auto               # auto | tum | 7scenes | run | bag
max_difference_s: 0.02     # TUM association: a depth frame takes the pose nearest in time within this (associate.py's default)
max_gap_s: 0.1             # a longer gap between frames or poses is warned about (3 frames at 30 Hz)
frame_rate_hz: 30.0        # 7-Scenes has no timestamps: frame i is at i / this (Kinect v1)
intrinsics_px: []          # [fx, fy, cx, cy]: overrides the dataset's camera (empty: the dataset's)
# The camera on the body (p_body = R p_camera + t). TUM and 7-Scenes give the camera's pose;
# the body pose is that pose with this mount undone.
rotation_body_from_camera: [0, 0, 1, -1, 0, 0, 0, -1, 0]   # row-major 3x3; default: optical axis along body x (a forward camera), camera x = -body y, camera y = -body z
translation_body_from_camera_m: [0.0, 0.0, 0.0]           # the camera's optical centre in the body frame
world_rotation_rpy_deg: [0.0, 0.0, 0.0]   # turns the recording's world so z is up (the planner's up): roll, pitch, yaw about world x, y, z; TUM's mocap world is z up, 7-Scenes' (KinectFusion, y down) needs [-90, 0, 0]
goal_m: []                 # [x, y, z] the goal of the open-loop MPC in the (rotated) world; empty: goal_distance_m ahead
goal_distance_m: 5.0       # the default goal: this far ahead of the first frame's camera along its optical axis levelled (its horizontal part, at the camera's height)
end_after_s: 0.1           # the run ends this long after the last frame (outcome sequence_end, exit 0)
image_pool_size: 8         # depth images in flight (the channel holds up to 3, perception 1)
depth_topic: /camera/depth/image_rect_raw       # bags: the depth sensor_msgs/Image (16UC1 / mono16 mm, 32FC1 m)
camera_info_topic: /camera/depth/camera_info    # bags: its sensor_msgs/CameraInfo
pose_topic: /mavros/local_position/odom         # bags: the body pose (PoseStamped, Odometry or TransformStamped)
max_sequence_mb: 4000      # (MB) all depth images are read at configure(); more is refused
