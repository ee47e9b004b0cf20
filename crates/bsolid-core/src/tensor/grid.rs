//! Tensor grids, by the separable method: one basis matrix per direction,
//! the net contracted one axis at a time (u, then v, then w), then the point
//! projected or the quotient rule applied.

use rayon::prelude::*;

use super::arith::{extend_combination, fma};
use super::derivs::DerivSet;
use super::output::copy_checked;
use super::project::project;
use super::strategy::Finish;
use super::{Direction, Slot, TensorSpline, GRID_WORK, PARAM_NAMES};
use crate::basis::{ders_basis_funs, BasisScratch};
use crate::error::{Error, Result};
use crate::simd::{self, Isa, Kernel};

impl TensorSpline {
    /// Separable grid evaluation into `out`; like [`Self::scattered`], a
    /// non-finite result is an error.
    ///
    /// The u values go in blocks of about [`GRID_WORK`] (at least a few rows
    /// per thread); the interrupt hook is asked between blocks.
    pub(super) fn grid<T: Slot>(
        &self,
        grids: [&[f64]; 3],
        set: &DerivSet,
        out: &mut [T],
    ) -> Result<()> {
        if out.is_empty() {
            return Ok(());
        }
        let per_u = grids[1].len() * grids[2].len() * set.outputs.len() * self.dim;
        let work_per_u =
            per_u * set.indices.len() * (self.dirs[1].degree + 1) * (self.dirs[2].degree + 1);
        let rows = (GRID_WORK / work_per_u).max(4 * rayon::current_num_threads());
        for (b, (u, o)) in grids[0]
            .chunks(rows)
            .zip(out.chunks_mut(rows * per_u))
            .enumerate()
        {
            if b > 0 {
                crate::limits::check_interrupt()?;
            }
            self.grid_block([u, grids[1], grids[2]], set, o, b * rows)?;
        }
        Ok(())
    }

    /// [`Self::grid`] on the u values `grids[0]`, the first of which is u index `u0`.
    pub(super) fn grid_block<T: Slot>(
        &self,
        grids: [&[f64]; 3],
        set: &DerivSet,
        out: &mut [T],
        u0: usize,
    ) -> Result<()> {
        let c = self.stride;
        let dim = self.dim;
        let rational = self.is_rational();
        let [mv, mw] = [grids[1].len(), grids[2].len()];
        let per_point = set.outputs.len() * dim;
        if out.is_empty() {
            return Ok(());
        }
        // One basis matrix per direction and derivative order: spans[d][a], vals[d][(a * (max+1) + k) * (p+1) + i].
        let mats: Vec<BasisMatrix> = (0..3)
            .map(|d| BasisMatrix::new(&self.dirs[d], grids[d], set.max[d]))
            .collect();
        let [n2, n3] = [self.dirs[1].n_net(), self.dirs[2].n_net()];
        let [p, r] = [self.dirs[0].degree, self.dirs[2].degree];
        let nset = set.indices.len();
        // A single multi-index with a single output (a value, or one derivative of a
        // polynomial spline) needs no quotient-rule table: contract and project in place.
        let fused = Finish::choose(set, c) == Finish::Project;
        let hom_len = if fused { 0 } else { nset * mv * mw * c };
        let buf_len = if fused { 0 } else { mv * mw * per_point };
        // each thread's working memory (checked even when `out` is the user's)
        let work = n2 * n3 * c + mv * n3 * c + hom_len + nset * (c + dim) + buf_len;
        let threads = rayon::current_num_threads();
        crate::limits::check_with(
            "u, v, w",
            || format!("the grid's working memory ({threads} threads x {work} float64 values)"),
            &[threads, work],
            8,
        )?;
        let bad = out
            .par_chunks_mut(mv * mw * per_point)
            .enumerate()
            .map_init(
                || {
                    (
                        Vec::with_capacity(n2 * n3 * c), // t1: net contracted along u
                        Vec::with_capacity(mv * n3 * c), // t2: then along v
                        vec![0.0; hom_len],              // hom: then along w, per multi-index
                        vec![0.0; nset * c],
                        vec![0.0; nset * dim],
                        vec![0.0; buf_len],
                    )
                },
                |(t1, t2, hom, pt, res, buf), (a, out)| {
                    let su = mats[0].spans[a];
                    for (mi, m) in set.indices.iter().enumerate() {
                        // u: t1[j, k, :] = sum_i Bu[a, i] P[su - p + i, j, k, :]
                        // v: t2[b, k, :] = sum_j Bv[b, j] t1[sv - q + j, k, :]
                        let bu = mats[0].row(a, m[0]);
                        let (slab, run) = (n2 * n3 * c, n3 * c);
                        grid_uv(&self.net, bu, su - p, slab, &mats[1], m[1], run, t1, t2);
                        // w: hom[mi, b, g, :] = sum_k Bw[g, k] t2[b, sw - r + k, :]
                        if fused {
                            // one multi-index, one output: contract and finish straight into `o`
                            return grid_w_projected(
                                c, t2, &mats[2], m[2], mv, n3, r, rational, out,
                            )
                            .map(|k| (a, k));
                        }
                        let hom = &mut hom[mi * mv * mw * c..(mi + 1) * mv * mw * c];
                        grid_w_hom(c, t2, &mats[2], m[2], mv, n3, hom);
                    }
                    simd::dispatch(GridTail {
                        set,
                        hom,
                        pt,
                        res,
                        o: &mut buf[..],
                        out,
                        mv,
                        mw,
                        c,
                        dim,
                        rational,
                    })
                    .map(|k| (a, k))
                },
            )
            .flatten()
            .min();
        match bad {
            None => Ok(()),
            Some((a, k)) => {
                let (b, g) = (k / mw, k % mw);
                let idx = [u0 + a, b, g];
                let at = (0..self.ndir)
                    .map(|d| format!("{}[{}]", PARAM_NAMES[d], idx[d]))
                    .collect::<Vec<_>>()
                    .join(", ");
                Err(Error::Overflow {
                    what: "evaluate_grid",
                    at,
                })
            }
        }
    }
}

