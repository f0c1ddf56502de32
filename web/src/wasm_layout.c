/* The layout of the C API's structs in this WebAssembly build, for web/meshbits.mjs, which reads
 * and writes them in the module's memory: mb_js_layout() returns a static table of byte sizes and
 * offsets, in the order of the names listed in web/meshbits.mjs (LAYOUT_FIELDS). Reading it at
 * load time keeps the JS right when a struct of include/meshbits/meshbits.h changes. */
#include <stddef.h>
#include <stdint.h>

#include "meshbits/meshbits.h"

static const uint32_t kLayout[] = {
    /* mb_payload_info */
    sizeof(mb_payload_info), offsetof(mb_payload_info, settings), offsetof(mb_payload_info, e_ref),
    offsetof(mb_payload_info, format_version), offsetof(mb_payload_info, bits),
    offsetof(mb_payload_info, capacity_bits), offsetof(mb_payload_info, groups_used),
    offsetof(mb_payload_info, vertex_count), offsetof(mb_payload_info, record_count),
    offsetof(mb_payload_info, frame_min), offsetof(mb_payload_info, frame_max),
    offsetof(mb_payload_info, settings_string),
    /* mb_record_info */
    sizeof(mb_record_info), offsetof(mb_record_info, type), offsetof(mb_record_info, name),
    offsetof(mb_record_info, name_size), offsetof(mb_record_info, size),
    /* mb_cutter */
    sizeof(mb_cutter), offsetof(mb_cutter, element), offsetof(mb_cutter, positions_f32),
    offsetof(mb_cutter, vertex_count), offsetof(mb_cutter, triangles),
    offsetof(mb_cutter, triangle_count), offsetof(mb_cutter, cells),
    /* mb_record_input */
    sizeof(mb_record_input), offsetof(mb_record_input, type), offsetof(mb_record_input, name),
    offsetof(mb_record_input, data), offsetof(mb_record_input, size),
    /* mb_embed_options */
    sizeof(mb_embed_options), offsetof(mb_embed_options, settings),
    offsetof(mb_embed_options, replace_all), offsetof(mb_embed_options, discard_damaged),
    /* mb_embed_report */
    sizeof(mb_embed_report), offsetof(mb_embed_report, settings), offsetof(mb_embed_report, e_ref),
    offsetof(mb_embed_report, bits), offsetof(mb_embed_report, groups_used),
    offsetof(mb_embed_report, coordinates_changed),
    offsetof(mb_embed_report, measured_displacement), offsetof(mb_embed_report, bound),
    offsetof(mb_embed_report, replaced_settings), offsetof(mb_embed_report, settings_string),
    /* mb_attribute */
    sizeof(mb_attribute), offsetof(mb_attribute, name), offsetof(mb_attribute, components),
    offsetof(mb_attribute, values),
    /* mb_surface */
    sizeof(mb_surface), offsetof(mb_surface, attributes), offsetof(mb_surface, attribute_count),
    offsetof(mb_surface, materials),
    /* mb_fragment_input */
    sizeof(mb_fragment_input), offsetof(mb_fragment_input, positions),
    offsetof(mb_fragment_input, vertex_count), offsetof(mb_fragment_input, triangles),
    offsetof(mb_fragment_input, triangle_count), offsetof(mb_fragment_input, interior),
    /* mb_fragment */
    sizeof(mb_fragment), offsetof(mb_fragment, name), offsetof(mb_fragment, positions),
    offsetof(mb_fragment, vertex_count), offsetof(mb_fragment, triangles),
    offsetof(mb_fragment, triangle_count), offsetof(mb_fragment, interior),
    offsetof(mb_fragment, volume),
    /* scalars */
    sizeof(size_t), sizeof(void*)};

/* Not part of the C API: the table above, (number of entries, pointer to them). */
const uint32_t* mb_js_layout(uint32_t* count);
const uint32_t* mb_js_layout(uint32_t* count) {
  *count = (uint32_t)(sizeof kLayout / sizeof kLayout[0]);
  return kLayout;
}
