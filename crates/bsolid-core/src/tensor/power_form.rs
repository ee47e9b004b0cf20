//! The power-form kernels ([`super::Strategy::PowerForm`]): scattered values
//! and Jacobians of degrees up to [`POWER_FORM_MAX_DEGREE`], written so that
//! the compiler can keep everything in registers.
//!
//! The stack kernels make the stride a constant and the heap kernels take
//! every loop bound at run time. Here the two bounds that matter are compile-time constants, chosen at run time
//! by one `match` per call (not per point):
//!
//! - `C`, the stride of the homogeneous net (`dim`, or `dim + 1` when
//!   rational): one control point is one `[f64; C]`, one SIMD register for
//!   `C = 4` (a rational 3-D net);
//! - `KW`, the number of non-zero basis functions in the innermost (w)
//!   direction, `degree + 1`: the w-run of the net touched by a point is
//!   contiguous, `KW * C` values, contracted fully unrolled.
//!
//! Points go in batches: first, per direction, the spans and the basis values
//! of the whole batch (for degrees 2 and 3 from the [`PowerForm`] of the span,
//! one Horner pass on a SIMD vector; degree 1 by its one-step recurrence),
//! then the contractions, whose `(p+1) (q+1)` rows and net offsets are one
//! flat loop. Degrees above [`POWER_FORM_MAX_DEGREE`] use the stack or heap kernels.
//! Products are accumulated with fused multiply-adds where the CPU has them.
//!
//! Outputs are written once, through [`Slot`], also into memory that need not
//! be initialised (the caller's array, e.g. a fresh NumPy array): no
//! zero-filling pass over the output, and no page of it touched twice. A
//! non-finite result is noticed as it is written, never by reading back.

use super::arith::fma;
use super::project::project;
use super::{Slot, TensorSpline, POWER_FORM_MAX_DEGREE};
use crate::basis::{basis_funs_fixed, ders_basis_funs, BasisScratch};
use crate::simd::{self, Isa, Kernel};

/// Basis functions per direction in the power form, one SIMD vector:
/// degrees up to [`POWER_FORM_MAX_DEGREE`].
pub(super) const WIDTH: usize = POWER_FORM_MAX_DEGREE + 1;

/// The non-zero basis functions of every span of a direction of degree
/// at most [`POWER_FORM_MAX_DEGREE`], in power form in the span's own scale: for span `s` of
/// length `h` and end `e` (0: about `knots[s]`, 1: about `knots[s + 1]`),
/// `coef[m][i]` is the coefficient of `y^m` in `N_{s-p+i}(knots[s + e] + h y)`,
/// zero-padded to `WIDTH x WIDTH` (the Taylor coefficients `h^m N^(m) / m!` at
/// that end, from Piegl & Tiller A2.3).
///
/// A point uses the expansion about the nearer end of its span, so `|y|` is
/// at most 1/2 and, at a knot, `y = 0` and the values are exactly those of
/// the recurrence there (a clamped end interpolates exactly). Evaluating all
/// `WIDTH` functions is then `WIDTH - 1` fused multiply-adds of one SIMD vector
/// (Horner), with no division and no data-dependent branch, instead of the
/// `O(p^2)` recurrence.
///
/// In the span's scale the coefficients of a function bounded by 1 on the
/// span are bounded by a constant (48 for a cubic: Markov's inequality, the
/// shifted Chebyshev polynomial), whatever `h` is, so nothing overflows or
/// underflows: they are computed on the local knots mapped by
/// `(k - knots[s + e]) / h`. A span shorter than 2^-1000 or longer than
/// 2^1000 (where `1 / h` would lose bits), or coefficients that come out
/// beyond that bound or not finite, make the whole direction [`ok`](Self::ok)
/// false, and such a spline takes the stack or heap kernels.
#[derive(Debug, Clone, PartialEq, Default)]
pub(crate) struct PowerForm {
    coef: Vec<f64>,
    origin: Vec<f64>,
    mid: Vec<f64>,
    inv_h: Vec<f64>,
    /// Every span's table is accurate: the power-form kernels may use it.
    pub(super) ok: bool,
}

/// Spans whose power form is used: `2^-1000 <= h <= 2^1000`.
const H_MIN: f64 = 9.332636185032189e-302; // 2^-1000
const H_MAX: f64 = 1.0715086071862673e301; // 2^1000
/// Bound on the power-form coefficients of a basis function of degree at
/// most [`POWER_FORM_MAX_DEGREE`] in
/// its span's scale (48 in exact arithmetic), with room for rounding.
const COEF_MAX: f64 = 64.0;

