// In headless Chromium: fractureMesh() (cutters decoded by the meshbits WebAssembly module,
// booleans by manifold-3d) on every example recipe (data/recipes/*.json on data/meshes, encoded
// with `meshbits encode-fracture`) gives closed fragments whose volumes add up to the mesh's, as
// many as the native `meshbits fracture` (CGAL) gives.
import assert from 'node:assert/strict';
import { readdirSync, readFileSync } from 'node:fs';
import path from 'node:path';
import { after, before, describe, test } from 'node:test';

import {
  accessorFloats, meshbits, meshbitsAsync, missingPrerequisite, openPage, readGlb, readObj, repoDir, sharedSession, tempDir,
  writeGlb,
} from './helpers.mjs';

const skip = missingPrerequisite() || false;
const recipeDir = path.join(repoDir, 'data/recipes');
const recipes = readdirSync(recipeDir).filter((f) => f.endsWith('.json')).sort();
let tmp, page;
let nativeChain = Promise.resolve();
const errors = [];
const inputs = {};

// Volume of an indexed triangle mesh in double, tetrahedra fanned from its box centre.
function volumeOf(pos, tri) {
  const c = [0, 1, 2].map((k) => {
    let lo = Infinity, hi = -Infinity;
    for (let i = k; i < pos.length; i += 3) { lo = Math.min(lo, pos[i]); hi = Math.max(hi, pos[i]); }
    return (lo + hi) / 2;
  });
  let v = 0;
  for (let t = 0; t < tri.length; t += 3) {
    const p = [0, 1, 2].map((k) => [0, 1, 2].map((a) => pos[3 * tri[t + k] + a] - c[a]));
    v += (p[0][0] * (p[1][1] * p[2][2] - p[1][2] * p[2][1]) - p[0][1] * (p[1][0] * p[2][2] - p[1][2] * p[2][0]) +
      p[0][2] * (p[1][0] * p[2][1] - p[1][1] * p[2][0])) / 6;
  }
  return v;
}

