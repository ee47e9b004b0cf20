//! Measuring solids: Gauss quadrature over knot spans (volume, centroid,
//! quadrature rules for user integrands), the Jacobian determinant and a
//! validity report per knot-span cell, and point inversion by Newton's method.

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::limits::{check, try_filled, try_with_capacity};
use crate::tensor::{Direction, TensorSpline};

/// Gauss-Legendre nodes and weights on [-1, 1] (Newton on the Legendre
/// recurrence, to machine precision). Costs `O(n^2)` operations.
///
/// # Errors
/// [`Error::OutOfMemory`] when the `2 n` values cannot be allocated.
pub fn gauss_legendre(n: usize) -> Result<(Vec<f64>, Vec<f64>)> {
    if n > MAX_GAUSS_POINTS {
        return Err(Error::AboveMaximum {
            param: "points_per_span".into(),
            max: MAX_GAUSS_POINTS as i64,
            value: n.try_into().unwrap_or(i64::MAX),
        });
    }
    let mut x = try_filled(n, 0.0)?;
    let mut w = try_filled(n, 0.0)?;
    for i in 0..n.div_ceil(2) {
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 0.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let pn = if n == 1 { z } else { p1 };
            let pm = if n == 1 { 1.0 } else { p0 };
            dp = n as f64 * (z * pn - pm) / (z * z - 1.0);
            let dz = pn / dp;
            z -= dz;
            if dz.abs() <= 1e-16 {
                break;
            }
        }
        x[i] = -z;
        x[n - 1 - i] = z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
        w[n - 1 - i] = w[i];
    }
    if n % 2 == 1 {
        x[n / 2] = 0.0;
    }
    Ok((x, w))
}

/// The non-empty knot spans of a direction's domain, as `(a, b)`.
fn spans(dir: &Direction) -> impl Iterator<Item = (f64, f64)> + '_ {
    (dir.degree..dir.n_net())
        .map(|s| (dir.knots[s], dir.knots[s + 1]))
        .filter(|(a, b)| a < b)
}

/// Parameters and weights of a composite Gauss rule with `nq` points on every
/// non-empty knot span of a direction's domain.
fn composite(dir: &Direction, nq: usize) -> Result<(Vec<f64>, Vec<f64>)> {
    let (gx, gw) = gauss_legendre(nq)?;
    let n = spans(dir).count().saturating_mul(nq);
    let mut t = try_with_capacity(n)?;
    let mut w = try_with_capacity(n)?;
    for (a, b) in spans(dir) {
        let (h, m) = ((b - a) / 2.0, (a + b) / 2.0);
        for (x, wx) in gx.iter().zip(&gw) {
            t.push(m + h * x);
            w.push(h * wx);
        }
    }
    Ok((t, w))
}

fn det3(j: &[f64]) -> f64 {
    j[0] * (j[4] * j[8] - j[5] * j[7]) - j[1] * (j[3] * j[8] - j[5] * j[6])
        + j[2] * (j[3] * j[7] - j[4] * j[6])
}

/// `|J e_u| |J e_v| |J e_w|`: Hadamard's bound on `|det J|`, and the scale of
/// its rounding error.
fn column_product(j: &[f64]) -> f64 {
    (0..3)
        .map(|c| (j[c] * j[c] + j[3 + c] * j[3 + c] + j[6 + c] * j[6 + c]).sqrt())
        .product()
}

/// Bytes per point of a composite rule on the grid: the Jacobian (9), its
/// determinant, the point (3), the parameters (3) and the weight.
const RULE_BYTES: usize = 17 * 8;

/// What [`TensorSpline::volume_centroid`] sums over a rule.
#[derive(Default)]
struct Moments {
    /// `int |det J|`.
    volume: f64,
    /// `int x |det J|`.
    moment: [f64; 3],
    /// `int |J e_u| |J e_v| |J e_w|`.
    hadamard: f64,
    /// `int 1` over the parameter box.
    measure: f64,
    /// `int x` over the parameter box.
    param_moment: [f64; 3],
}

/// A quadrature rule on a solid: physical points and weights `|det J| dw`.
#[derive(Debug, Clone)]
pub struct Quadrature {
    /// Parameters `(u, v, w)`, 3 per point.
    pub params: Vec<f64>,
    /// Physical points, 3 per point.
    pub points: Vec<f64>,
    /// Weights: Gauss weight times `|det J|`.
    pub weights: Vec<f64>,
}

/// The composite rules of the three directions, the Jacobians and the points
/// on their grid.
struct Rule {
    /// Per direction: parameters and Gauss weights.
    axes: [(Vec<f64>, Vec<f64>); 3],
    /// Nine values per grid point.
    jac: Vec<f64>,
    /// Three values per grid point.
    points: Vec<f64>,
}

impl Rule {
    /// The weight of grid point `(a, b, c)` without the Jacobian.
    fn weight(&self, a: usize, b: usize, c: usize) -> f64 {
        self.axes[0].1[a] * self.axes[1].1[b] * self.axes[2].1[c]
    }
    fn dims(&self) -> [usize; 3] {
        [0, 1, 2].map(|d| self.axes[d].0.len())
    }
}

impl TensorSpline {
    fn require_solid(&self, what: &'static str) -> Result<()> {
        if self.ndir != 3 || self.dim != 3 {
            return Err(Error::NeedsKind {
                op: what,
                expected: "a solid in 3-D",
                ndir: self.ndir,
                dim: self.dim,
            });
        }
        Ok(())
    }

    /// Determinant of the Jacobian at each row of `params` (solids in 3-D).
    ///
    /// # Errors
    /// Not a solid in 3-D, bad parameters, a result above the size limit.
    pub fn jacobian_determinant(&self, params: &[f64]) -> Result<Vec<f64>> {
        self.require_solid("jacobian_determinant")?;
        check("params", "the Jacobians", &[params.len() / 3, 10], 8)?;
        let j = self.jacobian(params)?;
        let mut out = try_with_capacity(j.len() / 9)?;
        out.extend(j.chunks_exact(9).map(det3));
        Ok(out)
    }

