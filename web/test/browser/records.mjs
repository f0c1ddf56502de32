// In headless Chromium: AO decoded by applyMeshbits() equals, bit for bit, the _AO attribute that
// `meshbits decode -o` writes for the same file (a small mesh and a bunny-sized one), and blob and
// text records read back byte-exact (against `meshbits decode --extract-dir`).
import assert from 'node:assert/strict';
import { randomBytes } from 'node:crypto';
import { cpSync, existsSync, readdirSync, readFileSync, statSync, writeFileSync } from 'node:fs';
import path from 'node:path';
import { after, before, describe, test } from 'node:test';

import {
  accessorFloats, meshbits, missingPrerequisite, openPage, readGlb, readGltfFile, readObj, repoDir, ribbedVase, sharedDir, sharedMeshes,
  sharedSession, tempDir, writeGlb,
} from './helpers.mjs';

const skip = missingPrerequisite() || false;
const sharedGltf = path.join(sharedDir, 'gltf');
let tmp, page;
const errors = [];

// A bumpy sphere, outward-facing, 2 * rings * (rings + 1) vertices (the stand-in for the bunny
// without ../shared).
function bumpySphere(rings) {
  const v = [], f = [];
  for (let i = 0; i <= rings; ++i)
    for (let j = 0; j < 2 * rings; ++j) {
      const th = (Math.PI * i) / rings, ph = (Math.PI * j) / rings;
      const r = 1 + 0.15 * Math.sin(5 * th) * Math.cos(7 * ph);
      v.push(r * Math.sin(th) * Math.cos(ph), r * Math.cos(th), r * Math.sin(th) * Math.sin(ph));
    }
  const at = (i, j) => i * 2 * rings + (j % (2 * rings));
  for (let i = 0; i < rings; ++i)
    for (let j = 0; j < 2 * rings; ++j) f.push(at(i, j), at(i + 1, j + 1), at(i + 1, j), at(i, j), at(i, j + 1), at(i + 1, j + 1));
  return { positions: Float32Array.from(v), triangles: Uint32Array.from(f) };
}

const inputs = {};

