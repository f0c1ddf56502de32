// meshbits: write_fragments(): the fragments of a source mesh file as GLB / glTF (the source's
// materials, textures, samplers and images copied, the node transform kept) or as OBJ + MTL.
// include/meshbits/io/mesh_file.hpp documents the output; docs/io.md "Fragments" shows it.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string_view>
#include <unordered_map>

#include "gltf_internal.hpp"
#include "surface_internal.hpp"

namespace meshbits::detail {
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

constexpr const char* kWho = "write_fragments: ";

Error invalid(const fs::path& out, const std::string& what) {
  return {Status::kInvalidArgument, file_prefix(out) + kWho + what};
}

// ---- checks ----------------------------------------------------------------------------------

Result<void> check_fragments(const fs::path& out, const std::vector<FragmentMesh>& fragments,
                             size_t source_materials) {
  for (size_t f = 0; f < fragments.size(); ++f) {
    const FragmentMesh& fm = fragments[f];
    const std::string at = "fragment " + std::to_string(f) + ": ";
    if (fm.positions.size() % 3 != 0)
      return invalid(out, at + "positions size is not a multiple of 3");
    if (fm.triangles.size() % 3 != 0)
      return invalid(out, at + "triangles size is not a multiple of 3");
    const size_t nv = fm.vertex_count(), nt = fm.triangle_count();
    if (fm.interior.size() != nt && !(fm.interior.empty() && fm.materials.size() == nt))
      return invalid(out, at + "interior needs one flag per triangle");
    if (!fm.materials.empty() && fm.materials.size() != nt)
      return invalid(out, at + "materials needs one entry per triangle (or none)");
    for (int32_t m : fm.materials)
      if (m != kNoMaterial && m != kInteriorMaterial &&
          (m < 0 || static_cast<size_t>(m) >= source_materials))
        return invalid(out, at + "material " + std::to_string(m) +
                                (source_materials == 0
                                     ? std::string(" is not kNoMaterial or kInteriorMaterial (the "
                                                   "source has no materials)")
                                     : " is not one of the source's " +
                                           std::to_string(source_materials)));
    for (float x : fm.positions)
      if (!std::isfinite(x)) return invalid(out, at + "non-finite position");
    for (float x : fm.offset)
      if (!std::isfinite(x)) return invalid(out, at + "non-finite offset");
    for (uint32_t i : fm.triangles)
      if (i >= nv) return invalid(out, at + "vertex index " + std::to_string(i) + " out of range");
    std::set<std::string> names;
    for (const AttributeChannel& c : fm.attributes) {
      if (c.components < 1 || c.components > 4)
        return invalid(out, at + "attribute '" + c.name + "' has " + std::to_string(c.components) +
                                " components (1 to 4)");
      if (c.values.size() != nv * c.components)
        return invalid(out, at + "attribute '" + c.name + "' has " +
                                std::to_string(c.values.size()) + " values, expected " +
                                std::to_string(nv * c.components));
      if (c.name.empty() || c.name == "POSITION" || !names.insert(c.name).second)
        return invalid(out, at + "attribute name '" + c.name + "' is empty, POSITION or repeated");
      for (float x : c.values)
        if (!std::isfinite(x)) return invalid(out, at + "attribute '" + c.name + "' is not finite");
    }
  }
  return {};
}

// Material of triangle t: a source index, kNoMaterial or kInteriorMaterial.
int32_t material_of(const FragmentMesh& fm, size_t t) {
  if (!fm.materials.empty()) return fm.materials[t];
  return fm.interior[t] != 0 ? kInteriorMaterial : kNoMaterial;
}

// The glTF semantic a channel is written under: NORMAL (3), TANGENT (4), TEXCOORD_n (2),
// COLOR_n (3 or 4) as they are; anything else as an application-specific "_NAME".
std::string semantic(const AttributeChannel& c) {
  auto numbered = [&](const char* prefix) {
    const size_t n = std::char_traits<char>::length(prefix);
    return c.name.size() > n && c.name.compare(0, n, prefix) == 0 &&
           c.name.find_first_not_of("0123456789", n) == std::string::npos;
  };
  if ((c.name == "NORMAL" && c.components == 3) || (c.name == "TANGENT" && c.components == 4) ||
      (numbered("TEXCOORD_") && c.components == 2) ||
      (numbered("COLOR_") && (c.components == 3 || c.components == 4)))
    return c.name;
  if (c.name[0] == '_') return c.name;
  return "_" + c.name;
}

// The values as written: NORMAL renormalised ((0, 0, 1) for a zero vector), TANGENT xyz
// renormalised ((1, 0, 0) for zero) and w = +-1, COLOR clamped to [0, 1].
std::vector<float> written_values(const AttributeChannel& c, const std::string& sem) {
  std::vector<float> v = c.values;
  const size_t k = c.components;
  if (sem == "NORMAL" || sem == "TANGENT") {
    for (size_t i = 0; i + k <= v.size(); i += k) {
      const double len = std::sqrt(double{v[i]} * v[i] + double{v[i + 1]} * v[i + 1] +
                                   double{v[i + 2]} * v[i + 2]);
      if (len > 0 && std::isfinite(len)) {
        for (size_t q = 0; q < 3; ++q) v[i + q] = static_cast<float>(v[i + q] / len);
      } else {
        v[i] = sem == "NORMAL" ? 0.0f : 1.0f;
        v[i + 1] = 0;
        v[i + 2] = sem == "NORMAL" ? 1.0f : 0.0f;
      }
      if (sem == "TANGENT") v[i + 3] = v[i + 3] < 0 ? -1.0f : 1.0f;
    }
  } else if (sem.rfind("COLOR_", 0) == 0) {
    for (float& x : v) x = std::clamp(x, 0.0f, 1.0f);
  }
  return v;
}

bool is_identity(const std::array<float, 16>& m) {
  for (size_t i = 0; i < 16; ++i)
    if (m[i] != (i % 5 == 0 ? 1.0f : 0.0f)) return false;
  return true;
}

std::span<const uint8_t> bytes_of(const std::string& s) {
  return {reinterpret_cast<const uint8_t*>(s.data()), s.size()};
}

// Every TEXCOORD set a material's texture bindings need ("...Texture": {"index", "texCoord"}).
void texcoords_needed(const json& j, std::set<int64_t>& sets) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      const std::string& key = it.key();
      if (key.size() > 7 && key.compare(key.size() - 7, 7, "Texture") == 0 && it->is_object() &&
          it->contains("index"))
        sets.insert(it->value("texCoord", int64_t{0}));
      texcoords_needed(*it, sets);
    }
  } else if (j.is_array()) {
    for (const json& e : j) texcoords_needed(e, sets);
  }
}

