//! The hot loops of point evaluation, written so that the compiler can keep
//! everything in registers.
//!
//! The general kernels of [`super`] take every loop bound at run time. Here
//! the two bounds that matter are compile-time constants, chosen at run time
//! by one `match` per call (not per point):
//!
//! - `C`, the stride of the homogeneous net (`dim`, or `dim + 1` when
//!   rational): one control point is one `[f64; C]`, one SIMD register for
//!   `C = 4` (a rational 3-D net);
//! - `KW`, the number of non-zero basis functions in the innermost (w)
//!   direction, `degree + 1`: the w-run of the net touched by a point is
//!   contiguous, `KW * C` values, contracted fully unrolled.
//!
//! The u and v basis values come from a per-direction fixed-degree recurrence
//! (degrees 0 to [`MAXK`]` - 1`); their `(p+1) (q+1)` products and net offsets
//! are one flat loop. Splines of higher degree use the general kernels.
//! Products are accumulated with fused multiply-adds where the CPU has them.
//!
//! Outputs are written once, through [`Slot`], also into memory that need not
//! be initialised (the caller's array, e.g. a fresh NumPy array): no
//! zero-filling pass over the output, and no page of it touched twice. A
//! non-finite result is noticed as it is written, never by reading back.

use std::mem::MaybeUninit;

use super::{BasisMatrix, Direction, TensorSpline};

/// One output value of an evaluation: an `f64`, or a `MaybeUninit<f64>` of
/// memory not yet initialised. Kernels only ever write their outputs.
pub trait Slot: Send {
    /// Stores `v`.
    fn set(&mut self, v: f64);
}

impl Slot for f64 {
    #[inline(always)]
    fn set(&mut self, v: f64) {
        *self = v;
    }
}

impl Slot for MaybeUninit<f64> {
    #[inline(always)]
    fn set(&mut self, v: f64) {
        *self = MaybeUninit::new(v);
    }
}

/// Copies `src` to `dst`; the index of the first group of `per` values with a
/// non-finite value, if any.
pub(super) fn copy_checked<T: Slot>(src: &[f64], dst: &mut [T], per: usize) -> Option<usize> {
    let mut bad = None;
    for (k, (d, &v)) in dst.iter_mut().zip(src).enumerate() {
        if !v.is_finite() && bad.is_none() {
            bad = Some(k / per);
        }
        d.set(v);
    }
    bad
}

/// Basis functions per direction handled here: degrees up to `MAXK - 1`.
pub(super) const MAXK: usize = 4;

/// `a * b + c`, fused (one rounding) where the target has FMA, else plain.
#[inline(always)]
pub(crate) fn fma(a: f64, b: f64, c: f64) -> f64 {
    #[cfg(target_feature = "fma")]
    {
        a.mul_add(b, c)
    }
    #[cfg(not(target_feature = "fma"))]
    {
        a * b + c
    }
}

/// The `K = degree + 1` non-zero basis values on `span` at `t`: Piegl &
/// Tiller A2.2 with the reciprocal knot differences `inv` precomputed (see
/// `Direction::inv_row`), unrolled for the fixed `K`.
#[inline(always)]
fn basis_const<const K: usize>(knots: &[f64], span: usize, t: f64, inv: &[f64]) -> [f64; K] {
    let p = K - 1;
    let mut n = [0.0; K];
    n[0] = 1.0;
    if p == 0 {
        return n;
    }
    // knots[span + 1 - p ..= span + p] and the p (p + 1) / 2 reciprocals
    let kn = &knots[span + 1 - p..span + 1 + p];
    let inv = &inv[..p * (p + 1) / 2];
    let mut left = [0.0; K];
    let mut right = [0.0; K];
    let mut k = 0;
    for j in 1..K {
        left[j] = t - kn[p - j];
        right[j] = kn[p + j - 1] - t;
        let mut saved = 0.0;
        for r in 0..j {
            let temp = n[r] * inv[k];
            k += 1;
            n[r] = fma(right[r + 1], temp, saved);
            saved = left[j - r] * temp;
        }
        n[j] = saved;
    }
    n
}

