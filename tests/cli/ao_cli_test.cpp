// End-to-end tests of `meshbits encode-ao` and `meshbits decode` through the real binary: decoded
// AO equals the in-process bake quantized per group, bit for bit; determinism across thread
// counts and runs; other records survive; displacement within the bound; glTF outputs pass the
// Khronos validator; refusals (too small, NaN, no triangles); Ctrl-C; safe extraction.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "meshbits/ao/bake_ao.hpp"
#include "meshbits/ao/ao_record.hpp"
#include "testing/generate/primitives.hpp"
#include "meshbits/io/mesh_file.hpp"
#include "meshbits/core/payload.hpp"
#include "testing/cli_run.hpp"
#include "testing/gltf_reader.hpp"
#include "testing/simple_obj.hpp"
#include "testing/previous_default.hpp"
#include "testing/shared_data.hpp"

extern char** environ;

namespace meshbits {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

#ifdef MESHBITS_SANITIZE
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif

using testing::CliRun;
using testing::meshbits;
using testing::quote;
using testing::slurp;

using testing::json_of;

using testing::write_simple_obj;

// A concave crease with a sphere resting in it: AO from ~0.1 to 1.
Mesh crease_with_ball(uint32_t cells = 16) {
  Mesh m = generate::crease(cells, cells / 2);
  Mesh ball = generate::uv_sphere(24, 12, 0.25, true);
  for (size_t v = 0; v < ball.vertex_count(); ++v) {
    const float shifted[3] = {static_cast<float>(ball.positions[3 * v] + 0.45),
                              static_cast<float>(ball.positions[3 * v + 1] + 0.26),
                              ball.positions[3 * v + 2]};
    std::memcpy(&ball.positions[3 * v], shifted, sizeof shifted);
  }
  generate::append(m, ball);
  return m;
}

// A decoded OBJ (testing/simple_obj.hpp): its positions and the r g b of every `v x y z r g b`
// line, 3 floats per vertex in file order (a `v` line without a colour fails the test).
struct ObjColors {
  Mesh mesh;
  std::vector<float> rgb;
};
ObjColors read_obj_colors(const fs::path& path) {
  ObjColors out;
  std::string why;
  const bool ok = testing::read_simple_obj(path.string(), out.mesh, &why, &out.rgb);
  EXPECT_TRUE(ok) << why;
  return ok ? out : ObjColors{};
}

// The AO a decoder must produce for each vertex of `input`, computed in process and independently
// of ao_record.hpp's grouping: bake, group by masked key (std::map), mean in sorted order,
// quantize, dequantize.
std::vector<float> expected_vertex_ao(const Mesh& input, const AoOptions& options, unsigned bits,
                                      std::vector<float>* float_ao = nullptr,
                                      bool previous_default = false) {
  Result<std::vector<float>> ao = bake_ao(input, options);
  EXPECT_TRUE(ao.ok()) << ao.error().message;
  if (!ao.ok()) return {};
  if (float_ao) *float_ao = *ao;
  const Reservoir res(input.positions);
  const ReservoirSettings s =
      previous_default ? testing::previous_default_settings(res.stats()) : res.default_settings();
  const WidthTable t = width_table(s, res.stats().e_ref);
  std::map<std::array<uint32_t, 3>, std::vector<size_t>> groups;
  for (size_t v = 0; v < input.vertex_count(); ++v) {
    std::array<uint32_t, 3> key{};
    for (size_t a = 0; a < 3; ++a) {
      const uint32_t u = float_bits(input.positions[3 * v + a]);
      key[a] = u & ~low_mask(t[exponent_field(u)]);
    }
    groups[key].push_back(v);
  }
  std::vector<float> out(input.vertex_count());
  for (const auto& [key, members] : groups) {
    std::vector<float> vals;
    for (size_t v : members) vals.push_back((*ao)[v]);
    std::sort(vals.begin(), vals.end());
    double sum = 0;
    for (float f : vals) sum += f;
    const uint32_t q = quantize_ao_value(sum / static_cast<double>(vals.size()), bits);
    for (size_t v : members) out[v] = dequantize_ao(q, bits);
  }
  return out;
}

Mesh load_mesh_in_process(const fs::path& p) {
  Result<MeshFile> f = MeshFile::load(p);
  EXPECT_TRUE(f.ok()) << f.error().message;
  return f.ok() ? f->mesh() : Mesh{};
}

using testing::validator_codes;

void expect_valid_gltf(const fs::path& file) {
  bool ran = false;
  const auto codes = validator_codes(file, ran);
  if (!ran) {
    if (std::getenv("CI"))
      ADD_FAILURE() << "the glTF validator did not run (node + tests/validator/node_modules)";
    return;
  }
  EXPECT_TRUE(codes.empty()) << file << ": " << nlohmann::json(codes).dump();
}

// The float data of attribute `name` of every primitive of a GLB (testing/gltf_reader.hpp), with
// the POSITION of the same primitive, element by element (each POSITION accessor once).
struct GlbAttribute {
  std::vector<std::array<float, 3>> positions;
  std::vector<std::vector<float>> values;  // components per element
};
GlbAttribute read_glb_attribute(const fs::path& path, const std::string& name) {
  GlbAttribute out;
  const testing::GltfDoc d = testing::read_gltf_doc(path);
  if (!d.glb) {
    ADD_FAILURE() << "not a GLB: " << path;
    return out;
  }
  std::set<size_t> seen;  // primitives sharing a POSITION accessor count once
  for (const auto& mesh : d.j["meshes"]) {
    for (const auto& prim : mesh["primitives"]) {
      const auto& attr = prim["attributes"];
      const size_t pa = attr["POSITION"].get<size_t>();
      if (!seen.insert(pa).second) continue;
      if (!attr.contains(name)) {
        ADD_FAILURE() << "primitive without " << name;
        continue;
      }
      const size_t va = attr[name].get<size_t>(), comps = testing::gltf_components(d.j, va);
      EXPECT_EQ(d.j["accessors"][pa]["componentType"], 5126);
      EXPECT_EQ(d.j["accessors"][va]["componentType"], 5126);
      const std::vector<float> p = testing::gltf_floats(d, pa, 3);
      const std::vector<float> v = testing::gltf_floats(d, va, comps);
      EXPECT_EQ(p.size() / 3, v.size() / comps);
      for (size_t i = 0; i < std::min(p.size() / 3, v.size() / comps); ++i) {
        out.positions.push_back({p[3 * i], p[3 * i + 1], p[3 * i + 2]});
        out.values.emplace_back(v.begin() + static_cast<std::ptrdiff_t>(i * comps),
                                v.begin() + static_cast<std::ptrdiff_t>((i + 1) * comps));
      }
    }
  }
  return out;
}

std::array<uint32_t, 3> bits_of(const float* p) {
  return {float_bits(p[0]), float_bits(p[1]), float_bits(p[2])};
}

// ---------------------------------------------------------------------------------------------

TEST(AoCli, HelpListsTheCommands) {
  CliRun r = meshbits({"--help"});
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("encode-ao"), std::string::npos);
  EXPECT_NE(r.out.find("decode"), std::string::npos);
  for (const char* cmd : {"encode-ao", "decode"}) {
    CliRun h = meshbits({cmd, "--help"});
    EXPECT_EQ(h.code, 0) << cmd;
    EXPECT_NE(h.out.find("Usage"), std::string::npos) << cmd;
  }
  EXPECT_EQ(meshbits({"encode-ao", "x.obj", "-o", "y.obj", "--bits", "9"}).code, 1);
  EXPECT_EQ(meshbits({"encode-ao", "x.obj", "-o", "y.obj", "--fast", "--exact"}).code, 1);
  EXPECT_EQ(meshbits({"encode-ao", "x.obj", "-o", "y.obj", "--rays", "0"}).code, 1);
  EXPECT_EQ(meshbits({"encode-ao", "x.obj", "-o", "y.obj", "--bias", "-1"}).code, 1);
}

