// meshbits: ambient-occlusion baker (include/meshbits/ao/bake_ao.hpp) on Embree 3 + TBB.
//
// Pipeline: validate -> position groups -> placements (distinct instance transforms) -> exact
// group normals -> one "unit" (origin, normal, sampling key) per (group, placement) -> Embree
// scene (flat for one identity placement, else one instanced sub-scene per distinct triangle set)
// -> trace every unit's rays as 16-wide packets (rtcOccluded16, incoherent) in parallel over
// units -> per group, escaped rays / traced rays.
//
// Determinism: a unit's rays depend only on its group's position bits, the placement transform,
// the canonical normal and the options; each unit is traced by one thread in one fixed packet
// order, and the per-group reduction adds integers. So thread count and scheduling cannot change
// the output, and neither can vertex or triangle order (normals are summed in fixed point).

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <new>
#include <numeric>
#include <string>
#include <thread>
#include <unordered_map>
#include <utility>
#include <vector>

#include "meshbits/ao/bake_ao.hpp"
#include "meshbits/core/bit_cast.hpp"

namespace meshbits {
namespace {

// Below this many rays the bake runs on the calling thread only (TBB start-up would dominate).
constexpr uint64_t kParallelRays = 1u << 15;
// Rays per parallel task: large enough to amortise scheduling, small enough for prompt
// cancellation and progress (~1 ms at 20 Mrays/s).
constexpr uint64_t kRaysPerTask = 1u << 14;
constexpr auto kProgressInterval = std::chrono::milliseconds(100);

using Range = std::pair<uint32_t, uint32_t>;  // [first, end) in triangles

struct Placement {
  std::array<float, 16> transform;
  uint64_t key = 0;                // ao_placement_key
  std::vector<Range> ranges;       // sorted, disjoint, non-empty
  std::vector<std::string> names;  // instance names, for messages
  uint32_t subscene = 0;
};

struct Unit {
  float origin[3];
  float normal[3];
  uint64_t key;
  uint32_t group;
};

// Position groups: vertices with bit-identical xyz. group_of[v] in first-appearance order.
struct Groups {
  std::vector<uint32_t> group_of;
  std::vector<uint32_t> first_vertex;
};

struct PositionKey {
  uint32_t x, y, z;
  bool operator==(const PositionKey&) const = default;
  bool operator<(const PositionKey& o) const {
    return x != o.x ? x < o.x : (y != o.y ? y < o.y : z < o.z);
  }
};
struct PositionKeyHash {
  size_t operator()(const PositionKey& k) const {
    return static_cast<size_t>(ao_mix64(k.x ^ (uint64_t{k.y} << 32)) ^ k.z * 0x9e3779b97f4a7c15ull);
  }
};

PositionKey position_key(const float* p) {
  return {meshbits::bit_cast<uint32_t>(p[0]), meshbits::bit_cast<uint32_t>(p[1]),
          meshbits::bit_cast<uint32_t>(p[2])};
}

Groups position_groups(const Mesh& mesh) {
  const size_t n = mesh.vertex_count();
  Groups g;
  g.group_of.resize(n);
  std::unordered_map<PositionKey, uint32_t, PositionKeyHash> map;
  map.reserve(n);
  for (size_t v = 0; v < n; ++v) {
    auto [it, inserted] = map.try_emplace(position_key(&mesh.positions[3 * v]),
                                          static_cast<uint32_t>(g.first_vertex.size()));
    if (inserted) g.first_vertex.push_back(static_cast<uint32_t>(v));
    g.group_of[v] = it->second;
  }
  return g;
}

Result<void> validate(const Mesh& mesh) {
  if (mesh.positions.size() % 3 != 0)
    return {Status::kInvalidMesh, "mesh has " + std::to_string(mesh.positions.size()) +
                                      " position floats, not a multiple of 3 (x, y, z per vertex)"};
  if (mesh.triangles.size() % 3 != 0)
    return {Status::kInvalidMesh, "mesh has " + std::to_string(mesh.triangles.size()) +
                                      " triangle indices, not a multiple of 3"};
  if (mesh.vertex_count() > std::numeric_limits<uint32_t>::max() ||
      mesh.triangle_count() > std::numeric_limits<uint32_t>::max())
    return {Status::kInvalidMesh, "mesh has more than 2^32 - 1 vertices or triangles"};
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    if (!std::isfinite(mesh.positions[i]))
      return {Status::kInvalidMesh, "vertex " + std::to_string(i / 3) +
                                        " has a non-finite coordinate (NaN or Inf); AO needs "
                                        "finite positions (repair or remove that vertex)"};
  }
  const size_t nv = mesh.vertex_count();
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    if (mesh.triangles[i] >= nv)
      return {Status::kInvalidMesh, "triangle " + std::to_string(i / 3) + " uses vertex " +
                                        std::to_string(mesh.triangles[i]) + " but the mesh has " +
                                        std::to_string(nv) + " vertices"};
  }
  const uint64_t nt = mesh.triangle_count();
  for (size_t i = 0; i < mesh.instances.size(); ++i) {
    const Instance& inst = mesh.instances[i];
    const std::string what = "instance " + std::to_string(i) +
                             (inst.name.empty() ? std::string() : " ('" + inst.name + "')");
    if (uint64_t{inst.first_triangle} + inst.triangle_count > nt)
      return {Status::kInvalidMesh,
              what + " draws triangles " + std::to_string(inst.first_triangle) + ".." +
                  std::to_string(uint64_t{inst.first_triangle} + inst.triangle_count) +
                  " but the mesh has " + std::to_string(nt) + " triangles"};
    for (float f : inst.transform) {
      if (!std::isfinite(f))
        return {Status::kInvalidMesh, what + " has a non-finite transform entry"};
    }
  }
  return {};
}

