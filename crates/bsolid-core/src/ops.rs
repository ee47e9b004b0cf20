//! Operations that return new splines: refinement (knot insertion, degree
//! elevation), splitting and restriction, reversal and axis swaps, clamping,
//! affine maps, and exact extraction of iso-surfaces, faces and edges.
//!
//! Every refinement runs the one-dimensional kernels of `refine`
//! along one axis of the homogeneous net. A closed direction is unrolled over
//! several periods, refined as an open spline there, and its middle period is
//! read back as the new periodic net, so closed stays closed.

use crate::basis::BasisScratch;
use crate::error::{Dir, Error, Result};
use crate::knots::{validate, validate_periodic};
use crate::refine::FatCurve;
use std::sync::OnceLock;

use crate::simd::{self, Kernel};
use crate::tensor::{extend_combination, fma, Direction, TensorSpline, UserNet, DIRECTION_NAMES};

/// An operation on an unrolled closed direction: the curve, its unrolled
/// knots, the number of periods and the points per period.
type ClosedOp<'a> = dyn Fn(&FatCurve, &[f64], usize, usize) -> FatCurve + 'a;

/// Net extents along the three (padded) axes.
fn net_shape(s: &TensorSpline) -> [usize; 3] {
    [s.dirs[0].n_net(), s.dirs[1].n_net(), s.dirs[2].n_net()]
}

/// The canonical knot vector of a closed direction from its domain knots `d`
/// (`n + 1` values, `d[0]` and `d[n]` the same point of the circle): `p` ghosts
/// on each side by periodic extension, seam copies taken exactly.
fn periodic_from_domain(d: &[f64], p: usize) -> Vec<f64> {
    let n = d.len() - 1;
    let period = d[n] - d[0];
    let mut k = Vec::with_capacity(n + 2 * p + 1);
    for i in 0..p {
        // ghost i + 1 - p periods: d[n - p + i] - T
        let j = n as isize - p as isize + i as isize;
        let v = if j >= 0 {
            let j = j as usize;
            if d[j] == d[n] {
                d[0]
            } else {
                d[j] - period
            }
        } else {
            // more ghosts than knots per period: go around again
            let j = (j.rem_euclid(n as isize)) as usize;
            d[j] - period * (1 + (p - i - 1) / n) as f64
        };
        k.push(v);
    }
    k.extend_from_slice(d);
    for i in 1..=p {
        let v = if i <= n {
            if d[i] == d[0] {
                d[n]
            } else {
                d[i] + period
            }
        } else {
            d[i % n] + period * (1 + i / n) as f64
        };
        k.push(v);
    }
    k
}

/// The periods a closed direction of `n` points per period and degree `p`
/// is unrolled to, an odd number: enough that the middle window (one period
/// and a few spans, counted in old knots, not in new ones, of which an
/// elevation by t has t + 1 times as many: unrolling t times more periods
/// made a closed elevation by 32 take seconds) never sees the ends.
fn unrolled_periods(n: usize, p: usize) -> usize {
    let reach = n + 1 + 2 * (p + 4);
    2 * (reach.div_ceil(n) + 1) + 1
}

/// The most values of the plain identity an operator is computed on at
/// once (`plain_operators`, the fallback of `open_operators`): 2^24, 128
/// MiB; a direction of up to 4096 control points takes one block.
const OPERATOR_BLOCK: usize = 1 << 24;

/// A linear operation along one direction: the new direction's degree and
/// knots, and per new control point its non-zero coefficients `(old index,
/// value)` in the old ones.
struct Operator {
    p: usize,
    knots: Vec<f64>,
    rows: Vec<Vec<(usize, f64)>>,
}

/// Appends to `rows` the non-zeros of the dense `r` (one row of `cols`
/// values per entry of `rows`), their column indices shifted by `c0`.
fn add_nonzeros(rows: &mut [Vec<(usize, f64)>], r: &[f64], cols: usize, c0: usize) {
    for (row, vals) in rows.iter_mut().zip(r.chunks_exact(cols)) {
        row.extend(
            vals.iter()
                .enumerate()
                .filter(|&(_, &v)| v != 0.0)
                .map(|(j, &v)| (c0 + j, v)),
        );
    }
}

/// The operators of `op` on the plain identity of `dir`'s net (see
/// `open_operators`), in blocks of columns of at most [`OPERATOR_BLOCK`]
/// values.
fn plain_operators(
    dir: &Direction,
    op: &impl Fn(&FatCurve) -> Vec<FatCurve>,
) -> Result<Vec<Operator>> {
    let m = dir.n_net();
    let block = if m * m <= OPERATOR_BLOCK {
        m
    } else {
        (OPERATOR_BLOCK / m).max(1)
    };
    let mut out: Vec<Operator> = Vec::new();
    for c0 in (0..m).step_by(block) {
        let w = block.min(m - c0);
        let mut eye = crate::limits::try_filled(m * w, 0.0)?;
        for j in c0..c0 + w {
            eye[j * w + j - c0] = 1.0;
        }
        let parts = op(&FatCurve {
            p: dir.degree,
            knots: dir.knots.clone(),
            pts: eye,
            l: w,
        });
        if out.is_empty() {
            out = parts
                .iter()
                .map(|c| Operator {
                    p: c.p,
                    knots: c.knots.clone(),
                    rows: vec![Vec::new(); c.n()],
                })
                .collect();
        }
        for (o, c) in out.iter_mut().zip(&parts) {
            add_nonzeros(&mut o.rows, &c.pts, w, c0);
        }
        if c0 + w < m {
            crate::limits::check_interrupt()?;
        }
    }
    Ok(out)
}

/// The operators of `op` on the identity of `dir`'s net compressed to `k`
/// columns and an index column (see `open_operators`), or `None` when a
/// row's coefficients do not give back its mean index (a row wider than
/// assumed).
fn colored_operators(
    dir: &Direction,
    k: usize,
    op: &impl Fn(&FatCurve) -> Vec<FatCurve>,
) -> Result<Option<Vec<Operator>>> {
    let m = dir.n_net();
    let l = k + 1;
    let mut eye = crate::limits::try_filled(m * l, 0.0)?;
    for j in 0..m {
        eye[j * l + j % k] = 1.0;
        eye[j * l + k] = j as f64;
    }
    let parts = op(&FatCurve {
        p: dir.degree,
        knots: dir.knots.clone(),
        pts: eye,
        l,
    });
    let mut out = Vec::with_capacity(parts.len());
    for c in &parts {
        let mut rows = Vec::with_capacity(c.n());
        for vals in c.pts.chunks_exact(l) {
            let mean = vals[k];
            let mut row: Vec<(usize, f64)> = Vec::new();
            let mut back = 0.0;
            for (color, &v) in vals[..k].iter().enumerate() {
                if v == 0.0 {
                    continue;
                }
                // the point of this column nearest the row's mean index
                let shift = ((mean - color as f64) / k as f64).round();
                let j = color as f64 + k as f64 * shift;
                if !(0.0 <= j && j < m as f64) {
                    return Ok(None);
                }
                back += v * j;
                row.push((j as usize, v));
            }
            if !((back - mean).abs() <= 1e-9 * (m as f64)) {
                return Ok(None);
            }
            row.sort_by_key(|&(j, _)| j);
            rows.push(row);
        }
        out.push(Operator {
            p: c.p,
            knots: c.knots.clone(),
            rows,
        });
    }
    Ok(Some(out))
}

