// Helpers of the browser tests (web/test/browser/*.test.mjs): test inputs made with the meshbits
// CLI, a minimal GLB writer/reader, a PNG decoder for screenshots, and the headless Chromium.
import { execFile, execFileSync } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { inflateSync } from 'node:zlib';

import { CHILD_TIMEOUT_MS } from '../helpers.mjs';

export const webDir = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
export const repoDir = path.resolve(webDir, '..');
export const cli = process.env.MESHBITS_CLI || path.join(repoDir, 'build/release/meshbits');
export const chromiumPath = process.env.CHROMIUM || '/usr/bin/chromium';
// ../shared (licensed meshes and glTF samples), or MESHBITS_SHARED_DIR; tests that need it skip without it.
export const sharedDir = path.resolve(repoDir, process.env.MESHBITS_SHARED_DIR || '../shared');
export const sharedMeshes = path.join(sharedDir, 'meshes');

// Why the browser tests cannot run here, or null.
export function missingPrerequisite() {
  if (!existsSync(cli)) return `no meshbits CLI at ${cli} (build the release preset first)`;
  if (!existsSync(chromiumPath)) return `no Chromium at ${chromiumPath} (apt-get install chromium)`;
  if (!existsSync(path.join(webDir, 'dist/meshbits.wasm'))) return 'no web/dist/meshbits.wasm (run scripts/build_wasm.sh)';
  for (const m of ['three', 'manifold-3d', 'puppeteer-core'])
    if (!existsSync(path.join(webDir, 'node_modules', m))) return `no web/node_modules/${m} (npm ci in web/)`;
  return null;
}

export function tempDir() {
  const dir = mkdtempSync(path.join(tmpdir(), 'meshbits-web-'));
  return { dir, remove: () => rmSync(dir, { recursive: true, force: true }) };
}

// A CLI run still going after CHILD_TIMEOUT_MS (../helpers.mjs) is killed and its test fails
// naming it, instead of the suite waiting forever.
const childOptions = { encoding: 'utf8', maxBuffer: 1 << 28, timeout: CHILD_TIMEOUT_MS, killSignal: 'SIGKILL' };
const cliError = (args, timedOut, why) =>
  new Error(`meshbits ${args.join(' ')}: ${timedOut ? `still running after ${CHILD_TIMEOUT_MS / 1000} s, killed` : why}`);

// Runs the meshbits CLI; returns stdout (throws with stderr on a non-zero exit or a timeout).
export function meshbits(...args) {
  try {
    return execFileSync(cli, args, { ...childOptions, stdio: ['ignore', 'pipe', 'pipe'] });
  } catch (e) {
    throw cliError(args, e.code === 'ETIMEDOUT', e.stderr || e.message);
  }
}

// Runs the meshbits CLI without blocking; resolves to stdout (rejects with stderr).
export function meshbitsAsync(...args) {
  return new Promise((ok, fail) => {
    execFile(cli, args, childOptions, (e, stdout, stderr) => (e ? fail(cliError(args, e.killed, stderr || e.message)) : ok(stdout)));
  });
}

// Positions and triangles of an OBJ (v and f lines; polygons fanned as the C++ reader does).
export function readObj(file) {
  const v = [], f = [];
  for (const line of readFileSync(file, 'utf8').split('\n')) {
    const t = line.trim().split(/\s+/);
    if (t[0] === 'v') v.push(Number(t[1]), Number(t[2]), Number(t[3]));
    else if (t[0] === 'f') {
      const ids = t.slice(1).map((s) => {
        const i = parseInt(s.split('/')[0], 10);
        return i < 0 ? v.length / 3 + i : i - 1;
      });
      for (let i = 1; i + 1 < ids.length; ++i) f.push(ids[0], ids[i], ids[i + 1]);
    }
  }
  return { positions: Float32Array.from(v), triangles: Uint32Array.from(f) };
}

const pad4 = (n) => (n + 3) & ~3;

