//! Quick timing of the scattered kernel (not a benchmark; see benches/).
#![allow(clippy::unwrap_used, missing_docs)]

use bsolid_core::{SplineInput, TensorSpline};
use std::time::Instant;

fn curve(n: usize, degree: i64) -> TensorSpline {
    let pts: Vec<f64> = (0..n * 3).map(|i| (i as f64 * 0.37).sin()).collect();
    TensorSpline::new(SplineInput {
        ndir: 1,
        control_shape: &[n, 3],
        control_points: &pts,
        weights: None,
        degree: &[Some(degree)],
        knots: &[None],
        closed: &[false],
    })
    .unwrap()
}

fn main() {
    let m = 1_000_000;
    let t: Vec<f64> = (0..m)
        .map(|i| (i as f64 * 0.618_033_988_75) % 1.0)
        .collect();
    for (n, p) in [(1, 0), (2, 1), (4, 3), (20, 3)] {
        let c = curve(n, p);
        let a = Instant::now();
        let out = c.evaluate(&t).unwrap();
        let e1 = a.elapsed();
        let a = Instant::now();
        let d = c.derivative(&t, &[0]).unwrap();
        println!(
            "n={n} p={p}: evaluate {:?}, derivative(0) {:?} ({})",
            e1,
            a.elapsed(),
            out[4] + d[4]
        );
    }
}