// The default tolerance holds ~9 bits per group (docs/format.md section 2): 16-bit AO does not
// fit, and --tolerance buys the room (at the visible cost the user chose); a container whose
// other records are tied to its settings refuses new ones, and nothing is written either time.
TEST(AoCli, EncodeAo_ToleranceGivesRoomForSixteenBitsAndIsRefusedOverTiedRecords) {
  TempDir dir;
  write_simple_obj(dir / "in.obj", crease_with_ball());
  const std::string in = (dir / "in.obj").string(), out = (dir / "out.obj").string();
  CliRun small = meshbits({"encode-ao", in, "-o", out, "--bits", "16", "--rays", "16"});
  EXPECT_EQ(small.code, 4) << small.err;
  EXPECT_NE(small.err.find("--tolerance"), std::string::npos) << small.err;
  EXPECT_FALSE(fs::exists(out));
  const Mesh loaded = load_mesh_in_process(dir / "in.obj");
  const Reservoir res(loaded.positions);
  const double eps = std::ldexp(res.stats().diagonal, -12);
  std::ostringstream e;
  e.precision(17);
  e << eps;
  CliRun ok = meshbits({"encode-ao", in, "-o", out, "--bits", "16", "--rays", "16", "--tolerance",
                        e.str(), "--json"});
  ASSERT_EQ(ok.code, 0) << ok.err;
  EXPECT_EQ(json_of(ok)["ao"]["bits"], 16);
  // Every coordinate moved by at most the tolerance (rounded down to a power of two).
  const Mesh encoded = load_mesh_in_process(out);
  ASSERT_EQ(encoded.positions.size(), loaded.positions.size());
  double worst = 0;
  for (size_t i = 0; i < loaded.positions.size(); ++i)
    worst = std::max(worst, std::fabs(double{encoded.positions[i]} - double{loaded.positions[i]}));
  EXPECT_GT(worst, 0.0);
  EXPECT_LE(worst, eps);
  CliRun info = meshbits({"info", out, "--json"});
  ASSERT_EQ(info.code, 0) << info.err;
  EXPECT_NE(info.out.find("tolerance 2^"), std::string::npos) << info.out;
  // A second AO record at other settings would leave the first one's groups wrong: refused.
  const std::string again = (dir / "again.obj").string();
  std::ostringstream coarser;
  coarser.precision(17);
  coarser << 4 * eps;
  CliRun tied = meshbits({"encode-ao", out, "-o", again, "--name", "ao2", "--rays", "16",
                          "--tolerance", coarser.str()});
  EXPECT_NE(tied.code, 0);
  EXPECT_NE(tied.err.find("tied to its current settings"), std::string::npos) << tied.err;
  EXPECT_FALSE(fs::exists(again));
  // Same settings (none given: the container's): a second record is added.
  CliRun same = meshbits({"encode-ao", out, "-o", again, "--name", "ao2", "--rays", "16"});
  EXPECT_EQ(same.code, 0) << same.err;
}

