//! Reference values with provenance: closed forms of Bezier and rational
//! quadratic arcs, the Piegl & Tiller examples, and error messages.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use bsolid_core::{Error, SplineInput, TensorSpline};

fn curve(
    points: &[f64],
    dim: usize,
    degree: Option<i64>,
    knots: Option<&[f64]>,
    weights: Option<&[f64]>,
    closed: bool,
) -> Result<TensorSpline, Error> {
    let n = points.len() / dim;
    let shape = [n, dim];
    let wshape = [n];
    TensorSpline::new(SplineInput {
        ndir: 1,
        control_shape: &shape,
        control_points: points,
        weights: weights.map(|w| (&wshape[..], w)),
        degree: &[degree],
        knots: &[knots],
        closed: &[closed],
    })
}

/// Quarter circle as a rational quadratic Bezier (Piegl & Tiller, Sect. 7.3):
/// P = (1,0), (1,1), (0,1), w = 1, sqrt(2)/2, 1. Closed form
/// r(t) = ((1-t)^2 + s 2t(1-t), s 2t(1-t) + t^2) / ((1-t)^2 + s 2t(1-t) + t^2), s = sqrt(2)/2.
#[test]
fn quarter_circle_closed_form_and_derivative() {
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let c = curve(
        &[1.0, 0.0, 1.0, 1.0, 0.0, 1.0],
        2,
        None,
        None,
        Some(&[1.0, s, 1.0]),
        false,
    )
    .unwrap();
    let ts: Vec<f64> = (0..=200).map(|i| f64::from(i) / 200.0).collect();
    let pts = c.evaluate(&ts).unwrap();
    let ders = c.derivative(&ts, &[1]).unwrap();
    for (k, &t) in ts.iter().enumerate() {
        let (a, b, m) = ((1.0 - t) * (1.0 - t), 2.0 * s * t * (1.0 - t), t * t);
        let den = a + b + m;
        let (x, y) = ((a + b) / den, (b + m) / den);
        assert!((pts[2 * k] - x).abs() <= 4e-16 && (pts[2 * k + 1] - y).abs() <= 4e-16);
        assert!((x.hypot(y) - 1.0).abs() <= 4e-16, "radius at t = {t}");
        // derivative by the quotient rule on the closed form
        let (da, db, dm) = (-2.0 * (1.0 - t), 2.0 * s * (1.0 - 2.0 * t), 2.0 * t);
        let dden = da + db + dm;
        let dx = ((da + db) * den - (a + b) * dden) / (den * den);
        let dy = ((db + dm) * den - (b + m) * dden) / (den * den);
        assert!(
            (ders[2 * k] - dx).abs() <= 1e-14 && (ders[2 * k + 1] - dy).abs() <= 1e-14,
            "t = {t}"
        );
    }
}

/// Second derivative of the quarter circle: |r''| relates to curvature 1; check
/// r' . r = 0 and r'' . r = -|r'|^2 (differentiate r . r = 1 twice).
#[test]
fn quarter_circle_second_derivative_identity() {
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let c = curve(
        &[1.0, 0.0, 1.0, 1.0, 0.0, 1.0],
        2,
        None,
        None,
        Some(&[1.0, s, 1.0]),
        false,
    )
    .unwrap();
    let ts: Vec<f64> = (0..=50).map(|i| f64::from(i) / 50.0).collect();
    let r = c.evaluate(&ts).unwrap();
    let d1 = c.derivative(&ts, &[1]).unwrap();
    let d2 = c.derivative(&ts, &[2]).unwrap();
    for k in 0..ts.len() {
        let dot1 = r[2 * k] * d1[2 * k] + r[2 * k + 1] * d1[2 * k + 1];
        let dot2 = r[2 * k] * d2[2 * k] + r[2 * k + 1] * d2[2 * k + 1];
        let speed2 = d1[2 * k].powi(2) + d1[2 * k + 1].powi(2);
        assert!(dot1.abs() <= 1e-14);
        assert!((dot2 + speed2).abs() <= 1e-13, "{dot2} vs {}", -speed2);
    }
}

/// A closed (periodic) curve of degree 2 over a square: uniform periodic knots,
/// the curve passes through the midpoints of the polygon's legs (uniform
/// quadratic B-spline property) and joins itself C^1.
#[test]
fn closed_quadratic_square() {
    let sq = [0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0];
    let c = curve(&sq, 2, Some(2), None, None, true).unwrap();
    assert_eq!(c.directions()[0].domain(), (0.0, 1.0));
    assert_eq!(c.directions()[0].knots().len(), 4 + 2 * 2 + 1);
    let p = c.evaluate(&[0.0, 0.25, 0.5, 0.75, 1.0]).unwrap();
    let want = [0.5, 0.0, 1.0, 0.5, 0.5, 1.0, 0.0, 0.5, 0.5, 0.0];
    for (a, b) in p.iter().zip(&want) {
        assert!((a - b).abs() <= 1e-15, "{p:?}");
    }
    let d = c.derivative(&[0.0, 1.0], &[1]).unwrap();
    assert!((d[0] - d[2]).abs() <= 1e-14 && (d[1] - d[3]).abs() <= 1e-14);
}

#[test]
fn errors_name_the_rule_and_value() {
    let pts = [0.0; 10];
    let msg = |r: Result<TensorSpline, Error>| r.unwrap_err().to_string();
    assert_eq!(
        msg(curve(&pts, 2, Some(5), None, None, false)),
        "the curve's degree 5 needs at least 6 control points, got 5"
    );
    assert_eq!(
        msg(curve(&pts, 2, Some(-2), None, None, false)),
        "the curve's degree must be a non-negative integer, got -2"
    );
    assert_eq!(
        msg(curve(
            &pts,
            2,
            Some(2),
            Some(&[0.0, 0.0, 0.0, 1.0, 1.0, 1.0]),
            None,
            false
        )),
        "the curve has 5 control points and degree 2, so it needs 8 knots, got 6"
    );
    assert_eq!(
        msg(curve(
            &pts,
            2,
            None,
            None,
            Some(&[1.0, 1.0, -0.5, 1.0, 1.0]),
            false
        )),
        "weights must be positive, got -0.5 at [2]"
    );
    let c = curve(&pts, 2, None, None, None, false).unwrap();
    assert_eq!(
        c.evaluate(&[0.5, 1.5]).unwrap_err().to_string(),
        "u = 1.5 at params[1] is outside the curve's domain [0, 1]"
    );
    assert_eq!(
        c.derivative(&[0.5], &[-1]).unwrap_err().to_string(),
        "deriv orders must be non-negative, got [-1]"
    );
    assert_eq!(
        c.evaluate(&[f64::NAN]).unwrap_err().to_string(),
        "u must be finite, got NaN at params[0]"
    );
}
