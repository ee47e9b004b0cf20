//! Isogeometric analysis: the spline's own basis as a finite-element basis.
//!
//! - [`TensorSpline::basis_functions`]: the non-zero basis functions (B-spline
//!   or rational) and their derivatives at a batch of parameters, with the
//!   indices of the control points they belong to.
//! - [`TensorSpline::bezier_extraction`]: the Bézier extraction of Borden,
//!   Scott, Evans & Hughes (2011), "Isogeometric finite element data
//!   structures based on Bézier extraction of NURBS": per direction the 1-D
//!   operator `C^e` of every non-empty span (`N^e = C^e B`, `B` the
//!   Bernstein polynomials of the span), the elements, the IEN array and each
//!   element's Bézier control points and weights.
//! - [`TensorSpline::element_quadrature`]: a Gauss-Legendre rule per element,
//!   in reference coordinates `[0, 1]^ndir` and mapped, with `det J`.
//!
//! Elements and the local functions of an element are in C order, `u`
//! slowest, as the control net.

use rayon::prelude::*;

use crate::analysis::gauss_legendre;
use crate::basis::{ders_basis_funs, BasisScratch};
use crate::error::{Error, Result};
use crate::limits::{check, try_filled, try_with_capacity};
use crate::tensor::{Direction, TensorSpline, MAX_DERIV};

/// The derivative multi-indices of total order at most `deriv` for `ndir`
/// directions, graded: by total order, then lexicographically with the
/// higher order in `u` first. For a solid and `deriv = 1`: `(0, 0, 0)`,
/// `(1, 0, 0)`, `(0, 1, 0)`, `(0, 0, 1)`.
///
/// # Examples
/// ```
/// use bsolid_core::iga::derivative_orders;
/// assert_eq!(derivative_orders(2, 2), vec![[0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 0, 0], [1, 1, 0], [0, 2, 0]]);
/// ```
pub fn derivative_orders(ndir: usize, deriv: usize) -> Vec<[usize; 3]> {
    let mut out = Vec::new();
    for total in 0..=deriv {
        match ndir {
            1 => out.push([total, 0, 0]),
            2 => {
                for a in (0..=total).rev() {
                    out.push([a, total - a, 0]);
                }
            }
            _ => {
                for a in (0..=total).rev() {
                    for b in (0..=total - a).rev() {
                        out.push([a, b, total - a - b]);
                    }
                }
            }
        }
    }
    out
}

/// What [`TensorSpline::basis_functions`] returns.
#[derive(Debug, Clone, PartialEq)]
pub struct BasisAt {
    /// Non-zero functions per point: `prod(degree + 1)`.
    pub per_point: usize,
    /// The derivative multi-indices of `values`, [`derivative_orders`].
    pub orders: Vec<[usize; 3]>,
    /// Per point the flat (C order) indices of the control points of its
    /// functions, `per_point` each, in the local C order.
    pub indices: Vec<usize>,
    /// Per point, per order, per function: `(N, orders, per_point)`.
    pub values: Vec<f64>,
}

/// The Bézier extraction of a spline (Borden et al. 2011).
#[derive(Debug, Clone, PartialEq)]
pub struct Extraction {
    /// Directions.
    pub ndir: usize,
    /// Physical dimension.
    pub dim: usize,
    /// Degree per direction.
    pub degree: Vec<usize>,
    /// Per direction, per element (non-empty span): its knot span index in
    /// the direction's stored knots.
    pub spans: Vec<Vec<usize>>,
    /// Per direction, per element: its parameter interval.
    pub bounds: Vec<Vec<(f64, f64)>>,
    /// Per direction, per element, the `(p + 1) x (p + 1)` operator `C^e`,
    /// row-major: row `i` holds the Bernstein coefficients of the span's
    /// `i`-th non-zero function, `N_{s-p+i} = sum_j C[i][j] B_j`.
    pub operators: Vec<Vec<f64>>,
    /// Per element (C order over the directions' elements, `u` slowest)
    /// the flat indices of its control points, local C order.
    pub ien: Vec<usize>,
    /// Per element its Bézier control points `P_b = C^T (w P) / (C^T w)`,
    /// local C order, `dim` per point.
    pub points: Vec<f64>,
    /// Per element the Bézier weights `C^T w`, or `None` when polynomial.
    pub weights: Option<Vec<f64>>,
}