/// The largest float below the finite `x`.
fn below(x: f64) -> f64 {
    if x > 0.0 {
        f64::from_bits(x.to_bits() - 1)
    } else if x < 0.0 {
        f64::from_bits(x.to_bits() + 1)
    } else {
        -f64::from_bits(1)
    }
}

impl TensorSpline {
    /// A new spline from a homogeneous wrapped net and its directions, the
    /// user-facing points and weights derived from it (inverse of `build_net`).
    pub(crate) fn rebuilt(
        &self,
        dirs: [Direction; 3],
        shape: [usize; 3],
        net: Vec<f64>,
    ) -> Result<TensorSpline> {
        self.rebuilt_nd(self.ndir, dirs, shape, net)
    }

    /// [`Self::rebuilt`] for a spline of `ndir` directions (an iso-spline has one fewer).
    fn rebuilt_nd(
        &self,
        ndir: usize,
        dirs: [Direction; 3],
        shape: [usize; 3],
        net: Vec<f64>,
    ) -> Result<TensorSpline> {
        for (d, dir) in dirs.iter().enumerate().take(ndir) {
            let pre = Dir::of(ndir, d);
            if dir.closed {
                validate_periodic(pre, &dir.knots, dir.n, dir.degree)?;
            } else {
                validate(pre, &dir.knots, dir.n, dir.degree)?;
            }
        }
        // combinations of finite points overflow only in extreme cases; the net
        // shows it (a branch-free pass, searched again only when something is wrong)
        let c = self.stride;
        if !crate::error::all_finite(&net) {
            let k = net.iter().position(|x| !x.is_finite()).unwrap_or(0);
            // the net point's index, wrapped back onto the user's net
            let at = k / c;
            let idx = [
                at / (shape[1] * shape[2]),
                at / shape[2] % shape[1],
                at % shape[2],
            ];
            let user: Vec<usize> = dirs[..ndir].iter().map(|d| d.n).collect();
            let flat = (0..ndir).fold(0, |f, d| f * user[d] + idx[d] % user[d]);
            return Err(Error::Overflow {
                what: "refinement",
                at: format!("control point {}", crate::error::index_of(flat, &user)),
            });
        }
        // the homogeneous net is kept as computed (same weight scale); the
        // user's points and weights are derived from it when first asked for
        debug_assert_eq!(net.len(), shape.iter().product::<usize>() * c);
        Ok(TensorSpline {
            ndir,
            dim: self.dim,
            dirs,
            user: OnceLock::new(),
            net,
            stride: c,
            wscale: self.wscale,
            derived: true,
        })
    }

    /// The user's control points and weights from the homogeneous wrapped net
    /// (inverse of `build_net`): the first `n` points of each direction,
    /// `P = (w P) / w`, and `w` without the inner power-of-two scale.
    pub(crate) fn derived_user_net(&self) -> UserNet {
        let (c, dim, rational) = (self.stride, self.dim, self.is_rational());
        let shape = net_shape(self);
        let user: Vec<usize> = self.dirs.iter().map(|d| d.n).collect();
        let count = user[0] * user[1] * user[2];
        let mut cp = vec![0.0; count * dim];
        let mut w = vec![0.0; if rational { count } else { 0 }];
        let inv_scale = 1.0 / self.wscale; // a power of two: exact
        let run_pts = user[2];
        for i in 0..user[0] {
            for j in 0..user[1] {
                // the w-run of the user's points is contiguous in the net
                let start = (i * shape[1] + j) * shape[2] * c;
                let run = &self.net[start..start + run_pts * c];
                let k = (i * user[1] + j) * run_pts;
                let pts = &mut cp[k * dim..(k + run_pts) * dim];
                if !rational {
                    pts.copy_from_slice(run);
                    continue;
                }
                for ((q, p), wk) in run
                    .chunks_exact(c)
                    .zip(pts.chunks_exact_mut(dim))
                    .zip(&mut w[k..k + run_pts])
                {
                    let h = q[dim];
                    for (x, &y) in p.iter_mut().zip(&q[..dim]) {
                        *x = y / h;
                    }
                    *wk = h * inv_scale;
                }
            }
        }
        UserNet {
            points: cp,
            weights: rational.then_some(w),
        }
    }

    /// Applies `op` along `axis`. For a closed direction the op runs on an
    /// unrolled copy of `periods` periods (`images` gives it the period
    /// index), and the middle period is read back with the new domain knots
    /// `new_domain` (top-side seam convention, see `periodic_from_domain`).
    fn along_axis(
        &self,
        axis: usize,
        open_op: &dyn Fn(&FatCurve) -> FatCurve,
        closed_op: &ClosedOp<'_>,
        new_domain: Option<Vec<f64>>,
    ) -> Result<TensorSpline> {
        // The operation is linear in the control points and the same for every
        // slab of the net: run it once on the identity (each "point" a unit row),
        // which gives its matrix, then apply that matrix along the axis.
        let dir = &self.dirs[axis];
        if !dir.closed {
            let r = self.open_operator(axis, open_op)?;
            return self.apply_open(axis, &r);
        }
        // the operator's matrix: about the net's extent along the axis squared
        // (a closed direction is unrolled over a few periods)
        crate::limits::check(
            &format!("{}-direction", DIRECTION_NAMES[axis]),
            "the refinement operator (control points along it, squared)",
            &[
                dir.n_net() + 4 * (dir.degree + 4),
                dir.n_net() + 4 * (dir.degree + 4),
                6,
            ],
            8,
        )?;
        let (p, n) = (dir.degree, dir.n);
        let dom: Vec<f64> = dir.knots[p..=n + p].to_vec();
        let new_dom = new_domain.unwrap_or_else(|| dom.clone());
        // enough periods that the middle window never sees the ends
        let periods = unrolled_periods(n, p);
        let mid = periods / 2;
        // unrolled knots from the domain's: the middle period's are the
        // domain's as given, the others shifted copies. A copy keeps the
        // domain's multiplicities: a short span that rounds away in it (the
        // last span, one period below, about the seam) is given back as one
        // float64 step, else a rounded knot would be taken for the seam the
        // window is found by, and the result would come out a row off
        let total = periods * n + 2 * p + 1;
        let period = dom[n] - dom[0];
        let s = mid * n + p;
        let at = |i: usize| {
            let q = i as isize - s as isize;
            (q.div_euclid(n as isize), q.rem_euclid(n as isize) as usize)
        };
        let mut tau: Vec<f64> = (0..total)
            .map(|i| {
                let (k, r) = at(i);
                if k == 0 {
                    dom[r]
                } else {
                    dom[r] + k as f64 * period
                }
            })
            .collect();
        for i in (0..total - 1).rev() {
            let r = at(i).1;
            if dom[r] == dom[r + 1] {
                tau[i] = tau[i + 1];
            } else if !(tau[i] < tau[i + 1]) {
                tau[i] = below(tau[i + 1]);
            }
        }
        let seam = tau[mid * n + p];
        // the unrolled identity: unrolled point j is the user's point j mod n
        let m = periods * n + p;
        let mut eye = crate::limits::try_filled(m * n, 0.0)?;
        for j in 0..m {
            eye[j * n + j % n] = 1.0;
        }
        let r = closed_op(
            &FatCurve {
                p,
                knots: tau.clone(),
                pts: eye,
                l: n,
            },
            &tau,
            periods,
            n,
        );
        let np = r.p;
        let n_new = new_dom.len() - 1;
        let first = r
            .knots
            .iter()
            .position(|&k| k == seam)
            .ok_or(Error::Internal {
                op: "refinement of a closed direction",
                what: "the seam knot is missing from the refined knots",
            })?;
        let top = new_dom
            .iter()
            .rev()
            .take_while(|&&k| k == new_dom[n_new])
            .count();
        let o = (first + top - 1).checked_sub(np).ok_or(Error::Internal {
            op: "refinement of a closed direction",
            what: "the middle period's window starts before the unrolled net",
        })?;
        let knots = periodic_from_domain(&new_dom, np);
        let rows = n_new + np;
        let mut nz = vec![Vec::new(); rows];
        add_nonzeros(&mut nz, &r.pts[o * n..(o + rows) * n], n, 0);
        let d = Direction::new(np, knots, n_new, true);
        self.apply_along(axis, &nz, d)
    }