// A GLB with one mesh of one primitive: POSITION (float32) and NORMAL (smooth, area-weighted),
// u32 indices, one node, a grey PBR material. The positions are stored exactly as given.
// texcoords (optional): Float32Array of 2 per vertex, stored as TEXCOORD_0 after the indices.
export function writeGlb(file, { positions, triangles, texcoords }) {
  const n = positions.length / 3;
  const normals = new Float32Array(n * 3);
  for (let t = 0; t < triangles.length; t += 3) {
    const [a, b, c] = [triangles[t], triangles[t + 1], triangles[t + 2]];
    const e1 = [0, 1, 2].map((k) => positions[3 * b + k] - positions[3 * a + k]);
    const e2 = [0, 1, 2].map((k) => positions[3 * c + k] - positions[3 * a + k]);
    const cr = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
    for (const v of [a, b, c]) for (let k = 0; k < 3; ++k) normals[3 * v + k] += cr[k];
  }
  for (let v = 0; v < n; ++v) {
    const l = Math.hypot(normals[3 * v], normals[3 * v + 1], normals[3 * v + 2]) || 1;
    for (let k = 0; k < 3; ++k) normals[3 * v + k] /= l;
  }
  const min = [Infinity, Infinity, Infinity], max = [-Infinity, -Infinity, -Infinity];
  for (let v = 0; v < n; ++v)
    for (let k = 0; k < 3; ++k) {
      min[k] = Math.min(min[k], positions[3 * v + k]);
      max[k] = Math.max(max[k], positions[3 * v + k]);
    }
  const uvAt = n * 24 + pad4(triangles.length * 4);
  const bin = Buffer.alloc(uvAt + (texcoords ? n * 8 : 0));
  if (texcoords) Buffer.from(texcoords.buffer, texcoords.byteOffset, n * 8).copy(bin, uvAt);
  Buffer.from(positions.buffer, positions.byteOffset, n * 12).copy(bin, 0);
  Buffer.from(normals.buffer).copy(bin, n * 12);
  Buffer.from(Uint32Array.from(triangles).buffer).copy(bin, n * 24);
  const json = {
    asset: { version: '2.0', generator: 'meshbits web tests' },
    scene: 0,
    scenes: [{ nodes: [0] }],
    nodes: [{ mesh: 0, name: 'object' }],
    meshes: [{ name: 'object', primitives: [{ attributes: { POSITION: 0, NORMAL: 1 }, indices: 2, material: 0 }] }],
    materials: [{ name: 'surface', pbrMetallicRoughness: { baseColorFactor: [0.8, 0.78, 0.74, 1], metallicFactor: 0, roughnessFactor: 0.7 } }],
    buffers: [{ byteLength: bin.length }],
    bufferViews: [
      { buffer: 0, byteOffset: 0, byteLength: n * 12, target: 34962 },
      { buffer: 0, byteOffset: n * 12, byteLength: n * 12, target: 34962 },
      { buffer: 0, byteOffset: n * 24, byteLength: triangles.length * 4, target: 34963 },
    ],
    accessors: [
      { bufferView: 0, componentType: 5126, count: n, type: 'VEC3', min, max },
      { bufferView: 1, componentType: 5126, count: n, type: 'VEC3' },
      { bufferView: 2, componentType: 5125, count: triangles.length, type: 'SCALAR' },
    ],
  };
  if (texcoords) {
    json.bufferViews.push({ buffer: 0, byteOffset: uvAt, byteLength: n * 8, target: 34962 });
    json.accessors.push({ bufferView: 3, componentType: 5126, count: n, type: 'VEC2' });
    json.meshes[0].primitives[0].attributes.TEXCOORD_0 = 3;
  }
  let text = JSON.stringify(json);
  text += ' '.repeat(pad4(text.length) - text.length);
  const header = Buffer.alloc(12);
  const total = 12 + 8 + text.length + 8 + bin.length;
  header.writeUInt32LE(0x46546c67, 0);
  header.writeUInt32LE(2, 4);
  header.writeUInt32LE(total, 8);
  const chunk = (len, type) => {
    const b = Buffer.alloc(8);
    b.writeUInt32LE(len, 0);
    b.writeUInt32LE(type, 4);
    return b;
  };
  writeFileSync(file, Buffer.concat([header, chunk(text.length, 0x4e4f534a), Buffer.from(text), chunk(bin.length, 0x004e4942), bin]));
}

