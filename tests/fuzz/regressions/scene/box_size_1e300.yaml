start: [0, 0, 1]
goal: [20, 0, 1]
obstacles:
  - {type: box, center: [5, 0, 0], size: [1e300, 1, 1]}
