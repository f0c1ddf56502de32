// meshbits: exact mesh file I/O (glTF 2.0 .gltf/.glb, Wavefront OBJ).
//
// A MeshFile keeps the original bytes of the file it was loaded from. Saving writes those bytes
// back with only the vertex positions changed (and, for glTF, the POSITION accessors' min/max,
// which must follow the data): every other byte stays as it was where the format allows.
// Implemented in src/io_*.cpp (tinygltf for glTF parsing); this header needs only the standard
// library.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "meshbits/core/mesh.hpp"
#include "meshbits/core/records.hpp"
#include "meshbits/core/status.hpp"

namespace meshbits {

enum class FileFormat { kGltf, kGlb, kObj };

// Guess the format from the file name extension (.gltf, .glb, .obj; case-insensitive).
// kUnsupported for any other extension.
Result<FileFormat> format_from_extension(const std::filesystem::path& path);

class MeshFile;
struct FragmentWriteOptions;

// Write a copy of `file` (with its current positions, exactly as save() would) to `out` that also
// carries per-vertex colours, e.g. baked ambient occlusion for viewing.
//   rgb: 3 floats per vertex of file.mesh() (vertex numbers of Mesh::positions), linear 0..1
//        (values outside are clamped, NaN becomes 0);
//   ao:  1 float per vertex (0..1, 1 = unoccluded) or empty.
// glTF/GLB: every primitive whose POSITION accessor is in the reservoir gets COLOR_0 (float VEC3)
//   and, if `ao` is given, a custom `_AO` attribute (float SCALAR); an existing COLOR_0 of such a
//   primitive is replaced. The new data goes into new buffer views (GLB: appended to the BIN
//   chunk; .gltf: a new buffer `<out stem>_colors.bin` beside `out`). The JSON of this derived
//   file is re-serialised (not byte-preserving); the result passes the Khronos glTF-Validator.
// OBJ: every `v` line becomes `v x y z r g b` (x y z as save() writes them; a w or previous
//   colour is replaced; comments and every other line kept). OBJ has no scalar vertex channel:
//   `ao` must be empty (kInvalidArgument otherwise; put it in rgb, e.g. r = g = b = ao).
// Same refusals as save() (format mismatch, overwriting the input). kInvalidArgument when a span
// has the wrong size. Cost: O(file size + vertices).
Result<void> save_with_vertex_colors(const MeshFile& file, const std::filesystem::path& out,
                                     std::span<const float> rgb, std::span<const float> ao);

class MeshFile {
 public:
  // Load a mesh file. Errors: kIoError (cannot read), kParseError (malformed or truncated, with
  // the parser's reason), kUnsupported (positions that are not float32: KHR_mesh_quantization,
  // KHR_draco_mesh_compression, EXT_meshopt_compression; sparse POSITION accessors), with a
  // message that says why and what to do. docs/io.md lists what is read and how.
  //
  // glTF: the reservoir is every float32 VEC3 POSITION accessor of every mesh primitive (each
  // stored element once, also when accessors alias the same bytes; morph-target deltas excluded).
  // Triangles: TRIANGLES, TRIANGLE_STRIP and TRIANGLE_FAN primitives (strip/fan triangles that
  // repeat an index are dropped), in mesh then primitive order. Instances: one per (node, triangle
  // primitive) of the default scene (every scene if none is default; every root node if there
  // are no scenes), with the world transform; EXT_mesh_gpu_instancing nodes give one instance per
  // GPU instance. Images are never decoded or read.
  // OBJ: `v` lines (x y z, optional w or r g b), `f` faces (v, v/vt, v//vn, v/vt/vn, negative
  // indices) fan-triangulated; one instance per `o`/`g` that has faces, or one for the file.
  // Cost: O(file size); the file bytes are kept in memory for save().
  //
  // LoadOptions::triangles = false: only the reservoir (Mesh::positions) is built; Mesh::triangles
  // and Mesh::instances stay empty. Index data, modes, nodes and OBJ faces are still validated,
  // so a file is accepted or refused the same way with either option. For commands that only
  // read or write the payload (embed, extract, verify): the same positions, the same save()
  // output, less memory (no triangle list, 12 bytes per triangle).
  //
  // External files (glTF buffer uris) are read only when they resolve, after percent-decoding and
  // symlink resolution, to a regular file inside the folder of `path` (or below it); anything
  // else (`../`, absolute paths, a symlink out of the folder, FIFOs, devices) is refused with
  // kUnsupported, unless LoadOptions::allow_outside_uris (regular files only, still).
  struct LoadOptions {
    bool triangles = true;
    bool allow_outside_uris = false;
  };
  static Result<MeshFile> load(const std::filesystem::path& path, const LoadOptions& options);
  static Result<MeshFile> load(const std::filesystem::path& path) {
    return load(path, LoadOptions{});
  }

