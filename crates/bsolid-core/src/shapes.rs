//! Exact constructors and generic operations that build splines: circular
//! arcs (rational quadratic, the standard weights `cos(dθ/2)`), boxes,
//! cylinders, tori and balls, and extrusion, revolution, ruled and lofted
//! solids. A full turn is a closed direction with double interior knots;
//! a sector is an open clamped one.
//!
//! The parametrisations (which direction is radial, angular, axial) are listed
//! in `docs/shapes.md`.

use std::f64::consts::{FRAC_1_SQRT_2, FRAC_PI_2, PI, TAU};

use crate::error::{check_finite, Dir, Error, Mismatch, Result};
use crate::tensor::{SplineInput, TensorSpline};

/// A circular arc of the unit circle from angle 0, as control coordinates
/// `(X, Y)`, weights and knots, and whether it closes.
#[derive(Debug, Clone)]
pub struct Arc {
    /// Control points on the unit circle's control polygon.
    pub xy: Vec<[f64; 2]>,
    /// Weights.
    pub w: Vec<f64>,
    /// Knots (periodic when `closed`).
    pub knots: Vec<f64>,
    /// A full turn.
    pub closed: bool,
}

/// `(cos θ, sin θ)`, exact at multiples of a quarter turn.
fn cis(theta: f64) -> [f64; 2] {
    let q = theta / FRAC_PI_2;
    if q == q.round() {
        match (q.round() as i64).rem_euclid(4) {
            0 => [1.0, 0.0],
            1 => [0.0, 1.0],
            2 => [-1.0, 0.0],
            _ => [0.0, -1.0],
        }
    } else {
        [theta.cos(), theta.sin()]
    }
}

/// The unit arc of `angle` radians (Piegl & Tiller A7.1 with at most a
/// quarter turn per rational quadratic piece). `angle == 2π` gives the closed
/// circle of four pieces: 8 control points, knots of multiplicity 2.
///
/// # Errors
/// An angle that is not finite or not in `(0, 2π]`.
pub fn unit_arc(angle: f64) -> Result<Arc> {
    if !(angle > 0.0 && angle <= TAU * (1.0 + 1e-15)) {
        return Err(Error::NotInInterval {
            param: "angle".into(),
            interval: "(0, 2 pi]",
            value: angle,
        });
    }
    if (angle - TAU).abs() <= 1e-12 {
        let s = FRAC_1_SQRT_2;
        let xy = vec![
            [1.0, 0.0],
            [1.0, 1.0],
            [0.0, 1.0],
            [-1.0, 1.0],
            [-1.0, 0.0],
            [-1.0, -1.0],
            [0.0, -1.0],
            [1.0, -1.0],
        ];
        let w = vec![1.0, s, 1.0, s, 1.0, s, 1.0, s];
        let knots = vec![
            -0.25, 0.0, 0.0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1.0, 1.0, 1.25, 1.25,
        ];
        return Ok(Arc {
            xy,
            w,
            knots,
            closed: true,
        });
    }
    let narcs = ((angle / FRAC_PI_2) - 1e-12).ceil().max(1.0) as usize;
    let d = angle / narcs as f64;
    let wm = (d / 2.0).cos();
    let mut xy = Vec::with_capacity(2 * narcs + 1);
    let mut w = Vec::with_capacity(2 * narcs + 1);
    for i in 0..narcs {
        let t0 = d * i as f64;
        xy.push(cis(t0));
        w.push(1.0);
        let m = cis(t0 + d / 2.0);
        xy.push([m[0] / wm, m[1] / wm]);
        w.push(wm);
    }
    xy.push(cis(angle));
    w.push(1.0);
    let mut knots = vec![0.0; 3];
    for i in 1..narcs {
        let k = i as f64 / narcs as f64;
        knots.push(k);
        knots.push(k);
    }
    knots.extend([1.0; 3]);
    Ok(Arc {
        xy,
        w,
        knots,
        closed: false,
    })
}

fn positive(name: &str, v: f64) -> Result<()> {
    if !(v > 0.0 && v.is_finite()) {
        return Err(Error::NotPositive {
            param: name.into(),
            value: v,
        });
    }
    Ok(())
}

fn solid(
    shape: [usize; 3],
    pts: &[f64],
    w: Option<&[f64]>,
    degree: [usize; 3],
    knots: [&[f64]; 3],
    closed: [bool; 3],
) -> Result<TensorSpline> {
    let deg = degree.map(|d| Some(d as i64));
    let kn = knots.map(Some);
    TensorSpline::new(SplineInput {
        ndir: 3,
        control_shape: &[shape[0], shape[1], shape[2], 3],
        control_points: pts,
        weights: w.map(|w| (&shape[..], w)),
        degree: &deg,
        knots: &kn,
        closed: &closed,
    })
}

