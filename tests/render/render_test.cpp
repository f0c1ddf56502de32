// meshbits::render (include/meshbits/render/render.hpp): determinism, an analytic silhouette,
// comparison, and the default-tolerance promise (an encode is invisible at 1024 x 1024).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <numbers>
#include <optional>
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
  RenderTimings tm;
  Result<Image> rc = render(m, o, {}, &tm);
  ASSERT_TRUE(rc.ok());
  const Image c = std::move(*rc);
  ASSERT_EQ(a.rgba.size(), size_t{300} * 203 * 4);
  EXPECT_EQ(a.rgba, b.rgba);
  EXPECT_EQ(a.rgba, c.rgba);
  // Antialiased (the default): the silhouette was supersampled, the rest was not.
  EXPECT_GT(tm.supersampled_pixels, 300u);
  EXPECT_LT(tm.supersampled_pixels, size_t{300} * 203 / 5);
  EXPECT_EQ(tm.rays, size_t{300} * 203 + tm.supersampled_pixels * 32 * 32);
  // render_pair() of a mesh with itself: two equal images, equal to render()'s.
  Result<std::array<Image, 2>> pair = render_pair(m, m, o);
  ASSERT_TRUE(pair.ok());
  EXPECT_EQ((*pair)[0].rgba, a.rgba);
  EXPECT_EQ((*pair)[1].rgba, a.rgba);
  // Wireframe and one sample per pixel: deterministic too, and different.
  o.wireframe = true;
  o.samples = 4;
  const Image w1 = render_ok(m, o);
  o.threads = 1;
  EXPECT_EQ(render_ok(m, o).rgba, w1.rgba);
  EXPECT_NE(w1.rgba, a.rgba);
  o.samples = 1;
  o.wireframe = false;
  const Image one = render_ok(m, o);
  EXPECT_NE(one.rgba, a.rgba);
  o.threads = 2;
  EXPECT_EQ(render_ok(m, o).rgba, one.rgba);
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
  o.samples = 1;
  Image img = render_ok(m, o);
  size_t covered = 0;
  for (size_t i = 0; i < img.rgba.size(); i += 4)
    covered += img.rgba[i] != o.background[0] || img.rgba[i + 1] != o.background[1];
  const double r = 512 / 2.5;
  const double expected = std::numbers::pi * r * r;
  EXPECT_NEAR(static_cast<double>(covered), expected, 0.01 * expected);
  // Antialiased, flat colour (ambient 1: every hit is 0.80 x 255 = 204 in red): the fractional
  // coverage (242 - red) / (242 - 204) summed over the image is the disc's area, much closer.
  o.samples = 32;
  o.ambient = 1;
  img = render_ok(m, o);
  double area = 0;
  for (size_t i = 0; i < img.rgba.size(); i += 4) area += (242.0 - img.rgba[i]) / (242.0 - 204.0);
  // The mesh is a polygonal sphere: its projected area is a little below pi r^2 (subdivision 6:
  // vertices on the sphere, chords inside it; 0.05% here).
  EXPECT_NEAR(area, expected, 0.002 * expected);
  EXPECT_LT(std::fabs(area - expected), std::fabs(static_cast<double>(covered) - expected) + 1);
  // The same framing through frame_camera: a box of diagonal 2 * 1.25 / 1.05 centred at 0.
  const double h = 1.25 / 1.05 / std::sqrt(3.0);
  Box box;
  box.min = {-h, -h, -h};
  box.max = {h, h, h};
  const Camera framed = frame_camera(box, View{0, 0}, 512, 512, Projection::kOrthographic);
  EXPECT_NEAR(framed.half_height, 1.25, 1e-12);
  EXPECT_NEAR(framed.forward[2], -1, 1e-12);
}

