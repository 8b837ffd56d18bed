#pragma once
// The mesh formats Kestrel accepts (OBJ, STL ASCII and binary), checked by our own strict
// reader before assimp sees a byte: assimp's importers crash or hang on malformed input
// (an OFF face that never comes aborts, a PLY cut in its header loops, garbage after an
// OBJ vertex faults), so only files that pass these checks are handed to it, from memory
// (it cannot open a material or any other file beside the mesh).
#include <string>

namespace kestrel::models {

enum class MeshFormat { kObj, kStlAscii, kStlBinary };

// The largest |coordinate| accepted in a mesh file before placement (assimp reads floats;
// placement then bounds the world vertices by kMaxCoordinateM).
constexpr double kMaxMeshFileCoordinate = 1e30;

// Checks `bytes` (the whole file `path`, for messages) as the format its extension names
// (.obj, .stl, any case); throws ConfigError "path:LINE: what" for anything else: another
// extension, an unknown OBJ statement, a face index outside the vertices declared so far,
// a non-finite or huge number, a binary STL whose size does not match its triangle count,
// a cut ASCII STL. Returns the format found.
MeshFormat check_mesh_file(const std::string& bytes, const std::string& path);

}  // namespace kestrel::models
