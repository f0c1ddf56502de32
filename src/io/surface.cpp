// meshbits: MeshFile::surface_attributes(), materials() and check_static() (glTF:
// gltf_surface.cpp, OBJ: obj_surface.cpp), the defaults of missing channels, image decoding and
// the uri reads they share. stb_image is compiled here with static linkage (tinygltf and the
// render module have their own copies).
#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_PNG
#define STBI_ONLY_JPEG
#include <stb_image.h>

#include <cmath>
#include <limits>

#include "gltf_internal.hpp"
#include "surface_internal.hpp"

namespace meshbits::detail {
namespace fs = std::filesystem;

DecodedImage decode_image(std::span<const uint8_t> bytes) {
  DecodedImage d;
  if (bytes.empty() || bytes.size() > static_cast<size_t>(std::numeric_limits<int>::max()))
    return d;
  int w = 0, h = 0, n = 0;
  stbi_uc* px = stbi_load_from_memory(bytes.data(), static_cast<int>(bytes.size()), &w, &h, &n, 4);
  if (px == nullptr) return d;
  if (w > 0 && h > 0) {
    d.width = static_cast<uint32_t>(w);
    d.height = static_cast<uint32_t>(h);
    d.rgba.assign(px, px + size_t{d.width} * d.height * 4);
  }
  stbi_image_free(px);
  return d;
}

std::string image_mime_type(std::span<const uint8_t> b) {
  static constexpr uint8_t kPng[8] = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
  if (b.size() >= 8 && std::equal(kPng, kPng + 8, b.begin())) return "image/png";
  if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) return "image/jpeg";
  return {};
}

namespace {

int base64_value(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+' || c == '-') return 62;
  if (c == '/' || c == '_') return 63;
  return -1;
}

}  // namespace

Result<std::vector<uint8_t>> read_uri_bytes(const MeshFileState& s, const fs::path& base,
                                            const std::string& uri, const std::string& what,
                                            fs::path* file) {
  if (is_data_uri(uri)) {
    const size_t comma = uri.find(',');
    if (comma == std::string::npos || uri.rfind(";base64", comma) == std::string::npos)
      return Error{Status::kUnsupported,
                   file_prefix(s.path) + what + " has a data uri that is not base64"};
    std::vector<uint8_t> out;
    uint32_t acc = 0;
    int bits = 0;
    for (size_t i = comma + 1; i < uri.size(); ++i) {
      const int v = base64_value(uri[i]);
      if (v < 0) continue;  // '=' padding, whitespace
      acc = (acc << 6) | static_cast<uint32_t>(v);
      bits += 6;
      if (bits >= 8) {
        bits -= 8;
        out.push_back(static_cast<uint8_t>(acc >> bits));
      }
    }
    return out;
  }
  if (has_scheme(uri))
    return Error{Status::kUnsupported, file_prefix(s.path) + what + " refers to '" + uri +
                                           "', which is not a local file"};
  if (s.in_memory)
    return Error{Status::kUnsupported, file_prefix(s.path) + what + " refers to the file '" + uri +
                                           "', and this mesh was loaded from memory"};
  auto resolved = resolve_input_uri(base, percent_decode(uri), what, s.allow_outside_uris);
  if (!resolved) return resolved.error();
  if (file) *file = *resolved;
  return read_file(*resolved);
}

void fill_default(AttributeChannel& c, size_t first, size_t count, const Mesh& mesh) {
  const size_t k = c.components;
  std::array<float, 4> value{0, 0, 0, 0};
  if (c.name == "TANGENT") value = {1, 0, 0, 1};
  if (c.name.rfind("COLOR_", 0) == 0) value = {1, 1, 1, 1};
  const bool normal = c.name == "NORMAL" && k == 3;
  for (size_t t = first; t < first + count; ++t) {
    if (normal) {
      const float* p[3];
      for (size_t j = 0; j < 3; ++j) p[j] = &mesh.positions[size_t{mesh.triangles[3 * t + j]} * 3];
      const double e1[3] = {double{p[1][0]} - p[0][0], double{p[1][1]} - p[0][1],
                            double{p[1][2]} - p[0][2]};
      const double e2[3] = {double{p[2][0]} - p[0][0], double{p[2][1]} - p[0][1],
                            double{p[2][2]} - p[0][2]};
      const double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                           e1[0] * e2[1] - e1[1] * e2[0]};
      const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      value = {0, 0, 1, 0};
      if (len > 0 && std::isfinite(len))
        value = {static_cast<float>(n[0] / len), static_cast<float>(n[1] / len),
                 static_cast<float>(n[2] / len), 0};
    }
    for (size_t corner = 0; corner < 3; ++corner)
      for (size_t q = 0; q < k; ++q) c.values[(3 * t + corner) * k + q] = value[q];
  }
}

Result<std::vector<MaterialInfo>> obj_materials(const MeshFileState& s) {
  auto list = obj_material_list(s);
  if (!list) return list.error();
  std::vector<MaterialInfo> out;
  for (ObjMaterial& m : *list) {
    if (!m.texture.empty()) {
      if (auto bytes = read_file(m.texture); bytes) {
        DecodedImage d = decode_image(*bytes);
        m.info.width = d.width;
        m.info.height = d.height;
        m.info.rgba = std::move(d.rgba);
      }
    }
    out.push_back(std::move(m.info));
  }
  return out;
}

}  // namespace meshbits::detail
