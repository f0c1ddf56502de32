// meshbits (private): declarations shared by the glTF files of src/io, by phase:
//   gltf_uri.cpp        uris, percent coding, base64, JSON numbers
//   gltf_glb.cpp        the GLB container: parse_glb() and the one GLB assembler, assemble_glb()
//   gltf_load.cpp       load_gltf(): JSON pre-pass, tinygltf, the reservoir's POSITION accessors
//   gltf_accessors.cpp  accessor bounds, shared-bytes check, float attribute reads
//   gltf_scene.cpp      triangles of the primitives and instances of the scene graph
//   gltf_save.cpp       byte-preserving save: build_gltf() and save_gltf()
//   gltf_derived.cpp    re-serialised output: save_gltf_with_vertex_colors()
// (fragments: fragments_write.cpp)
// Only gltf_load.cpp, gltf_accessors.cpp and gltf_scene.cpp include tinygltf.
#pragma once

#include <array>
#include <bit>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "internal.hpp"

namespace tinygltf {
class Model;
}

namespace meshbits::detail {

static_assert(std::endian::native == std::endian::little, "glTF I/O assumes a little-endian host");

inline constexpr uint32_t kGlbMagic = 0x46546C67;  // "glTF"
inline constexpr uint32_t kChunkJson = 0x4E4F534A;
inline constexpr uint32_t kChunkBin = 0x004E4942;
inline constexpr int kComponentFloat = 5126;        // TINYGLTF_COMPONENT_TYPE_FLOAT
inline constexpr int kComponentUnsignedInt = 5125;  // TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT

inline uint32_t read_u32(const uint8_t* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

inline void append_u32(std::vector<uint8_t>& out, uint32_t v) {
  uint8_t b[4];
  std::memcpy(b, &v, 4);
  out.insert(out.end(), b, b + 4);
}

inline void pad4(std::vector<uint8_t>& v, uint8_t fill = 0) {
  while (v.size() % 4 != 0) v.push_back(fill);
}

inline void append_floats(std::vector<uint8_t>& out, const float* f, size_t n) {
  const size_t at = out.size();
  out.resize(at + 4 * n);
  if (n) std::memcpy(out.data() + at, f, 4 * n);
}

// "mesh M primitive P", for messages.
inline std::string where(size_t mesh, size_t prim) {
  return "mesh " + std::to_string(mesh) + " primitive " + std::to_string(prim);
}

// glTF primitive modes with triangles.
inline constexpr int kModeTriangles = 4, kModeTriangleStrip = 5, kModeTriangleFan = 6;

// The triangles of a TRIANGLES / TRIANGLE_STRIP / TRIANGLE_FAN primitive of `index_count`
// indices, as element numbers of its attributes: emit(a, b, c) for each, in draw order; strip and
// fan triangles that repeat an element are dropped. The one triangulation of the glTF reader
// (load_triangles() and surface_attributes() both use it, so their triangles match).
template <class IndexAt, class Emit>
void for_each_triangle(int mode, size_t index_count, IndexAt&& index_at, Emit&& emit) {
  if (mode == kModeTriangles) {
    for (size_t i = 0; i + 3 <= index_count; i += 3)
      emit(index_at(i), index_at(i + 1), index_at(i + 2));
  } else if (mode == kModeTriangleStrip) {
    for (size_t i = 0; i + 3 <= index_count; ++i) {
      const uint32_t a = index_at(i), b = index_at(i + 1 + (i % 2)), c = index_at(i + 2 - (i % 2));
      if (a != b && b != c && a != c) emit(a, b, c);
    }
  } else if (mode == kModeTriangleFan && index_count > 0) {
    const uint32_t c = index_at(0);
    for (size_t i = 1; i + 2 <= index_count; ++i) {
      const uint32_t a = index_at(i), b = index_at(i + 1);
      if (a != b && b != c && a != c) emit(a, b, c);
    }
  }
}

// ---- gltf_uri.cpp ----------------------------------------------------------------------------

bool is_data_uri(std::string_view u);
// A URI with a scheme of two or more letters (http:, file:, ...) is not a local relative path.
bool has_scheme(std::string_view u);
// RFC 3986 percent-decoding (invalid escapes are kept literally).
std::string percent_decode(std::string_view u);
// The decoding tinygltf 2.7 applies before asking its file system callbacks (dlib::urldecode:
// '+' is a space). Used only as the key under which tinygltf will ask for a buffer file.
std::string tinygltf_urldecode(const std::string& s);
// Percent-encode a relative path for a uri: only unreserved characters and '/' stay as they are
// ('+' is encoded too, since some readers decode it as a space).
std::string percent_encode_path(const std::string& path);
std::string base64_encode(std::span<const uint8_t> in);
// Shortest decimal that reads back (as float32 or as double) to exactly `f`.
std::string json_number(float f);

// ---- gltf_glb.cpp ----------------------------------------------------------------------------

struct GlbLayout {
  size_t json_begin = 0, json_size = 0;  // JSON chunk payload
  size_t bin_begin = 0, bin_size = 0;    // BIN chunk payload (size 0: none)
  bool has_bin = false;
};

// The chunks of a GLB file, every length checked against the file (kParseError, kUnsupported
// for a version other than 2).
Result<GlbLayout> parse_glb(const std::filesystem::path& path, std::span<const uint8_t> b);

// End of the JSON chunk (its header included) of the GLB held by `g`.
size_t json_chunk_end(const GltfState& g);

// A GLB as pieces to write back to back: `head` (12-byte header, the JSON chunk, the BIN chunk
// header) then `rest` (the BIN payload pieces, its padding, the trailing chunks), which point into
// the caller's bytes (they must outlive the write).
struct GlbPieces {
  std::vector<uint8_t> head;
  std::vector<std::span<const uint8_t>> rest;

  std::vector<std::span<const uint8_t>> pieces() const;
};

// The one GLB writer of meshbits: a version 2 header, the JSON chunk (`json`, padded with spaces
// to a multiple of 4), a BIN chunk when `bin` has any piece (its pieces back to back, padded with
// zeros), then `trailing` as it is (whole chunks of an input file that follow). kUnsupported
// ("the GLB would exceed 4 GiB", no path prefix) when the total does not fit the 32-bit length.
// Cost: one copy of the JSON; the BIN and trailing bytes are not copied.
Result<GlbPieces> assemble_glb(std::span<const uint8_t> json,
                               std::span<const std::span<const uint8_t>> bin,
                               std::span<const uint8_t> trailing);

// ---- gltf_accessors.cpp ----------------------------------------------------------------------

// Where the elements of one accessor live.
struct ElementRange {
  uint32_t buffer = 0;
  size_t offset = 0;  // element 0
  size_t stride = 0;
  size_t count = 0;
};

// Bounds-checked location of an accessor's elements of `elem_size` bytes (accessor must exist).
Result<ElementRange> element_range(const tinygltf::Model& m, int accessor, size_t elem_size,
                                   const std::string& what);

// Empty if writing the reservoir positions (`ranges`, by slot) changes no other data of the file;
// otherwise why not. slot_of_accessor: per accessor, its reservoir slot or -1.
std::string aliasing_refusal(const tinygltf::Model& m, const std::vector<ElementRange>& ranges,
                             const std::vector<int>& slot_of_accessor);

// Up to 4 float components per element of a float or normalized-integer accessor.
Result<std::vector<float>> read_float_accessor(const tinygltf::Model& m, int accessor,
                                               int components, const std::string& what);

const char* component_name(int t);

// ---- the load phases (gltf_load.cpp, gltf_scene.cpp) -----------------------------------------

// What the phases of one load share: the file bytes, the model tinygltf parsed, the state being
// built and the message prefix.
struct GltfLoad {
  const std::vector<uint8_t>& bytes;
  const tinygltf::Model& model;
  GltfState& g;
  std::string prefix;  // file_prefix(path)

  Error parse_error(const std::string& what) const { return {Status::kParseError, prefix + what}; }
  Error unsupported(const std::string& what) const { return {Status::kUnsupported, prefix + what}; }
  // Bytes of buffer i (GLB buffer 0 is read from the file bytes; tinygltf's copy is identical).
  const unsigned char* buffer_data(uint32_t i) const;
};

// Per mesh, per primitive: (first triangle, triangle count) in Mesh::triangles.
using PrimitiveTriangles = std::vector<std::vector<std::pair<uint32_t, uint32_t>>>;

// Triangles of every TRIANGLES / TRIANGLE_STRIP / TRIANGLE_FAN primitive into mesh.triangles
// (when `build`); indices are validated either way.
Result<PrimitiveTriangles> load_triangles(const GltfLoad& load,
                                          const std::vector<int>& slot_of_accessor, bool build,
                                          Mesh& mesh);
// Instances of the scene graph (default scene, else all scenes, else the root nodes) into
// mesh.instances (when `build`); the graph and GPU instancing attributes are validated either way.
Result<void> load_instances(const GltfLoad& load, const PrimitiveTriangles& prim_tris, bool build,
                            Mesh& mesh);

// ---- gltf_compressed.cpp ---------------------------------------------------------------------

// Decodes the meshopt-compressed buffer views (into their fallback buffers) and the Draco
// primitives (into a new kDecoded buffer appended to model.buffers and load.g.buffers, the
// POSITION and indices accessors pointed at it) of a parsed model. Returns the reason a save is
// refused (empty when nothing was compressed). Errors: kParseError (a stream that does not
// decode, fields out of range), kUnsupported (Draco-quantized positions; a library meshbits was
// built without).
Result<std::string> decode_compressed(const GltfLoad& load, tinygltf::Model& model);
// True when the JSON buffer object `buffer` is a meshopt fallback buffer (no bytes in the file).
bool is_meshopt_fallback(std::string_view text, json_text::Span buffer);

// ---- gltf_save.cpp ---------------------------------------------------------------------------

struct BuiltGltf {
  std::string json;  // the edited JSON text (.gltf: the whole file)
  // Per changed buffer, its new bytes (GLB BIN: the whole chunk payload, padding included), either
  // as `pieces` (spans of the input bytes and of Mesh::positions, no copy) or as a `patched` copy;
  // both empty if the buffer is unchanged.
  std::vector<std::vector<uint8_t>> patched;
  std::vector<std::vector<std::span<const uint8_t>>> pieces;
  std::vector<std::filesystem::path>
      sidecar;                        // per buffer: output file of a changed external buffer
  std::vector<char> sidecar_replace;  // per buffer: the sidecar may replace an existing file
  std::vector<std::filesystem::path> protect;  // files the write must refuse (the inputs)

  std::vector<std::span<const uint8_t>> bytes_of(size_t i) const {
    if (!pieces[i].empty()) return pieces[i];
    return {std::span<const uint8_t>(patched[i])};
  }
};

// The byte-preserving edit of a save: the JSON text with new min/max and uris, the changed
// buffers, the sidecar files and what must not be overwritten. zero_copy: a changed GLB BIN or
// external buffer whose POSITION accessors are all tightly packed and not aliased is given as
// pieces (no copy of the buffer).
Result<BuiltGltf> build_gltf(const MeshFileState& state, const std::filesystem::path& out,
                             const MeshFile::SaveOptions& options, bool zero_copy);

// True when `out` is an existing .gltf whose buffers or images refer to `file`: a file that output
// wrote beside itself, which a new save of the same output may replace.
bool referenced_by_existing_gltf(const std::filesystem::path& out,
                                 const std::filesystem::path& file);

}  // namespace meshbits::detail
