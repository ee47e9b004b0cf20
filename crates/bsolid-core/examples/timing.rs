#![allow(clippy::unwrap_used, missing_docs)]
//! Quick timing of the scattered kernel (not a benchmark; see benches/).
use bsolid_core::{SplineInput, TensorSpline};
use std::time::Instant;

fn solid(n: usize, degree: i64) -> TensorSpline {
    let pts: Vec<f64> = (0..n * n * n * 3)
        .map(|i| (i as f64 * 0.37).sin())
        .collect();
    TensorSpline::new(SplineInput {
        ndir: 3,
        control_shape: &[n, n, n, 3],
        control_points: &pts,
        weights: None,
        degree: &[Some(degree); 3],
        knots: &[None, None, None],
        closed: &[false; 3],
    })
    .unwrap()
}

fn main() {
    let m = 1_000_000;
    let t: Vec<f64> = (0..3 * m)
        .map(|i| (i as f64 * 0.618_033_988_75) % 1.0)
        .collect();
    let only: Option<usize> = std::env::var("CASE").ok().and_then(|s| s.parse().ok());
    for (ci, (n, p)) in [(1, 0), (2, 1), (20, 1), (20, 3)].into_iter().enumerate() {
        if only.is_some_and(|o| o != ci) {
            continue;
        }
        let c = solid(n, p);
        for _ in 0..2 {
            let a = Instant::now();
            let out = c.evaluate(&t).unwrap();
            println!("n={n} p={p}: evaluate {:?} ({})", a.elapsed(), out[4]);
        }
    }
}
