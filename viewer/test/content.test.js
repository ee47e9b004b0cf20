// The three.js side without a browser: Content builds objects, cuts, caps, disposes.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { Vector2 } from 'three';
import { decodeSync } from '../src/format.js';
import { Content } from '../src/content.js';
import { NO_CUT } from '../src/segments.js';
import { encode } from './encoder.js';

function cubeScene({ ring = false, axes = false } = {}) {
  const n = 5;
  const s = Float32Array.from({ length: n }, (_, k) => k / (n - 1));
  const pos = new Float32Array(n * n * n * 3);
  const val = new Float32Array(n * n * n);
  let g = 0;
  for (const u of s) for (const v of s) for (const w of s) {
    const p = ring ? [Math.cos(2 * Math.PI * u) * (2 + w), Math.sin(2 * Math.PI * u) * (2 + w), v] : [u, v, w];
    pos.set(p, 3 * g);
    val[g++] = u + v + w;
  }
  // the face w = 1 as a mesh with params, and one segment with params
  const fpos = [];
  const fpar = [];
  for (const u of s) for (const v of s) { fpos.push(u, v, 1); fpar.push(u, v, 1); }
  const idx = [];
  for (let i = 0; i + 1 < n; i++) for (let j = 0; j + 1 < n; j++) {
    const a = i * n + j;
    idx.push(a, a + n, a + n + 1, a, a + n + 1, a + 1);
  }
  const lut = new Uint8Array(768).map((_, k) => Math.floor(k / 3));
  const buffers = [
    { array: pos, shape: [n ** 3, 3] }, { array: s }, { array: s }, { array: s }, { array: val },
    { array: new Float32Array(fpos), shape: [n * n, 3] }, { array: new Float32Array(fpar), shape: [n * n, 3] },
    { array: new Uint32Array(idx), shape: [idx.length / 3, 3] }, { array: lut, shape: [256, 3] },
    { array: new Float32Array([0, 0, 1, 1, 1, 1]), shape: [2, 3] }, { array: new Float32Array([0, 0, 1, 1, 1, 1]), shape: [2, 3] },
    { array: new Float32Array([0.5, 0.5, 0.5]), shape: [1, 3] },
  ];
  const manifest = {
    scene: { view_point: [1.3, -2.4, 2], boxed: true, axes, bounds: [[0, 0, 0], [1, 1, 1]] },
    fields: [{ name: 'sum', range: [0, 3], lut: 8 }],
    items: [
      {
        name: 'cube', type: 'solid', opacity: 0.5,
        parts: [
          { kind: 'mesh', positions: 5, params: 6, indices: 7, color: [1, 0, 0], opacity: 0.5 },
          { kind: 'lines', positions: 9, params: 10, color: [0, 0, 1], width: 2 },
        ],
        volume: { shape: [n, n, n], positions: 0, samples: [1, 2, 3], field: 0, values: 4, color: [0, 1, 0] },
      },
      { name: 'dot', type: 'points', opacity: 1, parts: [{ kind: 'points', positions: 11, color: [0, 0, 0], size: 5 }] },
    ],
  };
  return decodeSync(encode(manifest, buffers));
}

const ctx = () => ({ resolution: new Vector2(100, 100), pixelRatio: 1 });

test('content: items, parts, box, fields', () => {
  const c = new Content(cubeScene(), ctx());
  assert.equal(c.items.length, 2);
  assert.equal(c.items[0].parts.length, 2);
  assert.ok(c.box, 'boxed');
  assert.deepEqual(c.items[0].ranges, [[0, 1], [0, 1], [0, 1]]);
  assert.deepEqual(c.items[0].cuts, [1, 1, 1]);
  assert.deepEqual(c.fieldsShown(), [0], 'the volume shows the field on its caps');
  assert.equal(c.pickables().length, 1);
  assert.ok(c.items[0].parts[0].object.geometry.getAttribute('bsolidParam'));
  assert.ok(c.items[0].parts[1].object.geometry.getAttribute('instanceParamStart'));
  assert.equal(c.items[0].parts[0].material.transparent, true, 'opacity 0.5');
  assert.equal(c.items[0].parts[0].material.depthWrite, false);
  c.dispose();
});

test('content: cuts set the uniform and make caps clipped by the other cuts', () => {
  const c = new Content(cubeScene(), ctx());
  const item = c.items[0];
  c.setCut(0, 0, 0.5);
  assert.deepEqual(item.cut.value.toArray(), [0.5, NO_CUT, NO_CUT]);
  assert.ok(item.caps[0] && !item.caps[1] && !item.caps[2]);
  const cap = item.caps[0].objects[0];
  const p = cap.geometry.getAttribute('position');
  assert.equal(p.count, 25);
  for (let k = 0; k < p.count; k++) assert.equal(p.getX(k), 0.5);
  c.setCut(0, 2, 0.25);
  assert.deepEqual(item.caps[0].uniform.value.toArray(), [NO_CUT, NO_CUT, 0.25], 'the u cap is cut by w');
  assert.deepEqual(item.caps[2].uniform.value.toArray(), [0.5, NO_CUT, NO_CUT]);
  assert.equal(c.pickables().length, 3);
  c.setCut(0, 0, 1);
  assert.equal(item.caps[0], null, 'at the upper end: no cut, no cap');
  assert.equal(item.cut.value.x, NO_CUT);
  c.setCut(0, 2, -5);
  assert.equal(item.cuts[2], 0, 'clamped to the range');
  assert.throws(() => c.setCut(1, 0, 0.5), /has no volume/);
  assert.throws(() => c.setCut(7, 0, 0.5), /no item 7/);
  c.dispose();
});

test('content: opacity relative to the item\'s initial opacity, visibility', () => {
  const c = new Content(cubeScene(), ctx());
  c.setOpacity(0, 1);
  assert.equal(c.items[0].parts[0].material.opacity, 1, 'part 0.5 * slider 1 / initial 0.5');
  assert.equal(c.items[0].parts[1].material.opacity, 1, 'lines: 1 * 1 / 0.5, clamped');
  assert.equal(c.items[0].parts[0].material.transparent, false);
  c.setOpacity(0, 0.25);
  assert.equal(c.items[0].parts[0].material.opacity, 0.25);
  assert.equal(c.items[0].parts[1].material.opacity, 0.5);
  c.setVisible(0, false);
  assert.equal(c.items[0].group.visible, false);
  assert.deepEqual(c.fieldsShown(), []);
  assert.equal(c.pickables().length, 0);
  c.dispose();
});

test('content: a closed direction gets a second cap at the seam', () => {
  const c = new Content(cubeScene({ ring: true }), ctx());
  assert.deepEqual(c.items[0].volume.closed, [true, false, false]);
  c.setCut(0, 0, 0.5);
  assert.equal(c.items[0].caps[0].objects.length, 2);
  c.setCut(0, 1, 0.5);
  assert.equal(c.items[0].caps[1].objects.length, 1);
  c.dispose();
});

test('content: the axes of Scene(axes=True), three edges and their labels', () => {
  const plain = new Content(cubeScene(), ctx());
  assert.equal(plain.axes, undefined);
  assert.deepEqual(plain.axisLabels, []);
  const c = new Content(cubeScene({ axes: true }), ctx());
  assert.ok(c.axes && c.group.children.includes(c.axes));
  assert.equal(c.axes.geometry.getAttribute('position').count, 6, 'three segments');
  assert.equal(c.axisLabels.filter((l) => l.kind === 'tick').length, 15);
  assert.deepEqual(c.axisLabels.filter((l) => l.kind === 'name').map((l) => l.text), ['x', 'y', 'z']);
  c.dispose();
});