TEST(AoCli, EncodeDecode_ObjDecodedAoEqualsQuantizedBakeExactly) {
  TempDir dir;
  const Mesh input = crease_with_ball();
  write_simple_obj(dir / "in.obj", input);
  const Mesh loaded = load_mesh_in_process(dir / "in.obj");  // positions as the CLI reads them
  ASSERT_EQ(loaded.positions, input.positions);
  for (unsigned bits : {6u, 16u}) {
    SCOPED_TRACE(bits);
    const std::string enc = (dir / ("e" + std::to_string(bits) + ".obj")).string();
    const std::string dec = (dir / ("d" + std::to_string(bits) + ".obj")).string();
    std::string source = (dir / "in.obj").string();
    Mesh base = loaded;  // the positions encode-ao bakes
    if (bits == 16) {
      // 16 bits per group need more than today's default holds (~9 bits per group since session
      // 6, docs/render.md): a first record at 2^-14 (the old default) sets denser settings, which
      // encode-ao keeps.
      const Reservoir res(loaded.positions);
      std::ostringstream eps;
      eps.precision(17);
      eps << std::ldexp(1.0, res.tolerance_exponent(testing::previous_default_settings(res.stats())));
      const std::string pre = (dir / "pre16.obj").string();
      CliRun p = meshbits({"embed", source, "-o", pre, "--text", "x", "--tolerance", eps.str(), "-q"});
      ASSERT_EQ(p.code, 0) << p.err;
      source = pre;
      base = load_mesh_in_process(pre);
    }
    const size_t records = bits == 16 ? 2 : 1, ao_index = records - 1;
    CliRun e = meshbits({"encode-ao", source, "-o", enc, "--bits",
                         std::to_string(bits), "--rays", "128", "--seed", "5", "--json"});
    ASSERT_EQ(e.code, 0) << e.err;
    const auto rep = json_of(e);
    EXPECT_EQ(rep["ao"]["bits"], bits);
    EXPECT_EQ(rep["ao"]["rays"], 128);
    EXPECT_EQ(rep["ao"]["seed"], 5);
    EXPECT_LT(rep["ao"]["min"].get<double>(), 0.5);  // the scene really is occluded
    EXPECT_EQ(rep["ao"]["max"].get<double>(), 1.0);
    CliRun d = meshbits({"decode", enc, "-o", dec});
    ASSERT_EQ(d.code, 0) << d.err;
    EXPECT_NE(d.out.find("(vertex colours)"), std::string::npos) << d.out;

    AoOptions o;
    o.rays = 128;
    o.seed = 5;
    std::vector<float> float_ao;
    const std::vector<float> want = expected_vertex_ao(base, o, bits, &float_ao, bits == 16);
    const ObjColors got = read_obj_colors(dec);
    const Mesh encoded = load_mesh_in_process(enc);
    ASSERT_EQ(got.mesh.vertex_count(), loaded.vertex_count());
    for (size_t v = 0; v < got.mesh.vertex_count(); ++v) {
      ASSERT_EQ(bits_of(&got.mesh.positions[3 * v]), bits_of(&encoded.positions[3 * v]))
          << v;  // positions as encoded
      ASSERT_EQ(float_bits(got.rgb[3 * v]), float_bits(want[v])) << "vertex " << v;
      ASSERT_EQ(got.rgb[3 * v], got.rgb[3 * v + 1]);
      ASSERT_EQ(got.rgb[3 * v], got.rgb[3 * v + 2]);
      if (bits == 6) {
        ASSERT_LE(std::fabs(got.rgb[3 * v] - float_ao[v]), 0.5f / 63 + 1e-6f) << v;
      }
    }
    // info names the record with its range.
    CliRun info = meshbits({"info", enc, "--json"});
    ASSERT_EQ(info.code, 0);
    const auto ij = json_of(info);
    ASSERT_EQ(ij["payload"]["records"].size(), records);
    EXPECT_EQ(ij["payload"]["records"][ao_index]["ao"]["bits"], bits);
    EXPECT_EQ(ij["payload"]["records"][ao_index]["ao"]["min"], rep["ao"]["min"]);
    CliRun text = meshbits({"info", enc});
    EXPECT_NE(text.out.find(std::to_string(bits) + " bits, 128 rays, seed 5"), std::string::npos)
        << text.out;
  }
}

