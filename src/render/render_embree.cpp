// meshbits: the primary-ray renderer (include/meshbits/render/render.hpp) on Embree 3 + TBB.
//
// Pipeline: validate -> per mesh, world-space vertices and smooth vertex normals (area-weighted
// face normals summed in double, surface faces only) -> one Embree triangle geometry per mesh ->
// 32x32 tiles traced in parallel, each as 4x4-pixel packets (rtcIntersect16, coherent) -> shade
// the 16 lanes of a packet as arrays (PacketShading; the antialiasing pass shades hit by hit).
//
// Determinism: every pixel is computed by exactly one task from its own ray and the read-only
// scene; nothing is accumulated across pixels, so thread count and scheduling cannot change the
// image (render_test compares 1 and 2 threads byte for byte).
#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "meshbits/render/render.hpp"

namespace meshbits {
namespace {

constexpr uint32_t kTile = 32;
constexpr uint32_t kMaxSide = 16384;
constexpr uint32_t kMaxSamples = 32;
// Antialiasing: neighbours whose colours differ by more than this (1/255 units) in a channel, or
// whose depths differ by more than this fraction, are on a discontinuity.
constexpr int kColourJump = 2;
constexpr float kDepthJump = 0.01f;

struct DeviceDeleter {
  void operator()(RTCDevice d) const { rtcReleaseDevice(d); }
};
struct SceneDeleter {
  void operator()(RTCScene s) const { rtcReleaseScene(s); }
};
using DevicePtr = std::unique_ptr<RTCDeviceTy, DeviceDeleter>;
using ScenePtr = std::unique_ptr<RTCSceneTy, SceneDeleter>;

struct EmbreeErrors {
  RTCError code = RTC_ERROR_NONE;
  std::string message;
};
void on_embree_error(void* user, RTCError code, const char* str) {
  auto* e = static_cast<EmbreeErrors*>(user);
  if (e->code == RTC_ERROR_NONE) {
    e->code = code;
    e->message = str ? str : "";
  }
}
Error embree_error(const EmbreeErrors& e, const char* what) {
  std::string m = "Embree failed ";
  m.append(what);
  if (!e.message.empty()) m.append(": ").append(e.message);
  const Status s = e.code == RTC_ERROR_OUT_OF_MEMORY || e.code == RTC_ERROR_UNSUPPORTED_CPU ||
                           e.code == RTC_ERROR_NONE
                       ? Status::kUnsupported
                       : Status::kInvalidMesh;
  return Error{s, m};
}

// One mesh, ready to shade: world positions (padded for Embree) and unit vertex normals.
struct Prepared {
  const RenderMesh* src = nullptr;
  std::vector<float> world;    // 3 per vertex + padding
  std::vector<float> normals;  // 3 per vertex, unit or zero
  // 9 per triangle, its corners' normals (copies), for a scene of one mesh: the packet shading
  // then reads one place per hit, known from the primID alone (prefetched right after the trace),
  // not the triangle and then its three vertices.
  std::vector<float> corner_normals;
};

void transform_point(const std::array<float, 16>& m, const std::array<float, 3>& off,
                     const float* p, float* out) {
  for (int r = 0; r < 3; ++r) {
    const double v = double{m[r]} * p[0] + double{m[4 + r]} * p[1] + double{m[8 + r]} * p[2] +
                     double{m[12 + r]} + double{off[static_cast<size_t>(r)]};
    out[r] = static_cast<float>(v);
  }
}

Result<void> validate(const RenderMesh& m, size_t index) {
  const std::string where = "render mesh " + std::to_string(index);
  std::string m1 = where;
  if (m.positions.size() % 3 != 0 || m.triangles.size() % 3 != 0) {
    m1.append(": positions and triangles must be multiples of 3 values");
    return Error{Status::kInvalidArgument, m1};
  }
  const size_t nv = m.positions.size() / 3, nt = m.triangles.size() / 3;
  if (nv > 0xFFFFFFFFu || nt > 0xFFFFFFFFu) {
    m1.append(": more than 2^32 - 1 vertices or triangles");
    return Error{Status::kInvalidArgument, m1};
  }
  if (!m.interior.empty() && m.interior.size() != nt) {
    m1.append(": interior flags: one per triangle expected");
    return Error{Status::kInvalidArgument, m1};
  }
  if (!m.vertex_ao.empty() && m.vertex_ao.size() != nv) {
    m1.append(": vertex AO: one value per vertex expected");
    return Error{Status::kInvalidArgument, m1};
  }
  const bool has_uv = !m.uv.empty() || !m.corner_uv.empty();
  if ((m.texture != nullptr) != has_uv || (!m.uv.empty() && !m.corner_uv.empty()) ||
      (!m.uv.empty() && m.uv.size() != 2 * nv) ||
      (!m.corner_uv.empty() && m.corner_uv.size() != 6 * nt)) {
    m1.append(
        ": a texture needs two uv values per vertex (or six per triangle), and uvs need a "
        "texture");
    return Error{Status::kInvalidArgument, m1};
  }
  if (m.texture && (m.texture->empty() ||
                    m.texture->rgba.size() != size_t{m.texture->width} * m.texture->height * 4)) {
    m1.append(": the texture's size does not match its pixels");
    return Error{Status::kInvalidArgument, m1};
  }
  for (float v : m.positions)
    if (!std::isfinite(v)) {
      m1.append(": a position is not finite");
      return Error{Status::kInvalidMesh, m1};
    }
  for (float v : m.transform)
    if (!std::isfinite(v)) {
      m1.append(": the transform is not finite");
      return Error{Status::kInvalidMesh, m1};
    }
  for (float v : m.offset)
    if (!std::isfinite(v)) {
      m1.append(": the offset is not finite");
      return Error{Status::kInvalidMesh, m1};
    }
  for (uint32_t i : m.triangles)
    if (i >= nv) {
      m1.append(": vertex index ").append(std::to_string(i)).append(" out of range");
      return Error{Status::kInvalidMesh, m1};
    }
  for (std::span<const float> uvs : {m.uv, m.corner_uv})
    for (float v : uvs)
      if (!std::isfinite(v)) {
        m1.append(": a texture coordinate is not finite");
        return Error{Status::kInvalidMesh, m1};
      }
  return {};
}

Prepared prepare(const RenderMesh& m, bool corner_normals) {
  Prepared p;
  p.src = &m;
  const size_t nv = m.positions.size() / 3, nt = m.triangles.size() / 3;
  p.world.assign(3 * nv + 4, 0.0f);
  for (size_t v = 0; v < nv; ++v)
    transform_point(m.transform, m.offset, &m.positions[3 * v], &p.world[3 * v]);
  std::vector<double> acc(3 * nv, 0.0);
  for (size_t t = 0; t < nt; ++t) {
    if (!m.interior.empty() && m.interior[t]) continue;
    const uint32_t* tri = &m.triangles[3 * t];
    const float* a = &p.world[3 * size_t{tri[0]}];
    const float* b = &p.world[3 * size_t{tri[1]}];
    const float* c = &p.world[3 * size_t{tri[2]}];
    const double e1[3] = {double{b[0]} - a[0], double{b[1]} - a[1], double{b[2]} - a[2]};
    const double e2[3] = {double{c[0]} - a[0], double{c[1]} - a[1], double{c[2]} - a[2]};
    const double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                         e1[0] * e2[1] - e1[1] * e2[0]};
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < 3; ++j) acc[3 * size_t{tri[k]} + static_cast<size_t>(j)] += n[j];
  }
  p.normals.assign(3 * nv, 0.0f);
  for (size_t v = 0; v < nv; ++v) {
    const double* n = &acc[3 * v];
    const double l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (l > 0 && std::isfinite(l))
      for (int j = 0; j < 3; ++j)
        p.normals[3 * v + static_cast<size_t>(j)] = static_cast<float>(n[j] / l);
  }
  if (corner_normals) {
    p.corner_normals.resize(9 * nt);
    for (size_t t = 0; t < nt; ++t)
      for (size_t k = 0; k < 3; ++k)
        std::memcpy(&p.corner_normals[9 * t + 3 * k],
                    &p.normals[3 * size_t{m.triangles[3 * t + k]}], 3 * sizeof(float));
  }
  return p;
}

