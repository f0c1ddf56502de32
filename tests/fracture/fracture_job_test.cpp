// Cutters cropped per piece (CutterCrop, cutter.hpp) and the job API (fracture_job.hpp), with the
// CGAL engine on the example recipes of data/recipes.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "meshbits/fracture/boolean.hpp"
#include "meshbits/fracture/boolean_cgal.hpp"
#include "meshbits/fracture/cutter.hpp"
#include "meshbits/fracture/encode_fracture.hpp"
#include "meshbits/fracture/fracture_job.hpp"
#include "meshbits/fracture/fracture_recipe.hpp"
#include "meshbits/fracture/marching_cubes.hpp"
#include "recipe_examples.hpp"
#include "testing/simple_obj.hpp"

namespace meshbits {
namespace {

const BooleanEngine& cgal = cgal_boolean_engine();

// An example recipe encoded into its mesh (as `meshbits encode-fracture` does).
struct Example {
  std::string name;
  Mesh mesh;
};

Example load(const std::filesystem::path& recipe_path) {
  Example e;
  e.name = recipe_path.stem().string();
  auto recipe = read_recipe_json(recipe_path.string());
  EXPECT_TRUE(recipe.ok()) << e.name;
  if (!recipe) return e;
  EXPECT_TRUE(testing::read_simple_obj(testing::recipe_mesh(recipe_path, *recipe).string(), e.mesh))
      << e.name;
  auto encoded = encode_fracture({e.mesh.positions, e.mesh.triangles}, *recipe, cgal);
  EXPECT_TRUE(encoded.ok()) << e.name << ": " << encoded.error().message;
  return e;
}

Example load(const char* name) {
  return load(std::filesystem::path(MESHBITS_DATA_DIR) / "recipes" / (std::string(name) + ".json"));
}

void expect_same_fragments(const DecodedFracture& a, const DecodedFracture& b,
                           const std::string& what) {
  ASSERT_EQ(a.fragments.size(), b.fragments.size()) << what;
  for (size_t i = 0; i < a.fragments.size(); ++i) {
    EXPECT_EQ(a.fragments[i].positions, b.fragments[i].positions) << what << " fragment " << i;
    EXPECT_EQ(a.fragments[i].triangles, b.fragments[i].triangles) << what << " fragment " << i;
    EXPECT_EQ(a.fragments[i].interior, b.fragments[i].interior) << what << " fragment " << i;
  }
  EXPECT_EQ(a.volumes, b.volumes) << what;
}

// Triangles (as coordinate triples, rotated to start at the smallest vertex) whose centroid lies
// inside `box`.
std::set<std::array<double, 9>> triangles_centred_in(const SolidMesh& s, const Box3& box) {
  std::set<std::array<double, 9>> out;
  for (size_t t = 0; t < s.triangle_count(); ++t) {
    std::array<Vec3d, 3> v;
    Vec3d c{0, 0, 0};
    for (int k = 0; k < 3; ++k) {
      v[k] = s.vertex(s.triangles[3 * t + k]);
      for (int a = 0; a < 3; ++a) c[a] += v[k][a] / 3;
    }
    bool inside = true;
    for (int a = 0; a < 3; ++a) inside &= c[a] >= box.min[a] && c[a] <= box.max[a];
    if (!inside) continue;
    const int first = static_cast<int>(std::min_element(v.begin(), v.end()) - v.begin());
    std::array<double, 9> key{};
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) key[3 * k + a] = v[(first + k) % 3][a];
    out.insert(key);
  }
  return out;
}

// Boxes over a cutter's region: the whole mesh box, its octants, and a small box at its centre.
std::vector<Box3> test_boxes(const Box3& mesh_box) {
  std::vector<Box3> boxes = {mesh_box};
  const Vec3d c = mesh_box.center();
  for (int k = 0; k < 8; ++k) {
    Box3 b;
    b.extend(c);
    b.extend({(k & 1 ? mesh_box.max : mesh_box.min)[0], (k & 2 ? mesh_box.max : mesh_box.min)[1],
              (k & 4 ? mesh_box.max : mesh_box.min)[2]});
    boxes.push_back(b);
  }
  Box3 small;
  const double d = 0.05 * mesh_box.diagonal();
  small.extend({c[0] - d, c[1] - d, c[2] - d});
  small.extend({c[0] + d, c[1] + d, c[2] + d});
  boxes.push_back(small);
  return boxes;
}

// Every crop of every recipe cutter: a closed solid without self-intersection, no larger than the
// cutter, with exactly the cutter's triangles over the box.
TEST(CutterCrop, ClosedAndIdenticalOverTheBox) {
  size_t crops_tested = 0;
  for (const char* name : {"bulb_8_fragments", "vase_three_pieces", "rock_volume",
                           "cube_crack_noise", "sphere_cylinder"}) {
    const Example e = load(name);
    RecipeCutterOptions co;
    co.engine = &cgal;
    auto cutters = decode_cutters(e.mesh.positions, e.mesh.triangles, {}, co);
    ASSERT_TRUE(cutters.ok()) << name << ": " << cutters.error().message;
    ASSERT_EQ(cutters->crops.size(), cutters->solids.size());
    const Box3 mesh_box = bounds(solid_from_mesh(e.mesh));
    for (size_t j = 0; j < cutters->solids.size(); ++j) {
      if (!cutters->crops[j]) continue;
      const SolidMesh& full = cutters->solids[j];
      for (const Box3& box : test_boxes(mesh_box)) {
        const std::optional<SolidMesh> crop = cutters->crops[j](box);
        if (!crop || crop->triangle_count() == 0) continue;
        ++crops_tested;
        const std::string what = std::string(name) + " " + cutters->elements[j];
        EXPECT_LE(crop->triangle_count(), full.triangle_count()) << what;
        EXPECT_TRUE(check_solid(*crop, cgal, "crop").ok()) << what;
        EXPECT_EQ(triangles_centred_in(*crop, box), triangles_centred_in(full, box)) << what;
      }
    }
  }
  EXPECT_GT(crops_tested, 20u);
}

// decode_fracture() with the crops (the default) gives the same bytes as with the full cutters,
// on 1 and 2 threads.
TEST(CutterCrop, FragmentsEqualUncropped) {
  const std::vector<CutterCrop> none(64);  // empty functions: every cutter used whole
  for (const auto& path : testing::example_recipes()) {
    const Example e = load(path);
    if (e.mesh.triangles.empty()) continue;
    DecodeFractureOptions uncropped;
    uncropped.fracture.crops = none;
    uncropped.fracture.threads = 1;
    auto reference = decode_fracture(e.mesh.positions, e.mesh.triangles, cgal, uncropped);
    ASSERT_TRUE(reference.ok()) << e.name << ": " << reference.error().message;
    for (uint32_t threads : {1u, 2u}) {
      DecodeFractureOptions o;
      o.fracture.threads = threads;
      auto cropped = decode_fracture(e.mesh.positions, e.mesh.triangles, cgal, o);
      ASSERT_TRUE(cropped.ok()) << e.name << ": " << cropped.error().message;
      expect_same_fragments(*cropped, *reference, e.name + " threads " + std::to_string(threads));
    }
  }
}

// The job's result and its streamed fragments equal the synchronous call's fragments.
TEST(FractureJob, FragmentsEqualSynchronousCall) {
  for (const char* name : {"bulb_8_fragments", "vase_three_pieces"}) {
    const Example e = load(name);
    auto sync = decode_fracture(e.mesh.positions, e.mesh.triangles, cgal);
    ASSERT_TRUE(sync.ok()) << sync.error().message;
    auto job = FractureJob::start(e.mesh.positions, e.mesh.triangles, cgal);
    std::vector<FractureJobFragment> streamed;
    while (job->poll().state == FractureJobState::kRunning)
      for (FractureJobFragment& f : job->take_fragments()) streamed.push_back(std::move(f));
    for (FractureJobFragment& f : job->take_fragments()) streamed.push_back(std::move(f));
    const Result<DecodedFracture>& r = job->result();
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(job->poll().state, FractureJobState::kDone);
    expect_same_fragments(*r, *sync, name);
    ASSERT_EQ(streamed.size(), sync->fragments.size()) << name;
    std::vector<int> seen(streamed.size(), 0);
    for (const FractureJobFragment& f : streamed) {
      ASSERT_LT(f.index, seen.size());
      ++seen[f.index];
      EXPECT_EQ(f.positions, sync->fragments[f.index].positions) << name << " " << f.index;
      EXPECT_EQ(f.triangles, sync->fragments[f.index].triangles) << name << " " << f.index;
      EXPECT_EQ(f.interior, sync->fragments[f.index].interior) << name << " " << f.index;
    }
    EXPECT_EQ(seen, std::vector<int>(streamed.size(), 1)) << "each fragment exactly once";
    const FractureJobProgress p = job->poll();
    EXPECT_GE(p.splits, 1u);
    EXPECT_EQ(p.finished, sync->fragments.size());
    EXPECT_EQ(p.known, sync->fragments.size());
    EXPECT_TRUE(job->take_fragments().empty());
  }
}

// An engine that holds its first split until the test lets it go, so a cancel is sure to come
// while the job is splitting (no timing involved).
class GatedEngine final : public BooleanEngine {
 public:
  const char* name() const noexcept override { return "gated-cgal"; }
  Result<SplitResult> split(const SolidMesh& mesh, const SolidMesh& cutter) const override {
    {
      std::unique_lock lock(mutex_);
      entered_ = true;
      cv_.notify_all();
      cv_.wait(lock, [&] { return open_; });
    }
    return cgal.split(mesh, cutter);
  }
  Result<std::vector<std::pair<uint32_t, uint32_t>>> find_self_intersections(
      const SolidMesh& solid, const PositionSet* fixed = nullptr) const override {
    return cgal.find_self_intersections(solid, fixed);
  }
  bool is_degenerate_triangle(const Vec3d& a, const Vec3d& b, const Vec3d& c) const override {
    return cgal.is_degenerate_triangle(a, b, c);
  }
  void wait_entered() const {
    std::unique_lock lock(mutex_);
    cv_.wait(lock, [&] { return entered_; });
  }
  void open() const {
    const std::lock_guard lock(mutex_);
    open_ = true;
    cv_.notify_all();
  }