TEST(AoCli, EncodeDecode_GlbColorAndAoAttributesAreExactAndPassTheValidator) {
  TempDir dir;
  // Two nodes: the crease and a ball translated into it (AO of the scene as placed).
  const Mesh crease = generate::crease(12, 6);
  const Mesh ball = generate::uv_sphere(20, 10, 0.25);
  std::vector<FragmentMesh> frags(2);
  frags[0].name = "crease";
  frags[0].positions = crease.positions;
  frags[0].triangles = crease.triangles;
  frags[0].interior.assign(crease.triangle_count(), 0);
  frags[1].name = "ball";
  frags[1].positions = ball.positions;
  frags[1].triangles = ball.triangles;
  frags[1].interior.assign(ball.triangle_count(), 0);
  frags[1].interior[0] = 1;  // both materials used: the validator reports no unused object
  frags[1].offset = {0.45f, 0.26f, 0.0f};
  const fs::path in = dir / "scene.glb", enc = dir / "enc.glb", dec = dir / "dec.glb";
  ASSERT_TRUE(write_fragments_glb(in, frags).ok());
  const Mesh loaded = load_mesh_in_process(in);
  ASSERT_EQ(loaded.instances.size(),
            3u);  // one per (node, primitive): crease, ball surface + interior
  CliRun e = meshbits({"encode-ao", in.string(), "-o", enc.string(), "-q"});
  ASSERT_EQ(e.code, 0) << e.err;
  EXPECT_TRUE(e.out.empty());
  CliRun d = meshbits({"decode", enc.string(), "-o", dec.string(), "--json"});
  ASSERT_EQ(d.code, 0) << d.err;
  const auto j = json_of(d);
  EXPECT_EQ(j["output"], dec.string());
  EXPECT_EQ(j["ao_record"], "ao");

  const std::vector<float> want = expected_vertex_ao(loaded, AoOptions{}, 6);
  const Mesh encoded = load_mesh_in_process(enc);
  std::map<std::array<uint32_t, 3>, float> by_position;
  for (size_t v = 0; v < encoded.vertex_count(); ++v)
    by_position[bits_of(&encoded.positions[3 * v])] = want[v];
  const GlbAttribute ao = read_glb_attribute(dec, "_AO");
  const GlbAttribute color = read_glb_attribute(dec, "COLOR_0");
  ASSERT_EQ(ao.positions.size(), loaded.vertex_count());
  ASSERT_EQ(color.positions.size(), loaded.vertex_count());
  float lo = 1;
  for (size_t i = 0; i < ao.positions.size(); ++i) {
    const auto it = by_position.find(bits_of(ao.positions[i].data()));
    ASSERT_NE(it, by_position.end());
    ASSERT_EQ(ao.values[i].size(), 1u);     // _AO: SCALAR
    ASSERT_EQ(color.values[i].size(), 3u);  // COLOR_0: VEC3
    ASSERT_EQ(float_bits(ao.values[i][0]), float_bits(it->second)) << i;
    for (size_t c = 0; c < 3; ++c)
      ASSERT_EQ(float_bits(color.values[i][c]), float_bits(it->second)) << i;
    lo = std::min(lo, ao.values[i][0]);
  }
  EXPECT_LT(lo, 0.5f);
  expect_valid_gltf(in);
  expect_valid_gltf(enc);
  expect_valid_gltf(dec);
}

TEST(AoCli, EncodeAo_SameBytesForOneAndTwoThreadsAndAcrossRuns) {
  TempDir dir;
  const Mesh input = crease_with_ball(kSanitized ? 16 : 40);  // > 32k rays: the parallel path
  write_simple_obj(dir / "in.obj", input);
  const std::string in = (dir / "in.obj").string();
  const std::string rays = kSanitized ? "64" : "256";
  std::vector<std::string> outs;
  for (const char* threads : {"1", "2", "2", "0"}) {
    outs.push_back((dir / ("t" + std::to_string(outs.size()) + ".obj")).string());
    CliRun e = meshbits({"encode-ao", in, "-o", outs.back(), "--threads", threads, "--rays", rays,
                         "--seed", "9", "-q"});
    ASSERT_EQ(e.code, 0) << e.err;
  }
  const std::string first = slurp(outs[0]);
  for (size_t i = 1; i < outs.size(); ++i) EXPECT_EQ(slurp(outs[i]), first) << outs[i];
  // The seed matters (otherwise the comparison above proves little).
  CliRun other = meshbits(
      {"encode-ao", in, "-o", (dir / "s.obj").string(), "--rays", rays, "--seed", "10", "-q"});
  ASSERT_EQ(other.code, 0);
  EXPECT_NE(slurp(dir / "s.obj"), first);
}