// Round to nearest (v in 0..1; the same on every thread and run; no libm call per channel).
uint8_t to_byte(float v) {
  if (!(v > 0)) return 0;
  if (v >= 1) return 255;
  return static_cast<uint8_t>(static_cast<int>(v * 255.0f + 0.5f));
}

// sRGB <-> linear (IEC 61966-2-1) for texture filtering.
struct SrgbTable {
  float to_linear[256];
  SrgbTable() {
    for (int i = 0; i < 256; ++i) {
      const double c = i / 255.0;
      to_linear[i] =
          static_cast<float>(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
    }
  }
};
const SrgbTable& srgb_table() {
  static const SrgbTable t;
  return t;
}

// One traced ray's hit, read from a packet lane.
struct Hit {
  uint32_t geom = RTC_INVALID_GEOMETRY_ID, prim = 0;
  float u = 0, v = 0, t = 0;
  float ng[3] = {0, 0, 1};
  float dir[3] = {0, 0, 1};
};
Hit hit_of(const RTCRayHit16& rh, int lane) {
  Hit h;
  h.geom = rh.hit.geomID[lane];
  if (h.geom == RTC_INVALID_GEOMETRY_ID) return h;
  h.prim = rh.hit.primID[lane];
  h.u = rh.hit.u[lane];
  h.v = rh.hit.v[lane];
  h.t = rh.ray.tfar[lane];
  h.ng[0] = rh.hit.Ng_x[lane];
  h.ng[1] = rh.hit.Ng_y[lane];
  h.ng[2] = rh.hit.Ng_z[lane];
  h.dir[0] = rh.ray.dir_x[lane];
  h.dir[1] = rh.ray.dir_y[lane];
  h.dir[2] = rh.ray.dir_z[lane];
  return h;
}

struct Shader {
  const std::vector<Prepared>* meshes = nullptr;
  float light[3] = {0, 0, 1};  // world, unit
  float ambient = 0.25f;
  float background[4] = {0, 0, 0, 1};  // 0..1
  bool wireframe = false;
  bool plain = true;    // no interior faces, AO, textures or wires: the packet shading's fast path
  bool single = false;  // one mesh, with triangles: the packet shading's other fast path
  float wire_half_width = 0.5f;  // pixels
  // The camera, for projecting to pixels: image-plane units (at distance 1, or world units when
  // orthographic) times pixels_per_unit are pixels.
  double eye[3] = {0, 0, 0}, right[3] = {1, 0, 0}, up[3] = {0, 1, 0}, forward[3] = {0, 0, -1};
  bool ortho = false;
  double pixels_per_unit = 1;
  float wire_color[3] = {0, 0, 0};

  // Linear-in-bytes RGBA (0..1) of the hit: what render() writes, before rounding.
  void shade(const Hit& h, float out[4]) const {
    if (h.geom == RTC_INVALID_GEOMETRY_ID) {
      std::memcpy(out, background, sizeof background);
      return;
    }
    const Prepared& p = (*meshes)[h.geom];
    const RenderMesh& m = *p.src;
    const uint32_t prim = h.prim;
    const float u = h.u, v = h.v, w = 1.0f - u - v;
    const uint32_t* tri = &m.triangles[3 * size_t{prim}];
    const bool interior = !m.interior.empty() && m.interior[prim];
    float n[3];
    const float* n0 = &p.normals[3 * size_t{tri[0]}];
    const float* n1 = &p.normals[3 * size_t{tri[1]}];
    const float* n2 = &p.normals[3 * size_t{tri[2]}];
    for (int j = 0; j < 3; ++j) n[j] = w * n0[j] + u * n1[j] + v * n2[j];
    float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (interior || !(len > 1e-12f)) {
      std::memcpy(n, h.ng, sizeof n);
      len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    }
    if (len > 0)
      for (float& c : n) c /= len;
    const float* d = h.dir;
    if (n[0] * d[0] + n[1] * d[1] + n[2] * d[2] > 0)
      for (float& c : n) c = -c;  // two-sided: the side facing the camera
    const float diffuse = std::max(0.0f, n[0] * light[0] + n[1] * light[1] + n[2] * light[2]);
    float shade = ambient + (1.0f - ambient) * diffuse;
    if (!m.vertex_ao.empty()) {
      shade *= std::clamp(
          w * m.vertex_ao[tri[0]] + u * m.vertex_ao[tri[1]] + v * m.vertex_ao[tri[2]], 0.0f, 1.0f);
    }
    float base[3];
    if (interior) {
      std::memcpy(base, m.interior_color.data(), sizeof base);
    } else if (m.texture) {
      texel(m, prim, tri, u, v, w, base);
    } else {
      std::memcpy(base, m.color.data(), sizeof base);
    }
    if (wireframe && on_wire(p, tri, u, v, w)) {
      std::memcpy(out, wire_color, sizeof wire_color);
    } else {
      for (int j = 0; j < 3; ++j) out[j] = base[j] * shade;
    }
    out[3] = 1;
  }

