//! A valid small spline, then a chain of arbitrary operations on it:
//! refine, insert_knot, elevate_degree, split, clamped, reverse, restrict,
//! with arguments in and out of range.
//!
//! Never a panic; every result an `Err` or a spline with finite control
//! points and a valid knot vector; the operations that keep the geometry
//! (refine, insert_knot, elevate_degree, clamped, split, restrict) keep it
//! at a few parameters within `RTOL` of the control points' size (times the
//! weights' spread, which bounds how far a rounding error of the homogeneous
//! net can move a point).

#![no_main]

#[path = "common.rs"]
mod common;

use arbitrary::{Result, Unstructured};
use bsolid_core::TensorSpline;
use common::*;
use libfuzzer_sys::fuzz_target;

/// A chain stops when the control net grows past this many values.
const MAX_VALUES: usize = 2000;

fuzz_target!(|data: &[u8]| {
    bsolid_core::limits::set_max_bytes(MAX_BYTES);
    let mut u = Unstructured::new(data);
    let Ok(input) = Input::tame(&mut u) else {
        return;
    };
    show(&input);
    let Ok(s) = input.build() else {
        return;
    };
    check_spline(&s);
    let _ = chain(s, &mut u);
});

#[derive(Debug)]
enum Op {
    Refine(i64, Vec<f64>),
    InsertKnot(i64, f64, i64),
    ElevateDegree(i64, i64),
    Split(i64, f64, bool),
    Clamped,
    Reverse(i64),
    Restrict(Vec<Option<(f64, f64)>>),
}

/// A direction: usually a real one, sometimes not.
fn direction(u: &mut Unstructured, ndir: usize) -> Result<i64> {
    if u.ratio(1u8, 16)? {
        return Ok(*u.choose(&[-1, ndir as i64, 3, i64::MAX, i64::MIN])?);
    }
    Ok(u.int_in_range(0..=ndir as i64 - 1)?)
}

/// A count: usually small, sometimes negative or too large. Large valid
/// elevations (up to the 32 allowed) stay out: raising a degree by 32 takes
/// a second or more (the cost of the blossom algorithm, not a fault), which
/// would slow every run to a crawl.
fn times(u: &mut Unstructured) -> Result<i64> {
    if u.ratio(1u8, 16)? {
        return Ok(*u.choose(&[-1, 33, 65, 1000, i64::MAX, i64::MIN])?);
    }
    Ok(i64::from(u.int_in_range(0u8..=3)?))
}

/// The domain of direction `d`, or the unit interval for a bad direction.
fn domain(s: &TensorSpline, d: i64) -> (f64, f64) {
    usize::try_from(d)
        .ok()
        .and_then(|d| s.directions().get(d))
        .map_or((0.0, 1.0), |dir| dir.domain())
}

fn op(u: &mut Unstructured, s: &TensorSpline) -> Result<Op> {
    let nd = s.ndir();
    let wild = u.ratio(1u8, 16)?;
    Ok(match u.int_in_range(0u8..=6)? {
        0 => {
            let d = direction(u, nd)?;
            let count = u.int_in_range(0..=6)?;
            let mut v = Vec::with_capacity(count);
            for _ in 0..count {
                v.push(param(u, domain(s, d), wild)?);
            }
            Op::Refine(d, v)
        }
        1 => {
            let d = direction(u, nd)?;
            Op::InsertKnot(d, param(u, domain(s, d), wild)?, times(u)?)
        }
        2 => Op::ElevateDegree(direction(u, nd)?, times(u)?),
        3 => {
            let d = direction(u, nd)?;
            Op::Split(d, param(u, domain(s, d), wild)?, u.arbitrary()?)
        }
        4 => Op::Clamped,
        5 => Op::Reverse(direction(u, nd)?),
        _ => {
            let count = if u.ratio(1u8, 32)? { nd + 1 } else { nd };
            let mut b = Vec::with_capacity(count);
            for d in 0..count {
                b.push(if u.arbitrary()? {
                    let dom = domain(s, d as i64);
                    let (x, y) = (param(u, dom, wild)?, param(u, dom, wild)?);
                    Some(if u.ratio(1u8, 8)? {
                        (y, x)
                    } else {
                        (x.min(y), x.max(y))
                    })
                } else {
                    None
                });
            }
            Op::Restrict(b)
        }
    })
}

