// Blob and text records through the JS API, byte for byte against the CLI: records the CLI
// embedded read back in WebAssembly exactly as `meshbits extract` writes them, and records the JS
// API embedded are extracted by the CLI exactly as given.
import assert from 'node:assert/strict';
import { randomBytes } from 'node:crypto';
import { readFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { test } from 'node:test';

import { load } from '../meshbits.mjs';
import { CLI, DATA, meshbits, missing, tempDir, writeObjWithPositions } from './helpers.mjs';
import { readObj } from './obj.mjs';

const skip = missing(CLI);
const mb = skip ? null : await load();
const dir = tempDir();

test('records embedded by the CLI read byte-exact (blob, text, UTF-8 name, empty text)', { skip }, () => {
  const blob = randomBytes(3000);
  writeFileSync(join(dir, 'blob.bin'), blob);
  const a = join(dir, 'a.obj'), b = join(dir, 'b.obj'), c = join(dir, 'c.obj'), d = join(dir, 'd.obj');
  meshbits('embed', join(DATA, 'meshes/vase.obj'), '--file', join(dir, 'blob.bin'), '--name', 'data.bin', '-o', a, '-q');
  meshbits('embed', a, '--text', 'Grüße, \u{1F600} — meshbits', '--name', 'nöte', '-o', b, '-q');
  meshbits('embed', b, '--text', '', '--name', 'empty', '-o', c, '-q');
  meshbits('embed', c, '--text', 'x', '--name', 'data.bin2', '-o', d, '-q');

  const p = mb.locate(readObj(d).positions);
  assert.ok(p, 'payload found');
  try {
    assert.deepEqual(p.records.map((r) => [r.index, r.type, r.typeCode, r.name, r.size]), [
      [0, 'blob', 1, 'data.bin', 3000],
      [1, 'text', 2, 'nöte', Buffer.byteLength('Grüße, \u{1F600} — meshbits')],
      [2, 'text', 2, 'empty', 0],
      [3, 'text', 2, 'data.bin2', 1],
    ]);
    assert.match(p.settings, /^tolerance 2\^-?\d+ \(offset -?\d+\)$/);
    for (const r of p.records) {
      const out = join(dir, `extract-${r.index}`);
      meshbits('extract', d, '--name', r.name, '-o', out);
      const bytes = p.record(r.name);
      assert.ok(bytes instanceof Uint8Array);
      assert.deepEqual(Buffer.from(bytes), readFileSync(out), `record '${r.name}'`);
    }
    assert.equal(p.text('nöte'), 'Grüße, \u{1F600} — meshbits');
    assert.equal(p.text('empty'), '');
    assert.deepEqual(Buffer.from(p.record('data.bin')), blob);
  } finally {
    p.free();
  }
});

test('records embedded by the JS API are extracted by the CLI byte-exact; input positions unchanged', { skip }, () => {
  const src = join(DATA, 'meshes/bulb.obj');
  const mesh = readObj(src);
  const before = mesh.positions.slice();
  const blob = new Uint8Array(randomBytes(777));
  const { positions, report } = mb.embed(mesh.positions, [
    { type: 'blob', name: 'payload.bin', data: blob },
    { type: 'text', name: 'note', data: 'written in WebAssembly' },
  ]);
  assert.deepEqual(mesh.positions, before, 'embed() does not change its input');
  assert.equal(positions.length, before.length);
  assert.ok(report.coordinatesChanged > 0 && report.bits > 0, JSON.stringify(report));
  for (let a = 0; a < 3; ++a) assert.ok(report.measuredDisplacement[a] <= report.bound[a]);
  for (let i = 0; i < positions.length; ++i) {
    assert.ok(Math.abs(positions[i] - before[i]) <= report.bound[i % 3], `coordinate ${i}`);
  }
  const out = join(dir, 'js.obj');
  writeObjWithPositions(src, positions, out);
  const info = JSON.parse(meshbits('info', out, '--json'));
  assert.ok(JSON.stringify(info).includes('payload.bin'), JSON.stringify(info));
  meshbits('extract', out, '--name', 'payload.bin', '-o', join(dir, 'x.bin'));
  assert.deepEqual(new Uint8Array(readFileSync(join(dir, 'x.bin'))), blob);
  meshbits('extract', out, '--name', 'note', '-o', join(dir, 'x.txt'));
  assert.equal(readFileSync(join(dir, 'x.txt'), 'utf8'), 'written in WebAssembly');

  // A second embed keeps the first records and replaces the one of the same name.
  const again = mb.embed(positions, [{ type: 'text', name: 'note', data: 'replaced' }]);
  const p = mb.locate(again.positions);
  try {
    assert.deepEqual(p.records.map((r) => r.name), ['payload.bin', 'note']);
    assert.equal(p.text('note'), 'replaced');
    assert.deepEqual(p.record('payload.bin'), blob);
  } finally {
    p.free();
  }
});

test('embed options: fixed bits, replaceAll; a payload too big does not fit', { skip }, () => {
  const mesh = readObj(join(DATA, 'meshes/cube.obj'));
  const first = mb.embed(mesh.positions, [{ type: 'text', name: 'a', data: 'a' }], { settings: { mode: 'fixed', value: 3 } });
  assert.equal(first.report.settings, 'fixed 3 bits');
  const second = mb.embed(first.positions, [{ type: 'text', name: 'b', data: 'b' }], { replaceAll: true });
  const p = mb.locate(second.positions);
  assert.deepEqual(p.records.map((r) => r.name), ['b']);
  assert.equal(p.settings, 'fixed 3 bits');
  p.free();
  assert.throws(() => mb.embed(mesh.positions, [{ type: 'blob', name: 'big', data: new Uint8Array(1 << 20) }]),
    (e) => e.name === 'MeshbitsError' && e.status === 'does-not-fit' && e.code === 12 && /bits/.test(e.message));
});