impl Extraction {
    /// Number of elements.
    pub fn elements(&self) -> usize {
        self.spans.iter().map(Vec::len).product()
    }
    /// Control points per element.
    pub fn per_element(&self) -> usize {
        self.degree.iter().map(|p| p + 1).product()
    }
}

/// A Gauss-Legendre rule on every Bézier element ([`TensorSpline::element_quadrature`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ElementQuadrature {
    /// Gauss points per direction.
    pub points_per_direction: Vec<usize>,
    /// The reference rule on `[0, 1]^ndir`: points (`ndir` each, C order,
    /// `u` slowest) and weights (summing to 1).
    pub reference_points: Vec<f64>,
    /// The reference weights.
    pub reference_weights: Vec<f64>,
    /// Per element, per point: the parameters (`ndir` each).
    pub params: Vec<f64>,
    /// Per element, per point: the physical point (`dim` each).
    pub points: Vec<f64>,
    /// Per element, per point: `det J` of the map from parameters to space
    /// (signed when `ndir == dim`, else the Gram measure `sqrt(det J^T J)`).
    pub det: Vec<f64>,
    /// Per element, per point: reference weight times the element's
    /// parameter measure times `|det J|`.
    pub weights: Vec<f64>,
}

/// The non-empty spans `s` (`knots[s] < knots[s + 1]`) of a direction's domain.
fn element_spans(dir: &Direction) -> Vec<usize> {
    let k = dir.knots();
    (dir.degree()..dir.n_net())
        .filter(|&s| k[s] < k[s + 1])
        .collect()
}

/// The elements of a spline (non-empty knot-span boxes, C order, `u`
/// slowest) and their homogeneous Bézier nets, one element at a time: the
/// extraction's and the voxel boxes' one computation.
pub(crate) struct BezierNets {
    /// Per direction the spans of the elements.
    pub(crate) spans: Vec<Vec<usize>>,
    /// Per direction, per element, its `(p + 1) x (p + 1)` operator.
    pub(crate) ops: Vec<Vec<f64>>,
    /// Degree per direction (0 for a missing one).
    pub(crate) p: [usize; 3],
    /// Elements per direction.
    pub(crate) counts: [usize; 3],
    /// Control points per element.
    pub(crate) per: usize,
}

impl BezierNets {
    pub(crate) fn new(s: &TensorSpline) -> Self {
        let spans: Vec<Vec<usize>> = (0..3).map(|d| element_spans(&s.dirs[d])).collect();
        let p = [0, 1, 2].map(|d| s.dirs[d].degree);
        let ops = (0..3)
            .map(|d| {
                spans[d]
                    .iter()
                    .flat_map(|&sp| span_operator(s.dirs[d].knots(), sp, p[d]))
                    .collect()
            })
            .collect();
        let counts = [0, 1, 2].map(|d| spans[d].len());
        Self {
            spans,
            ops,
            p,
            counts,
            per: p.iter().map(|x| x + 1).product(),
        }
    }

    pub(crate) fn elements(&self) -> usize {
        self.counts.iter().product()
    }

    /// Element `e`'s index per direction.
    pub(crate) fn index(&self, e: usize) -> [usize; 3] {
        let c = self.counts;
        [e / (c[1] * c[2]), (e / c[2]) % c[1], e % c[2]]
    }