    /// `det J` on the tensor grid of three parameter arrays (separable).
    ///
    /// # Errors
    /// Not a solid in 3-D, parameters outside the domain, a grid above the
    /// size limit.
    pub fn jacobian_determinant_grid(&self, g: [&[f64]; 3]) -> Result<Vec<f64>> {
        self.require_solid("jacobian_determinant")?;
        check(
            "grid",
            "the Jacobians",
            &[g[0].len(), g[1].len(), g[2].len(), 10],
            8,
        )?;
        self.det_grid(g)
    }

    /// `det J` on the tensor grid of the three parameter arrays, separably.
    fn det_grid(&self, g: [&[f64]; 3]) -> Result<Vec<f64>> {
        // J[i][j] = d x_i / d u_j, row-major, nine values per grid point
        let jac = self.jacobian_grid(&g)?;
        let mut out = try_filled(jac.len() / 9, 0.0)?;
        out.par_iter_mut()
            .zip(jac.par_chunks_exact(9))
            .for_each(|(d, j)| *d = det3(j));
        Ok(out)
    }

    /// The composite rule with `nq[d]` points per span of direction d, with
    /// the Jacobians and points on its grid (`param` names the argument that
    /// sets `nq` in messages).
    fn rule(&self, nq: [usize; 3], param: &str) -> Result<Rule> {
        if let Some(d) = nq.iter().position(|&q| q == 0) {
            return Err(Error::BelowMinimum {
                param: format!("{param} ({})", crate::error::Dir::of(3, d)),
                min: 1,
                value: 0,
            });
        }
        // the size first (the Gauss rules themselves are 2 nq values each)
        let counts = [0, 1, 2].map(|d| spans(&self.dirs[d]).count().saturating_mul(nq[d]));
        check(param, "the quadrature rule", &counts, RULE_BYTES)?;
        check(
            param,
            "the Gauss rule",
            &[nq.iter().copied().max().unwrap_or(0), 4],
            8,
        )?;
        let axes = [
            composite(&self.dirs[0], nq[0])?,
            composite(&self.dirs[1], nq[1])?,
            composite(&self.dirs[2], nq[2])?,
        ];
        let g = [
            axes[0].0.as_slice(),
            axes[1].0.as_slice(),
            axes[2].0.as_slice(),
        ];
        let jac = self.jacobian_grid(&g)?;
        let mut points = try_filled(jac.len() / 3, 0.0)?;
        self.evaluate_grid_into(&g, None, &mut points)?;
        Ok(Rule { axes, jac, points })
    }

    /// A composite Gauss rule with `nq[d]` points per knot span of direction d.
    ///
    /// # Errors
    /// Not a solid in 3-D, a zero count, a rule above the size limit
    /// (`points_per_span`), or memory the system refuses.
    pub fn quadrature(&self, nq: [usize; 3]) -> Result<Quadrature> {
        self.require_solid("quadrature")?;
        let rule = self.rule(nq, "points_per_span")?;
        let [mu, mv, mw] = rule.dims();
        let n = rule.points.len() / 3;
        let mut params = try_with_capacity(n * 3)?;
        let mut weights = try_with_capacity(n)?;
        for a in 0..mu {
            for b in 0..mv {
                for c in 0..mw {
                    let k = (a * mv + b) * mw + c;
                    params.extend([rule.axes[0].0[a], rule.axes[1].0[b], rule.axes[2].0[c]]);
                    weights.push(rule.weight(a, b, c) * det3(&rule.jac[9 * k..9 * k + 9]).abs());
                }
            }
        }
        Ok(Quadrature {
            params,
            points: rule.points,
            weights,
        })
    }

    /// The default of [`Self::quadrature`]: per direction `2 p + 1` points
    /// per span (exact for `det J` of a polynomial solid), plus
    /// [`RATIONAL_EXTRA_POINTS`] for a rational one.
    pub fn default_quadrature_points(&self) -> [usize; 3] {
        self.base_order(if self.is_rational() {
            RATIONAL_EXTRA_POINTS
        } else {
            0
        })
    }

    /// The default tolerance of [`Self::invert`]: [`INVERT_RELATIVE_TOL`]
    /// times the size of the control net (its largest coordinate, at least 1).
    pub fn default_invert_tol(&self) -> f64 {
        INVERT_RELATIVE_TOL * self.net_size()
    }

    /// The size of the control net the tolerances scale with: its largest
    /// coordinate, at least 1.
    fn net_size(&self) -> f64 {
        self.control_points()
            .iter()
            .fold(1.0f64, |m, x| m.max(x.abs()))
    }

    /// The validity of a solid from [`Self::cell_jacobians`] with `samples`
    /// interior points per direction and cell: its orientation (the sign of
    /// the `det J` of larger magnitude), the cells folded (whose interior
    /// samples do not all have that sign beyond [`DET_RELATIVE_TOL`] times the
    /// net's size cubed) and the degenerate ones (whose `|det J|` vanishes to
    /// that tolerance on the boundary: a collapsed face, axis or pole).
    ///
    /// # Errors
    /// As [`Self::cell_jacobians`].
    pub fn validity(&self, samples: usize) -> Result<Validity> {
        let cells = self.cell_jacobians(samples)?;
        let lo = cells
            .iter()
            .fold(f64::INFINITY, |m, c| m.min(c.min_interior));
        let hi = cells
            .iter()
            .fold(f64::NEG_INFINITY, |m, c| m.max(c.max_interior));
        // the sign of the larger magnitude; with one sign throughout, that
        // sign (`hi.abs() >= lo.abs()` called a constant det J = -1 positive)
        let orientation: i8 = if lo + hi >= 0.0 { 1 } else { -1 };
        let size = self.net_size();
        let eps = DET_RELATIVE_TOL * size * size * size;
        let folded: Vec<usize> = (0..cells.len())
            .filter(|&i| {
                let c = &cells[i];
                if orientation > 0 {
                    !(c.min_interior > eps)
                } else {
                    !(c.max_interior < -eps)
                }
            })
            .collect();
        let degenerate = (0..cells.len())
            .filter(|&i| cells[i].min_abs_boundary <= eps)
            .collect();
        Ok(Validity {
            valid: folded.is_empty(),
            orientation,
            min_det: lo,
            max_det: hi,
            folded,
            degenerate,
            cells,
        })
    }

