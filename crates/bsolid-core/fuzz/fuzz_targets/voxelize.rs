//! The voxel occupancy test on small solids: a perturbed grid of control
//! points (some rational, some closed), with a pitch, tolerance, sub-cell
//! count, origin, start and shape that are usually sensible and sometimes
//! wild (zero, negative, NaN, infinite, huge, an index near `usize::MAX`).
//!
//! Never a panic; a refused request is an `Err`; an accepted one gives one
//! value per voxel, and a voxel whose centre lies in no sub-cell's box is
//! outside (none can be inside farther than the tolerance from the net).

#![no_main]

#[path = "common.rs"]
mod common;

use arbitrary::{Result, Unstructured};
use bsolid_core::voxel::Occupancy;
use bsolid_core::{SplineInput, TensorSpline};
use common::*;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    bsolid_core::limits::set_max_bytes(MAX_BYTES);
    let mut u = Unstructured::new(data);
    let _ = run(&mut u);
});

fn solid(u: &mut Unstructured) -> Result<Option<TensorSpline>> {
    let n: Vec<usize> = (0..3)
        .map(|_| u.int_in_range(2..=4))
        .collect::<Result<_>>()?;
    let amp = fraction(u)? * 0.6;
    let mut pts = Vec::with_capacity(n[0] * n[1] * n[2] * 3);
    for i in 0..n[0] {
        for j in 0..n[1] {
            for k in 0..n[2] {
                for (c, idx) in [i, j, k].into_iter().enumerate() {
                    let base = idx as f64 / (n[c] - 1) as f64;
                    pts.push(base + amp * (fraction(u)? - 0.5));
                }
            }
        }
    }
    let w: Option<Vec<f64>> = if u.ratio(1u8, 3)? {
        Some(
            (0..n[0] * n[1] * n[2])
                .map(|_| Ok(0.5 + 1.5 * fraction(u)?))
                .collect::<Result<_>>()?,
        )
    } else {
        None
    };
    let degree: Vec<Option<i64>> = (0..3)
        .map(|d| {
            Ok(Some(i64::from(
                u.int_in_range(1..=(n[d] as u8 - 1).min(3))?,
            )))
        })
        .collect::<Result<_>>()?;
    let closed: Vec<bool> = (0..3).map(|_| u.ratio(1u8, 8)).collect::<Result<_>>()?;
    let ws = n.clone();
    let shape = [n[0], n[1], n[2], 3];
    Ok(TensorSpline::new(SplineInput {
        ndir: 3,
        control_shape: &shape,
        control_points: &pts,
        weights: w.as_deref().map(|w| (&ws[..], w)),
        degree: &degree,
        knots: &[None, None, None],
        closed: &closed,
    })
    .ok())
}

fn run(u: &mut Unstructured) -> Result<()> {
    let Some(s) = solid(u)? else {
        return Ok(());
    };
    let wild = u.ratio(1u8, 8)?;
    let mut pitch = [0.0; 3];
    for h in &mut pitch {
        *h = if wild {
            number(u)?
        } else {
            1.4 / f64::from(u.int_in_range(1u8..=8)?)
        };
    }
    let tol = if u.ratio(1u8, 8)? {
        number(u)?
    } else {
        s.default_invert_tol()
    };
    let cells = usize::from(u.int_in_range(1u16..=512)?);
    show(&(pitch, tol, cells));
    let occ = match Occupancy::new(&s, pitch, tol, cells) {
        Ok(o) => o,
        Err(_) => return Ok(()),
    };
    let origin = if u.ratio(1u8, 16)? {
        [number(u)?, number(u)?, number(u)?]
    } else {
        [
            -0.2 + pitch[0] / 2.0,
            -0.2 + pitch[1] / 2.0,
            -0.2 + pitch[2] / 2.0,
        ]
    };
    let start = if u.ratio(1u8, 16)? {
        [usize::MAX - usize::from(u.int_in_range(0u8..=3)?), 0, 0]
    } else {
        [0, 0, 0]
    };
    let mut shape = [0usize; 3];
    for n in &mut shape {
        *n = usize::from(u.int_in_range(0u8..=6)?);
    }
    show(&(origin, start, shape));
    if let Ok((got, stats)) = occ.classify(origin, start, shape) {
        assert_eq!(got.len(), shape[0] * shape[1] * shape[2]);
        assert!(stats.inverted <= stats.tested);
        // far beyond the net (a box of the control points, grown by the
        // tolerance and then some): nothing is inside
        let cp = s.control_points();
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for p in cp.chunks_exact(3) {
            for c in 0..3 {
                lo[c] = lo[c].min(p[c]);
                hi[c] = hi[c].max(p[c]);
            }
        }
        let mut at = 0;
        for i in 0..shape[0] {
            for j in 0..shape[1] {
                for k in 0..shape[2] {
                    let x = [i, j, k].map(|q| q as f64);
                    let centre = [0, 1, 2].map(|c| origin[c] + (start[c] as f64 + x[c]) * pitch[c]);
                    let far = (0..3).any(|c| {
                        let m = 2.0 * tol.abs() + 1e-9 * (hi[c] - lo[c]).abs().max(1.0);
                        centre[c] < lo[c] - m || centre[c] > hi[c] + m
                    });
                    if far && centre.iter().all(|v| v.is_finite()) {
                        assert!(
                            !got[at],
                            "a centre far outside the net is inside: {centre:?}"
                        );
                    }
                    at += 1;
                }
            }
        }
    }
    Ok(())
}
