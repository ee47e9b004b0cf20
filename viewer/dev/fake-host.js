// A fake editing host for the dev page (dev/edit.html): keeps a control net
// in the page, applies the protocol's messages (docs/edit-protocol.md) to a
// copy of its points and answers with a BSV1 blob made by the test encoder.
// The "solid" drawn is the net's boundary faces (trilinear, not a spline):
// enough to see the editing work by hand.
import { encode } from '../test/encoder.js';

const DIRS = ['u', 'v', 'w'];

/** A curved box net of shape [n1, n2, n3]. */
export function sampleNet(shape = [4, 3, 3]) {
  const [n1, n2, n3] = shape;
  const points = new Float64Array(n1 * n2 * n3 * 3);
  let f = 0;
  for (let i = 0; i < n1; i++) for (let j = 0; j < n2; j++) for (let k = 0; k < n3; k++) {
    const u = i / (n1 - 1);
    const v = j / (n2 - 1);
    const w = k / (n3 - 1);
    points.set([2 * u, v, w + 0.3 * Math.sin(Math.PI * u)], 3 * f++);
  }
  return { shape: [...shape], points, weights: new Float64Array(n1 * n2 * n3).fill(1), degree: [1, 1, 1], rational: false };
}

const clone = (net) => ({ ...net, shape: [...net.shape], points: net.points.slice(), weights: net.weights.slice(), degree: [...net.degree] });

/** The cells of the net whose corner frame has a negative determinant (folded). */
function foldedCells(net) {
  const [n1, n2, n3] = net.shape;
  const P = (i, j, k) => net.points.subarray(3 * ((i * n2 + j) * n3 + k), 3 * ((i * n2 + j) * n3 + k) + 3);
  let folded = 0;
  for (let i = 0; i + 1 < n1; i++) for (let j = 0; j + 1 < n2; j++) for (let k = 0; k + 1 < n3; k++) {
    const o = P(i, j, k);
    const a = P(i + 1, j, k).map((x, c) => x - o[c]);
    const b = P(i, j + 1, k).map((x, c) => x - o[c]);
    const d = P(i, j, k + 1).map((x, c) => x - o[c]);
    const det = a[0] * (b[1] * d[2] - b[2] * d[1]) - a[1] * (b[0] * d[2] - b[2] * d[0]) + a[2] * (b[0] * d[1] - b[1] * d[0]);
    if (det <= 0) folded += 1;
  }
  return { folded, cells: (n1 - 1) * (n2 - 1) * (n3 - 1) };
}

