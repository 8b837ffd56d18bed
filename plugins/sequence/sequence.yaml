# The `sequence` player (plugins/sequence/sequence_player.hpp): plays a recorded depth + pose
# sequence into a schedule for `kestrel replay` (docs/replay.md). Units in the names.
source: ""                 # the sequence: a TUM RGB-D or 7-Scenes folder, a run folder, a .bag
layout: auto               # auto | tum | 7scenes | run | bag
max_difference_s: 0.02     # TUM association: a depth frame takes the pose nearest in time within this (associate.py's default)
max_gap_s: 0.1             # a longer gap between frames or poses is warned about (3 frames at 30 Hz)
frame_rate_hz: 30.0        # 7-Scenes has no timestamps: frame i is at i / this (Kinect v1)
intrinsics_px: []          # [fx, fy, cx, cy]: overrides the dataset's camera (empty: the dataset's)
# The camera on the body (p_body = R p_camera + t). The default: the optical axis along body
# x (forward), camera x = -body y, camera y = -body z: a forward-looking camera. TUM and
# 7-Scenes give the camera's pose; the body pose is that pose with this mount undone.
rotation_body_from_camera: [0, 0, 1, -1, 0, 0, 0, -1, 0]   # row-major 3x3
translation_body_from_camera_m: [0.0, 0.0, 0.0]
# The planner takes world z as up. TUM's mocap world has z up; KinectFusion's (7-Scenes) is
# the first camera's (y down): [-90, 0, 0] turns it z up. Applied to every pose (degrees,
# roll-pitch-yaw about the world x, y, z).
world_rotation_rpy_deg: [0.0, 0.0, 0.0]
# The goal the open-loop MPC flies to: goal_m when given (world, after world_rotation),
# else goal_distance_m ahead of the first frame's camera along its optical axis levelled
# (its horizontal part, at the camera's height).
goal_m: []
goal_distance_m: 5.0
end_after_s: 0.1           # the run ends this long after the last frame (outcome sequence_end, exit 0)
image_pool_size: 8         # depth images in flight (the channel holds up to 3, perception 1)
# Bags (layout bag): the topics.
depth_topic: /camera/depth/image_rect_raw
camera_info_topic: /camera/depth/camera_info
pose_topic: /mavros/local_position/odom
max_sequence_mb: 4000      # all depth images are read at configure(); more is refused (MB)
