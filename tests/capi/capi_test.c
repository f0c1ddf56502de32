/* The C API (include/meshbits/meshbits.h), compiled as C99: every function, every error path
 * (NULL arguments, bad sizes, no payload, a corrupted payload, a record not found or of another
 * type, a payload that does not fit, fragments without CGAL), round trips bit for bit, AO equal
 * to the C++ decode_ao() bit for bit, cutters and fragments checked for closedness and volume.
 * Meshes come from data/meshes; AO and fracture records are written by the C++ fixture
 * (capi_fixture.h). Registered with ctest as capi_test (cmake/capi.cmake). */
#define _POSIX_C_SOURCE 200809L

#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "capi/capi_fixture.h"
#include "meshbits/meshbits.h"

#ifndef MB_TEST_EXPECT_FRAGMENTS
#error "MB_TEST_EXPECT_FRAGMENTS (0 or 1) comes from cmake/capi.cmake"
#endif

static int g_failures = 0;

/* CHECK: records a failure and goes on; works under NDEBUG (unlike assert). */
#define CHECK(cond)                                                                            \
  do {                                                                                         \
    if (!(cond)) {                                                                             \
      fprintf(stderr, "%s:%d: CHECK(%s) failed (last error: %s)\n", __FILE__, __LINE__, #cond, \
              mb_last_error());                                                                \
      ++g_failures;                                                                            \
    }                                                                                          \
  } while (0)

