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

#include <cstdio>
#include <iostream>
#include <set>

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace meshbits;
using namespace meshbits::testing;

namespace {

std::string slurp_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream o;
  o << in.rdbuf();
  return o.str();
}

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

// ---- write_fragments() -----------------------------------------------------------------------

struct Validation {
  bool ran = false;
  int errors = 0;
  std::string report;
};

Validation validate(const fs::path& file) {
  Validation v;
  const fs::path script = MESHBITS_GLTF_VALIDATOR;
  if (!fs::exists(script.parent_path() / "node_modules" / "gltf-validator")) return v;
  const std::string cmd = "node '" + script.string() + "' '" + file.string() + "' 2>/dev/null";
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return v;
  char buf[4096];
  while (size_t n = std::fread(buf, 1, sizeof buf, p)) v.report.append(buf, n);
  if (::pclose(p) != 0) return v;
  const json j = json::parse(v.report, nullptr, false);
  if (j.is_discarded()) return v;
  v.ran = true;
  v.errors = j["errors"].get<int>();
  return v;
}

#define EXPECT_VALID(path)                                                              \
  do {                                                                                  \
    const Validation v_ = validate(path);                                               \
    if (!v_.ran) {                                                                      \
      if (std::getenv("CI")) ADD_FAILURE() << "glTF validator required in CI";          \
      std::cerr << "glTF validator unavailable (npm ci in tests/validator): skipped\n"; \
    } else {                                                                            \
      EXPECT_EQ(v_.errors, 0) << path << ": " << v_.report;                             \
    }                                                                                   \
  } while (0)

// Two hand-made fragments of the textured quad: attributes per vertex, materials per triangle.
std::vector<FragmentMesh> quad_fragments() {
  std::vector<FragmentMesh> out(2);
  for (size_t f = 0; f < 2; ++f) {
    FragmentMesh& fm = out[f];
    fm.name = "fragment_00" + std::to_string(f);
    const float x = static_cast<float>(f);
    fm.positions = {x, 0, 0, x + 1, 0, 0, x, 1, 0, x, 0, 1};
    fm.triangles = {0, 1, 2, 0, 2, 3, 0, 3, 1};
    fm.interior = {0, 1, 0};
    fm.materials = {0, kInteriorMaterial, 1};
    fm.offset = {0, 0, f == 1 ? 0.5f : 0.0f};
    fm.attributes = {{"NORMAL", 3, {0, 0, 1, 0, 0, 2, 0, 0, 1, 1, 0, 0}},
                     {"TEXCOORD_0", 2, {0, 0, 1, 0, 0, 1, 0.5f, 0.25f}},
                     {"COLOR_0", 3, {1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1}},
                     {"AO", 1, {1, 0.5f, 0.25f, 0}}};
  }
  return out;
}

