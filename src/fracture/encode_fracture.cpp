// The fracture use cases on in-memory meshes (include/meshbits/fracture/encode_fracture.hpp).
#include "meshbits/fracture/encode_fracture.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <string>
#include <utility>

#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include "meshbits/core/reservoir.hpp"
#include "meshbits/fracture/fragment_attributes.hpp"
#include "meshbits/fracture/solid_mesh.hpp"

namespace meshbits {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// The cutter options with `engine` for the checks that need one, unless the caller set another.
RecipeCutterOptions with_engine(RecipeCutterOptions options, const BooleanEngine& engine) {
  if (!options.engine) options.engine = &engine;
  return options;
}

// decode_fracture()'s cutters: no closedness re-check (the builders guarantee it; encode checked
// the same cutters), unless full_check asks for the whole check.
RecipeCutterOptions decode_cutter_options(RecipeCutterOptions options, const BooleanEngine& engine) {
  options = with_engine(std::move(options), engine);
  options.check_closed = false;
  return options;
}

// Records the failing step (when the caller asked) and returns the error as a Result<T>.
class Failing {
 public:
  explicit Failing(FractureFailure* failure) : failure_(failure) {}
  Error operator()(FractureStep step, Error e) const {
    if (failure_) failure_->step = step;
    return e;
  }
  void record(std::string name) const {
    if (failure_) failure_->record = std::move(name);
  }

 private:
  FractureFailure* failure_;
};

// The arrays of a mesh from a caller: shapes and indices (untrusted), and at least one triangle.
Result<void> check_arrays(std::span<const float> positions, std::span<const uint32_t> triangles) {
  if (positions.size() % 3 != 0)
    return {Status::kInvalidArgument, "positions: " + std::to_string(positions.size()) +
                                          " floats is not a multiple of 3 (x, y, z per vertex)"};
  if (triangles.size() % 3 != 0)
    return {Status::kInvalidArgument,
            "triangles: " + std::to_string(triangles.size()) + " indices is not a multiple of 3"};
  const size_t vertices = positions.size() / 3;
  for (size_t i = 0; i < triangles.size(); ++i) {
    if (triangles[i] >= vertices) {
      std::string what = "triangle ";
      what += std::to_string(i / 3);
      what += ": vertex ";
      what += std::to_string(triangles[i]);
      what += " out of range (the mesh has ";
      what += std::to_string(vertices);
      what += " vertices)";
      return {Status::kInvalidMesh, std::move(what)};
    }
  }
  if (triangles.empty())
    return {Status::kInvalidMesh,
            "the mesh has no triangles (fracture needs a closed triangle mesh)"};
  return {};
}

// The solid the fracture record cuts: every triangle (welded by position) in the mesh's own
// coordinates. Indices must have been checked (check_arrays).
SolidMesh solid_of(std::span<const float> positions, std::span<const uint32_t> triangles) {
  Mesh m;
  m.positions.assign(positions.begin(), positions.end());
  m.triangles.assign(triangles.begin(), triangles.end());
  return solid_from_mesh(m);
}

BoundingBox to_bbox(const Box3& b) {
  BoundingBox out;
  for (size_t k = 0; k < 3; ++k) {
    out.min[k] = static_cast<float>(b.min[k]);
    out.max[k] = static_cast<float>(b.max[k]);
  }
  return out;
}

// Volume centroid of a closed solid, tetrahedra fanned from `origin`. `volume` receives the
// signed volume computed from the same origin (so fragment volumes add up exactly as faces cancel).
Vec3d centroid(const SolidMesh& m, const Vec3d& origin, double& volume) {
  double v = 0, c[3] = {0, 0, 0};
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    Vec3d p[3];
    for (int k = 0; k < 3; ++k) {
      const Vec3d q = m.vertex(m.triangles[3 * t + k]);
      p[k] = {q[0] - origin[0], q[1] - origin[1], q[2] - origin[2]};
    }
    const double d = (p[0][0] * (p[1][1] * p[2][2] - p[1][2] * p[2][1]) -
                      p[0][1] * (p[1][0] * p[2][2] - p[1][2] * p[2][0]) +
                      p[0][2] * (p[1][0] * p[2][1] - p[1][1] * p[2][0])) /
                     6;
    v += d;
    for (int a = 0; a < 3; ++a) c[a] += d * (p[0][a] + p[1][a] + p[2][a]) / 4;
  }
  volume = v;
  if (v == 0) return origin;
  return {origin[0] + c[0] / v, origin[1] + c[1] / v, origin[2] + c[2] / v};
}

