/* Test fixture for the C API tests (tests/capi/capi_test.c, capi_doc_main.c): meshes from
 * data/meshes and records written with the C++ API the C API does not bind (encode_ao(),
 * encode_fracture()), plus the C++ results the C API must reproduce. Implemented in C++
 * (capi_fixture.cpp), callable from C. Every int-returning function returns 0 on success, else a
 * meshbits::Status value with fx_error() saying why. */
#ifndef MESHBITS_TESTS_CAPI_FIXTURE_H
#define MESHBITS_TESTS_CAPI_FIXTURE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct fx_mesh {
  float* positions; /* 3 per vertex (malloc'ed) */
  size_t vertex_count;
  uint32_t* triangles; /* 3 per triangle (malloc'ed) */
  size_t triangle_count;
} fx_mesh;

/* Reads data/meshes/<file> (e.g. "cube.obj") with the tests' OBJ reader. */
int fx_load_mesh(const char* file, fx_mesh* out);
void fx_mesh_free(fx_mesh* mesh);
/* Stores per-vertex AO derived from the positions (0.25 + 0.5 * (y - ymin) / (ymax - ymin) plus
 * a ripple in x, the same for equal positions) as AO record `name` with `bits` bits per value:
 * C++ encode_ao(). */
int fx_encode_ao(fx_mesh* mesh, const char* name, unsigned bits);
/* C++ decode_ao(positions, name) into out (vertex_count floats). */
int fx_decode_ao_cpp(const float* positions, size_t vertex_count, const char* name, float* out);
/* Stores data/recipes/<recipe> as fracture record `name`: C++ encode_fracture() with the plane
 * test engine (tests/testing/plane_boolean_engine.hpp: flat planes through a convex mesh). */
int fx_encode_fracture(fx_mesh* mesh, const char* recipe, const char* name);
/* C++ decode_cutters(): number of cutters, their vertices and triangles in total. */
int fx_cutters_cpp(const fx_mesh* mesh, const char* name, size_t* count, size_t* vertices,
                   size_t* triangles);
/* Why the last failing fx_ call failed. */
const char* fx_error(void);

#ifdef __cplusplus
}
#endif

#endif