    /// The sparse matrices of the 1-D operation `op` (one per curve it
    /// returns) along `axis`, with the net there seen as an open spline (for
    /// a closed direction, its wrapped net and knots): `op` run on the
    /// identity, each control point a unit row, so the result's point `i`
    /// holds the coefficients of new control point `i` in the old ones.
    ///
    /// Every such operation is local: a new point depends on at most
    /// `3 p + 4` consecutive old ones (`p` the old degree: clamping and knot
    /// insertion `p + 1`, elevation of the clamped curve `2 p + 3`, reversal
    /// 1), and its coefficients sum to 1. So a long direction runs on a
    /// compressed identity (`colored_operators`): old points `K` apart share
    /// a column, and one more column holds each point's index, whose image
    /// (the row's mean index) tells which of the points sharing a column a
    /// coefficient belongs to. The cost is the new points times `K`, not
    /// times the old ones; a row whose coefficients do not give back its
    /// mean index is never accepted (the plain identity is used instead).
    fn open_operators(
        &self,
        axis: usize,
        op: impl Fn(&FatCurve) -> Vec<FatCurve>,
    ) -> Result<Vec<Operator>> {
        let dir = &self.dirs[axis];
        let k = 2 * (3 * dir.degree + 4) + 3;
        if dir.n_net() > 2 * k {
            if let Some(ops) = colored_operators(dir, k, &op)? {
                return Ok(ops);
            }
        }
        plain_operators(dir, &op)
    }

    /// [`Self::open_operators`] for an operation that returns one curve.
    fn open_operator(&self, axis: usize, op: impl Fn(&FatCurve) -> FatCurve) -> Result<Operator> {
        let mut ops = self.open_operators(axis, |c| vec![op(c)])?;
        ops.pop().ok_or(Error::Internal {
            op: "refinement",
            what: "the operation returned no curve",
        })
    }

    /// The operator `r` from [`Self::open_operator`] applied along `axis`:
    /// direction `axis` becomes open with the knots of `r`.
    fn apply_open(&self, axis: usize, r: &Operator) -> Result<TensorSpline> {
        let d = Direction::new(r.p, r.knots.clone(), r.rows.len(), false);
        self.apply_along(axis, &r.rows, d)
    }

    /// Checks, before the work, that a net with `rows` control points along
    /// `axis` (and the operator making it, one row per point and one column
    /// per point of the net's extent there, a closed direction's over the
    /// periods it is unrolled to) fits the size limit; `param` is the
    /// argument that asked for it.
    fn check_new_net(&self, axis: usize, rows: usize, param: &str) -> Result<()> {
        let shape = net_shape(self);
        let outer: usize = shape[..axis].iter().product();
        let inner: usize = shape[axis + 1..].iter().product::<usize>() * self.stride;
        let dir = &self.dirs[axis];
        let periods = if dir.closed {
            unrolled_periods(dir.n, dir.degree)
        } else {
            1
        };
        crate::limits::check(param, "the new control net", &[outer, rows, inner], 8)?;
        crate::limits::check(
            param,
            "the refinement operator (new control points by old ones)",
            &[periods, rows, shape[axis]],
            8,
        )?;
        Ok(())
    }

    /// The net with the matrix `r` (`rows x cols`, row-major) applied along
    /// `axis` to its first `cols` rows there, and direction `axis` replaced by `dir`.
    fn apply_along(
        &self,
        axis: usize,
        nz: &[Vec<(usize, f64)>],
        dir: Direction,
    ) -> Result<TensorSpline> {
        let shape = net_shape(self);
        let outer: usize = shape[..axis].iter().product();
        let inner: usize = shape[axis + 1..].iter().product::<usize>() * self.stride;
        let rows = nz.len();
        // every row of the result is written once, in order: no zero-filling
        crate::limits::check(
            &format!("{}-direction", DIRECTION_NAMES[axis]),
            "the new control net",
            &[outer, rows, inner],
            8,
        )?;
        let mut net = crate::limits::try_with_capacity(outer * rows * inner)?;
        simd::dispatch(Apply {
            src_net: &self.net,
            net: &mut net,
            nz,
            outer,
            src_block: shape[axis] * inner,
            inner,
        });
        let mut new_shape = shape;
        new_shape[axis] = dir.n_net();
        debug_assert_eq!(new_shape[axis], rows);
        let mut dirs = self.dirs.clone();
        dirs[axis] = dir;
        self.rebuilt(dirs, new_shape, net)
    }

    fn check_direction(&self, direction: i64) -> Result<usize> {
        if !(0..self.ndir as i64).contains(&direction) {
            return Err(Error::NoSuchDirection {
                value: direction,
                ndir: self.ndir,
            });
        }
        Ok(direction as usize)
    }

    /// Inserts knots (each value as often as it appears) in direction
    /// `direction` in one pass (Piegl & Tiller A5.4); the geometry is unchanged.
    ///
    /// # Errors
    /// A bad direction, a value not finite or outside the domain, or a
    /// resulting multiplicity above the degree.
    pub fn refine(&self, direction: i64, values: &[f64]) -> Result<TensorSpline> {
        self.refine_as(direction, values, "values")
    }

