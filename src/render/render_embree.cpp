// meshbits: the primary-ray renderer (include/meshbits/render/render.hpp) on Embree 3 + TBB.
//
// Pipeline: validate -> per mesh, world-space vertices and smooth vertex normals (area-weighted
// face normals summed in double, surface faces only) -> one Embree triangle geometry per mesh ->
// 32x32 tiles traced in parallel, each as 4x4-pixel packets (rtcIntersect16, coherent) -> shade
// each hit on its own.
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
  if ((m.texture != nullptr) != !m.uv.empty() || (!m.uv.empty() && m.uv.size() != 2 * nv)) {
    m1.append(": a texture needs two uv values per vertex, and uvs need a texture");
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
  for (float v : m.uv)
    if (!std::isfinite(v)) {
      m1.append(": a texture coordinate is not finite");
      return Error{Status::kInvalidMesh, m1};
    }
  return {};
}

Prepared prepare(const RenderMesh& m) {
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
  return p;
}

// Round to nearest (v in 0..1; the same on every thread and run; no libm call per channel).
uint8_t to_byte(float v) {
  if (!(v > 0)) return 0;
  if (v >= 1) return 255;
  return static_cast<uint8_t>(static_cast<int>(v * 255.0f + 0.5f));
}

struct Shader {
  const std::vector<Prepared>* meshes = nullptr;
  float light[3] = {0, 0, 1};  // world, unit
  float ambient = 0.25f;
  std::array<uint8_t, 4> background{};

  void shade(const RTCRayHit16& rh, int lane, uint8_t* out) const {
    const uint32_t g = rh.hit.geomID[lane];
    if (g == RTC_INVALID_GEOMETRY_ID) {
      std::memcpy(out, background.data(), 4);
      return;
    }
    const Prepared& p = (*meshes)[g];
    const RenderMesh& m = *p.src;
    const uint32_t prim = rh.hit.primID[lane];
    const float u = rh.hit.u[lane], v = rh.hit.v[lane], w = 1.0f - u - v;
    const uint32_t* tri = &m.triangles[3 * size_t{prim}];
    const bool interior = !m.interior.empty() && m.interior[prim];
    float n[3];
    const float* n0 = &p.normals[3 * size_t{tri[0]}];
    const float* n1 = &p.normals[3 * size_t{tri[1]}];
    const float* n2 = &p.normals[3 * size_t{tri[2]}];
    for (int j = 0; j < 3; ++j) n[j] = w * n0[j] + u * n1[j] + v * n2[j];
    float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (interior || !(len > 1e-12f)) {
      n[0] = rh.hit.Ng_x[lane];
      n[1] = rh.hit.Ng_y[lane];
      n[2] = rh.hit.Ng_z[lane];
      len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    }
    if (len > 0)
      for (float& c : n) c /= len;
    const float d[3] = {rh.ray.dir_x[lane], rh.ray.dir_y[lane], rh.ray.dir_z[lane]};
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
      const float* t0 = &m.uv[2 * size_t{tri[0]}];
      const float* t1 = &m.uv[2 * size_t{tri[1]}];
      const float* t2 = &m.uv[2 * size_t{tri[2]}];
      const float tu = w * t0[0] + u * t1[0] + v * t2[0];
      const float tv = w * t0[1] + u * t1[1] + v * t2[1];
      const Image& im = *m.texture;
      auto wrap = [](float f, uint32_t size) {
        const float fr = f - std::floor(f);
        const auto i = static_cast<int64_t>(fr * static_cast<float>(size));
        return static_cast<size_t>(std::clamp<int64_t>(i, 0, int64_t{size} - 1));
      };
      const size_t tx = wrap(tu, im.width), ty = wrap(tv, im.height);
      const uint8_t* texel = &im.rgba[4 * (ty * im.width + tx)];
      for (int j = 0; j < 3; ++j) base[j] = static_cast<float>(texel[j]) / 255.0f;
    } else {
      std::memcpy(base, m.color.data(), sizeof base);
    }
    for (int j = 0; j < 3; ++j) out[j] = to_byte(base[j] * shade);
    out[3] = 255;
  }
};

}  // namespace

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

