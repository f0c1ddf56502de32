// meshbits (private): the surface attributes, materials and fragment writers of src/io:
//   surface.cpp          MeshFile::surface_attributes()/materials()/check_static(), defaults,
//                        image decoding (stb_image), uri reads
//   gltf_surface.cpp     the glTF side (reads the document kept from load())
//   obj_surface.cpp      the OBJ side (vt, vn, usemtl, mtllib / MTL files)
//   fragments_write.cpp  write_fragments(): GLB / glTF / OBJ + MTL
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "internal.hpp"

namespace meshbits::detail {

// An image decoded to RGBA8 (width = height = 0: not decoded).
struct DecodedImage {
  uint32_t width = 0, height = 0;
  std::vector<uint8_t> rgba;
};
// PNG or JPEG bytes to RGBA8 (stb_image); empty on failure.
DecodedImage decode_image(std::span<const uint8_t> bytes);
// "image/png", "image/jpeg" from the bytes' signature, "" for anything else.
std::string image_mime_type(std::span<const uint8_t> bytes);

// The bytes a glTF image or OBJ texture uri of the file `s` refers to: a data: uri (base64), or a
// file resolved by resolve_input_uri() against `base` (the rules of load(): inside the folder
// unless allow_outside_uris; load_memory(): no file is read). `file` gets the resolved path.
Result<std::vector<uint8_t>> read_uri_bytes(const MeshFileState& s,
                                            const std::filesystem::path& base,
                                            const std::string& uri, const std::string& what,
                                            std::filesystem::path* file = nullptr);

// Defaults of channel `c` for triangles [first, first + count) (core/attributes.hpp layout):
// NORMAL the face normal of the triangle in `mesh`, TANGENT (1, 0, 0, 1), COLOR_n (1, 1, 1, 1),
// others 0.
void fill_default(AttributeChannel& c, size_t first, size_t count, const Mesh& mesh);

Result<SurfaceAttributes> gltf_surface_attributes(const MeshFileState& s);
Result<std::vector<MaterialInfo>> gltf_materials(const MeshFileState& s);
Result<void> gltf_check_static(const MeshFileState& s);

// An OBJ's materials: the MTL files' in order, then names `usemtl` uses that none defines.
struct ObjMaterial {
  MaterialInfo info;              // rgba not decoded here
  std::filesystem::path texture;  // map_Kd resolved, or empty
  std::string texture_error;      // why map_Kd could not be resolved
};
// `mtl_files` (optional) receives the MTL files the OBJ names (an output must never replace them).
Result<std::vector<ObjMaterial>> obj_material_list(const MeshFileState& s,
                                                   std::vector<std::filesystem::path>* mtl_files = nullptr);
Result<SurfaceAttributes> obj_surface_attributes(const MeshFileState& s);
Result<std::vector<MaterialInfo>> obj_materials(const MeshFileState& s);  // textures decoded

// write_fragments() (fragments_write.cpp). `source` nullptr: fragments without a source file
// (no materials, textures or transform). `format`: the output format, or chosen by the
// extension of `out` when empty (write_fragments_glb() forces GLB).
Result<void> write_fragments_impl(const MeshFileState* source, const std::filesystem::path& out,
                                  const std::vector<FragmentMesh>& fragments,
                                  const FragmentWriteOptions& options,
                                  std::optional<FileFormat> format = std::nullopt);

}  // namespace meshbits::detail