/// The end of a grid row that is not fused: each point's homogeneous
/// derivatives `hom` (per multi-index, `mv * mw` points of stride `c`) turned
/// into its outputs by `set` (the quotient rule when rational), into the
/// buffer `o`, then copied to `out` and checked, as a [`Kernel`]. The first
/// point that is not finite.
pub(super) struct GridTail<'a, T> {
    set: &'a DerivSet,
    hom: &'a [f64],
    pt: &'a mut [f64],
    res: &'a mut [f64],
    o: &'a mut [f64],
    out: &'a mut [T],
    mv: usize,
    mw: usize,
    c: usize,
    dim: usize,
    rational: bool,
}

impl<T: Slot> Kernel for GridTail<'_, T> {
    type Output = Option<usize>;
    #[inline(always)]
    fn run<const F: bool>(self) -> Option<usize> {
        let GridTail {
            set,
            hom,
            pt,
            res,
            o,
            out,
            mv,
            mw,
            c,
            dim,
            rational,
        } = self;
        let per_point = set.outputs.len() * dim;
        for bi in 0..mv {
            for g in 0..mw {
                for mi in 0..set.indices.len() {
                    let base = (mi * mv * mw + bi * mw + g) * c;
                    pt[mi * c..(mi + 1) * c].copy_from_slice(&hom[base..base + c]);
                }
                let off = (bi * mw + g) * per_point;
                set.finish(pt, c, dim, rational, res, &mut o[off..off + per_point]);
            }
        }
        copy_checked(o, out, per_point)
    }
}

/// Basis values (and derivatives) of one direction at every grid parameter.
pub(super) struct BasisMatrix {
    pub(super) spans: Vec<usize>,
    pub(super) vals: Vec<f64>,
    pub(super) p1: usize,
    pub(super) rows: usize,
}

impl BasisMatrix {
    pub(super) fn new(dir: &Direction, ts: &[f64], max: usize) -> Self {
        let p1 = dir.degree + 1;
        let rows = max + 1;
        let mut s = BasisScratch::new(dir.degree);
        let mut spans = Vec::with_capacity(ts.len());
        let mut vals = vec![0.0; ts.len() * rows * p1];
        for (a, &t) in ts.iter().enumerate() {
            let span = dir.span(t);
            spans.push(span);
            ders_basis_funs(
                &dir.knots,
                span,
                dir.degree,
                t,
                max,
                &mut s,
                &mut vals[a * rows * p1..(a + 1) * rows * p1],
            );
        }
        Self {
            spans,
            vals,
            p1,
            rows,
        }
    }
    pub(super) fn row(&self, a: usize, k: usize) -> &[f64] {
        let o = (a * self.rows + k) * self.p1;
        &self.vals[o..o + self.p1]
    }
}

