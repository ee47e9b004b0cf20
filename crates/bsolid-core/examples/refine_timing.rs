#![allow(clippy::unwrap_used, missing_docs)]
//! Quick timing of refinement (not a benchmark).
use bsolid_core::{SplineInput, TensorSpline};
use std::time::Instant;

fn main() {
    let n = 20;
    let pts: Vec<f64> = (0..n * n * n * 3)
        .map(|i| (i as f64 * 0.37).sin())
        .collect();
    let w: Vec<f64> = (0..n * n * n)
        .map(|i| 1.0 + 0.5 * (i as f64 * 0.11).sin())
        .collect();
    let s = TensorSpline::new(SplineInput {
        ndir: 3,
        control_shape: &[n, n, n, 3],
        control_points: &pts,
        weights: Some((&[n, n, n], &w)),
        degree: &[Some(3); 3],
        knots: &[None, None, None],
        closed: &[false; 3],
    })
    .unwrap();
    let new: Vec<f64> = (0..10).map(|i| 0.05 + 0.09 * i as f64).collect();
    let reps: usize = std::env::var("REPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3);
    for _ in 0..reps {
        let a = Instant::now();
        let mut r = s.clone();
        for d in 0..3 {
            r = r.refine(d, &new).unwrap();
        }
        let t = a.elapsed();
        let a = Instant::now();
        let c = s.clone();
        let tc = a.elapsed();
        println!(
            "refine 3 directions: {t:?} (clone {tc:?}) {}",
            r.control_points().len() + c.control_points().len()
        );
    }
}
