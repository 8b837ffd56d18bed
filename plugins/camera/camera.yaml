# Simulated depth camera (plugin "camera"): renders the scene at the vehicle's true pose.
# Defaults: the paper's camera (640 x 480, fx = fy = 320, cx = 320, cy = 240). Units in
# names. Override in a schedule's `params:` or with --set camera.key=value.
# A lower resolution is a choice made here (width_px/height_px and the intrinsics), never
# a silent default.

width_px: 640         # image width (paper: 640)
height_px: 480        # image height (paper: 480)
fx_px: 320.0          # focal length along x (paper: 320)
fy_px: 320.0          # focal length along y (paper: 320)
cx_px: 320.0          # principal point x (paper: 320)
cy_px: 240.0          # principal point y (paper: 240)
# Every depth frame carries these intrinsics and this mount (msg::DepthFrame): perception
# reads them from the frame, so they are set here only.
# body <- camera: the columns are the camera axes in the body frame (FLU), written row-major:
# camera x = -body y, camera y = -body z, camera z (optical axis) = body x.
rotation_body_from_camera: [0, 0, 1,
                            -1, 0, 0,
                            0, -1, 0]
translation_body_from_camera_m: [0.0, 0.0, 0.0]   # mounting offset of the optical centre

min_depth_m: 0.1      # returns nearer than this are missing (0)
max_depth_m: 20.0     # rays end here; nothing hit within it -> +inf (free space seen).
                      # = perception depth_max_m: farther returns are "far" to it anyway
render_ground: true   # draw the scene's ground plane when the scene has one
cylinder_segments: 16 # tessellation: prism sides (error <= r (1/cos(pi/16) - 1) = 1.96 % r)
sphere_rings: 8       # tessellation: pole-to-pole rings of spheres / capsule caps
pool_size: 8          # preallocated images; a frame is skipped (and counted) when all are held

# Noise: none | stereo | dropouts. The schedule-wide shared `noise: stereo` selects stereo.
noise: none
stereo:
  baseline_m: 0.1            # f b = 32 px m at fx = 320
  disparity_sigma_px: 0.1    # SGM-like sub-pixel noise; sigma_z ~= z^2 sigma_d / (f b)
  subpixel_levels: 16        # disparity quantised to 1/16 px
  max_range_m: 20.0          # farther returns are missing
  edge_window_px: 2          # horizontal reach of the depth-edge test (vertical: 1 px)
  edge_threshold_rel: 0.1    # neighbour depth differs by > 10 % -> a depth edge
  edge_dropout_prob: 0.7     # a depth-edge pixel is missing with this probability
dropouts:
  probability: 0.02          # each pixel missing with this probability

# Schedule-wide shared_params this task takes (see DESIGN.md, "The flight wiring"):
scene_file: ""        # required: the scene to render
seed: 0               # noise seed (the camera's stream is derived from it)