describe('fracture in the browser', () => {
  before(async () => {
    if (skip) return;
    const sessionReady = sharedSession();  // Chromium starts while the CLI makes the inputs
    tmp = tempDir();
    for (const file of recipes) {
      const recipe = JSON.parse(readFileSync(path.join(recipeDir, file), 'utf8'));
      const obj = path.resolve(recipeDir, recipe.mesh);
      const name = path.basename(file, '.json');
      const plain = path.join(tmp.dir, `${name}_plain.glb`), encoded = path.join(tmp.dir, `${name}.glb`);
      const mesh = readObj(obj);
      writeGlb(plain, mesh);
      meshbits('encode-fracture', plain, path.join(recipeDir, file), '-o', encoded, '-q');
      // The native fractures run one after another while the browser works (the tests await them).
      const fragmentsGlb = path.join(tmp.dir, `${name}_fragments.glb`);
      nativeChain = nativeChain.catch(() => {}).then(() => meshbitsAsync('fracture', encoded, '-o', fragmentsGlb, '--json', '-q')).then((out) => JSON.parse(out));
      const native = nativeChain;
      native.catch(() => {});  // reported by the test that awaits it
      const glb = readGlb(encoded);
      const positions = accessorFloats(glb, glb.json.meshes[0].primitives[0].attributes.POSITION);
      inputs[name] = { url: `/inputs-fracture/${name}.glb`, native, volume: volumeOf(positions, mesh.triangles) };
    }
    { // A textured input: TEXCOORD_0 = (x, y) of each vertex (linear, so an outside face's
      // interpolated UV at any point of it is that point's x, y).
      const recipe = path.join(recipeDir, 'cube_crack_flat.json');
      const mesh = readObj(path.resolve(recipeDir, JSON.parse(readFileSync(recipe, 'utf8')).mesh));
      const texcoords = new Float32Array((mesh.positions.length / 3) * 2);
      for (let v = 0; v < texcoords.length / 2; ++v) texcoords.set([mesh.positions[3 * v], mesh.positions[3 * v + 1]], 2 * v);
      const plain = path.join(tmp.dir, 'textured_plain.glb'), encoded = path.join(tmp.dir, 'textured.glb');
      writeGlb(plain, { ...mesh, texcoords });
      meshbits('encode-fracture', plain, recipe, '-o', encoded, '-q');
    }
    const session = await sessionReady;
    session.mount('/inputs-fracture/', tmp.dir);
    page = await openPage(session.browser, `${session.server.url}test/browser/harness.html`, errors);
    await page.evaluate(() => window.harness.then(() => true));
  });

  after(async () => {
    if (page) await page.close();
    if (tmp) tmp.remove();
  });

  // Fractures the GLB in the page; per fragment: closedness and volume computed here from the
  // geometry the group holds (positions welded by exact value: every edge must have exactly one
  // opposite), triangle counts of the outside and cut groups.
  async function fractureInBrowser(url) {
    return page.evaluate(async (u) => {
      const h = await window.harness;
      const gltf = await h.loadGltf(u);
      const found = await h.applyMeshbits(gltf, { meshbits: h.meshbits });
      const mesh = found.meshes[0];
      const t0 = performance.now();
      const group = h.fractureMesh(mesh, { meshbits: h.meshbits, manifold: h.manifold, explode: 0.1 });
      const ms = performance.now() - t0;
      const fragments = group.children.map((f) => {
        const pos = f.geometry.getAttribute('position').array;
        const ids = new Map();
        const vid = (i) => {
          const key = `${pos[3 * i]},${pos[3 * i + 1]},${pos[3 * i + 2]}`;
          if (!ids.has(key)) ids.set(key, ids.size);
          return ids.get(key);
        };
        const n = pos.length / 9;
        const edges = new Map();
        let volume = 0;
        for (let t = 0; t < n; ++t) {
          const v = [vid(3 * t), vid(3 * t + 1), vid(3 * t + 2)];
          for (let k = 0; k < 3; ++k) {
            const key = `${v[k]}>${v[(k + 1) % 3]}`;
            edges.set(key, (edges.get(key) || 0) + 1);
          }
          const p = [0, 1, 2].map((k) => [0, 1, 2].map((a) => pos[9 * t + 3 * k + a]));
          volume += (p[0][0] * (p[1][1] * p[2][2] - p[1][2] * p[2][1]) - p[0][1] * (p[1][0] * p[2][2] - p[1][2] * p[2][0]) +
            p[0][2] * (p[1][0] * p[2][1] - p[1][1] * p[2][0])) / 6;
        }
        let open = 0;
        for (const [key, count] of edges) {
          const [a, b] = key.split('>');
          if (count !== 1 || edges.get(`${b}>${a}`) !== 1) ++open;
        }
        return {
          open, volume, triangles: n, outside: f.geometry.groups[0].count / 3, cut: f.geometry.groups[1].count / 3,
          closedByModule: f.userData.closed, moved: f.position.length() > 0,
        };
      });
      return { fragments, ms, inputVolume: group.userData.meshbits.inputVolume, record: group.userData.meshbits.record, timing: group.userData.meshbits.ms };
    }, url);
  }

  test('a textured mesh breaks into textured pieces: outside UVs interpolated, cut-face UVs in mesh units', { skip }, async () => {
    const got = await page.evaluate(async (u) => {
      const h = await window.harness;
      const gltf = await h.loadGltf(u);
      const found = await h.applyMeshbits(gltf, { meshbits: h.meshbits });
      const group = h.fractureMesh(found.meshes[0], { meshbits: h.meshbits, manifold: h.manifold });
      let worstOutside = 0, sheetFaces = 0, worstSheet = 0, missing = 0, nonFinite = 0;
      for (const f of group.children) {
        const pos = f.geometry.getAttribute('position');
        const uv = f.geometry.getAttribute('uv');
        if (!uv) { ++missing; continue; }
        const outside = f.geometry.groups[0].count;
        for (let i = 0; i < uv.count; ++i) {
          if (!Number.isFinite(uv.getX(i)) || !Number.isFinite(uv.getY(i))) ++nonFinite;
          if (i < outside) worstOutside = Math.max(worstOutside, Math.abs(uv.getX(i) - pos.getX(i)), Math.abs(uv.getY(i) - pos.getY(i)));
        }
        // Cut faces of the crack near z = 0 (planes[0], normal ~ +-z): an isometry of its plane.
        for (let c = outside; c < pos.count; c += 3) {
          const P = [0, 1, 2].map((k) => [pos.getX(c + k), pos.getY(c + k), pos.getZ(c + k)]);
          const e1 = P[1].map((x, d) => x - P[0][d]), e2 = P[2].map((x, d) => x - P[0][d]);
          const n = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
          const len = Math.hypot(...n);
          if (!(len > 0) || Math.abs(n[2]) / len < 0.99) continue;
          ++sheetFaces;
          for (let k = 0; k < 3; ++k) {
            const a = c + k, b = c + ((k + 1) % 3);
            const space = Math.hypot(pos.getX(a) - pos.getX(b), pos.getY(a) - pos.getY(b), pos.getZ(a) - pos.getZ(b));
            const flat = Math.hypot(uv.getX(a) - uv.getX(b), uv.getY(a) - uv.getY(b));
            worstSheet = Math.max(worstSheet, Math.abs(space - flat));
          }
        }
      }
      return { fragments: group.children.length, worstOutside, sheetFaces, worstSheet, missing, nonFinite, ms: group.userData.meshbits.ms };
    }, '/inputs-fracture/textured.glb');
    assert.deepEqual(errors, []);
    assert.equal(got.fragments, 4);
    assert.equal(got.missing, 0, 'every fragment has a uv attribute');
    assert.equal(got.nonFinite, 0);
    assert.ok(got.worstOutside <= 1e-5, `outside UVs differ from (x, y) by up to ${got.worstOutside}`);
    assert.ok(got.sheetFaces > 0, 'cut faces on the crack checked');
    assert.ok(got.worstSheet <= 1e-5, `cut-face edges differ in UV and space by up to ${got.worstSheet}`);
    assert.ok(got.ms.uv >= 0 && got.ms.uv <= got.ms.build);
  });

  for (const file of recipes) {
    const name = path.basename(file, '.json');
    test(`${name}: browser fragments are closed and their volumes add up to the mesh's`, { skip }, async () => {
      const want = { ...inputs[name] };
      const got = await fractureInBrowser(want.url);
      want.native = await want.native;
      assert.deepEqual(errors, []);
      assert.equal(got.record, 'fracture');
      assert.equal(got.fragments.length, want.native.fragments.length, 'as many fragments as the native CGAL fracture');
      let sum = 0;
      got.fragments.forEach((f, i) => {
        assert.equal(f.open, 0, `fragment ${i}: ${f.open} edges without exactly one opposite`);
        assert.ok(f.closedByModule, `fragment ${i}: the module's own check says open`);
        assert.ok(f.volume > 0, `fragment ${i}: volume ${f.volume}`);
        assert.ok(f.outside > 0 && f.cut > 0, `fragment ${i}: has outside (${f.outside}) and cut (${f.cut}) faces`);
        assert.ok(f.moved, `fragment ${i}: explode moved it`);
        sum += f.volume;
      });
      const rel = Math.abs(sum - want.volume) / want.volume;
      assert.ok(rel <= 1e-5, `fragment volumes sum to ${sum}, the mesh's is ${want.volume} (relative ${rel.toExponential(2)})`);
      const relInput = Math.abs(got.inputVolume - want.volume) / want.volume;
      assert.ok(relInput <= 1e-9, `the module's input volume ${got.inputVolume} vs ${want.volume}`);
      // Each fragment matches a native one in volume (same cutter surfaces; only tessellation differs).
      const native = want.native.fragments.map((f) => f.volume).sort((a, b) => a - b);
      const browser = got.fragments.map((f) => f.volume).sort((a, b) => a - b);
      browser.forEach((v, i) => assert.ok(Math.abs(v - native[i]) <= 1e-4 * want.volume, `fragment volumes ${browser} vs native ${native}`));
    });
  }
});