const LINEAR: [f64; 4] = [0.0, 0.0, 1.0, 1.0];

/// An axis-aligned box with a corner at `origin` and edge lengths `size`:
/// trilinear, u, v, w along x, y, z.
///
/// # Errors
/// Non-positive or non-finite sizes, a non-finite origin.
pub fn make_box(origin: [f64; 3], size: [f64; 3]) -> Result<TensorSpline> {
    check_finite("origin", &origin, &[3])?;
    for (name, s) in ["size[0]", "size[1]", "size[2]"].iter().zip(size) {
        positive(name, s)?;
    }
    let mut pts = Vec::with_capacity(24);
    for i in 0..2 {
        for j in 0..2 {
            for k in 0..2 {
                pts.extend([
                    origin[0] + size[0] * i as f64,
                    origin[1] + size[1] * j as f64,
                    origin[2] + size[2] * k as f64,
                ]);
            }
        }
    }
    solid(
        [2, 2, 2],
        &pts,
        None,
        [1, 1, 1],
        [&LINEAR, &LINEAR, &LINEAR],
        [false; 3],
    )
}

/// A cylinder about the z axis from `z0` to `z0 + height`: solid when
/// `inner_radius == 0`, hollow otherwise, a sector for `angle < 2π`.
/// u radial (inner to outer, degree 1), v angular (the arc), w axial (degree 1).
///
/// # Errors
/// Radii with `0 <= inner < outer` broken, a non-positive height, a bad angle.
pub fn cylinder(
    radius: f64,
    inner_radius: f64,
    height: f64,
    angle: f64,
    z0: f64,
) -> Result<TensorSpline> {
    positive("radius", radius)?;
    positive("height", height)?;
    if !(inner_radius >= 0.0 && inner_radius < radius) {
        return Err(Error::InnerRadius {
            param: "inner_radius",
            outer_param: "radius",
            outer: radius,
            value: inner_radius,
        });
    }
    check_finite("z0", &[z0], &[1])?;
    let arc = unit_arc(angle)?;
    let nv = arc.xy.len();
    let mut pts = Vec::with_capacity(2 * nv * 2 * 3);
    let mut w = Vec::with_capacity(2 * nv * 2);
    for r in [inner_radius, radius] {
        for (xy, &wv) in arc.xy.iter().zip(&arc.w) {
            for z in [z0, z0 + height] {
                pts.extend([r * xy[0], r * xy[1], z]);
                w.push(wv);
            }
        }
    }
    solid(
        [2, nv, 2],
        &pts,
        Some(&w),
        [1, 2, 1],
        [&LINEAR, &arc.knots, &LINEAR],
        [false, arc.closed, false],
    )
}

/// The rule of a tube about an axis (the torus, the helix):
/// `0 <= inner_tube_radius < tube_radius < radius`, all finite, the outer two positive.
fn tube_radii(radius: f64, tube_radius: f64, inner_tube_radius: f64) -> Result<()> {
    positive("radius", radius)?;
    positive("tube_radius", tube_radius)?;
    if !(tube_radius < radius) {
        return Err(Error::NotSmaller {
            param: "tube_radius",
            bound_param: "radius",
            bound: radius,
            value: tube_radius,
        });
    }
    if !(inner_tube_radius >= 0.0 && inner_tube_radius < tube_radius) {
        return Err(Error::InnerRadius {
            param: "inner_tube_radius",
            outer_param: "tube_radius",
            outer: tube_radius,
            value: inner_tube_radius,
        });
    }
    Ok(())
}

/// A torus about the z axis with tube centre radius `major` and tube radius
/// `minor` (a hollow tube when `inner_minor > 0`), swept by `angle`.
/// u radial in the tube (degree 1), v around the tube (closed circle, from the
/// outer equator downwards), w around the z axis (the arc): right-handed,
/// `det J > 0` (with v upwards it was left-handed).
///
/// # Errors
/// `0 <= inner_minor < minor < major` broken, or a bad angle.
pub fn torus(major: f64, minor: f64, inner_minor: f64, angle: f64) -> Result<TensorSpline> {
    tube_radii(major, minor, inner_minor)?;
    let tube = unit_arc(TAU)?;
    let turn = unit_arc(angle)?;
    // the tube circle's control points in the (radial, z) half-plane
    turned_meridian(
        [inner_minor, minor],
        &tube,
        |rho, a| (major + rho * a[0], -rho * a[1]),
        &turn,
    )
}

