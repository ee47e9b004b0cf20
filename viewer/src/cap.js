// The cap of a cut solid: the iso-surface param[d] = c of a volume grid,
// interpolated linearly in the parameter between the two neighbouring
// slices. Pure: no DOM, no three.js.

export const DIRS = ['u', 'v', 'w'];

/** The slice i and weight t with samples[i] <= c <= samples[i + 1], c clamped to the samples. */
export function bracket(samples, c) {
  const n = samples.length;
  if (n < 2 || !(c > samples[0])) return { i: 0, t: 0 };
  if (c >= samples[n - 1]) return { i: n - 2, t: 1 };
  let lo = 0;
  let hi = n - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (samples[mid] <= c) lo = mid;
    else hi = mid;
  }
  return { i: lo, t: (c - samples[lo]) / (samples[lo + 1] - samples[lo]) };
}

/**
 * The cap at param[d] = c of a volume {shape: [nu, nv, nw], positions:
 * Float32Array (nu nv nw * 3, C order, u slowest), samples: [Float32Array x 3],
 * values?: Float32Array}. Returns {positions, normals, params (N * 3),
 * values (N) or null, indices (Uint32Array), shape: [na, nb]} on the grid of
 * the two other directions a < b (vertex j * nb + k). Normals point to +d
 * (out of the part param[d] <= c that stays) and the triangles wind
 * counter-clockwise seen from that side.
 */
export function capMesh(volume, d, c) {
  const { shape, positions: P, samples, values: V } = volume;
  const [a, b] = [0, 1, 2].filter((k) => k !== d);
  const na = shape[a];
  const nb = shape[b];
  const stride = [shape[1] * shape[2], shape[2], 1];
  const { i, t } = bracket(samples[d], c);
  const i1 = Math.min(i + 1, shape[d] - 1);
  const N = na * nb;
  const positions = new Float32Array(N * 3);
  const across = new Float64Array(N * 3); // P[i1] - P[i]: the grid's +d direction
  const params = new Float32Array(N * 3);
  const values = V ? new Float32Array(N) : null;
  for (let j = 0; j < na; j++) {
    for (let k = 0; k < nb; k++) {
      const n = j * nb + k;
      const g0 = i * stride[d] + j * stride[a] + k * stride[b];
      const g1 = i1 * stride[d] + j * stride[a] + k * stride[b];
      for (let x = 0; x < 3; x++) {
        const p0 = P[3 * g0 + x];
        const p1 = P[3 * g1 + x];
        positions[3 * n + x] = (1 - t) * p0 + t * p1;
        across[3 * n + x] = p1 - p0;
      }
      params[3 * n + d] = c;
      params[3 * n + a] = samples[a][j];
      params[3 * n + b] = samples[b][k];
      if (values) values[n] = (1 - t) * V[g0] + t * V[g1];
    }
  }

  // Normals: central differences of the interpolated grid (one-sided at the edges).
  const raw = new Float64Array(N * 3);
  let orientation = 0;
  const at = (j, k, x) => positions[3 * (j * nb + k) + x];
  for (let j = 0; j < na; j++) {
    const j0 = Math.max(j - 1, 0);
    const j1 = Math.min(j + 1, na - 1);
    for (let k = 0; k < nb; k++) {
      const k0 = Math.max(k - 1, 0);
      const k1 = Math.min(k + 1, nb - 1);
      const da = [0, 1, 2].map((x) => at(j1, k, x) - at(j0, k, x));
      const db = [0, 1, 2].map((x) => at(j, k1, x) - at(j, k0, x));
      const n = j * nb + k;
      raw[3 * n] = da[1] * db[2] - da[2] * db[1];
      raw[3 * n + 1] = da[2] * db[0] - da[0] * db[2];
      raw[3 * n + 2] = da[0] * db[1] - da[1] * db[0];
      for (let x = 0; x < 3; x++) orientation += raw[3 * n + x] * across[3 * n + x];
    }
  }
  const sign = orientation < 0 ? -1 : 1;
  const normals = new Float32Array(N * 3);
  let mean = [0, 0, 0];
  for (let n = 0; n < N; n++) for (let x = 0; x < 3; x++) mean[x] += sign * raw[3 * n + x];
  const meanLength = Math.hypot(...mean);
  mean = meanLength > 0 ? mean.map((m) => m / meanLength) : [0, 0, 1];
  for (let n = 0; n < N; n++) {
    let v = [sign * raw[3 * n], sign * raw[3 * n + 1], sign * raw[3 * n + 2]];
    let len = Math.hypot(...v);
    if (!(len > 1e-12 * (meanLength || 1))) {
      // A degenerate point (e.g. on an axis where a row collapses): the grid's own +d direction.
      v = [across[3 * n], across[3 * n + 1], across[3 * n + 2]];
      len = Math.hypot(...v);
      if (!(len > 0)) [v, len] = [mean, 1];
    }
    for (let x = 0; x < 3; x++) normals[3 * n + x] = v[x] / len;
  }

  // Two triangles a quad, counter-clockwise seen from the normals' side.
  const indices = new Uint32Array(Math.max(na - 1, 0) * Math.max(nb - 1, 0) * 6);
  let q = 0;
  for (let j = 0; j + 1 < na; j++) {
    for (let k = 0; k + 1 < nb; k++) {
      const p00 = j * nb + k;
      const p10 = p00 + nb;
      const p01 = p00 + 1;
      const p11 = p10 + 1;
      if (sign > 0) indices.set([p00, p10, p11, p00, p11, p01], q);
      else indices.set([p00, p11, p10, p00, p01, p11], q);
      q += 6;
    }
  }
  return { positions, normals, params, values, indices, shape: [na, nb] };
}

/**
 * Which directions of a volume close on themselves (a periodic direction,
 * e.g. around a full ring): its first and last slices coincide (within
 * `tol` of the grid's extent). Cutting such a direction exposes the seam
 * too, which no boundary part covers: the page caps it as well.
 */
export function closedDirections({ shape, positions: P }, tol = 1e-5) {
  let extent = 0;
  for (let x = 0; x < 3; x++) {
    let lo = Infinity;
    let hi = -Infinity;
    for (let n = x; n < P.length; n += 3) {
      lo = Math.min(lo, P[n]);
      hi = Math.max(hi, P[n]);
    }
    extent = Math.max(extent, hi - lo);
  }
  const stride = [shape[1] * shape[2], shape[2], 1];
  return [0, 1, 2].map((d) => {
    if (shape[d] < 3 || !(extent > 0)) return false;
    const [a, b] = [0, 1, 2].filter((k) => k !== d);
    const last = (shape[d] - 1) * stride[d];
    for (let j = 0; j < shape[a]; j++) {
      for (let k = 0; k < shape[b]; k++) {
        const g = j * stride[a] + k * stride[b];
        for (let x = 0; x < 3; x++) {
          if (Math.abs(P[3 * g + x] - P[3 * (g + last) + x]) > tol * extent) return false;
        }
      }
    }
    return true;
  });
}
