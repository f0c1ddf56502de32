// The C API tests' fixture (capi_fixture.h): the C++ side of what the C tests compare with.
#include "capi_fixture.h"

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <span>
#include <string>
#include <vector>

#include "meshbits/ao/encode_ao.hpp"
#include "meshbits/fracture/encode_fracture.hpp"
#include "meshbits/fracture/recipe.hpp"
#include "testing/plane_boolean_engine.hpp"
#include "testing/simple_obj.hpp"

namespace {

std::string g_error;

int failed(const meshbits::Error& e) {
  g_error = e.message;
  return static_cast<int>(e.status);
}

std::span<float> positions(fx_mesh* m) { return {m->positions, m->vertex_count * 3}; }
std::span<const uint32_t> triangles(const fx_mesh* m) {
  return {m->triangles, m->triangle_count * 3};
}

}  // namespace

extern "C" {

int fx_load_mesh(const char* file, fx_mesh* out) {
  meshbits::Mesh mesh;
  std::string why;
  const std::string path = std::string(MESHBITS_DATA_DIR) + "/meshes/" + file;
  if (!meshbits::testing::read_simple_obj(path, mesh, &why)) {
    g_error = path + ": " + why;
    return static_cast<int>(meshbits::Status::kParseError);
  }
  out->vertex_count = mesh.vertex_count();
  out->triangle_count = mesh.triangle_count();
  out->positions = static_cast<float*>(std::malloc(mesh.positions.size() * sizeof(float)));
  out->triangles = static_cast<uint32_t*>(std::malloc(mesh.triangles.size() * sizeof(uint32_t)));
  if (!out->positions || !out->triangles) std::abort();
  std::memcpy(out->positions, mesh.positions.data(), mesh.positions.size() * sizeof(float));
  std::memcpy(out->triangles, mesh.triangles.data(), mesh.triangles.size() * sizeof(uint32_t));
  return 0;
}

void fx_mesh_free(fx_mesh* mesh) {
  std::free(mesh->positions);
  std::free(mesh->triangles);
  *mesh = fx_mesh{};
}

int fx_encode_ao(fx_mesh* mesh, const char* name, unsigned bits) {
  const std::span<float> p = positions(mesh);
  float lo = INFINITY, hi = -INFINITY;
  for (size_t v = 0; v < mesh->vertex_count; ++v) {
    lo = std::fmin(lo, p[3 * v + 1]);
    hi = std::fmax(hi, p[3 * v + 1]);
  }
  std::vector<float> ao(mesh->vertex_count);
  for (size_t v = 0; v < mesh->vertex_count; ++v) {
    const double h = hi > lo ? (double{p[3 * v + 1]} - lo) / (double{hi} - lo) : 0.5;
    ao[v] = static_cast<float>(0.25 + 0.5 * h + 0.2 * std::sin(7.0 * p[3 * v]));
  }
  meshbits::EncodeAoOptions o;
  o.bits = bits;
  o.name = name;
  meshbits::Result<meshbits::EncodeAoReport> r =
      meshbits::encode_ao(meshbits::MeshRef{p, triangles(mesh)}, ao, o);
  return r ? 0 : failed(r.error());
}

int fx_decode_ao_cpp(const float* p, size_t vertex_count, const char* name, float* out) {
  meshbits::Result<std::vector<float>> r =
      meshbits::decode_ao({p, vertex_count * 3}, name ? name : "");
  if (!r) return failed(r.error());
  std::memcpy(out, r->data(), r->size() * sizeof(float));
  return 0;
}

int fx_encode_fracture(fx_mesh* mesh, const char* recipe, const char* name) {
  const std::string path = std::string(MESHBITS_DATA_DIR) + "/recipes/" + recipe;
  meshbits::Result<meshbits::Recipe> rec = meshbits::read_recipe_json(path);
  if (!rec) return failed(rec.error());
  static const meshbits::testing::PlaneBooleanEngine engine;
  meshbits::EncodeFractureOptions o;
  o.name = name;
  meshbits::Result<meshbits::EncodeFractureReport> r = meshbits::encode_fracture(
      meshbits::MeshRef{positions(mesh), triangles(mesh)}, *rec, engine, o);
  return r ? 0 : failed(r.error());
}

int fx_cutters_cpp(const fx_mesh* mesh, const char* name, size_t* count, size_t* vertices,
                   size_t* tris) {
  meshbits::Result<meshbits::RecipeCutters> r = meshbits::decode_cutters(
      {mesh->positions, mesh->vertex_count * 3}, triangles(mesh), name ? name : "");
  if (!r) return failed(r.error());
  *count = r->solids.size();
  *vertices = 0;
  *tris = 0;
  for (const meshbits::SolidMesh& s : r->solids) {
    *vertices += s.vertex_count();
    *tris += s.triangle_count();
  }
  return 0;
}

const char* fx_error(void) { return g_error.c_str(); }

}  // extern "C"