/// The solid swept by a meridian section turning about the z axis along
/// `turn`: u between the two `radii` (degree 1), v along the meridian `arc`
/// (placed in the (radial, z) half-plane by `place(rho, xy)`), w along `turn`.
/// Each control point turns on its own circle, weights multiply.
fn turned_meridian(
    radii: [f64; 2],
    arc: &Arc,
    place: impl Fn(f64, [f64; 2]) -> (f64, f64),
    turn: &Arc,
) -> Result<TensorSpline> {
    let (nv, nw) = (arc.xy.len(), turn.xy.len());
    let mut pts = Vec::with_capacity(2 * nv * nw * 3);
    let mut w = Vec::with_capacity(2 * nv * nw);
    for rho in radii {
        for (a, &wa) in arc.xy.iter().zip(&arc.w) {
            let (x, z) = place(rho, *a);
            for (b, &wb) in turn.xy.iter().zip(&turn.w) {
                pts.extend([x * b[0], x * b[1], z]);
                w.push(wa * wb);
            }
        }
    }
    solid(
        [2, nv, nw],
        &pts,
        Some(&w),
        [1, 2, 2],
        [&LINEAR, &arc.knots, &turn.knots],
        [false, arc.closed, turn.closed],
    )
}

/// A solid ball of `radius` centred at the origin (a spherical shell when
/// `inner_radius > 0`). u radial (degree 1), v polar from the north pole to the
/// south pole (a half circle), w azimuthal (closed circle): right-handed,
/// `det J > 0` (from south to north it was left-handed).
///
/// # Errors
/// `0 <= inner_radius < radius` broken.
pub fn sphere(radius: f64, inner_radius: f64) -> Result<TensorSpline> {
    positive("radius", radius)?;
    if !(inner_radius >= 0.0 && inner_radius < radius) {
        return Err(Error::InnerRadius {
            param: "inner_radius",
            outer_param: "radius",
            outer: radius,
            value: inner_radius,
        });
    }
    let half = unit_arc(PI)?;
    let turn = unit_arc(TAU)?;
    // the half circle turned to run from (0, 1) to (0, -1) through (1, 0)
    turned_meridian(
        [inner_radius, radius],
        &half,
        |rho, a| (rho * a[1], rho * a[0]),
        &turn,
    )
}

/// The spline `s` (1 or 2 directions, points in 2-D or 3-D, lifted to z = 0)
/// with its control points as `(n..., 3)` and its weights.
fn lifted(s: &TensorSpline, what: &str) -> Result<(Vec<f64>, Vec<f64>)> {
    if s.ndir() > 2 {
        return Err(Error::WrongKind {
            param: what.into(),
            expected: "a curve or a surface in 2-D or 3-D",
            ndir: s.ndir(),
            dim: s.dim(),
        });
    }
    let dim = s.dim();
    if dim != 2 && dim != 3 {
        return Err(Error::WrongKind {
            param: what.into(),
            expected: "a curve or a surface in 2-D or 3-D",
            ndir: s.ndir(),
            dim,
        });
    }
    let pts: Vec<f64> = s
        .control_points()
        .chunks_exact(dim)
        .flat_map(|p| [p[0], p[1], if dim == 3 { p[2] } else { 0.0 }])
        .collect();
    let count = pts.len() / 3;
    let w = s
        .weights()
        .map_or_else(|| vec![1.0; count], <[f64]>::to_vec);
    Ok((pts, w))
}

/// Builds a spline with one more direction than `s`: `layers` control-point
/// layers (each `count * 3` values), weights per layer, degree and knots of
/// the new (last) direction.
fn stack(
    s: &TensorSpline,
    layers: &[Vec<f64>],
    weights: &[Vec<f64>],
    degree: usize,
    knots: &[f64],
    closed: bool,
    rational: bool,
) -> Result<TensorSpline> {
    let nd = s.ndir();
    let mut shape: Vec<usize> = s.directions().iter().map(|d| d.n()).collect();
    let count: usize = shape.iter().product();
    let m = layers.len();
    // interleave so that the new direction is the last (fastest) axis
    let mut pts = vec![0.0; count * m * 3];
    let mut w = vec![0.0; count * m];
    for (k, (layer, lw)) in layers.iter().zip(weights).enumerate() {
        for i in 0..count {
            pts[(i * m + k) * 3..(i * m + k) * 3 + 3].copy_from_slice(&layer[i * 3..i * 3 + 3]);
            w[i * m + k] = lw[i];
        }
    }
    shape.push(m);
    let mut cshape = shape.clone();
    cshape.push(3);
    let mut degrees: Vec<Option<i64>> = s
        .directions()
        .iter()
        .map(|d| Some(d.degree() as i64))
        .collect();
    degrees.push(Some(degree as i64));
    let mut kn: Vec<Option<&[f64]>> = s.directions().iter().map(|d| Some(d.knots())).collect();
    kn.push(Some(knots));
    let mut cl: Vec<bool> = s.directions().iter().map(|d| d.closed()).collect();
    cl.push(closed);
    TensorSpline::new(SplineInput {
        ndir: nd + 1,
        control_shape: &cshape,
        control_points: &pts,
        weights: if rational { Some((&shape, &w)) } else { None },
        degree: &degrees,
        knots: &kn,
        closed: &cl,
    })
}

