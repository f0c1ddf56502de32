// PMP::self_intersections() of a whole mesh on the threads of the caller's TBB arena, exactly
// (the same pairs as one sequential call, in another order). Private to boolean_cgal.cpp, the
// only TU that includes CGAL (GPL-3.0-or-later).
//
// CGAL's own Parallel_tag version shuffles the boxes and runs 16 segment trees over 4 copies of
// them: on 2 cores it took 2.5x the sequential time (bulb.obj, 5,664 faces: 9 -> 23 ms). Here
// the faces are split into k parts at quantiles s_1 < ... < s_{k-1} of their lowest coordinate
// along the longest axis of the mesh (part p: s_p <= lowest < s_{p+1}). A pair inside a part is
// found by the sequential test of that part. A pair (a, b) from parts i < j has overlapping boxes
// (a pair of intersecting triangles always has), so
//   a.max >= b.min >= s_j > a.min  and  b.min <= a.max <= reach_j = max{f.max : f.min < s_j <=
//   f.max},
// and both lie in the thin slab C_j = {f : f.min < s_j <= f.max} + {f : s_j <= f.min <= reach_j},
// whose own test finds it. The k parts and k - 1 slabs are tested as parallel tasks (k = 2 per
// thread, so that work stealing evens out parts of unequal cost: bulb.obj's two halves along its
// axis cost 2.5 and 5.4 ms); pairs found twice (inside a slab) are left for the caller to remove
// (it sorts the pairs and drops duplicates).
#pragma once

#include <algorithm>
#include <cstddef>
#include <iterator>
#include <utility>
#include <vector>

#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

namespace meshbits::cgal_detail {

// Below this many faces the split costs more than it saves (cube.obj, 768 faces: 1.6 ms).
constexpr size_t kSplitSelfIntersectionFaces = 2000;

// Appends the intersecting face pairs of `mesh` (as PMP::self_intersections(mesh, out)) to
// `found`, possibly some twice. Sequential when the current arena has one thread or the mesh is
// small.
template <class Mesh>
void split_self_intersections(
    const Mesh& mesh,
    std::vector<std::pair<typename Mesh::Face_index, typename Mesh::Face_index>>& found) {
  namespace PMP = CGAL::Polygon_mesh_processing;
  using Face = typename Mesh::Face_index;
  using Pairs = std::vector<std::pair<Face, Face>>;
  const size_t n = mesh.number_of_faces();
  if (n < kSplitSelfIntersectionFaces || tbb::this_task_arena::max_concurrency() < 2) {
    PMP::self_intersections<CGAL::Sequential_tag>(mesh, std::back_inserter(found));
    return;
  }
  CGAL::Bbox_3 box;
  for (auto v : mesh.vertices()) box += mesh.point(v).bbox();
  int axis = 0;
  for (int a = 1; a < 3; ++a)
    if (box.max(a) - box.min(a) > box.max(axis) - box.min(axis)) axis = a;
  std::vector<Face> faces;
  std::vector<double> lo, hi;  // per face of `faces`: lowest and highest coordinate along axis
  faces.reserve(n);
  lo.reserve(n);
  hi.reserve(n);
  for (Face f : mesh.faces()) {
    double l = 0, h = 0;
    bool first = true;
    for (auto v : mesh.vertices_around_face(mesh.halfedge(f))) {
      const double c = mesh.point(v)[axis];
      l = first ? c : std::min(l, c);
      h = first ? c : std::max(h, c);
      first = false;
    }
    faces.push_back(f);
    lo.push_back(l);
    hi.push_back(h);
  }
  const size_t threads = static_cast<size_t>(tbb::this_task_arena::max_concurrency());
  const size_t k = std::min<size_t>(2 * threads, 16);
  std::vector<double> sorted = lo;
  std::sort(sorted.begin(), sorted.end());
  std::vector<double> splits;  // s_1 .. s_{k-1}, increasing, distinct
  for (size_t p = 1; p < k; ++p) {
    const double s = sorted[p * n / k];
    if (splits.empty() || s > splits.back()) splits.push_back(s);
  }
  const size_t parts = splits.size() + 1;
  std::vector<std::vector<Face>> tested(2 * parts - 1);  // parts, then the slabs C_1 .. C_{k-1}
  std::vector<double> reach(splits);
  for (size_t i = 0; i < n; ++i) {
    const size_t p =
        static_cast<size_t>(std::upper_bound(splits.begin(), splits.end(), lo[i]) - splits.begin());
    tested[p].push_back(faces[i]);
    for (size_t j = p; j < splits.size() && splits[j] <= hi[i]; ++j) {
      tested[parts + j].push_back(faces[i]);  // lowest < s_j <= highest
      reach[j] = std::max(reach[j], hi[i]);
    }
  }
  for (size_t i = 0; i < n; ++i)
    for (size_t j = 0; j < splits.size() && splits[j] <= lo[i]; ++j)
      if (lo[i] <= reach[j] && tested[parts + j].size() > 0) tested[parts + j].push_back(faces[i]);
  std::vector<Pairs> out(tested.size());
  tbb::parallel_for(size_t{0}, tested.size(), [&](size_t t) {
    if (!tested[t].empty())
      PMP::self_intersections<CGAL::Sequential_tag>(tested[t], mesh, std::back_inserter(out[t]));
  });
  for (const Pairs& p : out) found.insert(found.end(), p.begin(), p.end());
}

}  // namespace meshbits::cgal_detail
