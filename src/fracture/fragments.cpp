// fracture(): cutters applied in order, fragments split in parallel (see meshbits/fracture/fragments.hpp).
#include "meshbits/fracture/fragments.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <optional>
#include <string>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "meshbits/fracture/boolean.hpp"
#include "union_find.hpp"
#include "solid_check_internal.hpp"

namespace meshbits {
namespace {

using fracture_detail::find_root;

struct Fracturer {
  const BooleanEngine& engine;
  std::span<const SolidMesh> cutters;
  std::vector<Box3> cutter_boxes;
  const FractureOptions& options;
  std::vector<std::vector<Box3>> triangle_boxes;  // per cutter, per triangle
  RepairOptions repair;                           // snap length and the input's vertices

  // True when some triangle of cutter j has a box touching `box`. When none does, the cutter's
  // surface does not meet the piece, which therefore lies wholly inside or wholly outside it and
  // stays one fragment: no boolean needed. O(cutter triangles).
  bool surface_may_touch(size_t j, const Box3& box) const {
    for (const Box3& b : triangle_boxes[j])
      if (b.overlaps(box)) return true;
    return false;
  }

  bool cancelled() const { return options.progress && options.progress->cancel.load(std::memory_order_relaxed); }

  // Applies cutters [first, end) to `piece`; appends the resulting fragments to `out`.
  Result<void> run(SolidMesh piece, size_t first, std::vector<SolidMesh>& out) const {
    Box3 box = bounds(piece);
    for (size_t j = first; j < cutters.size(); ++j) {
      if (!box.overlaps(cutter_boxes[j]) || !surface_may_touch(j, box)) continue;
      if (cancelled()) return Error{Status::kCancelled, "cancelled"};
      // The cutter cropped to the piece's box: the same cut, a smaller boolean (CutterCrop).
      std::optional<SolidMesh> cropped;
      if (j < options.crops.size() && options.crops[j]) {
        cropped = options.crops[j](box);
        if (cropped && cropped->triangle_count() == 0) continue;  // its surface misses the piece
      }
      auto parts = engine.split(piece, cropped ? *cropped : cutters[j]);
      if (options.progress) options.progress->splits.fetch_add(1, std::memory_order_relaxed);
      if (!parts) return Error{parts.error().status, "cutter " + std::to_string(j) + ": " + parts.error().message};
      std::vector<SolidMesh> pieces;
      for (SolidMesh* part : {&parts->inside, &parts->outside}) {
        if (part->triangle_count() == 0) continue;
        auto cleaned =
            remove_degenerate_triangles(*part, engine, "cutter " + std::to_string(j), repair);
        if (!cleaned) return cleaned.error();
        for (SolidMesh& c : connected_components(*cleaned)) pieces.push_back(std::move(c));
      }
      if (pieces.size() == 1) {  // this cutter missed or only re-meshed the piece
        piece = std::move(pieces[0]);
        box = bounds(piece);
        continue;
      }
      return run_all(std::move(pieces), j + 1, out);
    }
    out.push_back(std::move(piece));
    if (options.progress) options.progress->pieces.fetch_add(1, std::memory_order_relaxed);
    return {};
  }