// ---- what the output copies from the source ---------------------------------------------------

struct SourceImage {
  std::vector<uint8_t> bytes;  // encoded (PNG / JPEG / ...), empty when only referenced
  std::string mime;
  fs::path file;  // the image file of the source, if it has one
};

// The source's material objects as glTF JSON (materials, textures, samplers, images without their
// uri/bufferView, extensions to declare) and the encoded image bytes.
struct SourceLook {
  json materials = json::array(), textures = json::array(), samplers = json::array(),
       images = json::array();
  std::vector<SourceImage> image_data;
  std::vector<std::string> extensions_used, extensions_required;
  std::vector<std::string> names;  // material names (for OBJ), unique
  std::vector<std::array<float, 4>> base_color;
  std::vector<int> base_texture_image;  // per material: image of the base colour texture, or -1
  std::vector<fs::path> source_files;   // other files the source reads (its MTL files)
};

bool keep_extension(const std::string& e) {
  return (e.rfind("KHR_materials_", 0) == 0 && e != "KHR_materials_variants") ||
         e.rfind("KHR_texture_", 0) == 0 || e.rfind("EXT_texture_", 0) == 0;
}

Result<SourceLook> gltf_look(const MeshFileState& s) {
  SourceLook look;
  const GltfState& g = *s.gltf;
  json doc;
  try {
    doc = json::parse(g.json_text());
  } catch (const std::exception& e) {
    return Error{Status::kParseError, file_prefix(s.path) + "JSON: " + e.what()};
  }
  for (const char* key : {"materials", "textures", "samplers", "images"})
    if (doc.contains(key) && doc[key].is_array())
      (key[0] == 'm'   ? look.materials
       : key[0] == 't' ? look.textures
       : key[1] == 'a' ? look.samplers
                       : look.images) = doc[key];
  for (const char* key : {"extensionsUsed", "extensionsRequired"})
    if (doc.contains(key) && doc[key].is_array())
      for (const json& e : doc[key])
        if (e.is_string() && keep_extension(e.get<std::string>()))
          (key[10] == 'U' ? look.extensions_used : look.extensions_required)
              .push_back(e.get<std::string>());
  for (size_t i = 0; i < look.images.size(); ++i) {
    json& im = look.images[i];
    SourceImage d;
    const std::string what = "image " + std::to_string(i);
    if (im.contains("bufferView") && im["bufferView"].is_number_unsigned()) {
      const size_t v = im["bufferView"].get<size_t>();
      const json& views = doc["bufferViews"];
      if (!views.is_array() || v >= views.size())
        return Error{Status::kParseError, file_prefix(s.path) + what + ": no such bufferView"};
      const json& bv = views[v];
      const size_t buffer = bv.value("buffer", size_t{0});
      const size_t off = bv.value("byteOffset", size_t{0}), len = bv.value("byteLength", size_t{0});
      if (buffer >= g.buffers.size())
        return Error{Status::kParseError, file_prefix(s.path) + what + ": no such buffer"};
      const std::span<const uint8_t> b = g.buffer_bytes(buffer);
      if (off > b.size() || len > b.size() - off)
        return Error{Status::kParseError, file_prefix(s.path) + what + ": view out of range"};
      d.bytes.assign(b.begin() + static_cast<ptrdiff_t>(off),
                     b.begin() + static_cast<ptrdiff_t>(off + len));
    } else if (im.contains("uri") && im["uri"].is_string()) {
      const std::string uri = im["uri"];
      auto bytes = read_uri_bytes(s, s.path, uri, what, &d.file);
      if (!bytes)
        return Error{bytes.status(), bytes.error().message +
                                         " (the fragments copy the source's "
                                         "images)"};
      d.bytes = std::move(*bytes);
    }
    d.mime = im.value("mimeType", std::string());
    if (d.mime.empty()) d.mime = image_mime_type(d.bytes);
    if (d.mime.empty()) d.mime = "image/png";
    im.erase("uri");
    im.erase("bufferView");
    look.image_data.push_back(std::move(d));
  }
  for (size_t i = 0; i < look.materials.size(); ++i) {
    const json& m = look.materials[i];
    look.names.push_back(m.is_object() && m.contains("name") && m["name"].is_string()
                             ? m["name"].get<std::string>()
                             : std::string());
    std::array<float, 4> c{1, 1, 1, 1};
    if (m.is_object() && m.contains("pbrMetallicRoughness") &&
        m["pbrMetallicRoughness"].is_object() &&
        m["pbrMetallicRoughness"].contains("baseColorFactor")) {
      const json& f = m["pbrMetallicRoughness"]["baseColorFactor"];
      for (size_t k = 0; k < 4 && f.is_array() && k < f.size(); ++k)
        if (f[k].is_number()) c[k] = f[k].get<float>();
    }
    look.base_color.push_back(c);
    int image = -1;
    if (m.contains("pbrMetallicRoughness") &&
        m["pbrMetallicRoughness"].contains("baseColorTexture")) {
      const size_t t = m["pbrMetallicRoughness"]["baseColorTexture"].value("index", size_t{0});
      if (t < look.textures.size()) image = look.textures[t].value("source", -1);
    }
    look.base_texture_image.push_back(image);
  }
  return look;
}

