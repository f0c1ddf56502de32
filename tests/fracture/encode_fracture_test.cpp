// Tests of the fracture use-case API (include/meshbits/fracture/encode_fracture.hpp) on in-memory
// meshes: encode a data/ recipe into a generated mesh, decode the fragments and the cutters, and
// every error path with the step it reports.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "meshbits/core/records.hpp"
#include "meshbits/core/reservoir.hpp"
#include "meshbits/fracture/boolean_cgal.hpp"
#include "meshbits/fracture/encode_fracture.hpp"
#include "testing/generate/lathe.hpp"
#include "testing/simple_obj.hpp"

namespace meshbits {
namespace {

const BooleanEngine& engine() { return cgal_boolean_engine(); }

Recipe recipe_named(const std::string& name) {
  auto r = read_recipe_json(std::string(MESHBITS_DATA_DIR) + "/recipes/" + name + ".json");
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return r.ok() ? std::move(r).value() : Recipe{};
}

MeshRef ref(Mesh& m) { return {m.positions, m.triangles, m.instances}; }

std::vector<uint32_t> bits_of(std::span<const float> xyz) {
  std::vector<uint32_t> out(xyz.size());
  for (size_t i = 0; i < xyz.size(); ++i) out[i] = float_bits(xyz[i]);
  return out;
}

SolidMesh solid_of(const FragmentMesh& f) {
  SolidMesh s;
  s.positions.assign(f.positions.begin(), f.positions.end());
  s.triangles = f.triangles;
  s.interior = f.interior;
  return s;
}

void expect_same_cutters(const RecipeCutters& a, const RecipeCutters& b) {
  EXPECT_EQ(a.elements, b.elements);
  EXPECT_EQ(a.cells, b.cells);
  ASSERT_EQ(a.solids.size(), b.solids.size());
  for (size_t i = 0; i < a.solids.size(); ++i) {
    EXPECT_EQ(a.solids[i].positions, b.solids[i].positions) << a.elements[i];
    EXPECT_EQ(a.solids[i].triangles, b.solids[i].triangles) << a.elements[i];
  }
}

std::string message_of(const Error& e) {
  return std::string(status_name(e.status)) + ": " + e.message;
}

// A vase carrying the three-piece recipe of data/recipes/ (two noisy tilted planes).
struct Encoded {
  Mesh mesh = generate::vase(48, 48);
  std::vector<uint32_t> original = bits_of(mesh.positions);
  Recipe recipe = recipe_named("vase_three_pieces");
  Result<EncodeFractureReport> report{Status::kInvalidArgument, "not run"};
  FractureFailure failure;
  explicit Encoded(const EncodeFractureOptions& options = {}) {
    report = encode_fracture(ref(mesh), recipe, engine(), options, &failure);
  }
};

TEST(EncodeFracture, Encode_ChangesOnlySlotBitsWithinTheBound) {
  Encoded e;
  ASSERT_TRUE(e.report.ok()) << message_of(e.report.error());
  const EncodeFractureReport& rep = *e.report;
  EXPECT_EQ(e.failure.step, FractureStep::kNone);
  // The slot widths of the original mesh under the settings used.
  std::vector<float> before(e.original.size());
  for (size_t i = 0; i < before.size(); ++i) before[i] = bits_float(e.original[i]);
  const Reservoir original(before);
  EXPECT_EQ(rep.settings, original.default_settings());  // a new container: the default
  EXPECT_EQ(rep.write.settings, rep.settings);
  const WidthTable widths = width_table(rep.settings, original.stats().e_ref);
  size_t changed = 0;
  for (size_t i = 0; i < e.original.size(); ++i) {
    const uint32_t now = float_bits(e.mesh.positions[i]);
    if (now == e.original[i]) continue;
    ++changed;
    ASSERT_TRUE(carries_data(e.original[i])) << "coordinate " << i;
    ASSERT_EQ((now ^ e.original[i]) & ~low_mask(widths[exponent_field(e.original[i])]), 0u)
        << "coordinate " << i << " changed outside its slot";
    ASSERT_LE(std::fabs(double{e.mesh.positions[i]} - double{before[i]}),
              rep.write.bound.axis[i % 3])
        << "coordinate " << i;
  }
  EXPECT_GT(changed, 0u);
  EXPECT_EQ(changed, rep.write.coordinates_changed);
  // The report describes what was stored.
  Result<Recipe> q = quantize(e.recipe, rep.frame);
  ASSERT_TRUE(q.ok());
  EXPECT_EQ(rep.quantized, *q);
  EXPECT_EQ(rep.frame, fracture_frame(original, rep.settings));
  EXPECT_EQ(rep.bits.bytes, rep.record_bytes);
  EXPECT_EQ(rep.bits.bits, 8 * rep.record_bytes);
  EXPECT_GT(rep.cutter_triangles, 0u);
  Result<Recipe> decoded = decode_fracture_recipe(e.mesh.positions);
  ASSERT_TRUE(decoded.ok()) << message_of(decoded.error());
  EXPECT_EQ(*decoded, rep.quantized);
}

TEST(EncodeFracture, Decode_FragmentsAreClosedAndTheirVolumesSumToTheInput) {
  Encoded e;
  ASSERT_TRUE(e.report.ok()) << message_of(e.report.error());
  FractureFailure failure;
  Result<DecodedFracture> d =
      decode_fracture(e.mesh.positions, e.mesh.triangles, engine(), {}, &failure);
  ASSERT_TRUE(d.ok()) << message_of(d.error());
  EXPECT_EQ(failure.step, FractureStep::kNone);
  EXPECT_EQ(d->record, "fracture");
  EXPECT_EQ(d->recipe, e.report->quantized);
  ASSERT_EQ(d->fragments.size(), 3u);  // the recipe's two cracks: foot, belly, neck
  ASSERT_EQ(d->volumes.size(), 3u);
  const SolidMesh input = solid_from_mesh(e.mesh);
  EXPECT_EQ(d->mesh_triangles, input.triangle_count());
  EXPECT_EQ(d->cutter_triangles, e.report->cutter_triangles);
  const Vec3d origin = bounds(input).center();
  const double v_in = signed_volume(input, origin);
  EXPECT_NEAR(d->input_volume, v_in, 1e-12 * std::fabs(v_in));
  double sum = 0;
  for (size_t i = 0; i < d->fragments.size(); ++i) {
    const FragmentMesh& f = d->fragments[i];
    EXPECT_EQ(f.name, "fragment_00" + std::to_string(i));
    EXPECT_EQ(f.offset, (std::array<float, 3>{0, 0, 0}));
    ASSERT_EQ(f.interior.size(), f.triangle_count());
    const SolidMesh s = solid_of(f);
    Result<void> closed = check_solid(s, engine(), f.name);
    EXPECT_TRUE(closed.ok()) << closed.error().message;
    const double v = signed_volume(s, origin);
    EXPECT_NEAR(d->volumes[i], v, 1e-9 * std::fabs(v_in)) << f.name;
    EXPECT_GT(v, 0) << f.name;
    sum += v;
  }
  EXPECT_LE(std::fabs(sum - v_in) / v_in, 1e-6) << sum << " vs " << v_in;

  // Explode moves every fragment by at most explode x the diagonal, nothing else; the middle
  // piece (two cracks facing opposite ways) moves least.
  DecodeFractureOptions o;
  o.explode = 0.25;
  Result<DecodedFracture> x = decode_fracture(e.mesh.positions, e.mesh.triangles, engine(), o);
  ASSERT_TRUE(x.ok()) << message_of(x.error());
  ASSERT_EQ(x->fragments.size(), d->fragments.size());
  const double diagonal = bounds(solid_from_mesh(e.mesh)).diagonal();
  std::vector<double> moved;
  for (size_t i = 0; i < x->fragments.size(); ++i) {
    EXPECT_EQ(x->fragments[i].positions, d->fragments[i].positions);
    const auto& off = x->fragments[i].offset;
    moved.push_back(std::hypot(off[0], off[1], off[2]));
    EXPECT_LE(moved.back(), 0.25 * diagonal * (1 + 1e-6));
  }
  ASSERT_EQ(moved.size(), 3u);
  size_t bottom = 0, top = 0;  // by centroid height
  for (size_t i = 0; i < 3; ++i) {
    if (bounds(solid_of(x->fragments[i])).center()[1] < bounds(solid_of(x->fragments[bottom])).center()[1]) bottom = i;
    if (bounds(solid_of(x->fragments[i])).center()[1] > bounds(solid_of(x->fragments[top])).center()[1]) top = i;
  }
  const size_t middle = 3 - bottom - top;
  EXPECT_LT(x->fragments[bottom].offset[1], 0);
  EXPECT_GT(x->fragments[top].offset[1], 0);
  EXPECT_LT(moved[middle], 0.5 * std::min(moved[bottom], moved[top]));
}

// Overlap volume of two boxes (0 when they are disjoint).
double overlap_volume(const Box3& a, const Box3& b) {
  double v = 1;
  for (int k = 0; k < 3; ++k) v *= std::max(0.0, std::min(a.max[k], b.max[k]) - std::max(a.min[k], b.min[k]));
  return v;
}

Box3 moved_box(const FragmentMesh& f, const std::array<double, 3>& offset) {
  Box3 b = bounds(solid_of(f));
  for (int k = 0; k < 3; ++k) b.min[k] += offset[k], b.max[k] += offset[k];
  return b;
}

// Explode (DecodeFractureOptions::explode) on the vase and bulb examples: the boxes of
// neighbouring fragments (those whose boxes overlap unexploded) overlap less, less than with the
// rule it replaced (every piece the same distance from the mesh's centroid) on the vase, near zero
// where the cracks are flat enough; neighbours move apart (their order is kept); fragments and names are
// those of the unexploded decode.
TEST(EncodeFracture, Explode_SeparatesNeighbouringFragmentsOfTheExamples) {
  struct Case {
    const char* recipe;
    size_t fragments;
    double explode;
    double max_left;  // overlap after / before at most
    bool beats_previous;  // less overlap than the previous rule at the same mean distance
  };
  // Measured (D = 0.25): vase 0.495 -> 0 (previous rule 0.213), bulb_2 0.180 -> 0 (0), bulb_4
  // 0.809 -> 0 (0), bulb_8 1.18 -> 0.059 (0.028: its octant pieces move 0.58 D diagonally).
  for (const Case& c : {Case{"vase_three_pieces", 3, 0.25, 1e-3, true},
                        Case{"bulb_2_fragments", 2, 0.25, 1e-3, false},
                        Case{"bulb_4_fragments", 4, 0.25, 1e-3, false},
                        Case{"bulb_8_fragments", 8, 0.25, 0.1, false}}) {
    SCOPED_TRACE(c.recipe);
    const Recipe recipe = recipe_named(c.recipe);
    Mesh mesh;
    const std::string dir = std::string(MESHBITS_DATA_DIR) + "/recipes/";
    auto file = read_recipe_json(dir + c.recipe + ".json");
    ASSERT_TRUE(file.ok());
    ASSERT_TRUE(testing::read_simple_obj(dir + file->mesh, mesh));
    ASSERT_TRUE(encode_fracture(ref(mesh), recipe, engine()).ok());
    Result<DecodedFracture> d = decode_fracture(mesh.positions, mesh.triangles, engine());
    ASSERT_TRUE(d.ok()) << message_of(d.error());
    ASSERT_EQ(d->fragments.size(), c.fragments);
    DecodeFractureOptions o;
    o.explode = c.explode;
    Result<DecodedFracture> x = decode_fracture(mesh.positions, mesh.triangles, engine(), o);
    ASSERT_TRUE(x.ok()) << message_of(x.error());
    ASSERT_EQ(x->fragments.size(), c.fragments);
    const SolidMesh solid = solid_from_mesh(mesh);
    const Vec3d centre = bounds(solid).center();
    const double diagonal = bounds(solid).diagonal();
    std::vector<Box3> boxes;
    std::vector<std::array<double, 3>> now, old;  // offsets: this rule, the previous one
    double mean = 0;  // this rule's mean distance, which the previous rule gets too
    for (size_t i = 0; i < c.fragments; ++i) {
      EXPECT_EQ(x->fragments[i].name, d->fragments[i].name);
      EXPECT_EQ(x->fragments[i].positions, d->fragments[i].positions);
      EXPECT_EQ(x->fragments[i].triangles, d->fragments[i].triangles);
      boxes.push_back(bounds(solid_of(d->fragments[i])));
      const auto& f = x->fragments[i].offset;
      now.push_back({f[0], f[1], f[2]});
      const double len = std::hypot(f[0], f[1], f[2]);
      EXPECT_LE(len, c.explode * diagonal * (1 + 1e-6));
      mean += len / static_cast<double>(c.fragments);
    }
    for (size_t i = 0; i < c.fragments; ++i) {  // the previous rule: `mean` from the centre
      const Vec3d ci = boxes[i].center();
      const double len = std::hypot(ci[0] - centre[0], ci[1] - centre[1], ci[2] - centre[2]);
      const double s = mean / len;
      old.push_back({s * (ci[0] - centre[0]), s * (ci[1] - centre[1]), s * (ci[2] - centre[2])});
    }
    double before = 0, after = 0, previous_rule = 0;
    size_t neighbours = 0;
    for (size_t i = 0; i < c.fragments; ++i)
      for (size_t j = i + 1; j < c.fragments; ++j) {
        const double v = overlap_volume(boxes[i], boxes[j]);
        if (v == 0) continue;
        ++neighbours;
        before += v;
        after += overlap_volume(moved_box(d->fragments[i], now[i]), moved_box(d->fragments[j], now[j]));
        previous_rule +=
            overlap_volume(moved_box(d->fragments[i], old[i]), moved_box(d->fragments[j], old[j]));
        // Apart: the offsets' difference points from i's box centre to j's.
        const Vec3d ci = boxes[i].center(), cj = boxes[j].center();
        double along = 0;
        for (int k = 0; k < 3; ++k) along += (now[j][k] - now[i][k]) * (cj[k] - ci[k]);
        EXPECT_GT(along, 0) << i << "-" << j;
      }
    EXPECT_GE(neighbours, c.fragments - 1);
    EXPECT_LT(after, before);
    EXPECT_LE(after, c.max_left * before) << after << " of " << before;
    if (c.beats_previous) {
      EXPECT_LT(after, previous_rule);
    }
    std::printf("%s: neighbour box overlap %.4g -> %.4g (previous rule, same mean distance %.4g: "
                "%.4g)\n",
                c.recipe, before, after, mean / diagonal, previous_rule);
  }
}

TEST(EncodeFracture, DecodeCutters_EqualMakeRecipeCuttersOnTheDecodedRecipe) {
  Encoded e;
  ASSERT_TRUE(e.report.ok()) << message_of(e.report.error());
  Result<RecipeCutters> got = decode_cutters(e.mesh.positions, e.mesh.triangles);
  ASSERT_TRUE(got.ok()) << message_of(got.error());
  Result<Recipe> recipe = decode_fracture_recipe(e.mesh.positions, "fracture");
  ASSERT_TRUE(recipe.ok());
  Result<RecipeCutters> want = make_recipe_cutters(*recipe, solid_from_mesh(e.mesh));
  ASSERT_TRUE(want.ok()) << message_of(want.error());
  expect_same_cutters(*got, *want);
  EXPECT_EQ(got->triangle_count(), e.report->cutter_triangles);  // what the encoder built
}

TEST(EncodeFracture, NoPayload_IsReportedByEveryDecoder) {
  Mesh m = generate::vase(24, 16);
  FractureFailure failure;
  Result<DecodedFracture> d = decode_fracture(m.positions, m.triangles, engine(), {}, &failure);
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.status(), Status::kNoPayload);
  EXPECT_EQ(failure.step, FractureStep::kPayload);
  EXPECT_EQ(decode_fracture_recipe(m.positions).status(), Status::kNoPayload);
  EXPECT_EQ(decode_cutters(m.positions, m.triangles).status(), Status::kNoPayload);
}

TEST(EncodeFracture, NoFractureRecord_ListsTheRecords) {
  Mesh m = generate::vase(24, 16);
  ASSERT_TRUE(embed(m.positions, {make_text_record("note", "hello")}).ok());
  FractureFailure failure;
  Result<DecodedFracture> d = decode_fracture(m.positions, m.triangles, engine(), {}, &failure);
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.status(), Status::kNotFound);
  EXPECT_EQ(failure.step, FractureStep::kRecord);
  EXPECT_NE(d.error().message.find("no fracture record"), std::string::npos) << d.error().message;
  EXPECT_NE(d.error().message.find("'note' (text)"), std::string::npos) << d.error().message;
  EXPECT_EQ(decode_fracture_recipe(m.positions).status(), Status::kNotFound);
}