  // Bilinear, repeat wrap, in linear light; back to sRGB, times the factor.
  static void texel(const RenderMesh& m, uint32_t prim, const uint32_t* tri, float u, float v,
                    float w, float base[3]) {
    const bool corner = !m.corner_uv.empty();
    const float* t0 = corner ? &m.corner_uv[6 * size_t{prim}] : &m.uv[2 * size_t{tri[0]}];
    const float* t1 = corner ? t0 + 2 : &m.uv[2 * size_t{tri[1]}];
    const float* t2 = corner ? t0 + 4 : &m.uv[2 * size_t{tri[2]}];
    const float tu = w * t0[0] + u * t1[0] + v * t2[0];
    const float tv = w * t0[1] + u * t1[1] + v * t2[1];
    const Image& im = *m.texture;
    // Texel centres at (i + 0.5) / size: position in texel units minus 0.5.
    auto split = [](float f, uint32_t size, size_t& i0, size_t& i1, float& frac) {
      if (!std::isfinite(f)) f = 0;  // finite UVs near FLT_MAX can interpolate to infinity
      const double x = (static_cast<double>(f) - std::floor(static_cast<double>(f))) * size - 0.5;
      const double fl = std::floor(x);
      frac = static_cast<float>(x - fl);
      const auto s = static_cast<int64_t>(size);
      int64_t i = static_cast<int64_t>(fl) % s;
      if (i < 0) i += s;
      i0 = static_cast<size_t>(i);
      i1 = static_cast<size_t>((i + 1) % s);
    };
    size_t x0, x1, y0, y1;
    float fx, fy;
    split(tu, im.width, x0, x1, fx);
    split(tv, im.height, y0, y1, fy);
    const float* lut = srgb_table().to_linear;
    const uint8_t* a = &im.rgba[4 * (y0 * im.width + x0)];
    const uint8_t* b = &im.rgba[4 * (y0 * im.width + x1)];
    const uint8_t* c = &im.rgba[4 * (y1 * im.width + x0)];
    const uint8_t* e = &im.rgba[4 * (y1 * im.width + x1)];
    for (int j = 0; j < 3; ++j) {
      const float top = lut[a[j]] + fx * (lut[b[j]] - lut[a[j]]);
      const float bottom = lut[c[j]] + fx * (lut[e[j]] - lut[c[j]]);
      base[j] =
          linear_to_srgb((top + fy * (bottom - top)) * m.texture_factor[static_cast<size_t>(j)]);
    }
  }

  // Within wire_half_width pixels of one of the triangle's edges, measured on the screen: the hit
  // point and the corners projected to the image plane (pixels), distance to each edge's line.
  bool on_wire(const Prepared& p, const uint32_t* tri, float u, float v, float w) const {
    const float* a = &p.world[3 * size_t{tri[0]}];
    const float* b = &p.world[3 * size_t{tri[1]}];
    const float* c = &p.world[3 * size_t{tri[2]}];
    float hit[3];
    for (int j = 0; j < 3; ++j) hit[j] = w * a[j] + u * b[j] + v * c[j];
    double s[4][2];
    const float* pts[4] = {a, b, c, hit};
    for (int k = 0; k < 4; ++k) {
      double q[3];
      for (int j = 0; j < 3; ++j) q[j] = double{pts[k][j]} - eye[j];
      double x = q[0] * right[0] + q[1] * right[1] + q[2] * right[2];
      double y = q[0] * up[0] + q[1] * up[1] + q[2] * up[2];
      if (!ortho) {
        const double z = q[0] * forward[0] + q[1] * forward[1] + q[2] * forward[2];
        if (!(z > 0)) return false;  // a corner behind the eye: no line
        x /= z;
        y /= z;
      }
      s[k][0] = x * pixels_per_unit;
      s[k][1] = y * pixels_per_unit;
    }
    const double limit = wire_half_width;
    for (int e = 0; e < 3; ++e) {
      const double* p0 = s[e];
      const double* p1 = s[(e + 1) % 3];
      const double dx = p1[0] - p0[0], dy = p1[1] - p0[1];
      const double hx = s[3][0] - p0[0], hy = s[3][1] - p0[1];
      const double len = std::sqrt(dx * dx + dy * dy);
      const double d = len > 0 ? std::fabs(dx * hy - dy * hx) / len : std::sqrt(hx * hx + hy * hy);
      if (d < limit) return true;
    }
    return false;
  }
};

#if defined(__GNUC__) || defined(__clang__)
#define MESHBITS_INLINE [[gnu::always_inline]] inline
#else
#define MESHBITS_INLINE inline
#endif
// An AVX2 build of the packet shading next to the baseline one, chosen at load time (ifunc) by
// the CPU: 8 lanes per instruction instead of 4. The same bytes from either: the same IEEE
// operations in the same order (cmake/render.cmake builds this file with -ffp-contract=off: no
// FMA in either).
#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__) && defined(__linux__)
#define MESHBITS_PACKET_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define MESHBITS_PACKET_CLONES
#endif

// A packet's shading as arrays, one entry per lane: filled lane by lane from the hits (the
// scattered loads: triangle, corner normals, colour, and AO, texel, wire test where used), then
// shaded by loops over the 16 lanes that the compiler vectorises (4 lanes per SSE instruction).
// The arithmetic of a lane is Shader::shade()'s and to_byte()'s, operation for operation and in
// the same order (no fused or reassociated operations: no -ffast-math, -ffp-contract=off), so a
// packet's bytes are exactly those of shading each hit alone, as the supersampling pass and
// detail::render_reference() do (render_test compares them in every shading mode).
struct PacketShading {
  static constexpr int kLanes = 16;
  const float* normals[kLanes];            // the hit mesh's vertex normals (a dummy zero on a miss)
  alignas(64) uint32_t corner[3][kLanes];  // the hit triangle's vertices (several meshes)
  alignas(64) uint32_t prim[kLanes];       // the hit triangle (one mesh; 0 on a miss: in range)
  alignas(64) float n[9][kLanes];  // the corner normals: n[3 * k + j] is corner k's component j
  alignas(64) float base[3][kLanes];
  alignas(64) float ao[kLanes];       // 1 without AO (shade * 1 is shade, bit for bit)
  alignas(64) int32_t flat[kLanes];   // nonzero: shade with the geometric normal (interior face)
  alignas(64) int32_t wire[kLanes];   // nonzero: on a wireframe line
  alignas(64) int32_t hit[kLanes];    // nonzero: the lane is valid and hit something
  alignas(64) uint32_t rgba[kLanes];  // the pixel's bytes in memory order (background on a miss)

  // First half of the gathering, right after the trace: which lanes hit and a prefetch of their
  // corners' normals, which first_pass() reads after shading the previous packet. One mesh: the
  // normals' place follows from the primID (Prepared::corner_normals). Several: the triangles'
  // corners are loaded first (misses, in a pass over the 16 lanes that the CPU overlaps).
  MESHBITS_INLINE void locate(const Shader& s, const RTCRayHit16& rh, const int* valid) {
    if (s.single) {  // one mesh: no per-lane mesh or triangle, loops the compiler vectorises
      const float* cn = (*s.meshes)[0].corner_normals.data();
      const float* color = (*s.meshes)[0].src->color.data();
      for (int l = 0; l < kLanes; ++l)
        hit[l] = valid[l] != 0 && rh.hit.geomID[l] != RTC_INVALID_GEOMETRY_ID;
      for (int l = 0; l < kLanes; ++l) prim[l] = hit[l] != 0 ? rh.hit.primID[l] : 0;
      for (int j = 0; j < 3; ++j)
        for (int l = 0; l < kLanes; ++l) base[j][l] = hit[l] != 0 ? color[j] : 0.0f;
#if defined(__GNUC__) || defined(__clang__)
      for (int l = 0; l < kLanes; ++l) {  // 36 bytes: one cache line or two
        __builtin_prefetch(cn + 9 * size_t{prim[l]});
        __builtin_prefetch(cn + 9 * size_t{prim[l]} + 8);
      }
#endif
      return;
    }
    static constexpr uint32_t kNoTriangle[3] = {0, 0, 0};
    static constexpr float kNoNormal[3] = {0, 0, 0};
    const uint32_t* tri[kLanes];
    for (int l = 0; l < kLanes; ++l) {
      const uint32_t g = rh.hit.geomID[l];
      hit[l] = valid[l] != 0 && g != RTC_INVALID_GEOMETRY_ID;
      if (hit[l]) {
        const Prepared& p = (*s.meshes)[g];
        tri[l] = &p.src->triangles[3 * size_t{rh.hit.primID[l]}];
        normals[l] = p.normals.data();
        for (int j = 0; j < 3; ++j) base[j][l] = p.src->color[static_cast<size_t>(j)];
      } else {
        tri[l] = kNoTriangle;
        normals[l] = kNoNormal;
        base[0][l] = base[1][l] = base[2][l] = 0;
      }
    }
    for (int k = 0; k < 3; ++k)
      for (int l = 0; l < kLanes; ++l) corner[k][l] = tri[l][k];
    prefetch_normals();
  }