  // Load from bytes in memory: the same parser and checks as load(), and no file is ever read
  // (a glTF buffer that refers to an external file is refused with kUnsupported; data: uris and
  // the GLB BIN chunk work). `name` is used in messages and for path(); its extension is not
  // looked at. The result can be saved like a loaded file (save() then has no input to protect).
  // Cost: as load(), without the read.
  static Result<MeshFile> load_memory(std::vector<uint8_t> bytes, FileFormat format,
                                      const LoadOptions& options,
                                      const std::filesystem::path& name = "<memory>");

  MeshFile(MeshFile&&) noexcept;
  MeshFile& operator=(MeshFile&&) noexcept;
  ~MeshFile();

  FileFormat format() const;
  const std::filesystem::path& path() const;
  const Mesh& mesh() const;
  // Positions the caller may change before save(); same layout as mesh().positions.
  std::span<float> positions();
  // The mesh as the use-case API takes it (core/records.hpp): positions() (writable, what
  // save() writes), mesh().triangles and mesh().instances. Valid while this MeshFile lives.
  MeshRef ref() { return {positions(), mesh().triangles, mesh().instances}; }
  // The files this mesh was read from: path() and every external file it refers to (glTF
  // buffers and images). Empty for load_memory(). Writers refuse every one of them as a target.
  std::vector<std::filesystem::path> input_files() const;
  // Whether save() can write this mesh's positions without changing any other data: kUnsupported
  // when POSITION bytes are shared with other data of the file (indices, other attributes, morph
  // targets, images or unreferenced buffer views laid over the same bytes), with a message that
  // names both. Checked once at load; save() refuses such files too. Cost: O(1).
  Result<void> check_writable() const;

  // The vertex attributes of mesh().triangles, one element per triangle corner (SurfaceAttributes,
  // core/attributes.hpp), and the material of each triangle.
  // glTF: every attribute of the triangle primitives except POSITION, JOINTS_n and WEIGHTS_n
  //   (NORMAL, TANGENT, TEXCOORD_n, COLOR_n, custom _NAME), read from float, normalized integer
  //   (converted as glTF defines) or plain integer accessors (the integer value), interleaved or
  //   sparse; strips and fans as mesh() triangulates them. COLOR_n is always 4 components (a VEC3
  //   colour gets alpha 1). materials: the primitive's material, kNoMaterial if none.
  //   A primitive that lacks a channel another primitive has gets a default: NORMAL the
  //   triangle's face normal (unit, in the mesh's frame), TANGENT (1, 0, 0, 1), TEXCOORD (0, 0),
  //   COLOR (1, 1, 1, 1), others 0. A channel with fewer components in one primitive than in
  //   another is padded with the default's components. Attributes of a Draco-compressed primitive
  //   other than POSITION are not decoded: they get the defaults.
  // OBJ: `vt` (u, v as written; TEXCOORD_0, with v flipped to glTF's 1 - v) and `vn` (NORMAL, as
  //   written) of the face corners; materials from `usemtl` (index into materials(), which lists
  //   the MTL's materials in file order, then names used but not found). Corners without vt/vn
  //   get the defaults above.
  // Empty (no channels, no materials) when the file was loaded without triangles.
  // Errors: kParseError (an attribute accessor out of range, a bad vt/vn index), with the file
  // name. Cost: O(triangles x channels) time and memory; the glTF document is kept from load().
  Result<SurfaceAttributes> surface_attributes() const;