TEST(EncodeFracture, SeveralFractureRecords_NeedANameAndAWrongTypeIsRefused) {
  Mesh m = generate::vase(48, 48);
  ASSERT_TRUE(embed(m.positions, {make_text_record("note", "kept")}).ok());
  EncodeFractureOptions o;
  o.name = "vase";
  const Recipe vase = recipe_named("vase_three_pieces");
  ASSERT_TRUE(encode_fracture(ref(m), vase, engine(), o).ok());
  Recipe one = vase;
  one.planes.resize(1);  // one crack: two pieces
  o.name = "lower";
  Result<EncodeFractureReport> second = encode_fracture(ref(m), one, engine(), o);
  ASSERT_TRUE(second.ok()) << message_of(second.error());

  FractureFailure failure;
  Result<DecodedFracture> d = decode_fracture(m.positions, m.triangles, engine(), {}, &failure);
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.status(), Status::kInvalidArgument);
  EXPECT_EQ(failure.step, FractureStep::kRecord);
  EXPECT_NE(d.error().message.find("name one"), std::string::npos) << d.error().message;
  EXPECT_EQ(decode_fracture_recipe(m.positions).status(), Status::kInvalidArgument);

  DecodeFractureOptions named;
  named.name = "lower";
  Result<DecodedFracture> lower =
      decode_fracture(m.positions, m.triangles, engine(), named, &failure);
  ASSERT_TRUE(lower.ok()) << message_of(lower.error());
  EXPECT_EQ(lower->record, "lower");
  EXPECT_EQ(lower->fragments.size(), 2u);
  EXPECT_EQ(lower->recipe, second->quantized);

  named.name = "note";
  Result<DecodedFracture> wrong =
      decode_fracture(m.positions, m.triangles, engine(), named, &failure);
  ASSERT_FALSE(wrong.ok());
  EXPECT_EQ(wrong.status(), Status::kNotFound);
  EXPECT_EQ(failure.step, FractureStep::kRecord);
  EXPECT_NE(wrong.error().message.find("not a fracture record"), std::string::npos)
      << wrong.error().message;
  EXPECT_EQ(decode_cutters(m.positions, m.triangles, "note").status(), Status::kNotFound);
  EXPECT_EQ(decode_fracture_recipe(m.positions, "missing").status(), Status::kNotFound);
}