    /// Points per span that integrate `det J` and `x det J` exactly for a
    /// polynomial solid (`2 p + 1`), plus `extra`.
    fn base_order(&self, extra: usize) -> [usize; 3] {
        [0, 1, 2].map(|d| 2 * self.dirs[d].degree + 1 + extra)
    }

    /// Volume and centroid: exact Gauss quadrature for polynomial solids; for
    /// rational ones the rule is refined until two successive volumes agree to
    /// 1e-15 relative.
    ///
    /// A degenerate solid (all of it on a plane or a line, a collapsed box)
    /// has volume 0, or the rounding-level value the rule gives: the integral
    /// of `|det J|` is then at most `64 eps` times that of Hadamard's bound
    /// `|J e_u| |J e_v| |J e_w|`. Its centre of mass is undefined; the
    /// centroid returned for it is the mean of the points over the parameter
    /// box (`int r du dv dw / int du dv dw`), which is the limit of the
    /// centroids for a solid squashed by an affine map.
    ///
    /// # Errors
    /// Not a solid in 3-D, a rule above the size limit, or memory the system
    /// refuses.
    pub fn volume_centroid(&self) -> Result<(f64, [f64; 3])> {
        self.require_solid("volume")?;
        let integrate = |nq: [usize; 3]| -> Result<Moments> {
            let rule = self.rule(nq, "volume")?;
            let [mu, mv, mw] = rule.dims();
            let mut s = Moments::default();
            for a in 0..mu {
                for b in 0..mv {
                    for c in 0..mw {
                        let k = (a * mv + b) * mw + c;
                        let j = &rule.jac[9 * k..9 * k + 9];
                        let g = rule.weight(a, b, c);
                        let w = g * det3(j).abs();
                        s.volume += w;
                        s.hadamard += g * column_product(j);
                        s.measure += g;
                        for x in 0..3 {
                            s.moment[x] += w * rule.points[3 * k + x];
                            s.param_moment[x] += g * rule.points[3 * k + x];
                        }
                    }
                }
            }
            Ok(s)
        };
        let mut extra = 0;
        let mut s = integrate(self.base_order(0))?;
        if self.is_rational() {
            loop {
                extra += 3;
                let s2 = integrate(self.base_order(extra))?;
                let done = (s2.volume - s.volume).abs() <= 1e-15 * s2.volume.abs() || extra >= 30;
                s = s2;
                if done {
                    break;
                }
            }
        }
        let v = s.volume;
        if !(v > 64.0 * f64::EPSILON * s.hadamard) {
            // degenerate: no centre of mass; the parametric mean instead
            return Ok((v, s.param_moment.map(|x| x / s.measure)));
        }
        Ok((v, s.moment.map(|x| x / v)))
    }

    /// Per knot-span cell: the smallest and largest `det J` at `k^3` interior
    /// Gauss points, where the smallest sits, and the smallest `|det J|` on the
    /// cell's corners and face centres.
    ///
    /// # Errors
    /// Not a solid in 3-D, `k = 0`, a grid above the size limit (`samples`),
    /// or memory the system refuses.
    pub fn cell_jacobians(&self, k: usize) -> Result<Vec<CellJacobian>> {
        self.require_solid("validity_report")?;
        if k == 0 {
            return Err(Error::BelowMinimum {
                param: "samples".into(),
                min: 1,
                value: 0,
            });
        }
        let per = k.saturating_add(3);
        let counts = [0, 1, 2].map(|d| spans(&self.dirs[d]).count().saturating_mul(per));
        // the grid's Jacobians and determinants
        check("samples", "the det J samples", &counts, 10 * 8)?;
        // sample parameters: per span, its two ends, its midpoint and k Gauss points
        let (gx, _) = gauss_legendre(k)?;
        let mut axes = Vec::with_capacity(3);
        for d in 0..3 {
            let mut t = try_with_capacity(counts[d])?;
            let mut starts = Vec::new();
            for (a, b) in spans(&self.dirs[d]) {
                starts.push((t.len(), a, b));
                t.extend([a, (a + b) / 2.0, b]);
                t.extend(gx.iter().map(|x| (a + b) / 2.0 + (b - a) / 2.0 * x));
            }
            axes.push((t, starts));
        }
        let g = [
            axes[0].0.as_slice(),
            axes[1].0.as_slice(),
            axes[2].0.as_slice(),
        ];
        let det = self.det_grid(g)?;
        let (mv, mw) = (g[1].len(), g[2].len());
        let cells = [0, 1, 2].map(|d| axes[d].1.len());
        let mut out = try_with_capacity(cells[0] * cells[1] * cells[2])?;
        for (i, &(su, ua, ub)) in axes[0].1.iter().enumerate() {
            for (j, &(sv, va, vb)) in axes[1].1.iter().enumerate() {
                for (l, &(sw, wa, wb)) in axes[2].1.iter().enumerate() {
                    let mut c = CellJacobian {
                        index: [i, j, l],
                        bounds: [(ua, ub), (va, vb), (wa, wb)],
                        min_interior: f64::INFINITY,
                        max_interior: f64::NEG_INFINITY,
                        argmin: [0.0; 3],
                        min_abs_boundary: f64::INFINITY,
                    };
                    for a in 0..per {
                        for b in 0..per {
                            for e in 0..per {
                                let v = det[((su + a) * mv + sv + b) * mw + sw + e];
                                let interior = a >= 3 && b >= 3 && e >= 3;
                                if interior {
                                    if v < c.min_interior {
                                        c.min_interior = v;
                                        c.argmin = [g[0][su + a], g[1][sv + b], g[2][sw + e]];
                                    }
                                    c.max_interior = c.max_interior.max(v);
                                } else if a < 3 && b < 3 && e < 3 {
                                    c.min_abs_boundary = c.min_abs_boundary.min(v.abs());
                                }
                            }
                        }
                    }
                    out.push(c);
                }
            }
        }
        Ok(out)
    }

