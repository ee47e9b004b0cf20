//! The heap-recurrence kernels ([`super::Strategy::HeapRecurrence`]): any
//! degree, stride and derivative; the basis (A2.2 or A2.3) into per-thread
//! work space, the contraction (the stride a constant up to
//! [`super::MAX_FIXED_STRIDE`]), then the [`super::strategy::Finish`].

use super::derivs::DerivSet;
use super::project::project;
use super::TensorSpline;
use crate::basis::{ders_basis_funs, BasisScratch};

impl TensorSpline {
    /// Rows of points with a single multi-index and output, stride `C`
    /// ([`super::strategy::Finish::Project`]).
    #[inline(always)]
    pub(super) fn heap_projected<const C: usize>(
        &self,
        p: &[f64],
        set: &DerivSet,
        s: &mut PointScratch,
        o: &mut [f64],
        rational: bool,
    ) {
        let nd = self.ndir;
        let dim = self.dim;
        for (t, dst) in p.chunks_exact(nd).zip(o.chunks_exact_mut(dim)) {
            self.point(self.row3(t), set, s);
            let mut acc = [0.0; C];
            acc.copy_from_slice(&s.hom[..C]);
            if rational {
                let w = acc[C - 1];
                for x in 0..C - 1 {
                    dst[x] = project(acc[x], w);
                }
            } else {
                dst[..C].copy_from_slice(&acc);
            }
        }
    }

    /// Rows of points in general: the quotient rule over `set`
    /// ([`super::strategy::Finish::QuotientRule`]).
    #[inline(always)]
    pub(super) fn heap_quotient(
        &self,
        p: &[f64],
        set: &DerivSet,
        s: &mut PointScratch,
        o: &mut [f64],
        per_point: usize,
    ) {
        let nd = self.ndir;
        for (row, t) in p.chunks_exact(nd).enumerate() {
            self.point(self.row3(t), set, s);
            set.finish(
                &s.hom,
                self.stride,
                self.dim,
                self.is_rational(),
                &mut s.res,
                &mut o[row * per_point..(row + 1) * per_point],
            );
        }
    }

    /// Homogeneous derivatives of every multi-index of `set` at one point, into `s.hom`.
    #[inline(always)]
    pub(super) fn point(&self, t: [f64; 3], set: &DerivSet, s: &mut PointScratch) {
        // padded directions keep span 0 and the basis value 1 set at scratch creation
        let mut spans = [0usize; 3];
        for d in 0..self.ndir {
            let dir = &self.dirs[d];
            let p = dir.degree;
            spans[d] = dir.span(t[d]);
            if set.max[d] == 0 {
                dir.basis_into(spans[d], t[d], &mut s.basis[d], &mut s.ders[d][..p + 1]);
            } else {
                ders_basis_funs(
                    &dir.knots,
                    spans[d],
                    p,
                    t[d],
                    set.max[d],
                    &mut s.basis[d],
                    &mut s.ders[d],
                );
            }
        }
        let [p, q, r] = [
            self.dirs[0].degree,
            self.dirs[1].degree,
            self.dirs[2].degree,
        ];
        let c = self.stride;
        let first = [spans[0] - p, spans[1] - q, spans[2] - r];
        for (mi, m) in set.indices.iter().enumerate() {
            let nu = &s.ders[0][m[0] * (p + 1)..(m[0] + 1) * (p + 1)];
            let nv = &s.ders[1][m[1] * (q + 1)..(m[1] + 1) * (q + 1)];
            let nw = &s.ders[2][m[2] * (r + 1)..(m[2] + 1) * (r + 1)];
            let acc = &mut s.hom[mi * c..(mi + 1) * c];
            // The stride (dim, or dim + 1 when rational) as a constant lets the
            // compiler keep the accumulators in registers and vectorise.
            match c {
                1 => self.contract::<1>(first, nu, nv, nw, acc),
                2 => self.contract::<2>(first, nu, nv, nw, acc),
                3 => self.contract::<3>(first, nu, nv, nw, acc),
                4 => self.contract::<4>(first, nu, nv, nw, acc),
                _ => self.contract_dyn(first, nu, nv, nw, acc, &mut s.tmp),
            }
        }
    }