// decode_fracture_record() decodes by index from one inspection (the frame it found): every
// fracture record of the mesh, and refuses other types, indices out of range and a mesh edited
// since the encode (the record's frame check).
TEST(EncodeFracture, DecodeFractureRecord_DecodesEachRecordOfAnInspection) {
  Mesh m = generate::vase(48, 48);
  ASSERT_TRUE(embed(m.positions, {make_text_record("note", "kept")}).ok());
  EncodeFractureOptions o;
  o.name = "vase";
  Result<EncodeFractureReport> first =
      encode_fracture(ref(m), recipe_named("vase_three_pieces"), engine(), o);
  ASSERT_TRUE(first.ok()) << message_of(first.error());
  Recipe one = recipe_named("vase_three_pieces");
  one.planes.resize(1);
  o.name = "lower";
  Result<EncodeFractureReport> second = encode_fracture(ref(m), one, engine(), o);
  ASSERT_TRUE(second.ok()) << message_of(second.error());

  Result<PayloadInspection> in = inspect_payload(m.positions);
  ASSERT_TRUE(in.ok()) << message_of(in.error());
  ASSERT_EQ(in->records.size(), 3u);
  Result<Recipe> vase = decode_fracture_record(*in, 1);
  ASSERT_TRUE(vase.ok()) << message_of(vase.error());
  EXPECT_EQ(*vase, first->quantized);
  Result<Recipe> lower = decode_fracture_record(*in, 2);
  ASSERT_TRUE(lower.ok()) << message_of(lower.error());
  EXPECT_EQ(*lower, second->quantized);
  EXPECT_FALSE(decode_fracture_record(*in, 0).ok());  // the text record
  EXPECT_FALSE(decode_fracture_record(*in, 3).ok());  // out of range

  // Move the highest vertex up by far more than any slot bit: the frame no longer matches.
  size_t top = 1;
  for (size_t v = 0; v < m.vertex_count(); ++v)
    if (m.positions[3 * v + 1] > m.positions[top]) top = 3 * v + 1;
  m.positions[top] += 0.25f;
  Result<PayloadInspection> edited = inspect_payload(m.positions);
  ASSERT_TRUE(edited.ok()) << message_of(
      edited.error());  // the moved vertex carries no payload bit
  {
    Result<Recipe> stale = decode_fracture_record(*edited, 1);
    ASSERT_FALSE(stale.ok());
    EXPECT_EQ(stale.status(), Status::kInvalidMesh) << message_of(stale.error());
  }
}

