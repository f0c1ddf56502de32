// meshbits: what a surface carries besides its positions: vertex attributes (normals, tangents,
// texture coordinates, colours) and per-triangle materials, as the io layer reads them from a
// file (MeshFile::surface_attributes()) and as fragments carry them out (FragmentMesh).
//
// Header-only, standard library only. The values are floats whatever the file stores
// (normalized integer accessors are converted to [0, 1] or [-1, 1] as glTF defines).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace meshbits {

// One vertex attribute: `components` floats per element.
struct AttributeChannel {
  std::string name;         // glTF semantic: "NORMAL", "TANGENT", "TEXCOORD_0", "COLOR_0", ...
  uint32_t components = 0;  // 1..4 (NORMAL 3, TANGENT 4 with w = handedness, TEXCOORD 2, COLOR 3 or 4)
  std::vector<float> values;

  size_t element_count() const { return components == 0 ? 0 : values.size() / components; }
};

// Material index of a triangle: an index into the file's materials, or one of these.
inline constexpr int32_t kNoMaterial = -1;        // the format's default material
inline constexpr int32_t kInteriorMaterial = -2;  // a face a cut created (fragments only)

// The attributes of a Mesh (core/mesh.hpp) as the file draws it, one element per triangle CORNER
// (3 per triangle, in Mesh::triangles order): a vertex shared by triangles that disagree (a UV
// seam, a hard edge, two primitives sharing one POSITION accessor with different NORMALs) keeps
// each triangle's own value. `materials` has one entry per triangle (empty: all kNoMaterial).
// Every channel has 3 x triangle_count elements.
struct SurfaceAttributes {
  std::vector<AttributeChannel> channels;
  std::vector<int32_t> materials;

  const AttributeChannel* find(std::string_view name) const {
    for (const AttributeChannel& c : channels)
      if (c.name == name) return &c;
    return nullptr;
  }
};

// One material of a mesh file, as MeshFile::materials() (io/mesh_file.hpp) reads it (glTF
// pbrMetallicRoughness base colour; OBJ MTL Kd / d / map_Kd). The texture, if any, is decoded to
// RGBA8 (4 bytes per pixel, rows from the top, values as stored: sRGB for a base colour texture).
// Also what textured_scene() (render/render.hpp) draws with.
struct MaterialInfo {
  std::string name;
  std::array<float, 4> base_color{1, 1, 1, 1};  // linear factor (glTF baseColorFactor, OBJ Kd + d)
  int32_t base_color_texcoord = -1;  // TEXCOORD_n set of the base colour texture, -1 none
  uint32_t width = 0, height = 0;    // of `rgba`; 0 when there is no (readable) texture
  std::vector<uint8_t> rgba;         // width x height x 4 bytes
  bool double_sided = false;
};

}  // namespace meshbits
