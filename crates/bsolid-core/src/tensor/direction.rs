//! One parametric direction of a spline: degree, knots, the span lookup and
//! the per-span tables (A2.2's reciprocals, the power form) its kernels read.

use super::power_form::PowerForm;
use crate::basis::{basis_funs_inv, BasisScratch};
use crate::knots::find_span;

/// One parametric direction: degree, knots (of the wrapped net when closed),
/// number of user control points, closedness.
#[derive(Debug, Clone)]
pub struct Direction {
    pub(crate) degree: usize,
    pub(crate) knots: Vec<f64>,
    pub(crate) n: usize,
    pub(crate) closed: bool,
    /// Reciprocal knot differences of Cox-de Boor, per span (see [`inverse_differences`]).
    inv: Vec<f64>,
    /// Span lookup: the domain cut into equal cells (see [`Cell`]).
    cells: Vec<Cell>,
    /// Cells per unit parameter.
    cell_scale: f64,
    /// Domain ends and the span of the right end (the last non-empty one).
    lo: f64,
    hi: f64,
    last_span: usize,
    /// For degrees up to [`super::POWER_FORM_MAX_DEGREE`]: the non-zero basis functions of
    /// each span in power form about the span's nearer end (see [`PowerForm`]).
    pub(crate) poly: PowerForm,
}

/// One cell of the span lookup of a [`Direction`]: the span of its points
/// below `split` and of those at or above it (`split` is the one knot inside
/// the cell, or infinity when there is none, or more than one).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Cell {
    split: f64,
    below: u32,
    above: u32,
}

/// Equal when the defining data are (degree, knots, count, closedness): the
/// rest is derived from them, and a derived table may hold NaN where it is
/// never used (a span too short for the power form), which would make a
/// direction unequal to itself.
impl PartialEq for Direction {
    fn eq(&self, other: &Self) -> bool {
        self.degree == other.degree
            && self.knots == other.knots
            && self.n == other.n
            && self.closed == other.closed
    }
}

impl Direction {
    pub(crate) fn new(degree: usize, knots: Vec<f64>, n: usize, closed: bool) -> Self {
        let n_net = if closed { n + degree } else { n };
        let inv = inverse_differences(&knots, n_net, degree);
        let (lo, hi) = (knots[degree], knots[n_net]);
        // cells about half the shortest non-empty span wide, so that almost
        // every cell holds at most one knot (4 to 16 per span: very unequal
        // spans leave some cells with several knots, which take the search)
        let shortest = (degree..n_net)
            .map(|s| knots[s + 1] - knots[s])
            .filter(|&h| h > 0.0)
            .fold(f64::INFINITY, f64::min);
        let fine = (2.0 * (hi - lo) / shortest).ceil().min(65536.0) as usize;
        let spans = n_net - degree;
        let count = fine.clamp(4 * spans, 16 * spans).clamp(1, 1 << 16);
        let cell_scale = count as f64 / (hi - lo);
        let cells = (0..count)
            .map(|c| {
                let (a, b) = (
                    lo + (hi - lo) * c as f64 / count as f64,
                    lo + (hi - lo) * (c + 1) as f64 / count as f64,
                );
                let s0 = find_span(&knots, n_net, degree, a);
                let split = knots[s0 + 1];
                let (split, s1) = if split >= b || split >= hi {
                    (f64::INFINITY, s0)
                } else {
                    let s1 = find_span(&knots, n_net, degree, split);
                    // a second knot in the cell: its points take the search
                    if knots[s1 + 1] < b {
                        (f64::INFINITY, s0)
                    } else {
                        (split, s1)
                    }
                };
                Cell {
                    split,
                    below: s0 as u32,
                    above: s1 as u32,
                }
            })
            .collect();
        let last_span = find_span(&knots, n_net, degree, hi);
        let poly = PowerForm::new(&knots, n_net, degree);
        Self {
            degree,
            knots,
            n,
            closed,
            inv,
            cells,
            cell_scale,
            lo,
            hi,
            last_span,
            poly,
        }
    }
    pub(crate) fn trivial() -> Self {
        Self::new(0, vec![0.0, 1.0], 1, false)
    }
    /// The degree.
    pub fn degree(&self) -> usize {
        self.degree
    }
    /// The knot vector as stored (for a closed direction: `n + 2 degree + 1` knots).
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }
    /// Number of control points given by the user in this direction.
    pub fn n(&self) -> usize {
        self.n
    }
    /// Whether the direction is closed (periodic).
    pub fn closed(&self) -> bool {
        self.closed
    }
    /// Number of control points of the (wrapped) net used for evaluation.
    pub fn n_net(&self) -> usize {
        if self.closed {
            self.n + self.degree
        } else {
            self.n
        }
    }
    /// The parametric domain `[knots[degree], knots[n_net]]`.
    pub fn domain(&self) -> (f64, f64) {
        (self.knots[self.degree], self.knots[self.n_net()])
    }
    #[inline(always)]
    pub(crate) fn span(&self, t: f64) -> usize {
        // The cell of t gives two candidate spans and the knot between them;
        // the choice is a select, not a branch. The candidate is checked
        // (one more comparison, almost always true: it fails only for a
        // cell with several knots, or a t that rounds into the next cell),
        // else the binary search decides. Same result as `find_span`
        // (checked by the tests on random knots, at knots and cell ends).
        if !(t < self.hi) {
            return self.last_span;
        }
        let c = ((t - self.lo) * self.cell_scale) as usize;
        let cell = &self.cells[c.min(self.cells.len() - 1)];
        let s = if t >= cell.split {
            cell.above
        } else {
            cell.below
        } as usize;
        if self.knots[s] <= t && t < self.knots[s + 1] {
            return s;
        }
        find_span(
            &self.knots,
            self.knots.len() - self.degree - 1,
            self.degree,
            t,
        )
    }
    /// The reciprocal knot differences of span `span`, in its scale, then
    /// the scale (see [`crate::basis::basis_funs_inv`]).
    pub(crate) fn inv_row(&self, span: usize) -> &[f64] {
        let tri = self.degree * (self.degree + 1) / 2 + 1;
        &self.inv[(span - self.degree) * tri..(span - self.degree + 1) * tri]
    }
    /// The non-zero basis values at `t` on `span` (A2.2 with the divisions
    /// replaced by products with the precomputed reciprocals).
    #[inline]
    pub(crate) fn basis_into(&self, span: usize, t: f64, s: &mut BasisScratch, out: &mut [f64]) {
        basis_funs_inv(
            &self.knots,
            span,
            self.degree,
            t,
            self.inv_row(span),
            s,
            out,
        );
    }
}

