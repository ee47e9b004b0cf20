//! Property tests of the core (proptest): partition of unity, non-negativity,
//! local support, derivatives against central differences, unit weights equal
//! the polynomial spline, affine invariance, grid equals scattered, clamped
//! corners interpolate, and every evaluation kernel equals the defining sum.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use bsolid_core::basis::basis_function;
use bsolid_core::knots::validate;
use bsolid_core::tensor::Strategy as Kernel;
use bsolid_core::{SplineInput, TensorSpline};
use proptest::prelude::*;

/// A valid open knot vector for `n` points of degree `p`: integer-lattice
/// interior knots repeated up to `max(p, 1)` times, clamped or not.
fn knots(n: usize, p: usize) -> impl Strategy<Value = Vec<f64>> {
    let n_int = n - p - 1;
    (
        prop::collection::vec((1u32..4, 1usize..=p.max(1)), n_int),
        any::<bool>(),
        -3.0f64..3.0,
        0.5f64..5.0,
    )
        .prop_map(move |(steps, clamped, lo, len)| {
            let mut ticks = Vec::new();
            let mut t = 0u32;
            for (step, m) in steps {
                if ticks.len() >= n_int {
                    break;
                }
                t += step;
                for _ in 0..m.min(n_int - ticks.len()) {
                    ticks.push(t);
                }
            }
            while ticks.len() < n_int {
                t += 1;
                ticks.push(t);
            }
            let top = f64::from(t + 1);
            let hi = lo + len;
            let interior = ticks.iter().map(|&k| lo + len * f64::from(k) / top);
            let mut k = Vec::new();
            if clamped {
                k.extend(std::iter::repeat_n(lo, p + 1));
                k.extend(interior);
                k.extend(std::iter::repeat_n(hi, p + 1));
            } else {
                let step = len / top;
                k.extend((0..p).map(|i| lo - step * (p - i) as f64));
                k.push(lo);
                k.extend(interior);
                k.push(hi);
                k.extend((0..p).map(|i| hi + step * (i + 1) as f64));
            }
            k
        })
}

fn basis_case() -> impl Strategy<Value = (usize, usize, Vec<f64>)> {
    (0usize..5)
        .prop_flat_map(|p| (Just(p), p + 1..p + 7))
        .prop_flat_map(|(p, n)| (Just(p), Just(n), knots(n, p)))
}

#[derive(Debug, Clone)]
struct Case {
    ndir: usize,
    dim: usize,
    shape: Vec<usize>,
    degree: Vec<usize>,
    knots: Vec<Vec<f64>>,
    points: Vec<f64>,
    weights: Option<Vec<f64>>,
}

impl Case {
    fn build(&self) -> TensorSpline {
        let mut cshape = self.shape.clone();
        cshape.push(self.dim);
        let degree: Vec<Option<i64>> = self.degree.iter().map(|&p| Some(p as i64)).collect();
        let knots: Vec<Option<&[f64]>> = self.knots.iter().map(|k| Some(k.as_slice())).collect();
        let closed = vec![false; self.ndir];
        TensorSpline::new(SplineInput {
            ndir: self.ndir,
            control_shape: &cshape,
            control_points: &self.points,
            weights: self.weights.as_deref().map(|w| (self.shape.as_slice(), w)),
            degree: &degree,
            knots: &knots,
            closed: &closed,
        })
        .expect("generated case is valid")
    }
    fn with(&self, points: Vec<f64>, weights: Option<Vec<f64>>) -> Self {
        Self {
            points,
            weights,
            ..self.clone()
        }
    }
}

fn spline_case(rational: bool) -> impl Strategy<Value = Case> {
    spline_case_of(rational, 3, 3, 4)
}