 private:
  mutable std::mutex mutex_;
  mutable std::condition_variable cv_;
  mutable bool entered_ = false, open_ = false;
};

TEST(FractureJob, CancelStopsBetweenSplits) {
  for (uint32_t threads : {1u, 2u}) {
    const Example e = load("bulb_8_fragments");
    const GatedEngine gated;
    DecodeFractureOptions o;
    o.fracture.threads = threads;
    auto job = FractureJob::start(e.mesh.positions, e.mesh.triangles, gated, o);
    gated.wait_entered();  // the first split has started and waits
    EXPECT_EQ(job->poll().state, FractureJobState::kRunning);
    EXPECT_EQ(job->poll().splits, 0u);
    job->cancel();
    gated.open();
    const Result<DecodedFracture>& r = job->result();
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().status, Status::kCancelled);
    EXPECT_NE(r.error().message.find("cancelled"), std::string::npos) << r.error().message;
    EXPECT_EQ(job->poll().state, FractureJobState::kCancelled);
    EXPECT_LE(job->poll().splits, 1u) << "no split after the cancel";
    EXPECT_TRUE(job->take_fragments().empty());
  }
}

// Destroying a running job cancels it and joins its worker (under ASan: nothing leaks).
TEST(FractureJob, DestroyWhileRunning) {
  const Example e = load("vase_three_pieces");
  const GatedEngine gated;
  {
    auto job = FractureJob::start(e.mesh.positions, e.mesh.triangles, gated);
    gated.wait_entered();
    gated.open();
  }  // ~FractureJob: cancel + join
  SUCCEED();
}

}  // namespace
}  // namespace meshbits