    /// Element `e`'s homogeneous Bézier net in `loc` (`per * stride`, local C
    /// order): its B-spline net, then `C_u^T`, `C_v^T`, `C_w^T` along the
    /// axes (`tmp` the same size, scratch); with `ix`, the flat user indices
    /// of its control points.
    pub(crate) fn fill(
        &self,
        s: &TensorSpline,
        e: usize,
        loc: &mut Vec<f64>,
        tmp: &mut Vec<f64>,
        mut ix: Option<&mut [usize]>,
    ) {
        let (p, stride) = (self.p, s.stride);
        let p1 = p.map(|x| x + 1);
        let el = self.index(e);
        let first = [0, 1, 2].map(|d| self.spans[d][el[d]] - p[d]);
        let (n2, n3) = (s.dirs[1].n_net(), s.dirs[2].n_net());
        let mut a = 0;
        for i in 0..p1[0] {
            for j in 0..p1[1] {
                for l in 0..p1[2] {
                    let (gi, gj, gl) = (first[0] + i, first[1] + j, first[2] + l);
                    if let Some(ix) = ix.as_deref_mut() {
                        ix[a] = (s.user_index(0, gi) * s.dirs[1].n + s.user_index(1, gj))
                            * s.dirs[2].n
                            + s.user_index(2, gl);
                    }
                    let off = ((gi * n2 + gj) * n3 + gl) * stride;
                    loc[a * stride..(a + 1) * stride].copy_from_slice(&s.net[off..off + stride]);
                    a += 1;
                }
            }
        }
        for d in 0..3 {
            if p[d] == 0 {
                continue;
            }
            let c = &self.ops[d][el[d] * p1[d] * p1[d]..(el[d] + 1) * p1[d] * p1[d]];
            // axis d of the local (p1[0], p1[1], p1[2], stride) array
            let inner: usize = p1[d + 1..].iter().product::<usize>() * stride;
            let outer: usize = p1[..d].iter().product();
            tmp.fill(0.0);
            for o in 0..outer {
                for jb in 0..p1[d] {
                    for ia in 0..p1[d] {
                        let coef = c[ia * p1[d] + jb];
                        if coef == 0.0 {
                            continue;
                        }
                        let src = (o * p1[d] + ia) * inner;
                        let dst = (o * p1[d] + jb) * inner;
                        for x in 0..inner {
                            tmp[dst + x] += coef * loc[src + x];
                        }
                    }
                }
            }
            std::mem::swap(loc, tmp);
        }
    }
}

/// The extraction operator of span `s` of degree `p` over `knots`: row `i`
/// the Bernstein coefficients on `[a, b] = [knots[s], knots[s+1]]` of
/// `N_{s-p+i}`.
///
/// Borden et al. (2011) obtain `C^e` by inserting every interior knot until
/// it has multiplicity `p` (their Algorithm 1); the Bézier points that this
/// knot insertion produces on a span are the blossom values of the spline at
/// the span's ends, `f(a, ..., a, b, ..., b)` with `p - j` copies of `a` for
/// the `j`-th (Ramshaw 1989; Piegl & Tiller §5.2). Here each is computed
/// directly by de Boor's algorithm with those arguments on the span's own
/// `2 p + 2` knots, with the identity as control points: every denominator is
/// at least `b - a`, the coefficients are convex combinations, and
/// unclamped and periodic knot vectors are served as well as open ones.
pub fn span_operator(knots: &[f64], s: usize, p: usize) -> Vec<f64> {
    let p1 = p + 1;
    let (a, b) = (knots[s], knots[s + 1]);
    let mut c = vec![0.0; p1 * p1];
    let mut d = vec![0.0; p1 * p1];
    for j in 0..p1 {
        // fat points: d[i][*] is control point s - p + i, the identity
        d.fill(0.0);
        for i in 0..p1 {
            d[i * p1 + i] = 1.0;
        }
        for r in 1..=p {
            let x = if r <= p - j { a } else { b };
            // d_i^r = ((t_{i+p+1-r} - x) d_{i-1} + (x - t_i) d_i) / (t_{i+p+1-r} - t_i)
            for i in (r..=p).rev() {
                let g = s - p + i;
                let (lo, hi) = (knots[g], knots[g + p + 1 - r]);
                let alpha = (x - lo) / (hi - lo);
                for k in 0..p1 {
                    d[i * p1 + k] = (1.0 - alpha) * d[(i - 1) * p1 + k] + alpha * d[i * p1 + k];
                }
            }
        }
        for i in 0..p1 {
            c[i * p1 + j] = d[p * p1 + i];
        }
    }
    c
}