Result<SourceLook> obj_look(const MeshFileState& s) {
  SourceLook look;
  auto list = obj_material_list(s, &look.source_files);
  if (!list) return list.error();
  std::map<fs::path, size_t> image_of;
  for (const ObjMaterial& m : *list) {
    const MaterialInfo& info = m.info;
    json pbr = {{"baseColorFactor",
                 {info.base_color[0], info.base_color[1], info.base_color[2], info.base_color[3]}},
                {"metallicFactor", 0.0},
                {"roughnessFactor", 1.0}};
    int image = -1;
    if (!m.texture.empty()) {
      auto it = image_of.find(m.texture);
      if (it == image_of.end()) {
        auto bytes = read_file(m.texture);
        if (!bytes) return bytes.error();
        SourceImage d;
        d.mime = image_mime_type(*bytes);
        d.file = m.texture;
        if (!d.mime.empty()) {  // glTF images are PNG or JPEG
          d.bytes = std::move(*bytes);
          it = image_of.emplace(m.texture, look.image_data.size()).first;
          look.images.push_back(json::object());
          look.textures.push_back({{"source", look.image_data.size()}});
          look.image_data.push_back(std::move(d));
        }
      }
      if (it != image_of.end()) {
        image = static_cast<int>(it->second);
        pbr["baseColorTexture"] = {{"index", it->second}};
      }
    }
    json mat = {{"name", info.name}, {"pbrMetallicRoughness", pbr}};
    if (info.base_color[3] < 1) mat["alphaMode"] = "BLEND";
    look.materials.push_back(mat);
    look.names.push_back(info.name);
    look.base_color.push_back(info.base_color);
    look.base_texture_image.push_back(image);
  }
  return look;
}

