// meshbits C API internals shared by its translation units (include/meshbits/meshbits.h): the
// handle types, the thread-local last error, the exception fence and argument checks. Standard
// library and the meshbits core only: no CGAL, Embree or tinygltf (the WebAssembly build compiles
// these files, docs/c_api.md).
#pragma once

#include <cstddef>
#include <cstdint>
#include <exception>
#include <new>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "meshbits/core/attributes.hpp"
#include "meshbits/core/inspect.hpp"
#include "meshbits/core/mesh.hpp"
#include "meshbits/core/status.hpp"
#include "meshbits/meshbits.h"

struct mb_payload {
  meshbits::PayloadInspection inspection;
};

struct mb_cutters {
  struct Cutter {
    std::string element;
    std::vector<double> positions;
    std::vector<float> positions_f32;
    std::vector<uint32_t> triangles;
    uint32_t cells = 0;
  };
  std::vector<Cutter> cutters;
};

struct mb_fragments {
  std::vector<meshbits::FragmentMesh> fragments;
  std::vector<double> volumes;
  double input_volume = 0;
};

namespace meshbits::capi {

// Sets this thread's last error and returns `status` (never MB_STATUS_OK). Never throws: when the
// message cannot be stored (out of memory) a static one stands in for it.
mb_status fail(mb_status status, std::string_view message) noexcept;
// The C status of a C++ error, its message kept as the last error.
mb_status fail(const Error& error) noexcept;

inline mb_status to_c(Status s) { return static_cast<mb_status>(static_cast<int>(s)); }

// Runs `body` (returning mb_status) with no exception escaping: std::bad_alloc (and
// std::length_error from a size the library cannot allocate) becomes MB_STATUS_OUT_OF_MEMORY,
// any other exception MB_STATUS_INTERNAL, each with the last error set.
template <class F>
mb_status guarded(const char* function, F&& body) noexcept {
  try {
    return body();
  } catch (const std::bad_alloc&) {
    return fail(MB_STATUS_OUT_OF_MEMORY, "out of memory");
  } catch (const std::length_error&) {
    return fail(MB_STATUS_OUT_OF_MEMORY, "out of memory (a size beyond what can be allocated)");
  } catch (const std::exception& e) {
    std::string m;
    try {
      m = function;
      m += ": internal error: ";
      m += e.what();
    } catch (...) {
      return fail(MB_STATUS_INTERNAL, "internal error");
    }
    return fail(MB_STATUS_INTERNAL, m);
  } catch (...) {
    return fail(MB_STATUS_INTERNAL, "internal error: unknown exception");
  }
}

// "mb_locate: positions is NULL": MB_STATUS_INVALID_ARGUMENT.
mb_status invalid(const char* function, std::string_view what) noexcept;

// Checks a position array (non-NULL, a vertex count the core accepts: it numbers vertices in 32
// bits) and gives its span; on failure returns the status to return, else MB_STATUS_OK.
mb_status check_positions(const char* function, const float* positions, size_t vertex_count);
inline std::span<const float> position_span(const float* positions, size_t vertex_count) {
  return {positions, vertex_count * 3};
}
// Same for a triangle array (non-NULL, 3 * triangle_count indices addressable).
mb_status check_triangles(const char* function, const uint32_t* triangles, size_t triangle_count);

// Copies and checks an mb_surface for a mesh of `triangle_count` triangles (names and values
// non-NULL, components 1..4, materials >= -1, then validate_surface_attributes()).
mb_status surface_attributes(const char* function, const mb_surface* surface,
                             size_t triangle_count, SurfaceAttributes& out);

// NULL -> empty (the default rule of find_record()).
inline std::string_view name_arg(const char* name) {
  return name ? std::string_view(name) : std::string_view();
}

// Copies `text` into a fixed-size, NUL-terminated buffer, cutting it if needed.
void copy_string(char* out, size_t size, std::string_view text) noexcept;

}  // namespace meshbits::capi