// The explode rule's ingredients (DecodeFractureOptions::explode): the vector area of the faces
// that came from the input surface, and the area of the cut faces.
struct ExplodeDirection {
  Vec3d area{0, 0, 0};
  double cut_area = 0;
  double length() const {
    return std::sqrt(area[0] * area[0] + area[1] * area[1] + area[2] * area[2]);
  }
};
ExplodeDirection explode_direction(const SolidMesh& m) {
  ExplodeDirection d;
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    const Vec3d a = m.vertex(m.triangles[3 * t]), b = m.vertex(m.triangles[3 * t + 1]),
                c = m.vertex(m.triangles[3 * t + 2]);
    const Vec3d u{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const Vec3d n{(u[1] * v[2] - u[2] * v[1]) / 2, (u[2] * v[0] - u[0] * v[2]) / 2,
                  (u[0] * v[1] - u[1] * v[0]) / 2};
    if (m.is_interior(t)) {
      d.cut_area += std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    } else {
      for (int k = 0; k < 3; ++k) d.area[k] += n[k];
    }
  }
  return d;
}

struct FoundRecipe {
  std::string record;
  Recipe recipe;
};

// Locate, find_record, frame, decode (decode_fracture_recipe()), reporting the step.
Result<FoundRecipe> find_and_decode(std::span<const float> positions, std::string_view name,
                                    const Failing& failing) {
  if (positions.size() % 3 != 0)
    return failing(
        FractureStep::kMesh,
        {Status::kInvalidArgument, "positions: " + std::to_string(positions.size()) +
                                       " floats is not a multiple of 3 (x, y, z per vertex)"});
  const Reservoir res(positions);
  Result<LocatedPayload> payload = read_payload(res);
  if (!payload) {
    // The frame of a fracture record is the encode's: a relabelled file is refused, not decoded
    // in the wrong frame (docs/format.md section 6).
    if (Result<LocatedPayload> other = locate_relabelled(positions); other) {
      std::string m = "the payload was found with the file's axes relabelled ";
      m += other->axes.describe();
      m += " since the encode; fracture records are not decoded from a relabelled file (relabel "
           "the axes back first, e.g. export with the up axis the file was encoded with)";
      return failing(FractureStep::kPayload, {Status::kUnsupported, m});
    }
  }
  if (!payload) return failing(FractureStep::kPayload, payload.error());
  const Container& c = payload->container;
  Result<const Record*> rec = find_record(c, RecordType::kFracture, name);
  if (!rec) return failing(FractureStep::kRecord, rec.error());
  failing.record((*rec)->name);
  Result<Recipe> recipe = read_fracture_record(**rec, fracture_frame(res, c.settings));
  if (!recipe) return failing(FractureStep::kDecode, recipe.error());
  return FoundRecipe{(*rec)->name, std::move(*recipe)};
}

}  // namespace

std::string fragment_name(size_t i, size_t count) {
  const size_t digits = std::max<size_t>(3, std::to_string(count == 0 ? 0 : count - 1).size());
  const std::string number = std::to_string(i);
  std::string name = "fragment_";
  name.append(digits - std::min(number.size(), digits), '0');
  name += number;
  return name;
}