  Result<void> run_all(std::vector<SolidMesh> pieces, size_t first, std::vector<SolidMesh>& out) const {
    // Work estimate: a split costs about (piece + cutter) triangles, and the cutters are often
    // larger than the pieces (a 64x64 slab is 8k triangles).
    size_t triangles = 0;
    for (const SolidMesh& p : pieces)
      triangles += p.triangle_count() + (first < cutters.size() ? cutters[first].triangle_count() : 0);
    std::vector<std::vector<SolidMesh>> results(pieces.size());
    std::vector<std::optional<Error>> errors(pieces.size());
    auto one = [&](size_t i) {
      auto r = run(std::move(pieces[i]), first, results[i]);
      if (!r) errors[i] = r.error();
    };
    if (options.threads != 1 && triangles >= options.parallel_min_triangles && pieces.size() > 1)
      tbb::parallel_for(size_t{0}, pieces.size(), one);
    else
      for (size_t i = 0; i < pieces.size(); ++i) one(i);
    for (size_t i = 0; i < pieces.size(); ++i)  // the first failing piece in order: deterministic
      if (errors[i] && errors[i]->status != Status::kCancelled) return *errors[i];
    for (size_t i = 0; i < pieces.size(); ++i)
      if (errors[i]) return *errors[i];
    for (auto& r : results)
      for (SolidMesh& f : r) out.push_back(std::move(f));
    return {};
  }
};

}  // namespace

std::vector<SolidMesh> connected_components(const SolidMesh& s) {
  const size_t nt = s.triangle_count(), nv = s.vertex_count();
  std::vector<SolidMesh> result;
  if (nt == 0) return result;
  // Faces around each vertex (CSR); the neighbour across edge a -> b is the face around b that
  // has edge b -> a.
  std::vector<uint32_t> start(nv + 1, 0), faces(3 * nt);
  for (uint32_t v : s.triangles) ++start[v + 1];
  for (size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  {
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (size_t t = 0; t < nt; ++t)
      for (int k = 0; k < 3; ++k) faces[fill[s.triangles[3 * t + k]]++] = static_cast<uint32_t>(t);
  }
  std::vector<uint32_t> parent(nt);
  std::iota(parent.begin(), parent.end(), 0u);
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = s.triangles[3 * t + k], b = s.triangles[3 * t + (k + 1) % 3];
      for (uint32_t i = start[b]; i < start[b + 1]; ++i) {
        const uint32_t f = faces[i];
        const uint32_t* v = &s.triangles[3 * size_t{f}];
        if ((v[0] == b && v[1] == a) || (v[1] == b && v[2] == a) || (v[2] == b && v[0] == a)) {
          const uint32_t ra = find_root(parent, static_cast<uint32_t>(t)), rb = find_root(parent, f);
          if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);  // root = smallest face
        }
      }
    }
  std::vector<uint32_t> component_of_root(nt, UINT32_MAX);
  std::vector<uint32_t> component(nt);
  for (size_t t = 0; t < nt; ++t) {
    const uint32_t root = find_root(parent, static_cast<uint32_t>(t));
    if (component_of_root[root] == UINT32_MAX) {
      component_of_root[root] = static_cast<uint32_t>(result.size());
      result.emplace_back();
    }
    component[t] = component_of_root[root];
  }
  if (result.size() == 1) {
    result[0] = s;
    if (result[0].interior.empty()) result[0].interior.assign(nt, 0);
    return result;
  }
  std::vector<uint32_t> remap(s.vertex_count(), UINT32_MAX);
  std::vector<uint32_t> owner(s.vertex_count(), UINT32_MAX);
  for (size_t t = 0; t < nt; ++t) {
    SolidMesh& c = result[component[t]];
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = s.triangles[3 * t + k];
      if (owner[v] != component[t]) {  // first use in this component (a vertex may be in several)
        owner[v] = component[t];
        remap[v] = static_cast<uint32_t>(c.vertex_count());
        c.positions.insert(c.positions.end(), {s.positions[3 * v], s.positions[3 * v + 1], s.positions[3 * v + 2]});
      }
      c.triangles.push_back(remap[v]);
    }
    c.interior.push_back(s.is_interior(t) ? 1 : 0);
  }
  return result;
}

