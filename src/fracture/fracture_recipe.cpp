// Recipes end to end: the fracture record in a container and a recipe's cutters as solids
// (include/meshbits/fracture/fracture_recipe.hpp).
#include "meshbits/fracture/fracture_recipe.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include <tbb/parallel_for.h>

#include "meshbits/fracture/boolean.hpp"
#include "meshbits/fracture/cutter.hpp"
#include "meshbits/fracture/noise.hpp"
#include "volume_internal.hpp"
#include "solid_check_internal.hpp"

namespace meshbits {
namespace {

Vec3d to_double(const Vec3f& v) { return {double{v[0]}, double{v[1]}, double{v[2]}}; }

double distance(const Vec3f& a, const Vec3f& b) {
  const double dx = double{a[0]} - b[0], dy = double{a[1]} - b[1], dz = double{a[2]} - b[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

std::string plural(size_t n, const char* one, const char* many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

std::string element_name(const char* list, size_t i) { return std::string(list) + "[" + std::to_string(i) + "]"; }

Error prefixed(const std::string& element, const Error& e) { return Error{e.status, element + ": " + e.message}; }

// Default sheet cell: this many mean mesh edges. Measured on the 172,800-triangle sphere
// (bench_fracture BM_RecipeRebuild, loaded machine): a 4 x 4 plane (80 triangles, cells of ~60
// mesh edges) cuts as fast as the same plane refined to 32 x 32 (263 vs 283 ms best, 1.25-1.3x
// raw CGAL either way), and refining a 64 x 64 plane to 128 x 128 made it slower. So planes are
// only refined when a cell would span more than this many edges; the slowdown the issue measured
// is a cylinder's (long side triangles), which the builder's axial rings prevent.
constexpr double kPlaneCellEdges = 64;

// Refinement factor of a plane's grid: sub-cells per coarse cell and side.
uint32_t plane_refinement(const PlaneCutter& plane, double target_cell, uint32_t max_cells) {
  if (!(target_cell > 0) || !std::isfinite(target_cell)) return 1;
  const auto& c = plane.corners;
  const double side = std::max({distance(c[0], c[1]), distance(c[1], c[2]), distance(c[2], c[3]), distance(c[3], c[0])});
  const double coarse = side / plane.quality;
  const double want = std::ceil(coarse / target_cell);
  const uint32_t cap = std::max<uint32_t>(1, std::max(max_cells, plane.quality) / plane.quality);
  if (!(want > 1)) return 1;
  return want >= cap ? cap : static_cast<uint32_t>(want);
}

Result<SolidMesh> build_plane(const Recipe& recipe, const PlaneCutter& plane, const Box3& mesh_box,
                              uint32_t refine, uint64_t max_triangles,
                              const BooleanEngine* engine, CutterCrop* crop) {
  PlaneCutterParams p;
  p.max_triangles = max_triangles;
  p.engine = engine;
  for (size_t k = 0; k < 4; ++k) p.corners[k] = to_double(plane.corners[k]);
  const uint32_t q = plane.quality;
  p.quality = q * refine;
  if (plane.noise < 0) return make_plane_cutter(p, mesh_box, crop);
  // The noise at the recipe's (q + 1)^2 grid points, rows in parallel (pure evaluation: the same
  // values as a sequential loop). Sample parameters are computed as the builder computes its own
  // (-1 + 2i/q in double), then passed to the float evaluator.
  const uint32_t side = q + 1;
  std::vector<double> samples(size_t{side} * side);
  // A row at once through the batch evaluator: plane_displacement()'s values bit for bit
  // (strength * eval_noise(graph, u, v)).
  const bool has_noise = static_cast<size_t>(plane.noise) < recipe.noises.size();
  auto row = [&](size_t j) {
    if (!has_noise) return;  // plane_displacement() is 0
    const float v = static_cast<float>(-1 + 2.0 * static_cast<double>(j) / q);
    std::vector<float> uv(2 * size_t{side}), out(side);
    for (uint32_t i = 0; i <= q; ++i) {
      uv[2 * i] = static_cast<float>(-1 + 2.0 * i / q);
      uv[2 * i + 1] = v;
    }
    eval_noise_2d(recipe.noises[static_cast<size_t>(plane.noise)], uv, out);
    for (uint32_t i = 0; i <= q; ++i) samples[j * side + i] = double{plane.strength * out[i]};
  };
  if (samples.size() >= 4096)
    tbb::parallel_for(size_t{0}, size_t{side}, row);
  else
    for (size_t j = 0; j < side; ++j) row(j);
  const uint32_t f = refine, fine = q * refine;
  p.displacement = [&samples, f, fine, q, side](double u, double v) -> double {
    const auto I = static_cast<uint32_t>(std::lround((u + 1) * 0.5 * fine));
    const auto J = static_cast<uint32_t>(std::lround((v + 1) * 0.5 * fine));
    if (I % f == 0 && J % f == 0) return samples[size_t{J / f} * side + I / f];  // a recipe grid point: exact
    // Inside coarse cell (ci, cj): linear over the grid triangle that holds the point (cells are
    // split along their (i, j) -> (i+1, j+1) diagonal, like the builder's).
    const uint32_t ci = std::min(I / f, q - 1), cj = std::min(J / f, q - 1);
    const double a = static_cast<double>(I - ci * f) / f, b = static_cast<double>(J - cj * f) / f;
    const double d00 = samples[size_t{cj} * side + ci], d10 = samples[size_t{cj} * side + ci + 1];
    const double d01 = samples[size_t{cj + 1} * side + ci], d11 = samples[size_t{cj + 1} * side + ci + 1];
    if (a >= b) return (1 - a) * d00 + (a - b) * d10 + b * d11;
    return (1 - b) * d00 + (b - a) * d01 + a * d11;
  };
  return make_plane_cutter(p, mesh_box, crop);  // the crop keeps the sheet, not `samples`
}

Result<SolidMesh> build_cylinder(const Recipe& recipe, const CylinderCutter& cyl, CutterCrop* crop) {
  CylinderCutterParams p;
  p.center0 = to_double(cyl.centers[0]);
  p.center1 = to_double(cyl.centers[1]);
  p.radius0 = cyl.radii[0];
  p.radius1 = cyl.radii[1];
  p.segments = cyl.quality;
  if (cyl.noise >= 0) {
    // The builder's frame is cylinder_frame()'s and its angles are radians, as the recipe's.
    p.displacement = [&recipe, &cyl](double angle, double t) {
      return double{cylinder_displacement(recipe, cyl, static_cast<float>(angle), static_cast<float>(t))};
    };
  }
  return make_cylinder_cutter(p, crop);
}

// With a non-empty `region` (the mesh's box), only the samples volume_sample_range() keeps for it
// are evaluated (a rock carved out of a cube's corner needs a fraction of its grid): the cutter
// is then its crop to the region, which cuts a mesh inside it exactly as the whole one does.
Result<SolidMesh> build_volume(const Recipe& recipe, const VolumeCutter& vol,
                               uint64_t max_triangles, CutterCrop* crop, const Box3& region) {
  const uint32_t q = vol.quality;
  const double spacing = 2.0 / (q - 1);
  constexpr double kRadians = std::numbers::pi / 180.0;  // the recipe's rotations are degrees
  VolumeCutterParams p;
  p.max_triangles = max_triangles;
  p.quality = q;
  p.threshold = vol.threshold;
  p.position = to_double(vol.position);
  p.scale = vol.scale;
  p.euler = {vol.rotation[0] * kRadians, vol.rotation[1] * kRadians, vol.rotation[2] * kRadians};
  p.region = region;
  VolumeSampleRange range;
  range.all = true;
  if (!region.empty()) range = volume_sample_range(p, region);
  // Sample the field on the builder's grid (-1 + spacing * i, x fastest) in parallel, the
  // samples the region needs only; the builder takes the table over as its grid.
  // A slab's samples go through the batch evaluator at once (the same values as
  // volume_density() point by point: eval_noise()'s batch form is bit-identical).
  std::vector<double> values(size_t{q} * q * q);
  const bool has_noise = vol.noise >= 0 && static_cast<size_t>(vol.noise) < recipe.noises.size();
  auto slab = [&](size_t k) {
    if (!has_noise) return;  // volume_density() is 0 (the table starts at 0)
    const float z = static_cast<float>(-1 + spacing * static_cast<double>(k));
    std::vector<float> xyz;
    std::vector<size_t> at;  // index in `values` of each point
    xyz.reserve(3 * size_t{q} * q);
    at.reserve(size_t{q} * q);
    for (uint32_t j = 0; j < q; ++j) {
      const float y = static_cast<float>(-1 + spacing * j);
      for (uint32_t i = 0; i < q; ++i) {
        if (!range.all && !range.contains(i, j, static_cast<uint32_t>(k))) continue;  // not needed
        const float x = static_cast<float>(-1 + spacing * i);
        xyz.insert(xyz.end(), {x, y, z});
        at.push_back((k * q + j) * q + i);
      }
    }
    std::vector<float> out(at.size());
    eval_noise(recipe.noises[static_cast<size_t>(vol.noise)], xyz, out);
    for (size_t m = 0; m < at.size(); ++m) values[at[m]] = double{out[m]};
  };
  if (values.size() >= 4096)
    tbb::parallel_for(size_t{0}, size_t{q}, slab);
  else
    for (size_t k = 0; k < q; ++k) slab(k);
  // The crop keeps the samples (moved, not copied).
  Result<SolidMesh> solid = make_volume_cutter_from_samples(p, std::move(values), crop);
  // Nothing of the volume over the region: build it whole, for make_recipe_cutters()' own
  // messages (the cutter is empty, or lies outside the mesh's box).
  if (!region.empty() && (!solid || !bounds(*solid).overlaps(region)))
    return build_volume(recipe, vol, max_triangles, crop, Box3{});
  return solid;
}

std::string box_text(const Box3& b) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "[%g, %g, %g] .. [%g, %g, %g]", b.min[0], b.min[1], b.min[2], b.max[0], b.max[1],
                b.max[2]);
  return buf;
}

// "cutter 3: ..." -> "cylinders[0] (cutter 3): ..." for messages of fracture().
Error name_cutter(const Error& e, const RecipeCutters& cutters) {
  const std::string& m = e.message;
  const std::string key = "cutter ";
  if (m.rfind(key, 0) != 0) return e;
  size_t end = key.size();
  while (end < m.size() && m[end] >= '0' && m[end] <= '9') ++end;
  if (end == key.size()) return e;
  const unsigned long j = std::stoul(m.substr(key.size(), end - key.size()));
  if (j >= cutters.elements.size()) return e;
  return Error{e.status, cutters.elements[j] + " (" + m.substr(0, end) + ")" + m.substr(end)};
}

}  // namespace

Result<Record> make_fracture_record(const Recipe& recipe, const BoundingBox& frame, std::string name) {
  Result<std::vector<uint8_t>> bytes = encode(recipe, frame);
  if (!bytes) return bytes.error();
  Record r;
  r.type = RecordType::kFracture;
  r.name = std::move(name);
  r.body = std::move(*bytes);
  return r;
}

Result<Recipe> read_fracture_record(const Record& record, const BoundingBox& frame) {
  if (record.type != RecordType::kFracture)
    return Error{Status::kInvalidArgument, "record '" + record.name + "' is a " + record_type_name(record.type) +
                                               " record, not a fracture record"};
  Result<Recipe> r = decode(record.body, frame);
  if (!r) return Error{r.status(), "fracture record '" + record.name + "': " + r.error().message};
  return r;
}

std::string describe_recipe(const Recipe& r) {
  return plural(r.planes.size(), "plane", "planes") + ", " + plural(r.cylinders.size(), "cylinder", "cylinders") +
         ", " + plural(r.volumes.size(), "volume", "volumes") + ", " +
         plural(r.noises.size(), "noise graph", "noise graphs");
}

double typical_edge_length(const SolidMesh& mesh) {
  const size_t nt = mesh.triangle_count();
  if (nt == 0) return 0;
  double sum = 0;
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      const Vec3d a = mesh.vertex(mesh.triangles[3 * t + k]), b = mesh.vertex(mesh.triangles[3 * t + (k + 1) % 3]);
      sum += std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
    }
  return sum / (3.0 * static_cast<double>(nt));
}

Result<RecipeCutters> make_recipe_cutters(const Recipe& recipe, const SolidMesh& mesh, const RecipeCutterOptions& options) {
  const Box3 box = bounds(mesh);
  if (box.empty()) return Error{Status::kInvalidMesh, "mesh: no triangles to cut"};
  // The box of float32 vertices is exact in float; cutters entirely outside it are refused.
  BoundingBox fbox;
  for (size_t k = 0; k < 3; ++k) {
    fbox.min[k] = static_cast<float>(box.min[k]);
    fbox.max[k] = static_cast<float>(box.max[k]);
  }
  if (Result<void> v = validate_recipe(recipe, &fbox); !v) return v.error();
  if (options.full_check && options.engine == nullptr)
    return Error{Status::kInvalidArgument,
                 "make_recipe_cutters: full_check needs RecipeCutterOptions::engine"};
  const double target = options.tessellation.plane_cell > 0 ? options.tessellation.plane_cell
                                                              : kPlaneCellEdges * typical_edge_length(mesh);
  // The recipe's estimate is within kMaxRecipeTriangles (validate_recipe); what the estimate cannot
  // know (a refined plane grid, taller walls, a volume's surface) is counted by the builders
  // against what is left of the limit, before they allocate it.
  const RecipeCost cost = estimate_recipe_cost(recipe);
  uint64_t built = 0;
  const std::string limit_text =
      " (the limit kMaxRecipeTriangles = " + std::to_string(kMaxRecipeTriangles) +
      " counts the triangles of all cutters of a recipe; lower the quality)";
  auto left = [&]() { return kMaxRecipeTriangles - built; };
  RecipeCutters out;
  CutterCrop crop;  // of the cutter being added
  auto add = [&](std::string element, Result<SolidMesh> solid, uint32_t cells) -> Result<void> {
    if (!solid) {
      Error e = prefixed(element, solid.error());
      if (e.message.find("more than the allowed") != std::string::npos) e.message += limit_text;
      return e;
    }
    built += solid->triangle_count();
    const Result<void> ok = options.full_check
                                ? fracture_detail::check_solid_hinted(
                                      *solid, *options.engine, element,
                                      fracture_detail::kCutterSelfIntersectionHint)
                            : options.check_closed ? check_closed(*solid, element)
                                                   : Result<void>{};
    if (!ok) return ok.error();
    const Box3 cb = bounds(*solid);
    if (!cb.overlaps(box))
      return Error{Status::kInvalidArgument, element + ": the cutter " + box_text(cb) +
                                                 " lies outside the mesh's bounding box " + box_text(box) +
                                                 ", so it would cut nothing (move it onto the mesh or remove it)"};
    out.solids.push_back(std::move(*solid));
    out.elements.push_back(std::move(element));
    out.cells.push_back(cells);
    out.crops.push_back(std::move(crop));
    crop = {};
    return {};
  };
  for (size_t i = 0; i < recipe.planes.size(); ++i) {
    const PlaneCutter& p = recipe.planes[i];
    const uint32_t f = plane_refinement(p, target, options.tessellation.max_plane_cells);
    if (auto r = add(element_name("planes", i),
                     build_plane(recipe, p, box, f, std::max<uint64_t>(left(), 1), options.engine, &crop),
                     p.quality * f);
        !r)
      return r.error();
  }
  for (size_t i = 0; i < recipe.cylinders.size(); ++i) {
    const CylinderCutter& c = recipe.cylinders[i];
    if (const uint64_t n = cost.cutters[recipe.planes.size() + i].triangles; n > left())
      return Error{Status::kInvalidArgument,
                   element_name("cylinders", i) + ": cylinder cutter: it would have " +
                       std::to_string(n) + " triangles, more than the allowed " +
                       std::to_string(left()) + " triangles" + limit_text};
    if (auto r = add(element_name("cylinders", i), build_cylinder(recipe, c, &crop), c.quality); !r) return r.error();
  }
  for (size_t i = 0; i < recipe.volumes.size(); ++i) {
    const VolumeCutter& v = recipe.volumes[i];
    if (auto r = add(element_name("volumes", i),
                     build_volume(recipe, v, std::max<uint64_t>(left(), 1), &crop, box), v.quality);
        !r)
      return r.error();
  }
  return out;
}

Result<std::vector<SolidMesh>> fracture_with_recipe_cutters(const SolidMesh& mesh,
                                                            const RecipeCutters& cutters,
                                                            const BooleanEngine& engine,
                                                            const FractureOptions& options) {
  FractureOptions o = options;
  o.check_cutters = false;  // make_recipe_cutters() checked every one
  if (o.crops.empty()) o.crops = cutters.crops;
  Result<std::vector<SolidMesh>> r = fracture(mesh, cutters.solids, engine, o);
  if (!r) return name_cutter(r.error(), cutters);
  return r;
}

Result<std::vector<SolidMesh>> fracture_recipe(const SolidMesh& mesh, const Recipe& recipe,
                                               const BooleanEngine& engine,
                                               const FractureRecipeOptions& options) {
  RecipeCutterOptions co = options.cutters;
  if (co.engine == nullptr) co.engine = &engine;
  Result<RecipeCutters> cutters = make_recipe_cutters(recipe, mesh, co);
  if (!cutters) return cutters.error();
  return fracture_with_recipe_cutters(mesh, *cutters, engine, options.fracture);
}

}  // namespace meshbits
