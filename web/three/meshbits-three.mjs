// meshbits for three.js: decode the payload a glTF carries in its vertex positions where the mesh
// is drawn. Works with the result of three's GLTFLoader; `three` is a peer dependency, the
// meshbits WebAssembly module (../meshbits.mjs) and manifold-3d are passed in by the caller.
//
//   const gltf = await new GLTFLoader().loadAsync(url);
//   const mb = await load();                                  // ../meshbits.mjs
//   await applyMeshbits(gltf, { meshbits: mb });              // AO on, mesh.userData.meshbits set
//   const group = fractureMesh(mesh, { meshbits: mb, manifold });  // manifold-3d, after setup()
//
// Documentation: docs/web.md (section "three.js").

import { BufferAttribute, BufferGeometry, Group, Mesh, MeshStandardMaterial, Vector3 } from 'three';

const FLOAT = 5126;  // glTF componentType of float32
const AO_ATTRIBUTE = 'meshbitsAO';

// --- The reservoir: the positions meshbits reads, exactly as the C++ library reads the file ------

// Byte location of an accessor's elements: [buffer, first byte, stride, count], or null when the
// accessor has no bytes of its own (sparse only, no buffer view).
function accessorBytes(json, index) {
  const a = json.accessors[index];
  if (a.bufferView === undefined) return null;
  const view = json.bufferViews[a.bufferView];
  return {
    buffer: view.buffer,
    begin: (view.byteOffset || 0) + (a.byteOffset || 0),
    stride: view.byteStride || 12,
    count: a.count,
  };
}

// The reservoir of a loaded glTF as docs/io.md defines it: every float32 VEC3 POSITION accessor of
// every mesh primitive, in ascending accessor order, each stored element once (accessors that
// alias the same bytes share vertices). Returns { positions: Float32Array, vertexOf: Map(accessor
// -> Uint32Array of reservoir vertex numbers), triangles: Uint32Array (every triangle primitive, in
// mesh then primitive order, in reservoir numbers), primitives: [{ mesh, primitive, first, count }]
// (the triangles' runs: glTF mesh and primitive index, first triangle, triangle count) }. Throws
// on partially overlapping accessors
// (one byte cannot carry two coordinates; the C++ reader refuses them too).
async function readReservoir(parser) {
  const json = parser.json;
  const positionAccessors = new Set();
  for (const mesh of json.meshes || [])
    for (const prim of mesh.primitives || []) {
      const a = prim.attributes && prim.attributes.POSITION;
      if (a === undefined) continue;
      const acc = json.accessors[a];
      if (acc && acc.componentType === FLOAT && acc.type === 'VEC3' && !acc.sparse) positionAccessors.add(a);
    }
  const order = [...positionAccessors].sort((x, y) => x - y);
  const attributes = await Promise.all(order.map((a) => parser.getDependency('accessor', a)));

  // Which accessors share bytes? Only those need the per-element map.
  const bytes = order.map((a) => accessorBytes(json, a));
  let overlapping = false;
  for (let i = 0; i < order.length && !overlapping; ++i)
    for (let j = i + 1; j < order.length; ++j) {
      const p = bytes[i], q = bytes[j];
      if (!p || !q || p.buffer !== q.buffer) continue;
      const pe = p.begin + (p.count - 1) * p.stride + 12, qe = q.begin + (q.count - 1) * q.stride + 12;
      if (p.begin < qe && q.begin < pe) { overlapping = true; break; }
    }

  const vertexOf = new Map();
  const xyz = new Float32Array(3 * attributes.reduce((n, a) => n + a.count, 0));
  let total = 0;
  const byAddress = overlapping ? new Map() : null;  // buffer:byte -> reservoir vertex
  for (let k = 0; k < order.length; ++k) {
    const attr = attributes[k], b = bytes[k];
    const map = new Uint32Array(attr.count);
    if (!byAddress && !attr.isInterleavedBufferAttribute && attr.array instanceof Float32Array && attr.array.length === 3 * attr.count) {
      xyz.set(attr.array, 3 * total);  // tightly packed: the file's floats as they are
      for (let i = 0; i < attr.count; ++i) map[i] = total + i;
      total += attr.count;
      vertexOf.set(order[k], map);
      continue;
    }
    for (let i = 0; i < attr.count; ++i) {
      if (byAddress && b) {
        const at = b.begin + i * b.stride;
        const key = b.buffer * 2 ** 40 + at;
        const seen = byAddress.get(key);
        if (seen !== undefined) { map[i] = seen; continue; }
        for (let d = 1; d < 12; ++d)
          if (byAddress.has(key + d) || byAddress.has(key - d))
            throw new Error(`accessor ${order[k]}: its positions partially overlap another POSITION accessor's bytes (re-export the file)`);
        byAddress.set(key, total);
      }
      map[i] = total;
      xyz[3 * total] = attr.getX(i);
      xyz[3 * total + 1] = attr.getY(i);
      xyz[3 * total + 2] = attr.getZ(i);
      ++total;
    }
    vertexOf.set(order[k], map);
  }
  const positions = total * 3 === xyz.length ? xyz : xyz.slice(0, 3 * total);

  // Triangles, in mesh then primitive order (TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN).
  const parts = [], primitives = [];
  for (const [meshIndex, mesh] of (json.meshes || []).entries())
    for (const [primitiveIndex, prim] of (mesh.primitives || []).entries()) {
      const mode = prim.mode === undefined ? 4 : prim.mode;
      const map = vertexOf.get(prim.attributes && prim.attributes.POSITION);
      if (!map || mode < 4 || mode > 6) continue;
      let index;
      if (prim.indices !== undefined) {
        const ia = await parser.getDependency('accessor', prim.indices);
        index = ia.isInterleavedBufferAttribute ? Uint32Array.from({ length: ia.count }, (_, i) => ia.getX(i)) : ia.array;
      } else {
        index = Uint32Array.from({ length: map.length }, (_, i) => i);
      }
      for (let i = 0; i < index.length; ++i)
        if (index[i] >= map.length) throw new Error(`mesh primitive index ${index[i]} out of range (${map.length} positions)`);
      const first = parts.reduce((n, t) => n + t.length / 3, 0);
      if (mode === 4) {
        const t = new Uint32Array(index.length - (index.length % 3));
        for (let i = 0; i < t.length; ++i) t[i] = map[index[i]];
        parts.push(t);
        primitives.push({ mesh: meshIndex, primitive: primitiveIndex, first, count: t.length / 3 });
        continue;
      }
      const tris = [];
      const push = (a, b, c) => {
        if (a === b || b === c || a === c) return;  // stitching degenerates of strips and fans
        tris.push(map[a], map[b], map[c]);
      };
      // The spec's vertex order, as the C++ reader (src/io/gltf_scene.cpp) emits them.
      if (mode === 5)
        for (let i = 0; i + 2 < index.length; ++i) push(index[i], index[i + 1 + (i % 2)], index[i + 2 - (i % 2)]);
      else for (let i = 1; i + 1 < index.length; ++i) push(index[i], index[i + 1], index[0]);
      parts.push(Uint32Array.from(tris));
      primitives.push({ mesh: meshIndex, primitive: primitiveIndex, first, count: tris.length / 3 });
    }
  const tris = new Uint32Array(parts.reduce((n, t) => n + t.length, 0));
  for (let i = 0, at = 0; i < parts.length; at += parts[i].length, ++i) tris.set(parts[i], at);
  return { positions, vertexOf, triangles: tris, primitives };
}

