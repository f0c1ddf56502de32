// meshbits: what a glTF's surface carries besides positions: the vertex attributes of its triangle
// primitives per triangle corner, its materials (base colour and texture), and whether it is
// skinned or morphed (MeshFile::surface_attributes(), materials(), check_static()). Reads the
// document kept from load() (GltfState::model) and the buffer bytes of GltfState.
#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>

#include "gltf_internal.hpp"
#include "surface_internal.hpp"

namespace meshbits::detail {
namespace {

int components_of(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR:
      return 1;
    case TINYGLTF_TYPE_VEC2:
      return 2;
    case TINYGLTF_TYPE_VEC3:
      return 3;
    case TINYGLTF_TYPE_VEC4:
      return 4;
    default:
      return 0;
  }
}

size_t component_size(int t) {
  switch (t) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      return 2;
    case TINYGLTF_COMPONENT_TYPE_INT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT:
      return 4;
    default:
      return 0;
  }
}

// One component at `q` as float: floats as stored, normalized integers as glTF defines, other
// integers as their value.
float component_value(const unsigned char* q, int type, bool normalized) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
      float f;
      std::memcpy(&f, q, 4);
      return f;
    }
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      const auto v = static_cast<float>(static_cast<int8_t>(*q));
      return normalized ? std::max(v / 127.0f, -1.0f) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: {
      const auto v = static_cast<float>(*q);
      return normalized ? v / 255.0f : v;
    }
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      int16_t s;
      std::memcpy(&s, q, 2);
      const auto v = static_cast<float>(s);
      return normalized ? std::max(v / 32767.0f, -1.0f) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      uint16_t s;
      std::memcpy(&s, q, 2);
      const auto v = static_cast<float>(s);
      return normalized ? v / 65535.0f : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      uint32_t u;
      std::memcpy(&u, q, 4);
      return static_cast<float>(u);
    }
    default: {
      int32_t i;
      std::memcpy(&i, q, 4);
      return static_cast<float>(i);
    }
  }
}

// An index component (UNSIGNED_BYTE / UNSIGNED_SHORT / UNSIGNED_INT) exactly.
uint32_t index_value(const unsigned char* q, size_t size) {
  if (size == 1) return *q;
  if (size == 2) {
    uint16_t v;
    std::memcpy(&v, q, 2);
    return v;
  }
  uint32_t v;
  std::memcpy(&v, q, 4);
  return v;
}

bool is_index_type(int t) {
  return t == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
         t == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT || t == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
}

class Reader {
 public:
  Reader(const tinygltf::Model& m, const GltfState& g, std::string prefix)
      : m_(m), g_(g), prefix_(std::move(prefix)) {}

  Error bad(int accessor, const std::string& what, const std::string& why) const {
    return {Status::kParseError,
            prefix_ + "accessor " + std::to_string(accessor) + " (" + what + ") " + why};
  }

  // Bytes of buffer view `v` (bounds-checked against the buffer).
  Result<std::span<const uint8_t>> view_bytes(int v, const std::string& what) const {
    if (v < 0 || static_cast<size_t>(v) >= m_.bufferViews.size())
      return Error{Status::kParseError,
                   prefix_ + what + ": bufferView " + std::to_string(v) + " does not exist"};
    const tinygltf::BufferView& bv = m_.bufferViews[static_cast<size_t>(v)];
    if (bv.buffer < 0 || static_cast<size_t>(bv.buffer) >= g_.buffers.size())
      return Error{Status::kParseError,
                   prefix_ + what + ": bufferView " + std::to_string(v) + " has no valid buffer"};
    const std::span<const uint8_t> b = g_.buffer_bytes(static_cast<size_t>(bv.buffer));
    if (bv.byteOffset > b.size() || bv.byteLength > b.size() - bv.byteOffset)
      return Error{Status::kParseError, prefix_ + what + ": bufferView " + std::to_string(v) +
                                            " extends past the end of its buffer"};
    return b.subspan(bv.byteOffset, bv.byteLength);
  }

