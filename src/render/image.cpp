// meshbits: PNG encoding, image decoding, image and geometry comparison
// (include/meshbits/render/render.hpp). stb_image / stb_image_write are compiled here with static
// linkage, so they never clash with another copy in the same program (tinygltf has one).
#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_PNG
#define STBI_ONLY_JPEG
#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb_image.h>
#include <stb_image_write.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "meshbits/render/render.hpp"

namespace meshbits {
namespace {

bool sizes_match(const Image& im) {
  return !im.empty() && im.rgba.size() == size_t{im.width} * im.height * 4;
}

void append_bytes(void* ctx, void* data, int size) {
  auto* out = static_cast<std::vector<uint8_t>*>(ctx);
  const auto* p = static_cast<const uint8_t*>(data);
  out->insert(out->end(), p, p + size);
}

// Heat colour of a difference d in 1..255: log2 scale, blue (1) -> red -> yellow (255).
std::array<uint8_t, 3> heat_color(uint32_t d) {
  const double t = std::log2(static_cast<double>(d)) / std::log2(255.0);  // 0..1
  double r, g, b;
  if (t < 0.5) {
    r = 2 * t;
    g = 0;
    b = 1 - 2 * t;
  } else {
    r = 1;
    g = 2 * (t - 0.5);
    b = 0;
  }
  auto q = [](double v) {
    return static_cast<uint8_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255));
  };
  return {q(r), q(g), q(b)};
}

}  // namespace

Result<std::vector<uint8_t>> encode_png(const Image& image) {
  if (!sizes_match(image))
    return Error{Status::kInvalidArgument, "image is empty or its size does not match its pixels"};
  if (image.width > 16384 || image.height > 16384)
    return Error{Status::kInvalidArgument, "image larger than 16384 pixels per side"};
  std::vector<uint8_t> out;
  const int w = static_cast<int>(image.width), h = static_cast<int>(image.height);
  if (!stbi_write_png_to_func(append_bytes, &out, w, h, 4, image.rgba.data(), 4 * w))
    return Error{Status::kIoError, "PNG encoding failed"};
  return out;
}

Result<Image> decode_image(std::span<const uint8_t> bytes) {
  if (bytes.size() > static_cast<size_t>(std::numeric_limits<int>::max()))
    return Error{Status::kUnsupported, "image file larger than 2 GiB"};
  int w = 0, h = 0, n = 0;
  const int len = static_cast<int>(bytes.size());
  if (!stbi_info_from_memory(bytes.data(), len, &w, &h, &n)) {
    std::string m = "cannot decode the image: ";
    m.append(stbi_failure_reason() ? stbi_failure_reason() : "unknown format");
    return Error{Status::kParseError, m};
  }
  if (w <= 0 || h <= 0 || w > 16384 || h > 16384)
    return Error{Status::kUnsupported, "image larger than 16384 pixels per side"};
  stbi_uc* px = stbi_load_from_memory(bytes.data(), len, &w, &h, &n, 4);
  if (!px) {
    std::string m = "cannot decode the image: ";
    m.append(stbi_failure_reason() ? stbi_failure_reason() : "corrupt data");
    return Error{Status::kParseError, m};
  }
  Image im;
  im.width = static_cast<uint32_t>(w);
  im.height = static_cast<uint32_t>(h);
  im.rgba.assign(px, px + size_t{im.width} * im.height * 4);
  stbi_image_free(px);
  return im;
}

Result<ImageDiff> compare_images(const Image& a, const Image& b) {
  if (!sizes_match(a) || !sizes_match(b))
    return Error{Status::kInvalidArgument, "an image is empty or does not match its pixels"};
  if (a.width != b.width || a.height != b.height) {
    std::string m = "images differ in size: ";
    m.append(std::to_string(a.width)).append("x").append(std::to_string(a.height));
    m.append(" and ").append(std::to_string(b.width)).append("x").append(std::to_string(b.height));
    return Error{Status::kInvalidArgument, m};
  }
  ImageDiff d;
  d.heat.width = a.width;
  d.heat.height = a.height;
  d.heat.rgba.assign(a.rgba.size(), 255);
  const size_t pixels = size_t{a.width} * a.height;
  uint64_t sum = 0, sum_sq = 0;
  for (size_t i = 0; i < pixels; ++i) {
    const uint8_t* pa = &a.rgba[4 * i];
    const uint8_t* pb = &b.rgba[4 * i];
    uint32_t m = 0;
    for (int c = 0; c < 4; ++c) {
      const auto diff = static_cast<uint32_t>(std::abs(int{pa[c]} - int{pb[c]}));
      m = std::max(m, diff);
      if (c < 3) {
        sum += diff;
        sum_sq += uint64_t{diff} * diff;
      }
    }
    d.max_abs = std::max(d.max_abs, m);
    if (m > 0) ++d.pixels_different;
    if (m > 1) ++d.pixels_over_1;
    uint8_t* h = &d.heat.rgba[4 * i];
    if (m == 0) {
      // Context: A in dark grey, so the differences stand out.
      const uint32_t lum = (77u * pa[0] + 150u * pa[1] + 29u * pa[2]) >> 8;
      const auto g = static_cast<uint8_t>(lum * 3 / 10);
      h[0] = h[1] = h[2] = g;
    } else {
      const std::array<uint8_t, 3> c = heat_color(m);
      std::memcpy(h, c.data(), 3);
    }
  }
  const double n = 3.0 * static_cast<double>(pixels);
  d.mean_abs = static_cast<double>(sum) / n;
  const double mse = static_cast<double>(sum_sq) / n;
  d.psnr_db =
      mse > 0 ? 10 * std::log10(255.0 * 255.0 / mse) : std::numeric_limits<double>::infinity();
  d.fraction_over_1 = static_cast<double>(d.pixels_over_1) / static_cast<double>(pixels);
  return d;
}

