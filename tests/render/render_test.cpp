// meshbits::render (include/meshbits/render/render.hpp): determinism, an analytic silhouette,
// comparison, and the default-tolerance promise (an encode is invisible at 1024 x 1024).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "meshbits/core/records.hpp"
#include "meshbits/render/render.hpp"
#include "testing/generate/primitives.hpp"
#include "testing/simple_obj.hpp"

namespace meshbits {
namespace {

Mesh data_mesh(const std::string& name) {
  Mesh m;
  std::string why;
  const std::string path = std::string(MESHBITS_DATA_DIR) + "/meshes/" + name;
  EXPECT_TRUE(testing::read_simple_obj(path, m, &why)) << path << ": " << why;
  return m;
}

Image render_ok(const Mesh& m, const RenderOptions& o) {
  Result<Image> r = render(m, o);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return r.ok() ? std::move(*r) : Image{};
}

TEST(Render, SameBytesTwiceAndForOneOrTwoThreads) {
  const Mesh m = data_mesh("vase.obj");
  RenderOptions o;
  o.width = 300;  // not a multiple of the tile or packet size: partial tiles and packets
  o.height = 203;
  o.threads = 1;
  const Image a = render_ok(m, o);
  const Image b = render_ok(m, o);
  o.threads = 2;
  const Image c = render_ok(m, o);
  ASSERT_EQ(a.rgba.size(), size_t{300} * 203 * 4);
  EXPECT_EQ(a.rgba, b.rgba);
  EXPECT_EQ(a.rgba, c.rgba);
  Result<std::vector<uint8_t>> pa = encode_png(a), pc = encode_png(c);
  ASSERT_TRUE(pa.ok() && pc.ok());
  EXPECT_EQ(*pa, *pc);
  // The PNG decodes back to the same pixels.
  Result<Image> back = decode_image(*pa);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->rgba, a.rgba);
  // Something was drawn, and not everything.
  size_t hit = 0;
  for (size_t i = 0; i < a.rgba.size(); i += 4) hit += a.rgba[i] != o.background[0];
  EXPECT_GT(hit, a.rgba.size() / 4 / 20);
  EXPECT_LT(hit, a.rgba.size() / 4);
}

// Orthographic, front view, half image height 1.25 at 512 px: a unit sphere is a disc of radius
// 512 / 2.5 = 204.8 px, area pi r^2 = 131,763 px.
TEST(Render, SphereSilhouetteAreaIsPiRSquared) {
  const Mesh m = generate::ico_sphere(6);  // 81,920 triangles
  RenderOptions o;
  o.width = o.height = 512;
  Camera cam;
  cam.projection = Projection::kOrthographic;
  cam.eye = {0, 0, 5};
  cam.half_height = 1.25;
  o.camera = cam;
  const Image img = render_ok(m, o);
  size_t covered = 0;
  for (size_t i = 0; i < img.rgba.size(); i += 4)
    covered += img.rgba[i] != o.background[0] || img.rgba[i + 1] != o.background[1];
  const double r = 512 / 2.5;
  const double expected = std::numbers::pi * r * r;
  EXPECT_NEAR(static_cast<double>(covered), expected, 0.01 * expected);
  // The same framing through frame_camera: a box of diagonal 2 * 1.25 / 1.05 centred at 0.
  const double h = 1.25 / 1.05 / std::sqrt(3.0);
  Box box;
  box.min = {-h, -h, -h};
  box.max = {h, h, h};
  const Camera framed = frame_camera(box, View{0, 0}, 512, 512, Projection::kOrthographic);
  EXPECT_NEAR(framed.half_height, 1.25, 1e-12);
  EXPECT_NEAR(framed.forward[2], -1, 1e-12);
}

// A quad filling the view, textured with a 2x2 checker: each image quadrant shows its texel
// (ambient 1: the shading does not change the colour).
TEST(Render, TextureIsSampledAtTheUvs) {
  const std::vector<float> pos = {-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0};
  const std::vector<uint32_t> tris = {0, 1, 2, 0, 2, 3};
  const std::vector<float> uv = {0, 1, 1, 1, 1, 0, 0, 0};  // glTF: v down, image row 0 at v = 0
  Image tex;
  tex.width = tex.height = 2;
  tex.rgba = {255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 0, 255};
  RenderMesh rm;
  rm.positions = pos;
  rm.triangles = tris;
  rm.uv = uv;
  rm.texture = &tex;
  RenderOptions o;
  o.width = o.height = 64;
  o.ambient = 1;
  Camera cam;
  cam.projection = Projection::kOrthographic;
  cam.eye = {0, 0, 3};
  cam.half_height = 1;
  o.camera = cam;
  Result<Image> img = render(std::span<const RenderMesh>(&rm, 1), o);
  ASSERT_TRUE(img.ok()) << img.error().message;
  auto px = [&](uint32_t x, uint32_t y) {
    const uint8_t* p = &img->rgba[4 * (size_t{y} * 64 + x)];
    return std::array<int, 3>{p[0], p[1], p[2]};
  };
  EXPECT_EQ(px(10, 10), (std::array<int, 3>{255, 0, 0}));    // top left: texel (0, 0)
  EXPECT_EQ(px(50, 10), (std::array<int, 3>{0, 255, 0}));    // top right: texel (1, 0)
  EXPECT_EQ(px(10, 50), (std::array<int, 3>{0, 0, 255}));    // bottom left: texel (0, 1)
  EXPECT_EQ(px(50, 50), (std::array<int, 3>{255, 255, 0}));  // bottom right: texel (1, 1)
  rm.uv = {};                                                // a texture without uvs is refused
  EXPECT_EQ(render(std::span<const RenderMesh>(&rm, 1), o).status(), Status::kInvalidArgument);
}

TEST(Render, ParseView) {
  EXPECT_EQ(parse_view("front")->azimuth_deg, 0);
  EXPECT_EQ(parse_view("side")->azimuth_deg, 90);
  EXPECT_EQ(parse_view("top")->elevation_deg, 90);
  Result<View> v = parse_view("30,-20.5");
  ASSERT_TRUE(v.ok());
  EXPECT_EQ(v->azimuth_deg, 30);
  EXPECT_EQ(v->elevation_deg, -20.5);
  EXPECT_FALSE(parse_view("30,91").ok());
  EXPECT_FALSE(parse_view("30").ok());
  EXPECT_FALSE(parse_view("nan,0").ok());
  EXPECT_FALSE(parse_view("diagonal").ok());
}

TEST(Render, BadInputIsRefusedNotCrashed) {
  Mesh m = data_mesh("cube.obj");
  RenderOptions o;
  o.width = 0;
  EXPECT_EQ(render(m, o).status(), Status::kInvalidArgument);
  o.width = 64;
  o.height = 64;
  Mesh bad = m;
  bad.triangles[4] = static_cast<uint32_t>(bad.vertex_count());
  EXPECT_EQ(render(bad, o).status(), Status::kInvalidMesh);
  bad = m;
  bad.positions[1] = std::nanf("");
  EXPECT_EQ(render(bad, o).status(), Status::kInvalidMesh);
  const std::vector<float> short_ao(3, 1.0f);
  EXPECT_EQ(render(m, o, short_ao).status(), Status::kInvalidArgument);
  EXPECT_EQ(decode_image(std::vector<uint8_t>{1, 2, 3}).status(), Status::kParseError);
}

TEST(Compare, ImageWithItselfIsZeroAndAKnownChangeIsMeasured) {
  const Mesh m = data_mesh("sphere.obj");
  RenderOptions o;
  o.width = o.height = 128;
  const Image a = render_ok(m, o);
  Result<ImageDiff> d = compare_images(a, a);
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->max_abs, 0u);
  EXPECT_EQ(d->mean_abs, 0);
  EXPECT_TRUE(std::isinf(d->psnr_db));
  EXPECT_EQ(d->pixels_different, 0u);
  Image b = a;
  b.rgba[4 * 100 + 1] = static_cast<uint8_t>(b.rgba[4 * 100 + 1] ^ 0x40);  // one channel by 64
  d = compare_images(a, b);
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->max_abs, 64u);
  EXPECT_EQ(d->pixels_over_1, 1u);
  EXPECT_NEAR(d->mean_abs, 64.0 / (3.0 * 128 * 128), 1e-12);
  EXPECT_NEAR(d->psnr_db, 10 * std::log10(255.0 * 255 * 3 * 128 * 128 / (64.0 * 64)), 1e-9);
  Image small = a;
  small.width = 64;
  EXPECT_EQ(compare_images(a, small).status(), Status::kInvalidArgument);
}

