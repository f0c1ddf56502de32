// meshbits C API: mb_decode_fragments() in a build without the CGAL adapter (MIT; what the
// WebAssembly build links): MB_STATUS_UNSUPPORTED after the same argument checks as the CGAL
// version, so a caller sees the same status for a NULL argument in both builds.
#include <string>

#include "capi_internal.hpp"
#include "meshbits/meshbits.h"

using namespace meshbits::capi;

extern "C" {

int mb_fragments_supported(void) { return 0; }

mb_status mb_decode_fragments_with_surface(const float* positions, size_t vertex_count,
                                           const uint32_t* triangles, size_t triangle_count,
                                           const char* name, const mb_fragment_options* options,
                                           const mb_surface* surface,
                                           mb_fragments** out_fragments) {
  (void)name;
  (void)options;
  const char* fn = surface ? "mb_decode_fragments_with_surface" : "mb_decode_fragments";
  return guarded(fn, [&]() -> mb_status {
    if (mb_status s = check_positions(fn, positions, vertex_count)) return s;
    if (mb_status s = check_triangles(fn, triangles, triangle_count)) return s;
    if (!out_fragments) return invalid(fn, "out_fragments is NULL");
    meshbits::SurfaceAttributes attributes;
    if (surface) {
      if (mb_status s = surface_attributes(fn, surface, triangle_count, attributes)) return s;
    }
    return fail(MB_STATUS_UNSUPPORTED,
                std::string(fn).append(
                    ": this meshbits was built without the CGAL boolean engine; cut the cutters of "
                    "mb_decode_cutters() with a boolean library of your own"));
  });
}

mb_status mb_decode_fragments(const float* positions, size_t vertex_count,
                              const uint32_t* triangles, size_t triangle_count, const char* name,
                              const mb_fragment_options* options, mb_fragments** out_fragments) {
  return mb_decode_fragments_with_surface(positions, vertex_count, triangles, triangle_count, name,
                                          options, nullptr, out_fragments);
}

}  // extern "C"