// --- AO in the material -------------------------------------------------------------------------

// A copy of `material` whose lighting (direct and indirect, diffuse and specular) is multiplied by
// mix(1, ao, intensity), ao from the vertex attribute 'meshbitsAO'. The base colour, maps and
// emission are left alone. `uniform` is shared: { value: 1 } on, { value: 0 } off.
function aoMaterial(material, uniform) {
  const m = material.clone();
  const previous = material.onBeforeCompile;
  m.onBeforeCompile = (shader, renderer) => {
    if (previous) previous.call(m, shader, renderer);
    shader.uniforms.meshbitsAOIntensity = uniform;
    shader.vertexShader = shader.vertexShader
      .replace('#include <common>', `#include <common>\nattribute float ${AO_ATTRIBUTE};\nvarying float vMeshbitsAO;`)
      .replace('#include <begin_vertex>', `#include <begin_vertex>\nvMeshbitsAO = ${AO_ATTRIBUTE};`);
    shader.fragmentShader = shader.fragmentShader
      .replace('#include <common>', '#include <common>\nvarying float vMeshbitsAO;\nuniform float meshbitsAOIntensity;')
      .replace(
        '#include <aomap_fragment>',
        `#include <aomap_fragment>
        {
          float meshbitsAO = mix(1.0, vMeshbitsAO, meshbitsAOIntensity);
          reflectedLight.directDiffuse *= meshbitsAO;
          reflectedLight.indirectDiffuse *= meshbitsAO;
          reflectedLight.directSpecular *= meshbitsAO;
          reflectedLight.indirectSpecular *= meshbitsAO;
        }`);
  };
  const key = material.customProgramCacheKey ? material.customProgramCacheKey() : '';
  m.customProgramCacheKey = () => key + '|meshbitsAO';
  m.userData = { ...material.userData, meshbitsAO: uniform };  // setMeshbitsAO() finds it here
  return m;
}

// --- applyMeshbits ------------------------------------------------------------------------------

