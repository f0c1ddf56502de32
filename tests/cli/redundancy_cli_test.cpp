// `meshbits embed --redundancy` end to end (docs/format.md section 12): the payload survives
// gltf-transform simplify (which deletes vertices and leaves the others bit-exact) on the shared
// glTF samples, `info` reports the layout and its capacity cost, and files written without the
// flag carry no redundant layout.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "testing/cli_run.hpp"
#include "testing/shared_data.hpp"

namespace meshbits {
namespace {

namespace fs = std::filesystem;
using testing::json_of;
using testing::meshbits;
using testing::run_binary;
using testing::TempDir;

// gltf-transform, installed by `npm ci` in tests/validator (scripts/setup.sh).
fs::path gltf_transform() {
  return fs::path(MESHBITS_GLTF_VALIDATOR).parent_path() / "node_modules" / ".bin" /
         "gltf-transform";
}

const std::string kText = "this note must survive simplify";

size_t vertex_count(const fs::path& file) {
  const testing::CliRun r = meshbits({"info", file.string(), "--json"});
  if (r.code != 0) return 0;
  return json_of(r)["vertices"].get<size_t>();
}

// Every shared .glb sample that can hold a redundant note: embed, simplify at gltf-transform's
// default settings, extract. Samples too small for the layout are skipped (reported).
TEST(RedundancyCli, SurvivesGltfTransformSimplifyOnTheSharedSamples) {
  const std::vector<fs::path> files = testing::shared_files("gltf", {".glb"});
  if (files.empty()) GTEST_SKIP() << "../shared/gltf not found under " << testing::shared_dir();
  std::error_code ec;
  if (!fs::exists(gltf_transform(), ec)) {
    GTEST_SKIP() << "gltf-transform not installed at " << gltf_transform()
                 << " (run npm ci in tests/validator)";
  }
  TempDir dir;
  int tested = 0, deleted = 0;
  for (const fs::path& f : files) {
    const std::string stem = f.stem().string();
    if (f.string().find("Draco") != std::string::npos ||
        f.string().find("Quantized") != std::string::npos) {
      continue;  // positions not float32: nothing to embed into
    }
    const fs::path enc = dir.path() / (stem + ".enc.glb"), simp = dir.path() / (stem + ".simp.glb");
    const testing::CliRun e =
        meshbits({"embed", f.string(), "-o", enc.string(), "--text", kText, "--redundancy", "-q"});
    if (e.code == 4) {
      std::printf("%s: too small for a redundant payload (%s)\n", stem.c_str(), e.err.c_str());
      continue;
    }
    ASSERT_EQ(e.code, 0) << stem << ": " << e.err;
    const testing::CliRun s =
        run_binary(gltf_transform().string(), {"simplify", enc.string(), simp.string()});
    ASSERT_EQ(s.code, 0) << stem << ": " << s.err << s.out;
    const size_t before = vertex_count(enc), after = vertex_count(simp);
    const testing::CliRun x = meshbits({"extract", simp.string(), "--name", "note", "-o", "-"});
    EXPECT_EQ(x.code, 0) << stem << ": " << x.err;
    EXPECT_EQ(x.out, kText) << stem;
    std::printf("%s: %zu -> %zu vertices after simplify, payload %s\n", stem.c_str(), before, after,
                x.out == kText ? "extracted" : "LOST");
    ++tested;
    if (after < before) ++deleted;
  }
  EXPECT_GE(tested, 2);
  EXPECT_GE(deleted, 1) << "simplify deleted no vertex of any sample: the test proves nothing";
}

TEST(RedundancyCli, InfoShowsTheLayoutAndItsCapacityCost) {
  TempDir dir;
  const fs::path in = fs::path(MESHBITS_DATA_DIR) / "meshes" / "vase.obj";
  const fs::path red = dir.path() / "red.obj", plain = dir.path() / "plain.obj";
  testing::CliRun e = meshbits(
      {"embed", in.string(), "-o", red.string(), "--text", "hello", "--redundancy=0.3", "--json"});
  ASSERT_EQ(e.code, 0) << e.err;
  const auto ej = json_of(e);
  ASSERT_TRUE(ej["redundancy"].is_object()) << e.out;
  EXPECT_GE(ej["redundancy"]["parity_fraction"].get<double>(), 0.3);
  EXPECT_GT(ej["redundancy"]["cost_ratio"].get<double>(), 1.0);

  testing::CliRun i = meshbits({"info", red.string()});
  ASSERT_EQ(i.code, 0) << i.err;
  EXPECT_NE(i.out.find("redundancy:   R 0.3"), std::string::npos) << i.out;
  EXPECT_NE(i.out.find("capacity cost"), std::string::npos) << i.out;
  const auto ij = json_of(meshbits({"info", red.string(), "--json"}));
  EXPECT_EQ(ij["payload"]["redundancy"]["layout_bits"], ej["redundancy"]["layout_bits"]);

  // Without the flag: the plain layout, and info says nothing about redundancy.
  e = meshbits({"embed", in.string(), "-o", plain.string(), "--text", "hello", "--json"});
  ASSERT_EQ(e.code, 0) << e.err;
  EXPECT_TRUE(json_of(e)["redundancy"].is_null());
  i = meshbits({"info", plain.string()});
  EXPECT_EQ(i.out.find("redundancy:"), std::string::npos) << i.out;
  EXPECT_TRUE(
      json_of(meshbits({"info", plain.string(), "--json"}))["payload"]["redundancy"].is_null());
}

TEST(RedundancyCli, RefusesAParityFractionOutOfRange) {
  TempDir dir;
  const fs::path in = fs::path(MESHBITS_DATA_DIR) / "meshes" / "vase.obj";
  for (const std::string bad : {"--redundancy=2", "--redundancy=0.01", "--redundancy=x"}) {
    const testing::CliRun r =
        meshbits({"embed", in.string(), "-o", (dir.path() / "o.obj").string(), "--text", "a", bad});
    EXPECT_EQ(r.code, 1) << bad << ": " << r.err;
    EXPECT_NE(r.err.find("--redundancy"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir.path() / "o.obj"));
  }
}

}  // namespace
}  // namespace meshbits