  // The file's materials, index = the material index in surface_attributes().materials.
  // glTF: /materials in order: name, pbrMetallicRoughness baseColorFactor and the texCoord of
  //   baseColorTexture, doubleSided; the base colour texture's image decoded (PNG or JPEG, stb)
  //   from a GLB buffer view, a data: uri, or a file beside the glTF (the rules of load() for
  //   outside uris: refused unless allow_outside_uris; load_memory() reads no file). An image
  //   that cannot be read or decoded leaves width = height = 0 (the factor stays).
  // OBJ: the materials of the `mtllib` files (beside the OBJ, same rules), Kd, d and map_Kd
  //   (base_color_texcoord 0 when map_Kd is given).
  // Cost: decoding every base colour texture once.
  Result<std::vector<MaterialInfo>> materials() const;

  // kUnsupported when the mesh is skinned (a primitive with JOINTS_n/WEIGHTS_n, a node with a
  // skin) or morphed (a primitive with morph targets): a fracture of the rest pose would not
  // deform with the skeleton or the targets. The message names the file and what to do (bake
  // the pose and remove the skin/targets, e.g. in Blender: apply the Armature and shape keys).
  // OBJ: always ok. Cost: O(primitives + nodes).
  Result<void> check_static() const;

  // Write the file with the current positions to `out` atomically (temporary file + rename; on
  // failure no file is left behind). The output format must match the input's. Refuses to write
  // over the input file (or any file the input references, e.g. its .bin) unless
  // `allow_overwrite_input`. glTF with external buffers: buffers whose bytes changed are written
  // beside `out` as `<out stem>.bin` (`<out stem>_<i>.bin` for several) and their uri updated;
  // other relative uris are rewritten so that they still point to the original files.
  //
  // Guarantee: the only bytes that differ from the input are the changed position elements and,
  // for glTF, the changed components of the POSITION accessors' min/max (written as the shortest
  // decimal that reads back as the same float32, also when read as a double), the patched uris,
  // and for GLB the JSON chunk padding and lengths. OBJ: only changed coordinate tokens differ
  // (shortest round-trip float32 text). Every written float reads back bit for bit.
  // Errors: kInvalidArgument (format mismatch, would overwrite the input), kInvalidMesh (a changed
  // position, or a changed accessor's min/max, that is not finite), kIoError.
  // Cost: O(file size + vertices); one copy of each changed buffer in memory.
  //
  // Files written beside `out` that the caller did not name (a .gltf's `<out stem>.bin`,
  // `<out stem>_colors.bin`) never replace an existing file, unless the existing `out` refers to
  // it (a re-run writing the same output) or `replace_other_files` is set. Every input file and
  // every file in `protect` is refused as a target, whatever the options. Writes follow
  // write_file_atomically() (streams such as /dev/stdout work for GLB and OBJ).
  struct SaveOptions {
    bool allow_overwrite_input = false;
    bool replace_other_files = false;
    std::vector<std::filesystem::path> protect;
  };
  Result<void> save(const std::filesystem::path& out, const SaveOptions& options) const;
  Result<void> save(const std::filesystem::path& out) const { return save(out, SaveOptions{}); }

