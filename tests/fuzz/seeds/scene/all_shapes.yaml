name: all
start: [0, 0, 1]
goal: [20, 0, 1]
bounds: {min: [-5, -5, -1], max: [25, 5, 5]}
ground_plane: true
obstacles:
  - {type: cylinder, center: [5, 1, 1], radius: 0.3, height: 2, axis: [0, 0, 1]}
  - {type: box, center: [8, -1, 1], size: [1, 1, 2], yaw_rad: 0.3}
  - {type: sphere, center: [12, 0, 2], radius: 0.5}
  - {type: capsule, a: [15, 0, 0], b: [15, 0, 3], radius: 0.2, name: pole}