// Finds every mesh of a GLTFLoader result whose positions carry a meshbits payload, and for each:
// - sets mesh.userData.meshbits = { records, settings, aoRecord, ao, fractureRecords, source }:
//   records as the JS API lists them ({ index, type, typeCode, name, size }), the AO values of
//   this mesh's vertices (Float32Array, bit-identical to `meshbits decode`'s _AO) or null, the
//   names of the fracture records, and `source` (the file's reservoir, shared by its meshes,
//   which fractureMesh() needs: positions, triangles, and primitives, the triangles' runs with
//   the three.js mesh drawing each);
// - with an AO record: adds the vertex attribute 'meshbitsAO' and replaces the material by a
//   copy whose lighting AO multiplies (base colour kept); setMeshbitsAO() turns it on and off.
// The payload is located in the file's reservoir (docs/io.md): every float32 POSITION accessor,
// in accessor order, exactly as the C++ library reads the file; positions are never changed.
// Options: meshbits (required: the object load() of ../meshbits.mjs returns), ao (AO record name;
// default 'ao' or the only AO record), aoEnabled (default true).
// Returns { found: boolean, records, meshes: [mesh, ...] }. A file without a payload changes
// nothing; a damaged payload throws the MeshbitsError of locate(). Draco-compressed positions
// are not read (the loader decodes them into new arrays; only accessors with bytes count).
// Cost: O(vertices) to copy the reservoir, plus locate and one AO decode.
export async function applyMeshbits(gltf, options = {}) {
  const { meshbits, ao: aoName, aoEnabled = true } = options;
  if (!meshbits || typeof meshbits.locate !== 'function') throw new TypeError('applyMeshbits: pass { meshbits } (the object load() returns)');
  const parser = gltf.parser;
  const reservoir = await readReservoir(parser);
  const result = { found: false, records: [], meshes: [] };
  if (reservoir.positions.length === 0) return result;
  const p = meshbits.locate(reservoir.positions);
  if (!p) return result;
  let aoAll = null, aoRecord = null;
  const records = p.records.map((r) => ({ ...r }));
  const settings = p.settings;
  try {
    const aos = records.filter((r) => r.type === 'ao');
    if (aos.length > 0) {
      aoRecord = aoName !== undefined ? aoName : aos.some((r) => r.name === 'ao') ? 'ao' : aos.length === 1 ? aos[0].name : null;
      if (aoRecord !== null) aoAll = p.ao(aoRecord);
    }
  } finally {
    p.free();
  }
  result.found = true;
  result.records = records;
  const source = {
    positions: reservoir.positions,
    triangles: reservoir.triangles,
    records,
    primitives: [],  // filled below: the triangles' runs and the three.js mesh drawing each
  };
  const drawnBy = new Map();  // 'mesh/primitive' -> the first three.js mesh drawing it
  const uniform = { value: aoEnabled ? 1 : 0 };
  const materialCopies = new Map();
  const copyOf = (m) => {
    if (!materialCopies.has(m)) materialCopies.set(m, aoMaterial(m, uniform));
    return materialCopies.get(m);
  };
  const scenes = gltf.scenes && gltf.scenes.length ? gltf.scenes : [gltf.scene];
  const seen = new Set();
  for (const scene of scenes)
    scene.traverse((obj) => {
      if (!obj.isMesh || seen.has(obj)) return;
      seen.add(obj);
      const ref = parser.associations.get(obj);
      if (!ref || ref.meshes === undefined) return;
      const prim = parser.json.meshes[ref.meshes].primitives[ref.primitives || 0];
      const map = reservoir.vertexOf.get(prim.attributes.POSITION);
      if (!map || obj.geometry.attributes.position.count !== map.length) return;  // Draco etc.
      let ao = null;
      if (aoAll) {
        ao = new Float32Array(map.length);
        for (let i = 0; i < map.length; ++i) ao[i] = aoAll[map[i]];
        obj.geometry.setAttribute(AO_ATTRIBUTE, new BufferAttribute(ao, 1));
        obj.material = Array.isArray(obj.material) ? obj.material.map(copyOf) : copyOf(obj.material);
      }
      const key = `${ref.meshes}/${ref.primitives || 0}`;
      if (!drawnBy.has(key)) drawnBy.set(key, { object: obj, vertexOf: map });
      obj.userData.meshbits = {
        records,
        settings,
        aoRecord: ao ? aoRecord : null,
        ao,
        aoUniform: ao ? uniform : null,
        fractureRecords: records.filter((r) => r.type === 'fracture').map((r) => r.name),
        source,
        vertexOf: map,
      };
      result.meshes.push(obj);
    });
  for (const run of reservoir.primitives) {
    const drawn = drawnBy.get(`${run.mesh}/${run.primitive}`);
    source.primitives.push({ ...run, object: drawn ? drawn.object : null, vertexOf: drawn ? drawn.vertexOf : null });
  }
  return result;
}

// Turns the AO term of every mesh under `root` whose material applyMeshbits() made (fragments of
// fractureMesh() included) on or off, or sets it to an intensity in [0, 1]: a uniform, no shader
// recompile.
export function setMeshbitsAO(root, enabled) {
  const v = typeof enabled === 'number' ? enabled : enabled ? 1 : 0;
  root.traverse((obj) => {
    if (!obj.material) return;
    for (const m of Array.isArray(obj.material) ? obj.material : [obj.material]) {
      const u = m.userData && m.userData.meshbitsAO;
      if (u && typeof u === 'object') u.value = v;
    }
  });
}

// --- fractureMesh -------------------------------------------------------------------------------

// Signed volume and volume centroid of an indexed triangle soup (positions as float32 values,
// arithmetic in double), tetrahedra fanned from `origin`, as the C++ decode_fracture() does.
function volumeAndCentroid(pos, tri, origin) {
  let v = 0, cx = 0, cy = 0, cz = 0;
  const [ox, oy, oz] = origin;
  for (let t = 0; t < tri.length; t += 3) {
    const a = 3 * tri[t], b = 3 * tri[t + 1], c = 3 * tri[t + 2];
    const ax = pos[a] - ox, ay = pos[a + 1] - oy, az = pos[a + 2] - oz;
    const bx = pos[b] - ox, by = pos[b + 1] - oy, bz = pos[b + 2] - oz;
    const qx = pos[c] - ox, qy = pos[c + 1] - oy, qz = pos[c + 2] - oz;
    const d = (ax * (by * qz - bz * qy) - ay * (bx * qz - bz * qx) + az * (bx * qy - by * qx)) / 6;
    v += d;
    cx += (d * (ax + bx + qx)) / 4;
    cy += (d * (ay + by + qy)) / 4;
    cz += (d * (az + bz + qz)) / 4;
  }
  const centroid = v === 0 ? [...origin] : [ox + cx / v, oy + cy / v, oz + cz / v];
  return { volume: v, centroid };
}

function boxOf(pos) {
  const min = [Infinity, Infinity, Infinity], max = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < pos.length; i += 3)
    for (let k = 0; k < 3; ++k) {
      if (pos[i + k] < min[k]) min[k] = pos[i + k];
      if (pos[i + k] > max[k]) max[k] = pos[i + k];
    }
  return { min, max };
}

const overlaps = (a, b) =>
  a.min[0] <= b.max[0] && b.min[0] <= a.max[0] && a.min[1] <= b.max[1] && b.min[1] <= a.max[1] && a.min[2] <= b.max[2] && b.min[2] <= a.max[2];

