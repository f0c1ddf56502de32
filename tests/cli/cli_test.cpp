// End-to-end tests of the meshbits command-line tool: every command through the real binary,
// exit codes, messages, outputs left (or not left) on disk.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <sys/wait.h>

#include <cstdlib>
#include <cstring>
#include <set>
#include <fstream>
#include <random>
#include <sstream>

#include "meshbits/io/mesh_file.hpp"
#include "testing/files.hpp"
#include "testing/point_meshes.hpp"
#include "testing/cli_run.hpp"
#include "testing/shared_data.hpp"

namespace meshbits {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

using testing::CliRun;
using testing::meshbits;
using testing::quote;
using testing::slurp;

using testing::write_sphere_obj;

std::vector<uint8_t> random_bytes(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<uint8_t> b(n);
  for (auto& x : b) x = static_cast<uint8_t>(rng());
  return b;
}

void write_bytes(const fs::path& p, const std::vector<uint8_t>& b) {
  std::ofstream o(p, std::ios::binary);
  o.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

TEST(Cli, HelpAndVersionExitZeroAndUsageErrorsExitOne) {
  CliRun r = meshbits({"--help"});
  EXPECT_EQ(r.code, 0);
  for (const char* cmd : {"info", "embed", "extract", "verify"}) EXPECT_NE(r.out.find(cmd), std::string::npos) << cmd;
  for (const char* cmd : {"info", "embed", "extract", "verify"}) {
    CliRun h = meshbits({cmd, "--help"});
    EXPECT_EQ(h.code, 0) << cmd;
    EXPECT_NE(h.out.find("Usage"), std::string::npos) << cmd;
  }
  r = meshbits({"--version"});
  EXPECT_EQ(r.code, 0);
  EXPECT_EQ(r.out.rfind("meshbits ", 0), 0u);
  EXPECT_EQ(meshbits({}).code, 1);
  EXPECT_EQ(meshbits({"frobnicate"}).code, 1);
  r = meshbits({"embed", "x.obj", "-o", "y.obj"});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("meshbits: error:"), std::string::npos);
  EXPECT_EQ(meshbits({"embed", "x.obj", "-o", "y.obj", "--text", "a", "--bits", "24"}).code, 1);
}

TEST(Cli, EmbedExtractVerifyRoundTripBitExactOnObj) {
  TempDir dir;
  write_sphere_obj(dir / "s.obj");
  const auto data = random_bytes(300, 1);
  write_bytes(dir / "data.bin", data);
  CliRun e = meshbits({"embed", (dir / "s.obj").string(), "-o", (dir / "e.obj").string(), "--file",
                    (dir / "data.bin").string(), "--json"});
  ASSERT_EQ(e.code, 0) << e.err;
  const auto rep = nlohmann::json::parse(e.out);
  for (size_t a = 0; a < 3; ++a) EXPECT_LE(rep["measured_displacement"][a], rep["max_displacement"][a]);
  EXPECT_GT(rep["coordinates_changed"].get<int>(), 0);

  CliRun x = meshbits({"extract", (dir / "e.obj").string(), "-o", (dir / "back.bin").string()});
  ASSERT_EQ(x.code, 0) << x.err;
  const std::string back = slurp(dir / "back.bin");
  ASSERT_EQ(std::vector<uint8_t>(back.begin(), back.end()), data);
  CliRun v = meshbits({"verify", (dir / "e.obj").string()});
  EXPECT_EQ(v.code, 0) << v.err;
  EXPECT_NE(v.out.find("ok"), std::string::npos);
  // The input carries nothing.
  CliRun none = meshbits({"verify", (dir / "s.obj").string()});
  EXPECT_EQ(none.code, 3);
  EXPECT_NE(none.err.find("no meshbits payload"), std::string::npos) << none.err;
  EXPECT_EQ(meshbits({"extract", (dir / "s.obj").string(), "-o", (dir / "none.bin").string()}).code, 3);
  EXPECT_FALSE(fs::exists(dir / "none.bin"));
}

TEST(Cli, ReEmbedKeepsRecordsReplacesSameNameAndInfoListsThem) {
  TempDir dir;
  write_sphere_obj(dir / "s.obj");
  const std::string s = (dir / "s.obj").string(), a = (dir / "a.obj").string(), b = (dir / "b.obj").string(),
                    c = (dir / "c.obj").string();
  ASSERT_EQ(meshbits({"embed", s, "-o", a, "--text", "first", "--name", "one"}).code, 0);
  ASSERT_EQ(meshbits({"embed", a, "-o", b, "--text", "second", "--name", "two"}).code, 0);
  ASSERT_EQ(meshbits({"embed", b, "-o", c, "--text", "replaced", "--name", "one"}).code, 0);
  CliRun info = meshbits({"info", c, "--json"});
  ASSERT_EQ(info.code, 0) << info.err;
  const auto j = nlohmann::json::parse(info.out);
  ASSERT_EQ(j["payload"]["records"].size(), 2u);
  EXPECT_EQ(j["payload"]["records"][0]["name"], "one");
  EXPECT_EQ(j["payload"]["records"][0]["text"], "replaced");
  EXPECT_EQ(j["payload"]["records"][1]["text"], "second");
  EXPECT_EQ(j["capacity"].size(), 6u);
  EXPECT_TRUE(j["capacity"][0]["default"].get<bool>());
  // Several records: extract needs a name.
  EXPECT_EQ(meshbits({"extract", c, "-o", "-"}).code, 1);
  CliRun two = meshbits({"extract", c, "--name", "two", "-o", "-"});
  EXPECT_EQ(two.code, 0);
  EXPECT_EQ(two.out, "second");
  CliRun missing = meshbits({"extract", c, "--name", "three", "-o", "-"});
  EXPECT_EQ(missing.code, 3);
  EXPECT_NE(missing.err.find("'one', 'two'"), std::string::npos) << missing.err;
  // The text report names the records too.
  CliRun text = meshbits({"info", c});
  EXPECT_NE(text.out.find("text 'two'"), std::string::npos) << text.out;
}

// Reorder vertices (remapping faces) and triangles of an encoded OBJ, as an optimiser would.
TEST(Cli, PayloadSurvivesVertexAndTriangleReorderingInTheFile) {
  TempDir dir;
  write_sphere_obj(dir / "s.obj");
  ASSERT_EQ(meshbits({"embed", (dir / "s.obj").string(), "-o", (dir / "e.obj").string(), "--text", "order free"}).code,
            0);
  std::vector<std::string> vlines, flines;
  std::istringstream in(slurp(dir / "e.obj"));
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("v ", 0) == 0) vlines.push_back(line);
    if (line.rfind("f ", 0) == 0) flines.push_back(line);
  }
  const auto perm = testing::random_permutation(vlines.size(), 3);  // new position -> old vertex
  std::vector<size_t> where(perm.size());
  for (size_t i = 0; i < perm.size(); ++i) where[perm[i]] = i;
  std::ofstream o(dir / "shuffled.obj");
  for (uint32_t old : perm) o << vlines[old] << "\n";
  std::vector<std::string> faces;
  for (const auto& f : flines) {
    std::istringstream fs_(f.substr(2));
    std::string out = "f";
    for (size_t idx; fs_ >> idx;) out.append(" ").append(std::to_string(where[idx - 1] + 1));
    faces.push_back(out);
  }
  std::shuffle(faces.begin(), faces.end(), std::mt19937(5));
  for (const auto& f : faces) o << f << "\n";
  o.close();
  CliRun x = meshbits({"extract", (dir / "shuffled.obj").string(), "-o", "-"});
  ASSERT_EQ(x.code, 0) << x.err;
  EXPECT_EQ(x.out, "order free");
}