    /// Parameters of physical points: for each point `x` the parameters of the
    /// closest point of the solid that a safeguarded Gauss-Newton iteration
    /// reaches from the nearest samples of a grid (further starts when the
    /// first does not converge), always inside the domain. Returns per point
    /// `(u, v, w)`, whether `|r(u, v, w) - x| <= tol`, and that distance,
    /// which is always finite (one beyond the largest float is reported as
    /// `f64::MAX`).
    ///
    /// Near a collapsed face (an axis, a pole, a torus's centre circle) the
    /// Jacobian's columns along the collapsed directions shrink with the
    /// distance to the face, so plain Newton (or a regularised normal
    /// equation, as before) loses those directions and stops at the face.
    /// Here (docs/accuracy.md, "Point inversion"):
    ///
    /// - the step is the least-squares solution of `J dx = -r` with the
    ///   columns of `J` equilibrated, by a one-sided Jacobi SVD (accurate for
    ///   such graded columns, Demmel & Veselic 1992); a column below an
    ///   eighth of its rounding noise (`16 eps |r(u)|_inf / h`, `h` the span
    ///   width) is left out, as at the face itself, and one below the noise
    ///   too if the step fails;
    /// - a backtracking line search accepts only a smaller `|r - x|` (and
    ///   shortens a step that decreases it poorly, as Gauss-Newton overshoots
    ///   where the closest point is far); when no step length helps, the
    ///   smallest singular directions are left out in turn;
    /// - a step leaving the domain stops half way to the bound, unless the
    ///   face there is not collapsed or the point is reached there: then it
    ///   ends on the bound, and a direction at its bound whose step pushes
    ///   out is held there (the closest point of a point outside);
    /// - the starts are the nearest points of a grid strictly inside the
    ///   spans, 4 per span (fewer, equally spaced, when that makes more than
    ///   2^15 points). The nearest start can lie on the far side of a
    ///   collapsed face (curvature along the face outweighs the angle around
    ///   it); the iteration then ends on the face, with the directions along
    ///   it lost, and restarts once from the nearest of the points just off
    ///   the face with the lost directions at every grid value;
    /// - the iteration runs until `|r - x| <= 2 eps |x|_inf` or no step
    ///   decreases the distance: to rounding, not to a small step.
    ///
    /// Points and the net are scaled by a power of two when they are beyond
    /// 2^500, so no difference overflows.
    ///
    /// # Errors
    /// Not a solid in 3-D, points not in rows of 3 or not finite, a bad
    /// tolerance, a sample grid that cannot be allocated.
    pub fn invert(&self, points: &[f64], tol: f64) -> Result<Vec<Inversion>> {
        self.require_solid("invert")?;
        if !points.len().is_multiple_of(3) {
            return Err(Error::ValuesPerPoint {
                param: "points".into(),
                per: 3,
                got: points.len(),
            });
        }
        crate::error::check_finite("points", points, &[points.len() / 3, 3])?;
        if !(tol > 0.0 && tol.is_finite()) {
            return Err(Error::NotPositive {
                param: "tol".into(),
                value: tol,
            });
        }
        let starts = Starts::new(self)?;
        check(
            "points",
            "the inversions",
            &[points.len() / 3],
            size_of::<Inversion>(),
        )?;
        let mut out = try_with_capacity(points.len() / 3)?;
        let mut block = Vec::new();
        for (b, chunk) in points.chunks(3 * INVERT_BLOCK).enumerate() {
            if b > 0 {
                crate::limits::check_interrupt()?;
            }
            chunk
                .par_chunks_exact(3)
                .map(|p| starts.invert_one(self, [p[0], p[1], p[2]], tol))
                .collect_into_vec(&mut block);
            out.append(&mut block);
        }
        Ok(out)
    }
}

/// Gauss points per span at most: exact for polynomials of degree 2047, far
/// beyond any spline's (the rule's Newton iteration costs O(n^2)).
pub const MAX_GAUSS_POINTS: usize = 1024;

/// Points inverted between two questions to the interrupt hook.
const INVERT_BLOCK: usize = 8192;

/// Points of the start grid at most (768 KiB; each point to invert is
/// compared with all of them).
const MAX_STARTS: usize = 1 << 15;
/// Newton iterations per start at most.
const MAX_ITER: usize = 100;
/// Halvings of a step in the line search.
const HALVINGS: usize = 20;
/// A Jacobian column is rounding noise below this many `eps |r(u)|_inf / h`
/// (measured on the exact shapes at their collapsed faces, also moved from
/// the origin: at most 4).
const NOISE: f64 = 16.0;
/// A direction is lost at a collapsed face when its Jacobian column is below
/// this many times its noise: the iteration then restarts off the face.
const LOST: f64 = 1e4;
/// Samples per lost direction tried by a restart, at most.
const RESTART_SAMPLES: usize = 64;
/// Starts per point at most.
const STARTS: usize = 6;

/// The start grid of [`TensorSpline::invert`] and what the iteration needs
/// of the solid.
pub(crate) struct Starts {
    axes: [Vec<f64>; 3],
    samples: Vec<f64>,
    dom: [(f64, f64); 3],
    closed: [bool; 3],
    /// The largest coordinate of the control net: the scale of rounding in
    /// evaluated points.
    size: f64,
}

