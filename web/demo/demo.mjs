// The meshbits demo page (web/demo/index.html): load a GLB, show the AO its positions carry, list
// its records, and break it on click with the fracture record's cutters (manifold-3d booleans).
// Tests drive it through window.meshbitsDemo (web/test/browser/demo.test.mjs).
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import ManifoldModule from 'manifold-3d';
import { load } from 'meshbits';
import { applyMeshbits, explodeFragments, fractureMesh, setMeshbitsAO } from 'meshbits-three';

const view = document.getElementById('view');
const statusBox = document.getElementById('status');
const aoBox = document.getElementById('ao');
const breakButton = document.getElementById('break');
const resetButton = document.getElementById('reset');
const recordsBody = document.querySelector('#records tbody');

const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(1);
view.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x1c1f24);
const camera = new THREE.PerspectiveCamera(35, 1, 0.01, 1000);
const controls = new OrbitControls(camera, renderer.domElement);
controls.enableDamping = false;
scene.add(new THREE.HemisphereLight(0xffffff, 0x404850, 1.4));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
sun.position.set(2, 3, 4);
scene.add(sun);

const state = { status: 'loading', gltf: null, meshes: [], records: [], fragments: null, error: null, frames: 0 };
let explodeAnimation = null;

function resize() {
  const w = view.clientWidth, h = view.clientHeight;
  renderer.setSize(w, h, false);
  camera.aspect = w / Math.max(1, h);
  camera.updateProjectionMatrix();
}
new ResizeObserver(resize).observe(view);
resize();

function render(now = performance.now()) {
  if (explodeAnimation) {
    const t = Math.min(1, (now - explodeAnimation.start) / explodeAnimation.duration);
    const eased = 1 - (1 - t) ** 3;
    explodeFragments(explodeAnimation.group, eased * explodeAnimation.distance);
    if (t >= 1) explodeAnimation = null;
  }
  controls.update();
  renderer.render(scene, camera);
  state.frames++;
}
renderer.setAnimationLoop(render);

function setStatus(text, error = false) {
  statusBox.textContent = text;
  statusBox.classList.toggle('error', error);
}

const wasm = fetch(new URL('../dist/meshbits.wasm', import.meta.url)).then((r) => {
  if (!r.ok) throw new Error(`meshbits.wasm: HTTP ${r.status} (run scripts/build_wasm.sh)`);
  return r.arrayBuffer();
});
const meshbitsReady = wasm.then((bytes) => load({ wasmBinary: new Uint8Array(bytes) }));
let manifoldReady = null;  // loaded on first break
function manifold() {
  if (!manifoldReady)
    manifoldReady = ManifoldModule().then((m) => {
      m.setup();
      return m;
    });
  return manifoldReady;
}

function frame(object) {
  const box = new THREE.Box3().setFromObject(object);
  const sphere = box.getBoundingSphere(new THREE.Sphere());
  const r = sphere.radius || 1;
  const d = (r / Math.sin(THREE.MathUtils.degToRad(camera.fov / 2))) * 1.2;
  camera.position.copy(sphere.center).add(new THREE.Vector3(0.55, 0.45, 1).normalize().multiplyScalar(d));
  camera.near = d / 100;
  camera.far = d * 10;
  camera.updateProjectionMatrix();
  controls.target.copy(sphere.center);
  controls.update();
}

function showRecords(records, texts) {
  recordsBody.replaceChildren();
  for (const r of records) {
    const tr = document.createElement('tr');
    for (const [text, cls] of [[r.name, ''], [r.type, ''], [String(r.size), 'size']]) {
      const td = document.createElement('td');
      td.textContent = text;
      if (cls) td.className = cls;
      tr.appendChild(td);
    }
    recordsBody.appendChild(tr);
    if (texts.has(r.name)) {
      const row = document.createElement('tr');
      const td = document.createElement('td');
      td.colSpan = 3;
      const pre = document.createElement('pre');
      pre.textContent = texts.get(r.name);
      td.appendChild(pre);
      row.appendChild(td);
      recordsBody.appendChild(row);
    }
  }
}

function clearScene() {
  explodeAnimation = null;
  if (state.fragments) {
    state.fragments.removeFromParent();
    state.fragments.traverse((o) => o.geometry && o.geometry.dispose());
  }
  if (state.gltf) state.gltf.scene.removeFromParent();
  Object.assign(state, { gltf: null, meshes: [], records: [], fragments: null, error: null });
}

