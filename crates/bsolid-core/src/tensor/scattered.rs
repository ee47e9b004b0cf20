//! Scattered points: blocks (the interrupt hook between them), parallel
//! chunks, and the kernel chosen for the chunks.

use rayon::prelude::*;

use super::derivs::DerivSet;
use super::heap::PointScratch;
use super::output::copy_checked;
use super::power_form;
use super::{Slot, TensorSpline, BLOCK, CHUNK, MAXP};
use crate::error::{Error, Result};
use crate::simd::{self, Kernel};

impl TensorSpline {
    /// Scattered evaluation of the outputs of `set` at every parameter row, into `out`.
    ///
    /// Each chunk checks its own output while it is in cache; a non-finite
    /// value (possible only for extreme but valid input) is an error, never a
    /// returned NaN.
    ///
    /// The points go in blocks of [`BLOCK`] (in parallel within a block);
    /// between blocks the interrupt hook is asked ([`crate::limits::check_interrupt`]),
    /// so Ctrl-C stops a long call within one block's time.
    pub(super) fn scattered<T: Slot>(
        &self,
        params: &[f64],
        set: &DerivSet,
        what: &'static str,
        out: &mut [T],
    ) -> Result<()> {
        let nd = self.ndir;
        let per_point = set.outputs.len() * self.dim;
        for (b, (p, o)) in params
            .chunks(BLOCK * nd)
            .zip(out.chunks_mut(BLOCK * per_point))
            .enumerate()
        {
            if b > 0 {
                crate::limits::check_interrupt()?;
            }
            if let Some(row) = self.scattered_block(p, set, o) {
                return Err(Error::Overflow {
                    what,
                    at: format!("params[{}]", b * BLOCK + row),
                });
            }
        }
        Ok(())
    }

    /// [`Self::scattered`] on one block: the first row whose result is not finite.
    pub(super) fn scattered_block<T: Slot>(
        &self,
        params: &[f64],
        set: &DerivSet,
        out: &mut [T],
    ) -> Option<usize> {
        let nd = self.ndir;
        let npts = params.len() / nd;
        let per_point = set.outputs.len() * self.dim;
        if npts == 0 {
            return None;
        }
        // one multi-index with one output needs no quotient-rule table:
        // a fixed-size path without per-point copies of runtime length
        let direct = set.indices.len() == 1
            && set.outputs.len() == 1
            && (!self.is_rational() || set.indices[0] == [0, 0, 0]);
        let value = set.indices.len() == 1 && set.indices[0] == [0, 0, 0];
        let fixed = value && power_form::fits(self);
        let fixed_jac = set.component_major && power_form::fits(self);
        let value = value && self.dirs.iter().all(|d| d.degree < MAXP);
        let jac =
            set.component_major && self.stride <= 4 && self.dirs.iter().all(|d| d.degree < MAXP);
        let bad = out
            .par_chunks_mut(CHUNK * per_point)
            .zip(params.par_chunks(CHUNK * nd))
            .enumerate()
            .map_init(
                // the general kernels' scratch, made only where they run
                || (None, Vec::new()),
                |(scratch, buf), (chunk, (out, p))| {
                    if fixed {
                        return power_form::value_rows(self, p, out).map(|k| chunk * CHUNK + k);
                    }
                    if fixed_jac {
                        return power_form::jacobian_rows(self, p, out).map(|k| chunk * CHUNK + k);
                    }
                    let s = scratch.get_or_insert_with(|| PointScratch::new(self, set));
                    // the general kernels write a buffer in cache, copied out once
                    buf.resize(out.len(), 0.0);
                    let o = &mut buf[..];
                    simd::dispatch(GeneralRows {
                        spline: self,
                        p,
                        set,
                        s,
                        o: &mut *o,
                        per_point,
                        jac,
                        value,
                        direct,
                    });
                    copy_checked(o, out, per_point).map(|k| chunk * CHUNK + k)
                },
            )
            .flatten()
            .min();
        bad
    }

    /// Parameter row `t` (ndir values) as three, padded with zeros, without a
    /// copy of runtime length.
    #[inline(always)]
    pub(super) fn row3(&self, t: &[f64]) -> [f64; 3] {
        match self.ndir {
            1 => [t[0], 0.0, 0.0],
            2 => [t[0], t[1], 0.0],
            _ => [t[0], t[1], t[2]],
        }
    }
}

/// The general scattered kernels on one chunk of points (values, Jacobians
/// and derivatives of every degree; see [`TensorSpline::scattered_block`]),
/// as a [`Kernel`]: compiled for each instruction set, with the row
/// functions inlined.
pub(super) struct GeneralRows<'a> {
    spline: &'a TensorSpline,
    p: &'a [f64],
    set: &'a DerivSet,
    s: &'a mut PointScratch,
    o: &'a mut [f64],
    per_point: usize,
    jac: bool,
    value: bool,
    direct: bool,
}

impl Kernel for GeneralRows<'_> {
    type Output = ();
    #[inline(always)]
    fn run<const F: bool>(self) {
        let GeneralRows {
            spline,
            p,
            set,
            s,
            o,
            per_point,
            jac,
            value,
            direct,
        } = self;
        if jac {
            match spline.stride {
                1 => spline.jacobian_rows::<1>(p, o),
                2 => spline.jacobian_rows::<2>(p, o),
                3 => spline.jacobian_rows::<3>(p, o),
                _ => spline.jacobian_rows::<4>(p, o),
            }
        } else if value && spline.stride <= 4 {
            match (spline.stride, spline.is_rational()) {
                (1, false) => spline.value_rows::<1>(p, o, false),
                (2, false) => spline.value_rows::<2>(p, o, false),
                (3, false) => spline.value_rows::<3>(p, o, false),
                (4, false) => spline.value_rows::<4>(p, o, false),
                (2, true) => spline.value_rows::<2>(p, o, true),
                (3, true) => spline.value_rows::<3>(p, o, true),
                (4, true) => spline.value_rows::<4>(p, o, true),
                _ => spline.general_rows(p, set, s, o, per_point),
            }
        } else if direct && spline.stride <= 4 {
            match (spline.stride, spline.is_rational()) {
                (1, false) => spline.direct_rows::<1>(p, set, s, o, false),
                (2, false) => spline.direct_rows::<2>(p, set, s, o, false),
                (3, false) => spline.direct_rows::<3>(p, set, s, o, false),
                (4, false) => spline.direct_rows::<4>(p, set, s, o, false),
                (2, true) => spline.direct_rows::<2>(p, set, s, o, true),
                (3, true) => spline.direct_rows::<3>(p, set, s, o, true),
                (4, true) => spline.direct_rows::<4>(p, set, s, o, true),
                _ => spline.general_rows(p, set, s, o, per_point),
            }
        } else {
            spline.general_rows(p, set, s, o, per_point);
        }
    }
}