TEST(AoCli, EncodeAo_KeepsOtherRecordsAndMovesPositionsOnlyWithinTheBound) {
  TempDir dir;
  write_simple_obj(dir / "in.obj", crease_with_ball());
  const std::string in = (dir / "in.obj").string(), a = (dir / "a.obj").string(),
                    b = (dir / "b.obj").string(), c = (dir / "c.obj").string(),
                    e = (dir / "e.obj").string();
  std::vector<uint8_t> blob(300);
  for (size_t i = 0; i < blob.size(); ++i) blob[i] = static_cast<uint8_t>(i * 7 + 3);
  std::ofstream(dir / "blob.bin", std::ios::binary)
      .write(reinterpret_cast<const char*>(blob.data()), 300);
  ASSERT_EQ(meshbits({"embed", in, "-o", a, "--text", "keep me", "--name", "note"}).code, 0);
  ASSERT_EQ(
      meshbits({"embed", a, "-o", b, "--file", (dir / "blob.bin").string(), "--name", "blob"}).code,
      0);
  CliRun enc = meshbits({"encode-ao", b, "-o", e, "--fast", "--json"});
  ASSERT_EQ(enc.code, 0) << enc.err;
  const auto rep = json_of(enc);
  CliRun note = meshbits({"extract", e, "--name", "note", "-o", "-"});
  EXPECT_EQ(note.code, 0);
  EXPECT_EQ(note.out, "keep me");
  CliRun x = meshbits({"extract", e, "--name", "blob", "-o", "-"});
  EXPECT_EQ(x.out, std::string(blob.begin(), blob.end()));
  // Positions: every coordinate within the reported bound of the input's, per axis, and the
  // measured maximum reported correctly.
  const Mesh before = load_mesh_in_process(b), after = load_mesh_in_process(e);
  ASSERT_EQ(before.positions.size(), after.positions.size());
  std::array<double, 3> measured{};
  for (size_t i = 0; i < before.positions.size(); ++i) {
    const double dlt = std::fabs(double{after.positions[i]} - double{before.positions[i]});
    ASSERT_LE(dlt, rep["max_displacement"][i % 3].get<double>()) << i;
    measured[i % 3] = std::max(measured[i % 3], dlt);
  }
  for (size_t k = 0; k < 3; ++k)
    EXPECT_EQ(measured[k], rep["measured_displacement"][k].get<double>());
  EXPECT_EQ(after.triangles, before.triangles);
  // Re-encoding replaces the AO record in place and keeps the others.
  ASSERT_EQ(meshbits({"encode-ao", e, "-o", c, "--bits", "4", "--fast", "-q"}).code, 0);
  auto info = json_of(meshbits({"info", c, "--json"}));
  ASSERT_EQ(info["payload"]["records"].size(), 3u);
  EXPECT_EQ(info["payload"]["records"][2]["name"], "ao");
  EXPECT_EQ(info["payload"]["records"][2]["ao"]["bits"], 4);
  // --replace-all drops them; a non-AO record of the same name is never replaced silently.
  ASSERT_EQ(
      meshbits({"encode-ao", e, "-o", (dir / "r.obj").string(), "--fast", "--replace-all", "-q"})
          .code,
      0);
  info = json_of(meshbits({"info", (dir / "r.obj").string(), "--json"}));
  EXPECT_EQ(info["payload"]["records"].size(), 1u);
  CliRun clash =
      meshbits({"encode-ao", e, "-o", (dir / "n.obj").string(), "--name", "note", "--fast"});
  EXPECT_EQ(clash.code, 1);
  EXPECT_NE(clash.err.find("text record named 'note'"), std::string::npos) << clash.err;
  EXPECT_FALSE(fs::exists(dir / "n.obj"));
}