/// A case of 1 to 3 directions, each of a degree up to `max_degree` (drawn
/// independently) and `degree + 1` to `degree + extra` control points, in
/// R^1 to R^`max_dim`, weights in [0.2, 5] when `rational`.
fn spline_case_of(
    rational: bool,
    max_degree: usize,
    max_dim: usize,
    extra: usize,
) -> impl Strategy<Value = Case> {
    (1usize..=3, 1usize..=max_dim)
        .prop_flat_map(move |(ndir, dim)| {
            let dirs = prop::collection::vec(
                (0usize..=max_degree).prop_flat_map(move |p| (Just(p), p + 1..=p + extra)),
                ndir,
            );
            (Just(ndir), Just(dim), dirs)
        })
        .prop_flat_map(move |(ndir, dim, dirs)| {
            let shape: Vec<usize> = dirs.iter().map(|d| d.1).collect();
            let count: usize = shape.iter().product();
            let kv: Vec<_> = dirs.iter().map(|&(p, n)| knots(n, p)).collect();
            let w = if rational {
                prop::collection::vec(0.2f64..5.0, count)
                    .prop_map(Some)
                    .boxed()
            } else {
                Just(None).boxed()
            };
            (
                Just(ndir),
                Just(dim),
                Just(dirs),
                kv,
                prop::collection::vec(-3.0f64..3.0, count * dim),
                w,
            )
                .prop_map(move |(ndir, dim, dirs, knots, points, weights)| Case {
                    ndir,
                    dim,
                    shape: shape.clone(),
                    degree: dirs.iter().map(|d| d.0).collect(),
                    knots,
                    points,
                    weights,
                })
        })
}

