start: [1e20, 0, 1]
goal: [20, 0, 1]
obstacles:
  - {type: sphere, center: [10, 0, 0], radius: 1}
