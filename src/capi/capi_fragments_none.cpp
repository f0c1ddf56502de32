// meshbits C API: mb_decode_fragments() in a build without the CGAL adapter (MIT; what the
// WebAssembly build links): MB_STATUS_UNSUPPORTED after the same argument checks as the CGAL
// version, so a caller sees the same status for a NULL argument in both builds.
#include "capi_internal.hpp"
#include "meshbits/meshbits.h"

using namespace meshbits::capi;

extern "C" {

int mb_fragments_supported(void) { return 0; }

mb_status mb_decode_fragments(const float* positions, size_t vertex_count,
                              const uint32_t* triangles, size_t triangle_count, const char* name,
                              const mb_fragment_options* options, mb_fragments** out_fragments) {
  (void)name;
  (void)options;
  return guarded("mb_decode_fragments", [&]() -> mb_status {
    if (mb_status s = check_positions("mb_decode_fragments", positions, vertex_count)) return s;
    if (mb_status s = check_triangles("mb_decode_fragments", triangles, triangle_count)) return s;
    if (!out_fragments) return invalid("mb_decode_fragments", "out_fragments is NULL");
    return fail(MB_STATUS_UNSUPPORTED,
                "mb_decode_fragments: this meshbits was built without the CGAL boolean engine; "
                "cut the cutters of mb_decode_cutters() with a boolean library of your own");
  });
}

}  // extern "C"
