// meshbits C API (include/meshbits/meshbits.h): fracture cutters, and the fragment handle's
// accessors. Binds decode_cutters() (fracture/encode_fracture.hpp, meshbits::fracture: no CGAL).
// mb_decode_fragments() itself is in capi_fragments_cgal.cpp (GPL: links CGAL) or
// capi_fragments_none.cpp (MB_STATUS_UNSUPPORTED), one of which the build links.
#include <algorithm>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "capi_internal.hpp"
#include "meshbits/fracture/encode_fracture.hpp"
#include "meshbits/fracture/fracture_recipe.hpp"
#include "meshbits/fracture/fragment_attributes.hpp"
#include "meshbits/meshbits.h"

using namespace meshbits;
using namespace meshbits::capi;

namespace meshbits::capi {

mb_status surface_attributes(const char* function, const mb_surface* surface,
                             size_t triangle_count, SurfaceAttributes& out) {
  if (surface->attribute_count > 0 && !surface->attributes)
    return invalid(function, "surface->attributes is NULL");
  if (triangle_count > SIZE_MAX / (12 * sizeof(float)))
    return invalid(function, "triangle_count is too large");
  out.channels.resize(surface->attribute_count);
  for (size_t i = 0; i < surface->attribute_count; ++i) {
    const mb_attribute& a = surface->attributes[i];
    const std::string at = "surface->attributes[" + std::to_string(i) + "]";
    if (!a.name) return invalid(function, at + ".name is NULL");
    if (a.components < 1 || a.components > 4)
      return invalid(function, std::string(at).append(" ('").append(a.name).append("') has ")
                                   .append(std::to_string(a.components))
                                   .append(" components (1 to 4)"));
    if (!a.values && triangle_count > 0) return invalid(function, at + ".values is NULL");
    AttributeChannel& c = out.channels[i];
    c.name = a.name;
    c.components = a.components;
    if (triangle_count > 0) c.values.assign(a.values, a.values + 3 * triangle_count * a.components);
  }
  if (surface->materials) {
    out.materials.assign(surface->materials, surface->materials + triangle_count);
    for (size_t t = 0; t < triangle_count; ++t)
      if (out.materials[t] < MB_NO_MATERIAL)
        return invalid(function, "surface->materials[" + std::to_string(t) + "] is " +
                                     std::to_string(out.materials[t]) +
                                     " (a material number >= 0, or MB_NO_MATERIAL)");
  }
  if (Result<void> ok = validate_surface_attributes(out, triangle_count); !ok)
    return invalid(function, ok.error().message);
  return MB_STATUS_OK;
}

}  // namespace meshbits::capi

