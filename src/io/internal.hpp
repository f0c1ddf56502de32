// meshbits (private): state shared by the io_*.cpp files behind MeshFile.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "json_text.hpp"
#include "meshbits/io/mesh_file.hpp"

namespace tinygltf {
class Model;
}

namespace meshbits::detail {

// One file to write, as a list of byte pieces written back to back (the pieces must outlive the
// write call).
struct OutputFile {
  std::filesystem::path path;
  std::vector<std::span<const uint8_t>> pieces;
  bool replace_existing = true;  // false: an existing file at `path` is refused
};

// Write every file as write_file_atomically() does: each to a temporary in its own directory,
// then rename them into place. If any temporary cannot be written, all temporaries are removed
// and no output is touched. A rename failure (rare: e.g. the directory vanished) removes the
// temporaries not yet renamed. Every target is checked (protect, replace_existing, special
// files) before anything is written; a stream target is allowed only for a single file.
Result<void> write_files_atomically(const std::vector<OutputFile>& files,
                                    const std::vector<std::filesystem::path>& protect = {});

// Tests: use named temporaries (the fallback where O_TMPFILE is missing) for every write.
void use_named_temporaries_for_tests(bool on);

// Large buffers. On this kind of machine (a VM) a freshly touched 4 KiB page costs ~18 us, i.e.
// ~4.7 ms per MB: for a 37 MB GLB the page faults of the few big buffers, not the copying, are
// most of the time. advise_huge_pages() asks Linux for transparent huge pages (MADV_HUGEPAGE) on
// the 2 MiB-aligned interior of [p, p + bytes) before it is first touched (~1 ms per MB here).
// Only for memory that is not yet touched; below 4 MiB, off Linux, or when THP is disabled it
// does nothing. Never changes contents.
void advise_huge_pages(void* p, size_t bytes);

// v.reserve(n) with huge pages advised for the new storage (the old elements are copied after).
template <class T>
void reserve_large(std::vector<T>& v, size_t n) {
  if (n <= v.capacity()) return;
  std::vector<T> grown;
  grown.reserve(n);
  advise_huge_pages(grown.data(), n * sizeof(T));
  grown.insert(grown.end(), v.begin(), v.end());
  v.swap(grown);
}

// True when `a` and `b` name the same file (same inode if both exist, else same normalised path).
bool same_file(const std::filesystem::path& a, const std::filesystem::path& b);

// ---- glTF ----------------------------------------------------------------------------------

struct GltfBuffer {
  // kDecoded: bytes meshbits decoded from a compressed stream (a meshopt fallback buffer, the
  // buffer of decoded Draco primitives); such a file is never written (GltfState::write_refusal).
  enum class Kind { kGlbBin, kDataUri, kExternal, kDecoded };
  Kind kind = Kind::kGlbBin;
  std::vector<uint8_t> data;   // kDataUri / kExternal / kDecoded: the bytes; kGlbBin: empty
  std::filesystem::path file;  // kExternal: the file the bytes came from
  json_text::Span uri;         // kDataUri / kExternal: the uri string value in the JSON text
  size_t byte_length = 0;
};

// A relative uri of an external resource we do not change (images): kept working on save.
struct GltfExternalRef {
  json_text::Span uri;
  std::filesystem::path file;
};

// One float32 VEC3 POSITION accessor of the reservoir.
struct GltfPositionAccessor {
  uint32_t accessor = 0;  // index in /accessors
  uint32_t buffer = 0;    // index in GltfState::buffers
  size_t offset = 0;      // byte offset of element 0 in the buffer
  size_t stride = 12;
  uint32_t count = 0;
  uint32_t first_vertex = 0;    // vertex of element i: first_vertex + i ...
  std::vector<uint32_t> remap;  // ... or remap[i] when accessors alias each other's bytes
  bool has_min = false, has_max = false;
  std::array<double, 3> min{}, max{};                       // as written in the file
  std::array<json_text::Span, 3> min_token{}, max_token{};  // each component's number token

