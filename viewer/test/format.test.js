import { test } from 'node:test';
import assert from 'node:assert/strict';
import { gzipSync } from 'node:zlib';
import { decode, decodeSync } from '../src/format.js';
import { encode } from './encoder.js';

const scene = { view_point: [1.3, -2.4, 2], boxed: true, bounds: [[0, 0, 0], [1, 1, 1]] };

function sample() {
  const positions = new Float32Array([0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0.5]);
  const indices = new Uint32Array([0, 1, 2, 1, 3, 2]);
  const lut = new Uint8Array(768).map((_, k) => k % 256);
  const values = new Float32Array([0, 0.25, 0.5, 1]);
  const manifest = {
    scene,
    fields: [{ name: 'det J', range: [0, 1], lut: 2 }],
    items: [{ name: 'sheet', type: 'surface', opacity: 1, parts: [{ kind: 'mesh', positions: 0, indices: 1, color: [1, 0, 0], opacity: 1, field: 0, values: 3 }] }],
  };
  const buffers = [
    { array: positions, shape: [4, 3] },
    { array: indices, shape: [2, 3] },
    { array: lut, shape: [256, 3] },
    { array: values, shape: [4] },
  ];
  return { manifest, buffers };
}

test('round trip: every dtype, shapes and offsets, views without copies', () => {
  const { manifest, buffers } = sample();
  for (const gap of [0, 1, 8]) {
    const blob = encode(manifest, buffers, { gap });
    const { manifest: m, arrays } = decodeSync(blob);
    assert.deepEqual(m.items, manifest.items);
    assert.equal(arrays.length, buffers.length);
    buffers.forEach(({ array, shape }, i) => {
      assert.equal(arrays[i].constructor, array.constructor);
      assert.deepEqual(Array.from(arrays[i]), Array.from(array));
      assert.deepEqual(m.buffers[i].shape, shape);
      assert.equal(arrays[i].buffer, blob.buffer, 'a view of the blob, not a copy');
    });
  }
});

test('accepts ArrayBuffer, Uint8Array and DataView', () => {
  const { manifest, buffers } = sample();
  const blob = encode(manifest, buffers);
  for (const input of [blob.buffer, blob, new DataView(blob.buffer)]) {
    assert.deepEqual(Array.from(decodeSync(input).arrays[3]), [0, 0.25, 0.5, 1]);
  }
});

test('an unaligned input is copied, not refused', () => {
  const { manifest, buffers } = sample();
  const blob = encode(manifest, buffers);
  const shifted = new Uint8Array(blob.length + 1);
  shifted.set(blob, 1);
  const { arrays } = decodeSync(shifted.subarray(1));
  assert.deepEqual(Array.from(arrays[0]), Array.from(buffers[0].array));
  assert.deepEqual(Array.from(arrays[1]), [0, 1, 2, 1, 3, 2]);
});

test('empty buffers and a scene without items', () => {
  const blob = encode({ scene, items: [] }, [{ array: new Float32Array(0), shape: [0, 3] }]);
  const { arrays } = decodeSync(blob);
  assert.equal(arrays[0].length, 0);
});

test('gzip input', async () => {
  const { manifest, buffers } = sample();
  const blob = encode(manifest, buffers);
  const { arrays } = await decode(gzipSync(blob));
  assert.deepEqual(Array.from(arrays[1]), [0, 1, 2, 1, 3, 2]);
  const plain = await decode(blob);
  assert.deepEqual(Array.from(plain.arrays[3]), [0, 0.25, 0.5, 1]);
  assert.throws(() => decodeSync(gzipSync(blob)), /gzip-compressed: use decode/);
  const broken = gzipSync(blob).subarray(0, 30);
  await assert.rejects(decode(broken), /BSV1: gzip inflate failed/);
});

function refuses(pattern, spoil) {
  const { manifest, buffers } = sample();
  const blob = spoil(manifest, buffers);
  assert.throws(() => decodeSync(blob), (e) => e instanceof Error && pattern.test(e.message), String(pattern));
}

test('refusals: container', () => {
  refuses(/truncated header/, () => new Uint8Array([0x42, 0x53, 0x56]));
  refuses(/bad magic/, (m, b) => encode(m, b, { magic: [0x42, 0x53, 0x56, 0x32] }));
  refuses(/unsupported format version 2/, (m, b) => encode(m, b, { version: 2 }));
  refuses(/truncated manifest/, (m, b) => encode(m, b).subarray(0, 40));
  refuses(/not a multiple of 4/, (m, b) => {
    const blob = encode(m, b);
    new DataView(blob.buffer).setUint32(8, 41, true);
    return blob;
  });
  refuses(/not valid UTF-8 JSON/, (m, b) => {
    const blob = encode(m, b);
    blob[12] = 0x7b; blob[13] = 0x7b; // "{{"
    return blob;
  });
  refuses(/not valid UTF-8 JSON/, (m, b) => {
    const blob = encode(m, b);
    blob[14] = 0xff;
    return blob;
  });
  refuses(/not a JSON object/, () => encodeRawManifest('[1, 2]'));
  refuses(/no "buffers" list/, () => encodeRawManifest('{"items": []}'));
});

function encodeRawManifest(text) {
  const json = new TextEncoder().encode(text);
  const J = Math.ceil(json.length / 4) * 4;
  const out = new Uint8Array(12 + J).fill(0x20);
  out.set([0x42, 0x53, 0x56, 0x31]);
  new DataView(out.buffer).setUint32(4, 1, true);
  new DataView(out.buffer).setUint32(8, J, true);
  out.set(json, 12);
  return out;
}