TEST(EncodeFracture, OpenMesh_IsRefusedAndLeftUnchanged) {
  Mesh m = generate::vase(24, 16);
  m.triangles.resize(m.triangles.size() - 3);  // a hole
  const std::vector<uint32_t> before = bits_of(m.positions);
  FractureFailure failure;
  Result<EncodeFractureReport> r =
      encode_fracture(ref(m), recipe_named("vase_three_pieces"), engine(), {}, &failure);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status(), Status::kInvalidMesh);
  EXPECT_EQ(failure.step, FractureStep::kMesh);
  EXPECT_NE(r.error().message.find("not closed"), std::string::npos) << r.error().message;
  EXPECT_EQ(bits_of(m.positions), before);

  // Decoding a mesh opened after the encode: the record decodes, the mesh check refuses it.
  Encoded e;
  ASSERT_TRUE(e.report.ok());
  e.mesh.triangles.resize(e.mesh.triangles.size() - 3);
  Result<DecodedFracture> d =
      decode_fracture(e.mesh.positions, e.mesh.triangles, engine(), {}, &failure);
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.status(), Status::kInvalidMesh);
  EXPECT_EQ(failure.step, FractureStep::kMesh);
  EXPECT_EQ(failure.record, "fracture");
}

TEST(EncodeFracture, BadArrays_AreErrorsNotCrashes) {
  Mesh m = generate::vase(24, 16);
  const std::vector<uint32_t> before = bits_of(m.positions);
  FractureFailure failure;
  Mesh bad_index = m;
  bad_index.triangles[5] = static_cast<uint32_t>(m.vertex_count());
  Result<EncodeFractureReport> r =
      encode_fracture(ref(bad_index), recipe_named("vase_three_pieces"), engine(), {}, &failure);
  EXPECT_EQ(r.status(), Status::kInvalidMesh);
  EXPECT_EQ(failure.step, FractureStep::kMesh);
  Mesh no_triangles = m;
  no_triangles.triangles.clear();
  r = encode_fracture(ref(no_triangles), recipe_named("vase_three_pieces"), engine(), {}, &failure);
  EXPECT_EQ(r.status(), Status::kInvalidMesh);
  EXPECT_EQ(failure.step, FractureStep::kMesh);
  EXPECT_EQ(
      decode_fracture_recipe(std::span<const float>(m.positions).first(m.positions.size() - 1))
          .status(),
      Status::kInvalidArgument);
  EXPECT_EQ(bits_of(m.positions), before);
  DecodeFractureOptions o;
  o.explode = NAN;
  EXPECT_EQ(decode_fracture(m.positions, m.triangles, engine(), o, &failure).status(),
            Status::kInvalidArgument);
  EXPECT_EQ(failure.step, FractureStep::kOptions);
}

