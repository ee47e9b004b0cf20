#![allow(clippy::unwrap_used, missing_docs)]
//! Quick timing of the grid kernel (not a benchmark; see benches/).
use bsolid_core::{SplineInput, TensorSpline};
use std::time::Instant;

fn solid(n: usize, degree: i64, rational: bool) -> TensorSpline {
    let pts: Vec<f64> = (0..n * n * n * 3)
        .map(|i| (i as f64 * 0.37).sin())
        .collect();
    let w: Vec<f64> = (0..n * n * n)
        .map(|i| 1.25 + 0.75 * (i as f64 * 0.91).sin())
        .collect();
    let ws = [n, n, n];
    TensorSpline::new(SplineInput {
        ndir: 3,
        control_shape: &[n, n, n, 3],
        control_points: &pts,
        weights: if rational {
            Some((&ws[..], &w[..]))
        } else {
            None
        },
        degree: &[Some(degree); 3],
        knots: &[None, None, None],
        closed: &[false; 3],
    })
    .unwrap()
}

fn main() {
    let m = 100;
    let g: Vec<f64> = (0..m).map(|i| i as f64 / (m - 1) as f64).collect();
    let reps = std::env::var("REPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20);
    for (n, p, rat) in [(20, 3, true), (5, 2, false)] {
        let c = solid(n, p, rat);
        let mut best = f64::MAX;
        let mut ts = vec![];
        let mut out = vec![0.0; m * m * m * 3];
        for _ in 0..reps {
            let a = Instant::now();
            c.evaluate_grid_into(&[&g, &g, &g], None, &mut out).unwrap();
            let e = a.elapsed().as_secs_f64() * 1e3;
            ts.push(e);
            best = best.min(e);
            std::hint::black_box(&out);
        }
        ts.sort_by(|a, b| a.partial_cmp(b).unwrap());
        println!(
            "n={n} p={p} rational={rat}: grid median {:.2} ms best {best:.2} ms",
            ts[ts.len() / 2]
        );
    }
    let mut ts = vec![];
    for _ in 0..reps {
        let a = Instant::now();
        let mut v = vec![0.0f64; 3_000_000];
        for (i, x) in v.iter_mut().enumerate() {
            *x = i as f64;
        }
        std::hint::black_box(&v);
        ts.push(a.elapsed().as_secs_f64() * 1e3);
    }
    ts.sort_by(|a, b| a.partial_cmp(b).unwrap());
    println!("fresh vec write 24MB: median {:.2} ms", ts[ts.len() / 2]);
}