// The vertex attributes that fragments carry: those of every geometry in `geometries` (the
// file's drawn primitives), each name once with its largest component count, in property order
// (docs/web.md, "Attributes"): `tangent`, the texture coordinates (`uv`, `uv1`, `uv2`, `uv3`, then
// `texcoord_n` by n: GLTFLoader's names for TEXCOORD_n), the colours (`color`, then `color_n`
// by n), then every other attribute by name (custom `_name` attributes). Not in the list:
// `position`, `normal` and 'meshbitsAO' (properties of their own), `skinIndex`/`skinWeight`, and
// attributes of more than 4 components. Values are read with getX()..getW(): normalized integer
// accessors come out de-normalized, plain integers as their value (as the C++ reader does).
// Returns [{ name, size, kind: 'tangent'|'texcoord'|'color'|'other', offset }].
function carriedAttributes(geometries) {
  const kindOf = (name) =>
    name === 'tangent' ? 'tangent' : /^(uv\d*|texcoord_\d+)$/.test(name) ? 'texcoord' : /^color(_\d+)?$/.test(name) ? 'color' : 'other';
  const rank = { tangent: 0, texcoord: 1, color: 2, other: 3 };
  const number = (name) => { const m = /(\d+)$/.exec(name); return m ? Number(m[1]) : 0; };
  const byName = new Map();
  for (const geometry of geometries)
    for (const [name, attribute] of Object.entries(geometry.attributes)) {
      if (name === 'position' || name === 'normal' || name === AO_ATTRIBUTE || name === 'skinIndex' || name === 'skinWeight') continue;
      const size = attribute.itemSize;
      if (!(size >= 1 && size <= 4)) continue;
      const c = byName.get(name);
      if (c) c.size = Math.max(c.size, size);
      else byName.set(name, { name, size, kind: kindOf(name), offset: 0 });
    }
  const list = [...byName.values()];
  list.sort((a, b) => rank[a.kind] - rank[b.kind] ||
    (a.kind === 'texcoord' || a.kind === 'color' ? number(a.name) - number(b.name) : 0) || (a.name < b.name ? -1 : a.name > b.name ? 1 : 0));
  let offset = 7;
  for (const c of list) { c.offset = offset; offset += c.size; }
  return list;
}

// The file's solid for manifold-3d: vertices welded by bit-identical position (as the C++
// solid_from_mesh() does), carrying the drawn primitives' vertex attributes as properties.
// Properties per reservoir vertex: x y z, nx ny nz, ao, then the `channels` of
// carriedAttributes() at their offsets. `drawn`: [{ geometry, vertexOf }] (later entries win where
// two primitives share reservoir vertices). A primitive's vertex i is reservoir vertex
// vertexOf[i], one to one (a reservoir vertex is one stored element of one accessor), so vertices
// that a UV seam or a hard edge splits in the file are separate property vertices here, welded
// into one topological vertex by the merge vectors only: manifold interpolates each triangle's
// own corners, and the seam stays split on the fragments. What a primitive lacks (a primitive no
// three.js mesh draws lacks everything) keeps the defaults: normal 0 (the face normal is used),
// ao 1, tangent 0 (a perpendicular of the normal is used), colours 1, everything else 0.
// manifold-3d interpolates all of them onto the vertices a cut makes on the mesh's faces.
// Returns { mesh: manifold Mesh options, box }.
function solidOf(source, drawn, channels) {
  const { positions, triangles } = source;
  const n = positions.length / 3;
  const numProp = 7 + channels.reduce((s, c) => s + c.size, 0);
  const props = new Float32Array(n * numProp);
  const u32 = new Uint32Array(positions.buffer, positions.byteOffset, positions.length);
  const colors = channels.filter((c) => c.kind === 'color');
  for (let i = 0; i < n; ++i) {
    const at = i * numProp;
    props[at] = positions[3 * i];
    props[at + 1] = positions[3 * i + 1];
    props[at + 2] = positions[3 * i + 2];
    props[at + 6] = 1;
    for (const c of colors) props.fill(1, at + c.offset, at + c.offset + c.size);
  }
  const get = ['getX', 'getY', 'getZ', 'getW'];
  for (const { geometry, vertexOf } of drawn) {
    const normal = geometry.attributes.normal, ao = geometry.attributes[AO_ATTRIBUTE];
    for (let i = 0; i < vertexOf.length; ++i) {
      const at = vertexOf[i] * numProp;
      if (normal) {
        props[at + 3] = normal.getX(i);
        props[at + 4] = normal.getY(i);
        props[at + 5] = normal.getZ(i);
      }
      if (ao) props[at + 6] = ao.getX(i);
    }
    for (const c of channels) {
      const attribute = geometry.attributes[c.name];
      if (!attribute) continue;
      for (let k = 0; k < Math.min(c.size, attribute.itemSize); ++k) {
        const read = get[k];
        for (let i = 0; i < vertexOf.length; ++i) props[vertexOf[i] * numProp + c.offset + k] = attribute[read](i);
      }
    }
  }
  // Weld: first vertex with the same (x, y, z) bits; only vertices used by a triangle.
  const first = new Map();
  const from = [], to = [];
  const used = new Uint8Array(n);
  for (const v of triangles) used[v] = 1;
  for (let i = 0; i < n; ++i) {
    if (!used[i]) continue;
    const key = `${u32[3 * i]},${u32[3 * i + 1]},${u32[3 * i + 2]}`;
    const f = first.get(key);
    if (f === undefined) first.set(key, i);
    else { from.push(i); to.push(f); }
  }
  const box = boxOf(positions.filter((_, k) => used[Math.floor(k / 3)]));
  return {
    mesh: { numProp, vertProperties: props, triVerts: triangles, mergeFromVert: Uint32Array.from(from), mergeToVert: Uint32Array.from(to) },
    box,
  };
}

