// Colour mapping of a scalar field through a lut. Pure: no DOM, no three.js.

/** sRGB component in [0, 1] to linear (the colour space three.js shades in). */
export function srgbToLinear(c) {
  return c <= 0.04045 ? c / 12.92 : ((c + 0.055) / 1.055) ** 2.4;
}

/** The position in [0, 1] of `value` over `range` (clamped; NaN stays NaN). */
export function normalize(value, [lo, hi]) {
  const t = hi > lo ? (value - lo) / (hi - lo) : 0.5;
  return t < 0 ? 0 : t > 1 ? 1 : t;
}

/**
 * The sRGB colour (three floats in [0, 1]) at t in [0, 1] of a lut, a
 * (K, 3) uint8 array of RGB from low to high, interpolated between entries.
 */
export function lutColor(lut, t, out = [0, 0, 0]) {
  const K = lut.length / 3;
  if (!(t >= 0)) t = 0; // NaN to the low end
  const x = Math.min(t, 1) * (K - 1);
  const i = Math.min(Math.floor(x), K - 2);
  const f = K > 1 ? x - i : 0;
  for (let c = 0; c < 3; c++) {
    const a = lut[3 * Math.max(i, 0) + c];
    const b = lut[3 * Math.min(i + 1, K - 1) + c];
    out[c] = (a + (b - a) * f) / 255;
  }
  return out;
}

/**
 * Per-vertex colours of `values` through a lut over `range`: a Float32Array
 * (N * 3), linear RGB if `linear` (for three.js vertex colours), else sRGB.
 */
export function mapValues(values, lut, range, { linear = true } = {}) {
  const out = new Float32Array(values.length * 3);
  const rgb = [0, 0, 0];
  for (let k = 0; k < values.length; k++) {
    lutColor(lut, normalize(values[k], range), rgb);
    for (let c = 0; c < 3; c++) out[3 * k + c] = linear ? srgbToLinear(rgb[c]) : rgb[c];
  }
  return out;
}

/** sRGB floats of a whole buffer (e.g. a part's `colors`) to linear, in a new array. */
export function linearColors(colors) {
  return Float32Array.from(colors, srgbToLinear);
}

/** A short label for a number on the colour bar or in the pick box. */
export function formatNumber(x) {
  if (!Number.isFinite(x)) return String(x);
  if (x === 0) return '0';
  const a = Math.abs(x);
  if (a >= 1e5 || a < 1e-3) return x.toExponential(2).replace(/\.?0+e/, 'e');
  return String(Number(x.toPrecision(4)));
}