    /// [`Self::refine`] with `param` named in a multiplicity error (`values`,
    /// or `times` for [`Self::insert_knot`]).
    fn refine_as(
        &self,
        direction: i64,
        values: &[f64],
        param: &'static str,
    ) -> Result<TensorSpline> {
        let axis = self.check_direction(direction)?;
        let dir = &self.dirs[axis];
        let (lo, hi) = dir.domain();
        let mut xs = values.to_vec();
        for (k, &x) in xs.iter().enumerate() {
            self.check_param(axis, x, "values", &format!("values[{k}]"))?;
        }
        xs.sort_by(f64::total_cmp);
        if xs.is_empty() {
            return Ok(self.clone());
        }
        let p = dir.degree;
        // multiplicity after insertion (a closed direction's seam counts once)
        let mut i = 0;
        while i < xs.len() {
            let x = xs[i];
            let added = xs[i..].iter().take_while(|&&y| y == x).count();
            self.check_multiplicity(axis, x, added as u64, param)?;
            i += added;
        }
        if !dir.closed {
            let op = |c: &FatCurve| c.refine(&xs);
            return self.along_axis(axis, &op, &|c, _, _, _| c.clone(), None);
        }
        // closed: insert every image; seam values go to the top of the domain
        let n = dir.n;
        let dom: Vec<f64> = dir.knots[p..=n + p].to_vec();
        let mut new_dom = dom.clone();
        for &x in &xs {
            let x = if x == lo { hi } else { x };
            let at = new_dom.partition_point(|&k| k <= x);
            new_dom.insert(at, x);
        }
        let xs2: Vec<f64> = xs.iter().map(|&x| if x == lo { hi } else { x }).collect();
        let closed_op = move |c: &FatCurve, tau: &[f64], periods: usize, n: usize| {
            let mut imgs = Vec::new();
            for k in 0..periods {
                for &x in &xs2 {
                    // the image in period k, anchored at the knot at or below x
                    let j = dom.partition_point(|&d| d <= x).saturating_sub(1).min(n);
                    let base = tau[p + j + k * n];
                    let mut v = base + (x - dom[j]);
                    // an image of x below the top seam stays below the next
                    // period's start: rounded onto it, it would be taken
                    // for the seam that the window is found by
                    let next = tau[p + (k + 1) * n];
                    if x < hi && v >= next {
                        v = below(next);
                    }
                    if v >= tau[p] && v <= tau[periods * n + p] {
                        imgs.push(v);
                    }
                }
            }
            imgs.sort_by(f64::total_cmp);
            c.refine(&imgs)
        };
        self.along_axis(axis, &|c| c.clone(), &closed_op, Some(new_dom))
    }

    /// Checks that inserting `x` `added` times in direction `axis` keeps its
    /// multiplicity within the degree's limit (a closed direction's seam
    /// counts once); `param` is the argument the error names.
    fn check_multiplicity(
        &self,
        axis: usize,
        x: f64,
        added: u64,
        param: &'static str,
    ) -> Result<()> {
        let dir = &self.dirs[axis];
        let (lo, hi) = dir.domain();
        let p = dir.degree;
        let existing = if dir.closed && (x == lo || x == hi) {
            let dom = &dir.knots[p..=dir.n + p];
            dom.iter().filter(|&&k| k == lo).count() + dom.iter().filter(|&&k| k == hi).count() - 1
        } else {
            dir.knots.iter().filter(|&&k| k == x).count()
        };
        let end = !dir.closed && (x == lo || x == hi);
        let max = if end { p + 1 } else { p.max(1) };
        if existing as u64 + added > max as u64 {
            return Err(Error::MultiplicityExceeded {
                param,
                dir: Dir::of(self.ndir, axis),
                value: x,
                existing,
                added,
                place: if end { "end" } else { "interior" },
                max,
                degree: p,
            });
        }
        Ok(())
    }

    /// Inserts `value` `times` times in direction `direction`.
    ///
    /// # Errors
    /// As [`refine`](Self::refine), and a negative `times`.
    pub fn insert_knot(&self, direction: i64, value: f64, times: i64) -> Result<TensorSpline> {
        if times < 0 {
            return Err(Error::BelowMinimum {
                param: "times".into(),
                min: 0,
                value: times,
            });
        }
        let axis = self.check_direction(direction)?;
        self.check_param(axis, value, "value", "value")?;
        // the multiplicity rule before the copies are made: no knot may repeat
        // more than degree + 1 times, so a larger `times` never allocates
        self.check_multiplicity(axis, value, times as u64, "times")?;
        self.refine_as(direction, &vec![value; times as usize], "times")
    }

    /// Raises the degree of direction `direction` by `times` (blossoms by
    /// knot insertion, `refine.rs`); the geometry is unchanged to
    /// rounding. An unclamped open direction comes back
    /// clamped at its domain ends; a closed one stays closed. Each raise by
    /// one costs `O(p^2)` per new control point.
    ///
    /// # Errors
    /// A bad direction, a negative `times`, a degree above
    /// [`crate::limits::MAX_DEGREE`], a piecewise-constant direction of
    /// several pieces, or a result above the size limit (checked before the
    /// work).
    pub fn elevate_degree(&self, direction: i64, times: i64) -> Result<TensorSpline> {
        let axis = self.check_direction(direction)?;
        if times < 0 {
            return Err(Error::BelowMinimum {
                param: "times".into(),
                min: 0,
                value: times,
            });
        }
        if times == 0 {
            return Ok(self.clone());
        }
        let dir = &self.dirs[axis];
        crate::limits::check_degree(
            Dir::of(self.ndir, axis),
            times.saturating_add(dir.degree as i64),
        )?;
        let t = times as usize;
        if dir.degree == 0 && (dir.n > 1 || dir.closed) {
            return Err(Error::ElevateDiscontinuous {
                dir: Dir::of(self.ndir, axis),
                pieces: dir.n,
            });
        }
        // the result's size, known before the work: each distinct knot of the
        // domain gains t copies (an open direction clamped first)
        let (lo, hi) = dir.domain();
        let (p, n) = (dir.degree, dir.n);
        let inside: Vec<f64> = dir.knots[p..=dir.n_net()].to_vec();
        let distinct = 1 + inside.windows(2).filter(|w| w[0] != w[1]).count();
        let rows = if dir.closed {
            n + t * (distinct - 1) + p + t
        } else {
            let interior = inside.iter().filter(|&&k| lo < k && k < hi).count();
            interior + p + 1 + t * (distinct - 1)
        };
        self.check_new_net(axis, rows, "times")?;
        if !dir.closed {
            let op = move |c: &FatCurve| c.clamp().elevate(t);
            return self.along_axis(axis, &op, &|c, _, _, _| c.clone(), None);
        }
        let dom: Vec<f64> = dir.knots[p..=n + p].to_vec();
        // each distinct knot of the period gains t copies; the seam's go on top
        let mut new_dom = Vec::new();
        for (i, &k) in dom.iter().enumerate() {
            new_dom.push(k);
            let last_of_run = i + 1 == dom.len() || dom[i + 1] != k;
            if last_of_run && i > 0 && !(k == dom[0]) {
                new_dom.extend(std::iter::repeat_n(k, t));
            }
        }
        let closed_op = move |c: &FatCurve, _: &[f64], _: usize, _: usize| c.clamp().elevate(t);
        self.along_axis(axis, &|c| c.clone(), &closed_op, Some(new_dom))
    }

    /// The same geometry with every direction open and clamped at its domain
    /// ends (a closed direction becomes an open one over one period).
    ///
    /// # Errors
    /// None for a valid spline; the signature allows internal checks.
    pub fn clamped(&self) -> Result<TensorSpline> {
        let mut s = self.clone();
        for axis in 0..self.ndir {
            let dir = s.dirs[axis].clone();
            let k = &dir.knots;
            let p = dir.degree;
            let is_clamped = !dir.closed && k[0] == k[p] && k[k.len() - 1] == k[k.len() - 1 - p];
            if is_clamped {
                continue;
            }
            s = s.clamped_axis(axis)?;
        }
        Ok(s)
    }