// A quad filling the view, textured with a 2x2 checker of 4x4-texel blocks: each image quadrant
// shows its block's colour (ambient 1: the shading does not change the colour); between blocks
// the bilinear filter blends in linear light.
TEST(Render, TextureIsSampledAtTheUvs) {
  const std::vector<float> pos = {-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0};
  const std::vector<uint32_t> tris = {0, 1, 2, 0, 2, 3};
  const std::vector<float> uv = {0, 1, 1, 1, 1, 0, 0, 0};  // glTF: v down, image row 0 at v = 0
  const std::array<std::array<uint8_t, 4>, 4> block = {
      {{255, 0, 0, 255}, {0, 255, 0, 255}, {0, 0, 255, 255}, {255, 255, 0, 255}}};
  Image tex;
  tex.width = tex.height = 8;
  for (uint32_t y = 0; y < 8; ++y)
    for (uint32_t x = 0; x < 8; ++x) {
      const auto& c = block[(y / 4) * 2 + x / 4];
      tex.rgba.insert(tex.rgba.end(), c.begin(), c.end());
    }
  RenderMesh rm;
  rm.positions = pos;
  rm.triangles = tris;
  rm.uv = uv;
  rm.texture = &tex;
  RenderOptions o;
  o.width = o.height = 64;
  o.ambient = 1;
  o.samples = 1;  // the pixel centres' colours exactly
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
  // Pixel 32's centre is at u = 32.5 / 64, texel coordinate 3.5625: red (texel 3) weight 0.4375,
  // green (texel 4) 0.5625, blended in linear light: sRGB 177 and 198 (an sRGB-space blend would
  // give 112 + 143 = 255).
  const std::array<int, 3> edge = px(32, 10);
  EXPECT_NEAR(edge[0], 177, 1);
  EXPECT_NEAR(edge[1], 198, 1);
  EXPECT_EQ(edge[2], 0);
  rm.uv = {};  // a texture without uvs is refused
  EXPECT_EQ(render(std::span<const RenderMesh>(&rm, 1), o).status(), Status::kInvalidArgument);
}

// textured_scene(): a file's triangles split by instance and material. A quad of two triangles:
// the lower right one in a textured material (the 2 x 2 colour block), the upper left one in a
// material with only a base colour factor (blue). Seen head-on with ambient 1, each half shows its
// material; two instances give a part per instance and material, with the instance's transform.
TEST(Render, TexturedSceneSplitsByMaterialAndInstance) {
  Mesh mesh;
  mesh.positions = {-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0};
  mesh.triangles = {0, 1, 2, 0, 2, 3};
  SurfaceAttributes attrs;
  attrs.channels.push_back({"TEXCOORD_0", 2, {0, 1, 1, 1, 1, 0, 0, 1, 1, 0, 0, 0}});
  attrs.materials = {0, 1};
  std::vector<MaterialInfo> mats(2);
  mats[0].name = "block";
  mats[0].base_color_texcoord = 0;
  mats[0].width = mats[0].height = 8;
  const std::array<std::array<uint8_t, 4>, 4> block = {
      {{255, 0, 0, 255}, {0, 255, 0, 255}, {0, 0, 255, 255}, {255, 255, 0, 255}}};
  for (uint32_t y = 0; y < 8; ++y)
    for (uint32_t x = 0; x < 8; ++x) {
      const auto& c = block[(y / 4) * 2 + x / 4];
      mats[0].rgba.insert(mats[0].rgba.end(), c.begin(), c.end());
    }
  mats[1].name = "blue";
  mats[1].base_color = {0, 0, 1, 1};
  Result<TexturedScene> scene = textured_scene(mesh, attrs, mats);
  ASSERT_TRUE(scene.ok()) << scene.error().message;
  ASSERT_EQ(scene->meshes.size(), 2u);
  EXPECT_EQ(scene->textured, 1u);
  EXPECT_EQ(scene->meshes[0].texture, &scene->images[0]);
  EXPECT_EQ(scene->meshes[1].texture, nullptr);
  EXPECT_EQ(std::vector<uint32_t>(scene->meshes[1].triangles.begin(), scene->meshes[1].triangles.end()),
            (std::vector<uint32_t>{0, 2, 3}));
  // Moved (not copied), its meshes still point into it.
  const TexturedScene moved = std::move(*scene);
  RenderOptions o;
  o.width = o.height = 64;
  o.ambient = 1;
  o.samples = 1;
  Camera cam;
  cam.projection = Projection::kOrthographic;
  cam.eye = {0, 0, 3};
  cam.half_height = 1;
  o.camera = cam;
  Result<Image> img = render(moved.meshes, o);
  ASSERT_TRUE(img.ok()) << img.error().message;
  auto px = [&](uint32_t x, uint32_t y) {
    const uint8_t* p = &img->rgba[4 * (size_t{y} * 64 + x)];
    return std::array<int, 3>{p[0], p[1], p[2]};
  };
  EXPECT_EQ(px(50, 50), (std::array<int, 3>{255, 255, 0}));  // lower right: texel (1, 1)
  EXPECT_EQ(px(50, 20), (std::array<int, 3>{0, 255, 0}));    // upper right, below the diagonal
  EXPECT_EQ(px(10, 30), (std::array<int, 3>{0, 0, 255}));    // upper left: the blue factor

  mesh.instances.resize(2);
  mesh.instances[0].triangle_count = mesh.instances[1].triangle_count = 2;
  mesh.instances[1].transform[12] = 5;
  Result<TexturedScene> two = textured_scene(mesh, attrs, mats);
  ASSERT_TRUE(two.ok()) << two.error().message;
  ASSERT_EQ(two->meshes.size(), 4u);
  EXPECT_EQ(two->textured, 2u);
  EXPECT_EQ(two->meshes[2].transform[12], 5.0f);
  EXPECT_EQ(two->meshes[2].texture, &two->images[0]);

  // Refusals: no usable texture; materials that do not match the triangles; a range outside.
  std::vector<MaterialInfo> plain = mats;
  plain[0].rgba.clear();
  EXPECT_EQ(textured_scene(mesh, attrs, plain).status(), Status::kUnsupported);
  SurfaceAttributes short_materials = attrs;
  short_materials.materials = {0};
  EXPECT_EQ(textured_scene(mesh, short_materials, mats).status(), Status::kInvalidMesh);
  mesh.instances[1].first_triangle = 1;
  EXPECT_EQ(textured_scene(mesh, attrs, mats).status(), Status::kInvalidMesh);
}