/// Extrusion of a curve (to a surface) or a surface (to a solid) along
/// `vector`; the new last direction is linear with knots `[0, 0, 1, 1]`.
///
/// # Errors
/// A solid, points not in 2-D/3-D, a zero or non-finite vector.
pub fn extrude(s: &TensorSpline, vector: [f64; 3]) -> Result<TensorSpline> {
    check_finite("vector", &vector, &[3])?;
    if vector.iter().all(|&v| v == 0.0) {
        return Err(Error::ZeroVector {
            param: "vector".into(),
            value: vector.to_vec(),
        });
    }
    let (pts, w) = lifted(s, "surface")?;
    let moved: Vec<f64> = pts
        .chunks_exact(3)
        .flat_map(|p| [p[0] + vector[0], p[1] + vector[1], p[2] + vector[2]])
        .collect();
    stack(
        s,
        &[pts, moved],
        &[w.clone(), w],
        1,
        &LINEAR,
        false,
        s.is_rational(),
    )
}

/// Revolution of a curve or surface about the axis through `point` along
/// `axis` by `angle` (right-handed); the new last direction is the arc,
/// closed for a full turn. Points on the axis collapse (a degenerate face).
///
/// # Errors
/// A solid, a zero axis, a bad angle.
pub fn revolve(
    s: &TensorSpline,
    point: [f64; 3],
    axis: [f64; 3],
    angle: f64,
) -> Result<TensorSpline> {
    check_finite("axis_point", &point, &[3])?;
    check_finite("axis_direction", &axis, &[3])?;
    let norm = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    if !(norm > 0.0) {
        return Err(Error::ZeroVector {
            param: "axis_direction".into(),
            value: axis.to_vec(),
        });
    }
    let a = [axis[0] / norm, axis[1] / norm, axis[2] / norm];
    let arc = unit_arc(angle)?;
    let (pts, w) = lifted(s, "surface")?;
    let count = w.len();
    let mut layers = vec![Vec::with_capacity(count * 3); arc.xy.len()];
    let mut lw = vec![Vec::with_capacity(count); arc.xy.len()];
    for i in 0..count {
        let d = [
            pts[3 * i] - point[0],
            pts[3 * i + 1] - point[1],
            pts[3 * i + 2] - point[2],
        ];
        let z = d[0] * a[0] + d[1] * a[1] + d[2] * a[2];
        let e = [d[0] - z * a[0], d[1] - z * a[1], d[2] - z * a[2]];
        let r = (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt();
        let centre = [
            point[0] + z * a[0],
            point[1] + z * a[1],
            point[2] + z * a[2],
        ];
        let (eh, fh) = if r > 0.0 {
            let eh = [e[0] / r, e[1] / r, e[2] / r];
            let fh = [
                a[1] * eh[2] - a[2] * eh[1],
                a[2] * eh[0] - a[0] * eh[2],
                a[0] * eh[1] - a[1] * eh[0],
            ];
            (eh, fh)
        } else {
            ([0.0; 3], [0.0; 3])
        };
        for (k, (xy, &wk)) in arc.xy.iter().zip(&arc.w).enumerate() {
            for c in 0..3 {
                layers[k].push(centre[c] + r * (xy[0] * eh[c] + xy[1] * fh[c]));
            }
            lw[k].push(w[i] * wk);
        }
    }
    stack(s, &layers, &lw, 2, &arc.knots, arc.closed, true)
}

/// Checks that two splines can be joined by `what`: same kind, degrees,
/// knots, closedness and net shape.
fn check_compatible(
    a: &TensorSpline,
    b: &TensorSpline,
    what: &'static str,
    index: usize,
) -> Result<()> {
    let fail = |mismatch: Mismatch| {
        Err(Error::Incompatible {
            param: what,
            index,
            mismatch,
        })
    };
    if a.ndir() != b.ndir() {
        return fail(Mismatch::Directions {
            first: a.ndir(),
            this: b.ndir(),
        });
    }
    for (d, (x, y)) in a.directions().iter().zip(b.directions()).enumerate() {
        let dir = Dir::of(a.ndir(), d);
        if x.degree() != y.degree() {
            return fail(Mismatch::Degree {
                dir,
                first: x.degree(),
                this: y.degree(),
            });
        }
        if x.closed() != y.closed() {
            return fail(Mismatch::Closed {
                dir,
                first: x.closed(),
                this: y.closed(),
            });
        }
        if x.knots() != y.knots() {
            return fail(Mismatch::Knots { dir });
        }
    }
    Ok(())
}

/// The ruled solid (or surface) between `a` (at w = 0) and `b` (at w = 1).
///
/// # Errors
/// Splines that do not match (see `check_compatible`).
pub fn ruled(a: &TensorSpline, b: &TensorSpline) -> Result<TensorSpline> {
    check_compatible(a, b, "surfaces", 1)?;
    let (pa, wa) = lifted(a, "surface_a")?;
    let (pb, wb) = lifted(b, "surface_b")?;
    let rational = a.is_rational() || b.is_rational();
    // homogeneous interpolation keeps both ends exact
    stack(a, &[pa, pb], &[wa, wb], 1, &LINEAR, false, rational)
}

/// Solves `A X = B` (A `m x m` row-major, B `m x k`) by Gaussian elimination
/// with partial pivoting.
fn solve(mut a: Vec<f64>, mut b: Vec<f64>, m: usize, k: usize) -> Option<Vec<f64>> {
    for col in 0..m {
        let piv =
            (col..m).max_by(|&i, &j| a[i * m + col].abs().total_cmp(&a[j * m + col].abs()))?;
        if !(a[piv * m + col].abs() > 1e-300) {
            return None;
        }
        if piv != col {
            for c in 0..m {
                a.swap(piv * m + c, col * m + c);
            }
            for c in 0..k {
                b.swap(piv * k + c, col * k + c);
            }
        }
        let d = a[col * m + col];
        for r in col + 1..m {
            let f = a[r * m + col] / d;
            if f == 0.0 {
                continue;
            }
            for c in col..m {
                a[r * m + c] -= f * a[col * m + c];
            }
            for c in 0..k {
                b[r * k + c] -= f * b[col * k + c];
            }
        }
    }
    for col in (0..m).rev() {
        let d = a[col * m + col];
        for c in 0..k {
            let mut v = b[col * k + c];
            for r in col + 1..m {
                v -= a[col * m + r] * b[r * k + c];
            }
            b[col * k + c] = v / d;
        }
    }
    Some(b)
}

/// A solid (or surface) through the sections `items` in order: interpolation
/// of degree `degree` (lowered to `len - 1`) in the new last direction, at
/// parameters `params` (default: chord-length averages of the control nets,
/// on [0, 1]) with averaged knots (Piegl & Tiller eq. 9.8). Homogeneous
/// coordinates are interpolated, so every section is reproduced exactly.
///
/// # Errors
/// Fewer than two sections, sections that do not match, bad params, or
/// weights that the interpolation would make non-positive.
pub fn loft(
    items: &[&TensorSpline],
    degree: usize,
    params: Option<&[f64]>,
) -> Result<TensorSpline> {
    let m = items.len();
    if m < 2 {
        return Err(Error::TooFewItems {
            param: "surfaces".into(),
            min: 2,
            item: "sections",
            got: m,
        });
    }
    for (i, s) in items.iter().enumerate().skip(1) {
        check_compatible(items[0], s, "surfaces", i)?;
    }
    let lifted_all: Vec<(Vec<f64>, Vec<f64>)> = items
        .iter()
        .map(|s| lifted(s, "surfaces"))
        .collect::<Result<_>>()?;
    let count = lifted_all[0].1.len();
    let p = degree.min(m - 1);
    let t: Vec<f64> = match params {
        Some(t) => {
            if t.len() != m {
                return Err(Error::Shape {
                    param: "params".into(),
                    expected: format!("one value per section ({m})"),
                    got: vec![t.len()],
                });
            }
            check_finite("params", t, &[m])?;
            if let Some(index) = t.windows(2).position(|w| !(w[0] < w[1])) {
                return Err(Error::NotIncreasing {
                    param: "params".into(),
                    index,
                    a: t[index],
                    b: t[index + 1],
                });
            }
            t.to_vec()
        }
        None => {
            let mut d = vec![0.0; m];
            for k in 1..m {
                let (a, b) = (&lifted_all[k - 1].0, &lifted_all[k].0);
                let mean = a
                    .chunks_exact(3)
                    .zip(b.chunks_exact(3))
                    .map(|(x, y)| {
                        ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2) + (x[2] - y[2]).powi(2))
                            .sqrt()
                    })
                    .sum::<f64>()
                    / count as f64;
                if !(mean > 0.0) {
                    return Err(Error::CoincidentSections {
                        first: k - 1,
                        second: k,
                    });
                }
                d[k] = d[k - 1] + mean;
            }
            let total = d[m - 1];
            d.iter().map(|x| x / total).collect()
        }
    };
    // averaged knots on [t0, t_{m-1}]
    let mut knots = vec![t[0]; p + 1];
    for j in 1..m - p {
        knots.push(t[j..j + p].iter().sum::<f64>() / p as f64);
    }
    knots.extend(std::iter::repeat_n(t[m - 1], p + 1));
    let dir = crate::tensor::Direction::new(p, knots.clone(), m, false);
    // collocation matrix
    let mut a = vec![0.0; m * m];
    let mut sc = crate::basis::BasisScratch::new(p);
    let mut nb = vec![0.0; p + 1];
    for (k, &tk) in t.iter().enumerate() {
        let span = dir.span(tk);
        dir.basis_into(span, tk, &mut sc, &mut nb);
        for (i, &b) in nb.iter().enumerate() {
            a[k * m + span - p + i] = b;
        }
    }
    // right-hand sides: homogeneous (w x, w y, w z, w) of every control point
    let cols = count * 4;
    let mut rhs = vec![0.0; m * cols];
    for (k, (pts, w)) in lifted_all.iter().enumerate() {
        for i in 0..count {
            for c in 0..3 {
                rhs[k * cols + i * 4 + c] = w[i] * pts[3 * i + c];
            }
            rhs[k * cols + i * 4 + 3] = w[i];
        }
    }
    let x = solve(a, rhs, m, cols).ok_or(Error::SingularLoft { sections: m })?;
    let rational = items.iter().any(|s| s.is_rational());
    let mut layers = Vec::with_capacity(m);
    let mut lw = Vec::with_capacity(m);
    for k in 0..m {
        let mut layer = Vec::with_capacity(count * 3);
        let mut wl = Vec::with_capacity(count);
        for i in 0..count {
            if !rational {
                layer.extend_from_slice(&x[k * cols + i * 4..k * cols + i * 4 + 3]);
                wl.push(1.0);
                continue;
            }
            let h = x[k * cols + i * 4 + 3];
            if !(h > 0.0) {
                return Err(Error::LoftWeight {
                    weight: h,
                    point: i,
                    layer: k,
                });
            }
            for c in 0..3 {
                layer.push(x[k * cols + i * 4 + c] / h);
            }
            wl.push(h);
        }
        layers.push(layer);
        lw.push(wl);
    }
    stack(items[0], &layers, &lw, p, &knots, false, rational)
}