  // Every element of an accessor as `components` floats (sparse substitutions applied; no
  // bufferView: zeros, as glTF defines).
  Result<std::vector<float>> floats(int accessor, const std::string& what) const {
    if (accessor < 0 || static_cast<size_t>(accessor) >= m_.accessors.size())
      return Error{Status::kParseError, prefix_ + what + " refers to accessor " +
                                            std::to_string(accessor) + ", which does not exist"};
    const tinygltf::Accessor& a = m_.accessors[static_cast<size_t>(accessor)];
    const int nc = components_of(a.type);
    const size_t cs = component_size(a.componentType);
    if (nc == 0 || cs == 0) return bad(accessor, what, "has an unsupported type");
    const size_t elem = cs * static_cast<size_t>(nc);
    std::vector<float> out(a.count * static_cast<size_t>(nc), 0.0f);
    auto read_elements = [&](std::span<const uint8_t> bytes, size_t offset, size_t stride,
                             size_t count, auto&& put) -> Result<void> {
      if (count == 0) return {};
      if (offset > bytes.size() || bytes.size() - offset < elem ||
          (count - 1) > (bytes.size() - offset - elem) / stride)
        return bad(accessor, what, "has elements that do not fit in its bufferView");
      for (size_t i = 0; i < count; ++i) {
        const unsigned char* p = bytes.data() + offset + i * stride;
        put(i, p);
      }
      return {};
    };
    auto decode = [&](const unsigned char* p, float* dst) {
      for (int c = 0; c < nc; ++c)
        dst[c] = component_value(p + static_cast<size_t>(c) * cs, a.componentType, a.normalized);
    };
    if (a.bufferView >= 0) {
      auto bytes = view_bytes(a.bufferView, what);
      if (!bytes) return bytes.error();
      const tinygltf::BufferView& bv = m_.bufferViews[static_cast<size_t>(a.bufferView)];
      const size_t stride = bv.byteStride == 0 ? elem : bv.byteStride;
      if (stride < elem) return bad(accessor, what, "has a byteStride smaller than its elements");
      if (auto r = read_elements(*bytes, a.byteOffset, stride, a.count,
                                 [&](size_t i, const unsigned char* p) {
                                   decode(p, out.data() + i * static_cast<size_t>(nc));
                                 });
          !r)
        return r.error();
    }
    if (a.sparse.isSparse) {
      const size_t n = static_cast<size_t>(a.sparse.count);
      if (!is_index_type(a.sparse.indices.componentType))
        return bad(accessor, what, "has sparse indices of an invalid type");
      const size_t is = component_size(a.sparse.indices.componentType);
      auto ib = view_bytes(a.sparse.indices.bufferView, what + " sparse indices");
      if (!ib) return ib.error();
      auto vb = view_bytes(a.sparse.values.bufferView, what + " sparse values");
      if (!vb) return vb.error();
      const size_t io = static_cast<size_t>(a.sparse.indices.byteOffset);
      if (io > ib->size() || (n > 0 && (ib->size() - io) / is < n))
        return bad(accessor, what, "has sparse indices that do not fit in their bufferView");
      std::vector<uint32_t> idx(n);  // allocated once the file is known to hold them
      for (size_t i = 0; i < n; ++i) idx[i] = index_value(ib->data() + io + i * is, is);
      Result<void> r =
          read_elements(*vb, static_cast<size_t>(a.sparse.values.byteOffset), elem, n,
                        [&](size_t i, const unsigned char* p) {
                          if (idx[i] < a.count)
                            decode(p, out.data() + size_t{idx[i]} * static_cast<size_t>(nc));
                        });
      if (!r) return r.error();
      for (uint32_t i : idx)
        if (i >= a.count) return bad(accessor, what, "has a sparse index out of range");
    }
    return out;
  }

