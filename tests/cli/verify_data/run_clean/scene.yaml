# One post at x = 10 on the way from start to goal (tests/cli/verify.cmake).
name: verify_post
start: [0, 0, 1]
goal: [20, 0, 1]
ground_plane: true
ground_z_m: 0
obstacles:
  - {type: cylinder, center: [10, 0, 2], radius: 0.5, height: 4}