// Writes a tangent at o[at..at+3]: (x, y, z) made unit (first made perpendicular to the unit normal
// n when `orthogonal`), a unit perpendicular of n when that leaves no direction, and w = -1 when
// the given w is negative, else +1 (the handedness, never interpolated towards 0).
function tangentInto(o, at, x, y, z, w, nx, ny, nz, orthogonal) {
  if (orthogonal) {
    const d = x * nx + y * ny + z * nz;
    x -= d * nx; y -= d * ny; z -= d * nz;
  }
  let l = Math.hypot(x, y, z);
  if (!(l > 1e-12)) {  // n x (the axis least along n)
    const ax = Math.abs(nx), ay = Math.abs(ny), az = Math.abs(nz);
    const ex = ax <= ay && ax <= az ? 1 : 0, ey = ex === 0 && ay <= az ? 1 : 0, ez = 1 - ex - ey;
    x = ny * ez - nz * ey; y = nz * ex - nx * ez; z = nx * ey - ny * ex;
    l = Math.hypot(x, y, z) || 1;
    if (!(Math.hypot(nx, ny, nz) > 0)) { x = 1; y = 0; z = 0; l = 1; }
  }
  o[at] = x / l; o[at + 1] = y / l; o[at + 2] = z / l; o[at + 3] = w < 0 ? -1 : 1;
}

// Closed check of a manifold-3d output mesh: with the merge vectors applied, every directed edge
// has exactly one opposite. Returns true when closed.
function isClosed(m) {
  const nv = m.vertProperties.length / m.numProp;
  const root = new Uint32Array(nv);
  for (let i = 0; i < nv; ++i) root[i] = i;
  for (let i = 0; i < (m.mergeFromVert ? m.mergeFromVert.length : 0); ++i) root[m.mergeFromVert[i]] = m.mergeToVert[i];
  const edges = new Map();
  const t = m.triVerts;
  for (let i = 0; i < t.length; i += 3)
    for (let k = 0; k < 3; ++k) {
      const a = root[t[i + k]], b = root[t[i + ((k + 1) % 3)]];
      const key = a * nv + b;
      edges.set(key, (edges.get(key) || 0) + 1);
    }
  for (const [key, count] of edges) {
    const a = Math.floor(key / nv), b = key % nv;
    if (count !== 1 || edges.get(b * nv + a) !== 1) return false;
  }
  return true;
}