  uint32_t vertex(uint32_t i) const { return remap.empty() ? first_vertex + i : remap[i]; }
};

struct GltfState {
  std::vector<uint8_t> file;  // the .gltf / .glb bytes as read
  // The parsed document, kept for surface_attributes()/materials()/check_static() (its buffers'
  // bytes are dropped: they are in `buffers` and `file`), and per mesh, per primitive, its
  // (first triangle, triangle count) in Mesh::triangles.
  std::shared_ptr<const tinygltf::Model> model;
  std::vector<std::vector<std::pair<uint32_t, uint32_t>>> primitive_triangles;
  json_text::Span json;       // the JSON text inside `file`
  // GLB only: the BIN chunk payload [bin_begin, bin_begin + bin_size) in `file` (size 0: none).
  size_t bin_begin = 0, bin_size = 0;
  std::vector<GltfBuffer> buffers;
  std::vector<GltfExternalRef> images;
  std::vector<GltfPositionAccessor> positions;
  // Non-empty: why the positions cannot be written without changing other data (they share bytes
  // with it); save() refuses with this message.
  std::string write_refusal;

  std::string_view json_text() const {
    return {reinterpret_cast<const char*>(file.data()) + json.begin, json.size()};
  }
  std::span<const uint8_t> buffer_bytes(size_t i) const {
    const GltfBuffer& b = buffers[i];
    if (b.kind == GltfBuffer::Kind::kGlbBin)
      return std::span(file).subspan(bin_begin, b.byte_length);
    return b.data;
  }
};

// ---- OBJ -----------------------------------------------------------------------------------

struct ObjState {
  std::vector<uint8_t> file;           // the .obj bytes as read
  std::vector<float> original;         // x,y,z per vertex as parsed
  std::vector<size_t> token_begin;     // 3 per vertex: where the x, y, z tokens start in `file`
  std::vector<uint32_t> token_length;  // 3 per vertex
  std::vector<size_t> numbers_end;     // per vertex: end of the last numeric token of its line
};

// ---- MeshFile ------------------------------------------------------------------------------

struct MeshFileState {
  FileFormat format = FileFormat::kObj;
  std::filesystem::path path;
  Mesh mesh;
  std::unique_ptr<GltfState> gltf;
  std::unique_ptr<ObjState> obj;
  bool in_memory = false;  // load_memory(): no input files to protect
  bool allow_outside_uris = false;  // LoadOptions::allow_outside_uris (images, MTL files)
};

// in_memory: the bytes did not come from a file; external buffer uris are refused.
Result<MeshFileState> load_gltf(const std::filesystem::path& path, FileFormat format,
                                std::vector<uint8_t> bytes, const MeshFile::LoadOptions& options,
                                bool in_memory = false);

// Where an external resource `uri` (already percent-decoded) of the file at `path` may be read:
// the canonical path of a regular file inside the canonical folder of `path` (or anywhere, with
// allow_outside, still a regular file). kUnsupported for what is outside, kIoError for what does
// not exist or is not a regular file; `what` names the resource in messages ("buffer 1").
Result<std::filesystem::path> resolve_input_uri(const std::filesystem::path& path,
                                                const std::string& uri, const std::string& what,
                                                bool allow_outside);
Result<void> save_gltf(const MeshFileState& state, const std::filesystem::path& out,
                       const MeshFile::SaveOptions& options);
Result<void> save_gltf_with_vertex_colors(const MeshFileState& state,
                                          const std::filesystem::path& out,
                                          std::span<const float> rgb, std::span<const float> ao,
                                          const MeshFile::SaveOptions& options);

Result<MeshFileState> load_obj(const std::filesystem::path& path, std::vector<uint8_t> bytes,
                               const MeshFile::LoadOptions& options);
Result<void> save_obj(const MeshFileState& state, const std::filesystem::path& out,
                      const MeshFile::SaveOptions& options);
Result<void> save_obj_with_vertex_colors(const MeshFileState& state,
                                         const std::filesystem::path& out,
                                         std::span<const float> rgb,
                                         const MeshFile::SaveOptions& options);

// "<path>: " prefix for messages.
inline std::string file_prefix(const std::filesystem::path& p) { return p.string() + ": "; }

}  // namespace meshbits::detail