extern "C" {

mb_status mb_decode_cutters(const float* positions, size_t vertex_count, const uint32_t* triangles,
                            size_t triangle_count, const char* name, mb_cutters** out_cutters) {
  return guarded("mb_decode_cutters", [&]() -> mb_status {
    if (mb_status s = check_positions("mb_decode_cutters", positions, vertex_count)) return s;
    if (mb_status s = check_triangles("mb_decode_cutters", triangles, triangle_count)) return s;
    if (!out_cutters) return invalid("mb_decode_cutters", "out_cutters is NULL");
    Result<RecipeCutters> r = decode_cutters(position_span(positions, vertex_count),
                                             {triangles, triangle_count * 3}, name_arg(name));
    if (!r) return fail(r.error());
    auto out = std::make_unique<mb_cutters>();
    out->cutters.resize(r->solids.size());
    for (size_t i = 0; i < r->solids.size(); ++i) {
      mb_cutters::Cutter& c = out->cutters[i];
      SolidMesh& s = r->solids[i];
      c.element = i < r->elements.size() ? r->elements[i] : std::string();
      c.cells = i < r->cells.size() ? r->cells[i] : 0;
      c.positions = std::move(s.positions);
      c.positions_f32.assign(c.positions.begin(), c.positions.end());  // round to nearest
      c.triangles = std::move(s.triangles);
    }
    *out_cutters = out.release();
    return MB_STATUS_OK;
  });
}

void mb_cutters_free(mb_cutters* cutters) { delete cutters; }

size_t mb_cutters_count(const mb_cutters* cutters) { return cutters ? cutters->cutters.size() : 0; }

mb_status mb_cutters_get(const mb_cutters* cutters, size_t index, mb_cutter* out) {
  if (!cutters) return invalid("mb_cutters_get", "cutters is NULL");
  if (!out) return invalid("mb_cutters_get", "out is NULL");
  if (index >= cutters->cutters.size()) return invalid("mb_cutters_get", "index out of range");
  const mb_cutters::Cutter& c = cutters->cutters[index];
  out->element = c.element.c_str();
  out->positions = c.positions.data();
  out->positions_f32 = c.positions_f32.data();
  out->vertex_count = c.positions.size() / 3;
  out->triangles = c.triangles.data();
  out->triangle_count = c.triangles.size() / 3;
  out->cells = c.cells;
  return MB_STATUS_OK;
}

void mb_fragments_free(mb_fragments* fragments) { delete fragments; }

size_t mb_fragments_count(const mb_fragments* fragments) {
  return fragments ? fragments->fragments.size() : 0;
}

double mb_fragments_input_volume(const mb_fragments* fragments) {
  return fragments ? fragments->input_volume : 0.0;
}

mb_status mb_fragments_get(const mb_fragments* fragments, size_t index, mb_fragment* out) {
  if (!fragments) return invalid("mb_fragments_get", "fragments is NULL");
  if (!out) return invalid("mb_fragments_get", "out is NULL");
  if (index >= fragments->fragments.size())
    return invalid("mb_fragments_get", "index out of range");
  const FragmentMesh& f = fragments->fragments[index];
  out->name = f.name.c_str();
  out->positions = f.positions.data();
  out->vertex_count = f.positions.size() / 3;
  out->triangles = f.triangles.data();
  out->triangle_count = f.triangles.size() / 3;
  out->interior = f.interior.data();
  for (size_t a = 0; a < 3; ++a) out->offset[a] = f.offset[a];
  out->volume = index < fragments->volumes.size() ? fragments->volumes[index] : 0.0;
  return MB_STATUS_OK;
}

mb_status mb_transfer_fragment_attributes(const float* positions, size_t vertex_count,
                                          const uint32_t* triangles, size_t triangle_count,
                                          const char* name, const mb_surface* surface,
                                          const mb_fragment_input* fragments,
                                          size_t fragment_count, mb_fragments** out_fragments) {
  const char* fn = "mb_transfer_fragment_attributes";
  return guarded(fn, [&]() -> mb_status {
    if (mb_status s = check_positions(fn, positions, vertex_count)) return s;
    if (mb_status s = check_triangles(fn, triangles, triangle_count)) return s;
    if (!surface) return invalid(fn, "surface is NULL");
    if (!out_fragments) return invalid(fn, "out_fragments is NULL");
    if (fragment_count > 0 && !fragments) return invalid(fn, "fragments is NULL");
    SurfaceAttributes attributes;
    if (mb_status s = surface_attributes(fn, surface, triangle_count, attributes)) return s;
    std::vector<FragmentMesh> pieces(fragment_count);
    for (size_t i = 0; i < fragment_count; ++i) {
      const mb_fragment_input& in = fragments[i];
      const std::string at = "fragments[" + std::to_string(i) + "]";
      if (mb_status s = check_positions(fn, in.positions, in.vertex_count)) return s;
      if (mb_status s = check_triangles(fn, in.triangles, in.triangle_count)) return s;
      if (!in.interior && in.triangle_count > 0) return invalid(fn, at + ".interior is NULL");
      FragmentMesh& f = pieces[i];
      f.positions.assign(in.positions, in.positions + 3 * in.vertex_count);
      f.triangles.assign(in.triangles, in.triangles + 3 * in.triangle_count);
      f.interior.assign(in.interior, in.interior + in.triangle_count);
      for (uint8_t& flag : f.interior) flag = flag != 0;
    }
    Result<TransferredFragments> r = transfer_fragment_attributes(
        position_span(positions, vertex_count), {triangles, triangle_count * 3}, attributes,
        std::move(pieces), name_arg(name));
    if (!r) return fail(r.error());
    auto out = std::make_unique<mb_fragments>();
    out->fragments = std::move(r->fragments);
    out->volumes = std::move(r->volumes);
    out->input_volume = r->input_volume;
    *out_fragments = out.release();
    return MB_STATUS_OK;
  });
}

size_t mb_fragment_attribute_count(const mb_fragments* fragments, size_t index) {
  if (!fragments || index >= fragments->fragments.size()) return 0;
  return fragments->fragments[index].attributes.size();
}

mb_status mb_fragment_attribute(const mb_fragments* fragments, size_t index, size_t channel,
                                mb_attribute* out) {
  if (!fragments) return invalid("mb_fragment_attribute", "fragments is NULL");
  if (!out) return invalid("mb_fragment_attribute", "out is NULL");
  if (index >= fragments->fragments.size())
    return invalid("mb_fragment_attribute", "fragment index out of range");
  const FragmentMesh& f = fragments->fragments[index];
  if (channel >= f.attributes.size())
    return invalid("mb_fragment_attribute", "channel index out of range");
  const AttributeChannel& c = f.attributes[channel];
  out->name = c.name.c_str();
  out->components = c.components;
  out->values = c.values.data();
  return MB_STATUS_OK;
}

const int32_t* mb_fragment_materials(const mb_fragments* fragments, size_t index) {
  if (!fragments || index >= fragments->fragments.size()) return nullptr;
  const FragmentMesh& f = fragments->fragments[index];
  return f.materials.empty() ? nullptr : f.materials.data();
}

}  // extern "C"
