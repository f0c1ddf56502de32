// In headless Chromium: fractureMesh() (cutters decoded by the meshbits WebAssembly module,
// booleans by manifold-3d) on every example recipe (data/recipes/*.json on data/meshes, encoded
// with `meshbits encode-fracture`) gives closed fragments whose volumes add up to the mesh's, as
// many as the native `meshbits fracture` (CGAL) gives; and every vertex attribute of a textured,
// tangent-mapped, vertex-coloured cube comes through as docs/web.md says.
import assert from 'node:assert/strict';
import { readdirSync, readFileSync, writeFileSync } from 'node:fs';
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

const pad4 = (n) => (n + 3) & ~3;

// A GLB of one mesh of `primitives` ([{ positions, triangles, attributes, material }], POSITION
// float32 as given, u32 indices, `attributes` { NAME: { type: 'VEC2'|..., componentType,
// normalized, data: TypedArray } }), one node, `materials` (names: white PBR materials).
function writeAttributedGlb(file, { primitives, materials }) {
  const parts = [], meshPrimitives = [];
  for (const { positions, triangles, attributes, material } of primitives) {
    const n = positions.length / 3;
    const min = [0, 1, 2].map((k) => Math.min(...positions.filter((_, i) => i % 3 === k)));
    const max = [0, 1, 2].map((k) => Math.max(...positions.filter((_, i) => i % 3 === k)));
    const primitive = { attributes: { POSITION: parts.length }, indices: parts.length + 1, material };
    parts.push({ data: positions, accessor: { componentType: 5126, count: n, type: 'VEC3', min, max }, target: 34962 });
    parts.push({ data: Uint32Array.from(triangles), accessor: { componentType: 5125, count: triangles.length, type: 'SCALAR' }, target: 34963 });
    for (const [name, a] of Object.entries(attributes)) {
      primitive.attributes[name] = parts.length;
      parts.push({ data: a.data, accessor: { componentType: a.componentType, normalized: a.normalized || undefined, count: n, type: a.type }, target: 34962 });
    }
    meshPrimitives.push(primitive);
  }
  const bufferViews = [], accessors = [];
  let at = 0;
  for (const [i, part] of parts.entries()) {
    bufferViews.push({ buffer: 0, byteOffset: at, byteLength: part.data.byteLength, target: part.target });
    accessors.push({ bufferView: i, ...part.accessor });
    at = pad4(at + part.data.byteLength);
  }
  const bin = Buffer.alloc(at);
  for (const [i, part] of parts.entries()) Buffer.from(part.data.buffer, part.data.byteOffset, part.data.byteLength).copy(bin, bufferViews[i].byteOffset);
  const json = {
    asset: { version: '2.0', generator: 'meshbits web tests' },
    scene: 0,
    scenes: [{ nodes: [0] }],
    nodes: [{ mesh: 0, name: 'object' }],
    meshes: [{ name: 'object', primitives: meshPrimitives }],
    materials: materials.map((name) => ({ name, pbrMetallicRoughness: { baseColorFactor: [1, 1, 1, 1], metallicFactor: 0, roughnessFactor: 0.7 } })),
    buffers: [{ byteLength: bin.length }],
    bufferViews,
    accessors,
  };
  let text = JSON.stringify(json);
  text += ' '.repeat(pad4(text.length) - text.length);
  const header = Buffer.alloc(12);
  header.writeUInt32LE(0x46546c67, 0);
  header.writeUInt32LE(2, 4);
  header.writeUInt32LE(12 + 8 + text.length + 8 + bin.length, 8);
  const chunk = (len, type) => { const b = Buffer.alloc(8); b.writeUInt32LE(len, 0); b.writeUInt32LE(type, 4); return b; };
  writeFileSync(file, Buffer.concat([header, chunk(text.length, 0x4e4f534a), Buffer.from(text), chunk(bin.length, 0x004e4942), bin]));
}