describe('records in the browser', () => {
  before(async () => {
    if (skip) return;
    const sessionReady = sharedSession();  // Chromium starts while the CLI makes the inputs
    tmp = tempDir();
    const dir = tmp.dir;
    const blob = randomBytes(777);
    blob[0] = 0;
    blob[1] = 255;
    writeFileSync(path.join(dir, 'blob.bin'), blob);
    const text = 'Grüße from the mesh: ✓ 🐇\nline two\ttab\0nul? no: text is UTF-8 without NUL';
    const noNul = text.replace('\0', ' ');
    const sources = {
      small: ribbedVase(48, 32),
      large: existsSync(path.join(sharedMeshes, 'stanford-bunny.obj'))
        ? readObj(path.join(sharedMeshes, 'stanford-bunny.obj'))
        : bumpySphere(130),
    };
    if (!existsSync(path.join(sharedMeshes, 'stanford-bunny.obj')))
      console.log(`# no ${sharedMeshes}/stanford-bunny.obj: the large mesh is a generated 34,060-vertex sphere`);
    for (const [name, mesh] of Object.entries(sources)) {
      const f = (s) => path.join(dir, `${name}${s}.glb`);
      writeGlb(f(''), mesh);
      meshbits('encode-ao', f(''), '-o', f('_ao'), '--fast', '-q');
      meshbits('embed', f('_ao'), '--text', noNul, '--name', 'note', '-o', f('_text'), '-q');
      meshbits('embed', f('_text'), '--file', path.join(dir, 'blob.bin'), '--name', 'blob.bin', '-o', f('_all'), '-q');
      meshbits('decode', f('_all'), '-o', f('_decoded'), '--extract-dir', path.join(dir, `${name}_extract`));
      const decoded = readGlb(f('_decoded'));
      const ao = decoded.json.meshes[0].primitives[0].attributes._AO;
      inputs[name] = {
        url: `/inputs-records/${name}_all.glb`,
        vertices: mesh.positions.length / 3,
        ao: accessorFloats(decoded, ao),
        blob: readFileSync(path.join(dir, `${name}_extract`, 'blob.bin')),
        text: readFileSync(path.join(dir, `${name}_extract`, 'note')),
      };
      assert.deepEqual(inputs[name].blob, blob, 'the CLI extracts the blob it embedded');
    }
    const session = await sessionReady;
    session.mount('/inputs-records/', dir);
    page = await openPage(session.browser, `${session.server.url}test/browser/harness.html`, errors);
    await page.evaluate(() => window.harness.then(() => true));
  });

  after(async () => {
    if (page) await page.close();
    if (tmp) tmp.remove();
  });

  // What the page decodes from a GLB: AO bytes, the record list, blob and text bytes (base64).
  async function decodeInBrowser(url) {
    return page.evaluate(async (u) => {
      const h = await window.harness;
      const gltf = await h.loadGltf(u);
      const found = await h.applyMeshbits(gltf, { meshbits: h.meshbits });
      const mesh = found.meshes[0];
      const b64 = (bytes) => {
        let s = '';
        for (let i = 0; i < bytes.length; i += 0x8000) s += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
        return btoa(s);
      };
      const info = mesh.userData.meshbits;
      const p = h.meshbits.locate(info.source.positions);
      const out = {
        found: found.found,
        meshes: found.meshes.length,
        records: info.records,
        aoRecord: info.aoRecord,
        ao: b64(new Uint8Array(info.ao.buffer, info.ao.byteOffset, info.ao.byteLength)),
        aoAttribute: mesh.geometry.getAttribute('meshbitsAO').array === info.ao,
        aoMaterial: !!mesh.material.userData.meshbitsAO,
        blob: b64(p.record('blob.bin')),
        text: b64(new TextEncoder().encode(p.text('note'))),
        textRecord: b64(p.record('note')),
      };
      p.free();
      return out;
    }, url);
  }

  for (const name of ['small', 'large']) {
    test(`AO, blob and text of the ${name} mesh decode in the browser exactly as the CLI decodes them`, { skip }, async () => {
      const want = inputs[name];
      const got = await decodeInBrowser(want.url);
      assert.deepEqual(errors, []);
      assert.equal(got.found, true);
      assert.equal(got.meshes, 1);
      assert.deepEqual(got.records.map((r) => [r.type, r.name]).sort(), [['ao', 'ao'], ['blob', 'blob.bin'], ['text', 'note']]);
      assert.equal(got.aoRecord, 'ao');
      assert.ok(got.aoAttribute, 'the AO is the mesh\'s meshbitsAO attribute');
      assert.ok(got.aoMaterial, 'the material was replaced by the AO copy');
      const ao = new Float32Array(new Uint8Array(Buffer.from(got.ao, 'base64')).buffer);
      assert.equal(ao.length, want.vertices);
      const a = new Uint32Array(ao.buffer), b = new Uint32Array(want.ao.buffer.slice(want.ao.byteOffset, want.ao.byteOffset + want.ao.byteLength));
      let differ = 0;
      for (let i = 0; i < a.length; ++i) if (a[i] !== b[i]) ++differ;
      assert.equal(differ, 0, `${differ} of ${a.length} AO values differ in their bits from meshbits decode's`);
      const distinct = new Set(ao).size;
      assert.ok(distinct > 4, `the AO varies over the mesh (${distinct} distinct values)`);
      assert.deepEqual(Buffer.from(got.blob, 'base64'), want.blob);
      assert.deepEqual(Buffer.from(got.text, 'base64'), want.text);
      assert.deepEqual(Buffer.from(got.textRecord, 'base64'), want.text);
    });
  }

  // The reservoir as the C++ reader builds it, whatever the layout: interleaved attributes, several
  // meshes and primitives, strips and fans, shared accessors, node transforms, instancing.
  test('on the glTF samples of ../shared/gltf, every mesh gets the AO meshbits decode writes for its primitive', { skip: skip || (!existsSync(sharedGltf) && `no ${sharedGltf}`) }, async () => {
    const checked = [];
    for (const sample of readdirSync(sharedGltf).sort()) {
      const dir = path.join(sharedGltf, sample);
      const variant = ['glTF-Binary', 'glTF-Binary-NoTextures', 'glTF'].find((v) => existsSync(path.join(dir, v)));
      if (!variant) continue;
      const file = readdirSync(path.join(dir, variant)).find((f) => f.endsWith('.glb') || f.endsWith('.gltf'));
      // Small files only (MetalRoughSpheresNoTextures draws a million instanced triangles: a long bake).
      if (!file || statSync(path.join(dir, variant, file)).size > 200000) continue;
      const work = path.join(tmp.dir, 'samples', sample);
      cpSync(path.join(dir, variant), work, { recursive: true });
      const ext = path.extname(file);
      const input = path.join(work, file), encoded = path.join(work, `encoded${ext}`), decoded = path.join(work, `decoded${ext}`);
      try {
        meshbits('encode-ao', input, '-o', encoded, '--rays', '16', '-q');
      } catch {
        // Too small for 6-bit AO at the default tolerance (2^-21 of the diagonal): the layouts are
        // what this checks, so use the denser 2^-14 of the diagonal (docs/format.md section 2).
        try {
          const diagonal = JSON.parse(meshbits('info', input, '--json')).bounding_box.diagonal;
          meshbits('encode-ao', input, '-o', encoded, '--rays', '16', '-q', '--tolerance', String(diagonal * 2 ** -14));
        } catch {
          continue;  // no triangles, Draco, quantized: the CLI refuses it, so there is nothing to compare
        }
      }
      meshbits('decode', encoded, '-o', decoded);
      const want = readGltfFile(decoded);
      const got = await page.evaluate(async (u) => {
        const h = await window.harness;
        const gltf = await h.loadGltf(u);
        const found = await h.applyMeshbits(gltf, { meshbits: h.meshbits });
        return found.meshes.map((m) => {
          const ref = gltf.parser.associations.get(m);
          const ao = m.userData.meshbits.ao;
          return { mesh: ref.meshes, primitive: ref.primitives || 0, ao: Array.from(new Uint32Array(ao.buffer, ao.byteOffset, ao.length)) };
        });
      }, `/inputs-records/samples/${sample}/encoded${ext}`);
      assert.ok(got.length > 0, `${sample}: applyMeshbits found no mesh`);
      for (const g of got) {
        const prim = want.json.meshes[g.mesh].primitives[g.primitive];
        const ao = accessorFloats(want, prim.attributes._AO);
        assert.deepEqual(g.ao, Array.from(new Uint32Array(ao.buffer)), `${sample}: mesh ${g.mesh} primitive ${g.primitive}`);
      }
      checked.push(`${sample} (${got.length})`);
    }
    assert.ok(checked.length >= 5, `checked ${checked.join(', ')}`);
    console.log(`# glTF samples checked: ${checked.join(', ')}`);
    assert.deepEqual(errors.filter((e) => !e.includes('samples/')), []);
  });

  test('a GLB without a payload is left alone', { skip }, async () => {
    writeGlb(path.join(tmp.dir, 'plain.glb'), readObj(path.join(repoDir, 'data/meshes/cube.obj')));
    const got = await page.evaluate(async () => {
      const h = await window.harness;
      const gltf = await h.loadGltf('/inputs-records/plain.glb');
      let material = null;
      gltf.scene.traverse((o) => { if (o.isMesh) material = o.material; });
      const found = await h.applyMeshbits(gltf, { meshbits: h.meshbits });
      let same = true, userData = false;
      gltf.scene.traverse((o) => { if (o.isMesh) { same = o.material === material; userData = !!o.userData.meshbits; } });
      return { found: found.found, meshes: found.meshes.length, same, userData };
    });
    assert.deepEqual(got, { found: false, meshes: 0, same: true, userData: false });
  });
});
