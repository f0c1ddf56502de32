// meshbits: the triangles of a glTF's primitives and the instances of its scene graph (the
// load phases after the reservoir, gltf_load.cpp). Only validated counts are stored.
#include <tiny_gltf.h>

#include <algorithm>
#include <limits>

#include "gltf_internal.hpp"

static_assert(meshbits::detail::kModeTriangleFan == TINYGLTF_MODE_TRIANGLE_FAN);

namespace meshbits::detail {

namespace {

// Transforms: column-major 4x4, double.
using Mat4 = std::array<double, 16>;
constexpr Mat4 kIdentity{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

Mat4 mul(const Mat4& a, const Mat4& b) {
  Mat4 r{};
  for (int c = 0; c < 4; ++c)
    for (int row = 0; row < 4; ++row) {
      double s = 0;
      for (int k = 0; k < 4; ++k)
        s += a[static_cast<size_t>(k * 4 + row)] * b[static_cast<size_t>(c * 4 + k)];
      r[static_cast<size_t>(c * 4 + row)] = s;
    }
  return r;
}

Mat4 trs(const double* t, const double* q, const double* s) {
  const double x = q[0], y = q[1], z = q[2], w = q[3];
  Mat4 m{};
  m[0] = (1 - 2 * (y * y + z * z)) * s[0];
  m[1] = (2 * (x * y + z * w)) * s[0];
  m[2] = (2 * (x * z - y * w)) * s[0];
  m[4] = (2 * (x * y - z * w)) * s[1];
  m[5] = (1 - 2 * (x * x + z * z)) * s[1];
  m[6] = (2 * (y * z + x * w)) * s[1];
  m[8] = (2 * (x * z + y * w)) * s[2];
  m[9] = (2 * (y * z - x * w)) * s[2];
  m[10] = (1 - 2 * (x * x + y * y)) * s[2];
  m[12] = t[0];
  m[13] = t[1];
  m[14] = t[2];
  m[15] = 1;
  return m;
}

Mat4 local_transform(const tinygltf::Node& n) {
  if (n.matrix.size() == 16) {
    Mat4 m;
    std::copy(n.matrix.begin(), n.matrix.end(), m.begin());
    return m;
  }
  const double t0[3] = {0, 0, 0}, q0[4] = {0, 0, 0, 1}, s0[3] = {1, 1, 1};
  return trs(n.translation.size() == 3 ? n.translation.data() : t0,
             n.rotation.size() == 4 ? n.rotation.data() : q0,
             n.scale.size() == 3 ? n.scale.data() : s0);
}

std::array<float, 16> to_float(const Mat4& m) {
  std::array<float, 16> f;
  for (size_t i = 0; i < 16; ++i) f[i] = static_cast<float>(m[i]);
  return f;
}

}  // namespace

Result<PrimitiveTriangles> load_triangles(const GltfLoad& load,
                                          const std::vector<int>& slot_of_accessor, bool build,
                                          Mesh& mesh) {
  const tinygltf::Model& model = load.model;
  const GltfState& g = load.g;
  auto parse_error = [&](const std::string& what) { return load.parse_error(what); };
  auto unsupported = [&](const std::string& what) { return load.unsupported(what); };
  auto buffer_data = [&](uint32_t i) { return load.buffer_data(i); };
  PrimitiveTriangles prim_tris(model.meshes.size());
  for (size_t mi = 0; mi < model.meshes.size(); ++mi) {
    const auto& prims = model.meshes[mi].primitives;
    prim_tris[mi].assign(prims.size(), {0, 0});
    for (size_t pi = 0; pi < prims.size(); ++pi) {
      const tinygltf::Primitive& p = prims[pi];
      const int mode = p.mode < 0 ? TINYGLTF_MODE_TRIANGLES : p.mode;
      auto it = p.attributes.find("POSITION");
      if (it == p.attributes.end()) continue;
      if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
          mode != TINYGLTF_MODE_TRIANGLE_FAN) {
        if (mode < 0 || mode > 6)
          return parse_error(where(mi, pi) + " has unknown mode " + std::to_string(mode));
        continue;  // points and lines: no triangles
      }
      const GltfPositionAccessor& pa =
          g.positions[static_cast<size_t>(slot_of_accessor[static_cast<size_t>(it->second)])];
      // Indices are read in place from the buffer (no copy): validated in one pass, then used.
      size_t index_count = pa.count, isize = 0, ioffset = 0, istride = 0;
      const unsigned char* idata = nullptr;
      if (p.indices >= 0) {
        if (static_cast<size_t>(p.indices) >= model.accessors.size())
          return parse_error(where(mi, pi) + " indices refer to accessor " +
                             std::to_string(p.indices) + ", which does not exist");
        const tinygltf::Accessor& ia = model.accessors[static_cast<size_t>(p.indices)];
        switch (ia.componentType) {
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
            isize = 1;
            break;
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
            isize = 2;
            break;
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
            isize = 4;
            break;
          default:
            return parse_error(where(mi, pi) + " indices have component type " +
                               component_name(ia.componentType) +
                               " (must be UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT)");
        }
        if (ia.type != TINYGLTF_TYPE_SCALAR)
          return parse_error(where(mi, pi) + " indices are not SCALAR");
        if (ia.sparse.isSparse)
          return unsupported(where(mi, pi) + " has sparse indices (densify them first)");
        auto r = element_range(model, p.indices, isize, "indices of " + where(mi, pi));
        if (!r) return parse_error(r.error().message);
        idata = buffer_data(r->buffer);
        ioffset = r->offset;
        istride = r->stride;
        index_count = r->count;
      }
      // isize 0: not indexed (index i is vertex i of the accessor).
      auto index_at = [&](size_t i) -> uint32_t {
        if (isize == 0) return static_cast<uint32_t>(i);
        const unsigned char* q = idata + ioffset + i * istride;
        switch (isize) {
          case 1:
            return *q;
          case 2: {
            uint16_t s;
            std::memcpy(&s, q, 2);
            return s;
          }
          default: {
            uint32_t v;
            std::memcpy(&v, q, 4);
            return v;
          }
        }
      };
      if (isize != 0)
        for (size_t i = 0; i < index_count; ++i)
          if (const uint32_t v = index_at(i); v >= pa.count)
            return parse_error(where(mi, pi) + " index " + std::to_string(i) + " is " +
                               std::to_string(v) + ", out of range for its " +
                               std::to_string(pa.count) + " positions");
      if (!build) continue;
      const uint32_t first = static_cast<uint32_t>(mesh.triangles.size() / 3);
      // Room for this primitive's triangles (validated counts only; geometric growth).
      const size_t need =
          mesh.triangles.size() + (mode == TINYGLTF_MODE_TRIANGLES ? index_count : 3 * index_count);
      if (need > mesh.triangles.capacity())
        reserve_large(mesh.triangles, std::max(need, 2 * mesh.triangles.capacity()));
      auto emit = [&](uint32_t a, uint32_t b, uint32_t c) {
        mesh.triangles.push_back(pa.vertex(a));
        mesh.triangles.push_back(pa.vertex(b));
        mesh.triangles.push_back(pa.vertex(c));
      };
      for_each_triangle(mode, index_count, index_at, emit);
      if (mesh.triangles.size() / 3 >= std::numeric_limits<uint32_t>::max())
        return unsupported("more than 2^32 - 1 triangles");
      prim_tris[mi][pi] = {first, static_cast<uint32_t>(mesh.triangles.size() / 3) - first};
    }
  }
  return prim_tris;
}

Result<void> load_instances(const GltfLoad& load, const PrimitiveTriangles& prim_tris, bool build,
                            Mesh& mesh) {
  const tinygltf::Model& model = load.model;
  auto parse_error = [&](const std::string& what) { return load.parse_error(what); };
  auto unsupported = [&](const std::string& what) { return load.unsupported(what); };
  std::vector<std::vector<int>> root_lists;
  if (model.defaultScene >= 0 && static_cast<size_t>(model.defaultScene) < model.scenes.size()) {
    root_lists.push_back(model.scenes[static_cast<size_t>(model.defaultScene)].nodes);
  } else if (!model.scenes.empty()) {
    for (const auto& sc : model.scenes) root_lists.push_back(sc.nodes);
  } else {
    std::vector<char> is_child(model.nodes.size(), 0);
    for (const auto& n : model.nodes)
      for (int c : n.children)
        if (c >= 0 && static_cast<size_t>(c) < model.nodes.size())
          is_child[static_cast<size_t>(c)] = 1;
    root_lists.emplace_back();
    for (size_t i = 0; i < model.nodes.size(); ++i)
      if (!is_child[i]) root_lists.back().push_back(static_cast<int>(i));
  }
  constexpr size_t kMaxInstances = size_t{1} << 24;
  for (const std::vector<int>& roots : root_lists) {
    std::vector<char> visited(model.nodes.size(), 0);
    std::vector<std::pair<int, Mat4>> stack;
    for (auto r = roots.rbegin(); r != roots.rend(); ++r) stack.push_back({*r, kIdentity});
    while (!stack.empty()) {
      auto [ni, parent] = stack.back();
      stack.pop_back();
      if (ni < 0 || static_cast<size_t>(ni) >= model.nodes.size())
        return parse_error("the scene refers to node " + std::to_string(ni) +
                           ", which does not exist");
      if (visited[static_cast<size_t>(ni)])
        return parse_error("node " + std::to_string(ni) +
                           " is reached twice in one scene (nodes must form a tree)");
      visited[static_cast<size_t>(ni)] = 1;
      const tinygltf::Node& node = model.nodes[static_cast<size_t>(ni)];
      const Mat4 world = mul(parent, local_transform(node));
      if (node.mesh >= 0) {
        if (static_cast<size_t>(node.mesh) >= model.meshes.size())
          return parse_error("node " + std::to_string(ni) + " refers to mesh " +
                             std::to_string(node.mesh) + ", which does not exist");
        std::vector<Mat4> transforms;
        auto gpu = node.extensions.find("EXT_mesh_gpu_instancing");
        if (gpu != node.extensions.end() && gpu->second.IsObject() &&
            gpu->second.Has("attributes")) {
          const tinygltf::Value& attrs = gpu->second.Get("attributes");
          std::vector<float> t, r, s;
          size_t n = 0;
          bool any = false;
          const char* names[3] = {"TRANSLATION", "ROTATION", "SCALE"};
          std::vector<float>* outs[3] = {&t, &r, &s};
          for (int k = 0; k < 3; ++k) {
            if (!attrs.IsObject() || !attrs.Has(names[k]) || !attrs.Get(names[k]).IsNumber())
              continue;
            const std::string what =
                "node " + std::to_string(ni) + " EXT_mesh_gpu_instancing " + names[k];
            auto v = read_float_accessor(model, attrs.Get(names[k]).GetNumberAsInt(),
                                         k == 1 ? 4 : 3, what);
            if (!v) return parse_error(v.error().message);
            const size_t count = v->size() / (k == 1 ? 4 : 3);
            if (any && count != n)
              return parse_error(what + " has a different count from the other attributes");
            n = count;
            any = true;
            *outs[k] = std::move(*v);
          }
          if (n > kMaxInstances)
            return unsupported("more than 2^24 GPU instances on node " + std::to_string(ni));
          for (size_t i = 0; i < n; ++i) {
            double td[3] = {0, 0, 0}, qd[4] = {0, 0, 0, 1}, sd[3] = {1, 1, 1};
            for (size_t c = 0; c < 3; ++c) {
              if (!t.empty()) td[c] = t[3 * i + c];
              if (!s.empty()) sd[c] = s[3 * i + c];
            }
            if (!r.empty())
              for (size_t c = 0; c < 4; ++c) qd[c] = r[4 * i + c];
            transforms.push_back(mul(world, trs(td, qd, sd)));
          }
          if (!any) transforms.push_back(world);
        } else {
          transforms.push_back(world);
        }
        for (const Mat4& tf : transforms) {
          if (!build) break;
          const auto& prims = prim_tris[static_cast<size_t>(node.mesh)];
          for (const auto& [first, count] : prims) {
            if (count == 0) continue;
            if (mesh.instances.size() >= kMaxInstances)
              return unsupported("more than 2^24 instances");
            Instance inst;
            inst.transform = to_float(tf);
            inst.first_triangle = first;
            inst.triangle_count = count;
            inst.name = node.name;
            mesh.instances.push_back(std::move(inst));
          }
        }
      }
      for (auto c = node.children.rbegin(); c != node.children.rend(); ++c)
        stack.push_back({*c, world});
    }
  }
  return {};
}

}  // namespace meshbits::detail
