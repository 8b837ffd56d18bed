# A scene written only to check UZH-FPV indoor_forward_3 against (../shared/data/traj_uzh_fpv):
# no start, no goal (kestrel verify needs neither). The Leica frame's origin is about 0.9 m
# above the hall floor, so the log starts 0.88 m "below" this scene's ground at z = 0 until
# it is moved up with --transform (tests/cli/verify_scenes/verify_scenes.sh).
name: uzh_hall
bounds: {min: [-10, -20, -1], max: [40, 20, 10]}
ground_z_m: 0
