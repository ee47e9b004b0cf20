//! What both fuzz targets share: small splines built from arbitrary bytes,
//! numbers that include the awkward ones, parameters in and out of a domain,
//! and the checks every result must pass.
//!
//! Sizes stay small (at most `MAX_N` control points per direction, `MAX_DIM`
//! coordinates, a few points per call) so that one execution takes
//! microseconds and a 20-second run tries hundreds of thousands of inputs.

#![allow(dead_code)] // each target uses its own part

use arbitrary::{Result, Unstructured};
use bsolid_core::{SplineInput, TensorSpline};

/// Most control points per direction.
pub const MAX_N: usize = 6;
/// Most coordinates per control point.
pub const MAX_DIM: usize = 4;
/// The core's byte limit while fuzzing: a request above it must be refused
/// with an error, never allocated (and it stays far below -rss_limit_mb).
pub const MAX_BYTES: usize = 64 << 20;
/// The relative tolerance of "the geometry is unchanged".
pub const RTOL: f64 = 1e-9;

const SPECIAL: [f64; 16] = [
    0.0,
    -0.0,
    1.0,
    -1.0,
    0.5,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::MIN_POSITIVE,
    5e-324,
    f64::MAX,
    f64::MIN,
    f64::EPSILON,
    1e-300,
    1e300,
    1.0 + f64::EPSILON,
];

/// `2^e` for any `e` in `-1074..=1023` (a product of two powers, so that
/// subnormal results come out exactly).
fn pow2(e: i32) -> f64 {
    2f64.powi(e / 2) * 2f64.powi(e - e / 2)
}

/// Any number: mostly ordinary, sometimes NaN, infinite, huge, tiny or raw bits.
pub fn number(u: &mut Unstructured) -> Result<f64> {
    Ok(match u.int_in_range(0u8..=7)? {
        0..=2 => f64::from(u.int_in_range(-8i8..=8)?),
        3 | 4 => fraction(u)? * 4.0 - 2.0,
        5 => *u.choose(&SPECIAL)?,
        6 => (fraction(u)? * 2.0 - 1.0) * pow2(u.int_in_range(-1074..=1023)?),
        _ => f64::from_bits(u.arbitrary()?),
    })
}

/// An ordinary number: a small value times a power of two in `2^-40..=2^40`.
pub fn tame_number(u: &mut Unstructured, e: i32) -> Result<f64> {
    Ok(match u.int_in_range(0u8..=2)? {
        0 => f64::from(u.int_in_range(-8i8..=8)?),
        _ => fraction(u)? * 4.0 - 2.0,
    } * pow2(e))
}

/// A value in `[0, 1]`.
pub fn fraction(u: &mut Unstructured) -> Result<f64> {
    Ok(f64::from(u.arbitrary::<u16>()?) / f64::from(u16::MAX))
}

/// `lo + f (hi - lo)` without overflow, inside `[lo, hi]`.
pub fn between(lo: f64, hi: f64, f: f64) -> f64 {
    (lo * (1.0 - f) + hi * f).clamp(lo, hi)
}

/// A parameter for a direction with domain `[lo, hi]`: the ends, inside, the
/// neighbours of the ends, or (when `wild`) any number.
pub fn param(u: &mut Unstructured, (lo, hi): (f64, f64), wild: bool) -> Result<f64> {
    Ok(match u.int_in_range(0u8..=11)? {
        0 => lo,
        1 => hi,
        2 if wild => lo.next_down(),
        3 if wild => hi.next_up(),
        4 => lo.next_up().min(hi),
        5 => hi.next_down().max(lo),
        6 | 7 if wild => number(u)?,
        _ => between(lo, hi, fraction(u)?),
    })
}

/// A positive weight: ordinary, or (when not `tame`) spread over many binary
/// orders of magnitude, or any number at all.
pub fn weight(u: &mut Unstructured, tame: bool) -> Result<f64> {
    if tame {
        return Ok((0.5 + fraction(u)?) * pow2(u.int_in_range(-2..=2)?));
    }
    Ok(match u.int_in_range(0u8..=5)? {
        0..=2 => 0.01 + fraction(u)? * 4.0,
        3 => (0.5 + fraction(u)?) * pow2(u.int_in_range(-100..=100)?),
        4 => (0.5 + fraction(u)?) * pow2(u.int_in_range(-1074..=1023)?),
        _ => number(u)?,
    })
}

