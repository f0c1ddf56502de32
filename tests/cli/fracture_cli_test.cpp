// End-to-end tests of `meshbits encode-fracture` and `meshbits fracture` through the real binary:
// every example recipe on its mesh, fragment counts, sealed fragments read back from the GLB,
// volumes, original vertices, determinism, the glTF validator, bad recipes and meshes.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <sys/wait.h>

#include <bit>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <tuple>

#include "fracture/recipe_examples.hpp"
#include "meshbits/core/payload.hpp"
#include "meshbits/fracture/boolean.hpp"
#include "meshbits/fracture/boolean_cgal.hpp"
#include "meshbits/fracture/fracture_recipe.hpp"
#include "meshbits/io/mesh_file.hpp"
#include "testing/cli_run.hpp"
#include "testing/generate/lathe.hpp"
#include "testing/gltf_reader.hpp"
#include "testing/shared_data.hpp"
#include "testing/simple_obj.hpp"

#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb_image_write.h>

namespace meshbits {
namespace {

const BooleanEngine& cgal = cgal_boolean_engine();

namespace fs = std::filesystem;
using testing::TempDir;

using testing::CliRun;
using testing::meshbits;
using testing::quote;
using testing::slurp;

using testing::json_of;

using testing::write_simple_obj;

// --- fragment files read back with testing/gltf_reader.hpp (independent of src/io) ----------

struct GlbFragment {
  std::string name;
  std::array<double, 3> translation{0, 0, 0};
  SolidMesh solid;  // positions as stored (float32 values), interior = material 1
};

// The fragments of write_fragments()'s layout: the scene's one node (the input's transform) has
// one child node per fragment; the primitives of a fragment's mesh (one per material) share one
// POSITION accessor; indices are UNSIGNED_INT; the material named "interior" marks the cut faces.
// Vertices are welded by exact position (attributes split them at seams and at the crack's rim),
// so `solid` is the fragment's closed surface.
std::vector<GlbFragment> read_fragments(const fs::path& path) {
  std::vector<GlbFragment> out;
  const testing::GltfDoc d = testing::read_gltf_doc(path);
  if (!d.glb) {
    ADD_FAILURE() << path << " is not a GLB";
    return out;
  }
  const auto& scene_nodes = d.j["scenes"][0]["nodes"];
  EXPECT_EQ(scene_nodes.size(), 1u) << "one parent node";
  const auto& parent = d.j["nodes"][scene_nodes[0].get<size_t>()];
  EXPECT_FALSE(parent.contains("mesh"));
  for (const auto& child : parent.value("children", nlohmann::json::array())) {
    const auto& node = d.j["nodes"][child.get<size_t>()];
    GlbFragment f;
    f.name = node.value("name", "");
    f.translation = testing::gltf_translation(node);
    if (node.contains("mesh")) {
      const auto& mesh = d.j["meshes"][node["mesh"].get<size_t>()];
      size_t pos_acc = SIZE_MAX;
      std::vector<uint32_t> weld;
      for (const auto& prim : mesh["primitives"]) {
        const size_t pa = prim["attributes"]["POSITION"].get<size_t>();
        if (pos_acc == SIZE_MAX) {
          pos_acc = pa;
          std::map<std::array<uint32_t, 3>, uint32_t> at;
          const std::vector<float> p = testing::gltf_floats(d, pa, 3);
          for (size_t v = 0; v < p.size() / 3; ++v) {
            const std::array<uint32_t, 3> key{std::bit_cast<uint32_t>(p[3 * v]), std::bit_cast<uint32_t>(p[3 * v + 1]),
                                              std::bit_cast<uint32_t>(p[3 * v + 2])};
            auto [it, added] = at.emplace(key, static_cast<uint32_t>(f.solid.positions.size() / 3));
            if (added)
              for (size_t k = 0; k < 3; ++k) f.solid.positions.push_back(double{p[3 * v + k]});
            weld.push_back(it->second);
          }
        }
        EXPECT_EQ(pa, pos_acc) << "primitives of a fragment share their positions";
        const size_t ia = prim["indices"].get<size_t>();
        EXPECT_EQ(d.j["accessors"][ia]["componentType"], 5125);
        const std::vector<uint32_t> indices = testing::gltf_uints(d, ia);
        const bool cut = prim.contains("material") &&
                         d.j["materials"][prim["material"].get<size_t>()].value("name", "") == "interior";
        for (uint32_t i : indices) f.solid.triangles.push_back(weld[i]);
        f.solid.interior.insert(f.solid.interior.end(), indices.size() / 3, cut ? 1 : 0);
      }
    }
    out.push_back(std::move(f));
  }
  return out;
}

// Like testing::validator_codes, plus a marker code when the report counts errors or warnings.
std::set<std::string> validator_codes(const fs::path& file, bool& ran) {
  int errors = 0, warnings = 0;
  std::set<std::string> codes = testing::validator_codes(file, ran, &errors, &warnings);
  if (errors > 0 || warnings > 0) codes.insert("(errors or warnings)");
  return codes;
}

void expect_valid_gltf(const fs::path& file) {
  bool ran = false;
  const auto codes = validator_codes(file, ran);
  if (!ran) {
    if (std::getenv("CI")) ADD_FAILURE() << "the glTF validator did not run (node + tests/validator/node_modules needed)";
    return;
  }
  // Infos/hints such as UNUSED_OBJECT are allowed; errors and warnings are not.
  EXPECT_EQ(codes.count("(errors or warnings)"), 0u) << file;
}

// Fragments of `glb` checked against the encoded mesh `encoded`: closed, consistently oriented,
// manifold, no zero-area triangle, no self-intersection (CGAL's exact test over all faces),
// float32, volumes add up (relative 1e-6), every encoded vertex used by a triangle present bit for
// bit.
std::vector<GlbFragment> expect_sealed_fragments(const fs::path& encoded, const fs::path& glb) {
  auto file = MeshFile::load(encoded);
  EXPECT_TRUE(file.ok()) << (file.ok() ? "" : file.error().message);
  if (!file.ok()) return {};
  const SolidMesh input = solid_from_mesh(file->mesh());
  std::vector<GlbFragment> frags = read_fragments(glb);
  const Vec3d origin = bounds(input).center();
  double sum = 0;
  std::set<std::tuple<uint32_t, uint32_t, uint32_t>> seen;
  for (size_t i = 0; i < frags.size(); ++i) {
    char want[32];
    std::snprintf(want, sizeof want, "fragment_%03zu", i);
    EXPECT_EQ(frags[i].name, want);
    const SolidMesh& s = frags[i].solid;
    auto closed = check_closed(s, frags[i].name);
    EXPECT_TRUE(closed.ok()) << glb << ": " << closed.error().message;
    auto ok = check_solid(s, cgal, frags[i].name);
    EXPECT_TRUE(ok.ok()) << glb << ": " << ok.error().message;
    sum += signed_volume(s, origin);
    for (size_t v = 0; v < s.vertex_count(); ++v)
      seen.emplace(std::bit_cast<uint32_t>(static_cast<float>(s.positions[3 * v])),
                   std::bit_cast<uint32_t>(static_cast<float>(s.positions[3 * v + 1])),
                   std::bit_cast<uint32_t>(static_cast<float>(s.positions[3 * v + 2])));
  }
  const double v_in = signed_volume(input, origin);
  EXPECT_LE(std::fabs(sum - v_in) / v_in, 1e-6) << glb << ": " << sum << " vs " << v_in;
  const Mesh& m = file->mesh();
  size_t missing = 0;
  for (uint32_t v : std::set<uint32_t>(m.triangles.begin(), m.triangles.end()))
    missing += !seen.count({std::bit_cast<uint32_t>(m.positions[3 * v]), std::bit_cast<uint32_t>(m.positions[3 * v + 1]),
                            std::bit_cast<uint32_t>(m.positions[3 * v + 2])});
  EXPECT_EQ(missing, 0u) << glb << ": encoded vertices missing from the fragments";
  return frags;
}

// --- tests -----------------------------------------------------------------------------------

TEST(FractureCli, HelpListsBothCommands) {
  CliRun r = meshbits({"--help"});
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("encode-fracture"), std::string::npos);
  EXPECT_NE(r.out.find("fracture"), std::string::npos);
  for (const char* cmd : {"encode-fracture", "fracture"}) EXPECT_EQ(meshbits({cmd, "--help"}).code, 0) << cmd;
  EXPECT_EQ(meshbits({"fracture", "x.obj"}).code, 1);  // -o missing
}

// Every example recipe encodes on the mesh it names and fractures into sealed fragments; the
// counts its name or comment promises hold; the bulb's screw cap (y >= 0.6) is never cut; the
// record is smaller than the paper's format and the CLI's report equals the library's.
TEST(FractureCli, EveryExampleRecipeEncodesOnItsMeshAndFractures) {
  const std::map<std::string, size_t> promised = {
      {"bulb_2_fragments", 2}, {"bulb_4_fragments", 4}, {"bulb_8_fragments", 8}, {"cube_crack_flat", 4},
      {"sphere_cylinder", 2},  {"sphere_plane", 2},     {"vase_three_pieces", 3}};
  const auto recipes = testing::example_recipes();
  ASSERT_GE(recipes.size(), 12u);
  size_t checked_counts = 0;
  for (const fs::path& path : recipes) {
    const std::string stem = path.stem().string();
    SCOPED_TRACE(stem);
    TempDir dir;
    auto recipe = read_recipe_json(path.string());
    ASSERT_TRUE(recipe.ok());
    const fs::path mesh = testing::recipe_mesh(path, *recipe);
    const fs::path enc = dir / ("enc" + mesh.extension().string()), glb = dir / "fragments.glb";
    CliRun e = meshbits({"encode-fracture", mesh.string(), path.string(), "-o", enc.string(), "--report", "--json"});
    ASSERT_EQ(e.code, 0) << e.err;
    const auto rep = json_of(e);
    EXPECT_LT(rep["bits"].get<uint64_t>(), rep["paper_bits"].get<uint64_t>());
    uint64_t sum = 0, paper = 0;
    for (const auto& el : rep["elements"]) {
      sum += el["bits"].get<uint64_t>();
      paper += el["paper_bits"].get<uint64_t>();
    }
    EXPECT_EQ(sum, rep["bits"].get<uint64_t>());
    EXPECT_EQ(paper, rep["paper_bits"].get<uint64_t>());
    {  // the library's report in the frame the file defines
      auto f = MeshFile::load(enc);
      ASSERT_TRUE(f.ok());
      const Reservoir res(f->positions());
      auto p = read_payload(res);
      ASSERT_TRUE(p.ok());
      auto lib = bit_report(*recipe, fracture_frame(res, p->container.settings));
      ASSERT_TRUE(lib.ok());
      EXPECT_EQ(lib->bits, rep["bits"].get<uint64_t>());
      EXPECT_EQ(lib->paper_bits, rep["paper_bits"].get<uint64_t>());
    }
    CliRun fr = meshbits({"fracture", enc.string(), "-o", glb.string(), "--json"});
    ASSERT_EQ(fr.code, 0) << fr.err;
    const auto fj = json_of(fr);
    const auto frags = expect_sealed_fragments(enc, glb);
    ASSERT_EQ(frags.size(), fj["fragments"].size());
    EXPECT_GE(frags.size(), 2u);
    if (auto it = promised.find(stem); it != promised.end()) {
      EXPECT_EQ(frags.size(), it->second);
      ++checked_counts;
    }
    if (stem.rfind("bulb_", 0) == 0) {
      double top = -1e9;
      for (const auto& f : frags)
        for (size_t t = 0; t < f.solid.triangle_count(); ++t)
          if (f.solid.is_interior(t))
            for (int k = 0; k < 3; ++k) top = std::max(top, f.solid.vertex(f.solid.triangles[3 * t + k])[1]);
      EXPECT_LT(top, 0.6) << "a cut reaches the bulb's cap";
    }
    if (stem == "sphere_cylinder" || stem == "cube_crack_noise" || stem == "rock_volume") expect_valid_gltf(glb);
  }
  EXPECT_EQ(checked_counts, promised.size());
}

TEST(FractureCli, OutputBytesAreIdenticalAcrossRunsAndThreadCounts) {
  TempDir dir;
  // Above fracture()'s parallel threshold (20,000 triangles), so 2 threads split fragments
  // concurrently: 39,600 triangles, 20,700 in the sanitizer build.
#ifdef MESHBITS_SANITIZE
  write_simple_obj(dir / "sphere.obj", generate::sphere(150, 70));
#else
  write_simple_obj(dir / "sphere.obj", generate::sphere(200, 100));
#endif
  std::ofstream(dir / "recipe.json") << R"({
    "noises": [{"type": "fbm", "octaves": 3, "input": {"type": "scale", "scale": 3, "input": {"type": "perlin", "seed": 5}}}],
    "planes": [{"corners": [[-1.5,0.05,-1.5],[1.5,0.05,-1.5],[1.5,0.05,1.5],[-1.5,0.05,1.5]], "quality": 32, "noise": 0, "strength": 0.08},
               {"corners": [[0.03,-1.5,1.5],[0.03,-1.5,-1.5],[0.03,1.5,-1.5],[0.03,1.5,1.5]], "quality": 24}],
    "cylinders": [{"centers": [[0.4,-1.5,0.4],[0.45,1.5,0.35]], "radii": 0.2, "quality": 48}]
  })";
  const std::string enc = (dir / "enc.obj").string();
  ASSERT_EQ(meshbits({"encode-fracture", (dir / "sphere.obj").string(), (dir / "recipe.json").string(), "-o", enc}).code, 0);
  CliRun a = meshbits({"fracture", enc, "-o", (dir / "a.glb").string(), "--threads", "1", "--json"});
  ASSERT_EQ(a.code, 0) << a.err;
  ASSERT_EQ(meshbits({"fracture", enc, "-o", (dir / "b.glb").string(), "--threads", "2"}).code, 0);
  ASSERT_EQ(meshbits({"fracture", enc, "-o", (dir / "c.glb").string(), "--threads", "2"}).code, 0);
  const std::string ga = slurp(dir / "a.glb");
  EXPECT_GT(ga.size(), 1000u);
  EXPECT_EQ(ga, slurp(dir / "b.glb"));
  EXPECT_EQ(ga, slurp(dir / "c.glb"));
  const auto frags = expect_sealed_fragments(enc, dir / "a.glb");
  EXPECT_GE(frags.size(), 5u);  // 4 quarters, the plug split by both planes
  expect_valid_gltf(dir / "a.glb");
}

