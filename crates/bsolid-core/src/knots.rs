//! Knot vectors: the rules a knot vector must obey, the standard ones bsolid
//! generates, and the span search.
//!
//! A direction with `n` control points and degree `p` has `n + p + 1` knots
//! `t_0 <= ... <= t_{n+p}` and the parametric domain `[t_p, t_n]`. A closed
//! (periodic) direction is stored as an open one over the wrapped control net of
//! `n + p` points, so it has `n + 2p + 1` knots whose spacing repeats with
//! period `n`.

use crate::error::{check_finite, Dir, Error, Result};

/// Checks a knot vector for `n` control points of degree `degree`.
///
/// The rules, in the order they are checked: exactly `n + degree + 1` knots;
/// every knot finite; non-decreasing; a non-empty domain
/// `knots[degree] < knots[n]`; a finite width `knots[last] - knots[0]`; the
/// first and the last knot value repeated at
/// most `degree + 1` times, any other value at most `max(degree, 1)` times.
///
/// `dir` is the direction the messages name ([`Dir`]).
///
/// # Errors
/// [`Error::KnotCount`], [`Error::NonFinite`], [`Error::DecreasingKnots`],
/// [`Error::EmptyDomain`], [`Error::KnotWidth`] or [`Error::Multiplicity`],
/// naming the first rule broken.
///
/// # Examples
/// ```
/// use bsolid_core::{knots::validate, Dir};
/// assert!(validate(Dir::Bare, &[0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 3.0, 3.0], 5, 2).is_ok());
/// let err = validate(Dir::of(3, 0), &[0.0, 0.0, 1.0, 1.0], 3, 2).unwrap_err();
/// assert_eq!(err.to_string(),
///     "u-direction has 3 control points and degree 2, so it needs 6 knots, got 4");
/// let err = validate(Dir::of(1, 0), &[0.0, 0.0, 1.0, 1.0], 3, 2).unwrap_err();
/// assert_eq!(err.to_string(),
///     "the curve has 3 control points and degree 2, so it needs 6 knots, got 4");
/// ```
pub fn validate(dir: Dir, knots: &[f64], n: usize, degree: usize) -> Result<()> {
    let expected = n + degree + 1;
    if knots.len() != expected {
        return Err(Error::KnotCount {
            dir,
            n,
            degree,
            expected,
            got: knots.len(),
        });
    }
    check_finite(&format!("{}knots", dir.attr()), knots, &[knots.len()])?;
    for (index, pair) in knots.windows(2).enumerate() {
        // Written so that NaN fails (already excluded above, but keep the habit).
        if !(pair[0] <= pair[1]) {
            return Err(Error::DecreasingKnots {
                dir,
                index,
                a: pair[0],
                b: pair[1],
            });
        }
    }
    let (lo, hi) = (knots[degree], knots[n]);
    if !(lo < hi) {
        return Err(Error::EmptyDomain {
            dir,
            lo_index: degree,
            hi_index: n,
            lo,
            hi,
        });
    }
    let (first, last) = (knots[0], knots[knots.len() - 1]);
    if !(last - first).is_finite() {
        return Err(Error::KnotWidth { dir, first, last });
    }
    let first = knots[0];
    let last = knots[knots.len() - 1];
    let mut i = 0;
    while i < knots.len() {
        let value = knots[i];
        let mut j = i;
        while j < knots.len() && knots[j] == value {
            j += 1;
        }
        let multiplicity = j - i;
        let end = value == first || value == last;
        let max = if end { degree + 1 } else { degree.max(1) };
        if multiplicity > max {
            return Err(Error::Multiplicity {
                dir,
                value,
                multiplicity,
                place: if end { "end" } else { "interior" },
                max,
                degree,
            });
        }
        i = j;
    }
    Ok(())
}

