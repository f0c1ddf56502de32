// meshbits for JavaScript: read (and write) what a mesh carries in the low mantissa bits of its
// float32 positions, in the browser or in Node, through the C API (include/meshbits/meshbits.h)
// compiled to WebAssembly (web/dist/meshbits.wasm, scripts/build_wasm.sh; docs/web.md).
//
//   import { load, MeshbitsError } from 'meshbits';
//   const mb = await load();                 // or load({ wasmBinary }) with the bytes of meshbits.wasm
//   const p = mb.locate(positions);          // Float32Array x,y,z per vertex; null: no payload
//   p.records;                               // [{ index, type, typeCode, name, size }]
//   const ao = p.ao();                       // Float32Array, one value per vertex, 1 = unoccluded
//   const cutters = p.cutters(indices);      // [{ element, positions, indices }] (typed arrays)
//   p.free();
//
// Typed arrays in and out, never one JS object per vertex. Every function copies its inputs into
// the module's memory and its outputs out of it: nothing returned aliases WebAssembly memory, and
// no input array is changed (embed() returns new positions). A damaged payload or bad input is a
// MeshbitsError with the C API's status (`status`: its stable name, `code`: its number) and its
// message (mb_last_error()). A payload object holds a C handle: call free() when done with it (it
// is also freed when garbage-collected, where FinalizationRegistry exists, but not promptly).
// Single-threaded: one module instance must not be used from two workers at once.

const MB_STATUS_OK = 0;
const MB_STATUS_NO_PAYLOAD = 6;
const RECORD_TYPES = { blob: 1, text: 2, ao: 3, fracture: 4 };
const RECORD_TYPE_NAMES = ['any', 'blob', 'text', 'ao', 'fracture'];

// Offsets of the C structs in this build, in the order web/src/wasm_layout.c lists them.
const LAYOUT_FIELDS = [
  'info.size', 'info.settings', 'info.e_ref', 'info.format_version', 'info.bits',
  'info.capacity_bits', 'info.groups_used', 'info.vertex_count', 'info.record_count',
  'info.frame_min', 'info.frame_max', 'info.settings_string',
  'record.size', 'record.type', 'record.name', 'record.name_size', 'record.body_size',
  'cutter.size', 'cutter.element', 'cutter.positions_f32', 'cutter.vertex_count',
  'cutter.triangles', 'cutter.triangle_count', 'cutter.cells',
  'input.size', 'input.type', 'input.name', 'input.data', 'input.data_size',
  'options.size', 'options.settings', 'options.replace_all', 'options.discard_damaged',
  'report.size', 'report.settings', 'report.e_ref', 'report.bits', 'report.groups_used',
  'report.coordinates_changed', 'report.measured_displacement', 'report.bound',
  'report.replaced_settings', 'report.settings_string',
  'attribute.size', 'attribute.name', 'attribute.components', 'attribute.values',
  'surface.size', 'surface.attributes', 'surface.attribute_count', 'surface.materials',
  'finput.size', 'finput.positions', 'finput.vertex_count', 'finput.triangles',
  'finput.triangle_count', 'finput.interior',
  'fragment.size', 'fragment.name', 'fragment.positions', 'fragment.vertex_count',
  'fragment.triangles', 'fragment.triangle_count', 'fragment.interior', 'fragment.volume',
  'size_t', 'pointer',
];

/** An error of the C API: `status` is its stable name ("checksum-mismatch", "not-found", ...),
 *  `code` the mb_status number, `message` what is wrong (and what to do). */
export class MeshbitsError extends Error {
  constructor(status, code, message) {
    super(message);
    this.name = 'MeshbitsError';
    this.status = status;
    this.code = code;
  }
}

const utf8 = new TextDecoder('utf-8');
const utf8Encoder = new TextEncoder();

async function defaultWasmBinary() {
  const url = new URL('./dist/meshbits.wasm', import.meta.url);
  if (typeof process === 'object' && process.versions && process.versions.node && url.protocol === 'file:') {
    const { readFile } = await import('node:fs/promises');
    return readFile(url);
  }
  const response = await fetch(url);
  if (!response.ok) throw new Error(`meshbits: cannot fetch ${url} (${response.status})`);
  return new Uint8Array(await response.arrayBuffer());
}

