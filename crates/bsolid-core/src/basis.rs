//! B-spline basis functions: the non-zero ones on a span and their derivatives
//! (Piegl & Tiller, *The NURBS Book*, 2nd ed., algorithms A2.2 and A2.3), and a
//! single basis function with the semantics of Mathematica's `BSplineBasis`.

use crate::error::{check_finite, Error, Result};
use crate::knots::{find_span, validate};
use crate::tensor::STACK_MAX_DEGREE;

/// Reusable work space for [`ders_basis_funs`], sized for one degree and a
/// highest derivative order, so that evaluating many points allocates once.
#[derive(Debug, Clone)]
pub struct BasisScratch {
    degree: usize,
    left: Vec<f64>,
    right: Vec<f64>,
    ndu: Vec<f64>,
    a: Vec<f64>,
}

impl BasisScratch {
    /// Work space for degree `degree`.
    pub fn new(degree: usize) -> Self {
        let p1 = degree + 1;
        Self {
            degree,
            left: vec![0.0; p1],
            right: vec![0.0; p1],
            ndu: vec![0.0; p1 * p1],
            a: vec![0.0; 2 * p1],
        }
    }
}

/// The `degree + 1` basis functions that are non-zero on span `span` at `t`,
/// `N_{span-degree}(t), ..., N_{span}(t)`, written to `out` (Piegl & Tiller A2.2).
///
/// `span` must satisfy `knots[span] < knots[span + 1]` with `degree` knots on
/// either side; then every denominator is at least `knots[span+1] - knots[span]`.
pub fn basis_funs(
    knots: &[f64],
    span: usize,
    degree: usize,
    t: f64,
    s: &mut BasisScratch,
    out: &mut [f64],
) {
    debug_assert_eq!(s.degree, degree);
    out[0] = 1.0;
    for j in 1..=degree {
        s.left[j] = t - knots[span + 1 - j];
        s.right[j] = knots[span + j] - t;
        let mut saved = 0.0;
        for r in 0..j {
            let temp = out[r] / (s.right[r + 1] + s.left[j - r]);
            out[r] = saved + s.right[r + 1] * temp;
            saved = s.left[j - r] * temp;
        }
        out[j] = saved;
    }
}

/// [`basis_funs`] with the reciprocals of its denominators given, in the
/// span's scale: the last entry of `inv` is a power of two `c` near
/// `1 / (knots[span+1] - knots[span])`, and before it `inv` holds
/// `1 / (c * (knots[span+r+1] - knots[span+1+r-j]))` for `j = 1..=degree`,
/// `r < j`, in that order. The same recurrence with products instead of
/// divisions, on the differences times `c`: scaling by a power of two is
/// exact, so the values are those of the unscaled recurrence wherever that
/// one neither overflows nor underflows, and stay finite for spans down to
/// the smallest positive float (whose reciprocal is not finite).
#[inline]
pub fn basis_funs_inv(
    knots: &[f64],
    span: usize,
    degree: usize,
    t: f64,
    inv: &[f64],
    s: &mut BasisScratch,
    out: &mut [f64],
) {
    debug_assert_eq!(s.degree, degree);
    if degree <= STACK_MAX_DEGREE {
        // left/right on the stack: no heap traffic in the hot loop
        let mut left = [0.0f64; STACK_MAX_DEGREE + 1];
        let mut right = [0.0f64; STACK_MAX_DEGREE + 1];
        basis_inv_core(knots, span, degree, t, inv, &mut left, &mut right, out);
    } else {
        basis_inv_core(knots, span, degree, t, inv, &mut s.left, &mut s.right, out);
    }
}

/// [`basis_funs_inv`] into a fixed array of `M > degree` values: everything on
/// the stack, for the stack-array kernels (degrees up to `tensor::STACK_MAX_DEGREE`).
#[inline(always)]
pub fn basis_funs_fixed<const M: usize>(
    knots: &[f64],
    span: usize,
    degree: usize,
    t: f64,
    inv: &[f64],
    out: &mut [f64; M],
) {
    let mut left = [0.0f64; M];
    let mut right = [0.0f64; M];
    basis_inv_core(knots, span, degree, t, inv, &mut left, &mut right, out);
}