// Builds the fragments of a mesh's fracture record in the browser: the cutters are decoded by
// meshbits (p.cutters(), the C++ builders compiled to WebAssembly: the same solids as the native
// library makes) and the booleans are manifold-3d's. Mirrors the C++ fracture()
// (src/fracture/fragments.cpp): cutters apply in record order (planes, cylinders, volumes) to every
// current piece whose bounding box touches the box of one of the cutter's triangles; each split
// gives the part inside the cutter, then the part outside; empty parts are dropped and each
// connected component of a part is a piece of its own, replacing its parent in place (inside
// pieces first); a cutter that leaves a piece in one component moves on to the next cutter.
// Differences (docs/web.md): manifold-3d computes with its own tolerance and simplification, so the
// cut surfaces have other triangles than CGAL's (same cutter surfaces, same fragments as sets up
// to ~1e-6 of the box; the components of one part are in manifold's order, not the first-face
// order; no float32 snap/repair passes: manifold's output is manifold by construction).
//
// mesh: a mesh applyMeshbits() found a payload in. The solid is the whole file's (every triangle
// primitive sharing the payload, as `meshbits fracture` cuts it), in the mesh's object space;
// each primitive's outside faces keep the attributes and material of the three.js mesh drawing it.
// Options: meshbits (required), manifold (required: the manifold-3d module after setup()),
// name (fracture record; default 'fracture' or the only one), interiorMaterial (default a rough
// stone-coloured MeshStandardMaterial), material (every outside face; default each primitive's),
// explode (initial distance of each fragment from the mesh's centroid, mesh units; default 0),
// restPose (default false: a skinned or morphed mesh throws; true: its rest pose is broken into
// static pieces, without joints, weights or morph targets).
// Returns a THREE.Group (the mesh's transform copied) of one Mesh per fragment; each fragment's
// geometry (non-indexed) has one group per outside material (material k; 0 is this mesh's, then
// the file's other primitives' in file order; some may be empty), then the cut faces (the last
// group and material), and every vertex attribute of the file's drawn primitives
// (carriedAttributes(): normal, tangent, every uv set, colours, custom ones; float32, not
// normalized) plus 'meshbitsAO'. Outside faces: their primitive's values interpolated by manifold
// (unit vectors renormalised, tangent w = +-1; seams and hard edges split as in the mesh). Cut
// faces: normals smooth within a cut surface, every uv set the native interior mapping in mesh
// units and the tangent along its u (p.fragmentAttributes(), docs/fragments.md), colours white,
// AO 1, other attributes 0. fragment.userData = { volume, centroid, direction (unit vector from
// the mesh's centroid, for explode animations), closed, triangles, outsideTriangles }.
// group.userData.meshbits = { record, inputVolume, volumes, attributes (the carried names, in
// property order), ms: { cutters, fracture, build, uv (the attribute transfer, inside build) } }.
// Errors: throws MeshbitsError from the decode (no fracture record, a damaged one), and Error for
// a mesh manifold-3d does not accept as a closed solid (e.g. open meshes: fill their holes) and
// for a skinned or morphed mesh in the file without restPose.
export function fractureMesh(mesh, options = {}) {
  const { meshbits, manifold, name, interiorMaterial, explode = 0, restPose = false } = options;
  const info = mesh && mesh.userData && mesh.userData.meshbits;
  if (!info) throw new Error('fractureMesh: this mesh has no meshbits payload (run applyMeshbits first)');
  const source = info.source;
  // The file's triangle runs (one per triangle primitive) and the three.js mesh drawing each (this
  // mesh for its own, null for a primitive no mesh draws): its attributes and material go to the
  // outside faces cut from its triangles.
  const runs = (source.primitives && source.primitives.length ? source.primitives : [{ first: 0, count: source.triangles.length / 3, object: mesh, vertexOf: info.vertexOf }])
    .filter((r) => r.count > 0);
  if (runs.length === 0) throw new Error('fractureMesh: the file has no triangles to fracture');
  const objects = runs.map((r) => (!r.object ? null : r.object === mesh || r.object.geometry === mesh.geometry ? mesh : r.object));
  for (const o of [mesh, ...objects]) {
    if (!o) continue;
    const morph = o.geometry.morphAttributes || {};
    const morphed = Object.keys(morph).some((k) => morph[k] && morph[k].length > 0);
    if ((o.isSkinnedMesh || morphed) && !restPose)
      throw new Error(`fractureMesh: ${o === mesh ? 'this mesh' : `mesh '${o.name}' of the same file`} ${o.isSkinnedMesh ? 'is skinned' : 'has morph targets'}: the fracture cuts the rest pose, and the pieces would not follow the ${o.isSkinnedMesh ? 'skeleton' : 'morph targets'} (pass { restPose: true } to break the rest pose into static pieces, or bake the pose into a static mesh first)`);
  }
  if (!meshbits || !manifold || !manifold.Manifold) throw new TypeError('fractureMesh: pass { meshbits, manifold } (manifold: the manifold-3d module after setup())');
  const { Manifold } = manifold;
  const now = () => (typeof performance !== 'undefined' ? performance.now() : Date.now());

  let t0 = now();
  const p = meshbits.locate(source.positions);
  if (!p) throw new Error('fractureMesh: the payload is gone (were the positions changed?)');
  let cutters;
  try {
    cutters = p.cutters(source.triangles, name);
  } catch (e) {
    p.free();
    throw e;
  }
  const record = name !== undefined ? name : info.fractureRecords.includes('fracture') ? 'fracture' : info.fractureRecords[0];
  const msCutters = now() - t0;
  let msUv = 0;

  t0 = now();
  const drawn = [];  // this mesh last: where primitives share vertices, its values win
  runs.forEach((r, k) => { if (objects[k] && objects[k] !== mesh && r.vertexOf) drawn.push({ geometry: objects[k].geometry, vertexOf: r.vertexOf }); });
  drawn.push({ geometry: mesh.geometry, vertexOf: info.vertexOf });
  const channels = carriedAttributes(drawn.map((d) => d.geometry));
  const solid = solidOf(source, drawn, channels);
  // Outside materials: slot 0 is this mesh's (or options.material, for every outside face), then
  // the other primitives' in file order; the cut faces' material comes after them.
  const materialOf = (o) => (Array.isArray(o.material) ? o.material[0] : o.material);
  const outsideMaterials = [options.material || materialOf(mesh)];
  const slotOfRun = objects.map((o) => {
    const m = options.material || materialOf(o || mesh);
    if (!outsideMaterials.includes(m)) outsideMaterials.push(m);
    return outsideMaterials.indexOf(m);
  });
  const origin = [0, 1, 2].map((k) => (solid.box.min[k] + solid.box.max[k]) / 2);
  const owned = [];  // every manifold object made here, deleted at the end
  const keep = (m) => { owned.push(m); return m; };
  // Each primitive's triangles are a run with an ID of its own: a fragment's faces from those
  // runs are outside faces (of that primitive), the others came from cutters.
  const baseID = Manifold.reserveIDs(runs.length);
  const runIndex = Uint32Array.from([...runs.map((r) => 3 * r.first), 3 * (runs[runs.length - 1].first + runs[runs.length - 1].count)]);
  const runOriginalID = Uint32Array.from(runs, (_, k) => baseID + k);
  let input;
  try {
    input = keep(new Manifold(new manifold.Mesh({ ...solid.mesh, runIndex, runOriginalID })));
  } catch (e) {
    p.free();
    throw new Error(`fractureMesh: manifold-3d refuses the mesh as a closed solid (${e && e.message ? e.message : e}; fill its holes first)`);
  }
  const cutterSolids = cutters.map((c, j) => {
    try {
      return keep(new Manifold(new manifold.Mesh({ numProp: 3, vertProperties: c.positions, triVerts: c.indices })));
    } catch (e) {
      for (const m of owned) m.delete();
      p.free();
      throw new Error(`fractureMesh: ${c.element} (cutter ${j}): not a closed solid for manifold-3d (${e && e.message ? e.message : e})`);
    }
  });
  const triangleBoxes = cutters.map((c) => {
    const boxes = new Float64Array((c.indices.length / 3) * 6);
    for (let t = 0; t < c.indices.length / 3; ++t) {
      const b = boxes.subarray(6 * t, 6 * t + 6);
      b.set([Infinity, Infinity, Infinity, -Infinity, -Infinity, -Infinity]);
      for (let k = 0; k < 3; ++k) {
        const v = 3 * c.indices[3 * t + k];
        for (let a = 0; a < 3; ++a) {
          b[a] = Math.min(b[a], c.positions[v + a]);
          b[3 + a] = Math.max(b[3 + a], c.positions[v + a]);
        }
      }
    }
    return boxes;
  });
  const cutterBoxes = cutters.map((c) => boxOf(c.positions));
  const surfaceMayTouch = (j, box) => {
    const tb = triangleBoxes[j];
    for (let i = 0; i < tb.length; i += 6)
      if (tb[i] <= box.max[0] && box.min[0] <= tb[i + 3] && tb[i + 1] <= box.max[1] && box.min[1] <= tb[i + 4] && tb[i + 2] <= box.max[2] && box.min[2] <= tb[i + 5])
        return true;
    return false;
  };
  const boxOfManifold = (m) => { const b = m.boundingBox(); return { min: [...b.min], max: [...b.max] }; };
  // Attributes: outside faces take their primitive's through manifold's vertex properties
  // (solidOf); cut faces' uv sets and tangents come from the native interior mapping
  // (p.fragmentAttributes(), docs/fragments.md).
  const hasTangent = channels.some((c) => c.kind === 'tangent');
  const needsTransfer = hasTangent || channels.some((c) => c.kind === 'texcoord');

  // fragments.cpp Fracturer::run / run_all, sequential.
  const out = [];
  const run = (piece, first) => {
    let box = boxOfManifold(piece);
    for (let j = first; j < cutterSolids.length; ++j) {
      if (!overlaps(box, cutterBoxes[j]) || !surfaceMayTouch(j, box)) continue;
      const [inside, outside] = piece.split(cutterSolids[j]);
      keep(inside); keep(outside);
      const pieces = [];
      for (const part of [inside, outside]) {
        if (part.isEmpty()) continue;
        for (const c of part.decompose()) pieces.push(keep(c));
      }
      if (pieces.length === 1) {
        piece = pieces[0];
        box = boxOfManifold(piece);
        continue;
      }
      for (const q of pieces) run(q, j + 1);
      return;
    }
    out.push(piece);
  };
  try {
    run(input, 0);
    const msFracture = now() - t0;

    t0 = now();
    const inputMesh = input.getMesh();
    const inputVolume = volumeAndCentroid(inputMesh.vertProperties.filter((_, k) => k % inputMesh.numProp < 3), inputMesh.triVerts, origin);
    const group = new Group();
    group.name = `${mesh.name || 'mesh'}_fragments`;
    group.position.copy(mesh.position);
    group.quaternion.copy(mesh.quaternion);
    group.scale.copy(mesh.scale);
    const inner = interiorMaterial || new MeshStandardMaterial({ color: 0x9a8774, roughness: 0.95, metalness: 0, name: 'interior' });
    const volumes = [];
    const meshes = out.map((piece) => piece.getMesh());
    // Per fragment triangle: its outside-material slot, or -1 for a cut face.
    const slotsOf = meshes.map((m) => {
      const slot = new Int32Array(m.triVerts.length / 3).fill(-1);
      for (let r = 0; r < m.runOriginalID.length; ++r) {
        const k = m.runOriginalID[r] - baseID;
        if (k >= 0 && k < runs.length) slot.fill(slotOfRun[k], m.runIndex[r] / 3, m.runIndex[r + 1] / 3);
      }
      return slot;
    });
    // Cut faces' texture coordinates (every uv set: the same mapping) and tangents come from the
    // native transfer (p.fragmentAttributes(), docs/fragments.md "Interior faces"): the interior
    // mapping in mesh units, a function of the position and of the cutter, and the direction of
    // increasing u as tangent. Outside faces come from manifold's properties: manifold merges
    // coplanar triangles into faces that span several input triangles, which the transfer, made
    // for corefinement output, does not interpolate across.
    let transferred = null, cutFaces = null;
    if (needsTransfer) {
      const t1 = now();
      // Only the cut faces are passed (their values need no lookup of the mesh's triangles); the
      // transfer keeps their order, so cut face c of a fragment is cutFaces[i][c]. The TANGENT
      // channel is there only to get the cut faces' tangents: its surface values are never read.
      cutFaces = slotsOf.map((slot) => { const c = []; slot.forEach((x, t) => { if (x < 0) c.push(t); }); return c; });
      const surface = hasTangent ? [{ name: 'TANGENT', components: 4, values: new Float32Array(4 * source.triangles.length) }] : [];
      transferred = p.fragmentAttributes(source.triangles, { attributes: surface },
        meshes.map((m, i) => {
          const np = m.numProp, nv = m.vertProperties.length / np;
          const xyz = new Float32Array(3 * nv);
          for (let v = 0; v < nv; ++v) for (let k = 0; k < 3; ++k) xyz[3 * v + k] = m.vertProperties[v * np + k];
          const indices = new Uint32Array(3 * cutFaces[i].length);
          cutFaces[i].forEach((t, c) => indices.set(m.triVerts.subarray(3 * t, 3 * t + 3), 3 * c));
          return { positions: xyz, indices, interior: new Uint8Array(cutFaces[i].length).fill(1) };
        }), name);
      msUv = now() - t1;
    }
    const kinds = channels.map((c) => ({ tangent: 0, texcoord: 1, color: 2, other: 3 })[c.kind]);
    out.forEach((piece, i) => {
      const m = meshes[i];
      const np = m.numProp, P = m.vertProperties, T = m.triVerts;
      const nv = P.length / np, nt = T.length / 3;
      const xyz = new Float32Array(nv * 3);
      for (let v = 0; v < nv; ++v) for (let k = 0; k < 3; ++k) xyz[3 * v + k] = P[v * np + k];
      const { volume, centroid } = volumeAndCentroid(xyz, T, origin);
      volumes.push(volume);
      // Outside faces (by material slot), then the cut faces.
      const slotOf = slotsOf[i], slots = outsideMaterials.length;
      const start = new Uint32Array(slots + 2);
      for (let t = 0; t < nt; ++t) ++start[(slotOf[t] < 0 ? slots : slotOf[t]) + 1];
      for (let k = 0; k <= slots; ++k) start[k + 1] += start[k];
      const order = new Uint32Array(nt);
      const fill = start.slice(0, slots + 1);
      for (let t = 0; t < nt; ++t) order[fill[slotOf[t] < 0 ? slots : slotOf[t]]++] = t;
      const outsideCount = start[slots];
      // Cut faces: area-weighted normals shared by the cut faces around a vertex, kept flat where
      // two cut surfaces meet at more than 45 degrees (crossing cracks keep their edge).
      const cutNormal = new Float64Array(nv * 3);
      const faceNormal = new Float64Array(nt * 3);
      for (let t = 0; t < nt; ++t) {
        const a = T[3 * t] * np, b = T[3 * t + 1] * np, c = T[3 * t + 2] * np;
        const ux = P[b] - P[a], uy = P[b + 1] - P[a + 1], uz = P[b + 2] - P[a + 2];
        const vx = P[c] - P[a], vy = P[c + 1] - P[a + 1], vz = P[c + 2] - P[a + 2];
        const nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
        faceNormal[3 * t] = nx; faceNormal[3 * t + 1] = ny; faceNormal[3 * t + 2] = nz;
        if (slotOf[t] >= 0) continue;
        for (let k = 0; k < 3; ++k) {
          const v = 3 * T[3 * t + k];
          cutNormal[v] += nx; cutNormal[v + 1] += ny; cutNormal[v + 2] += nz;
        }
      }
      const pos = new Float32Array(nt * 9), nor = new Float32Array(nt * 9), occ = new Float32Array(nt * 3);
      const values = channels.map((c) => new Float32Array(nt * 3 * c.size));
      // The transfer's cut-face corners: cut face cutIndex[t], corner k is its vertex
      // indices[3 cutIndex[t] + k] (the transfer keeps faces and corners in order).
      let cutIndex = null, cutCorners = null, cutUv = null, cutTangent = null;
      if (transferred) {
        const t = transferred[i];
        cutIndex = new Int32Array(nt).fill(-1);
        cutFaces[i].forEach((tri, c) => { cutIndex[tri] = c; });
        cutCorners = t.indices;
        cutUv = t.attributes.find((a) => a.name === 'TEXCOORD_0').values;
        const tangent = t.attributes.find((a) => a.name === 'TANGENT');
        cutTangent = tangent ? tangent.values : null;
      }
      for (let slot = 0; slot < nt; ++slot) {
        const t = order[slot];
        const outside = slotOf[t] >= 0;
        let fx = faceNormal[3 * t], fy = faceNormal[3 * t + 1], fz = faceNormal[3 * t + 2];
        const fl = Math.hypot(fx, fy, fz);
        if (fl > 0) { fx /= fl; fy /= fl; fz /= fl; }
        for (let k = 0; k < 3; ++k) {
          const v = T[3 * t + k], base = v * np, corner = 3 * slot + k;
          pos[3 * corner] = P[base]; pos[3 * corner + 1] = P[base + 1]; pos[3 * corner + 2] = P[base + 2];
          // Normal: outside, the mesh's interpolated and renormalised (the face's where the mesh
          // has none); cut faces, the smoothed cut normal within 45 degrees of the face's.
          let nx = fx, ny = fy, nz = fz;
          if (outside) {
            const x = P[base + 3], y = P[base + 4], z = P[base + 5], l = Math.hypot(x, y, z);
            if (l > 0) { nx = x / l; ny = y / l; nz = z / l; }
          } else {
            const x = cutNormal[3 * v], y = cutNormal[3 * v + 1], z = cutNormal[3 * v + 2], l = Math.hypot(x, y, z);
            if (l > 0 && (x * fx + y * fy + z * fz) / l > Math.SQRT1_2) { nx = x / l; ny = y / l; nz = z / l; }
          }
          nor[3 * corner] = nx; nor[3 * corner + 1] = ny; nor[3 * corner + 2] = nz;
          occ[corner] = outside ? P[base + 6] : 1;
          const tv = outside || !cutCorners ? -1 : cutCorners[3 * cutIndex[t] + k];
          for (let c = 0; c < channels.length; ++c) {
            const size = channels[c].size, o = values[c], at = corner * size, kind = kinds[c];
            if (outside) {
              const src = base + channels[c].offset;
              if (kind === 0) tangentInto(o, at, P[src], P[src + 1], P[src + 2], P[src + 3], nx, ny, nz, false);
              else for (let a = 0; a < size; ++a) o[at + a] = P[src + a];
            } else if (kind === 0) {
              if (cutTangent) tangentInto(o, at, cutTangent[4 * tv], cutTangent[4 * tv + 1], cutTangent[4 * tv + 2], cutTangent[4 * tv + 3], nx, ny, nz, true);
              else tangentInto(o, at, 0, 0, 0, 1, nx, ny, nz, true);
            } else if (kind === 1) {
              if (tv >= 0) { o[at] = cutUv[2 * tv]; if (size > 1) o[at + 1] = cutUv[2 * tv + 1]; }
            } else if (kind === 2) {
              o.fill(1, at, at + size);  // white: vertex colours leave an interior material as it is
            }  // other attributes: 0 on cut faces
          }
        }
      }
      const g = new BufferGeometry();
      g.setAttribute('position', new BufferAttribute(pos, 3));
      g.setAttribute('normal', new BufferAttribute(nor, 3));
      channels.forEach((c, k) => g.setAttribute(c.name, new BufferAttribute(values[k], c.size)));
      g.setAttribute(AO_ATTRIBUTE, new BufferAttribute(occ, 1));
      for (let k = 0; k <= slots; ++k) g.addGroup(3 * start[k], 3 * (start[k + 1] - start[k]), k);
      g.computeBoundingSphere();
      const materials = [...outsideMaterials, inner];
      const fragment = new Mesh(g, materials);
      fragment.name = `fragment_${String(i).padStart(Math.max(3, String(out.length - 1).length), '0')}`;
      const d = new Vector3(centroid[0] - inputVolume.centroid[0], centroid[1] - inputVolume.centroid[1], centroid[2] - inputVolume.centroid[2]);
      const direction = d.lengthSq() > 0 ? d.normalize() : new Vector3();
      fragment.userData = { outsideTriangles: outsideCount, volume, centroid, direction, closed: isClosed(m), triangles: nt };
      fragment.position.copy(direction).multiplyScalar(explode);
      group.add(fragment);
    });
    group.userData.meshbits = {
      record,
      inputVolume: inputVolume.volume,
      volumes,
      attributes: ['normal', ...channels.map((c) => c.name)],
      ms: { cutters: msCutters, fracture: msFracture, build: now() - t0, uv: msUv },
    };
    return group;
  } finally {
    for (const m of owned) m.delete();
    p.free();
  }
}

// Moves every fragment of a fractureMesh() group `distance` mesh units from the mesh's centroid
// along its direction (animate it over time for an explosion).
export function explodeFragments(group, distance) {
  for (const f of group.children) if (f.userData && f.userData.direction) f.position.copy(f.userData.direction).multiplyScalar(distance);
}