Result<GeometryDiff> compare_geometry(std::span<const float> a, std::span<const float> b,
                                      std::span<const uint32_t> triangles) {
  if (a.size() != b.size() || a.size() % 3 != 0)
    return Error{Status::kInvalidArgument,
                 "the meshes do not have the same vertex set (different vertex counts)"};
  if (triangles.size() % 3 != 0)
    return Error{Status::kInvalidArgument, "triangles must be a multiple of 3 indices"};
  const size_t nv = a.size() / 3;
  for (uint32_t i : triangles)
    if (i >= nv) return Error{Status::kInvalidArgument, "a triangle index is out of range"};
  for (size_t i = 0; i < a.size(); ++i)
    if (!std::isfinite(a[i]) || !std::isfinite(b[i]))
      return Error{Status::kInvalidMesh, "a coordinate is not finite"};
  GeometryDiff g;
  g.vertices = nv;
  if (nv > 0) {
    double lo[3], hi[3];
    for (int j = 0; j < 3; ++j) lo[j] = hi[j] = a[static_cast<size_t>(j)];
    for (size_t v = 0; v < nv; ++v)
      for (int j = 0; j < 3; ++j) {
        lo[j] = std::min(lo[j], double{a[3 * v + static_cast<size_t>(j)]});
        hi[j] = std::max(hi[j], double{a[3 * v + static_cast<size_t>(j)]});
      }
    g.diagonal = std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                           (hi[2] - lo[2]) * (hi[2] - lo[2]));
  }
  std::vector<double> shortest(nv, std::numeric_limits<double>::infinity());
  auto dist = [](const float* p, const float* q) {
    const double dx = double{p[0]} - q[0], dy = double{p[1]} - q[1], dz = double{p[2]} - q[2];
    return std::sqrt(dx * dx + dy * dy + dz * dz);
  };
  for (size_t t = 0; t < triangles.size() / 3; ++t) {
    for (int k = 0; k < 3; ++k) {
      const uint32_t i = triangles[3 * t + static_cast<size_t>(k)];
      const uint32_t j = triangles[3 * t + static_cast<size_t>((k + 1) % 3)];
      const double e = dist(&a[3 * size_t{i}], &a[3 * size_t{j}]);
      if (e > 0) {
        shortest[i] = std::min(shortest[i], e);
        shortest[j] = std::min(shortest[j], e);
      }
    }
  }
  double sum_sq = 0, sum_sq_edge = 0;
  size_t edge_count = 0;
  for (size_t v = 0; v < nv; ++v) {
    const double d = dist(&a[3 * v], &b[3 * v]);
    sum_sq += d * d;
    if (d > g.max_displacement) {
      g.max_displacement = d;
      g.max_vertex = v;
    }
    if (std::isfinite(shortest[v])) {
      const double r = d / shortest[v];
      sum_sq_edge += r * r;
      ++edge_count;
      if (r > g.max_relative_to_edge) {
        g.max_relative_to_edge = r;
        g.max_edge_vertex = v;
      }
    }
  }
  if (nv > 0) g.rms_displacement = std::sqrt(sum_sq / static_cast<double>(nv));
  if (edge_count > 0)
    g.rms_relative_to_edge = std::sqrt(sum_sq_edge / static_cast<double>(edge_count));
  if (g.diagonal > 0) {
    g.max_relative_to_diagonal = g.max_displacement / g.diagonal;
    g.rms_relative_to_diagonal = g.rms_displacement / g.diagonal;
  }
  auto normal = [&](std::span<const float> p, size_t t, double n[3]) {
    const float* x = &p[3 * size_t{triangles[3 * t]}];
    const float* y = &p[3 * size_t{triangles[3 * t + 1]}];
    const float* z = &p[3 * size_t{triangles[3 * t + 2]}];
    const double e1[3] = {double{y[0]} - x[0], double{y[1]} - x[1], double{y[2]} - x[2]};
    const double e2[3] = {double{z[0]} - x[0], double{z[1]} - x[1], double{z[2]} - x[2]};
    n[0] = e1[1] * e2[2] - e1[2] * e2[1];
    n[1] = e1[2] * e2[0] - e1[0] * e2[2];
    n[2] = e1[0] * e2[1] - e1[1] * e2[0];
    return std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  };
  for (size_t t = 0; t < triangles.size() / 3; ++t) {
    double na[3], nb[3];
    const double la = normal(a, t, na), lb = normal(b, t, nb);
    if (!(la > 0) || !(lb > 0)) continue;
    // atan2(|a x b|, a . b): accurate for tiny angles, unlike acos.
    const double c[3] = {na[1] * nb[2] - na[2] * nb[1], na[2] * nb[0] - na[0] * nb[2],
                         na[0] * nb[1] - na[1] * nb[0]};
    const double s = std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
    const double dot = na[0] * nb[0] + na[1] * nb[1] + na[2] * nb[2];
    const double deg = std::atan2(s, dot) * 180 / 3.14159265358979323846;
    if (deg > g.max_normal_change_deg) {
      g.max_normal_change_deg = deg;
      g.max_normal_triangle = t;
    }
  }
  return g;
}

}  // namespace meshbits