// { json, bin } of a GLB file.
export function readGlb(file) {
  const b = readFileSync(file);
  if (b.readUInt32LE(0) !== 0x46546c67) throw new Error(`${file}: not a GLB`);
  let at = 12, json = null, bin = null;
  while (at < b.length) {
    const len = b.readUInt32LE(at), type = b.readUInt32LE(at + 4);
    const body = b.subarray(at + 8, at + 8 + len);
    if (type === 0x4e4f534a) json = JSON.parse(body.toString('utf8'));
    else if (type === 0x004e4942) bin = body;
    at += 8 + len;
  }
  return { json, bin };
}

// { json, bin } of a .glb, or of a .gltf whose buffer 0 is a file beside it or a data: URI.
export function readGltfFile(file) {
  if (file.endsWith('.glb')) return readGlb(file);
  const json = JSON.parse(readFileSync(file, 'utf8'));
  const uri = json.buffers[0].uri;
  const bin = uri.startsWith('data:')
    ? Buffer.from(uri.slice(uri.indexOf(',') + 1), 'base64')
    : readFileSync(path.join(path.dirname(file), decodeURIComponent(uri)));
  return { json, bin };
}

// The elements of a float accessor of a GLB as a Float32Array (tightly packed copy).
export function accessorFloats({ json, bin }, index) {
  const a = json.accessors[index];
  const view = json.bufferViews[a.bufferView];
  const width = { SCALAR: 1, VEC2: 2, VEC3: 3, VEC4: 4 }[a.type];
  if (a.componentType !== 5126) throw new Error(`accessor ${index} is not float32`);
  const stride = view.byteStride || width * 4;
  const out = new Float32Array(a.count * width);
  const begin = (view.byteOffset || 0) + (a.byteOffset || 0);
  for (let i = 0; i < a.count; ++i)
    for (let k = 0; k < width; ++k) out[i * width + k] = bin.readFloatLE(begin + i * stride + 4 * k);
  return out;
}

// An RGBA PNG (as Chromium writes screenshots: 8-bit RGB or RGBA, non-interlaced) as
// { width, height, rgba: Uint8Array }.
export function decodePng(buffer) {
  let at = 8, width = 0, height = 0, colorType = 0;
  const idat = [];
  while (at < buffer.length) {
    const len = buffer.readUInt32BE(at), type = buffer.toString('latin1', at + 4, at + 8);
    const body = buffer.subarray(at + 8, at + 8 + len);
    if (type === 'IHDR') {
      width = body.readUInt32BE(0);
      height = body.readUInt32BE(4);
      if (body[8] !== 8 || body[12] !== 0) throw new Error('PNG: only 8-bit non-interlaced');
      colorType = body[9];
    } else if (type === 'IDAT') idat.push(body);
    at += 12 + len;
  }
  const channels = colorType === 6 ? 4 : colorType === 2 ? 3 : 0;
  if (!channels) throw new Error(`PNG: colour type ${colorType} not supported`);
  const raw = inflateSync(Buffer.concat(idat));
  const rowBytes = width * channels;
  const rgba = new Uint8Array(width * height * 4);
  let prev = new Uint8Array(rowBytes);
  for (let y = 0; y < height; ++y) {
    const filter = raw[y * (rowBytes + 1)];
    const row = Uint8Array.from(raw.subarray(y * (rowBytes + 1) + 1, (y + 1) * (rowBytes + 1)));
    for (let i = 0; i < rowBytes; ++i) {
      const a = i >= channels ? row[i - channels] : 0, b = prev[i], c = i >= channels ? prev[i - channels] : 0;
      let p = 0;
      if (filter === 1) p = a;
      else if (filter === 2) p = b;
      else if (filter === 3) p = (a + b) >> 1;
      else if (filter === 4) {
        const pa = Math.abs(b - c), pb = Math.abs(a - c), pc = Math.abs(a + b - 2 * c);
        p = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      }
      row[i] = (row[i] + p) & 255;
    }
    for (let x = 0; x < width; ++x) {
      for (let k = 0; k < 3; ++k) rgba[4 * (y * width + x) + k] = row[x * channels + k];
      rgba[4 * (y * width + x) + 3] = channels === 4 ? row[x * channels + 3] : 255;
    }
    prev = row;
  }
  return { width, height, rgba };
}

