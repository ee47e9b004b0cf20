import { test } from 'node:test';
import assert from 'node:assert/strict';
import { bracket, capMesh } from '../src/cap.js';
import { lutColor, mapValues, normalize, srgbToLinear, formatNumber } from '../src/colormap.js';
import { placeCamera, fitFov, viewDirection, boxGeometry } from '../src/camera.js';
import { axisTicks, boxEdges, formatTick, paramsVec3, cutVector, NO_CUT } from '../src/segments.js';

// A curved solid on a (4, 3, 5) grid: x = (2 + w cos 2pi v) cos u, ... plus a bend in u.
function volume() {
  const shape = [4, 3, 5];
  const samples = [new Float32Array([0, 0.2, 0.5, 1]), new Float32Array([0, 0.5, 1]), new Float32Array([0, 0.25, 0.5, 0.75, 1])];
  const positions = new Float32Array(60 * 3);
  const values = new Float32Array(60);
  let n = 0;
  for (const u of samples[0]) for (const v of samples[1]) for (const w of samples[2]) {
    positions.set([u + 0.1 * v * v, v + 0.3 * u * u, w + 0.2 * u * v], 3 * n);
    values[n] = u * 10 + v + w * w;
    n++;
  }
  return { shape, samples, positions, values };
}

function slice(vol, d, i) {
  const [nu, nv, nw] = vol.shape;
  const pts = [];
  const vals = [];
  for (let a = 0; a < nu; a++) for (let b = 0; b < nv; b++) for (let c = 0; c < nw; c++) {
    if ([a, b, c][d] !== i) continue;
    const g = (a * nv + b) * nw + c;
    pts.push(...vol.positions.subarray(3 * g, 3 * g + 3));
    vals.push(vol.values[g]);
  }
  return { pts, vals };
}

test('bracket', () => {
  const s = new Float32Array([0, 0.2, 0.5, 1]);
  assert.deepEqual(bracket(s, 0), { i: 0, t: 0 });
  assert.deepEqual(bracket(s, -1), { i: 0, t: 0 });
  assert.deepEqual(bracket(s, 1), { i: 2, t: 1 });
  assert.deepEqual(bracket(s, 2), { i: 2, t: 1 });
  assert.equal(bracket(s, 0.5).i, 2);
  assert.equal(bracket(s, 0.5).t, 0);
  const { i, t } = bracket(s, 0.35);
  assert.equal(i, 1);
  assert.ok(Math.abs(t - 0.5) < 1e-6);
});

test('a cap at a sample value equals that slice exactly', () => {
  const vol = volume();
  for (let d = 0; d < 3; d++) {
    for (let i = 0; i < vol.shape[d]; i++) {
      const cap = capMesh(vol, d, vol.samples[d][i]);
      const { pts, vals } = slice(vol, d, i);
      assert.deepEqual(Array.from(cap.positions), pts, `d=${d} i=${i}`);
      assert.deepEqual(Array.from(cap.values), vals);
      for (let n = 0; n < cap.params.length / 3; n++) assert.equal(cap.params[3 * n + d], vol.samples[d][i]);
    }
  }
});

test('a cap halfway between two slices is their mean', () => {
  const vol = volume();
  for (let d = 0; d < 3; d++) {
    const s = vol.samples[d];
    const c = (s[1] + s[2]) / 2;
    const cap = capMesh(vol, d, c);
    const A = slice(vol, d, 1);
    const B = slice(vol, d, 2);
    A.pts.forEach((p, k) => assert.ok(Math.abs(cap.positions[k] - (p + B.pts[k]) / 2) < 1e-6));
    A.vals.forEach((v, k) => assert.ok(Math.abs(cap.values[k] - (v + B.vals[k]) / 2) < 1e-5));
  }
});

test('cap: params, shape, unit normals pointing to +d, winding along the normals', () => {
  const vol = volume();
  const cap = capMesh(vol, 0, 0.35);
  assert.deepEqual(cap.shape, [3, 5]);
  assert.equal(cap.positions.length, 15 * 3);
  assert.equal(cap.indices.length, 2 * 4 * 6);
  for (let k = 0; k < 5; k++) {
    // vertex (j, k) = j * 5 + k has params (0.35, v_j, w_k)
    const n = 2 * 5 + k;
    assert.ok(Math.abs(cap.params[3 * n] - 0.35) < 1e-7);
    assert.equal(cap.params[3 * n + 1], 1);
    assert.equal(cap.params[3 * n + 2], vol.samples[2][k]);
  }
  for (let n = 0; n < 15; n++) {
    const v = cap.normals.subarray(3 * n, 3 * n + 3);
    assert.ok(Math.abs(Math.hypot(...v) - 1) < 1e-6);
    assert.ok(v[0] > 0.5, 'roughly +x, the grid\'s +u direction');
  }
  for (let q = 0; q < cap.indices.length; q += 3) {
    const [a, b, c] = cap.indices.subarray(q, q + 3);
    const p = (i) => cap.positions.subarray(3 * i, 3 * i + 3);
    const e1 = p(b).map((x, k) => x - p(a)[k]);
    const e2 = p(c).map((x, k) => x - p(a)[k]);
    const face = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
    const nrm = cap.normals.subarray(3 * a, 3 * a + 3);
    assert.ok(face[0] * nrm[0] + face[1] * nrm[1] + face[2] * nrm[2] > 0);
  }
});

