// The editor's pure logic (no DOM, no three.js): control-net indices and the
// selection, the stale-reply rule, the once-per-frame throttle, the nearest
// point on screen.

/** Flat index of (i, j, k) in a net of shape [n1, n2, n3] (C order, u slowest). */
export const flatIndex = ([i, j, k], [, n2, n3]) => (i * n2 + j) * n3 + k;

/** (i, j, k) of a flat index. */
export function netIndex(f, [, n2, n3]) {
  const k = f % n3;
  const j = Math.floor(f / n3) % n2;
  const i = Math.floor(f / (n2 * n3));
  return [i, j, k];
}

export const netSize = (shape) => shape[0] * shape[1] * shape[2];

export const sameShape = (a, b) => !!a && !!b && a.length === b.length && a.every((n, d) => n === b[d]);

const DIRS = ['u', 'v', 'w'];

/** The flat indices of a layer: direction d (0, 1, 2 or 'u', 'v', 'w') fixed at index. */
export function layerIndices(shape, dir, index) {
  const d = typeof dir === 'number' ? dir : DIRS.indexOf(dir);
  if (!(d >= 0 && d < 3)) throw new Error(`unknown direction ${JSON.stringify(dir)} (expected u, v or w)`);
  if (!(Number.isInteger(index) && index >= 0 && index < shape[d])) {
    throw new Error(`layer ${DIRS[d]} = ${index} is out of range (0 .. ${shape[d] - 1})`);
  }
  const out = [];
  const total = netSize(shape);
  for (let f = 0; f < total; f++) if (netIndex(f, shape)[d] === index) out.push(f);
  return out;
}

/**
 * The selection carried to a new net: the same flat indices when the shape is
 * the same; for another shape each (i, j, k) clamped into it (duplicates
 * merged), or nothing when `clear` (a knot insertion or degree elevation made
 * the new net: its indices mean other points).
 */
export function carrySelection(selected, oldShape, newShape, { clear = false } = {}) {
  if (sameShape(oldShape, newShape)) return [...selected];
  if (clear || !oldShape) return [];
  const out = new Set();
  for (const f of selected) {
    const ijk = netIndex(f, oldShape).map((x, d) => Math.min(x, newShape[d] - 1));
    out.add(flatIndex(ijk, newShape));
  }
  return [...out].sort((a, b) => a - b);
}

/** A click's selection: a plain click selects only `hit` (none: clears); shift toggles it. */
export function clickSelection(selected, hit, shift) {
  if (!shift) return hit === null ? [] : [hit];
  if (hit === null) return [...selected];
  const s = new Set(selected);
  if (s.has(hit)) s.delete(hit);
  else s.add(hit);
  return [...s].sort((a, b) => a - b);
}

/**
 * The nearest of screen points (Float32/64Array of x, y pairs; NaN for a
 * point behind the camera) to (x, y) within `radius` pixels, or null.
 */
export function nearestPoint(screen, x, y, radius) {
  let best = null;
  let bestD = radius * radius;
  for (let f = 0; 2 * f < screen.length; f++) {
    const dx = screen[2 * f] - x;
    const dy = screen[2 * f + 1] - y;
    const d = dx * dx + dy * dy;
    if (d <= bestD) {
      bestD = d;
      best = f;
    }
  }
  return best;
}

/** The centroid of the points at flat indices (points: (N, 3) flat). */
export function centroid(points, indices) {
  const c = [0, 0, 0];
  for (const f of indices) for (let a = 0; a < 3; a++) c[a] += points[3 * f + a];
  return c.map((x) => x / Math.max(indices.length, 1));
}

/** The stale-reply rule: a geometry is drawn only if its seq is above that of the last one drawn. */
export const isFresh = (seq, lastSeq) => Number.isInteger(seq) && (lastSeq === null || lastSeq === undefined || seq > lastSeq);

/**
 * At most one call of `send(value)` per animation frame: push() keeps the
 * latest value; the frame sends it. flush() cancels the pending frame and
 * returns its unsent value (or undefined). `raf`/`caf` injectable for tests.
 */
export class FrameThrottle {
  #pending = 0;
  #value;
  #has = false;

  constructor(send, raf = (cb) => requestAnimationFrame(cb), caf = (id) => cancelAnimationFrame(id)) {
    this.send = send;
    this.raf = raf;
    this.caf = caf;
  }

  push(value) {
    this.#value = value;
    this.#has = true;
    if (this.#pending) return;
    this.#pending = this.raf(() => {
      this.#pending = 0;
      if (!this.#has) return;
      const v = this.#value;
      this.#has = false;
      this.#value = undefined;
      this.send(v);
    });
  }

  flush() {
    if (this.#pending) this.caf(this.#pending);
    this.#pending = 0;
    const v = this.#has ? this.#value : undefined;
    this.#has = false;
    this.#value = undefined;
    return v;
  }
}

/** A number typed in a field: the value, or null for anything that is not one finite number. */
export function parseNumber(text) {
  const t = String(text).trim();
  if (t === '') return null;
  const x = Number(t);
  return Number.isFinite(x) ? x : null;
}