  MESHBITS_INLINE void prefetch_normals() const {
#if defined(__GNUC__) || defined(__clang__)
    for (int k = 0; k < 3; ++k)
      for (int l = 0; l < kLanes; ++l) __builtin_prefetch(normals[l] + 3 * size_t{corner[k][l]});
#endif
  }

  // Second half (after locate()): the corner normals, and where the scene uses them, interior
  // faces, AO, textures and wires.
  MESHBITS_INLINE void gather(const Shader& s, const RTCRayHit16& rh) {
    if (s.single) {
      const float* cn = (*s.meshes)[0].corner_normals.data();
      for (int i = 0; i < 9; ++i)
        for (int l = 0; l < kLanes; ++l) n[i][l] = cn[9 * size_t{prim[l]} + static_cast<size_t>(i)];
    } else {
      for (int k = 0; k < 3; ++k)
        for (int l = 0; l < kLanes; ++l) {
          const float* c = normals[l] + 3 * size_t{corner[k][l]};
          for (int j = 0; j < 3; ++j) n[3 * k + j][l] = c[j];
        }
    }
    if (s.plain) return;  // ao, flat and wire keep their neutral values (reset() below)
    for (int l = 0; l < kLanes; ++l) {
      if (!hit[l]) {
        ao[l] = 1;
        flat[l] = wire[l] = 0;
        continue;
      }
      const Prepared& p = (*s.meshes)[rh.hit.geomID[l]];
      const RenderMesh& m = *p.src;
      const uint32_t t = rh.hit.primID[l];
      const uint32_t* tri = &m.triangles[3 * size_t{t}];
      const float hu = rh.hit.u[l], hv = rh.hit.v[l], hw = 1.0f - hu - hv;
      const bool interior = !m.interior.empty() && m.interior[t];
      flat[l] = interior;
      ao[l] = m.vertex_ao.empty() ? 1.0f
                                  : std::clamp(hw * m.vertex_ao[tri[0]] + hu * m.vertex_ao[tri[1]] +
                                                   hv * m.vertex_ao[tri[2]],
                                               0.0f, 1.0f);
      if (interior) {
        for (int j = 0; j < 3; ++j) base[j][l] = m.interior_color[static_cast<size_t>(j)];
      } else if (m.texture) {
        float b[3];
        Shader::texel(m, t, tri, hu, hv, hw, b);
        for (int j = 0; j < 3; ++j) base[j][l] = b[j];
      }
      wire[l] = s.wireframe && s.on_wire(p, tri, hu, hv, hw);
    }
  }

  // The neutral AO, flat and wire values of a plain scene (once per packet buffer).
  MESHBITS_INLINE void reset() {
    for (int l = 0; l < kLanes; ++l) {
      ao[l] = 1;
      flat[l] = wire[l] = 0;
    }
  }

  // Every lane's pixel into rgba: Shader::shade() then to_byte(), lane by lane. `rh` must have
  // been zero-initialised before its first trace: the hit's u, v and Ng of a lane that missed
  // are then stale or zero, never indeterminate (that lane's result is not used).
  MESHBITS_INLINE void shade(const Shader& s, const RTCRayHit16& rh, uint32_t background) {
    const float lx = s.light[0], ly = s.light[1], lz = s.light[2];
    const float ambient = s.ambient, diffuse_part = 1.0f - s.ambient;
    alignas(64) float out[3][kLanes];
    for (int l = 0; l < kLanes; ++l) {
      const float lu = rh.hit.u[l], lv = rh.hit.v[l], lw = 1.0f - lu - lv;
      float nx = lw * n[0][l] + lu * n[3][l] + lv * n[6][l];
      float ny = lw * n[1][l] + lu * n[4][l] + lv * n[7][l];
      float nz = lw * n[2][l] + lu * n[5][l] + lv * n[8][l];
      float len = std::sqrt(nx * nx + ny * ny + nz * nz);
      const float gx = rh.hit.Ng_x[l], gy = rh.hit.Ng_y[l], gz = rh.hit.Ng_z[l];
      const float glen = std::sqrt(gx * gx + gy * gy + gz * gz);
      const bool use_ng = flat[l] != 0 || !(len > 1e-12f);
      nx = use_ng ? gx : nx;
      ny = use_ng ? gy : ny;
      nz = use_ng ? gz : nz;
      len = use_ng ? glen : len;
      const float sl = len > 0 ? len : 1.0f;  // x / 1 is x: shade() divides only when len > 0
      nx /= sl;
      ny /= sl;
      nz /= sl;
      const bool back = nx * rh.ray.dir_x[l] + ny * rh.ray.dir_y[l] + nz * rh.ray.dir_z[l] > 0;
      nx = back ? -nx : nx;
      ny = back ? -ny : ny;
      nz = back ? -nz : nz;
      const float lambert = nx * lx + ny * ly + nz * lz;
      const float diffuse = lambert > 0 ? lambert : 0.0f;  // std::max(0.0f, lambert)
      const float shade = (ambient + diffuse_part * diffuse) * ao[l];
      for (int j = 0; j < 3; ++j) out[j][l] = base[j][l] * shade;
    }
    // The wire colour, then to_byte() without branches (clamp to [0, 1], NaN to 0, round half
    // up), in loops of their own: fused with the shading or with each other, GCC turns the selects
    // into branches and vectorises nothing.
    if (s.wireframe)
      for (int j = 0; j < 3; ++j)
        for (int l = 0; l < kLanes; ++l) out[j][l] = wire[l] != 0 ? s.wire_color[j] : out[j][l];
    alignas(64) uint32_t byte[3][kLanes];
    for (int j = 0; j < 3; ++j)
      for (int l = 0; l < kLanes; ++l) {
        const float x = out[j][l];
        const float c0 = x > 0 ? x : 0.0f;
        const float c = c0 < 1 ? c0 : 1.0f;
        byte[j][l] = static_cast<uint32_t>(static_cast<int32_t>(c * 255.0f + 0.5f));
      }
    for (int l = 0; l < kLanes; ++l) {
      const uint32_t px = std::endian::native == std::endian::little
                              ? byte[0][l] | byte[1][l] << 8 | byte[2][l] << 16 | 0xFF000000u
                              : byte[0][l] << 24 | byte[1][l] << 16 | byte[2][l] << 8 | 0xFFu;
      rgba[l] = hit[l] != 0 ? px : background;
    }
  }
};

MESHBITS_PACKET_CLONES void locate_packet(PacketShading& ps, const Shader& s, const RTCRayHit16& rh,
                                          const int* valid) {
  ps.locate(s, rh, valid);
}
MESHBITS_PACKET_CLONES void shade_packet(PacketShading& ps, const Shader& s, const RTCRayHit16& rh,
                                         uint32_t background) {
  ps.gather(s, rh);
  ps.shade(s, rh, background);
}
}  // namespace