TEST(AoCli, EncodeAo_RefusesTooSmallNaNAndTriangleFreeMeshesWritingNothing) {
  TempDir dir;
  const std::string out = (dir / "out.obj").string();
  {  // A tetrahedron: 4 groups hold far fewer bits than the container needs.
    std::ofstream o(dir / "tet.obj");
    o << "v 0.1 0.1 0.1\nv 1.1 0.2 0.1\nv 0.2 1.3 0.1\nv 0.3 0.2 1.4\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf "
         "1 4 3\n";
  }
  CliRun small = meshbits({"encode-ao", (dir / "tet.obj").string(), "-o", out});
  EXPECT_EQ(small.code, 4) << small.err;
  EXPECT_NE(small.err.find("the AO record needs"), std::string::npos) << small.err;
  EXPECT_NE(small.err.find("holds only"), std::string::npos) << small.err;
  EXPECT_FALSE(fs::exists(out));
  {
    std::ofstream o(dir / "nan.obj");
    o << "v 0 0 0\nv 1 0 nan\nv 0 1 0\nv 1 1 1\nf 1 2 3\nf 2 3 4\n";
  }
  CliRun nan = meshbits({"encode-ao", (dir / "nan.obj").string(), "-o", out});
  EXPECT_EQ(nan.code, 2);
  EXPECT_NE(nan.err.find("NaN"), std::string::npos) << nan.err;
  EXPECT_FALSE(fs::exists(out));
  {
    std::ofstream o(dir / "points.obj");
    for (int i = 0; i < 200; ++i)
      o << "v " << i * 0.01 + 0.1 << " " << (i % 7) * 0.1 + 0.1 << " 0.5\n";
  }
  CliRun points = meshbits({"encode-ao", (dir / "points.obj").string(), "-o", out});
  EXPECT_EQ(points.code, 2);
  EXPECT_NE(points.err.find("no triangles"), std::string::npos) << points.err;
  EXPECT_FALSE(fs::exists(out));
  CliRun missing = meshbits({"encode-ao", (dir / "missing.obj").string(), "-o", out});
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.err.find("missing.obj"), std::string::npos);
  for (const auto& e : fs::directory_iterator(dir.path()))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos)
        << "left behind: " << e.path();
}

TEST(AoCli, ConvexSphereDecodesToAoOneEverywhere) {
  TempDir dir;
  const std::string sphere = std::string(MESHBITS_DATA_DIR) + "/meshes/sphere.obj";
  ASSERT_EQ(meshbits({"encode-ao", sphere, "-o", (dir / "e.obj").string(), "-q"}).code, 0);
  ASSERT_EQ(meshbits({"decode", (dir / "e.obj").string(), "-o", (dir / "d.obj").string()}).code, 0);
  const ObjColors colors = read_obj_colors(dir / "d.obj");
  ASSERT_GT(colors.mesh.vertex_count(), 1000u);
  for (size_t v = 0; v < colors.mesh.vertex_count(); ++v) ASSERT_EQ(colors.rgb[3 * v], 1.0f);
}