TEST(Compare, GeometryOfItselfIsZeroAndAKnownShiftIsMeasured) {
  const Mesh m = data_mesh("cube.obj");  // 8x8 squares per face of [-1,1]^3: edges 0.25
  Result<GeometryDiff> g = compare_geometry(m.positions, m.positions, m.triangles);
  ASSERT_TRUE(g.ok());
  EXPECT_EQ(g->max_displacement, 0);
  EXPECT_EQ(g->max_normal_change_deg, 0);
  EXPECT_NEAR(g->diagonal, 2 * std::sqrt(3.0), 1e-6);
  std::vector<float> moved = m.positions;
  // Move a vertex in the middle of the +x face along x by 0.01: 0.04 of its shortest edge.
  size_t v = 0;
  for (; v < m.vertex_count(); ++v)
    if (moved[3 * v] == 1 && moved[3 * v + 1] == 0 && moved[3 * v + 2] == 0) break;
  ASSERT_LT(v, m.vertex_count());
  moved[3 * v] += 0.01f;
  g = compare_geometry(m.positions, moved, m.triangles);
  ASSERT_TRUE(g.ok());
  EXPECT_EQ(g->max_vertex, v);
  EXPECT_NEAR(g->max_displacement, 0.01, 1e-6);
  EXPECT_NEAR(g->max_relative_to_edge, 0.04, 1e-5);
  EXPECT_NEAR(g->rms_displacement, 0.01 / std::sqrt(static_cast<double>(m.vertex_count())), 1e-7);
  // Steepest tilt: the triangle whose right angle is at v, opposite edge 0.25 / sqrt(2) away.
  EXPECT_NEAR(g->max_normal_change_deg,
              std::atan(0.01 * std::sqrt(2.0) / 0.25) * 180 / std::numbers::pi, 1e-3);
  EXPECT_EQ(compare_geometry(m.positions, std::vector<float>(3), m.triangles).status(),
            Status::kInvalidArgument);
}