// Wireframe: a quad [-1, 1]^2 of two triangles (diagonal from (-1, -1) to (1, 1)) seen head-on,
// orthographic, 64 px for 2 units: along an image row the diagonal's line covers width x sqrt(2)
// pixels; the triangles' insides keep the shading.
TEST(Render, WireframeLinesHaveTheirPixelWidth) {
  const std::vector<float> pos = {-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0};
  const std::vector<uint32_t> tris = {0, 1, 2, 0, 2, 3};
  RenderMesh rm;
  rm.positions = pos;
  rm.triangles = tris;
  for (const float width : {1.0f, 4.0f}) {
    SCOPED_TRACE(width);
    RenderOptions o;
    o.width = o.height = 64;
    o.samples = 1;
    o.wireframe = true;
    o.wire_width = width;
    Camera cam;
    cam.projection = Projection::kOrthographic;
    cam.eye = {0, 0, 3};
    cam.half_height = 1.2f;  // the quad spans 64 / 1.2 = 53.3 px
    o.camera = cam;
    Result<Image> img = render(std::span<const RenderMesh>(&rm, 1), o);
    ASSERT_TRUE(img.ok()) << img.error().message;
    const auto wire = static_cast<uint8_t>(std::lround(o.wire_color[0] * 255));
    auto is_wire = [&](uint32_t x, uint32_t y) {
      return img->rgba[4 * (size_t{y} * 64 + x)] == wire;
    };
    for (uint32_t y : {20u, 32u, 44u}) {
      // Only the diagonal crosses the middle columns 14..49 of these rows.
      int count = 0;
      for (uint32_t x = 14; x < 50; ++x) count += is_wire(x, y);
      EXPECT_NEAR(count, width * std::sqrt(2.0), 1.0) << "row " << y;
    }
    EXPECT_FALSE(is_wire(40, 20));  // inside a triangle
    EXPECT_TRUE(is_wire(32, 5));    // the quad's top edge, y = 1: row 32 - 26.7 = 5.3
    // Perspective: the same line width in pixels at another distance (the quad twice as far).
    o.camera.reset();
    o.view = View{0, 0};
    const Image near = *render(std::span<const RenderMesh>(&rm, 1), o);
    o.zoom = 0.5;  // the same eye, a field twice as wide: the quad half as big
    const Image far = *render(std::span<const RenderMesh>(&rm, 1), o);
    auto row_count = [&](const Image& im, uint32_t y) {
      int c = 0;
      for (uint32_t x = 0; x < 64; ++x) c += im.rgba[4 * (size_t{y} * 64 + x)] == wire;
      return c;
    };
    // Row 32 crosses the diagonal once and the left and right edges: 3 lines in both.
    EXPECT_NEAR(row_count(near, 32), row_count(far, 32), 3.0);
  }
}

