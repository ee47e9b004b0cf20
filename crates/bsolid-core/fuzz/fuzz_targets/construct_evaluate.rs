//! Arbitrary input to `TensorSpline::new`, then, when it is accepted,
//! evaluation, derivatives, Jacobians and grids at arbitrary parameters.
//!
//! Never a panic; a refused input is an `Err`; an accepted one gives finite
//! values, inside the control points' bounding box (partition of unity and
//! non-negative weights), and the grid agrees with the scattered points.

#![no_main]

#[path = "common.rs"]
mod common;

use arbitrary::{Result, Unstructured};
use bsolid_core::TensorSpline;
use common::*;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    bsolid_core::limits::set_max_bytes(MAX_BYTES);
    let mut u = Unstructured::new(data);
    let Ok(input) = Input::wild(&mut u) else {
        return;
    };
    show(&input);
    let Ok(s) = input.build() else {
        return;
    };
    check_spline(&s);
    let _ = exercise(&s, &mut u);
});

/// Derivative orders: usually small, sometimes negative, above the cap or of
/// the wrong count.
fn orders(u: &mut Unstructured, ndir: usize) -> Result<Vec<i64>> {
    let count = if u.ratio(1u8, 32)? { ndir + 1 } else { ndir };
    (0..count)
        .map(|_| {
            Ok(match u.int_in_range(0u8..=15)? {
                0 => *u.choose(&[-1, 33, 32, 65, i64::MAX, i64::MIN])?,
                _ => i64::from(u.int_in_range(0u8..=4)?),
            })
        })
        .collect()
}

fn all_finite(what: &str, v: &[f64]) {
    assert!(
        v.iter().all(|x| x.is_finite()),
        "{what} returned a value that is not finite: {v:?}"
    );
}

fn exercise(s: &TensorSpline, u: &mut Unstructured) -> Result<()> {
    let (nd, dim) = (s.ndir(), s.dim());
    let tol = RTOL * scale(s);
    // the bounding box of the control points, per coordinate
    let mut bbox = vec![(f64::INFINITY, f64::NEG_INFINITY); dim];
    for p in s.control_points().chunks_exact(dim) {
        for (b, &x) in bbox.iter_mut().zip(p) {
            *b = (b.0.min(x), b.1.max(x));
        }
    }

    // scattered points, in and out of the domain
    let npts = u.int_in_range(0..=8)?;
    let mut params = Vec::new();
    for _ in 0..npts {
        for d in s.directions() {
            params.push(param(u, d.domain(), true)?);
        }
    }
    if u.ratio(1u8, 32)? {
        params.push(0.5);
    }
    if let Ok(v) = s.evaluate(&params) {
        assert_eq!(v.len(), params.len() / nd * dim);
        all_finite("evaluate", &v);
        for p in v.chunks_exact(dim) {
            for (&x, &(lo, hi)) in p.iter().zip(&bbox) {
                assert!(
                    lo - tol <= x && x <= hi + tol,
                    "evaluate gave {x}, outside the control points' range [{lo}, {hi}]"
                );
            }
        }
        if let Ok(d0) = s.derivative(&params, &vec![0; nd]) {
            same_values("derivative of order 0 against evaluate", &v, &d0, tol);
        }
    }
    let deriv = orders(u, nd)?;
    if let Ok(v) = s.derivative(&params, &deriv) {
        assert_eq!(v.len(), params.len() / nd * dim);
        all_finite("derivative", &v);
    }
    if let Ok(v) = s.jacobian(&params) {
        assert_eq!(v.len(), params.len() / nd * dim * nd);
        all_finite("jacobian", &v);
    }

    // a grid, sometimes with the wrong number of axes or a derivative
    let naxes = if u.ratio(1u8, 32)? { nd + 1 } else { nd };
    let mut grids: Vec<Vec<f64>> = Vec::new();
    for k in 0..naxes {
        let dom = s.directions().get(k).map_or((0.0, 1.0), |d| d.domain());
        let len = u.int_in_range(0..=4)?;
        let mut g = Vec::with_capacity(len);
        for _ in 0..len {
            let wild = u.ratio(1u8, 8)?;
            g.push(param(u, dom, wild)?);
        }
        grids.push(g);
    }
    let refs: Vec<&[f64]> = grids.iter().map(Vec::as_slice).collect();
    let gderiv = if u.arbitrary()? {
        Some(orders(u, nd)?)
    } else {
        None
    };
    if let Ok(v) = s.evaluate_grid(&refs, gderiv.as_deref()) {
        let count: usize = refs.iter().map(|g| g.len()).product();
        assert_eq!(v.len(), count * dim);
        all_finite("evaluate_grid", &v);
        if gderiv.is_none() {
            // the same points, one by one
            let mut pts = Vec::new();
            let [g0, g1, g2] = [0, 1, 2].map(|k| refs.get(k).copied().unwrap_or(&[0.0][..]));
            for &a in g0 {
                for &b in g1 {
                    for &c in g2 {
                        pts.extend_from_slice(&[a, b, c][..nd]);
                    }
                }
            }
            if let Ok(w) = s.evaluate(&pts) {
                same_values("evaluate_grid against evaluate", &w, &v, tol);
            }
        }
    }
    Ok(())
}