// The attributes of the split cube below, at a point p of its face f (0 +x, 1 -x, 2 +y, 3 -y,
// 4 +z, 5 -z), each affine in p on a face and different across every edge: the expectation for
// any outside point of a fragment. Face f's in-plane axes (a, b) are the other two, ascending.
// lid: the +-z faces are a primitive of their own with NORMAL, TEXCOORD_0 and a float VEC3 COLOR_0
// only: the others' defaults there (tangent null: any unit perpendicular of the normal, w = +1).
function cubeAttributes(p, f, lid) {
  const axis = f >> 1, sign = f & 1 ? -1 : 1;
  const [a, b] = [0, 1, 2].filter((k) => k !== axis);
  const normal = [0, 0, 0];
  normal[axis] = sign;
  const tangent = [0, 0, 0, sign];  // xyz = e_a + 0.5 p_a e_b: affine, so not unit inside a face
  tangent[a] = 1;
  tangent[b] = 0.5 * p[a];
  const values = {
    normal,
    tangent,
    uv: [p[a] + 3 * f, p[b]],
    uv1: [2 * p[b] - p[a], p[a] + f],
    // COLOR_0 is stored as normalized u8: 120 (c + 1) is an integer at the cube's grid (multiples of
    // 0.25), so the file holds these affine values exactly.
    color: [(120 * (p[0] + 1)) / 255, (120 * (p[1] + 1)) / 255, (120 * (p[2] + 1)) / 255, (120 * (1 - p[1])) / 255],
    weight: p[0] - p[1] + 2 * p[2],
  };
  if (!lid || f < 4) return values;
  return { ...values, tangent: null, uv1: [0, 0], color: [...values.color.slice(0, 3), 1], weight: 0 };
}

// The cube of `mesh` (readObj of data/meshes/cube.obj) with its vertices split per face (every
// edge a seam and a hard edge) and NORMAL, TANGENT (w = -1 on the -x, -y, -z faces), TEXCOORD_0,
// TEXCOORD_1, COLOR_0 (normalized u8 VEC4) and _WEIGHT from cubeAttributes(). lid: the +-z faces
// as a second primitive (material 1) with NORMAL, TEXCOORD_0 and COLOR_0 (float VEC3) only.
function attributedCube(mesh, lid = false) {
  const primitives = [0, 1].map(() => ({ key: new Map(), positions: [], faces: [], triangles: [] }));
  for (let t = 0; t < mesh.triangles.length; t += 3) {
    const P = [0, 1, 2].map((k) => [0, 1, 2].map((d) => mesh.positions[3 * mesh.triangles[t + k] + d]));
    const e1 = P[1].map((x, d) => x - P[0][d]), e2 = P[2].map((x, d) => x - P[0][d]);
    const n = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
    const axis = [0, 1, 2].reduce((m, k) => (Math.abs(n[k]) > Math.abs(n[m]) ? k : m), 0);
    const f = 2 * axis + (n[axis] < 0 ? 1 : 0);
    const q = primitives[lid && f >= 4 ? 1 : 0];
    for (let k = 0; k < 3; ++k) {
      const id = `${mesh.triangles[t + k]}/${f}`;
      if (!q.key.has(id)) { q.key.set(id, q.faces.length); q.faces.push(f); q.positions.push(...P[k]); }
      q.triangles.push(q.key.get(id));
    }
  }
  return {
    materials: lid ? ['surface', 'lid'] : ['surface'],
    primitives: primitives.filter((q) => q.faces.length > 0).map((q, material) => {
      const n = q.faces.length;
      const normal = new Float32Array(3 * n), tangent = new Float32Array(4 * n), uv = new Float32Array(2 * n), uv1 = new Float32Array(2 * n);
      const color = new Uint8Array(4 * n), color3 = new Float32Array(3 * n), weight = new Float32Array(n);
      for (let v = 0; v < n; ++v) {
        const a = cubeAttributes(q.positions.slice(3 * v, 3 * v + 3), q.faces[v], false);
        normal.set(a.normal, 3 * v);
        tangent.set(a.tangent, 4 * v);
        uv.set(a.uv, 2 * v);
        uv1.set(a.uv1, 2 * v);
        color.set(a.color.map((c) => Math.round(c * 255)), 4 * v);
        color3.set(a.color.slice(0, 3), 3 * v);
        weight[v] = a.weight;
      }
      const attributes = material === 0 ? {
        NORMAL: { type: 'VEC3', componentType: 5126, data: normal },
        TANGENT: { type: 'VEC4', componentType: 5126, data: tangent },
        TEXCOORD_0: { type: 'VEC2', componentType: 5126, data: uv },
        TEXCOORD_1: { type: 'VEC2', componentType: 5126, data: uv1 },
        COLOR_0: { type: 'VEC4', componentType: 5121, normalized: true, data: color },
        _WEIGHT: { type: 'SCALAR', componentType: 5126, data: weight },
      } : {
        NORMAL: { type: 'VEC3', componentType: 5126, data: normal },
        TEXCOORD_0: { type: 'VEC2', componentType: 5126, data: uv },
        COLOR_0: { type: 'VEC3', componentType: 5126, data: color3 },
      };
      return { positions: Float32Array.from(q.positions), triangles: Uint32Array.from(q.triangles), attributes, material };
    }),
  };
}

