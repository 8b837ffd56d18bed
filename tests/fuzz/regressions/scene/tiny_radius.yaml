start: [0, 0, 1]
goal: [20, 0, 1]
obstacles:
  - {type: sphere, center: [10, 0, 1], radius: 1e-300}