  // The element numbers of a primitive's index list (its indices, or 0..count-1).
  Result<std::vector<uint32_t>> indices(const tinygltf::Primitive& p, size_t vertex_count,
                                        const std::string& what) const {
    if (p.indices < 0) {
      std::vector<uint32_t> all(vertex_count);
      for (size_t i = 0; i < vertex_count; ++i) all[i] = static_cast<uint32_t>(i);
      return all;
    }
    const std::string w = "indices of " + what;
    if (static_cast<size_t>(p.indices) >= m_.accessors.size())
      return Error{Status::kParseError,
                   prefix_ + w + ": accessor " + std::to_string(p.indices) + " does not exist"};
    const tinygltf::Accessor& a = m_.accessors[static_cast<size_t>(p.indices)];
    if (!is_index_type(a.componentType) || a.type != TINYGLTF_TYPE_SCALAR || a.bufferView < 0)
      return bad(p.indices, w, "is not a valid index accessor");
    const size_t is = component_size(a.componentType);
    auto bytes = view_bytes(a.bufferView, w);
    if (!bytes) return bytes.error();
    const tinygltf::BufferView& bv = m_.bufferViews[static_cast<size_t>(a.bufferView)];
    const size_t stride = bv.byteStride == 0 ? is : bv.byteStride;
    const size_t off = a.byteOffset;
    if (a.count > 0 && (off > bytes->size() || bytes->size() - off < is ||
                        (a.count - 1) > (bytes->size() - off - is) / stride))
      return bad(p.indices, w, "has elements that do not fit in its bufferView");
    std::vector<uint32_t> out(a.count);
    for (size_t i = 0; i < a.count; ++i) out[i] = index_value(bytes->data() + off + i * stride, is);
    return out;
  }

 private:
  const tinygltf::Model& m_;
  const GltfState& g_;
  std::string prefix_;
};

bool is_skin_attribute(const std::string& name) {
  return name.rfind("JOINTS_", 0) == 0 || name.rfind("WEIGHTS_", 0) == 0;
}

// Components a channel is stored with: COLOR_n always 4, else the most any primitive has.
uint32_t channel_components(const std::string& name, int most) {
  if (name.rfind("COLOR_", 0) == 0) return 4;
  return static_cast<uint32_t>(most);
}

}  // namespace