impl PowerForm {
    /// The table for `n` control points of degree `p` (empty above [`POWER_FORM_MAX_DEGREE`]).
    pub(super) fn new(knots: &[f64], n: usize, p: usize) -> Self {
        if p > POWER_FORM_MAX_DEGREE {
            return Self::default();
        }
        let spans = n - p;
        let mut coef = vec![0.0; spans * 2 * WIDTH * WIDTH];
        let mut origin = vec![0.0; spans * 2];
        let mut mid = vec![f64::INFINITY; spans];
        let mut inv_h = vec![0.0; spans];
        let mut ok = true;
        let mut scratch = BasisScratch::new(p);
        let mut ders = vec![0.0; (p + 1) * (p + 1)];
        let mut local = vec![0.0; 2 * p + 2];
        for k in 0..spans {
            let span = k + p;
            let (a, b) = (knots[span], knots[span + 1]);
            if !(a < b) {
                continue; // an empty span is never the span of a parameter
            }
            let h = b - a;
            if !(H_MIN..=H_MAX).contains(&h) {
                ok = false;
                continue;
            }
            mid[k] = a + 0.5 * h;
            inv_h[k] = 1.0 / h;
            for (e, t0) in [a, b].into_iter().enumerate() {
                origin[2 * k + e] = t0;
                let c = &mut coef[(2 * k + e) * WIDTH * WIDTH..(2 * k + e + 1) * WIDTH * WIDTH];
                // values at the end from the knots as given (exactly the
                // recurrence's), the derivatives in the span's scale
                ders_basis_funs(knots, span, p, t0, 0, &mut scratch, &mut ders);
                c[..=p].copy_from_slice(&ders[..=p]);
                for (l, &kn) in local.iter_mut().zip(&knots[span - p..=span + p + 1]) {
                    *l = (kn - t0) / h;
                }
                ders_basis_funs(&local, p, p, 0.0, p, &mut scratch, &mut ders);
                let mut factorial = 1.0;
                for m in 1..=p {
                    factorial *= m as f64;
                    for i in 0..=p {
                        let v = ders[m * (p + 1) + i] / factorial;
                        ok &= v.abs() <= COEF_MAX; // false for NaN too
                        c[m * WIDTH + i] = v;
                    }
                }
            }
        }
        if !ok {
            // the stack or heap kernels serve this direction: keep no partial table
            return Self::default();
        }
        Self {
            coef,
            origin,
            mid,
            inv_h,
            ok,
        }
    }

    /// The `WIDTH` basis values (zeros after the `p + 1` non-zero ones) of
    /// span `k` (counted from the first, `span - p`) at `t`.
    #[inline(always)]
    fn eval<const F: bool>(&self, k: usize, t: f64) -> [f64; WIDTH] {
        let e = 2 * k + usize::from(t > self.mid[k]);
        let y = (t - self.origin[e]) * self.inv_h[k];
        let c = &self.coef[e * WIDTH * WIDTH..(e + 1) * WIDTH * WIDTH];
        let mut b = [0.0; WIDTH];
        b.copy_from_slice(&c[(WIDTH - 1) * WIDTH..]);
        for m in (0..WIDTH - 1).rev() {
            for i in 0..WIDTH {
                b[i] = fma::<F>(b[i], y, c[m * WIDTH + i]);
            }
        }
        b
    }
}

impl PowerForm {
    /// [`Self::eval`] and the first derivatives, from the same Horner pass.
    #[inline(always)]
    fn eval_d<const F: bool>(&self, k: usize, t: f64) -> ([f64; WIDTH], [f64; WIDTH]) {
        let e = 2 * k + usize::from(t > self.mid[k]);
        let inv_h = self.inv_h[k];
        let y = (t - self.origin[e]) * inv_h;
        let c = &self.coef[e * WIDTH * WIDTH..(e + 1) * WIDTH * WIDTH];
        let mut b = [0.0; WIDTH];
        b.copy_from_slice(&c[(WIDTH - 1) * WIDTH..]);
        let mut d = [0.0; WIDTH];
        for m in (0..WIDTH - 1).rev() {
            for i in 0..WIDTH {
                d[i] = fma::<F>(d[i], y, b[i]);
                b[i] = fma::<F>(b[i], y, c[m * WIDTH + i]);
            }
        }
        for di in &mut d {
            *di *= inv_h; // d/dt = (d/dy) / h
        }
        (b, d)
    }
}

