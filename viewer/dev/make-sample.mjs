// Writes a synthetic BSV1 scene for the dev page: a solid three-quarter
// torus (u around the ring, v around the tube, w from the tube's axis to its
// surface) with its boundary faces, a volume grid with det J, lattice lines
// and a grey net of points. Outputs dev/sample.bsv, dev/sample.js (base64,
// for index.html from file://) and, when the bundle is built,
// dev/standalone.html (everything inline, as the Python side embeds it).
//   node dev/make-sample.mjs [--full]
import { writeFileSync, readFileSync, existsSync } from 'node:fs';
import { fileURLToPath } from 'node:url';
import { encode, toBase64 } from '../test/encoder.js';

const here = (name) => fileURLToPath(new URL(name, import.meta.url));
const R = 1.0; // ring radius
const A = 0.42; // tube radius
// --full: a whole ring (u closes on itself: no end faces, the cut opens the seam too).
const FULL = process.argv.includes('--full');
const TURN = (FULL ? 2 : 1.5) * Math.PI; // the ring's angle at u = 1
const TAU = 2 * Math.PI;

const point = (u, v, w) => {
  const r = R + A * w * Math.cos(TAU * v);
  return [r * Math.cos(TURN * u), r * Math.sin(TURN * u), A * w * Math.sin(TAU * v) + 0.15 * Math.sin(TAU * u)];
};
// |det J| of the map (without the small z wave), shown as the field.
const detJ = (u, v, w) => TURN * TAU * A * A * w * (R + A * w * Math.cos(TAU * v));

const linspace = (n, a = 0, b = 1) => Float32Array.from({ length: n }, (_, k) => a + ((b - a) * k) / (n - 1));

const buffers = [];
const add = (array, shape) => buffers.push({ array, shape }) - 1;

function normalAt(u, v, w, dir) {
  // Finite differences of the map: the normal of the face with fixed dir.
  const h = 1e-5;
  const p = [u, v, w];
  const diff = (k) => {
    const a = p.slice();
    const b = p.slice();
    a[k] -= h;
    b[k] += h;
    return point(...b).map((x, i) => (x - point(...a)[i]) / (2 * h));
  };
  const [s, t] = [0, 1, 2].filter((k) => k !== dir);
  const ds = diff(s);
  const dt = diff(t);
  const n = [ds[1] * dt[2] - ds[2] * dt[1], ds[2] * dt[0] - ds[0] * dt[2], ds[0] * dt[1] - ds[1] * dt[0]];
  // outward: along +d at the upper end of dir, -d at the lower end
  const dd = diff(dir);
  const out = (p[dir] > 0.5 ? 1 : -1) * Math.sign(n[0] * dd[0] + n[1] * dd[1] + n[2] * dd[2]);
  const len = Math.hypot(...n);
  // On the tube's axis (w = 0) the end faces' normals are 0 / 0 = NaN, left
  // so on purpose: the page repairs them (normals.js).
  return n.map((x) => (out * x) / len);
}

/** A boundary face dir = value on an (ns, nt) grid: positions, normals, params, det J, triangles. */
function face(dir, value, ns, nt) {
  const [s, t] = [0, 1, 2].filter((k) => k !== dir);
  const S = linspace(ns);
  const T = linspace(nt);
  const N = ns * nt;
  const positions = new Float32Array(N * 3);
  const normals = new Float32Array(N * 3);
  const params = new Float32Array(N * 3);
  const values = new Float32Array(N);
  for (let j = 0; j < ns; j++) {
    for (let k = 0; k < nt; k++) {
      const p = [0, 0, 0];
      p[dir] = value;
      p[s] = S[j];
      p[t] = T[k];
      const n = j * nt + k;
      positions.set(point(...p), 3 * n);
      normals.set(normalAt(p[0], p[1], p[2], dir), 3 * n);
      params.set(p, 3 * n);
      values[n] = detJ(...p);
    }
  }
  const tris = [];
  for (let j = 0; j + 1 < ns; j++) {
    for (let k = 0; k + 1 < nt; k++) {
      const a = j * nt + k;
      for (const [x, y, z] of [[a, a + nt, a + nt + 1], [a, a + nt + 1, a + 1]]) {
        // counter-clockwise seen from the normal's side
        const P = (i) => positions.subarray(3 * i, 3 * i + 3);
        const e1 = P(y).map((c, i) => c - P(x)[i]);
        const e2 = P(z).map((c, i) => c - P(x)[i]);
        const f = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
        const nx = [0, 1, 2].reduce((acc, i) => acc + f[i] * (normals[3 * x + i] + normals[3 * y + i] + normals[3 * z + i]), 0);
        tris.push(...(nx >= 0 ? [x, y, z] : [x, z, y]));
      }
    }
  }
  return {
    kind: 'mesh',
    positions: add(positions, [N, 3]),
    normals: add(normals, [N, 3]),
    indices: add(new Uint32Array(tris), [tris.length / 3, 3]),
    params: add(params, [N, 3]),
    field: 0,
    values: add(values, [N]),
    color: [0.9, 0.75, 0.45],
    opacity: 1,
  };
}

