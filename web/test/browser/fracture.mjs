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