// Fractures the attributed cube in the page (through its three.js mesh `meshIndex`) and measures
// every outside corner against cubeAttributes() (passed in as source text) and its material, and
// every cut corner against the documented values.
async function attributedInPage([u, cubeAttributesSource, lid, meshIndex]) {
  const cubeAttributes = (0, eval)(`(${cubeAttributesSource})`);
  const h = await window.harness;
  const gltf = await h.loadGltf(u);
  const found = await h.applyMeshbits(gltf, { meshbits: h.meshbits });
  const group = h.fractureMesh(found.meshes[meshIndex], { meshbits: h.meshbits, manifold: h.manifold });
  const r = {
    fragments: group.children.length, names: group.userData.meshbits.attributes, attributeSets: [],
    meshes: found.meshes.length, outsideCorners: 0, edgeCorners: 0, worst: {}, tangentW: 0, badW: 0, lidCorners: 0, wrongMaterial: 0, materials: [],
    cutCorners: 0, cutColorNotWhite: 0, cutUv1NotUv: 0, cutWeightNotZero: 0, cutTangentLength: 0, cutTangentNormal: 0, cutBadW: 0,
    crackFaces: 0, crackTangentVsGradient: 0, crackHandedness: 0,
  };
  const worse = (k, x) => { r.worst[k] = Math.max(r.worst[k] || 0, x); };
  for (const f of group.children) {
    const g = f.geometry;
    r.attributeSets.push(Object.keys(g.attributes).sort().join(' '));
    const A = (n) => g.getAttribute(n);
    const pos = A('position'), nor = A('normal'), tan = A('tangent'), uv = A('uv'), uv1 = A('uv1'), col = A('color'), wt = A('_weight');
    const P = (i) => [pos.getX(i), pos.getY(i), pos.getZ(i)];
    const cutGroup = g.groups[g.groups.length - 1], outside = cutGroup.start;
    r.materials.push(f.material.map((m) => m.name).join(' '));
    if (cutGroup.materialIndex !== f.material.length - 1) ++r.wrongMaterial;
    const materialAt = (c) => f.material[g.groups.find((q) => c >= q.start && c < q.start + q.count).materialIndex].name;
    for (let c = 0; c < pos.count; c += 3) {
      const Q = [P(c), P(c + 1), P(c + 2)];
      const e1 = Q[1].map((x, d) => x - Q[0][d]), e2 = Q[2].map((x, d) => x - Q[0][d]);
      const n = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
      const area2 = Math.hypot(...n);
      if (c < outside) {
        const axis = [0, 1, 2].reduce((m, k) => (Math.abs(n[k]) > Math.abs(n[m]) ? k : m), 0);
        const face = 2 * axis + (n[axis] < 0 ? 1 : 0);
        if (materialAt(c) !== (lid && face >= 4 ? 'lid' : 'surface')) ++r.wrongMaterial;
        for (let k = 0; k < 3; ++k) {
          const i = c + k, p = Q[k], want = cubeAttributes(p, face, lid);
          ++r.outsideCorners;
          if (p.filter((x) => Math.abs(Math.abs(x) - 1) < 1e-6).length >= 2) ++r.edgeCorners;  // on a seam
          worse('normal', Math.max(...want.normal.map((x, d) => Math.abs(nor.getComponent(i, d) - x))));
          if (want.tangent) {
            const tl = Math.hypot(want.tangent[0], want.tangent[1], want.tangent[2]);
            worse('tangent', Math.max(...[0, 1, 2].map((d) => Math.abs(tan.getComponent(i, d) - want.tangent[d] / tl))));
          } else {  // a default: unit, perpendicular to the normal
            ++r.lidCorners;
            const t = [tan.getX(i), tan.getY(i), tan.getZ(i)];
            worse('tangent', Math.max(Math.abs(Math.hypot(...t) - 1), Math.abs(t[0] * want.normal[0] + t[1] * want.normal[1] + t[2] * want.normal[2])));
          }
          if (tan.getW(i) !== (want.tangent ? want.tangent[3] : 1)) ++r.badW;
          if (tan.getW(i) === -1) ++r.tangentW;
          worse('uv', Math.max(Math.abs(uv.getX(i) - want.uv[0]), Math.abs(uv.getY(i) - want.uv[1])));
          worse('uv1', Math.max(Math.abs(uv1.getX(i) - want.uv1[0]), Math.abs(uv1.getY(i) - want.uv1[1])));
          worse('color', Math.max(...want.color.map((x, d) => Math.abs(col.getComponent(i, d) - x))));
          worse('weight', Math.abs(wt.getX(i) - want.weight));
        }
        continue;
      }
      for (let k = 0; k < 3; ++k) {
        const i = c + k;
        ++r.cutCorners;
        if (![0, 1, 2, 3].every((d) => col.getComponent(i, d) === 1)) ++r.cutColorNotWhite;
        if (uv1.getX(i) !== uv.getX(i) || uv1.getY(i) !== uv.getY(i)) ++r.cutUv1NotUv;
        if (wt.getX(i) !== 0) ++r.cutWeightNotZero;
        const t = [tan.getX(i), tan.getY(i), tan.getZ(i)], nn = [nor.getX(i), nor.getY(i), nor.getZ(i)];
        r.cutTangentLength = Math.max(r.cutTangentLength, Math.abs(Math.hypot(...t) - 1));
        r.cutTangentNormal = Math.max(r.cutTangentNormal, Math.abs(t[0] * nn[0] + t[1] * nn[1] + t[2] * nn[2]));
        if (Math.abs(tan.getW(i)) !== 1) ++r.cutBadW;
      }
      // A crack face (|n| within 8 degrees of an axis: the two flat cracks) big enough for its
      // float32 UVs to give the gradients of u and v in its plane to ~1e-6: the tangent must be
      // the direction of increasing u, and (n x t) w must point along increasing v.
      const un = n.map((x) => x / area2);
      if (!(area2 > 2e-4) || Math.max(...un.map(Math.abs)) < 0.99) continue;
      ++r.crackFaces;
      const grad = (get) => {  // gradient in the face's plane of the corner values get(i)
        const d1 = get(c + 1) - get(c), d2 = get(c + 2) - get(c);
        const a11 = e1.reduce((s, x) => s + x * x, 0), a12 = e1.reduce((s, x, d) => s + x * e2[d], 0), a22 = e2.reduce((s, x) => s + x * x, 0);
        const det = a11 * a22 - a12 * a12, x = (d1 * a22 - d2 * a12) / det, y = (d2 * a11 - d1 * a12) / det;
        return e1.map((e, d) => x * e + y * e2[d]);
      };
      const gu = grad((i) => uv.getX(i)), gv = grad((i) => uv.getY(i));
      for (let k = 0; k < 3; ++k) {
        const i = c + k, nn = [nor.getX(i), nor.getY(i), nor.getZ(i)], t = [tan.getX(i), tan.getY(i), tan.getZ(i)];
        const dn = gu[0] * nn[0] + gu[1] * nn[1] + gu[2] * nn[2];
        const q = gu.map((x, d) => x - dn * nn[d]), ql = Math.hypot(...q);
        r.crackTangentVsGradient = Math.max(r.crackTangentVsGradient, Math.max(...q.map((x, d) => Math.abs(x / ql - t[d]))));
        const b = [nn[1] * t[2] - nn[2] * t[1], nn[2] * t[0] - nn[0] * t[2], nn[0] * t[1] - nn[1] * t[0]];
        if (tan.getW(i) * (b[0] * gv[0] + b[1] * gv[1] + b[2] * gv[2]) <= 0) ++r.crackHandedness;
      }
    }
  }
  r.attributeSets = [...new Set(r.attributeSets)];
  r.materials = [...new Set(r.materials)];
  return r;
}