TEST(WriteFragments, GlbAndGltfCarryAttributesMaterialsTextureAndTransform) {
  TempDir dir;
  const std::vector<uint8_t> png = png_of(4, 2, 3);
  const fs::path src = dir.path() / "quad.glb";
  write_glb(src, textured_gltf(png, false));
  auto file = MeshFile::load(src);
  ASSERT_TRUE(file) << file.error().message;
  for (const char* name : {"pieces.glb", "pieces.gltf"}) {
    SCOPED_TRACE(name);
    const fs::path out = dir.path() / name;
    auto w = write_fragments(*file, out, quad_fragments());
    ASSERT_TRUE(w) << w.error().message;
    EXPECT_VALID(out);
    const GltfDoc d = read_gltf_doc(out);
    const json& j = d.j;
    // The parent node carries the source's node transform; the fragments are its children.
    ASSERT_EQ(j["scenes"][0]["nodes"], json::array({0}));
    const json& parent = j["nodes"][0];
    EXPECT_EQ(parent["name"], "quad");
    ASSERT_TRUE(parent.contains("matrix"));
    EXPECT_EQ(parent["matrix"][12].get<double>(), 10.0);
    ASSERT_EQ(parent["children"].size(), 2u);
    EXPECT_EQ(j["nodes"][2]["translation"][2].get<double>(), 0.5);
    // Materials: the source's two, then "interior"; the texture and its image copied.
    ASSERT_EQ(j["materials"].size(), 3u);
    EXPECT_EQ(j["materials"][0]["name"], "skin");
    EXPECT_EQ(j["materials"][2]["name"], "interior");
    EXPECT_EQ(j["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["index"], 0);
    EXPECT_EQ(j["textures"][0]["source"], 0);
    EXPECT_EQ(j["samplers"][0]["magFilter"], 9729);
    ASSERT_EQ(j["images"].size(), 1u);
    // Read back through the library: the image decodes to the same pixels.
    auto back = MeshFile::load(out);
    ASSERT_TRUE(back) << back.error().message;
    auto mats = back->materials();
    ASSERT_TRUE(mats);
    EXPECT_EQ((*mats)[0].rgba, pixels_of(4, 2, 3));
    // One primitive per material, every channel as a float accessor.
    const json& prims = j["meshes"][0]["primitives"];
    ASSERT_EQ(prims.size(), 3u);
    std::set<int> used;
    for (const json& p : prims) used.insert(p["material"].get<int>());
    EXPECT_EQ(used, (std::set<int>{0, 1, 2}));
    const json& at = prims[0]["attributes"];
    for (const char* sem : {"POSITION", "NORMAL", "TEXCOORD_0", "COLOR_0", "_AO"})
      EXPECT_TRUE(at.contains(sem)) << sem;
    const std::vector<float> uv = gltf_floats(d, at["TEXCOORD_0"].get<size_t>(), 2);
    EXPECT_EQ(uv, (std::vector<float>{0, 0, 1, 0, 0, 1, 0.5f, 0.25f}));
    const std::vector<float> n = gltf_floats(d, at["NORMAL"].get<size_t>(), 3);
    EXPECT_EQ(n[5], 1.0f);  // (0, 0, 2) renormalised
    auto attrs = back->surface_attributes();
    ASSERT_TRUE(attrs);
    ASSERT_NE(attrs->find("_AO"), nullptr);
    EXPECT_EQ(attrs->materials.size(), back->mesh().triangle_count());
  }
  // A source material of the interior name is used for the cut faces.
  FragmentWriteOptions named;
  named.interior_material = "plain";
  const fs::path out2 = dir.path() / "named.glb";
  ASSERT_TRUE(write_fragments(*file, out2, quad_fragments(), named));
  EXPECT_EQ(read_gltf_doc(out2).j["materials"].size(), 2u);
  EXPECT_VALID(out2);
}

TEST(WriteFragments, RefusesExistingOutputsAndInputs) {
  TempDir dir;
  const fs::path src = dir.path() / "quad.glb";
  write_glb(src, textured_gltf(png_of(2, 2, 0), false));
  auto file = MeshFile::load(src);
  ASSERT_TRUE(file);
  FragmentWriteOptions keep;
  keep.write.replace_existing = false;
  auto over = write_fragments(*file, src, quad_fragments(), keep);
  ASSERT_FALSE(over);
  EXPECT_EQ(over.status(), Status::kInvalidArgument);
  EXPECT_FALSE(write_fragments(*file, src, quad_fragments()));  // the source, even if replacing
  write_text(dir.path() / "taken.obj", "keep me");
  ASSERT_FALSE(write_fragments(*file, dir.path() / "taken.obj", quad_fragments(), keep));
  EXPECT_EQ(slurp_text(dir.path() / "taken.obj"), "keep me");
  EXPECT_FALSE(fs::exists(dir.path() / "taken.mtl"));
  // A sidecar that exists is never replaced by a first write: nothing is written.
  write_text(dir.path() / "side.mtl", "mine");
  ASSERT_FALSE(write_fragments(*file, dir.path() / "side.obj", quad_fragments()));
  EXPECT_FALSE(fs::exists(dir.path() / "side.obj"));
  EXPECT_EQ(slurp_text(dir.path() / "side.mtl"), "mine");
  // Bad fragments.
  std::vector<FragmentMesh> bad = quad_fragments();
  bad[0].attributes[1].values.pop_back();
  EXPECT_EQ(write_fragments(*file, dir.path() / "bad.glb", bad).status(), Status::kInvalidArgument);
  bad = quad_fragments();
  bad[0].materials[0] = 7;
  EXPECT_EQ(write_fragments(*file, dir.path() / "bad.glb", bad).status(), Status::kInvalidArgument);
  EXPECT_FALSE(fs::exists(dir.path() / "bad.glb"));
}

// An OBJ source's MTL file is one of its inputs: an output whose sidecar .mtl would land on it is
// refused even when replacing the output is allowed (the re-run rule), and nothing changes.
TEST(WriteFragments, ObjSourceMtlIsNeverReplaced) {
  TempDir dir;
  const fs::path src = dir.path() / "a.obj", mtl = dir.path() / "b.mtl";
  const std::string mtl_text = "newmtl skin\nKd 1 0 0\n\nnewmtl bone\nKd 0 1 0\n";
  {
    std::ofstream o(mtl);
    o << mtl_text;
    std::ofstream m(src);
    m << "mtllib b.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nusemtl skin\nf 1 2 3\n"
         "usemtl bone\nf 2 4 3\n";
  }
  auto file = MeshFile::load(src);
  ASSERT_TRUE(file) << file.error().message;
  const fs::path out = dir.path() / "b.obj";  // its sidecar is b.mtl, the source's
  {
    std::ofstream o(out);
    o << "old\n";
  }
  auto w = write_fragments(*file, out, quad_fragments());
  ASSERT_FALSE(w);
  EXPECT_NE(w.error().message.find("b.mtl"), std::string::npos) << w.error().message;
  EXPECT_EQ(slurp_text(mtl), mtl_text);
  EXPECT_EQ(slurp_text(out), "old\n");
}

TEST(WriteFragments, ObjAndMtlParseBack) {
  TempDir dir;
  const fs::path src = dir.path() / "quad.glb";
  write_glb(src, textured_gltf(png_of(4, 2, 3), false));
  auto file = MeshFile::load(src);
  ASSERT_TRUE(file);
  const fs::path out = dir.path() / "pieces.obj";
  const std::vector<FragmentMesh> frags = quad_fragments();
  auto w = write_fragments(*file, out, frags);
  ASSERT_TRUE(w) << w.error().message;
  ASSERT_TRUE(fs::exists(dir.path() / "pieces.mtl"));
  ASSERT_TRUE(fs::exists(dir.path() / "pieces_0.png"));  // the GLB's embedded image
  std::map<std::string, size_t> count;
  std::ifstream in(out);
  std::string line;
  while (std::getline(in, line)) ++count[line.substr(0, line.find(' '))];
  EXPECT_EQ(count["o"], 2u);
  EXPECT_EQ(count["v"], 8u);
  EXPECT_EQ(count["vt"], 8u);
  EXPECT_EQ(count["vn"], 4u);  // each distinct normal once per object: (0, 0, 1) and (1, 0, 0)
  EXPECT_EQ(count["f"], 6u);
  EXPECT_EQ(count["usemtl"], 6u);
  const std::string mtl = slurp_text(dir.path() / "pieces.mtl");
  EXPECT_NE(mtl.find("newmtl skin"), std::string::npos);
  EXPECT_NE(mtl.find("map_Kd pieces_0.png"), std::string::npos);
  EXPECT_NE(mtl.find("newmtl interior"), std::string::npos);
  // Read back with the library: the same triangles, UVs, normals, materials and texture.
  auto back = MeshFile::load(out);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->mesh().triangle_count(), 6u);
  EXPECT_EQ(back->mesh().instances.size(), 2u);
  auto a = back->surface_attributes();
  ASSERT_TRUE(a) << a.error().message;
  const AttributeChannel* uv = a->find("TEXCOORD_0");
  ASSERT_NE(uv, nullptr);
  // Faces are grouped by material: skin (triangle 0), plain (2), then interior (1).
  const size_t order[3] = {0, 2, 1};
  for (size_t t = 0; t < 3; ++t)
    for (size_t k = 0; k < 3; ++k) {
      const uint32_t v = frags[0].triangles[3 * order[t] + k];
      EXPECT_FLOAT_EQ(uv->values[(3 * t + k) * 2], frags[0].attributes[1].values[2 * v]);
      EXPECT_FLOAT_EQ(uv->values[(3 * t + k) * 2 + 1], frags[0].attributes[1].values[2 * v + 1]);
    }
  auto mats = back->materials();
  ASSERT_TRUE(mats);
  ASSERT_EQ(mats->size(), 3u);
  EXPECT_EQ((*mats)[a->materials[0]].name, "skin");
  EXPECT_EQ((*mats)[a->materials[1]].name, "plain");
  EXPECT_EQ((*mats)[a->materials[2]].name, "interior");
  EXPECT_EQ((*mats)[a->materials[0]].rgba, pixels_of(4, 2, 3));
  // The same output again replaces its own files.
  EXPECT_TRUE(write_fragments(*file, out, frags));
}

TEST(WriteFragments, ObjSourceTextureIsReferenced) {
  TempDir dir;
  const std::vector<uint8_t> png = png_of(2, 2, 1);
  fs::create_directories(dir.path() / "in");
  write_text(dir.path() / "in" / "wood.png",
             {reinterpret_cast<const char*>(png.data()), png.size()});
  write_text(dir.path() / "in" / "box.mtl", "newmtl wood\nKd 1 1 1\nmap_Kd wood.png\n");
  write_text(dir.path() / "in" / "box.obj",
             "mtllib box.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nusemtl wood\n"
             "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n");
  auto file = MeshFile::load(dir.path() / "in" / "box.obj");
  ASSERT_TRUE(file);
  std::vector<FragmentMesh> frags = quad_fragments();
  for (FragmentMesh& fm : frags) fm.materials = {0, kInteriorMaterial, 0};
  fs::create_directories(dir.path() / "out");
  ASSERT_TRUE(write_fragments(*file, dir.path() / "out" / "p.obj", frags));
  EXPECT_NE(slurp_text(dir.path() / "out" / "p.mtl").find("map_Kd ../in/wood.png"),
            std::string::npos);
  const fs::path glb = dir.path() / "out" / "p.glb";
  ASSERT_TRUE(write_fragments(*file, glb, frags));
  EXPECT_VALID(glb);
  auto back = MeshFile::load(glb);
  ASSERT_TRUE(back);
  auto mats = back->materials();
  ASSERT_TRUE(mats);
  EXPECT_EQ((*mats)[0].rgba, pixels_of(2, 2, 1));
}

TEST(SurfaceAttributes, BadAttributeDataIsAnErrorNotACrash) {
  TempDir dir;
  // A TEXCOORD_0 accessor with fewer elements than the indices need: kParseError naming it.
  Textured t = textured_gltf(png_of(2, 2, 0), false);
  t.j["accessors"][2]["count"] = 2;
  const fs::path short_uv = dir.path() / "short.glb";
  write_glb(short_uv, t);
  auto file = MeshFile::load(short_uv);
  ASSERT_TRUE(file) << file.error().message;
  auto a = file->surface_attributes();
  ASSERT_FALSE(a);
  EXPECT_EQ(a.status(), Status::kParseError);
  EXPECT_NE(a.error().message.find("TEXCOORD_0"), std::string::npos) << a.error().message;
  // Random byte changes of a textured GLB: whatever loads is read and written without a crash
  // (the ASan build runs this).
  const fs::path good = dir.path() / "good.glb";
  write_glb(good, textured_gltf(png_of(4, 4, 5), false));
  const std::string bytes = slurp_text(good);
  uint64_t state = 12345;
  auto next = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<size_t>(state >> 33);
  };
  size_t loaded = 0;
  for (int round = 0; round < 300; ++round) {
    std::string b = bytes;
    for (int k = 0; k < 1 + round % 4; ++k) b[next() % b.size()] = static_cast<char>(next());
    auto f = MeshFile::load_memory(std::vector<uint8_t>(b.begin(), b.end()), FileFormat::kGlb, {});
    if (!f) continue;
    ++loaded;
    (void)f->surface_attributes();
    (void)f->materials();
    (void)f->check_static();
    (void)write_fragments(*f, dir.path() / "g.glb", quad_fragments());
  }
  EXPECT_GT(loaded, 20u);
}