float linear_to_srgb(float l) {
  if (!(l > 0.0031308f)) return l > 0 ? 12.92f * l : 0.0f;
  if (l >= 1) return 1;
  return 1.055f * std::pow(l, 1.0f / 2.4f) - 0.055f;
}

Box scene_box(std::span<const RenderMesh> meshes) {
  Box b;
  bool any = false;
  for (const RenderMesh& m : meshes) {
    const size_t nv = m.positions.size() / 3;
    std::vector<bool> used(nv, m.triangles.empty());
    for (uint32_t i : m.triangles)
      if (i < nv) used[i] = true;
    for (size_t v = 0; v < nv; ++v) {
      if (!used[v]) continue;
      float w[3];
      transform_point(m.transform, m.offset, &m.positions[3 * v], w);
      for (size_t j = 0; j < 3; ++j) {
        if (!std::isfinite(w[j])) continue;
        if (!any || w[j] < b.min[j]) b.min[j] = w[j];
        if (!any || w[j] > b.max[j]) b.max[j] = w[j];
      }
      if (!any) {
        for (size_t j = 0; j < 3; ++j) b.min[j] = b.max[j] = w[j];
        any = true;
      }
    }
  }
  return b;
}

std::vector<RenderMesh> render_meshes(const Mesh& mesh, std::span<const float> vertex_ao) {
  std::vector<RenderMesh> out;
  const std::span<const uint32_t> all(mesh.triangles);
  auto add = [&](std::span<const uint32_t> tris, const std::array<float, 16>& t) {
    RenderMesh r;
    r.positions = mesh.positions;
    r.triangles = tris;
    r.transform = t;
    r.vertex_ao = vertex_ao;
    out.push_back(r);
  };
  if (mesh.instances.empty()) {
    add(all, Instance{}.transform);
    return out;
  }
  for (const Instance& in : mesh.instances) {
    const size_t first = 3 * size_t{in.first_triangle}, count = 3 * size_t{in.triangle_count};
    if (first > all.size() || count > all.size() - first) continue;  // render() needs valid ranges
    add(all.subspan(first, count), in.transform);
  }
  return out;
}

Box scene_box(const Mesh& mesh) { return scene_box(render_meshes(mesh)); }

std::array<float, 3> fragment_color(size_t i) {
  // Golden-angle hue steps, saturation 0.55, value 0.9 (HSV -> RGB).
  const double h = std::fmod(static_cast<double>(i) * 137.50776405003785 + 20, 360.0) / 60.0;
  const double s = 0.55, v = 0.9, c = v * s;
  const double x = c * (1 - std::fabs(std::fmod(h, 2.0) - 1));
  double r = 0, g = 0, b = 0;
  switch (static_cast<int>(h)) {
    case 0:
      r = c, g = x;
      break;
    case 1:
      r = x, g = c;
      break;
    case 2:
      g = c, b = x;
      break;
    case 3:
      g = x, b = c;
      break;
    case 4:
      r = x, b = c;
      break;
    default:
      r = c, b = x;
      break;
  }
  const double m = v - c;
  return {static_cast<float>(r + m), static_cast<float>(g + m), static_cast<float>(b + m)};
}

namespace {

// Everything one render needs after validation: the Embree scene, the shader, the camera. Not
// movable (Embree holds a pointer to `errors`).
struct Context {
  EmbreeErrors errors;
  DevicePtr device;
  ScenePtr scene;
  std::vector<Prepared> prepared;
  Shader shader;
  Camera cam;
  std::unique_ptr<tbb::task_arena> arena;
  template <class F>
  void run(F&& f) {
    if (arena)
      arena->execute(f);
    else
      f();
  }
};

// The first pass's record of one pixel (for the discontinuity mask).
struct PixelHit {
  uint32_t geom = RTC_INVALID_GEOMETRY_ID;
  float t = 0;
};

Result<void> check_options(std::span<const RenderMesh> meshes, const RenderOptions& o) {
  if (o.width < 1 || o.height < 1 || o.width > kMaxSide || o.height > kMaxSide)
    return Error{Status::kInvalidArgument, "image size must be 1..16384 pixels per side"};
  if (!std::isfinite(o.zoom) || !(o.zoom > 0) || !std::isfinite(o.ambient) || o.ambient < 0 ||
      o.ambient > 1 || !std::isfinite(o.view.azimuth_deg) || !std::isfinite(o.view.elevation_deg))
    return Error{Status::kInvalidArgument, "zoom, ambient (0..1) and the view must be finite"};
  for (float l : o.light)
    if (!std::isfinite(l))
      return Error{Status::kInvalidArgument, "the light direction must be finite"};
  if (o.samples < 1 || o.samples > kMaxSamples)
    return Error{Status::kInvalidArgument, "samples (per axis, per pixel) must be 1..32"};
  if (!o.supersample.empty() && o.supersample.size() != size_t{o.width} * o.height)
    return Error{Status::kInvalidArgument, "the supersample mask needs one flag per pixel"};
  if (o.wireframe && !(o.wire_width >= 0.25f && o.wire_width <= 16))
    return Error{Status::kInvalidArgument, "the wire width must be 0.25..16 pixels"};
  for (size_t i = 0; i < meshes.size(); ++i)
    if (Result<void> v = validate(meshes[i], i); !v) return v.error();
  return {};
}

Result<std::unique_ptr<Context>> build(std::span<const RenderMesh> meshes, const RenderOptions& o) {
  if (Result<void> ok = check_options(meshes, o); !ok) return ok.error();
  auto ctx = std::make_unique<Context>();
  Context& c = *ctx;
  c.cam = o.camera ? *o.camera
                   : frame_camera(o.frame ? *o.frame : scene_box(meshes), o.view, o.width, o.height,
                                  o.projection, o.zoom, o.target);
  if (o.threads != 0) c.arena = std::make_unique<tbb::task_arena>(static_cast<int>(o.threads));
  c.device.reset(rtcNewDevice("verbose=0"));
  if (!c.device) {
    c.errors.code = rtcGetDeviceError(nullptr);
    return embree_error(c.errors, "starting");
  }
  rtcSetDeviceErrorFunction(c.device.get(), on_embree_error, &c.errors);
  c.prepared.resize(meshes.size());
  c.scene.reset(rtcNewScene(c.device.get()));
  if (!c.scene) return embree_error(c.errors, "creating the scene");
  rtcSetSceneFlags(c.scene.get(), RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(c.scene.get(), RTC_BUILD_QUALITY_MEDIUM);
  Result<void> built;
  const bool single = meshes.size() == 1 && !meshes[0].triangles.empty();
  c.run([&] {
    tbb::parallel_for(size_t{0}, meshes.size(),
                      [&](size_t i) { c.prepared[i] = prepare(meshes[i], single); });
    for (size_t i = 0; i < meshes.size(); ++i) {
      const RenderMesh& m = meshes[i];
      RTCGeometry geom = rtcNewGeometry(c.device.get(), RTC_GEOMETRY_TYPE_TRIANGLE);
      if (!geom) {
        built = embree_error(c.errors, "creating a geometry");
        return;
      }
      rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                 c.prepared[i].world.data(), 0, 3 * sizeof(float),
                                 m.positions.size() / 3);
      auto* idx = static_cast<uint32_t*>(
          rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                  3 * sizeof(uint32_t), m.triangles.size() / 3));
      if (!idx) {
        rtcReleaseGeometry(geom);
        built = embree_error(c.errors, "allocating an index buffer");
        return;
      }
      if (!m.triangles.empty())
        std::memcpy(idx, m.triangles.data(), m.triangles.size() * sizeof(uint32_t));
      rtcCommitGeometry(geom);
      // geomID == i: attached in order to a fresh scene.
      rtcAttachGeometryByID(c.scene.get(), geom, static_cast<unsigned>(i));
      rtcReleaseGeometry(geom);
    }
    rtcCommitScene(c.scene.get());
  });
  if (!built) return built.error();
  if (c.errors.code != RTC_ERROR_NONE) return embree_error(c.errors, "building the BVH");