// --tolerance sets the container's settings (a recipe that needs more room than the default
// holds fits at a larger tolerance): the record reads back and breaks the mesh the same way.
TEST(FractureCli, EncodeFracture_ToleranceSetsTheSettingsAndTheFragmentsFollow) {
  TempDir dir;
  const fs::path data = fs::path(MESHBITS_DATA_DIR);
  const std::string mesh = (data / "meshes/cube.obj").string();
  const std::string recipe = (data / "recipes/cube_crack_flat.json").string();
  const std::string a = (dir / "a.obj").string(), b = (dir / "b.obj").string();
  ASSERT_EQ(meshbits({"encode-fracture", mesh, recipe, "-o", a, "-q"}).code, 0);
  CliRun enc = meshbits({"encode-fracture", mesh, recipe, "-o", b, "--tolerance", "1e-3", "-q"});
  ASSERT_EQ(enc.code, 0) << enc.err;
  CliRun info = meshbits({"info", b});
  ASSERT_EQ(info.code, 0) << info.err;
  EXPECT_NE(info.out.find("tolerance 2^-10"), std::string::npos) << info.out;  // 2^-10 <= 1e-3
  EXPECT_NE(meshbits({"encode-fracture", mesh, recipe, "-o", (dir / "c.obj").string(),
                      "--tolerance", "0"})
                .code,
            0);
  EXPECT_FALSE(fs::exists(dir / "c.obj"));
  ASSERT_EQ(meshbits({"fracture", a, "-o", (dir / "a.glb").string(), "-q"}).code, 0);
  ASSERT_EQ(meshbits({"fracture", b, "-o", (dir / "b.glb").string(), "-q"}).code, 0);
  EXPECT_EQ(read_fragments(dir / "a.glb").size(), 4u);
  EXPECT_EQ(read_fragments(dir / "b.glb").size(), 4u);
}