    /// `acc = sum_ijk nu[i] nv[j] nw[k] P[first + (i, j, k)]`, innermost over the
    /// contiguous w-run of the net, factored so that each level multiplies once.
    #[inline(always)]
    pub(super) fn contract<const C: usize>(
        &self,
        first: [usize; 3],
        nu: &[f64],
        nv: &[f64],
        nw: &[f64],
        acc: &mut [f64],
    ) {
        let (n2, n3) = (self.dirs[1].n_net(), self.dirs[2].n_net());
        let run = nw.len() * C;
        let mut a = [0.0; C];
        for (i, &bu) in nu.iter().enumerate() {
            let mut aj = [0.0; C];
            for (j, &bv) in nv.iter().enumerate() {
                let base = (((first[0] + i) * n2 + first[1] + j) * n3 + first[2]) * C;
                let row = &self.net[base..base + run];
                let mut ak = [0.0; C];
                for (x, &bw) in row.chunks_exact(C).zip(nw) {
                    for cc in 0..C {
                        ak[cc] += bw * x[cc];
                    }
                }
                for cc in 0..C {
                    aj[cc] += bv * ak[cc];
                }
            }
            for cc in 0..C {
                a[cc] += bu * aj[cc];
            }
        }
        acc.copy_from_slice(&a);
    }

    /// [`Self::contract`] for any stride.
    pub(super) fn contract_dyn(
        &self,
        first: [usize; 3],
        nu: &[f64],
        nv: &[f64],
        nw: &[f64],
        acc: &mut [f64],
        tmp: &mut [f64],
    ) {
        let (n2, n3) = (self.dirs[1].n_net(), self.dirs[2].n_net());
        let c = self.stride;
        acc.fill(0.0);
        for (i, &bu) in nu.iter().enumerate() {
            for (j, &bv) in nv.iter().enumerate() {
                let base = (((first[0] + i) * n2 + first[1] + j) * n3 + first[2]) * c;
                let row = &self.net[base..base + nw.len() * c];
                tmp.fill(0.0);
                for (x, &bw) in row.chunks_exact(c).zip(nw) {
                    for (t, &y) in tmp.iter_mut().zip(x) {
                        *t += bw * y;
                    }
                }
                let buv = bu * bv;
                for (a, &t) in acc.iter_mut().zip(tmp.iter()) {
                    *a += buv * t;
                }
            }
        }
    }
}

/// Per-thread work space for scattered evaluation.
pub(super) struct PointScratch {
    pub(super) basis: [BasisScratch; 3],
    pub(super) ders: [Vec<f64>; 3],
    pub(super) hom: Vec<f64>,
    pub(super) tmp: Vec<f64>,
    pub(super) res: Vec<f64>,
}

impl PointScratch {
    pub(super) fn new(s: &TensorSpline, set: &DerivSet) -> Self {
        let mk = |d: usize| vec![0.0; (set.max[d] + 1) * (s.dirs[d].degree + 1)];
        let mut ders = [mk(0), mk(1), mk(2)];
        for der in ders.iter_mut().skip(s.ndir) {
            der[0] = 1.0; // the single basis function of a padded direction
        }
        Self {
            basis: [
                BasisScratch::new(s.dirs[0].degree),
                BasisScratch::new(s.dirs[1].degree),
                BasisScratch::new(s.dirs[2].degree),
            ],
            ders,
            hom: vec![0.0; set.indices.len() * s.stride],
            tmp: vec![0.0; s.stride],
            res: vec![0.0; set.indices.len() * s.dim],
        }
    }
}
