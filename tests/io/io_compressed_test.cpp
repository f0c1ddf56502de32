// Lossless compressed glTF inputs (src/io/gltf_compressed.cpp) and axis-relabelled files: the
// payload embedded before gltf-transform's meshopt / Draco compression (float positions kept) or
// before an exact axis relabelling is found and extracts bit-exact; quantizing compressors are
// refused with the right reason; compressed files are never written.
//
// Inputs are made here, in a temp folder, from data/meshes (and ../shared/gltf when present) with
// meshbits and tests/validator's gltf-transform (skipped with a message when node or it is absent).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>

#include "meshbits/core/records.hpp"
#include "meshbits/io/mesh_file.hpp"
#include "testing/shared_data.hpp"

namespace meshbits {
namespace {

namespace fs = std::filesystem;

const fs::path kValidator = fs::path(MESHBITS_GLTF_VALIDATOR).parent_path();

// Why gltf-transform cannot run here, or empty.
std::string node_tools_missing() {
  if (std::system("node --version >/dev/null 2>&1") != 0) return "node not found";
  if (!fs::exists(kValidator / "node_modules/.bin/gltf-transform"))
    return "tests/validator/node_modules/.bin/gltf-transform not installed (run scripts/setup.sh)";
  return {};
}

bool run(const std::string& cmd) { return std::system((cmd + " >/dev/null 2>&1").c_str()) == 0; }
std::string q(const fs::path& p) {
  std::string s = "'";
  s += p.string();
  s += "'";
  return s;
}
bool gltf_transform(const std::string& args) {
  return run(q(kValidator / "node_modules/.bin/gltf-transform") + " " + args);
}
bool meshopt_float(const fs::path& in, const fs::path& out) {
  return run("node " + q(kValidator / "meshopt_float.mjs") + " " + q(in) + " " + q(out));
}

const Record kNote = make_text_record("note", "survives lossless compression and axis swaps");

// A GLB of data/meshes/NAME.obj carrying kNote, written into `dir`.
fs::path encoded_project_mesh(const testing::TempDir& dir, const std::string& name) {
  Result<MeshFile> obj = MeshFile::load(fs::path(MESHBITS_DATA_DIR) / "meshes" / (name + ".obj"));
  EXPECT_TRUE(obj.ok()) << obj.error().message;
  if (!obj) return {};
  FragmentMesh m;
  m.name = name;
  m.positions.assign(obj->positions().begin(), obj->positions().end());
  m.triangles = obj->mesh().triangles;
  m.interior.assign(m.triangles.size() / 3, 0);
  const fs::path plain = dir / (name + "-plain.glb"), enc = dir / (name + ".glb");
  EXPECT_TRUE(write_fragments_glb(plain, {m}).ok());
  Result<MeshFile> f = MeshFile::load(plain);
  EXPECT_TRUE(f.ok());
  if (!f) return {};
  Result<WriteReport> w = embed(f->positions(), {kNote});
  EXPECT_TRUE(w.ok()) << w.error().message;
  EXPECT_TRUE(f->save(enc).ok());
  return enc;
}

void expect_note(const fs::path& file, const std::string& what) {
  Result<MeshFile> f = MeshFile::load(file);
  ASSERT_TRUE(f.ok()) << what << ": " << f.error().message;
  Result<Record> r = extract_record(f->positions(), "note");
  ASSERT_TRUE(r.ok()) << what << ": " << r.error().message;
  EXPECT_EQ(r->body, kNote.body) << what;
}

TEST(CompressedInput, MeshoptWithFloatPositionsIsReadAndNotWritten) {
  if (const std::string why = node_tools_missing(); !why.empty()) GTEST_SKIP() << why;
  testing::TempDir dir;
  const fs::path enc = encoded_project_mesh(dir, "vase");
  const fs::path mo = dir / "vase-meshopt.glb";
  ASSERT_TRUE(meshopt_float(enc, mo));
  expect_note(mo, "meshopt");
  Result<MeshFile> f = MeshFile::load(mo);
  ASSERT_TRUE(f.ok());
  Result<void> s = f->save(dir / "out.glb");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status(), Status::kUnsupported);
  EXPECT_NE(s.error().message.find("vase-meshopt.glb"), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find("EXT_meshopt_compression"), std::string::npos);
  EXPECT_NE(s.error().message.find("gltf-transform cp"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "out.glb"));
}

TEST(CompressedInput, GltfTransformMeshoptQuantizesPositionsAndIsRefusedForThat) {
  if (const std::string why = node_tools_missing(); !why.empty()) GTEST_SKIP() << why;
  testing::TempDir dir;
  const fs::path enc = encoded_project_mesh(dir, "vase");
  const fs::path mo = dir / "vase-meshopt-q.glb";
  ASSERT_TRUE(gltf_transform("meshopt " + q(enc) + " " + q(mo)));
  Result<MeshFile> f = MeshFile::load(mo);
  ASSERT_FALSE(f.ok());
  EXPECT_EQ(f.status(), Status::kUnsupported);
  // The real reason (integer positions), not "buffer 1 has no uri".
  EXPECT_NE(f.error().message.find("KHR_mesh_quantization"), std::string::npos)
      << f.error().message;
  EXPECT_EQ(f.error().message.find("no uri"), std::string::npos) << f.error().message;
}

TEST(CompressedInput, DracoWithFloatPositionsIsReadAndNotWritten) {
  if (const std::string why = node_tools_missing(); !why.empty()) GTEST_SKIP() << why;
  testing::TempDir dir;
  const fs::path enc = encoded_project_mesh(dir, "vase");
  const fs::path dr = dir / "vase-draco.glb";
  ASSERT_TRUE(gltf_transform("draco " + q(enc) + " " + q(dr) + " --quantize-position 0"));
  expect_note(dr, "draco");
  Result<MeshFile> f = MeshFile::load(dr);
  ASSERT_TRUE(f.ok());
  Result<MeshFile> orig = MeshFile::load(enc);
  ASSERT_TRUE(orig.ok());
  EXPECT_EQ(f->mesh().triangle_count(), orig->mesh().triangle_count());
  Result<void> s = f->save(dir / "out.glb");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("KHR_draco_mesh_compression"), std::string::npos)
      << s.error().message;
}