TEST(Cli, BadInputGivesClearErrorsDocumentedExitCodesAndNoOutput) {
  TempDir dir;
  write_sphere_obj(dir / "s.obj", 6, 8);
  const std::string s = (dir / "s.obj").string(), out = (dir / "out.obj").string();
  // Payload larger than the capacity: exit 4.
  write_bytes(dir / "big.bin", random_bytes(100000, 2));
  CliRun big = meshbits({"embed", s, "-o", out, "--file", (dir / "big.bin").string()});
  EXPECT_EQ(big.code, 4);
  EXPECT_NE(big.err.find("needs"), std::string::npos) << big.err;
  EXPECT_FALSE(fs::exists(out));
  // Output over the input: refused, input untouched.
  const std::string before = slurp(s);
  CliRun self = meshbits({"embed", s, "-o", s, "--text", "x"});
  EXPECT_NE(self.code, 0);
  EXPECT_EQ(slurp(s), before);
  // Missing file: exit 2 naming it.
  CliRun missing = meshbits({"info", (dir / "nope.obj").string()});
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.err.find("nope.obj"), std::string::npos);
  // NaN positions: refused for embedding.
  {
    std::ofstream o(dir / "nan.obj");
    o << "v 0 0 0\nv 1 0 nan\nv 0 1 0\nv 1 1 1\nf 1 2 3\n";
  }
  CliRun nan = meshbits({"embed", (dir / "nan.obj").string(), "-o", out, "--text", "x"});
  EXPECT_EQ(nan.code, 2);
  EXPECT_NE(nan.err.find("NaN"), std::string::npos) << nan.err;
  EXPECT_FALSE(fs::exists(out));
  // Garbage file with a mesh extension.
  write_bytes(dir / "junk.glb", random_bytes(500, 3));
  CliRun junk = meshbits({"info", (dir / "junk.glb").string()});
  EXPECT_EQ(junk.code, 2);
  EXPECT_NE(junk.err.find("junk.glb"), std::string::npos);
  // Unknown extension.
  write_bytes(dir / "mesh.xyz", random_bytes(10, 4));
  EXPECT_EQ(meshbits({"info", (dir / "mesh.xyz").string()}).code, 2);
  for (const auto& e : fs::directory_iterator(dir.path())) {
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << "left behind: " << e.path();
  }
}

