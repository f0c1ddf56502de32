// Per-vertex AO decoded in WebAssembly equals, bit for bit, what `meshbits decode -o` writes for
// the same file: OBJ vertex colours (shortest round-trip decimals) on the data/ meshes and the
// shared bunny, and the float _AO attribute of a GLB (the shared Duck). Inputs are baked with few
// rays (the values, not their accuracy, are under test).
import assert from 'node:assert/strict';
import { existsSync } from 'node:fs';
import { join } from 'node:path';
import { test } from 'node:test';

import { load } from '../meshbits.mjs';
import { CLI, DATA, SHARED, firstBitDifference, meshbits, missing, tempDir } from './helpers.mjs';
import { readGlb } from './glb.mjs';
import { readObj } from './obj.mjs';

const skip = missing(CLI);
const mb = skip ? null : await load();
const dir = tempDir();

function checkObj(src, name, extra = []) {
  const enc = join(dir, `${name}.enc.obj`), dec = join(dir, `${name}.dec.obj`);
  meshbits('encode-ao', src, '--rays', '16', ...extra, '-o', enc, '-q');
  meshbits('decode', enc, '-o', dec);
  const mesh = readObj(enc);
  const reference = readObj(dec);
  assert.equal(reference.colors.length, mesh.positions.length);
  const expected = Float32Array.from({ length: mesh.positions.length / 3 }, (_, v) => reference.colors[3 * v]);
  const p = mb.locate(mesh.positions);
  assert.ok(p, `${name}: payload found`);
  try {
    const ao = p.ao();
    assert.ok(ao instanceof Float32Array);
    assert.equal(ao.length, mesh.positions.length / 3);
    const i = firstBitDifference(ao, expected);
    assert.equal(i, -1, `${name}: vertex ${i}: wasm ${ao[i]} vs meshbits decode ${expected[i]}`);
    return ao;
  } finally {
    p.free();
  }
}

test('AO of the data/ meshes is bit-identical to meshbits decode', { skip }, () => {
  for (const name of ['vase', 'bulb', 'log', 'cube']) {
    const ao = checkObj(join(DATA, `meshes/${name}.obj`), name);
    if (name === 'vase' || name === 'bulb') assert.ok(ao.some((a) => a < 1), `${name}: some occlusion (a real test)`);
  }
  // 16-bit values and a named record beside the default one.
  checkObj(join(DATA, 'meshes/vase.obj'), 'vase16', ['--bits', '16']);
});

test('AO records by name: default, named, missing', { skip }, () => {
  const a = join(dir, 'two_a.obj'), b = join(dir, 'two_b.obj');
  meshbits('encode-ao', join(DATA, 'meshes/vase.obj'), '--rays', '8', '--bits', '4', '-o', a, '-q');
  meshbits('encode-ao', a, '--rays', '8', '--bits', '8', '--name', 'fine', '-o', b, '-q');
  const p = mb.locate(readObj(b).positions);
  try {
    const coarse = p.ao(), named = p.ao('ao'), fine = p.ao('fine');
    assert.equal(firstBitDifference(coarse, named), -1);
    assert.notEqual(firstBitDifference(coarse, fine), -1, '4-bit and 8-bit values differ');
    for (const v of coarse) assert.ok(Math.abs(v * 15 - Math.round(v * 15)) < 1e-5, `${v}: a 4-bit value`);
    assert.throws(() => p.ao('nope'), (e) => e.status === 'not-found' && /no record named 'nope'/.test(e.message));
  } finally {
    p.free();
  }
});

const bunny = join(SHARED, 'meshes/stanford-bunny.obj');
test('AO of the shared bunny (35,947 vertices) is bit-identical to meshbits decode', { skip: skip || missing(bunny) }, () => {
  const ao = checkObj(bunny, 'bunny');
  assert.ok(ao.some((a) => a < 0.9));
});

const duck = join(SHARED, 'gltf/Duck/glTF-Binary/Duck.glb');
test('AO of a GLB (the shared Duck) equals the _AO attribute meshbits decode writes', { skip: skip || missing(duck) }, () => {
  const enc = join(dir, 'duck.glb'), dec = join(dir, 'duck.dec.glb');
  meshbits('encode-ao', duck, '--rays', '16', '-o', enc, '-q');
  meshbits('decode', enc, '-o', dec);
  const [prim] = readGlb(enc).primitives;
  const [decoded] = readGlb(dec).primitives;
  assert.ok(decoded.attributes._AO, 'decode writes _AO');
  const p = mb.locate(prim.positions);
  try {
    const ao = p.ao();
    const i = firstBitDifference(ao, decoded.attributes._AO);
    assert.equal(i, -1, `vertex ${i}: wasm ${ao[i]} vs _AO ${decoded.attributes._AO[i]}`);
  } finally {
    p.free();
  }
});

test('the shared meshes are where the tests look for them', () => {
  if (!existsSync(SHARED)) console.log(`# ${SHARED} absent: the bunny and Duck cases skip`);
});