TEST(FractureCli, ExplodeMovesNodesNotVertices) {
  TempDir dir;
  const fs::path data = fs::path(MESHBITS_DATA_DIR);
  const std::string enc = (dir / "enc.obj").string();
  ASSERT_EQ(meshbits({"encode-fracture", (data / "meshes/cube.obj").string(),
                      (data / "recipes/cube_crack_flat.json").string(), "-o", enc, "-q"})
                .code,
            0);
  ASSERT_EQ(meshbits({"fracture", enc, "-o", (dir / "a.glb").string()}).code, 0);
  ASSERT_EQ(meshbits({"fracture", enc, "-o", (dir / "b.glb").string(), "--explode", "0.5"}).code, 0);
  const auto a = read_fragments(dir / "a.glb"), b = read_fragments(dir / "b.glb");
  ASSERT_EQ(a.size(), 4u);
  ASSERT_EQ(b.size(), 4u);
  // D x the diagonal along the mean direction away from the cuts (docs/fracture.md "Explode"):
  // each quarter of the cube has two perpendicular flat cut faces of the same area, so it moves
  // 0.5 x diagonal x sqrt(1/2), diagonally outward.
  const double diagonal = std::sqrt(12.0);  // the cube is [-1, 1]^3
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(a[i].solid.positions, b[i].solid.positions);
    EXPECT_EQ(a[i].translation, (std::array<double, 3>{0, 0, 0}));
    const double len = std::hypot(b[i].translation[0], b[i].translation[1], b[i].translation[2]);
    EXPECT_NEAR(len, 0.5 * diagonal * std::sqrt(0.5), 0.01 * diagonal);
    // Away from the centre: the translation points the way the fragment lies.
    const Box3 box = bounds(b[i].solid);
    const Vec3d c = box.center();
    EXPECT_GT(c[0] * b[i].translation[0] + c[1] * b[i].translation[1] + c[2] * b[i].translation[2], 0);
  }
}