// Distinct transforms, each with the union of the triangle ranges its instances draw.
std::vector<Placement> make_placements(const Mesh& mesh) {
  std::vector<Placement> out;
  if (mesh.instances.empty()) {
    Placement p;
    p.transform = Instance{}.transform;
    p.key = 0;
    if (mesh.triangle_count() > 0)
      p.ranges.push_back({0, static_cast<uint32_t>(mesh.triangle_count())});
    out.push_back(std::move(p));
  } else {
    std::map<std::array<uint32_t, 16>, size_t> index;
    for (const Instance& inst : mesh.instances) {
      std::array<uint32_t, 16> bits;
      for (int i = 0; i < 16; ++i)
        bits[static_cast<size_t>(i)] =
            meshbits::bit_cast<uint32_t>(inst.transform[static_cast<size_t>(i)]);
      auto [it, inserted] = index.try_emplace(bits, out.size());
      if (inserted) {
        Placement p;
        p.transform = inst.transform;
        p.key = ao_placement_key(inst.transform.data());
        out.push_back(std::move(p));
      }
      Placement& p = out[it->second];
      if (inst.triangle_count > 0)
        p.ranges.push_back({inst.first_triangle, inst.first_triangle + inst.triangle_count});
      p.names.push_back(inst.name);
    }
  }
  for (Placement& p : out) {
    std::sort(p.ranges.begin(), p.ranges.end());
    std::vector<Range> merged;
    for (const Range& r : p.ranges) {
      if (!merged.empty() && r.first <= merged.back().second)
        merged.back().second = std::max(merged.back().second, r.second);
      else
        merged.push_back(r);
    }
    p.ranges = std::move(merged);
  }
  std::erase_if(out, [](const Placement& p) { return p.ranges.empty(); });
  return out;
}