/// The non-zero basis values and their first derivatives, from the same
/// recurrence: the derivative of degree p comes from the degree p - 1 values,
/// `N'_{i,p} = p (N_{i,p-1} / (t_{i+p} - t_i) - N_{i+1,p-1} / (t_{i+p+1} - t_{i+1}))`
/// (Piegl & Tiller eq. 2.7), whose reciprocals are the last row of `inv`.
#[inline(always)]
pub fn basis_and_derivative_fixed<const M: usize>(
    knots: &[f64],
    span: usize,
    degree: usize,
    t: f64,
    inv: &[f64],
    val: &mut [f64; M],
    der: &mut [f64; M],
) {
    if degree == 0 {
        val[0] = 1.0;
        der[0] = 0.0;
        return;
    }
    let mut left = [0.0f64; M];
    let mut right = [0.0f64; M];
    // degree p - 1 values, then one more step for degree p
    basis_inv_core(knots, span, degree - 1, t, inv, &mut left, &mut right, val);
    let lower = *val;
    let k0 = (degree - 1) * degree / 2;
    let c = inv[inv.len() - 1];
    let p = degree as f64;
    for r in 0..=degree {
        let mut d = 0.0;
        if r >= 1 {
            d += lower[r - 1] * inv[k0 + r - 1];
        }
        if r < degree {
            d -= lower[r] * inv[k0 + r];
        }
        der[r] = p * d * c; // the reciprocals are of the scaled differences
    }
    // the last step of the recurrence (j = degree)
    let j = degree;
    left[j] = (t - knots[span + 1 - j]) * c;
    right[j] = (knots[span + j] - t) * c;
    let mut saved = 0.0;
    for r in 0..j {
        let temp = lower[r] * inv[k0 + r];
        val[r] = saved + right[r + 1] * temp;
        saved = left[j - r] * temp;
    }
    val[j] = saved;
}

#[inline(always)]
fn basis_inv_core(
    knots: &[f64],
    span: usize,
    degree: usize,
    t: f64,
    inv: &[f64],
    left: &mut [f64],
    right: &mut [f64],
    out: &mut [f64],
) {
    let c = inv[inv.len() - 1];
    out[0] = 1.0;
    let mut k = 0;
    for j in 1..=degree {
        left[j] = (t - knots[span + 1 - j]) * c;
        right[j] = (knots[span + j] - t) * c;
        let mut saved = 0.0;
        for r in 0..j {
            let temp = out[r] * inv[k];
            k += 1;
            out[r] = saved + right[r + 1] * temp;
            saved = left[j - r] * temp;
        }
        out[j] = saved;
    }
}

/// The non-zero basis functions on span `span` and their derivatives up to
/// order `nd` at `t` (Piegl & Tiller A2.3).
///
/// `out` has `(nd + 1) * (degree + 1)` entries: row `k` holds the `k`-th
/// derivatives of `N_{span-degree}, ..., N_{span}`. Rows above `degree` are zero.
pub fn ders_basis_funs(
    knots: &[f64],
    span: usize,
    degree: usize,
    t: f64,
    nd: usize,
    s: &mut BasisScratch,
    out: &mut [f64],
) {
    debug_assert_eq!(s.degree, degree);
    let p = degree;
    let p1 = p + 1;
    let ndu = &mut s.ndu; // ndu[j * p1 + r]: upper triangle knot differences, lower basis values
    ndu[0] = 1.0;
    for j in 1..=p {
        s.left[j] = t - knots[span + 1 - j];
        s.right[j] = knots[span + j] - t;
        let mut saved = 0.0;
        for r in 0..j {
            // lower triangle
            ndu[j * p1 + r] = s.right[r + 1] + s.left[j - r];
            let temp = ndu[r * p1 + j - 1] / ndu[j * p1 + r];
            // upper triangle
            ndu[r * p1 + j] = saved + s.right[r + 1] * temp;
            saved = s.left[j - r] * temp;
        }
        ndu[j * p1 + j] = saved;
    }
    for j in 0..=p {
        out[j] = ndu[j * p1 + p];
    }
    let top = nd.min(p);
    for r in 0..=p {
        // a holds two rows of coefficients, alternated by s1 and s2
        let (mut s1, mut s2) = (0usize, 1usize);
        s.a[0] = 1.0;
        for k in 1..=top {
            let mut d = 0.0;
            let rk = r as isize - k as isize;
            let pk = p - k;
            if r >= k {
                let rk = rk as usize;
                s.a[s2 * p1] = s.a[s1 * p1] / ndu[(pk + 1) * p1 + rk];
                d = s.a[s2 * p1] * ndu[rk * p1 + pk];
            }
            let j1 = if rk >= -1 { 1 } else { (-rk) as usize };
            let j2 = if r as isize - 1 <= pk as isize {
                k - 1
            } else {
                p - r
            };
            for j in j1..=j2 {
                let idx = (rk + j as isize) as usize;
                s.a[s2 * p1 + j] =
                    (s.a[s1 * p1 + j] - s.a[s1 * p1 + j - 1]) / ndu[(pk + 1) * p1 + idx];
                d += s.a[s2 * p1 + j] * ndu[idx * p1 + pk];
            }
            if r <= pk {
                s.a[s2 * p1 + k] = -s.a[s1 * p1 + k - 1] / ndu[(pk + 1) * p1 + r];
                d += s.a[s2 * p1 + k] * ndu[r * p1 + pk];
            }
            out[k * p1 + r] = d;
            std::mem::swap(&mut s1, &mut s2);
        }
    }
    // multiply by the factors p! / (p - k)!
    let mut factor = p as f64;
    for k in 1..=top {
        for j in 0..=p {
            out[k * p1 + j] *= factor;
        }
        factor *= (p - k) as f64;
    }
    for k in top + 1..=nd {
        out[k * p1..(k + 1) * p1].fill(0.0);
    }
}

