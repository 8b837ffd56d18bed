# Perception (paper section IV): depth image -> Obstacle KD-tree + Edge KD-tree + keyframes.
# Defaults: the paper and its public reference configuration (avoid-mpc). Units in names.
# Every key may be overridden in a schedule's `params:` or with --set perception.key=value.
# The schedule-wide shared_params `speed_mps` replaces speed_mps below when given.

# The camera (intrinsics and mount) is not set here: each depth frame carries the one it
# was taken with (plugins/camera/camera.yaml for the simulated camera).
max_image_width_px: 4096  # widest depth image accepted (scratch rows sized for it); wider: skipped

depth_min_m: 0.1          # nearer is invalid (too close for the sensor)
depth_max_m: 20.0         # farther is free space seen, not an obstacle

downsample_width_px: 64   # paper: 64 x 48
downsample_height_px: 48  # paper: 64 x 48

# Dilation kernel, eq. (1): r = 2 floor(0.5 d_s / (v_f dt) f_pix) + 1, f_pix in
# downsampled pixels: the frame's fx_px * downsample_width_px / its width_px (32 for the
# paper's camera, fx 320 at 640 px).
safe_distance_m: 0.2      # d_s (paper 0.15, reference configuration 0.2)
speed_mps: 5.0            # v_f when shared_params has no speed_mps
mpc_dt_s: 0.033           # MPC step
dilation_kernel_max_px: 15  # clamp: eq. (1) exceeds the 64-px image below ~4 m/s

# Canny on the 8-bit dilated depth (0..254 spans depth_min..depth_max, 255 = nothing seen).
# Thresholds in OpenCV's gradient units (3x3 Sobel, L1): a step of s grey levels gives 4 s.
canny_low: 10
canny_high: 30
edge_min_step_m: 0.5      # an edge point's dilated depth exceeds its nearer neighbour's by this

# Blind: in the central blind_center_fraction of the width and height, the share of cells
# that saw nothing (0, NaN, too near, 65535; "beyond depth_max" counts as seen).
blind_center_fraction: 0.5
blind_unseen_fraction: 0.5   # blind when more than this share of the centre saw nothing

# Multi-frame keyframes (paper IV-2).
keyframes_enabled: true
keyframe_th_dist_m: 0.1
keyframe_th_count: 10
max_keyframes: 100

# Points per leaf of the KD-trees (nanoflann). Not in the paper; it shapes the trees only,
# never the answers: larger leaves build faster, smaller ones search faster
# (docs/perception.md, "Leaf size").
kd_tree_leaf_size: 48

# Snapshots in flight: the MPC holds 1, the channel a couple, perception writes 1.
map_pool_size: 6
