// MeshFile::surface_attributes(), materials(), check_static() (src/io/surface.cpp,
// gltf_surface.cpp, obj_surface.cpp) and write_fragments() (src/io/fragments_write.cpp). Values are
// checked against the tests' independent reader (testing/gltf_reader.hpp, simple text parsing for
// OBJ); written glTF/GLB files go through the Khronos validator (tests/validator).
#include <gtest/gtest.h>

#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb_image_write.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "meshbits/io/mesh_file.hpp"
#include "testing/files.hpp"
#include "testing/gltf_reader.hpp"
#include "testing/shared_data.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace meshbits;
using namespace meshbits::testing;

namespace {

// ---- independent reads of the samples ------------------------------------------------------

// Any accessor's components as floats (float, normalized or plain integers), like the glTF spec.
std::vector<float> any_floats(const GltfDoc& d, size_t accessor) {
  const json& a = d.j["accessors"][accessor];
  const size_t comps = gltf_components(d.j, accessor);
  const int type = a["componentType"];
  const bool normalized = a.value("normalized", false);
  const size_t cs = type == 5126 || type == 5125 ? 4 : type == 5122 || type == 5123 ? 2 : 1;
  std::vector<float> out(a["count"].get<size_t>() * comps, 0.0f);
  if (!a.contains("bufferView")) return out;
  const GltfElements s = gltf_elements(d.j, accessor, cs * comps);
  const auto buf = gltf_buffer(d, s.buffer);
  for (size_t i = 0; i < s.count; ++i)
    for (size_t c = 0; c < comps; ++c) {
      const uint8_t* q = buf.data() + s.offset + i * s.stride + c * cs;
      float f = 0;
      if (type == 5126) {
        std::memcpy(&f, q, 4);
      } else if (type == 5125) {
        uint32_t u;
        std::memcpy(&u, q, 4);
        f = static_cast<float>(u);
      } else if (type == 5123) {
        uint16_t u;
        std::memcpy(&u, q, 2);
        f = normalized ? static_cast<float>(u) / 65535.0f : static_cast<float>(u);
      } else if (type == 5122) {
        int16_t u;
        std::memcpy(&u, q, 2);
        f = normalized ? std::max(static_cast<float>(u) / 32767.0f, -1.0f) : static_cast<float>(u);
      } else if (type == 5121) {
        f = normalized ? static_cast<float>(*q) / 255.0f : static_cast<float>(*q);
      } else {
        const auto v = static_cast<int8_t>(*q);
        f = normalized ? std::max(static_cast<float>(v) / 127.0f, -1.0f) : static_cast<float>(v);
      }
      out[i * comps + c] = f;
    }
  return out;
}

// Glb/gltf samples of ../shared/gltf (not Draco, not quantized) with triangles.
std::vector<fs::path> plain_samples() {
  std::vector<fs::path> out;
  for (const fs::path& f : shared_files("gltf", {".gltf", ".glb"})) {
    const std::string s = f.string();
    if (s.find("Draco") != std::string::npos || s.find("Quantized") != std::string::npos ||
        s.find("Meshopt") != std::string::npos)
      continue;
    out.push_back(f);
  }
  return out;
}

TEST(SurfaceAttributes, SharedSamplesMatchTheAccessors) {
  const std::vector<fs::path> files = plain_samples();
  if (files.empty()) GTEST_SKIP() << "no shared glTF samples under " << shared_dir();
  size_t checked = 0, channels_seen = 0;
  for (const fs::path& f : files) {
    SCOPED_TRACE(f.string());
    auto file = MeshFile::load(f);
    if (!file) continue;  // refused files are tested elsewhere
    auto attrs = file->surface_attributes();
    ASSERT_TRUE(attrs) << attrs.error().message;
    const size_t tris = file->mesh().triangle_count();
    for (const AttributeChannel& c : attrs->channels) {
      EXPECT_EQ(c.values.size(), 3 * tris * c.components) << c.name;
      EXPECT_NE(c.name, "POSITION");
      EXPECT_EQ(c.name.rfind("JOINTS_", 0), std::string::npos);
    }
    if (!attrs->materials.empty()) {
      EXPECT_EQ(attrs->materials.size(), tris);
    }
    // Independent check: for plain TRIANGLES primitives, in mesh/primitive order, every corner's
    // value is the accessor's element of its index.
    const GltfDoc d = read_gltf_doc(f);
    size_t t = 0;
    bool in_order = true;
    for (const auto& m : d.j.value("meshes", json::array())) {
      for (const auto& p : m["primitives"]) {
        const int mode = p.value("mode", 4);
        if (!p["attributes"].contains("POSITION") || mode < 4) continue;
        if (mode != 4 || p.contains("extensions")) {
          in_order = false;  // strips/fans: counted by the loader; stop comparing here
          break;
        }
        const size_t pos = p["attributes"]["POSITION"];
        std::vector<float> idx;
        if (p.contains("indices"))
          idx = any_floats(d, p["indices"].get<size_t>());
        else
          for (size_t i = 0; i < d.j["accessors"][pos]["count"].get<size_t>(); ++i)
            idx.push_back(static_cast<float>(i));
        const size_t n = idx.size() / 3;
        for (const auto& [name, acc] : p["attributes"].items()) {
          const AttributeChannel* c = attrs->find(name);
          if (name == "POSITION" || name.rfind("JOINTS_", 0) == 0 || name.rfind("WEIGHTS_", 0) == 0)
            continue;
          ASSERT_NE(c, nullptr) << name;
          ++channels_seen;
          const std::vector<float> v = any_floats(d, acc.get<size_t>());
          const size_t k = gltf_components(d.j, acc.get<size_t>());
          for (size_t i = 0; i < 3 * n; ++i)
            for (size_t q = 0; q < k; ++q) {
              ASSERT_EQ(c->values[(3 * t + i) * c->components + q],
                        v[static_cast<size_t>(idx[i]) * k + q])
                  << name << " corner " << i;
            }
          if (name.rfind("COLOR_", 0) == 0 && k == 3) {
            for (size_t i = 0; i < 3 * n; ++i) {
              ASSERT_EQ(c->values[(3 * t + i) * 4 + 3], 1.0f);  // VEC3 colour: alpha 1
            }
          }
        }
        if (!attrs->materials.empty()) {
          for (size_t i = 0; i < n; ++i) {
            ASSERT_EQ(attrs->materials[t + i], p.value("material", -1));
          }
        }
        t += n;
        ++checked;
      }
      if (!in_order) break;
    }
  }
  EXPECT_GT(checked, 5u);
  EXPECT_GT(channels_seen, 5u);
}

TEST(SurfaceAttributes, DuckHasNormalsUvsAndATexture) {
  const fs::path duck = shared_path("gltf/Duck/glTF-Binary/Duck.glb");
  if (duck.empty()) GTEST_SKIP() << "Duck.glb not under " << shared_dir();
  auto file = MeshFile::load(duck);
  ASSERT_TRUE(file) << file.error().message;
  auto attrs = file->surface_attributes();
  ASSERT_TRUE(attrs);
  ASSERT_NE(attrs->find("NORMAL"), nullptr);
  ASSERT_NE(attrs->find("TEXCOORD_0"), nullptr);
  auto mats = file->materials();
  ASSERT_TRUE(mats) << mats.error().message;
  ASSERT_EQ(mats->size(), 1u);
  EXPECT_EQ((*mats)[0].base_color_texcoord, 0);
  EXPECT_GT((*mats)[0].width, 0u);
  EXPECT_EQ((*mats)[0].rgba.size(), size_t{(*mats)[0].width} * (*mats)[0].height * 4);
  EXPECT_TRUE(file->check_static());
}

TEST(SurfaceAttributes, SkinnedAndMorphedAreNotStatic) {
  for (const char* rel : {"gltf/RiggedSimple", "gltf/AnimatedMorphCube"}) {
    const fs::path dir = shared_path(rel);
    if (dir.empty()) GTEST_SKIP() << rel << " not under " << shared_dir();
    for (const fs::path& f : fs::recursive_directory_iterator(dir)) {
      if (f.extension() != ".glb" && f.extension() != ".gltf") continue;
      auto file = MeshFile::load(f);
      if (!file) continue;
      auto r = file->check_static();
      ASSERT_FALSE(r) << f;
      EXPECT_EQ(r.status(), Status::kUnsupported);
      EXPECT_NE(r.error().message.find(f.string()), std::string::npos) << r.error().message;
      EXPECT_NE(r.error().message.find("bake"), std::string::npos) << r.error().message;
    }
  }
}

// ---- synthetic files -----------------------------------------------------------------------

std::vector<uint8_t> png_of(uint32_t w, uint32_t h, uint8_t seed) {
  std::vector<uint8_t> px(size_t{w} * h * 4);
  for (size_t i = 0; i < px.size(); ++i) px[i] = static_cast<uint8_t>(i * 7 + seed);
  std::vector<uint8_t> out;
  stbi_write_png_to_func(
      [](void* ctx, void* data, int size) {
        auto* o = static_cast<std::vector<uint8_t>*>(ctx);
        o->insert(o->end(), static_cast<uint8_t*>(data), static_cast<uint8_t*>(data) + size);
      },
      &out, static_cast<int>(w), static_cast<int>(h), 4, px.data(), static_cast<int>(w * 4));
  return out;
}

std::vector<uint8_t> pixels_of(uint32_t w, uint32_t h, uint8_t seed) {
  std::vector<uint8_t> px(size_t{w} * h * 4);
  for (size_t i = 0; i < px.size(); ++i) px[i] = static_cast<uint8_t>(i * 7 + seed);
  return px;
}

// A quad as two triangles in a strip with interleaved NORMAL + TEXCOORD_0 (normalized ushort),
// a second triangle primitive without TEXCOORD, a textured material (the PNG as a buffer view
// or a file beside the .gltf).
struct Textured {
  json j;
  std::vector<uint8_t> bin;
};

Textured textured_gltf(const std::vector<uint8_t>& png, bool image_file) {
  Textured t;
  auto add = [&](const void* p, size_t n) {
    while (t.bin.size() % 4) t.bin.push_back(0);
    const size_t at = t.bin.size();
    t.bin.insert(t.bin.end(), static_cast<const uint8_t*>(p), static_cast<const uint8_t*>(p) + n);
    return at;
  };
  const float pos[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0, 2, 0, 0};
  struct Vert {
    float n[3];
    uint16_t uv[2];
  };
  const Vert inter[] = {{{0, 0, 1}, {0, 65535}},
                        {{0, 0, 1}, {65535, 65535}},
                        {{0, 0, 1}, {0, 0}},
                        {{0, 0, 1}, {65535, 0}},
                        {{0, 0, 1}, {32768, 32768}}};
  const size_t p0 = add(pos, sizeof pos);
  const size_t i0 = add(inter, sizeof inter);
  const uint16_t strip[] = {0, 1, 2, 3};
  const uint16_t tri[] = {1, 4, 3};
  const size_t s0 = add(strip, sizeof strip);
  const size_t s1 = add(tri, sizeof tri);
  const size_t im = add(png.data(), png.size());
  json& j = t.j;
  j["asset"] = {{"version", "2.0"}};
  j["bufferViews"] = json::array({{{"buffer", 0}, {"byteOffset", p0}, {"byteLength", sizeof pos}},
                                  {{"buffer", 0},
                                   {"byteOffset", i0},
                                   {"byteLength", sizeof inter},
                                   {"byteStride", sizeof(Vert)}},
                                  {{"buffer", 0}, {"byteOffset", s0}, {"byteLength", sizeof strip}},
                                  {{"buffer", 0}, {"byteOffset", s1}, {"byteLength", sizeof tri}},
                                  {{"buffer", 0}, {"byteOffset", im}, {"byteLength", png.size()}}});
  j["accessors"] =
      json::array({{{"bufferView", 0},
                    {"componentType", 5126},
                    {"count", 5},
                    {"type", "VEC3"},
                    {"min", {0, 0, 0}},
                    {"max", {2, 1, 0}}},
                   {{"bufferView", 1}, {"componentType", 5126}, {"count", 5}, {"type", "VEC3"}},
                   {{"bufferView", 1},
                    {"byteOffset", 12},
                    {"componentType", 5123},
                    {"normalized", true},
                    {"count", 5},
                    {"type", "VEC2"}},
                   {{"bufferView", 2}, {"componentType", 5123}, {"count", 4}, {"type", "SCALAR"}},
                   {{"bufferView", 3}, {"componentType", 5123}, {"count", 3}, {"type", "SCALAR"}}});
  j["meshes"] =
      json::array({{{"primitives",
                     {{{"attributes", {{"POSITION", 0}, {"NORMAL", 1}, {"TEXCOORD_0", 2}}},
                       {"indices", 3},
                       {"mode", 5},
                       {"material", 0}},
                      {{"attributes", {{"POSITION", 0}}}, {"indices", 4}, {"material", 1}}}}}});
  j["materials"] = json::array(
      {{{"name", "skin"},
        {"pbrMetallicRoughness",
         {{"baseColorFactor", {1, 0.5, 0.25, 1}}, {"baseColorTexture", {{"index", 0}}}}}},
       {{"name", "plain"}, {"doubleSided", true}}});
  j["textures"] = json::array({{{"source", 0}, {"sampler", 0}}});
  j["samplers"] = json::array({{{"magFilter", 9729}}});
  if (image_file)
    j["images"] = json::array({{{"uri", "tex.png"}}});
  else
    j["images"] = json::array({{{"bufferView", 4}, {"mimeType", "image/png"}}});
  j["nodes"] = json::array({{{"mesh", 0}, {"translation", {10, 0, 0}}, {"name", "quad"}}});
  j["scenes"] = json::array({{{"nodes", {0}}}});
  j["scene"] = 0;
  return t;
}

void write_glb(const fs::path& path, const Textured& t) {
  json j = t.j;
  std::vector<uint8_t> bin = t.bin;
  while (bin.size() % 4) bin.push_back(0);
  j["buffers"] = json::array({{{"byteLength", bin.size()}}});
  std::string text = j.dump();
  while (text.size() % 4) text += ' ';
  std::vector<uint8_t> out;
  auto u32 = [&](uint32_t v) {
    for (int k = 0; k < 4; ++k) out.push_back(static_cast<uint8_t>(v >> (8 * k)));
  };
  u32(0x46546C67);
  u32(2);
  u32(static_cast<uint32_t>(12 + 8 + text.size() + 8 + bin.size()));
  u32(static_cast<uint32_t>(text.size()));
  u32(0x4E4F534A);
  out.insert(out.end(), text.begin(), text.end());
  u32(static_cast<uint32_t>(bin.size()));
  u32(0x004E4942);
  out.insert(out.end(), bin.begin(), bin.end());
  write_text(path, {reinterpret_cast<const char*>(out.data()), out.size()});
}

void write_gltf(const fs::path& path, const Textured& t) {
  json j = t.j;
  write_text(path.parent_path() / "quad.bin",
             {reinterpret_cast<const char*>(t.bin.data()), t.bin.size()});
  j["buffers"] = json::array({{{"byteLength", t.bin.size()}, {"uri", "quad.bin"}}});
  write_text(path, j.dump());
}

TEST(SurfaceAttributes, StripInterleavedNormalizedAndDefaults) {
  TempDir dir;
  const std::vector<uint8_t> png = png_of(4, 2, 3);
  const fs::path glb = dir.path() / "quad.glb";
  write_glb(glb, textured_gltf(png, false));
  auto file = MeshFile::load(glb);
  ASSERT_TRUE(file) << file.error().message;
  ASSERT_EQ(file->mesh().triangle_count(), 3u);
  auto a = file->surface_attributes();
  ASSERT_TRUE(a) << a.error().message;
  const AttributeChannel* uv = a->find("TEXCOORD_0");
  const AttributeChannel* n = a->find("NORMAL");
  ASSERT_NE(uv, nullptr);
  ASSERT_NE(n, nullptr);
  EXPECT_EQ(uv->components, 2u);
  // Strip triangle 0: elements 0 1 2; triangle 1 (odd): 1 3 2 (the loader's winding).
  const float expect_uv[] = {0, 1, 1, 1, 0, 0, 1, 1, 1, 0, 0, 0};
  for (size_t i = 0; i < 12; ++i) EXPECT_EQ(uv->values[i], expect_uv[i]) << i;
  EXPECT_EQ(file->mesh().triangles[3], 1u);
  EXPECT_EQ(file->mesh().triangles[4], 3u);
  // The third triangle's primitive has no TEXCOORD_0 / NORMAL: (0, 0) and its face normal.
  for (size_t i = 12; i < 18; ++i) EXPECT_EQ(uv->values[i], 0.0f);
  for (size_t corner = 6; corner < 9; ++corner) {
    EXPECT_FLOAT_EQ(n->values[corner * 3 + 2], 1.0f);  // (1,0,0) (2,0,0) (1,1,0): +z
  }
  ASSERT_EQ(a->materials.size(), 3u);
  EXPECT_EQ(a->materials[0], 0);
  EXPECT_EQ(a->materials[2], 1);

  auto mats = file->materials();
  ASSERT_TRUE(mats) << mats.error().message;
  ASSERT_EQ(mats->size(), 2u);
  EXPECT_EQ((*mats)[0].name, "skin");
  EXPECT_EQ((*mats)[0].base_color[1], 0.5f);
  EXPECT_EQ((*mats)[0].base_color_texcoord, 0);
  ASSERT_EQ((*mats)[0].width, 4u);
  ASSERT_EQ((*mats)[0].height, 2u);
  EXPECT_EQ((*mats)[0].rgba, pixels_of(4, 2, 3));
  EXPECT_EQ((*mats)[1].base_color_texcoord, -1);
  EXPECT_TRUE((*mats)[1].double_sided);
}

TEST(SurfaceAttributes, ImageFileBesideTheGltfAndOutsideRefused) {
  TempDir dir;
  const std::vector<uint8_t> png = png_of(3, 3, 9);
  fs::create_directories(dir.path() / "in");
  write_text(dir.path() / "in" / "tex.png",
             {reinterpret_cast<const char*>(png.data()), png.size()});
  const fs::path gltf = dir.path() / "in" / "quad.gltf";
  write_gltf(gltf, textured_gltf(png, true));
  auto file = MeshFile::load(gltf);
  ASSERT_TRUE(file) << file.error().message;
  auto mats = file->materials();
  ASSERT_TRUE(mats);
  EXPECT_EQ((*mats)[0].width, 3u);
  EXPECT_EQ((*mats)[0].rgba, pixels_of(3, 3, 9));
  // An image outside the folder is not read (the factor stays).
  Textured t = textured_gltf(png, true);
  t.j["images"][0]["uri"] = "../tex.png";
  write_text(dir.path() / "tex.png", {reinterpret_cast<const char*>(png.data()), png.size()});
  write_gltf(gltf, t);
  auto outside = MeshFile::load(gltf);
  ASSERT_TRUE(outside) << outside.error().message;
  auto m2 = outside->materials();
  ASSERT_TRUE(m2);
  EXPECT_EQ((*m2)[0].width, 0u);
  EXPECT_EQ((*m2)[0].base_color[2], 0.25f);
}

TEST(SurfaceAttributes, ObjVtVnUsemtlAndMtl) {
  TempDir dir;
  const std::vector<uint8_t> png = png_of(2, 2, 1);
  write_text(dir.path() / "wood.png", {reinterpret_cast<const char*>(png.data()), png.size()});
  write_text(
      dir.path() / "box.mtl",
      "newmtl wood\nKd 0.5 0.25 1\nd 0.75\nmap_Kd -s 1 1 1 wood.png\nnewmtl red\nKd 1 0 0\n");
  write_text(dir.path() / "box.obj",
             "mtllib box.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
             "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n"
             "usemtl wood\nf 1/1/1 2/2/1 3/3/1 4/4/1\nusemtl missing\nf 1 3 2\n"
             "usemtl red\nf -4/-4 -2/-2 -3/-3\n");
  auto file = MeshFile::load(dir.path() / "box.obj");
  ASSERT_TRUE(file) << file.error().message;
  ASSERT_EQ(file->mesh().triangle_count(), 4u);
  auto a = file->surface_attributes();
  ASSERT_TRUE(a) << a.error().message;
  const AttributeChannel* uv = a->find("TEXCOORD_0");
  const AttributeChannel* n = a->find("NORMAL");
  ASSERT_NE(uv, nullptr);
  ASSERT_NE(n, nullptr);
  // Fan 1 2 3 / 1 3 4; v is flipped to glTF's 1 - v.
  const float expect[] = {0, 1, 1, 1, 1, 0, 0, 1, 1, 0, 0, 0};
  for (size_t i = 0; i < 12; ++i) EXPECT_EQ(uv->values[i], expect[i]) << i;
  EXPECT_EQ(n->values[2], 1.0f);
  // Triangle 2 (f 1 3 2) has no vt/vn: (0, 0) and its face normal (clockwise here: -z).
  EXPECT_EQ(uv->values[12], 0.0f);
  EXPECT_FLOAT_EQ(n->values[6 * 3 + 2], -1.0f);
  // Triangle 3 uses negative indices: vt 1 3 2.
  EXPECT_EQ(uv->values[18], 0.0f);
  EXPECT_EQ(uv->values[19], 1.0f);
  EXPECT_EQ(uv->values[20], 1.0f);
  EXPECT_EQ(uv->values[21], 0.0f);
  ASSERT_EQ(a->materials.size(), 4u);
  auto mats = file->materials();
  ASSERT_TRUE(mats);
  ASSERT_EQ(mats->size(), 3u);  // wood, red (the MTL's order), then missing
  EXPECT_EQ((*mats)[0].name, "wood");
  EXPECT_EQ((*mats)[1].name, "red");
  EXPECT_EQ((*mats)[2].name, "missing");
  EXPECT_EQ(a->materials[0], 0);
  EXPECT_EQ(a->materials[2], 2);
  EXPECT_EQ(a->materials[3], 1);
  EXPECT_EQ((*mats)[0].base_color[1], 0.25f);
  EXPECT_EQ((*mats)[0].base_color[3], 0.75f);
  EXPECT_EQ((*mats)[0].base_color_texcoord, 0);
  EXPECT_EQ((*mats)[0].rgba, pixels_of(2, 2, 1));
  EXPECT_EQ((*mats)[1].base_color_texcoord, -1);
}

TEST(SurfaceAttributes, SpotObjUvs) {
  const fs::path spot = shared_path("meshes/spot.obj");
  if (spot.empty()) GTEST_SKIP() << "meshes/spot.obj not under " << shared_dir();
  auto file = MeshFile::load(spot);
  ASSERT_TRUE(file);
  auto a = file->surface_attributes();
  ASSERT_TRUE(a) << a.error().message;
  const AttributeChannel* uv = a->find("TEXCOORD_0");
  ASSERT_NE(uv, nullptr);
  EXPECT_EQ(uv->element_count(), 3 * file->mesh().triangle_count());
  // Independently: spot's faces are triangles "f v/vt v/vt v/vt".
  std::ifstream in(spot);
  std::string line;
  std::vector<float> vt;
  size_t corner = 0;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "vt") {
      float u = 0, v = 0;
      ls >> u >> v;
      vt.push_back(u);
      vt.push_back(1.0f - v);
    } else if (key == "f") {
      std::string ref;
      while (ls >> ref) {
        const size_t k = std::stoul(ref.substr(ref.find('/') + 1)) - 1;
        ASSERT_EQ(uv->values[2 * corner], vt[2 * k]);
        ASSERT_EQ(uv->values[2 * corner + 1], vt[2 * k + 1]);
        ++corner;
      }
    }
  }
  EXPECT_EQ(corner, uv->element_count());
}

}  // namespace
