// The mesh reader: our strict OBJ/STL check, then assimp from memory. The same bytes are
// read as .obj, as .stl and as .off (a format we refuse, which must never reach assimp).
#include "models/scene/scene.hpp"
#include "tests/fuzz/fuzz_target.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  for (const char* name : {"fuzz.obj", "fuzz.stl", "fuzz.off"}) {
    kestrel_fuzz_one(data, size, [name](const std::string& bytes) {
      std::vector<Eigen::Vector3d> v;
      std::vector<Eigen::Vector3i> t;
      kestrel::models::read_mesh_bytes(bytes, name, &v, &t);
    });
  }
  return 0;
}