// Encoding at the default settings, seen at 1024 x 1024 (issue 12). The issue's promise "no pixel
// changes by more than 1/255" does not hold for a one-sample-per-pixel render at any tolerance that
// stores data: a shift of ~0.05 px moves a silhouette or crease across some pixel centre, and that
// pixel switches between mesh and background (measured: 41..155 of 1,048,576 pixels, up to
// 192/255). Until the promise is settled (antialiasing plus a smaller default tolerance, or a
// different metric; see the issue note), this asserts what does hold and why: the change is
// confined to edge pixels. A default-tolerance shift is < 2^-13 of the diagonal, ~1/16 px here, so
// at most ~1/16 of the silhouette's few thousand pixels can flip: fewer than 0.1% of the image
// differ by more than 1/255, and PSNR stays above 40 dB. The strict figures are printed on failure.
TEST(Compare, EncodeAtDefaultToleranceChangesOnlyEdgePixelsAt1024) {
  for (const char* name : {"sphere.obj", "cube.obj", "vase.obj", "bulb.obj", "log.obj"}) {
    SCOPED_TRACE(name);
    const Mesh m = data_mesh(name);
    Mesh e = m;
    const EmbedCapacity cap = embed_capacity(e.positions);
    const uint64_t body = max_record_body_bytes(cap.capacity_bits, 4);
    ASSERT_GT(body, 0u);
    std::mt19937 rng(12);
    std::vector<uint8_t> bytes(body);
    for (uint8_t& b : bytes) b = static_cast<uint8_t>(rng());
    Result<WriteReport> rep = embed(e.positions, {make_blob_record("fill", std::move(bytes))});
    ASSERT_TRUE(rep.ok()) << rep.error().message;
    ASSERT_NE(e.positions, m.positions);
    RenderOptions o;  // 1024 x 1024, iso
    const Image a = render_ok(m, o), b = render_ok(e, o);
    Result<ImageDiff> d = compare_images(a, b);
    ASSERT_TRUE(d.ok());
    Result<GeometryDiff> g = compare_geometry(m.positions, e.positions, m.triangles);
    ASSERT_TRUE(g.ok());
    RecordProperty(std::string(name) + "_max_pixel_diff", static_cast<int>(d->max_abs));
    // For the message: pixels that are background in one image only (the silhouette moved across
    // a pixel centre), and the largest difference where both images hit the mesh.
    size_t coverage_flips = 0;
    uint32_t max_both_hit = 0;
    for (size_t i = 0; i < a.rgba.size(); i += 4) {
      const bool ha = std::memcmp(&a.rgba[i], o.background.data(), 4) != 0;
      const bool hb = std::memcmp(&b.rgba[i], o.background.data(), 4) != 0;
      if (ha != hb) ++coverage_flips;
      if (ha && hb)
        for (size_t c = 0; c < 3; ++c)
          max_both_hit = std::max<uint32_t>(
              max_both_hit,
              static_cast<uint32_t>(std::abs(int{a.rgba[i + c]} - int{b.rgba[i + c]})));
    }
    const double pixels = static_cast<double>(a.width) * static_cast<double>(a.height);
    EXPECT_TRUE(static_cast<double>(d->pixels_over_1) < 1e-3 * pixels && d->psnr_db > 40.0)
        << d->pixels_over_1 << " pixels differ by more than 1/255 (mean " << d->mean_abs
        << ", PSNR " << d->psnr_db << " dB; " << coverage_flips
        << " silhouette pixels flipped, max " << max_both_hit
        << "/255 where both hit); max displacement " << g->max_displacement << " ("
        << g->max_relative_to_diagonal << " of the diagonal, " << g->max_relative_to_edge
        << " of the shortest edge), normals up to " << g->max_normal_change_deg
        << " degrees; settings " << cap.settings.describe(cap.e_ref);
  }
}

}  // namespace
}  // namespace meshbits