/// The last (w) stage of a grid for one u index: for every (v, w) grid point
/// `acc = sum_k Bw[g, k] t2[b, sw - r + k, :]`, then the point itself (divided
/// by its weight when rational) written to `o`. Returns the index of the first
/// point that is not finite.
#[allow(clippy::too_many_arguments)]
pub(super) fn grid_w_projected<T: Slot>(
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
    grid_w_projected_on(simd::isa(), c, t2, bw, order, mv, n3, r, rational, o)
}

/// [`grid_w_projected`] on the instruction set `isa`.
#[allow(clippy::too_many_arguments)]
pub(super) fn grid_w_projected_on<T: Slot>(
    isa: Isa,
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
        ($c:literal, $r:literal) => {
            match r {
                0 => simd::run_on(isa, WStage::<$c, 1, $r, T>(t2, bw, order, mv, n3, r, o)),
                1 => simd::run_on(isa, WStage::<$c, 2, $r, T>(t2, bw, order, mv, n3, r, o)),
                2 => simd::run_on(isa, WStage::<$c, 3, $r, T>(t2, bw, order, mv, n3, r, o)),
                3 => simd::run_on(isa, WStage::<$c, 4, $r, T>(t2, bw, order, mv, n3, r, o)),
                // any other width: the same loop with a run-time bound
                _ => simd::run_on(isa, WStage::<$c, 0, $r, T>(t2, bw, order, mv, n3, r, o)),
            }
        };
    }
    match (c, rational) {
        (1, _) => go!(1, false),
        (2, false) => go!(2, false),
        (3, false) => go!(3, false),
        (4, false) => go!(4, false),
        (2, true) => go!(2, true),
        (3, true) => go!(3, true),
        _ => go!(4, true),
    }
}

/// The arguments of [`grid_w_ck`], as a [`Kernel`].
pub(super) struct WStage<'a, const C: usize, const KW: usize, const R: bool, T>(
    &'a [f64],
    &'a BasisMatrix,
    usize,
    usize,
    usize,
    usize,
    &'a mut [T],
);

impl<const C: usize, const KW: usize, const R: bool, T: Slot> Kernel for WStage<'_, C, KW, R, T> {
    type Output = Option<usize>;
    #[inline(always)]
    fn run<const F: bool>(self) -> Option<usize> {
        let WStage(t2, bw, order, mv, n3, r, o) = self;
        grid_w_ck::<F, C, KW, R, T>(t2, bw, order, mv, n3, r, o)
    }
}

/// The point from its homogeneous sums: projected by the weight (last lane,
/// which becomes 1) when `R`, else as it is.
#[inline(always)]
fn project_point<const C: usize, const R: bool>(acc: [f64; C]) -> [f64; C] {
    if R {
        let w = acc[C - 1];
        let mut x = acc;
        for a in &mut x {
            *a = project(*a, w);
        }
        x
    } else {
        acc
    }
}

/// One point of the w stage: `sum_k Bw[g, k] row[first + k]`, projected.
#[inline(always)]
pub(super) fn w_point<const F: bool, const C: usize, const KW: usize, const R: bool>(
    row: &[f64],
    bw: WRows<'_>,
    g: usize,
    width: usize,
) -> [f64; C] {
    project_point::<C, R>(w_sum::<F, C, KW>(row, bw, g, width))
}

/// The rows of one derivative order of a [`BasisMatrix`] as plain slices and
/// numbers, held in registers through the w stage's loop (not loaded again
/// from the matrix for every point).
#[derive(Clone, Copy)]
pub(super) struct WRows<'a> {
    spans: &'a [usize],
    vals: &'a [f64],
    /// Values from one grid parameter's rows to the next's.
    step: usize,
    /// Where the order's row starts among a parameter's rows.
    at: usize,
    p1: usize,
}

impl<'a> WRows<'a> {
    #[inline(always)]
    pub(super) fn new(bw: &'a BasisMatrix, order: usize) -> Self {
        Self {
            spans: &bw.spans,
            vals: &bw.vals,
            step: bw.rows * bw.p1,
            at: order * bw.p1,
            p1: bw.p1,
        }
    }

