// meshbits C API: mb_decode_fragments() with the CGAL boolean engine (decode_fracture() with
// cgal_boolean_engine(), fracture/encode_fracture.hpp, fracture/boolean_cgal.hpp).
//
// Licence: this translation unit links meshbits::boolean_cgal, and so CGAL, which is
// GPL-3.0-or-later: a meshbits_c built with it (MESHBITS_C_WITH_CGAL) is GPL-3.0-or-later as
// distributed (LICENSE). The file itself includes no CGAL header. Without CGAL the build links
// capi_fragments_none.cpp instead and meshbits_c stays MIT.
#include <cmath>
#include <memory>
#include <utility>

#include "capi_internal.hpp"
#include "meshbits/fracture/boolean_cgal.hpp"
#include "meshbits/fracture/encode_fracture.hpp"
#include "meshbits/meshbits.h"

using namespace meshbits;
using namespace meshbits::capi;

extern "C" {

int mb_fragments_supported(void) { return 1; }

mb_status mb_decode_fragments_with_surface(const float* positions, size_t vertex_count,
                                           const uint32_t* triangles, size_t triangle_count,
                                           const char* name, const mb_fragment_options* options,
                                           const mb_surface* surface,
                                           mb_fragments** out_fragments) {
  const char* fn = surface ? "mb_decode_fragments_with_surface" : "mb_decode_fragments";
  return guarded(fn, [&]() -> mb_status {
    if (mb_status s = check_positions(fn, positions, vertex_count)) return s;
    if (mb_status s = check_triangles(fn, triangles, triangle_count)) return s;
    if (!out_fragments) return invalid(fn, "out_fragments is NULL");
    SurfaceAttributes attributes;
    if (surface) {
      if (mb_status s = surface_attributes(fn, surface, triangle_count, attributes)) return s;
    }
    DecodeFractureOptions o;
    o.name = name ? name : "";
    if (options) {
      o.explode = options->explode;  // decode_fracture() checks its range
      o.fracture.threads = options->threads;
    }
    if (surface) o.attributes = &attributes;
    Result<DecodedFracture> r =
        decode_fracture(position_span(positions, vertex_count), {triangles, triangle_count * 3},
                        cgal_boolean_engine(), o);
    if (!r) return fail(r.error());
    auto out = std::make_unique<mb_fragments>();
    out->fragments = std::move(r->fragments);
    out->volumes = std::move(r->volumes);
    out->input_volume = r->input_volume;
    *out_fragments = out.release();
    return MB_STATUS_OK;
  });
}

mb_status mb_decode_fragments(const float* positions, size_t vertex_count,
                              const uint32_t* triangles, size_t triangle_count, const char* name,
                              const mb_fragment_options* options, mb_fragments** out_fragments) {
  return mb_decode_fragments_with_surface(positions, vertex_count, triangles, triangle_count, name,
                                          options, nullptr, out_fragments);
}

}  // extern "C"