/** The BSV1 blob of a net: its boundary faces, its lattice and the "edit" entry. */
export function netBlob(net) {
  const [n1, n2, n3] = net.shape;
  const N = n1 * n2 * n3;
  const idx = (i, j, k) => (i * n2 + j) * n3 + k;
  const buffers = [];
  const add = (array, shape) => buffers.push({ array, shape }) - 1;
  const pos32 = Float32Array.from(net.points);
  // Boundary faces: for each of the 6 sides, a grid of the net's points on it.
  const fpos = [];
  const fpar = [];
  const tris = [];
  const sides = [];
  for (let d = 0; d < 3; d++) for (const end of [0, net.shape[d] - 1]) sides.push([d, end]);
  for (const [d, end] of sides) {
    const [s, t] = [0, 1, 2].filter((x) => x !== d);
    const ns = net.shape[s];
    const nt = net.shape[t];
    const base = fpos.length / 3;
    for (let a = 0; a < ns; a++) for (let b = 0; b < nt; b++) {
      const ijk = [0, 0, 0];
      ijk[d] = end;
      ijk[s] = a;
      ijk[t] = b;
      const f = idx(...ijk);
      fpos.push(pos32[3 * f], pos32[3 * f + 1], pos32[3 * f + 2]);
      fpar.push(ijk[0] / (n1 - 1), ijk[1] / (n2 - 1), ijk[2] / (n3 - 1));
    }
    for (let a = 0; a + 1 < ns; a++) for (let b = 0; b + 1 < nt; b++) {
      const q = base + a * nt + b;
      tris.push(q, q + nt, q + nt + 1, q, q + nt + 1, q + 1);
    }
  }
  // Lattice lines along each direction.
  const lines = [];
  for (let i = 0; i < n1; i++) for (let j = 0; j < n2; j++) for (let k = 0; k < n3; k++) {
    const f = idx(i, j, k);
    for (const [di, dj, dk] of [[1, 0, 0], [0, 1, 0], [0, 0, 1]]) {
      if (i + di >= n1 || j + dj >= n2 || k + dk >= n3) continue;
      const g = idx(i + di, j + dj, k + dk);
      lines.push(pos32[3 * f], pos32[3 * f + 1], pos32[3 * f + 2], pos32[3 * g], pos32[3 * g + 1], pos32[3 * g + 2]);
    }
  }
  const lo = [0, 1, 2].map((c) => Math.min(...pos32.filter((_, k) => k % 3 === c)));
  const hi = [0, 1, 2].map((c) => Math.max(...pos32.filter((_, k) => k % 3 === c)));
  const nf = fpos.length / 3;
  const { folded } = foldedCells(net);
  const manifest = {
    scene: { view_point: [1.3, -2.4, 2.0], boxed: true, axes: false, image_size: [720, 560], lighting: true, title: 'fake editing host', bounds: [lo, hi] },
    items: [
      {
        name: 'solid', type: 'solid', opacity: 1,
        parts: [{
          kind: 'mesh', positions: add(new Float32Array(fpos), [nf, 3]), indices: add(new Uint32Array(tris), [tris.length / 3, 3]),
          params: add(new Float32Array(fpar), [nf, 3]), color: folded ? [0.9, 0.3, 0.25] : [0.9, 0.75, 0.45], opacity: 0.85,
        }],
      },
      {
        name: 'control net', type: 'lattice', opacity: 1,
        parts: [
          { kind: 'lines', positions: add(new Float32Array(lines), [lines.length / 3, 3]), color: [0.45, 0.45, 0.45], width: 1.3 },
          { kind: 'points', positions: add(pos32, [N, 3]), color: [0.9, 0.1, 0.1], size: 8 },
        ],
      },
    ],
  };
  manifest.edit = {
    item: 0, shape: [...net.shape], points: add(net.points, [N, 3]), weights: add(net.weights, [N]),
    rational: net.rational, degree: [...net.degree], domain: [[0, 1], [0, 1], [0, 1]],
  };
  return encode(manifest, buffers);
}

/** The net with a layer inserted in direction d between index a and a + 1 (midpoints). */
function insertLayer(net, d, t) {
  const shape = [...net.shape];
  const a = Math.min(shape[d] - 2, Math.max(0, Math.floor(t * (shape[d] - 1))));
  const next = { ...clone(net), shape: [...shape] };
  next.shape[d] += 1;
  const [m1, m2, m3] = next.shape;
  const [, n2, n3] = shape;
  next.points = new Float64Array(m1 * m2 * m3 * 3);
  next.weights = new Float64Array(m1 * m2 * m3);
  for (let i = 0; i < m1; i++) for (let j = 0; j < m2; j++) for (let k = 0; k < m3; k++) {
    const ijk = [i, j, k];
    const x = ijk[d];
    const src = (y) => { const q = [...ijk]; q[d] = y; return (q[0] * n2 + q[1]) * n3 + q[2]; };
    const g = (i * m2 + j) * m3 + k;
    const from = x <= a ? [src(x)] : x === a + 1 ? [src(a), src(a + 1)] : [src(x - 1)];
    for (let c = 0; c < 3; c++) next.points[3 * g + c] = from.reduce((s, f) => s + net.points[3 * f + c], 0) / from.length;
    next.weights[g] = from.reduce((s, f) => s + net.weights[f], 0) / from.length;
  }
  return next;
}

/**
 * The fake host: {data, send, on} as the real ones, plus `sent` (every
 * message) and `net` (the current model). options: {delay: ms before each
 * reply, shape}.
 */
