//! The one choice of kernel: a [`Strategy`] for the basis values and the
//! contraction, and a [`Finish`] for turning the homogeneous sums into the
//! spline's values, each chosen once per call from the spline's degrees and
//! stride and from what the call asks for.

use super::derivs::{DerivSet, Request};
use super::{TensorSpline, MAX_FIXED_STRIDE, POWER_FORM_MAX_DEGREE, STACK_MAX_DEGREE};

/// How a scattered call computes basis values and contracts the net: one
/// variant per family of kernels, named by its method. [`Strategy::choose`]
/// takes the first that serves the spline; the tests force each one
/// ([`TensorSpline::evaluate_with`]) and hold them to the same results.
#[doc(hidden)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Strategy {
    /// Every degree at most [`POWER_FORM_MAX_DEGREE`], stride at most
    /// [`MAX_FIXED_STRIDE`] (and every span's power-form table accurate):
    /// the basis values by Horner from the power form of each span
    /// (`tensor/power_form.rs`), points in batches, the stride and the
    /// w-width compile-time constants. Values and Jacobians.
    PowerForm,
    /// Every degree at most [`STACK_MAX_DEGREE`], stride at most
    /// [`MAX_FIXED_STRIDE`]: the recurrence A2.2 (and its first derivatives)
    /// on stack arrays, the stride a constant (`tensor/stack.rs`). Values and
    /// Jacobians.
    StackRecurrence,
    /// Any degree and stride, any derivative: A2.2 or A2.3 into per-thread
    /// heap scratch, loop bounds at run time (`tensor/heap.rs`).
    HeapRecurrence,
}

impl Strategy {
    /// Every strategy, fastest first.
    pub const ALL: [Strategy; 3] = [
        Strategy::PowerForm,
        Strategy::StackRecurrence,
        Strategy::HeapRecurrence,
    ];

    /// Whether this strategy's kernels serve the values and Jacobians of `s`
    /// (other derivatives are the heap recurrence's alone).
    pub fn serves(self, s: &TensorSpline) -> bool {
        let fixed_stride = s.stride <= MAX_FIXED_STRIDE;
        match self {
            Strategy::PowerForm => {
                fixed_stride
                    && s.dirs
                        .iter()
                        .all(|d| d.degree == 0 || (d.degree <= POWER_FORM_MAX_DEGREE && d.poly.ok))
            }
            Strategy::StackRecurrence => {
                fixed_stride && s.dirs.iter().all(|d| d.degree <= STACK_MAX_DEGREE)
            }
            Strategy::HeapRecurrence => true,
        }
    }

    /// The fastest strategy that serves `request` on `s`.
    pub(super) fn choose(s: &TensorSpline, request: Request) -> Self {
        match request {
            Request::Derivative => Strategy::HeapRecurrence,
            Request::Values | Request::Jacobian => Self::ALL
                .into_iter()
                .find(|k| k.serves(s))
                .unwrap_or(Strategy::HeapRecurrence),
        }
    }
}

/// How the heap kernels and the grid turn each point's homogeneous sums into
/// its results, chosen once per call by [`Finish::choose`]. (The power-form
/// and stack kernels finish their values and Jacobians themselves, the same
/// way: [`super::project::project`] and the first-order quotient rule.)
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Finish {
    /// One multi-index and one output (a value, or one derivative of a
    /// polynomial spline), stride at most [`MAX_FIXED_STRIDE`]: the sums,
    /// of the stride as a constant, projected in place.
    Project,
    /// Anything else: the quotient rule over the derivative set (for a
    /// polynomial spline a copy of the requested multi-indices).
    QuotientRule,
}

impl Finish {
    /// The finish of `set` for a net of stride `stride`. A rational
    /// derivative's set is the whole box `0..=m`, so one multi-index is a
    /// value there.
    pub(super) fn choose(set: &DerivSet, stride: usize) -> Self {
        if set.indices.len() == 1 && set.outputs.len() == 1 && stride <= MAX_FIXED_STRIDE {
            Finish::Project
        } else {
            Finish::QuotientRule
        }
    }
}