  Shader& s = c.shader;
  s.meshes = &c.prepared;
  s.ambient = o.ambient;
  for (int j = 0; j < 4; ++j) s.background[j] = o.background[static_cast<size_t>(j)] / 255.0f;
  {
    double l[3];
    for (int j = 0; j < 3; ++j) {
      const auto k = static_cast<size_t>(j);
      l[j] = c.cam.right[k] * o.light[0] + c.cam.up[k] * o.light[1] - c.cam.forward[k] * o.light[2];
    }
    const double len = std::sqrt(l[0] * l[0] + l[1] * l[1] + l[2] * l[2]);
    for (int j = 0; j < 3; ++j) s.light[j] = static_cast<float>(len > 0 ? l[j] / len : 0);
  }
  s.wireframe = o.wireframe;
  s.plain = !o.wireframe;
  for (const RenderMesh& m : meshes)
    if (!m.interior.empty() || !m.vertex_ao.empty() || m.texture) s.plain = false;
  s.single = single;
  s.wire_half_width = o.wire_width / 2;
  std::memcpy(s.wire_color, o.wire_color.data(), sizeof s.wire_color);
  for (size_t j = 0; j < 3; ++j) {
    s.eye[j] = c.cam.eye[j];
    s.right[j] = c.cam.right[j];
    s.up[j] = c.cam.up[j];
    s.forward[j] = c.cam.forward[j];
  }
  s.ortho = c.cam.projection == Projection::kOrthographic;
  s.pixels_per_unit = o.height / (2 * c.cam.half_height);
  return ctx;
}

void init_lane(RTCRayHit16& rh, int lane, const float org[3], const float dir[3]) {
  rh.ray.org_x[lane] = org[0];
  rh.ray.org_y[lane] = org[1];
  rh.ray.org_z[lane] = org[2];
  rh.ray.dir_x[lane] = dir[0];
  rh.ray.dir_y[lane] = dir[1];
  rh.ray.dir_z[lane] = dir[2];
  rh.ray.tnear[lane] = 0;
  rh.ray.tfar[lane] = std::numeric_limits<float>::infinity();
  rh.ray.time[lane] = 0;
  rh.ray.mask[lane] = 0xFFFFFFFFu;
  rh.ray.id[lane] = 0;
  rh.ray.flags[lane] = 0;
  rh.hit.geomID[lane] = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0][lane] = RTC_INVALID_GEOMETRY_ID;
}

// One ray per pixel centre into `img`; `hits` (when not null) gets each pixel's geometry and depth.
// The first pass shaded hit by hit with Shader::shade() (detail::render_reference()).
void first_pass_reference(Context& c, const RenderOptions& o, Image& img, PixelHit* hits) {
  img.width = o.width;
  img.height = o.height;
  img.rgba.assign(size_t{o.width} * o.height * 4, 0);
  const uint32_t tiles_x = (o.width + kTile - 1) / kTile, tiles_y = (o.height + kTile - 1) / kTile;
  auto trace_tile = [&](size_t tile) {
    const uint32_t x0 = static_cast<uint32_t>(tile % tiles_x) * kTile;
    const uint32_t y0 = static_cast<uint32_t>(tile / tiles_x) * kTile;
    const uint32_t x1 = std::min(o.width, x0 + kTile), y1 = std::min(o.height, y0 + kTile);
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    alignas(64) RTCRayHit16 rh;
    alignas(64) int valid[16];
    for (uint32_t by = y0; by < y1; by += 4) {
      for (uint32_t bx = x0; bx < x1; bx += 4) {
        for (int lane = 0; lane < 16; ++lane) {
          const uint32_t x = bx + static_cast<uint32_t>(lane & 3);
          const uint32_t y = by + static_cast<uint32_t>(lane >> 2);
          valid[lane] = (x < x1 && y < y1) ? -1 : 0;
          float org[3] = {0, 0, 0}, dir[3] = {0, 0, 1};
          if (valid[lane]) camera_ray(c.cam, o.width, o.height, x, y, org, dir);
          init_lane(rh, lane, org, dir);
        }
        rtcIntersect16(valid, c.scene.get(), &ctx, &rh);
        for (int lane = 0; lane < 16; ++lane) {
          if (!valid[lane]) continue;
          const uint32_t x = bx + static_cast<uint32_t>(lane & 3);
          const uint32_t y = by + static_cast<uint32_t>(lane >> 2);
          const size_t i = size_t{y} * o.width + x;
          uint8_t* out = &img.rgba[4 * i];
          const Hit h = hit_of(rh, lane);
          if (hits) hits[i] = PixelHit{h.geom, h.t};
          if (h.geom == RTC_INVALID_GEOMETRY_ID) {
            std::memcpy(out, o.background.data(), 4);
            continue;
          }
          float f[4];
          c.shader.shade(h, f);
          for (int j = 0; j < 4; ++j) out[j] = to_byte(f[j]);
        }
      }
    }
  };
  c.run([&] {
    tbb::parallel_for(size_t{0}, size_t{tiles_x} * tiles_y, [&](size_t t) { trace_tile(t); });
  });
}