    /// Row `order` of grid parameter `g` (as `BasisMatrix::row`).
    #[inline(always)]
    pub(super) fn row(&self, g: usize) -> &'a [f64] {
        let o = g * self.step + self.at;
        &self.vals[o..o + self.p1]
    }
}

/// The homogeneous sums of one point of the w stage.
#[inline(always)]
pub(super) fn w_sum<const F: bool, const C: usize, const KW: usize>(
    row: &[f64],
    bw: WRows<'_>,
    g: usize,
    width: usize,
) -> [f64; C] {
    let first = bw.spans[g] + 1 - width;
    let b = bw.row(g);
    let src = &row[first * C..(first + width) * C];
    let mut acc = [0.0; C];
    if KW == 0 {
        for (x, &bk) in src.chunks_exact(C).zip(b) {
            for c in 0..C {
                acc[c] = fma::<F>(bk, x[c], acc[c]);
            }
        }
    } else {
        for k in 0..KW {
            for c in 0..C {
                acc[c] = fma::<F>(b[k], src[k * C + c], acc[c]);
            }
        }
    }
    acc
}

/// The w stage for `KW` basis functions in w (`KW = 0`: `r + 1` of them,
/// known only at run time), polynomial or rational (`R`).
///
/// Finiteness is tracked without a branch per value: `v * 0` is 0 for a
/// finite `v` and NaN otherwise, summed per lane over a row; only a row whose
/// sum is not 0 is searched again (the output is write-only) for its first
/// bad point.
#[inline(always)]
pub(super) fn grid_w_ck<const F: bool, const C: usize, const KW: usize, const R: bool, T: Slot>(
    t2: &[f64],
    bw: &BasisMatrix,
    order: usize,
    mv: usize,
    n3: usize,
    r: usize,
    o: &mut [T],
) -> Option<usize> {
    let mw = bw.spans.len();
    let dim = if R { C - 1 } else { C };
    let width = if KW == 0 { r + 1 } else { KW };
    let bw = WRows::new(bw, order);
    // no closures here: a closure is compiled apart from the kernel's
    // instruction set unless inlined, and its `mul_add` then becomes a
    // library call (a 100^3 rational grid measured 10 x slower)
    for bi in 0..mv {
        let row = &t2[bi * n3 * C..(bi + 1) * n3 * C];
        let out_row = &mut o[bi * mw * dim..(bi + 1) * mw * dim];
        let mut check = [0.0; C];
        for (g, dst) in out_row.chunks_exact_mut(dim).enumerate() {
            let v = w_point::<F, C, KW, R>(row, bw, g, width);
            for c in 0..C {
                check[c] = fma::<F>(v[c], 0.0, check[c]);
            }
            for x in 0..dim {
                dst[x].set(v[x]);
            }
        }
        if check.iter().any(|&c| c != 0.0) {
            let g = (0..mw).find(|&g| {
                let v = w_point::<F, C, KW, R>(row, bw, g, width);
                v[..dim].iter().any(|v| !v.is_finite())
            });
            return Some(bi * mw + g.unwrap_or(0));
        }
    }
    None
}

/// The first two stages of a grid for one u index: the net contracted along
/// u, `t1 = sum_i bu[i] P[first_u + i]` (the net's u-slabs have `slab`
/// values), then along v, for every v index `b`,
/// `t2[b] = sum_j Bv[b, j] t1[sv_b - q + j]` (t1's v-runs have `run` values).
#[allow(clippy::too_many_arguments)]
pub(super) fn grid_uv(
    net: &[f64],
    bu: &[f64],
    first_u: usize,
    slab: usize,
    bv: &BasisMatrix,
    order_v: usize,
    run: usize,
    t1: &mut Vec<f64>,
    t2: &mut Vec<f64>,
) {
    simd::dispatch(UvStage {
        net,
        bu,
        first_u,
        slab,
        bv,
        order_v,
        run,
        t1,
        t2,
    });
}

/// The arguments of [`grid_uv`], as a [`Kernel`].
pub(super) struct UvStage<'a> {
    pub(super) net: &'a [f64],
    pub(super) bu: &'a [f64],
    pub(super) first_u: usize,
    pub(super) slab: usize,
    pub(super) bv: &'a BasisMatrix,
    pub(super) order_v: usize,
    pub(super) run: usize,
    pub(super) t1: &'a mut Vec<f64>,
    pub(super) t2: &'a mut Vec<f64>,
}

