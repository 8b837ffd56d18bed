count: 1e10
rate: 1e400
vec: [1e308, 1e308, 1e308]