// ---- glTF / GLB --------------------------------------------------------------------------------

json interior_material_json(const std::string& name) {
  return {{"name", name},
          {"pbrMetallicRoughness",
           {{"baseColorFactor", {0.8, 0.3, 0.2, 1.0}},
            {"metallicFactor", 0.0},
            {"roughnessFactor", 1.0}}}};
}

int interior_index(SourceLook& look, const std::string& name) {
  for (size_t i = 0; i < look.names.size(); ++i)
    if (look.names[i] == name) return static_cast<int>(i);
  return -1;
}

Result<void> write_gltf_fragments(const MeshFileState& s, const fs::path& out, FileFormat format,
                                  const std::vector<FragmentMesh>& fragments, SourceLook look,
                                  const FragmentWriteOptions& options,
                                  const std::vector<fs::path>& protect) {
  std::vector<uint8_t> bin;
  auto add_view = [&](const void* data, size_t n, int target) {
    pad4(bin);
    json v = {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", n}};
    if (target != 0) v["target"] = target;
    const size_t at = bin.size();
    bin.resize(at + n);
    if (n) std::memcpy(bin.data() + at, data, n);
    return v;
  };
  json doc;
  doc["asset"] = {{"version", "2.0"}, {"generator", "meshbits"}};
  doc["scene"] = 0;
  json materials = look.materials;
  const auto source_count = static_cast<int64_t>(materials.size());
  constexpr int64_t kLast = std::numeric_limits<int64_t>::max();  // primitive order keys
  int interior = interior_index(look, options.interior_material);
  bool interior_used = false;
  for (const FragmentMesh& fm : fragments)
    for (size_t t = 0; t < fm.triangle_count(); ++t)
      interior_used = interior_used || material_of(fm, t) == kInteriorMaterial;
  if (interior < 0 && interior_used) {
    interior = static_cast<int>(materials.size());
    materials.push_back(interior_material_json(options.interior_material));
  }
  // Per material: the TEXCOORD sets its textures need (a fragment lacking one gets (0, 0)).
  std::vector<std::set<int64_t>> needs(materials.size());
  for (size_t i = 0; i < materials.size(); ++i) texcoords_needed(materials[i], needs[i]);

  json views = json::array(), accessors = json::array(), meshes = json::array(),
       nodes = json::array();
  json images = look.images;
  for (size_t i = 0; i < look.image_data.size(); ++i) {
    const SourceImage& d = look.image_data[i];
    if (format == FileFormat::kGlb) {
      views.push_back(add_view(d.bytes.data(), d.bytes.size(), 0));
      images[i]["bufferView"] = views.size() - 1;
      images[i]["mimeType"] = d.mime;
    } else {
      images[i]["uri"] = "data:" + d.mime + ";base64," + base64_encode(d.bytes);
    }
  }

  json parent = {{"name", s.path.stem().string()}, {"children", json::array()}};
  if (!s.mesh.instances.empty() && !is_identity(s.mesh.instances[0].transform)) {
    json m = json::array();
    for (float x : s.mesh.instances[0].transform) m.push_back(double{x});
    parent["matrix"] = m;
  }
  nodes.push_back(parent);
  std::vector<uint32_t> part;
  for (const FragmentMesh& fm : fragments) {
    json node;
    if (!fm.name.empty()) node["name"] = fm.name;
    if (fm.offset[0] != 0 || fm.offset[1] != 0 || fm.offset[2] != 0)
      node["translation"] = {fm.offset[0], fm.offset[1], fm.offset[2]};
    const size_t nv = fm.vertex_count();
    if (nv > 0 && !fm.triangles.empty()) {
      float mn[3] = {fm.positions[0], fm.positions[1], fm.positions[2]};
      float mx[3] = {mn[0], mn[1], mn[2]};
      for (size_t v = 0; v < nv; ++v)
        for (size_t c = 0; c < 3; ++c) {
          mn[c] = std::min(mn[c], fm.positions[3 * v + c]);
          mx[c] = std::max(mx[c], fm.positions[3 * v + c]);
        }
      views.push_back(add_view(fm.positions.data(), fm.positions.size() * 4, 34962));
      accessors.push_back({{"bufferView", views.size() - 1},
                           {"componentType", kComponentFloat},
                           {"count", nv},
                           {"type", "VEC3"},
                           {"min", {double{mn[0]}, double{mn[1]}, double{mn[2]}}},
                           {"max", {double{mx[0]}, double{mx[1]}, double{mx[2]}}}});
      json attributes = {{"POSITION", accessors.size() - 1}};
      static constexpr const char* kTypes[] = {"", "SCALAR", "VEC2", "VEC3", "VEC4"};
      for (const AttributeChannel& c : fm.attributes) {
        const std::string sem = semantic(c);
        if (attributes.contains(sem)) continue;  // "X" and "_X": the first wins
        const std::vector<float> v = written_values(c, sem);
        views.push_back(add_view(v.data(), v.size() * 4, 34962));
        accessors.push_back({{"bufferView", views.size() - 1},
                             {"componentType", kComponentFloat},
                             {"count", nv},
                             {"type", kTypes[c.components]}});
        attributes[sem] = accessors.size() - 1;
      }
      // Primitives: one per material, source materials ascending, then the default, then interior.
      std::map<int64_t, std::vector<size_t>> groups;
      for (size_t t = 0; t < fm.triangle_count(); ++t) {
        const int32_t m = material_of(fm, t);
        // A new interior material sorts last, after the default (as documented).
        const int64_t key = m == kInteriorMaterial
                                ? (interior < source_count ? interior : kLast)
                            : m == kNoMaterial ? kLast - 1
                                               : m;
        groups[key].push_back(t);
      }
      json prims = json::array();
      for (const auto& [key, tris] : groups) {
        part.clear();
        for (size_t t : tris)
          part.insert(part.end(), &fm.triangles[3 * t], &fm.triangles[3 * t] + 3);
        views.push_back(add_view(part.data(), part.size() * 4, 34963));
        accessors.push_back({{"bufferView", views.size() - 1},
                             {"componentType", kComponentUnsignedInt},
                             {"count", part.size()},
                             {"type", "SCALAR"}});
        json prim = {{"attributes", attributes}, {"indices", accessors.size() - 1}, {"mode", 4}};
        const int64_t material = key == kLast ? interior : key;
        if (material >= 0 && material < static_cast<int64_t>(materials.size())) {
          prim["material"] = material;
          for (int64_t set : needs[static_cast<size_t>(material)]) {
            const std::string name = "TEXCOORD_" + std::to_string(set);
            if (prim["attributes"].contains(name)) continue;
            // The material samples a set this fragment does not carry: (0, 0) for every vertex,
            // the default of surface_attributes().
            if (!attributes.contains(name)) {
              const std::vector<float> zeros(2 * nv, 0.0f);
              views.push_back(add_view(zeros.data(), zeros.size() * 4, 34962));
              accessors.push_back({{"bufferView", views.size() - 1},
                                   {"componentType", kComponentFloat},
                                   {"count", nv},
                                   {"type", "VEC2"}});
              attributes[name] = accessors.size() - 1;
            }
            prim["attributes"][name] = attributes[name];
          }
        }
        prims.push_back(prim);
      }
      json mesh;
      if (!fm.name.empty()) mesh["name"] = fm.name;
      mesh["primitives"] = prims;
      meshes.push_back(mesh);
      node["mesh"] = meshes.size() - 1;
    }
    nodes.push_back(node);
    nodes[0]["children"].push_back(nodes.size() - 1);
    if (bin.size() > std::numeric_limits<uint32_t>::max() - 4096)
      return invalid(out, "more than 4 GiB of data");
  }
  if (nodes[0]["children"].empty()) nodes[0].erase("children");
  doc["nodes"] = nodes;
  doc["scenes"] = json::array({{{"nodes", {0}}}});
  if (!meshes.empty()) doc["meshes"] = meshes;
  if (!accessors.empty()) doc["accessors"] = accessors;
  if (!materials.empty()) doc["materials"] = materials;
  if (!look.textures.empty()) doc["textures"] = look.textures;
  if (!look.samplers.empty()) doc["samplers"] = look.samplers;
  if (!images.empty()) doc["images"] = images;
  if (!look.extensions_used.empty()) doc["extensionsUsed"] = look.extensions_used;
  if (!look.extensions_required.empty()) doc["extensionsRequired"] = look.extensions_required;
  pad4(bin);
  if (!bin.empty()) {
    json b = {{"byteLength", bin.size()}};
    if (format == FileFormat::kGltf)
      b["uri"] = "data:application/octet-stream;base64," + base64_encode(bin);
    doc["buffers"] = json::array({b});
  }
  if (!views.empty()) doc["bufferViews"] = views;
  std::string text;
  try {
    text = doc.dump();
  } catch (const std::exception& e) {
    return invalid(out, e.what());
  }
  if (format == FileFormat::kGltf)
    return write_files_atomically(
        {OutputFile{out, {bytes_of(text)}, options.write.replace_existing}}, protect);
  std::vector<std::span<const uint8_t>> bin_pieces;
  if (!bin.empty()) bin_pieces.push_back(bin);
  auto glb = assemble_glb(bytes_of(text), bin_pieces, {});
  if (!glb) return invalid(out, glb.error().message);
  return write_files_atomically({OutputFile{out, glb->pieces(), options.write.replace_existing}},
                                protect);
}

// ---- OBJ + MTL ---------------------------------------------------------------------------------

void append_number(std::string& s, float f) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, f);
  s.append(buf, r.ptr);
}

