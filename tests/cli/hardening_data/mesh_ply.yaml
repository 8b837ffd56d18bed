# A mesh assimp must never see (see tests/cli/hardening.sh).
start: [0, 0, 1]
goal: [20, 0, 1]
obstacles:
  - {type: mesh, path: ply_cut.ply, position: [10, 0, 0]}
