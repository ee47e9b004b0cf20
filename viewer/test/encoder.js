// A small BSV1 encoder (docs/viewer-format.md) for the tests and the dev sample.
import { MAGIC, VERSION } from '../src/format.js';

const DTYPE_OF = new Map([
  [Float32Array, 'float32'],
  [Uint32Array, 'uint32'],
  [Uint8Array, 'uint8'],
  [Float64Array, 'float64'],
]);

/**
 * Encodes a manifest and typed arrays to a BSV1 blob (Uint8Array).
 * `buffers`: [{array, shape}] in order; their manifest entries are made here,
 * each at the next multiple of 4 bytes (8 for float64) (plus `gap` extra bytes before each, to
 * test offsets). `patch(entry, i)` may spoil an entry after it is made.
 */
export function encode(manifest, buffers, { gap = 0, patch, version = VERSION, magic = MAGIC } = {}) {
  let offset = 0;
  const at = [];
  const entries = buffers.map(({ array, shape }, i) => {
    offset += gap;
    const align = Math.max(4, array.BYTES_PER_ELEMENT);
    offset = Math.ceil(offset / align) * align;
    const entry = { offset, length: array.byteLength, dtype: DTYPE_OF.get(array.constructor), shape: shape ?? [array.length] };
    at.push(offset);
    offset += array.byteLength;
    if (patch) patch(entry, i);
    return entry;
  });
  const bodyLength = Math.ceil(offset / 4) * 4;
  const json = new TextEncoder().encode(JSON.stringify({ ...manifest, buffers: entries }));
  const J = Math.ceil(json.length / 4) * 4;
  const out = new Uint8Array(12 + J + bodyLength);
  out.set(magic, 0);
  const dv = new DataView(out.buffer);
  dv.setUint32(4, version, true);
  dv.setUint32(8, J, true);
  out.fill(0x20, 12, 12 + J);
  out.set(json, 12);
  buffers.forEach(({ array }, i) => {
    out.set(new Uint8Array(array.buffer, array.byteOffset, array.byteLength), 12 + J + at[i]);
  });
  return out;
}

/** Base64 of bytes (node). */
export function toBase64(u8) {
  return Buffer.from(u8.buffer, u8.byteOffset, u8.byteLength).toString('base64');
}