Result<EncodeFractureReport> encode_fracture(MeshRef mesh, const Recipe& recipe,
                                             const BooleanEngine& engine,
                                             const EncodeFractureOptions& options,
                                             FractureFailure* failure) {
  const Failing failing(failure);
  if (failure) *failure = {FractureStep::kNone, options.name};
  const std::span<float> xyz = mesh.positions;
  if (Result<void> ok = check_arrays(xyz, mesh.triangles); !ok)
    return failing(FractureStep::kMesh, ok.error());
  const Reservoir res(xyz);  // the original bits: they restore the positions after a late failure
  if (const size_t bad = res.stats().nonfinite; bad != 0)
    return failing(FractureStep::kMesh,
                   {Status::kInvalidMesh, std::to_string(bad) + " position coordinate" +
                                              (bad == 1 ? " is" : "s are") + " NaN or infinite"});
  const SolidMesh solid = solid_of(xyz, mesh.triangles);
  PrepareMeshOptions po;
  po.surface = options.surface;
  Result<PreparedMesh> prepared = prepare_mesh(solid, engine, po);
  if (!prepared) return failing(FractureStep::kMesh, prepared.error());
  const BoundingBox mesh_box = to_bbox(bounds(solid));
  if (Result<void> ok = validate_recipe(recipe, &mesh_box); !ok)
    return failing(FractureStep::kRecipe, ok.error());

  // The settings the embed will use (those of a container already there, else the default): the
  // frame depends on them.
  Result<LocatedPayload> existing = read_payload(res);
  if (!existing.ok() && existing.status() != Status::kNoPayload && !options.discard_damaged)
    return failing(FractureStep::kPayload, existing.error());
  const ReservoirSettings settings = options.settings ? *options.settings
                                     : existing.ok()    ? existing->container.settings
                                                        : res.default_settings();
  if (!settings.valid())
    return failing(FractureStep::kOptions,
                   Error{Status::kInvalidArgument, "invalid reservoir settings"});
  const BoundingBox frame = fracture_frame(res, settings);

  Result<Recipe> quantized = quantize(recipe, frame);
  if (!quantized) return failing(FractureStep::kQuantize, quantized.error());
  Result<BitReport> bits = bit_report(recipe, frame);
  if (!bits) return failing(FractureStep::kQuantize, bits.error());
  Result<Record> record = make_fracture_record(recipe, frame, options.name);
  if (!record) return failing(FractureStep::kQuantize, record.error());
  const size_t record_bytes = record->body.size();

  EmbedOptions eo;
  eo.settings = settings;
  eo.discard_damaged = options.discard_damaged;
  Result<WriteReport> rep = embed_records(xyz, {std::move(*record)}, eo);  // unchanged on failure
  if (!rep) return failing(FractureStep::kEmbed, rep.error());
  auto restore = [&] {
    for (size_t i = 0; i < xyz.size(); ++i) xyz[i] = bits_float(res.bits()[i]);
  };

  // Read back what the decoder will see: same settings, same frame, the quantized recipe, and
  // cutters that build on the encoded mesh.
  const Reservoir after(xyz);
  Result<LocatedPayload> back = read_payload(after);
  if (!back || !(back->container.settings == settings) ||
      !(fracture_frame(after, settings) == frame)) {
    restore();
    return failing(FractureStep::kReadBack,
                   {Status::kInvalidMesh,
                    "internal check failed: the record does not read back in the same frame"});
  }
  const Record* stored = back->container.find(options.name);
  Result<Recipe> decoded =
      stored ? read_fracture_record(*stored, frame) : Result<Recipe>(Status::kNotFound, "missing");
  if (!decoded || !(*decoded == *quantized)) {
    restore();
    return failing(FractureStep::kReadBack,
                   {Status::kInvalidMesh,
                    "internal check failed: the fracture record does not decode to the recipe"});
  }
  const SolidMesh encoded = solid_of(xyz, mesh.triangles);
  const auto t0 = Clock::now();
  Result<RecipeCutters> cutters =
      make_recipe_cutters(*decoded, encoded, with_engine(options.cutters, engine));
  const double cutters_ms = ms_since(t0);
  if (!cutters) {
    restore();
    return failing(FractureStep::kCutters, cutters.error());
  }

  EncodeFractureReport out;
  out.write = std::move(*rep);
  out.quantized = std::move(*decoded);
  out.bits = std::move(*bits);
  out.frame = frame;
  out.settings = settings;
  out.e_ref = res.stats().e_ref;
  out.record_bytes = record_bytes;
  out.cutter_triangles = cutters->triangle_count();
  out.cutters_ms = cutters_ms;
  out.repair = std::move(prepared->report);
  return out;
}