TEST(AoCli, CtrlCCancelsTheBakeWithExit130AndLeavesNoOutput) {
  TempDir dir;
  const std::string sphere = std::string(MESHBITS_DATA_DIR) + "/meshes/sphere.obj";
  const std::string out = (dir / "out.obj").string(), so = (dir / "stdout").string(),
                    se = (dir / "stderr").string();
  // 1106 groups x 2^20 rays: a minute of tracing, so the interrupt lands in the bake.
  std::vector<std::string> args = {MESHBITS_CLI, "encode-ao", sphere,   "-o",
                                   out,          "--rays",    "1048576"};
  std::vector<char*> argv;
  for (auto& s : args) argv.push_back(s.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, so.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, se.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, MESHBITS_CLI, &fa, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&fa);
  std::this_thread::sleep_for(std::chrono::milliseconds(kSanitized ? 2500 : 1200));
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(kill(pid, SIGINT), 0);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(WIFEXITED(status)) << "killed by signal "
                                 << (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  EXPECT_EQ(WEXITSTATUS(status), 130) << slurp(se);
  EXPECT_LT(seconds, 5.0);
  EXPECT_NE(slurp(se).find("cancelled"), std::string::npos) << slurp(se);
  for (const auto& e : fs::directory_iterator(dir.path())) {
    const std::string name = e.path().filename().string();
    EXPECT_TRUE(name == "stdout" || name == "stderr") << "left behind: " << name;
  }
}

// A file with AO, a fracture record, blob and text records with hostile names, and an unknown type.
TEST(AoCli, Decode_ListsEveryRecordAndExtractsOnlyInsideTheFolder) {
  TempDir dir;
  const std::string sphere = std::string(MESHBITS_DATA_DIR) + "/meshes/sphere.obj";
  const std::string recipe = std::string(MESHBITS_DATA_DIR) + "/recipes/sphere_plane.json";
  const std::string f = (dir / "f.obj").string(), a = (dir / "a.obj").string(),
                    all = (dir / "all.obj").string();
  ASSERT_EQ(meshbits({"encode-fracture", sphere, recipe, "-o", f, "-q"}).code, 0);
  ASSERT_EQ(meshbits({"encode-ao", f, "-o", a, "--fast", "-q"}).code, 0);
  // Hostile names and an unknown record type, embedded in process.
  Result<MeshFile> file = MeshFile::load(a);
  ASSERT_TRUE(file.ok());
  std::vector<Record> extra = {
      {RecordType::kBlob, "../escape.bin", {1, 2, 3}},
      {RecordType::kText, "a/b\\c", {'h', 'i'}},
      {RecordType::kText, "..", {'d', 'o', 't', 's'}},
      {RecordType::kBlob, "A_B_C", {4}},
      {RecordType::kBlob, "", {5}},
      {RecordType{9}, "future", {6, 7}},
  };
  ASSERT_TRUE(embed_records(file->positions(), extra).ok());
  ASSERT_TRUE(file->save(all).ok());
  const fs::path ex = dir / "sub" / "ex";
  CliRun d = meshbits({"decode", all, "--extract-dir", ex.string()});
  ASSERT_EQ(d.code, 0) << d.err;
  EXPECT_NE(d.out.find("fracture recipe: "), std::string::npos) << d.out;
  EXPECT_NE(d.out.find("rebuild with `meshbits fracture`"), std::string::npos) << d.out;
  EXPECT_NE(d.out.find("unknown (type 9) 'future'"), std::string::npos) << d.out;
  EXPECT_NE(d.out.find("ao 'ao'"), std::string::npos) << d.out;
  // Exactly the five blob/text records, all directly inside the folder, nothing outside it.
  std::set<std::string> names;
  for (const auto& e : fs::recursive_directory_iterator(ex)) {
    EXPECT_EQ(e.path().parent_path(), ex) << e.path();
    names.insert(e.path().filename().string());
  }
  // Separators become '_', dot-only and empty names "record_<n>", a case-insensitive clash "_2".
  EXPECT_EQ(names,
            (std::set<std::string>{".._escape.bin", "a_b_c", "record_5", "A_B_C_2", "record_7"}))
      << nlohmann::json(names).dump();
  EXPECT_FALSE(fs::exists(dir / "sub" / "escape.bin"));
  std::set<std::string> top;
  for (const auto& e : fs::directory_iterator(dir / "sub"))
    top.insert(e.path().filename().string());
  EXPECT_EQ(top, std::set<std::string>{"ex"});
  std::set<std::string> contents;
  for (const auto& e : fs::directory_iterator(ex)) contents.insert(slurp(e.path()));
  EXPECT_EQ(contents, (std::set<std::string>{"\x01\x02\x03", "hi", "dots", "\x04", "\x05"}));
  // JSON summary.
  const auto j = json_of(meshbits({"decode", all, "--json"}));
  ASSERT_EQ(j["records"].size(), 8u);
  EXPECT_TRUE(j["output"].is_null());
  std::map<std::string, nlohmann::json> by_name;
  for (const auto& r : j["records"]) by_name[r["name"].get<std::string>()] = r;
  EXPECT_EQ(by_name["future"]["type_id"], 9);
  EXPECT_EQ(by_name["ao"]["ao"]["rays"], 64);
  EXPECT_TRUE(by_name["fracture"].contains("fracture"));
  EXPECT_EQ(by_name[".."]["text"], "dots");
  // -o on a file without an AO record: exit 3, nothing written.
  CliRun none = meshbits({"decode", f, "-o", (dir / "none.obj").string()});
  EXPECT_EQ(none.code, 3);
  EXPECT_NE(none.err.find("no AO record"), std::string::npos) << none.err;
  EXPECT_FALSE(fs::exists(dir / "none.obj"));
  // Without a payload at all: exit 3.
  EXPECT_EQ(meshbits({"decode", sphere}).code, 3);
  // Wrong output format: usage error, nothing written.
  EXPECT_EQ(meshbits({"decode", all, "-o", (dir / "x.glb").string()}).code, 1);
  EXPECT_FALSE(fs::exists(dir / "x.glb"));
}

TEST(AoCli, Decode_MeshEditedAfterEncodingIsRefusedWithoutOutput) {
  TempDir dir;
  const std::string sphere = std::string(MESHBITS_DATA_DIR) + "/meshes/sphere.obj";
  const std::string e = (dir / "e.obj").string();
  ASSERT_EQ(meshbits({"encode-ao", sphere, "-o", e, "--fast", "-q"}).code, 0);
  // One more vertex inside the bounding box (same e_ref, same settings; it sorts after the
  // groups the payload occupies, so the container still reads): one more group than AO values.
  {
    std::ofstream o(e, std::ios::app);
    o << "v 0.999 0.0123 0.0456\n";
  }
  CliRun info = meshbits({"info", e});
  EXPECT_EQ(info.code, 0);
  EXPECT_NE(info.out.find("cannot be decoded"), std::string::npos) << info.out;
  CliRun d = meshbits({"decode", e, "-o", (dir / "d.obj").string()});
  EXPECT_EQ(d.code, 3) << d.err;
  EXPECT_NE(d.err.find("edited after the AO was encoded"), std::string::npos) << d.err;
  EXPECT_FALSE(fs::exists(dir / "d.obj"));
}

// Validator report (errors, warnings, codes) or null when it cannot run.
nlohmann::json validator_report(const fs::path& file) {
  const std::string cmd =
      "node " + quote(MESHBITS_GLTF_VALIDATOR) + " " + quote(file.string()) + " 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return nullptr;
  std::string out;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  if (pclose(p) != 0) return nullptr;
  auto j = nlohmann::json::parse(out, nullptr, false);
  return j.is_discarded() ? nlohmann::json(nullptr) : j;
}

// Every glTF sample of ../shared with float positions: encode-ao then decode. Big enough ones
// succeed and their decoded file is valid: no validator error, no new warning, no new issue except
// the input's own COLOR_0 accessor left unused (decode replaces COLOR_0); tiny ones (a few dozen
// vertices) fail with exit 4 and write nothing; compressed/quantized/sparse ones exit 2.
TEST(AoCli, SharedGltfSamplesDecodeToValidFiles) {
  std::vector<fs::path> files = testing::shared_files("gltf", {".gltf", ".glb"});
  if (files.empty()) GTEST_SKIP() << "../shared not found under " << testing::shared_dir();
  size_t decoded = 0, too_small = 0, refused = 0;
  for (const fs::path& f : files) {
    SCOPED_TRACE(f.string());
    TempDir dir;
    const fs::path enc = dir / ("enc" + f.extension().string()),
                   dec = dir / ("dec" + f.extension().string());
    CliRun e = meshbits({"encode-ao", f.string(), "-o", enc.string(), "--fast", "-q"});
    if (e.code == 2) {
      ++refused;
      continue;
    }
    if (e.code == 4) {
      EXPECT_NE(e.err.find("the AO record needs"), std::string::npos) << e.err;
      EXPECT_FALSE(fs::exists(enc));
      EXPECT_LT(load_mesh_in_process(f).vertex_count(), 100u);
      ++too_small;
      continue;
    }
    ASSERT_EQ(e.code, 0) << e.err;
    CliRun d = meshbits({"decode", enc.string(), "-o", dec.string()});
    ASSERT_EQ(d.code, 0) << d.err;
    ++decoded;
    const nlohmann::json before = validator_report(f), after = validator_report(dec);
    if (before.is_null() || after.is_null()) {
      if (std::getenv("CI")) ADD_FAILURE() << "the glTF validator did not run";
      continue;
    }
    EXPECT_EQ(after["errors"], 0) << after.dump();
    EXPECT_LE(after["warnings"].get<int>(), before["warnings"].get<int>()) << after.dump();
    std::set<std::string> had;
    for (const auto& c : before["codes"]) had.insert(c.get<std::string>());
    for (const auto& c : after["codes"]) {
      const std::string code = c.get<std::string>();
      if (code.rfind("UNUSED_OBJECT@/accessors/", 0) == 0) continue;  // the replaced COLOR_0
      EXPECT_TRUE(had.count(code)) << "new validator issue " << code;
    }
  }
  // The default tolerance holds ~9 bits per group since meshbits 0.3 (was 30, docs/render.md): more
  // of the tiny samples (all under 100 vertices, checked above) are too small for 6-bit AO.
  EXPECT_GE(decoded, 5u);
  EXPECT_GE(refused, 4u);
  EXPECT_LE(too_small, 13u);
}

TEST(AoCli, SharedBunnyDecodesWithinHalfAStepOfTheFloatBake) {
  MESHBITS_REQUIRE_SHARED(bunny, "meshes/stanford-bunny.obj");
  TempDir dir;
  const std::string e = (dir / "e.obj").string(), d = (dir / "d.obj").string();
  const std::string rays = kSanitized ? "16" : "64";
  CliRun enc = meshbits({"encode-ao", bunny.string(), "-o", e, "--rays", rays, "--json"});
  ASSERT_EQ(enc.code, 0) << enc.err;
  ASSERT_EQ(meshbits({"decode", e, "-o", d}).code, 0);
  AoOptions o;
  o.rays = static_cast<uint32_t>(std::stoul(rays));
  std::vector<float> float_ao;
  const Mesh input = load_mesh_in_process(bunny);
  const std::vector<float> want = expected_vertex_ao(input, o, 6, &float_ao);
  const ObjColors got = read_obj_colors(d);
  ASSERT_EQ(got.mesh.vertex_count(), input.vertex_count());
  size_t partly = 0;
  for (size_t v = 0; v < input.vertex_count(); ++v) {
    ASSERT_EQ(float_bits(got.rgb[3 * v]), float_bits(want[v])) << v;
    ASSERT_LE(std::fabs(got.rgb[3 * v] - float_ao[v]), 0.5f / 63 + 1e-6f) << v;
    partly += float_ao[v] < 0.9f;
  }
  EXPECT_GT(partly, input.vertex_count() / 20);
}

}  // namespace
}  // namespace meshbits