TEST(CompressedInput, DracoQuantizedPositionsAreRefusedAsQuantized) {
  if (const std::string why = node_tools_missing(); !why.empty()) GTEST_SKIP() << why;
  testing::TempDir dir;
  const fs::path enc = encoded_project_mesh(dir, "vase");
  const fs::path dr = dir / "vase-draco-q.glb";
  ASSERT_TRUE(gltf_transform("draco " + q(enc) + " " + q(dr)));  // default: 14-bit positions
  Result<MeshFile> f = MeshFile::load(dr);
  ASSERT_FALSE(f.ok());
  EXPECT_EQ(f.status(), Status::kUnsupported);
  EXPECT_NE(f.error().message.find("quantized positions"), std::string::npos) << f.error().message;
  EXPECT_NE(f.error().message.find("14 bits"), std::string::npos) << f.error().message;
  EXPECT_NE(f.error().message.find("--quantize-position 0"), std::string::npos);
}

// Every shared glTF sample that takes a payload: meshopt and Draco (float positions) keep it.
TEST(CompressedInput, SharedSamplesKeepTheirPayloadThroughLosslessCompression) {
  if (const std::string why = node_tools_missing(); !why.empty()) GTEST_SKIP() << why;
  const std::vector<fs::path> samples = testing::shared_files("gltf", {".glb"});
  if (samples.empty()) GTEST_SKIP() << "no shared glTF samples under " << testing::shared_dir();
  testing::TempDir dir;
  int tried = 0;
  for (const fs::path& in : samples) {
    Result<MeshFile> f = MeshFile::load(in);
    if (!f || !embed(f->positions(), {kNote}).ok()) continue;  // refused inputs: other tests
    const std::string stem = in.stem().string();
    const fs::path enc = dir / (stem + ".glb");
    if (!f->save(enc).ok()) continue;
    ++tried;
    const fs::path mo = dir / (stem + "-mo.glb"), dr = dir / (stem + "-dr.glb");
    if (meshopt_float(enc, mo))  // gltf-transform cannot meshopt-encode some samples' attributes
      expect_note(mo, stem + " meshopt");
    else
      std::cout << "[ note ] " << stem << ": gltf-transform could not write it with meshopt\n";
    if (gltf_transform("draco " + q(enc) + " " + q(dr) + " --quantize-position 0"))
      expect_note(dr, stem + " draco");
    else
      ADD_FAILURE() << stem << ": gltf-transform draco failed";
  }
  EXPECT_GT(tried, 0);
}

