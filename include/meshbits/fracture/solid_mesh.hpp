// meshbits: closed triangle meshes in double precision, the currency of fracture.
//
// A SolidMesh is what cutters, booleans and fragments exchange: positions in double (so that a
// float32 input is held exactly and vertices created by a cut are not rounded between cuts),
// triangles as vertex triplets, and one flag per triangle that says whether the face was created by
// a cut (an "interior" face a game textures differently). Header-only, standard library only.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "meshbits/core/bit_cast.hpp"
#include "meshbits/core/mesh.hpp"

namespace meshbits {

using Vec3d = std::array<double, 3>;

struct SolidMesh {
  std::vector<double> positions;  // x,y,z per vertex
  std::vector<uint32_t>
      triangles;  // 3 vertex numbers per triangle, counter-clockwise seen from outside
  std::vector<uint8_t> interior;  // one per triangle: 1 = face created by a cut; empty means all 0

  size_t vertex_count() const { return positions.size() / 3; }
  size_t triangle_count() const { return triangles.size() / 3; }
  bool is_interior(size_t triangle) const { return !interior.empty() && interior[triangle] != 0; }
  Vec3d vertex(size_t v) const {
    return {positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]};
  }
};

// Axis-aligned box; default-constructed it is empty (min > max).
struct Box3 {
  Vec3d min{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
            std::numeric_limits<double>::infinity()};
  Vec3d max{-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
            -std::numeric_limits<double>::infinity()};

  bool empty() const { return !(min[0] <= max[0] && min[1] <= max[1] && min[2] <= max[2]); }
  // A NaN coordinate leaves the box as it was (as std::fmin/fmax would, which GCC does not inline:
  // they were 2% of a fracture).
  void extend(const Vec3d& p) {
    for (int a = 0; a < 3; ++a) {
      if (p[a] < min[a]) min[a] = p[a];
      if (p[a] > max[a]) max[a] = p[a];
    }
  }
  // Closed boxes: touching counts as overlapping.
  bool overlaps(const Box3& o) const {
    for (int a = 0; a < 3; ++a)
      if (max[a] < o.min[a] || o.max[a] < min[a]) return false;
    return !empty() && !o.empty();
  }
  Vec3d center() const {
    return {(min[0] + max[0]) / 2, (min[1] + max[1]) / 2, (min[2] + max[2]) / 2};
  }
  double diagonal() const {
    const double dx = max[0] - min[0], dy = max[1] - min[1], dz = max[2] - min[2];
    return std::sqrt(dx * dx + dy * dy + dz * dz);
  }
};

// A set of exact positions (compared bit for bit): the vertices of an input mesh, which a repair of
// cut pieces must never move. O(1) expected per insert and lookup; one hash node per position.
class PositionSet {
 public:
  PositionSet() = default;
  explicit PositionSet(const SolidMesh& mesh) {
    set_.reserve(mesh.vertex_count());
    for (size_t v = 0; v < mesh.vertex_count(); ++v) insert(mesh.vertex(v));
  }
  void insert(const Vec3d& p) { set_.insert(key(p)); }
  bool contains(const Vec3d& p) const { return set_.count(key(p)) != 0; }
  size_t size() const { return set_.size(); }

 private:
  using Key = std::array<uint64_t, 3>;
  static Key key(const Vec3d& p) {
    return {meshbits::bit_cast<uint64_t>(p[0]), meshbits::bit_cast<uint64_t>(p[1]),
            meshbits::bit_cast<uint64_t>(p[2])};
  }
  struct Hash {
    size_t operator()(const Key& k) const {
      return static_cast<size_t>((k[0] * 0x9E3779B97F4A7C15ull) ^ (k[1] * 0xC2B2AE3D27D4EB4Full) ^
                                 (k[2] * 0x165667B19E3779F9ull));
    }
  };
  std::unordered_set<Key, Hash> set_;
};

// Bounding box of the vertices referenced by triangles. O(triangles).
inline Box3 bounds(const SolidMesh& m) {
  Box3 b;
  for (uint32_t v : m.triangles) b.extend(m.vertex(v));
  return b;
}

