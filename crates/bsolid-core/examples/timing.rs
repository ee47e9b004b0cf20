#![allow(clippy::unwrap_used, missing_docs)]
//! Quick timing of the scattered kernel (not a benchmark; see benches/ and
//! benchmarks/run.py): median and best of `REPS` runs of `evaluate_into` a
//! preallocated buffer, 1e6 points. `CASE=k` runs only case k.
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
    let m = 1_000_000;
    let same = std::env::var("SAME").is_ok();
    let t: Vec<f64> = (0..3 * m)
        .map(|i| {
            if same {
                0.3 + 0.1 * (i % 3) as f64
            } else {
                (i as f64 * 0.618_033_988_75) % 1.0
            }
        })
        .collect();
    let only: Option<usize> = std::env::var("CASE").ok().and_then(|s| s.parse().ok());
    let reps: usize = std::env::var("REPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(11);
    let mut out = vec![0.0; 3 * m];
    let cases = [
        (1, 0, false),
        (2, 1, false),
        (20, 1, false),
        (20, 3, false),
        (20, 3, true),
        (20, 2, true),
    ];
    for (ci, (n, p, rat)) in cases.into_iter().enumerate() {
        if only.is_some_and(|o| o != ci) {
            continue;
        }
        let c = solid(n, p, rat);
        let mut ts: Vec<f64> = (0..reps)
            .map(|_| {
                let a = Instant::now();
                c.evaluate_into(&t, &mut out).unwrap();
                a.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        ts.sort_by(|a, b| a.partial_cmp(b).unwrap());
        println!(
            "case {ci} n={n} p={p} rational={rat}: median {:.1} ms, best {:.1} ms ({})",
            ts[reps / 2],
            ts[0],
            out[4]
        );
    }
}