// ---- axis relabelling ------------------------------------------------------------------------

// Blender's Y-up to Z-up conversion: (x, y, z) -> (x, z, -y).
AxisPermutation blender() {
  AxisPermutation p;
  p.source = {0, 2, 1};
  p.negated = 4;
  return p;
}

// Embeds kNote into `in`, relabels the positions in memory (every permutation) and through a
// saved file (Blender's), and extracts. False when the sample takes no payload.
bool check_relabelled(const fs::path& in, const testing::TempDir& dir) {
  Result<MeshFile> f = MeshFile::load(in);
  if (!f || !embed(f->positions(), {kNote}).ok()) return false;
  const std::vector<float> enc(f->positions().begin(), f->positions().end());
  for (unsigned t = 0; t < AxisPermutation::kCount; ++t) {
    const AxisPermutation p = AxisPermutation::from_index(t);
    std::vector<float> file(enc.size());
    p.map(enc, file);
    Result<Record> r = extract_record(file, "note");
    EXPECT_TRUE(r.ok()) << in << " " << p.describe() << ": " << r.error().message;
    if (r) {
      EXPECT_EQ(r->body, kNote.body) << in << " " << p.describe();
    }
  }
  // Through a file: the relabelled positions saved (POSITION min/max follow), loaded, located.
  blender().map(enc, f->positions());
  const fs::path out = dir / (in.stem().string() + "-zup" + in.extension().string());
  Result<void> s = f->save(out);
  EXPECT_TRUE(s.ok()) << s.error().message;
  Result<MeshFile> back = MeshFile::load(out);
  EXPECT_TRUE(back.ok());
  if (!back) return true;
  Result<LocatedPayload> found = locate(back->positions());
  EXPECT_TRUE(found.ok()) << out << ": " << found.error().message;
  if (found) {
    EXPECT_EQ(found->container.find("note")->body, kNote.body);
    // Which file axis became the encoded x, its sign and the order always show.
    EXPECT_EQ(found->axes.inverse().source, blender().inverse().source) << found->axes.describe();
  }
  return true;
}

TEST(AxisRelabelled, ProjectMeshesExtractUnderEveryRelabelling) {
  testing::TempDir dir;
  for (const char* name : {"vase", "bulb", "log"}) {
    const fs::path enc = encoded_project_mesh(dir, name);
    EXPECT_TRUE(check_relabelled(enc, dir)) << name;
  }
}

TEST(AxisRelabelled, EverySharedSampleWithAPayloadExtractsRelabelled) {
  const std::vector<fs::path> samples = testing::shared_files("gltf", {".gltf", ".glb"});
  if (samples.empty()) GTEST_SKIP() << "no shared glTF samples under " << testing::shared_dir();
  testing::TempDir dir;
  int checked = 0;
  for (const fs::path& in : samples) checked += check_relabelled(in, dir) ? 1 : 0;
  EXPECT_GT(checked, 0);
}

}  // namespace
}  // namespace meshbits
