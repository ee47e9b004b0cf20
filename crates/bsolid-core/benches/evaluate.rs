//! Criterion benchmarks of the evaluator: scattered points and a tensor grid
//! on a 20 x 20 x 20 cubic NURBS solid (seeded random net, non-uniform knots,
//! weights in [0.5, 2]), which the power-form kernels serve; the same on
//! solids of degree 5 (the stack-array recurrence) and 10 (the heap
//! recurrence), a second derivative and a polynomial cubic surface; and the
//! stack-array kernels against the heap kernels on degrees 5 and 8.
//! Throughput is reported in points per second.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use bsolid_core::tensor::Strategy;
use bsolid_core::{SplineInput, TensorSpline};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::hint::black_box;

/// SplitMix64: a small seeded generator, so the bench needs no extra crate.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn nurbs_solid(n: usize, p: usize, rng: &mut Rng) -> TensorSpline {
    spline(3, n, p, 3, true, rng)
}

/// `ndir` directions of `n` control points and degree `p` in R^dim.
fn spline(
    ndir: usize,
    n: usize,
    p: usize,
    dim: usize,
    rational: bool,
    rng: &mut Rng,
) -> TensorSpline {
    let count = n.pow(ndir as u32);
    let points: Vec<f64> = (0..count * dim).map(|_| rng.next() * 2.0 - 1.0).collect();
    let weights: Vec<f64> = (0..count).map(|_| 0.5 + 1.5 * rng.next()).collect();
    // non-uniform clamped knots: sorted random interior knots
    let knots: Vec<Vec<f64>> = (0..ndir)
        .map(|_| {
            let mut inner: Vec<f64> = (0..n - p - 1).map(|_| 0.05 + 0.9 * rng.next()).collect();
            inner.sort_by(f64::total_cmp);
            let mut k = vec![0.0; p + 1];
            k.extend(inner);
            k.extend(vec![1.0; p + 1]);
            k
        })
        .collect();
    let kr: Vec<Option<&[f64]>> = knots.iter().map(|k| Some(k.as_slice())).collect();
    let deg = Some(p as i64);
    let mut shape = vec![n; ndir];
    shape.push(dim);
    TensorSpline::new(SplineInput {
        ndir,
        control_shape: &shape,
        control_points: &points,
        weights: rational.then_some((&shape[..ndir], &weights[..])),
        degree: &vec![deg; ndir],
        knots: &kr,
        closed: &vec![false; ndir],
    })
    .expect("valid spline")
}

fn bench(c: &mut Criterion) {
    let mut rng = Rng(20261213);
    let solid = nurbs_solid(20, 3, &mut rng);
    let mut group = c.benchmark_group("nurbs-20x20x20-cubic");
    group.sample_size(10);
    for &n in &[100_000usize, 1_000_000] {
        let params: Vec<f64> = (0..n * 3).map(|_| rng.next()).collect();
        group.throughput(Throughput::Elements(n as u64));
        group.bench_with_input(BenchmarkId::new("scattered", n), &params, |b, p| {
            b.iter(|| black_box(solid.evaluate(p).expect("in domain")))
        });
        if n == 100_000 {
            group.bench_with_input(BenchmarkId::new("jacobian", n), &params, |b, p| {
                b.iter(|| black_box(solid.jacobian(p).expect("in domain")))
            });
        }
    }
    let g: Vec<f64> = (0..100).map(|i| f64::from(i) / 99.0).collect();
    group.throughput(Throughput::Elements(1_000_000));
    group.bench_function("grid-100^3", |b| {
        b.iter(|| black_box(solid.evaluate_grid(&[&g, &g, &g], None).expect("in domain")))
    });
    group.finish();

    for (p, n) in [(5usize, 100_000usize), (10, 10_000)] {
        let solid = spline(3, 12, p, 3, true, &mut rng);
        let params: Vec<f64> = (0..n * 3).map(|_| rng.next()).collect();
        let mut group = c.benchmark_group(format!("nurbs-12x12x12-degree-{p}"));
        group.sample_size(10);
        group.throughput(Throughput::Elements(n as u64));
        group.bench_with_input(BenchmarkId::new("scattered", n), &params, |b, p| {
            b.iter(|| black_box(solid.evaluate(p).expect("in domain")))
        });
        group.bench_with_input(BenchmarkId::new("jacobian", n), &params, |b, p| {
            b.iter(|| black_box(solid.jacobian(p).expect("in domain")))
        });
        group.bench_with_input(BenchmarkId::new("d2u-dw", n), &params, |b, p| {
            b.iter(|| black_box(solid.derivative(p, &[2, 0, 1]).expect("in domain")))
        });
        group.finish();
    }

    // what the stack-array kernels gain over the heap kernels they replace
    for (p, n) in [(5usize, 100_000usize), (8, 20_000)] {
        let solid = spline(3, 12, p, 3, true, &mut rng);
        let params: Vec<f64> = (0..n * 3).map(|_| rng.next()).collect();
        let mut group = c.benchmark_group(format!("stack-or-heap-degree-{p}"));
        group.sample_size(10);
        group.throughput(Throughput::Elements(n as u64));
        for k in [Strategy::StackRecurrence, Strategy::HeapRecurrence] {
            group.bench_with_input(
                BenchmarkId::new(format!("{k:?}-values"), n),
                &params,
                |b, p| b.iter(|| black_box(solid.evaluate_with(k, p).expect("in domain"))),
            );
            group.bench_with_input(
                BenchmarkId::new(format!("{k:?}-jacobian"), n),
                &params,
                |b, p| b.iter(|| black_box(solid.jacobian_with(k, p).expect("in domain"))),
            );
        }
        group.finish();
    }

    let surface = spline(2, 30, 3, 3, false, &mut rng);
    let n = 1_000_000usize;
    let params: Vec<f64> = (0..n * 2).map(|_| rng.next()).collect();
    let mut group = c.benchmark_group("bspline-surface-30x30-cubic");
    group.sample_size(10);
    group.throughput(Throughput::Elements(n as u64));
    group.bench_with_input(BenchmarkId::new("scattered", n), &params, |b, p| {
        b.iter(|| black_box(surface.evaluate(p).expect("in domain")))
    });
    group.bench_with_input(BenchmarkId::new("jacobian", n), &params, |b, p| {
        b.iter(|| black_box(surface.jacobian(p).expect("in domain")))
    });
    group.bench_with_input(BenchmarkId::new("d2u-dv", n), &params, |b, p| {
        b.iter(|| black_box(surface.derivative(p, &[2, 1]).expect("in domain")))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