/// Parameter rows inside the domain from unit-cube fractions.
fn params(s: &TensorSpline, fractions: &[f64]) -> Vec<f64> {
    let nd = s.ndir();
    let doms: Vec<(f64, f64)> = s.directions().iter().map(|d| d.domain()).collect();
    fractions
        .iter()
        .enumerate()
        .map(|(k, f)| {
            let (lo, hi) = doms[k % nd];
            (lo + f * (hi - lo)).clamp(lo, hi)
        })
        .take(fractions.len() / nd * nd)
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, max_global_rejects: 1 << 20, ..ProptestConfig::default() })]

    #[test]
    fn knots_generated_are_valid((p, n, k) in basis_case()) {
        prop_assert!(validate(bsolid_core::Dir::Bare, &k, n, p).is_ok());
    }

    #[test]
    fn partition_of_unity_and_nonnegativity((p, n, k) in basis_case(), fr in prop::collection::vec(0.0f64..=1.0, 1..30)) {
        let (lo, hi) = (k[p], k[n]);
        let t: Vec<f64> = fr.iter().map(|f| lo + f * (hi - lo)).collect();
        let mut sum = vec![0.0; t.len()];
        for i in 0..n {
            let v = basis_function(p as i64, &k, i as i64, &t, 0).unwrap();
            for (j, x) in v.iter().enumerate() {
                prop_assert!(*x >= 0.0);
                // local support: zero outside [t_i, t_{i+p+1}]
                if t[j] < k[i] || t[j] > k[i + p + 1] {
                    prop_assert_eq!(*x, 0.0);
                }
                sum[j] += x;
            }
        }
        for s in sum {
            prop_assert!((s - 1.0).abs() <= 1e-14, "sum = {}", s);
        }
    }

    #[test]
    fn basis_derivative_matches_central_differences((p, n, k) in basis_case(), fr in prop::collection::vec(0.0f64..1.0, 1..20)) {
        prop_assume!(p >= 1);
        let (lo, hi) = (k[p], k[n]);
        let h = 1e-6 * (hi - lo);
        let t: Vec<f64> = fr.iter().map(|f| lo + f * (hi - lo))
            .filter(|x| k.iter().all(|kn| (x - kn).abs() > 10.0 * h)).collect();
        for i in 0..n {
            let d = basis_function(p as i64, &k, i as i64, &t, 1).unwrap();
            let tp: Vec<f64> = t.iter().map(|x| x + h).collect();
            let tm: Vec<f64> = t.iter().map(|x| x - h).collect();
            let fp = basis_function(p as i64, &k, i as i64, &tp, 0).unwrap();
            let fm = basis_function(p as i64, &k, i as i64, &tm, 0).unwrap();
            for j in 0..t.len() {
                let fd = (fp[j] - fm[j]) / (2.0 * h);
                let scale = 1.0 + d[j].abs();
                prop_assert!((d[j] - fd).abs() <= 1e-5 * scale * (p as f64) / (hi - lo).min(1.0), "{} vs {}", d[j], fd);
            }
        }
    }

    /// The evaluator (the fixed-degree kernels for degrees up to 3, the
    /// general ones above) equals the definition: the sum over every control
    /// point of its tensor-product basis function times the (weighted) point,
    /// each basis function from `basis_function` alone. Also the same values,
    /// bit for bit, through `evaluate_into` into a slice it must overwrite.
    #[test]
    fn evaluate_equals_the_defining_sum(case in spline_case(true), rational in any::<bool>(), fr in prop::collection::vec(0.0f64..=1.0, 3..60)) {
        let case = if rational { case } else { case.with(case.points.clone(), None) };
        let s = case.build();
        let (nd, dim) = (case.ndir, case.dim);
        let x = params(&s, &fr);
        let got = s.evaluate(&x).unwrap();
        let mut raw = vec![f64::NAN; got.len()];
        s.evaluate_into(&x, &mut raw).unwrap();
        for (a, b) in raw.iter().zip(&got) {
            prop_assert_eq!(a.to_bits(), b.to_bits());
        }
        let count: usize = case.shape.iter().product();
        for (t, g) in x.chunks(nd).zip(got.chunks(dim)) {
            let mut num = vec![0.0; dim];
            let mut den = 0.0;
            let mut scale = 0.0f64;
            for flat in 0..count {
                let mut rest = flat;
                let mut b = 1.0;
                for d in (0..nd).rev() {
                    let i = rest % case.shape[d];
                    rest /= case.shape[d];
                    b *= basis_function(case.degree[d] as i64, &case.knots[d], i as i64, &[t[d]], 0).unwrap()[0];
                }
                let w = case.weights.as_ref().map_or(1.0, |w| w[flat]);
                for c in 0..dim {
                    num[c] += b * w * case.points[flat * dim + c];
                    scale = scale.max(case.points[flat * dim + c].abs());
                }
                den += b * w;
            }
            for c in 0..dim {
                let want = if case.weights.is_some() { num[c] / den } else { num[c] };
                prop_assert!((g[c] - want).abs() <= 1e-13 * (1.0 + scale), "{} vs {} at {:?}", g[c], want, t);
            }
        }
    }

    /// The Jacobian (fixed-degree kernel up to degree 3, power-form
    /// derivatives) equals, column by column, `derivative` with a unit order
    /// (Piegl & Tiller A2.3 and the general quotient rule), also at knots.
    #[test]
    fn jacobian_columns_equal_first_derivatives(case in spline_case(true), rational in any::<bool>(), fr in prop::collection::vec(0.0f64..=1.0, 3..60)) {
        let case = if rational { case } else { case.with(case.points.clone(), None) };
        let s = case.build();
        let (nd, dim) = (case.ndir, case.dim);
        let mut x = params(&s, &fr);
        // and rows on knots of every direction
        for d in 0..nd {
            let (lo, hi) = s.directions()[d].domain();
            for &k in s.directions()[d].knots().iter().filter(|&&k| lo <= k && k <= hi) {
                let mut row: Vec<f64> = x[..nd].to_vec();
                row[d] = k;
                x.extend(row);
            }
        }
        let jac = s.jacobian(&x).unwrap();
        let n = x.len() / nd;
        for d in 0..nd {
            let mut m = vec![0i64; nd];
            m[d] = 1;
            let col = s.derivative(&x, &m).unwrap();
            let mag = col.iter().fold(1.0f64, |a, v| a.max(v.abs()));
            for pt in 0..n {
                for c in 0..dim {
                    let (a, b) = (jac[pt * dim * nd + c * nd + d], col[pt * dim + c]);
                    prop_assert!((a - b).abs() <= 1e-12 * mag, "d{}: {} vs {} at {:?}", d, a, b, &x[pt * nd..(pt + 1) * nd]);
                }
            }
        }
    }

    #[test]
    fn unit_weights_equal_the_polynomial_spline(case in spline_case(false), fr in prop::collection::vec(0.0f64..=1.0, 3..60)) {
        let s = case.build();
        let count: usize = case.shape.iter().product();
        let r = case.with(case.points.clone(), Some(vec![1.0; count])).build();
        let x = params(&s, &fr);
        let (a, b) = (s.evaluate(&x).unwrap(), r.evaluate(&x).unwrap());
        for (p, q) in a.iter().zip(&b) {
            prop_assert!((p - q).abs() <= 1e-14 * 3.0, "{} vs {}", p, q);
        }
    }

    #[test]
    fn affine_invariance(case in spline_case(true), fr in prop::collection::vec(0.0f64..=1.0, 3..60),
                         m in prop::collection::vec(-2.0f64..2.0, 9), b in prop::collection::vec(-2.0f64..2.0, 3)) {
        let s = case.build();
        let dim = case.dim;
        let map = |p: &[f64]| -> Vec<f64> {
            (0..dim).map(|i| (0..dim).map(|j| m[i * 3 + j] * p[j]).sum::<f64>() + b[i]).collect()
        };
        let moved: Vec<f64> = case.points.chunks(dim).flat_map(map).collect();
        let t = case.with(moved, case.weights.clone()).build();
        let x = params(&s, &fr);
        let want: Vec<f64> = s.evaluate(&x).unwrap().chunks(dim).flat_map(map).collect();
        let got = t.evaluate(&x).unwrap();
        for (p, q) in got.iter().zip(&want) {
            prop_assert!((p - q).abs() <= 1e-12 * 20.0, "{} vs {}", p, q);
        }
    }

    #[test]
    fn grid_equals_scattered(case in spline_case(true), fr in prop::collection::vec(0.0f64..=1.0, 2..5)) {
        let s = case.build();
        let nd = s.ndir();
        let grids: Vec<Vec<f64>> = s.directions().iter().map(|d| {
            let (lo, hi) = d.domain();
            let mut g: Vec<f64> = fr.iter().map(|f| (lo + f * (hi - lo)).clamp(lo, hi)).collect();
            g.push(hi);
            g
        }).collect();
        let refs: Vec<&[f64]> = grids.iter().map(|g| g.as_slice()).collect();
        let grid = s.evaluate_grid(&refs, None).unwrap();
        let m = grids[0].len();
        let mut rows = Vec::new();
        let total = m.pow(nd as u32);
        for flat in 0..total {
            let mut rest = flat;
            let mut row = vec![0.0; nd];
            for d in (0..nd).rev() {
                row[d] = grids[d][rest % m];
                rest /= m;
            }
            rows.extend(row);
        }
        let scattered = s.evaluate(&rows).unwrap();
        prop_assert_eq!(grid.len(), scattered.len());
        for (p, q) in grid.iter().zip(&scattered) {
            prop_assert!((p - q).abs() <= 1e-13 * 3.0, "{} vs {}", p, q);
        }
    }

    #[test]
    fn derivatives_match_central_differences(case in spline_case(true), fr in prop::collection::vec(0.0f64..1.0, 3..30), dir in 0usize..3) {
        let s = case.build();
        let nd = s.ndir();
        let d = dir % nd;
        let dom = s.directions()[d].domain();
        let h = 1e-6 * (dom.1 - dom.0);
        let knots = s.directions()[d].knots().to_vec();
        let x: Vec<f64> = params(&s, &fr).chunks(nd)
            .filter(|row| row[d] - h >= dom.0 && row[d] + h <= dom.1 && knots.iter().all(|k| (row[d] - k).abs() > 10.0 * h))
            .flatten().copied().collect();
        let mut deriv = vec![0i64; nd];
        deriv[d] = 1;
        let got = s.derivative(&x, &deriv).unwrap();
        let shift = |sign: f64| -> Vec<f64> {
            x.iter().enumerate().map(|(k, v)| if k % nd == d { v + sign * h } else { *v }).collect()
        };
        let (fp, fm) = (s.evaluate(&shift(1.0)).unwrap(), s.evaluate(&shift(-1.0)).unwrap());
        let mag = got.iter().fold(1.0f64, |a, v| a.max(v.abs()));
        for k in 0..got.len() {
            let fd = (fp[k] - fm[k]) / (2.0 * h);
            prop_assert!((got[k] - fd).abs() <= 1e-5 * mag, "{} vs {}", got[k], fd);
        }
    }

    #[test]
    fn clamped_corners_interpolate(case in spline_case(true)) {
        let s = case.build();
        let nd = s.ndir();
        let clamped = s.directions().iter().all(|d| {
            let k = d.knots();
            let p = d.degree();
            k[0] == k[p] && k[k.len() - 1] == k[k.len() - 1 - p]
        });
        prop_assume!(clamped);
        for corner in 0..(1usize << nd) {
            let mut x = vec![0.0; nd];
            let mut flat = 0usize;
            for d in 0..nd {
                let hi = corner >> d & 1 == 1;
                let (lo_v, hi_v) = s.directions()[d].domain();
                x[d] = if hi { hi_v } else { lo_v };
                flat = flat * case.shape[d] + if hi { case.shape[d] - 1 } else { 0 };
            }
            let got = s.evaluate(&x).unwrap();
            for c in 0..case.dim {
                prop_assert!((got[c] - case.points[flat * case.dim + c]).abs() <= 1e-14 * 3.0);
            }
        }
    }
}