namespace meshbits {
namespace {

// A volume built only over a region (VolumeCutterParams::region) is its crop to that region.
TEST(CutterCrop, VolumeRegionIsTheCrop) {
  VolumeCutterParams v;
  v.field = [](double x, double y, double z) {
    return 0.8 - std::sqrt(x * x + y * y + z * z) + 0.1 * std::sin(6 * x) * std::cos(5 * y + z);
  };
  v.quality = 32;
  v.position = {0.7, 0.6, 0.5};
  v.scale = 0.9;
  v.euler = {0.2, 0.6, -0.3};
  CutterCrop crop;
  auto full = make_volume_cutter(v, &crop);
  ASSERT_TRUE(full.ok());
  ASSERT_TRUE(static_cast<bool>(crop));
  Box3 region;
  region.extend({-1, -1, -1});
  region.extend({1, 1, 1});
  v.region = region;
  auto part = make_volume_cutter(v);
  ASSERT_TRUE(part.ok());
  EXPECT_LT(part->triangle_count(), full->triangle_count());
  EXPECT_TRUE(check_solid(*part, cgal, "region").ok());
  EXPECT_EQ(triangles_centred_in(*part, region), triangles_centred_in(*full, region));
  const std::optional<SolidMesh> cropped = crop(region);
  ASSERT_TRUE(cropped.has_value());
  EXPECT_EQ(cropped->positions.size(), part->positions.size());
  EXPECT_EQ(triangles_centred_in(*cropped, region), triangles_centred_in(*part, region));
}

}  // namespace
}  // namespace meshbits