Result<SurfaceAttributes> gltf_surface_attributes(const MeshFileState& s) {
  SurfaceAttributes out;
  const GltfState& g = *s.gltf;
  if (!g.model || s.mesh.triangles.empty()) return out;
  const tinygltf::Model& m = *g.model;
  const size_t triangles = s.mesh.triangle_count();
  const Reader reader(m, g, file_prefix(s.path));

  // The channels: every attribute of a primitive that has triangles.
  std::map<std::string, int> most;  // name -> most components
  auto has_triangles = [&](size_t mi, size_t pi) {
    return mi < g.primitive_triangles.size() && pi < g.primitive_triangles[mi].size() &&
           g.primitive_triangles[mi][pi].second > 0;
  };
  auto draco = [](const tinygltf::Primitive& p) {
    return p.extensions.count("KHR_draco_mesh_compression") != 0;
  };
  bool any_material = false;
  for (size_t mi = 0; mi < m.meshes.size(); ++mi)
    for (size_t pi = 0; pi < m.meshes[mi].primitives.size(); ++pi) {
      if (!has_triangles(mi, pi)) continue;
      const tinygltf::Primitive& p = m.meshes[mi].primitives[pi];
      if (p.material >= 0) any_material = true;
      for (const auto& [name, a] : p.attributes) {
        if (name == "POSITION" || is_skin_attribute(name)) continue;
        if (a < 0 || static_cast<size_t>(a) >= m.accessors.size()) continue;
        const tinygltf::Accessor& acc = m.accessors[static_cast<size_t>(a)];
        if (draco(p) && acc.bufferView < 0) continue;  // only Draco's POSITION is decoded
        const int nc = components_of(acc.type);
        if (nc == 0) continue;
        int& k = most[name];
        k = std::max(k, nc);
      }
    }
  for (const auto& [name, k] : most) {
    AttributeChannel c;
    c.name = name;
    c.components = channel_components(name, k);
    c.values.resize(3 * triangles * c.components);
    fill_default(c, 0, triangles, s.mesh);
    out.channels.push_back(std::move(c));
  }
  if (any_material) out.materials.assign(triangles, kNoMaterial);

  std::vector<uint32_t> corners;
  for (size_t mi = 0; mi < m.meshes.size(); ++mi)
    for (size_t pi = 0; pi < m.meshes[mi].primitives.size(); ++pi) {
      if (!has_triangles(mi, pi)) continue;
      const tinygltf::Primitive& p = m.meshes[mi].primitives[pi];
      const auto [first, count] = g.primitive_triangles[mi][pi];
      const std::string what = where(mi, pi);
      const tinygltf::Accessor& pos = m.accessors[static_cast<size_t>(p.attributes.at("POSITION"))];
      auto idx = reader.indices(p, pos.count, what);
      if (!idx) return idx.error();
      corners.clear();
      for_each_triangle(
          p.mode < 0 ? kModeTriangles : p.mode, idx->size(), [&](size_t i) { return (*idx)[i]; },
          [&](uint32_t a, uint32_t b, uint32_t c) {
            corners.push_back(a);
            corners.push_back(b);
            corners.push_back(c);
          });
      if (corners.size() != size_t{count} * 3)
        return Error{Status::kParseError,
                     file_prefix(s.path) + what + ": its triangles changed since load"};
      if (any_material)
        std::fill(out.materials.begin() + first, out.materials.begin() + first + count,
                  p.material >= 0 && static_cast<size_t>(p.material) < m.materials.size()
                      ? p.material
                      : kNoMaterial);
      for (AttributeChannel& c : out.channels) {
        auto it = p.attributes.find(c.name);
        if (it == p.attributes.end() || it->second < 0 ||
            static_cast<size_t>(it->second) >= m.accessors.size())
          continue;
        const tinygltf::Accessor& acc = m.accessors[static_cast<size_t>(it->second)];
        if (draco(p) && acc.bufferView < 0) continue;
        // glTF: every attribute has POSITION's count (checked against the file at load). A larger
        // count is refused before floats() allocates it (an accessor without a bufferView may
        // claim any count).
        if (acc.count > pos.count)
          return Error{Status::kParseError,
                       file_prefix(s.path) + c.name + " of " + what + " has " +
                           std::to_string(acc.count) + " elements, more than POSITION's " +
                           std::to_string(pos.count) + " (glTF requires the same count)"};
        auto values = reader.floats(it->second, c.name + " of " + what);
        if (!values) return values.error();
        const size_t nc = static_cast<size_t>(components_of(acc.type));
        const size_t elements = values->size() / nc;
        for (size_t k = 0; k < corners.size(); ++k) {
          const uint32_t e = corners[k];
          if (e >= elements)
            return Error{Status::kParseError, file_prefix(s.path) + c.name + " of " + what +
                                                  " has " + std::to_string(elements) +
                                                  " elements, and index " + std::to_string(e) +
                                                  " needs more"};
          float* dst = c.values.data() + (size_t{first} * 3 + k) * c.components;
          for (size_t q = 0; q < std::min<size_t>(nc, c.components); ++q)
            dst[q] = (*values)[e * nc + q];
        }
      }
    }
  return out;
}