/// Checks the knots of a closed direction with `n` (unwrapped) control points.
///
/// On top of [`validate`] for the wrapped net of `n + degree` points (so
/// `n + 2 degree + 1` knots), the spacing must repeat with period `n`:
/// `t_{i+n+1} - t_{i+n} = t_{i+1} - t_i` for `i < 2 degree`, to a relative
/// tolerance of `1e-12` of the domain length (exact equality would reject
/// knots such as `i / 7` that are periodic up to rounding).
///
/// # Errors
/// Everything [`validate`] reports, and [`Error::NotPeriodic`].
pub fn validate_periodic(dir: Dir, knots: &[f64], n: usize, degree: usize) -> Result<()> {
    validate(dir, knots, n + degree, degree)?;
    let period = knots[n + degree] - knots[degree];
    let tol = 1e-12 * period;
    for i in 0..2 * degree {
        let d1 = knots[i + 1] - knots[i];
        let d2 = knots[i + n + 1] - knots[i + n];
        if !((d1 - d2).abs() <= tol) {
            return Err(Error::NotPeriodic {
                dir,
                i,
                d1,
                i2: i + n,
                d2,
            });
        }
    }
    Ok(())
}

/// The clamped uniform knot vector on `[0, 1]` for `n` control points of
/// degree `degree` (Mathematica's `SplineKnots -> Automatic`).
///
/// `degree + 1` zeros, the interior knots `i / (n - degree)`, `degree + 1` ones.
/// Requires `n >= degree + 1`.
///
/// # Examples
/// ```
/// assert_eq!(bsolid_core::knots::clamped_uniform(5, 2),
///            vec![0.0, 0.0, 0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0, 1.0, 1.0]);
/// ```
pub fn clamped_uniform(n: usize, degree: usize) -> Vec<f64> {
    let spans = n - degree;
    let mut knots = Vec::with_capacity(n + degree + 1);
    knots.extend(std::iter::repeat_n(0.0, degree + 1));
    knots.extend((1..spans).map(|i| i as f64 / spans as f64));
    knots.extend(std::iter::repeat_n(1.0, degree + 1));
    knots
}

/// The uniform periodic knot vector for a closed direction of `n` control
/// points: `n + 2 degree + 1` knots `(i - degree) / n`, domain `[0, 1]`.
///
/// # Examples
/// ```
/// assert_eq!(bsolid_core::knots::periodic_uniform(4, 1),
///            vec![-0.25, 0.0, 0.25, 0.5, 0.75, 1.0, 1.25]);
/// ```
pub fn periodic_uniform(n: usize, degree: usize) -> Vec<f64> {
    (0..n + 2 * degree + 1)
        .map(|i| (i as f64 - degree as f64) / n as f64)
        .collect()
}

fn check_counts(n: i64, degree: i64) -> Result<(usize, usize)> {
    if degree < 0 {
        return Err(Error::NegativeDegree {
            dir: Dir::Bare,
            degree,
        });
    }
    crate::limits::check_degree(Dir::Bare, degree)?;
    if n > 0 {
        crate::limits::check("n", "the knot vector", &[n as usize, 2], 8)?;
    }
    if n < degree + 1 {
        return Err(Error::DegreeTooHigh {
            dir: Dir::Bare,
            degree,
            needed: degree + 1,
            n: n.max(0) as usize,
        });
    }
    Ok((n as usize, degree as usize))
}

/// The default knot vector for `n` control points of degree `degree`:
/// [`periodic_uniform`] when `closed`, else [`clamped_uniform`].
///
/// # Errors
/// A negative degree, or fewer than `degree + 1` control points.
pub fn generate(n: i64, degree: i64, closed: bool) -> Result<Vec<f64>> {
    let (n, p) = check_counts(n, degree)?;
    Ok(if closed {
        periodic_uniform(n, p)
    } else {
        clamped_uniform(n, p)
    })
}

/// [`validate`] (or [`validate_periodic`] when `closed`) for counts as they
/// come from a user, negative ones included.
///
/// # Errors
/// A negative degree, too few control points, or any knot rule broken.
pub fn check(knots: &[f64], n: i64, degree: i64, closed: bool) -> Result<()> {
    let (n, p) = check_counts(n, degree)?;
    if closed {
        validate_periodic(Dir::Bare, knots, n, p)
    } else {
        validate(Dir::Bare, knots, n, p)
    }
}

