// The demo page (web/demo/) in headless Chromium: it loads a GLB given by ?src=, lists its records,
// shows the AO the positions carry (screenshots with AO on and off: the object covers a sensible
// share of the view, AO only darkens, and darkens a visible share of it: the creases), and breaks
// the object on a click with an explode animation.
// With MESHBITS_FIGURES=1 the screenshots are also written to docs/figures/web-demo*.png.
import assert from 'node:assert/strict';
import { copyFileSync, mkdirSync, readFileSync } from 'node:fs';
import path from 'node:path';
import { after, before, describe, test } from 'node:test';

import { decodePng, meshbits, missingPrerequisite, openPage, repoDir, ribbedVase, sharedSession, tempDir, webDir, writeGlb } from './helpers.mjs';

const skip = missingPrerequisite() || false;
let tmp, page, nativeFragments;
const errors = [];
const shots = {};
const background = [0x1c, 0x1f, 0x24];  // demo.mjs scene.background

// Screenshot of the page (saved in the temp dir) and the decoded pixels of the 3D view.
async function shot(name) {
  await page.evaluate(() => window.meshbitsDemo.render());
  const file = path.join(tmp.dir, `${name}.png`);
  await page.screenshot({ path: file });
  shots[name] = file;
  const png = decodePng(readFileSync(file));
  const rect = await page.evaluate(() => {
    const r = document.querySelector('#view canvas').getBoundingClientRect();
    return { x: Math.round(r.left), y: Math.round(r.top), w: Math.round(r.width), h: Math.round(r.height) };
  });
  const view = new Uint8Array(rect.w * rect.h * 4);
  for (let y = 0; y < rect.h; ++y)
    view.set(png.rgba.subarray(4 * ((rect.y + y) * png.width + rect.x), 4 * ((rect.y + y) * png.width + rect.x + rect.w)), 4 * y * rect.w);
  return { w: rect.w, h: rect.h, rgba: view };
}

const isBackground = (px, i) => Math.abs(px[i] - background[0]) <= 3 && Math.abs(px[i + 1] - background[1]) <= 3 && Math.abs(px[i + 2] - background[2]) <= 3;
function coverage(img) {
  let n = 0;
  for (let i = 0; i < img.rgba.length; i += 4) if (!isBackground(img.rgba, i)) ++n;
  return n / (img.w * img.h);
}