void first_pass(Context& c, const RenderOptions& o, Image& img, PixelHit* hits) {
  img.width = o.width;
  img.height = o.height;
  // Every pixel is written below: an image of the right size is reused as it is (render_into()),
  // which spares a frame loop the page faults of a fresh buffer (~20 ms at 1024 x 1024 here).
  if (const size_t bytes = size_t{o.width} * o.height * 4; img.rgba.size() != bytes)
    img.rgba.assign(bytes, 0);
  const uint32_t tiles_x = (o.width + kTile - 1) / kTile, tiles_y = (o.height + kTile - 1) / kTile;
  RTCScene traced = c.scene.get();
  const Shader& shader = c.shader;
  // A traced packet waiting for its shading. Zero-initialised (the hit fields of lanes that miss
  // are never left indeterminate: PacketShading::shade()).
  struct Packet {
    alignas(64) RTCRayHit16 rh{};
    alignas(64) int valid[16]{};
    uint32_t bx = 0, by = 0;
    PacketShading ps;
  };
  uint32_t background;
  std::memcpy(&background, o.background.data(), 4);
  auto finish = [&](Packet& pk) {
    PacketShading& ps = pk.ps;
    shade_packet(ps, shader, pk.rh, background);
    const bool full = pk.bx + 4 <= o.width && pk.by + 4 <= o.height;
    for (uint32_t row = 0; row < 4; ++row) {
      const uint32_t y = pk.by + row;
      if (y >= o.height) break;
      uint8_t* out = &img.rgba[4 * (size_t{y} * o.width + pk.bx)];
      const uint32_t n = full ? 4 : std::min(4u, o.width - pk.bx);
      std::memcpy(out, &ps.rgba[4 * row], 4 * size_t{n});
    }
    if (hits)
      for (int lane = 0; lane < 16; ++lane) {
        if (!pk.valid[lane]) continue;
        const uint32_t x = pk.bx + static_cast<uint32_t>(lane & 3);
        const uint32_t y = pk.by + static_cast<uint32_t>(lane >> 2);
        hits[size_t{y} * o.width + x] =
            ps.hit[lane] ? PixelHit{pk.rh.hit.geomID[lane], pk.rh.ray.tfar[lane]} : PixelHit{};
      }
  };
  auto trace_tile = [&](size_t tile) {
    const uint32_t x0 = static_cast<uint32_t>(tile % tiles_x) * kTile;
    const uint32_t y0 = static_cast<uint32_t>(tile / tiles_x) * kTile;
    const uint32_t x1 = std::min(o.width, x0 + kTile), y1 = std::min(o.height, y0 + kTile);
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    // Software pipelined by one packet: packet k is traced and located (its triangles loaded, its
    // normals prefetched) before packet k - 1 is shaded, so the shading finds its normals cached.
    Packet packets[2];
    packets[0].ps.reset();
    packets[1].ps.reset();
    Packet* waiting = nullptr;
    int next = 0;
    for (uint32_t by = y0; by < y1; by += 4) {
      for (uint32_t bx = x0; bx < x1; bx += 4) {
        Packet& pk = packets[next];
        next ^= 1;
        pk.bx = bx;
        pk.by = by;
        for (int lane = 0; lane < 16; ++lane) {
          const uint32_t x = bx + static_cast<uint32_t>(lane & 3);
          const uint32_t y = by + static_cast<uint32_t>(lane >> 2);
          pk.valid[lane] = (x < x1 && y < y1) ? -1 : 0;
          float org[3] = {0, 0, 0}, dir[3] = {0, 0, 1};
          if (pk.valid[lane]) camera_ray(c.cam, o.width, o.height, x, y, org, dir);
          init_lane(pk.rh, lane, org, dir);
        }
        rtcIntersect16(pk.valid, traced, &ctx, &pk.rh);
        locate_packet(pk.ps, shader, pk.rh, pk.valid);
        if (waiting) finish(*waiting);
        waiting = &pk;
      }
    }
    if (waiting) finish(*waiting);
  };
  const size_t tiles = size_t{tiles_x} * tiles_y;
  c.run([&] {
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, tiles, 1),
        [&](const tbb::blocked_range<size_t>& r) {
          for (size_t t = r.begin(); t < r.end(); ++t) trace_tile(t);
        },
        tbb::simple_partitioner());
  });
}

// Pixels of the first pass that are discontinuous with a 4-neighbour (RenderOptions::samples).
void discontinuities(Context& c, const Image& img, const std::vector<PixelHit>& hits,
                     std::vector<uint8_t>& mask) {
  const uint32_t w = img.width, h = img.height;
  mask.assign(size_t{w} * h, 0);
  auto differs = [&](size_t p, size_t q) {
    const PixelHit& a = hits[p];
    const PixelHit& b = hits[q];
    if (a.geom != b.geom) return true;
    if (a.geom == RTC_INVALID_GEOMETRY_ID) return false;
    for (size_t j = 0; j < 3; ++j)
      if (std::abs(int{img.rgba[4 * p + j]} - int{img.rgba[4 * q + j]}) > kColourJump) return true;
    return std::fabs(a.t - b.t) > kDepthJump * std::min(a.t, b.t);
  };
  c.run([&] {
    tbb::parallel_for(uint32_t{0}, h, [&](uint32_t y) {
      for (uint32_t x = 0; x < w; ++x) {
        const size_t p = size_t{y} * w + x;
        mask[p] = (x > 0 && differs(p, p - 1)) || (x + 1 < w && differs(p, p + 1)) ||
                  (y > 0 && differs(p, p - w)) || (y + 1 < h && differs(p, p + w));
      }
    });
  });
}

// A fixed hash of (pixel, cell) -> two jitters in [0, 1) (splitmix64 finaliser).
void jitter(uint32_t x, uint32_t y, uint32_t cell, double& jx, double& jy) {
  uint64_t z = (uint64_t{x} << 40) ^ (uint64_t{y} << 16) ^ cell;
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  jx = static_cast<double>(z >> 40) / 16777216.0;
  jy = static_cast<double>((z >> 16) & 0xFFFFFF) / 16777216.0;
}