TEST(SurfaceAttributes, SparseAttributeSubstitutionsApply) {
  TempDir dir;
  Textured t = textured_gltf(png_of(2, 2, 0), false);
  // TEXCOORD_0 element 3 replaced by (0, 1) through a sparse substitution.
  while (t.bin.size() % 4) t.bin.push_back(0);
  const size_t at = t.bin.size();
  const uint16_t sparse[] = {3, 0, 0, 65535};  // index 3 (padded to 4 bytes), then the value
  t.bin.insert(t.bin.end(), reinterpret_cast<const uint8_t*>(sparse),
               reinterpret_cast<const uint8_t*>(sparse) + sizeof sparse);
  t.j["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", at}, {"byteLength", 2}});
  t.j["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", at + 4}, {"byteLength", 4}});
  t.j["accessors"][2]["sparse"] = {{"count", 1},
                                   {"indices", {{"bufferView", 5}, {"componentType", 5123}}},
                                   {"values", {{"bufferView", 6}}}};
  const fs::path glb = dir.path() / "sparse.glb";
  write_glb(glb, t);
  auto file = MeshFile::load(glb);
  ASSERT_TRUE(file) << file.error().message;
  auto a = file->surface_attributes();
  ASSERT_TRUE(a) << a.error().message;
  const AttributeChannel* uv = a->find("TEXCOORD_0");
  ASSERT_NE(uv, nullptr);
  // Strip triangle 1 is elements (1, 3, 2): its second corner is the substituted element.
  EXPECT_EQ(uv->values[8], 0.0f);
  EXPECT_EQ(uv->values[9], 1.0f);
  EXPECT_EQ(uv->values[6], 1.0f);  // element 1 unchanged
}

}  // namespace
