/* meshbits C API: read and write what a mesh carries in the low mantissa bits of its float32
 * positions, from C, from a WebAssembly module and from any language with a C FFI (C#, Rust,
 * Python). It binds the C++ use-case API (docs/api.md) and adds nothing to it: every function
 * below names the C++ call it wraps, whose contract (errors, guarantees, cost) it keeps.
 * Guide, ownership rules and bindings: docs/c_api.md.
 *
 * C99, no C++ type crosses the boundary, no exception either: every C++ exception (std::bad_alloc
 * included) is caught and becomes MB_STATUS_OUT_OF_MEMORY or MB_STATUS_INTERNAL.
 *
 * Conventions for every function:
 * - Positions are packed float x,y,z per vertex: `vertex_count` vertices are 3 * vertex_count
 *   floats. Triangles are packed uint32 vertex numbers, 3 per triangle. No strides.
 * - A function that can fail returns an mb_status. On failure it writes no output parameter
 *   (handles stay NULL, caller buffers are left as they were, positions are bit-identical) and
 *   sets this thread's mb_last_error() message.
 * - A NULL pointer where an input or an output is required, a count that overflows size_t when
 *   multiplied by 3, an index out of range or a buffer too small is MB_STATUS_INVALID_ARGUMENT,
 *   never a crash. Bad *data* (a damaged payload, hostile record bytes) is a status, never a crash
 *   or an out-of-bounds read.
 * - Names passed in are NUL-terminated UTF-8. NULL (or "") as a record name means "the default
 *   rule" of the C++ find_record(): the record of the type's default name ("ao", "fracture"),
 *   else the only record of that type.
 *
 * Ownership (as in cgltf):
 * - The library allocates every handle (mb_payload, mb_cutters, mb_fragments) and the caller
 *   frees it with the matching mb_*_free(); a free function accepts NULL.
 * - Pointers a handle hands out (names, record bodies, cutter and fragment arrays) are BORROWED:
 *   they point into the handle and stay valid, unchanged, until that handle is freed. Never free
 *   them yourself.
 * - Caller buffers (positions, AO output, records to embed, option and report structs) are owned
 *   by the caller; the library never keeps a pointer to them after the call returns. A handle does
 *   not keep the positions it was made from either.
 * - Strings returned by mb_status_string() and mb_version_string() are static. mb_last_error()
 *   returns a thread-local string, valid until the next failing call on the same thread.
 *
 * Thread safety: no global state except the thread-local last error. Handles are immutable once
 * created: several threads may read one handle concurrently. Calls on different positions may run
 * concurrently; mb_embed() must be the only user of its positions while it runs.
 *
 * Licence: the library meshbits_c is MIT, except that when it is built with the CGAL adapter
 * (CMake: MESHBITS_WITH_CGAL and MESHBITS_C_WITH_CGAL, both ON by default) it links
 * meshbits::boolean_cgal for mb_decode_fragments() and is then GPL-3.0-or-later as distributed
 * (LICENSE). Built without it (-DMESHBITS_C_WITH_CGAL=OFF, and the WebAssembly build) everything
 * works but mb_decode_fragments(), which returns MB_STATUS_UNSUPPORTED; mb_decode_cutters() gives
 * the cutters to cut with a boolean library of your own. */
