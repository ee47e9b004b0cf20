//! Analysis on any input: point inversion near collapsed faces (proptest over
//! the exact shapes), finite inversion results for any finite point, the
//! volume of degenerate solids, and analysis entry points that refuse bad
//! counts with an error instead of a panic (issue 10 items 1 and 7, issue 17
//! item 3; docs/accuracy.md, "Point inversion").

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::f64::consts::{PI, TAU};

use bsolid_core::shapes::{cylinder, make_box, sphere, torus};
use bsolid_core::{Error, SplineInput, TensorSpline};
use proptest::prelude::*;

/// The accepted distance, in units of eps times the point's largest
/// coordinate (at least 1).
const ULPS: f64 = 4.0;

fn shape(kind: usize) -> TensorSpline {
    match kind {
        0 => torus(2.0, 1.0, 0.0, TAU),
        1 => sphere(1.0, 0.0),
        2 => cylinder(2.0, 0.0, 2.0, TAU, 0.0),
        3 => torus(5.0, 0.3, 0.0, 0.75 * PI),
        _ => sphere(3.0, 0.4),
    }
    .unwrap()
}

fn assert_inverts(s: &TensorSpline, p: [f64; 3], what: &str) {
    let r = s.invert(&p, 1e-12).unwrap()[0];
    let scale = p.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    assert!(
        r.converged && r.distance <= ULPS * f64::EPSILON * scale,
        "{what}: {p:?} -> {r:?} ({:.3} ulps)",
        r.distance / (f64::EPSILON * scale)
    );
}

proptest! {
    /// Points of the exact shapes at parameters with `u` log-uniform down to
    /// 1e-14 (the collapsed face u = 0 of each, but the shell) and `v` near
    /// its ends (the ball's poles), elsewhere anywhere.
    #[test]
    fn points_near_collapsed_faces_invert_to_rounding(
        kind in 0usize..5,
        log_u in -14.0f64..0.0,
        log_v in -14.0f64..-1.0,
        v_end in any::<bool>(),
        w in 0.0f64..=1.0,
        u2 in 0.0f64..=1.0,
    ) {
        let s = shape(kind);
        let v = if v_end { 1.0 - 10f64.powf(log_v) } else { 10f64.powf(log_v) };
        for uvw in [[10f64.powf(log_u), u2, w], [u2, v, w], [10f64.powf(log_u), v, w]] {
            let p = s.evaluate(&uvw).unwrap();
            assert_inverts(&s, [p[0], p[1], p[2]], &format!("shape {kind} at {uvw:?}"));
        }
    }

    /// Near a torus's centre circle, placed by the closed form.
    #[test]
    fn points_near_the_centre_circle_of_a_torus(log_d in -14.0f64..-3.0, a in 0.0f64..TAU, b in 0.0f64..TAU) {
        let s = shape(0);
        let (d, rho) = (10f64.powf(log_d), 2.0 + 10f64.powf(log_d) * a.cos());
        assert_inverts(&s, [rho * b.cos(), rho * b.sin(), d * a.sin()], "torus");
    }
}

#[test]
fn inversion_results_are_finite_for_any_finite_point() {
    let big = f64::MAX;
    let solids = [
        shape(0),
        make_box([0.0; 3], [1.0; 3]).unwrap(),
        make_box([-1e300; 3], [1e300; 3]).unwrap(),
    ];
    for s in &solids {
        for p in [
            [big, big, big],
            [-big, big, -big],
            [1e200, 0.0, 0.0],
            [5e-324, 0.0, -5e-324],
            [0.0; 3],
        ] {
            let r = s.invert(&p, 1e-12).unwrap()[0];
            assert!(
                r.distance.is_finite() && r.params.iter().all(|x| x.is_finite()),
                "{p:?}: {r:?}"
            );
            for (d, (lo, hi)) in s.directions().iter().map(|d| d.domain()).enumerate() {
                assert!(lo <= r.params[d] && r.params[d] <= hi, "{p:?}: {r:?}");
            }
        }
    }
}

#[test]
fn invert_refuses_a_ragged_point_array() {
    let e = shape(0).invert(&[1.0, 2.0], 1e-12).unwrap_err();
    assert_eq!(
        e.to_string(),
        "points must have 3 values per point, got 2 values"
    );
}

/// All control points on the plane z = 0: a valid spline of volume 0.
fn planar(rational: bool) -> TensorSpline {
    let mut pts = Vec::new();
    for i in 0..3 {
        for j in 0..4 {
            for k in 0..3 {
                pts.extend([
                    i as f64 + 0.1 * (j * k) as f64,
                    j as f64 - 0.2 * i as f64,
                    0.0,
                ]);
            }
        }
    }
    let w: Vec<f64> = (0..36).map(|i| 1.0 + 0.1 * (i % 5) as f64).collect();
    let shape = [3usize, 4, 3];
    TensorSpline::new(SplineInput {
        ndir: 3,
        control_shape: &[3, 4, 3, 3],
        control_points: &pts,
        weights: rational.then_some((&shape[..], &w[..])),
        degree: &[Some(2), Some(2), Some(1)],
        knots: &[None, None, None],
        closed: &[false; 3],
    })
    .unwrap()
}

#[test]
fn a_planar_solid_has_volume_zero() {
    for rational in [false, true] {
        let (v, c) = planar(rational).volume_centroid().unwrap();
        assert_eq!(v, 0.0);
        assert!(c.iter().all(|x| x.is_finite()) && c[2] == 0.0, "{c:?}");
    }
}

#[test]
fn counts_are_refused_not_repaired_and_never_panic() {
    let s = shape(0);
    let e = s.quadrature([0, 1, 1]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "points_per_span (u-direction) must be at least 1, got 0"
    );
    assert!(matches!(
        s.quadrature([usize::MAX, 1, 1]),
        Err(Error::TooLarge { .. })
    ));
    assert!(matches!(
        s.quadrature([usize::MAX; 3]),
        Err(Error::TooLarge { .. })
    ));
    assert_eq!(
        s.cell_jacobians(0).unwrap_err().to_string(),
        "samples must be at least 1, got 0"
    );
    for k in [usize::MAX, usize::MAX - 2, 1 << 40] {
        assert!(matches!(s.cell_jacobians(k), Err(Error::TooLarge { .. })));
    }
    assert!(matches!(
        s.jacobian_determinant_grid([&[0.5; 1 << 12], &[0.5; 1 << 12], &[0.5; 1 << 12]]),
        Err(Error::TooLarge { .. })
    ));
    // one sample per direction is one sample, not silently two
    let cells = s.cell_jacobians(1).unwrap();
    assert_eq!(cells.len(), 16);
}
