// Marching tetrahedra over the Freudenthal decomposition (see include/meshbits/fracture/marching_cubes.hpp).
#include "meshbits/fracture/marching_cubes.hpp"
#include "volume_internal.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <unordered_map>

namespace meshbits {
namespace {

// The six tetrahedra of a cube whose corners are numbered by bits (x = 1, y = 2, z = 4): chains
// 0 -> e_a -> e_a + e_b -> 7 over the permutations (a, b, c). Along each chain the corners grow
// componentwise, so every tetrahedron edge joins a corner to one that is >= it in x, y and z.
constexpr int kTets[6][4] = {{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7},
                             {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}};

// Fraction of an edge kept free at both ends so that crossings never coincide with samples.
constexpr double kMinT = 0.01;

struct Builder {
  const ScalarGrid& g;
  double threshold;
  int64_t px, py, pz;  // padded dimensions (grid + one layer each side)
  std::array<int64_t, 3> first{};  // index of sample (0, 0, 0) in the grid positions refer to
  SolidMesh out;
  std::unordered_map<uint64_t, uint32_t> crossing;  // (lower padded index * 8 + direction) -> vertex

  // Padded index (i,j,k in [-1, n]) -> linear index.
  int64_t lin(int64_t i, int64_t j, int64_t k) const { return ((k + 1) * py + (j + 1)) * px + (i + 1); }
  bool padding(int64_t i, int64_t j, int64_t k) const {
    return i < 0 || j < 0 || k < 0 || i >= g.nx || j >= g.ny || k >= g.nz;
  }
  double value(int64_t i, int64_t j, int64_t k) const {
    return g.values[(static_cast<size_t>(k) * g.ny + static_cast<size_t>(j)) * g.nx + static_cast<size_t>(i)];
  }
  bool inside(int64_t i, int64_t j, int64_t k) const {
    if (padding(i, j, k)) return false;
    return value(i, j, k) > threshold;  // NaN compares false: outside
  }
  Vec3d position(double i, double j, double k) const {
    return {g.origin[0] + g.spacing * i, g.origin[1] + g.spacing * j, g.origin[2] + g.spacing * k};
  }

  // Vertex on the edge from lattice point a to b = a + d (d in {0,1}^3, not 0), created once.
  uint32_t vertex_on_edge(const int64_t a[3], int dir) {
    const int64_t b[3] = {a[0] + (dir & 1), a[1] + ((dir >> 1) & 1), a[2] + ((dir >> 2) & 1)};
    const uint64_t key = static_cast<uint64_t>(lin(a[0], a[1], a[2])) * 8 + static_cast<uint64_t>(dir);
    auto [it, fresh] = crossing.try_emplace(key, static_cast<uint32_t>(out.vertex_count()));
    if (!fresh) return it->second;
    double t = 0.5;  // edges into the padding close the surface halfway
    if (!padding(a[0], a[1], a[2]) && !padding(b[0], b[1], b[2])) {
      const double va = value(a[0], a[1], a[2]), vb = value(b[0], b[1], b[2]);
      t = (threshold - va) / (vb - va);
      if (!(t >= kMinT)) t = kMinT;  // also catches NaN
      if (t > 1 - kMinT) t = 1 - kMinT;
    }
    const Vec3d p = position(double(a[0] + first[0]) + t * double(b[0] - a[0]),
                             double(a[1] + first[1]) + t * double(b[1] - a[1]),
                             double(a[2] + first[2]) + t * double(b[2] - a[2]));
    out.positions.insert(out.positions.end(), p.begin(), p.end());
    return it->second;
  }

  static double orient(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& dir) {
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    return n[0] * dir[0] + n[1] * dir[1] + n[2] * dir[2];
  }

  // Emit triangle (a,b,c) facing along in_to_out (the direction of an inside->outside edge that
  // one of its vertices lies on; that edge pierces the triangle's plane, so the sign is reliable).
  void triangle(uint32_t a, uint32_t b, uint32_t c, const Vec3d& in_to_out) {
    if (orient(out.vertex(a), out.vertex(b), out.vertex(c), in_to_out) < 0) std::swap(b, c);
    out.triangles.insert(out.triangles.end(), {a, b, c});
  }

  void run() {
    const int64_t nx = g.nx, ny = g.ny, nz = g.nz;
    for (int64_t k = -1; k < nz; ++k)
      for (int64_t j = -1; j < ny; ++j)
        for (int64_t i = -1; i < nx; ++i) {
          int64_t corner[8][3];
          bool in[8];
          int count = 0;
          for (int c = 0; c < 8; ++c) {
            corner[c][0] = i + (c & 1);
            corner[c][1] = j + ((c >> 1) & 1);
            corner[c][2] = k + ((c >> 2) & 1);
            in[c] = inside(corner[c][0], corner[c][1], corner[c][2]);
            count += in[c];
          }
          if (count == 0 || count == 8) continue;
          for (const auto& tet : kTets) cell_tet(tet, corner, in);
        }
  }