Result<Image> render(std::span<const RenderMesh> meshes, const RenderOptions& o,
                     RenderTimings* timings) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  if (o.width < 1 || o.height < 1 || o.width > kMaxSide || o.height > kMaxSide)
    return Error{Status::kInvalidArgument, "image size must be 1..16384 pixels per side"};
  if (!std::isfinite(o.zoom) || !(o.zoom > 0) || !std::isfinite(o.ambient) || o.ambient < 0 ||
      o.ambient > 1 || !std::isfinite(o.view.azimuth_deg) || !std::isfinite(o.view.elevation_deg))
    return Error{Status::kInvalidArgument, "zoom, ambient (0..1) and the view must be finite"};
  for (float l : o.light)
    if (!std::isfinite(l))
      return Error{Status::kInvalidArgument, "the light direction must be finite"};
  for (size_t i = 0; i < meshes.size(); ++i)
    if (Result<void> v = validate(meshes[i], i); !v) return v.error();
  const Camera cam = o.camera ? *o.camera
                              : frame_camera(o.frame ? *o.frame : scene_box(meshes), o.view,
                                             o.width, o.height, o.projection, o.zoom, o.target);

  std::unique_ptr<tbb::task_arena> arena;
  if (o.threads != 0) arena = std::make_unique<tbb::task_arena>(static_cast<int>(o.threads));
  auto run = [&](auto&& f) {
    if (arena)
      arena->execute(f);
    else
      f();
  };

  EmbreeErrors errors;
  DevicePtr device(rtcNewDevice("verbose=0"));
  if (!device) {
    errors.code = rtcGetDeviceError(nullptr);
    return embree_error(errors, "starting");
  }
  rtcSetDeviceErrorFunction(device.get(), on_embree_error, &errors);
  std::vector<Prepared> prepared(meshes.size());
  ScenePtr scene(rtcNewScene(device.get()));
  if (!scene) return embree_error(errors, "creating the scene");
  rtcSetSceneFlags(scene.get(), RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(scene.get(), RTC_BUILD_QUALITY_MEDIUM);
  Result<void> built;
  run([&] {
    tbb::parallel_for(size_t{0}, meshes.size(),
                      [&](size_t i) { prepared[i] = prepare(meshes[i]); });
    for (size_t i = 0; i < meshes.size(); ++i) {
      const RenderMesh& m = meshes[i];
      RTCGeometry geom = rtcNewGeometry(device.get(), RTC_GEOMETRY_TYPE_TRIANGLE);
      if (!geom) {
        built = embree_error(errors, "creating a geometry");
        return;
      }
      rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                 prepared[i].world.data(), 0, 3 * sizeof(float),
                                 m.positions.size() / 3);
      auto* idx = static_cast<uint32_t*>(
          rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                  3 * sizeof(uint32_t), m.triangles.size() / 3));
      if (!idx) {
        rtcReleaseGeometry(geom);
        built = embree_error(errors, "allocating an index buffer");
        return;
      }
      if (!m.triangles.empty())
        std::memcpy(idx, m.triangles.data(), m.triangles.size() * sizeof(uint32_t));
      rtcCommitGeometry(geom);
      // geomID == i: attached in order to a fresh scene.
      rtcAttachGeometryByID(scene.get(), geom, static_cast<unsigned>(i));
      rtcReleaseGeometry(geom);
    }
    rtcCommitScene(scene.get());
  });
  if (!built) return built.error();
  if (errors.code != RTC_ERROR_NONE) return embree_error(errors, "building the BVH");
  const auto t1 = Clock::now();

  Shader shader;
  shader.meshes = &prepared;
  shader.ambient = o.ambient;
  shader.background = o.background;
  {
    double l[3];
    for (int j = 0; j < 3; ++j) {
      const auto k = static_cast<size_t>(j);
      l[j] = cam.right[k] * o.light[0] + cam.up[k] * o.light[1] - cam.forward[k] * o.light[2];
    }
    const double len = std::sqrt(l[0] * l[0] + l[1] * l[1] + l[2] * l[2]);
    for (int j = 0; j < 3; ++j) shader.light[j] = static_cast<float>(len > 0 ? l[j] / len : 0);
  }

  Image img;
  img.width = o.width;
  img.height = o.height;
  img.rgba.assign(size_t{o.width} * o.height * 4, 0);
  const uint32_t tiles_x = (o.width + kTile - 1) / kTile, tiles_y = (o.height + kTile - 1) / kTile;
  RTCScene traced = scene.get();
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
          if (valid[lane]) camera_ray(cam, o.width, o.height, x, y, org, dir);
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
        rtcIntersect16(valid, traced, &ctx, &rh);
        for (int lane = 0; lane < 16; ++lane) {
          if (!valid[lane]) continue;
          const uint32_t x = bx + static_cast<uint32_t>(lane & 3);
          const uint32_t y = by + static_cast<uint32_t>(lane >> 2);
          shader.shade(rh, lane, &img.rgba[4 * (size_t{y} * o.width + x)]);
        }
      }
    }
  };
  const size_t tiles = size_t{tiles_x} * tiles_y;
  run([&] {
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, tiles, 1),
        [&](const tbb::blocked_range<size_t>& r) {
          for (size_t t = r.begin(); t < r.end(); ++t) trace_tile(t);
        },
        tbb::simple_partitioner());
  });
  if (errors.code != RTC_ERROR_NONE) return embree_error(errors, "tracing rays");
  if (timings) {
    timings->build_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
    timings->trace_ms = std::chrono::duration<double, std::milli>(Clock::now() - t1).count();
  }
  return img;
}

Result<Image> render(const Mesh& mesh, const RenderOptions& options,
                     std::span<const float> vertex_ao, RenderTimings* timings) {
  if (!vertex_ao.empty() && vertex_ao.size() != mesh.vertex_count())
    return Error{Status::kInvalidArgument, "vertex AO: one value per vertex expected"};
  for (const Instance& in : mesh.instances) {
    const uint64_t end = uint64_t{in.first_triangle} + in.triangle_count;
    if (end > mesh.triangle_count())
      return Error{Status::kInvalidMesh, "an instance's triangle range is outside the triangles"};
  }
  const std::vector<RenderMesh> meshes = render_meshes(mesh, vertex_ao);
  return render(meshes, options, timings);
}

}  // namespace meshbits