/// Bytes a Bézier element holds in an [`Extraction`]: its IEN entries,
/// points and weight, per control point.
fn extraction_bytes(dim: usize) -> usize {
    8 * (dim + 2)
}

impl TensorSpline {
    /// The wrapped-net index `i` of direction `d` as a user control-point index.
    fn user_index(&self, d: usize, i: usize) -> usize {
        let dir = &self.dirs[d];
        if dir.closed {
            i % dir.n
        } else {
            i
        }
    }

    /// The weight coordinate (scaled) of wrapped-net point `(i, j, k)`, 1 when polynomial.
    fn net_weight(&self, i: usize, j: usize, k: usize) -> f64 {
        if !self.is_rational() {
            return 1.0;
        }
        let (n2, n3) = (self.dirs[1].n_net(), self.dirs[2].n_net());
        self.net[((i * n2 + j) * n3 + k) * self.stride + self.dim]
    }

    /// The non-zero basis functions at each row of `params` (`ndir` values
    /// per point) and their derivatives of total order up to `deriv`
    /// ([`derivative_orders`]), with the flat indices of their control points.
    /// For a rational spline these are the rational functions
    /// `R_A = w_A N_A / sum_B w_B N_B`, whose derivatives come from the
    /// Leibniz rule of `w_A N_A = R_A W` (Piegl & Tiller eq. 4.8, in three
    /// directions). At an interior knot the span to the right applies.
    ///
    /// For a closed direction the indices are those of the user's control
    /// points (wrapped modulo their count).
    ///
    /// # Errors
    /// A bad parameter (as [`Self::evaluate`]), a negative `deriv` or one
    /// above [`MAX_DERIV`], a result above the size limit.
    pub fn basis_functions(&self, params: &[f64], deriv: i64) -> Result<BasisAt> {
        if !(0..=MAX_DERIV as i64).contains(&deriv) {
            return Err(Error::Deriv {
                reason: format!("must be an integer in [0, {MAX_DERIV}]"),
                got: deriv.to_string(),
            });
        }
        self.check_params(params)?;
        let nd = self.ndir;
        let npts = params.len() / nd;
        let deriv = deriv as usize;
        let orders = derivative_orders(nd, deriv);
        let p: [usize; 3] = [0, 1, 2].map(|d| self.dirs[d].degree);
        let per: usize = p.iter().map(|x| x + 1).product();
        let no = orders.len();
        check("params", "the basis functions", &[npts, no + 1, per], 8)?;
        let rational = self.is_rational();
        // the Leibniz terms of each order m: (l, m - l, C(m, l)) for 0 < l <= m
        // with l within the degrees (the weight function's higher derivatives vanish)
        // the position of each order in `orders`, by a table over the box 0..=deriv
        let side = deriv + 1;
        let mut table = vec![usize::MAX; if rational { side * side * side } else { 0 }];
        if rational {
            for (k, o) in orders.iter().enumerate() {
                table[(o[0] * side + o[1]) * side + o[2]] = k;
            }
        }
        let pos = |m: [usize; 3]| {
            let k = table[(m[0] * side + m[1]) * side + m[2]];
            (k != usize::MAX).then_some(k)
        };
        let mut terms: Vec<Vec<(usize, usize, f64)>> = Vec::with_capacity(no);
        if rational {
            for &m in &orders {
                let mut t = Vec::new();
                for la in 0..=m[0].min(p[0]) {
                    for lb in 0..=m[1].min(p[1]) {
                        for lc in 0..=m[2].min(p[2]) {
                            if la + lb + lc == 0 {
                                continue;
                            }
                            let l = [la, lb, lc];
                            let r = [m[0] - la, m[1] - lb, m[2] - lc];
                            if let (Some(li), Some(ri)) = (pos(l), pos(r)) {
                                let c = binom(m[0], la) * binom(m[1], lb) * binom(m[2], lc);
                                t.push((li, ri, c));
                            }
                        }
                    }
                }
                terms.push(t);
            }
        }
        let mut indices = try_filled(npts * per, 0usize)?;
        let mut values = try_filled(npts * no * per, 0.0)?;
        let chunk = 1024;
        indices
            .par_chunks_mut(chunk * per)
            .zip(values.par_chunks_mut(chunk * no * per))
            .enumerate()
            .for_each(|(ci, (idx, val))| {
                let mut scratch = [0, 1, 2].map(|d| BasisScratch::new(p[d]));
                let mut ders = [0, 1, 2].map(|d| vec![0.0; (deriv + 1) * (p[d] + 1)]);
                let mut wsum = vec![0.0; no];
                let mut wloc = vec![0.0; per];
                for (k, (ix, vx)) in idx
                    .chunks_exact_mut(per)
                    .zip(val.chunks_exact_mut(no * per))
                    .enumerate()
                {
                    let row = ci * chunk + k;
                    let mut span = [0usize; 3];
                    for d in 0..3 {
                        let t = if d < nd { params[row * nd + d] } else { 0.0 };
                        let dir = &self.dirs[d];
                        span[d] = dir.span(t);
                        ders_basis_funs(
                            dir.knots(),
                            span[d],
                            p[d],
                            t,
                            deriv,
                            &mut scratch[d],
                            &mut ders[d],
                        );
                    }
                    let first = [0, 1, 2].map(|d| span[d] - p[d]);
                    let mut a = 0;
                    for i in 0..=p[0] {
                        for j in 0..=p[1] {
                            for l in 0..=p[2] {
                                let (gi, gj, gl) = (first[0] + i, first[1] + j, first[2] + l);
                                ix[a] = (self.user_index(0, gi) * self.dirs[1].n
                                    + self.user_index(1, gj))
                                    * self.dirs[2].n
                                    + self.user_index(2, gl);
                                if rational {
                                    wloc[a] = self.net_weight(gi, gj, gl);
                                }
                                for (o, m) in orders.iter().enumerate() {
                                    vx[o * per + a] = ders[0][m[0] * (p[0] + 1) + i]
                                        * ders[1][m[1] * (p[1] + 1) + j]
                                        * ders[2][m[2] * (p[2] + 1) + l];
                                }
                                a += 1;
                            }
                        }
                    }
                    if rational {
                        // W^(m) = sum w N^(m); R^(m) = (w N^(m) - sum C(m,l) W^(l) R^(m-l)) / W
                        for o in 0..no {
                            let s = &mut vx[o * per..(o + 1) * per];
                            let mut acc = 0.0;
                            for (x, w) in s.iter_mut().zip(&wloc) {
                                *x *= w;
                                acc += *x;
                            }
                            wsum[o] = acc;
                        }
                        let w0 = wsum[0];
                        for o in 0..no {
                            for &(li, ri, c) in &terms[o] {
                                let f = c * wsum[li];
                                for x in 0..per {
                                    let r = vx[ri * per + x];
                                    vx[o * per + x] -= f * r;
                                }
                            }
                            for x in &mut vx[o * per..(o + 1) * per] {
                                *x /= w0;
                            }
                        }
                    }
                }
            });
        Ok(BasisAt {
            per_point: per,
            orders,
            indices,
            values,
        })
    }

