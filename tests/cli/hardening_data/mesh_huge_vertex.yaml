# An OBJ vertex of 1e308, scaled by 2 (inf): libccd's doSimplex2 assertion (SIGABRT).
start: [0, 0, 1]
goal: [20, 0, 1]
obstacles:
  - {type: mesh, path: huge_vertex.obj, position: [10, 0, 0], scale: 2}
