//! Measuring solids: Gauss quadrature over knot spans (volume, centroid,
//! quadrature rules for user integrands), the Jacobian determinant and a
//! validity report per knot-span cell, and point inversion by Newton's method.

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::tensor::TensorSpline;

/// Gauss-Legendre nodes and weights on [-1, 1] (Newton on the Legendre
/// recurrence, to machine precision).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n.div_ceil(2) {
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 0.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, z);
            if n == 0 {
                break;
            }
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
    (x, w)
}

/// Parameters and weights of a composite Gauss rule with `nq` points on every
/// non-empty knot span of a direction's domain.
fn composite(knots: &[f64], degree: usize, n_net: usize, nq: usize) -> (Vec<f64>, Vec<f64>) {
    let (gx, gw) = gauss_legendre(nq);
    let mut t = Vec::new();
    let mut w = Vec::new();
    for s in degree..n_net {
        let (a, b) = (knots[s], knots[s + 1]);
        if !(a < b) {
            continue;
        }
        let (h, m) = ((b - a) / 2.0, (a + b) / 2.0);
        for (x, wx) in gx.iter().zip(&gw) {
            t.push(m + h * x);
            w.push(h * wx);
        }
    }
    (t, w)
}

fn det3(j: &[f64]) -> f64 {
    j[0] * (j[4] * j[8] - j[5] * j[7]) - j[1] * (j[3] * j[8] - j[5] * j[6])
        + j[2] * (j[3] * j[7] - j[4] * j[6])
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

impl TensorSpline {
    fn require_solid(&self, what: &str) -> Result<()> {
        if self.ndir != 3 || self.dim != 3 {
            return Err(Error::Invalid {
                param: what.into(),
                message: format!(
                    "needs a solid in 3-D, got {} direction(s) in dimension {}",
                    self.ndir, self.dim
                ),
            });
        }
        Ok(())
    }

    /// Determinant of the Jacobian at each row of `params` (solids in 3-D).
    ///
    /// # Errors
    /// Not a solid in 3-D, or bad parameters.
    pub fn jacobian_determinant(&self, params: &[f64]) -> Result<Vec<f64>> {
        self.require_solid("jacobian_determinant")?;
        let j = self.jacobian(params)?;
        Ok(j.chunks_exact(9).map(det3).collect())
    }

    /// `det J` on the tensor grid of three parameter arrays (separable).
    ///
    /// # Errors
    /// Not a solid in 3-D, or parameters outside the domain.
    pub fn jacobian_determinant_grid(&self, g: [&[f64]; 3]) -> Result<Vec<f64>> {
        self.require_solid("jacobian_determinant")?;
        self.det_grid(g)
    }

    /// `det J` on the tensor grid of the three parameter arrays, separably.
    fn det_grid(&self, g: [&[f64]; 3]) -> Result<Vec<f64>> {
        // J[i][j] = d x_i / d u_j, row-major, nine values per grid point
        let jac = self.jacobian_grid(&g)?;
        Ok(jac.par_chunks_exact(9).map(det3).collect())
    }

    /// A composite Gauss rule with `nq[d]` points per knot span of direction d.
    ///
    /// # Errors
    /// Not a solid in 3-D.
    pub fn quadrature(&self, nq: [usize; 3]) -> Result<Quadrature> {
        self.require_solid("quadrature")?;
        let rules: Vec<(Vec<f64>, Vec<f64>)> = (0..3)
            .map(|d| {
                let dir = &self.dirs[d];
                composite(&dir.knots, dir.degree, dir.n_net(), nq[d].max(1))
            })
            .collect();
        let g = [
            rules[0].0.as_slice(),
            rules[1].0.as_slice(),
            rules[2].0.as_slice(),
        ];
        let det = self.det_grid(g)?;
        let points = self.evaluate_grid(&g, None)?;
        let (mu, mv, mw) = (g[0].len(), g[1].len(), g[2].len());
        let mut params = Vec::with_capacity(det.len() * 3);
        let mut weights = Vec::with_capacity(det.len());
        for a in 0..mu {
            for b in 0..mv {
                for c in 0..mw {
                    params.extend([g[0][a], g[1][b], g[2][c]]);
                    weights.push(
                        rules[0].1[a]
                            * rules[1].1[b]
                            * rules[2].1[c]
                            * det[(a * mv + b) * mw + c].abs(),
                    );
                }
            }
        }
        Ok(Quadrature {
            params,
            points,
            weights,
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
    /// # Errors
    /// Not a solid in 3-D, or a zero volume.
    pub fn volume_centroid(&self) -> Result<(f64, [f64; 3])> {
        self.require_solid("volume")?;
        let integrate = |q: &Quadrature| {
            let mut v = 0.0;
            let mut m = [0.0; 3];
            for (i, w) in q.weights.iter().enumerate() {
                v += w;
                for c in 0..3 {
                    m[c] += w * q.points[3 * i + c];
                }
            }
            (v, m)
        };
        let mut extra = 0;
        let (mut v, mut m) = integrate(&self.quadrature(self.base_order(0))?);
        if self.is_rational() {
            loop {
                extra += 3;
                let (v2, m2) = integrate(&self.quadrature(self.base_order(extra))?);
                let done = (v2 - v).abs() <= 1e-15 * v2.abs() || extra >= 30;
                v = v2;
                m = m2;
                if done {
                    break;
                }
            }
        }
        if !(v > 0.0) {
            return Err(Error::Invalid {
                param: "solid".into(),
                message: format!("has zero volume ({v})"),
            });
        }
        Ok((v, [m[0] / v, m[1] / v, m[2] / v]))
    }

    /// Per knot-span cell: the smallest and largest `det J` at `k^3` interior
    /// Gauss points, where the smallest sits, and the smallest `|det J|` on the
    /// cell's corners and face centres.
    ///
    /// # Errors
    /// Not a solid in 3-D.
    pub fn cell_jacobians(&self, k: usize) -> Result<Vec<CellJacobian>> {
        self.require_solid("validity_report")?;
        let k = k.max(2);
        // sample parameters: per span, its two ends, its midpoint and k Gauss points
        let mut axes = Vec::new();
        for d in 0..3 {
            let dir = &self.dirs[d];
            let (gx, _) = gauss_legendre(k);
            let mut t = Vec::new();
            let mut spans = Vec::new();
            for s in dir.degree..dir.n_net() {
                let (a, b) = (dir.knots[s], dir.knots[s + 1]);
                if !(a < b) {
                    continue;
                }
                let start = t.len();
                t.push(a);
                t.push((a + b) / 2.0);
                t.push(b);
                for x in &gx {
                    t.push((a + b) / 2.0 + (b - a) / 2.0 * x);
                }
                spans.push((start, a, b));
            }
            axes.push((t, spans));
        }
        let g = [
            axes[0].0.as_slice(),
            axes[1].0.as_slice(),
            axes[2].0.as_slice(),
        ];
        let det = self.det_grid(g)?;
        let (mv, mw) = (g[1].len(), g[2].len());
        let per = 3 + k;
        let mut out = Vec::new();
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

    /// Parameters of physical points by Newton's method from the nearest of a
    /// sampled grid (several starts if the first fails), clamped to the domain.
    /// Returns per point `(u, v, w)`, whether it converged to within `tol` and
    /// the remaining distance.
    ///
    /// # Errors
    /// Not a solid in 3-D, non-finite points, a bad tolerance.
    pub fn invert(&self, points: &[f64], tol: f64) -> Result<Vec<Inversion>> {
        self.require_solid("invert")?;
        crate::error::check_finite("points", points, &[points.len() / 3, 3])?;
        if !(tol > 0.0 && tol.is_finite()) {
            return Err(Error::Invalid {
                param: "tol".into(),
                message: format!("must be positive, got {tol}"),
            });
        }
        // start grid: 4 samples inside every span, none on a span boundary, so
        // that no start sits on a collapsed face (an axis or a pole), where the
        // Jacobian is singular and Newton cannot leave
        let axes: Vec<Vec<f64>> = (0..3)
            .map(|d| {
                let dir = &self.dirs[d];
                let mut t = Vec::new();
                for s in dir.degree..dir.n_net() {
                    let (a, b) = (dir.knots[s], dir.knots[s + 1]);
                    if a < b {
                        for q in 0..4 {
                            t.push(a + (b - a) * (f64::from(q) + 0.5) / 4.0);
                        }
                    }
                }
                t
            })
            .collect();
        let g = [axes[0].as_slice(), axes[1].as_slice(), axes[2].as_slice()];
        let samples = self.evaluate_grid(&g, None)?;
        let (mv, mw) = (g[1].len(), g[2].len());
        let domains = [
            self.dirs[0].domain(),
            self.dirs[1].domain(),
            self.dirs[2].domain(),
        ];
        let closed = [
            self.dirs[0].closed,
            self.dirs[1].closed,
            self.dirs[2].closed,
        ];
        let out = points
            .par_chunks_exact(3)
            .map(|p| {
                // the six nearest samples as starts
                let mut best: [(f64, usize); 6] = [(f64::INFINITY, 0); 6];
                for (i, s) in samples.chunks_exact(3).enumerate() {
                    let d = (s[0] - p[0]).powi(2) + (s[1] - p[1]).powi(2) + (s[2] - p[2]).powi(2);
                    if d < best[5].0 {
                        best[5] = (d, i);
                        best.sort_by(|a, b| a.0.total_cmp(&b.0));
                    }
                }
                let mut result = Inversion {
                    params: [0.0; 3],
                    converged: false,
                    distance: f64::INFINITY,
                };
                for &(d, i) in &best {
                    if !d.is_finite() {
                        continue;
                    }
                    let start = [g[0][i / (mv * mw)], g[1][(i / mw) % mv], g[2][i % mw]];
                    let r = self.newton(p, start, &domains, closed, tol);
                    if r.distance < result.distance {
                        result = r;
                    }
                    if result.converged {
                        break;
                    }
                }
                result
            })
            .collect();
        Ok(out)
    }

    fn newton(
        &self,
        p: &[f64],
        start: [f64; 3],
        dom: &[(f64, f64); 3],
        closed: [bool; 3],
        tol: f64,
    ) -> Inversion {
        let mut x = start;
        let eval = |x: &[f64; 3]| -> Option<([f64; 3], f64)> {
            let v = self.evaluate(x).ok()?;
            let r = [v[0] - p[0], v[1] - p[1], v[2] - p[2]];
            Some((r, (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt()))
        };
        // take `y` when it is closer to the target than the current iterate
        let accept = |y: &[f64; 3], x: &mut [f64; 3], r: &mut [f64; 3], dist: &mut f64| -> bool {
            match eval(y) {
                Some((ry, dy)) if dy < *dist => {
                    *x = *y;
                    *r = ry;
                    *dist = dy;
                    true
                }
                _ => false,
            }
        };
        let Some((mut r, mut dist)) = eval(&x) else {
            return Inversion {
                params: x,
                converged: false,
                distance: f64::INFINITY,
            };
        };
        // iterate past the tolerance, to the accuracy float64 allows
        for _ in 0..60 {
            if dist <= 1e-6 * tol {
                break;
            }
            let Ok(j) = self.jacobian(&x) else { break };
            // least-squares step (J^T J) dx = -J^T r: also right near degenerate faces
            let mut jtj = [0.0; 9];
            let mut jtr = [0.0; 3];
            for a in 0..3 {
                for b in 0..3 {
                    jtj[a * 3 + b] = (0..3).map(|c| j[c * 3 + a] * j[c * 3 + b]).sum();
                }
                jtr[a] = (0..3).map(|c| j[c * 3 + a] * r[c]).sum();
            }
            let trace = jtj[0] + jtj[4] + jtj[8];
            for a in 0..3 {
                jtj[a * 4] += 1e-14 * trace + 1e-300;
            }
            let d = det3(&jtj);
            if !(d.abs() > 0.0) || !d.is_finite() {
                break;
            }
            let mut dx = [0.0; 3];
            for c in 0..3 {
                let mut m = jtj;
                for a in 0..3 {
                    m[a * 3 + c] = -jtr[a];
                }
                dx[c] = det3(&m) / d;
            }
            // damped step: an open direction's component is cut short before it
            // would leave the domain (half way to the bound), so the iteration
            // does not jump onto a collapsed face; a component already at its
            // bound and pushing out is dropped
            let mut alpha = 1.0f64;
            for c in 0..3 {
                if closed[c] || dx[c] == 0.0 {
                    continue;
                }
                let room = if dx[c] < 0.0 {
                    x[c] - dom[c].0
                } else {
                    dom[c].1 - x[c]
                };
                if room <= 0.0 {
                    dx[c] = 0.0;
                } else if room < dx[c].abs() {
                    alpha = alpha
                        .min(0.5 * room / dx[c].abs())
                        .max(1e-3 * room / dx[c].abs());
                }
            }
            let mut step = alpha;
            let mut moved = false;
            for _ in 0..30 {
                let mut y = [0.0; 3];
                for c in 0..3 {
                    let t = x[c] + step * dx[c];
                    // a closed direction wraps around
                    y[c] = if closed[c] {
                        (dom[c].0 + (t - dom[c].0).rem_euclid(dom[c].1 - dom[c].0))
                            .clamp(dom[c].0, dom[c].1)
                    } else {
                        t.clamp(dom[c].0, dom[c].1)
                    };
                }
                if accept(&y, &mut x, &mut r, &mut dist) {
                    moved = true;
                    break;
                }
                step *= 0.5;
            }
            if !moved && alpha < 1.0 {
                // the cut step did not help: try the projected full step
                let mut y = [0.0; 3];
                for c in 0..3 {
                    y[c] = if closed[c] {
                        x[c]
                    } else {
                        (x[c] + dx[c]).clamp(dom[c].0, dom[c].1)
                    };
                }
                moved = accept(&y, &mut x, &mut r, &mut dist);
            }
            if !moved {
                break;
            }
        }
        Inversion {
            params: x,
            converged: dist <= tol,
            distance: dist,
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

    #[test]
    fn gauss_rules_integrate_polynomials_exactly() {
        for n in 1..12 {
            let (x, w) = gauss_legendre(n);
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
