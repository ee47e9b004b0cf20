//! The tensor-product spline: one type for curves, surfaces and solids.
//!
//! A [`TensorSpline`] has 1, 2 or 3 parametric directions and any physical
//! dimension. Inside, it always has three directions: a missing one is a
//! degree-0 direction with one control point and knots `[0, 1]`, whose only
//! basis function is 1. So one kernel, written for three directions, serves
//! all three kinds, and the padding costs a loop of length one.
//!
//! The control net is stored as given by the user and, for evaluation, in
//! homogeneous form `(w P, w)` over the wrapped net of a closed direction
//! (`n + degree` points, the first `degree` repeated at the end). Polynomial
//! splines skip the weight coordinate.
//!
//! Evaluation is one evaluator: each call ([`evaluate`](TensorSpline::evaluate),
//! [`jacobian`](TensorSpline::jacobian), [`derivative`](TensorSpline::derivative),
//! [`evaluate_grid`](TensorSpline::evaluate_grid) and their `_into` forms,
//! in `evaluate.rs`) chooses its kernels once, a [`Strategy`] (`strategy.rs`:
//! the power form, the stack-array recurrence or the heap recurrence, in
//! `power_form.rs`, `stack.rs` and `heap.rs`) from the degrees, the stride
//! and the request, against the three limits below; scattered points run it
//! by chunks (`scattered.rs`), grids by the separable method (`grid.rs`);
//! every rational result leaves through one projection (`project.rs`).

use std::sync::OnceLock;

mod arith;
mod build;
mod derivs;
mod direction;
mod evaluate;
mod grid;
mod heap;
mod output;
mod power_form;
mod project;
mod scattered;
mod stack;
mod strategy;

pub(crate) use arith::{extend_combination, fma};
pub use direction::Direction;
pub use output::Slot;
pub use strategy::Strategy;

use crate::error::Result;

/// Parameter names by direction.
pub const PARAM_NAMES: [&str; 3] = ["u", "v", "w"];
/// Direction names by axis.
pub const DIRECTION_NAMES: [&str; 3] = ["u", "v", "w"];
/// The highest derivative order accepted per direction.
pub const MAX_DERIV: usize = 32;
/// Points per parallel work unit.
const CHUNK: usize = 2048;
/// Points per block of a scattered call: the interrupt hook is asked between
/// blocks (a few milliseconds of work each on the fast kernels).
const BLOCK: usize = 64 * CHUNK;
/// Work per block of a grid, in output values times homogeneous
/// derivatives times the v and w widths of the basis: a 100^3 value grid of
/// degree 3 or less is one parallel pass (cutting it into blocks of a million
/// values measured 5-10 % slower), while a slow grid (a high-order rational
/// derivative of a high degree) is asked about interrupts every few seconds.
const GRID_WORK: usize = 1 << 26;

// The limits of the kernels, each defined here once: [`Strategy::choose`]
// reads them, and the kernels size their fixed arrays by them.

/// The highest degree, in every direction, of the power-form kernels
/// ([`Strategy::PowerForm`]): `degree + 1 <= 4` basis functions per
/// direction are one `[f64; 4]` SIMD vector, evaluated by Horner in
/// `degree` fused multiply-adds. Degree 3 is also where the power form's
/// coefficients in the span's scale are bounded by a small constant (48,
/// Markov's inequality), so no span length can make them overflow.
pub(crate) const POWER_FORM_MAX_DEGREE: usize = 3;

/// The highest degree, in every direction, of the stack-array kernels
/// ([`Strategy::StackRecurrence`]) and of the stack arrays of
/// [`crate::basis::basis_funs_inv`]: `degree + 1` basis values (and first
/// derivatives) per direction in fixed arrays of `STACK_MAX_DEGREE + 1`
/// values. Above it the heap kernels serve, whose cost is then the
/// contraction over `(degree + 1)^3` control points, not the scratch.
pub(crate) const STACK_MAX_DEGREE: usize = 8;

/// The largest stride (`dim`, or `dim + 1` when rational) with kernels
/// compiled for it: 1 to 4, the last a rational 3-D net, whose control point
/// `(w x, w y, w z, w)` is one AVX2 register. Larger strides take the heap
/// kernels with the stride at run time.
pub(crate) const MAX_FIXED_STRIDE: usize = 4;

/// Everything needed to build a spline, as it comes from a user.
///
/// Per-direction options have one entry per parametric direction.
#[derive(Debug, Clone, Copy)]
pub struct SplineInput<'a> {
    /// Number of parametric directions: 1 (curve), 2 (surface) or 3 (solid).
    pub ndir: usize,
    /// Shape of the control-point array: the net's extents, then the physical dimension.
    pub control_shape: &'a [usize],
    /// The control points, C order, `u` slowest.
    pub control_points: &'a [f64],
    /// Weights and their shape, or `None` for a polynomial spline.
    pub weights: Option<(&'a [usize], &'a [f64])>,
    /// Degree per direction, `None` for the default.
    pub degree: &'a [Option<i64>],
    /// Knots per direction, `None` for the default.
    pub knots: &'a [Option<&'a [f64]>],
    /// Closed (periodic) per direction.
    pub closed: &'a [bool],
}

