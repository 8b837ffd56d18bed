# A mesh inside the limit in its file, beyond it after scaling.
start: [0, 0, 1]
goal: [20, 0, 1]
obstacles:
  - {type: mesh, path: far_vertex.obj, position: [10, 0, 0], scale: 20}