/// The first non-zero basis index and the `degree + 1 <= MAXK` non-zero
/// basis values of `dir` at `t` (zeros after them).
#[inline(always)]
fn basis_upto4(dir: &Direction, t: f64) -> (usize, [f64; MAXK]) {
    let mut out = [0.0; MAXK];
    let span = dir.span(t);
    let inv = dir.inv_row(span);
    match dir.degree {
        0 => out[0] = 1.0,
        1 => out[..2].copy_from_slice(&basis_const::<2>(&dir.knots, span, t, inv)),
        2 => out[..3].copy_from_slice(&basis_const::<3>(&dir.knots, span, t, inv)),
        _ => out = basis_const::<4>(&dir.knots, span, t, inv),
    }
    (span - dir.degree, out)
}

/// The `KW` basis values in w, from the recurrence of exactly that size.
#[inline(always)]
fn basis_w<const KW: usize>(dir: &Direction, t: f64) -> (usize, [f64; KW]) {
    let span = dir.span(t);
    (span + 1 - KW, basis_const::<KW>(&dir.knots, span, t, dir.inv_row(span)))
}

/// Whether [`value_rows`] serves this spline.
pub(super) fn fits(s: &TensorSpline) -> bool {
    s.stride <= 4 && s.dirs.iter().all(|d| d.degree < MAXK)
}

/// Points at the parameter rows `p` into `o` (`dim` values per row), for a
/// spline that [`fits`]. Returns the first row whose result is not finite.
pub(super) fn value_rows<T: Slot>(s: &TensorSpline, p: &[f64], o: &mut [T]) -> Option<usize> {
    macro_rules! go {
        ($c:literal) => {
            match s.dirs[2].degree {
                0 => rows_ck::<$c, 1, T>(s, p, o),
                1 => rows_ck::<$c, 2, T>(s, p, o),
                2 => rows_ck::<$c, 3, T>(s, p, o),
                _ => rows_ck::<$c, 4, T>(s, p, o),
            }
        };
    }
    match s.stride {
        1 => go!(1),
        2 => go!(2),
        3 => go!(3),
        _ => go!(4),
    }
}