/// Runs the [`Kernel`] `$kernel::<C, KW, T>(s, p, o)` on the instruction
/// set `$isa`, with the stride `C` and the w-width `KW` of the spline `s` as
/// constants (a spline that [`super::Strategy::PowerForm`] serves).
macro_rules! by_stride_and_width {
    ($isa:expr, $kernel:ident, $s:expr, $p:expr, $o:expr) => {{
        macro_rules! width {
            ($c:literal) => {
                match $s.dirs[2].degree {
                    0 => simd::run_on($isa, $kernel::<$c, 1, T>($s, $p, $o)),
                    1 => simd::run_on($isa, $kernel::<$c, 2, T>($s, $p, $o)),
                    2 => simd::run_on($isa, $kernel::<$c, 3, T>($s, $p, $o)),
                    _ => simd::run_on($isa, $kernel::<$c, 4, T>($s, $p, $o)),
                }
            };
        }
        match $s.stride {
            1 => width!(1),
            2 => width!(2),
            3 => width!(3),
            _ => width!(4),
        }
    }};
}

/// Points at the parameter rows `p` into `o` (`dim` values per row), for a
/// spline that [`super::Strategy::PowerForm`] serves. Returns the first row whose result is not finite.
pub(super) fn power_form_values<T: Slot>(
    s: &TensorSpline,
    p: &[f64],
    o: &mut [T],
) -> Option<usize> {
    power_form_values_on(simd::isa(), s, p, o)
}

/// [`power_form_values`] on the instruction set `isa`.
fn power_form_values_on<T: Slot>(
    isa: Isa,
    s: &TensorSpline,
    p: &[f64],
    o: &mut [T],
) -> Option<usize> {
    by_stride_and_width!(isa, PowerFormValues, s, p, o)
}

/// The arguments of [`power_form_values_ck`], as a [`Kernel`].
struct PowerFormValues<'a, const C: usize, const KW: usize, T>(
    &'a TensorSpline,
    &'a [f64],
    &'a mut [T],
);

impl<const C: usize, const KW: usize, T: Slot> Kernel for PowerFormValues<'_, C, KW, T> {
    type Output = Option<usize>;
    const USE_AVX512: bool = true;
    #[inline(always)]
    fn run<const F: bool>(self) -> Option<usize> {
        power_form_values_ck::<F, C, KW, T>(self.0, self.1, self.2)
    }
}

/// The arguments of [`power_form_jacobians_ck`], as a [`Kernel`].
struct PowerFormJacobians<'a, const C: usize, const KW: usize, T>(
    &'a TensorSpline,
    &'a [f64],
    &'a mut [T],
);

impl<const C: usize, const KW: usize, T: Slot> Kernel for PowerFormJacobians<'_, C, KW, T> {
    type Output = Option<usize>;
    // 32 registers hold the value and derivative accumulators: 20 % faster
    const USE_AVX512: bool = true;
    #[inline(always)]
    fn run<const F: bool>(self) -> Option<usize> {
        power_form_jacobians_ck::<F, C, KW, T>(self.0, self.1, self.2)
    }
}

/// Where the control points touched by one point lie: the net strides of u
/// and v, and the offsets of the `(p+1)(q+1)` w-runs from the first touched
/// control point, for stride `C` and w-width `KW`.
struct Layout {
    su: usize,
    sv: usize,
    ku: usize,
    kv: usize,
    offs: [usize; WIDTH * WIDTH],
    nij: usize,
    /// Values from the first touched control point to the end of the last w-run.
    last: usize,
}

impl Layout {
    fn new<const C: usize, const KW: usize>(s: &TensorSpline) -> Self {
        let [du, dv, dw] = &s.dirs;
        let (su, sv) = (dv.n_net() * dw.n_net() * C, dw.n_net() * C);
        let (ku, kv) = (du.degree + 1, dv.degree + 1);
        let mut offs = [0usize; WIDTH * WIDTH];
        for i in 0..ku {
            for j in 0..kv {
                offs[i * kv + j] = i * su + j * sv;
            }
        }
        let nij = ku * kv;
        Self {
            su,
            sv,
            ku,
            kv,
            offs,
            nij,
            last: offs[nij - 1] + KW * C,
        }
    }
}