test('refusals: buffers', () => {
  const spoilBuffer = (i, change) => (m, b) => encode(m, b, { patch: (e, k) => k === i && change(e) });
  refuses(/buffers\[1\]: offset 2 is not a multiple of 4/, spoilBuffer(1, (e) => { e.offset = 2; }));
  refuses(/buffers\[3\]: bytes .* lie beyond the body/, spoilBuffer(3, (e) => { e.offset += 8; }));
  refuses(/beyond the body/, (m, b) => encode(m, b).subarray(0, encode(m, b).length - 4));
  refuses(/shape \[4,2\] of float32 needs 32 bytes, length is 48/, spoilBuffer(0, (e) => { e.shape = [4, 2]; }));
  refuses(/unknown dtype "float16"/, spoilBuffer(0, (e) => { e.dtype = 'float16'; }));
  refuses(/unknown dtype "toString"/, spoilBuffer(0, (e) => { e.dtype = 'toString'; }));
  refuses(/offset -4 is not a non-negative integer/, spoilBuffer(0, (e) => { e.offset = -4; }));
  refuses(/length "48" is not a non-negative integer/, spoilBuffer(0, (e) => { e.length = '48'; }));
  refuses(/shape .* is not a list/, spoilBuffer(0, (e) => { e.shape = 12; }));
});

test('refusals: references from the parts', () => {
  const spoilPart = (change) => (m, b) => { change(m.items[0].parts[0], m); return encode(m, b); };
  refuses(/positions: buffer 9 does not exist/, spoilPart((p) => { p.positions = 9; }));
  refuses(/indices: buffer 0 is float32, expected uint32/, spoilPart((p) => { p.indices = 0; }));
  refuses(/values: buffer 0 has shape \[4,3\], expected \[4\]/, spoilPart((p) => { p.values = 0; }));
  refuses(/field 3 does not exist/, spoilPart((p) => { p.field = 3; }));
  refuses(/unknown part kind "blob"/, spoilPart((p) => { p.kind = 'blob'; }));
  refuses(/index 7 is out of range \(4 vertices\)/, (m, b) => { b[1] = { array: new Uint32Array([0, 1, 7, 1, 3, 2]), shape: [2, 3] }; return encode(m, b); });
  refuses(/lut: buffer 3 is float32, expected uint8/, (m, b) => { m.fields[0].lut = 3; return encode(m, b); });
});

// ---- float64 and the editable item ("edit", docs/edit-protocol.md) --------

function editSample({ shape = [2, 2, 2] } = {}) {
  const { manifest, buffers } = sample();
  const total = shape[0] * shape[1] * shape[2];
  const points = Float64Array.from({ length: total * 3 }, (_, k) => k / 3 + 1e-12 * k);
  const weights = new Float64Array(total).fill(1);
  buffers.push({ array: points, shape: [total, 3] }, { array: weights, shape: [total] });
  manifest.edit = { item: 0, shape, points: 4, weights: 5, rational: false, degree: [1, 1, 1], domain: [[0, 1], [0, 1], [0, 1]] };
  return { manifest, buffers };
}

test('float64 buffers: 8-byte offsets, exact values, aligned or copied', () => {
  const { manifest, buffers } = editSample();
  for (const gap of [0, 1, 4]) {
    const blob = encode(manifest, buffers, { gap });
    const { manifest: m, arrays } = decodeSync(blob);
    assert.equal(m.buffers[4].offset % 8, 0);
    assert.equal(arrays[4].constructor, Float64Array);
    assert.deepEqual(Array.from(arrays[4]), Array.from(buffers[4].array), 'bit for bit');
    assert.deepEqual(m.edit.shape, [2, 2, 2]);
    // the same blob behind a 4-byte prefix (a WebSocket frame's seq): float64 at a 4 mod 8 address is copied
    const framed = new Uint8Array(blob.length + 4);
    framed.set(blob, 4);
    const again = decodeSync(framed.subarray(4));
    assert.deepEqual(Array.from(again.arrays[4]), Array.from(buffers[4].array));
    assert.deepEqual(Array.from(again.arrays[0]), Array.from(buffers[0].array));
  }
});

test('refusals: float64 alignment and the "edit" entry', () => {
  const base = () => editSample();
  const fails = (pattern, spoil) => {
    const { manifest, buffers } = base();
    assert.throws(() => decodeSync(spoil(manifest, buffers)), pattern);
  };
  fails(/buffers\[4\]: offset \d+ is not a multiple of 8/, (m, b) => encode(m, b, { patch: (e, k) => { if (k === 4) e.offset += 4; } }));
  fails(/edit: item 3 does not exist/, (m, b) => { m.edit.item = 3; return encode(m, b); });
  fails(/edit: shape \[2,2\] is not three/, (m, b) => { m.edit.shape = [2, 2]; return encode(m, b); });
  fails(/edit.points: buffer 4 has shape \[8,3\], expected \[27,3\]/, (m, b) => { m.edit.shape = [3, 3, 3]; return encode(m, b); });
  fails(/edit.points: buffer 0 is float32, expected float64/, (m, b) => { m.edit.points = 0; return encode(m, b); });
  fails(/edit.weights: buffer 9 does not exist/, (m, b) => { m.edit.weights = 9; return encode(m, b); });
  fails(/edit.weights\[2\] = 0 is not a finite positive/, (m, b) => { b[5].array[2] = 0; return encode(m, b); });
  fails(/edit.points: coordinate 5 is not finite/, (m, b) => { b[4].array[5] = NaN; return encode(m, b); });
  fails(/edit: degree/, (m, b) => { m.edit.degree = [1, 1]; return encode(m, b); });
  fails(/edit: domain/, (m, b) => { m.edit.domain = [[0, 1], [1, 0], [0, 1]]; return encode(m, b); });
  fails(/edit is not an object/, (m, b) => { m.edit = [1]; return encode(m, b); });
});
