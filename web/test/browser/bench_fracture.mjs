// Browser fracture (cutters from meshbits.wasm, booleans from manifold-3d, in headless Chromium)
// next to the native CGAL fracture (`meshbits fracture --threads 1 --json`) of every example recipe,
// measured in one run of this script. Prints a Markdown table (docs/performance.md, section
// "Browser fracture"). Not a test: `node web/test/browser/bench_fracture.mjs [runs]`.
//
// Both sides time the same two phases: building the cutters from the decoded record, and cutting
// (native: `time_ms.cutters + time_ms.fracture`, which includes CGAL's float32 rounding and
// self-intersection repair; browser: fractureMesh()'s ms.cutters + ms.fracture). Best of `runs`
// runs each, after one warm-up run in the browser (its cold time is reported too: the first run
// compiles the WebAssembly).
import { readdirSync, readFileSync } from 'node:fs';
import path from 'node:path';

import {
  closeShared, meshbits, missingPrerequisite, openPage, readObj, repoDir, sharedSession, tempDir, writeGlb,
} from './helpers.mjs';

const runs = Number(process.argv[2] || 3);
const why = missingPrerequisite();
if (why) {
  console.error(`bench_fracture: ${why}`);
  process.exit(2);
}
const recipeDir = path.join(repoDir, 'data/recipes');
const recipes = readdirSync(recipeDir).filter((f) => f.endsWith('.json')).sort();
const tmp = tempDir();
const rows = [];
try {
  const session = await sharedSession();
  session.mount('/inputs-bench/', tmp.dir);
  const errors = [];
  const page = await openPage(session.browser, `${session.server.url}test/browser/harness.html`, errors);
  await page.evaluate(() => window.harness.then(() => true));
  for (const file of recipes) {
    const name = path.basename(file, '.json');
    const recipe = JSON.parse(readFileSync(path.join(recipeDir, file), 'utf8'));
    const plain = path.join(tmp.dir, `${name}_plain.glb`), encoded = path.join(tmp.dir, `${name}.glb`);
    const mesh = readObj(path.resolve(recipeDir, recipe.mesh));
    writeGlb(plain, mesh);
    meshbits('encode-fracture', plain, path.join(recipeDir, file), '-o', encoded, '-q');
    let native = Infinity, nativeFragments = 0;
    for (let r = 0; r < runs; ++r) {
      const j = JSON.parse(meshbits('fracture', encoded, '-o', path.join(tmp.dir, 'f.glb'), '--threads', '1', '--json', '-q'));
      native = Math.min(native, j.time_ms.cutters + j.time_ms.fracture);
      nativeFragments = j.fragments.length;
    }
    const browser = await page.evaluate(async (u, n) => {
      const h = await window.harness;
      const gltf = await h.loadGltf(u);
      const mesh = (await h.applyMeshbits(gltf, { meshbits: h.meshbits })).meshes[0];
      const times = [];
      let fragments = 0, volumeError = 0;
      for (let r = 0; r <= n; ++r) {
        const g = h.fractureMesh(mesh, { meshbits: h.meshbits, manifold: h.manifold });
        times.push(g.userData.meshbits.ms.cutters + g.userData.meshbits.ms.fracture);
        fragments = g.children.length;
        const { volumes, inputVolume } = g.userData.meshbits;
        volumeError = Math.abs(volumes.reduce((a, b) => a + b, 0) - inputVolume) / inputVolume;
        g.traverse((o) => o.geometry && o.geometry.dispose());
      }
      return { cold: times[0], best: Math.min(...times.slice(1)), fragments, volumeError };
    }, `/inputs-bench/${name}.glb`, runs);
    if (errors.length) throw new Error(errors.join('\n'));
    rows.push({ name, triangles: mesh.triangles.length / 3, nativeFragments, native, ...browser });
    console.error(`${name}: native ${native.toFixed(0)} ms, browser ${browser.best.toFixed(0)} ms (cold ${browser.cold.toFixed(0)})`);
  }
} finally {
  await closeShared();
  tmp.remove();
}
console.log('| recipe | mesh triangles | fragments (native / browser) | native CGAL, 1 thread (ms) | browser manifold-3d (ms) | ratio browser / native | browser first run (ms) | browser volume sum, relative error |');
console.log('|---|---:|---:|---:|---:|---:|---:|---:|');
for (const r of rows)
  console.log(`| ${r.name} | ${r.triangles} | ${r.nativeFragments} / ${r.fragments} | ${r.native.toFixed(0)} | ${r.best.toFixed(0)} | ${(r.best / r.native).toFixed(2)} | ${r.cold.toFixed(0)} | ${r.volumeError.toExponential(1)} |`);
const sum = (k) => rows.reduce((s, r) => s + r[k], 0);
console.log(`| all ${rows.length} | | | ${sum('native').toFixed(0)} | ${sum('best').toFixed(0)} | ${(sum('best') / sum('native')).toFixed(2)} | | |`);