    /// Splits at `value` (strictly inside the domain of `direction`) into the
    /// parts before and after it, both clamped in that direction.
    ///
    /// # Errors
    /// A bad direction, or a value not strictly inside the domain.
    pub fn split(&self, direction: i64, value: f64) -> Result<(TensorSpline, TensorSpline)> {
        let axis = self.check_direction(direction)?;
        let (lo, hi) = self.dirs[axis].domain();
        if !(lo < value && value < hi) {
            return Err(Error::NotInsideDomain {
                param: "value",
                dir: Dir::of(self.ndir, axis),
                value,
                lo,
                hi,
            });
        }
        // a closed direction's wrapped net, clamped, is one open period
        let ops = self.open_operators(axis, |c| {
            let (left, right) = c.clamp().split(value);
            vec![left, right]
        })?;
        Ok((
            self.apply_open(axis, &ops[0])?,
            self.apply_open(axis, &ops[1])?,
        ))
    }

    /// Direction `axis` clamped at its domain ends (a closed one becomes an
    /// open one over one period).
    fn clamped_axis(&self, axis: usize) -> Result<TensorSpline> {
        let r = self.open_operator(axis, FatCurve::clamp)?;
        self.apply_open(axis, &r)
    }

    /// The part over a sub-domain: `bounds[d] = Some((lo, hi))` restricts
    /// direction `d`, `None` keeps it.
    ///
    /// # Errors
    /// Bounds outside the domain or with `lo >= hi`.
    pub fn restrict(&self, bounds: &[Option<(f64, f64)>]) -> Result<TensorSpline> {
        if bounds.len() != self.ndir {
            return Err(Error::PerDirection {
                param: "domain".into(),
                item: "(lo, hi) or None",
                ndir: self.ndir,
                got: bounds.len(),
            });
        }
        let mut s = self.clone();
        for (axis, b) in bounds.iter().enumerate() {
            let Some((lo, hi)) = *b else { continue };
            let (dlo, dhi) = s.dirs[axis].domain();
            if !(dlo <= lo && lo < hi && hi <= dhi) {
                return Err(Error::BadBounds {
                    dir: Dir::of(self.ndir, axis),
                    lo,
                    hi,
                    dlo,
                    dhi,
                });
            }
            if lo == dlo && hi == dhi {
                continue;
            }
            if lo > dlo {
                s = s.split(axis as i64, lo)?.1;
            } else if s.dirs[axis].closed {
                s = s.clamped_axis(axis)?;
            }
            if hi < dhi {
                s = s.split(axis as i64, hi)?.0;
            }
        }
        Ok(s)
    }

    /// The same geometry traversed backwards in `direction`: `r'(u) = r(lo + hi - u)`.
    ///
    /// # Errors
    /// A bad direction.
    pub fn reverse(&self, direction: i64) -> Result<TensorSpline> {
        let axis = self.check_direction(direction)?;
        let dir = &self.dirs[axis];
        let r = self.open_operator(axis, FatCurve::reversed)?;
        let d = Direction::new(dir.degree, r.knots.clone(), dir.n, dir.closed);
        self.apply_along(axis, &r.rows, d)
    }

    /// Exchanges two parametric directions.
    ///
    /// # Errors
    /// A bad direction.
    pub fn swap(&self, d1: i64, d2: i64) -> Result<TensorSpline> {
        let (a, b) = (self.check_direction(d1)?, self.check_direction(d2)?);
        if a == b {
            return Ok(self.clone());
        }
        let shape = net_shape(self);
        let mut perm = [0usize, 1, 2];
        perm.swap(a, b);
        let new_shape = [shape[perm[0]], shape[perm[1]], shape[perm[2]]];
        let c = self.stride;
        let mut net = vec![0.0; self.net.len()];
        for i in 0..shape[0] {
            for j in 0..shape[1] {
                for k in 0..shape[2] {
                    let old = [i, j, k];
                    let new = [old[perm[0]], old[perm[1]], old[perm[2]]];
                    let src = ((i * shape[1] + j) * shape[2] + k) * c;
                    let dst = ((new[0] * new_shape[1] + new[1]) * new_shape[2] + new[2]) * c;
                    net[dst..dst + c].copy_from_slice(&self.net[src..src + c]);
                }
            }
        }
        let mut dirs = self.dirs.clone();
        dirs.swap(a, b);
        self.rebuilt(dirs, new_shape, net)
    }

    /// Applies `x -> A x + b` to the control points (`a` row-major `dim x dim`)
    /// through the homogeneous net, `(w P, w) -> (A (w P) + w b, w)`: the
    /// weights are unchanged bit for bit, so this is exact for rational
    /// splines too.
    ///
    /// # Errors
    /// Wrong sizes or non-finite entries.
    pub fn affine(&self, a: &[f64], b: &[f64]) -> Result<TensorSpline> {
        let dim = self.dim;
        if a.len() != dim * dim || b.len() != dim {
            return Err(Error::MatrixSize {
                dim,
                got: format!("{} values and a translation of {}", a.len(), b.len()),
            });
        }
        crate::error::check_finite("matrix", a, &[dim, dim])?;
        crate::error::check_finite("vector", b, &[dim])?;
        // on the homogeneous net: (h P, h) -> (A (h P) + h b, h), the weights
        // untouched and no point rebuilt from the rounded user points
        let c = self.stride;
        let rational = self.is_rational();
        let mut net = crate::limits::try_with_capacity(self.net.len())?;
        for q in self.net.chunks_exact(c) {
            let h = if rational { q[dim] } else { 1.0 };
            for i in 0..dim {
                let row = &a[i * dim..(i + 1) * dim];
                let x: f64 = row.iter().zip(&q[..dim]).map(|(m, y)| m * y).sum();
                net.push(x + b[i] * h);
            }
            if rational {
                net.push(h);
            }
        }
        self.rebuilt(self.dirs.clone(), net_shape(self), net)
    }

    /// The spline with one direction fixed at `value`: an exact spline of one
    /// direction fewer (the net contracted with the basis values at `value`).
    ///
    /// # Errors
    /// A bad direction, a curve (no lower kind), or a value outside the domain.
    pub fn iso(&self, direction: i64, value: f64) -> Result<TensorSpline> {
        if self.ndir == 1 {
            return Err(Error::NeedsKind {
                op: "iso",
                expected: "a surface or a solid",
                ndir: self.ndir,
                dim: self.dim,
            });
        }
        let axis = self.check_direction(direction)?;
        let dir = &self.dirs[axis];
        self.check_param(axis, value, "value", "value")?;
        let p = dir.degree;
        let span = dir.span(value);
        let mut sc = BasisScratch::new(p);
        let mut nb = vec![0.0; p + 1];
        dir.basis_into(span, value, &mut sc, &mut nb);
        let shape = net_shape(self);
        let outer: usize = shape[..axis].iter().product();
        let inner: usize = shape[axis + 1..].iter().product::<usize>() * self.stride;
        let mut net = vec![0.0; outer * inner];
        for o in 0..outer {
            let dst = &mut net[o * inner..(o + 1) * inner];
            for (i, &b) in nb.iter().enumerate() {
                let row = (o * shape[axis] + span - p + i) * inner;
                for (x, &y) in dst.iter_mut().zip(&self.net[row..row + inner]) {
                    *x += b * y;
                }
            }
        }
        // drop the axis: remaining directions keep their order, padded at the end
        let mut dirs: Vec<Direction> = (0..3)
            .filter(|&d| d != axis)
            .map(|d| self.dirs[d].clone())
            .collect();
        dirs.push(Direction::trivial());
        let mut new_shape = [1usize; 3];
        let mut k = 0;
        for d in 0..3 {
            if d != axis {
                new_shape[k] = shape[d];
                k += 1;
            }
        }
        self.rebuilt_nd(
            self.ndir - 1,
            [dirs[0].clone(), dirs[1].clone(), dirs[2].clone()],
            new_shape,
            net,
        )
    }