    /// The Bézier extraction (Borden et al. 2011): per direction the
    /// operator of every non-empty span ([`span_operator`]), the elements
    /// (tensor products of those spans, C order), the IEN array and each
    /// element's Bézier control points and weights,
    /// `P_b = C^T (w P) / (C^T w)` with `C = C_u ⊗ C_v ⊗ C_w`, applied one
    /// direction at a time.
    ///
    /// # Errors
    /// A result above the size limit (its elements times their control
    /// points, named `elements`), or memory the system refuses.
    pub fn bezier_extraction(&self) -> Result<Extraction> {
        let nd = self.ndir;
        let nets = BezierNets::new(self);
        let (counts, per) = (nets.counts, nets.per);
        check(
            "elements",
            "the Bézier extraction",
            &[counts[0], counts[1], counts[2], per],
            extraction_bytes(self.dim),
        )?;
        let nel = nets.elements();
        let stride = self.stride;
        let rational = self.is_rational();
        let mut ien = try_filled(nel * per, 0usize)?;
        let mut points = try_filled(nel * per * self.dim, 0.0)?;
        let mut weights = if rational {
            Some(try_filled(nel * per, 0.0)?)
        } else {
            None
        };
        let work = |e: usize, ix: &mut [usize], pts: &mut [f64], ws: Option<&mut [f64]>| {
            let mut loc = vec![0.0; per * stride];
            let mut tmp = vec![0.0; per * stride];
            nets.fill(self, e, &mut loc, &mut tmp, Some(ix));
            let dim = self.dim;
            match ws {
                Some(ws) => {
                    for a in 0..per {
                        let w = loc[a * stride + dim];
                        for x in 0..dim {
                            pts[a * dim + x] = loc[a * stride + x] / w;
                        }
                        ws[a] = w / self.wscale;
                    }
                }
                None => {
                    for a in 0..per {
                        pts[a * dim..(a + 1) * dim]
                            .copy_from_slice(&loc[a * stride..a * stride + dim]);
                    }
                }
            }
        };
        let dim = self.dim;
        match weights.as_mut() {
            Some(w) => ien
                .par_chunks_mut(per)
                .zip(points.par_chunks_mut(per * dim))
                .zip(w.par_chunks_mut(per))
                .enumerate()
                .for_each(|(e, ((ix, pts), ws))| work(e, ix, pts, Some(ws))),
            None => ien
                .par_chunks_mut(per)
                .zip(points.par_chunks_mut(per * dim))
                .enumerate()
                .for_each(|(e, (ix, pts))| work(e, ix, pts, None)),
        }
        let bounds = (0..3)
            .map(|d| {
                let k = self.dirs[d].knots();
                nets.spans[d].iter().map(|&s| (k[s], k[s + 1])).collect()
            })
            .collect::<Vec<_>>();
        Ok(Extraction {
            ndir: nd,
            dim: self.dim,
            degree: nets.p[..nd].to_vec(),
            spans: nets.spans[..nd].to_vec(),
            bounds: bounds[..nd].to_vec(),
            operators: nets.ops[..nd].to_vec(),
            ien,
            points,
            weights,
        })
    }