// A mesh (readObj) with smooth normals, a tangent perpendicular to each ((0, 1, 0) x n, w = +1)
// and TEXCOORD_0 = (x, y), for writeAttributedGlb().
function tangentMesh(mesh) {
  const n = mesh.positions.length / 3, normal = new Float32Array(3 * n), tangent = new Float32Array(4 * n), uv = new Float32Array(2 * n);
  for (let t = 0; t < mesh.triangles.length; t += 3) {
    const [a, b, c] = [0, 1, 2].map((k) => mesh.triangles[t + k]);
    const e1 = [0, 1, 2].map((k) => mesh.positions[3 * b + k] - mesh.positions[3 * a + k]);
    const e2 = [0, 1, 2].map((k) => mesh.positions[3 * c + k] - mesh.positions[3 * a + k]);
    const cr = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
    for (const v of [a, b, c]) for (let k = 0; k < 3; ++k) normal[3 * v + k] += cr[k];
  }
  for (let v = 0; v < n; ++v) {
    const N = [0, 1, 2].map((k) => normal[3 * v + k]), l = Math.hypot(...N) || 1;
    normal.set(N.map((x) => x / l), 3 * v);
    const T = [N[2], 0, -N[0]], tl = Math.hypot(...T);
    tangent.set(tl > 1e-6 ? [T[0] / tl, 0, T[2] / tl, 1] : [1, 0, 0, 1], 4 * v);
    uv.set([mesh.positions[3 * v], mesh.positions[3 * v + 1]], 2 * v);
  }
  return {
    materials: ['surface'],
    primitives: [{
      positions: mesh.positions, triangles: mesh.triangles, material: 0, attributes: {
        NORMAL: { type: 'VEC3', componentType: 5126, data: normal },
        TANGENT: { type: 'VEC4', componentType: 5126, data: tangent },
        TEXCOORD_0: { type: 'VEC2', componentType: 5126, data: uv },
      },
    }],
  };
}