/** Loads the WebAssembly module. options.wasmBinary: the bytes of meshbits.wasm (ArrayBuffer or
 *  Uint8Array); default: dist/meshbits.wasm beside this file (read from disk in Node, fetched in
 *  a browser). Resolves to a Meshbits instance; each load() is an independent module. */
export async function load(options = {}) {
  const { default: createMeshbitsModule } = await import('./dist/meshbits.mjs');
  const wasmBinary = options.wasmBinary ?? (await defaultWasmBinary());
  const module = await createMeshbitsModule({ wasmBinary });
  return new Meshbits(module);
}

class Meshbits {
  #m;
  #layout;
  #registry;

  constructor(module) {
    this.#m = module;
    const countPtr = module._malloc(4);
    const table = module._mb_js_layout(countPtr);
    const count = module.HEAPU32[countPtr >> 2];
    module._free(countPtr);
    if (count !== LAYOUT_FIELDS.length) {
      throw new Error(`meshbits: dist/meshbits.wasm does not match meshbits.mjs (layout of ${count} fields, expected ${LAYOUT_FIELDS.length}): rebuild with scripts/build_wasm.sh`);
    }
    this.#layout = {};
    LAYOUT_FIELDS.forEach((name, i) => { this.#layout[name] = module.HEAPU32[(table >> 2) + i]; });
    if (this.#layout.size_t !== 4 || this.#layout.pointer !== 4) throw new Error('meshbits: expected a wasm32 module');
    this.#registry = typeof FinalizationRegistry === 'function'
      ? new FinalizationRegistry((handle) => module._mb_payload_free(handle)) : null;
  }

  /** "0.3.0": the C library's version. */
  get version() { return this.#cstring(this.#m._mb_version_string()); }
  /** The container format version the library reads and writes. */
  get formatVersion() { return this.#m._mb_format_version(); }
  /** false in this build: fragments need the CGAL adapter (use cutters() and your own booleans). */
  get fragmentsSupported() { return this.#m._mb_fragments_supported() !== 0; }

  /** Finds the payload in `positions` (Float32Array, x,y,z per vertex; no parameter needed).
   *  Returns a Payload, or null when the positions carry none. Throws MeshbitsError when a payload
   *  is present but cannot be trusted (checksum-mismatch, truncated, unsupported-version,
   *  malformed-record) or for bad input (invalid-argument). Cost: O(n log n). */
  locate(positions) {
    const m = this.#m;
    const vertexCount = checkPositions(positions, 'locate');
    const pos = this.#copyIn(positions);
    const out = m._malloc(4);
    try {
      m.HEAPU32[out >> 2] = 0;
      const status = m._mb_locate(pos, vertexCount, out);
      if (status === MB_STATUS_NO_PAYLOAD) return null;
      this.#check(status);
      return new Payload(this, m.HEAPU32[out >> 2], positions, vertexCount);
    } finally {
      m._free(out);
      m._free(pos);
    }
  }

  /** Embeds blob and text records into a copy of `positions`: records is an array of
   *  { type: 'blob'|'text', name, data } (data: Uint8Array, or a string for text). A record of the
   *  same name is replaced, the others kept. options: { settings: { mode: 'fixed'|'tolerance',
   *  value }, replaceAll, discardDamaged } (all optional). Returns { positions: Float32Array (the
   *  input is not changed), report }. Throws MeshbitsError (does-not-fit, invalid-argument, a
   *  damaged payload's status). Cost: O(n log n) + the container. */
  embed(positions, records, options = {}) {
    const m = this.#m;
    const L = this.#layout;
    const vertexCount = checkPositions(positions, 'embed');
    if (!Array.isArray(records)) throw new TypeError('meshbits.embed: records must be an array');
    const allocations = [];
    const alloc = (bytes) => { const p = m._malloc(Math.max(bytes, 1)); if (!p) throw new MeshbitsError('out-of-memory', 100, 'out of memory'); allocations.push(p); return p; };
    try {
      const pos = this.#copyIn(positions);
      allocations.push(pos);
      const inputs = alloc(L['input.size'] * Math.max(records.length, 1));
      records.forEach((r, i) => {
        const type = RECORD_TYPES[r.type];
        if (type !== 1 && type !== 2) throw new TypeError(`meshbits.embed: records[${i}].type must be 'blob' or 'text'`);
        if (typeof r.name !== 'string') throw new TypeError(`meshbits.embed: records[${i}].name must be a string`);
        const data = typeof r.data === 'string' ? utf8Encoder.encode(r.data) : r.data;
        if (!(data instanceof Uint8Array)) throw new TypeError(`meshbits.embed: records[${i}].data must be a Uint8Array or a string`);
        const name = this.#cstringIn(r.name, alloc);
        const bytes = alloc(data.length);
        m.HEAPU8.set(data, bytes);
        const at = inputs + i * L['input.size'];
        const u32 = m.HEAPU32;
        u32[(at + L['input.type']) >> 2] = type;
        u32[(at + L['input.name']) >> 2] = name;
        u32[(at + L['input.data']) >> 2] = bytes;
        u32[(at + L['input.data_size']) >> 2] = data.length;
      });
      const opts = alloc(L['options.size']);
      m.HEAPU8.fill(0, opts, opts + L['options.size']);
      if (options.settings) {
        const mode = { fixed: 1, tolerance: 2 }[options.settings.mode];
        if (!mode) throw new TypeError("meshbits.embed: options.settings.mode must be 'fixed' or 'tolerance'");
        m.HEAP32[(opts + L['options.settings']) >> 2] = mode;
        m.HEAP32[(opts + L['options.settings'] + 4) >> 2] = options.settings.value | 0;
      }
      m.HEAP32[(opts + L['options.replace_all']) >> 2] = options.replaceAll ? 1 : 0;
      m.HEAP32[(opts + L['options.discard_damaged']) >> 2] = options.discardDamaged ? 1 : 0;
      const rep = alloc(L['report.size']);
      this.#check(m._mb_embed(pos, vertexCount, inputs, records.length, opts, rep));
      const out = new Float32Array(m.HEAPU8.buffer, pos, 3 * vertexCount).slice();
      return { positions: out, report: this.#readReport(rep) };
    } finally {
      for (const p of allocations) m._free(p);
    }
  }

  // ---- used by Payload (not part of the API) ----

  _module() { return this.#m; }
  _layout() { return this.#layout; }
  _register(payload, handle) { if (this.#registry) this.#registry.register(payload, handle, payload); }
  _unregister(payload) { if (this.#registry) this.#registry.unregister(payload); }
  _check(status) { this.#check(status); }
  _cstring(ptr, size) { return this.#cstring(ptr, size); }
  _cstringIn(s, alloc) { return this.#cstringIn(s, alloc); }
  _copyIn(array) { return this.#copyIn(array); }

  #check(status) {
    if (status === MB_STATUS_OK) return;
    const m = this.#m;
    throw new MeshbitsError(this.#cstring(m._mb_status_string(status)), status,
      this.#cstring(m._mb_last_error()));
  }

  // A NUL-terminated (or `size`-byte) UTF-8 string of the module's memory.
  #cstring(ptr, size) {
    const heap = this.#m.HEAPU8;
    let end = ptr;
    if (size === undefined) { while (heap[end] !== 0) ++end; } else { end = ptr + size; }
    return utf8.decode(heap.subarray(ptr, end));
  }

  #cstringIn(s, alloc) {
    const bytes = utf8Encoder.encode(s);
    const p = alloc(bytes.length + 1);
    this.#m.HEAPU8.set(bytes, p);
    this.#m.HEAPU8[p + bytes.length] = 0;
    return p;
  }

  // Copies a typed array into a new allocation (freed by the caller).
  #copyIn(array) {
    const m = this.#m;
    const p = m._malloc(Math.max(array.byteLength, 4));
    if (!p) throw new MeshbitsError('out-of-memory', 100, 'out of memory');
    m.HEAPU8.set(new Uint8Array(array.buffer, array.byteOffset, array.byteLength), p);
    return p;
  }

  #readReport(rep) {
    const m = this.#m;
    const L = this.#layout;
    const view = new DataView(m.HEAPU8.buffer);
    const settings = readSettings(view, rep + L['report.settings']);
    const f64 = (at) => [0, 1, 2].map((a) => view.getFloat64(at + 8 * a, true));
    return {
      settings: this.#cstring(rep + L['report.settings_string']),
      settingsMode: settings.mode,
      settingsValue: settings.value,
      eRef: view.getInt32(rep + L['report.e_ref'], true),
      bits: Number(view.getBigUint64(rep + L['report.bits'], true)),
      groupsUsed: view.getUint32(rep + L['report.groups_used'], true),
      coordinatesChanged: view.getUint32(rep + L['report.coordinates_changed'], true),
      measuredDisplacement: f64(rep + L['report.measured_displacement']),
      bound: f64(rep + L['report.bound']),
      replacedSettings: view.getInt32(rep + L['report.replaced_settings'], true) !== 0,
    };
  }
}

function readSettings(view, at) {
  const mode = view.getInt32(at, true);
  return { mode: mode === 1 ? 'fixed' : mode === 2 ? 'tolerance' : 'auto', value: view.getInt32(at + 4, true) };
}

function checkPositions(positions, fn) {
  if (!(positions instanceof Float32Array)) throw new TypeError(`meshbits.${fn}: positions must be a Float32Array`);
  if (positions.length % 3 !== 0) throw new TypeError(`meshbits.${fn}: positions.length must be a multiple of 3`);
  return positions.length / 3;
}

/** A located payload: its records and settings; decodes AO and cutters. Call free() when done. */
class Payload {
  #mb;
  #handle;
  #positions;
  #vertexCount;

  constructor(mb, handle, positions, vertexCount) {
    this.#mb = mb;
    this.#handle = handle;
    this.#positions = positions;
    this.#vertexCount = vertexCount;
    const m = mb._module();
    const L = mb._layout();
    const info = m._malloc(L['info.size']);
    const rec = m._malloc(L['record.size']);
    try {
      mb._check(m._mb_payload_get_info(handle, info));
      const view = new DataView(m.HEAPU8.buffer);
      const settings = readSettings(view, info + L['info.settings']);
      const f32 = (at) => [0, 1, 2].map((a) => view.getFloat32(at + 4 * a, true));
      /** As `meshbits info` prints it: "tolerance 2^-14 (offset -13)" or "fixed 10 bits". */
      this.settings = mb._cstring(info + L['info.settings_string']);
      this.settingsMode = settings.mode;
      this.settingsValue = settings.value;
      this.eRef = view.getInt32(info + L['info.e_ref'], true);
      this.formatVersion = view.getUint32(info + L['info.format_version'], true);
      this.bits = Number(view.getBigUint64(info + L['info.bits'], true));
      this.capacityBits = Number(view.getBigUint64(info + L['info.capacity_bits'], true));
      this.groupsUsed = view.getUint32(info + L['info.groups_used'], true);
      this.vertexCount = view.getUint32(info + L['info.vertex_count'], true);
      /** The fracture frame: the bounding box with the slot bits cleared. */
      this.frame = { min: f32(info + L['info.frame_min']), max: f32(info + L['info.frame_max']) };
      const count = view.getUint32(info + L['info.record_count'], true);
      const records = [];
      for (let i = 0; i < count; ++i) {
        mb._check(m._mb_payload_record_info(handle, i, rec));
        const v = new DataView(m.HEAPU8.buffer);
        const typeCode = v.getUint32(rec + L['record.type'], true);
        records.push(Object.freeze({
          index: i,
          type: typeCode >= 1 && typeCode <= 4 ? RECORD_TYPE_NAMES[typeCode] : 'unknown',
          typeCode,
          name: mb._cstring(v.getUint32(rec + L['record.name'], true), v.getUint32(rec + L['record.name_size'], true)),
          size: Number(v.getBigUint64(rec + L['record.body_size'], true)),
        }));
      }
      /** [{ index, type: 'blob'|'text'|'ao'|'fracture'|'unknown', typeCode, name, size }] */
      this.records = Object.freeze(records);
    } catch (e) {
      m._mb_payload_free(handle);
      throw e;
    } finally {
      m._free(rec);
      m._free(info);
    }
    mb._register(this, handle);
  }

  #live(fn) {
    if (!this.#handle) throw new Error(`meshbits: Payload.${fn}() after free()`);
    return this.#mb._module();
  }

  // mb_payload_find(): the index of a record by the C API's rules.
  #find(type, name, fn) {
    const m = this.#live(fn);
    const allocations = [];
    const alloc = (n) => { const p = m._malloc(n); allocations.push(p); return p; };
    try {
      const namePtr = name === undefined || name === null ? 0 : this.#mb._cstringIn(String(name), alloc);
      const out = alloc(4);
      this.#mb._check(m._mb_payload_find(this.#handle, type, namePtr, out));
      return m.HEAPU32[out >> 2];
    } finally {
      for (const p of allocations) m._free(p);
    }
  }

  /** The bytes of the record named `name` (any type), a copy. Without a name: the only blob or
   *  text record (what `meshbits extract` writes). Throws MeshbitsError not-found /
   *  invalid-argument (several and no name). */
  record(name) {
    const index = this.#find(0, name, 'record');
    const m = this.#mb._module();
    const out = m._malloc(8);
    try {
      this.#mb._check(m._mb_payload_record_body(this.#handle, index, out, out + 4));
      const data = m.HEAPU32[out >> 2];
      const size = m.HEAPU32[(out + 4) >> 2];
      return m.HEAPU8.slice(data, data + size);
    } finally {
      m._free(out);
    }
  }

  /** The value of the text record `name` (or of the only blob/text record), decoded as UTF-8. */
  text(name) {
    return utf8.decode(this.record(name));
  }

  /** Per-vertex AO (Float32Array, one value per located vertex, 0..1, 1 = unoccluded) of the AO
   *  record `name` (default: 'ao', else the only AO record): bit-identical to `meshbits decode`.
   *  Throws MeshbitsError (not-found, invalid-argument, the record's own status, invalid-mesh when
   *  the mesh was edited since the AO was encoded). Cost: O(vertices), no second locate. */
  ao(name) {
    const m = this.#live('ao');
    const allocations = [];
    const alloc = (n) => { const p = m._malloc(n); allocations.push(p); return p; };
    try {
      const namePtr = name === undefined || name === null ? 0 : this.#mb._cstringIn(String(name), alloc);
      const out = alloc(Math.max(4 * this.#vertexCount, 4));
      this.#mb._check(m._mb_payload_ao(this.#handle, namePtr, out, this.#vertexCount));
      return new Float32Array(m.HEAPU8.buffer, out, this.#vertexCount).slice();
    } finally {
      for (const p of allocations) m._free(p);
    }
  }

  /** The cutter solids of the fracture record `name` (default: 'fracture', else the only one),
   *  built on this mesh: `indices` (Uint32Array, 3 per triangle) with the positions given to
   *  locate() (which must be unchanged). Returns [{ element: 'planes[0]', positions: Float32Array,
   *  indices: Uint32Array, cells }], each closed and outward-oriented, in recipe order (planes,
   *  cylinders, volumes): what the C++ decode_fracture() cuts with. Throws MeshbitsError. */
  cutters(indices, name) {
    const m = this.#live('cutters');
    const mb = this.#mb;
    const L = mb._layout();
    if (!(indices instanceof Uint32Array)) throw new TypeError('meshbits: cutters(indices): indices must be a Uint32Array');
    if (indices.length % 3 !== 0) throw new TypeError('meshbits: cutters(indices): indices.length must be a multiple of 3');
    const allocations = [];
    const alloc = (n) => { const p = m._malloc(n); allocations.push(p); return p; };
    let handle = 0;
    try {
      const pos = mb._copyIn(this.#positions);
      allocations.push(pos);
      const tri = mb._copyIn(indices);
      allocations.push(tri);
      const namePtr = name === undefined || name === null ? 0 : mb._cstringIn(String(name), alloc);
      const out = alloc(4);
      m.HEAPU32[out >> 2] = 0;
      mb._check(m._mb_decode_cutters(pos, this.#vertexCount, tri, indices.length / 3, namePtr, out));
      handle = m.HEAPU32[out >> 2];
      const count = m._mb_cutters_count(handle);
      const cutter = alloc(L['cutter.size']);
      const result = [];
      for (let i = 0; i < count; ++i) {
        mb._check(m._mb_cutters_get(handle, i, cutter));
        const u32 = m.HEAPU32;
        const at = cutter >> 2;
        const vp = u32[at + (L['cutter.positions_f32'] >> 2)];
        const vc = u32[at + (L['cutter.vertex_count'] >> 2)];
        const tp = u32[at + (L['cutter.triangles'] >> 2)];
        const tc = u32[at + (L['cutter.triangle_count'] >> 2)];
        result.push({
          element: mb._cstring(u32[at + (L['cutter.element'] >> 2)]),
          positions: new Float32Array(m.HEAPU8.buffer, vp, 3 * vc).slice(),
          indices: new Uint32Array(m.HEAPU8.buffer, tp, 3 * tc).slice(),
          cells: u32[at + (L['cutter.cells'] >> 2)],
        });
      }
      return result;
    } finally {
      if (handle) m._mb_cutters_free(handle);
      for (const p of allocations) m._free(p);
    }
  }

  /** The input surface's attributes and materials carried onto fragments that YOUR booleans cut
   *  from cutters(indices, name) (C: mb_transfer_fragment_attributes(); docs/fragments.md): the
   *  same values the native decode_fracture() gives its fragments. surface: { attributes:
   *  [{ name ('TEXCOORD_0', 'NORMAL', 'TANGENT', 'COLOR_0', ... or any), components (1..4),
   *  values: Float32Array, one element per triangle CORNER of `indices` }], materials: Int32Array
   *  (one per triangle, >= 0 or -1) or omitted }. fragments: [{ positions: Float32Array (the
   *  mesh's coordinates), indices: Uint32Array, interior: Uint8Array (one per triangle: 1 = made
   *  by a cutter) }]. Returns one { name, positions, indices, interior, volume, attributes:
   *  [{ name, components, values: Float32Array per vertex }], materials: Int32Array (the input's
   *  number, -1 none, -2 a cut face) } per fragment: its vertices split where the corners'
   *  attributes differ (UV seams, hard edges, the crack's rim), triangles in the same order. Cut
   *  faces get a smooth NORMAL and interior TEXCOORD_0 in mesh units. Throws MeshbitsError
   *  (invalid-argument for a bad surface or fragment, not-found, ...). Cost: O(n log n) for the
   *  mesh and its cutters, O(t log t) per fragment. */
  fragmentAttributes(indices, surface, fragments, name) {
    const m = this.#live('fragmentAttributes');
    const mb = this.#mb;
    const L = mb._layout();
    const fn = 'meshbits: fragmentAttributes';
    if (!(indices instanceof Uint32Array) || indices.length % 3 !== 0) throw new TypeError(`${fn}: indices must be a Uint32Array of 3 per triangle`);
    if (!surface || !Array.isArray(surface.attributes)) throw new TypeError(`${fn}: surface.attributes must be an array`);
    if (!Array.isArray(fragments)) throw new TypeError(`${fn}: fragments must be an array`);
    const nt = indices.length / 3;
    const allocations = [];
    const alloc = (n) => { const p = m._malloc(Math.max(n, 4)); if (!p) throw new MeshbitsError('out-of-memory', 100, 'out of memory'); allocations.push(p); return p; };
    const copy = (a) => { const p = mb._copyIn(a); allocations.push(p); return p; };
    let handle = 0;
    try {
      const u32 = () => m.HEAPU32;
      const attrs = alloc(L['attribute.size'] * Math.max(surface.attributes.length, 1));
      surface.attributes.forEach((a, i) => {
        if (typeof a.name !== 'string') throw new TypeError(`${fn}: surface.attributes[${i}].name must be a string`);
        if (!(a.values instanceof Float32Array) || a.values.length !== 3 * nt * a.components) throw new TypeError(`${fn}: surface.attributes[${i}] ('${a.name}').values must be a Float32Array of 3 x ${nt} triangles x ${a.components} components`);
        const at = attrs + i * L['attribute.size'];
        const namePtr = mb._cstringIn(a.name, alloc);
        const values = copy(a.values);
        u32()[(at + L['attribute.name']) >> 2] = namePtr;
        u32()[(at + L['attribute.components']) >> 2] = a.components >>> 0;
        u32()[(at + L['attribute.values']) >> 2] = values;
      });
      let materials = 0;
      if (surface.materials !== undefined && surface.materials !== null) {
        if (!(surface.materials instanceof Int32Array) || surface.materials.length !== nt) throw new TypeError(`${fn}: surface.materials must be an Int32Array of one per triangle`);
        materials = copy(surface.materials);
      }
      const surf = alloc(L['surface.size']);
      u32()[(surf + L['surface.attributes']) >> 2] = attrs;
      u32()[(surf + L['surface.attribute_count']) >> 2] = surface.attributes.length;
      u32()[(surf + L['surface.materials']) >> 2] = materials;
      const inputs = alloc(L['finput.size'] * Math.max(fragments.length, 1));
      fragments.forEach((f, i) => {
        if (!(f.positions instanceof Float32Array) || f.positions.length % 3 !== 0) throw new TypeError(`${fn}: fragments[${i}].positions must be a Float32Array of x,y,z`);
        if (!(f.indices instanceof Uint32Array) || f.indices.length % 3 !== 0) throw new TypeError(`${fn}: fragments[${i}].indices must be a Uint32Array of 3 per triangle`);
        if (!(f.interior instanceof Uint8Array) || f.interior.length !== f.indices.length / 3) throw new TypeError(`${fn}: fragments[${i}].interior must be a Uint8Array of one per triangle`);
        const at = inputs + i * L['finput.size'];
        const pos = copy(f.positions), tri = copy(f.indices), inner = copy(f.interior);
        u32()[(at + L['finput.positions']) >> 2] = pos;
        u32()[(at + L['finput.vertex_count']) >> 2] = f.positions.length / 3;
        u32()[(at + L['finput.triangles']) >> 2] = tri;
        u32()[(at + L['finput.triangle_count']) >> 2] = f.indices.length / 3;
        u32()[(at + L['finput.interior']) >> 2] = inner;
      });
      const pos = copy(this.#positions), tri = copy(indices);
      const namePtr = name === undefined || name === null ? 0 : mb._cstringIn(String(name), alloc);
      const out = alloc(4);
      u32()[out >> 2] = 0;
      mb._check(m._mb_transfer_fragment_attributes(pos, this.#vertexCount, tri, nt, namePtr, surf, inputs, fragments.length, out));
      handle = u32()[out >> 2];
      const frag = alloc(L['fragment.size']), attr = alloc(L['attribute.size']);
      const result = [];
      for (let i = 0; i < m._mb_fragments_count(handle); ++i) {
        mb._check(m._mb_fragments_get(handle, i, frag));
        const U = m.HEAPU32, buf = m.HEAPU8.buffer;
        const vc = U[(frag + L['fragment.vertex_count']) >> 2], tc = U[(frag + L['fragment.triangle_count']) >> 2];
        const piece = {
          name: mb._cstring(U[(frag + L['fragment.name']) >> 2]),
          positions: new Float32Array(buf, U[(frag + L['fragment.positions']) >> 2], 3 * vc).slice(),
          indices: new Uint32Array(buf, U[(frag + L['fragment.triangles']) >> 2], 3 * tc).slice(),
          interior: new Uint8Array(buf, U[(frag + L['fragment.interior']) >> 2], tc).slice(),
          volume: new Float64Array(buf, frag + L['fragment.volume'], 1)[0],
          attributes: [],
          materials: null,
        };
        for (let k = 0; k < m._mb_fragment_attribute_count(handle, i); ++k) {
          mb._check(m._mb_fragment_attribute(handle, i, k, attr));
          const A = m.HEAPU32;
          const components = A[(attr + L['attribute.components']) >> 2];
          piece.attributes.push({
            name: mb._cstring(A[(attr + L['attribute.name']) >> 2]),
            components,
            values: new Float32Array(m.HEAPU8.buffer, A[(attr + L['attribute.values']) >> 2], components * vc).slice(),
          });
        }
        const mp = m._mb_fragment_materials(handle, i);
        piece.materials = mp ? new Int32Array(m.HEAPU8.buffer, mp, tc).slice() : new Int32Array(tc).fill(-1);
        result.push(piece);
      }
      return result;
    } finally {
      if (handle) m._mb_fragments_free(handle);
      for (const p of allocations) m._free(p);
    }
  }

  /** Frees the C handle. The records list stays readable; record(), ao(), cutters() throw after. */
  free() {
    if (!this.#handle) return;
    this.#mb._unregister(this);
    this.#mb._module()._mb_payload_free(this.#handle);
    this.#handle = 0;
  }
}