#[inline(always)]
fn power_form_values_ck<const F: bool, const C: usize, const KW: usize, T: Slot>(
    s: &TensorSpline,
    p: &[f64],
    o: &mut [T],
) -> Option<usize> {
    let nd = s.ndir;
    let dim = s.dim;
    let rational = s.is_rational();
    let [du, dv, dw] = &s.dirs;
    let Layout {
        su,
        sv,
        ku,
        kv,
        offs,
        nij,
        last,
    } = Layout::new::<C, KW>(s);
    let net = &s.net[..];
    // Points go in batches: first the spans and basis values of the whole
    // batch, one direction at a time (short independent iterations that the
    // CPU overlaps), then the contractions.
    let mut bases = [0usize; BATCH];
    let mut nb = [[[1.0, 0.0, 0.0, 0.0]; BATCH]; 3];
    for (bi, (pb, ob)) in p
        .chunks(BATCH * nd)
        .zip(o.chunks_mut(BATCH * dim))
        .enumerate()
    {
        let m = pb.len() / nd;
        bases[..m].fill(0);
        for (d, (dir, step)) in [(du, su), (dv, sv), (dw, C)]
            .into_iter()
            .enumerate()
            .take(nd)
        {
            let ts = pb.chunks_exact(nd).map(|t| t[d]);
            match dir.degree {
                0 => {
                    for (q, t) in ts.enumerate() {
                        bases[q] += dir.span(t) * step;
                    }
                }
                1 => {
                    for (q, t) in ts.enumerate() {
                        let span = dir.span(t);
                        let mut b = [0.0; 2];
                        basis_funs_fixed(&dir.knots, span, 1, t, dir.inv_row(span), &mut b);
                        nb[d][q] = [b[0], b[1], 0.0, 0.0];
                        bases[q] += (span - 1) * step;
                    }
                }
                _ => {
                    // spans first, then the basis values: two short loops
                    // whose iterations the CPU overlaps
                    let mut ks = [0usize; BATCH];
                    for (k, t) in ks.iter_mut().zip(ts.clone()) {
                        *k = dir.span(t) - dir.degree;
                    }
                    for (q, t) in ts.enumerate() {
                        nb[d][q] = dir.poly.eval::<F>(ks[q], t);
                        bases[q] += ks[q] * step;
                    }
                }
            }
        }
        if let Some(q) = contract_batch::<F, C, KW, T>(
            net,
            &bases[..m],
            &nb,
            &offs[..nij],
            last,
            ku,
            kv,
            rational,
            dim,
            ob,
        ) {
            return Some(bi * BATCH + q);
        }
    }
    None
}

/// Jacobians at the parameter rows `p` into `o` (`dim * ndir` values per
/// row, `J[x][d] = d x / d u_d` row-major), for a spline that [`super::Strategy::PowerForm`] serves.
/// Returns the first row whose result is not finite.
pub(super) fn power_form_jacobians<T: Slot>(
    s: &TensorSpline,
    p: &[f64],
    o: &mut [T],
) -> Option<usize> {
    power_form_jacobians_on(simd::isa(), s, p, o)
}

/// [`power_form_jacobians`] on the instruction set `isa`.
fn power_form_jacobians_on<T: Slot>(
    isa: Isa,
    s: &TensorSpline,
    p: &[f64],
    o: &mut [T],
) -> Option<usize> {
    by_stride_and_width!(isa, PowerFormJacobians, s, p, o)
}