impl Starts {
    pub(crate) fn new(s: &TensorSpline) -> Result<Self> {
        let dirs = &s.dirs;
        let spans = |d: usize| {
            let dir = &dirs[d];
            (dir.degree..dir.n_net())
                .filter(|&k| dir.knots[k] < dir.knots[k + 1])
                .count()
        };
        let counts = [0, 1, 2].map(|d| spans(d).saturating_mul(4));
        let total = counts.iter().fold(1usize, |a, &n| a.saturating_mul(n));
        let axes = if total <= MAX_STARTS {
            // 4 samples inside every span, none on a span boundary, so that no
            // start sits on a collapsed face (an axis or a pole)
            [0, 1, 2].map(|d| {
                let dir = &dirs[d];
                let mut t = Vec::with_capacity(counts[d]);
                for k in dir.degree..dir.n_net() {
                    let (a, b) = (dir.knots[k], dir.knots[k + 1]);
                    if a < b {
                        for q in 0..4 {
                            t.push(a + (b - a) * (f64::from(q) + 0.5) / 4.0);
                        }
                    }
                }
                t
            })
        } else {
            // many spans: fewer samples, equally spaced, the budget shared out
            // from the direction with the fewest
            let mut n = counts;
            let mut order = [0, 1, 2];
            order.sort_by_key(|&d| counts[d]);
            let mut budget = MAX_STARTS as f64;
            for (i, &d) in order.iter().enumerate() {
                let share = budget.powf(1.0 / (3 - i) as f64).floor();
                n[d] = counts[d].min(share as usize).max(1);
                budget /= n[d] as f64;
            }
            [0, 1, 2].map(|d| {
                let (lo, hi) = dirs[d].domain();
                (0..n[d])
                    .map(|i| lo + (hi - lo) * (i as f64 + 0.5) / n[d] as f64)
                    .collect()
            })
        };
        // at most MAX_STARTS points
        let mut samples = try_filled(axes[0].len() * axes[1].len() * axes[2].len() * 3, 0.0)?;
        let g = [axes[0].as_slice(), axes[1].as_slice(), axes[2].as_slice()];
        s.evaluate_grid_into(&g, None, &mut samples)?;
        let size = s
            .control_points()
            .iter()
            .fold(0.0f64, |m, &x| m.max(x.abs()));
        Ok(Self {
            axes,
            samples,
            dom: [0, 1, 2].map(|d| dirs[d].domain()),
            closed: [0, 1, 2].map(|d| dirs[d].closed),
            size,
        })
    }

    /// The grid parameters of sample `i`.
    fn sample_params(&self, i: usize) -> [f64; 3] {
        let (mv, mw) = (self.axes[1].len(), self.axes[2].len());
        [
            self.axes[0][i / (mv * mw)],
            self.axes[1][(i / mw) % mv],
            self.axes[2][i % mw],
        ]
    }

    pub(crate) fn invert_one(&self, s: &TensorSpline, p: [f64; 3], tol: f64) -> Inversion {
        // one power of two for the point and the net, so that no difference
        // (nor its square) overflows
        let big = p.iter().fold(self.size, |m, &x| m.max(x.abs()));
        let unit = if big < 2f64.powi(500) {
            1.0
        } else {
            2f64.powi(-600)
        };
        let pc = p.map(|x| x * unit);
        let mut best = [(f64::INFINITY, usize::MAX); STARTS];
        for (i, q) in self.samples.chunks_exact(3).enumerate() {
            let d = (0..3).map(|c| (q[c] * unit - pc[c]).powi(2)).sum::<f64>();
            if d < best[STARTS - 1].0 {
                best[STARTS - 1] = (d, i);
                best.sort_by(|a, b| a.0.total_cmp(&b.0));
            }
        }
        let it = Iteration {
            s,
            st: self,
            pc,
            unit,
            floor: 2.0 * f64::EPSILON * pc.iter().fold(0.0f64, |m, &x| m.max(x.abs())),
        };
        // the nearest sample is the fallback (it is a point of the solid)
        let mut params = self.sample_params(best[0].1.min(self.samples.len() / 3 - 1));
        let mut dist = it.eval(&params).map_or(f64::MAX, |e| e.1);
        for &(_, i) in best.iter().filter(|b| b.1 != usize::MAX) {
            let (mut x, mut d) = it.run(self.sample_params(i));
            if d > it.floor {
                // stopped on a collapsed face: once more from its other side
                if let Some((y, e)) = it.restart(&x, d).map(|y| it.run(y)) {
                    if e < d {
                        (x, d) = (y, e);
                    }
                }
            }
            if d < dist {
                params = x;
                dist = d;
            }
            if dist / unit <= tol {
                break;
            }
        }
        let distance = (dist / unit).min(f64::MAX);
        Inversion {
            params,
            converged: distance <= tol,
            distance,
        }
    }
}

/// The Gauss-Newton iteration for one point, in units of `unit`.
struct Iteration<'a> {
    s: &'a TensorSpline,
    st: &'a Starts,
    /// The point, scaled.
    pc: [f64; 3],
    unit: f64,
    /// Rounding level of the distance: the iteration stops below it.
    floor: f64,
}

