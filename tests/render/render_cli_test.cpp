// End-to-end tests of `meshbits render` and `meshbits compare` (tools/meshbits/cmd_render.cpp):
// --texture on a generated textured glTF and OBJ (the PNG made here with stb_image_write through
// encode_png), --wireframe, --samples, and compare's promise gate on a default-tolerance encode.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <array>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "meshbits/render/render.hpp"
#include "testing/cli_run.hpp"
#include "testing/shared_data.hpp"

namespace meshbits {
namespace {

namespace fs = std::filesystem;
using testing::CliRun;
using testing::meshbits;
using testing::TempDir;

std::string base64(const std::vector<uint8_t>& b) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < b.size(); i += 3) {
    uint32_t v = uint32_t{b[i]} << 16;
    if (i + 1 < b.size()) v |= uint32_t{b[i + 1]} << 8;
    if (i + 2 < b.size()) v |= b[i + 2];
    out.push_back(k[(v >> 18) & 63]);
    out.push_back(k[(v >> 12) & 63]);
    out.push_back(i + 1 < b.size() ? k[(v >> 6) & 63] : '=');
    out.push_back(i + 2 < b.size() ? k[v & 63] : '=');
  }
  return out;
}

template <class T>
void append(std::vector<uint8_t>& out, const std::vector<T>& v) {
  const auto* p = reinterpret_cast<const uint8_t*>(v.data());
  out.insert(out.end(), p, p + v.size() * sizeof(T));
}

// An 8x8 texture of four 4x4 blocks: red (top left), green (top right), blue (bottom left),
// yellow (bottom right); PNG bytes.
std::vector<uint8_t> checker_png() {
  const std::array<std::array<uint8_t, 4>, 4> block = {
      {{255, 0, 0, 255}, {0, 255, 0, 255}, {0, 0, 255, 255}, {255, 255, 0, 255}}};
  Image tex;
  tex.width = tex.height = 8;
  for (uint32_t y = 0; y < 8; ++y)
    for (uint32_t x = 0; x < 8; ++x) {
      const auto& c = block[(y / 4) * 2 + x / 4];
      tex.rgba.insert(tex.rgba.end(), c.begin(), c.end());
    }
  Result<std::vector<uint8_t>> png = encode_png(tex);
  EXPECT_TRUE(png.ok());
  return png.ok() ? *png : std::vector<uint8_t>{};
}

