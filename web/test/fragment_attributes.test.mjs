// Payload.fragmentAttributes() (C: mb_transfer_fragment_attributes()): the input surface's
// attributes carried onto fragments that a host's own booleans cut from p.cutters(). Checked on
// data/meshes/cube.obj with data/recipes/cube_crack_flat.json (two flat cracks):
// - the uncut cube as one fragment keeps every corner's TEXCOORD_0 (here (x, y) of the corner,
//   so each vertex's value is its own x, y) and material, and gets a unit NORMAL;
// - cutter 0's own faces as an all-interior fragment get MB_INTERIOR_MATERIAL (-2), unit normals
//   and, on the flat sheet, interior UVs in mesh units (docs/fragments.md: an isometry of the
//   plane, so every edge inside the mesh's box is as long in UV as in space: faces outside it,
//   such as the slab's back cap, never occur in a real fragment);
// - bad input throws.
import assert from 'node:assert/strict';
import { join } from 'node:path';
import { test } from 'node:test';

import { load } from '../meshbits.mjs';
import { CLI, DATA, meshbits, missing, tempDir } from './helpers.mjs';
import { readObj } from './obj.mjs';

const skip = missing(CLI);
const mb = skip ? null : await load();
const dir = tempDir();

function encodedCube() {
  const out = join(dir, 'cube.obj');
  meshbits('encode-fracture', join(DATA, 'meshes/cube.obj'), join(DATA, 'recipes/cube_crack_flat.json'), '-o', out, '-q');
  return readObj(out);
}

// Per-corner (x, y) of the mesh's corners.
function cornerXY(m) {
  const uv = new Float32Array(2 * m.indices.length);
  for (let i = 0; i < m.indices.length; ++i) {
    uv[2 * i] = m.positions[3 * m.indices[i]];
    uv[2 * i + 1] = m.positions[3 * m.indices[i] + 1];
  }
  return uv;
}

const channel = (piece, name) => piece.attributes.find((a) => a.name === name);

function assertUnitNormals(piece, what) {
  const n = channel(piece, 'NORMAL');
  assert.ok(n && n.components === 3, `${what}: NORMAL`);
  for (let v = 0; v < n.values.length / 3; ++v)
    assert.ok(Math.abs(Math.hypot(n.values[3 * v], n.values[3 * v + 1], n.values[3 * v + 2]) - 1) < 1e-5, `${what}: unit NORMAL at ${v}`);
}

test('the uncut mesh keeps its UVs and materials; a cutter\'s faces get interior UVs in mesh units', { skip }, () => {
  const m = encodedCube();
  const p = mb.locate(m.positions);
  assert.ok(p, 'payload found');
  try {
    const cutters = p.cutters(m.indices);
    assert.equal(cutters.length, 2);
    const nt = m.indices.length / 3;
    const surface = { attributes: [{ name: 'TEXCOORD_0', components: 2, values: cornerXY(m) }], materials: new Int32Array(nt).fill(3) };
    const whole = { positions: m.positions, indices: m.indices, interior: new Uint8Array(nt) };
    const sheet = cutters[0];
    const inner = { positions: sheet.positions, indices: sheet.indices, interior: new Uint8Array(sheet.indices.length / 3).fill(1) };
    const [a, b] = p.fragmentAttributes(m.indices, surface, [whole, inner]);

    assert.equal(a.name, 'fragment_000');
    assert.equal(a.indices.length, m.indices.length, 'triangles kept');
    const uv = channel(a, 'TEXCOORD_0');
    assert.ok(uv && uv.components === 2);
    for (let v = 0; v < a.positions.length / 3; ++v) {
      assert.equal(uv.values[2 * v], a.positions[3 * v], `u of vertex ${v}`);
      assert.equal(uv.values[2 * v + 1], a.positions[3 * v + 1], `v of vertex ${v}`);
    }
    assert.ok(a.materials.every((x) => x === 3), 'surface material kept');
    assertUnitNormals(a, 'uncut');
    assert.ok(Math.abs(a.volume - 8) < 0.01, `volume ${a.volume}`);

    assert.ok(b.materials.every((x) => x === -2), 'cut faces are interior');
    assertUnitNormals(b, 'cutter');
    // Sheet faces: normal within 10 degrees of the plane's (from the recipe's corners).
    const N = [0.1 * 3.2, 0, 3.2 * 3.2];  // (c1 - c0) x (c3 - c0) of planes[0], unnormalised
    const len = Math.hypot(...N);
    const tex = channel(b, 'TEXCOORD_0');
    let sheetFaces = 0;
    for (let t = 0; t < b.indices.length / 3; ++t) {
      const P = [0, 1, 2].map((k) => [0, 1, 2].map((d) => b.positions[3 * b.indices[3 * t + k] + d]));
      const e1 = P[1].map((x, d) => x - P[0][d]), e2 = P[2].map((x, d) => x - P[0][d]);
      const n = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
      const cos = Math.abs(n[0] * N[0] + n[1] * N[1] + n[2] * N[2]) / (Math.hypot(...n) * len);
      const inside = [0, 1, 2].every((d) => Math.abs((P[0][d] + P[1][d] + P[2][d]) / 3) < 1);
      if (!(cos > Math.cos(Math.PI / 18)) || !inside) continue;  // the sheet within the cube
      ++sheetFaces;
      for (let k = 0; k < 3; ++k) {
        const i = b.indices[3 * t + k], j = b.indices[3 * t + ((k + 1) % 3)];
        const space = Math.hypot(...[0, 1, 2].map((d) => b.positions[3 * i + d] - b.positions[3 * j + d]));
        const flat = Math.hypot(tex.values[2 * i] - tex.values[2 * j], tex.values[2 * i + 1] - tex.values[2 * j + 1]);
        assert.ok(Math.abs(space - flat) < 1e-5, `sheet triangle ${t}: edge ${space} in space, ${flat} in UV`);
      }
    }
    assert.ok(sheetFaces >= 2 * 18 * 18, `${sheetFaces} sheet faces checked`);
  } finally {
    p.free();
  }
});

test('fragmentAttributes refuses bad input', { skip }, () => {
  const m = encodedCube();
  const p = mb.locate(m.positions);
  try {
    const nt = m.indices.length / 3;
    const surface = { attributes: [{ name: 'TEXCOORD_0', components: 2, values: cornerXY(m) }] };
    const whole = { positions: m.positions, indices: m.indices, interior: new Uint8Array(nt) };
    assert.throws(() => p.fragmentAttributes(m.indices, { attributes: [{ name: 'TEXCOORD_0', components: 2, values: new Float32Array(5) }] }, [whole]), TypeError);
    assert.throws(() => p.fragmentAttributes(m.indices, { ...surface, materials: new Int32Array(1) }, [whole]), TypeError);
    assert.throws(() => p.fragmentAttributes(m.indices, surface, [{ ...whole, interior: new Uint8Array(1) }]), TypeError);
    assert.throws(() => p.fragmentAttributes(m.indices, { attributes: [{ name: 'X', components: 5, values: new Float32Array(15 * nt) }] }, [whole]), (e) => e.status === 'invalid-argument');
    assert.throws(() => p.fragmentAttributes(m.indices, surface, [whole], 'other'), (e) => e.status === 'not-found');
    const bad = m.indices.slice();
    bad[0] = 1e6;
    assert.throws(() => p.fragmentAttributes(m.indices, surface, [{ ...whole, indices: bad }]), (e) => e.status === 'invalid-argument');
    assert.deepEqual(p.fragmentAttributes(m.indices, surface, []), []);
  } finally {
    p.free();
  }
});
