# radius twice on one obstacle ("radius: 1, radius: -1" passed, the first winning).
start: [0, 0, 1]
goal: [20, 0, 1]
obstacles:
  - {type: sphere, center: [10, 0, 2], radius: 1, radius: -1}
