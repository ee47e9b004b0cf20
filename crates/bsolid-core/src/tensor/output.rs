//! How results leave the kernels: written once, through [`Slot`], also into
//! memory that need not be initialised (the caller's array, e.g. a fresh
//! NumPy array): no zero-filling pass over the output, and no page of it
//! touched twice. A non-finite result is noticed as it is written.

use std::mem::MaybeUninit;

/// One output value of an evaluation: an `f64`, or a `MaybeUninit<f64>` of
/// memory not yet initialised. Kernels only ever write their outputs.
pub trait Slot: Send {
    /// Stores `v`.
    fn set(&mut self, v: f64);
}

impl Slot for f64 {
    #[inline(always)]
    fn set(&mut self, v: f64) {
        *self = v;
    }
}

impl Slot for MaybeUninit<f64> {
    #[inline(always)]
    fn set(&mut self, v: f64) {
        *self = MaybeUninit::new(v);
    }
}

/// Copies `src` to `dst`; the index of the first group of `per` values with a
/// non-finite value, if any.
#[inline(always)]
pub(super) fn copy_checked<T: Slot>(src: &[f64], dst: &mut [T], per: usize) -> Option<usize> {
    let mut bad = None;
    for (k, (d, &v)) in dst.iter_mut().zip(src).enumerate() {
        if !v.is_finite() && bad.is_none() {
            bad = Some(k / per);
        }
        d.set(v);
    }
    bad
}