// Signed volume (divergence theorem, tetrahedra fanned from `origin`), in double from the stored
// double coordinates. Positive for a closed mesh oriented outwards. Choose `origin` near the mesh
// (e.g. its box centre) to limit cancellation; use the same origin for pieces whose volumes you
// add, so that the faces they share cancel exactly. O(triangles).
inline double signed_volume(const SolidMesh& m, const Vec3d& origin) {
  double sum = 0;
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    Vec3d p[3];
    for (int k = 0; k < 3; ++k) {
      const Vec3d v = m.vertex(m.triangles[3 * t + k]);
      p[k] = {v[0] - origin[0], v[1] - origin[1], v[2] - origin[2]};
    }
    sum += p[0][0] * (p[1][1] * p[2][2] - p[1][2] * p[2][1]) -
           p[0][1] * (p[1][0] * p[2][2] - p[1][2] * p[2][0]) +
           p[0][2] * (p[1][0] * p[2][1] - p[1][1] * p[2][0]);
  }
  return sum / 6;
}
inline double signed_volume(const SolidMesh& m) { return signed_volume(m, bounds(m).center()); }

// Mesh (float32, as stored in a file) -> SolidMesh. Vertices with bit-identical positions are
// welded (files split vertices along UV seams; a solid needs shared vertices), unreferenced
// vertices are dropped, vertex order is the order of first use by the triangles. Instances are
// ignored: this is the object-space mesh. Every kept position is the input float exactly.
// O(vertices + triangles), one hash map.
inline SolidMesh solid_from_mesh(const Mesh& mesh) {
  SolidMesh s;
  std::unordered_map<uint64_t, std::vector<uint32_t>> by_hash;  // position hash -> solid vertices
  std::vector<uint32_t> remap(mesh.vertex_count(), UINT32_MAX);
  s.triangles.reserve(mesh.triangles.size());
  for (uint32_t v : mesh.triangles) {
    if (v >= mesh.vertex_count()) continue;  // caller validated; keep memory-safe anyway
    if (remap[v] == UINT32_MAX) {
      const float* p = &mesh.positions[3 * size_t{v}];
      uint32_t bits[3] = {meshbits::bit_cast<uint32_t>(p[0]), meshbits::bit_cast<uint32_t>(p[1]),
                          meshbits::bit_cast<uint32_t>(p[2])};
      const uint64_t h = (uint64_t{bits[0]} * 0x9E3779B97F4A7C15ull) ^
                         (uint64_t{bits[1]} * 0xC2B2AE3D27D4EB4Full) ^
                         (uint64_t{bits[2]} * 0x165667B19E3779F9ull);
      auto& bucket = by_hash[h];
      uint32_t found = UINT32_MAX;
      for (uint32_t w : bucket) {
        const double* q = &s.positions[3 * size_t{w}];
        if (meshbits::bit_cast<uint32_t>(static_cast<float>(q[0])) == bits[0] &&
            meshbits::bit_cast<uint32_t>(static_cast<float>(q[1])) == bits[1] &&
            meshbits::bit_cast<uint32_t>(static_cast<float>(q[2])) == bits[2]) {
          found = w;
          break;
        }
      }
      if (found == UINT32_MAX) {
        found = static_cast<uint32_t>(s.vertex_count());
        s.positions.insert(s.positions.end(), {double{p[0]}, double{p[1]}, double{p[2]}});
        bucket.push_back(found);
      }
      remap[v] = found;
    }
    s.triangles.push_back(remap[v]);
  }
  s.triangles.resize(s.triangles.size() / 3 * 3);
  return s;
}

// SolidMesh -> Mesh: positions rounded to nearest float32 (through a float array, see STYLE.md on
// the GCC 12.2 SLP trap). Vertices that came from a float32 input are exact. Vertices created by a
// cut move by at most half an ulp of float32 (~6e-8 relative), which can make a sliver triangle
// touch its neighbour: check_solid() the result if you need that guarantee. One instance covering
// all triangles. O(vertices + triangles).
// The solid's coordinates as float32 (each rounded to nearest; exact for a fracture() result,
// whose coordinates are float values), one loop per element so GCC 12's SLP bug cannot drop a
// rounding (STYLE.md).
inline std::vector<float> float_positions(const SolidMesh& s) {
  std::vector<float> out(s.positions.size());
  for (size_t i = 0; i < s.positions.size(); ++i) out[i] = static_cast<float>(s.positions[i]);
  return out;
}

