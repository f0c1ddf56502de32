// meshbits: what an OBJ's surface carries besides positions: `vt` and `vn` of the face corners,
// `usemtl` materials, and the MTL files `mtllib` names (Kd, d / Tr, map_Kd).
// The file is read again from the bytes kept at load (ObjState::file), with the loader's tokenizer
// and its fan triangulation, so the triangles match mesh().triangles one for one.
#include <algorithm>
#include <map>

#include "obj_text.hpp"
#include "surface_internal.hpp"

namespace meshbits::detail {
namespace fs = std::filesystem;

namespace {

std::string rest_of_line(const char* d, const std::vector<Token>& tokens, size_t from) {
  std::string out;
  for (size_t i = from; i < tokens.size(); ++i) {
    if (i > from) out += ' ';
    out.append(d + tokens[i].begin, tokens[i].end - tokens[i].begin);
  }
  return out;
}

// The MTL files of one `mtllib` statement: the whole rest of the line as one name if that file
// exists, else each token.
std::vector<fs::path> mtl_files(const MeshFileState& s, const std::string& rest,
                                const std::vector<std::string>& words) {
  std::vector<fs::path> out;
  if (s.in_memory) return out;
  if (auto r = resolve_input_uri(s.path, rest, "mtllib", s.allow_outside_uris); r) {
    out.push_back(*r);
    return out;
  }
  for (const std::string& w : words)
    if (auto r = resolve_input_uri(s.path, w, "mtllib", s.allow_outside_uris); r) out.push_back(*r);
  return out;
}

void read_mtl(const MeshFileState& s, const fs::path& file, std::vector<ObjMaterial>& out,
              std::map<std::string, size_t>& index) {
  auto bytes = read_file(file);
  if (!bytes) return;
  const char* d = reinterpret_cast<const char*>(bytes->data());
  const size_t n = bytes->size();
  std::vector<Token> tokens;
  size_t p = 0, lines = 0;
  ObjMaterial* cur = nullptr;
  while (p < n) {
    p = read_line(d, n, p, tokens, lines);
    if (tokens.empty()) continue;
    const std::string_view key(d + tokens[0].begin, tokens[0].end - tokens[0].begin);
    auto num = [&](size_t i, float fallback) {
      float f = fallback;
      if (i < tokens.size() &&
          parse_float(std::string_view(d + tokens[i].begin, tokens[i].end - tokens[i].begin), f) &&
          std::isfinite(f))
        return f;
      return fallback;
    };
    if (key == "newmtl") {
      const std::string name = rest_of_line(d, tokens, 1);
      if (index.count(name)) {
        cur = nullptr;  // the first definition wins
        continue;
      }
      index[name] = out.size();
      out.emplace_back();
      cur = &out.back();
      cur->info.name = name;
    } else if (cur == nullptr) {
      continue;
    } else if (key == "Kd" && tokens.size() >= 4) {
      for (size_t c = 0; c < 3; ++c) cur->info.base_color[c] = num(c + 1, 1.0f);
    } else if (key == "d" && tokens.size() >= 2) {
      cur->info.base_color[3] = num(1, 1.0f);
    } else if (key == "Tr" && tokens.size() >= 2) {
      cur->info.base_color[3] = 1.0f - num(1, 0.0f);
    } else if (key == "map_Kd" && tokens.size() >= 2) {
      // Options (-s u v w, -o ..., -clamp on, ...) come first; the file name is last.
      const std::string name(d + tokens.back().begin, tokens.back().end - tokens.back().begin);
      cur->info.base_color_texcoord = 0;
      auto r = resolve_input_uri(file, name, "map_Kd of material '" + cur->info.name + "'",
                                 s.allow_outside_uris);
      if (r)
        cur->texture = *r;
      else
        cur->texture_error = r.error().message;
    }
  }
}

// One pass over the OBJ: materials (mtllib + usemtl) and, when `corners` is given, per triangle
// corner its vt and vn index (-1 none) and per triangle its material.
struct ObjScan {
  std::vector<ObjMaterial> materials;
  std::vector<float> vt, vn;                  // 2 (u, 1 - v) and 3 floats per element
  std::vector<int64_t> corner_vt, corner_vn;  // per triangle corner, -1 none
  std::vector<int32_t> triangle_material;
  bool any_usemtl = false;
  std::vector<fs::path> mtl_files;  // every MTL file the mtllib statements name
};

Result<ObjScan> scan(const MeshFileState& s, bool corners) {
  ObjScan out;
  const ObjState& obj = *s.obj;
  const char* d = reinterpret_cast<const char*>(obj.file.data());
  const size_t n = obj.file.size();
  std::vector<Token> tokens;
  std::map<std::string, size_t> index;
  std::vector<std::string> used;  // usemtl names in order of first use
  size_t p = 0, lines = 0;
  int32_t current = kNoMaterial;
  std::vector<int64_t> fvt, fvn;
  auto error = [&](size_t line, const std::string& what) {
    return Error{Status::kParseError,
                 file_prefix(s.path) + "line " + std::to_string(line) + ": " + what};
  };
  while (p < n) {
    const size_t line = lines + 1;
    p = read_line(d, n, p, tokens, lines);
    if (tokens.empty()) continue;
    auto tok = [&](size_t i) {
      return std::string_view(d + tokens[i].begin, tokens[i].end - tokens[i].begin);
    };
    const std::string_view key = tok(0);
    if (key == "mtllib") {
      std::vector<std::string> words;
      for (size_t i = 1; i < tokens.size(); ++i) words.emplace_back(tok(i));
      for (const fs::path& f : mtl_files(s, rest_of_line(d, tokens, 1), words)) {
        out.mtl_files.push_back(f);
        read_mtl(s, f, out.materials, index);
      }
    } else if (key == "usemtl") {
      out.any_usemtl = true;
      const std::string name = rest_of_line(d, tokens, 1);
      used.push_back(name);
      // Resolved after the pass (an mtllib may come after the usemtl); store the name's slot.
      current = static_cast<int32_t>(used.size() - 1);
    } else if (!corners) {
      continue;
    } else if (key == "vt") {
      float u = 0, v = 0;
      if (tokens.size() < 2 || !parse_float(tok(1), u) ||
          (tokens.size() >= 3 && !parse_float(tok(2), v)))
        return error(line, "'vt' needs numbers (u [v [w]])");
      out.vt.push_back(u);
      out.vt.push_back(1.0f - v);
    } else if (key == "vn") {
      float x = 0, y = 0, z = 0;
      if (tokens.size() < 4 || !parse_float(tok(1), x) || !parse_float(tok(2), y) ||
          !parse_float(tok(3), z))
        return error(line, "'vn' needs 3 numbers (x y z)");
      out.vn.insert(out.vn.end(), {x, y, z});
    } else if (key == "f") {
      fvt.clear();
      fvn.clear();
      const int64_t nvt = static_cast<int64_t>(out.vt.size() / 2);
      const int64_t nvn = static_cast<int64_t>(out.vn.size() / 3);
      for (size_t i = 1; i < tokens.size(); ++i) {
        const std::string_view ref = tok(i);
        const size_t s1 = ref.find('/');
        int64_t t = -1, nn = -1;
        if (s1 != std::string_view::npos) {
          const size_t s2 = ref.find('/', s1 + 1);
          const std::string_view pt = ref.substr(
              s1 + 1, s2 == std::string_view::npos ? std::string_view::npos : s2 - s1 - 1);
          const std::string_view pn =
              s2 == std::string_view::npos ? std::string_view{} : ref.substr(s2 + 1);
          auto resolve = [&](std::string_view part, int64_t count, const char* what,
                             int64_t& outi) -> Result<void> {
            if (part.empty()) return {};
            int64_t v = 0;
            if (!parse_int(part, v) || v == 0)
              return error(line, "bad face vertex '" + std::string(ref) + "'");
            const int64_t k = v < 0 ? count + v : v - 1;
            if (k < 0 || k >= count)
              return error(line, std::string(what) + " index " + std::to_string(v) +
                                     " is out of range (" + std::to_string(count) +
                                     " defined so far)");
            outi = k;
            return {};
          };
          if (auto r = resolve(pt, nvt, "vt", t); !r) return r.error();
          if (auto r = resolve(pn, nvn, "vn", nn); !r) return r.error();
        }
        fvt.push_back(t);
        fvn.push_back(nn);
      }
      for (size_t i = 1; i + 1 < fvt.size(); ++i) {
        for (size_t c : {size_t{0}, i, i + 1}) {
          out.corner_vt.push_back(fvt[c]);
          out.corner_vn.push_back(fvn[c]);
        }
        out.triangle_material.push_back(current);
      }
    }
  }
  // Names used that no MTL defines: appended, in order of first use.
  std::vector<int32_t> slot(used.size());
  for (size_t i = 0; i < used.size(); ++i) {
    auto it = index.find(used[i]);
    if (it == index.end()) {
      it = index.emplace(used[i], out.materials.size()).first;
      out.materials.emplace_back();
      out.materials.back().info.name = used[i];
    }
    slot[i] = static_cast<int32_t>(it->second);
  }
  for (int32_t& m : out.triangle_material)
    if (m != kNoMaterial) m = slot[static_cast<size_t>(m)];
  return out;
}

}  // namespace

Result<std::vector<ObjMaterial>> obj_material_list(const MeshFileState& s,
                                                   std::vector<fs::path>* mtl_files) {
  auto r = scan(s, false);
  if (!r) return r.error();
  if (mtl_files) *mtl_files = std::move(r->mtl_files);
  return std::move(r->materials);
}

Result<SurfaceAttributes> obj_surface_attributes(const MeshFileState& s) {
  SurfaceAttributes out;
  if (s.mesh.triangles.empty()) return out;
  auto r = scan(s, true);
  if (!r) return r.error();
  const size_t triangles = s.mesh.triangle_count();
  if (r->triangle_material.size() != triangles)
    return Error{Status::kParseError, file_prefix(s.path) + "the faces changed since load"};
  auto any = [](const std::vector<int64_t>& v) {
    return std::any_of(v.begin(), v.end(), [](int64_t i) { return i >= 0; });
  };
  auto channel = [&](const char* name, uint32_t k, const std::vector<int64_t>& idx,
                     const std::vector<float>& values) {
    AttributeChannel c;
    c.name = name;
    c.components = k;
    c.values.resize(3 * triangles * k);
    fill_default(c, 0, triangles, s.mesh);
    for (size_t i = 0; i < idx.size(); ++i)
      if (idx[i] >= 0)
        for (size_t q = 0; q < k; ++q)
          c.values[i * k + q] = values[static_cast<size_t>(idx[i]) * k + q];
    out.channels.push_back(std::move(c));
  };
  if (any(r->corner_vn)) channel("NORMAL", 3, r->corner_vn, r->vn);
  if (any(r->corner_vt)) channel("TEXCOORD_0", 2, r->corner_vt, r->vt);
  if (r->any_usemtl) out.materials = std::move(r->triangle_material);
  return out;
}

}  // namespace meshbits::detail