    /// A Gauss-Legendre rule with `nq[d]` points in direction `d` on every
    /// Bézier element (non-empty knot-span box, C order): the reference rule
    /// on `[0, 1]^ndir`, and per element the parameters, physical points,
    /// `det J` and weights `w_ref |box| |det J|`, so that the weights of all
    /// elements integrate over the spline (its volume, area or length).
    ///
    /// # Errors
    /// A count of 0, a rule above the size limit (`points_per_element`), or
    /// memory the system refuses.
    pub fn element_quadrature(&self, nq: &[usize]) -> Result<ElementQuadrature> {
        let nd = self.ndir;
        if nq.len() != nd {
            return Err(Error::PerDirection {
                param: "points_per_element".into(),
                item: "count",
                ndir: nd,
                got: nq.len(),
            });
        }
        if let Some(d) = nq.iter().position(|&q| q == 0) {
            return Err(Error::BelowMinimum {
                param: format!("points_per_element ({})", crate::error::Dir::of(nd, d)),
                min: 1,
                value: 0,
            });
        }
        let spans: Vec<Vec<usize>> = (0..nd).map(|d| element_spans(&self.dirs[d])).collect();
        let nel: usize = spans.iter().map(Vec::len).product();
        let bytes = 8 * (2 * nd + 2 * self.dim + self.dim * nd + 2);
        let mut shape = vec![nel.max(1)];
        shape.extend_from_slice(nq);
        check(
            "points_per_element",
            "the element quadrature",
            &shape,
            bytes,
        )?;
        // the size was checked first: the product of the counts cannot overflow now
        if let Some(&q) = nq.iter().find(|&&q| q > crate::analysis::MAX_GAUSS_POINTS) {
            return Err(Error::AboveMaximum {
                param: "points_per_element".into(),
                max: crate::analysis::MAX_GAUSS_POINTS as i64,
                value: q.try_into().unwrap_or(i64::MAX),
            });
        }
        let nqt: usize = nq.iter().product();
        let rules: Vec<(Vec<f64>, Vec<f64>)> = nq
            .iter()
            .map(|&q| {
                gauss_legendre(q).map(|(x, w)| {
                    (
                        x.iter().map(|x| (x + 1.0) / 2.0).collect(),
                        w.iter().map(|w| w / 2.0).collect(),
                    )
                })
            })
            .collect::<Result<_>>()?;
        let mut reference_points = try_with_capacity(nqt * nd)?;
        let mut reference_weights = try_with_capacity(nqt)?;
        for q in 0..nqt {
            let mut rest = q;
            let mut w = 1.0;
            let mut pt = [0.0; 3];
            for d in (0..nd).rev() {
                let k = rest % nq[d];
                rest /= nq[d];
                pt[d] = rules[d].0[k];
                w *= rules[d].1[k];
            }
            reference_points.extend_from_slice(&pt[..nd]);
            reference_weights.push(w);
        }
        let mut params = try_with_capacity(nel * nqt * nd)?;
        let mut measure = try_with_capacity(nel)?;
        for e in 0..nel {
            let mut rest = e;
            let mut bx = [(0.0, 0.0); 3];
            for d in (0..nd).rev() {
                let k = rest % spans[d].len();
                rest /= spans[d].len();
                let kn = self.dirs[d].knots();
                bx[d] = (kn[spans[d][k]], kn[spans[d][k] + 1]);
            }
            measure.push((0..nd).map(|d| bx[d].1 - bx[d].0).product::<f64>());
            for q in 0..nqt {
                for d in 0..nd {
                    let x = reference_points[q * nd + d];
                    // the end itself at x = 1 is never taken (Gauss points are interior)
                    params.push(bx[d].0 + (bx[d].1 - bx[d].0) * x);
                }
            }
        }
        let jac = self.jacobian(&params)?;
        let points = self.evaluate(&params)?;
        let dim = self.dim;
        let det: Vec<f64> = jac
            .chunks_exact(dim * nd)
            .map(|j| measure_of(j, dim, nd))
            .collect();
        let weights = det
            .iter()
            .enumerate()
            .map(|(k, d)| reference_weights[k % nqt] * measure[k / nqt] * d.abs())
            .collect();
        Ok(ElementQuadrature {
            points_per_direction: nq.to_vec(),
            reference_points,
            reference_weights,
            params,
            points,
            det,
            weights,
        })
    }
}