TEST(Cli, CorruptedPayloadIsDetectedNeverDecoded) {
  TempDir dir;
  write_sphere_obj(dir / "s.obj");
  const std::string e = (dir / "e.obj").string();
  ASSERT_EQ(meshbits({"embed", (dir / "s.obj").string(), "-o", e, "--text", std::string(200, 'z')}).code, 0);
  // Change the last decimal digit of many coordinates in the middle of the file: slot bits move.
  std::string text = slurp(e);
  std::istringstream in(text);
  std::ostringstream o;
  int n = 0;
  for (std::string line; std::getline(in, line); ++n) {
    if (line.rfind("v ", 0) == 0 && n % 3 == 0) {
      const size_t sp = line.find(' ', 2);
      std::string x = line.substr(2, sp - 2);
      float f = std::strtof(x.c_str(), nullptr);
      uint32_t u;
      std::memcpy(&u, &f, 4);
      u ^= 1u;
      std::memcpy(&f, &u, 4);
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.9g", double{f});
      std::string rebuilt = "v ";
      rebuilt.append(buf);
      rebuilt.append(line, sp, std::string::npos);
      line = rebuilt;
    }
    o << line << "\n";
  }
  std::ofstream(dir / "bad.obj") << o.str();
  CliRun v = meshbits({"verify", (dir / "bad.obj").string()});
  EXPECT_EQ(v.code, 3) << v.out << v.err;
  CliRun x = meshbits({"extract", (dir / "bad.obj").string(), "-o", (dir / "x.txt").string()});
  EXPECT_EQ(x.code, 3);
  EXPECT_FALSE(fs::exists(dir / "x.txt"));
}

