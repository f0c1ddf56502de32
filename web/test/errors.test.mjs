// Error paths of the JS API: no payload is null; a damaged payload is a MeshbitsError with the C
// API's status and message, never a wrong record; bad arguments are TypeErrors; a freed payload
// refuses to be used.
import assert from 'node:assert/strict';
import { join } from 'node:path';
import { test } from 'node:test';

import { load, MeshbitsError } from '../meshbits.mjs';
import { DATA } from './helpers.mjs';
import { readObj } from './obj.mjs';

const mb = await load();
const TEXT = 'the payload under test '.repeat(12);

test('a mesh without a payload locates to null', () => {
  assert.equal(mb.locate(readObj(join(DATA, 'meshes/vase.obj')).positions), null);
  assert.equal(mb.locate(new Float32Array(0)), null);
  assert.equal(mb.locate(new Float32Array(30)), null, 'all zero: no coordinate carries data');
});

test('single-bit flips of the positions: never a wrong record, damage is a named MeshbitsError', () => {
  const { positions } = mb.embed(readObj(join(DATA, 'meshes/vase.obj')).positions, [{ type: 'text', name: 'note', data: TEXT }]);
  const outcomes = {};
  let checksum = null;
  for (let i = 0; i < positions.length; i += 7) {
    const damaged = positions.slice();
    new Uint32Array(damaged.buffer)[i] ^= 1;
    let outcome;
    try {
      const p = mb.locate(damaged);
      if (p === null) outcome = 'null';
      else {
        assert.equal(p.text('note'), TEXT, `flip of coordinate ${i} gave a different record`);
        outcome = 'intact';
        p.free();
      }
    } catch (e) {
      assert.ok(e instanceof MeshbitsError, String(e));
      assert.ok(['checksum-mismatch', 'truncated', 'malformed-record', 'unsupported-version'].includes(e.status), e.status);
      assert.ok(e.message.length > 0 && typeof e.code === 'number');
      if (e.status === 'checksum-mismatch') checksum = e;
      outcome = e.status;
    }
    outcomes[outcome] = (outcomes[outcome] || 0) + 1;
  }
  assert.ok(checksum, `some flip breaks a checksum: ${JSON.stringify(outcomes)}`);
  assert.equal(checksum.code, 8);
  assert.match(checksum.message, /checksum|CRC/i);
  assert.ok(outcomes.intact > 0, 'flips outside the container change nothing');
});

test('a damaged payload blocks embed unless discardDamaged', () => {
  const { positions } = mb.embed(readObj(join(DATA, 'meshes/vase.obj')).positions, [{ type: 'text', name: 'note', data: TEXT }]);
  let damaged = null;
  for (let i = 0; i < positions.length && !damaged; ++i) {
    const d = positions.slice();
    new Uint32Array(d.buffer)[i] ^= 1;
    try { mb.locate(d)?.free(); } catch (e) { if (e.status === 'checksum-mismatch') damaged = d; }
  }
  assert.ok(damaged);
  assert.throws(() => mb.embed(damaged, [{ type: 'text', name: 'x', data: 'x' }]), (e) => e.status === 'checksum-mismatch');
  const fixed = mb.embed(damaged, [{ type: 'text', name: 'x', data: 'x' }], { discardDamaged: true });
  const p = mb.locate(fixed.positions);
  assert.deepEqual(p.records.map((r) => r.name), ['x']);
  p.free();
});

test('lookups that fail: missing names, the wrong type, several candidates', () => {
  const mesh = readObj(join(DATA, 'meshes/bulb.obj'));
  const { positions } = mb.embed(mesh.positions, [
    { type: 'text', name: 'a', data: 'A' },
    { type: 'blob', name: 'b', data: new Uint8Array([1, 2, 3]) },
  ]);
  const p = mb.locate(positions);
  try {
    assert.throws(() => p.record('zzz'), (e) => e instanceof MeshbitsError && e.status === 'not-found' && /'zzz'/.test(e.message));
    assert.throws(() => p.record(), (e) => e.status === 'invalid-argument' && /several/.test(e.message));
    assert.throws(() => p.ao(), (e) => e.status === 'not-found' && /no AO record/.test(e.message));
    assert.throws(() => p.ao('a'), (e) => e.status === 'not-found' && /text record, not an AO record/.test(e.message));
    assert.deepEqual(p.record('b'), new Uint8Array([1, 2, 3]));
  } finally {
    p.free();
  }
  assert.throws(() => p.record('a'), /after free/);
  p.free();  // twice: nothing
});

test('bad arguments are TypeErrors or invalid-argument, and change nothing', () => {
  assert.throws(() => mb.locate([0, 0, 0]), TypeError);
  assert.throws(() => mb.locate(new Float64Array(3)), TypeError);
  assert.throws(() => mb.locate(new Float32Array(4)), TypeError);
  const mesh = readObj(join(DATA, 'meshes/cube.obj'));
  const before = mesh.positions.slice();
  assert.throws(() => mb.embed(mesh.positions, [{ type: 'ao', name: 'x', data: new Uint8Array(1) }]), TypeError);
  assert.throws(() => mb.embed(mesh.positions, [{ type: 'text', name: 'x', data: 5 }]), TypeError);
  assert.throws(() => mb.embed(mesh.positions, [{ type: 'text', name: 'bad\u0001name', data: 'x' }]),
    (e) => e.status === 'invalid-argument');
  assert.throws(() => mb.embed(mesh.positions, [{ type: 'text', name: 't', data: 'x' }], { settings: { mode: 'fixed', value: 40 } }),
    (e) => e.status === 'invalid-argument');
  assert.deepEqual(mesh.positions, before);
});