#[inline(always)]
fn rows_ck<const C: usize, const KW: usize, T: Slot>(
    s: &TensorSpline,
    p: &[f64],
    o: &mut [T],
) -> Option<usize> {
    let nd = s.ndir;
    let dim = s.dim;
    let rational = s.is_rational();
    let [du, dv, dw] = &s.dirs;
    let (n2, n3) = (dv.n_net(), dw.n_net());
    let (su, sv) = (n2 * n3 * C, n3 * C);
    let (ku, kv) = (du.degree + 1, dv.degree + 1);
    // net offsets of the (i, j) rows relative to the first touched point
    let mut offs = [0usize; MAXK * MAXK];
    for i in 0..ku {
        for j in 0..kv {
            offs[i * kv + j] = i * su + j * sv;
        }
    }
    let nij = ku * kv;
    let last = offs[nij - 1] + KW * C;
    let net = &s.net[..];
    for (row, (t, dst)) in p.chunks_exact(nd).zip(o.chunks_exact_mut(dim)).enumerate() {
        let t3 = s.row3(t);
        let (fu, nu) = basis_upto4(du, t3[0]);
        let (fv, nv) = if nd > 1 { basis_upto4(dv, t3[1]) } else { (0, [1.0, 0.0, 0.0, 0.0]) };
        let (fw, nw) = if nd > 2 { basis_w::<KW>(dw, t3[2]) } else { (0, [1.0; KW]) };
        let mut nuv = [0.0; MAXK * MAXK];
        for i in 0..ku {
            for j in 0..kv {
                nuv[i * kv + j] = nu[i] * nv[j];
            }
        }
        let base = fu * su + fv * sv + fw * C;
        let block = &net[base..base + last];
        // each (i, j) row: its w-run contracted with nw, then added with
        // weight nu[i] nv[j] into one of four accumulators (four independent
        // chains of fused multiply-adds instead of one long one)
        let w_run = |off: usize| {
            let row = &block[off..off + KW * C];
            let mut ak = [0.0; C];
            for k in 0..KW {
                for c in 0..C {
                    ak[c] = fma(nw[k], row[k * C + c], ak[c]);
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
                    acc[q][c] = fma(b4[q], ak[c], acc[q][c]);
                }
            }
        }
        for (q, (&off, &b)) in offs_rest.iter().zip(nuv_rest).enumerate() {
            let ak = w_run(off);
            for c in 0..C {
                acc[q][c] = fma(b, ak[c], acc[q][c]);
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
                let v = a[x] / w;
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

/// The last (w) stage of a grid for one u index: for every (v, w) grid point
/// `acc = sum_k Bw[g, k] t2[b, sw - r + k, :]`, then the point itself (divided
/// by its weight when rational) written to `o`. Returns the index of the first
/// point that is not finite.
#[allow(clippy::too_many_arguments)]
pub(super) fn grid_w<T: Slot>(
    c: usize,
    t2: &[f64],
    bw: &BasisMatrix,
    order: usize,
    mv: usize,
    n3: usize,
    r: usize,
    rational: bool,
    o: &mut [T],
) -> Option<usize> {
    macro_rules! go {
        ($c:literal) => {
            match r {
                0 => grid_w_ck::<$c, 1, T>(t2, bw, order, mv, n3, rational, o),
                1 => grid_w_ck::<$c, 2, T>(t2, bw, order, mv, n3, rational, o),
                2 => grid_w_ck::<$c, 3, T>(t2, bw, order, mv, n3, rational, o),
                3 => grid_w_ck::<$c, 4, T>(t2, bw, order, mv, n3, rational, o),
                _ => grid_w_c::<$c, T>(t2, bw, order, mv, n3, r, rational, o),
            }
        };
    }
    match c {
        1 => go!(1),
        2 => go!(2),
        3 => go!(3),
        _ => go!(4),
    }
}

/// Writes one grid point (divided by its weight when rational); whether it is finite.
#[inline(always)]
fn finish_point<const C: usize, T: Slot>(acc: &[f64; C], rational: bool, dst: &mut [T]) -> bool {
    let mut finite = true;
    if rational {
        let inv = 1.0 / acc[C - 1];
        for x in 0..C - 1 {
            let v = acc[x] * inv;
            finite &= v.is_finite();
            dst[x].set(v);
        }
    } else {
        for x in 0..C {
            finite &= acc[x].is_finite();
            dst[x].set(acc[x]);
        }
    }
    finite
}

fn grid_w_ck<const C: usize, const KW: usize, T: Slot>(
    t2: &[f64],
    bw: &BasisMatrix,
    order: usize,
    mv: usize,
    n3: usize,
    rational: bool,
    o: &mut [T],
) -> Option<usize> {
    let mw = bw.spans.len();
    let dim = if rational { C - 1 } else { C };
    for bi in 0..mv {
        let row = &t2[bi * n3 * C..(bi + 1) * n3 * C];
        let out_row = &mut o[bi * mw * dim..(bi + 1) * mw * dim];
        for (g, dst) in out_row.chunks_exact_mut(dim).enumerate() {
            let first = bw.spans[g] + 1 - KW;
            let b = bw.row(g, order);
            let src = &row[first * C..first * C + KW * C];
            let mut acc = [0.0; C];
            for k in 0..KW {
                for c in 0..C {
                    acc[c] = fma(b[k], src[k * C + c], acc[c]);
                }
            }
            if !finish_point::<C, T>(&acc, rational, dst) {
                return Some(bi * mw + g);
            }
        }
    }
    None
}

#[allow(clippy::too_many_arguments)]
fn grid_w_c<const C: usize, T: Slot>(
    t2: &[f64],
    bw: &BasisMatrix,
    order: usize,
    mv: usize,
    n3: usize,
    r: usize,
    rational: bool,
    o: &mut [T],
) -> Option<usize> {
    let mw = bw.spans.len();
    let dim = if rational { C - 1 } else { C };
    for bi in 0..mv {
        let row = &t2[bi * n3 * C..(bi + 1) * n3 * C];
        let out_row = &mut o[bi * mw * dim..(bi + 1) * mw * dim];
        for (g, dst) in out_row.chunks_exact_mut(dim).enumerate() {
            let first = bw.spans[g] - r;
            let b = bw.row(g, order);
            let src = &row[first * C..(first + r + 1) * C];
            let mut acc = [0.0; C];
            for (x, &bk) in src.chunks_exact(C).zip(b) {
                for c in 0..C {
                    acc[c] = fma(bk, x[c], acc[c]);
                }
            }
            if !finish_point::<C, T>(&acc, rational, dst) {
                return Some(bi * mw + g);
            }
        }
    }
    None
}