#define CHECK_STATUS(call, expected)                                                           \
  do {                                                                                         \
    const mb_status got_ = (call);                                                             \
    if (got_ != (expected)) {                                                                  \
      fprintf(stderr, "%s:%d: %s gave %s, expected %s (last error: %s)\n", __FILE__, __LINE__, \
              #call, mb_status_string(got_), mb_status_string(expected), mb_last_error());     \
      ++g_failures;                                                                            \
    }                                                                                          \
  } while (0)

/* REQUIRE: the rest of the test makes no sense without it. */
#define REQUIRE(cond)                                                                        \
  do {                                                                                       \
    if (!(cond)) {                                                                           \
      fprintf(stderr, "%s:%d: REQUIRE(%s) failed (last error: %s; fixture: %s)\n", __FILE__, \
              __LINE__, #cond, mb_last_error(), fx_error());                                 \
      exit(1);                                                                               \
    }                                                                                        \
  } while (0)

#define ERROR_MENTIONS(text) CHECK(strstr(mb_last_error(), (text)) != NULL)

static fx_mesh load(const char* file) {
  fx_mesh m;
  memset(&m, 0, sizeof m);
  REQUIRE(fx_load_mesh(file, &m) == 0);
  return m;
}

static float* copy_floats(const float* p, size_t n) {
  float* out = (float*)malloc(n * sizeof(float));
  REQUIRE(out != NULL);
  memcpy(out, p, n * sizeof(float));
  return out;
}

static int same_floats(const float* a, const float* b, size_t n) {
  return memcmp(a, b, n * sizeof(float)) == 0;
}

/* ---------------------------------------------------------------------------------------- */

static void test_last_error_starts_empty_and_keeps_the_last_failure(void) {
  mb_payload* p = NULL;
  float x[3] = {1, 2, 3};
  CHECK(strcmp(mb_last_error(), "") == 0);
  CHECK_STATUS(mb_locate(NULL, 1, &p), MB_STATUS_INVALID_ARGUMENT);
  ERROR_MENTIONS("mb_locate: positions is NULL");
  /* A successful call leaves the message of the last failure. */
  CHECK(strcmp(mb_record_type_name(MB_RECORD_AO), "ao") == 0);
  CHECK_STATUS(mb_embed_capacity(x, 1, NULL, &(mb_capacity){0}), MB_STATUS_OK);
  ERROR_MENTIONS("mb_locate: positions is NULL");
}

static void* fail_on_another_thread(void* arg) {
  mb_payload* p = NULL;
  (void)arg;
  (void)mb_locate(NULL, 0, &p);
  return strstr(mb_last_error(), "positions is NULL") ? (void*)1 : NULL;
}

static void test_last_error_is_per_thread(void) {
  pthread_t t;
  void* seen = NULL;
  const float x[3] = {1, 2, 3};
  CHECK_STATUS(mb_locate(x, 1, NULL), MB_STATUS_INVALID_ARGUMENT);
  ERROR_MENTIONS("out_payload is NULL");
  REQUIRE(pthread_create(&t, NULL, fail_on_another_thread, NULL) == 0);
  REQUIRE(pthread_join(t, &seen) == 0);
  CHECK(seen == (void*)1);               /* the other thread saw its own message */
  ERROR_MENTIONS("out_payload is NULL"); /* and this thread kept its own */
}

static void test_versions_and_names(void) {
  char expect[32];
  snprintf(expect, sizeof expect, "%d.%d.%d", MB_VERSION_MAJOR, MB_VERSION_MINOR, MB_VERSION_PATCH);
  CHECK(mb_version() == MB_VERSION);
  CHECK(strcmp(mb_version_string(), expect) == 0);
  CHECK(mb_format_version() == 1);
  CHECK(mb_fragments_supported() == MB_TEST_EXPECT_FRAGMENTS);

  CHECK(strcmp(mb_status_string(MB_STATUS_OK), "ok") == 0);
  CHECK(strcmp(mb_status_string(MB_STATUS_INVALID_ARGUMENT), "invalid-argument") == 0);
  CHECK(strcmp(mb_status_string(MB_STATUS_UNSUPPORTED), "unsupported") == 0);
  CHECK(strcmp(mb_status_string(MB_STATUS_NO_PAYLOAD), "no-payload") == 0);
  CHECK(strcmp(mb_status_string(MB_STATUS_CHECKSUM_MISMATCH), "checksum-mismatch") == 0);
  CHECK(strcmp(mb_status_string(MB_STATUS_DOES_NOT_FIT), "does-not-fit") == 0);
  CHECK(strcmp(mb_status_string(MB_STATUS_NOT_FOUND), "not-found") == 0);
  CHECK(strcmp(mb_status_string(MB_STATUS_CANCELLED), "cancelled") == 0);
  CHECK(strcmp(mb_status_string(MB_STATUS_OUT_OF_MEMORY), "out-of-memory") == 0);
  CHECK(strcmp(mb_status_string(MB_STATUS_INTERNAL), "internal") == 0);
  CHECK(strcmp(mb_status_string((mb_status)15), "unknown") == 0);
  CHECK(strcmp(mb_status_string((mb_status)-1), "unknown") == 0);

  CHECK(strcmp(mb_record_type_name(MB_RECORD_BLOB), "blob") == 0);
  CHECK(strcmp(mb_record_type_name(MB_RECORD_TEXT), "text") == 0);
  CHECK(strcmp(mb_record_type_name(MB_RECORD_FRACTURE), "fracture") == 0);
  CHECK(strcmp(mb_record_type_name(0), "unknown") == 0);
  CHECK(strcmp(mb_record_type_name(9), "unknown") == 0);
  CHECK(strcmp(mb_record_type_name(1000), "unknown") == 0);

  CHECK(mb_max_record_body_bytes(0, 0) == 0);
  CHECK(mb_max_record_body_bytes(100000, 0) > mb_max_record_body_bytes(100000, 10));
}

/* Every function given NULL where it needs a pointer, or a size it cannot take. */
static void test_null_arguments_and_bad_sizes_are_invalid(void) {
  fx_mesh m = load("cube.obj");
  float ao[4] = {7, 7, 7, 7};
  mb_payload* p = NULL;
  mb_cutters* c = NULL;
  mb_fragments* f = NULL;
  mb_payload_info info;
  mb_record_info ri;
  mb_cutter cut;
  mb_fragment frag;
  mb_capacity cap;
  mb_embed_report rep;
  const uint8_t* data = NULL;
  size_t size = 0, index = 0;
  mb_record_input rec = {MB_RECORD_TEXT, "k", (const uint8_t*)"v", 1};
  const size_t huge = (size_t)1 << 33;

  CHECK_STATUS(mb_locate(NULL, m.vertex_count, &p), MB_STATUS_INVALID_ARGUMENT);
  CHECK_STATUS(mb_locate(m.positions, m.vertex_count, NULL), MB_STATUS_INVALID_ARGUMENT);
  CHECK_STATUS(mb_locate(m.positions, huge, &p), MB_STATUS_INVALID_ARGUMENT);
  ERROR_MENTIONS("vertex_count");
  CHECK(p == NULL);

  CHECK_STATUS(mb_payload_get_info(NULL, &info), MB_STATUS_INVALID_ARGUMENT);
  CHECK(mb_payload_record_count(NULL) == 0);
  CHECK_STATUS(mb_payload_record_info(NULL, 0, &ri), MB_STATUS_INVALID_ARGUMENT);
  CHECK_STATUS(mb_payload_record_body(NULL, 0, &data, &size), MB_STATUS_INVALID_ARGUMENT);
  CHECK_STATUS(mb_payload_find(NULL, MB_RECORD_ANY, "x", &index), MB_STATUS_INVALID_ARGUMENT);
  CHECK_STATUS(mb_payload_ao(NULL, NULL, ao, 4), MB_STATUS_INVALID_ARGUMENT);
  mb_payload_free(NULL);

  CHECK_STATUS(mb_decode_ao(NULL, m.vertex_count, NULL, ao, 4), MB_STATUS_INVALID_ARGUMENT);
  CHECK_STATUS(mb_decode_ao(m.positions, m.vertex_count, NULL, NULL, m.vertex_count),
               MB_STATUS_INVALID_ARGUMENT);
  CHECK_STATUS(mb_decode_ao(m.positions, m.vertex_count, NULL, ao, 4), MB_STATUS_INVALID_ARGUMENT);
  ERROR_MENTIONS("out_count");
  CHECK_STATUS(mb_decode_ao(m.positions, huge, NULL, ao, (size_t)-1), MB_STATUS_INVALID_ARGUMENT);
  CHECK(ao[0] == 7 && ao[3] == 7);

  CHECK_STATUS(mb_decode_cutters(NULL, m.vertex_count, m.triangles, m.triangle_count, NULL, &c),
               MB_STATUS_INVALID_ARGUMENT);
  CHECK_STATUS(mb_decode_cutters(m.positions, m.vertex_count, NULL, m.triangle_count, NULL, &c),
               MB_STATUS_INVALID_ARGUMENT);
  CHECK_STATUS(
      mb_decode_cutters(m.positions, m.vertex_count, m.triangles, m.triangle_count, NULL, NULL),
      MB_STATUS_INVALID_ARGUMENT);
  CHECK_STATUS(mb_decode_cutters(m.positions, m.vertex_count, m.triangles, (size_t)-1, NULL, &c),
               MB_STATUS_INVALID_ARGUMENT);
  CHECK(c == NULL);
  CHECK(mb_cutters_count(NULL) == 0);
  CHECK_STATUS(mb_cutters_get(NULL, 0, &cut), MB_STATUS_INVALID_ARGUMENT);
  mb_cutters_free(NULL);

  /* The same checks with and without CGAL: a NULL argument is never "unsupported". */
  CHECK_STATUS(
      mb_decode_fragments(NULL, m.vertex_count, m.triangles, m.triangle_count, NULL, NULL, &f),
      MB_STATUS_INVALID_ARGUMENT);
  CHECK_STATUS(
      mb_decode_fragments(m.positions, m.vertex_count, NULL, m.triangle_count, NULL, NULL, &f),
      MB_STATUS_INVALID_ARGUMENT);
  CHECK_STATUS(mb_decode_fragments(m.positions, m.vertex_count, m.triangles, m.triangle_count, NULL,
                                   NULL, NULL),
               MB_STATUS_INVALID_ARGUMENT);
  {
    mb_surface broken; /* one channel, no array: refused in both builds */
    memset(&broken, 0, sizeof broken);
    broken.attribute_count = 1;
    CHECK_STATUS(mb_decode_fragments_with_surface(m.positions, m.vertex_count, m.triangles,
                                                  m.triangle_count, NULL, NULL, &broken, &f),
                 MB_STATUS_INVALID_ARGUMENT);
    ERROR_MENTIONS("surface->attributes is NULL");
  }
  CHECK(f == NULL);
  CHECK(mb_fragments_count(NULL) == 0);
  CHECK(mb_fragments_input_volume(NULL) == 0.0);
  CHECK_STATUS(mb_fragments_get(NULL, 0, &frag), MB_STATUS_INVALID_ARGUMENT);
  mb_fragments_free(NULL);

  CHECK_STATUS(mb_embed(NULL, m.vertex_count, &rec, 1, NULL, &rep), MB_STATUS_INVALID_ARGUMENT);
  CHECK_STATUS(mb_embed(m.positions, m.vertex_count, NULL, 1, NULL, &rep),
               MB_STATUS_INVALID_ARGUMENT);
  CHECK_STATUS(mb_embed(m.positions, huge, &rec, 1, NULL, &rep), MB_STATUS_INVALID_ARGUMENT);
  CHECK_STATUS(mb_embed_capacity(NULL, m.vertex_count, NULL, &cap), MB_STATUS_INVALID_ARGUMENT);
  CHECK_STATUS(mb_embed_capacity(m.positions, m.vertex_count, NULL, NULL),
               MB_STATUS_INVALID_ARGUMENT);
  fx_mesh_free(&m);
}

/* A mesh without a payload: every reader says so, and writes nothing. */
static void test_no_payload(void) {
  fx_mesh m = load("cube.obj");
  float* before = copy_floats(m.positions, 3 * m.vertex_count);
  float* ao = (float*)malloc(m.vertex_count * sizeof(float));
  mb_payload* p = NULL;
  mb_cutters* c = NULL;
  mb_fragments* f = NULL;
  size_t v;
  REQUIRE(ao != NULL);
  for (v = 0; v < m.vertex_count; ++v) ao[v] = -1;

  CHECK_STATUS(mb_locate(m.positions, m.vertex_count, &p), MB_STATUS_NO_PAYLOAD);
  CHECK(p == NULL);
  CHECK(strlen(mb_last_error()) > 0);
  CHECK_STATUS(mb_decode_ao(m.positions, m.vertex_count, NULL, ao, m.vertex_count),
               MB_STATUS_NO_PAYLOAD);
  CHECK(ao[0] == -1 && ao[m.vertex_count - 1] == -1);
  CHECK_STATUS(
      mb_decode_cutters(m.positions, m.vertex_count, m.triangles, m.triangle_count, NULL, &c),
      MB_STATUS_NO_PAYLOAD);
  CHECK(c == NULL);
  CHECK_STATUS(mb_decode_fragments(m.positions, m.vertex_count, m.triangles, m.triangle_count, NULL,
                                   NULL, &f),
               MB_TEST_EXPECT_FRAGMENTS ? MB_STATUS_NO_PAYLOAD : MB_STATUS_UNSUPPORTED);
  CHECK(f == NULL);
  /* Zero vertices: a valid (empty) array carries nothing. */
  CHECK_STATUS(mb_locate(m.positions, 0, &p), MB_STATUS_NO_PAYLOAD);
  CHECK(same_floats(before, m.positions, 3 * m.vertex_count));
  free(ao);
  free(before);
  fx_mesh_free(&m);
}

static const char kNote[] = "hello from C: \xc3\xa9t\xc3\xa9"; /* UTF-8 */

static void fill_blob(uint8_t* b, size_t n, unsigned seed) {
  size_t i;
  for (i = 0; i < n; ++i) b[i] = (uint8_t)((i * 131u + seed * 17u + (i >> 3)) & 0xFFu);
}

/* Every coordinate moved by at most the reported bound, and kept its sign and exponent. */
static void check_displacement(const float* before, const float* after, size_t n,
                               const mb_embed_report* rep) {
  size_t i, changed = 0;
  double measured[3] = {0, 0, 0};
  for (i = 0; i < n; ++i) {
    const double d = fabs((double)after[i] - (double)before[i]);
    uint32_t a, b;
    memcpy(&a, &after[i], 4);
    memcpy(&b, &before[i], 4);
    if (a != b) ++changed;
    CHECK((a >> 23) == (b >> 23));
    CHECK(d <= rep->bound[i % 3]);
    if (d > measured[i % 3]) measured[i % 3] = d;
  }
  CHECK(changed == rep->coordinates_changed);
  for (i = 0; i < 3; ++i) CHECK(measured[i] == rep->measured_displacement[i]);
}

static void test_embed_then_locate_then_read_round_trips_bit_exact(void) {
  fx_mesh m = load("cube.obj");
  const size_t n = 3 * m.vertex_count;
  float* before = copy_floats(m.positions, n);
  uint8_t blob[300];
  mb_record_input in[3];
  mb_embed_report rep;
  mb_payload* p = NULL;
  mb_payload_info info;
  mb_record_info ri;
  const uint8_t* data = NULL;
  size_t size = 0, index = 99;

  fill_blob(blob, sizeof blob, 1);
  blob[0] = 0; /* bodies are bytes, NUL included */
  in[0].type = MB_RECORD_TEXT;
  in[0].name = "note";
  in[0].data = (const uint8_t*)kNote;
  in[0].size = strlen(kNote);
  in[1].type = MB_RECORD_BLOB;
  in[1].name = "bin";
  in[1].data = blob;
  in[1].size = sizeof blob;
  in[2].type = MB_RECORD_BLOB;
  in[2].name = "empty";
  in[2].data = NULL;
  in[2].size = 0;
  memset(&rep, 0xAB, sizeof rep);
  CHECK_STATUS(mb_embed(m.positions, m.vertex_count, in, 3, NULL, &rep), MB_STATUS_OK);
  CHECK(rep.settings.mode == MB_SETTINGS_TOLERANCE);
  CHECK(rep.bits > 8 * (sizeof blob + strlen(kNote)));
  CHECK(rep.groups_used > 0);
  CHECK(rep.coordinates_changed > 0);
  CHECK(rep.replaced_settings == 0);
  CHECK(strncmp(rep.settings_string, "tolerance 2^", 12) == 0);
  check_displacement(before, m.positions, n, &rep);

  REQUIRE(mb_locate(m.positions, m.vertex_count, &p) == MB_STATUS_OK);
  REQUIRE(p != NULL);
  CHECK_STATUS(mb_payload_get_info(p, &info), MB_STATUS_OK);
  CHECK(info.record_count == 3 && mb_payload_record_count(p) == 3);
  CHECK(info.vertex_count == m.vertex_count);
  CHECK(info.bits == rep.bits);
  CHECK(info.groups_used == rep.groups_used);
  CHECK(info.bits <= info.capacity_bits);
  CHECK(info.format_version == 1);
  CHECK(info.settings.mode == rep.settings.mode && info.settings.value == rep.settings.value);
  CHECK(info.e_ref == rep.e_ref && info.e_ref == 0); /* the cube's largest coordinate is 1 */
  /* Same text from describe() (info) and from the report's allocation-free copy of it. */
  CHECK(strcmp(info.settings_string, rep.settings_string) == 0);
  CHECK(info.frame_min[0] <= -0.99f && info.frame_max[0] >= 0.99f);

  CHECK_STATUS(mb_payload_record_info(p, 0, &ri), MB_STATUS_OK);
  CHECK(ri.type == MB_RECORD_TEXT && strcmp(ri.type_name, "text") == 0);
  CHECK(strcmp(ri.name, "note") == 0 && ri.name_size == 4 && ri.size == strlen(kNote));
  CHECK_STATUS(mb_payload_record_info(p, 1, &ri), MB_STATUS_OK);
  CHECK(ri.type == MB_RECORD_BLOB && strcmp(ri.name, "bin") == 0 && ri.size == sizeof blob);
  CHECK_STATUS(mb_payload_record_info(p, 3, &ri), MB_STATUS_INVALID_ARGUMENT);
  ERROR_MENTIONS("index out of range");
  CHECK_STATUS(mb_payload_record_info(p, 0, NULL), MB_STATUS_INVALID_ARGUMENT);

  CHECK_STATUS(mb_payload_record_body(p, 0, &data, &size), MB_STATUS_OK);
  CHECK(size == strlen(kNote) && memcmp(data, kNote, size) == 0);
  CHECK_STATUS(mb_payload_record_body(p, 1, &data, &size), MB_STATUS_OK);
  CHECK(size == sizeof blob && memcmp(data, blob, size) == 0);
  CHECK_STATUS(mb_payload_record_body(p, 2, &data, &size), MB_STATUS_OK);
  CHECK(size == 0 && data != NULL);
  CHECK_STATUS(mb_payload_record_body(p, 3, &data, &size), MB_STATUS_INVALID_ARGUMENT);
  CHECK_STATUS(mb_payload_record_body(p, 0, NULL, &size), MB_STATUS_INVALID_ARGUMENT);
  CHECK_STATUS(mb_payload_record_body(p, 0, &data, NULL), MB_STATUS_INVALID_ARGUMENT);

  /* find: by type and name, by name only, the only data record, and every way to miss. */
  CHECK_STATUS(mb_payload_find(p, MB_RECORD_TEXT, "note", &index), MB_STATUS_OK);
  CHECK(index == 0);
  CHECK_STATUS(mb_payload_find(p, MB_RECORD_TEXT, NULL, &index), MB_STATUS_OK); /* the only text */
  CHECK(index == 0);
  CHECK_STATUS(mb_payload_find(p, MB_RECORD_ANY, "bin", &index), MB_STATUS_OK);
  CHECK(index == 1);
  CHECK_STATUS(mb_payload_find(p, MB_RECORD_ANY, "empty", &index), MB_STATUS_OK);
  CHECK(index == 2);
  index = 99;
  CHECK_STATUS(mb_payload_find(p, MB_RECORD_BLOB, "note", &index), MB_STATUS_NOT_FOUND);
  ERROR_MENTIONS("record 'note' is a text record, not a blob record");
  CHECK_STATUS(mb_payload_find(p, MB_RECORD_ANY, "missing", &index), MB_STATUS_NOT_FOUND);
  ERROR_MENTIONS("no record named 'missing'");
  CHECK_STATUS(mb_payload_find(p, MB_RECORD_AO, NULL, &index), MB_STATUS_NOT_FOUND);
  ERROR_MENTIONS("no AO record");
  CHECK_STATUS(mb_payload_find(p, MB_RECORD_BLOB, NULL, &index), MB_STATUS_INVALID_ARGUMENT);
  ERROR_MENTIONS("several blob records");
  CHECK_STATUS(mb_payload_find(p, MB_RECORD_ANY, NULL, &index), MB_STATUS_INVALID_ARGUMENT);
  ERROR_MENTIONS("name one");
  CHECK_STATUS(mb_payload_find(p, 16, "note", &index), MB_STATUS_INVALID_ARGUMENT);
  CHECK_STATUS(mb_payload_find(p, MB_RECORD_ANY, "note", NULL), MB_STATUS_INVALID_ARGUMENT);
  CHECK(index == 99);
  /* A payload without AO gives no AO. */
  {
    float* ao = (float*)malloc(m.vertex_count * sizeof(float));
    REQUIRE(ao != NULL);
    CHECK_STATUS(mb_payload_ao(p, NULL, ao, m.vertex_count), MB_STATUS_NOT_FOUND);
    CHECK_STATUS(mb_payload_ao(p, "note", ao, m.vertex_count), MB_STATUS_NOT_FOUND);
    ERROR_MENTIONS("not an AO record");
    free(ao);
  }
  mb_payload_free(p);
  p = NULL;

  /* Embedding again replaces a record of the same name in place and keeps the others. */
  in[0].data = (const uint8_t*)"v2";
  in[0].size = 2;
  CHECK_STATUS(mb_embed(m.positions, m.vertex_count, in, 1, NULL, NULL), MB_STATUS_OK);
  REQUIRE(mb_locate(m.positions, m.vertex_count, &p) == MB_STATUS_OK);
  CHECK(mb_payload_record_count(p) == 3);
  CHECK_STATUS(mb_payload_record_body(p, 0, &data, &size), MB_STATUS_OK);
  CHECK(size == 2 && memcmp(data, "v2", 2) == 0);
  CHECK_STATUS(mb_payload_record_body(p, 1, &data, &size), MB_STATUS_OK);
  CHECK(size == sizeof blob && memcmp(data, blob, size) == 0);
  mb_payload_free(p);
  p = NULL;
  {
    mb_embed_options o;
    memset(&o, 0, sizeof o);
    o.replace_all = 1;
    CHECK_STATUS(mb_embed(m.positions, m.vertex_count, &in[1], 1, &o, NULL), MB_STATUS_OK);
    REQUIRE(mb_locate(m.positions, m.vertex_count, &p) == MB_STATUS_OK);
    CHECK(mb_payload_record_count(p) == 1);
    CHECK_STATUS(mb_payload_find(p, MB_RECORD_ANY, NULL, &index), MB_STATUS_OK); /* only one */
    CHECK(index == 0);
    mb_payload_free(p);
    p = NULL;
  }
  /* Other settings: fixed bits. */
  {
    mb_embed_options o;
    memcpy(m.positions, before, n * sizeof(float));
    memset(&o, 0, sizeof o);
    o.settings.mode = MB_SETTINGS_FIXED;
    o.settings.value = 4;
    CHECK_STATUS(mb_embed(m.positions, m.vertex_count, in, 2, &o, &rep), MB_STATUS_OK);
    CHECK(rep.settings.mode == MB_SETTINGS_FIXED && rep.settings.value == 4);
    CHECK(strcmp(rep.settings_string, "fixed 4 bits") == 0);
    check_displacement(before, m.positions, n, &rep);
    REQUIRE(mb_locate(m.positions, m.vertex_count, &p) == MB_STATUS_OK);
    CHECK_STATUS(mb_payload_get_info(p, &info), MB_STATUS_OK);
    CHECK(info.settings.mode == MB_SETTINGS_FIXED && info.settings.value == 4);
    CHECK(strcmp(info.settings_string, "fixed 4 bits") == 0);
    CHECK_STATUS(mb_payload_get_info(p, NULL), MB_STATUS_INVALID_ARGUMENT);
    mb_payload_free(p);
  }
  free(before);
  fx_mesh_free(&m);
}

/* Records and options mb_embed() refuses, each leaving the positions bit-identical. */
static void test_embed_refuses_bad_records_and_options_without_writing(void) {
  fx_mesh m = load("cube.obj");
  const size_t n = 3 * m.vertex_count;
  float* before = copy_floats(m.positions, n);
  mb_record_input r[2];
  mb_record_input many[128];
  mb_embed_options o;
  mb_capacity cap;
  size_t i;
  const int bad_settings[][2] = {{MB_SETTINGS_FIXED, 0},
                                 {MB_SETTINGS_FIXED, 24},
                                 {MB_SETTINGS_TOLERANCE, 1},
                                 {MB_SETTINGS_TOLERANCE, -23},
                                 {7, 1}};

  r[0].type = MB_RECORD_TEXT;
  r[0].name = "a";
  r[0].data = (const uint8_t*)"x";
  r[0].size = 1;
  r[1] = r[0];

  r[0].type = MB_RECORD_AO;
  CHECK_STATUS(mb_embed(m.positions, m.vertex_count, r, 1, NULL, NULL), MB_STATUS_INVALID_ARGUMENT);
  ERROR_MENTIONS("records[0].type");
  r[0].type = 0;
  CHECK_STATUS(mb_embed(m.positions, m.vertex_count, r, 1, NULL, NULL), MB_STATUS_INVALID_ARGUMENT);
  r[0].type = MB_RECORD_TEXT;
  r[0].name = NULL;
  CHECK_STATUS(mb_embed(m.positions, m.vertex_count, r, 1, NULL, NULL), MB_STATUS_INVALID_ARGUMENT);
  ERROR_MENTIONS("records[0].name is NULL");
  r[0].name = "a";
  r[0].data = NULL;
  CHECK_STATUS(mb_embed(m.positions, m.vertex_count, r, 1, NULL, NULL), MB_STATUS_INVALID_ARGUMENT);
  ERROR_MENTIONS("records[0].data is NULL");
  r[0].data = (const uint8_t*)"x";
  r[0].name = "tab\tname";
  CHECK_STATUS(mb_embed(m.positions, m.vertex_count, r, 1, NULL, NULL), MB_STATUS_INVALID_ARGUMENT);
  r[0].name = "a";
  r[0].data = (const uint8_t*)"\xff\xfe";
  r[0].size = 2;
  CHECK_STATUS(mb_embed(m.positions, m.vertex_count, r, 1, NULL, NULL), MB_STATUS_INVALID_ARGUMENT);
  ERROR_MENTIONS("UTF-8");
  r[0].data = (const uint8_t*)"x";
  r[0].size = 1;
  for (i = 0; i < 128; ++i) many[i] = r[0];
  CHECK_STATUS(mb_embed(m.positions, m.vertex_count, many, 128, NULL, NULL),
               MB_STATUS_INVALID_ARGUMENT);
  ERROR_MENTIONS("127");
  for (i = 0; i < sizeof bad_settings / sizeof bad_settings[0]; ++i) {
    memset(&o, 0, sizeof o);
    o.settings.mode = bad_settings[i][0];
    o.settings.value = bad_settings[i][1];
    CHECK_STATUS(mb_embed(m.positions, m.vertex_count, r, 1, &o, NULL), MB_STATUS_INVALID_ARGUMENT);
    CHECK_STATUS(mb_embed_capacity(m.positions, m.vertex_count, &o, &cap),
                 MB_STATUS_INVALID_ARGUMENT);
  }
  /* Zero records: a container needs one. */
  CHECK_STATUS(mb_embed(m.positions, m.vertex_count, NULL, 0, NULL, NULL),
               MB_STATUS_INVALID_ARGUMENT);
  ERROR_MENTIONS("at least one record");
  CHECK(same_floats(before, m.positions, n));
  /* A name repeated within one call: the later record replaces the earlier (Container::put). */
  r[1].data = (const uint8_t*)"y";
  CHECK_STATUS(mb_embed(m.positions, m.vertex_count, r, 2, NULL, NULL), MB_STATUS_OK);
  {
    mb_payload* p = NULL;
    const uint8_t* data = NULL;
    size_t size = 0;
    REQUIRE(mb_locate(m.positions, m.vertex_count, &p) == MB_STATUS_OK);
    CHECK(mb_payload_record_count(p) == 1);
    CHECK_STATUS(mb_payload_record_body(p, 0, &data, &size), MB_STATUS_OK);
    CHECK(size == 1 && data[0] == 'y');
    mb_payload_free(p);
  }
  free(before);
  fx_mesh_free(&m);
}

/* The size query is exact: the largest body it reports fits, one byte more does not. */
static void test_capacity_is_exact_and_does_not_fit_changes_nothing(void) {
  fx_mesh m = load("cube.obj");
  const size_t n = 3 * m.vertex_count;
  float* before = copy_floats(m.positions, n);
  mb_capacity cap;
  mb_record_input r;
  mb_embed_options fixed;
  uint64_t max;
  uint8_t* body;

  CHECK_STATUS(mb_embed_capacity(m.positions, m.vertex_count, NULL, &cap), MB_STATUS_OK);
  CHECK(cap.settings.mode == MB_SETTINGS_TOLERANCE);
  CHECK(cap.capacity_bits > 1000);
  CHECK(cap.max_body_bytes == mb_max_record_body_bytes(cap.capacity_bits, 0));
  CHECK(strncmp(cap.settings_string, "tolerance 2^", 12) == 0);
  memset(&fixed, 0, sizeof fixed);
  fixed.settings.mode = MB_SETTINGS_FIXED;
  fixed.settings.value = 8;
  {
    mb_capacity c8;
    CHECK_STATUS(mb_embed_capacity(m.positions, m.vertex_count, &fixed, &c8), MB_STATUS_OK);
    CHECK(c8.settings.mode == MB_SETTINGS_FIXED && c8.settings.value == 8);
    CHECK(strcmp(c8.settings_string, "fixed 8 bits") == 0);
  }

  max = mb_max_record_body_bytes(cap.capacity_bits, 4);
  REQUIRE(max > 0);
  body = (uint8_t*)malloc((size_t)max + 1);
  REQUIRE(body != NULL);
  fill_blob(body, (size_t)max + 1, 2);
  r.type = MB_RECORD_BLOB;
  r.name = "full";
  r.data = body;
  r.size = (size_t)max + 1;
  CHECK_STATUS(mb_embed(m.positions, m.vertex_count, &r, 1, NULL, NULL), MB_STATUS_DOES_NOT_FIT);
  ERROR_MENTIONS("bits");
  CHECK(same_floats(before, m.positions, n));
  r.size = (size_t)max;
  CHECK_STATUS(mb_embed(m.positions, m.vertex_count, &r, 1, NULL, NULL), MB_STATUS_OK);
  {
    mb_payload* p = NULL;
    const uint8_t* data = NULL;
    size_t size = 0;
    REQUIRE(mb_locate(m.positions, m.vertex_count, &p) == MB_STATUS_OK);
    CHECK_STATUS(mb_payload_record_body(p, 0, &data, &size), MB_STATUS_OK);
    CHECK(size == max && memcmp(data, body, size) == 0);
    mb_payload_free(p);
  }
  free(body);
  free(before);
  fx_mesh_free(&m);
}

/* A container whose body bits were changed: checksum-mismatch from every reader, no data; an
 * embed refuses to overwrite it unless told to. The damage: the positions of a mesh with a
 * 0x00 blob, with ONE of the coordinates that differ from the same mesh with a 0xFF blob taken
 * from the latter (a partial change inside the body, so the CRC cannot match). */
static void test_corrupted_payload_gives_checksum_mismatch_and_no_data(void) {
  fx_mesh a = load("cube.obj");
  fx_mesh b = load("cube.obj");
  const size_t n = 3 * a.vertex_count;
  uint8_t zeros[64], ones[64];
  mb_record_input r;
  mb_payload* p = NULL;
  float* ao;
  float* damaged;
  size_t i, differ = 0;
  mb_embed_options o;

  memset(zeros, 0x00, sizeof zeros);
  memset(ones, 0xFF, sizeof ones);
  r.type = MB_RECORD_BLOB;
  r.name = "blob";
  r.size = sizeof zeros;
  r.data = zeros;
  REQUIRE(mb_embed(a.positions, a.vertex_count, &r, 1, NULL, NULL) == MB_STATUS_OK);
  r.data = ones;
  REQUIRE(mb_embed(b.positions, b.vertex_count, &r, 1, NULL, NULL) == MB_STATUS_OK);
  for (i = 0; i < n; ++i) {
    if (memcmp(&a.positions[i], &b.positions[i], 4) != 0) {
      if (differ == 0) a.positions[i] = b.positions[i];
      ++differ;
    }
  }
  REQUIRE(differ > 8); /* 512 changed bits spread over many coordinates */

  p = (mb_payload*)&p; /* left as it was on failure */
  CHECK_STATUS(mb_locate(a.positions, a.vertex_count, &p), MB_STATUS_CHECKSUM_MISMATCH);
  CHECK(p == (mb_payload*)&p);
  ao = (float*)malloc(a.vertex_count * sizeof(float));
  REQUIRE(ao != NULL);
  for (i = 0; i < a.vertex_count; ++i) ao[i] = 3;
  CHECK_STATUS(mb_decode_ao(a.positions, a.vertex_count, NULL, ao, a.vertex_count),
               MB_STATUS_CHECKSUM_MISMATCH);
  for (i = 0; i < a.vertex_count; ++i) CHECK(ao[i] == 3);

  damaged = copy_floats(a.positions, n);
  r.data = zeros;
  CHECK_STATUS(mb_embed(a.positions, a.vertex_count, &r, 1, NULL, NULL),
               MB_STATUS_CHECKSUM_MISMATCH);
  ERROR_MENTIONS("discard");
  CHECK(same_floats(damaged, a.positions, n));
  memset(&o, 0, sizeof o);
  o.discard_damaged = 1;
  CHECK_STATUS(mb_embed(a.positions, a.vertex_count, &r, 1, &o, NULL), MB_STATUS_OK);
  p = NULL;
  CHECK_STATUS(mb_locate(a.positions, a.vertex_count, &p), MB_STATUS_OK);
  CHECK(mb_payload_record_count(p) == 1);
  mb_payload_free(p);
  free(damaged);
  free(ao);
  fx_mesh_free(&a);
  fx_mesh_free(&b);
}

/* AO: the C API's values are the C++ decode_ao()'s, bit for bit, by both paths. */
static void test_ao_equals_cpp_decode_bit_for_bit(void) {
  fx_mesh m = load("sphere.obj");
  const size_t vc = m.vertex_count;
  float* cpp = (float*)malloc(vc * sizeof(float));
  float* c1 = (float*)malloc(vc * sizeof(float));
  float* c2 = (float*)malloc(vc * sizeof(float));
  mb_payload* p = NULL;
  mb_record_input note;
  size_t i, index = 0;
  int distinct = 0;
  REQUIRE(cpp && c1 && c2);

  note.type = MB_RECORD_TEXT;
  note.name = "note";
  note.data = (const uint8_t*)"n";
  note.size = 1;
  REQUIRE(fx_encode_ao(&m, "ao", 6) == 0);
  REQUIRE(mb_embed(m.positions, vc, &note, 1, NULL, NULL) == MB_STATUS_OK); /* AO kept */
  REQUIRE(fx_decode_ao_cpp(m.positions, vc, NULL, cpp) == 0);

  for (i = 0; i < vc; ++i) c1[i] = c2[i] = -1;
  CHECK_STATUS(mb_decode_ao(m.positions, vc, NULL, c1, vc), MB_STATUS_OK);
  CHECK(same_floats(cpp, c1, vc));
  CHECK_STATUS(mb_decode_ao(m.positions, vc, "ao", c1, vc + 5), MB_STATUS_OK); /* larger buffer */
  CHECK(same_floats(cpp, c1, vc));
  REQUIRE(mb_locate(m.positions, vc, &p) == MB_STATUS_OK);
  CHECK_STATUS(mb_payload_ao(p, NULL, c2, vc), MB_STATUS_OK);
  CHECK(same_floats(cpp, c2, vc));
  CHECK_STATUS(mb_payload_find(p, MB_RECORD_AO, NULL, &index), MB_STATUS_OK);
  {
    mb_record_info ri;
    CHECK_STATUS(mb_payload_record_info(p, index, &ri), MB_STATUS_OK);
    CHECK(ri.type == MB_RECORD_AO && strcmp(ri.name, "ao") == 0 && ri.size > 0);
  }
  /* Values are q / 63 in [0, 1], and not all equal (a real, varying AO). */
  for (i = 0; i < vc; ++i) {
    const double q = (double)c1[i] * 63.0;
    CHECK(c1[i] >= 0.0f && c1[i] <= 1.0f);
    CHECK(fabs(q - floor(q + 0.5)) < 1e-4);
    if (c1[i] != c1[0]) distinct = 1;
  }
  CHECK(distinct);

  /* Errors: wrong type, missing name, buffer too small; the buffer is left as it was. */
  for (i = 0; i < vc; ++i) c2[i] = -1;
  CHECK_STATUS(mb_decode_ao(m.positions, vc, "note", c2, vc), MB_STATUS_NOT_FOUND);
  ERROR_MENTIONS("record 'note' is a text record, not an AO record");
  CHECK_STATUS(mb_payload_ao(p, "missing", c2, vc), MB_STATUS_NOT_FOUND);
  ERROR_MENTIONS("no record named 'missing'");
  CHECK_STATUS(mb_payload_ao(p, NULL, c2, vc - 1), MB_STATUS_INVALID_ARGUMENT);
  CHECK_STATUS(mb_payload_ao(p, NULL, NULL, vc), MB_STATUS_INVALID_ARGUMENT);
  CHECK(c2[0] == -1 && c2[vc - 1] == -1);
  mb_payload_free(p);
  p = NULL;

  /* Two AO records and no default name: name one. */
  {
    fx_mesh two = load("sphere.obj");
    REQUIRE(fx_encode_ao(&two, "a1", 4) == 0);
    REQUIRE(fx_encode_ao(&two, "a2", 8) == 0);
    CHECK_STATUS(mb_decode_ao(two.positions, vc, NULL, c1, vc), MB_STATUS_INVALID_ARGUMENT);
    ERROR_MENTIONS("several AO records");
    REQUIRE(fx_decode_ao_cpp(two.positions, vc, "a2", cpp) == 0);
    CHECK_STATUS(mb_decode_ao(two.positions, vc, "a2", c1, vc), MB_STATUS_OK);
    CHECK(same_floats(cpp, c1, vc));
    REQUIRE(mb_locate(two.positions, vc, &p) == MB_STATUS_OK);
    CHECK_STATUS(mb_payload_ao(p, "a2", c2, vc), MB_STATUS_OK);
    CHECK(same_floats(cpp, c2, vc));
    CHECK_STATUS(mb_payload_ao(p, NULL, c2, vc), MB_STATUS_INVALID_ARGUMENT);
    mb_payload_free(p);
    p = NULL;
    fx_mesh_free(&two);
  }

  /* The mesh edited after the encode (one vertex added at a new position beyond the others on
   * x, same exponent: the container still reads, the groups no longer match): invalid-mesh. */
  {
    float* more = (float*)malloc(3 * (vc + 1) * sizeof(float));
    float* out = (float*)malloc((vc + 1) * sizeof(float));
    REQUIRE(more && out);
    memcpy(more, m.positions, 3 * vc * sizeof(float));
    more[3 * vc] = 1.5f;
    more[3 * vc + 1] = 0.5f;
    more[3 * vc + 2] = 0.5f;
    CHECK_STATUS(mb_decode_ao(more, vc + 1, NULL, out, vc + 1), MB_STATUS_INVALID_MESH);
    REQUIRE(mb_locate(more, vc + 1, &p) == MB_STATUS_OK);
    CHECK_STATUS(mb_payload_ao(p, NULL, out, vc + 1), MB_STATUS_INVALID_MESH);
    mb_payload_free(p);
    free(out);
    free(more);
  }
  free(cpp);
  free(c1);
  free(c2);
  fx_mesh_free(&m);
}

/* ---------------------------------------------------------------------------------------- */
/* Fracture */

static int compare_edges(const void* a, const void* b) {
  const uint64_t x = *(const uint64_t*)a, y = *(const uint64_t*)b;
  return (x > y) - (x < y);
}

/* Closed and consistently oriented: every directed edge once, and its reverse once. */
static int is_closed(const uint32_t* t, size_t triangles, size_t vertices) {
  const size_t e = 3 * triangles;
  uint64_t* edges = (uint64_t*)malloc(e * sizeof(uint64_t));
  size_t i;
  int ok = triangles > 0;
  REQUIRE(edges != NULL);
  for (i = 0; i < e; ++i) {
    const uint32_t a = t[i], b = t[i % 3 == 2 ? i - 2 : i + 1];
    if (a >= vertices || b >= vertices || a == b) ok = 0;
    edges[i] = ((uint64_t)a << 32) | b;
  }
  qsort(edges, e, sizeof(uint64_t), compare_edges);
  for (i = 0; ok && i < e; ++i) {
    const uint64_t rev = (edges[i] << 32) | (edges[i] >> 32);
    if (i + 1 < e && edges[i + 1] == edges[i]) ok = 0;
    if (!bsearch(&rev, edges, e, sizeof(uint64_t), compare_edges)) ok = 0;
  }
  free(edges);
  return ok;
}

static double volume_of(const float* p, const uint32_t* t, size_t triangles) {
  double v = 0;
  size_t i;
  for (i = 0; i < triangles; ++i) {
    const float* a = p + 3 * t[3 * i];
    const float* b = p + 3 * t[3 * i + 1];
    const float* c = p + 3 * t[3 * i + 2];
    v += ((double)a[0] * ((double)b[1] * c[2] - (double)b[2] * c[1]) -
          (double)a[1] * ((double)b[0] * c[2] - (double)b[2] * c[0]) +
          (double)a[2] * ((double)b[0] * c[1] - (double)b[1] * c[0])) /
         6.0;
  }
  return v;
}

/* mb_decode_fragments_with_surface(): a TEXCOORD_0 that is (x, y) of each corner (linear, so a
 * surface vertex's interpolated value is its own (x, y)) and material 7 on every input triangle.
 * Every fragment carries TEXCOORD_0 and NORMAL; surface faces keep material 7 and their UVs, cut
 * faces are MB_INTERIOR_MATERIAL; NORMAL is unit length. Bad surfaces are refused. */
static void test_fragments_carry_the_surface(const fx_mesh* m) {
  const size_t corners = 3 * m->triangle_count;
  float* uv = (float*)malloc(2 * corners * sizeof(float));
  int32_t* materials = (int32_t*)malloc(m->triangle_count * sizeof(int32_t));
  mb_attribute channel;
  mb_surface surface;
  mb_fragments* f = NULL;
  size_t i, j, k, surface_vertices = 0, interior_faces = 0;
  REQUIRE(uv != NULL && materials != NULL);
  for (i = 0; i < corners; ++i) {
    const float* p = &m->positions[3 * m->triangles[i]];
    uv[2 * i] = p[0];
    uv[2 * i + 1] = p[1];
  }
  for (i = 0; i < m->triangle_count; ++i) materials[i] = 7;
  channel.name = "TEXCOORD_0";
  channel.components = 2;
  channel.values = uv;
  surface.attributes = &channel;
  surface.attribute_count = 1;
  surface.materials = materials;
  CHECK_STATUS(mb_decode_fragments_with_surface(m->positions, m->vertex_count, m->triangles,
                                                m->triangle_count, NULL, NULL, &surface, &f),
               MB_STATUS_OK);
  REQUIRE(f != NULL);
  CHECK(mb_fragments_count(f) == 4);
  for (i = 0; i < mb_fragments_count(f); ++i) {
    mb_fragment frag;
    mb_attribute tex, normal;
    const int32_t* mat = mb_fragment_materials(f, i);
    int have_tex = 0, have_normal = 0;
    memset(&tex, 0, sizeof tex);
    memset(&normal, 0, sizeof normal);
    CHECK_STATUS(mb_fragments_get(f, i, &frag), MB_STATUS_OK);
    REQUIRE(mat != NULL);
    for (k = 0; k < mb_fragment_attribute_count(f, i); ++k) {
      mb_attribute a;
      CHECK_STATUS(mb_fragment_attribute(f, i, k, &a), MB_STATUS_OK);
      if (strcmp(a.name, "TEXCOORD_0") == 0) tex = a, have_tex = 1;
      if (strcmp(a.name, "NORMAL") == 0) normal = a, have_normal = 1;
    }
    REQUIRE(have_tex && have_normal);
    CHECK(tex.components == 2 && normal.components == 3);
    for (j = 0; j < frag.triangle_count; ++j) {
      CHECK(mat[j] == 7 || mat[j] == MB_INTERIOR_MATERIAL);
      CHECK((mat[j] == MB_INTERIOR_MATERIAL) == (frag.interior[j] == 1));
      if (mat[j] == MB_INTERIOR_MATERIAL) {
        ++interior_faces;
        continue;
      }
      for (k = 0; k < 3; ++k) {
        const uint32_t v = frag.triangles[3 * j + k];
        const float* n = &normal.values[3 * v];
        CHECK(fabs((double)tex.values[2 * v] - frag.positions[3 * v]) <= 1e-6);
        CHECK(fabs((double)tex.values[2 * v + 1] - frag.positions[3 * v + 1]) <= 1e-6);
        CHECK(fabs(sqrt((double)n[0] * n[0] + (double)n[1] * n[1] + (double)n[2] * n[2]) - 1) <=
              1e-5);
        ++surface_vertices;
      }
    }
  }
  CHECK(surface_vertices > 0 && interior_faces > 0);
  CHECK(mb_fragment_attribute_count(f, 4) == 0);
  CHECK(mb_fragment_materials(f, 4) == NULL);
  CHECK_STATUS(mb_fragment_attribute(f, 0, 99, &channel), MB_STATUS_INVALID_ARGUMENT);
  CHECK_STATUS(mb_fragment_attribute(NULL, 0, 0, &channel), MB_STATUS_INVALID_ARGUMENT);
  /* The same fragments cut without a surface, then given to mb_transfer_fragment_attributes()
   * (the path of a host with its own booleans): the same bytes as decoding with the surface. */
  {
    mb_fragments* plain = NULL;
    mb_fragments* moved = NULL;
    mb_fragment_input inputs[8];
    size_t n;
    CHECK_STATUS(mb_decode_fragments(m->positions, m->vertex_count, m->triangles,
                                     m->triangle_count, NULL, NULL, &plain),
                 MB_STATUS_OK);
    n = mb_fragments_count(plain);
    REQUIRE(n == 4);
    for (i = 0; i < n; ++i) {
      mb_fragment g;
      CHECK_STATUS(mb_fragments_get(plain, i, &g), MB_STATUS_OK);
      inputs[i].positions = g.positions;
      inputs[i].vertex_count = g.vertex_count;
      inputs[i].triangles = g.triangles;
      inputs[i].triangle_count = g.triangle_count;
      inputs[i].interior = g.interior;
    }
    CHECK_STATUS(mb_transfer_fragment_attributes(m->positions, m->vertex_count, m->triangles,
                                                 m->triangle_count, NULL, &surface, inputs, n,
                                                 &moved),
                 MB_STATUS_OK);
    REQUIRE(moved != NULL && mb_fragments_count(moved) == n);
    for (i = 0; i < n; ++i) {
      mb_fragment a, b;
      (void)mb_fragments_get(f, i, &a);
      (void)mb_fragments_get(moved, i, &b);
      CHECK(strcmp(a.name, b.name) == 0);
      CHECK(a.vertex_count == b.vertex_count && a.triangle_count == b.triangle_count);
      if (a.vertex_count != b.vertex_count || a.triangle_count != b.triangle_count) continue;
      CHECK(same_floats(a.positions, b.positions, 3 * a.vertex_count));
      CHECK(memcmp(a.triangles, b.triangles, 3 * a.triangle_count * sizeof(uint32_t)) == 0);
      CHECK(memcmp(mb_fragment_materials(f, i), mb_fragment_materials(moved, i),
                   a.triangle_count * sizeof(int32_t)) == 0);
      CHECK(fabs(a.volume - b.volume) <= 1e-12 * fabs(a.volume));
      CHECK(mb_fragment_attribute_count(f, i) == mb_fragment_attribute_count(moved, i));
      for (k = 0; k < mb_fragment_attribute_count(f, i); ++k) {
        mb_attribute x, y;
        (void)mb_fragment_attribute(f, i, k, &x);
        (void)mb_fragment_attribute(moved, i, k, &y);
        CHECK(strcmp(x.name, y.name) == 0 && x.components == y.components);
        CHECK(same_floats(x.values, y.values, x.components * a.vertex_count));
      }
    }
    CHECK(fabs(mb_fragments_input_volume(moved) - mb_fragments_input_volume(f)) <= 1e-9 * 8);
    inputs[1].interior = NULL;
    CHECK_STATUS(mb_transfer_fragment_attributes(m->positions, m->vertex_count, m->triangles,
                                                 m->triangle_count, NULL, &surface, inputs, n,
                                                 &moved),
                 MB_STATUS_INVALID_ARGUMENT);
    ERROR_MENTIONS("fragments[1].interior is NULL");
    mb_fragments_free(moved);
    mb_fragments_free(plain);
  }
  mb_fragments_free(f);
  f = NULL;

  /* Without a surface: no attributes, no materials. */
  CHECK_STATUS(mb_decode_fragments(m->positions, m->vertex_count, m->triangles, m->triangle_count,
                                   NULL, NULL, &f),
               MB_STATUS_OK);
  CHECK(mb_fragment_attribute_count(f, 0) == 0 && mb_fragment_materials(f, 0) == NULL);
  mb_fragments_free(f);
  f = NULL;

  /* Refused: 5 components, a NULL name, a material below -1. */
  channel.name = "TEXCOORD_0";
  channel.values = uv;
  channel.components = 5;
  CHECK_STATUS(mb_decode_fragments_with_surface(m->positions, m->vertex_count, m->triangles,
                                                m->triangle_count, NULL, NULL, &surface, &f),
               MB_STATUS_INVALID_ARGUMENT);
  ERROR_MENTIONS("components");
  channel.components = 2;
  channel.name = NULL;
  CHECK_STATUS(mb_decode_fragments_with_surface(m->positions, m->vertex_count, m->triangles,
                                                m->triangle_count, NULL, NULL, &surface, &f),
               MB_STATUS_INVALID_ARGUMENT);
  channel.name = "TEXCOORD_0";
  materials[3] = -2;
  CHECK_STATUS(mb_decode_fragments_with_surface(m->positions, m->vertex_count, m->triangles,
                                                m->triangle_count, NULL, NULL, &surface, &f),
               MB_STATUS_INVALID_ARGUMENT);
  CHECK(f == NULL);
  free(materials);
  free(uv);
}

static void test_cutters_match_cpp_and_are_closed(void) {
  fx_mesh m = load("cube.obj");
  mb_cutters* c = NULL;
  mb_cutter cut;
  size_t count = 0, vertices = 0, triangles = 0, sum_v = 0, sum_t = 0, i, j;
  mb_record_input note;
  uint32_t* bad;

  REQUIRE(fx_encode_fracture(&m, "cube_crack_flat.json", "fracture") == 0);
  note.type = MB_RECORD_TEXT;
  note.name = "note";
  note.data = (const uint8_t*)"n";
  note.size = 1;
  REQUIRE(mb_embed(m.positions, m.vertex_count, &note, 1, NULL, NULL) == MB_STATUS_OK);
  REQUIRE(fx_cutters_cpp(&m, NULL, &count, &vertices, &triangles) == 0);

  CHECK_STATUS(
      mb_decode_cutters(m.positions, m.vertex_count, m.triangles, m.triangle_count, NULL, &c),
      MB_STATUS_OK);
  REQUIRE(c != NULL);
  CHECK(mb_cutters_count(c) == 2 && count == 2);
  for (i = 0; i < mb_cutters_count(c); ++i) {
    char element[32];
    CHECK_STATUS(mb_cutters_get(c, i, &cut), MB_STATUS_OK);
    snprintf(element, sizeof element, "planes[%u]", (unsigned)i);
    CHECK(strcmp(cut.element, element) == 0);
    CHECK(cut.cells > 0);
    CHECK(cut.vertex_count > 0 && cut.triangle_count > 0);
    CHECK(is_closed(cut.triangles, cut.triangle_count, cut.vertex_count));
    for (j = 0; j < 3 * cut.vertex_count; ++j)
      CHECK(cut.positions_f32[j] == (float)cut.positions[j]);
    sum_v += cut.vertex_count;
    sum_t += cut.triangle_count;
  }
  CHECK(sum_v == vertices && sum_t == triangles);
  CHECK_STATUS(mb_cutters_get(c, 2, &cut), MB_STATUS_INVALID_ARGUMENT);
  CHECK_STATUS(mb_cutters_get(c, 0, NULL), MB_STATUS_INVALID_ARGUMENT);
  mb_cutters_free(c);
  c = NULL;

  CHECK_STATUS(
      mb_decode_cutters(m.positions, m.vertex_count, m.triangles, m.triangle_count, "fracture", &c),
      MB_STATUS_OK);
  mb_cutters_free(c);
  c = NULL;
  CHECK_STATUS(
      mb_decode_cutters(m.positions, m.vertex_count, m.triangles, m.triangle_count, "nope", &c),
      MB_STATUS_NOT_FOUND);
  CHECK_STATUS(
      mb_decode_cutters(m.positions, m.vertex_count, m.triangles, m.triangle_count, "note", &c),
      MB_STATUS_NOT_FOUND);
  ERROR_MENTIONS("not a fracture record");
  CHECK_STATUS(mb_decode_cutters(m.positions, m.vertex_count, m.triangles, 0, NULL, &c),
               MB_STATUS_INVALID_MESH);
  bad = (uint32_t*)malloc(3 * m.triangle_count * sizeof(uint32_t));
  REQUIRE(bad != NULL);
  memcpy(bad, m.triangles, 3 * m.triangle_count * sizeof(uint32_t));
  bad[7] = (uint32_t)m.vertex_count + 5;
  CHECK_STATUS(mb_decode_cutters(m.positions, m.vertex_count, bad, m.triangle_count, NULL, &c),
               MB_STATUS_INVALID_MESH);
  CHECK(c == NULL);

  /* Fragments: the real thing with CGAL, unsupported without. */
  {
    mb_fragments* f = NULL;
    mb_fragment frag;
    mb_fragment_options o;
    { /* Every build: the attribute transfer needs no boolean. The uncut cube as one fragment. */
      const size_t corners = 3 * m.triangle_count;
      float* uv = (float*)malloc(2 * corners * sizeof(float));
      uint8_t* none = (uint8_t*)calloc(m.triangle_count, 1);
      mb_attribute channel;
      mb_surface surface;
      mb_fragment_input whole;
      mb_fragments* t = NULL;
      REQUIRE(uv != NULL && none != NULL);
      for (i = 0; i < corners; ++i) {
        uv[2 * i] = m.positions[3 * m.triangles[i]];
        uv[2 * i + 1] = m.positions[3 * m.triangles[i] + 1];
      }
      channel.name = "TEXCOORD_0";
      channel.components = 2;
      channel.values = uv;
      surface.attributes = &channel;
      surface.attribute_count = 1;
      surface.materials = NULL;
      whole.positions = m.positions;
      whole.vertex_count = m.vertex_count;
      whole.triangles = m.triangles;
      whole.triangle_count = m.triangle_count;
      whole.interior = none;
      CHECK_STATUS(mb_transfer_fragment_attributes(m.positions, m.vertex_count, m.triangles,
                                                   m.triangle_count, NULL, &surface, &whole, 1,
                                                   &t),
                   MB_STATUS_OK);
      REQUIRE(t != NULL);
      CHECK(mb_fragments_count(t) == 1);
      {
        mb_fragment g;
        mb_attribute a;
        const int32_t* mat = mb_fragment_materials(t, 0);
        CHECK_STATUS(mb_fragments_get(t, 0, &g), MB_STATUS_OK);
        CHECK_STATUS(mb_fragment_attribute(t, 0, 0, &a), MB_STATUS_OK);
        CHECK(strcmp(a.name, "TEXCOORD_0") == 0 && a.components == 2);
        CHECK(g.triangle_count == m.triangle_count && mat != NULL);
        for (j = 0; j < g.vertex_count; ++j) {
          CHECK(a.values[2 * j] == g.positions[3 * j]);
          CHECK(a.values[2 * j + 1] == g.positions[3 * j + 1]);
        }
        for (j = 0; j < g.triangle_count; ++j) CHECK(mat[j] == MB_NO_MATERIAL);
        CHECK(fabs(g.volume - mb_fragments_input_volume(t)) <= 1e-12);
      }
      mb_fragments_free(t);
      t = NULL;
      CHECK_STATUS(mb_transfer_fragment_attributes(m.positions, m.vertex_count, m.triangles,
                                                   m.triangle_count, "note", &surface, &whole, 1,
                                                   &t),
                   MB_STATUS_NOT_FOUND);
      CHECK(t == NULL);
      free(none);
      free(uv);
    }
    if (!MB_TEST_EXPECT_FRAGMENTS) {
      CHECK_STATUS(mb_decode_fragments(m.positions, m.vertex_count, m.triangles, m.triangle_count,
                                       NULL, NULL, &f),
                   MB_STATUS_UNSUPPORTED);
      ERROR_MENTIONS("without the CGAL");
      CHECK(f == NULL);
      {
        mb_surface empty;
        memset(&empty, 0, sizeof empty);
        CHECK_STATUS(mb_decode_fragments_with_surface(m.positions, m.vertex_count, m.triangles,
                                                      m.triangle_count, NULL, NULL, &empty, &f),
                     MB_STATUS_UNSUPPORTED);
      }
    } else {
      double sum = 0;
      int interior = 0;
      mb_fragments* serial = NULL;
      CHECK_STATUS(mb_decode_fragments(m.positions, m.vertex_count, m.triangles, m.triangle_count,
                                       NULL, NULL, &f),
                   MB_STATUS_OK);
      REQUIRE(f != NULL);
      CHECK(mb_fragments_count(f) == 4); /* two crossing cracks */
      for (i = 0; i < mb_fragments_count(f); ++i) {
        char name[32];
        double v;
        CHECK_STATUS(mb_fragments_get(f, i, &frag), MB_STATUS_OK);
        snprintf(name, sizeof name, "fragment_%03u", (unsigned)i);
        CHECK(strcmp(frag.name, name) == 0);
        CHECK(is_closed(frag.triangles, frag.triangle_count, frag.vertex_count));
        v = volume_of(frag.positions, frag.triangles, frag.triangle_count);
        CHECK(fabs(v - frag.volume) <= 1e-6 * fabs(frag.volume));
        CHECK(frag.volume > 0.5 && frag.volume < 3.5); /* about a quarter of 8 */
        CHECK(frag.offset[0] == 0 && frag.offset[1] == 0 && frag.offset[2] == 0);
        for (j = 0; j < frag.triangle_count; ++j) interior += frag.interior[j] == 1;
        sum += frag.volume;
      }
      CHECK(interior > 0);
      /* [-1,1]^3, each coordinate moved by at most 2^-13 by the encode */
      CHECK(fabs(mb_fragments_input_volume(f) - 8.0) < 24 * 4 * 1.3e-4);
      CHECK(fabs(sum - mb_fragments_input_volume(f)) <= 1e-9 * 8.0);
      CHECK_STATUS(mb_fragments_get(f, 4, &frag), MB_STATUS_INVALID_ARGUMENT);
      CHECK_STATUS(mb_fragments_get(f, 0, NULL), MB_STATUS_INVALID_ARGUMENT);

      /* One thread gives the same bytes; explode moves the fragments apart. */
      memset(&o, 0, sizeof o);
      o.threads = 1;
      o.explode = 0.25;
      CHECK_STATUS(mb_decode_fragments(m.positions, m.vertex_count, m.triangles, m.triangle_count,
                                       "fracture", &o, &serial),
                   MB_STATUS_OK);
      CHECK(mb_fragments_count(serial) == mb_fragments_count(f));
      for (i = 0; i < mb_fragments_count(f) && i < mb_fragments_count(serial); ++i) {
        mb_fragment s;
        (void)mb_fragments_get(f, i, &frag);
        (void)mb_fragments_get(serial, i, &s);
        CHECK(s.vertex_count == frag.vertex_count && s.triangle_count == frag.triangle_count);
        if (s.vertex_count == frag.vertex_count)
          CHECK(same_floats(s.positions, frag.positions, 3 * s.vertex_count));
        CHECK(fabs((double)s.offset[0]) + fabs((double)s.offset[1]) + fabs((double)s.offset[2]) >
              0.1);
      }
      mb_fragments_free(serial);
      mb_fragments_free(f);
      f = NULL;

      test_fragments_carry_the_surface(&m);

      o.explode = NAN;
      CHECK_STATUS(mb_decode_fragments(m.positions, m.vertex_count, m.triangles, m.triangle_count,
                                       NULL, &o, &f),
                   MB_STATUS_INVALID_ARGUMENT);
      CHECK_STATUS(mb_decode_fragments(m.positions, m.vertex_count, m.triangles, m.triangle_count,
                                       "note", NULL, &f),
                   MB_STATUS_NOT_FOUND);
      /* Not closed: one triangle missing. */
      CHECK_STATUS(mb_decode_fragments(m.positions, m.vertex_count, m.triangles,
                                       m.triangle_count - 1, NULL, NULL, &f),
                   MB_STATUS_INVALID_MESH);
      CHECK_STATUS(
          mb_decode_fragments(m.positions, m.vertex_count, bad, m.triangle_count, NULL, NULL, &f),
          MB_STATUS_INVALID_MESH);
      CHECK(f == NULL);
    }
  }
  free(bad);
  fx_mesh_free(&m);
}

int main(void) {
  test_last_error_starts_empty_and_keeps_the_last_failure(); /* first: nothing failed yet */
  test_last_error_is_per_thread();
  test_versions_and_names();
  test_null_arguments_and_bad_sizes_are_invalid();
  test_no_payload();
  test_embed_then_locate_then_read_round_trips_bit_exact();
  test_embed_refuses_bad_records_and_options_without_writing();
  test_capacity_is_exact_and_does_not_fit_changes_nothing();
  test_corrupted_payload_gives_checksum_mismatch_and_no_data();
  test_ao_equals_cpp_decode_bit_for_bit();
  test_cutters_match_cpp_and_are_closed();
  if (g_failures) {
    fprintf(stderr, "capi_test: %d check(s) failed\n", g_failures);
    return 1;
  }
  printf("capi_test: all checks passed (fragments %s)\n",
         mb_fragments_supported() ? "with CGAL" : "unsupported: built without CGAL");
  return 0;
}
