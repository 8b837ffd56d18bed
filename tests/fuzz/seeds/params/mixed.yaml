rate: 1.5
count: 3
name: x
flag: true
vec: [1, 2, 3]
weights: {a: 1, b: 2}