describe('the demo page', () => {
  before(async () => {
    if (skip) return;
    const sessionReady = sharedSession();  // Chromium starts while the CLI makes the inputs
    tmp = tempDir();
    const f = (s) => path.join(tmp.dir, `vase${s}.glb`);
    writeGlb(f(''), ribbedVase(96, 64));
    meshbits('encode-ao', f(''), '-o', f('_ao'), '--rays', '256', '-q');
    meshbits('encode-fracture', f('_ao'), path.join(webDir, 'test/browser/ribbed_vase.recipe.json'), '-o', f('_demo'), '-q');
    meshbits('embed', f('_demo'), '--text', 'AO and a six-piece fracture, carried in the vertex positions.', '--name', 'about', '-o', f('_all'), '-q');
    nativeFragments = JSON.parse(meshbits('fracture', f('_all'), '-o', f('_fragments'), '--json', '-q')).fragments.length;
    const session = await sessionReady;
    session.mount('/inputs-demo/', tmp.dir);
    page = await openPage(session.browser, 'about:blank', errors);
    await page.setViewport({ width: 1000, height: 620 });
    await page.goto(`${session.server.url}demo/?src=/inputs-demo/vase_all.glb`, { waitUntil: 'load' });
    await page.waitForFunction(() => window.meshbitsDemo && ['ready', 'error'].includes(window.meshbitsDemo.state.status), { timeout: 20000 });
  });

  after(async () => {
    if (page) await page.close();
    if (tmp) tmp.remove();
  });

  test('the demo loads the GLB from ?src= and lists its records', { skip }, async () => {
    const state = await page.evaluate(() => ({ status: window.meshbitsDemo.state.status, error: window.meshbitsDemo.state.error }));
    assert.deepEqual(state, { status: 'ready', error: null });
    const rows = await page.$$eval('#records tbody tr', (trs) => trs.map((tr) => [...tr.children].map((td) => td.textContent)));
    const records = rows.filter((r) => r.length === 3).map((r) => [r[0], r[1]]).sort();
    assert.deepEqual(records, [['about', 'text'], ['ao', 'ao'], ['fracture', 'fracture']]);
    assert.ok(rows.some((r) => r.length === 1 && r[0].startsWith('AO and a six-piece fracture')), 'the text record is shown');
    assert.deepEqual(errors, []);
  });

  test('screenshots: the object covers a sensible share of the view, and AO darkens its creases', { skip }, async () => {
    await page.evaluate(() => window.meshbitsDemo.setAO(true));
    const on = await shot('web-demo');
    await page.evaluate(() => window.meshbitsDemo.setAO(false));
    const off = await shot('web-demo-ao-off');
    await page.evaluate(() => window.meshbitsDemo.setAO(true));
    const c = coverage(on);
    assert.ok(c > 0.08 && c < 0.8, `the object covers ${(100 * c).toFixed(1)}% of the view`);
    assert.ok(Math.abs(coverage(off) - c) < 0.002, 'AO changes shading, not the silhouette');
    let object = 0, darker = 0, brighter = 0;
    for (let i = 0; i < on.rgba.length; i += 4) {
      if (isBackground(off.rgba, i)) continue;
      ++object;
      const d = (off.rgba[i] + off.rgba[i + 1] + off.rgba[i + 2] - on.rgba[i] - on.rgba[i + 1] - on.rgba[i + 2]) / 3;
      if (d >= 10) ++darker;
      if (d <= -3) ++brighter;
    }
    assert.ok(darker / object > 0.03, `AO darkens ${(100 * darker / object).toFixed(1)}% of the object's pixels by >= 10 levels`);
    assert.ok(brighter / object < 0.002, `AO brightens ${brighter} pixels (it may only darken)`);
    assert.ok(darker / object < 0.9, 'AO is not uniform darkening');
  });

  test('a click on the object breaks it into the fracture record\'s fragments, which fly apart', { skip }, async () => {
    const before = await shot('web-demo-before-break');
    const rect = await page.evaluate(() => {
      const r = document.querySelector('#view canvas').getBoundingClientRect();
      return { x: r.left + r.width / 2, y: r.top + r.height / 2 };
    });
    await page.mouse.click(rect.x, rect.y);
    await page.waitForFunction(() => window.meshbitsDemo.state.fragments || window.meshbitsDemo.state.error, { timeout: 30000 });
    const result = await page.evaluate(() => ({
      fragments: window.meshbitsDemo.state.fragments ? window.meshbitsDemo.state.fragments.children.length : 0,
      error: window.meshbitsDemo.state.error,
      visible: window.meshbitsDemo.state.meshes.some((m) => m.visible),
    }));
    assert.deepEqual(result, { fragments: nativeFragments, error: null, visible: false });
    await page.waitForFunction(() => window.meshbitsDemo.state.fragments.children.every((f) => f.position.length() > 0), { timeout: 10000 });
    await new Promise((ok) => setTimeout(ok, 1000));  // the 0.9 s animation ends
    const broken = await shot('web-demo-broken');
    const cb = coverage(broken), c0 = coverage(before);
    assert.ok(cb > 0.5 * c0, `fragments are drawn (${(100 * cb).toFixed(1)}% of the view)`);
    let changed = 0;
    for (let i = 0; i < broken.rgba.length; i += 4) if (isBackground(before.rgba, i) !== isBackground(broken.rgba, i)) ++changed;
    assert.ok(changed / (broken.w * broken.h) > 0.01, 'the silhouette changed: the fragments moved apart');
    assert.deepEqual(errors, []);
    if (process.env.MESHBITS_FIGURES === '1') {
      mkdirSync(path.join(repoDir, 'docs/figures'), { recursive: true });
      for (const name of ['web-demo', 'web-demo-ao-off', 'web-demo-broken']) copyFileSync(shots[name], path.join(repoDir, 'docs/figures', `${name}.png`));
    }
  });

  test('a GLB chosen with the file picker replaces the object (AO only: nothing to break)', { skip }, async () => {
    const input = await page.$('#file');
    await input.uploadFile(path.join(tmp.dir, 'vase_ao.glb'));
    await page.waitForFunction(() => window.meshbitsDemo.state.status !== 'loading' && !window.meshbitsDemo.state.fragments, { timeout: 20000 });
    const got = await page.evaluate(() => ({
      status: window.meshbitsDemo.state.status,
      records: window.meshbitsDemo.state.records.map((r) => r.name),
      breakDisabled: document.getElementById('break').disabled,
      text: document.getElementById('status').textContent,
    }));
    assert.deepEqual(got, { status: 'ready', records: ['ao'], breakDisabled: true, text: 'vase_ao.glb: 1 record(s), AO applied.' });
    assert.deepEqual(errors, []);
  });
});
