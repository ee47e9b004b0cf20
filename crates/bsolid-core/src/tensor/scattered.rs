//! Scattered points: blocks (the interrupt hook between them), parallel
//! chunks, and the kernels of the call's [`Strategy`] run on each chunk.

use rayon::prelude::*;

use super::derivs::{DerivSet, Request};
use super::heap::PointScratch;
use super::output::copy_checked;
use super::power_form::{power_form_jacobians, power_form_values};
use super::strategy::{Finish, Strategy};
use super::{Slot, TensorSpline, BLOCK, CHUNK};
use crate::error::{Error, Result};
use crate::simd::{self, Kernel};

impl TensorSpline {
    /// Scattered evaluation of the outputs of `set` at every parameter row,
    /// into `out`, by the kernels of `strategy` (which must serve this spline,
    /// see [`Strategy::serves`]; derivatives other than the Jacobian only
    /// [`Strategy::HeapRecurrence`]).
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
        strategy: Strategy,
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
            if let Some(row) = self.scattered_block(p, set, strategy, o) {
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
        strategy: Strategy,
        out: &mut [T],
    ) -> Option<usize> {
        let nd = self.ndir;
        let npts = params.len() / nd;
        let per_point = set.outputs.len() * self.dim;
        if npts == 0 {
            return None;
        }
        let finish = Finish::choose(set, self.stride);
        let bad = out
            .par_chunks_mut(CHUNK * per_point)
            .zip(params.par_chunks(CHUNK * nd))
            .enumerate()
            .map_init(
                // the heap kernels' scratch and the buffer of the stack and
                // heap kernels, made only where they run
                || (None, Vec::new()),
                |(scratch, buf), (chunk, (out, p))| {
                    let bad = match (strategy, set.request) {
                        // the power-form kernels write `out` directly
                        (Strategy::PowerForm, Request::Values) => power_form_values(self, p, out),
                        (Strategy::PowerForm, _) => power_form_jacobians(self, p, out),
                        // the others write a buffer in cache, copied out once
                        _ => {
                            buf.resize(out.len(), 0.0);
                            let o = &mut buf[..];
                            simd::dispatch(BufferedRows {
                                spline: self,
                                p,
                                set,
                                scratch,
                                o: &mut *o,
                                per_point,
                                strategy,
                                finish,
                            });
                            copy_checked(o, out, per_point)
                        }
                    };
                    bad.map(|k| chunk * CHUNK + k)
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

/// The stack- and heap-recurrence kernels on one chunk of points, into a
/// buffer (see [`TensorSpline::scattered_block`]), as a [`Kernel`]: compiled
/// for each instruction set, with the row functions inlined. The stride is
/// made a constant here, by one `match` per chunk.
pub(super) struct BufferedRows<'a> {
    spline: &'a TensorSpline,
    p: &'a [f64],
    set: &'a DerivSet,
    /// The heap kernels' work space, made on first use by a thread.
    scratch: &'a mut Option<PointScratch>,
    o: &'a mut [f64],
    per_point: usize,
    strategy: Strategy,
    finish: Finish,
}

impl Kernel for BufferedRows<'_> {
    type Output = ();
    #[inline(always)]
    fn run<const F: bool>(self) {
        let BufferedRows {
            spline,
            p,
            set,
            scratch,
            o,
            per_point,
            strategy,
            finish,
        } = self;
        let rational = spline.is_rational();
        match (strategy, set.request) {
            (Strategy::StackRecurrence, Request::Values) => match (spline.stride, rational) {
                (1, _) => spline.stack_values::<1>(p, o, false),
                (2, false) => spline.stack_values::<2>(p, o, false),
                (3, false) => spline.stack_values::<3>(p, o, false),
                (4, false) => spline.stack_values::<4>(p, o, false),
                (2, true) => spline.stack_values::<2>(p, o, true),
                (3, true) => spline.stack_values::<3>(p, o, true),
                _ => spline.stack_values::<4>(p, o, true),
            },
            (Strategy::StackRecurrence, _) => match spline.stride {
                1 => spline.stack_jacobians::<1>(p, o),
                2 => spline.stack_jacobians::<2>(p, o),
                3 => spline.stack_jacobians::<3>(p, o),
                _ => spline.stack_jacobians::<4>(p, o),
            },
            // the power form never comes here; the heap kernels serve the rest
            _ => {
                let s = scratch.get_or_insert_with(|| PointScratch::new(spline, set));
                match (finish, spline.stride, rational) {
                    (Finish::Project, 1, _) => spline.heap_projected::<1>(p, set, s, o, false),
                    (Finish::Project, 2, false) => spline.heap_projected::<2>(p, set, s, o, false),
                    (Finish::Project, 3, false) => spline.heap_projected::<3>(p, set, s, o, false),
                    (Finish::Project, 4, false) => spline.heap_projected::<4>(p, set, s, o, false),
                    (Finish::Project, 2, true) => spline.heap_projected::<2>(p, set, s, o, true),
                    (Finish::Project, 3, true) => spline.heap_projected::<3>(p, set, s, o, true),
                    (Finish::Project, 4, true) => spline.heap_projected::<4>(p, set, s, o, true),
                    _ => spline.heap_quotient(p, set, s, o, per_point),
                }
            }
        }
    }
}