// Exact, order-independent sums of face cross products per group. Each face's cross product is
// computed in double from its corners rotated to start at the smallest position key, then
// converted to fixed point (2^-62 of diagonal^2 resolution) and summed in 128-bit integers.
class NormalAccumulator {
 public:
  NormalAccumulator(const Mesh& mesh, const Groups& groups) : mesh_(mesh), groups_(groups) {
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t v = 0; v < mesh.vertex_count(); ++v) {
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], double{mesh.positions[3 * v + static_cast<size_t>(a)]});
        hi[a] = std::max(hi[a], double{mesh.positions[3 * v + static_cast<size_t>(a)]});
      }
    }
    double d2 = 0;
    for (int a = 0; a < 3; ++a) d2 += (hi[a] - lo[a]) * (hi[a] - lo[a]);
    // |cross component| <= |e1| |e2| <= diag^2: scale so that it stays below 2^62.
    int e = 0;
    std::frexp(d2 > 0 ? d2 : 1.0, &e);  // d2 < 2^e
    scale_ = std::ldexp(1.0, 62 - e);
    sum_.resize(groups.first_vertex.size());
    touched_.resize(groups.first_vertex.size());
  }

  // Reset what the previous placement touched: O(its groups), not O(all groups).
  void clear() {
    for (uint32_t g : touched_list_) {
      sum_[g] = {};
      touched_[g] = 0;
    }
    touched_list_.clear();
  }

  void add_triangle(size_t t) {
    const uint32_t* tri = &mesh_.triangles[3 * t];
    PositionKey k[3];
    for (int c = 0; c < 3; ++c) k[c] = position_key(&mesh_.positions[3 * size_t{tri[c]}]);
    int first = 0;
    if (k[1] < k[first]) first = 1;
    if (k[2] < k[first]) first = 2;
    const float* p0 = &mesh_.positions[3 * size_t{tri[first]}];
    const float* p1 = &mesh_.positions[3 * size_t{tri[(first + 1) % 3]}];
    const float* p2 = &mesh_.positions[3 * size_t{tri[(first + 2) % 3]}];
    const double e1[3] = {double{p1[0]} - p0[0], double{p1[1]} - p0[1], double{p1[2]} - p0[2]};
    const double e2[3] = {double{p2[0]} - p0[0], double{p2[1]} - p0[1], double{p2[2]} - p0[2]};
    const double c[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                         e1[0] * e2[1] - e1[1] * e2[0]};
    const __int128 q[3] = {static_cast<__int128>(static_cast<int64_t>(c[0] * scale_)),
                           static_cast<__int128>(static_cast<int64_t>(c[1] * scale_)),
                           static_cast<__int128>(static_cast<int64_t>(c[2] * scale_))};
    for (int corner = 0; corner < 3; ++corner) {
      const uint32_t g = groups_.group_of[tri[corner]];
      if (!touched_[g]) {
        touched_[g] = 1;
        touched_list_.push_back(g);
      }
      for (int a = 0; a < 3; ++a) sum_[g][static_cast<size_t>(a)] += q[a];
    }
  }

  // Groups used by the triangles added since clear(), ascending.
  const std::vector<uint32_t>& touched_groups() {
    if (touched_list_.size() == sum_.size())  // all groups (the common case): no sort needed
      std::iota(touched_list_.begin(), touched_list_.end(), 0u);
    else
      std::sort(touched_list_.begin(), touched_list_.end());
    return touched_list_;
  }
  // Unnormalised local-space normal (any positive scale).
  std::array<double, 3> sum(uint32_t g) const {
    return {static_cast<double>(sum_[g][0]), static_cast<double>(sum_[g][1]),
            static_cast<double>(sum_[g][2])};
  }

 private:
  const Mesh& mesh_;
  const Groups& groups_;
  double scale_ = 1;
  std::vector<std::array<__int128, 3>> sum_;
  std::vector<uint8_t> touched_;
  std::vector<uint32_t> touched_list_;
};

// Cofactor matrix of the upper 3x3 of a column-major 4x4 (= det * inverse transpose), times
// sign(det): maps local normals to world normals, keeps them outward under mirroring.
std::array<double, 9> normal_matrix(const std::array<float, 16>& m, double* det_out) {
  auto a = [&](int row, int col) { return double{m[static_cast<size_t>(col * 4 + row)]}; };
  std::array<double, 9> c{};  // row-major cofactors
  for (int r = 0; r < 3; ++r) {
    for (int col = 0; col < 3; ++col) {
      const int r1 = (r + 1) % 3, r2 = (r + 2) % 3, c1 = (col + 1) % 3, c2 = (col + 2) % 3;
      c[static_cast<size_t>(r * 3 + col)] = a(r1, c1) * a(r2, c2) - a(r1, c2) * a(r2, c1);
    }
  }
  const double det = a(0, 0) * c[0] + a(0, 1) * c[1] + a(0, 2) * c[2];
  *det_out = det;
  if (det < 0)
    for (double& x : c) x = -x;
  return c;
}

// ---- Embree ----------------------------------------------------------------------------------

struct EmbreeErrors {
  std::mutex mutex;  // Embree may report from several worker threads at once
  RTCError code = RTC_ERROR_NONE;
  std::string message;
};

void on_embree_error(void* user, RTCError code, const char* str) {
  auto* e = static_cast<EmbreeErrors*>(user);
  std::lock_guard<std::mutex> lock(e->mutex);
  if (e->code != RTC_ERROR_NONE) return;  // keep the first
  e->code = code;
  e->message = str ? str : "";
}