/// A knot vector for `n` control points of degree `p`, built from steps
/// (repeated knots, ordinary, tiny and, when not `tame`, huge spans), clamped
/// or not, periodic steps for a closed direction. Usually valid, not always.
pub fn knots(
    u: &mut Unstructured,
    n: usize,
    p: usize,
    closed: bool,
    tame: bool,
) -> Result<Vec<f64>> {
    let step = |u: &mut Unstructured| -> Result<f64> {
        Ok(match u.int_in_range(0u8..=9)? {
            0 => 0.0,
            1..=3 => 1.0,
            4..=7 => f64::from(u.int_in_range(1u8..=255)?) / 64.0,
            8 if tame => 1.0 / 1024.0,
            8 => *u.choose(&[1e-300, f64::MIN_POSITIVE, 5e-324, 1e-17])?,
            _ if tame => 3.0,
            _ => *u.choose(&[1e300, f64::MAX, 1e17])?,
        })
    };
    let scale = if tame {
        pow2(u.int_in_range(-20..=20)?)
    } else {
        pow2(u.int_in_range(-60..=60)?)
    };
    let start = if tame {
        f64::from(u.int_in_range(-4i8..=4)?) * scale
    } else {
        number(u)?
    };
    let mut steps = Vec::new();
    if closed {
        let n = n.max(1);
        let period: Vec<f64> = (0..n).map(|_| step(u)).collect::<Result<_>>()?;
        steps.extend((0..n + 2 * p).map(|i| period[i % n]));
    } else {
        let clamped = u.arbitrary::<bool>()?;
        for i in 0..n + p {
            let end = i < p || i >= n;
            steps.push(if clamped && end { 0.0 } else { step(u)? });
        }
    }
    let mut k = vec![start];
    for s in steps {
        let last = k[k.len() - 1];
        k.push(last + s * scale);
    }
    Ok(k)
}

/// A spline's input, owned, so that it can be built after it is generated.
#[derive(Debug)]
pub struct Input {
    pub ndir: usize,
    pub shape: Vec<usize>,
    pub points: Vec<f64>,
    pub weights: Option<(Vec<usize>, Vec<f64>)>,
    pub degree: Vec<Option<i64>>,
    pub knots: Vec<Option<Vec<f64>>>,
    pub closed: Vec<bool>,
}

impl Input {
    /// [`TensorSpline::new`] on this input.
    pub fn build(&self) -> bsolid_core::Result<TensorSpline> {
        let knots: Vec<Option<&[f64]>> = self.knots.iter().map(|k| k.as_deref()).collect();
        TensorSpline::new(SplineInput {
            ndir: self.ndir,
            control_shape: &self.shape,
            control_points: &self.points,
            weights: self
                .weights
                .as_ref()
                .map(|(s, w)| (s.as_slice(), w.as_slice())),
            degree: &self.degree,
            knots: &knots,
            closed: &self.closed,
        })
    }

    /// Anything a caller could pass, small: shapes, degrees, knots and
    /// weights usually right, often wrong, with any numbers in them.
    pub fn wild(u: &mut Unstructured) -> Result<Self> {
        let ndir = if u.ratio(1u8, 16)? {
            *u.choose(&[0usize, 4, 5])?
        } else {
            u.int_in_range(1..=3)?
        };
        let nd = ndir.min(3);
        let ns: Vec<usize> = (0..nd)
            .map(|_| {
                if u.ratio(1u8, 32)? {
                    Ok(0)
                } else {
                    u.int_in_range(1..=MAX_N)
                }
            })
            .collect::<Result<_>>()?;
        let dim = if u.ratio(1u8, 32)? {
            0
        } else {
            u.int_in_range(1..=MAX_DIM)?
        };
        let mut shape = ns.clone();
        shape.push(dim);
        if u.ratio(1u8, 32)? {
            if u.arbitrary()? {
                shape.pop();
            } else {
                shape.push(2);
            }
        }
        let mut count: usize = shape.iter().product();
        if u.ratio(1u8, 32)? {
            count = if u.arbitrary()? {
                count + 1
            } else {
                count.saturating_sub(1)
            };
        }
        let points = (0..count).map(|_| number(u)).collect::<Result<_>>()?;
        let weights = if u.arbitrary()? {
            let mut wshape = ns.clone();
            if u.ratio(1u8, 32)? {
                wshape.push(1);
            }
            let mut wcount: usize = ns.iter().product();
            if u.ratio(1u8, 32)? {
                wcount += 1;
            }
            let w = (0..wcount)
                .map(|_| weight(u, false))
                .collect::<Result<_>>()?;
            Some((wshape, w))
        } else {
            None
        };
        let mut degree = Vec::new();
        let mut knot_vectors = Vec::new();
        let mut closed = Vec::new();
        let ndeg = if u.ratio(1u8, 32)? { nd + 1 } else { nd };
        for d in 0..ndeg {
            let n = ns.get(d).copied().unwrap_or(2);
            let c: bool = u.ratio(1u8, 3)?;
            let p: Option<i64> = match u.int_in_range(0u8..=9)? {
                0..=2 => None,
                3 => Some(*u.choose(&[-1, 65, 64, i64::MAX, i64::MIN])?),
                _ => Some(u.int_in_range(0..=n as i64)?),
            };
            let guess = p.map_or(3.min(n.saturating_sub(1)), |p| p.clamp(0, 8) as usize);
            let k = match u.int_in_range(0u8..=9)? {
                0..=2 => None,
                3 => {
                    let len = (n + guess + 1 + if c { guess } else { 0 }) as i64
                        + i64::from(u.int_in_range(-2i8..=2)?);
                    Some((0..len.max(0)).map(|_| number(u)).collect::<Result<_>>()?)
                }
                _ => {
                    let mut k = knots(u, n, guess, c, false)?;
                    if u.ratio(1u8, 16)? {
                        k.pop();
                    }
                    Some(k)
                }
            };
            degree.push(p);
            knot_vectors.push(k);
            closed.push(c);
        }
        Ok(Input {
            ndir,
            shape,
            points,
            weights,
            degree,
            knots: knot_vectors,
            closed,
        })
    }