// The quad [-1, 1]^2 at z = 0 facing +z, the whole texture on it (image top at y = 1), as a
// .gltf with its buffer and image in data: uris.
void write_textured_gltf(const fs::path& path) {
  const std::vector<float> pos = {-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0};
  const std::vector<float> uv = {0, 1, 1, 1, 1, 0, 0, 0};
  const std::vector<uint16_t> idx = {0, 1, 2, 0, 2, 3};
  std::vector<uint8_t> buf;
  append(buf, pos);
  append(buf, uv);
  append(buf, idx);
  nlohmann::json j = {
      {"asset", {{"version", "2.0"}}},
      {"scene", 0},
      {"scenes", {{{"nodes", {0}}}}},
      {"nodes", {{{"mesh", 0}}}},
      {"meshes",
       {{{"primitives",
          {{{"attributes", {{"POSITION", 0}, {"TEXCOORD_0", 1}}},
            {"indices", 2},
            {"material", 0}}}}}}},
      {"materials",
       {{{"name", "checker"}, {"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}}},
      {"textures", {{{"source", 0}}}},
      {"images", {{{"uri", "data:image/png;base64," + base64(checker_png())}}}},
      {"buffers",
       {{{"byteLength", buf.size()},
         {"uri", "data:application/octet-stream;base64," + base64(buf)}}}},
      {"bufferViews",
       {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 48}},
        {{"buffer", 0}, {"byteOffset", 48}, {"byteLength", 32}},
        {{"buffer", 0}, {"byteOffset", 80}, {"byteLength", 12}}}},
      {"accessors",
       {{{"bufferView", 0},
         {"componentType", 5126},
         {"count", 4},
         {"type", "VEC3"},
         {"min", {-1, -1, 0}},
         {"max", {1, 1, 0}}},
        {{"bufferView", 1}, {"componentType", 5126}, {"count", 4}, {"type", "VEC2"}},
        {{"bufferView", 2}, {"componentType", 5123}, {"count", 6}, {"type", "SCALAR"}}}}};
  std::ofstream(path) << j.dump(1);
}

// The same quad as OBJ + MTL + PNG (vt with OBJ's v up).
void write_textured_obj(const fs::path& dir) {
  const std::vector<uint8_t> png = checker_png();
  std::ofstream(dir / "checker.png", std::ios::binary)
      .write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  std::ofstream(dir / "quad.mtl") << "newmtl checker\nKd 1 1 1\nmap_Kd checker.png\n";
  std::ofstream(dir / "quad.obj") << "mtllib quad.mtl\n"
                                     "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\n"
                                     "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
                                     "usemtl checker\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n";
}

Image read_png(const fs::path& p) {
  const std::string bytes = testing::slurp(p);
  Result<Image> im = decode_image(
      std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()));
  EXPECT_TRUE(im.ok()) << p;
  return im.ok() ? std::move(*im) : Image{};
}

std::array<int, 3> pixel(const Image& im, uint32_t x, uint32_t y) {
  const uint8_t* p = &im.rgba[4 * (size_t{y} * im.width + x)];
  return {p[0], p[1], p[2]};
}

// Front, orthographic, 64 px: the quad's diagonal (2.83) x 1.05 spans the image, so the quad is
// 43 px wide around the centre and its quadrant centres are at 32 -+ 11.
void expect_checker(const Image& im) {
  ASSERT_EQ(im.width, 64u);
  auto dominant = [&](uint32_t x, uint32_t y, std::array<bool, 3> on) {
    const std::array<int, 3> c = pixel(im, x, y);
    for (size_t j = 0; j < 3; ++j) {
      if (on[j])
        EXPECT_GT(c[j], 150) << x << "," << y;
      else
        EXPECT_LT(c[j], 20) << x << "," << y;
    }
  };
  dominant(21, 21, {true, false, false});  // red, top left
  dominant(43, 21, {false, true, false});  // green, top right
  dominant(21, 43, {false, false, true});  // blue, bottom left
  dominant(43, 43, {true, true, false});   // yellow, bottom right
}

TEST(RenderCli, TextureDrawsTheBaseColourTexture) {
  TempDir dir;
  write_textured_gltf(dir.path() / "quad.gltf");
  write_textured_obj(dir.path());
  for (const char* input : {"quad.gltf", "quad.obj"}) {
    SCOPED_TRACE(input);
    const fs::path in = dir.path() / input, out = dir.path() / (std::string(input) + ".png");
    CliRun r = meshbits({"render", in.string(), "-o", out.string(), "--view", "front", "--ortho",
                         "--size", "64", "--texture"});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("1 textured part"), std::string::npos) << r.out;
    expect_checker(read_png(out));
    // Without --texture: the plain grey material.
    const fs::path plain = dir.path() / (std::string(input) + ".plain.png");
    r = meshbits({"render", in.string(), "-o", plain.string(), "--view", "front", "--ortho",
                  "--size", "64"});
    ASSERT_EQ(r.code, 0) << r.err;
    const std::array<int, 3> c = pixel(read_png(plain), 21, 21);
    EXPECT_NEAR(c[0], c[1], 4);
  }
  // A mesh without a texture: refused with a message, nothing written.
  const fs::path out = dir.path() / "sphere.png";
  CliRun r = meshbits({"render", std::string(MESHBITS_DATA_DIR) + "/meshes/sphere.obj", "-o",
                       out.string(), "--texture"});
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("texture"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

TEST(RenderCli, WireframeAndSamples) {
  TempDir dir;
  const std::string in = std::string(MESHBITS_DATA_DIR) + "/meshes/cube.obj";
  const fs::path a = dir.path() / "a.png", w = dir.path() / "w.png", one = dir.path() / "one.png";
  ASSERT_EQ(meshbits({"render", in, "-o", a.string(), "--size", "96"}).code, 0);
  CliRun r = meshbits(
      {"render", in, "-o", w.string(), "--size", "96", "--wireframe", "--wire-width", "2"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("wireframe"), std::string::npos);
  ASSERT_EQ(meshbits({"render", in, "-o", one.string(), "--size", "96", "--samples", "1"}).code, 0);
  EXPECT_NE(read_png(a).rgba, read_png(w).rgba);
  EXPECT_NE(read_png(a).rgba, read_png(one).rgba);
  EXPECT_EQ(meshbits({"render", in, "-o", w.string(), "--wireframe", "--wireframe-free"}).code, 1);
  EXPECT_EQ(meshbits({"render", in, "-o", w.string(), "--samples", "33"}).code, 1);
}

// The CI gate: an encode at the default settings passes --max-pixel-diff 1 at 1024 x 1024; the
// old, denser default (fixed 12 bits here, coarser than 2^-14) does not.
TEST(RenderCli, CompareGatePassesADefaultEncode) {
  TempDir dir;
  const std::string in = std::string(MESHBITS_DATA_DIR) + "/meshes/vase.obj";
  const fs::path enc = dir.path() / "enc.obj", dense = dir.path() / "dense.obj";
  const std::string text(2000, 'x');
  CliRun r = meshbits({"embed", in, "-o", enc.string(), "--text", text});
  ASSERT_EQ(r.code, 0) << r.err;
  r = meshbits({"compare", in, enc.string(), "--max-pixel-diff", "1", "--json"});
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  r = meshbits({"embed", in, "-o", dense.string(), "--text", text, "--bits", "12"});
  ASSERT_EQ(r.code, 0) << r.err;
  r = meshbits({"compare", in, dense.string(), "--max-pixel-diff", "1"});
  EXPECT_EQ(r.code, 5) << r.out << r.err;
  r = meshbits({"compare", in, in, "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(testing::json_of(r)["max_pixel_diff"], 0);
}

}  // namespace
}  // namespace meshbits