/// A surface of 2 directions from explicit control points `(n1, n2, 3)`.
fn surface(
    n1: usize,
    n2: usize,
    pts: &[f64],
    w: &[f64],
    degree: [usize; 2],
    knots: [&[f64]; 2],
    closed: [bool; 2],
) -> Result<TensorSpline> {
    TensorSpline::new(SplineInput {
        ndir: 2,
        control_shape: &[n1, n2, 3],
        control_points: pts,
        weights: Some((&[n1, n2], w)),
        degree: &[Some(degree[0] as i64), Some(degree[1] as i64)],
        knots: &[Some(knots[0]), Some(knots[1])],
        closed: &closed,
    })
}

/// A point of a path with its unit tangent and normal.
type Frame = ([f64; 3], [f64; 3], [f64; 3]);

/// Rotation-minimising frames along `path` at parameters `ts` (the double
/// reflection method of Wang, Juttler, Zheng and Liu, 2008): for each
/// parameter the point, the tangent T and the normal N (B = T x N).
fn frames(path: &TensorSpline, ts: &[f64]) -> Result<Vec<Frame>> {
    let pts = path.evaluate(ts)?;
    let ders = path.derivative(ts, &[1])?;
    let dim = path.dim();
    let get = |v: &[f64], k: usize| -> [f64; 3] {
        [
            v[k * dim],
            v[k * dim + 1],
            if dim == 3 { v[k * dim + 2] } else { 0.0 },
        ]
    };
    let unit = |v: [f64; 3]| -> Option<[f64; 3]> {
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        if n > 0.0 {
            Some([v[0] / n, v[1] / n, v[2] / n])
        } else {
            None
        }
    };
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let mut out = Vec::with_capacity(ts.len());
    let t0 = unit(get(&ders, 0)).ok_or(Error::ZeroTangent {
        param: "path",
        at: ts[0],
    })?;
    // any normal to the first tangent
    let helper = if t0[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let mut n = unit([
        helper[0] - dot(helper, t0) * t0[0],
        helper[1] - dot(helper, t0) * t0[1],
        helper[2] - dot(helper, t0) * t0[2],
    ])
    .unwrap_or([0.0, 0.0, 1.0]);
    let mut prev_x = get(&pts, 0);
    let mut prev_t = t0;
    out.push((prev_x, t0, n));
    for k in 1..ts.len() {
        let x = get(&pts, k);
        let t = unit(get(&ders, k)).ok_or(Error::ZeroTangent {
            param: "path",
            at: ts[k],
        })?;
        let v1 = [x[0] - prev_x[0], x[1] - prev_x[1], x[2] - prev_x[2]];
        let c1 = dot(v1, v1);
        if c1 > 0.0 {
            let f = 2.0 / c1;
            let rl = [
                n[0] - f * dot(v1, n) * v1[0],
                n[1] - f * dot(v1, n) * v1[1],
                n[2] - f * dot(v1, n) * v1[2],
            ];
            let tl = [
                prev_t[0] - f * dot(v1, prev_t) * v1[0],
                prev_t[1] - f * dot(v1, prev_t) * v1[1],
                prev_t[2] - f * dot(v1, prev_t) * v1[2],
            ];
            let v2 = [t[0] - tl[0], t[1] - tl[1], t[2] - tl[2]];
            let c2 = dot(v2, v2);
            n = if c2 > 0.0 {
                let g = 2.0 / c2;
                [
                    rl[0] - g * dot(v2, rl) * v2[0],
                    rl[1] - g * dot(v2, rl) * v2[1],
                    rl[2] - g * dot(v2, rl) * v2[2],
                ]
            } else {
                rl
            };
        }
        out.push((x, t, n));
        prev_x = x;
        prev_t = t;
    }
    Ok(out)
}

/// The section surface swept along `path`: copies of the section placed at
/// `sections` parameters of the path, in rotation-minimising frames (the
/// section's x, y, z along the normal N, the binormal B and the tangent T),
/// lofted with cubic interpolation at the path's own parameters. An
/// approximation: it is exact at the placed sections.
///
/// # Errors
/// A path that is not a 2-D or 3-D curve, a zero tangent, fewer than 2 sections.
pub fn sweep(section: &TensorSpline, path: &TensorSpline, sections: usize) -> Result<TensorSpline> {
    if path.ndir() != 1 || !(2..=3).contains(&path.dim()) {
        return Err(Error::WrongKind {
            param: "path".into(),
            expected: "a curve in 2-D or 3-D",
            ndir: path.ndir(),
            dim: path.dim(),
        });
    }
    if sections < 2 {
        return Err(Error::BelowMinimum {
            param: "sections".into(),
            min: 2,
            value: sections.try_into().unwrap_or(i64::MAX),
        });
    }
    let (pts, w) = lifted(section, "section")?;
    let (lo, hi) = path.directions()[0].domain();
    let ts: Vec<f64> = (0..sections)
        .map(|k| {
            if k + 1 == sections {
                hi
            } else {
                lo + (hi - lo) * k as f64 / (sections - 1) as f64
            }
        })
        .collect();
    let fr = frames(path, &ts)?;
    let shape: Vec<usize> = section.directions().iter().map(|d| d.n()).collect();
    let mut placed = Vec::with_capacity(sections);
    for (x, t, n) in &fr {
        let b = [
            t[1] * n[2] - t[2] * n[1],
            t[2] * n[0] - t[0] * n[2],
            t[0] * n[1] - t[1] * n[0],
        ];
        let moved: Vec<f64> = pts
            .chunks_exact(3)
            .flat_map(|p| (0..3).map(move |c| x[c] + p[0] * n[c] + p[1] * b[c] + p[2] * t[c]))
            .collect();
        let mut cshape = shape.clone();
        cshape.push(3);
        let deg: Vec<Option<i64>> = section
            .directions()
            .iter()
            .map(|d| Some(d.degree() as i64))
            .collect();
        let kn: Vec<Option<&[f64]>> = section
            .directions()
            .iter()
            .map(|d| Some(d.knots()))
            .collect();
        let cl: Vec<bool> = section.directions().iter().map(|d| d.closed()).collect();
        placed.push(TensorSpline::new(SplineInput {
            ndir: section.ndir(),
            control_shape: &cshape,
            control_points: &moved,
            weights: if section.is_rational() {
                Some((&shape, &w))
            } else {
                None
            },
            degree: &deg,
            knots: &kn,
            closed: &cl,
        })?);
    }
    let refs: Vec<&TensorSpline> = placed.iter().collect();
    loft(&refs, 3, Some(&ts))
}

/// The paper's solid helix: a disk (or ring) of radius `tube_radius` in the
/// meridian plane, turned about the z axis at distance `radius` while it rises
/// `pitch` per turn, for `turns` turns. No NURBS is exactly this solid, so it
/// is lofted (cubic in w) through exact rational sections, doubling their
/// number until the largest deviation measured on a dense parameter grid is at
/// most `tolerance`. Returns the solid and that measured deviation.
///
/// u radial in the tube, v around the tube (closed, from the outside
/// downwards), w along the helix: right-handed, `det J > 0`.
///
/// # Errors
/// Sizes out of range, or a tolerance that 4096 sections per turn do not meet.
pub fn helix(
    radius: f64,
    tube_radius: f64,
    inner_tube_radius: f64,
    pitch: f64,
    turns: f64,
    tolerance: f64,
) -> Result<(TensorSpline, f64)> {
    tube_radii(radius, tube_radius, inner_tube_radius)?;
    positive("turns", turns)?;
    positive("tolerance", tolerance)?;
    check_finite("pitch", &[pitch], &[1])?;
    let tube = unit_arc(TAU)?;
    let nv = tube.xy.len();
    let total = TAU * turns;
    let rise = pitch / TAU;
    // the meridian disk: (radial distance, height) control points and weights
    let mut disk = Vec::with_capacity(2 * nv);
    let mut dw = Vec::with_capacity(2 * nv);
    for rho in [inner_tube_radius, tube_radius] {
        for (a, &wa) in tube.xy.iter().zip(&tube.w) {
            disk.push((radius + rho * a[0], -rho * a[1]));
            dw.push(wa);
        }
    }
    let section = |theta: f64| -> Result<TensorSpline> {
        let (c, s) = (theta.cos(), theta.sin());
        let pts: Vec<f64> = disk
            .iter()
            .flat_map(|&(x, z)| [x * c, x * s, z + rise * theta])
            .collect();
        surface(
            2,
            nv,
            &pts,
            &dw,
            [1, 2],
            [&LINEAR, &tube.knots],
            [false, true],
        )
    };
    // the exact meridian disk, to measure against
    let flat: Vec<f64> = disk.iter().flat_map(|&(x, z)| [x, z]).collect();
    let meridian = TensorSpline::new(SplineInput {
        ndir: 2,
        control_shape: &[2, nv, 2],
        control_points: &flat,
        weights: Some((&[2, nv], &dw)),
        degree: &[Some(1), Some(2)],
        knots: &[Some(&LINEAR), Some(&tube.knots)],
        closed: &[false, true],
    })?;
    let mut per_turn = 8usize;
    loop {
        let sections = (per_turn as f64 * turns).ceil();
        // each section's net, the lofted solid's and the loft's work, 8 times over
        let per_section = 2 * nv * 4 * 8 * 8;
        if !(sections <= (crate::limits::max_bytes() / per_section) as f64) {
            return Err(Error::TooLarge {
                param: "turns".into(),
                what: format!("the helix ({sections} sections of {per_turn} per turn)"),
                bytes: sections * per_section as f64,
                limit: crate::limits::max_bytes(),
                advice: "",
            });
        }
        let k = (sections as usize).max(4);
        let thetas: Vec<f64> = (0..=k).map(|i| total * i as f64 / k as f64).collect();
        let secs: Vec<TensorSpline> = thetas.iter().map(|&t| section(t)).collect::<Result<_>>()?;
        let refs: Vec<&TensorSpline> = secs.iter().collect();
        let params: Vec<f64> = (0..=k).map(|i| i as f64 / k as f64).collect();
        let solid = loft(&refs, 3, Some(&params))?;
        let dev = helix_deviation(&solid, &meridian, total, rise, 6)?;
        if dev <= tolerance {
            return Ok((solid, dev));
        }
        if per_turn >= 4096 {
            return Err(Error::ToleranceNotReached {
                tolerance,
                sections: per_turn,
                deviation: dev,
            });
        }
        per_turn *= 2;
    }
}

/// Largest distance between `solid(u, v, w)` and the true helical solid at the
/// same parameters (`w` maps linearly to the angle), on a grid of `per_span`
/// samples per section interval in w and 24 around the tube.
pub(crate) fn helix_deviation(
    solid: &TensorSpline,
    meridian: &TensorSpline,
    total: f64,
    rise: f64,
    per_span: usize,
) -> Result<f64> {
    let nw = solid.directions()[2].n();
    let m = (nw.saturating_sub(1)).max(1) * per_span + 1;
    let us = [0.0, 0.5, 1.0];
    let vs: Vec<f64> = (0..24).map(|i| f64::from(i) / 24.0).collect();
    let ws: Vec<f64> = (0..m).map(|i| i as f64 / (m - 1) as f64).collect();
    let grid = solid.evaluate_grid(&[&us, &vs, &ws], None)?;
    let disk = meridian.evaluate_grid(&[&us, &vs], None)?;
    let mut worst = 0.0f64;
    for (a, _) in us.iter().enumerate() {
        for (b, _) in vs.iter().enumerate() {
            let (x, z) = (
                disk[(a * vs.len() + b) * 2],
                disk[(a * vs.len() + b) * 2 + 1],
            );
            for (g, &w) in ws.iter().enumerate() {
                let th = total * w;
                let want = [x * th.cos(), x * th.sin(), z + rise * th];
                let o = ((a * vs.len() + b) * ws.len() + g) * 3;
                let d = ((grid[o] - want[0]).powi(2)
                    + (grid[o + 1] - want[1]).powi(2)
                    + (grid[o + 2] - want[2]).powi(2))
                .sqrt();
                worst = worst.max(d);
            }
        }
    }
    Ok(worst)
}