// A path for an MTL beside `out` that refers to `file`: relative when possible.
std::string reference_to(const fs::path& file, const fs::path& out) {
  std::error_code ec;
  const fs::path dir = fs::absolute(out, ec).parent_path();
  fs::path rel = fs::relative(fs::absolute(file, ec), dir, ec);
  if (ec || rel.empty()) rel = fs::absolute(file, ec);
  return rel.generic_string();
}

Result<void> write_obj_fragments(const MeshFileState& s, const fs::path& out,
                                 const std::vector<FragmentMesh>& fragments, SourceLook look,
                                 const FragmentWriteOptions& options,
                                 const std::vector<fs::path>& protect) {
  // Unique names: the source's (or material_<i>), then the interior material.
  std::set<std::string> taken;
  std::vector<std::string> names;
  for (size_t i = 0; i < look.names.size(); ++i) {
    std::string n = look.names[i];
    for (char& c : n)
      if (c == '\n' || c == '\r' || c == '#') c = '_';
    if (n.empty() || taken.count(n)) n = "material_" + std::to_string(i);
    taken.insert(n);
    names.push_back(n);
  }
  int interior = interior_index(look, options.interior_material);
  std::string interior_name = options.interior_material;
  if (interior >= 0) interior_name = names[static_cast<size_t>(interior)];
  const bool new_interior = interior < 0;
  if (new_interior && taken.count(interior_name)) interior_name += "_interior";

  const fs::path mtl = out.parent_path() / (out.stem().string() + ".mtl");
  std::error_code ec;
  const bool rerun = options.write.replace_existing && fs::exists(out, ec);
  std::vector<OutputFile> files;
  std::string m = "# meshbits fragments of " + s.path.filename().string() + "\n";
  std::map<int, std::string> image_ref;
  std::vector<size_t> embedded;  // image indices written beside out
  for (size_t i = 0; i < names.size(); ++i) {
    m += "newmtl " + names[i] + "\nKd ";
    const std::array<float, 4>& c = look.base_color[i];
    for (size_t k = 0; k < 3; ++k) {
      append_number(m, c[k]);
      m += k < 2 ? " " : "\n";
    }
    m += "d ";
    append_number(m, c[3]);
    m += "\n";
    const int im = look.base_texture_image[i];
    if (im >= 0 && static_cast<size_t>(im) < look.image_data.size()) {
      auto it = image_ref.find(im);
      if (it == image_ref.end()) {
        const SourceImage& d = look.image_data[static_cast<size_t>(im)];
        std::string ref;
        if (!d.file.empty()) {
          ref = reference_to(d.file, out);
        } else {
          ref = out.stem().string() + "_" + std::to_string(im) +
                (d.mime == "image/jpeg" ? ".jpg" : ".png");
          embedded.push_back(static_cast<size_t>(im));
        }
        it = image_ref.emplace(im, ref).first;
      }
      m += "map_Kd " + it->second + "\n";
    }
    m += "\n";
  }
  if (new_interior) m += "newmtl " + interior_name + "\nKd 0.8 0.3 0.2\nd 1\n";

  std::string o = "# meshbits fragments of " + s.path.filename().string() + "\nmtllib " +
                  mtl.filename().string() + "\n";
  size_t base_v = 0, base_vt = 0, base_vn = 0;
  for (const FragmentMesh& fm : fragments) {
    std::string object = fm.name.empty() ? std::string("fragment") : fm.name;
    for (char& c : object)  // one OBJ statement: a newline or '#' in a name would break it
      if (c == '\n' || c == '\r' || c == '#') c = '_';
    o += "o " + object + "\n";
    const size_t nv = fm.vertex_count();
    const AttributeChannel *uv = nullptr, *normal = nullptr;
    for (const AttributeChannel& c : fm.attributes) {
      if (c.name == "TEXCOORD_0" && c.components == 2) uv = &c;
      if (c.name == "NORMAL" && c.components == 3) normal = &c;
    }
    // OBJ indexes positions, texture coordinates and normals separately: each distinct written
    // value once per object, so that a fragment whose vertices are split for its attributes (UV
    // seams, the crack's rim) stays one closed mesh by position index, as it is geometrically
    // (FragmentMesh splits a vertex per distinct attribute tuple, as glTF needs).
    auto emit = [&o](const char* tag, const float* values, size_t components, size_t count,
                     std::vector<uint32_t>& index) {
      std::unordered_map<std::string_view, uint32_t> seen;  // the written bits -> number
      seen.reserve(count);
      index.resize(count);
      for (size_t v = 0; v < count; ++v) {
        const std::string_view key(reinterpret_cast<const char*>(values + components * v),
                                   components * sizeof(float));
        const auto [it, added] = seen.emplace(key, static_cast<uint32_t>(seen.size()));
        index[v] = it->second;
        if (!added) continue;
        o += tag;
        for (size_t k = 0; k < components; ++k) {
          o += ' ';
          append_number(o, values[components * v + k]);
        }
        o += '\n';
      }
      return seen.size();
    };
    std::vector<float> written(3 * nv);  // positions as written: with the fragment's offset
    for (size_t v = 0; v < nv; ++v)
      for (size_t k = 0; k < 3; ++k) written[3 * v + k] = fm.positions[3 * v + k] + fm.offset[k];
    std::vector<uint32_t> vi, ti, ni;
    const size_t n_v = emit("v", written.data(), 3, nv, vi);
    size_t n_vt = 0, n_vn = 0;
    if (uv) {
      std::vector<float> t(2 * nv);  // OBJ's v runs up the image: 1 - glTF's
      for (size_t v = 0; v < nv; ++v) t[2 * v] = uv->values[2 * v], t[2 * v + 1] = 1.0f - uv->values[2 * v + 1];
      n_vt = emit("vt", t.data(), 2, nv, ti);
    }
    if (normal) {
      const std::vector<float> nvals = written_values(*normal, "NORMAL");
      n_vn = emit("vn", nvals.data(), 3, nv, ni);
    }
    // Faces grouped by material (source materials ascending, then the default, then interior).
    std::map<int64_t, std::vector<size_t>> groups;
    for (size_t t = 0; t < fm.triangle_count(); ++t) {
      const int32_t mat = material_of(fm, t);
      groups[mat == kInteriorMaterial ? std::numeric_limits<int64_t>::max()
             : mat == kNoMaterial     ? std::numeric_limits<int64_t>::max() - 1
                                      : mat]
          .push_back(t);
    }
    for (const auto& [key, tris] : groups) {
      if (key == std::numeric_limits<int64_t>::max())
        o += "usemtl " + interior_name + "\n";
      else if (key == std::numeric_limits<int64_t>::max() - 1)
        o += "usemtl default\n";
      else
        o += "usemtl " + names[static_cast<size_t>(key)] + "\n";
      for (size_t t : tris) {
        o += "f";
        for (size_t k = 0; k < 3; ++k) {
          const size_t v = fm.triangles[3 * t + k];
          o += ' ' + std::to_string(base_v + vi[v] + 1);
          if (uv || normal) o += '/';
          if (uv) o += std::to_string(base_vt + ti[v] + 1);
          if (normal) o += '/' + std::to_string(base_vn + ni[v] + 1);
        }
        o += '\n';
      }
    }
    base_v += n_v;
    base_vt += n_vt;
    base_vn += n_vn;
  }
  bool uses_default = false;
  for (const FragmentMesh& fm : fragments)
    for (size_t t = 0; t < fm.triangle_count(); ++t)
      uses_default |= material_of(fm, t) == kNoMaterial;
  if (uses_default && !taken.count("default")) m += "\nnewmtl default\nKd 0.8 0.8 0.8\nd 1\n";

  files.push_back({out, {bytes_of(o)}, options.write.replace_existing});
  files.push_back({mtl, {bytes_of(m)}, rerun});
  for (size_t im : embedded)
    files.push_back({out.parent_path() / image_ref[static_cast<int>(im)],
                     {std::span<const uint8_t>(look.image_data[im].bytes)},
                     rerun});
  return write_files_atomically(files, protect);
}

}  // namespace