struct DeviceDeleter {
  void operator()(RTCDevice d) const { rtcReleaseDevice(d); }
};
struct SceneDeleter {
  void operator()(RTCScene s) const { rtcReleaseScene(s); }
};
using DevicePtr = std::unique_ptr<RTCDeviceTy, DeviceDeleter>;
using ScenePtr = std::unique_ptr<RTCSceneTy, SceneDeleter>;

Error embree_error(const EmbreeErrors& e, const char* during) {
  const std::string what =
      std::string("Embree failed while ") + during + ": " +
      (e.message.empty() ? "error code " + std::to_string(int(e.code)) : e.message);
  switch (e.code) {
    case RTC_ERROR_OUT_OF_MEMORY:
      return {Status::kUnsupported, what + " (out of memory: the mesh is too large to bake here)"};
    case RTC_ERROR_UNSUPPORTED_CPU:
      return {Status::kUnsupported, what + " (this CPU lacks SSE2, which Embree requires)"};
    default:
      return {Status::kInvalidMesh, what};
  }
}

// Everything the trace loop needs; owns the Embree objects.
struct Scene {
  EmbreeErrors errors;
  DevicePtr device;
  std::vector<float> vertices;  // padded copy of the positions (Embree reads 16 bytes per vertex)
  std::vector<ScenePtr> subscenes;
  ScenePtr top;
  RTCScene traced = nullptr;
};

Result<void> build_scene(const Mesh& mesh, std::vector<Placement>& placements, Scene& s) {
  s.device.reset(rtcNewDevice("verbose=0"));
  if (!s.device) {
    EmbreeErrors e;
    e.code = rtcGetDeviceError(nullptr);
    e.message = "could not create the device";
    return embree_error(e, "starting");
  }
  rtcSetDeviceErrorFunction(s.device.get(), on_embree_error, &s.errors);

  s.vertices.assign(mesh.positions.size() + 4, 0.0f);
  std::copy(mesh.positions.begin(), mesh.positions.end(), s.vertices.begin());

  std::map<std::vector<Range>, uint32_t> distinct;
  for (Placement& p : placements) {
    auto [it, inserted] = distinct.try_emplace(p.ranges, static_cast<uint32_t>(s.subscenes.size()));
    p.subscene = it->second;
    if (!inserted) continue;
    size_t count = 0;
    for (const Range& r : p.ranges) count += r.second - r.first;
    RTCScene scene = rtcNewScene(s.device.get());
    if (!scene) return embree_error(s.errors, "creating a scene");
    s.subscenes.emplace_back(scene);
    rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_MEDIUM);
    RTCGeometry geom = rtcNewGeometry(s.device.get(), RTC_GEOMETRY_TYPE_TRIANGLE);
    if (!geom) return embree_error(s.errors, "creating the triangle geometry");
    rtcSetGeometryBuildQuality(geom, RTC_BUILD_QUALITY_MEDIUM);
    rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                               s.vertices.data(), 0, 3 * sizeof(float), mesh.vertex_count());
    auto* idx = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(
        geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), count));
    if (!idx) {
      rtcReleaseGeometry(geom);
      return embree_error(s.errors, "allocating the index buffer");
    }
    for (const Range& r : p.ranges) {
      std::memcpy(idx, &mesh.triangles[3 * size_t{r.first}],
                  3 * sizeof(uint32_t) * (r.second - r.first));
      idx += 3 * size_t{r.second - r.first};
    }
    rtcCommitGeometry(geom);
    rtcAttachGeometry(scene, geom);
    rtcReleaseGeometry(geom);
    rtcCommitScene(scene);
    if (s.errors.code != RTC_ERROR_NONE) return embree_error(s.errors, "building the BVH");
  }

  if (placements.size() == 1 && placements[0].key == 0) {
    s.traced = s.subscenes[0].get();
    return {};
  }
  s.top.reset(rtcNewScene(s.device.get()));
  if (!s.top) return embree_error(s.errors, "creating the top-level scene");
  rtcSetSceneBuildQuality(s.top.get(), RTC_BUILD_QUALITY_MEDIUM);
  for (const Placement& p : placements) {
    RTCGeometry inst = rtcNewGeometry(s.device.get(), RTC_GEOMETRY_TYPE_INSTANCE);
    if (!inst) return embree_error(s.errors, "creating an instance");
    rtcSetGeometryInstancedScene(inst, s.subscenes[p.subscene].get());
    rtcSetGeometryTransform(inst, 0, RTC_FORMAT_FLOAT4X4_COLUMN_MAJOR, p.transform.data());
    rtcCommitGeometry(inst);
    rtcAttachGeometry(s.top.get(), inst);
    rtcReleaseGeometry(inst);
  }
  rtcCommitScene(s.top.get());
  if (s.errors.code != RTC_ERROR_NONE) return embree_error(s.errors, "building the instance BVH");
  s.traced = s.top.get();
  return {};
}