/// The knot span of `t` for a spline with `n` control points of degree
/// `degree`: the index `s` in `[degree, n - 1]` with `knots[s] <= t < knots[s + 1]`,
/// and at the right end of the domain (`t == knots[n]`) the last non-empty span.
///
/// `t` must lie in the domain `[knots[degree], knots[n]]` and the knots must be
/// valid; a `t` outside is clamped to the first or last span (callers check the
/// domain before they evaluate).
#[inline]
pub fn find_span(knots: &[f64], n: usize, degree: usize, t: f64) -> usize {
    // The last s in [degree, n-1] with knots[s] <= t, then step left over empty
    // spans (only possible at the right end, where t == knots[n]).
    let slice = &knots[degree + 1..n];
    let mut s = degree + slice.partition_point(|&k| k <= t);
    while s > degree && knots[s] == knots[s + 1] {
        s -= 1;
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    const U: [f64; 8] = [0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 3.0, 3.0];

    #[test]
    fn spans_of_the_papers_knot_vector() {
        assert_eq!(find_span(&U, 5, 2, 0.0), 2);
        assert_eq!(find_span(&U, 5, 2, 0.5), 2);
        assert_eq!(find_span(&U, 5, 2, 1.0), 3);
        assert_eq!(find_span(&U, 5, 2, 2.999), 4);
        assert_eq!(find_span(&U, 5, 2, 3.0), 4);
    }

    #[test]
    fn right_end_skips_repeated_interior_knots() {
        // degree 2, knots 0 0 0 1 1 2 2 2: at t = 2 the last span is [1, 2)
        let k = [0.0, 0.0, 0.0, 1.0, 1.0, 2.0, 2.0, 2.0];
        assert_eq!(find_span(&k, 5, 2, 2.0), 4);
        assert_eq!(find_span(&k, 5, 2, 1.0), 4);
        assert_eq!(find_span(&k, 5, 2, 0.99), 2);
    }

    #[test]
    fn each_rule_is_reported() {
        let e = |k: &[f64], n, p| validate(Dir::Bare, k, n, p).unwrap_err().to_string();
        assert!(e(&[0.0, 0.0, 1.0], 2, 1).contains("needs 4 knots, got 3"));
        assert!(
            e(&[0.0, f64::NAN, 1.0, 1.0], 2, 1).contains("knots must be finite, got NaN at [1]")
        );
        assert!(e(&[0.0, 0.0, 2.0, 1.0, 3.0, 3.0], 4, 1).contains("knots[2] = 2 > knots[3] = 1"));
        assert!(e(&[0.0, 0.0, 0.0, 0.0, 1.0], 3, 1).contains("empty domain"));
        assert!(e(&[0.0, 0.0, 0.0, 1.0, 2.0, 2.0], 4, 1).contains("knot 0 has multiplicity 3"));
        assert!(e(&[0.0, 0.0, 1.0, 1.0, 1.0, 2.0, 2.0], 5, 1)
            .contains("interior knots may repeat at most 1 times"));
    }

    #[test]
    fn generated_vectors_are_valid() {
        for p in 0..5 {
            for n in p + 1..p + 8 {
                validate(Dir::Bare, &clamped_uniform(n, p), n, p).unwrap();
                validate_periodic(Dir::Bare, &periodic_uniform(n, p), n, p).unwrap();
            }
        }
    }

    #[test]
    fn non_periodic_knots_are_rejected() {
        let mut k = periodic_uniform(4, 2);
        k[0] -= 0.1;
        let msg = validate_periodic(Dir::of(2, 0), &k, 4, 2)
            .unwrap_err()
            .to_string();
        assert!(
            msg.starts_with("u-direction is closed, so its knots must be periodic"),
            "{msg}"
        );
    }
}
