# An ASCII STL tetrahedron, 1 m, beside the path (tests/cli/hardening.sh).
start: [0, 0, 1]
goal: [20, 0, 1]
obstacles:
  - {type: mesh, path: tetra.stl, position: [10, 5, 0]}