// Escaped rays of one unit: `rays` directions in packets of 16.
uint32_t trace_unit(RTCScene scene, const AoHemisphereSampler& sampler, const Unit& u, float tfar) {
  const AoHemisphereSampler::Frame frame = sampler.frame(u.key, u.normal);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
  RTCRay16 ray;
  alignas(64) int valid[16];
  for (int j = 0; j < 16; ++j) {
    ray.org_x[j] = u.origin[0];
    ray.org_y[j] = u.origin[1];
    ray.org_z[j] = u.origin[2];
    ray.tnear[j] = 0.0f;
    ray.time[j] = 0.0f;
    ray.mask[j] = ~0u;
    ray.id[j] = 0;
    ray.flags[j] = 0;
  }
  const uint32_t n = sampler.size();
  uint32_t escaped = 0;
  for (uint32_t first = 0; first < n; first += 16) {
    const uint32_t count = std::min(16u, n - first);
    sampler.directions(frame, first, count, ray.dir_x, ray.dir_y, ray.dir_z);
    for (uint32_t j = 0; j < 16; ++j) {
      valid[j] = j < count ? -1 : 0;
      ray.tfar[j] = tfar;
    }
    for (uint32_t j = count; j < 16; ++j) ray.dir_x[j] = ray.dir_y[j] = 0, ray.dir_z[j] = 1;
    rtcOccluded16(valid, scene, &context, &ray);
    for (uint32_t j = 0; j < count; ++j) escaped += ray.tfar[j] >= 0.0f ? 1u : 0u;
  }
  return escaped;
}

struct Prepared {
  Groups groups;
  std::vector<Placement> placements;
  std::vector<Unit> units;
  std::vector<uint8_t> drawn;  // per group: used by a face of some placement
  double diagonal = 0;         // world bounding-box diagonal of the drawn scene
};

// Groups, placements, normals and ray origins. `with_units` false: normals only (identity).
Result<Prepared> prepare(const Mesh& mesh, const AoOptions& options) {
  Prepared pr;
  pr.groups = position_groups(mesh);
  pr.placements = make_placements(mesh);
  const size_t ng = pr.groups.first_vertex.size();
  pr.drawn.assign(ng, 0);

  struct Pending {
    uint32_t group;
    float position[3];  // world
    float normal[3];    // world, unit
  };
  std::vector<std::vector<Pending>> pending(pr.placements.size());
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  NormalAccumulator acc(mesh, pr.groups);
  for (size_t pi = 0; pi < pr.placements.size(); ++pi) {
    const Placement& p = pr.placements[pi];
    double det = 1;
    const std::array<double, 9> nm = normal_matrix(p.transform, &det);
    if (!(std::fabs(det) > 0) || !std::isfinite(det)) {
      std::string names;
      for (const std::string& n : p.names) names += (names.empty() ? "'" : ", '") + n + "'";
      return {Status::kUnsupported, "instance " + names +
                                        " has a singular transform (zero scale); AO needs "
                                        "invertible node transforms"};
    }
    acc.clear();
    for (const Range& r : p.ranges)
      for (uint32_t t = r.first; t < r.second; ++t) acc.add_triangle(t);
    const auto& m = p.transform;
    for (uint32_t g : acc.touched_groups()) {
      pr.drawn[g] = 1;
      const float* q = &mesh.positions[3 * size_t{pr.groups.first_vertex[g]}];
      double w[3];
      for (int a = 0; a < 3; ++a) {
        const auto ua = static_cast<size_t>(a);
        w[a] = double{m[ua]} * q[0] + double{m[4 + ua]} * q[1] + double{m[8 + ua]} * q[2] +
               double{m[12 + ua]};
        if (p.key == 0) w[a] = q[a];  // identity: exact
        lo[a] = std::min(lo[a], w[a]);
        hi[a] = std::max(hi[a], w[a]);
      }
      const std::array<double, 3> s = acc.sum(g);
      double n[3];
      for (int a = 0; a < 3; ++a) {
        const auto ua = static_cast<size_t>(a);
        n[a] = nm[3 * ua] * s[0] + nm[3 * ua + 1] * s[1] + nm[3 * ua + 2] * s[2];
      }
      const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      if (!(len > 0) || !std::isfinite(len)) continue;  // zero area: no hemisphere
      Pending u;
      u.group = g;
      for (int a = 0; a < 3; ++a) {
        u.position[a] = static_cast<float>(w[a]);
        u.normal[a] = static_cast<float>(n[a] / len);
      }
      pending[pi].push_back(u);
    }
  }
  double d2 = 0;
  for (int a = 0; a < 3; ++a)
    if (hi[a] >= lo[a]) d2 += (hi[a] - lo[a]) * (hi[a] - lo[a]);
  pr.diagonal = std::sqrt(d2);

  const double offset = double{options.bias} * pr.diagonal;
  for (size_t pi = 0; pi < pr.placements.size(); ++pi) {
    for (const Pending& pd : pending[pi]) {
      Unit u;
      u.group = pd.group;
      float origin[3];
      for (int a = 0; a < 3; ++a) {
        origin[a] = static_cast<float>(double{pd.position[a]} + offset * pd.normal[a]);
        u.origin[a] = origin[a];
        u.normal[a] = pd.normal[a];
      }
      u.key =
          ao_group_key(options.seed, &mesh.positions[3 * size_t{pr.groups.first_vertex[pd.group]}],
                       pr.placements[pi].key);
      pr.units.push_back(u);
    }
  }
  return pr;
}