impl Iteration<'_> {
    /// The residual `r(x) - p` and its length, scaled.
    fn eval(&self, x: &[f64; 3]) -> Option<([f64; 3], f64)> {
        let mut v = [0.0; 3];
        self.s.evaluate_into(x, &mut v).ok()?;
        let r = [0, 1, 2].map(|c| v[c] * self.unit - self.pc[c]);
        let d = norm3(r);
        d.is_finite().then_some((r, d))
    }

    /// The Jacobian at `x` (where the residual is `r`), scaled, and the
    /// rounding noise of each column: `NOISE eps |r(u)|_inf / h`, `h` the
    /// width of the knot span of `x` in that direction (the error of the
    /// homogeneous sums scales with the coordinates summed and `1 / h`).
    fn jacobian(&self, x: &[f64; 3], r: &[f64; 3]) -> Option<([f64; 9], [f64; 3])> {
        let mut j = [0.0; 9];
        self.s.jacobian_into(x, &mut j).ok()?;
        let j = j.map(|v| v * self.unit);
        let mag = (0..3).fold(0.0f64, |m, c| m.max((r[c] + self.pc[c]).abs()));
        let noise = [0, 1, 2].map(|c| {
            let dir = &self.s.dirs[c];
            let k = dir.span(x[c]);
            let h = dir.knots[k + 1] - dir.knots[k];
            NOISE * f64::EPSILON * mag / h
        });
        j.iter().all(|v| v.is_finite()).then_some((j, noise))
    }

    /// Gauss-Newton from `x` to rounding, or until no step decreases the
    /// distance: the parameters reached and their distance (scaled).
    fn run(&self, mut x: [f64; 3]) -> ([f64; 3], f64) {
        let Some((mut r, mut dist)) = self.eval(&x) else {
            return (x, f64::INFINITY);
        };
        let (dom, closed) = (&self.st.dom, self.st.closed);
        for _ in 0..MAX_ITER {
            if dist <= self.floor {
                break;
            }
            let Some((j, noise)) = self.jacobian(&x, &r) else {
                break;
            };
            // columns down to an eighth of their noise level take part first
            // (a real but small column corrects its direction to the end);
            // then only those above it, then fewer singular directions
            let quiet = noise.map(|n| n / 8.0);
            // a direction at its bound whose step pushes out is held there
            let mut free = [true; 3];
            for _ in 0..3 {
                let Some(dx) = ls_step(&j, &r, free, quiet, 0) else {
                    break;
                };
                let mut changed = false;
                for c in 0..3 {
                    let out =
                        (x[c] <= dom[c].0 && dx[c] < 0.0) || (x[c] >= dom[c].1 && dx[c] > 0.0);
                    if free[c] && !closed[c] && out {
                        free[c] = false;
                        changed = true;
                    }
                }
                if !changed {
                    break;
                }
            }
            let kept = |floor: [f64; 3]| {
                [0, 1, 2].map(|c| free[c] && norm3([j[c], j[3 + c], j[6 + c]]) > floor[c])
            };
            let mut moved = None;
            for (k, (floor, drop)) in [(quiet, 0), (noise, 0), (noise, 1), (noise, 2)]
                .into_iter()
                .enumerate()
            {
                if k == 1 && kept(quiet) == kept(noise) {
                    continue; // the same step again
                }
                let Some(dx) = ls_step(&j, &r, free, floor, drop) else {
                    break;
                };
                moved = self.line_search(&x, &dx, dist);
                if moved.is_some() {
                    break;
                }
            }
            let Some((y, ry, dy)) = moved else {
                break;
            };
            x = y;
            r = ry;
            dist = dy;
        }
        (x, dist)
    }

    /// The first of `x + t dx` (t = 1, 1/2, ...; a step leaving the domain
    /// cut as [`TensorSpline::invert`] says) closer to the point than `dist`.
    fn line_search(
        &self,
        x: &[f64; 3],
        dx: &[f64; 3],
        dist: f64,
    ) -> Option<([f64; 3], [f64; 3], f64)> {
        let (dom, closed) = (&self.st.dom, self.st.closed);
        // the largest t <= 1 that keeps the open directions inside
        let mut t_max = 1.0f64;
        for c in 0..3 {
            if closed[c] || dx[c] == 0.0 {
                continue;
            }
            let room = if dx[c] < 0.0 {
                x[c] - dom[c].0
            } else {
                dom[c].1 - x[c]
            };
            if room < t_max * dx[c].abs() {
                t_max = room.max(0.0) / dx[c].abs();
            }
        }
        let place = |t: f64| -> Option<[f64; 3]> {
            let mut y = [0.0; 3];
            for c in 0..3 {
                let v = x[c] + t * dx[c];
                if !v.is_finite() {
                    return None;
                }
                let (lo, hi) = dom[c];
                y[c] = if closed[c] {
                    lo + (v - lo).rem_euclid(hi - lo)
                } else {
                    v
                }
                // rounding only: t keeps the open directions inside
                .clamp(lo, hi);
            }
            Some(y)
        };
        let closer = |y: [f64; 3], than: f64| -> Option<([f64; 3], [f64; 3], f64)> {
            let (ry, dy) = self.eval(&y)?;
            (dy < than).then_some((y, ry, dy))
        };
        let better = |y: [f64; 3]| closer(y, dist);
        let mut t = 1.0;
        if t_max < 1.0 {
            // the full step ends on the bound (clamped), where the face is kept
            // only if it is not collapsed or the point is reached there
            let mut y = [0.0; 3];
            let mut hit = [false; 3];
            for c in 0..3 {
                let v = x[c] + dx[c];
                let (lo, hi) = dom[c];
                if !v.is_finite() {
                    return None;
                }
                y[c] = if closed[c] {
                    lo + (v - lo).rem_euclid(hi - lo)
                } else {
                    hit[c] = !(lo < v && v < hi);
                    v
                }
                .clamp(lo, hi);
            }
            if let Some(found) = better(y) {
                if found.2 <= self.floor || !self.collapsed(&y, &found.1, hit) {
                    return Some(found);
                }
            }
            t = 0.5 * t_max;
        }
        for _ in 0..HALVINGS {
            let y = place(t)?;
            if y == *x {
                return None; // the step is below the parameters' rounding
            }
            if let Some(mut found) = better(y) {
                // a poor decrease (Gauss-Newton overshooting where the residual
                // at the closest point is large): shorter steps while they are better
                for _ in 0..4 {
                    if !(found.2 > 0.25 * dist) {
                        break;
                    }
                    t *= 0.5;
                    match place(t).and_then(|y| closer(y, found.2)) {
                        Some(f) => found = f,
                        None => break,
                    }
                }
                return Some(found);
            }
            t *= 0.5;
        }
        None
    }

    /// A start off the collapsed face that the iteration stopped at, `x` at
    /// `dist` from the point: the directions lost there (Jacobian column at
    /// most `LOST` times its noise) take every value of the start grid, and
    /// each open direction whose bound is within `dist` of `x` (the face) is
    /// set `dist` away from it; the nearest of these points. Starting there,
    /// on the point's side of the face, the iteration does not meet the face
    /// again. `None` when nothing is lost or no face is near.
    fn restart(&self, x: &[f64; 3], dist: f64) -> Option<[f64; 3]> {
        let (r, _) = self.eval(x)?;
        let (j, noise) = self.jacobian(x, &r)?;
        let (dom, closed) = (&self.st.dom, self.st.closed);
        let n = [0, 1, 2].map(|c| norm3([j[c], j[3 + c], j[6 + c]]));
        let lost = [0, 1, 2].map(|c| !(n[c] > LOST * noise[c]));
        let mut base = *x;
        let mut near_face = false;
        for c in 0..3 {
            if lost[c] || closed[c] {
                continue;
            }
            let (lo, hi) = dom[c];
            let off = dist / n[c];
            if (x[c] - lo) * n[c] <= dist {
                base[c] = (lo + off).min(hi);
                near_face = true;
            } else if (hi - x[c]) * n[c] <= dist {
                base[c] = (hi - off).max(lo);
                near_face = true;
            }
        }
        if !near_face || !lost.iter().any(|&l| l) {
            return None;
        }
        // the values of the lost directions: the grid's (every k-th of many)
        let values = [0, 1, 2].map(|c| {
            let a = &self.st.axes[c];
            if lost[c] {
                let k = a.len().div_ceil(RESTART_SAMPLES).max(1);
                a.iter().step_by(k).copied().collect()
            } else {
                vec![base[c]]
            }
        });
        let mut best: Option<([f64; 3], f64)> = None;
        for &a in &values[0] {
            for &b in &values[1] {
                for &g in &values[2] {
                    let y = [a, b, g];
                    if let Some((_, d)) = self.eval(&y) {
                        if best.is_none_or(|(_, bd)| d < bd) {
                            best = Some((y, d));
                        }
                    }
                }
            }
        }
        best.map(|(y, _)| y)
    }

    /// Whether the face (or edge) through `y` of the directions `hit` is
    /// collapsed: a direction along it has a Jacobian column at its rounding
    /// noise, or two are parallel.
    fn collapsed(&self, y: &[f64; 3], r: &[f64; 3], hit: [bool; 3]) -> bool {
        let Some((j, noise)) = self.jacobian(y, r) else {
            return true;
        };
        let col = |c: usize| [j[c], j[3 + c], j[6 + c]];
        let along: Vec<usize> = (0..3).filter(|&c| !hit[c]).collect();
        if along.iter().any(|&c| !(norm3(col(c)) > noise[c])) {
            return true;
        }
        if let [a, b] = along[..] {
            let (p, q) = (col(a), col(b));
            let cross = [
                p[1] * q[2] - p[2] * q[1],
                p[2] * q[0] - p[0] * q[2],
                p[0] * q[1] - p[1] * q[0],
            ];
            return !(norm3(cross) > 1e-8 * norm3(p) * norm3(q));
        }
        false
    }
}