#ifndef MESHBITS_MESHBITS_H
#define MESHBITS_MESHBITS_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Symbol visibility: empty for the static library (the default). A shared build or a wrapper
 * (Emscripten's EMSCRIPTEN_KEEPALIVE) may define MB_API before including this header. */
#ifndef MB_API
#define MB_API
#endif

/* ------------------------------------------------------------------------------------------ */
/* Version */

/* The version of the library this header belongs to (the CMake project version). */
#define MB_VERSION_MAJOR 0
#define MB_VERSION_MINOR 3
#define MB_VERSION_PATCH 0
#define MB_VERSION ((MB_VERSION_MAJOR << 16) | (MB_VERSION_MINOR << 8) | MB_VERSION_PATCH)

/* The linked library's version, MB_VERSION's encoding: compare with MB_VERSION to catch a header
 * and a library of different versions. Before 1.0 a minor version may change this API. */
MB_API uint32_t mb_version(void);
/* "0.3.0": static string. */
MB_API const char* mb_version_string(void);
/* The container format version this library writes and reads (docs/format.md; 1). */
MB_API uint32_t mb_format_version(void);
/* 1 when mb_decode_fragments() is available (built with the CGAL adapter), else 0. */
MB_API int mb_fragments_supported(void);

/* ------------------------------------------------------------------------------------------ */
/* Status and errors */

/* meshbits::Status, value for value (core/status.hpp), and the C API's own three. */
typedef enum mb_status {
  MB_STATUS_OK = 0,
  MB_STATUS_INVALID_ARGUMENT = 1,    /* a parameter outside its documented range, NULL, bad size */
  MB_STATUS_IO_ERROR = 2,            /* (not returned by this API: it reads no file) */
  MB_STATUS_PARSE_ERROR = 3,         /* (not returned by this API) */
  MB_STATUS_UNSUPPORTED = 4,         /* built without what the call needs (mb_decode_fragments
                                        without CGAL); a cut that would leave a non-manifold piece */
  MB_STATUS_INVALID_MESH = 5,        /* NaN/Inf positions, indices out of range, not a closed solid,
                                        the mesh was edited since the record was encoded */
  MB_STATUS_NO_PAYLOAD = 6,          /* the positions carry no meshbits container */
  MB_STATUS_UNSUPPORTED_VERSION = 7, /* a container of a newer format version */
  MB_STATUS_CHECKSUM_MISMATCH = 8,   /* header or record checksum wrong: the payload is corrupted */
  MB_STATUS_TRUNCATED = 9,           /* the container claims more bits than the mesh holds */
  MB_STATUS_TRAILING_DATA = 10,      /* a record body with bytes after its last field */
  MB_STATUS_MALFORMED_RECORD = 11,   /* a record body whose fields are out of range */
  MB_STATUS_DOES_NOT_FIT = 12,       /* the payload needs more bits than the mesh has */
  MB_STATUS_NOT_FOUND = 13,          /* no record of that name / type, or of another type */
  MB_STATUS_CANCELLED = 14,          /* (not returned by this API) */
  MB_STATUS_OUT_OF_MEMORY = 100,     /* an allocation failed; nothing was changed */
  MB_STATUS_INTERNAL = 101 /* an unexpected exception or a failed internal check (a bug) */
} mb_status;

/* Short stable name of a status, e.g. "checksum-mismatch" (the CLI's --json names): static
 * string; "unknown" for a value not listed above. Never fails. */
MB_API const char* mb_status_string(mb_status status);

/* The message of the last call on this thread that failed, e.g. "no record named 'x' (records:
 * 'ao' (ao))": what is wrong and what to do, record names escaped. "" if no call failed on this
 * thread yet. A successful call does not change it. Valid until the next failing call on this
 * thread; copy it to keep it. Never NULL. */
MB_API const char* mb_last_error(void);

/* ------------------------------------------------------------------------------------------ */
/* Records and settings */

/* Record types (docs/format.md section 5). Values 5..15 are types this version keeps opaque
 * ("unknown"): listed and readable as bytes, never interpreted. */
typedef enum mb_record_type {
  MB_RECORD_ANY = 0, /* only as a search key: mb_payload_find() */
  MB_RECORD_BLOB = 1,
  MB_RECORD_TEXT = 2,
  MB_RECORD_AO = 3,
  MB_RECORD_FRACTURE = 4
} mb_record_type;

/* "blob", "text", "ao", "fracture", "unknown" (5..15 and anything else): static string. */
MB_API const char* mb_record_type_name(uint32_t type);

/* Reservoir settings: which low bits of which coordinates carry data (docs/format.md section 2). */
typedef enum mb_settings_mode {
  MB_SETTINGS_AUTO = 0,     /* as input only: the existing container's, else the default */
  MB_SETTINGS_FIXED = 1,    /* value = bits per coordinate, 1..23 */
  MB_SETTINGS_TOLERANCE = 2 /* value = exponent offset, -22..0: at most 2^(e_ref + value) */
} mb_settings_mode;

typedef struct mb_settings {
  int32_t mode;  /* an mb_settings_mode */
  int32_t value; /* see mb_settings_mode */
} mb_settings;

/* Size of the settings strings in the structs below (with the NUL). */
#define MB_SETTINGS_STRING_SIZE 64

/* ------------------------------------------------------------------------------------------ */
/* Locating the payload (C++: inspect_payload(), core/inspect.hpp) */

/* A located container: its settings, records and bodies, and the mesh's groups. Opaque. */
typedef struct mb_payload mb_payload;

/* Finds the container in `positions` (no parameter needed: every candidate setting is tried) and
 * reads it with every record, decoding each AO record against the mesh's groups (a record that
 * does not decode is that record's error, reported by mb_payload_ao(), not here).
 * On success *out_payload is a new handle (mb_payload_free()); on failure it is left unchanged.
 * Errors: MB_STATUS_INVALID_ARGUMENT (NULL positions or out_payload), MB_STATUS_NO_PAYLOAD,
 * MB_STATUS_UNSUPPORTED_VERSION, MB_STATUS_TRUNCATED, MB_STATUS_CHECKSUM_MISMATCH,
 * MB_STATUS_MALFORMED_RECORD (the container as a whole cannot be trusted: no record is given),
 * MB_STATUS_OUT_OF_MEMORY. Never writes the positions, keeps no pointer to them.
 * Cost: O(n log n) (one sort of the coordinates, one complete layout); the handle keeps the
 * container (its bodies) and about 4 bytes per vertex (the groups, for mb_payload_ao()). */
MB_API mb_status mb_locate(const float* positions, size_t vertex_count, mb_payload** out_payload);

/* Frees the handle and everything it handed out. NULL: nothing. */
MB_API void mb_payload_free(mb_payload* payload);

/* What `meshbits info` prints about a payload. */
typedef struct mb_payload_info {
  mb_settings settings;    /* the container's (FIXED or TOLERANCE) */
  int32_t e_ref;           /* the mesh's reference exponent */
  uint32_t format_version; /* of the container (1) */
  uint64_t bits;           /* bits the container occupies */
  uint64_t capacity_bits;  /* bits the mesh holds under these settings */
  size_t groups_used;      /* position groups that hold the container */
  size_t vertex_count;     /* of the located positions */
  size_t record_count;
  float frame_min[3]; /* the bounding box with the slot bits cleared: the frame */
  float frame_max[3]; /*   fracture records are quantized in */
  /* "tolerance 2^-14 (offset -13)" or "fixed 10 bits" (ReservoirSettings::describe()). */
  char settings_string[MB_SETTINGS_STRING_SIZE];
} mb_payload_info;

/* Fills *out. Errors: MB_STATUS_INVALID_ARGUMENT (NULL). O(1). */
MB_API mb_status mb_payload_get_info(const mb_payload* payload, mb_payload_info* out);

/* Number of records, 0 for NULL. O(1). */
MB_API size_t mb_payload_record_count(const mb_payload* payload);

/* One record as list_records() reports it. */
typedef struct mb_record_info {
  uint32_t type;         /* mb_record_type; 5..15: unknown, kept opaque */
  const char* type_name; /* mb_record_type_name(type): static */
  const char* name;      /* borrowed, NUL-terminated, as stored (a hostile file may put any byte,
                            even NUL, in a name: name_size is the true length; escape it before
                            printing) */
  size_t name_size;      /* bytes of name, without the terminating NUL */
  uint64_t size;         /* body bytes */
} mb_record_info;

/* Fills *out with record `index` (container order). Errors: MB_STATUS_INVALID_ARGUMENT (NULL,
 * index >= record count). O(1). */
MB_API mb_status mb_payload_record_info(const mb_payload* payload, size_t index,
                                        mb_record_info* out);

/* The body of record `index`: *out_data (borrowed, valid until mb_payload_free(); never NULL on
 * success, also for an empty body) and *out_size bytes. A text record's body
 * is its UTF-8 value, NOT NUL-terminated. Any type is readable (an AO or fracture body is its raw
 * record bytes, docs/format.md). Errors: MB_STATUS_INVALID_ARGUMENT (NULL, index out of range).
 * O(1), no copy. */
MB_API mb_status mb_payload_record_body(const mb_payload* payload, size_t index,
                                        const uint8_t** out_data, size_t* out_size);

/* The index of a record, by the rules every meshbits command follows:
 * - type != MB_RECORD_ANY: find_record(): the record named `name`, which must be of `type`; with
 *   name NULL or "": the record of type's default name ("ao", "fracture"), else the only record of
 *   that type. MB_STATUS_NOT_FOUND ("no record named 'x'", "record 'x' is a text record, not an AO
 *   record", "no AO record"), MB_STATUS_INVALID_ARGUMENT ("several AO records (...): name one").
 * - type == MB_RECORD_ANY, name given: find_named_record(): the record named exactly `name` ("" is
 *   a valid name here), any type; MB_STATUS_NOT_FOUND.
 * - type == MB_RECORD_ANY, name NULL: find_data_record(): the only blob or text record (what
 *   `meshbits extract` reads without a name); MB_STATUS_NOT_FOUND, or MB_STATUS_INVALID_ARGUMENT
 *   when there are several.
 * Also MB_STATUS_INVALID_ARGUMENT for NULL payload/out_index or a type above 15. O(records). */
MB_API mb_status mb_payload_find(const mb_payload* payload, uint32_t type, const char* name,
                                 size_t* out_index);

/* ------------------------------------------------------------------------------------------ */
/* Ambient occlusion (C++: decode_ao(), ao/encode_ao.hpp; PayloadInspection::vertex_ao()) */

/* Per-vertex AO of the AO record find_record(kAo, name) chooses: one float per vertex, in vertex
 * order, 0..1, 1 = unoccluded, q / (2^bits - 1): bit-identical to the C++ decode_ao() and to what
 * `meshbits decode` writes. Writes exactly vertex_count floats to out_ao, which must hold
 * out_count >= vertex_count of them (the payload's vertex_count for mb_payload_ao()).
 * Errors: MB_STATUS_INVALID_ARGUMENT (NULL, out_count too small, several AO records and no name),
 * mb_locate()'s, MB_STATUS_NOT_FOUND (no such AO record), the record's own (MB_STATUS_TRUNCATED,
 * MB_STATUS_TRAILING_DATA, MB_STATUS_UNSUPPORTED_VERSION, MB_STATUS_MALFORMED_RECORD), and
 * MB_STATUS_INVALID_MESH when the mesh's group count differs from the record's (edited since
 * the encode). On failure out_ao is unchanged.
 * mb_decode_ao: from the positions alone; O(n log n), about 40 bytes per vertex of temporary
 * memory. mb_payload_ao: from a located payload (no second locate); O(vertices). */
MB_API mb_status mb_decode_ao(const float* positions, size_t vertex_count, const char* name,
                              float* out_ao, size_t out_count);
MB_API mb_status mb_payload_ao(const mb_payload* payload, const char* name, float* out_ao,
                               size_t out_count);

/* ------------------------------------------------------------------------------------------ */
/* Fracture: cutters (C++: decode_cutters(), fracture/encode_fracture.hpp) */

/* The cutter solids of a fracture record. Opaque. */
typedef struct mb_cutters mb_cutters;

/* The cutter solids of the fracture record find_record(kFracture, name) chooses, decoded in the
 * mesh's frame and built on the mesh (positions + triangles, which give the plane slabs' extent
 * and the tessellation's edge length): exactly the cutters the C++ decode_fracture() cuts with,
 * for a host that cuts with its own boolean library (three.js + manifold-3d, an engine's own).
 * Every cutter is closed, outward-oriented (counter-clockwise seen from outside) and free of
 * self-intersections. The mesh is not checked for closedness. A plane whose quadrilateral is not
 * convex needs an exact engine to be checked for folds and is refused here
 * (MB_STATUS_INVALID_ARGUMENT with the element in the message).
 * On success *out_cutters is a new handle (mb_cutters_free()). Errors: MB_STATUS_INVALID_ARGUMENT
 * (NULL, a recipe the builders refuse, several fracture records and no name), mb_locate()'s,
 * MB_STATUS_NOT_FOUND, the record's own, MB_STATUS_INVALID_MESH (no triangles, indices out of
 * range, the mesh edited since the encode). Cost: O(n log n) + the cutters (volumes: quality^3
 * noise samples). */
MB_API mb_status mb_decode_cutters(const float* positions, size_t vertex_count,
                                   const uint32_t* triangles, size_t triangle_count,
                                   const char* name, mb_cutters** out_cutters);

/* Frees the handle and everything it handed out. NULL: nothing. */
MB_API void mb_cutters_free(mb_cutters* cutters);

/* Number of cutters, 0 for NULL. O(1). */
MB_API size_t mb_cutters_count(const mb_cutters* cutters);

/* One cutter solid. Every pointer is borrowed (valid until mb_cutters_free()). */
typedef struct mb_cutter {
  const char* element;        /* the recipe element it comes from: "planes[0]", "cylinders[1]",
                                 "volumes[0]" (NUL-terminated) */
  const double* positions;    /* x,y,z per vertex, exact (what the C++ booleans use) */
  const float* positions_f32; /* the same rounded to float32 (for WebGL / manifold-3d) */
  size_t vertex_count;
  const uint32_t* triangles; /* 3 vertex numbers per triangle, counter-clockwise from outside */
  size_t triangle_count;
  uint32_t cells; /* planes: grid cells per side; cylinders: segments; volumes:
                     samples per axis */
} mb_cutter;

/* Fills *out with cutter `index` (recipe order: planes, cylinders, volumes). Errors:
 * MB_STATUS_INVALID_ARGUMENT (NULL, index out of range). O(1). */
MB_API mb_status mb_cutters_get(const mb_cutters* cutters, size_t index, mb_cutter* out);

/* ------------------------------------------------------------------------------------------ */
/* Fracture: fragments (C++: decode_fracture() with cgal_boolean_engine(); GPL, see the top) */

/* The fragments of a mesh cut by its fracture record. Opaque. */
typedef struct mb_fragments mb_fragments;

/* Options; all zero = the defaults. */
typedef struct mb_fragment_options {
  double explode;   /* offset each fragment this far (mesh units) from the mesh's centroid, for
                       viewing; 0: none. Finite, |explode| <= 1e30. */
  uint32_t threads; /* worker threads: 0 = all cores, 1 = the calling thread only. The bytes are
                       the same for any value. */
} mb_fragment_options;

/* The fragments of the mesh (positions + triangles; the mesh's own coordinates) cut by the
 * fracture record find_record(kFracture, name) chooses, ready to use: every fragment closed,
 * outward-oriented and free of self-intersections, float32, with per-triangle interior flags; the
 * same bytes for any thread count. options NULL: the defaults.
 * On success *out_fragments is a new handle (mb_fragments_free()). Errors: MB_STATUS_UNSUPPORTED
 * when the library was built without the CGAL adapter (mb_fragments_supported() == 0; use
 * mb_decode_cutters() and your own booleans); MB_STATUS_INVALID_ARGUMENT (NULL, bad options);
 * mb_decode_cutters()'s; MB_STATUS_INVALID_MESH (not a closed solid); MB_STATUS_UNSUPPORTED (a cut
 * that would leave a non-manifold piece). Cost: a solid check of the mesh, the cutters, one
 * boolean per (fragment, touching cutter) pair: milliseconds to seconds. */
MB_API mb_status mb_decode_fragments(const float* positions, size_t vertex_count,
                                     const uint32_t* triangles, size_t triangle_count,
                                     const char* name, const mb_fragment_options* options,
                                     mb_fragments** out_fragments);

/* Material numbers of mb_surface::materials and mb_fragment_materials(). */
#define MB_NO_MATERIAL (-1)       /* the format's default material */
#define MB_INTERIOR_MATERIAL (-2) /* a face a cut created (fragments only) */

/* One vertex attribute (C++: AttributeChannel, core/attributes.hpp). Everything is borrowed. */
typedef struct mb_attribute {
  const char* name;    /* NUL-terminated glTF semantic: "NORMAL", "TANGENT", "TEXCOORD_0",
                          "COLOR_0", ...; any other name is carried as plain floats */
  uint32_t components; /* 1..4 (NORMAL 3, TANGENT 4 with w = handedness, TEXCOORD 2, COLOR 3/4) */
  const float* values; /* input (mb_surface): one element per triangle CORNER, corner c of
                          triangle t at values[(3 * t + c) * components]; output
                          (mb_fragment_attribute()): one element per fragment vertex */
} mb_attribute;

/* What the input surface carries besides its positions (C++: SurfaceAttributes), for
 * mb_decode_fragments_with_surface(). Read during the call only. */
typedef struct mb_surface {
  const mb_attribute* attributes; /* attribute_count channels (NULL when 0), distinct names */
  size_t attribute_count;
  const int32_t* materials; /* one per triangle: your material number (>= 0) or MB_NO_MATERIAL;
                               NULL: all MB_NO_MATERIAL */
} mb_surface;

/* mb_decode_fragments() that also carries the surface's attributes and materials into the
 * fragments (C++: DecodeFractureOptions::attributes; docs/fragments.md): every channel is
 * interpolated onto each fragment vertex from the input triangle it lies on (vertices split where
 * the input's corners disagree: UV seams, hard edges), NORMAL and TANGENT renormalised; cut faces
 * get MB_INTERIOR_MATERIAL, the cutter's smooth NORMAL and interior TEXCOORD_0 in mesh units
 * (plane: its (u, v); cylinder: (angle x radius, distance along the axis); volume: a box
 * projection), COLOR_n white. A surface without NORMAL or TEXCOORD_0 still gets both. Read them
 * with mb_fragment_attribute_count(), mb_fragment_attribute() and mb_fragment_materials().
 * surface NULL: exactly mb_decode_fragments(). Errors: mb_decode_fragments()'s, and
 * MB_STATUS_INVALID_ARGUMENT for a channel with a NULL name or values, components outside 1..4,
 * a repeated name, a material below -1. Cost: mb_decode_fragments()'s plus 0.05-0.25x of it. */
MB_API mb_status mb_decode_fragments_with_surface(const float* positions, size_t vertex_count,
                                                  const uint32_t* triangles, size_t triangle_count,
                                                  const char* name,
                                                  const mb_fragment_options* options,
                                                  const mb_surface* surface,
                                                  mb_fragments** out_fragments);

/* Number of attribute channels of fragment `index` (0 when decoded without a surface, for NULL or
 * an index out of range). O(1). */
MB_API size_t mb_fragment_attribute_count(const mb_fragments* fragments, size_t index);

/* Fills *out with channel `channel` of fragment `index` (values: vertex_count * components
 * floats, borrowed). Errors: MB_STATUS_INVALID_ARGUMENT (NULL, an index out of range). O(1). */
MB_API mb_status mb_fragment_attribute(const mb_fragments* fragments, size_t index, size_t channel,
                                       mb_attribute* out);

/* The material of each triangle of fragment `index` (triangle_count entries, borrowed): the
 * input's material number, MB_NO_MATERIAL or MB_INTERIOR_MATERIAL. NULL when decoded without a
 * surface (use mb_fragment::interior), for NULL or an index out of range. O(1). */
MB_API const int32_t* mb_fragment_materials(const mb_fragments* fragments, size_t index);

/* One fragment your own boolean library cut (from the solids of mb_decode_cutters()), for
 * mb_transfer_fragment_attributes(). Read during the call only. */
typedef struct mb_fragment_input {
  const float* positions; /* x,y,z per vertex, in the mesh's coordinates (no explode offset) */
  size_t vertex_count;
  const uint32_t* triangles; /* 3 vertex numbers per triangle */
  size_t triangle_count;
  const uint8_t* interior; /* one per triangle: 1 = a face a cutter made, 0 = the mesh's surface */
} mb_fragment_input;

/* The attributes and materials of fragments cut by YOUR booleans (C++:
 * FragmentAttributeTransfer, fracture/fragment_attributes.hpp): the same transfer as
 * mb_decode_fragments_with_surface(), applied to `fragment_count` fragments of the mesh cut by
 * the cutters of its fracture record `name` (mb_decode_cutters() of the same arrays and name:
 * their frames give the interior UVs and normals). Each surface face (interior 0) must lie within
 * one input triangle, as corefinement output does (CGAL, Cork); a library that merges coplanar
 * triangles into larger faces (manifold-3d) gets clamped, wrong values on them: carry the
 * surface's attributes through its own vertex properties there and use this for the cut faces,
 * whose values depend only on position and cutter. No boolean runs, so this works in every build
 * (also without CGAL, and in the WebAssembly module). On success *out_fragments is a new handle:
 * fragment i is fragments[i] with its vertices split where the corners' attributes differ (read
 * positions and triangles from the handle, not from your arrays; triangles keep their order),
 * named "fragment_000", ..., offset 0, volume signed (from the mesh's box centre, like
 * mb_fragments_input_volume(), which is the input's). Errors: MB_STATUS_INVALID_ARGUMENT (NULL,
 * a bad surface as in mb_decode_fragments_with_surface(), a fragment's index out of range or NULL
 * array); mb_decode_cutters()'s (no payload, no fracture record). Cost: O(n log n) for the mesh
 * and cutters, then O(t log t) per fragment of t triangles. */
MB_API mb_status mb_transfer_fragment_attributes(const float* positions, size_t vertex_count,
                                                 const uint32_t* triangles, size_t triangle_count,
                                                 const char* name, const mb_surface* surface,
                                                 const mb_fragment_input* fragments,
                                                 size_t fragment_count,
                                                 mb_fragments** out_fragments);

/* Frees the handle and everything it handed out. NULL: nothing. */
MB_API void mb_fragments_free(mb_fragments* fragments);

/* Number of fragments, 0 for NULL. O(1). */
MB_API size_t mb_fragments_count(const mb_fragments* fragments);

/* Volume of the mesh's solid, from the same origin as mb_fragment::volume (the fragments' volumes
 * add up to it up to double rounding, relative ~1e-9). 0 for NULL. */
MB_API double mb_fragments_input_volume(const mb_fragments* fragments);

/* One fragment. Every pointer is borrowed (valid until mb_fragments_free()). */
typedef struct mb_fragment {
  const char* name;       /* "fragment_000", ... (NUL-terminated) */
  const float* positions; /* x,y,z per vertex, finite */
  size_t vertex_count;
  const uint32_t* triangles; /* 3 vertex numbers per triangle, counter-clockwise = front */
  size_t triangle_count;
  const uint8_t* interior; /* one per triangle: 1 = face created by a cut, 0 = original surface */
  float offset[3];         /* translation for viewing (mb_fragment_options::explode) */
  double volume;           /* signed, same origin as mb_fragments_input_volume() */
} mb_fragment;

/* Fills *out with fragment `index`. Errors: MB_STATUS_INVALID_ARGUMENT (NULL, index out of
 * range). O(1). */
MB_API mb_status mb_fragments_get(const mb_fragments* fragments, size_t index, mb_fragment* out);

/* ------------------------------------------------------------------------------------------ */
/* Embedding blob and text records (C++: embed(), embed_capacity(), core/records.hpp) */

/* A record to embed. Everything is read during the call only. */
typedef struct mb_record_input {
  uint32_t type;       /* MB_RECORD_BLOB or MB_RECORD_TEXT (AO and fracture records are written
                          by their encoders, not here: MB_STATUS_INVALID_ARGUMENT) */
  const char* name;    /* NUL-terminated printable UTF-8, at most 127 bytes; for a text record
                          the key */
  const uint8_t* data; /* size bytes (a text record's value: UTF-8, no NUL needed); may be NULL
                          only when size is 0 */
  size_t size;
} mb_record_input;

/* Options; all zero = the defaults. */
typedef struct mb_embed_options {
  mb_settings settings; /* MB_SETTINGS_AUTO (0): the existing container's, else the default
                           tolerance (at most 2^-21 of the bounding-box diagonal) */
  int replace_all;      /* nonzero: drop every record already in the mesh */
  int discard_damaged;  /* nonzero: overwrite a payload that cannot be read instead of failing */
} mb_embed_options;

/* What mb_embed() wrote. */
typedef struct mb_embed_report {
  mb_settings settings; /* the container's */
  int32_t e_ref;        /* the mesh's reference exponent */
  uint64_t bits;        /* bits of the whole container written */
  size_t groups_used;   /* position groups it occupies */
  size_t coordinates_changed;
  double measured_displacement[3]; /* largest |new - old| per axis, mesh units */
  double bound[3];                 /* guaranteed bound per axis for these settings */
  int replaced_settings;           /* 1: an older container of other settings was destroyed */
  char settings_string[MB_SETTINGS_STRING_SIZE]; /* as in mb_payload_info */
} mb_embed_report;

/* Adds `records` to the container in `positions` (a record of the same name is replaced in
 * place, the others kept unless options->replace_all; a name repeated within `records`: the
 * later one replaces the earlier) or creates one, and writes it into the slot bits; then reads it
 * back. options NULL: the defaults; report NULL: not reported.
 * Guarantee: only slot bits change, each coordinate by at most report->bound[axis]; ON ANY ERROR
 * THE POSITIONS ARE BIT-IDENTICAL TO WHAT THEY WERE.
 * Errors: MB_STATUS_INVALID_ARGUMENT (NULL positions, no record at all (a container with none
 * is refused; record_count 0 with replace_all does not clear a mesh), records NULL, a record
 * with NULL name or NULL data and size > 0, a type other than blob/text, invalid settings, a name
 * that is not printable UTF-8 or longer than 127 bytes, text that is not UTF-8, more than 127
 * records, settings an AO or fracture record in the mesh cannot follow), MB_STATUS_DOES_NOT_FIT,
 * the damaged-payload statuses of mb_locate() unless options->discard_damaged,
 * MB_STATUS_OUT_OF_MEMORY. Cost: O(n log n) + O(container bits); copies the records once. */
MB_API mb_status mb_embed(float* positions, size_t vertex_count, const mb_record_input* records,
                          size_t record_count, const mb_embed_options* options,
                          mb_embed_report* report);

/* The size query: what mb_embed() would write into. */
typedef struct mb_capacity {
  mb_settings settings; /* those mb_embed() would use (a damaged container counts as none) */
  int32_t e_ref;
  uint64_t capacity_bits;  /* bits of the whole container (header + records) */
  uint64_t max_body_bytes; /* largest body of one unnamed record alone in the container */
  char settings_string[MB_SETTINGS_STRING_SIZE];
} mb_capacity;

/* Fills *out for these positions and options (NULL: defaults). Never writes the positions.
 * Errors: MB_STATUS_INVALID_ARGUMENT (NULL, invalid settings), MB_STATUS_OUT_OF_MEMORY.
 * Cost: as mb_locate(). */
MB_API mb_status mb_embed_capacity(const float* positions, size_t vertex_count,
                                   const mb_embed_options* options, mb_capacity* out);

/* Largest body, in bytes, of one record whose name has name_bytes bytes that fits alone in a
 * container of capacity_bits (0 if not even an empty body fits). Never fails. O(log capacity). */
MB_API uint64_t mb_max_record_body_bytes(uint64_t capacity_bits, size_t name_bytes);

#ifdef __cplusplus
} /* extern "C" */
#endif

#endif /* MESHBITS_MESHBITS_H */