Result<std::vector<MaterialInfo>> gltf_materials(const MeshFileState& s) {
  std::vector<MaterialInfo> out;
  const GltfState& g = *s.gltf;
  if (!g.model) return out;
  const tinygltf::Model& m = *g.model;
  const Reader reader(m, g, file_prefix(s.path));
  std::map<int, DecodedImage> cache;
  // Image uris from the JSON text (tinygltf keeps no data: uri, it decodes it for its loader).
  nlohmann::json images;
  auto image_uri = [&](size_t i) -> std::string {
    if (images.is_null()) {
      images = nlohmann::json::parse(g.json_text(), nullptr, false);
      images = images.is_object() && images.contains("images") && images["images"].is_array()
                   ? images["images"]
                   : nlohmann::json::array();
    }
    if (i >= images.size() || !images[i].is_object() || !images[i].contains("uri") ||
        !images[i]["uri"].is_string())
      return {};
    return images[i]["uri"].get<std::string>();
  };
  auto image = [&](int index) -> const DecodedImage& {
    auto it = cache.find(index);
    if (it != cache.end()) return it->second;
    DecodedImage& d = cache[index];
    if (index < 0 || static_cast<size_t>(index) >= m.images.size()) return d;
    const tinygltf::Image& im = m.images[static_cast<size_t>(index)];
    std::vector<uint8_t> bytes;
    if (im.bufferView >= 0) {
      auto v = reader.view_bytes(im.bufferView, "image " + std::to_string(index));
      if (v) bytes.assign(v->begin(), v->end());
    } else if (const std::string uri = image_uri(static_cast<size_t>(index)); !uri.empty()) {
      auto b = read_uri_bytes(s, s.path, uri, "image " + std::to_string(index));
      if (b) bytes = std::move(*b);
    }
    if (!bytes.empty()) d = decode_image(bytes);
    return d;
  };
  for (const tinygltf::Material& mat : m.materials) {
    MaterialInfo info;
    info.name = mat.name;
    const auto& f = mat.pbrMetallicRoughness.baseColorFactor;
    for (size_t c = 0; c < 4 && c < f.size(); ++c) info.base_color[c] = static_cast<float>(f[c]);
    info.double_sided = mat.doubleSided;
    const int tex = mat.pbrMetallicRoughness.baseColorTexture.index;
    if (tex >= 0 && static_cast<size_t>(tex) < m.textures.size()) {
      info.base_color_texcoord = mat.pbrMetallicRoughness.baseColorTexture.texCoord;
      const DecodedImage& d = image(m.textures[static_cast<size_t>(tex)].source);
      info.width = d.width;
      info.height = d.height;
      info.rgba = d.rgba;
    }
    out.push_back(std::move(info));
  }
  return out;
}

Result<void> gltf_check_static(const MeshFileState& s) {
  const GltfState& g = *s.gltf;
  if (!g.model) return {};
  const tinygltf::Model& m = *g.model;
  const std::string what_to_do =
      ": fracture cuts the rest pose, and the pieces would not follow the skeleton or the morph "
      "targets, so meshbits refuses it (bake the pose into a static mesh first, e.g. in Blender "
      "apply the Armature modifier and the shape keys, then export without skinning and morph "
      "targets; or `gltf-transform` with a static copy)";
  for (size_t mi = 0; mi < m.meshes.size(); ++mi)
    for (size_t pi = 0; pi < m.meshes[mi].primitives.size(); ++pi) {
      const tinygltf::Primitive& p = m.meshes[mi].primitives[pi];
      for (const auto& [name, a] : p.attributes)
        if (is_skin_attribute(name))
          return Error{Status::kUnsupported, file_prefix(s.path) + where(mi, pi) + " is skinned (" +
                                                 name + ")" + what_to_do};
      if (!p.targets.empty())
        return Error{Status::kUnsupported, file_prefix(s.path) + where(mi, pi) + " has " +
                                               std::to_string(p.targets.size()) + " morph target" +
                                               (p.targets.size() == 1 ? "" : "s") + what_to_do};
    }
  for (size_t ni = 0; ni < m.nodes.size(); ++ni)
    if (m.nodes[ni].skin >= 0)
      return Error{Status::kUnsupported,
                   file_prefix(s.path) + "node " + std::to_string(ni) + " has a skin" + what_to_do};
  return {};
}

}  // namespace meshbits::detail
