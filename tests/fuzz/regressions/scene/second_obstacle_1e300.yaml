start: [0, 0, 1]
goal: [20, 0, 1]
obstacles:
  - {type: cylinder, center: [10, 0, 2], radius: 0.5, height: 4}
  - {type: sphere, center: [1e300, 0, 0], radius: 1}
