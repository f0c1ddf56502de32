// A minimal GLB reader for the Node tests: the positions (and indices, and any float vertex
// attribute) of every triangle primitive, as typed arrays copied bit for bit from the BIN chunk.
// Only what the meshbits CLI writes: one buffer (the BIN chunk), tightly packed or strided
// accessors, no sparse accessors, no Draco/meshopt compression.
import { readFileSync } from 'node:fs';

const COMPONENTS = { SCALAR: 1, VEC2: 2, VEC3: 3, VEC4: 4 };
const TYPES = { 5121: Uint8Array, 5123: Uint16Array, 5125: Uint32Array, 5126: Float32Array };

export function readGlb(path) {
  const file = readFileSync(path);
  const view = new DataView(file.buffer, file.byteOffset, file.byteLength);
  if (view.getUint32(0, true) !== 0x46546c67) throw new Error(`${path}: not a GLB`);
  let at = 12;
  let json = null;
  let bin = null;
  while (at + 8 <= file.length) {
    const length = view.getUint32(at, true);
    const type = view.getUint32(at + 4, true);
    const body = file.subarray(at + 8, at + 8 + length);
    if (type === 0x4e4f534a) json = JSON.parse(new TextDecoder().decode(body));
    else if (type === 0x004e4942) bin = body;
    at += 8 + length;
  }
  const accessor = (index) => {
    const a = json.accessors[index];
    const Type = TYPES[a.componentType];
    const n = COMPONENTS[a.type];
    const out = new Type(a.count * n);
    if (a.bufferView === undefined) return out;
    const bv = json.bufferViews[a.bufferView];
    const size = Type.BYTES_PER_ELEMENT;
    const stride = bv.byteStride || size * n;
    const base = (bv.byteOffset || 0) + (a.byteOffset || 0);
    const bytes = new Uint8Array(out.buffer);
    for (let i = 0; i < a.count; ++i) {
      bytes.set(bin.subarray(base + i * stride, base + i * stride + size * n), i * size * n);
    }
    return out;
  };
  const primitives = [];
  for (const mesh of json.meshes || []) {
    for (const p of mesh.primitives) {
      const attributes = {};
      for (const [name, index] of Object.entries(p.attributes)) attributes[name] = accessor(index);
      const indices = p.indices === undefined ? null : Uint32Array.from(accessor(p.indices));
      primitives.push({ attributes, positions: attributes.POSITION, indices });
    }
  }
  return { json, primitives };
}