Result<void> write_fragments_checked(const MeshFileState& s, const fs::path& out,
                                     const std::vector<FragmentMesh>& fragments,
                                     const FragmentWriteOptions& options,
                                     std::optional<FileFormat> forced) {
  auto format = forced ? Result<FileFormat>(*forced) : format_from_extension(out);
  if (!format) return Error{Status::kInvalidArgument, format.error().message};
  // No source (write_fragments() without a MeshFile): no materials, textures or transform.
  Result<SourceLook> look = s.gltf ? gltf_look(s) : s.obj ? obj_look(s) : SourceLook{};
  if (!look) return look.error();
  if (auto r = check_fragments(out, fragments, look->names.size()); !r) return r;
  if (options.interior_material.empty() ||
      options.interior_material.find_first_of("\n\r#") != std::string::npos)
    return invalid(out, "the interior material name must be non-empty, without '#' or newlines");
  std::vector<fs::path> protect = options.write.protect;
  if (!s.in_memory) {
    protect.push_back(s.path);
    if (s.gltf) {
      for (const GltfBuffer& b : s.gltf->buffers)
        if (b.kind == GltfBuffer::Kind::kExternal) protect.push_back(b.file);
      for (const GltfExternalRef& im : s.gltf->images) protect.push_back(im.file);
    }
    for (const SourceImage& d : look->image_data)
      if (!d.file.empty()) protect.push_back(d.file);
    for (const fs::path& f : look->source_files) protect.push_back(f);
  }
  if (*format == FileFormat::kObj)
    return write_obj_fragments(s, out, fragments, std::move(*look), options, protect);
  return write_gltf_fragments(s, out, *format, fragments, std::move(*look), options, protect);
}

Result<void> write_fragments_impl(const MeshFileState* source, const fs::path& out,
                                  const std::vector<FragmentMesh>& fragments,
                                  const FragmentWriteOptions& options,
                                  std::optional<FileFormat> format) {
  MeshFileState none;  // no source: the parent node is named "fragments", no transform
  if (!source) {
    none.path = "fragments";
    none.in_memory = true;
  }
  const MeshFileState& s = source ? *source : none;
  // The source's material JSON was accepted by tinygltf but is read here with nlohmann: a value
  // of an unexpected type is a parse error of the source, never an exception out of the library.
  try {
    return write_fragments_checked(s, out, fragments, options, format);
  } catch (const json::exception& e) {
    return Error{Status::kParseError,
                 file_prefix(s.path) + "materials, textures or images: " + e.what()};
  }
}

}  // namespace meshbits::detail