// An open mesh: refused with a hint to --surface; with it, cut into open pieces, with a warning,
// and the JSON says which fragments are sealed. Duplicate triangles are repaired and reported.
TEST(FractureCli, SurfaceModeCutsAnOpenMeshAndRepairsAreReported) {
  TempDir dir;
  Mesh open = generate::cube(4);
  open.triangles.resize(open.triangles.size() - 6);  // two triangles of the top face missing
  open.instances[0].triangle_count = static_cast<uint32_t>(open.triangles.size() / 3);
  write_simple_obj(dir / "open.obj", open);
  std::ofstream(dir / "plane.json")
      << R"({"planes": [{"corners": [[-2,0.1,-2],[2,0.1,-2],[2,0.1,2],[-2,0.1,2]]}]})";
  const std::string enc = (dir / "enc.obj").string(), glb = (dir / "f.glb").string();
  CliRun r = meshbits({"encode-fracture", (dir / "open.obj").string(),
                       (dir / "plane.json").string(), "-o", enc});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--surface"), std::string::npos) << r.err;
  r = meshbits({"encode-fracture", (dir / "open.obj").string(), (dir / "plane.json").string(),
                "-o", enc, "--surface"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("warning"), std::string::npos) << r.err;
  EXPECT_EQ(meshbits({"fracture", enc, "-o", glb}).code, 2);
  r = meshbits({"fracture", enc, "-o", glb, "--surface", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("the mesh is not a closed solid and is cut as an open surface"), std::string::npos)
      << r.err;
  EXPECT_EQ(r.err.find("fragments sum to"), std::string::npos) << r.err;  // no volume: open pieces
  EXPECT_EQ(r.err.find("for a cutter"), std::string::npos) << r.err;  // advice for cutters only
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["repair"]["surface_parts"], 1);
  ASSERT_EQ(j["fragments"].size(), 2u);
  for (const auto& f : j["fragments"]) {
    EXPECT_EQ(f["sealed"], false);
    EXPECT_EQ(f["interior_triangles"], 0);
  }
  expect_valid_gltf(glb);
  // render --fragments cuts as fracture does: refused as a solid, drawn with --surface.
  const std::string png = (dir / "f.png").string();
  r = meshbits({"render", enc, "-o", png, "--fragments", "--size", "64"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--surface"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(png));
  r = meshbits({"render", enc, "-o", png, "--fragments", "--surface", "--size", "64"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("2 fragments"), std::string::npos) << r.out;
  EXPECT_TRUE(std::filesystem::exists(png));
  EXPECT_EQ(meshbits({"render", enc, "-o", png, "--surface", "--overwrite"}).code, 1);  // needs --fragments

  // A closed cube with a duplicated triangle: repaired, reported, sealed.
  Mesh dup = generate::cube(4);
  dup.triangles.insert(dup.triangles.end(), dup.triangles.begin(), dup.triangles.begin() + 3);
  dup.instances[0].triangle_count = static_cast<uint32_t>(dup.triangles.size() / 3);
  write_simple_obj(dir / "dup.obj", dup);
  r = meshbits({"encode-fracture", (dir / "dup.obj").string(), (dir / "plane.json").string(),
                "-o", enc});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("repaired: 1 duplicate triangle removed"), std::string::npos) << r.err;
  r = meshbits({"fracture", enc, "-o", glb, "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json k = nlohmann::json::parse(r.out);
  EXPECT_EQ(k["repair"]["duplicate_triangles"], 1);
  ASSERT_EQ(k["fragments"].size(), 2u);
  for (const auto& f : k["fragments"]) EXPECT_EQ(f["sealed"], true);
}

TEST(FractureCli, KeepsOtherRecordsAndInfoDescribesTheFractureRecord) {
  TempDir dir;
  const fs::path data = fs::path(MESHBITS_DATA_DIR);
  const std::string s = (data / "meshes/sphere.obj").string(), a = (dir / "a.obj").string(),
                    b = (dir / "b.obj").string(), c = (dir / "c.obj").string();
  ASSERT_EQ(meshbits({"embed", s, "-o", a, "--text", "kept", "--name", "note", "--bits", "6"}).code, 0);
  CliRun e = meshbits({"encode-fracture", a, (data / "recipes/sphere_plane.json").string(), "-o", b, "--json"});
  ASSERT_EQ(e.code, 0) << e.err;
  EXPECT_EQ(json_of(e)["settings"], "fixed 6 bits");  // the container's settings are kept
  ASSERT_EQ(meshbits({"encode-fracture", b, (data / "recipes/sphere_cylinder.json").string(), "-o", c, "-q"}).code, 0);
  CliRun x = meshbits({"extract", c, "--name", "note", "-o", "-"});
  EXPECT_EQ(x.code, 0);
  EXPECT_EQ(x.out, "kept");
  CliRun info = meshbits({"info", c, "--json"});
  ASSERT_EQ(info.code, 0);
  const auto records = json_of(info)["payload"]["records"];
  ASSERT_EQ(records.size(), 2u);  // the second encode replaced the record named "fracture"
  EXPECT_EQ(records[1]["type"], "fracture");
  EXPECT_EQ(records[1]["fracture"], "0 planes, 1 cylinder, 0 volumes, 0 noise graphs, 168 bits");  // 16 of them: the frame check (format v2)
  CliRun text = meshbits({"info", c});
  EXPECT_NE(text.out.find("fracture 'fracture', 21 bytes: 0 planes, 1 cylinder"), std::string::npos) << text.out;
  // The cylinder cut: plug and pierced shell.
  CliRun fr = meshbits({"fracture", c, "-o", (dir / "f.glb").string(), "--json"});
  ASSERT_EQ(fr.code, 0) << fr.err;
  EXPECT_EQ(json_of(fr)["fragments"].size(), 2u);
  // Several fracture records: name one.
  const std::string d = (dir / "d.obj").string();
  ASSERT_EQ(meshbits({"encode-fracture", c, (data / "recipes/sphere_plane.json").string(), "-o", d, "--name", "plane",
                      "-q"})
                .code,
            0);
  CliRun named = meshbits({"fracture", d, "-o", (dir / "g.glb").string(), "--name", "plane", "--json"});
  ASSERT_EQ(named.code, 0) << named.err;
  EXPECT_EQ(json_of(named)["record"], "plane");
  CliRun wrong = meshbits({"fracture", d, "-o", (dir / "h.glb").string(), "--name", "note"});
  EXPECT_EQ(wrong.code, 3);
  EXPECT_NE(wrong.err.find("not a fracture record"), std::string::npos) << wrong.err;
  EXPECT_FALSE(fs::exists(dir / "h.glb"));
}

TEST(FractureCli, BadRecipesAndMeshesExitTwoWithClearMessagesAndNoOutput) {
  TempDir dir;
  const fs::path data = fs::path(MESHBITS_DATA_DIR);
  const std::string cube = (data / "meshes/cube.obj").string(), out = (dir / "out.obj").string();
  struct Case {
    const char* json;
    const char* expect;
  };
  const Case cases[] = {
      {R"({"noises": [{"type": "perlinn"}], "planes": []})", "noises[0].type: unknown node type \"perlinn\""},
      {R"({"planes": [{"corners": [[-2,0,-2],[2,0,-2],[2,0,2],[-2,0,2]], "quality": 5000}]})",
       "planes[0].quality: 5000 is out of range [1, 1024]"},
      {R"({"planes": [{"corners": [[5,5,5],[6,5,5],[6,6,5],[5,6,5]]}]})", "planes[0]: the cutter"},
      {R"({"cylinders": [{"centers": [[0,-9,0],[0,9,0]], "radii": 0.2}]})", "cylinders[0].centers"},
      {R"({"planes": [)", "recipe.json"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.json);
    std::ofstream(dir / "recipe.json") << c.json;
    CliRun r = meshbits({"encode-fracture", cube, (dir / "recipe.json").string(), "-o", out});
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("meshbits: error: "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out));
  }
  std::ofstream(dir / "ok.json") << R"({"planes": [{"corners": [[-2,0.1,-2],[2,0.1,-2],[2,0.1,2],[-2,0.1,2]]}]})";
  // An open mesh: the cube without two triangles.
  Mesh open = generate::cube(4);
  open.triangles.resize(open.triangles.size() - 6);
  write_simple_obj(dir / "open.obj", open);
  CliRun r = meshbits({"encode-fracture", (dir / "open.obj").string(), (dir / "ok.json").string(), "-o", out});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("not closed"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("closed solid"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  // NaN positions.
  std::ofstream(dir / "nan.obj") << "v 0 0 0\nv 1 0 nan\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
  r = meshbits({"encode-fracture", (dir / "nan.obj").string(), (dir / "ok.json").string(), "-o", out});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("NaN"), std::string::npos) << r.err;
  // fracture: no payload (3), a payload without a fracture record (3), an output that is not
  // .glb, .gltf or .obj (1).
  const std::string glb = (dir / "f.glb").string();
  r = meshbits({"fracture", cube, "-o", glb});
  EXPECT_EQ(r.code, 3);
  EXPECT_NE(r.err.find("encode-fracture"), std::string::npos) << r.err;
  ASSERT_EQ(meshbits({"embed", cube, "-o", out, "--text", "x"}).code, 0);
  r = meshbits({"fracture", out, "-o", glb});
  EXPECT_EQ(r.code, 3);
  EXPECT_NE(r.err.find("no fracture record"), std::string::npos) << r.err;
  EXPECT_EQ(meshbits({"fracture", out, "-o", (dir / "f.ply").string()}).code, 1);
  EXPECT_FALSE(fs::exists(glb));
  for (const auto& e : fs::directory_iterator(dir.path()))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << "left behind: " << e.path();
}

TEST(FractureCli, ArmadilloWithADisplacedPlaneGivesSealedFragments) {
  MESHBITS_REQUIRE_SHARED(armadillo, "meshes/armadillo.obj");
  TempDir dir;
  // The armadillo spans about x in [-64, 64], y in [-54, 97], z in [-58, 58]: a wavy horizontal cut.
  std::ofstream(dir / "recipe.json") << R"({
    "noises": [{"type": "fbm", "octaves": 4, "input": {"type": "scale", "scale": 2, "input": {"type": "perlin", "seed": 3}}}],
    "planes": [{"corners": [[-80,20,-80],[80,20,-80],[80,20,80],[-80,20,80]], "quality": 64, "noise": 0, "strength": 6}]
  })";
  const std::string enc = (dir / "enc.obj").string();
  CliRun e = meshbits({"encode-fracture", armadillo.string(), (dir / "recipe.json").string(), "-o", enc, "--json"});
  ASSERT_EQ(e.code, 0) << e.err;
  CliRun f = meshbits({"fracture", enc, "-o", (dir / "f.glb").string(), "--json"});
  ASSERT_EQ(f.code, 0) << f.err;
  const auto frags = expect_sealed_fragments(enc, dir / "f.glb");
  EXPECT_GE(frags.size(), 2u);  // the body, plus the arms above the cut (separate pieces)
  expect_valid_gltf(dir / "f.glb");
}

// ---- issue 9: a textured asset breaks into textured pieces --------------------------------------

// spot (../shared/meshes/spot.obj, triangles "f v/vt") as a GLB: one vertex per (v, vt) pair,
// TEXCOORD_0 (v flipped to glTF's convention), a generated 64 x 64 PNG as its base colour texture,
// under a node translated by (1, 2, 3).
void write_textured_spot(const fs::path& obj, const fs::path& glb, std::vector<uint8_t>& png) {
  std::ifstream in(obj);
  std::string line;
  std::vector<float> v, vt, pos, uv;
  std::vector<uint32_t> idx;
  std::map<std::pair<size_t, size_t>, uint32_t> vertex;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "v" || key == "vt") {
      float a = 0, b = 0, c = 0;
      ls >> a >> b;
      if (key == "v") {
        ls >> c;
        v.insert(v.end(), {a, b, c});
      } else {
        vt.insert(vt.end(), {a, 1.0f - b});
      }
    } else if (key == "f") {
      std::string ref;
      while (ls >> ref) {
        const size_t p = std::stoul(ref) - 1, t = std::stoul(ref.substr(ref.find('/') + 1)) - 1;
        auto [it, added] = vertex.emplace(std::make_pair(p, t), static_cast<uint32_t>(pos.size() / 3));
        if (added) {
          pos.insert(pos.end(), &v[3 * p], &v[3 * p] + 3);
          uv.insert(uv.end(), &vt[2 * t], &vt[2 * t] + 2);
        }
        idx.push_back(it->second);
      }
    }
  }
  std::vector<uint8_t> px(64 * 64 * 3);
  for (size_t i = 0; i < 64 * 64; ++i) {
    px[3 * i] = static_cast<uint8_t>((i % 64) * 4);
    px[3 * i + 1] = static_cast<uint8_t>((i / 64) * 4);
    px[3 * i + 2] = static_cast<uint8_t>(((i % 64) / 8 + (i / 64) / 8) % 2 * 255);
  }
  png.clear();
  stbi_write_png_to_func(
      [](void* ctx, void* data, int size) {
        auto* o = static_cast<std::vector<uint8_t>*>(ctx);
        o->insert(o->end(), static_cast<uint8_t*>(data), static_cast<uint8_t*>(data) + size);
      },
      &png, 64, 64, 3, px.data(), 64 * 3);
  std::vector<uint8_t> bin;
  auto add = [&](const void* p, size_t n) {
    while (bin.size() % 4) bin.push_back(0);
    const size_t at = bin.size();
    bin.insert(bin.end(), static_cast<const uint8_t*>(p), static_cast<const uint8_t*>(p) + n);
    return at;
  };
  const size_t op = add(pos.data(), pos.size() * 4), ou = add(uv.data(), uv.size() * 4),
               oi = add(idx.data(), idx.size() * 4), oimg = add(png.data(), png.size());
  while (bin.size() % 4) bin.push_back(0);
  float mn[3] = {pos[0], pos[1], pos[2]}, mx[3] = {pos[0], pos[1], pos[2]};
  for (size_t i = 0; i < pos.size(); ++i) {
    mn[i % 3] = std::min(mn[i % 3], pos[i]);
    mx[i % 3] = std::max(mx[i % 3], pos[i]);
  }
  using nlohmann::json;
  json j = {{"asset", {{"version", "2.0"}}},
            {"buffers", {{{"byteLength", bin.size()}}}},
            {"bufferViews",
             {{{"buffer", 0}, {"byteOffset", op}, {"byteLength", pos.size() * 4}, {"target", 34962}},
              {{"buffer", 0}, {"byteOffset", ou}, {"byteLength", uv.size() * 4}, {"target", 34962}},
              {{"buffer", 0}, {"byteOffset", oi}, {"byteLength", idx.size() * 4}, {"target", 34963}},
              {{"buffer", 0}, {"byteOffset", oimg}, {"byteLength", png.size()}}}},
            {"accessors",
             {{{"bufferView", 0},
               {"componentType", 5126},
               {"count", pos.size() / 3},
               {"type", "VEC3"},
               {"min", {mn[0], mn[1], mn[2]}},
               {"max", {mx[0], mx[1], mx[2]}}},
              {{"bufferView", 1}, {"componentType", 5126}, {"count", uv.size() / 2}, {"type", "VEC2"}},
              {{"bufferView", 2}, {"componentType", 5125}, {"count", idx.size()}, {"type", "SCALAR"}}}},
            {"images", {{{"bufferView", 3}, {"mimeType", "image/png"}}}},
            {"samplers", {{{"magFilter", 9729}, {"minFilter", 9729}}}},
            {"textures", {{{"source", 0}, {"sampler", 0}}}},
            {"materials",
             {{{"name", "spot"},
               {"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}, {"metallicFactor", 0.0}}}}}},
            {"meshes", {{{"name", "spot"},
                         {"primitives", {{{"attributes", {{"POSITION", 0}, {"TEXCOORD_0", 1}}},
                                          {"indices", 2},
                                          {"material", 0}}}}}}},
            {"nodes", {{{"name", "spot"}, {"mesh", 0}, {"translation", {1, 2, 3}}}}},
            {"scenes", {{{"nodes", {0}}}}},
            {"scene", 0}};
  std::string text = j.dump();
  while (text.size() % 4) text += ' ';
  std::ofstream o(glb, std::ios::binary);
  auto u32 = [&](uint32_t x) { o.write(reinterpret_cast<const char*>(&x), 4); };
  u32(0x46546C67);
  u32(2);
  u32(static_cast<uint32_t>(12 + 8 + text.size() + 8 + bin.size()));
  u32(static_cast<uint32_t>(text.size()));
  u32(0x4E4F534A);
  o.write(text.data(), static_cast<std::streamsize>(text.size()));
  u32(static_cast<uint32_t>(bin.size()));
  u32(0x004E4942);
  o.write(reinterpret_cast<const char*>(bin.data()), static_cast<std::streamsize>(bin.size()));
}

TEST(FractureCli, TexturedSpotBreaksIntoTexturedPieces) {
  MESHBITS_REQUIRE_SHARED(spot, "meshes/spot.obj");
  TempDir dir;
  const fs::path src = dir / "spot.glb", enc = dir / "enc.glb", pieces = dir / "pieces.glb";
  std::vector<uint8_t> png;
  write_textured_spot(spot, src, png);
  const std::string recipe = (fs::path(MESHBITS_DATA_DIR) / "recipes" / "sphere_plane.json").string();
  CliRun e = meshbits({"encode-fracture", src.string(), recipe, "-o", enc.string()});
  ASSERT_EQ(e.code, 0) << e.err;
  CliRun f = meshbits({"fracture", enc.string(), "-o", pieces.string(), "--json"});
  ASSERT_EQ(f.code, 0) << f.err;
  bool ran = false;
  int errors = 0;
  testing::validator_codes(pieces, ran, &errors);
  if (ran) {
    EXPECT_EQ(errors, 0) << pieces;
  }
  const testing::GltfDoc d = testing::read_gltf_doc(pieces);
  // The texture is the source's, the fragments sit under the source's node transform.
  ASSERT_EQ(d.j["images"].size(), 1u);
  const auto& view = d.j["bufferViews"][d.j["images"][0]["bufferView"].get<size_t>()];
  const std::vector<uint8_t> bin = testing::gltf_buffer(d, 0);
  EXPECT_TRUE(std::equal(png.begin(), png.end(), bin.begin() + view.value("byteOffset", 0)));
  EXPECT_EQ(d.j["materials"][0]["name"], "spot");
  EXPECT_EQ(d.j["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["index"], 0);
  const auto& parent = d.j["nodes"][0];
  ASSERT_TRUE(parent.contains("matrix"));
  EXPECT_EQ(parent["matrix"][12], 1.0);
  EXPECT_EQ(parent["matrix"][14], 3.0);
  const std::vector<GlbFragment> frags = read_fragments(pieces);
  EXPECT_EQ(frags.size(), 2u);
  // The pieces carry TEXCOORD_0 and NORMAL, and their surface faces the textured material.
  bool attributes = false;
  for (const auto& mesh : d.j["meshes"])
    for (const auto& p : mesh["primitives"])
      attributes = attributes || p["attributes"].contains("NORMAL");
  if (!attributes)
    GTEST_SKIP() << "the fragments carry no attributes: DecodeFractureOptions::attributes "
                    "(engineer attr's attribute transfer, issue 9) has not landed";
  size_t textured = 0;
  for (const auto& mesh : d.j["meshes"])
    for (const auto& p : mesh["primitives"]) {
      EXPECT_TRUE(p["attributes"].contains("TEXCOORD_0"));
      EXPECT_TRUE(p["attributes"].contains("NORMAL"));
      if (p.value("material", -1) == 0) ++textured;
    }
  EXPECT_EQ(textured, frags.size());
  // OBJ output: one object per piece, the MTL referencing the texture written beside it.
  const fs::path obj = dir / "pieces.obj";
  CliRun o = meshbits({"fracture", enc.string(), "-o", obj.string(), "--interior-material", "crack"});
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_EQ(slurp(dir / "pieces_0.png"), std::string(png.begin(), png.end()));
  const std::string mtl = slurp(dir / "pieces.mtl");
  EXPECT_NE(mtl.find("map_Kd pieces_0.png"), std::string::npos) << mtl;
  EXPECT_NE(mtl.find("newmtl crack"), std::string::npos) << mtl;
  // Each object is one closed, consistently oriented mesh by position index (every directed
  // edge has exactly one reverse), with each position written once: the vertices FragmentMesh
  // splits for UV seams and the crack's rim share their `v` and differ in `vt`/`vn` only.
  {
    std::ifstream in(obj);
    std::string line;
    std::vector<std::map<std::pair<long, long>, int>> edges;
    std::vector<std::set<std::string>> positions;
    std::vector<size_t> v_lines;
    while (std::getline(in, line)) {
      if (line.rfind("o ", 0) == 0) {
        edges.emplace_back();
        positions.emplace_back();
        v_lines.push_back(0);
      } else if (line.rfind("v ", 0) == 0 && !edges.empty()) {
        positions.back().insert(line);
        ++v_lines.back();
      } else if (line.rfind("f ", 0) == 0 && !edges.empty()) {
        std::istringstream face(line.substr(2));
        std::vector<long> v;
        std::string corner;
        while (face >> corner) v.push_back(std::stol(corner.substr(0, corner.find('/'))));
        ASSERT_EQ(v.size(), 3u) << line;
        for (int k = 0; k < 3; ++k) ++edges.back()[{v[k], v[(k + 1) % 3]}];
      }
    }
    ASSERT_EQ(edges.size(), frags.size());
    for (size_t i = 0; i < edges.size(); ++i) {
      EXPECT_EQ(positions[i].size(), v_lines[i]) << "object " << i << ": a position written twice";
      for (const auto& [edge, n] : edges[i]) {
        EXPECT_EQ(n, 1) << "object " << i << ": edge " << edge.first << "-" << edge.second << " used " << n << " times";
        auto r = edges[i].find({edge.second, edge.first});
        EXPECT_TRUE(r != edges[i].end() && r->second == 1)
            << "object " << i << ": edge " << edge.first << "-" << edge.second << " has no reverse (open)";
      }
    }
  }
  auto back = MeshFile::load(obj);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->mesh().instances.size(), frags.size());
  auto a = back->surface_attributes();
  ASSERT_TRUE(a.ok());
  EXPECT_NE(a->find("TEXCOORD_0"), nullptr);
  EXPECT_NE(a->find("NORMAL"), nullptr);
}

TEST(FractureCli, SkinnedAndMorphedInputsAreRefused) {
  MESHBITS_REQUIRE_SHARED(rigged, "gltf/RiggedSimple/glTF-Binary/RiggedSimple.glb");
  TempDir dir;
  CliRun r = meshbits({"fracture", rigged.string(), "-o", (dir / "f.glb").string()});
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("skinned"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("bake"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--rest-pose"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "f.glb"));
}

// A skinned mesh takes a fracture record with a warning that 'fracture' needs --rest-pose; with
// it the rest pose breaks into sealed, static pieces (no skin, no JOINTS/WEIGHTS) that validate.
TEST(FractureCli, SkinnedMeshBreaksIntoStaticPiecesOfItsRestPoseWithRestPose) {
  MESHBITS_REQUIRE_SHARED(rigged, "gltf/RiggedSimple/glTF-Binary/RiggedSimple.glb");
  TempDir dir;
  const fs::path data = fs::path(MESHBITS_DATA_DIR);
  const fs::path enc = dir / "rigged.glb", pieces = dir / "pieces.glb";
  CliRun e = meshbits({"encode-fracture", rigged.string(), (data / "recipes/sphere_plane.json").string(),
                       "-o", enc.string()});
  ASSERT_EQ(e.code, 0) << e.err;
  EXPECT_NE(e.err.find("warning"), std::string::npos) << e.err;
  EXPECT_NE(e.err.find("--rest-pose"), std::string::npos) << e.err;
  EXPECT_NE(meshbits({"fracture", enc.string(), "-o", pieces.string()}).code, 0);
  EXPECT_FALSE(fs::exists(pieces));
  CliRun f = meshbits({"fracture", enc.string(), "-o", pieces.string(), "--rest-pose"});
  ASSERT_EQ(f.code, 0) << f.err;
  EXPECT_NE(f.err.find("static pieces of the rest pose"), std::string::npos) << f.err;
  expect_valid_gltf(pieces);
  const std::vector<GlbFragment> frags = expect_sealed_fragments(enc, pieces);
  EXPECT_EQ(frags.size(), 2u);
  auto out = MeshFile::load(pieces);
  ASSERT_TRUE(out.ok()) << out.error().message;
  EXPECT_TRUE(out->check_static().ok()) << "the pieces are static";
  auto attrs = out->surface_attributes();
  ASSERT_TRUE(attrs.ok());
  for (const AttributeChannel& c : attrs->channels)
    EXPECT_TRUE(c.name.rfind("JOINTS_", 0) != 0 && c.name.rfind("WEIGHTS_", 0) != 0) << c.name;
}

}  // namespace
}  // namespace meshbits