// One flag per triangle, 1 = a face a cut created (an empty `interior` gives all 0).
inline std::vector<uint8_t> interior_flags(const SolidMesh& s) {
  std::vector<uint8_t> out(s.triangle_count());
  for (size_t t = 0; t < out.size(); ++t) out[t] = s.is_interior(t) ? 1 : 0;
  return out;
}

inline Mesh mesh_from_solid(const SolidMesh& s) {
  Mesh m;
  m.positions = float_positions(s);
  m.triangles = s.triangles;
  Instance inst;
  inst.triangle_count = static_cast<uint32_t>(s.triangle_count());
  m.instances.push_back(inst);
  return m;
}

// Puts vertices in lexicographic (x, y, z) order and triangles, each rotated to start at its
// smallest vertex, in lexicographic order (interior flags follow). Makes the bytes of a solid a
// function of its geometry alone: boolean engines may emit the same result in an order that
// depends on memory addresses. Distinct vertices at the same position keep their relative order.
// O(n log n).
inline void canonicalize(SolidMesh& s) {
  const size_t nv = s.vertex_count(), nt = s.triangle_count();
  // Already canonical (e.g. a canonical solid rounded to float32, which rarely reorders): O(n)
  // check.
  auto vertex_less = [&](size_t a, size_t b) {
    return std::lexicographical_compare(&s.positions[3 * a], &s.positions[3 * a] + 3,
                                        &s.positions[3 * b], &s.positions[3 * b] + 3);
  };
  auto triangle_at = [&](size_t t) {
    return std::array<uint32_t, 3>{s.triangles[3 * t], s.triangles[3 * t + 1],
                                   s.triangles[3 * t + 2]};
  };
  bool sorted = s.interior.size() == nt || s.interior.empty();
  for (size_t v = 1; v < nv && sorted; ++v) sorted = !vertex_less(v, v - 1);
  for (size_t t = 0; t < nt && sorted; ++t) {
    const auto v = triangle_at(t);
    sorted = v[0] < v[1] && v[0] < v[2] && (t == 0 || !(v < triangle_at(t - 1)));
  }
  if (sorted) {
    if (s.interior.empty()) s.interior.assign(nt, 0);
    for (uint8_t& f : s.interior) f = f != 0 ? 1 : 0;
    return;
  }
  std::vector<uint32_t> order(nv);
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
    return std::lexicographical_compare(
        &s.positions[3 * size_t{a}], &s.positions[3 * size_t{a}] + 3, &s.positions[3 * size_t{b}],
        &s.positions[3 * size_t{b}] + 3);
  });
  std::vector<uint32_t> rank(nv);
  std::vector<double> positions(3 * nv);
  for (size_t i = 0; i < nv; ++i) {
    rank[order[i]] = static_cast<uint32_t>(i);
    for (int a = 0; a < 3; ++a) positions[3 * i + a] = s.positions[3 * size_t{order[i]} + a];
  }
  struct Tri {
    std::array<uint32_t, 3> v;
    uint8_t interior;
  };
  std::vector<Tri> tris(nt);
  for (size_t t = 0; t < nt; ++t) {
    std::array<uint32_t, 3> v{rank[s.triangles[3 * t]], rank[s.triangles[3 * t + 1]],
                              rank[s.triangles[3 * t + 2]]};
    std::rotate(v.begin(), std::min_element(v.begin(), v.end()), v.end());
    tris[t] = {v, static_cast<uint8_t>(s.is_interior(t) ? 1 : 0)};
  }
  std::stable_sort(tris.begin(), tris.end(), [](const Tri& a, const Tri& b) { return a.v < b.v; });
  s.positions = std::move(positions);
  s.interior.resize(nt);
  for (size_t t = 0; t < nt; ++t) {
    for (int k = 0; k < 3; ++k) s.triangles[3 * t + k] = tris[t].v[k];
    s.interior[t] = tris[t].interior;
  }
}

// The same solid with every coordinate rounded to float32 (interior flags kept).
inline SolidMesh round_to_float(const SolidMesh& s) {
  SolidMesh r = s;
  for (double& c : r.positions) c = double{static_cast<float>(c)};
  return r;
}

}  // namespace meshbits
