speed_mps: 1
speed_mps: 2
