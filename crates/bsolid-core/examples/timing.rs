#![allow(clippy::unwrap_used, missing_docs)]
//! Quick timings of the kernels while working on them (not a benchmark: see
//! `benches/` and `benchmarks/run.py`). Median and best of `REPS` runs into
//! a preallocated buffer.
//!
//! `WHAT=points|grid|refine` runs one part (default: all); `CASE=k` one solid
//! of the points part; `SAME=1` evaluates one point 1e6 times (cache-resident)
//! instead of spread points.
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
        weights: rational.then_some((&ws[..], &w[..])),
        degree: &[Some(degree); 3],
        knots: &[None, None, None],
        closed: &[false; 3],
    })
    .unwrap()
}

fn env<T: std::str::FromStr>(key: &str) -> Option<T> {
    std::env::var(key).ok().and_then(|s| s.parse().ok())
}

/// Median and best of `reps` runs of `f`, in ms.
fn time(reps: usize, mut f: impl FnMut()) -> (f64, f64) {
    let mut ts: Vec<f64> = (0..reps)
        .map(|_| {
            let a = Instant::now();
            f();
            a.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    ts.sort_by(f64::total_cmp);
    (ts[reps / 2], ts[0])
}

fn main() {
    let what: String = env("WHAT").unwrap_or_else(|| "all".into());
    let reps: usize = env("REPS").unwrap_or(11);
    let part = |p: &str| what == "all" || what == p;
    if part("points") {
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
        let only: Option<usize> = env("CASE");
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
            let (med, best) = time(reps, || c.evaluate_into(&t, &mut out).unwrap());
            println!("points case {ci} n={n} p={p} rational={rat}: 1e6 points median {med:.1} ms, best {best:.1} ms");
        }
    }
    if part("grid") {
        let m = 100;
        let g: Vec<f64> = (0..m).map(|i| i as f64 / (m - 1) as f64).collect();
        let mut out = vec![0.0; m * m * m * 3];
        for (n, p, rat) in [(20, 3, true), (5, 2, false)] {
            let c = solid(n, p, rat);
            let (med, best) = time(reps, || {
                c.evaluate_grid_into(&[&g, &g, &g], None, &mut out).unwrap()
            });
            println!(
                "grid n={n} p={p} rational={rat}: 100^3 median {med:.2} ms, best {best:.2} ms"
            );
        }
    }
    if part("refine") {
        let s = solid(20, 3, true);
        let new: Vec<f64> = (0..10).map(|i| 0.05 + 0.09 * i as f64).collect();
        let (med, best) = time(reps, || {
            let mut r = s.clone();
            for d in 0..3 {
                r = r.refine(d, &new).unwrap();
            }
            std::hint::black_box(r.control_points().len());
        });
        println!("refine 10 knots per direction of 20^3 cubic NURBS: median {med:.3} ms, best {best:.3} ms");
    }
}
