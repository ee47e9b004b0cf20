// Decoding of the BSV1 binary scene format (docs/viewer-format.md).
// Pure: no DOM, no three.js; node's test runner imports it directly.

export const MAGIC = [0x42, 0x53, 0x56, 0x31]; // "BSV1"
export const VERSION = 1;
const HEADER = 12;

export const DTYPES = {
  float32: Float32Array,
  uint32: Uint32Array,
  uint8: Uint8Array,
  float64: Float64Array, // the exact net of an editable item ("edit")
};

function fail(message) {
  throw new Error(`BSV1: ${message}`);
}

/** The bytes as a Uint8Array view (no copy) of an ArrayBuffer, typed array or DataView. */
export function asBytes(bytes) {
  if (bytes instanceof Uint8Array) return bytes;
  if (bytes instanceof ArrayBuffer) return new Uint8Array(bytes);
  if (ArrayBuffer.isView(bytes)) return new Uint8Array(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  fail(`expected an ArrayBuffer, Uint8Array or DataView, got ${bytes === null ? 'null' : typeof bytes}`);
}

export function isGzip(u8) {
  return u8.length >= 2 && u8[0] === 0x1f && u8[1] === 0x8b;
}

/** Inflates gzip bytes with the standard DecompressionStream (browsers and node >= 18). */
export async function gunzip(u8) {
  if (typeof DecompressionStream === 'undefined') fail('the blob is gzip-compressed but DecompressionStream is unavailable');
  try {
    const stream = new Blob([u8]).stream().pipeThrough(new DecompressionStream('gzip'));
    return new Uint8Array(await new Response(stream).arrayBuffer());
  } catch (e) {
    fail(`gzip inflate failed (${e.message})`);
  }
}

/** Decodes a blob, gzip-compressed or not: Promise<{manifest, arrays}>. */
export async function decode(bytes) {
  let u8 = asBytes(bytes);
  if (isGzip(u8)) u8 = await gunzip(u8);
  return decodeSync(u8);
}

const isCount = (x) => Number.isSafeInteger(x) && x >= 0;

/** Decodes an uncompressed blob: {manifest, arrays}; arrays[i] views manifest.buffers[i]. */
export function decodeSync(bytes) {
  const u8 = asBytes(bytes);
  if (isGzip(u8)) fail('the blob is gzip-compressed: use decode() (async)');
  if (u8.length < HEADER) fail(`truncated header (${u8.length} bytes, need ${HEADER})`);
  for (let i = 0; i < 4; i++) {
    if (u8[i] !== MAGIC[i]) fail('bad magic (the blob does not start with "BSV1")');
  }
  const dv = new DataView(u8.buffer, u8.byteOffset, u8.byteLength);
  const version = dv.getUint32(4, true);
  if (version !== VERSION) fail(`unsupported format version ${version} (this viewer reads version ${VERSION})`);
  const J = dv.getUint32(8, true);
  if (J % 4 !== 0) fail(`manifest length ${J} is not a multiple of 4`);
  if (HEADER + J > u8.length) fail(`truncated manifest (${J} bytes declared, ${u8.length - HEADER} present)`);

  let manifest;
  try {
    const text = new TextDecoder('utf-8', { fatal: true }).decode(u8.subarray(HEADER, HEADER + J));
    manifest = JSON.parse(text);
  } catch (e) {
    fail(`the manifest is not valid UTF-8 JSON (${e.message})`);
  }
  if (manifest === null || typeof manifest !== 'object' || Array.isArray(manifest)) fail('the manifest is not a JSON object');
  if (!Array.isArray(manifest.buffers)) fail('the manifest has no "buffers" list');

  const bodyStart = HEADER + J;
  const bodyLength = u8.length - bodyStart;
  const arrays = manifest.buffers.map((b, i) => {
    const where = `buffers[${i}]`;
    if (b === null || typeof b !== 'object') fail(`${where} is not an object`);
    const Type = Object.hasOwn(DTYPES, b.dtype) ? DTYPES[b.dtype] : undefined;
    if (!Type) fail(`${where}: unknown dtype ${JSON.stringify(b.dtype)} (expected float32, uint32, uint8 or float64)`);
    if (!isCount(b.offset)) fail(`${where}: offset ${JSON.stringify(b.offset)} is not a non-negative integer`);
    if (!isCount(b.length)) fail(`${where}: length ${JSON.stringify(b.length)} is not a non-negative integer`);
    const align = Math.max(4, Type.BYTES_PER_ELEMENT);
    if (b.offset % align !== 0) fail(`${where}: offset ${b.offset} is not a multiple of ${align}`);
    if (b.offset + b.length > bodyLength) {
      fail(`${where}: bytes ${b.offset}..${b.offset + b.length} lie beyond the body (${bodyLength} bytes)`);
    }
    if (!Array.isArray(b.shape) || !b.shape.every(isCount)) fail(`${where}: shape ${JSON.stringify(b.shape)} is not a list of non-negative integers`);
    const count = b.shape.reduce((a, n) => a * n, 1);
    if (count * Type.BYTES_PER_ELEMENT !== b.length) {
      fail(`${where}: shape ${JSON.stringify(b.shape)} of ${b.dtype} needs ${count * Type.BYTES_PER_ELEMENT} bytes, length is ${b.length}`);
    }
    const start = u8.byteOffset + bodyStart + b.offset;
    if (start % Type.BYTES_PER_ELEMENT === 0) return new Type(u8.buffer, start, count);
    // The caller's bytes sit at an unaligned address (or, for float64, the
    // body itself starts at a multiple of 4 only): copy this buffer out.
    return new Type(u8.slice(bodyStart + b.offset, bodyStart + b.offset + b.length).buffer);
  });

  validateScene(manifest, arrays);
  return { manifest, arrays };
}

// ---- the scene's references into the buffers ------------------------------

function checkBuffer(manifest, ref, where, dtype, shape) {
  if (!Number.isInteger(ref) || ref < 0 || ref >= manifest.buffers.length) fail(`${where}: buffer ${JSON.stringify(ref)} does not exist`);
  const b = manifest.buffers[ref];
  if (b.dtype !== dtype) fail(`${where}: buffer ${ref} is ${b.dtype}, expected ${dtype}`);
  if (b.shape.length !== shape.length || shape.some((n, k) => n !== null && n !== b.shape[k])) {
    const want = JSON.stringify(shape).replaceAll('null', '*');
    fail(`${where}: buffer ${ref} has shape ${JSON.stringify(b.shape)}, expected ${want}`);
  }
  return b.shape;
}

function checkField(manifest, f, where) {
  const fields = manifest.fields || [];
  if (!Number.isInteger(f) || f < 0 || f >= fields.length) fail(`${where}: field ${JSON.stringify(f)} does not exist`);
}

/** Checks that every part refers to buffers of the right dtype and shape (throws otherwise). */
export function validateScene(manifest, arrays) {
  if (manifest.scene !== undefined && (manifest.scene === null || typeof manifest.scene !== 'object')) fail('"scene" is not an object');
  const fields = manifest.fields === undefined ? [] : manifest.fields;
  if (!Array.isArray(fields)) fail('"fields" is not a list');
  fields.forEach((f, i) => {
    const where = `fields[${i}]`;
    if (f === null || typeof f !== 'object') fail(`${where} is not an object`);
    const [K] = checkBuffer(manifest, f.lut, `${where}.lut`, 'uint8', [null, 3]);
    if (K < 1) fail(`${where}.lut is empty`);
    if (!Array.isArray(f.range) || f.range.length !== 2 || !f.range.every(Number.isFinite)) fail(`${where}: range is not two numbers`);
  });
  const items = manifest.items === undefined ? [] : manifest.items;
  if (!Array.isArray(items)) fail('"items" is not a list');
  items.forEach((item, i) => {
    const at = `items[${i}]`;
    if (item === null || typeof item !== 'object') fail(`${at} is not an object`);
    if (!Array.isArray(item.parts)) fail(`${at} has no "parts" list`);
    item.parts.forEach((p, j) => {
      const where = `${at}.parts[${j}]`;
      if (p === null || typeof p !== 'object') fail(`${where} is not an object`);
      const [n] = checkBuffer(manifest, p.positions, `${where}.positions`, 'float32', [null, 3]);
      if (p.params !== undefined && p.params !== null) checkBuffer(manifest, p.params, `${where}.params`, 'float32', [n, null]);
      if (p.kind === 'mesh') {
        if (p.normals !== undefined && p.normals !== null) checkBuffer(manifest, p.normals, `${where}.normals`, 'float32', [n, 3]);
        checkBuffer(manifest, p.indices, `${where}.indices`, 'uint32', [null, 3]);
        const idx = arrays[p.indices];
        for (let k = 0; k < idx.length; k++) {
          if (idx[k] >= n) fail(`${where}.indices: index ${idx[k]} is out of range (${n} vertices)`);
        }
        if (p.field !== undefined && p.field !== null) {
          checkField(manifest, p.field, where);
          checkBuffer(manifest, p.values, `${where}.values`, 'float32', [n]);
        }
      } else if (p.kind === 'lines') {
        if (n % 2 !== 0) fail(`${where}: ${n} line end points is not an even number`);
        if (p.colors !== undefined && p.colors !== null) checkBuffer(manifest, p.colors, `${where}.colors`, 'float32', [n, 3]);
      } else if (p.kind !== 'points') {
        fail(`${where}: unknown part kind ${JSON.stringify(p.kind)}`);
      }
    });
    const vol = item.volume;
    if (vol !== undefined && vol !== null) {
      const where = `${at}.volume`;
      if (!Array.isArray(vol.shape) || vol.shape.length !== 3 || !vol.shape.every((k) => Number.isInteger(k) && k >= 1)) {
        fail(`${where}: shape ${JSON.stringify(vol.shape)} is not three positive integers`);
      }
      const total = vol.shape[0] * vol.shape[1] * vol.shape[2];
      checkBuffer(manifest, vol.positions, `${where}.positions`, 'float32', [total, 3]);
      if (!Array.isArray(vol.samples) || vol.samples.length !== 3) fail(`${where}: samples is not three buffers`);
      vol.samples.forEach((s, d) => {
        checkBuffer(manifest, s, `${where}.samples[${d}]`, 'float32', [vol.shape[d]]);
        const a = arrays[s];
        for (let k = 1; k < a.length; k++) {
          if (!(a[k] > a[k - 1])) fail(`${where}.samples[${d}] is not increasing`);
        }
      });
      if (vol.field !== undefined && vol.field !== null) {
        checkField(manifest, vol.field, where);
        checkBuffer(manifest, vol.values, `${where}.values`, 'float32', [total]);
      }
    }
  });
  if (manifest.edit !== undefined && manifest.edit !== null) validateEdit(manifest, arrays, items);
}

/** The editable item (docs/edit-protocol.md): the exact net, float64, C order. */
function validateEdit(manifest, arrays, items) {
  const e = manifest.edit;
  const where = 'edit';
  if (typeof e !== 'object' || Array.isArray(e)) fail(`${where} is not an object`);
  if (!Number.isInteger(e.item) || e.item < 0 || e.item >= items.length) fail(`${where}: item ${JSON.stringify(e.item)} does not exist`);
  if (!Array.isArray(e.shape) || e.shape.length !== 3 || !e.shape.every((k) => Number.isInteger(k) && k >= 1)) {
    fail(`${where}: shape ${JSON.stringify(e.shape)} is not three positive integers`);
  }
  const total = e.shape[0] * e.shape[1] * e.shape[2];
  checkBuffer(manifest, e.points, `${where}.points`, 'float64', [total, 3]);
  checkBuffer(manifest, e.weights, `${where}.weights`, 'float64', [total]);
  const w = arrays[e.weights];
  for (let k = 0; k < w.length; k++) {
    if (!(w[k] > 0 && Number.isFinite(w[k]))) fail(`${where}.weights[${k}] = ${w[k]} is not a finite positive number`);
  }
  const p = arrays[e.points];
  for (let k = 0; k < p.length; k++) {
    if (!Number.isFinite(p[k])) fail(`${where}.points: coordinate ${k} is not finite`);
  }
  if (e.rational !== undefined && typeof e.rational !== 'boolean') fail(`${where}: rational is not true or false`);
  if (e.degree !== undefined && !(Array.isArray(e.degree) && e.degree.length === 3 && e.degree.every(isCount))) {
    fail(`${where}: degree ${JSON.stringify(e.degree)} is not three non-negative integers`);
  }
  if (e.domain !== undefined && !(Array.isArray(e.domain) && e.domain.length === 3
      && e.domain.every((r) => Array.isArray(r) && r.length === 2 && r.every(Number.isFinite) && r[0] < r[1]))) {
    fail(`${where}: domain ${JSON.stringify(e.domain)} is not three increasing pairs`);
  }
}
