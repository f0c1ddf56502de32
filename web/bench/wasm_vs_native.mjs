// WebAssembly vs native, side by side in one run (issue 10 section 5, docs/performance.md):
// locate + AO decode of a 1M-vertex mesh by the JS API (mb.locate(positions) then p.ao(), in
// Node) and by the native library (decode_ao(), bench_ao's BM_DecodeAoFile) on the same file.
//
//   node web/bench/wasm_vs_native.mjs [--vertices N] [--repetitions R] [--check]
//
// The mesh: an N-vertex terrain grid (default 1000 x 1000) with valleys, written as OBJ and given
// an AO record by `meshbits encode-ao --rays 8` (cached in build/wasm-bench/). Both sides read the
// same file; the script checks that the WebAssembly AO equals `meshbits decode`'s bit for bit.
// Times are the fastest of R runs after one warm-up (min) and the median; both single-threaded.
// --check: exit 1 when the WASM / native ratio of the fastest runs exceeds 2.
// Needs build/release/meshbits, web/dist/meshbits.wasm and bench_ao (MESHBITS_BENCH_AO, else
// build/wasm-native/bench_ao, else build/release/bench_ao).
import { spawnSync } from 'node:child_process';
import { existsSync, mkdirSync, statSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { performance } from 'node:perf_hooks';
import { parseArgs } from 'node:util';

import { load } from '../meshbits.mjs';
import { CLI, ROOT, firstBitDifference } from '../test/helpers.mjs';
import { readObj } from '../test/obj.mjs';

const { values: args } = parseArgs({
  options: {
    vertices: { type: 'string', default: '1000000' },
    repetitions: { type: 'string', default: '7' },
    check: { type: 'boolean', default: false },
  },
});
const side = Math.round(Math.sqrt(Number(args.vertices)));
const reps = Number(args.repetitions);
const bench = process.env.MESHBITS_BENCH_AO ||
  [join(ROOT, 'build/wasm-native/bench_ao'), join(ROOT, 'build/release/bench_ao')].find(existsSync);
for (const [what, path] of [['meshbits CLI', CLI], ['bench_ao', bench], ['meshbits.wasm', join(ROOT, 'web/dist/meshbits.wasm')]]) {
  if (!path || !existsSync(path)) {
    console.error(`wasm_vs_native: ${what} not found (${path ?? 'build bench_ao'})`);
    process.exit(2);
  }
}

function sh(program, argv, env = {}) {
  const r = spawnSync(program, argv, { encoding: 'utf8', maxBuffer: 1 << 28, env: { ...process.env, ...env } });
  if (r.status !== 0) throw new Error(`${program} ${argv.join(' ')}: exit ${r.status}\n${r.stderr}`);
  return r.stdout;
}

// The terrain: side x side vertices on [-1,1]^2, heights from a few sines (ridges and valleys
// that occlude each other), two triangles per cell.
function writeTerrain(path) {
  const lines = [`# ${side} x ${side} terrain for web/bench/wasm_vs_native.mjs`];
  for (let j = 0; j < side; ++j) {
    for (let i = 0; i < side; ++i) {
      const x = -1 + (2 * i) / (side - 1), y = -1 + (2 * j) / (side - 1);
      const z = 0.15 * Math.sin(7 * x) * Math.cos(5 * y) + 0.05 * Math.sin(23 * x + 11 * y) + 0.1 * Math.abs(Math.sin(3 * y - 2 * x));
      lines.push(`v ${Math.fround(x)} ${Math.fround(y)} ${Math.fround(z)}`);
    }
  }
  for (let j = 0; j + 1 < side; ++j) {
    for (let i = 0; i + 1 < side; ++i) {
      const a = j * side + i + 1, b = a + 1, c = a + side, d = c + 1;
      lines.push(`f ${a} ${b} ${d}`, `f ${a} ${d} ${c}`);
    }
  }
  writeFileSync(path, lines.join('\n') + '\n');
}

const dir = join(ROOT, 'build/wasm-bench');
mkdirSync(dir, { recursive: true });
const raw = join(dir, `terrain_${side}.obj`), enc = join(dir, `terrain_${side}_ao.obj`), dec = join(dir, `terrain_${side}_dec.obj`);
if (!existsSync(enc) || statSync(enc).mtimeMs < statSync(CLI).mtimeMs) {
  console.log(`wasm_vs_native: writing ${raw} and baking its AO (once; cached)`);
  writeTerrain(raw);
  sh(CLI, ['encode-ao', raw, '--rays', '8', '-o', enc, '-q', '--overwrite']);
  sh(CLI, ['decode', enc, '-o', dec, '--overwrite']);
}

// WebAssembly: what a web app does with the positions it already holds.
const mesh = readObj(enc);
const vertices = mesh.positions.length / 3;
const mb = await load();
const once = () => {
  const t0 = performance.now();
  const p = mb.locate(mesh.positions);
  const ao = p.ao();
  p.free();
  return [performance.now() - t0, ao];
};
const [, ao] = once();  // warm-up (compiles the hot functions)
const reference = readObj(dec).colors;
const expected = Float32Array.from({ length: vertices }, (_, v) => reference[3 * v]);
const diff = firstBitDifference(ao, expected);
if (diff !== -1) throw new Error(`vertex ${diff}: wasm AO ${ao[diff]} differs from meshbits decode ${expected[diff]}`);
const wasm = Array.from({ length: reps }, () => once()[0]).sort((a, b) => a - b);

// Native: the same file through the library's runtime path (decode_ao: locate + AO).
const out = sh(bench, ['--benchmark_filter=^BM_DecodeAoFile', `--benchmark_repetitions=${reps}`,
  '--benchmark_min_time=0.01', '--benchmark_format=json'], { MESHBITS_BENCH_AO_OBJ: enc });
const runs = JSON.parse(out).benchmarks.filter((b) => b.run_type === 'iteration');
if (!runs.length || runs[0].error_occurred) throw new Error(`bench_ao: ${runs[0]?.error_message ?? 'no run'}`);
if (runs[0].vertices !== vertices) throw new Error(`bench_ao read ${runs[0].vertices} vertices, not ${vertices}`);
const native = runs.map((b) => b.min_ms).sort((a, b) => a - b);

const median = (a) => a[Math.floor(a.length / 2)];
const ratio = wasm[0] / native[0];
const fmt = (x) => x.toFixed(1).padStart(8);
console.log(`\nlocate + AO decode, ${vertices.toLocaleString('en')} vertices (the same file on both sides), ${reps} runs each`);
console.log('| path                                     |  min ms | median ms |');
console.log('|------------------------------------------|---------|-----------|');
console.log(`| native decode_ao() (bench_ao)            |${fmt(native[0])} |${fmt(median(native))}   |`);
console.log(`| WebAssembly mb.locate() + p.ao() (Node)  |${fmt(wasm[0])} |${fmt(median(wasm))}   |`);
console.log(`ratio WASM / native: ${ratio.toFixed(2)} (fastest runs), ${(median(wasm) / median(native)).toFixed(2)} (medians); target < 2`);
if (args.check && ratio > 2) process.exit(1);