/// The defining sum at the parameter row `t`: every control point times its
/// tensor-product basis function (each factor from `basis_function` alone),
/// divided by the weighted sum of the basis functions when rational; and the
/// largest magnitude of a control point, for the tolerance.
fn defining_sum(case: &Case, t: &[f64]) -> (Vec<f64>, f64) {
    let (nd, dim) = (case.ndir, case.dim);
    // N_i(t_d) of every direction, then products over the net
    let basis: Vec<Vec<f64>> = (0..nd)
        .map(|d| {
            (0..case.shape[d])
                .map(|i| {
                    let p = case.degree[d] as i64;
                    basis_function(p, &case.knots[d], i as i64, &[t[d]], 0).unwrap()[0]
                })
                .collect()
        })
        .collect();
    let count: usize = case.shape.iter().product();
    let (mut num, mut den, mut scale) = (vec![0.0; dim], 0.0, 0.0f64);
    for flat in 0..count {
        let mut rest = flat;
        let mut b = 1.0;
        for d in (0..nd).rev() {
            b *= basis[d][rest % case.shape[d]];
            rest /= case.shape[d];
        }
        let w = case.weights.as_ref().map_or(1.0, |w| w[flat]);
        for c in 0..dim {
            num[c] += b * w * case.points[flat * dim + c];
            scale = scale.max(case.points[flat * dim + c].abs());
        }
        den += b * w;
    }
    if case.weights.is_some() {
        num.iter_mut().for_each(|x| *x /= den);
    }
    (num, scale)
}