/// The `index`-th basis function of degree `degree` over `knots`, or its
/// `deriv`-th derivative, at every `t`: Mathematica's
/// `BSplineBasis[{degree, knots}, index, t]` (`index` counts from 0).
///
/// There are `knots.len() - degree - 1` basis functions, and the knots obey the
/// rules of [`validate`]. A function is zero outside `[knots[0], knots[last]]`;
/// spans are half-open `[t_i, t_{i+1})`, except that at the last knot the last
/// non-empty span applies, so a clamped basis is not zero there. Derivatives at
/// an interior knot are those of the span to the right.
///
/// Each function depends only on its own `degree + 2` knots, so the vector is
/// padded with `degree` copies of its end values; every `t` in
/// `[knots[0], knots[last]]` then has a proper span for A2.2 / A2.3.
///
/// # Errors
/// A negative `degree` or `deriv`, too few knots, an `index` out of range, bad
/// knots (see [`validate`]), or a non-finite `t`.
///
/// # Examples
/// ```
/// use bsolid_core::basis::basis_function;
/// let u = [0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 3.0, 3.0];
/// let n2 = basis_function(2, &u, 2, &[0.5, 1.5, 3.0], 0).unwrap();
/// assert_eq!(n2, vec![0.125, 0.75, 0.0]);
/// ```
pub fn basis_function(
    degree: i64,
    knots: &[f64],
    index: i64,
    t: &[f64],
    deriv: i64,
) -> Result<Vec<f64>> {
    if degree < 0 {
        return Err(Error::NegativeDegree {
            dir: crate::error::Dir::Bare,
            degree,
        });
    }
    crate::limits::check_degree(crate::error::Dir::Bare, degree)?;
    if deriv < 0 {
        return Err(Error::Deriv {
            reason: "must be a non-negative integer".into(),
            got: deriv.to_string(),
        });
    }
    let p = degree as usize;
    if knots.len() < p + 2 {
        return Err(Error::TooFewKnots {
            degree: p,
            needed: p + 2,
            got: knots.len(),
        });
    }
    let n = knots.len() - p - 1;
    if !(0..n as i64).contains(&index) {
        return Err(Error::IndexRange {
            param: "index".into(),
            lo: 0,
            hi: n as i64 - 1,
            value: index,
        });
    }
    validate(crate::error::Dir::Bare, knots, n, p)?;
    check_finite("t", t, &[t.len()])?;
    let nd = deriv as usize;
    let (first, last) = (knots[0], knots[knots.len() - 1]);
    let mut padded = Vec::with_capacity(knots.len() + 2 * p);
    padded.extend(std::iter::repeat_n(first, p));
    padded.extend_from_slice(knots);
    padded.extend(std::iter::repeat_n(last, p));
    let n_padded = n + 2 * p;
    let i = index as usize + p;
    let mut scratch = BasisScratch::new(p);
    let rows = nd.min(p) + 1;
    let mut ders = vec![0.0; rows * (p + 1)];
    let values = t
        .iter()
        .map(|&x| {
            if !(first <= x && x <= last) || nd > p {
                return 0.0;
            }
            let span = find_span(&padded, n_padded, p, x);
            if i + p < span || i > span {
                return 0.0;
            }
            ders_basis_funs(&padded, span, p, x, nd, &mut scratch, &mut ders);
            ders[nd * (p + 1) + i + p - span]
        })
        .collect();
    Ok(values)
}

#[cfg(test)]
mod tests {
    use super::*;

