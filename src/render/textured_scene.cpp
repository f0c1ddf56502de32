// textured_scene() (include/meshbits/render/render.hpp): a mesh file's triangles split by
// instance and material into RenderMeshes with their base colour textures or factors.
#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "meshbits/render/render.hpp"

namespace meshbits {

Result<TexturedScene> textured_scene(const Mesh& mesh, const SurfaceAttributes& attributes,
                                     std::span<const MaterialInfo> materials,
                                     std::span<const float> vertex_ao) {
  TexturedScene out;
  const size_t nt = mesh.triangle_count();
  out.images.resize(materials.size());
  std::vector<const AttributeChannel*> uv(materials.size(), nullptr);
  for (size_t i = 0; i < materials.size(); ++i) {
    const MaterialInfo& m = materials[i];
    if (m.base_color_texcoord < 0 || m.width == 0 || m.height == 0 ||
        m.rgba.size() != size_t{m.width} * m.height * 4)
      continue;
    const AttributeChannel* c = attributes.find("TEXCOORD_" + std::to_string(m.base_color_texcoord));
    if (!c || c->components != 2 || c->element_count() != 3 * nt) continue;
    uv[i] = c;
    out.images[i].width = m.width;
    out.images[i].height = m.height;
    out.images[i].rgba = m.rgba;
  }
  // Parts: per instance (the whole mesh when there are none), per material, in material order.
  std::vector<RenderMesh> placed = render_meshes(mesh, vertex_ao);
  std::vector<std::pair<size_t, size_t>> ranges;  // first triangle, count
  if (mesh.instances.empty()) {
    ranges.emplace_back(0, nt);
  } else {
    for (const Instance& in : mesh.instances) {
      if (uint64_t{in.first_triangle} + in.triangle_count > nt)
        return Error{Status::kInvalidMesh, "an instance's triangle range is outside the triangles"};
      ranges.emplace_back(in.first_triangle, in.triangle_count);
    }
  }
  if (!attributes.materials.empty() && attributes.materials.size() != nt)
    return Error{Status::kInvalidMesh, "the surface attributes do not match the triangles"};
  out.meshes.clear();
  struct Part {
    size_t instance;
    int32_t material;
  };
  std::vector<Part> parts;
  for (size_t r = 0; r < ranges.size() && r < placed.size(); ++r) {
    std::vector<int32_t> seen;
    for (size_t t = ranges[r].first; t < ranges[r].first + ranges[r].second; ++t) {
      const int32_t m = attributes.materials.empty() ? kNoMaterial : attributes.materials[t];
      if (std::find(seen.begin(), seen.end(), m) == seen.end()) seen.push_back(m);
    }
    std::sort(seen.begin(), seen.end());
    for (int32_t m : seen) parts.push_back({r, m});
  }
  out.triangles.assign(parts.size(), {});
  out.corner_uv.assign(parts.size(), {});
  for (size_t p = 0; p < parts.size(); ++p) {
    const auto [r, m] = parts[p];
    const bool known = m >= 0 && static_cast<size_t>(m) < materials.size();
    const AttributeChannel* c = known ? uv[static_cast<size_t>(m)] : nullptr;
    for (size_t t = ranges[r].first; t < ranges[r].first + ranges[r].second; ++t) {
      const int32_t tm = attributes.materials.empty() ? kNoMaterial : attributes.materials[t];
      if (tm != m) continue;
      out.triangles[p].insert(out.triangles[p].end(), &mesh.triangles[3 * t],
                              &mesh.triangles[3 * t] + 3);
      if (c)
        out.corner_uv[p].insert(out.corner_uv[p].end(), &c->values[6 * t], &c->values[6 * t] + 6);
    }
    RenderMesh rm = placed[r];
    rm.triangles = out.triangles[p];
    if (known) {
      const MaterialInfo& mi = materials[static_cast<size_t>(m)];
      if (c) {
        rm.corner_uv = out.corner_uv[p];
        rm.texture = &out.images[static_cast<size_t>(m)];
        rm.texture_factor = mi.base_color;
        ++out.textured;
      } else {
        for (size_t j = 0; j < 3; ++j) rm.color[j] = linear_to_srgb(mi.base_color[j]);
      }
    }
    out.meshes.push_back(rm);
  }
  if (out.textured == 0)
    return Error{Status::kUnsupported,
                 "no material has a readable base colour texture with its texture coordinates"};
  return out;
}

}  // namespace meshbits
