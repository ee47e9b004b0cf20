// Line segments and per-vertex attributes. Pure: no DOM, no three.js.

/** A value no parameter reaches: a missing direction never cuts. */
export const NO_CUT = 3.0e38;

/** The 12 edges of a box [[min], [max]] as 24 end points (Float32Array of 72). */
export function boxEdges(bounds) {
  const [lo, hi] = bounds;
  const corner = (k) => [k & 1 ? hi[0] : lo[0], k & 2 ? hi[1] : lo[1], k & 4 ? hi[2] : lo[2]];
  const out = [];
  for (let k = 0; k < 8; k++) {
    for (const bit of [1, 2, 4]) {
      if (!(k & bit)) out.push(...corner(k), ...corner(k | bit));
    }
  }
  return new Float32Array(out);
}

/**
 * Parameters (N, ndir) as (N, 3) for the cut shaders: directions beyond
 * ndir get -NO_CUT (never clipped). Returns the input itself when ndir is 3.
 */
export function paramsVec3(params, ndir) {
  if (ndir === 3) return params;
  const n = params.length / ndir;
  const out = new Float32Array(n * 3).fill(-NO_CUT);
  for (let k = 0; k < n; k++) for (let x = 0; x < Math.min(ndir, 3); x++) out[3 * k + x] = params[k * ndir + x];
  return out;
}

/** The uniform cut vector of values per direction: NO_CUT where c is at (or beyond) the upper end. */
export function cutVector(cuts, ranges) {
  return cuts.map((c, d) => (ranges[d] && c < ranges[d][1] ? c : NO_CUT));
}

/** A tick value as the stills print it (`%.3g`: the exponent after rounding to 3 digits decides the form). */
export function formatTick(t) {
  if (t === 0) return '0';
  if (!Number.isFinite(t)) return String(t);
  const [m, e] = t.toExponential(2).split('e');
  const exp = Number(e);
  if (exp >= -4 && exp < 3) return String(Number(t.toPrecision(3)));
  const mant = m.includes('.') ? m.replace(/0+$/, '').replace(/\.$/, '') : m;
  return `${mant}e${exp < 0 ? '-' : '+'}${String(Math.abs(exp)).padStart(2, '0')}`;
}

/**
 * The axes of the stills (Scene(axes=True)): three edges of the box from its
 * lower corner (3 segments, 18 floats) and the labels, `count` ticks per
 * axis from lo to hi and the axis name past its end:
 * {lines: Float32Array(18), labels: [{text, position: [x, y, z], kind: 'tick' | 'name'}]}.
 */
export function axisTicks(bounds, count = 5) {
  const [lo, hi] = bounds;
  const lines = [];
  const labels = [];
  for (let axis = 0; axis < 3; axis++) {
    const end = lo.slice();
    end[axis] = hi[axis];
    lines.push(...lo, ...end);
    for (let k = 0; k < count; k++) {
      const t = count > 1 ? lo[axis] + ((hi[axis] - lo[axis]) * k) / (count - 1) : lo[axis];
      const p = lo.slice();
      p[axis] = t;
      labels.push({ text: formatTick(t), position: p, kind: 'tick' });
    }
    labels.push({ text: 'xyz'[axis], position: end, kind: 'name' });
  }
  return { lines: new Float32Array(lines), labels };
}