/// `|r|`, without overflow or underflow in the squares.
fn norm3(r: [f64; 3]) -> f64 {
    let m = r.iter().fold(0.0f64, |m, &x| m.max(x.abs()));
    if !(m > 0.0) || !m.is_finite() {
        return m;
    }
    if m > 1e-150 && m < 1e150 {
        return (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
    }
    let s = r.map(|x| x / m);
    m * (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt()
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The least-squares step `dx` minimising `|J dx + r|` over the `free`
/// directions, by a one-sided Jacobi SVD (Hestenes) of `J` with unit columns:
/// columns not above their `noise` are left out (their step is 0), singular
/// values below `64 eps` of the largest are treated as zero, and the `drop`
/// smallest of the rest are left out too. `None` when no direction remains.
fn ls_step(
    j: &[f64; 9],
    r: &[f64; 3],
    free: [bool; 3],
    noise: [f64; 3],
    drop: usize,
) -> Option<[f64; 3]> {
    let mut a = [[0.0; 3]; 3];
    let mut idx = [0usize; 3];
    let mut scale = [0.0; 3];
    let mut k = 0;
    for c in 0..3 {
        let col = [j[c], j[3 + c], j[6 + c]];
        let n = norm3(col);
        if free[c] && n > noise[c] && n.is_finite() {
            a[k] = col.map(|x| x / n);
            idx[k] = c;
            scale[k] = n;
            k += 1;
        }
    }
    if k == 0 {
        return None;
    }
    // A V = U S: rotate column pairs until they are orthogonal
    let mut v = [[0.0; 3]; 3];
    for (i, row) in v.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for _ in 0..30 {
        let mut rotated = false;
        for i in 0..k {
            for l in i + 1..k {
                let (alpha, beta, gamma) =
                    (dot(&a[i], &a[i]), dot(&a[l], &a[l]), dot(&a[i], &a[l]));
                if !(gamma.abs() > f64::EPSILON * (alpha * beta).sqrt()) {
                    continue;
                }
                rotated = true;
                let zeta = (beta - alpha) / (2.0 * gamma);
                let t = zeta.signum() / (zeta.abs() + zeta.hypot(1.0));
                let cs = 1.0 / t.hypot(1.0);
                let sn = cs * t;
                for x in 0..3 {
                    let (p, q) = (a[i][x], a[l][x]);
                    a[i][x] = cs * p - sn * q;
                    a[l][x] = sn * p + cs * q;
                    let (p, q) = (v[x][i], v[x][l]);
                    v[x][i] = cs * p - sn * q;
                    v[x][l] = sn * p + cs * q;
                }
            }
        }
        if !rotated {
            break;
        }
    }
    let sigma = [0, 1, 2].map(|i| if i < k { norm3(a[i]) } else { 0.0 });
    let mut order = [0usize, 1, 2];
    order[..k].sort_by(|&x, &y| sigma[y].total_cmp(&sigma[x]));
    let top = sigma[order[0]];
    let rank = order[..k]
        .iter()
        .filter(|&&i| sigma[i] > 64.0 * f64::EPSILON * top)
        .count();
    if rank <= drop {
        return None;
    }
    // y = sum over the kept singular triples of (u_i . -r) / s_i v_i, with u_i = a_i / s_i
    let mut y = [0.0; 3];
    for &i in &order[..rank - drop] {
        let coef = -dot(&a[i], r) / (sigma[i] * sigma[i]);
        for x in 0..k {
            y[x] += coef * v[x][i];
        }
    }
    let mut dx = [0.0; 3];
    for x in 0..k {
        dx[idx[x]] = y[x] / scale[x];
    }
    dx.iter().all(|d| d.is_finite()).then_some(dx)
}

/// Gauss points per span that [`TensorSpline::default_quadrature_points`]
/// adds for a rational solid.
pub const RATIONAL_EXTRA_POINTS: usize = 6;

/// The default tolerance of [`TensorSpline::invert`], relative to the size
/// of the control net.
pub const INVERT_RELATIVE_TOL: f64 = 1e-12;

/// The tolerance on `det J` of [`TensorSpline::validity`], relative to the
/// size of the control net cubed.
pub const DET_RELATIVE_TOL: f64 = 1e-12;

/// The validity of a solid ([`TensorSpline::validity`]).
#[derive(Debug, Clone)]
pub struct Validity {
    /// No cell is folded.
    pub valid: bool,
    /// +1 for `det J > 0` (right-handed), -1 for negative.
    pub orientation: i8,
    /// The smallest interior `det J` over all cells.
    pub min_det: f64,
    /// The largest interior `det J` over all cells.
    pub max_det: f64,
    /// Indices in `cells` of the folded cells.
    pub folded: Vec<usize>,
    /// Indices in `cells` of the cells with a degenerate boundary.
    pub degenerate: Vec<usize>,
    /// Every cell's statistics.
    pub cells: Vec<CellJacobian>,
}

impl Validity {
    /// The classification a report states: `"folded"` when a cell is folded
    /// (not valid), `"left-handed"` when no cell is folded but `det J < 0`
    /// (a valid solid, negatively oriented: IGA codes expect `det J > 0`;
    /// reversing one direction makes it right-handed), else `"valid"`.
    pub fn status(&self) -> &'static str {
        if !self.valid {
            "folded"
        } else if self.orientation < 0 {
            "left-handed"
        } else {
            "valid"
        }
    }
}

/// `det J` statistics of one knot-span cell.
#[derive(Debug, Clone)]
pub struct CellJacobian {
    /// Span index per direction (counting non-empty spans).
    pub index: [usize; 3],
    /// Parameter bounds per direction.
    pub bounds: [(f64, f64); 3],
    /// Smallest `det J` at interior sample points.
    pub min_interior: f64,
    /// Largest `det J` at interior sample points.
    pub max_interior: f64,
    /// Where the smallest interior value sits.
    pub argmin: [f64; 3],
    /// Smallest `|det J|` at corners, edge and face midpoints.
    pub min_abs_boundary: f64,
}

/// The result of inverting one point.
#[derive(Debug, Clone, Copy)]
pub struct Inversion {
    /// The parameters found (the closest ones when not converged).
    pub params: [f64; 3],
    /// Whether `|r(params) - point| <= tol`.
    pub converged: bool,
    /// `|r(params) - point|`.
    pub distance: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The defaults and the validity classification live here, not in
    /// Python: a torus (a collapsed centre circle, right-handed) is valid
    /// with degenerate cells; a box is valid without, and reversed it is
    /// left-handed; the defaults follow the degree, the weights and the
    /// net's size.
    #[test]
    fn validity_and_defaults_are_the_cores() {
        let t = crate::shapes::torus(3.0, 1.0, 0.0, std::f64::consts::TAU).unwrap();
        let v = t.validity(4).unwrap();
        assert!(v.valid && v.folded.is_empty(), "{v:?}");
        assert_eq!((v.orientation, v.status()), (1, "valid"));
        assert_eq!(v.degenerate.len(), v.cells.len());
        assert!(v.min_det > 0.0 && v.min_det <= v.max_det);
        let b = crate::shapes::make_box([0.0; 3], [2.0, 5.0, 1.0]).unwrap();
        let v = b.validity(2).unwrap();
        assert!(v.valid && v.degenerate.is_empty() && v.orientation == 1);
        let r = b.reverse(0).unwrap().validity(2).unwrap();
        assert_eq!(
            (r.valid, r.orientation, r.status()),
            (true, -1, "left-handed")
        );
        assert_eq!(b.default_invert_tol(), 5.0 * INVERT_RELATIVE_TOL);
        let [p, q, r] = [0, 1, 2].map(|d| t.dirs[d].degree);
        assert_eq!(
            t.default_quadrature_points(),
            [p, q, r].map(|p| 2 * p + 1 + RATIONAL_EXTRA_POINTS)
        );
        assert_eq!(b.default_quadrature_points(), [3, 3, 3]);
        assert_eq!(b.edges().unwrap().len(), 12);
    }

    #[test]
    fn gauss_rules_integrate_polynomials_exactly() {
        for n in 1..12 {
            let (x, w) = gauss_legendre(n).unwrap();
            for k in 0..2 * n {
                let got: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(k as i32)).sum();
                let want = if k % 2 == 1 {
                    0.0
                } else {
                    2.0 / (k as f64 + 1.0)
                };
                assert!((got - want).abs() < 1e-14, "n={n} k={k}: {got} vs {want}");
            }
        }
    }
}
