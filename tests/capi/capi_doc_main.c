/* Runs the examples of docs/c_api.md (extracted into capi_doc_examples.c by cmake/capi.cmake) on
 * data/meshes/cube.obj: embed, list, AO (compared with the C++ decode_ao()), cutters, fragments.
 * Fails if an example returns an error or gives other values than the C++ API. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "capi/capi_fixture.h"
#include "meshbits/meshbits.h"

int example_list_records(const float* positions, size_t vertex_count);
int example_ao(const float* positions, size_t vertex_count, float* ao);
int example_embed(float* positions, size_t vertex_count);
int example_cutters(const float* positions, size_t vertex_count, const uint32_t* triangles,
                    size_t triangle_count);
int example_fragments(const float* positions, size_t vertex_count, const uint32_t* triangles,
                      size_t triangle_count);

static int g_failures = 0;
#define CHECK(cond)                                                                             \
  do {                                                                                          \
    if (!(cond)) {                                                                              \
      fprintf(stderr, "%s:%d: CHECK(%s) failed (%s; fixture: %s)\n", __FILE__, __LINE__, #cond, \
              mb_last_error(), fx_error());                                                     \
      ++g_failures;                                                                             \
    }                                                                                           \
  } while (0)

int main(void) {
  fx_mesh m;
  float *ao, *cpp;
  memset(&m, 0, sizeof m);
  if (fx_load_mesh("cube.obj", &m) != 0) {
    fprintf(stderr, "capi_doc_test: %s\n", fx_error());
    return 1;
  }
  ao = (float*)malloc(m.vertex_count * sizeof(float));
  cpp = (float*)malloc(m.vertex_count * sizeof(float));
  if (!ao || !cpp) return 1;

  CHECK(example_list_records(m.positions, m.vertex_count) == 0); /* no payload yet */
  CHECK(example_ao(m.positions, m.vertex_count, ao) == MB_STATUS_NO_PAYLOAD);
  CHECK(example_embed(m.positions, m.vertex_count) == 0);
  CHECK(example_list_records(m.positions, m.vertex_count) == 0);
  CHECK(example_ao(m.positions, m.vertex_count, ao) == MB_STATUS_NOT_FOUND); /* no AO record */

  CHECK(fx_encode_ao(&m, "ao", 6) == 0);
  CHECK(fx_decode_ao_cpp(m.positions, m.vertex_count, NULL, cpp) == 0);
  CHECK(example_ao(m.positions, m.vertex_count, ao) == 0);
  CHECK(memcmp(ao, cpp, m.vertex_count * sizeof(float)) == 0);

  CHECK(fx_encode_fracture(&m, "cube_crack_flat.json", "fracture") == 0);
  CHECK(example_list_records(m.positions, m.vertex_count) == 0); /* note, asset-id, ao, fracture */
  CHECK(example_cutters(m.positions, m.vertex_count, m.triangles, m.triangle_count) == 0);
  CHECK(example_fragments(m.positions, m.vertex_count, m.triangles, m.triangle_count) == 0);
  free(ao);
  free(cpp);
  fx_mesh_free(&m);
  if (g_failures) return 1;
  printf("capi_doc_test: the examples of docs/c_api.md ran\n");
  return 0;
}