TEST(EncodeFracture, RecipeThatDoesNotFit_LeavesThePositionsUnchanged) {
  Mesh m = generate::cube(1);  // 8 vertices: about 240 bits at the default tolerance
  const std::vector<uint32_t> before = bits_of(m.positions);
  FractureFailure failure;
  Result<EncodeFractureReport> r =
      encode_fracture(ref(m), recipe_named("vase_three_pieces"), engine(), {}, &failure);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status(), Status::kDoesNotFit) << r.error().message;
  EXPECT_EQ(failure.step, FractureStep::kEmbed);
  EXPECT_EQ(bits_of(m.positions), before);
}

TEST(EncodeFracture, CuttersThatDoNotBuild_AreRefusedAfterTheEmbedWithThePositionsRestored) {
  Mesh m = generate::sphere(48, 24);
  const std::vector<uint32_t> before = bits_of(m.positions);
  // A constant -1 noise at strength 0.5 shrinks the 0.35 radius below zero: the record fits and
  // is embedded, and only the cutter build on the encoded mesh refuses it.
  auto recipe = parse_recipe_json(R"({"noises": [{"type": "constant", "value": -1}],
    "cylinders": [{"centers": [[0.1, -1.5, 0], [-0.1, 1.5, 0]], "radii": [0.35, 0.35], "quality": 16,
                   "noise": 0, "strength": 0.5}]})");
  ASSERT_TRUE(recipe.ok()) << recipe.error().message;
  FractureFailure failure;
  Result<EncodeFractureReport> r = encode_fracture(ref(m), *recipe, engine(), {}, &failure);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status(), Status::kInvalidArgument);
  EXPECT_EQ(failure.step, FractureStep::kCutters);
  EXPECT_NE(r.error().message.find("cylinders[0]"), std::string::npos) << r.error().message;
  EXPECT_EQ(bits_of(m.positions), before);
  EXPECT_EQ(locate(m.positions).status(), Status::kNoPayload);
}

TEST(EncodeFracture, RecipeOutsideTheMesh_IsARecipeError) {
  Mesh m = generate::vase(24, 16);
  const std::vector<uint32_t> before = bits_of(m.positions);
  Recipe far = recipe_named("vase_three_pieces");
  for (auto& c : far.planes[0].corners) c[1] += 5;  // above the vase
  FractureFailure failure;
  Result<EncodeFractureReport> r = encode_fracture(ref(m), far, engine(), {}, &failure);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status(), Status::kInvalidArgument);
  EXPECT_EQ(failure.step, FractureStep::kRecipe);
  EXPECT_NE(r.error().message.find("planes[0]"), std::string::npos) << r.error().message;
  EXPECT_EQ(bits_of(m.positions), before);
}

}  // namespace
}  // namespace meshbits