/// The Jacobian kernel: values and first derivatives of the homogeneous map
/// in one pass over the touched control points (each w-run is contracted
/// with the w values and the w derivatives), then the quotient rule.
#[inline(always)]
fn power_form_jacobians_ck<const F: bool, const C: usize, const KW: usize, T: Slot>(
    s: &TensorSpline,
    p: &[f64],
    o: &mut [T],
) -> Option<usize> {
    let nd = s.ndir;
    let dim = s.dim;
    let per = dim * nd;
    let rational = s.is_rational();
    let [du, dv, dw] = &s.dirs;
    let Layout {
        su,
        sv,
        ku,
        kv,
        offs,
        last,
        ..
    } = Layout::new::<C, KW>(s);
    let net = &s.net[..];
    let mut bases = [0usize; BATCH];
    // values and derivatives per direction and point (padded directions: 1 and 0)
    let mut nb = [[[1.0, 0.0, 0.0, 0.0]; BATCH]; 3];
    let mut db = [[[0.0; WIDTH]; BATCH]; 3];
    for (bi, (pb, ob)) in p
        .chunks(BATCH * nd)
        .zip(o.chunks_mut(BATCH * per))
        .enumerate()
    {
        let m = pb.len() / nd;
        bases[..m].fill(0);
        for (d, (dir, step)) in [(du, su), (dv, sv), (dw, C)]
            .into_iter()
            .enumerate()
            .take(nd)
        {
            for (q, t) in pb.chunks_exact(nd).map(|t| t[d]).enumerate() {
                let k = dir.span(t) - dir.degree;
                if dir.degree > 0 {
                    (nb[d][q], db[d][q]) = dir.poly.eval_d::<F>(k, t);
                }
                bases[q] += k * step;
            }
        }
        for (q, (&base, dst)) in bases[..m].iter().zip(ob.chunks_exact_mut(per)).enumerate() {
            let (nu, nv, nw4) = (&nb[0][q], &nb[1][q], &nb[2][q]);
            let (du_, dv_, dw4) = (&db[0][q], &db[1][q], &db[2][q]);
            let block = &net[base..base + last];
            // a[0]: value, a[1..4]: d/du, d/dv, d/dw of the homogeneous map
            let mut a = [[0.0; C]; 4];
            for i in 0..ku {
                for j in 0..kv {
                    let row = &block[offs[i * kv + j]..offs[i * kv + j] + KW * C];
                    let mut k0 = [0.0; C];
                    let mut k1 = [0.0; C];
                    for k in 0..KW {
                        for c in 0..C {
                            k0[c] = fma::<F>(nw4[k], row[k * C + c], k0[c]);
                            k1[c] = fma::<F>(dw4[k], row[k * C + c], k1[c]);
                        }
                    }
                    let (b0, bu, bv) = (nu[i] * nv[j], du_[i] * nv[j], nu[i] * dv_[j]);
                    for c in 0..C {
                        a[0][c] = fma::<F>(b0, k0[c], a[0][c]);
                        a[1][c] = fma::<F>(bu, k0[c], a[1][c]);
                        a[2][c] = fma::<F>(bv, k0[c], a[2][c]);
                        a[3][c] = fma::<F>(b0, k1[c], a[3][c]);
                    }
                }
            }
            let mut finite = true;
            for d in 0..nd {
                for x in 0..dim {
                    let v = if rational {
                        let w = a[0][C - 1];
                        // (A_d - w_d S) / w with S = A / w
                        project(a[1 + d][x] - a[1 + d][C - 1] * project(a[0][x], w), w)
                    } else {
                        a[1 + d][x]
                    };
                    finite &= v.is_finite();
                    dst[x * nd + d].set(v);
                }
            }
            if !finite {
                return Some(bi * BATCH + q);
            }
        }
    }
    None
}

/// Points per batch of [`power_form_values_ck`].
const BATCH: usize = 32;