Result<Recipe> decode_fracture_recipe(std::span<const float> positions, std::string_view name) {
  Result<FoundRecipe> found = find_and_decode(positions, name, Failing(nullptr));
  if (!found) return found.error();
  return std::move(found->recipe);
}

Result<Recipe> decode_fracture_record(const PayloadInspection& payload, size_t index) {
  if (index >= payload.container.records.size() ||
      payload.container.records[index].type != RecordType::kFracture)
    return Error{Status::kInvalidArgument, "not a fracture record of this payload"};
  return read_fracture_record(payload.container.records[index],
                              BoundingBox{payload.frame[0], payload.frame[1]});
}

Result<RecipeCutters> decode_cutters(std::span<const float> positions,
                                     std::span<const uint32_t> triangles, std::string_view name,
                                     const RecipeCutterOptions& options) {
  Result<FoundRecipe> found = find_and_decode(positions, name, Failing(nullptr));
  if (!found) return found.error();
  if (Result<void> ok = check_arrays(positions, triangles); !ok) return ok.error();
  return make_recipe_cutters(found->recipe, solid_of(positions, triangles), options);
}

Result<DecodedFracture> decode_fracture(std::span<const float> positions,
                                        std::span<const uint32_t> triangles,
                                        const BooleanEngine& engine,
                                        const DecodeFractureOptions& options,
                                        FractureFailure* failure) {
  const Failing failing(failure);
  if (failure) *failure = {};
  if (!std::isfinite(options.explode) || std::fabs(options.explode) > 1000)
    return failing(FractureStep::kOptions,
                   {Status::kInvalidArgument,
                    "explode must be a finite factor of the mesh's diagonal, at most 1000"});
  DecodedFracture out;
  auto t0 = Clock::now();
  Result<FoundRecipe> found = find_and_decode(positions, options.name, failing);
  if (!found) return found.error();
  out.record = std::move(found->record);
  out.recipe = std::move(found->recipe);
  out.ms.decode = ms_since(t0);

  t0 = Clock::now();
  if (Result<void> ok = check_arrays(positions, triangles); !ok)
    return failing(FractureStep::kMesh, ok.error());
  if (options.attributes)
    if (Result<void> ok = validate_surface_attributes(*options.attributes, triangles.size() / 3);
        !ok)
      return failing(FractureStep::kOptions, ok.error());
  const SolidMesh solid = solid_of(positions, triangles);
  // The input check and the cutters (which need only the mesh's box) side by side on the
  // arena's threads; with one thread, one after the other, the cutters only for a valid mesh.
  // Either way the check's error comes first, and neither result depends on the threads.
  PrepareMeshOptions po;
  po.surface = options.surface;
  std::optional<Result<PreparedMesh>> prepared_or;
  std::optional<Result<RecipeCutters>> cutters_or;
  const double check_started = ms_since(t0);
  auto check = [&] {
    const auto tc = Clock::now();
    prepared_or.emplace(prepare_mesh(solid, engine, po));
    out.ms.check_mesh = check_started + ms_since(tc);
  };
  auto build = [&] {
    const auto tb = Clock::now();
    cutters_or.emplace(
        make_recipe_cutters(out.recipe, solid, decode_cutter_options(options.cutters, engine)));
    out.ms.cutters = ms_since(tb);
  };
  const uint32_t threads = options.fracture.threads;
  auto both = [&] {
    if (threads == 1 || tbb::this_task_arena::max_concurrency() < 2) {
      check();
      if (*prepared_or) build();
      return;
    }
    tbb::task_group side;
    side.run(build);
    check();
    side.wait();
  };
  if (threads == 0) {
    both();
  } else {
    tbb::task_arena arena(static_cast<int>(threads));  // 1: also keeps the CGAL test sequential
    arena.execute(both);
  }
  Result<PreparedMesh>& prepared = *prepared_or;
  if (!prepared) return failing(FractureStep::kMesh, prepared.error());
  out.repair = prepared->report;
  out.mesh_triangles = solid.triangle_count();
  Result<RecipeCutters>& cutters = *cutters_or;
  if (!cutters) return failing(FractureStep::kCutters, cutters.error());
  out.cutter_triangles = cutters->triangle_count();

  t0 = Clock::now();
  FractureOptions fo = options.fracture;
  fo.check_input = false;  // prepare_mesh() above
  std::vector<SolidMesh> fragments;
  std::vector<uint32_t> first_of_part;  // fragment index where each part's fragments start
  const size_t part_count = prepared->parts.size();
  for (size_t p = 0; p < part_count; ++p) {
    const MeshPart& part = prepared->parts[p];
    // The cutters that reach this part (fracture() refuses one whose box misses the mesh's).
    const Box3 box = bounds(part.mesh);
    RecipeCutters subset;
    const RecipeCutters* use = &*cutters;
    if (part_count > 1) {
      for (size_t j = 0; j < cutters->solids.size(); ++j)
        if (bounds(cutters->solids[j]).overlaps(box)) {
          subset.solids.push_back(cutters->solids[j]);
          subset.elements.push_back(cutters->elements[j]);
          subset.cells.push_back(cutters->cells[j]);
          subset.crops.push_back(j < cutters->crops.size() ? cutters->crops[j] : CutterCrop{});
        }
      use = &subset;
    }
    if (fo.progress) fo.progress->first_index = fragments.size();  // the job API's indices
    std::optional<Result<std::vector<SolidMesh>>> cut;
    auto run = [&] {
      cut.emplace(part.solid ? fracture_with_recipe_cutters(part.mesh, *use, engine, fo)
                             : fracture_surface(part.mesh, use->solids, engine, fo));
    };
    // With 1 thread fracture() runs on the calling thread; the arena keeps what it calls there
    // too (outside one, the whole-mesh self-intersection test would take TBB's default threads).
    if (fo.threads == 1)
      tbb::task_arena(1).execute(run);
    else
      run();
    Result<std::vector<SolidMesh>>& pieces = *cut;
    if (!pieces) {
      Error e = pieces.error();
      if (part_count > 1)
        e.message = std::string("part ")
                        .append(std::to_string(p + 1))
                        .append(" of ")
                        .append(std::to_string(part_count))
                        .append(": ")
                        .append(e.message);
      return failing(FractureStep::kFracture, std::move(e));
    }
    first_of_part.push_back(static_cast<uint32_t>(fragments.size()));
    for (SolidMesh& f : *pieces) {
      fragments.push_back(std::move(f));
      out.parts.push_back(static_cast<uint32_t>(p));
      out.sealed.push_back(part.solid ? 1 : 0);
    }
  }
  first_of_part.push_back(static_cast<uint32_t>(fragments.size()));
  out.ms.fracture = ms_since(t0);

  t0 = Clock::now();
  const Box3 mesh_box = bounds(solid);
  const Vec3d origin = mesh_box.center();
  const double diagonal = mesh_box.diagonal();
  for (const MeshPart& part : prepared->parts) {
    double v = 0;
    if (part.solid) centroid(part.mesh, origin, v);
    out.input_volume += v;
  }
  out.fragments.resize(fragments.size());
  out.volumes.assign(fragments.size(), 0);
  for (size_t i = 0; i < fragments.size(); ++i) {
    const SolidMesh& f = fragments[i];
    FragmentMesh& fm = out.fragments[i];
    fm.name = fragment_name(i, fragments.size());
    fm.positions = float_positions(f);
    fm.triangles = f.triangles;
    fm.interior = interior_flags(f);
    if (out.sealed[i]) centroid(f, origin, out.volumes[i]);
    const uint32_t p = out.parts[i];
    const bool alone = first_of_part[p + 1] - first_of_part[p] == 1;
    if (options.explode != 0 && !alone) {
      const ExplodeDirection d = explode_direction(f);
      const double scale = d.cut_area > 0                     ? 1 / d.cut_area
                           : d.length() > 0 && !out.sealed[i] ? 1 / d.length()
                                                              : 0;
      float off[3];  // through a float array (GCC 12 SLP trap, STYLE.md)
      for (int k = 0; k < 3; ++k)
        off[k] = static_cast<float>(options.explode * diagonal * d.area[k] * scale);
      fm.offset = {off[0], off[1], off[2]};
    }
  }
  if (options.attributes) {
    const auto ta = Clock::now();
    Result<FragmentAttributeTransfer> transfer = FragmentAttributeTransfer::make(
        positions, triangles, *options.attributes, out.recipe, *cutters);
    if (!transfer) return failing(FractureStep::kOptions, transfer.error());
    FragmentAttributeOptions ao;
    ao.threads = options.fracture.threads;
    ao.parallel_min_triangles = options.fracture.parallel_min_triangles;
    if (Result<void> ok = transfer->apply(out.fragments, ao); !ok)
      return failing(FractureStep::kFracture, ok.error());
    out.ms.attributes = ms_since(ta);
  }
  out.ms.convert = ms_since(t0);
  return out;
}