    /// A small spline that is usually valid, with ordinary numbers: the
    /// start of the refinement target's chains.
    pub fn tame(u: &mut Unstructured) -> Result<Self> {
        let ndir = u.int_in_range(1..=3)?;
        let max_n = [MAX_N, 5, 4][ndir - 1];
        let ns: Vec<usize> = (0..ndir)
            .map(|_| u.int_in_range(1..=max_n))
            .collect::<Result<_>>()?;
        let dim = u.int_in_range(1..=3)?;
        let mut shape = ns.clone();
        shape.push(dim);
        let count: usize = shape.iter().product();
        let e = u.int_in_range(-40..=40)?;
        let points = (0..count)
            .map(|_| tame_number(u, e))
            .collect::<Result<_>>()?;
        let weights = if u.arbitrary()? {
            let w = (0..count / dim)
                .map(|_| weight(u, true))
                .collect::<Result<_>>()?;
            Some((ns.clone(), w))
        } else {
            None
        };
        let mut degree = Vec::new();
        let mut knot_vectors = Vec::new();
        let mut closed = Vec::new();
        for &n in &ns {
            let c = u.ratio(1u8, 4)?;
            let p = u.int_in_range(0..=(n - 1).min(4))?;
            let k = if u.ratio(1u8, 4)? {
                None
            } else {
                Some(knots(u, n, p, c, true)?)
            };
            degree.push(Some(p as i64));
            knot_vectors.push(k);
            closed.push(c);
        }
        Ok(Input {
            ndir,
            shape,
            points,
            weights,
            degree,
            knots: knot_vectors,
            closed,
        })
    }
}

/// Prints an input or an operation when `BSOLID_FUZZ_SHOW` is set (to see what a crashing
/// input from `cargo fuzz run <target> <file>` builds).
pub fn show(what: &dyn std::fmt::Debug) {
    if std::env::var_os("BSOLID_FUZZ_SHOW").is_some() {
        eprintln!("{what:?}");
    }
}

/// The largest absolute control-point coordinate (at least the smallest
/// normal number, so that tolerances built on it are positive).
pub fn scale(s: &TensorSpline) -> f64 {
    s.control_points()
        .iter()
        .fold(f64::MIN_POSITIVE, |m, &x| m.max(x.abs()))
}

/// The largest over the smallest weight (1 without weights): how much a
/// rounding error of the homogeneous net can grow in a point.
pub fn weight_ratio(s: &TensorSpline) -> f64 {
    s.weights().map_or(1.0, |w| {
        let (lo, hi) = w
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        hi / lo
    })
}

/// What every spline the core hands out must satisfy: consistent shapes,
/// finite control points, positive finite weights, valid knot vectors with
/// a finite non-empty domain.
pub fn check_spline(s: &TensorSpline) {
    let shape = s.control_shape();
    assert_eq!(shape.len(), s.ndir() + 1);
    assert_eq!(shape[s.ndir()], s.dim());
    let count: usize = shape.iter().product();
    assert_eq!(
        s.control_points().len(),
        count,
        "control points and shape disagree"
    );
    assert!(
        s.control_points().iter().all(|x| x.is_finite()),
        "a control point is not finite: {:?}",
        s.control_points()
    );
    if let Some(w) = s.weights() {
        assert_eq!(w.len(), count / s.dim());
        assert!(
            w.iter().all(|&x| x > 0.0 && x.is_finite()),
            "a weight is not positive and finite: {w:?}"
        );
    }
    for d in s.directions() {
        let (lo, hi) = d.domain();
        assert!(
            lo.is_finite() && hi.is_finite() && lo < hi,
            "bad domain ({lo}, {hi})"
        );
        let expected = d.n() + d.degree() + 1 + if d.closed() { d.degree() } else { 0 };
        assert_eq!(d.knots().len(), expected, "knot count");
        assert!(
            d.knots().windows(2).all(|k| k[0] <= k[1]),
            "knots decrease: {:?}",
            d.knots()
        );
    }
    assert!(s.clone() == *s, "a clone differs from its original");
}

/// `n` parameter rows inside the domain of every direction of `s`.
pub fn rows(u: &mut Unstructured, s: &TensorSpline, n: usize) -> Result<Vec<f64>> {
    let mut out = Vec::with_capacity(n * s.ndir());
    for _ in 0..n {
        for d in s.directions() {
            out.push(param(u, d.domain(), false)?);
        }
    }
    Ok(out)
}

/// Asserts that `a` and `b` agree at `params` within `tol`, both evaluating.
pub fn same_values(what: &str, a: &[f64], b: &[f64], tol: f64) {
    assert_eq!(a.len(), b.len(), "{what}: lengths differ");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= tol,
            "{what}: value {i} is {y}, expected {x} (difference {}, tolerance {tol})",
            (x - y).abs()
        );
    }
}
