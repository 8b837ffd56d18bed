start: [0, 0, 1]
goal: [20, 0, 1]
obstacles:
  - {type: capsule, a: [0, 0, 0], b: [1e300, 0, 0], radius: 0.5}
