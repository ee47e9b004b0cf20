//! Inputs the fuzz targets (crates/bsolid-core/fuzz) found, kept as tests
//! that run without nightly or libFuzzer. Each failed before its fix; their
//! raw fuzz inputs are in the targets' corpora too.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use bsolid_core::{SplineInput, TensorSpline};

fn curve(
    points: &[f64],
    weights: Option<&[f64]>,
    degree: i64,
    knots: Option<&[f64]>,
    closed: bool,
) -> bsolid_core::Result<TensorSpline> {
    let n = [points.len()];
    TensorSpline::new(SplineInput {
        ndir: 1,
        control_shape: &[points.len(), 1],
        control_points: points,
        weights: weights.map(|w| (&n[..], w)),
        degree: &[Some(degree)],
        knots: &[knots],
        closed: &[closed],
    })
}

fn assert_same(a: &TensorSpline, b: &TensorSpline, what: &str) {
    let params: Vec<f64> = (0..=200).map(|i| f64::from(i) / 200.0).collect();
    let (va, vb) = (a.evaluate(&params).unwrap(), b.evaluate(&params).unwrap());
    for (t, (x, y)) in params.iter().zip(va.iter().zip(&vb)) {
        assert!((x - y).abs() <= 1e-13, "{what}: at {t}, {y} instead of {x}");
    }
}

/// Refining a closed direction just below the top of its domain: the image
/// of the knot one period down rounded onto the seam in the unrolled
/// coordinates, the window was read one row off, and the curve changed
/// (for degree 0, the two pieces swapped).
#[test]
fn closed_refine_just_below_the_seam() {
    for (degree, n) in [(0usize, 2usize), (1, 3), (2, 4), (3, 5)] {
        let pts: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let s = curve(&pts, None, degree as i64, None, true).unwrap();
        for xs in [
            vec![0.9999999999999999],
            vec![0.5377126726176852, 0.9999999999999999],
            vec![1e-17],
            vec![0.999],
        ] {
            let r = s.refine(0, &xs).unwrap();
            assert_same(&s, &r, &format!("degree {degree}, refine at {xs:?}"));
        }
    }
}

/// The same far from the origin, and again on the result: its stored knot
/// below the domain had rounded onto the seam (-6976.000000000001 - 9344 is
/// -16320 in float64), and a second refinement took it for the seam.
#[test]
fn closed_refine_far_from_the_origin() {
    let k = [
        -16384.0, -16320.0, -11712.0, -7104.0, -7040.0, -6976.0, -2368.0,
    ];
    let s = curve(&[-4.0, -1.0, -1.5, -2.5], None, 1, Some(&k), true).unwrap();
    let a = s
        .refine(0, &[-6976.000000000001, -7325.464316777294])
        .unwrap();
    let b = a.refine(0, &[-16319.999999999998]).unwrap();
    let c = b.elevate_degree(0, 2).unwrap();
    let params: Vec<f64> = (0..=200)
        .map(|i| -16320.0 + 9344.0 * f64::from(i) / 200.0)
        .collect();
    let want = s.evaluate(&params).unwrap();
    for (what, r) in [
        ("refined", &a),
        ("refined twice", &b),
        ("then elevated", &c),
    ] {
        let got = r.evaluate(&params).unwrap();
        for (t, (x, y)) in params.iter().zip(want.iter().zip(&got)) {
            assert!((x - y).abs() <= 1e-12, "{what}: at {t}, {y} instead of {x}");
        }
    }
}

/// A closed degree elevation keeps the geometry (the unrolled copy it works
/// on is now a few periods long, not t + 1 times as many).
#[test]
fn closed_elevation_keeps_the_geometry() {
    for (degree, n) in [(1usize, 2usize), (2, 4), (3, 5)] {
        let pts: Vec<f64> = (0..n).map(|i| (i * i) as f64).collect();
        let s = curve(&pts, None, degree as i64, None, true).unwrap();
        for t in [1, 3, 8] {
            let r = s.elevate_degree(0, t).unwrap();
            assert_eq!(r.directions()[0].degree(), degree + t as usize);
            assert_same(&s, &r, &format!("degree {degree}, elevated by {t}"));
        }
    }
}

/// Weights and points whose products fall below the normal range lost the
/// points inside the homogeneous net (a curve of points all 1e-300
/// evaluated to 0): refused like an overflow.
#[test]
fn weight_times_point_underflow_is_refused() {
    let w = [
        7.682510243800448e26,
        7.682510243800448e26,
        1.54708239365999e-25,
        1.5469338422942578e293,
    ];
    let err = curve(&[1e-300; 4], Some(&w), 3, None, true).unwrap_err();
    assert!(
        err.to_string().contains("do not fit in float64 together"),
        "{err}"
    );
    // tiny points alone, or with weights that keep them normal, are fine
    let s = curve(&[1e-300; 4], Some(&[1.0, 2.0, 3.0, 4.0]), 3, None, false).unwrap();
    let v = s.evaluate(&[0.0, 0.3, 1.0]).unwrap();
    assert!(v.iter().all(|&x| (x - 1e-300).abs() <= 1e-313), "{v:?}");
    assert!(curve(&[5e-324, 1.0], Some(&[1.0, 1.0]), 1, None, false).is_ok());
}

/// A spline equals its clone even when a span is too short for the power
/// form (whose unused table held NaN, compared by the derived equality).
#[test]
fn a_spline_equals_its_clone() {
    let k = [
        0.0,
        2.22044603e-316,
        4.44089206e-316,
        6.6613381e-316,
        8.8817841e-316,
        2.2204460492503132e-33,
        3.991680619069439e292,
        3.991680619069439e292,
        3.991680619069439e292,
    ];
    let s = curve(
        &[3.0, -1.5607843137254902, 0.0, 0.0, 0.0],
        None,
        3,
        Some(&k),
        false,
    )
    .unwrap();
    assert!(s.clone() == s);
}
