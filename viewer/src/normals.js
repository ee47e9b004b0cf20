// Vertex normals that a renderer can use. Pure: no DOM, no three.js.

/**
 * The normals with every non-finite or (near) zero one replaced by the
 * area-weighted mean of its triangles' normals (winding gives the side),
 * e.g. at a degenerate point of a parametrisation (an axis, a pole) where
 * the derivatives' cross product vanishes. Returns `normals` itself when
 * all are usable, else a repaired copy.
 */
export function repairNormals(positions, indices, normals) {
  const n = normals.length / 3;
  const bad = new Uint8Array(n);
  let count = 0;
  for (let k = 0; k < n; k++) {
    const l = Math.hypot(normals[3 * k], normals[3 * k + 1], normals[3 * k + 2]);
    if (!(l > 1e-6)) {
      bad[k] = 1;
      count++;
    }
  }
  if (count === 0) return normals;
  const out = Float32Array.from(normals, (x) => (Number.isFinite(x) ? x : 0));
  const sum = new Float64Array(n * 3);
  const P = positions;
  for (let t = 0; t < indices.length; t += 3) {
    const [a, b, c] = [indices[t], indices[t + 1], indices[t + 2]];
    if (!(bad[a] || bad[b] || bad[c])) continue;
    const e1 = [P[3 * b] - P[3 * a], P[3 * b + 1] - P[3 * a + 1], P[3 * b + 2] - P[3 * a + 2]];
    const e2 = [P[3 * c] - P[3 * a], P[3 * c + 1] - P[3 * a + 1], P[3 * c + 2] - P[3 * a + 2]];
    const f = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
    for (const v of [a, b, c]) {
      if (bad[v]) for (let x = 0; x < 3; x++) sum[3 * v + x] += f[x];
    }
  }
  for (let k = 0; k < n; k++) {
    if (!bad[k]) continue;
    const l = Math.hypot(sum[3 * k], sum[3 * k + 1], sum[3 * k + 2]);
    for (let x = 0; x < 3; x++) out[3 * k + x] = l > 0 ? sum[3 * k + x] / l : x === 2 ? 1 : 0;
  }
  return out;
}
