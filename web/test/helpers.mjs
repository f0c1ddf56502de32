// Shared by the Node tests of the JS API (web/test/*.test.mjs, run by scripts/test_web.sh): where
// the meshbits CLI and the data are, temp folders, the CLI runner, an exact OBJ writer and bit
// comparisons. Inputs are made by the tests themselves with the CLI, from data/ and ../shared.
import { execFileSync, spawnSync } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

export const ROOT = resolve(dirname(fileURLToPath(import.meta.url)), '../..');
export const DATA = join(ROOT, 'data');
export const SHARED = process.env.MESHBITS_SHARED_DIR || resolve(ROOT, '../shared');
export const CLI = process.env.MESHBITS_CLI || join(ROOT, 'build/release/meshbits');
// decode_cutters() of the C++ library, native (web/test/native/cutters_dump.cpp).
export const CUTTERS_DUMP = process.env.MESHBITS_CUTTERS_DUMP || join(ROOT, 'build/wasm-native/cutters_dump');

/** Why a test cannot run (a missing file), or false when it can: pass as node:test's `skip`
 *  (which skips on any string, even ''). */
export function missing(...paths) {
  for (const p of paths) if (!existsSync(p)) return `${p} not found`;
  return false;
}

/** A fresh temp folder removed when the process exits. */
export function tempDir() {
  const dir = mkdtempSync(join(tmpdir(), 'meshbits-web-'));
  process.on('exit', () => rmSync(dir, { recursive: true, force: true }));
  return dir;
}

/** How long one program the Node and browser tests run may take (ms; MESHBITS_TEST_CHILD_TIMEOUT
 *  overrides); none takes more than a few seconds here (the longest test, 2.7 s, runs several).
 *  A program still running after this is killed and its test fails naming it, instead of the
 *  suite waiting forever. */
export const CHILD_TIMEOUT_MS = Number(process.env.MESHBITS_TEST_CHILD_TIMEOUT) || 180000;
const childOptions = { encoding: 'utf8', maxBuffer: 1 << 26, timeout: CHILD_TIMEOUT_MS, killSignal: 'SIGKILL' };

/** `program args...` as one line, for messages. */
const commandLine = (program, args) => [program, ...args].join(' ');

/** Runs the meshbits CLI; throws with its stderr when it fails or outlives CHILD_TIMEOUT_MS.
 *  Returns stdout. */
export function meshbits(...args) {
  const r = spawnSync(CLI, args, childOptions);
  if (r.error) throw new Error(`${commandLine('meshbits', args)}: ${r.error.code === 'ETIMEDOUT' ? `still running after ${CHILD_TIMEOUT_MS / 1000} s, killed` : r.error.message}`);
  if (r.status !== 0) throw new Error(`${commandLine('meshbits', args)}: exit ${r.status}: ${r.stderr}`);
  return r.stdout;
}

/** Runs `program`; throws when it fails or outlives CHILD_TIMEOUT_MS. Returns stdout. */
export function run(program, ...args) {
  try {
    return execFileSync(program, args, childOptions);
  } catch (e) {
    if (e.code === 'ETIMEDOUT') throw new Error(`${commandLine(program, args)}: still running after ${CHILD_TIMEOUT_MS / 1000} s, killed`);
    throw e;
  }
}

/** The shortest decimal that reads back (Math.fround) to the float32 `v`, sign of zero kept. */
export function floatText(v) {
  if (Object.is(v, -0)) return '-0';
  for (let p = 1; p <= 9; ++p) {
    const s = v.toPrecision(p);
    if (Object.is(Math.fround(Number(s)), v)) return String(Number(s));
  }
  throw new Error(`not a float32: ${v}`);
}

/** Writes `objPath`'s faces (and everything but its `v` lines) with `positions` as the vertices. */
export function writeObjWithPositions(objPath, positions, outPath) {
  let v = 0;
  const lines = readFileSync(objPath, 'utf8').split('\n').map((line) => {
    const t = line.trimStart();
    if (!(t.startsWith('v ') || t.startsWith('v\t'))) return line;
    const xyz = [0, 1, 2].map((a) => floatText(positions[3 * v + a]));
    ++v;
    return `v ${xyz.join(' ')}`;
  });
  if (3 * v !== positions.length) throw new Error(`${objPath}: ${v} vertices, positions for ${positions.length / 3}`);
  writeFileSync(outPath, lines.join('\n'));
}

/** The index of the first element whose bits differ, or -1 (typed arrays of 4-byte elements). */
export function firstBitDifference(a, b) {
  if (a.length !== b.length) return Math.min(a.length, b.length);
  const x = new Uint32Array(a.buffer, a.byteOffset, a.length);
  const y = new Uint32Array(b.buffer, b.byteOffset, b.length);
  for (let i = 0; i < x.length; ++i) if (x[i] !== y[i]) return i;
  return -1;
}