export function fakeHost({ delay = 0, shape } = {}) {
  const listeners = new Map();
  const emit = (type, ...args) => { for (const cb of listeners.get(type) || []) cb(...args); };
  let resolveFirst;
  const data = new Promise((r) => { resolveFirst = r; });
  let first = true;
  const host = { data, sent: [], net: sampleNet(shape), undo: [], redo: [], dirty: false, file: 'fake.json', dragBase: null };
  const later = (fn) => (delay ? setTimeout(fn, delay) : queueMicrotask(fn));
  const geometry = (seq) => {
    const bytes = netBlob(host.net);
    if (first) { first = false; resolveFirst(bytes); }
    emit('geometry', bytes, seq);
  };
  const state = (seq) => {
    const { folded, cells } = foldedCells(host.net);
    emit('state', {
      type: 'state', seq, dirty: host.dirty, can_undo: host.undo.length > 0, can_redo: host.redo.length > 0, file: host.file,
      warning: folded ? `this edit folds the solid (${folded} of ${cells} cells)` : null, folded,
    });
  };
  const error = (seq, message) => emit('error', { type: 'error', seq, message });
  const step = (next) => {
    host.undo.push(host.net);
    host.redo = [];
    host.net = next;
    host.dirty = true;
  };
  const flatOf = (net, ijk) => {
    if (!Array.isArray(ijk) || ijk.length !== 3 || ijk.some((x, d) => !(Number.isInteger(x) && x >= 0 && x < net.shape[d]))) {
      throw new Error(`index ${JSON.stringify(ijk)} is out of range for a net of shape ${JSON.stringify(net.shape)}`);
    }
    return (ijk[0] * net.shape[1] + ijk[1]) * net.shape[2] + ijk[2];
  };
  const apply = (msg) => {
    const { seq, op } = msg;
    try {
      if (op === 'hello') {
        state(seq);
        geometry(seq);
        return;
      }
      if (op === 'move') {
        if (!(Array.isArray(msg.by) && msg.by.length === 3 && msg.by.every(Number.isFinite))) throw new Error('move: by must be three finite numbers');
        const base = host.dragBase || host.net;
        const next = clone(base);
        for (const ijk of msg.indices) {
          const f = flatOf(base, ijk);
          for (let c = 0; c < 3; c++) next.points[3 * f + c] = base.points[3 * f + c] + msg.by[c];
        }
        if (msg.final) {
          host.net = base;
          host.dragBase = null;
          step(next);
        } else {
          host.dragBase = base;
          host.net = next;
        }
      } else if (op === 'set') {
        const next = clone(host.net);
        const f = flatOf(next, msg.indices[0]);
        if (!msg.position.every(Number.isFinite)) throw new Error('set: the position must be finite');
        next.points.set(msg.position, 3 * f);
        step(next);
      } else if (op === 'weight') {
        if (!(Number.isFinite(msg.value) && msg.value > 0)) throw new Error(`weight ${msg.value} refused: a weight must be finite and > 0`);
        const next = clone(host.net);
        for (const ijk of msg.indices) next.weights[flatOf(next, ijk)] = msg.value;
        next.rational = true;
        step(next);
      } else if (op === 'insert_knot') {
        const d = DIRS.indexOf(msg.direction);
        if (d < 0 || !(msg.value > 0 && msg.value < 1)) throw new Error(`insert_knot: direction ${msg.direction}, value ${msg.value} refused`);
        step(insertLayer(host.net, d, msg.value));
      } else if (op === 'elevate_degree') {
        const d = DIRS.indexOf(msg.direction);
        if (d < 0) throw new Error(`elevate_degree: direction ${msg.direction} refused`);
        const next = insertLayer(host.net, d, 0.5);
        next.degree[d] += 1;
        step(next);
      } else if (op === 'undo' || op === 'redo') {
        const [from, to] = op === 'undo' ? [host.undo, host.redo] : [host.redo, host.undo];
        if (!from.length) throw new Error(`nothing to ${op}`);
        to.push(host.net);
        host.net = from.pop();
        host.dirty = true;
      } else if (op === 'save' || op === 'save_as') {
        if (op === 'save_as') {
          if (!/^[\w.-]+\.json$/.test(msg.name || '')) throw new Error(`save as: ${JSON.stringify(msg.name)} is not a plain file name ending in .json`);
          host.file = msg.name;
        }
        host.dirty = false;
        emit('saved', { type: 'saved', seq, file: host.file });
        state(seq);
        return;
      } else {
        throw new Error(`unknown op ${JSON.stringify(op)}`);
      }
      state(seq);
      geometry(seq);
    } catch (e) {
      error(seq, e.message);
    }
  };
  return Object.assign(host, {
    /** Sends the current net's geometry as the reply to `seq` (to try the stale-reply rule by hand). */
    emitGeometry: (seq) => emit('geometry', netBlob(host.net), seq),
    send(msg) {
      const copy = JSON.parse(JSON.stringify(msg));
      host.sent.push(copy);
      later(() => apply(copy));
      return true;
    },
    on(type, cb) {
      if (!listeners.has(type)) listeners.set(type, new Set());
      listeners.get(type).add(cb);
      return () => listeners.get(type).delete(cb);
    },
  });
}
