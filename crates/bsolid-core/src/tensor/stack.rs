//! Stack-array kernels: the recurrence A2.2 (and its first derivatives) on
//! fixed arrays, the contraction in registers with the stride a constant.

use super::project::project;
use super::{TensorSpline, STACK_MAX_DEGREE};

/// Basis values per direction in the stack arrays: degrees up to [`STACK_MAX_DEGREE`].
const WIDTH: usize = STACK_MAX_DEGREE + 1;

impl TensorSpline {
    /// Rows of points ([`super::Strategy::StackRecurrence`]): values only,
    /// every degree at most [`STACK_MAX_DEGREE`]. Stack arrays for spans and
    /// basis values (A2.2 with the precomputed reciprocals), the contraction
    /// in registers.
    #[inline(always)]
    pub(super) fn stack_values<const C: usize>(&self, p: &[f64], o: &mut [f64], rational: bool) {
        let nd = self.ndir;
        let dim = self.dim;
        let deg = [
            self.dirs[0].degree,
            self.dirs[1].degree,
            self.dirs[2].degree,
        ];
        let (n2, n3) = (self.dirs[1].n_net(), self.dirs[2].n_net());
        let run = (deg[2] + 1) * C;
        for (t, dst) in p.chunks_exact(nd).zip(o.chunks_exact_mut(dim)) {
            let t3 = self.row3(t);
            let mut nb = [[0.0f64; WIDTH]; 3];
            let mut first = [0usize; 3];
            for d in 0..3 {
                if d >= nd {
                    nb[d][0] = 1.0;
                    continue;
                }
                let dir = &self.dirs[d];
                let span = dir.span(t3[d]);
                first[d] = span - deg[d];
                crate::basis::basis_funs_fixed(
                    &dir.knots,
                    span,
                    deg[d],
                    t3[d],
                    dir.inv_row(span),
                    &mut nb[d],
                );
            }
            let mut a = [0.0; C];
            for i in 0..=deg[0] {
                let mut aj = [0.0; C];
                for j in 0..=deg[1] {
                    let base = (((first[0] + i) * n2 + first[1] + j) * n3 + first[2]) * C;
                    let row = &self.net[base..base + run];
                    let mut ak = [0.0; C];
                    for (x, &bw) in row.chunks_exact(C).zip(&nb[2][..=deg[2]]) {
                        for c in 0..C {
                            ak[c] += bw * x[c];
                        }
                    }
                    let bv = nb[1][j];
                    for c in 0..C {
                        aj[c] += bv * ak[c];
                    }
                }
                let bu = nb[0][i];
                for c in 0..C {
                    a[c] += bu * aj[c];
                }
            }
            if rational {
                let w = a[C - 1];
                for x in 0..C - 1 {
                    dst[x] = project(a[x], w);
                }
            } else {
                dst[..C].copy_from_slice(&a);
            }
        }
    }

    /// Rows of Jacobians ([`super::Strategy::StackRecurrence`]): values and
    /// first derivatives of every direction (Piegl & Tiller eq. 2.7 from the
    /// same recurrence) in one pass over the touched control points (the rows of the net are read
    /// once, not once per derivative), then the quotient rule.
    #[inline(always)]
    pub(super) fn stack_jacobians<const C: usize>(&self, p: &[f64], o: &mut [f64]) {
        let nd = self.ndir;
        let dim = self.dim;
        let rational = self.is_rational();
        let deg = [
            self.dirs[0].degree,
            self.dirs[1].degree,
            self.dirs[2].degree,
        ];
        let (n2, n3) = (self.dirs[1].n_net(), self.dirs[2].n_net());
        let run = (deg[2] + 1) * C;
        for (t, dst) in p.chunks_exact(nd).zip(o.chunks_exact_mut(dim * nd)) {
            let t3 = self.row3(t);
            // basis values (row 0) and first derivatives (row 1) per direction
            let mut nb = [[[0.0f64; WIDTH]; 2]; 3];
            let mut first = [0usize; 3];
            for d in 0..3 {
                if d >= nd {
                    nb[d][0][0] = 1.0;
                    continue;
                }
                let dir = &self.dirs[d];
                let span = dir.span(t3[d]);
                first[d] = span - deg[d];
                let [v, dv] = &mut nb[d];
                crate::basis::basis_and_derivative_fixed(
                    &dir.knots,
                    span,
                    deg[d],
                    t3[d],
                    dir.inv_row(span),
                    v,
                    dv,
                );
            }
            // a: value, du, dv, dw of the homogeneous map
            let mut a = [[0.0; C]; 4];
            for i in 0..=deg[0] {
                let mut aj = [[0.0; C]; 3]; // value, d/dv, d/dw over j
                for j in 0..=deg[1] {
                    let base = (((first[0] + i) * n2 + first[1] + j) * n3 + first[2]) * C;
                    let row = &self.net[base..base + run];
                    let mut k0 = [0.0; C];
                    let mut k1 = [0.0; C];
                    for (k, x) in row.chunks_exact(C).enumerate() {
                        let (b0, b1) = (nb[2][0][k], nb[2][1][k]);
                        for c in 0..C {
                            k0[c] += b0 * x[c];
                            k1[c] += b1 * x[c];
                        }
                    }
                    let (v0, v1) = (nb[1][0][j], nb[1][1][j]);
                    for c in 0..C {
                        aj[0][c] += v0 * k0[c];
                        aj[1][c] += v1 * k0[c];
                        aj[2][c] += v0 * k1[c];
                    }
                }
                let (u0, u1) = (nb[0][0][i], nb[0][1][i]);
                for c in 0..C {
                    a[0][c] += u0 * aj[0][c];
                    a[1][c] += u1 * aj[0][c];
                    a[2][c] += u0 * aj[1][c];
                    a[3][c] += u0 * aj[2][c];
                }
            }
            for d in 0..nd {
                for x in 0..dim {
                    dst[x * nd + d] = if rational {
                        let w = a[0][C - 1];
                        // (A_d - w_d S) / w with S = A / w
                        project(a[1 + d][x] - a[1 + d][C - 1] * project(a[0][x], w), w)
                    } else {
                        a[1 + d][x]
                    };
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::Direction;
    use super::*;
    use crate::basis::{basis_and_derivative_fixed, ders_basis_funs, BasisScratch};
    use proptest::prelude::*;

    proptest! {
        /// The fused value-and-derivative recurrence equals Piegl & Tiller A2.3.
        #[test]
        fn fused_first_derivatives_equal_a23(gaps in prop::collection::vec(1u8..4, 1..12), p in 0usize..6, f in 0.0f64..=1.0) {
            let knots = super::super::test_support::gapped_knots(&gaps, p, 0.3, 0.7);
            let n = knots.len() - p - 1;
            prop_assume!(n > p);
            let d = Direction::new(p, knots.clone(), n, false);
            let (lo, hi) = d.domain();
            let t = lo + f * (hi - lo);
            let span = d.span(t);
            let (mut v, mut dv) = ([0.0; WIDTH], [0.0; WIDTH]);
            basis_and_derivative_fixed(&knots, span, p, t, d.inv_row(span), &mut v, &mut dv);
            let mut want = vec![0.0; 2 * (p + 1)];
            ders_basis_funs(&knots, span, p, t, 1, &mut BasisScratch::new(p), &mut want);
            for r in 0..=p {
                prop_assert!((v[r] - want[r]).abs() <= 1e-14);
                prop_assert!((dv[r] - want[p + 1 + r]).abs() <= 1e-12 * (1.0 + want[p + 1 + r].abs()));
            }
        }
    }
}