 private:
  friend Result<void> write_fragments(const MeshFile&, const std::filesystem::path&,
                                      const std::vector<FragmentMesh>&,
                                      const FragmentWriteOptions&);
  friend Result<void> save_with_vertex_colors(const MeshFile&, const std::filesystem::path&,
                                              std::span<const float>, std::span<const float>,
                                              const MeshFile::SaveOptions&);
  struct Impl;
  explicit MeshFile(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// How a write treats what is already at its path (write_file_atomically(), MeshFile::save(), ...).
struct WriteOptions {
  // An existing regular file at the path may be replaced. false: refused (kInvalidArgument,
  // "already exists"), nothing written.
  bool replace_existing = true;
  // Files that must never be written, whatever the path (compared by device and inode, so links
  // and other spellings of the same file are caught): e.g. every input of the operation.
  std::vector<std::filesystem::path> protect;
};

// save_with_vertex_colors() with the refusals of MeshFile::SaveOptions (except that the input is
// never replaced: allow_overwrite_input is ignored).
Result<void> save_with_vertex_colors(const MeshFile& file, const std::filesystem::path& out,
                                     std::span<const float> rgb, std::span<const float> ao,
                                     const MeshFile::SaveOptions& options);

// Write `bytes` to `path` so that no reader ever sees a partial file and no failure, crash or
// kill leaves one behind:
// - a regular file (new or replaced) is written to an unnamed temporary file in the same folder
//   (O_TMPFILE; where the file system has none, a temporary named `.<name>.tmp-<pid>-<random>`),
//   fsync'ed, then renamed into place. A path that is a symbolic link replaces the file it points
//   to and keeps the link. The replaced file's mode is kept, else 0666 & ~umask. A named
//   temporary left by a killed process (its pid no longer runs) is removed by the next write to
//   the same path; remove_pending_temporaries() removes this process's on a signal.
// - a character device or FIFO (`/dev/null`, a terminal, a pipe, `/dev/stdout`) is opened and
//   written, never replaced; so is a regular file reached through `/dev/fd/N`, `/proc/*/fd/N`
//   (appended: it is an open stream, e.g. `/dev/stdout` redirected to a file).
// Refused with kInvalidArgument and nothing written: a path that is a protected file, an existing
// file when !replace_existing, a directory, a block device or socket, a dangling symbolic link.
// kIoError with the OS reason otherwise. Cost: one write of the bytes and one fsync.
Result<void> write_file_atomically(const std::filesystem::path& path,
                                   std::span<const uint8_t> bytes,
                                   const WriteOptions& options = {});

// How write_fragments() writes.
struct FragmentWriteOptions {
  // The material of the faces a cut created (FragmentMesh::materials == kInteriorMaterial, or
  // interior == 1 when materials is empty). If the source has a material of this name, the cut
  // faces use it; otherwise a new one (grey, double-sided: false) of this name is added.
  std::string interior_material = "interior";
  WriteOptions write;  // what is refused at the target (the source's files are always refused)
};

// Write fragments of `source` (decode_fracture(), FragmentMesh in core/mesh.hpp) to `out`, in the
// format of its extension (.glb, .gltf, .obj; any source format to any of these). A triangle's
// material is FragmentMesh::materials[t] (a source material index, kNoMaterial, or
// kInteriorMaterial), or, when materials is empty, interior[t] ? interior : default.
// glTF/GLB: the scene has one node named `<source stem>` carrying the transform of the source's
//   first instance (Mesh::instances[0]; no matrix when it is the identity), so the pieces sit
//   where the mesh was; with several instances (copies, or meshes under different nodes) only the
//   first one's transform is used (the fracture is of the mesh in its own frame;
//   Mesh::has_several_transforms() tells). Its children:
//   one node + mesh per fragment (named, translated by `offset`), one primitive per material
//   (source materials ascending, then the default material, then the interior one), all sharing
//   the fragment's POSITION and attribute accessors. Every FragmentMesh::attributes channel is a
//   float accessor: NORMAL (VEC3), TANGENT (VEC4), TEXCOORD_n (VEC2), COLOR_n (VEC3/VEC4) under
//   their names, anything else (or a known name with other components) as `_NAME`. NORMAL and
//   TANGENT xyz are renormalised (a zero vector becomes (0, 0, 1) / (1, 0, 0)), TANGENT w is +-1,
//   COLOR is clamped to [0, 1]. A material whose textures sample a TEXCOORD_n the fragment lacks
//   gets a (0, 0) TEXCOORD_n (the surface_attributes() default). The source's materials,
//   textures, samplers and images are copied as they are (their material/texture extensions
//   declared); every image is embedded (GLB: a buffer view; .gltf: a data uri, and the buffer too:
//   one self-contained file). The interior material: the source's material named
//   options.interior_material, else a new one of that name (reddish grey, rough) added last.
//   Passes the Khronos glTF-Validator.
// OBJ: `mtllib <out stem>.mtl`, one `o` per fragment with its vertices + offset (in the mesh's
//   frame: OBJ has no node transform), `vt` from TEXCOORD_0 (v written as 1 - v) and `vn` from
//   NORMAL (renormalised) when the fragment has them, `usemtl` per run of triangles of one
//   material, faces v/vt/vn. The MTL has Kd and d of each source material (glTF: base colour
//   factor; names made unique, `material_<i>` for an unnamed one), map_Kd for a base colour
//   texture (a path relative to `out` to the source's texture file, or, for an image embedded
//   in a glTF source, `<out stem>_<i>.png|.jpg` written beside `out`), the interior material
//   and `default` when used.
// Writes: every file at once or none (a failure leaves nothing). `out` follows
// options.write.replace_existing; the MTL and images beside it never replace an existing file,
// except when `out` exists and may be replaced (a re-run of the same output). The source's files
// and options.write.protect are always refused.
// Errors: kInvalidArgument (sizes that do not match, an index or material out of range,
// non-finite values, a repeated or empty attribute name, an unknown extension, a refused target),
// kParseError / kUnsupported / kIoError (a source image that cannot be read: the pieces copy it),
// kIoError (writing). Cost: O(total size + images); the output is built in memory.
Result<void> write_fragments(const MeshFile& source, const std::filesystem::path& out,
                             const std::vector<FragmentMesh>& fragments,
                             const FragmentWriteOptions& options = {});

// Write fragments that have no source file (decode_fracture() on arrays in memory, the C API):
// exactly as write_fragments(source, ...) above with a source that has no materials, textures or
// transform: the parent node is named "fragments" and has no matrix, surface faces use the
// default material (glTF: a primitive without material; OBJ: `usemtl default`), cut faces the
// interior one, and every FragmentMesh::attributes channel is written. FragmentMesh::materials
// may hold only kNoMaterial and kInteriorMaterial (kInvalidArgument otherwise). Same errors,
// atomicity and cost as above; nothing is ever read.
Result<void> write_fragments(const std::filesystem::path& out,
                             const std::vector<FragmentMesh>& fragments,
                             const FragmentWriteOptions& options = {});

// Deprecated (meshbits 0.3): write_fragments(out, fragments) above, always as GLB whatever the
// extension of `out`, with options.write = `options`. Before 0.3 this wrote its own layout
// (materials "surface" and "interior", no parent node) and dropped FragmentMesh::attributes.
Result<void> write_fragments_glb(const std::filesystem::path& out,
                                 const std::vector<FragmentMesh>& fragments,
                                 const WriteOptions& options = {});

// Unlinks the named temporary files of the writes in progress in this process. Async-signal-safe:
// for a SIGTERM/SIGINT handler that then ends the process (the meshbits CLI installs one).
void remove_pending_temporaries() noexcept;

// Read a whole regular file. kIoError with the OS reason on failure, and for anything that is not
// a regular file (directories, FIFOs, devices, sockets: never opened for reading, never waited on).
Result<std::vector<uint8_t>> read_file(const std::filesystem::path& path);

// The size of a regular file without reading it (same refusals as read_file()).
Result<uint64_t> regular_file_size(const std::filesystem::path& path);

}  // namespace meshbits