// Fractures the GLB in the page and compares every cut corner's tangent with the direction of
// increasing u of its face's interior UVs (the gradient of u over the face, made perpendicular to
// the corner's normal), on faces big enough for float32 UVs to give that gradient to ~1e-5, and
// checks (n x t) w against the gradient of v. Returns the worst, 99th percentile and median angle
// (radians) and counts; outside corners: tangents not unit, the set of w values.
async function cutTangentsInPage(u) {
  const h = await window.harness;
  const gltf = await h.loadGltf(u);
  const found = await h.applyMeshbits(gltf, { meshbits: h.meshbits });
  const group = h.fractureMesh(found.meshes[0], { meshbits: h.meshbits, manifold: h.manifold });
  const r = { fragments: group.children.length, faces: 0, checked: 0, worstAngle: 0, angles: [], handedness: 0, notUnit: 0, notPerpendicular: 0, outsideNotUnit: 0, outsideW: new Set() };
  for (const f of group.children) {
    const g = f.geometry, pos = g.getAttribute('position'), nor = g.getAttribute('normal'), tan = g.getAttribute('tangent'), uv = g.getAttribute('uv');
    const cut = g.groups[g.groups.length - 1];
    const V = (a, i) => [a.getX(i), a.getY(i), a.getZ(i)];
    const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    for (let i = 0; i < cut.start; ++i) {
      if (Math.abs(Math.hypot(...V(tan, i)) - 1) > 1e-5) ++r.outsideNotUnit;
      r.outsideW.add(tan.getW(i));
    }
    for (let c = cut.start; c < cut.start + cut.count; c += 3) {
      ++r.faces;
      const P = [V(pos, c), V(pos, c + 1), V(pos, c + 2)];
      const e1 = P[1].map((x, d) => x - P[0][d]), e2 = P[2].map((x, d) => x - P[0][d]);
      for (let k = 0; k < 3; ++k) {
        const t = V(tan, c + k), n = V(nor, c + k);
        if (Math.abs(Math.hypot(...t) - 1) > 1e-5) ++r.notUnit;
        if (Math.abs(dot(t, n)) > 1e-5) ++r.notPerpendicular;
      }
      const a11 = dot(e1, e1), a12 = dot(e1, e2), a22 = dot(e2, e2), det = a11 * a22 - a12 * a12;
      const side = Math.sqrt(Math.max(a11, a22));
      if (!(Math.sqrt(det) > 1e-3 * side * side && side > 0.02)) continue;  // not a sliver, not tiny
      const grad = (get) => {
        const d1 = get(c + 1) - get(c), d2 = get(c + 2) - get(c);
        const x = (d1 * a22 - d2 * a12) / det, y = (d2 * a11 - d1 * a12) / det;
        return e1.map((e, d) => x * e + y * e2[d]);
      };
      const gu = grad((i) => uv.getX(i)), gv = grad((i) => uv.getY(i));
      ++r.checked;
      for (let k = 0; k < 3; ++k) {
        const t = V(tan, c + k), n = V(nor, c + k);
        const q = gu.map((x, d) => x - dot(gu, n) * n[d]), ql = Math.hypot(...q);
        const angle = Math.acos(Math.min(1, dot(q, t) / ql));
        r.worstAngle = Math.max(r.worstAngle, angle);
        r.angles.push(angle);
        const b = [n[1] * t[2] - n[2] * t[1], n[2] * t[0] - n[0] * t[2], n[0] * t[1] - n[1] * t[0]];
        if (tan.getW(c + k) * dot(b, gv) <= 0) ++r.handedness;
      }
    }
  }
  r.angles.sort((a, b) => a - b);
  r.p99 = r.angles[Math.floor(0.99 * r.angles.length)];
  r.median = r.angles[r.angles.length >> 1];
  delete r.angles;
  r.outsideW = [...r.outsideW].sort();
  return r;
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
    { // Every kind of vertex attribute, seams and hard edges at every cube edge (attributedCube()).
      const recipe = path.join(recipeDir, 'cube_crack_flat.json');
      const mesh = readObj(path.resolve(recipeDir, JSON.parse(readFileSync(recipe, 'utf8')).mesh));
      // Cut-face tangents of a cylinder and a noise volume (the interior mappings other than a plane).
      const sphereRecipe = path.join(recipeDir, 'sphere_cylinder.json');
      const sphere = readObj(path.resolve(recipeDir, JSON.parse(readFileSync(sphereRecipe, 'utf8')).mesh));
      writeAttributedGlb(path.join(tmp.dir, 'tangent_sphere_plain.glb'), tangentMesh(sphere));
      meshbits('encode-fracture', path.join(tmp.dir, 'tangent_sphere_plain.glb'), sphereRecipe, '-o', path.join(tmp.dir, 'tangent_sphere_cylinder.glb'), '-q');
      writeAttributedGlb(path.join(tmp.dir, 'attributed_rock_plain.glb'), attributedCube(mesh));
      meshbits('encode-fracture', path.join(tmp.dir, 'attributed_rock_plain.glb'), path.join(recipeDir, 'rock_volume.json'), '-o', path.join(tmp.dir, 'attributed_rock.glb'), '-q');
      for (const lid of [false, true]) {  // one primitive; the +-z faces a second one
        const plain = path.join(tmp.dir, `attributed${lid ? '_lid' : ''}_plain.glb`);
        writeAttributedGlb(plain, attributedCube(mesh, lid));
        meshbits('encode-fracture', plain, recipe, '-o', path.join(tmp.dir, `attributed${lid ? '_lid' : ''}.glb`), '-q');
      }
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
      const attributeSets = new Set(group.children.map((f) => Object.keys(f.geometry.attributes).sort().join(' ')));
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
      return { fragments: group.children.length, attributeSets: [...attributeSets], worstOutside, sheetFaces, worstSheet, missing, nonFinite, ms: group.userData.meshbits.ms };
    }, '/inputs-fracture/textured.glb');
    assert.deepEqual(errors, []);
    assert.equal(got.fragments, 4);
    assert.equal(got.missing, 0, 'every fragment has a uv attribute');
    assert.deepEqual(got.attributeSets, ['meshbitsAO normal position uv'], 'the mesh\'s attributes, no more (no tangent or colour made up)');
    assert.equal(got.nonFinite, 0);
    assert.ok(got.worstOutside <= 1e-5, `outside UVs differ from (x, y) by up to ${got.worstOutside}`);
    assert.ok(got.sheetFaces > 0, 'cut faces on the crack checked');
    assert.ok(got.worstSheet <= 1e-5, `cut-face edges differ in UV and space by up to ${got.worstSheet}`);
    assert.ok(got.ms.uv >= 0 && got.ms.uv <= got.ms.build);
  });

  test('every vertex attribute comes through: outside faces interpolated (seams split, unit vectors renormalised), cut faces documented', { skip }, async () => {
    const r = await page.evaluate(attributedInPage, ['/inputs-fracture/attributed.glb', cubeAttributes.toString(), false, 0]);
    assert.deepEqual(errors, []);
    assert.equal(r.fragments, 4);
    assert.deepEqual(r.materials, ['surface interior']);
    assert.equal(r.wrongMaterial, 0);
    assert.deepEqual(r.names, ['normal', 'tangent', 'uv', 'uv1', 'color', '_weight'], 'carried attributes in property order');
    assert.deepEqual(r.attributeSets, ['_weight color meshbitsAO normal position tangent uv uv1'], 'every fragment has every attribute');
    // Outside faces: each corner has its own face's affine values at its position (at the 600+
    // corners on cube edges the neighbouring face's differ: the seam stays split).
    assert.ok(r.outsideCorners > 1000 && r.edgeCorners > 100, `${r.outsideCorners} outside corners, ${r.edgeCorners} on seams`);
    for (const [k, worst] of Object.entries(r.worst)) assert.ok(worst <= 1e-5, `outside ${k} differs from the mesh's by up to ${worst}`);
    assert.equal(Object.keys(r.worst).length, 6);
    assert.equal(r.badW, 0, 'outside tangent w is the face\'s handedness');
    assert.ok(r.tangentW > 0, 'some outside corners have w = -1');
    // Cut faces: colour white, every uv set the interior mapping, custom attributes 0, tangents
    // unit, in the normal's plane and along increasing u with (n x t) w along increasing v.
    assert.ok(r.cutCorners > 1000);
    assert.equal(r.cutColorNotWhite, 0, 'cut-face colour (1, 1, 1, 1)');
    assert.equal(r.cutUv1NotUv, 0, 'uv1 on cut faces is the interior mapping of uv');
    assert.equal(r.cutWeightNotZero, 0, '_weight on cut faces is 0');
    assert.ok(r.cutTangentLength <= 1e-5, `cut-face tangent length off 1 by ${r.cutTangentLength}`);
    assert.ok(r.cutTangentNormal <= 1e-5, `cut-face tangent . normal up to ${r.cutTangentNormal}`);
    assert.equal(r.cutBadW, 0, 'cut-face tangent w = +-1');
    assert.ok(r.crackFaces > 100, `${r.crackFaces} crack faces checked against their UV gradients`);
    assert.ok(r.crackTangentVsGradient <= 1e-4, `crack tangents differ from the direction of increasing u by up to ${r.crackTangentVsGradient}`);
    assert.equal(r.crackHandedness, 0, 'tangent w gives the direction of increasing v');
  });

  for (const meshIndex of [0, 1])
    test(`a file of two primitives (fractured through its mesh ${meshIndex}): each outside face has its own primitive's attributes, defaults where it has none, and its material`, { skip }, async () => {
      const r = await page.evaluate(attributedInPage, ['/inputs-fracture/attributed_lid.glb', cubeAttributes.toString(), true, meshIndex]);
      assert.deepEqual(errors, []);
      assert.equal(r.meshes, 2);
      assert.equal(r.fragments, 4);
      assert.deepEqual(r.names, ['normal', 'tangent', 'uv', 'uv1', 'color', '_weight'], 'the union of the primitives\' attributes');
      assert.deepEqual(r.materials, [meshIndex === 0 ? 'surface lid interior' : 'lid surface interior'], 'this mesh\'s material first, then the other primitive\'s, then the interior');
      assert.equal(r.wrongMaterial, 0, 'every outside face has its primitive\'s material');
      assert.ok(r.lidCorners > 100 && r.outsideCorners - r.lidCorners > 100, `${r.lidCorners} of ${r.outsideCorners} outside corners on the lid primitive`);
      // The lid primitive has no TANGENT, TEXCOORD_1, _WEIGHT, and a VEC3 colour: there the
      // defaults (a unit tangent perpendicular to the normal, w = +1; (0, 0); 0; alpha 1).
      for (const [k, worst] of Object.entries(r.worst)) assert.ok(worst <= 1e-5, `outside ${k} differs from the expected by up to ${worst}`);
      assert.equal(r.badW, 0);
      assert.equal(r.cutColorNotWhite + r.cutUv1NotUv + r.cutWeightNotZero + r.cutBadW + r.crackHandedness, 0);
      assert.ok(r.cutTangentLength <= 1e-5 && r.cutTangentNormal <= 1e-5 && r.crackTangentVsGradient <= 1e-4);
    });

  test('cut-face tangents follow the interior mapping of a cylinder and of a volume', { skip }, async () => {
    const cyl = await page.evaluate(cutTangentsInPage, '/inputs-fracture/tangent_sphere_cylinder.glb');
    const vol = await page.evaluate(cutTangentsInPage, '/inputs-fracture/attributed_rock.glb');
    assert.deepEqual(errors, []);
    for (const r of [cyl, vol]) {
      assert.equal(r.fragments, 2);
      assert.ok(r.checked > 1000, `${r.checked} of ${r.faces} cut faces checked`);
      assert.equal(r.notUnit + r.notPerpendicular + r.outsideNotUnit, 0, 'unit tangents perpendicular to their normals');
    }
    assert.deepEqual(cyl.outsideW, [1]);
    assert.deepEqual(vol.outsideW, [-1, 1]);
    // The cylinder's (angle x radius, t): the tangent is the face's direction of increasing u
    // (measured: worst 0.034 rad, 99% within 5e-4) and w gives increasing v everywhere.
    assert.ok(cyl.worstAngle <= 0.05 && cyl.p99 <= 2e-3, `cylinder: tangent vs increasing u up to ${cyl.worstAngle} rad (99%: ${cyl.p99})`);
    assert.equal(cyl.handedness, 0);
    // The volume's box projection: the native tangent is the projection axis made perpendicular to
    // the corner's smooth normal, which on the lumpy surface leaves the face's own gradient of u by
    // up to 0.76 rad (median 0.03, 99% within 0.32; w against the face's v on 6 of 70k corners):
    // docs/web.md, "Attributes". Checked: it is the u direction, not v or anything else.
    assert.ok(vol.median <= 0.06 && vol.p99 <= 0.45, `volume: tangent vs increasing u, median ${vol.median} rad, 99% ${vol.p99}`);
    assert.ok(vol.handedness <= 20, `volume: ${vol.handedness} corners with w against the face's v`);
  });

  test('skinned or morphed meshes are refused unless restPose: true', { skip }, async () => {
    const got = await page.evaluate(async (u) => {
      const h = await window.harness;
      const gltf = await h.loadGltf(u);
      const mesh = (await h.applyMeshbits(gltf, { meshbits: h.meshbits })).meshes[0];
      mesh.geometry.morphAttributes.position = [mesh.geometry.attributes.position.clone()];
      let message = null;
      try {
        h.fractureMesh(mesh, { meshbits: h.meshbits, manifold: h.manifold });
      } catch (e) {
        message = e.message;
      }
      const group = h.fractureMesh(mesh, { meshbits: h.meshbits, manifold: h.manifold, restPose: true });
      return { message, fragments: group.children.length, morphs: group.children.filter((f) => Object.keys(f.geometry.morphAttributes).length > 0).length };
    }, '/inputs-fracture/textured.glb');
    assert.deepEqual(errors, []);
    assert.match(got.message || '', /has morph targets: the fracture cuts the rest pose.*restPose: true/);
    assert.equal(got.fragments, 4);
    assert.equal(got.morphs, 0, 'rest-pose fragments carry no morph targets');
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