// Every mesh of ../shared: embed what fits, extract it bit-exact, displacement within the bound;
// glTF outputs pass the Khronos validator with no issue the input did not have.
using testing::validator_codes;

TEST(Cli, EveryFloatMeshOfTheSharedDataRoundTrips) {
  std::vector<fs::path> files = testing::shared_files("meshes", {".obj"});
  for (auto& f : testing::shared_files("gltf", {".gltf", ".glb"})) files.push_back(f);
  if (files.empty()) GTEST_SKIP() << "../shared not found under " << testing::shared_dir();
  size_t done = 0, refused = 0, too_small = 0;
  for (const fs::path& f : files) {
    SCOPED_TRACE(f.string());
    TempDir dir;
    const fs::path out = dir / ("enc" + f.extension().string());
    CliRun info = meshbits({"info", f.string(), "--json"});
    const std::string name = f.string();
    const bool compressed = name.find("Draco") != std::string::npos || name.find("Quantized") != std::string::npos;
    if (compressed || name.find("SparseAccessor") != std::string::npos) {
      EXPECT_EQ(info.code, 2) << info.out;
      EXPECT_FALSE(info.err.empty());
      if (compressed) {
        EXPECT_TRUE(info.err.find("Draco") != std::string::npos || info.err.find("quantiz") != std::string::npos ||
                    info.err.find("KHR_") != std::string::npos)
            << info.err;
      }
      ++refused;
      continue;
    }
    ASSERT_EQ(info.code, 0) << info.err;
    const auto j = nlohmann::json::parse(info.out);
    const uint64_t room = j["capacity"][0]["payload_bytes"].get<uint64_t>();
    if (room < 2) {  // e.g. a single triangle with 2 non-zero coordinates: too small, said so
      CliRun small = meshbits({"embed", f.string(), "-o", out.string(), "--text", "ab", "--name", "x"});
      EXPECT_EQ(small.code, 4) << small.err;
      EXPECT_NE(small.err.find("holds only"), std::string::npos) << small.err;
      EXPECT_FALSE(fs::exists(out));
      ++too_small;
      continue;
    }
    const auto data = random_bytes(std::min<uint64_t>(room - 1, 4096), 7);  // name "x" costs a byte
    write_bytes(dir / "d.bin", data);
    CliRun e = meshbits({"embed", f.string(), "-o", out.string(), "--file", (dir / "d.bin").string(), "--name", "x",
                      "--json"});
    ASSERT_EQ(e.code, 0) << e.err;
    const auto rep = nlohmann::json::parse(e.out);
    for (size_t a = 0; a < 3; ++a) ASSERT_LE(rep["measured_displacement"][a], rep["max_displacement"][a]);
    CliRun x = meshbits({"extract", out.string(), "--name", "x", "-o", (dir / "back.bin").string()});
    ASSERT_EQ(x.code, 0) << x.err;
    const std::string back = slurp(dir / "back.bin");
    ASSERT_EQ(std::vector<uint8_t>(back.begin(), back.end()), data);
    if (f.extension() != ".obj") {
      bool ran_in = false, ran_out = false;
      const auto before = validator_codes(f, ran_in);
      const auto after = validator_codes(out, ran_out);
      if (!ran_in || !ran_out) {
        if (std::getenv("CI")) {
          ADD_FAILURE() << "the glTF validator did not run (node + tests/validator/node_modules needed)";
        }
      } else {
        for (const auto& c : after) EXPECT_TRUE(before.count(c)) << "new validator issue " << c;
      }
    }
    ++done;
  }
  // The default tolerance holds ~3 bits per axis since meshbits 0.3 (was 10, docs/render.md): 9 more
  // tiny samples (a payload under 2 bytes) are too small for it than before.
  EXPECT_GE(done, 14u);
  EXPECT_GE(refused, 4u);
  EXPECT_LE(too_small, 12u);
}

}  // namespace
}  // namespace meshbits
