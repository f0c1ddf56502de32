// glTF 2.0 reading and byte-preserving writing (src/io/gltf_*.cpp), the JSON locator
// (src/io/json_text.cpp) and the derived writers. The tests read files back with the tests' one
// independent GLB/JSON reader (testing/gltf_reader.hpp, nlohmann), not with the library's.
#include <gtest/gtest.h>

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <sstream>

#include "io/json_text.hpp"
#include "meshbits/io/mesh_file.hpp"
#include "testing/files.hpp"
#include "testing/gltf_reader.hpp"
#include "testing/perturb.hpp"
#include "testing/shared_data.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;
using meshbits::MeshFile;
using meshbits::Status;
using namespace meshbits::testing;  // TempDir, the reader (gltf_reader.hpp), perturb, write_text

namespace {

// ---- file helpers (the independent reader is testing/gltf_reader.hpp) --------------------------

void write_bytes(const fs::path& p, std::span<const uint8_t> b) {
  meshbits::testing::write_text(p, {reinterpret_cast<const char*>(b.data()), b.size()});
}


uint32_t bits(float f) { return std::bit_cast<uint32_t>(f); }

// ---- the validator ---------------------------------------------------------------------------

struct Validation {
  int errors = 0;
  std::set<std::string> codes;  // issue codes without their JSON pointers
};

std::string validator_unavailable() {
  const fs::path script = MESHBITS_GLTF_VALIDATOR;
  if (!fs::exists(script)) return "validator script " + script.string() + " missing";
  if (!fs::exists(script.parent_path() / "node_modules" / "gltf-validator"))
    return "tests/validator/node_modules missing (run `npm ci` in tests/validator)";
  if (std::system("node --version >/dev/null 2>&1") != 0) return "node not found";
  return {};
}

#define REQUIRE_VALIDATOR()                                                    \
  if (const std::string why = validator_unavailable(); !why.empty()) {         \
    if (std::getenv("CI")) FAIL() << "glTF validator required in CI: " << why; \
    GTEST_SKIP() << "glTF validator unavailable: " << why;                     \
  }

// Run the validator on several files at once (a few node processes in parallel).
std::vector<Validation> validate_many(const std::vector<fs::path>& files) {
  std::vector<Validation> out(files.size());
  constexpr size_t kParallel = 4;
  for (size_t start = 0; start < files.size(); start += kParallel) {
    std::vector<FILE*> pipes;
    for (size_t i = start; i < std::min(files.size(), start + kParallel); ++i) {
      const std::string cmd =
          "node '" + std::string(MESHBITS_GLTF_VALIDATOR) + "' '" + files[i].string() + "' 2>&1";
      pipes.push_back(::popen(cmd.c_str(), "r"));
    }
    for (size_t k = 0; k < pipes.size(); ++k) {
      std::string text;
      char buf[4096];
      while (pipes[k] && std::fgets(buf, sizeof buf, pipes[k])) text += buf;
      if (pipes[k]) ::pclose(pipes[k]);
      Validation& v = out[start + k];
      const json r = json::parse(text, nullptr, false);
      if (r.is_discarded() || !r.contains("errors")) {
        ADD_FAILURE() << "validator failed on " << files[start + k] << ": " << text;
        v.errors = -1;
        continue;
      }
      v.errors = r["errors"].get<int>();
      for (const auto& c : r["codes"]) {
        const std::string code = c.get<std::string>();
        v.codes.insert(code.substr(0, code.find('@')));
      }
    }
  }
  return out;
}

Validation validate(const fs::path& file) { return validate_many({file})[0]; }

// ---- synthetic files -------------------------------------------------------------------------

struct Fixture {
  json j;
  std::vector<uint8_t> bin;