/// `det J` of a square Jacobian (`dim x nd` row-major), else `sqrt(det J^T J)`.
fn measure_of(j: &[f64], dim: usize, nd: usize) -> f64 {
    match (dim, nd) {
        (1, 1) => j[0],
        (2, 2) => j[0] * j[3] - j[1] * j[2],
        (3, 3) => {
            j[0] * (j[4] * j[8] - j[5] * j[7]) - j[1] * (j[3] * j[8] - j[5] * j[6])
                + j[2] * (j[3] * j[7] - j[4] * j[6])
        }
        _ => {
            // the Gram matrix G = J^T J (nd x nd, nd <= 3)
            let mut g = [0.0; 9];
            for a in 0..nd {
                for b in 0..nd {
                    g[a * 3 + b] = (0..dim).map(|i| j[i * nd + a] * j[i * nd + b]).sum();
                }
            }
            let d = match nd {
                1 => g[0],
                2 => g[0] * g[4] - g[1] * g[3],
                _ => {
                    g[0] * (g[4] * g[8] - g[5] * g[7]) - g[1] * (g[3] * g[8] - g[5] * g[6])
                        + g[2] * (g[3] * g[7] - g[4] * g[6])
                }
            };
            d.max(0.0).sqrt()
        }
    }
}

fn binom(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::basis::basis_function;
    use crate::tensor::test_support::wavy_solid;

    fn bernstein(p: usize, j: usize, x: f64) -> f64 {
        binom(p, j) * x.powi(j as i32) * (1.0 - x).powi((p - j) as i32)
    }

    /// Every span's operator turns the Bernstein polynomials into the basis.
    #[test]
    fn operators_reproduce_the_basis() {
        for (knots, p) in [
            (
                vec![0.0, 0.0, 0.0, 0.0, 0.3, 0.3, 0.7, 1.0, 1.0, 1.0, 1.0],
                3usize,
            ),
            (vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0], 2),
            (vec![0.0, 0.0, 0.5, 1.0, 1.0], 1),
            (vec![0.0, 0.0, 0.0, 0.2, 0.5, 0.5, 0.9, 1.0, 1.0, 1.0], 2),
        ] {
            let n = knots.len() - p - 1;
            for s in p..n {
                let (a, b) = (knots[s], knots[s + 1]);
                if !(a < b) {
                    continue;
                }
                let c = span_operator(&knots, s, p);
                for x in [0.0, 0.13, 0.5, 0.77, 0.999] {
                    let t = a + (b - a) * x;
                    for i in 0..=p {
                        let want = basis_function(p as i64, &knots, (s - p + i) as i64, &[t], 0)
                            .unwrap()[0];
                        let got: f64 = (0..=p)
                            .map(|j| c[i * (p + 1) + j] * bernstein(p, j, x))
                            .sum();
                        assert!(
                            (got - want).abs() < 1e-14,
                            "s={s} i={i} x={x}: {got} vs {want}"
                        );
                    }
                }
            }
        }
    }

    /// sum R_A P_A is the point and sum R_A^(m) P_A the derivative.
    #[test]
    fn basis_functions_reproduce_evaluation() {
        for rational in [false, true] {
            let s = wavy_solid(5, 2, rational, [false, true, false]);
            let params = [0.1, 0.2, 0.3, 0.5, 0.99, 0.0, 1.0, 0.5, 0.7];
            let b = s.basis_functions(&params, 2).unwrap();
            let pts = s.control_points();
            for (o, m) in b.orders.iter().enumerate() {
                let want = s
                    .derivative(&params, &[m[0] as i64, m[1] as i64, m[2] as i64])
                    .unwrap();
                for k in 0..3 {
                    for x in 0..3 {
                        let got: f64 = (0..b.per_point)
                            .map(|a| {
                                b.values[(k * b.orders.len() + o) * b.per_point + a]
                                    * pts[b.indices[k * b.per_point + a] * 3 + x]
                            })
                            .sum();
                        let w = want[k * 3 + x];
                        assert!(
                            (got - w).abs() < 1e-11 * (1.0 + w.abs()),
                            "{m:?}: {got} vs {w}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn extraction_counts() {
        let s = wavy_solid(5, 2, true, [false, false, true]);
        let e = s.bezier_extraction().unwrap();
        assert_eq!(e.elements(), 3 * 3 * 5);
        assert_eq!(e.ien.len(), e.elements() * 27);
        assert!(e.ien.iter().all(|&i| i < 125));
    }
}
