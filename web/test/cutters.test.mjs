// The cutters decoded in WebAssembly are the native library's: for every example recipe, the
// cutter solids of p.cutters() equal those of the C++ decode_cutters() (web/test/native/
// cutters_dump, built by scripts/test_web.sh against build/release): same elements, cells, vertex
// and triangle counts, the same triangles and the same float32 positions, bit for bit.
import assert from 'node:assert/strict';
import { readFileSync, readdirSync } from 'node:fs';
import { basename, dirname, join, resolve } from 'node:path';
import { test } from 'node:test';

import { load } from '../meshbits.mjs';
import { CLI, CUTTERS_DUMP, DATA, firstBitDifference, meshbits, missing, run, tempDir } from './helpers.mjs';
import { readObj } from './obj.mjs';

const skip = missing(CLI, CUTTERS_DUMP);
const mb = skip ? null : await load();
const dir = tempDir();

function readDump(path) {
  const b = readFileSync(path);
  const v = new DataView(b.buffer, b.byteOffset, b.byteLength);
  let at = 0;
  const u32 = () => { const x = v.getUint32(at, true); at += 4; return x; };
  const cutters = [];
  for (let n = u32(), i = 0; i < n; ++i) {
    const len = u32();
    const element = b.subarray(at, at + len).toString('utf8');
    at += len;
    const cells = u32(), vc = u32(), tc = u32();
    const positions = new Float64Array(3 * vc);
    for (let k = 0; k < 3 * vc; ++k, at += 8) positions[k] = v.getFloat64(at, true);
    const indices = new Uint32Array(3 * tc);
    for (let k = 0; k < 3 * tc; ++k) indices[k] = u32();
    cutters.push({ element, cells, positions, indices });
  }
  assert.equal(at, b.length, 'dump fully read');
  return cutters;
}

const recipes = readdirSync(join(DATA, 'recipes')).filter((f) => f.endsWith('.json')).sort();

test('cutters of every example recipe equal the native decode_cutters()', { skip }, () => {
  assert.ok(recipes.length >= 10);
  const kinds = new Set();
  for (const file of recipes) {
    const recipePath = join(DATA, 'recipes', file);
    const mesh = resolve(dirname(recipePath), JSON.parse(readFileSync(recipePath, 'utf8')).mesh);
    const stem = basename(file, '.json');
    const enc = join(dir, `${stem}.obj`), dump = join(dir, `${stem}.bin`);
    meshbits('encode-fracture', mesh, recipePath, '-o', enc, '-q');
    run(CUTTERS_DUMP, enc, dump);
    const native = readDump(dump);
    const m = readObj(enc);
    const p = mb.locate(m.positions);
    assert.ok(p, `${stem}: payload found`);
    let wasm;
    try {
      assert.deepEqual(p.records.map((r) => r.type), ['fracture']);
      wasm = p.cutters(m.indices);
    } finally {
      p.free();
    }
    assert.equal(wasm.length, native.length, `${stem}: cutter count`);
    assert.ok(wasm.length >= 1);
    for (let i = 0; i < wasm.length; ++i) {
      const w = wasm[i], n = native[i];
      const what = `${stem} ${n.element}`;
      kinds.add(n.element.replace(/\[\d+\]$/, ''));
      assert.equal(w.element, n.element, what);
      assert.equal(w.cells, n.cells, `${what}: cells`);
      assert.ok(w.positions instanceof Float32Array && w.indices instanceof Uint32Array);
      assert.equal(w.positions.length, n.positions.length, `${what}: vertex count`);
      assert.equal(w.indices.length, n.indices.length, `${what}: triangle count`);
      assert.deepEqual(w.indices, n.indices, `${what}: triangles`);
      const rounded = Float32Array.from(n.positions);  // float64 -> float32, to nearest
      const k = firstBitDifference(w.positions, rounded);
      assert.equal(k, -1, `${what}: coordinate ${k}: wasm ${w.positions[k]} vs native ${n.positions[k]}`);
    }
  }
  assert.deepEqual([...kinds].sort(), ['cylinders', 'planes', 'volumes'], 'every cutter kind is compared');
});

test('cutters by name; a mesh without a fracture record; bad indices', { skip }, () => {
  const a = join(dir, 'named.obj');
  meshbits('encode-fracture', join(DATA, 'meshes/sphere.obj'), join(DATA, 'recipes/sphere_plane.json'), '--name', 'split', '-o', a, '-q');
  const m = readObj(a);
  const p = mb.locate(m.positions);
  try {
    assert.equal(p.cutters(m.indices, 'split').length, 1);
    assert.equal(p.cutters(m.indices).length, 1, 'the only fracture record');
    assert.throws(() => p.cutters(m.indices, 'other'), (e) => e.status === 'not-found');
    const bad = m.indices.slice();
    bad[0] = 1e9;
    assert.throws(() => p.cutters(bad), (e) => e.status === 'invalid-mesh' || e.status === 'invalid-argument');
    assert.throws(() => p.cutters(new Uint32Array(0)), (e) => e.name === 'MeshbitsError');
    assert.throws(() => p.cutters([0, 1, 2]), TypeError);
  } finally {
    p.free();
  }
  const plain = mb.embed(m.positions, [{ type: 'text', name: 'n', data: 'no fracture' }], { replaceAll: true });
  const q = mb.locate(plain.positions);
  try {
    assert.throws(() => q.cutters(m.indices), (e) => e.status === 'not-found' && /fracture/i.test(e.message));
  } finally {
    q.free();
  }
});