  Fixture() {
    j["asset"] = {{"version", "2.0"}};
    j["buffers"] = json::array();
    j["bufferViews"] = json::array();
    j["accessors"] = json::array();
  }
  size_t view(const void* data, size_t n, size_t stride = 0, int target = 0,
              size_t pad_before = 0) {
    bin.resize(bin.size() + pad_before);
    while (bin.size() % 4) bin.push_back(0);
    json v = {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", n}};
    if (stride) v["byteStride"] = stride;
    if (target) v["target"] = target;
    const auto* b = static_cast<const uint8_t*>(data);
    bin.insert(bin.end(), b, b + n);
    j["bufferViews"].push_back(v);
    return j["bufferViews"].size() - 1;
  }
  size_t accessor(size_t view_index, size_t offset, int component, size_t count, const char* type) {
    json a = {
        {"bufferView", view_index}, {"componentType", component}, {"count", count}, {"type", type}};
    if (offset) a["byteOffset"] = offset;
    j["accessors"].push_back(a);
    return j["accessors"].size() - 1;
  }
  // min/max of a float VEC3 accessor from its bytes.
  void bounds(size_t accessor_index) {
    json& a = j["accessors"][accessor_index];
    const json& v = j["bufferViews"][a["bufferView"].get<size_t>()];
    const size_t stride = v.value("byteStride", size_t{12});
    const size_t off = v.value("byteOffset", size_t{0}) + a.value("byteOffset", size_t{0});
    std::array<float, 3> mn{INFINITY, INFINITY, INFINITY}, mx{-INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < a["count"].get<size_t>(); ++i)
      for (size_t c = 0; c < 3; ++c) {
        float f;
        std::memcpy(&f, bin.data() + off + i * stride + 4 * c, 4);
        mn[c] = std::min(mn[c], f);
        mx[c] = std::max(mx[c], f);
      }
    a["min"] = {mn[0], mn[1], mn[2]};
    a["max"] = {mx[0], mx[1], mx[2]};
  }
};

const float kCube[24] = {-1, -1, -1, 1, -1, -1, 1, 1, -1, -1, 1, -1,
                         -1, -1, 1,  1, -1, 1,  1, 1, 1,  -1, 1, 1};
const uint16_t kCubeIdx[36] = {0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4,
                               3, 7, 6, 3, 6, 2, 1, 2, 6, 1, 6, 5, 0, 4, 7, 0, 7, 3};

Fixture cube() {
  Fixture f;
  const size_t pv = f.view(kCube, sizeof kCube, 0, 34962);
  const size_t iv = f.view(kCubeIdx, sizeof kCubeIdx, 0, 34963);
  const size_t pa = f.accessor(pv, 0, 5126, 8, "VEC3");
  f.bounds(pa);
  const size_t ia = f.accessor(iv, 0, 5123, 36, "SCALAR");
  f.j["meshes"] = json::array(
      {{{"name", "cube"},
        {"primitives", json::array({{{"attributes", {{"POSITION", pa}}}, {"indices", ia}}})}}});
  f.j["nodes"] = json::array({{{"mesh", 0}, {"name", "cube"}}});
  f.j["scenes"] = json::array({{{"nodes", {0}}}});
  f.j["scene"] = 0;
  return f;
}

enum class Layout { kGlb, kExternal, kDataUri };

fs::path write_fixture(Fixture f, const fs::path& dir, const std::string& stem, Layout layout) {
  while (f.bin.size() % 4) f.bin.push_back(0);
  if (layout == Layout::kGlb) {
    f.j["buffers"] = json::array({{{"byteLength", f.bin.size()}}});
    std::string text = f.j.dump();
    while (text.size() % 4) text += ' ';
    std::vector<uint8_t> out;
    auto put = [&](uint32_t v) {
      for (int k = 0; k < 4; ++k) out.push_back(static_cast<uint8_t>(v >> (8 * k)));
    };
    put(0x46546C67);
    put(2);
    put(static_cast<uint32_t>(28 + text.size() + f.bin.size()));
    put(static_cast<uint32_t>(text.size()));
    put(0x4E4F534A);
    out.insert(out.end(), text.begin(), text.end());
    put(static_cast<uint32_t>(f.bin.size()));
    put(0x004E4942);
    out.insert(out.end(), f.bin.begin(), f.bin.end());
    const fs::path p = dir / (stem + ".glb");
    write_bytes(p, out);
    return p;
  }
  if (layout == Layout::kExternal) {
    f.j["buffers"] = json::array({{{"byteLength", f.bin.size()}, {"uri", stem + ".bin"}}});
    write_bytes(dir / (stem + ".bin"), f.bin);
  } else {
    std::string b64;
    static const char* kA = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    for (size_t i = 0; i < f.bin.size(); i += 3) {
      uint32_t v = static_cast<uint32_t>(f.bin[i]) << 16;
      if (i + 1 < f.bin.size()) v |= static_cast<uint32_t>(f.bin[i + 1]) << 8;
      if (i + 2 < f.bin.size()) v |= f.bin[i + 2];
      b64 += kA[v >> 18];
      b64 += kA[(v >> 12) & 63];
      b64 += i + 1 < f.bin.size() ? kA[(v >> 6) & 63] : '=';
      b64 += i + 2 < f.bin.size() ? kA[v & 63] : '=';
    }
    f.j["buffers"] = json::array(
        {{{"byteLength", f.bin.size()}, {"uri", "data:application/octet-stream;base64," + b64}}});
  }
  const fs::path p = dir / (stem + ".gltf");
  write_text(p, f.j.dump(2) + "\n");
  return p;
}

// ---- the shared-sample round-trip property -----------------------------------------------------

enum class Refusal { kNone, kDraco, kQuantized, kSparse };

Refusal expected_refusal(const json& j) {
  for (const auto& m : j.value("meshes", json::array()))
    for (const auto& p : m["primitives"])
      if (p.contains("extensions") && p["extensions"].contains("KHR_draco_mesh_compression"))
        return Refusal::kDraco;
  for (size_t a : gltf_position_accessors(j)) {
    const json& acc = j["accessors"][a];
    if (acc["componentType"].get<int>() != 5126) return Refusal::kQuantized;
    if (acc.contains("sparse")) return Refusal::kSparse;
  }
  return Refusal::kNone;
}

// Checks that `out` differs from `in` only in POSITION element bytes, POSITION min/max and the
// buffer/image uris (which must resolve to the same bytes), and that min/max are exact.
void expect_only_positions_differ(const fs::path& in_path, const fs::path& out_path) {
  GltfDoc in = read_gltf_doc(in_path), out = read_gltf_doc(out_path);
  ASSERT_EQ(in.glb, out.glb);
  const std::set<size_t> pos = gltf_position_accessors(in.j);
  // Buffers: same length; bytes outside POSITION elements identical.
  ASSERT_EQ(in.j["buffers"].size(), out.j["buffers"].size());
  for (size_t b = 0; b < in.j["buffers"].size(); ++b) {
    const auto ib = gltf_buffer(in, b), ob = gltf_buffer(out, b);
    ASSERT_EQ(ib.size(), ob.size()) << "buffer " << b;
    std::vector<char> mask(ib.size(), 0);
    for (size_t a : pos) {
      const GltfElements s = gltf_elements(in.j, a, 12);
      if (s.buffer != b) continue;
      for (size_t i = 0; i < s.count; ++i)
        std::fill_n(mask.begin() + static_cast<std::ptrdiff_t>(s.offset + i * s.stride), 12, 1);
    }
    for (size_t k = 0; k < ib.size(); ++k)
      if (!mask[k]) {
        ASSERT_EQ(ib[k], ob[k]) << "buffer " << b << " byte " << k << " is not a position byte";
      }
  }
  if (in.glb) {
    // GLB: header length right, JSON chunk padded, BIN padding and later chunks identical.
    EXPECT_EQ(read_u32_le(out.file.data() + 8), out.file.size());
    EXPECT_EQ(read_u32_le(out.file.data() + 12) % 4, 0u);
    EXPECT_EQ(in.bin_size, out.bin_size);
    EXPECT_TRUE(
        std::equal(in.file.begin() + static_cast<std::ptrdiff_t>(in.after_bin), in.file.end(),
                   out.file.begin() + static_cast<std::ptrdiff_t>(out.after_bin), out.file.end()));
  }
  // Images referenced by uri resolve to the same files.
  if (in.j.contains("images"))
    for (size_t i = 0; i < in.j["images"].size(); ++i) {
      const json& im = in.j["images"][i];
      if (!im.contains("uri") || im["uri"].get<std::string>().rfind("data:", 0) == 0) continue;
      const fs::path a = in.dir / uri_decode(im["uri"]),
                     b = out.dir / uri_decode(out.j["images"][i]["uri"]);
      if (fs::exists(a)) {
        EXPECT_TRUE(fs::equivalent(a, b)) << a << " vs " << b;
      }
    }
  // POSITION min/max are the exact bounds of the data.
  for (size_t a : pos) {
    const std::vector<float> v = gltf_floats(out, a, 3);
    for (int which = 0; which < 2; ++which) {
      const char* key = which == 0 ? "min" : "max";
      if (!in.j["accessors"][a].contains(key)) continue;
      for (size_t c = 0; c < 3; ++c) {
        float e = v[c];
        for (size_t i = c; i < v.size(); i += 3)
          e = which == 0 ? std::min(e, v[i]) : std::max(e, v[i]);
        EXPECT_EQ(out.j["accessors"][a][key][c].get<double>(), static_cast<double>(e))
            << "accessor " << a << " " << key;
      }
    }
  }
  // Everything else in the JSON is equal.
  for (GltfDoc* d : {&in, &out}) {
    for (size_t a : pos) {
      d->j["accessors"][a].erase("min");
      d->j["accessors"][a].erase("max");
    }
    for (auto& b : d->j["buffers"]) b.erase("uri");
    if (d->j.contains("images"))
      for (auto& im : d->j["images"]) im.erase("uri");
  }
  EXPECT_EQ(in.j, out.j);
}

struct Sample {
  fs::path path;
  Refusal refusal;
};

std::vector<Sample> samples() {
  std::vector<Sample> out;
  for (const fs::path& p : meshbits::testing::shared_files("gltf", {".gltf", ".glb"}))
    out.push_back({p, expected_refusal(read_gltf_doc(p).j)});
  return out;
}

}  // namespace

// ---- shared samples ---------------------------------------------------------------------------

TEST(GltfShared, FloatSamplesRoundTripBitExactChangingOnlyPositionBytes) {
  const auto all = samples();
  if (all.empty())
    GTEST_SKIP() << "no shared glTF samples under " << meshbits::testing::shared_dir();
  TempDir dir;
  size_t tested = 0;
  for (const Sample& s : all) {
    if (s.refusal != Refusal::kNone) continue;
    SCOPED_TRACE(s.path.string());
    auto f = MeshFile::load(s.path);
    ASSERT_TRUE(f) << f.error().message;
    const auto triangles = f->mesh().triangles;
    const size_t instances = f->mesh().instances.size();
    ASSERT_GT(f->mesh().vertex_count(), 0u);
    const std::vector<float> want = perturb(f->positions());
    const fs::path out = dir / (std::to_string(tested) + s.path.extension().string());
    auto saved = f->save(out);
    ASSERT_TRUE(saved) << saved.error().message;
    auto g = MeshFile::load(out);
    ASSERT_TRUE(g) << g.error().message;
    ASSERT_EQ(g->mesh().positions.size(), want.size());
    for (size_t i = 0; i < want.size(); ++i)
      ASSERT_EQ(bits(g->mesh().positions[i]), bits(want[i])) << i;
    EXPECT_EQ(g->mesh().triangles, triangles);
    EXPECT_EQ(g->mesh().instances.size(), instances);
    expect_only_positions_differ(s.path, out);
    ++tested;
  }
  EXPECT_GE(tested, 10u);
}

TEST(GltfShared, SavingBesideACopyKeepsUrisAndWritesChangedBufferAsSidecar) {
  const auto all = samples();
  if (all.empty()) GTEST_SKIP() << "no shared glTF samples";
  TempDir dir;
  size_t tested = 0;
  for (const Sample& s : all) {
    if (s.refusal != Refusal::kNone || s.path.extension() != ".gltf") continue;
    SCOPED_TRACE(s.path.string());
    const fs::path copy = dir / std::to_string(tested);
    fs::copy(s.path.parent_path(), copy, fs::copy_options::recursive);
    const fs::path in = copy / s.path.filename();
    const auto before = read_file_bytes(in);
    auto f = MeshFile::load(in);
    ASSERT_TRUE(f) << f.error().message;
    perturb(f->positions());
    const fs::path out = copy / "saved.gltf";
    ASSERT_TRUE(f->save(out));
    EXPECT_EQ(read_file_bytes(in), before);  // input untouched
    const GltfDoc d = read_gltf_doc(out);
    const GltfDoc src = read_gltf_doc(in);
    // Buffers holding positions moved to saved.bin / saved_<i>.bin; other uris are unchanged.
    for (size_t b = 0; b < d.j["buffers"].size(); ++b) {
      const std::string uri = d.j["buffers"][b]["uri"];
      const std::string orig = src.j["buffers"][b]["uri"];
      if (uri != orig) {
        EXPECT_TRUE(uri == "saved.bin" || uri == "saved_" + std::to_string(b) + ".bin") << uri;
      }
    }
    if (d.j.contains("images")) {
      for (size_t i = 0; i < d.j["images"].size(); ++i)
        EXPECT_EQ(d.j["images"][i], src.j["images"][i]);
    }
    expect_only_positions_differ(in, out);
    ++tested;
  }
  EXPECT_GE(tested, 4u);
}

TEST(GltfShared, UnchangedSaveIsByteIdentical) {
  const auto all = samples();
  if (all.empty()) GTEST_SKIP() << "no shared glTF samples";
  TempDir dir;
  for (const Sample& s : all) {
    if (s.refusal != Refusal::kNone || s.path.extension() != ".glb") continue;
    auto f = MeshFile::load(s.path);
    ASSERT_TRUE(f) << f.error().message;
    const fs::path out = dir / s.path.filename();
    ASSERT_TRUE(f->save(out));
    EXPECT_EQ(read_file_bytes(out), read_file_bytes(s.path)) << s.path;
  }
}

TEST(GltfShared, CompressedQuantizedAndSparseSamplesAreRefusedNamingTheReason) {
  const auto all = samples();
  if (all.empty()) GTEST_SKIP() << "no shared glTF samples";
  std::map<Refusal, int> seen;
  for (const Sample& s : all) {
    if (s.refusal == Refusal::kNone) continue;
    SCOPED_TRACE(s.path.string());
    auto f = MeshFile::load(s.path);
    ASSERT_FALSE(f);
    EXPECT_EQ(f.status(), Status::kUnsupported);
    const std::string& msg = f.error().message;
    const char* name = s.refusal == Refusal::kDraco       ? "KHR_draco_mesh_compression"
                       : s.refusal == Refusal::kQuantized ? "KHR_mesh_quantization"
                                                          : "sparse";
    EXPECT_NE(msg.find(name), std::string::npos) << msg;
    EXPECT_NE(msg.find(s.path.filename().string()), std::string::npos) << msg;
    EXPECT_NE(msg.find("e.g."), std::string::npos) << "says what to do: " << msg;
    ++seen[s.refusal];
  }
  EXPECT_GE(seen[Refusal::kDraco], 1);
  EXPECT_GE(seen[Refusal::kQuantized], 1);
  EXPECT_GE(seen[Refusal::kSparse], 1);
}

TEST(GltfShared, ValidatorReportsNoNewIssueAfterSave) {
  const auto all = samples();
  if (all.empty()) GTEST_SKIP() << "no shared glTF samples";
  REQUIRE_VALIDATOR();
  TempDir dir;
  std::vector<fs::path> files;  // input, output, input, output, ...
  for (const Sample& s : all) {
    if (s.refusal != Refusal::kNone) continue;
    auto f = MeshFile::load(s.path);
    ASSERT_TRUE(f);
    perturb(f->positions());
    const fs::path out = dir / (std::to_string(files.size()) + s.path.extension().string());
    ASSERT_TRUE(f->save(out));
    files.push_back(s.path);
    files.push_back(out);
  }
  const std::vector<Validation> v = validate_many(files);
  for (size_t i = 0; i < files.size(); i += 2) {
    SCOPED_TRACE(files[i].string());
    EXPECT_LE(v[i + 1].errors, v[i].errors);
    for (const std::string& c : v[i + 1].codes)
      EXPECT_TRUE(v[i].codes.count(c)) << "new validator issue " << c;
  }
}

TEST(GltfShared, SharedPositionAccessorIsCountedOnceAndModesTriangulate) {
  MESHBITS_REQUIRE_SHARED(p, "gltf/MeshPrimitiveModes/glTF/MeshPrimitiveModes.gltf");
  auto f = MeshFile::load(p);
  ASSERT_TRUE(f) << f.error().message;
  const GltfDoc d = read_gltf_doc(p);
  ASSERT_EQ(gltf_position_accessors(d.j).size(), 1u);
  EXPECT_EQ(f->mesh().vertex_count(),
            d.j["accessors"][*gltf_position_accessors(d.j).begin()]["count"].get<size_t>());
  for (uint32_t v : f->mesh().triangles) EXPECT_LT(v, f->mesh().vertex_count());
  EXPECT_GT(f->mesh().triangle_count(), 0u);
}

// ---- synthetic files ----------------------------------------------------------------------------

TEST(Gltf, CubeRoundTripsInEveryBufferLayout) {
  for (Layout layout : {Layout::kGlb, Layout::kExternal, Layout::kDataUri}) {
    TempDir dir, out_dir;
    const fs::path in = write_fixture(cube(), dir.path(), "cube", layout);
    auto f = MeshFile::load(in);
    ASSERT_TRUE(f) << f.error().message;
    EXPECT_EQ(f->mesh().vertex_count(), 8u);
    EXPECT_EQ(f->mesh().triangle_count(), 12u);
    ASSERT_EQ(f->mesh().instances.size(), 1u);
    EXPECT_EQ(f->mesh().instances[0].name, "cube");
    const std::vector<uint32_t> idx(kCubeIdx, kCubeIdx + 36);
    EXPECT_EQ(f->mesh().triangles, idx);
    const fs::path same = dir / ("same" + in.extension().string());
    ASSERT_TRUE(f->save(same));
    if (layout != Layout::kExternal) {
      EXPECT_EQ(read_file_bytes(same), read_file_bytes(in));  // no change: identical
    }
    const std::vector<float> want = perturb(f->positions());
    const fs::path out = out_dir / ("out" + in.extension().string());
    ASSERT_TRUE(f->save(out));
    auto g = MeshFile::load(out);
    ASSERT_TRUE(g) << g.error().message;
    for (size_t i = 0; i < want.size(); ++i) ASSERT_EQ(bits(g->mesh().positions[i]), bits(want[i]));
    expect_only_positions_differ(in, out);
    if (layout == Layout::kExternal) {
      EXPECT_TRUE(fs::exists(out_dir / "out.bin"));
      EXPECT_EQ(read_gltf_doc(out).j["buffers"][0]["uri"], "out.bin");
    }
  }
}

TEST(Gltf, SharedAndAliasingAccessorsAreOneVertexSet) {
  Fixture f = cube();
  // accessor 2 aliases accessor 0's bytes; accessor 3 is its second half (elements 4..7).
  const size_t a2 = f.accessor(0, 0, 5126, 8, "VEC3");
  f.bounds(a2);
  const size_t a3 = f.accessor(0, 48, 5126, 4, "VEC3");
  f.bounds(a3);
  const uint16_t tri[3] = {0, 1, 2};
  const size_t tv = f.view(tri, sizeof tri, 0, 34963);
  const size_t ta = f.accessor(tv, 0, 5123, 3, "SCALAR");
  f.j["meshes"][0]["primitives"].push_back(
      {{"attributes", {{"POSITION", 0}}}, {"indices", 1}});  // shared
  f.j["meshes"][0]["primitives"].push_back({{"attributes", {{"POSITION", a2}}}, {"indices", 1}});
  f.j["meshes"][0]["primitives"].push_back({{"attributes", {{"POSITION", a3}}}, {"indices", ta}});
  TempDir dir;
  const fs::path in = write_fixture(f, dir.path(), "alias", Layout::kGlb);
  auto m = MeshFile::load(in);
  ASSERT_TRUE(m) << m.error().message;
  ASSERT_EQ(m->mesh().vertex_count(), 8u);
  ASSERT_EQ(m->mesh().triangle_count(), 12u * 3 + 1);
  for (size_t i = 0; i < 36 * 3; ++i) EXPECT_EQ(m->mesh().triangles[i], kCubeIdx[i % 36]);
  const std::vector<uint32_t> last(m->mesh().triangles.end() - 3, m->mesh().triangles.end());
  EXPECT_EQ(last, (std::vector<uint32_t>{4, 5, 6}));
  EXPECT_EQ(m->mesh().instances.size(), 4u);
  m->positions()[3 * 5] = 3.0f;  // vertex 5 is element 5 of a0/a2 and element 1 of a3
  ASSERT_TRUE(m->save(dir / "out.glb"));
  const GltfDoc d = read_gltf_doc(dir / "out.glb");
  for (size_t a : {size_t{0}, a2, a3})
    EXPECT_EQ(d.j["accessors"][a]["max"][0].get<double>(), 3.0) << a;
  expect_only_positions_differ(in, dir / "out.glb");
}

TEST(Gltf, PartiallyOverlappingPositionAccessorsAreRefused) {
  Fixture f = cube();
  const size_t bad = f.accessor(0, 4, 5126, 7, "VEC3");
  f.bounds(bad);
  f.j["meshes"][0]["primitives"].push_back({{"attributes", {{"POSITION", bad}}}});
  TempDir dir;
  auto m = MeshFile::load(write_fixture(f, dir.path(), "overlap", Layout::kGlb));
  ASSERT_FALSE(m);
  EXPECT_EQ(m.status(), Status::kUnsupported);
  EXPECT_NE(m.error().message.find("overlap"), std::string::npos) << m.error().message;
}

TEST(Gltf, InterleavedOffsetsAndStrideAreHonoured) {
  // POSITION at +12 of a 28-byte stride, inside a view at byte 20 of the buffer.
  Fixture f;
  std::vector<float> inter(8 * 7);
  for (size_t v = 0; v < 8; ++v) {
    for (size_t c = 0; c < 7; ++c) inter[v * 7 + c] = 100.0f + static_cast<float>(v * 7 + c);
    for (size_t c = 0; c < 3; ++c) inter[v * 7 + 3 + c] = kCube[v * 3 + c];
  }
  const size_t pv = f.view(inter.data(), inter.size() * 4, 28, 34962, 20);
  const size_t pa = f.accessor(pv, 12, 5126, 8, "VEC3");
  f.bounds(pa);
  const size_t iv = f.view(kCubeIdx, sizeof kCubeIdx, 0, 34963);
  const size_t ia = f.accessor(iv, 0, 5123, 36, "SCALAR");
  f.j["meshes"] = json::array(
      {{{"primitives", json::array({{{"attributes", {{"POSITION", pa}}}, {"indices", ia}}})}}});
  f.j["nodes"] = json::array({{{"mesh", 0}}});
  TempDir dir;
  const fs::path in = write_fixture(f, dir.path(), "inter", Layout::kExternal);
  auto m = MeshFile::load(in);
  ASSERT_TRUE(m) << m.error().message;
  const std::vector<float> cube_pos(kCube, kCube + 24);
  EXPECT_EQ(m->mesh().positions, cube_pos);
  EXPECT_EQ(m->mesh().instances.size(), 1u);  // no scenes: root nodes
  perturb(m->positions());
  TempDir out;
  ASSERT_TRUE(m->save(out / "o.gltf"));
  expect_only_positions_differ(in, out / "o.gltf");
}

TEST(Gltf, StripsFansIndexTypesPointsAndLinesTriangulateLikeTheSpec) {
  Fixture f;
  std::vector<float> pos(3 * 6);
  for (size_t i = 0; i < pos.size(); ++i) pos[i] = static_cast<float>(i) * 0.5f;
  const size_t pv = f.view(pos.data(), pos.size() * 4, 0, 34962);
  const size_t pa = f.accessor(pv, 0, 5126, 6, "VEC3");
  f.bounds(pa);
  const uint8_t i8[6] = {0, 1, 2, 3, 4, 5};
  const uint16_t i16[6] = {5, 4, 3, 2, 1, 0};
  const uint32_t i32[5] = {0, 2, 3, 4, 5};
  const size_t v8 = f.view(i8, 6), v16 = f.view(i16, 12), v32 = f.view(i32, 20);
  const size_t a8 = f.accessor(v8, 0, 5121, 6, "SCALAR"),
               a16 = f.accessor(v16, 0, 5123, 6, "SCALAR"),
               a32 = f.accessor(v32, 0, 5125, 5, "SCALAR");
  auto prim = [&](int mode, json indices) {
    json p = {{"attributes", {{"POSITION", pa}}}, {"mode", mode}};
    if (!indices.is_null()) p["indices"] = indices;
    return p;
  };
  f.j["meshes"] = json::array(
      {{{"primitives", json::array({prim(5, a8), prim(6, a32), prim(4, a16), prim(5, nullptr),
                                    prim(0, a8), prim(1, a8), prim(2, a8), prim(3, a8)})}}});
  f.j["nodes"] = json::array({{{"mesh", 0}}});
  f.j["scenes"] = json::array({{{"nodes", {0}}}});
  TempDir dir;
  auto m = MeshFile::load(write_fixture(f, dir.path(), "modes", Layout::kGlb));
  ASSERT_TRUE(m) << m.error().message;
  // Spec: strip triangle i = (v[i], v[i+1+i%2], v[i+2-i%2]); fan i = (v[i+1], v[i+2], v[0]).
  std::vector<uint32_t> want;
  auto strip = [&](const std::vector<uint32_t>& v) {
    for (size_t i = 0; i + 2 < v.size(); ++i)
      want.insert(want.end(), {v[i], v[i + 1 + i % 2], v[i + 2 - i % 2]});
  };
  strip({0, 1, 2, 3, 4, 5});
  const std::vector<uint32_t> fan{0, 2, 3, 4, 5};
  for (size_t i = 0; i + 2 < fan.size(); ++i)
    want.insert(want.end(), {fan[i + 1], fan[i + 2], fan[0]});
  want.insert(want.end(), {5, 4, 3, 2, 1, 0});
  strip({0, 1, 2, 3, 4, 5});
  EXPECT_EQ(m->mesh().triangles, want);
  EXPECT_EQ(m->mesh().instances.size(), 4u);  // points and lines draw no triangles
}

TEST(Gltf, IndexOutOfRangeAndBadAccessorsAreParseErrors) {
  TempDir dir;
  {
    Fixture f = cube();
    const uint16_t bad[3] = {0, 1, 8};
    const size_t v = f.view(bad, sizeof bad);
    f.j["meshes"][0]["primitives"][0]["indices"] = f.accessor(v, 0, 5123, 3, "SCALAR");
    auto m = MeshFile::load(write_fixture(f, dir.path(), "idx", Layout::kGlb));
    ASSERT_FALSE(m);
    EXPECT_EQ(m.status(), Status::kParseError);
    EXPECT_NE(m.error().message.find("out of range"), std::string::npos) << m.error().message;
  }
  {
    Fixture f = cube();
    f.j["accessors"][0]["count"] = 9;  // past the end of its bufferView
    auto m = MeshFile::load(write_fixture(f, dir.path(), "count", Layout::kGlb));
    ASSERT_FALSE(m);
    EXPECT_EQ(m.status(), Status::kParseError) << m.error().message;
  }
  {
    Fixture f = cube();
    f.j["bufferViews"][0]["byteStride"] = 8;  // smaller than a VEC3 of floats
    auto m = MeshFile::load(write_fixture(f, dir.path(), "stride", Layout::kGlb));
    ASSERT_FALSE(m);
    EXPECT_EQ(m.status(), Status::kParseError) << m.error().message;
  }
}

TEST(Gltf, InstancesComposeTheNodeHierarchyOfTheDefaultScene) {
  Fixture f = cube();
  const double s = std::sqrt(0.5);
  f.j["nodes"] = json::array({
      {{"name", "parent"},
       {"translation", {1, 2, 3}},
       {"rotation", {0, 0, s, s}},
       {"scale", {2, 2, 2}},
       {"children", {1}}},
      {{"name", "child"},
       {"matrix", {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 10, 0, 0, 1}},
       {"mesh", 0}},
      {{"name", "other scene"}, {"mesh", 0}},
  });
  f.j["scenes"] = json::array({{{"nodes", {2}}}, {{"nodes", {0}}}});
  f.j["scene"] = 1;
  TempDir dir;
  auto m = MeshFile::load(write_fixture(f, dir.path(), "tree", Layout::kGlb));
  ASSERT_TRUE(m) << m.error().message;
  ASSERT_EQ(m->mesh().instances.size(), 1u);
  const auto& t = m->mesh().instances[0].transform;
  EXPECT_EQ(m->mesh().instances[0].name, "child");
  // parent = T(1,2,3) Rz(90) S(2); child = T(10,0,0): world maps x -> 2*Rz*x + (1,2,3) +
  // 2*Rz*(10,0,0)
  const float want[16] = {0, 2, 0, 0, -2, 0, 0, 0, 0, 0, 2, 0, 1, 22, 3, 1};
  for (size_t i = 0; i < 16; ++i) EXPECT_NEAR(t[i], want[i], 1e-6) << i;
  EXPECT_FALSE(m->mesh().has_several_transforms());
  // Without a default scene, every scene is instanced.
  f.j.erase("scene");
  auto all = MeshFile::load(write_fixture(f, dir.path(), "tree2", Layout::kGlb));
  ASSERT_TRUE(all);
  EXPECT_EQ(all->mesh().instances.size(), 2u);
  EXPECT_TRUE(all->mesh().has_several_transforms());  // the child's and 'other scene''s
  // A node reached twice is not a tree.
  f.j["nodes"][1]["children"] = {0};
  auto cyc = MeshFile::load(write_fixture(f, dir.path(), "cycle", Layout::kGlb));
  ASSERT_FALSE(cyc);
  EXPECT_EQ(cyc.status(), Status::kParseError);
}

TEST(Gltf, GpuInstancingGivesOneInstancePerInstance) {
  Fixture f = cube();
  const float tr[9] = {0, 0, 0, 5, 0, 0, 0, 7, 0};
  const size_t v = f.view(tr, sizeof tr);
  const size_t a = f.accessor(v, 0, 5126, 3, "VEC3");
  f.j["nodes"][0]["extensions"] = {
      {"EXT_mesh_gpu_instancing", {{"attributes", {{"TRANSLATION", a}}}}}};
  f.j["extensionsUsed"] = {"EXT_mesh_gpu_instancing"};
  TempDir dir;
  auto m = MeshFile::load(write_fixture(f, dir.path(), "gpu", Layout::kGlb));
  ASSERT_TRUE(m) << m.error().message;
  ASSERT_EQ(m->mesh().instances.size(), 3u);
  EXPECT_EQ(m->mesh().instances[1].transform[12], 5.0f);
  EXPECT_EQ(m->mesh().instances[2].transform[13], 7.0f);
  EXPECT_TRUE(m->mesh().has_several_transforms());
}

TEST(Gltf, MorphTargetDeltasAreNotInTheReservoirAndStayUnchanged) {
  Fixture f = cube();
  std::vector<float> delta(24, 0.25f);
  const size_t dv = f.view(delta.data(), 96);
  const size_t da = f.accessor(dv, 0, 5126, 8, "VEC3");
  f.bounds(da);
  f.j["meshes"][0]["primitives"][0]["targets"] = json::array({{{"POSITION", da}}});
  TempDir dir;
  const fs::path in = write_fixture(f, dir.path(), "morph", Layout::kGlb);
  auto m = MeshFile::load(in);
  ASSERT_TRUE(m);
  EXPECT_EQ(m->mesh().vertex_count(), 8u);
  perturb(m->positions());
  ASSERT_TRUE(m->save(dir / "o.glb"));
  expect_only_positions_differ(in, dir / "o.glb");  // the delta bytes are outside the mask
  EXPECT_EQ(gltf_floats(read_gltf_doc(dir / "o.glb"), da, 3), delta);
}

// Meshopt streams are decoded (io_compressed_test: real files); plain bytes labelled as one are
// a stream that does not decode.
TEST(Gltf, MeshoptStreamThatDoesNotDecodeIsAParseErrorNamingTheExtension) {
  Fixture f = cube();
  f.j["bufferViews"][0]["extensions"] = {{"EXT_meshopt_compression",
                                          {{"buffer", 0},
                                           {"byteLength", 96},
                                           {"byteStride", 12},
                                           {"count", 8},
                                           {"mode", "ATTRIBUTES"}}}};
  f.j["extensionsUsed"] = {"EXT_meshopt_compression"};
  TempDir dir;
  auto m = MeshFile::load(write_fixture(f, dir.path(), "meshopt", Layout::kGlb));
  ASSERT_FALSE(m);
  EXPECT_EQ(m.status(), Status::kParseError);
  EXPECT_NE(m.error().message.find("EXT_meshopt_compression"), std::string::npos)
      << m.error().message;
}

TEST(Gltf, ImagesAreNeverDecodedAndTheirUrisKeepWorking) {
  Fixture f = cube();
  f.j["images"] = json::array({{{"uri", "missing.png"}}, {{"uri", "tex/garbage%20file.png"}}});
  TempDir dir, out;
  fs::create_directory(dir / "tex");
  write_text(dir / "tex" / "garbage file.png", "this is not a PNG");
  const fs::path in = write_fixture(f, dir.path(), "img", Layout::kExternal);
  auto m = MeshFile::load(in);
  ASSERT_TRUE(m) << m.error().message;
  perturb(m->positions());
  ASSERT_TRUE(m->save(out / "o.gltf"));
  const GltfDoc d = read_gltf_doc(out / "o.gltf");
  EXPECT_TRUE(fs::equivalent(out.path() / uri_decode(d.j["images"][1]["uri"]),
                             dir / "tex" / "garbage file.png"));
  expect_only_positions_differ(in, out / "o.gltf");
}

TEST(Gltf, OnlyChangedExternalBuffersAreWrittenAndNothingReferencedIsOverwritten) {
  // Two buffers: positions in "a b+c.bin", indices in "idx.bin".
  Fixture f = cube();
  std::vector<uint8_t> pos(f.bin.begin(), f.bin.begin() + 96),
      idx(f.bin.begin() + 96, f.bin.begin() + 96 + 72);
  f.j["buffers"] = json::array(
      {{{"byteLength", 96}, {"uri", "a%20b%2Bc.bin"}}, {{"byteLength", 72}, {"uri", "idx.bin"}}});
  f.j["bufferViews"][1]["buffer"] = 1;
  f.j["bufferViews"][1]["byteOffset"] = 0;
  TempDir dir, out;
  write_bytes(dir / "a b+c.bin", pos);
  write_bytes(dir / "idx.bin", idx);
  write_text(dir / "two.gltf", f.j.dump());
  auto m = MeshFile::load(dir / "two.gltf");
  ASSERT_TRUE(m) << m.error().message;
  m->positions()[0] = -1.5f;
  ASSERT_TRUE(m->save(out / "my out.gltf"));
  const GltfDoc d = read_gltf_doc(out / "my out.gltf");
  EXPECT_EQ(d.j["buffers"][0]["uri"], "my%20out.bin");
  EXPECT_TRUE(fs::equivalent(out.path() / uri_decode(d.j["buffers"][1]["uri"]), dir / "idx.bin"));
  EXPECT_EQ(read_file_bytes(dir / "a b+c.bin"), pos);  // original never touched
  // The output refers to the unchanged idx.bin in the input's folder, outside its own: reading it
  // back takes allow_outside_uris (the default reads only inside the file's folder).
  EXPECT_EQ(MeshFile::load(out / "my out.gltf").status(), Status::kUnsupported);
  MeshFile::LoadOptions outside;
  outside.allow_outside_uris = true;
  auto g = MeshFile::load(out / "my out.gltf", outside);
  ASSERT_TRUE(g) << g.error().message;
  EXPECT_EQ(g->mesh().positions[0], -1.5f);
  // Saving as idx.gltf beside the input would make the sidecar idx.bin overwrite the input's
  // buffer.
  auto clash = m->save(dir / "idx.gltf");
  EXPECT_EQ(clash.status(), Status::kInvalidArgument) << clash.error().message;
  EXPECT_FALSE(fs::exists(dir / "idx.gltf"));
  EXPECT_EQ(read_file_bytes(dir / "idx.bin"), idx);
}

TEST(Gltf, SidecarMayReplaceItsOwnBufferOnlyWhenAllowed) {
  TempDir dir;
  const fs::path in = write_fixture(cube(), dir.path(), "cube", Layout::kExternal);
  auto m = MeshFile::load(in);
  ASSERT_TRUE(m);
  m->positions()[0] = -3.0f;
  EXPECT_EQ(m->save(in).status(), Status::kInvalidArgument);
  MeshFile::SaveOptions allow;
  allow.allow_overwrite_input = true;
  ASSERT_TRUE(m->save(in, allow));
  auto g = MeshFile::load(in);
  ASSERT_TRUE(g) << g.error().message;
  EXPECT_EQ(g->mesh().positions[0], -3.0f);
  EXPECT_EQ(read_gltf_doc(in).j["buffers"][0]["uri"], "cube.bin");
}

TEST(Gltf, MinMaxAreWrittenAsShortestTextThatReadsBackExactly) {
  TempDir dir;
  const fs::path in = write_fixture(cube(), dir.path(), "cube", Layout::kGlb);
  auto m = MeshFile::load(in);
  ASSERT_TRUE(m);
  m->positions()[0] = -1.0000001f;
  m->positions()[4] = 1.1e-7f;
  m->positions()[20] = 3.4028235e38f;
  ASSERT_TRUE(m->save(dir / "o.glb"));
  const GltfDoc d = read_gltf_doc(dir / "o.glb");
  const std::string text(d.file.begin() + 20, d.file.begin() + 20 + read_u32_le(d.file.data() + 12));
  for (float f : {-1.0000001f, 3.4028235e38f}) {
    char buf[40];
    const auto r = std::to_chars(buf, buf + sizeof buf, static_cast<double>(f));
    const std::string token(buf, r.ptr);
    EXPECT_NE(text.find(token), std::string::npos) << token;
    EXPECT_EQ(std::strtod(token.c_str(), nullptr), static_cast<double>(f));
    EXPECT_EQ(std::strtof(token.c_str(), nullptr), f);
  }
  // Unchanged components keep their original text: max y was 1 and still is.
  EXPECT_EQ(d.j["accessors"][0]["max"][1].get<double>(), 1.0);
  EXPECT_EQ(d.j["accessors"][0]["min"][1].get<double>(), -1.0);
}

TEST(Gltf, NonFinitePositionsAreRefusedAndNothingIsWritten) {
  TempDir dir;
  auto m = MeshFile::load(write_fixture(cube(), dir.path(), "cube", Layout::kExternal));
  ASSERT_TRUE(m);
  m->positions()[2] = std::numeric_limits<float>::infinity();
  TempDir out;
  EXPECT_EQ(m->save(out / "o.gltf").status(), Status::kInvalidMesh);
  EXPECT_TRUE(fs::is_empty(out.path()));
  EXPECT_EQ(m->save(out / "o.glb").status(), Status::kInvalidArgument);  // format mismatch
}

TEST(Gltf, TruncatedAndGarbledFilesNeverCrashAndFailAsParseErrors) {
  TempDir dir;
  std::vector<fs::path> inputs{write_fixture(cube(), dir.path(), "c", Layout::kGlb),
                               write_fixture(cube(), dir.path(), "c", Layout::kDataUri)};
  if (auto p = meshbits::testing::shared_path("gltf/Box/glTF-Binary/Box.glb"); !p.empty())
    inputs.push_back(p);
  std::mt19937 rng(11);
  for (const fs::path& in : inputs) {
    SCOPED_TRACE(in.string());
    const std::vector<uint8_t> full = read_file_bytes(in);
    const fs::path t = dir / ("t" + in.extension().string());
    for (size_t n = 0; n < full.size(); ++n) {
      // JSON text ends with "}\n": dropping only the newline leaves a valid file.
      if (in.extension() == ".gltf" && n + 1 == full.size()) continue;
      write_bytes(t, std::span(full).first(n));
      auto m = MeshFile::load(t);
      ASSERT_FALSE(m) << "prefix " << n << " loaded";
      ASSERT_EQ(m.status(), Status::kParseError) << n << ": " << m.error().message;
    }
    for (int trial = 0; trial < 400; ++trial) {
      std::vector<uint8_t> g = full;
      const int flips = 1 + static_cast<int>(rng() % 4);
      for (int k = 0; k < flips; ++k) g[rng() % g.size()] = static_cast<uint8_t>(rng());
      write_bytes(t, g);
      auto m = MeshFile::load(t);
      if (m) {
        for (uint32_t i : m->mesh().triangles) ASSERT_LT(i, m->mesh().vertex_count());
        (void)m->save(dir / ("s" + in.extension().string()));
      } else {
        ASSERT_TRUE(m.status() == Status::kParseError || m.status() == Status::kUnsupported)
            << m.error().message;
      }
    }
  }
}

// ---- JSON locator -------------------------------------------------------------------------------

namespace jt = meshbits::json_text;

TEST(JsonText, LocatesValuesWithEscapesNestingWhitespaceAndDuplicates) {
  const std::string text =
      "\xEF\xBB\xBF { \"a\\\"b\" : [1, {\"x\":\"}\\\\\"}, [ ] ] ,\n\t\"m\\u0069n\":[ -1.5e+3 ,2,3],"
      " \"min\": \"shadowed\", \"dup\": 1, \"dup\": {\"k\": true} } ";
  auto root = jt::document(text);
  ASSERT_TRUE(root) << root.error().message;
  auto span_text = [&](jt::Span s) { return text.substr(s.begin, s.size()); };
  auto v = jt::locate(text, *root, {std::string_view("a\"b"), size_t{1}, std::string_view("x")});
  ASSERT_TRUE(v);
  EXPECT_EQ(span_text(*v), "\"}\\\\\"");
  EXPECT_EQ(*jt::string_value(text, *v), "}\\");
  auto mn = jt::locate(text, *root, {std::string_view("min")});  // "m\u0069n" then "min": last wins
  ASSERT_TRUE(mn);
  EXPECT_EQ(span_text(*mn), "\"shadowed\"");
  auto dup = jt::locate(text, *root, {std::string_view("dup"), std::string_view("k")});
  ASSERT_TRUE(dup);
  EXPECT_EQ(span_text(*dup), "true");
  EXPECT_EQ(jt::locate(text, *root, {std::string_view("nope")}).status(), Status::kNotFound);
  EXPECT_EQ(jt::locate(text, *root, {std::string_view("a\"b"), size_t{3}}).status(),
            Status::kNotFound);
  auto edited = jt::apply_edits(text, {{*mn, "[0]"}, {*dup, "false"}});
  ASSERT_TRUE(edited);
  const json j = json::parse(edited->substr(3));
  EXPECT_EQ(j["min"], json::array({0}));
  EXPECT_EQ(j["dup"]["k"], false);
}

TEST(JsonText, SpansAgreeWithNlohmannOnRandomDocuments) {
  std::mt19937 rng(5);
  std::function<json(int)> gen = [&](int depth) -> json {
    const unsigned r = static_cast<unsigned>(rng() % (depth > 3 ? 4 : 6));
    switch (r) {
      case 0:
        return static_cast<double>(static_cast<int>(rng() % 2001) - 1000) / 8.0;
      case 1: {
        std::string s;
        static const char* kPieces[] = {"a",  "\"",   "\\",       "/",
                                        "\n", "\x01", "\xC3\xA9", "\xF0\x9F\x98\x80"};
        for (unsigned k = 0; k < rng() % 6; ++k) s += kPieces[rng() % 8];
        return s;
      }
      case 2:
        return rng() % 2 == 0;
      case 3:
        return nullptr;
      case 4: {
        json a = json::array();
        for (unsigned k = 0; k < rng() % 4; ++k) a.push_back(gen(depth + 1));
        return a;
      }
      default: {
        json o = json::object();
        for (unsigned k = 0; k < rng() % 4; ++k) {
          std::string key(1, 'k');  // appended, not "k" + s: GCC 12 -Wrestrict false positive
          key += "ab\"\\"[rng() % 4];
          o[key] = gen(depth + 1);
        }
        return o;
      }
    }
  };
  for (int trial = 0; trial < 300; ++trial) {
    const json doc = gen(0);
    const std::string text = trial % 2 ? doc.dump(static_cast<int>(rng() % 4)) : doc.dump();
    auto root = jt::document(text);
    ASSERT_TRUE(root) << text;
    // Walk every value reachable from the root and compare.
    std::vector<std::pair<jt::Span, const json*>> todo{{*root, &doc}};
    while (!todo.empty()) {
      auto [span, value] = todo.back();
      todo.pop_back();
      ASSERT_EQ(json::parse(text.substr(span.begin, span.size())), *value);
      if (value->is_object()) {
        for (auto it = value->begin(); it != value->end(); ++it) {
          auto m = jt::member(text, span, it.key());
          ASSERT_TRUE(m);
          todo.push_back({*m, &it.value()});
        }
      } else if (value->is_array()) {
        auto els = jt::elements(text, span);
        ASSERT_TRUE(els);
        ASSERT_EQ(els->size(), value->size());
        for (size_t k = 0; k < els->size(); ++k) todo.push_back({(*els)[k], &(*value)[k]});
      } else if (value->is_string()) {
        auto s = jt::string_value(text, span);
        ASSERT_TRUE(s);
        EXPECT_EQ(*s, value->get<std::string>());
      }
    }
  }
}

TEST(JsonText, MutatedAndTruncatedTextNeverCrashes) {
  const std::string base =
      json::parse(R"({"accessors":[{"min":[1,2,3],"max":[4,5,6],"s":"\u00e9\"x"}],"b":[[[]]]})")
          .dump(1);
  std::mt19937 rng(9);
  for (int trial = 0; trial < 5000; ++trial) {
    std::string t = base.substr(0, rng() % (base.size() + 1));
    if (trial % 2)
      for (int k = 0; k < 3; ++k)
        if (!t.empty()) t[rng() % t.size()] = "{}[]\",:\\u0 -1e"[rng() % 15];
    auto root = jt::document(t);
    // (nlohmann stops at a NUL byte and accepts what precedes it; we do not.)
    const bool nl_ok =
        t.find('\0') == std::string::npos && !json::parse(t, nullptr, false).is_discarded();
    if (!root) {
      EXPECT_EQ(root.status(), Status::kParseError);
      EXPECT_FALSE(nl_ok) << t;  // every valid JSON text is accepted
      continue;
    }
    auto v = jt::locate(
        t, *root, {std::string_view("accessors"), size_t{0}, std::string_view("min"), size_t{2}});
    if (v) {
      EXPECT_LE(v->end, t.size());
    }
  }
}