namespace meshbits {
namespace {

// A volume's crop is marching cubes on its grid with every sample outside
// volume_sample_range(box) set to NaN (cutter.hpp), computed over that range's window only
// (marching_cubes_window()): the same positions and triangles, bit for bit, as the masked whole
// grid. Identity placement, so the expected surface needs no transform. Boxes inside, across the
// grid's boundary, a single cell, and beyond the padding.
TEST(CutterCrop, VolumeCropEqualsTheMaskedGridsSurface) {
  VolumeCutterParams v;
  v.field = [](double x, double y, double z) {
    return 0.75 - std::sqrt(x * x + y * y + z * z) +
           0.15 * std::sin(7 * x) * std::cos(6 * y - 2 * z);
  };
  v.quality = 24;
  CutterCrop crop;
  ASSERT_TRUE(make_volume_cutter(v, &crop).ok());
  ASSERT_TRUE(static_cast<bool>(crop));
  ScalarGrid grid;
  grid.nx = grid.ny = grid.nz = v.quality;
  grid.origin = {-1, -1, -1};
  grid.spacing = 2.0 / (v.quality - 1);
  const uint32_t q = v.quality;
  const std::vector<std::array<double, 6>> boxes = {
      {-0.3, -0.2, -0.1, 0.2, 0.4, 0.3},      {0.5, 0.5, 0.5, 1.5, 1.5, 1.5},
      {-1.2, -0.1, -0.9, -0.6, 0.1, 0.9},     {0.01, 0.02, 0.03, 0.02, 0.03, 0.04},
      {-0.95, -0.95, -0.95, 0.95, 0.9, 0.95}, {0.6, -0.8, -1.5, 0.9, 0.8, -0.7}};
  size_t nonempty = 0;
  for (const auto& b : boxes) {
    Box3 box;
    box.extend({b[0], b[1], b[2]});
    box.extend({b[3], b[4], b[5]});
    const VolumeSampleRange range = volume_sample_range(v, box);
    const std::optional<SolidMesh> got = crop(box);
    if (range.all) {
      EXPECT_FALSE(got.has_value());
      continue;
    }
    ASSERT_TRUE(got.has_value());
    nonempty += got->triangle_count() > 0;
    grid.values.assign(size_t{q} * q * q, 0);
    bool inside = false;
    for (uint32_t k = 0; k < q; ++k)
      for (uint32_t j = 0; j < q; ++j)
        for (uint32_t i = 0; i < q; ++i) {
          double& s = grid.values[(size_t{k} * q + j) * q + i];
          s = range.contains(i, j, k)
                  ? v.field(-1 + grid.spacing * i, -1 + grid.spacing * j, -1 + grid.spacing * k)
                  : std::nan("");
          inside |= s > v.threshold;
        }
    const SolidMesh want = inside ? marching_cubes(grid, v.threshold) : SolidMesh{};
    EXPECT_EQ(got->positions, want.positions) << b[0] << " " << b[1] << " " << b[2];
    EXPECT_EQ(got->triangles, want.triangles) << b[0] << " " << b[1] << " " << b[2];
  }
  EXPECT_GE(nonempty, 4u);
}

}  // namespace
}  // namespace meshbits
