# Bounds nowhere near any of the real logs: a track wholly outside them is refused.
name: far_away
bounds: {min: [100, 100, 0], max: [110, 110, 5]}