    /// The boundary faces (solid) or edges (surface) in the order
    /// u0, u1, v0, v1, w0, w1: `iso` at each end of each direction.
    ///
    /// # Errors
    /// A curve.
    pub fn boundary(&self) -> Result<Vec<TensorSpline>> {
        let mut out = Vec::with_capacity(2 * self.ndir);
        for d in 0..self.ndir {
            let (lo, hi) = self.dirs[d].domain();
            out.push(self.iso(d as i64, lo)?);
            out.push(self.iso(d as i64, hi)?);
        }
        Ok(out)
    }

    /// The twelve boundary curves of a solid: four along u (at (v, w) =
    /// (v0, w0), (v1, w0), (v0, w1), (v1, w1)), then four along v (at (u, w)
    /// in the same pattern), then four along w (at (u, v)); each is `iso` of
    /// the face `iso` of the solid.
    ///
    /// # Errors
    /// Not a solid.
    pub fn edges(&self) -> Result<Vec<TensorSpline>> {
        if self.ndir != 3 {
            return Err(Error::NeedsKind {
                op: "edges",
                expected: "a solid",
                ndir: self.ndir,
                dim: self.dim,
            });
        }
        let mut out = Vec::with_capacity(12);
        for d in 0..3 {
            let others: Vec<usize> = (0..3).filter(|&e| e != d).collect();
            let (a, b) = (others[0], others[1]);
            let ((alo, ahi), (blo, bhi)) = (self.dirs[a].domain(), self.dirs[b].domain());
            for bv in [blo, bhi] {
                // fix b first, then a (a < b keeps its index)
                let face = self.iso(b as i64, bv)?;
                for av in [alo, ahi] {
                    out.push(face.iso(a as i64, av)?);
                }
            }
        }
        Ok(out)
    }
}

/// The rotation matrix (row-major) by `angle` radians: in the plane for
/// `dim == 2` (no axis), about the unit vector along `axis` for `dim == 3`
/// (Rodrigues' formula, right-handed).
///
/// # Errors
/// Other dimensions, a non-finite angle, or a zero or non-finite axis.
pub fn rotation_matrix(dim: usize, angle: f64, axis: Option<&[f64]>) -> Result<Vec<f64>> {
    if !angle.is_finite() {
        return Err(Error::NonFinite {
            param: "angle".into(),
            at: "angle".into(),
            value: angle,
        });
    }
    let (c, s) = (angle.cos(), angle.sin());
    match (dim, axis) {
        (2, None) => Ok(vec![c, -s, s, c]),
        (3, Some(a)) if a.len() == 3 => {
            crate::error::check_finite("axis", a, &[3])?;
            let norm = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
            if !(norm > 0.0) || !norm.is_finite() {
                return Err(Error::ZeroVector {
                    param: "axis".into(),
                    value: a.to_vec(),
                });
            }
            let (x, y, z) = (a[0] / norm, a[1] / norm, a[2] / norm);
            let t = 1.0 - c;
            Ok(vec![
                c + x * x * t,
                x * y * t - z * s,
                x * z * t + y * s,
                y * x * t + z * s,
                c + y * y * t,
                y * z * t - x * s,
                z * x * t - y * s,
                z * y * t + x * s,
                c + z * z * t,
            ])
        }
        _ => Err(Error::RotationAxis {
            dim,
            axis: axis.map(<[f64]>::len),
        }),
    }
}

/// The product of `apply_along`: the operator's non-zeros `nz` (per result
/// row) applied to each of `outer` blocks of `src_block` values of the
/// source net, in rows of `inner` values, appended to `net`.
struct Apply<'a> {
    src_net: &'a [f64],
    net: &'a mut Vec<f64>,
    nz: &'a [Vec<(usize, f64)>],
    outer: usize,
    src_block: usize,
    inner: usize,
}

impl Kernel for Apply<'_> {
    type Output = ();
    #[inline(always)]
    fn run<const F: bool>(self) {
        let Apply {
            src_net,
            net,
            nz,
            outer,
            src_block,
            inner,
        } = self;
        match inner {
            // the last axis: each "point" is one homogeneous control point
            1 => apply_small::<F, 1>(src_net, net, nz, outer, src_block),
            2 => apply_small::<F, 2>(src_net, net, nz, outer, src_block),
            3 => apply_small::<F, 3>(src_net, net, nz, outer, src_block),
            4 => apply_small::<F, 4>(src_net, net, nz, outer, src_block),
            _ => {
                for o in 0..outer {
                    let src = &src_net[o * src_block..(o + 1) * src_block];
                    for row in nz {
                        if row.is_empty() {
                            net.resize(net.len() + inner, 0.0);
                        }
                        let terms = row
                            .iter()
                            .map(|&(j, v)| (v, &src[j * inner..(j + 1) * inner]));
                        extend_combination::<F>(net, terms);
                    }
                }
            }
        }
    }
}

