//! Quick timing of the scattered kernel (not a benchmark; see benches/).
use bsolid_core::{SplineInput, TensorSpline};
use std::time::Instant;

fn main() {
    let n = 20;
    let pts: Vec<f64> = (0..n * 3).map(|i| (i as f64 * 0.37).sin()).collect();
    let c = TensorSpline::new(SplineInput {
        ndir: 1, control_shape: &[n, 3], control_points: &pts, weights: None,
        degree: &[None], knots: &[None], closed: &[false],
    }).unwrap();
    let m = 1_000_000;
    let t: Vec<f64> = (0..m).map(|i| (i as f64 * 0.618_033_988_75) % 1.0).collect();
    for _ in 0..3 {
        let a = Instant::now();
        let out = c.evaluate(&t).unwrap();
        let e1 = a.elapsed();
        let a = Instant::now();
        let g = c.evaluate_grid(&[&t], None).unwrap();
        println!("curve evaluate: {:?} grid {:?} ({:?} {:?})", e1, a.elapsed(), &out[3..6], &g[3..6]);
    }
}
