// fracture_surface(): surface mode, open pieces cut without caps (meshbits/fracture/fragments.hpp).
#include <string>
#include <utility>
#include <vector>

#include "meshbits/fracture/fragments.hpp"

namespace meshbits {
namespace {

// Drops the triangles `keep` refuses and the vertices no triangle uses (order kept).
template <class Keep>
SolidMesh filter_triangles(const SolidMesh& s, Keep keep) {
  SolidMesh out;
  std::vector<uint32_t> remap(s.vertex_count(), UINT32_MAX);
  for (size_t t = 0; t < s.triangle_count(); ++t) {
    if (!keep(t)) continue;
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = s.triangles[3 * t + k];
      if (remap[v] == UINT32_MAX) {
        remap[v] = static_cast<uint32_t>(out.vertex_count());
        out.positions.insert(out.positions.end(),
                             {s.positions[3 * v], s.positions[3 * v + 1], s.positions[3 * v + 2]});
      }
      out.triangles.push_back(remap[v]);
    }
    out.interior.push_back(s.is_interior(t) ? 1 : 0);
  }
  return out;
}

SolidMesh without_zero_area(const SolidMesh& s, const BooleanEngine& engine) {
  return filter_triangles(s, [&](size_t t) {
    const uint32_t* v = &s.triangles[3 * t];
    return v[0] != v[1] && v[1] != v[2] && v[0] != v[2] &&
           !engine.is_degenerate_triangle(s.vertex(v[0]), s.vertex(v[1]), s.vertex(v[2]));
  });
}

}  // namespace

Result<std::vector<SolidMesh>> fracture_surface(const SolidMesh& surface,
                                                std::span<const SolidMesh> cutters,
                                                const BooleanEngine& engine,
                                                const FractureOptions& options) {
  std::vector<SolidMesh> pieces;
  pieces.push_back(without_zero_area(surface, engine));
  if (pieces[0].triangle_count() == 0) return std::vector<SolidMesh>{};
  for (size_t j = 0; j < cutters.size(); ++j) {
    const SolidMesh& cutter = cutters[j];
    const Box3 cutter_box = bounds(cutter);
    std::vector<Box3> triangle_boxes(cutter.triangle_count());
    for (size_t t = 0; t < cutter.triangle_count(); ++t)
      for (int k = 0; k < 3; ++k)
        triangle_boxes[t].extend(cutter.vertex(cutter.triangles[3 * t + k]));
    std::vector<SolidMesh> next;
    for (SolidMesh& piece : pieces) {
      const Box3 box = bounds(piece);
      bool touches = box.overlaps(cutter_box);
      if (touches) {
        touches = false;
        for (const Box3& b : triangle_boxes)
          if (b.overlaps(box)) {
            touches = true;
            break;
          }
      }
      if (!touches) {
        next.push_back(std::move(piece));
        continue;
      }
      if (options.progress && options.progress->cancel.load(std::memory_order_relaxed))
        return Error{Status::kCancelled, "cancelled"};
      Result<SplitResult> parts = engine.split_surface(piece, cutter);
      if (options.progress) options.progress->splits.fetch_add(1, std::memory_order_relaxed);
      if (!parts)
        return Error{parts.status(), std::string("cutter ")
                                         .append(std::to_string(j))
                                         .append(": ")
                                         .append(parts.error().message)};
      std::vector<SolidMesh> split;
      for (SolidMesh* part : {&parts->inside, &parts->outside}) {
        if (part->triangle_count() == 0) continue;
        for (SolidMesh& c : connected_components(without_zero_area(*part, engine)))
          split.push_back(std::move(c));
      }
      for (SolidMesh& c : split) next.push_back(std::move(c));
    }
    pieces = std::move(next);
  }
  for (SolidMesh& piece : pieces) {
    if (options.round_to_float) {
      for (double& c : piece.positions) {
        const float f[1] = {static_cast<float>(c)};  // through memory: STYLE.md (GCC 12.2 SLP)
        c = double{f[0]};
      }
      piece = without_zero_area(piece, engine);
    }
    canonicalize(piece);
  }
  std::erase_if(pieces, [](const SolidMesh& p) { return p.triangle_count() == 0; });
  if (FractureProgress* progress = options.progress) {  // the job API's counters and stream
    if (progress->cancel.load(std::memory_order_relaxed)) return Error{Status::kCancelled, "cancelled"};
    progress->pieces.fetch_add(pieces.size());
    progress->total.store(progress->first_index.load() + pieces.size());
    for (size_t i = 0; i < pieces.size(); ++i) {
      progress->finished.fetch_add(1);
      if (progress->on_fragment) progress->on_fragment(progress->first_index.load() + i, pieces[i]);
    }
  }
  return pieces;
}

}  // namespace meshbits