/// `apply_along` for rows of `C` values (the last axis): fixed-size inner loops.
#[inline(always)]
fn apply_small<const F: bool, const C: usize>(
    src_net: &[f64],
    net: &mut Vec<f64>,
    nz: &[Vec<(usize, f64)>],
    outer: usize,
    src_block: usize,
) {
    for o in 0..outer {
        let src = &src_net[o * src_block..(o + 1) * src_block];
        for row in nz {
            let mut acc = [0.0; C];
            for &(j, v) in row {
                for c in 0..C {
                    acc[c] = fma::<F>(v, src[j * C + c], acc[c]);
                }
            }
            net.extend_from_slice(&acc);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The refinement product's compiled copies agree: the AVX2+FMA and
    /// AVX-512 copies bit for bit with the same fused arithmetic outside
    /// them, the baseline copy to rounding; rows of 1 to 4 values (fixed-size loops) and of 11
    /// (the general loop), empty operator rows included.
    #[test]
    fn refinement_product_is_the_same_on_both_instruction_sets() {
        use crate::simd::{fused_on, run_on, Isa};
        let (outer, cols) = (3, 9);
        let nz: Vec<Vec<(usize, f64)>> = (0..12)
            .map(|i| {
                (0..cols)
                    .filter(|j| (i + j) % 3 != 0 && i != 5)
                    .map(|j| (j, (f64::from((i * cols + j) as u32) * 0.71).sin()))
                    .collect()
            })
            .collect();
        let mut differ = false;
        for inner in [1, 2, 3, 4, 11] {
            let src: Vec<f64> = (0..outer * cols * inner)
                .map(|i| (f64::from(i as u32) * 0.37).cos())
                .collect();
            let on = |isa| {
                let mut net = Vec::new();
                run_on(
                    isa,
                    Apply {
                        src_net: &src,
                        net: &mut net,
                        nz: &nz,
                        outer,
                        src_block: cols * inner,
                        inner,
                    },
                );
                net
            };
            let (base, fused) = (on(Isa::Baseline), on(Isa::FusedInBaseline));
            assert_eq!(base.len(), outer * nz.len() * inner);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            for isa in [Isa::Avx2Fma, Isa::Avx512] {
                let want = if fused_on(isa) { &fused } else { &base };
                assert_eq!(bits(&on(isa)), bits(want), "inner {inner}, {isa:?}");
            }
            for (a, b) in base.iter().zip(&fused) {
                assert!(
                    (a - b).abs() <= 16.0 * f64::EPSILON,
                    "inner {inner}: {a} vs {b}"
                );
            }
            differ |= bits(&base) != bits(&fused);
        }
        assert!(differ, "the data must tell the copies apart");
    }

    /// The user's points and weights of a refined spline, derived lazily from
    /// its net, rebuild the same spline: equal values, and equal (derived
    /// once, then cached) on every access; equality forces the derivation.
    #[test]
    fn derived_user_points_rebuild_the_refined_spline() {
        for (rational, closed) in [(false, false), (true, false), (true, true)] {
            let s = crate::tensor::test_support::wavy_solid(5, 2, rational, [false, closed, false]);
            let r = s
                .refine(0, &[0.3, 0.6])
                .unwrap()
                .refine(1, &[0.25])
                .unwrap();
            assert!(r.user.get().is_none(), "nothing derived yet");
            let cp = r.control_points().to_vec();
            assert_eq!(r.control_points().as_ptr(), r.control_points().as_ptr());
            let shape = r.control_shape();
            let user: Vec<usize> = shape[..3].to_vec();
            let knots: Vec<Vec<f64>> = r.directions().iter().map(|d| d.knots().to_vec()).collect();
            let degree: Vec<Option<i64>> = r
                .directions()
                .iter()
                .map(|d| Some(d.degree() as i64))
                .collect();
            let kref: Vec<Option<&[f64]>> = knots.iter().map(|k| Some(k.as_slice())).collect();
            let back = TensorSpline::new(crate::SplineInput {
                ndir: 3,
                control_shape: &shape,
                control_points: &cp,
                weights: r.weights().map(|w| (&user[..], w)),
                degree: &degree,
                knots: &kref,
                closed: &[false, closed, false],
            })
            .unwrap();
            let x: Vec<f64> = (0..300)
                .map(|i| (f64::from(i) * 0.618_034).fract())
                .collect();
            let (a, b, c) = (
                s.evaluate(&x).unwrap(),
                r.evaluate(&x).unwrap(),
                back.evaluate(&x).unwrap(),
            );
            for ((a, b), c) in a.iter().zip(&b).zip(&c) {
                assert!(
                    (a - b).abs() <= 1e-13 && (b - c).abs() <= 1e-13,
                    "{a} {b} {c}"
                );
            }
            let again = s
                .refine(0, &[0.3, 0.6])
                .unwrap()
                .refine(1, &[0.25])
                .unwrap();
            assert!(again == r && again.user.get().is_some());
        }
    }

    /// A clamped curve of degree `p` in the plane over `knots` (open).
    fn curve(p: usize, knots: &[f64]) -> TensorSpline {
        let n = knots.len() - p - 1;
        let pts: Vec<f64> = (0..2 * n).map(|i| (i as f64 * 0.71).sin()).collect();
        TensorSpline::new(crate::SplineInput {
            ndir: 1,
            control_shape: &[n, 2],
            control_points: &pts,
            weights: None,
            degree: &[Some(p as i64)],
            knots: &[Some(knots)],
            closed: &[false],
        })
        .unwrap()
    }

    fn clamped_knots(p: usize, interior: &[f64]) -> Vec<f64> {
        let mut k = vec![0.0; p + 1];
        k.extend_from_slice(interior);
        k.extend(vec![1.0; p + 1]);
        k
    }

    fn max_diff(a: &TensorSpline, b: &TensorSpline, x: &[f64]) -> f64 {
        let (va, vb) = (a.evaluate(x).unwrap(), b.evaluate(x).unwrap());
        va.iter()
            .zip(&vb)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max)
    }

    /// The affine map runs on the homogeneous net: the points are the map of
    /// the points to rounding (a few ulps, relative), the weights are the
    /// same bits, and the solid evaluates as the map of the old one.
    #[test]
    fn affine_maps_the_homogeneous_net() {
        for closed in [[false; 3], [false, true, false]] {
            let s = crate::tensor::test_support::wavy_solid(4, 2, true, closed);
            let a = [0.8, -0.6, 0.1, 0.6, 0.8, -0.2, 0.05, 0.3, 1.7];
            let b = [1e3, -2.5, 0.125];
            let t = s.affine(&a, &b).unwrap();
            let bits = |w: &[f64]| w.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(t.weights().unwrap()), bits(s.weights().unwrap()));
            for (p, q) in s
                .control_points()
                .chunks(3)
                .zip(t.control_points().chunks(3))
            {
                for i in 0..3 {
                    let want: f64 = (0..3).map(|j| a[i * 3 + j] * p[j]).sum::<f64>() + b[i];
                    let scale: f64 =
                        (0..3).map(|j| (a[i * 3 + j] * p[j]).abs()).sum::<f64>() + b[i].abs();
                    assert!(
                        (q[i] - want).abs() <= 4.0 * f64::EPSILON * scale,
                        "{} vs {want}",
                        q[i]
                    );
                }
            }
            let x: Vec<f64> = (0..90)
                .map(|i| (f64::from(i) * 0.618_034).fract())
                .collect();
            // a refined solid's net is not rebuilt from its rounded points:
            // the identity map leaves it, and every value, bit for bit
            let r = s.refine(0, &[0.3, 0.7]).unwrap();
            let same = r
                .affine(&[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0], &[0.0; 3])
                .unwrap();
            assert_eq!(
                bits(&same.evaluate(&x).unwrap()),
                bits(&r.evaluate(&x).unwrap())
            );
            let (vs, vt) = (s.evaluate(&x).unwrap(), t.evaluate(&x).unwrap());
            for (p, q) in vs.chunks(3).zip(vt.chunks(3)) {
                for i in 0..3 {
                    let want: f64 = (0..3).map(|j| a[i * 3 + j] * p[j]).sum::<f64>() + b[i];
                    assert!((q[i] - want).abs() <= 1e-12 * 1e3, "{} vs {want}", q[i]);
                }
            }
        }
    }

    /// Elevation by 40 of a cubic with interior knots (one of them double):
    /// the same curve to rounding, the degree and knot counts the rule says,
    /// and quick (it took 1.4 s in a release build before).
    #[test]
    fn elevation_by_forty_is_exact_and_quick() {
        let c = curve(3, &clamped_knots(3, &[0.2, 0.5, 0.5, 0.7]));
        let t0 = std::time::Instant::now();
        let e = c.elevate_degree(0, 40).unwrap();
        let took = t0.elapsed();
        assert!(took.as_secs_f64() < 2.0, "{took:?}");
        assert_eq!(e.dirs[0].degree, 43);
        // each of the 4 distinct knot values of the domain's inside gains 40 copies
        assert_eq!(e.dirs[0].n, 8 + 40 * 4);
        let x: Vec<f64> = (0..=200).map(|i| f64::from(i) / 200.0).collect();
        assert!(max_diff(&c, &e, &x) <= 1e-14, "{}", max_diff(&c, &e, &x));
    }

    /// No cap on `times` but the multiplicity rule: a degree-64 curve (the
    /// highest degree) takes a knot 64 times, and one more is refused with
    /// the argument and the real numbers.
    #[test]
    fn insertion_is_limited_by_the_multiplicity_rule_alone() {
        let p = 64;
        let c = curve(p, &clamped_knots(p, &[0.5]));
        let r = c.insert_knot(0, 0.25, 64).unwrap();
        assert_eq!(r.dirs[0].n, c.dirs[0].n + 64);
        let x: Vec<f64> = (0..=50).map(|i| f64::from(i) / 50.0).collect();
        assert!(max_diff(&c, &r, &x) <= 1e-12, "{}", max_diff(&c, &r, &x));
        let e = c.insert_knot(0, 0.5, 64).unwrap_err().to_string();
        assert!(
            e.starts_with("times: ")
                && e.contains("knot 0.5 would have multiplicity 65 (1 + 64 inserted)")
                && e.contains("at most 64 times for degree 64"),
            "{e}"
        );
        let e = c.refine(0, &[0.5; 70]).unwrap_err().to_string();
        assert!(
            e.starts_with("values: ") && e.contains("multiplicity 71 (1 + 70"),
            "{e}"
        );
    }

    /// `elevate_degree` has no cap of its own on `times`: the degree rule and
    /// the size limit decide, before the work.
    #[test]
    fn elevation_is_limited_by_the_degree_rule_and_the_size_limit() {
        let c = curve(3, &clamped_knots(3, &[0.5]));
        assert_eq!(c.elevate_degree(0, 61).unwrap().dirs[0].degree, 64);
        let e = c.elevate_degree(0, 62).unwrap_err().to_string();
        assert!(e.contains("65"), "{e}");
        let e = c.elevate_degree(0, i64::MAX).unwrap_err().to_string();
        assert!(e.contains("degree"), "{e}");
    }

    /// The compressed identity gives the plain identity's operators bit for
    /// bit: knot insertion, clamping an unclamped direction, splitting,
    /// elevation and reversal of directions of 200 points, degrees 0 to 4.
    #[test]
    fn the_compressed_identity_gives_the_same_operators() {
        for p in 0..=4usize {
            let n = 200;
            // unclamped, with a double knot
            let mut knots: Vec<f64> = (0..n + p + 1).map(|i| i as f64 * 0.37).collect();
            if p >= 2 {
                knots[60] = knots[61];
            }
            let dir = Direction::new(p, knots.clone(), n, false);
            let lo = knots[p];
            let hi = knots[n];
            let x = lo + 0.3 * (hi - lo);
            type Op = Box<dyn Fn(&FatCurve) -> Vec<FatCurve>>;
            let ops: Vec<Op> = vec![
                Box::new(move |c: &FatCurve| vec![c.refine(&[x, x, lo + 0.71 * (hi - lo)])]),
                Box::new(|c: &FatCurve| vec![c.clamp()]),
                Box::new(move |c: &FatCurve| {
                    let (a, b) = c.clamp().split(x);
                    vec![a, b]
                }),
                Box::new(|c: &FatCurve| vec![c.reversed()]),
                Box::new(move |c: &FatCurve| {
                    vec![if p == 0 {
                        c.clone()
                    } else {
                        c.clamp().elevate(5)
                    }]
                }),
            ];
            let k = 2 * (3 * p + 4) + 3;
            for op in &ops {
                let plain = plain_operators(&dir, op).unwrap();
                let colored = colored_operators(&dir, k, op)
                    .unwrap()
                    .expect("rows within the band");
                for (a, b) in plain.iter().zip(&colored) {
                    assert_eq!(a.knots, b.knots);
                    assert_eq!(a.rows.len(), b.rows.len());
                    for (ra, rb) in a.rows.iter().zip(&b.rows) {
                        let bits = |r: &[(usize, f64)]| {
                            r.iter().map(|&(j, v)| (j, v.to_bits())).collect::<Vec<_>>()
                        };
                        assert_eq!(bits(ra), bits(rb), "degree {p}");
                    }
                }
            }
        }
    }

    /// A long direction (4500 points, above the plain identity's block of
    /// 4096) runs on the compressed identity: reversal, splitting and
    /// refinement give the same curve.
    #[test]
    fn a_long_direction_gives_the_same_curve() {
        let n = 4500;
        let interior: Vec<f64> = (1..n - 3).map(|i| i as f64 / (n - 3) as f64).collect();
        let c = curve(3, &clamped_knots(3, &interior));
        let x: Vec<f64> = (0..=97).map(|i| f64::from(i) / 97.0).collect();
        let mirrored: Vec<f64> = x.iter().map(|t| 1.0 - t).collect();
        let r = c.reverse(0).unwrap();
        let (vc, vr) = (c.evaluate(&x).unwrap(), r.evaluate(&mirrored).unwrap());
        // the mirrored parameters and knots are rounded: times the speed, about n
        let d = vc
            .iter()
            .zip(&vr)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(d <= 1e-11, "{d}");
        let (a, b) = c.split(0, 0.37).unwrap();
        let (lo, hi): (Vec<f64>, Vec<f64>) = x.iter().partition(|&&t| t <= 0.37);
        assert!(max_diff(&c, &a, &lo) <= 1e-13 && max_diff(&c, &b, &hi) <= 1e-13);
        let f = c.refine(0, &[0.123_456, 0.5, 0.987]).unwrap();
        assert_eq!(f.dirs[0].n, n + 3);
        assert!(max_diff(&c, &f, &x) <= 1e-13);
    }

    /// Split, clamp and reversal are operators on the identity like the
    /// others: a closed direction splits into parts that join, reverses
    /// into the mirrored spline, and clamps into the same geometry.
    #[test]
    fn split_clamp_and_reverse_of_a_closed_direction() {
        let s = crate::tensor::test_support::wavy_solid(5, 2, true, [false, true, false]);
        let (lo, hi) = s.dirs[1].domain();
        let mid = lo + 0.3 * (hi - lo);
        let (a, b) = s.split(1, mid).unwrap();
        let c = s.clamped().unwrap();
        let r = s.reverse(1).unwrap();
        assert!(r.dirs[1].closed && !c.dirs[1].closed);
        for i in 0..40 {
            let u = f64::from(i) / 39.0;
            let v = lo + (hi - lo) * (f64::from(i) * 0.618_034).fract();
            let w = (f64::from(i) * 0.414_214).fract();
            let want = s.evaluate(&[u, v, w]).unwrap();
            let part = if v <= mid { &a } else { &b };
            for got in [
                part.evaluate(&[u, v, w]).unwrap(),
                c.evaluate(&[u, v, w]).unwrap(),
                r.evaluate(&[u, lo + hi - v, w]).unwrap(),
            ] {
                for k in 0..3 {
                    assert!((got[k] - want[k]).abs() <= 1e-13, "{got:?} vs {want:?}");
                }
            }
        }
    }

    #[test]
    fn periodic_canonical_vectors() {
        let d: Vec<f64> = (0..=4).map(|i| f64::from(i) / 4.0).collect();
        assert_eq!(
            periodic_from_domain(&d, 2),
            vec![-0.5, -0.25, 0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5]
        );
        let circle = [0.0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1.0, 1.0];
        assert_eq!(
            periodic_from_domain(&circle, 2),
            vec![-0.25, 0.0, 0.0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1.0, 1.0, 1.25, 1.25]
        );
    }
}
