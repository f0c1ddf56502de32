// PMP::self_intersections() of a whole mesh on the threads of the caller's TBB arena, exactly
// (the same pairs as one sequential call, in another order). Private to boolean_cgal.cpp, the
// only TU that includes CGAL (GPL-3.0-or-later).
//
// CGAL's own Parallel_tag version shuffles the boxes and runs 16 segment trees over 4 copies of
// them: on 2 cores it took 2.5x the sequential time (bulb.obj, 5,664 faces: 9 -> 23 ms). Here
// the faces are split in two at the median of their lowest coordinate along the longest axis
// of the mesh: A (lowest coordinate below the split) and B (the others). A pair inside A or
// inside B is found by the sequential test of that half; a pair (a in A, b in B) has
// overlapping boxes (a pair of intersecting triangles always has), so
//   a.max >= b.min >= split  and  b.min <= a.max <= reach = max{a.max : a in A, a.max >= split},
// and both lie in the thin slab C = {a in A : a.max >= split} + {b in B : b.min <= reach}, whose
// own test finds it. The three tests run in parallel; pairs found twice (inside the slab) are
// left for the caller to remove (it sorts the pairs and drops duplicates).
#pragma once

#include <algorithm>
#include <cstddef>
#include <iterator>
#include <utility>
#include <vector>

#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <tbb/parallel_invoke.h>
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
  std::vector<double> sorted = lo;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(n / 2),
                   sorted.end());
  const double split = sorted[n / 2];
  std::vector<Face> a, b, slab;
  double reach = split;
  bool any_reach = false;
  for (size_t i = 0; i < n; ++i) {
    if (lo[i] < split) {
      a.push_back(faces[i]);
      if (hi[i] >= split) {
        slab.push_back(faces[i]);
        reach = std::max(reach, hi[i]);
        any_reach = true;
      }
    } else {
      b.push_back(faces[i]);
    }
  }
  if (any_reach)
    for (size_t i = 0; i < n; ++i)
      if (lo[i] >= split && lo[i] <= reach) slab.push_back(faces[i]);
  Pairs fa, fb, fs;
  tbb::parallel_invoke(
      [&] { PMP::self_intersections<CGAL::Sequential_tag>(a, mesh, std::back_inserter(fa)); },
      [&] { PMP::self_intersections<CGAL::Sequential_tag>(b, mesh, std::back_inserter(fb)); },
      [&] {
        if (any_reach)
          PMP::self_intersections<CGAL::Sequential_tag>(slab, mesh, std::back_inserter(fs));
      });
  for (const Pairs* p : {&fa, &fb, &fs}) found.insert(found.end(), p->begin(), p->end());
}

}  // namespace meshbits::cgal_detail