impl Kernel for UvStage<'_> {
    type Output = ();
    #[inline(always)]
    fn run<const F: bool>(self) {
        let UvStage {
            net,
            bu,
            first_u,
            slab,
            bv,
            order_v,
            run,
            t1,
            t2,
        } = self;
        let q = bv.p1 - 1;
        t1.clear();
        extend_combination::<F>(
            t1,
            bu.iter()
                .enumerate()
                .map(|(i, &b)| (b, &net[(first_u + i) * slab..(first_u + i + 1) * slab])),
        );
        t2.clear();
        for (bi, &sv) in bv.spans.iter().enumerate() {
            let first = sv - q;
            extend_combination::<F>(
                t2,
                bv.row(bi, order_v)
                    .iter()
                    .enumerate()
                    .map(|(j, &b)| (b, &t1[(first + j) * run..(first + j + 1) * run])),
            );
        }
    }
}

/// The last (w) stage of a grid for one u index, homogeneous (for the
/// quotient rule after it): for every (v, w) grid point,
/// `hom[b, g, :] = sum_k Bw[g, k] t2[b, sw - r + k, :]`, stride `c`, `mv` v
/// indices, `n3` control points along w.
#[allow(clippy::too_many_arguments)]
pub(super) fn grid_w_hom(
    c: usize,
    t2: &[f64],
    bw: &BasisMatrix,
    order: usize,
    mv: usize,
    n3: usize,
    hom: &mut [f64],
) {
    simd::dispatch(WHomStage {
        c,
        t2,
        bw,
        order,
        mv,
        n3,
        hom,
    });
}

/// The arguments of [`grid_w_hom`], as a [`Kernel`].
pub(super) struct WHomStage<'a> {
    pub(super) c: usize,
    pub(super) t2: &'a [f64],
    pub(super) bw: &'a BasisMatrix,
    pub(super) order: usize,
    pub(super) mv: usize,
    pub(super) n3: usize,
    pub(super) hom: &'a mut [f64],
}

impl Kernel for WHomStage<'_> {
    type Output = ();
    #[inline(always)]
    fn run<const F: bool>(self) {
        let WHomStage {
            c,
            t2,
            bw,
            order,
            mv,
            n3,
            hom,
        } = self;
        let (mw, r) = (bw.spans.len(), bw.p1 - 1);
        let bw = WRows::new(bw, order);
        for bi in 0..mv {
            for g in 0..mw {
                let sw = bw.spans[g];
                let base = (bi * mw + g) * c;
                let dst = &mut hom[base..base + c];
                dst.fill(0.0);
                let src = &t2[(bi * n3 + sw - r) * c..(bi * n3 + sw + 1) * c];
                for (k, &b) in bw.row(g).iter().enumerate() {
                    for (x, &y) in dst.iter_mut().zip(&src[k * c..(k + 1) * c]) {
                        *x = fma::<F>(b, y, *x);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::wavy_solid;

    /// The grid Jacobian (one separable pass, quotient rule per point) equals
    /// the scattered Jacobian at every grid point, polynomial and rational,
    /// open and closed, including the knots and the domain ends.
    #[test]
    fn grid_jacobian_equals_scattered() {
        for (rational, closed, degree) in [
            (false, false, 3),
            (true, false, 2),
            (true, true, 3),
            (true, false, 5),
        ] {
            let s = wavy_solid(6, degree, rational, [false, closed, false]);
            let g: Vec<Vec<f64>> = s
                .directions()
                .iter()
                .map(|d| {
                    let (lo, hi) = d.domain();
                    (0..9)
                        .map(|i| lo + (hi - lo) * f64::from(i) / 8.0)
                        .collect()
                })
                .collect();
            let refs: Vec<&[f64]> = g.iter().map(Vec::as_slice).collect();
            let grid = s.jacobian_grid(&refs).unwrap();
            let mut rows = Vec::new();
            for a in &g[0] {
                for b in &g[1] {
                    for c in &g[2] {
                        rows.extend([*a, *b, *c]);
                    }
                }
            }
            let want = s.jacobian(&rows).unwrap();
            assert_eq!(grid.len(), want.len());
            let mag = want.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            for (k, (x, y)) in grid.iter().zip(&want).enumerate() {
                assert!(
                    (x - y).abs() <= 1e-12 * mag,
                    "{k}: {x} vs {y} (rational {rational}, closed {closed}, degree {degree})"
                );
            }
        }
    }
}