  // Vertex where the surface crosses tetrahedron edge (p, q) (corner numbers).
  uint32_t crossing_vertex(int p, int q, const int64_t corner[8][3]) {
    const int lo = std::min(p, q), hi = std::max(p, q);  // lo <= hi componentwise (see kTets)
    return vertex_on_edge(corner[lo], hi - lo);
  }
  static Vec3d edge_dir(int from, int to) {
    return {double((to & 1) - (from & 1)), double(((to >> 1) & 1) - ((from >> 1) & 1)),
            double(((to >> 2) & 1) - ((from >> 2) & 1))};
  }

  void cell_tet(const int tet[4], const int64_t corner[8][3], const bool in[8]) {
    int ins[4], outs[4], ni = 0, no = 0;
    for (int v = 0; v < 4; ++v) (in[tet[v]] ? ins[ni++] : outs[no++]) = tet[v];
    if (ni == 0 || no == 0) return;
    if (ni == 1 || no == 1) {
      // One corner alone on its side: a triangle around it.
      const bool lone_inside = ni == 1;
      const int lone = lone_inside ? ins[0] : outs[0];
      const int* others = lone_inside ? outs : ins;
      const uint32_t a = crossing_vertex(lone, others[0], corner);
      const uint32_t b = crossing_vertex(lone, others[1], corner);
      const uint32_t c = crossing_vertex(lone, others[2], corner);
      triangle(a, b, c, lone_inside ? edge_dir(lone, others[0]) : edge_dir(others[0], lone));
      return;
    }
    // Two and two: the quad p_ac, p_ad, p_bd, p_bc (a, b inside; c, d outside), split on p_ac-p_bd.
    const int a = ins[0], b = ins[1], c = outs[0], d = outs[1];
    const uint32_t ac = crossing_vertex(a, c, corner), ad = crossing_vertex(a, d, corner);
    const uint32_t bd = crossing_vertex(b, d, corner), bc = crossing_vertex(b, c, corner);
    triangle(ac, ad, bd, edge_dir(a, c));
    triangle(ac, bd, bc, edge_dir(a, c));
  }
};

}  // namespace

uint64_t marching_cubes_triangle_count(const ScalarGrid& grid, double threshold) {
  assert(grid.values.size() == size_t{grid.nx} * grid.ny * grid.nz);
  if (grid.nx == 0 || grid.ny == 0 || grid.nz == 0) return 0;
  const Builder b{
      grid, threshold, int64_t{grid.nx} + 2, int64_t{grid.ny} + 2, int64_t{grid.nz} + 2, {},
      {},   {}};
  uint64_t n = 0;
  // The loops of Builder::run() and cell_tet(): a tetrahedron with 1 or 3 corners inside gives one
  // triangle, with 2 inside two.
  for (int64_t k = -1; k < int64_t{grid.nz}; ++k)
    for (int64_t j = -1; j < int64_t{grid.ny}; ++j)
      for (int64_t i = -1; i < int64_t{grid.nx}; ++i) {
        bool in[8];
        int count = 0;
        for (int c = 0; c < 8; ++c) {
          in[c] = b.inside(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1));
          count += in[c];
        }
        if (count == 0 || count == 8) continue;
        for (const auto& tet : kTets) {
          const int ni = in[tet[0]] + in[tet[1]] + in[tet[2]] + in[tet[3]];
          n += ni == 2 ? 2 : (ni == 1 || ni == 3) ? 1 : 0;
        }
      }
  return n;
}

SolidMesh marching_cubes_window(const ScalarGrid& grid, double threshold,
                                const std::array<int64_t, 3>& first) {
  assert(grid.values.size() == size_t{grid.nx} * grid.ny * grid.nz);
  Builder b{
      grid, threshold, int64_t{grid.nx} + 2, int64_t{grid.ny} + 2, int64_t{grid.nz} + 2, first,
      {},   {}};
  if (grid.nx == 0 || grid.ny == 0 || grid.nz == 0) return {};
  // The output's size, known in O(n) without allocating: no regrowth (copies, fresh pages).
  const uint64_t triangles = marching_cubes_triangle_count(grid, threshold);
  b.out.triangles.reserve(3 * triangles);
  b.out.positions.reserve(3 * (triangles / 2 + 2));  // closed: V = T / 2 + 2 per sphere-like piece
  b.crossing.reserve(triangles / 2 + 2);
  b.run();
  b.out.interior.assign(b.out.triangle_count(), 0);
  return std::move(b.out);
}

SolidMesh marching_cubes(const ScalarGrid& grid, double threshold) {
  return marching_cubes_window(grid, threshold, {0, 0, 0});
}

}  // namespace meshbits
