// Camera placement from Mathematica's ViewPoint (docs/viewer-format.md,
// "Camera"). Pure: vectors are plain [x, y, z] arrays.

export const DEFAULT_VIEW_POINT = [1.3, -2.4, 2.0];
const POLE = (2.6 * Math.PI) / 180; // closer than this to z: y up on screen
const MARGIN = 1.04;

const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
const scale = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const norm = (a) => Math.hypot(a[0], a[1], a[2]);
const unit = (a) => scale(a, 1 / norm(a));

/** Centre, longest side (1 for an empty or degenerate box) and corners of bounds [[min], [max]]. */
export function boxGeometry(bounds) {
  const ok = Array.isArray(bounds) && bounds.length === 2 && bounds.flat().length === 6 && bounds.flat().every(Number.isFinite);
  let [lo, hi] = ok ? bounds : [[-0.5, -0.5, -0.5], [0.5, 0.5, 0.5]];
  const center = scale(add(lo, hi), 0.5);
  let side = Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
  if (!(side > 0)) {
    // A point: a unit cube around it.
    [lo, hi, side] = [add(center, [-0.5, -0.5, -0.5]), add(center, [0.5, 0.5, 0.5]), 1];
  }
  const corners = [];
  for (let k = 0; k < 8; k++) corners.push([k & 1 ? hi[0] : lo[0], k & 2 ? hi[1] : lo[1], k & 4 ? hi[2] : lo[2]]);
  return { center, side, corners };
}

/** The view direction (unit units of the box's longest side) of a standard view. */
export function viewDirection(name, viewPoint = DEFAULT_VIEW_POINT) {
  const vp = Array.isArray(viewPoint) && viewPoint.length === 3 && norm(viewPoint) > 0 ? viewPoint : DEFAULT_VIEW_POINT;
  if (name === 'viewpoint') return vp.slice();
  const m = /^([+-])([xyz])$/.exec(name);
  if (!m) throw new Error(`unknown view ${JSON.stringify(name)} (expected viewpoint, +x, -x, +y, -y, +z or -z)`);
  const d = [0, 0, 0];
  d['xyz'.indexOf(m[2])] = (m[1] === '+' ? 1 : -1) * norm(vp);
  return d;
}

/**
 * The camera for a view point (Mathematica's ViewPoint: in units of the
 * box's longest side, from the box centre) and bounds:
 * {position, target, up, tanX, tanY, near, far}. z is up; within 2.6
 * degrees of the z axis the eye is turned (by azimuth only) so that y is up
 * on screen, the orbit axis staying z. tanX, tanY: the tangents of the half
 * angles the box's corners need (see fitFov).
 */
export function placeCamera(viewPoint, bounds) {
  const { center, side, corners } = boxGeometry(bounds);
  let d = scale(viewPoint, side);
  const dist = norm(d);
  const h = Math.hypot(d[0], d[1]);
  if (Math.atan2(h, Math.abs(d[2])) < POLE) {
    // y up on screen: the eye's horizontal offset along -y above, +y below.
    const hh = Math.max(h, dist * 1e-4);
    d = [0, d[2] > 0 ? -hh : hh, Math.sign(d[2]) * Math.sqrt(dist * dist - hh * hh)];
  }
  const position = add(center, d);
  const forward = unit(scale(d, -1));
  const right = unit(cross(forward, [0, 0, 1]));
  const up = cross(right, forward);
  let tanX = 0;
  let tanY = 0;
  let nearest = Infinity;
  let farthest = 0;
  for (const c of corners) {
    const r = sub(c, position);
    const z = dot(r, forward);
    nearest = Math.min(nearest, z);
    farthest = Math.max(farthest, z);
    if (z > 0) {
      tanX = Math.max(tanX, Math.abs(dot(r, right)) / z);
      tanY = Math.max(tanY, Math.abs(dot(r, up)) / z);
    }
  }
  if (!(nearest > 0)) {
    // The eye inside the box: a wide view.
    tanX = tanY = Math.tan((75 * Math.PI) / 360);
  }
  const radius = norm(sub(corners[7], corners[0])) / 2 || side;
  return {
    position,
    target: center,
    up: [0, 0, 1],
    tanX: tanX * MARGIN,
    tanY: tanY * MARGIN,
    near: Math.max(radius * 1e-3, Math.min(nearest * 0.5, radius * 0.05)),
    far: (dist + radius) * 50,
  };
}

/** The vertical field of view (degrees) that shows tanX, tanY at an aspect ratio (width / height). */
export function fitFov({ tanX, tanY }, aspect) {
  const t = Math.max(tanY, tanX / (aspect > 0 ? aspect : 1));
  return (2 * Math.atan(t) * 180) / Math.PI;
}