// Headless Chromium as the issue prescribes (software WebGL2, no network, a fresh profile).
export async function launchBrowser() {
  const { default: puppeteer } = await import('puppeteer-core');
  const profile = tempDir();
  const browser = await puppeteer.launch({
    executablePath: chromiumPath,
    headless: true,
    // Bounded waits: a start, or any one DevTools call (an evaluate included), that takes longer
    // fails its test instead of hanging the suite.
    timeout: 60000,
    protocolTimeout: 120000,
    args: [
      '--no-sandbox', '--headless=new', '--use-gl=swiftshader', '--enable-unsafe-swiftshader',
      '--disable-background-networking', '--disable-component-update', '--disable-sync', '--no-first-run',
      `--user-data-dir=${profile.dir}`,
    ],
  });
  // close(): puppeteer's close, bounded: a Chromium that has not exited 20 s later is killed with
  // its process group (its GPU and renderer processes), and its pipes are released, so the test
  // process can always exit.
  const close = browser.close.bind(browser);
  const child = browser.process();
  browser.close = async () => {
    let timer;
    const closed = await Promise.race([
      close().then(() => true, () => false),
      new Promise((ok) => { timer = setTimeout(() => ok(false), 20000); }),
    ]);
    clearTimeout(timer);
    if (!closed && child && child.exitCode === null) {
      try { process.kill(-child.pid, 'SIGKILL'); } catch { child.kill('SIGKILL'); }
    }
    if (child) for (const s of [child.stdin, child.stdout, child.stderr]) s?.destroy();
    profile.remove();
    if (!closed) throw new Error('Chromium did not close within 20 s: killed');
  };
  return browser;
}

// A page whose console errors and uncaught exceptions fail `errors` (an array the test checks).
export async function openPage(browser, url, errors) {
  const page = await browser.newPage();
  page.on('pageerror', (e) => errors.push(`page error: ${e.message}`));
  page.on('console', (m) => {
    // A failed request is reported below with its URL.
    if (m.type() === 'error' && !m.text().startsWith('Failed to load resource')) errors.push(`console: ${m.text()}`);
  });
  page.on('response', (r) => {
    if (r.status() >= 400) errors.push(`HTTP ${r.status()}: ${r.url()}`);
  });
  await page.goto(url, { waitUntil: 'load' });
  return page;
}

// A closed, ribbed vase (lathe with V-shaped vertical grooves and horizontal rings, capped at
// both ends by pole fans): concave creases for AO to darken, and a closed solid to fracture.
// `segments` around, `rings` along the axis; (segments * (rings + 1) + 2) vertices.
export function ribbedVase(segments = 96, rings = 64) {
  const v = [], f = [];
  for (let i = 0; i <= rings; ++i) {
    const y = -1 + (2 * i) / rings;
    const profile = 0.55 + 0.25 * Math.sin(Math.PI * (0.75 * y + 0.1)) + 0.06 * Math.abs(Math.sin(2.5 * Math.PI * y)) ** 0.6;
    for (let j = 0; j < segments; ++j) {
      const th = (2 * Math.PI * j) / segments;
      const r = profile * (0.8 + 0.2 * Math.abs(Math.sin(4 * th)) ** 0.6);
      v.push(r * Math.cos(th), y, r * Math.sin(th));
    }
  }
  const bottom = v.length / 3, top = bottom + 1;
  v.push(0, -1, 0, 0, 1, 0);
  const at = (i, j) => i * segments + (j % segments);
  for (let i = 0; i < rings; ++i)
    for (let j = 0; j < segments; ++j) f.push(at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j), at(i + 1, j + 1), at(i, j + 1));
  for (let j = 0; j < segments; ++j) {
    f.push(bottom, at(0, j), at(0, j + 1));
    f.push(top, at(rings, j + 1), at(rings, j));
  }
  return { positions: Float32Array.from(v), triangles: Uint32Array.from(f) };
}

// One browser and one static server per test process, shared by the suites of browser.test.mjs
// (a Chromium start costs seconds); closeShared() ends both.
let shared = null;
export function sharedSession() {
  if (!shared)
    shared = (async () => {
      const { startServer } = await import('../server.mjs');
      const mounts = {};
      const [server, browser] = await Promise.all([startServer({ root: webDir, mounts }), launchBrowser()]);
      return { server, browser, mount: (prefix, dir) => { mounts[prefix] = dir; } };
    })();
  return shared;
}
export async function closeShared() {
  if (!shared) return;
  const s = await shared;
  shared = null;
  await s.browser.close();
  await s.server.close();
}
