// The native reference for web/test/cutters.test.mjs: decode_cutters() (the C++ library,
// fracture/encode_fracture.hpp, default options, as mb_decode_cutters() calls it) on an OBJ mesh,
// written as a binary dump the test compares with the WebAssembly module's cutters bit for bit.
//   cutters_dump MESH.obj OUT.bin [NAME]
// Dump, little-endian: u32 cutter count, then per cutter: u32 element length, element bytes,
// u32 cells, u32 vertex count, u32 triangle count, f64 x,y,z per vertex, u32 3 per triangle.
// Exit 0 ok, 1 usage, 2 unreadable mesh, 3 decode_cutters() failed (status name and message on
// stderr). Built by scripts/test_web.sh into build/wasm-native/ against build/release.
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "meshbits/fracture/encode_fracture.hpp"
#include "testing/simple_obj.hpp"

namespace {

void put_u32(std::vector<uint8_t>& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
}

void put_bytes(std::vector<uint8_t>& out, const void* p, size_t n) {
  const auto* b = static_cast<const uint8_t*>(p);
  out.insert(out.end(), b, b + n);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3 || argc > 4) {
    std::fprintf(stderr, "usage: cutters_dump MESH.obj OUT.bin [NAME]\n");
    return 1;
  }
  meshbits::Mesh mesh;
  std::string why;
  if (!meshbits::testing::read_simple_obj(argv[1], mesh, &why)) {
    std::fprintf(stderr, "cutters_dump: %s\n", why.c_str());
    return 2;
  }
  const meshbits::Result<meshbits::RecipeCutters> r =
      meshbits::decode_cutters(mesh.positions, mesh.triangles, argc == 4 ? argv[3] : "");
  if (!r) {
    std::fprintf(stderr, "cutters_dump: %s: %s\n", meshbits::status_name(r.status()),
                 r.error().message.c_str());
    return 3;
  }
  std::vector<uint8_t> out;
  put_u32(out, static_cast<uint32_t>(r->solids.size()));
  for (size_t i = 0; i < r->solids.size(); ++i) {
    const meshbits::SolidMesh& s = r->solids[i];
    put_u32(out, static_cast<uint32_t>(r->elements[i].size()));
    put_bytes(out, r->elements[i].data(), r->elements[i].size());
    put_u32(out, r->cells[i]);
    put_u32(out, static_cast<uint32_t>(s.vertex_count()));
    put_u32(out, static_cast<uint32_t>(s.triangle_count()));
    put_bytes(out, s.positions.data(), s.positions.size() * sizeof(double));
    put_bytes(out, s.triangles.data(), s.triangles.size() * sizeof(uint32_t));
  }
  std::FILE* f = std::fopen(argv[2], "wb");
  if (!f || std::fwrite(out.data(), 1, out.size(), f) != out.size() || std::fclose(f) != 0) {
    std::fprintf(stderr, "cutters_dump: %s: cannot write\n", argv[2]);
    return 2;
  }
  return 0;
}