namespace {
Result<std::vector<SolidMesh>> fracture_here(const SolidMesh& mesh, std::span<const SolidMesh> cutters,
                                             const BooleanEngine& engine,
                                             const FractureOptions& options) {
  if (options.check_input)
    if (auto r = check_solid(mesh, engine, "mesh"); !r) return r.error();
  const Box3 mesh_box = bounds(mesh);
  const PositionSet input_vertices(mesh);
  Fracturer f{engine, cutters, {}, options, {}, {}};
  f.repair.fixed = &input_vertices;
  f.repair.snap_length = options.snap_length > 0    ? options.snap_length
                         : options.snap_length == 0 ? std::ldexp(mesh_box.diagonal(), -22)
                                                    : 0;
  f.cutter_boxes.reserve(cutters.size());
  for (size_t j = 0; j < cutters.size(); ++j) {
    const std::string name = "cutter " + std::to_string(j);
    if (options.check_cutters) {
      auto r = options.cutters_from_builders ? check_closed(cutters[j], name)
                                             : fracture_detail::check_solid_hinted(
                                                   cutters[j], engine, name,
                                                   fracture_detail::kCutterSelfIntersectionHint);
      if (!r) return r.error();
    }
    f.cutter_boxes.push_back(bounds(cutters[j]));
    auto& boxes = f.triangle_boxes.emplace_back(cutters[j].triangle_count());
    for (size_t t = 0; t < cutters[j].triangle_count(); ++t)
      for (int k = 0; k < 3; ++k) boxes[t].extend(cutters[j].vertex(cutters[j].triangles[3 * t + k]));
    if (!f.cutter_boxes.back().overlaps(mesh_box))
      return Error{Status::kInvalidArgument,
                   name + ": lies outside the mesh's bounding box, so it would cut nothing (move it or remove it)"};
  }
  // The finishing test's sources (docs/fragments.md, "Which faces the finishing test checks"): a
  // fragment face that is exactly a triangle of the mesh or of cutter j (as a point set) is not
  // tested against the other faces of the same solid, since that solid does not intersect itself
  // (the mesh is checked, the cutters checked or built so). Every other pair is: faces that cuts or
  // repairs made, and pairs of faces of two different solids (an unrefined mesh face and an
  // unrefined face of cutter j crossed, CGAL would have refined both when cutter j split their
  // piece; but a repair may remake a refined face, so this is tested rather than assumed). Crops
  // keep the cutter's triangles bit for bit over the piece, so they are found in the full cutter.
  std::optional<SourceTriangles> sources;
  if (options.repair_self_intersections) {
    std::vector<const SolidMesh*> solids{&mesh};
    for (const SolidMesh& c : cutters) solids.push_back(&c);
    sources.emplace(std::move(solids));
    f.repair.sources = &*sources;
  }
  std::vector<SolidMesh> out;
  Result<void> r;
  auto go = [&] { r = f.run(mesh, 0, out); };
  if (options.threads > 1) {
    tbb::task_arena arena(static_cast<int>(options.threads));
    arena.execute(go);
  } else {
    go();
  }
  if (!r) return r.error();
  if (options.progress) options.progress->total.store(options.progress->first_index.load() + out.size());
  // Per-fragment finishing, in parallel when large; errors reported for the first fragment in order.
  std::vector<std::optional<Error>> errors(out.size());
  auto finish = [&](size_t i) {
    if (f.cancelled()) {
      errors[i] = Error{Status::kCancelled, "cancelled"};
      return;
    }
    SolidMesh& piece = out[i];
    const std::string name = "fragment " + std::to_string(i);
    if (piece.interior.empty()) piece.interior.assign(piece.triangle_count(), 0);
    auto apply = [&](Result<SolidMesh> step) {  // keeps the result, or records the error
      const bool ok = step.ok();
      if (ok) piece = std::move(step).value();
      else errors[i] = step.error();
      return ok;
    };
    if (options.round_to_float && !apply(round_solid_to_float(piece, engine, name, f.repair)))
      return;
    if (options.repair_self_intersections &&
        !apply(repair_self_intersections(piece, engine, name, f.repair)))
      return;
    if (options.check_fragments)
      if (auto ok = check_solid(piece, engine, name); !ok) {
        errors[i] = ok.error();
        return;
      }
    if (options.progress) {
      options.progress->finished.fetch_add(1);
      if (options.progress->on_fragment) options.progress->on_fragment(options.progress->first_index.load() + i, piece);
    }
  };
  size_t triangles = 0;
  for (const SolidMesh& piece : out) triangles += piece.triangle_count();
  auto finish_all = [&] {
    if (options.threads != 1 && triangles >= options.parallel_min_triangles && out.size() > 1)
      tbb::parallel_for(size_t{0}, out.size(), finish);
    else
      for (size_t i = 0; i < out.size(); ++i) finish(i);
  };
  if (options.threads > 1) {
    tbb::task_arena arena(static_cast<int>(options.threads));
    arena.execute(finish_all);
  } else {
    finish_all();
  }
  for (auto& e : errors)  // a real error first, then a cancellation
    if (e && e->status != Status::kCancelled) return *e;
  for (auto& e : errors)
    if (e) return *e;
  return out;
}

}  // namespace

// options.threads bounds everything, the engine's own TBB work included (the whole-mesh
// self-intersection test of check_solid() runs on the caller's arena): 1 keeps it all on this
// thread, n runs in an arena of n; 0 uses the caller's arena.
Result<std::vector<SolidMesh>> fracture(const SolidMesh& mesh, std::span<const SolidMesh> cutters,
                                        const BooleanEngine& engine,
                                        const FractureOptions& options) {
  if (options.threads == 0) return fracture_here(mesh, cutters, engine, options);
  std::optional<Result<std::vector<SolidMesh>>> r;
  tbb::task_arena arena(static_cast<int>(options.threads));
  arena.execute([&] { r.emplace(fracture_here(mesh, cutters, engine, options)); });
  return std::move(*r);
}

}  // namespace meshbits