/// A B-spline or NURBS with 1, 2 or 3 parametric directions.
///
/// Equality compares the directions, the control points and weights and the
/// homogeneous net (two splines with the same points but nets computed along
/// different paths may differ in the last bits).
#[derive(Debug, Clone)]
pub struct TensorSpline {
    pub(crate) ndir: usize,
    pub(crate) dim: usize,
    pub(crate) dirs: [Direction; 3],
    /// The control points and weights in the user's form: as given, or, for
    /// the result of an operation, derived from `net` when first asked for
    /// (a chain of refinements computes only nets).
    pub(crate) user: OnceLock<UserNet>,
    /// Homogeneous wrapped net, shape `(N1, N2, N3, stride)`.
    pub(crate) net: Vec<f64>,
    pub(crate) stride: usize,
    /// The power of two the weights are multiplied by inside `net`.
    pub(crate) wscale: f64,
    /// Whether `net` is what the spline is (the result of an operation, its
    /// user data derived from it), rather than computed from the user's data.
    pub(crate) derived: bool,
}

/// Control points (C order, `dim` per point) and weights in the user's form.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct UserNet {
    pub(crate) points: Vec<f64>,
    pub(crate) weights: Option<Vec<f64>>,
}

impl PartialEq for TensorSpline {
    fn eq(&self, other: &Self) -> bool {
        self.ndir == other.ndir
            && self.dim == other.dim
            && self.dirs == other.dirs
            && self.stride == other.stride
            && self.wscale == other.wscale
            && self.net == other.net
            && self.user_net() == other.user_net()
    }
}

/// Direction `d` of a spline with `ndir` directions, as messages name it
/// ([`crate::error::Dir::of`]).
pub(crate) fn dir_prefix(ndir: usize, d: usize) -> crate::error::Dir {
    crate::error::Dir::of(ndir, d)
}

pub(crate) fn kind_name(ndir: usize) -> &'static str {
    match ndir {
        1 => "a curve",
        2 => "a surface",
        _ => "a solid",
    }
}

/// A vector of `len` values filled by `fill`.
fn filled(len: usize, fill: impl FnOnce(&mut [f64]) -> Result<()>) -> Result<Vec<f64>> {
    crate::limits::check("params", "the result", &[len], 8)?;
    let mut v = crate::limits::try_filled(len, 0.0)?;
    fill(&mut v)?;
    Ok(v)
}

impl TensorSpline {
    /// Number of parametric directions (1, 2 or 3).
    pub fn ndir(&self) -> usize {
        self.ndir
    }
    /// Physical dimension of the control points.
    pub fn dim(&self) -> usize {
        self.dim
    }
    /// The control points and weights in the user's form, derived from the
    /// net on first use when the spline is the result of an operation.
    pub(crate) fn user_net(&self) -> &UserNet {
        self.user.get_or_init(|| self.derived_user_net())
    }
    /// Whether the spline has weights.
    pub fn is_rational(&self) -> bool {
        self.stride > self.dim
    }
    /// The parametric directions (only the first [`ndir`](Self::ndir) are real).
    pub fn directions(&self) -> &[Direction] {
        &self.dirs[..self.ndir]
    }
    /// The control points as given, C order.
    pub fn control_points(&self) -> &[f64] {
        &self.user_net().points
    }
    /// Shape of the control-point array, `(n1, ..., dim)`.
    pub fn control_shape(&self) -> Vec<usize> {
        let mut s: Vec<usize> = self.directions().iter().map(|d| d.n).collect();
        s.push(self.dim);
        s
    }
    /// The weights as given, or `None`.
    pub fn weights(&self) -> Option<&[f64]> {
        self.user_net().weights.as_deref()
    }
}

/// Fixtures shared by the unit tests of the crate.
#[cfg(test)]
pub(crate) mod test_support {
    use super::{SplineInput, TensorSpline};

    /// A clamped knot vector of degree `p`: interior knots `step` times the
    /// running sum of `gaps` (a gap of 0 repeats a knot), the end `top_gap`
    /// after the last.
    pub(crate) fn gapped_knots(gaps: &[u8], p: usize, step: f64, top_gap: f64) -> Vec<f64> {
        let mut knots = vec![0.0; p + 1];
        let mut x = 0.0;
        for g in gaps {
            x += f64::from(*g) * step;
            knots.push(x);
        }
        knots.extend(std::iter::repeat_n(x + top_gap, p + 1));
        knots
    }

    /// An `n x n x n` solid of the given degree with a wavy net, weights in
    /// [0.5, 2] when rational, default knots.
    pub(crate) fn wavy_solid(
        n: usize,
        degree: i64,
        rational: bool,
        closed: [bool; 3],
    ) -> TensorSpline {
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
            closed: &closed,
        })
        .expect("a valid fixture")
    }
}
