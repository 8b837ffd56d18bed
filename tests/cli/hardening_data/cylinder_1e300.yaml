# A cylinder centre at z = 1e300: FCL's tree build faulted (SIGSEGV) in verify and run.
start: [0, 0, 1]
goal: [20, 0, 1]
obstacles:
  - {type: cylinder, center: [10, 0, 1e300], radius: 0.5, height: 4}