    const U: [f64; 8] = [0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 3.0, 3.0];

    /// Piegl & Tiller, Ex. 2.3 (U = {0,0,0,1,2,3,4,4,5,5,5}, p = 2, u = 5/2):
    /// N_{2,2} = 1/8, N_{3,2} = 6/8, N_{4,2} = 1/8, and first derivatives
    /// -1/2, 0, 1/2 (Ex. 2.4).
    #[test]
    fn piegl_tiller_example_2_3() {
        let k = [0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 4.0, 4.0, 5.0, 5.0, 5.0];
        let span = find_span(&k, 8, 2, 2.5);
        assert_eq!(span, 4);
        let mut s = BasisScratch::new(2);
        let mut n = [0.0; 3];
        basis_funs(&k, span, 2, 2.5, &mut s, &mut n);
        assert_eq!(n, [0.125, 0.75, 0.125]);
        let mut d = [0.0; 9];
        ders_basis_funs(&k, span, 2, 2.5, 2, &mut s, &mut d);
        assert_eq!(&d[0..3], &[0.125, 0.75, 0.125]);
        assert_eq!(&d[3..6], &[-0.5, 0.0, 0.5]);
        assert_eq!(&d[6..9], &[1.0, -2.0, 1.0]);
    }

    /// Closed form of N_2 over U = {0,0,0,1,2,3,3,3} (the paper's Fig. 1): the
    /// uniform quadratic bump t^2/2, (-2t^2 + 6t - 3)/2, (3 - t)^2/2 on [0,1], [1,2], [2,3].
    #[test]
    fn papers_basis_closed_form() {
        let ts: Vec<f64> = (0..=300).map(|i| i as f64 / 100.0).collect();
        let got = basis_function(2, &U, 2, &ts, 0).unwrap();
        let dgot = basis_function(2, &U, 2, &ts, 1).unwrap();
        for (k, &t) in ts.iter().enumerate() {
            let (want, dwant) = if t < 1.0 {
                (t * t / 2.0, t)
            } else if t < 2.0 {
                ((-2.0 * t * t + 6.0 * t - 3.0) / 2.0, -2.0 * t + 3.0)
            } else {
                ((3.0 - t) * (3.0 - t) / 2.0, t - 3.0)
            };
            assert!(
                (got[k] - want).abs() <= 4.0 * f64::EPSILON,
                "t={t}: {} vs {want}",
                got[k]
            );
            assert!(
                (dgot[k] - dwant).abs() <= 8.0 * f64::EPSILON,
                "t={t}: {} vs {dwant}",
                dgot[k]
            );
        }
    }

    #[test]
    fn clamped_basis_is_one_at_both_ends() {
        assert_eq!(basis_function(2, &U, 0, &[0.0], 0).unwrap(), vec![1.0]);
        assert_eq!(basis_function(2, &U, 4, &[3.0], 0).unwrap(), vec![1.0]);
        assert_eq!(
            basis_function(2, &U, 4, &[3.5, -1.0], 0).unwrap(),
            vec![0.0, 0.0]
        );
    }

    #[test]
    fn unclamped_knots_use_padding() {
        // uniform knots 0..5, degree 2: N_0 on [0,3] is the uniform bump
        let k = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let v = basis_function(2, &k, 0, &[0.5, 1.5, 2.5, 3.0], 0).unwrap();
        assert_eq!(v, vec![0.125, 0.75, 0.125, 0.0]);
    }

    #[test]
    fn derivatives_above_degree_vanish() {
        assert_eq!(
            basis_function(2, &U, 2, &[0.5, 1.5], 3).unwrap(),
            vec![0.0, 0.0]
        );
    }

    #[test]
    fn bad_input_is_named() {
        assert!(basis_function(-1, &U, 0, &[0.0], 0)
            .unwrap_err()
            .to_string()
            .contains("degree must be a non-negative"));
        assert!(basis_function(2, &U, 5, &[0.0], 0)
            .unwrap_err()
            .to_string()
            .contains("index must be in [0, 4], got 5"));
        assert!(basis_function(2, &U, 0, &[f64::NAN], 0)
            .unwrap_err()
            .to_string()
            .contains("t must be finite"));
        assert!(basis_function(2, &U, 0, &[0.0], -1)
            .unwrap_err()
            .to_string()
            .contains("deriv"));
        assert!(basis_function(2, &[0.0, 1.0], 0, &[0.0], 0)
            .unwrap_err()
            .to_string()
            .contains("at least degree + 2 = 4"));
    }
}