Result<TransferredFragments> transfer_fragment_attributes(
    std::span<const float> positions, std::span<const uint32_t> triangles,
    const SurfaceAttributes& attributes, std::vector<FragmentMesh> fragments, std::string_view name,
    const RecipeCutterOptions& cutter_options) {
  Result<FoundRecipe> found = find_and_decode(positions, name, Failing(nullptr));
  if (!found) return found.error();
  if (Result<void> ok = check_arrays(positions, triangles); !ok) return ok.error();
  const SolidMesh solid = solid_of(positions, triangles);
  Result<RecipeCutters> cutters = make_recipe_cutters(found->recipe, solid, cutter_options);
  if (!cutters) return cutters.error();
  Result<FragmentAttributeTransfer> transfer =
      FragmentAttributeTransfer::make(positions, triangles, attributes, found->recipe, *cutters);
  if (!transfer) return transfer.error();
  TransferredFragments out;
  for (size_t i = 0; i < fragments.size(); ++i) {
    FragmentMesh& f = fragments[i];
    f.name = fragment_name(i, fragments.size());
    f.offset = {0, 0, 0};
    f.attributes.clear();
    f.materials.clear();
  }
  if (Result<void> ok = transfer->apply(fragments); !ok) return ok.error();
  const Vec3d origin = bounds(solid).center();
  centroid(solid, origin, out.input_volume);
  out.volumes.assign(fragments.size(), 0);
  for (size_t i = 0; i < fragments.size(); ++i) {
    SolidMesh s;
    s.positions.assign(fragments[i].positions.begin(), fragments[i].positions.end());
    s.triangles = fragments[i].triangles;
    centroid(s, origin, out.volumes[i]);
  }
  out.fragments = std::move(fragments);
  return out;
}

}  // namespace meshbits