// ---- derived writers ----------------------------------------------------------------------------

TEST(GltfDerived, VertexColorsAreAttachedToEveryReservoirPrimitiveAndValidate) {
  for (Layout layout : {Layout::kGlb, Layout::kExternal}) {
    TempDir dir, out;
    const fs::path in = write_fixture(cube(), dir.path(), "cube", layout);
    auto m = MeshFile::load(in);
    ASSERT_TRUE(m);
    m->positions()[0] = -1.25f;
    std::vector<float> rgb(24), ao(8);
    for (size_t i = 0; i < rgb.size(); ++i) rgb[i] = static_cast<float>(i) / 24.0f;
    for (size_t i = 0; i < ao.size(); ++i) ao[i] = 1.0f - static_cast<float>(i) / 8.0f;
    const fs::path o = out / ("c" + in.extension().string());
    auto r = meshbits::save_with_vertex_colors(*m, o, rgb, ao);
    ASSERT_TRUE(r) << r.error().message;
    const GltfDoc d = read_gltf_doc(o);
    const json& attrs = d.j["meshes"][0]["primitives"][0]["attributes"];
    ASSERT_TRUE(attrs.contains("COLOR_0") && attrs.contains("_AO"));
    EXPECT_EQ(gltf_floats(d, attrs["COLOR_0"].get<size_t>(), 3), rgb);
    EXPECT_EQ(gltf_floats(d, attrs["_AO"].get<size_t>(), 1), ao);
    auto g = MeshFile::load(o);
    ASSERT_TRUE(g) << g.error().message;
    EXPECT_EQ(g->mesh().positions[0], -1.25f);
    if (validator_unavailable().empty()) {
      const Validation v = validate(o);
      EXPECT_EQ(v.errors, 0);
    }
  }
}