Result<void> check_options(const AoOptions& o) {
  if (o.rays < 1 || o.rays > kAoMaxRays)
    return {Status::kInvalidArgument,
            "rays must be in 1.." + std::to_string(kAoMaxRays) + ", got " + std::to_string(o.rays)};
  if (!std::isfinite(o.bias) || o.bias < 0 || o.bias > kAoMaxBias)
    return {Status::kInvalidArgument,
            "bias must be a value in 0..1 (a fraction of the bounding-box diagonal, default 1e-4)"};
  if (!std::isfinite(o.max_distance) || o.max_distance < 0 || o.max_distance > kAoMaxDistance)
    return {Status::kInvalidArgument,
            "max_distance must be a value in 0..1e6 (a fraction of the bounding-box diagonal; 0 = "
            "infinite)"};
  return {};
}

Result<std::vector<float>> bake(const Mesh& mesh, const AoOptions& options) {
  if (auto ok = check_options(options); !ok) return ok.error();
  if (auto ok = validate(mesh); !ok) return ok.error();
  std::vector<float> ao(mesh.vertex_count(), 1.0f);
  auto finish_progress = [&]() -> Result<std::vector<float>> {
    if (options.progress && !options.progress(1.0))
      return Error{Status::kCancelled, "AO bake cancelled by the caller"};
    return std::move(ao);
  };
  if (mesh.triangle_count() == 0) return finish_progress();

  Result<Prepared> prepared = prepare(mesh, options);
  if (!prepared) return prepared.error();
  Prepared& pr = *prepared;
  if (pr.units.empty()) return finish_progress();

  const unsigned threads = options.threads;
  const uint64_t total_rays = uint64_t{options.rays} * pr.units.size();
  const bool parallel = threads != 1 && total_rays >= kParallelRays;
  std::unique_ptr<tbb::task_arena> arena;  // also bounds the threads of Embree's BVH build
  if (parallel || threads != 0)
    arena = std::make_unique<tbb::task_arena>(threads == 0 ? tbb::task_arena::automatic
                                                           : static_cast<int>(threads));
  auto run = [&](auto&& f) {
    if (arena)
      arena->execute(f);
    else
      f();
  };

  Scene scene;
  Result<void> built;
  run([&] { built = build_scene(mesh, pr.placements, scene); });
  if (!built) return built.error();

  const float tfar = options.max_distance > 0
                         ? static_cast<float>(double{options.max_distance} * pr.diagonal)
                         : std::numeric_limits<float>::infinity();
  const AoHemisphereSampler sampler(options.rays);
  std::vector<uint32_t> escaped(pr.units.size());
  std::atomic<uint64_t> done{0};
  std::atomic<bool> cancelled{false};
  const std::thread::id caller = std::this_thread::get_id();
  auto last_report = std::chrono::steady_clock::now();
  const size_t grain = static_cast<size_t>(std::max<uint64_t>(1, kRaysPerTask / options.rays));

  auto body = [&](size_t begin, size_t end) {
    if (cancelled.load(std::memory_order_relaxed)) return;
    for (size_t i = begin; i < end; ++i)
      escaped[i] = trace_unit(scene.traced, sampler, pr.units[i], tfar);
    const uint64_t d =
        done.fetch_add(uint64_t{options.rays} * (end - begin), std::memory_order_relaxed) +
        uint64_t{options.rays} * (end - begin);
    if (options.progress && std::this_thread::get_id() == caller) {
      const auto now = std::chrono::steady_clock::now();
      if (now - last_report >= kProgressInterval) {
        last_report = now;
        if (!options.progress(static_cast<double>(d) / static_cast<double>(total_rays)))
          cancelled.store(true, std::memory_order_relaxed);
      }
    }
  };
  if (parallel) {
    run([&] {
      tbb::parallel_for(
          tbb::blocked_range<size_t>(0, pr.units.size(), grain),
          [&](const tbb::blocked_range<size_t>& r) { body(r.begin(), r.end()); },
          tbb::simple_partitioner());
    });
  } else {
    for (size_t b = 0; b < pr.units.size() && !cancelled.load(); b += grain)
      body(b, std::min(pr.units.size(), b + grain));
  }
  if (cancelled.load()) return Error{Status::kCancelled, "AO bake cancelled by the caller"};
  if (scene.errors.code != RTC_ERROR_NONE) return embree_error(scene.errors, "tracing rays");

  // Per group: escaped / traced over all its placements, in unit order (integers: exact).
  const size_t ng = pr.groups.first_vertex.size();
  std::vector<uint64_t> group_escaped(ng, 0), group_units(ng, 0);
  for (size_t i = 0; i < pr.units.size(); ++i) {
    group_escaped[pr.units[i].group] += escaped[i];
    group_units[pr.units[i].group] += 1;
  }
  std::vector<float> group_ao(ng, 1.0f);
  for (size_t g = 0; g < ng; ++g) {
    if (group_units[g] == 0) continue;
    group_ao[g] = static_cast<float>(static_cast<double>(group_escaped[g]) /
                                     (static_cast<double>(group_units[g]) * options.rays));
  }
  for (size_t v = 0; v < ao.size(); ++v) ao[v] = group_ao[pr.groups.group_of[v]];
  return finish_progress();
}

}  // namespace

