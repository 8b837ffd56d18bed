# A scene written only to check EuRoC V1_02 against (../shared/data/traj_euroc): the Vicon
# room's floor at z = 0, a desk, no start or goal.
name: vicon_room
bounds: {min: [-5, -5, -1], max: [5, 5, 4]}
ground_z_m: 0
obstacles:
  - {type: box, center: [4, -4, 0.4], size: [1.2, 0.6, 0.8], name: desk}