test('cap: a mirrored grid flips normals and winding; a collapsed row gets a usable normal', () => {
  const vol = volume();
  const mirrored = { ...vol, positions: vol.positions.map((x, k) => (k % 3 === 0 ? -x : x)) };
  const cap = capMesh(mirrored, 0, 0.35);
  for (let n = 0; n < 15; n++) assert.ok(cap.normals[3 * n] < -0.5);
  const collapsed = { ...vol, positions: vol.positions.slice() };
  // w = 0 row of every u, v collapses to one point per u (an axis)
  for (let u = 0; u < 4; u++) for (let v = 0; v < 3; v++) collapsed.positions.set([u, 0, 0], 3 * ((u * 3 + v) * 5));
  const c2 = capMesh(collapsed, 0, 0.5);
  for (let n = 0; n < c2.normals.length / 3; n++) {
    assert.ok(Math.abs(Math.hypot(...c2.normals.subarray(3 * n, 3 * n + 3)) - 1) < 1e-6);
  }
});

test('cap without values; a single-slice direction', () => {
  const vol = { ...volume(), values: undefined };
  assert.equal(capMesh(vol, 1, 0.3).values, null);
  const flat = { shape: [1, 2, 2], samples: [new Float32Array([0]), new Float32Array([0, 1]), new Float32Array([0, 1])], positions: new Float32Array([0, 0, 0, 0, 0, 1, 0, 1, 0, 0, 1, 1]) };
  const cap = capMesh(flat, 0, 0);
  assert.deepEqual(Array.from(cap.positions), Array.from(flat.positions));
});

test('colour mapping through a lut', () => {
  const lut = new Uint8Array(768);
  for (let k = 0; k < 256; k++) lut.set([k, 255 - k, 0], 3 * k);
  assert.deepEqual(lutColor(lut, 0), [0, 1, 0]);
  assert.deepEqual(lutColor(lut, 1), [1, 0, 0]);
  assert.ok(Math.abs(lutColor(lut, 0.5)[0] - 0.5) < 1e-9);
  assert.equal(normalize(5, [0, 10]), 0.5);
  assert.equal(normalize(-5, [0, 10]), 0);
  assert.equal(normalize(50, [0, 10]), 1);
  assert.equal(normalize(3, [2, 2]), 0.5);
  const srgb = mapValues(new Float32Array([0, 10, 5, NaN]), lut, [0, 10], { linear: false });
  assert.deepEqual(Array.from(srgb.subarray(0, 6)), [0, 1, 0, 1, 0, 0]);
  assert.deepEqual(Array.from(srgb.subarray(9, 12)), [0, 1, 0], 'NaN at the low end');
  const lin = mapValues(new Float32Array([5]), lut, [0, 10]);
  assert.ok(Math.abs(lin[0] - srgbToLinear(0.5)) < 1e-6);
  assert.ok(Math.abs(srgbToLinear(0.5) - 0.21404) < 1e-4);
  assert.equal(formatNumber(0.123456), '0.1235');
  assert.equal(formatNumber(-2), '-2');
  assert.equal(formatNumber(1.5e-6), '1.5e-6');
});

const near = (a, b, eps = 1e-9) => a.every((x, k) => Math.abs(x - b[k]) < eps);

test('camera: ViewPoint in units of the longest side from the centre, z up, fitting the box', () => {
  const bounds = [[0, 0, 0], [2, 1, 1]];
  const cam = placeCamera([1.3, -2.4, 2], bounds);
  assert.ok(near(cam.target, [1, 0.5, 0.5]));
  assert.ok(near(cam.position, [1 + 2.6, 0.5 - 4.8, 0.5 + 4]));
  assert.deepEqual(cam.up, [0, 0, 1]);
  const fov = fitFov(cam, 1);
  assert.ok(fov > 10 && fov < 40, `fov ${fov}`);
  assert.ok(fitFov(cam, 0.5) > fov, 'a narrow window needs a taller view');
  assert.ok(cam.near > 0 && cam.far > 10);
});

test('camera: near the z axis the eye turns so that y is up on screen', () => {
  const bounds = [[-1, -1, -1], [1, 1, 1]];
  const top = placeCamera(viewDirection('+z', [1.3, -2.4, 2]), bounds);
  assert.ok(top.position[1] < 0 && Math.abs(top.position[0]) < 1e-12);
  assert.ok(Math.abs(Math.hypot(...top.position) - 2 * Math.hypot(1.3, -2.4, 2)) < 1e-9);
  const bottom = placeCamera(viewDirection('-z'), bounds);
  assert.ok(bottom.position[1] > 0 && bottom.position[2] < 0);
  const tilted = placeCamera([0.05, 0.05, 3], bounds);
  assert.ok(Math.abs(tilted.position[0]) < 1e-12 && tilted.position[1] < 0);
  const side = placeCamera(viewDirection('-x'), bounds);
  assert.ok(near(side.position, [-2 * Math.hypot(1.3, 2.4, 2), 0, 0]));
  assert.throws(() => viewDirection('+q'), /unknown view/);
});