// Loads a GLB from a URL or an ArrayBuffer.
async function open(source, label) {
  state.status = 'loading';
  setStatus(`Loading ${label}…`);
  breakButton.disabled = resetButton.disabled = true;
  try {
    const mb = await meshbitsReady;
    const loader = new GLTFLoader();
    const gltf = typeof source === 'string' ? await loader.loadAsync(source) : await loader.parseAsync(source, '');
    clearScene();
    const found = await applyMeshbits(gltf, { meshbits: mb, aoEnabled: aoBox.checked });
    state.gltf = gltf;
    state.meshes = found.meshes;
    state.records = found.records;
    scene.add(gltf.scene);
    frame(gltf.scene);
    const texts = new Map();
    if (found.found) {
      const p = mb.locate(found.meshes[0].userData.meshbits.source.positions);
      try {
        for (const r of found.records) if (r.type === 'text') texts.set(r.name, p.text(r.name));
      } finally {
        p.free();
      }
    }
    showRecords(found.records, texts);
    const canBreak = found.meshes.some((m) => m.userData.meshbits.fractureRecords.length > 0);
    breakButton.disabled = !canBreak;
    const ao = found.meshes.some((m) => m.userData.meshbits.ao);
    setStatus(!found.found ? `${label}: no meshbits payload.`
      : `${label}: ${found.records.length} record(s)${ao ? ', AO applied' : ''}${canBreak ? '; click the object to break it' : ''}.`);
    state.status = 'ready';
  } catch (e) {
    state.status = 'error';
    state.error = String(e && e.message ? e.message : e);
    setStatus(`${label}: ${state.error}`, true);
  }
}

// Breaks the first mesh with a fracture record; explodes the fragments over `duration` ms.
async function breakObject({ duration = 900 } = {}) {
  const mesh = state.meshes.find((m) => m.userData.meshbits.fractureRecords.length > 0);
  if (!mesh || state.fragments) return null;
  breakButton.disabled = true;
  setStatus('Breaking…');
  try {
    const [mb, mf] = await Promise.all([meshbitsReady, manifold()]);
    const t0 = performance.now();
    const group = fractureMesh(mesh, { meshbits: mb, manifold: mf });
    const ms = performance.now() - t0;
    mesh.parent.add(group);
    mesh.visible = false;
    state.fragments = group;
    const size = new THREE.Box3().setFromObject(mesh).getSize(new THREE.Vector3()).length();
    explodeAnimation = { group, start: performance.now(), duration, distance: 0.18 * size };
    if (duration === 0) render();
    resetButton.disabled = false;
    setStatus(`${group.children.length} fragments in ${ms.toFixed(0)} ms (record '${group.userData.meshbits.record}').`);
    return { fragments: group.children.length, ms };
  } catch (e) {
    state.error = String(e && e.message ? e.message : e);
    setStatus(`Break failed: ${state.error}`, true);
    breakButton.disabled = false;
    return null;
  }
}

function reassemble() {
  if (!state.fragments) return;
  explodeAnimation = null;
  state.fragments.removeFromParent();
  state.fragments = null;
  for (const m of state.meshes) m.visible = true;
  breakButton.disabled = false;
  resetButton.disabled = true;
}

aoBox.addEventListener('change', () => {
  if (state.gltf) setMeshbitsAO(state.gltf.scene, aoBox.checked);
  if (state.fragments) setMeshbitsAO(state.fragments, aoBox.checked);
});
breakButton.addEventListener('click', () => breakObject());
resetButton.addEventListener('click', reassemble);
document.getElementById('file').addEventListener('change', async (e) => {
  const f = e.target.files[0];
  if (f) open(await f.arrayBuffer(), f.name);
});

// Click (not drag) on the object breaks it.
const raycaster = new THREE.Raycaster();
let down = null;
renderer.domElement.addEventListener('pointerdown', (e) => { down = [e.clientX, e.clientY]; });
renderer.domElement.addEventListener('pointerup', (e) => {
  if (!down || Math.hypot(e.clientX - down[0], e.clientY - down[1]) > 4) return;
  down = null;
  const rect = renderer.domElement.getBoundingClientRect();
  const ndc = new THREE.Vector2(((e.clientX - rect.left) / rect.width) * 2 - 1, -((e.clientY - rect.top) / rect.height) * 2 + 1);
  raycaster.setFromCamera(ndc, camera);
  if (state.meshes.length && raycaster.intersectObjects(state.meshes, false).length) breakObject();
});

for (const type of ['dragenter', 'dragover']) view.addEventListener(type, (e) => { e.preventDefault(); view.classList.add('dragging'); });
view.addEventListener('dragleave', () => view.classList.remove('dragging'));
view.addEventListener('drop', async (e) => {
  e.preventDefault();
  view.classList.remove('dragging');
  const f = e.dataTransfer.files[0];
  if (f) open(await f.arrayBuffer(), f.name);
});

window.meshbitsDemo = {
  state,
  open,
  breakObject,
  reassemble,
  setAO(on) {
    aoBox.checked = on;
    aoBox.dispatchEvent(new Event('change'));
    render();
  },
  render: () => render(),
};

const src = new URLSearchParams(location.search).get('src');
if (src) open(src, src.split('/').pop());
else {
  state.status = 'idle';
  setStatus('Choose or drop a GLB that carries a meshbits payload.');
}