// Re-renders the flagged pixels with samples x samples stratified samples each (box filter).
uint64_t supersample(Context& c, const RenderOptions& o, const std::vector<uint8_t>& mask,
                     Image& img) {
  std::vector<uint32_t> pixels;
  if (o.samples <= 1) return 0;  // one sample per pixel: the first pass's centre sample stays
  for (size_t i = 0; i < mask.size(); ++i)
    if (mask[i]) pixels.push_back(static_cast<uint32_t>(i));
  const uint32_t n = o.samples, count = n * n;
  RTCScene traced = c.scene.get();
  const Shader& shader = c.shader;
  auto one = [&](uint32_t i, RTCIntersectContext& ctx, RTCRayHit16& rh, int* valid) {
    const uint32_t x = i % o.width, y = i / o.width;
    double sum[4] = {0, 0, 0, 0};
    for (uint32_t s0 = 0; s0 < count; s0 += 16) {
      for (int lane = 0; lane < 16; ++lane) {
        const uint32_t s = s0 + static_cast<uint32_t>(lane);
        valid[lane] = s < count ? -1 : 0;
        float org[3] = {0, 0, 0}, dir[3] = {0, 0, 1};
        if (valid[lane]) {
          double jx, jy;
          jitter(x, y, s, jx, jy);
          camera_ray_at(c.cam, o.width, o.height, x + ((s % n) + jx) / n, y + ((s / n) + jy) / n,
                        org, dir);
        }
        init_lane(rh, lane, org, dir);
      }
      rtcIntersect16(valid, traced, &ctx, &rh);
      for (int lane = 0; lane < 16; ++lane) {
        if (!valid[lane]) continue;
        float f[4];
        shader.shade(hit_of(rh, lane), f);
        for (int j = 0; j < 4; ++j) sum[j] += f[j];
      }
    }
    uint8_t* out = &img.rgba[4 * size_t{i}];
    for (int j = 0; j < 4; ++j) out[j] = to_byte(static_cast<float>(sum[j] / count));
  };
  c.run([&] {
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, pixels.size(), 64),
        [&](const tbb::blocked_range<size_t>& r) {
          RTCIntersectContext ctx;
          rtcInitIntersectContext(&ctx);
          ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
          alignas(64) RTCRayHit16 rh;
          alignas(64) int valid[16];
          for (size_t k = r.begin(); k < r.end(); ++k) one(pixels[k], ctx, rh, valid);
        },
        tbb::simple_partitioner());
  });
  return pixels.size();
}

double ms_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

Result<Image> detail::render_reference(std::span<const RenderMesh> meshes, const RenderOptions& o) {
  Result<std::unique_ptr<Context>> built = build(meshes, o);
  if (!built) return built.error();
  Context& c = **built;
  Image img;
  const bool aa = o.samples > 1;
  std::vector<PixelHit> hits(aa ? size_t{o.width} * o.height : 0);
  first_pass_reference(c, o, img, aa ? hits.data() : nullptr);
  if (aa || !o.supersample.empty()) {
    std::vector<uint8_t> mask;
    if (aa) discontinuities(c, img, hits, mask);
    if (!o.supersample.empty()) {
      mask.resize(o.supersample.size(), 0);
      for (size_t i = 0; i < mask.size(); ++i) mask[i] = mask[i] || o.supersample[i];
    }
    supersample(c, o, mask, img);
  }
  if (c.errors.code != RTC_ERROR_NONE) return embree_error(c.errors, "tracing rays");
  return img;
}

Result<void> render_into(Image& img, std::span<const RenderMesh> meshes, const RenderOptions& o,
                         RenderTimings* timings) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  Result<std::unique_ptr<Context>> built = build(meshes, o);
  if (!built) return built.error();
  Context& c = **built;
  const auto t1 = Clock::now();
  const bool aa = o.samples > 1;
  std::vector<PixelHit> hits(aa ? size_t{o.width} * o.height : 0);
  first_pass(c, o, img, aa ? hits.data() : nullptr);
  const auto t2 = Clock::now();
  uint64_t extra = 0;
  if (aa || !o.supersample.empty()) {
    std::vector<uint8_t> mask;
    if (aa) discontinuities(c, img, hits, mask);
    if (!o.supersample.empty()) {
      mask.resize(o.supersample.size(), 0);
      for (size_t i = 0; i < mask.size(); ++i) mask[i] = mask[i] || o.supersample[i];
    }
    extra = supersample(c, o, mask, img);
  }
  if (c.errors.code != RTC_ERROR_NONE) return embree_error(c.errors, "tracing rays");
  if (timings) {
    timings->build_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
    timings->trace_ms = std::chrono::duration<double, std::milli>(t2 - t1).count();
    timings->antialias_ms = ms_since(t2);
    timings->supersampled_pixels = extra;
    timings->rays = uint64_t{o.width} * o.height + extra * o.samples * o.samples;
  }
  return {};
}

Result<Image> render(std::span<const RenderMesh> meshes, const RenderOptions& o,
                     RenderTimings* timings) {
  Image img;
  if (Result<void> r = render_into(img, meshes, o, timings); !r) return r.error();
  return img;
}

Result<std::array<Image, 2>> render_pair(std::span<const RenderMesh> a,
                                         std::span<const RenderMesh> b, const RenderOptions& o) {
  Result<std::unique_ptr<Context>> ca = build(a, o);
  if (!ca) return ca.error();
  Result<std::unique_ptr<Context>> cb = build(b, o);
  if (!cb) return cb.error();
  std::array<Image, 2> out;
  std::vector<uint8_t> mask;
  if (o.samples > 1) {
    std::vector<PixelHit> hits(size_t{o.width} * o.height);
    std::vector<uint8_t> mb;
    first_pass(**ca, o, out[0], hits.data());
    discontinuities(**ca, out[0], hits, mask);
    first_pass(**cb, o, out[1], hits.data());
    discontinuities(**cb, out[1], hits, mb);
    for (size_t i = 0; i < mask.size(); ++i) mask[i] = mask[i] || mb[i];
  } else {
    first_pass(**ca, o, out[0], nullptr);
    first_pass(**cb, o, out[1], nullptr);
    mask.assign(size_t{o.width} * o.height, 0);
  }
  for (size_t i = 0; i < o.supersample.size(); ++i) mask[i] = mask[i] || o.supersample[i];
  supersample(**ca, o, mask, out[0]);
  supersample(**cb, o, mask, out[1]);
  if ((*ca)->errors.code != RTC_ERROR_NONE) return embree_error((*ca)->errors, "tracing rays");
  if ((*cb)->errors.code != RTC_ERROR_NONE) return embree_error((*cb)->errors, "tracing rays");
  return out;
}

Result<std::array<Image, 2>> render_pair(const Mesh& a, const Mesh& b,
                                         const RenderOptions& options) {
  for (const Mesh* m : {&a, &b})
    for (const Instance& in : m->instances) {
      const uint64_t end = uint64_t{in.first_triangle} + in.triangle_count;
      if (end > m->triangle_count())
        return Error{Status::kInvalidMesh, "an instance's triangle range is outside the triangles"};
    }
  const std::vector<RenderMesh> ma = render_meshes(a), mb = render_meshes(b);
  return render_pair(ma, mb, options);
}

Result<Image> render(const Mesh& mesh, const RenderOptions& options,
                     std::span<const float> vertex_ao, RenderTimings* timings) {
  Image img;
  if (Result<void> r = render_into(img, mesh, options, vertex_ao, timings); !r) return r.error();
  return img;
}

Result<void> render_into(Image& image, const Mesh& mesh, const RenderOptions& options,
                         std::span<const float> vertex_ao, RenderTimings* timings) {
  if (!vertex_ao.empty() && vertex_ao.size() != mesh.vertex_count())
    return Error{Status::kInvalidArgument, "vertex AO: one value per vertex expected"};
  for (const Instance& in : mesh.instances) {
    const uint64_t end = uint64_t{in.first_triangle} + in.triangle_count;
    if (end > mesh.triangle_count())
      return Error{Status::kInvalidMesh, "an instance's triangle range is outside the triangles"};
  }
  const std::vector<RenderMesh> meshes = render_meshes(mesh, vertex_ao);
  return render_into(image, meshes, options, timings);
}

}  // namespace meshbits