/// The contractions of one batch: point `q` has its first touched control
/// point at `bases[q]` and basis values `nb[d][q]`; writes `dim` values per
/// point and returns the first point that is not finite.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn contract_batch<const F: bool, const C: usize, const KW: usize, T: Slot>(
    net: &[f64],
    bases: &[usize],
    nb: &[[[f64; WIDTH]; BATCH]; 3],
    offs: &[usize],
    last: usize,
    ku: usize,
    kv: usize,
    rational: bool,
    dim: usize,
    o: &mut [T],
) -> Option<usize> {
    let nij = offs.len();
    for (row, (&base, dst)) in bases.iter().zip(o.chunks_exact_mut(dim)).enumerate() {
        let (nu, nv) = (&nb[0][row], &nb[1][row]);
        let mut nw = [0.0; KW];
        nw.copy_from_slice(&nb[2][row][..KW]);
        let mut nuv = [0.0; WIDTH * WIDTH];
        for i in 0..ku {
            for j in 0..kv {
                nuv[i * kv + j] = nu[i] * nv[j];
            }
        }
        let block = &net[base..base + last];
        // each (i, j) row: its w-run contracted with nw, then added with
        // weight nu[i] nv[j] into one of four accumulators (four independent
        // chains of fused multiply-adds instead of one long one)
        let w_run = |off: usize| {
            let row = &block[off..off + KW * C];
            let mut ak = [0.0; C];
            for k in 0..KW {
                for c in 0..C {
                    ak[c] = fma::<F>(nw[k], row[k * C + c], ak[c]);
                }
            }
            ak
        };
        let mut acc = [[0.0; C]; 4];
        let (offs4, offs_rest) = offs[..nij].split_at(nij / 4 * 4);
        let (nuv4, nuv_rest) = nuv[..nij].split_at(nij / 4 * 4);
        for (o4, b4) in offs4.chunks_exact(4).zip(nuv4.chunks_exact(4)) {
            for q in 0..4 {
                let ak = w_run(o4[q]);
                for c in 0..C {
                    acc[q][c] = fma::<F>(b4[q], ak[c], acc[q][c]);
                }
            }
        }
        for (q, (&off, &b)) in offs_rest.iter().zip(nuv_rest).enumerate() {
            let ak = w_run(off);
            for c in 0..C {
                acc[q][c] = fma::<F>(b, ak[c], acc[q][c]);
            }
        }
        let mut a = [0.0; C];
        for c in 0..C {
            a[c] = (acc[0][c] + acc[1][c]) + (acc[2][c] + acc[3][c]);
        }
        let mut finite = true;
        if rational {
            let w = a[C - 1];
            for x in 0..C - 1 {
                let v = project(a[x], w);
                finite &= v.is_finite();
                dst[x].set(v);
            }
        } else {
            for x in 0..C {
                finite &= a[x].is_finite();
                dst[x].set(a[x]);
            }
        }
        if !finite {
            return Some(row);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::super::grid::{grid_w_projected_on, BasisMatrix, UvStage, WHomStage};
    use super::*;
    use crate::knots::{find_span, validate};
    use crate::tensor::test_support::{gapped_knots, wavy_solid};
    use crate::tensor::Direction;
    use proptest::prelude::*;

    fn solid(rational: bool, degree: i64) -> TensorSpline {
        wavy_solid(6, degree, rational, [false; 3])
    }

    /// A non-finite value inside the fast kernels (here planted in the net,
    /// as extreme input could make one) is an error naming the first point
    /// that has it, for scattered points and for grids, whichever chunk and
    /// batch it falls in; the same as evaluating point by point.
    #[test]
    fn non_finite_results_are_found_where_they_are() {
        for rational in [false, true] {
            for degree in [1, 2, 3, 5] {
                let mut s = solid(rational, degree);
                let c = s.stride;
                let at = ((4 * 6 + 3) * 6 + 5) * c; // control point (4, 3, 5)
                s.net[at] = f64::INFINITY;
                let g: Vec<f64> = (0..37).map(|i| f64::from(i) / 36.0).collect();
                let rows: Vec<f64> = (0..5000)
                    .flat_map(|i| {
                        [
                            0.9 - f64::from(i) * 1.7e-4,
                            (f64::from(i) * 0.618).fract(),
                            (f64::from(i) * 0.414).fract(),
                        ]
                    })
                    .collect();
                let first = rows
                    .chunks(3)
                    .position(|t| s.evaluate(t).is_err())
                    .expect("some point sees the planted value");
                let err = s.evaluate(&rows).unwrap_err().to_string();
                assert!(
                    err.contains(&format!("at params[{first}]")),
                    "{err}, want row {first}"
                );
                let jac_first = rows
                    .chunks(3)
                    .position(|t| s.jacobian(t).is_err())
                    .expect("some Jacobian sees the planted value");
                let err = s.jacobian(&rows).unwrap_err().to_string();
                assert!(
                    err.contains(&format!(
                        "jacobian overflows float64 at params[{jac_first}]"
                    )),
                    "{err}, want row {jac_first}"
                );
                let grid_first = (0..g.len() * g.len() * g.len())
                    .find(|&k| {
                        let t = [g[k / (37 * 37)], g[k / 37 % 37], g[k % 37]];
                        s.evaluate(&t).is_err()
                    })
                    .expect("some grid point sees the planted value");
                let (a, b, w) = (
                    grid_first / (37 * 37),
                    grid_first / 37 % 37,
                    grid_first % 37,
                );
                let err = s
                    .evaluate_grid(&[&g, &g, &g], None)
                    .unwrap_err()
                    .to_string();
                assert!(
                    err.contains(&format!("at u[{a}], v[{b}], w[{w}]")),
                    "{err}, want {a} {b} {w}"
                );
            }
        }
    }

    /// A spline of `ndir` directions in R^dim with uneven knots (one doubled
    /// from degree 2),
    /// a wavy net and, when rational, weights in [0.5, 2].
    fn uneven(ndir: usize, dim: usize, degree: usize, rational: bool) -> TensorSpline {
        let gaps: &[u8] = if degree < 2 {
            &[1, 3, 1, 2, 1, 2]
        } else {
            &[1, 3, 0, 2, 1, 2]
        };
        let knots = gapped_knots(gaps, degree, 0.29, 0.41);
        let n = knots.len() - degree - 1;
        let count = n.pow(ndir as u32);
        let pts: Vec<f64> = (0..count * dim).map(|i| (i as f64 * 0.37).sin()).collect();
        let w: Vec<f64> = (0..count)
            .map(|i| 1.25 + 0.75 * (i as f64 * 0.91).sin())
            .collect();
        let mut shape = vec![n; ndir];
        shape.push(dim);
        TensorSpline::new(crate::SplineInput {
            ndir,
            control_shape: &shape,
            control_points: &pts,
            weights: rational.then_some((&shape[..ndir], &w[..])),
            degree: &vec![Some(degree as i64); ndir],
            knots: &vec![Some(&knots[..]); ndir],
            closed: &vec![false; ndir],
        })
        .expect("a valid fixture")
    }

    /// Runs `f` on every instruction set and on the fused reference, and
    /// compares: the AVX2+FMA and AVX-512 copies give the reference's bits
    /// (where the CPU lacks one, the copy below it runs: the same bits, or
    /// the baseline's); the baseline copy is within 64 ulps of the largest
    /// value. Returns whether the baseline and the fused results differ
    /// anywhere (they should somewhere: then both kinds of copies really ran).
    fn on_each_isa(what: &str, f: impl Fn(Isa) -> Vec<f64>) -> bool {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let (base, fused) = (f(Isa::Baseline), f(Isa::FusedInBaseline));
        for isa in [Isa::Avx2Fma, Isa::Avx512] {
            let want = if simd::fused_on(isa) { &fused } else { &base };
            assert_eq!(bits(&f(isa)), bits(want), "{what}: {isa:?}");
        }
        let scale = fused.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        for (k, (a, b)) in base.iter().zip(&fused).enumerate() {
            assert!(
                (a - b).abs() <= 64.0 * f64::EPSILON * scale,
                "{what}[{k}]: baseline {a} vs fused {b}"
            );
        }
        bits(&base) != bits(&fused)
    }

    /// The two compiled copies of every power-form kernel (scattered values
    /// and Jacobians, the grid's u/v stage and both w stages) agree, for one
    /// to three directions, strides 1 to 4, degrees 0 to 3, polynomial and
    /// rational: the AVX2+FMA and AVX-512 copies bit for bit with the same
    /// fused arithmetic run outside them, the baseline copy to rounding (a
    /// fused multiply-add rounds once where a multiply and an add round twice).
    #[test]
    fn both_instruction_sets_agree() {
        let mut differ = 0;
        for ndir in 1..=3 {
            for (dim, rational) in [(1, false), (2, true), (3, false), (3, true)] {
                for degree in 0..WIDTH {
                    let s = uneven(ndir, dim, degree, rational);
                    assert!(super::super::Strategy::PowerForm.serves(&s));
                    let (lo, hi) = s.dirs[0].domain();
                    let rows: Vec<f64> = (0..300 * ndir)
                        .map(|i| lo + (hi - lo) * (f64::from(i as u32) * 0.618_034).fract())
                        .collect();
                    let case =
                        format!("ndir {ndir}, dim {dim}, degree {degree}, rational {rational}");
                    differ += usize::from(on_each_isa(&format!("values, {case}"), |isa| {
                        let mut o = vec![0.0; 300 * dim];
                        assert_eq!(power_form_values_on(isa, &s, &rows, &mut o), None);
                        o
                    }));
                    differ += usize::from(on_each_isa(&format!("jacobians, {case}"), |isa| {
                        let mut o = vec![0.0; 300 * dim * ndir];
                        assert_eq!(power_form_jacobians_on(isa, &s, &rows, &mut o), None);
                        o
                    }));
                    if ndir < 3 {
                        continue;
                    }
                    // a grid's rows, by hand as `TensorSpline::grid` does them
                    let g: Vec<f64> = (0..23)
                        .map(|i| lo + (hi - lo) * f64::from(i) / 22.0)
                        .collect();
                    let c = s.stride;
                    let [n2, n3] = [s.dirs[1].n_net(), s.dirs[2].n_net()];
                    let mats: Vec<BasisMatrix> = (0..3)
                        .map(|d| BasisMatrix::new(&s.dirs[d], &g, 1))
                        .collect();
                    for (a, m) in [(0, [0, 0, 0]), (7, [0, 1, 0]), (22, [1, 0, 1])] {
                        let uv = |isa| {
                            let (mut t1, mut t2) = (Vec::new(), Vec::new());
                            let first = mats[0].spans[a] - degree;
                            let bu = mats[0].row(a, m[0]);
                            simd::run_on(
                                isa,
                                UvStage {
                                    net: &s.net,
                                    bu,
                                    first_u: first,
                                    slab: n2 * n3 * c,
                                    bv: &mats[1],
                                    order_v: m[1],
                                    run: n3 * c,
                                    t1: &mut t1,
                                    t2: &mut t2,
                                },
                            );
                            t2
                        };
                        let what = format!("u/v stage at u[{a}], deriv {m:?}, {case}");
                        differ += usize::from(on_each_isa(&what, uv));
                        let t2 = uv(Isa::FusedInBaseline);
                        // (a rational derivative is finished by the quotient rule instead)
                        if !rational || m == [0, 0, 0] {
                            let what = format!("w stage at u[{a}], deriv {m:?}, {case}");
                            differ += usize::from(on_each_isa(&what, |isa| {
                                let mut o = vec![0.0; 23 * 23 * dim];
                                let r = grid_w_projected_on(
                                    isa, c, &t2, &mats[2], m[2], 23, n3, degree, rational, &mut o,
                                );
                                assert_eq!(r, None);
                                o
                            }));
                        }
                        let what = format!("homogeneous w stage at u[{a}], deriv {m:?}, {case}");
                        differ += usize::from(on_each_isa(&what, |isa| {
                            let mut hom = vec![0.0; 23 * 23 * c];
                            simd::run_on(
                                isa,
                                WHomStage {
                                    c,
                                    t2: &t2,
                                    bw: &mats[2],
                                    order: m[2],
                                    mv: 23,
                                    n3,
                                    hom: &mut hom,
                                },
                            );
                            hom
                        }));
                    }
                }
            }
        }
        // fused and separate roundings differ somewhere in most cases
        assert!(differ > 100, "only {differ} cases tell the copies apart");
    }

    proptest! {
        // many generated knot vectors repeat a knot too often and are skipped
        #![proptest_config(ProptestConfig { max_global_rejects: 1 << 20, ..ProptestConfig::default() })]

        /// The power form gives the basis values of the recurrence (A2.3) to
        /// a few ulps inside spans, exactly at every knot, and zeros after
        /// the `p + 1` non-zero values; for knots with repeats and unequal spans.
        #[test]
        fn power_form_equals_the_recurrence(gaps in prop::collection::vec(0u8..4, 2..30), p in 0usize..WIDTH, fr in prop::collection::vec(0.0f64..=1.0, 1..50)) {
            let knots = gapped_knots(&gaps, p, 0.37, 1.0);
            let n = knots.len() - p - 1;
            prop_assume!(n > p && validate(crate::error::Dir::Bare, &knots, n, p).is_ok());
            let d = Direction::new(p, knots.clone(), n, false);
            let (lo, hi) = d.domain();
            let mut ts: Vec<f64> = fr.iter().map(|f| lo + f * (hi - lo)).collect();
            let at_knots: Vec<f64> = knots.iter().copied().filter(|&k| lo <= k && k <= hi).collect();
            ts.extend(&at_knots);
            let mut s = BasisScratch::new(p);
            let mut want = vec![0.0; p + 1];
            for t in ts {
                let span = find_span(&knots, n, p, t);
                ders_basis_funs(&knots, span, p, t, 0, &mut s, &mut want);
                let k = d.span(t) - p;
                prop_assert_eq!(k, span - p);
                let exact = at_knots.contains(&t);
                // both copies of the kernels (with and without fused multiply-adds)
                for got in [d.poly.eval::<false>(k, t), d.poly.eval::<true>(k, t)] {
                    for i in 0..WIDTH {
                        let w = if i <= p { want[i] } else { 0.0 };
                        if exact || i > p {
                            prop_assert_eq!(got[i].to_bits(), w.to_bits(), "t = {} (a knot), i = {}", t, i);
                        } else {
                            prop_assert!((got[i] - w).abs() <= 8.0 * f64::EPSILON, "t = {}: {} vs {}", t, got[i], w);
                        }
                    }
                }
            }
        }
    }
}