// The first pass shades 16 lanes at a time (vectorised loops, an AVX2 clone where the CPU has
// it); detail::render_reference() shades hit by hit with the scalar shading of the supersampling
// pass. The same bytes in every shading mode: one mesh, several meshes with their own colours and
// offsets, AO (with values outside 0..1: the clamp), interior faces, a texture, wires, degenerate
// vertex normals (a two-sided sheet: the normals cancel, the geometric normal is used), partial
// packets (odd sizes), one sample per pixel and antialiased.
TEST(Render, PacketShadingEqualsPerHitShading) {
  const Mesh vase = data_mesh("vase.obj");
  const Mesh ball = generate::ico_sphere(3);
  std::vector<float> ao(vase.vertex_count());
  for (size_t v = 0; v < ao.size(); ++v)
    ao[v] = static_cast<float>(1.2 * std::sin(0.37 * static_cast<double>(v))) + 0.3f;
  std::vector<uint8_t> interior(ball.triangle_count());
  for (size_t t = 0; t < interior.size(); ++t) interior[t] = t % 3 == 0;
  std::vector<float> uv(2 * ball.vertex_count());
  for (size_t v = 0; v < ball.vertex_count(); ++v) {
    uv[2 * v] = ball.positions[3 * v] * 1.7f;
    uv[2 * v + 1] = ball.positions[3 * v + 1] * 2.3f + 0.2f;
  }
  Image tex;
  tex.width = 5;
  tex.height = 3;
  for (uint32_t i = 0; i < 15; ++i)
    for (uint32_t j = 0; j < 4; ++j) tex.rgba.push_back(static_cast<uint8_t>(37 * i + 91 * j));
  // Two coincident triangles of opposite winding: every vertex normal sums to zero.
  const std::vector<float> sheet_pos = {-1, -1, 0.2f, 1, -1, 0.2f, 0, 1, 0.2f};
  const std::vector<uint32_t> sheet_tris = {0, 1, 2, 0, 2, 1};

  auto mesh_of = [](const Mesh& m) {
    RenderMesh r;
    r.positions = m.positions;
    r.triangles = m.triangles;
    return r;
  };
  struct Case {
    const char* name;
    std::vector<RenderMesh> meshes;
    bool wireframe = false;
  };
  std::vector<Case> cases;
  cases.push_back({"one mesh", {mesh_of(vase)}});
  {
    Case c{"two meshes", {mesh_of(vase), mesh_of(ball)}};
    c.meshes[1].offset = {0.4f, 0.1f, 0.3f};
    c.meshes[1].color = {0.2f, 0.5f, 0.9f};
    cases.push_back(c);
  }
  {
    Case c{"ao", {mesh_of(vase)}};
    c.meshes[0].vertex_ao = ao;
    cases.push_back(c);
  }
  {
    Case c{"interior and texture", {mesh_of(ball), mesh_of(ball)}};
    c.meshes[0].interior = interior;
    c.meshes[1].offset = {0.9f, 0, 0};
    c.meshes[1].uv = uv;
    c.meshes[1].texture = &tex;
    c.meshes[1].texture_factor = {0.9f, 1, 0.7f, 1};
    cases.push_back(c);
  }
  cases.push_back({"wireframe", {mesh_of(vase)}, true});
  {
    Case c{"degenerate normals", {RenderMesh{}}};
    c.meshes[0].positions = sheet_pos;
    c.meshes[0].triangles = sheet_tris;
    cases.push_back(c);
  }
  for (const Case& c : cases) {
    for (const uint32_t samples : {1u, 3u}) {
      SCOPED_TRACE(std::string(c.name) + ", samples " + std::to_string(samples));
      RenderOptions o;
      o.width = 203;  // partial tiles and packets
      o.height = 150;
      o.samples = samples;
      o.wireframe = c.wireframe;
      o.view = View{35, 20};
      Result<Image> fast = render(c.meshes, o);
      Result<Image> ref = detail::render_reference(c.meshes, o);
      ASSERT_TRUE(fast.ok() && ref.ok());
      size_t hit = 0, differ = 0;
      for (size_t i = 0; i < fast->rgba.size(); i += 4) {
        hit += std::memcmp(&fast->rgba[i], o.background.data(), 4) != 0;
        differ += std::memcmp(&fast->rgba[i], &ref->rgba[i], 4) != 0;
      }
      EXPECT_EQ(differ, 0u);
      EXPECT_GT(hit, fast->rgba.size() / 4 / 50);  // something was drawn
    }
  }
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

// A pseudo-random payload filling the whole capacity of `m` at `settings` (default: the
// reservoir's default), as the promise test writes it.
Mesh encoded_full(const Mesh& m, std::optional<ReservoirSettings> settings, EmbedCapacity& cap) {
  Mesh e = m;
  EmbedOptions eo;
  eo.settings = settings;
  cap = embed_capacity(e.positions, eo);
  const uint64_t body = max_record_body_bytes(cap.capacity_bits, 4);
  EXPECT_GT(body, 0u);
  std::mt19937 rng(12);
  std::vector<uint8_t> bytes(body);
  for (uint8_t& b : bytes) b = static_cast<uint8_t>(rng());
  Result<WriteReport> rep = embed(e.positions, {make_blob_record("fill", std::move(bytes))}, eo);
  EXPECT_TRUE(rep.ok()) << (rep.ok() ? "" : rep.error().message);
  EXPECT_NE(e.positions, m.positions);
  return e;
}

// The tolerance setting 2^(floor(log2 diagonal) + shift) of `m` (what default_settings() gives
// for kDefaultToleranceShift == shift).
ReservoirSettings settings_at_shift(const Mesh& m, int shift) {
  const Reservoir res(m.positions);
  const PositionStats& st = res.stats();
  const int t = std::ilogb(st.diagonal) + shift;
  return ReservoirSettings::tolerance(std::clamp(t - st.e_ref, -kMaxToleranceOffset, 0));
}

ImageDiff pair_diff(const Mesh& a, const Mesh& b, const RenderOptions& o) {
  Result<std::array<Image, 2>> r = render_pair(a, b, o);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  if (!r) return {};
  Result<ImageDiff> d = compare_images((*r)[0], (*r)[1]);
  EXPECT_TRUE(d.ok());
  return d.ok() ? std::move(*d) : ImageDiff{};
}

const char* const kGenerated[] = {"sphere.obj", "cube.obj", "vase.obj", "bulb.obj", "log.obj"};

// The default-tolerance promise (issue 12): after encoding at the DEFAULT settings, compare at
// 1024 x 1024 (default view, default antialiasing, both images sampled alike: render_pair()) on
// every generated mesh changes no channel of any pixel by more than 1/255. If this fails, the
// default tolerance (kDefaultToleranceShift, core/reservoir.hpp) is wrong, not the test.
TEST(Compare, EncodeAtDefaultToleranceIsInvisibleAt1024) {
  for (const char* name : kGenerated) {
    SCOPED_TRACE(name);
    const Mesh m = data_mesh(name);
    EmbedCapacity cap;
    const Mesh e = encoded_full(m, std::nullopt, cap);
    EXPECT_EQ(cap.settings, Reservoir(m.positions).default_settings());
    const ImageDiff d = pair_diff(m, e, RenderOptions{});
    Result<GeometryDiff> g = compare_geometry(m.positions, e.positions, m.triangles);
    ASSERT_TRUE(g.ok());
    RecordProperty(std::string(name) + "_max_pixel_diff", static_cast<int>(d.max_abs));
    EXPECT_LE(d.max_abs, 1u) << d.pixels_over_1 << " pixels differ by more than 1/255 (mean "
                             << d.mean_abs << ", PSNR " << d.psnr_db << " dB); max displacement "
                             << g->max_relative_to_diagonal << " of the diagonal; settings "
                             << cap.settings.describe(cap.e_ref) << ", " << cap.capacity_bits / 8
                             << " bytes";
  }
}

// Files written with the earlier default (tolerance 2^(floor(log2 diagonal) - 14), before the
// default was lowered for the promise above) still read: the container header stores its
// settings, so locate() finds them whatever the current default is, and a new record added to
// such a mesh keeps them.
TEST(Compare, FilesWithTheOldDefaultToleranceStillDecode) {
  for (const char* name : kGenerated) {
    SCOPED_TRACE(name);
    const Mesh m = data_mesh(name);
    const ReservoirSettings old = settings_at_shift(m, -14);
    ASSERT_NE(old, Reservoir(m.positions).default_settings());
    EmbedCapacity cap;
    Mesh e = encoded_full(m, old, cap);
    EXPECT_EQ(cap.settings, old);
    Result<LocatedPayload> p = locate(e.positions);
    ASSERT_TRUE(p.ok()) << p.error().message;
    EXPECT_EQ(p->container.settings, old);
    Result<Record> r = extract_record(e.positions, "fill");
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(r->body.size(), max_record_body_bytes(cap.capacity_bits, 4));
    // Replacing the record (no settings given) keeps the file's settings, not the new default.
    Result<WriteReport> rep = embed(e.positions, {make_blob_record("fill", {1, 2, 3})});
    ASSERT_TRUE(rep.ok()) << rep.error().message;
    EXPECT_EQ(rep->settings, old);
    Result<Record> again = extract_record(e.positions, "fill");
    ASSERT_TRUE(again.ok());
    EXPECT_EQ(again->body, (std::vector<uint8_t>{1, 2, 3}));
  }
}

// The measurement behind kDefaultToleranceShift (docs/render.md): max pixel difference at
// 1024 x 1024 after a full pseudo-random payload at tolerance shifts -14..-22, for every generated
// mesh, at the default antialiasing. Slow (about a minute); run with
// --gtest_also_run_disabled_tests --gtest_filter='*ToleranceSweep*'. Environment: SWEEP_SAMPLES
// (samples per axis), SWEEP_FIRST and SWEEP_LAST (shifts, default -14 and -22), SWEEP_VIEW (a
// --view).
TEST(Compare, DISABLED_ToleranceSweep) {
  RenderOptions o;
  if (const char* s = std::getenv("SWEEP_SAMPLES")) o.samples = static_cast<uint32_t>(std::atoi(s));
  if (const char* v = std::getenv("SWEEP_VIEW")) o.view = *parse_view(v);
  const int first = std::getenv("SWEEP_FIRST") ? std::atoi(std::getenv("SWEEP_FIRST")) : -14;
  for (const char* name : kGenerated) {
    const Mesh m = data_mesh(name);
    const int last = std::getenv("SWEEP_LAST") ? std::atoi(std::getenv("SWEEP_LAST")) : -22;
    for (int shift = first; shift >= last; --shift) {
      EmbedCapacity cap;
      const ReservoirSettings s = settings_at_shift(m, shift);
      const Mesh e = encoded_full(m, s, cap);
      const ImageDiff d = pair_diff(m, e, o);
      std::printf("%s shift %d (%s): %llu bytes, max %u, over1 %llu, mean %.4f, PSNR %.1f\n", name,
                  shift, s.describe(cap.e_ref).c_str(),
                  static_cast<unsigned long long>(cap.capacity_bits / 8), d.max_abs,
                  static_cast<unsigned long long>(d.pixels_over_1), d.mean_abs, d.psnr_db);
      std::fflush(stdout);
      if (d.max_abs <= 1 && shift < -16 && first == -14) break;
    }
  }
}

}  // namespace
}  // namespace meshbits