/// Parameter rows from `fr` (unit-cube fractions), then, per direction, a
/// row at every knot of the domain (the other coordinates of the first row),
/// and the two corners of the domain.
fn rows_with_knots(s: &TensorSpline, fr: &[f64]) -> Vec<f64> {
    let nd = s.ndir();
    let mut x = params(s, fr);
    let dirs = s.directions();
    for d in 0..nd {
        let (lo, hi) = dirs[d].domain();
        let mut at: Vec<f64> = dirs[d]
            .knots()
            .iter()
            .copied()
            .filter(|&k| lo <= k && k <= hi)
            .collect();
        at.dedup();
        for k in at {
            let mut row = x[..nd].to_vec();
            row[d] = k;
            x.extend(row);
        }
    }
    for end in [0, 1] {
        x.extend(
            dirs.iter()
                .map(|d| if end == 0 { d.domain().0 } else { d.domain().1 }),
        );
    }
    x
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, max_global_rejects: 1 << 20, ..ProptestConfig::default() })]

    /// Every kernel of the evaluator (each [`Kernel`] forced where it serves
    /// the spline: the power form for degrees up to 3, the stack recurrence up
    /// to 8, the heap recurrence always) equals the defining sum over every
    /// control point, for degrees 0 to 9 drawn independently per direction,
    /// strides 1 to 5 (1 to 4 coordinates, polynomial or rational), 1 to 3
    /// directions, knots with repeats, at random parameters, at every knot
    /// and at the corners. The automatic choice is the first kernel that
    /// serves, bit for bit. Each kernel's Jacobian equals, column by column,
    /// the first derivatives of the general path (A2.3 and the quotient rule).
    #[test]
    fn every_kernel_equals_the_defining_sum(case in spline_case_of(true, 9, 4, 3), rational in any::<bool>(), fr in prop::collection::vec(0.0f64..=1.0, 3..24)) {
        let case = if rational { case } else { case.with(case.points.clone(), None) };
        let s = case.build();
        let (nd, dim) = (case.ndir, case.dim);
        let x = rows_with_knots(&s, &fr);
        let n = x.len() / nd;
        let want: Vec<(Vec<f64>, f64)> = x.chunks(nd).map(|t| defining_sum(&case, t)).collect();
        let columns: Vec<Vec<f64>> = (0..nd).map(|d| {
            let mut m = vec![0i64; nd];
            m[d] = 1;
            s.derivative(&x, &m).unwrap()
        }).collect();
        let serving: Vec<Kernel> = Kernel::ALL.into_iter().filter(|k| k.serves(&s)).collect();
        prop_assert!(serving.contains(&Kernel::HeapRecurrence));
        let auto = s.evaluate(&x).unwrap();
        let first = s.evaluate_with(serving[0], &x).unwrap();
        prop_assert_eq!(auto.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), first.iter().map(|v| v.to_bits()).collect::<Vec<_>>());
        for k in Kernel::ALL {
            if !serving.contains(&k) {
                prop_assert!(s.evaluate_with(k, &x).is_err());
                continue;
            }
            let got = s.evaluate_with(k, &x).unwrap();
            for (pt, (g, (w, scale))) in got.chunks(dim).zip(&want).enumerate() {
                for c in 0..dim {
                    prop_assert!((g[c] - w[c]).abs() <= 1e-13 * (1.0 + scale), "{:?}: {} vs {} at {:?}, degrees {:?}", k, g[c], w[c], &x[pt * nd..(pt + 1) * nd], case.degree);
                }
            }
            let jac = s.jacobian_with(k, &x).unwrap();
            for (d, col) in columns.iter().enumerate() {
                let mag = col.iter().fold(1.0f64, |a, v| a.max(v.abs()));
                for pt in 0..n {
                    for c in 0..dim {
                        let (a, b) = (jac[pt * dim * nd + c * nd + d], col[pt * dim + c]);
                        prop_assert!((a - b).abs() <= 1e-12 * mag, "{:?} d{}: {} vs {} at {:?}, degrees {:?}", k, d, a, b, &x[pt * nd..(pt + 1) * nd], case.degree);
                    }
                }
            }
        }
    }
}