Result<std::vector<float>> bake_ao(const Mesh& mesh, const AoOptions& options) {
  try {
    return bake(mesh, options);
  } catch (const std::bad_alloc&) {
    return Error{Status::kUnsupported,
                 "out of memory while baking AO (the mesh is too large, "
                 "or try fewer threads)"};
  }
}

Result<std::vector<float>> ao_vertex_normals(const Mesh& mesh) {
  try {
    if (auto ok = validate(mesh); !ok) return ok.error();
    const Groups groups = position_groups(mesh);
    NormalAccumulator acc(mesh, groups);
    acc.clear();
    for (size_t t = 0; t < mesh.triangle_count(); ++t) acc.add_triangle(t);
    const size_t ng = groups.first_vertex.size();
    std::vector<float> group_normal(3 * ng, 0.0f);
    for (uint32_t g = 0; g < ng; ++g) {
      const std::array<double, 3> s = acc.sum(g);
      const double len = std::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
      if (!(len > 0) || !std::isfinite(len)) continue;
      for (size_t a = 0; a < 3; ++a) group_normal[3 * g + a] = static_cast<float>(s[a] / len);
    }
    std::vector<float> out(mesh.positions.size());
    for (size_t v = 0; v < mesh.vertex_count(); ++v)
      for (size_t a = 0; a < 3; ++a) out[3 * v + a] = group_normal[3 * groups.group_of[v] + a];
    return out;
  } catch (const std::bad_alloc&) {
    return Error{Status::kUnsupported, "out of memory while computing vertex normals"};
  }
}

}  // namespace meshbits