test('camera: degenerate bounds', () => {
  assert.deepEqual(boxGeometry([[1, 1, 1], [1, 1, 1]]).side, 1);
  assert.deepEqual(boxGeometry(undefined).center, [0, 0, 0]);
  const cam = placeCamera([1, 1, 1], [[1, 1, 1], [1, 1, 1]]);
  assert.ok(cam.position.every(Number.isFinite) && cam.tanX > 0);
});

test('segments: box edges, params as vec3, cut vectors', () => {
  const e = boxEdges([[0, 0, 0], [1, 2, 3]]);
  assert.equal(e.length, 72);
  for (let s = 0; s < 12; s++) {
    const a = e.subarray(6 * s, 6 * s + 3);
    const b = e.subarray(6 * s + 3, 6 * s + 6);
    assert.equal([0, 1, 2].filter((k) => a[k] !== b[k]).length, 1, 'each edge along one axis');
  }
  const p2 = paramsVec3(new Float32Array([0.1, 0.2, 0.3, 0.4]), 2);
  assert.deepEqual(Array.from(p2.subarray(0, 2)), [Math.fround(0.1), Math.fround(0.2)]);
  assert.ok(p2[2] < -1e38);
  const p3 = new Float32Array(6);
  assert.equal(paramsVec3(p3, 3), p3);
  assert.deepEqual(cutVector([0.5, 1, 2], [[0, 1], [0, 1], [0, 2]]), [0.5, NO_CUT, NO_CUT]);
});

test('closed directions: a grid whose first and last slices coincide', async () => {
  const { closedDirections } = await import('../src/cap.js');
  const shape = [5, 4, 3];
  const positions = new Float32Array(60 * 3);
  let n = 0;
  for (let i = 0; i < 5; i++) for (let j = 0; j < 4; j++) for (let k = 0; k < 3; k++) {
    const a = (2 * Math.PI * i) / 4; // u closes: slice 4 = slice 0
    const r = 2 + 0.5 * (k / 2) * Math.cos((2 * Math.PI * j) / 3); // v too
    positions.set([r * Math.cos(a), r * Math.sin(a), 0.5 * (k / 2) * Math.sin((2 * Math.PI * j) / 3)], 3 * n++);
  }
  assert.deepEqual(closedDirections({ shape, positions }), [true, true, false]);
  assert.deepEqual(closedDirections(volume()), [false, false, false]);
});

test('normals: zero and NaN normals repaired from their triangles, good ones kept', async () => {
  const { repairNormals } = await import('../src/normals.js');
  // a fan around the origin in the plane z = 0, counter-clockwise from +z
  const positions = new Float32Array([0, 0, 0, 1, 0, 0, 0, 1, 0, -1, 0, 0]);
  const indices = new Uint32Array([0, 1, 2, 0, 2, 3]);
  const good = new Float32Array([0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1]);
  assert.equal(repairNormals(positions, indices, good), good);
  const bad = new Float32Array([0, 0, 0, 0, 0, 1, NaN, NaN, NaN, 0, 0, 1]);
  const fixed = repairNormals(positions, indices, bad);
  assert.notEqual(fixed, bad);
  assert.deepEqual(Array.from(fixed), [0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1]);
});

test('axis ticks: the stills\' five per axis from the box\'s lower corner, printed as %.3g', () => {
  const { lines, labels } = axisTicks([[-3, -3, -1], [3, 3, 1]]);
  assert.deepEqual(Array.from(lines), [-3, -3, -1, 3, -3, -1, -3, -3, -1, -3, 3, -1, -3, -3, -1, -3, -3, 1]);
  assert.deepEqual(labels.filter((l) => l.kind === 'tick').slice(0, 5).map((l) => l.text), ['-3', '-1.5', '0', '1.5', '3']);
  assert.deepEqual(labels[5], { text: 'x', position: [3, -3, -1], kind: 'name' });
  assert.deepEqual(labels[6].position, [-3, -3, -1]);
  // Python's '%.3g' % t for each
  const cases = [[0, '0'], [1, '1'], [0.125, '0.125'], [2.0 / 3, '0.667'], [123.456, '123'], [1234.5, '1.23e+03'],
    [-0.0001234, '-0.000123'], [1.5e-5, '1.5e-05'], [1e6, '1e+06'], [-2.5e-7, '-2.5e-07'],
    [999.7, '1e+03'], [9.9996e-5, '0.0001'], [0.00099996, '0.001'], [99.96, '100'], [-999.5, '-1e+03']];
  for (const [t, want] of cases) assert.equal(formatTick(t), want, `${t}`);
});