/** Iso-parameter lines of the solid's surface: dir runs, the others fixed. */
function isoLines(dir, fixed, n, color) {
  const pos = [];
  const par = [];
  const S = linspace(n);
  for (const f of fixed) {
    for (let k = 0; k + 1 < n; k++) {
      for (const s of [S[k], S[k + 1]]) {
        const p = f.slice();
        p[dir] = s;
        pos.push(...point(...p));
        par.push(...p);
      }
    }
  }
  const m = pos.length / 3;
  return { kind: 'lines', positions: add(new Float32Array(pos), [m, 3]), params: add(new Float32Array(par), [m, 3]), color, width: 2 };
}

// A viridis-like lut from its key colours.
const KEYS = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];
const lut = new Uint8Array(768);
for (let k = 0; k < 256; k++) {
  const x = (k / 255) * (KEYS.length - 1);
  const i = Math.min(Math.floor(x), KEYS.length - 2);
  const f = x - i;
  for (let c = 0; c < 3; c++) lut[3 * k + c] = Math.round(KEYS[i][c] + (KEYS[i + 1][c] - KEYS[i][c]) * f);
}
const lutBuffer = add(lut, [256, 3]);

const faces = FULL ? [face(2, 1, 81, 41)] : [face(2, 1, 61, 41), face(0, 0, 41, 9), face(0, 1, 41, 9)];
const lines = [
  isoLines(0, [0, 0.25, 0.5, 0.75].map((v) => [0, v, 1]), 61, [0.85, 0.1, 0.1]),
  isoLines(1, [0, 0.25, 0.5, 0.75, 1].map((u) => [u, 0, 1]), 41, [0.1, 0.6, 0.1]),
  isoLines(2, [0, 0.25, 0.5, 0.75].map((v) => [0, v, 0]), 9, [0.1, 0.2, 0.9]),
];

// The volume grid.
const [nu, nv, nw] = [31, 25, 9];
const samples = [linspace(nu), linspace(nv), linspace(nw)];
const vpos = new Float32Array(nu * nv * nw * 3);
const vval = new Float32Array(nu * nv * nw);
let g = 0;
for (const u of samples[0]) for (const v of samples[1]) for (const w of samples[2]) {
  vpos.set(point(u, v, w), 3 * g);
  vval[g++] = detJ(u, v, w);
}
const range = [0, detJ(0, 0, 1)];

// A grey net of points and its lines (another item, not cut).
const net = [];
const netLines = [];
for (const u of linspace(7)) for (const v of linspace(5).subarray(0, 4)) net.push(...point(u, v, 1.25));
for (let i = 0; i + 1 < 7; i++) for (let j = 0; j < 4; j++) netLines.push(...net.slice(3 * (i * 4 + j), 3 * (i * 4 + j) + 3), ...net.slice(3 * ((i + 1) * 4 + j), 3 * ((i + 1) * 4 + j) + 3));

const all = [...vpos, ...net];
const lo = [0, 1, 2].map((c) => Math.min(...all.filter((_, k) => k % 3 === c)));
const hi = [0, 1, 2].map((c) => Math.max(...all.filter((_, k) => k % 3 === c)));

const manifest = {
  scene: { view_point: [1.3, -2.4, 2.0], boxed: true, axes: false, image_size: [720, 560], lighting: true, title: FULL ? 'solid torus (synthetic)' : 'three-quarter torus (synthetic)', bounds: [lo, hi] },
  fields: [{ name: 'det J', range, lut: lutBuffer }],
  items: [
    {
      name: 'torus', type: 'solid', opacity: 1, domain: [[0, 1], [0, 1], [0, 1]],
      parts: [...faces, ...lines],
      volume: {
        shape: [nu, nv, nw],
        positions: add(vpos, [nu * nv * nw, 3]),
        samples: samples.map((s) => add(s, [s.length])),
        field: 0,
        values: add(vval, [nu * nv * nw]),
        color: [0.9, 0.75, 0.45],
      },
    },
    {
      name: 'net', type: 'lattice', opacity: 1,
      parts: [
        { kind: 'lines', positions: add(new Float32Array(netLines), [netLines.length / 3, 3]), color: [0.5, 0.5, 0.5], width: 1 },
        { kind: 'points', positions: add(new Float32Array(net), [net.length / 3, 3]), color: [0.45, 0.45, 0.45], size: 7 },
      ],
    },
  ],
};

const blob = encode(manifest, buffers);
writeFileSync(here('sample.bsv'), blob);
const b64 = toBase64(blob);
writeFileSync(here('sample.js'), `// generated by make-sample.mjs\nglobalThis.BSOLID_SAMPLE = "${b64}";\n`);
console.log(`sample.bsv: ${blob.length} bytes`);

const bundle = here('../../python/bsolid/viewer/static/bsolid-viewer.js');
if (existsSync(bundle)) {
  // Inline modules run in order: the page's script runs after the bundle's.
  const js = readFileSync(bundle, 'utf8').replaceAll('</script', '<\\/script');
  writeFileSync(here('standalone.html'), `<!doctype html>
<html><head><meta charset="utf-8"><title>bsolid viewer (standalone)</title>
<style>html, body { margin: 0; height: 100%; } #view { width: 100vw; height: 100vh; }</style></head>
<body><div id="view"></div>
<script type="module">${js}</script>
<script type="module">
const bytes = Uint8Array.from(atob("${b64}"), (c) => c.charCodeAt(0));
globalThis.bsolidViewer.mount(document.getElementById('view'), { data: bytes });
</script></body></html>
`);
  console.log('standalone.html written');
}