/// For every span `s` in `[p, n - 1]` the `p (p + 1) / 2` reciprocals
/// `1 / (c (t_{s+r+1} - t_{s+1-j+r}))`, `j = 1..=p`, `r < j`: the denominators of
/// Piegl & Tiller A2.2, which depend on the knots only, in the span's scale
/// `c`, a power of two near `1 / (t_{s+1} - t_s)` (within `2^-1000..=2^1000`),
/// which ends the row. Empty spans (never evaluated) get zeros.
fn inverse_differences(knots: &[f64], n: usize, p: usize) -> Vec<f64> {
    let tri = p * (p + 1) / 2 + 1;
    let mut inv = vec![0.0; (n - p) * tri];
    for s in p..n {
        let h = knots[s + 1] - knots[s];
        if !(h > 0.0) {
            continue;
        }
        let c = span_scale(h);
        let row = &mut inv[(s - p) * tri..(s - p + 1) * tri];
        let mut k = 0;
        for j in 1..=p {
            for r in 0..j {
                row[k] = 1.0 / ((knots[s + r + 1] - knots[s + 1 + r - j]) * c);
                k += 1;
            }
        }
        row[k] = c;
    }
    inv
}

/// A power of two near `1 / h` for a span of length `h > 0`: `2^-e` for the
/// binary exponent `e` of `h`, kept within `2^-1000..=2^1000` so that it is a
/// finite normal number.
fn span_scale(h: f64) -> f64 {
    let e = ((h.to_bits() >> 52) & 0x7ff) as i32 - 1023; // -1023 for subnormals
    2f64.powi(-e.clamp(-1000, 1000))
}

#[cfg(test)]
mod tests {
    use super::super::test_support::gapped_knots;
    use super::*;
    use proptest::prelude::*;

    proptest! {
        // many generated knot vectors repeat a knot too often and are skipped
        #![proptest_config(ProptestConfig { max_global_rejects: 1 << 20, ..ProptestConfig::default() })]

        /// The span lookup table gives exactly `find_span`, also at knots, at
        /// cell boundaries and at the domain ends, for knots with repeats.
        #[test]
        fn span_lookup_equals_find_span(gaps in prop::collection::vec(0u8..4, 2..30), p in 0usize..5, fr in prop::collection::vec(0.0f64..=1.0, 1..50)) {
            let knots = gapped_knots(&gaps, p, 0.37, 1.0);
            let n = knots.len() - p - 1;
            prop_assume!(n > p && crate::knots::validate(crate::error::Dir::Bare, &knots, n, p).is_ok());
            let d = Direction::new(p, knots.clone(), n, false);
            let (lo, hi) = d.domain();
            let mut ts: Vec<f64> = fr.iter().map(|f| lo + f * (hi - lo)).collect();
            ts.extend(knots.iter().copied().filter(|&k| lo <= k && k <= hi));
            ts.extend((0..=d.cells.len()).map(|c| lo + (hi - lo) * c as f64 / d.cells.len() as f64).filter(|&t| t <= hi));
            for t in ts {
                prop_assert_eq!(d.span(t), find_span(&knots, n, p, t), "t = {}", t);
            }
        }
    }
}