TEST(GltfDerived, VertexColorsOnSharedSamplesValidate) {
  const auto all = samples();
  if (all.empty()) GTEST_SKIP() << "no shared glTF samples";
  REQUIRE_VALIDATOR();
  TempDir dir;
  std::vector<fs::path> outs;
  for (const Sample& s : all) {
    if (s.refusal != Refusal::kNone) continue;
    SCOPED_TRACE(s.path.string());
    auto f = MeshFile::load(s.path);
    ASSERT_TRUE(f);
    const size_t n = f->mesh().vertex_count();
    std::vector<float> rgb(3 * n, 0.5f), ao(n, 0.75f);
    outs.push_back(dir / (std::to_string(outs.size()) + s.path.extension().string()));
    auto r = meshbits::save_with_vertex_colors(*f, outs.back(), rgb, ao);
    ASSERT_TRUE(r) << r.error().message;
  }
  const std::vector<Validation> v = validate_many(outs);
  for (size_t i = 0; i < outs.size(); ++i) EXPECT_EQ(v[i].errors, 0) << outs[i];
}

// write_fragments() without a source (and the deprecated write_fragments_glb(), the same writer
// forced to GLB): a parent node "fragments", one node per fragment, the default and interior
// materials, the fragments' attributes kept.
TEST(GltfDerived, SourcelessFragmentsKeepAttributesAndValidate) {
  std::vector<meshbits::FragmentMesh> frags(3);
  frags[0].name = "a";
  frags[0].positions.assign(kCube, kCube + 24);
  frags[0].triangles.assign(kCubeIdx, kCubeIdx + 36);
  frags[0].interior.assign(12, 0);
  for (size_t t = 6; t < 12; ++t) frags[0].interior[t] = 1;
  frags[0].offset = {1.5f, 0, -2};
  meshbits::AttributeChannel uv;
  uv.name = "TEXCOORD_0";
  uv.components = 2;
  for (size_t v = 0; v < 8; ++v) uv.values.insert(uv.values.end(), {0.125f * float(v), 0.5f});
  frags[0].attributes.push_back(uv);
  frags[1] = frags[0];
  frags[1].name = "b";
  frags[1].interior.assign(12, 0);
  for (float& x : frags[1].positions) x *= 0.1f;
  frags[2].name = "empty";
  TempDir dir;
  for (const char* name : {"f.glb", "g.bin"}) {  // write_fragments_glb(): GLB whatever the name
    const fs::path out = dir / name;
    ASSERT_TRUE(meshbits::write_fragments_glb(out, frags));
    const GltfDoc d = read_gltf_doc(out);
    ASSERT_EQ(d.j["nodes"].size(), 4u);
    EXPECT_EQ(d.j["nodes"][0]["name"], "fragments");
    EXPECT_FALSE(d.j["nodes"][0].contains("matrix"));
    EXPECT_EQ(d.j["nodes"][0]["children"].size(), 3u);
    ASSERT_EQ(d.j["materials"].size(), 1u);
    EXPECT_EQ(d.j["materials"][0]["name"], "interior");
    ASSERT_EQ(d.j["meshes"][0]["primitives"].size(), 2u);
    EXPECT_FALSE(d.j["meshes"][0]["primitives"][0].contains("material"));  // the default
    EXPECT_EQ(d.j["meshes"][0]["primitives"][1]["material"], 0);
    EXPECT_TRUE(d.j["meshes"][0]["primitives"][0]["attributes"].contains("TEXCOORD_0"));
    EXPECT_EQ(d.j["meshes"][1]["primitives"].size(), 1u);
  }
  auto m = MeshFile::load(dir / "f.glb");
  ASSERT_TRUE(m) << m.error().message;
  EXPECT_EQ(m->mesh().vertex_count(), 16u);
  EXPECT_EQ(m->mesh().triangle_count(), 24u);
  ASSERT_EQ(m->mesh().instances.size(), 3u);  // a: default + interior, b: default
  EXPECT_EQ(m->mesh().instances[0].transform[12], 1.5f);
  EXPECT_EQ(m->mesh().instances[0].transform[14], -2.0f);
  auto attrs = m->surface_attributes();
  ASSERT_TRUE(attrs) << attrs.error().message;
  bool has_uv = false;
  for (const meshbits::AttributeChannel& c : attrs->channels) has_uv |= c.name == "TEXCOORD_0";
  EXPECT_TRUE(has_uv);
  if (validator_unavailable().empty()) {
    const Validation v = validate(dir / "f.glb");
    EXPECT_EQ(v.errors, 0);
    EXPECT_EQ(v.codes.count("ACCESSOR_MIN_MISMATCH") + v.codes.count("ACCESSOR_MAX_MISMATCH"), 0u);
  }
  // OBJ too, through write_fragments() (the extension chooses).
  ASSERT_TRUE(meshbits::write_fragments(dir / "f.obj", frags));
  EXPECT_TRUE(fs::exists(dir / "f.mtl"));
  auto o = MeshFile::load(dir / "f.obj");
  ASSERT_TRUE(o) << o.error().message;
  EXPECT_EQ(o->mesh().triangle_count(), 24u);
  // No source: a source material index is refused, and so is a bad index; nothing is written.
  frags[0].materials.assign(12, 0);
  auto bad = meshbits::write_fragments(dir / "m.glb", frags);
  EXPECT_EQ(bad.status(), Status::kInvalidArgument);
  EXPECT_NE(bad.error().message.find("no materials"), std::string::npos) << bad.error().message;
  frags[0].materials.clear();
  frags[0].triangles[0] = 99;
  EXPECT_EQ(meshbits::write_fragments_glb(dir / "bad.glb", frags).status(),
            Status::kInvalidArgument);
  EXPECT_FALSE(fs::exists(dir / "bad.glb"));
  EXPECT_FALSE(fs::exists(dir / "m.glb"));
}