/// Asserts that `b` traces `a` over `b`'s domain (which lies inside `a`'s).
fn same_geometry(
    what: &Op,
    a: &TensorSpline,
    b: &TensorSpline,
    u: &mut Unstructured,
) -> Result<()> {
    assert_eq!(
        (a.ndir(), a.dim()),
        (b.ndir(), b.dim()),
        "{what:?}: ndir or dim changed"
    );
    for (da, db) in a.directions().iter().zip(b.directions()) {
        let ((alo, ahi), (blo, bhi)) = (da.domain(), db.domain());
        assert!(
            alo <= blo && bhi <= ahi,
            "{what:?}: domain ({blo}, {bhi}) leaves ({alo}, {ahi})"
        );
    }
    let mut params = rows(u, b, 4)?;
    // a piecewise-constant direction jumps at its knots, and a part that
    // ends at one takes the value from the left there, the whole from the
    // right: compare at the part's start instead
    for (d, (da, db)) in a.directions().iter().zip(b.directions()).enumerate() {
        let ((_, ahi), (blo, bhi)) = (da.domain(), db.domain());
        if db.degree() == 0 && bhi < ahi {
            for t in params.iter_mut().skip(d).step_by(a.ndir()) {
                if *t == bhi {
                    *t = blo;
                }
            }
        }
    }
    let (va, vb) = match (a.evaluate(&params), b.evaluate(&params)) {
        (Ok(va), Ok(vb)) => (va, vb),
        (ra, rb) => panic!("{what:?}: evaluation failed at {params:?}: {ra:?} and {rb:?}"),
    };
    let tol = RTOL * scale(a) * weight_ratio(a);
    same_values(&format!("{what:?} at {params:?}"), &va, &vb, tol);
    Ok(())
}

fn same_domain(what: &Op, a: &TensorSpline, b: &TensorSpline) {
    for (da, db) in a.directions().iter().zip(b.directions()) {
        assert_eq!(da.domain(), db.domain(), "{what:?}: the domain changed");
    }
}

fn chain(mut s: TensorSpline, u: &mut Unstructured) -> Result<()> {
    for _ in 0..u.int_in_range(1..=4)? {
        let o = op(u, &s)?;
        show(&o);
        let next = match &o {
            Op::Refine(d, v) => s.refine(*d, v),
            Op::InsertKnot(d, x, t) => s.insert_knot(*d, *x, *t),
            Op::ElevateDegree(d, t) => s.elevate_degree(*d, *t),
            Op::Clamped => s.clamped(),
            Op::Reverse(d) => s.reverse(*d),
            Op::Restrict(b) => s.restrict(b),
            Op::Split(d, x, right) => match s.split(*d, *x) {
                Ok((a, b)) => {
                    check_spline(&a);
                    check_spline(&b);
                    same_geometry(&o, &s, &a, u)?;
                    same_geometry(&o, &s, &b, u)?;
                    Ok(if *right { b } else { a })
                }
                Err(e) => Err(e),
            },
        };
        let Ok(next) = next else { continue };
        check_spline(&next);
        match &o {
            Op::Refine(..) | Op::InsertKnot(..) | Op::ElevateDegree(..) | Op::Clamped => {
                same_domain(&o, &s, &next);
                same_geometry(&o, &s, &next, u)?;
            }
            Op::Restrict(..) => same_geometry(&o, &s, &next, u)?,
            Op::Reverse(..) => same_domain(&o, &s, &next),
            Op::Split(..) => {}
        }
        if next.control_points().len() > MAX_VALUES {
            break;
        }
        s = next;
    }
    Ok(())
}
