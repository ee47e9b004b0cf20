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

use std::sync::OnceLock;

use rayon::prelude::*;

mod kernels;
pub use kernels::Slot;
pub(crate) use kernels::{extend_combination, fma};

use crate::basis::{basis_funs_inv, ders_basis_funs, BasisScratch};
use crate::error::{check_finite, fmt_shape, index_of, Error, Result};
use crate::knots::{clamped_uniform, find_span, periodic_uniform, validate, validate_periodic};
use crate::simd::{self, Kernel};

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
/// Degrees below this use the stack-only value kernel.
const MAXP: usize = 9;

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
    /// For degrees below [`kernels::MAXK`]: the non-zero basis functions of
    /// each span in power form about the span's nearer end (see [`kernels::PowerForm`]).
    pub(crate) poly: kernels::PowerForm,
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
        let poly = kernels::PowerForm::new(&knots, n_net, degree);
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
/// (kept under its old name until tensor's error sites move; [`crate::error::Dir::of`]).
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
    /// Builds a spline from user input, checking every rule.
    ///
    /// Defaults follow Mathematica: degree 3, lowered to `n - 1` in a direction
    /// with fewer control points; when knots are given without a degree, the
    /// degree is `len(knots) - n - 1` (open) or `(len(knots) - n - 1) / 2`
    /// (closed); clamped uniform knots on `[0, 1]` (open) or uniform periodic
    /// knots with domain `[0, 1]` (closed); no weights.
    ///
    /// # Errors
    /// One [`Error`] naming the argument, the direction, the rule and the value.
    pub fn new(input: SplineInput<'_>) -> Result<Self> {
        let ndir = input.ndir;
        if !(1..=3).contains(&ndir) {
            return Err(Error::Invalid {
                param: "ndir".into(),
                message: format!("must be 1, 2 or 3, got {ndir}"),
            });
        }
        for (what, len) in [
            ("degree", input.degree.len()),
            ("knots", input.knots.len()),
            ("closed", input.closed.len()),
        ] {
            if len != ndir {
                return Err(Error::Invalid {
                    param: what.into(),
                    message: format!("must have one entry per direction ({ndir}), got {len}"),
                });
            }
        }
        let shape = input.control_shape;
        let axes = match ndir {
            1 => "(n, dim)",
            2 => "(n1, n2, dim)",
            _ => "(n1, n2, n3, dim)",
        };
        if shape.len() != ndir + 1 {
            return Err(Error::Shape {
                param: "control_points".into(),
                expected: format!("{} axes {axes} for {}", ndir + 1, kind_name(ndir)),
                got: shape.to_vec(),
            });
        }
        if shape.contains(&0) {
            return Err(Error::Shape {
                param: "control_points".into(),
                expected: format!(
                    "at least one point per direction and a dimension of at least 1, axes {axes}"
                ),
                got: shape.to_vec(),
            });
        }
        let count: usize = shape.iter().product();
        if input.control_points.len() != count {
            return Err(Error::Invalid {
                param: "control_points".into(),
                message: format!(
                    "has {} values, but its shape {} needs {count}",
                    input.control_points.len(),
                    fmt_shape(shape)
                ),
            });
        }
        check_finite("control_points", input.control_points, shape)?;
        let dim = shape[ndir];
        let net_shape = &shape[..ndir];
        let weights = match input.weights {
            None => None,
            Some((wshape, w)) => {
                if wshape != net_shape {
                    return Err(Error::Shape {
                        param: "weights".into(),
                        expected: format!("the control net's shape {}", fmt_shape(net_shape)),
                        got: wshape.to_vec(),
                    });
                }
                if w.len() != net_shape.iter().product::<usize>() {
                    return Err(Error::Invalid {
                        param: "weights".into(),
                        message: "data does not match its shape".into(),
                    });
                }
                if let Some(k) = w.iter().position(|&x| !(x > 0.0 && x.is_finite())) {
                    if w[k].is_infinite() {
                        return Err(Error::NonFinite {
                            param: "weights".into(),
                            at: index_of(k, wshape),
                            value: w[k],
                        });
                    }
                    return Err(Error::NonPositiveWeight {
                        at: index_of(k, wshape),
                        value: w[k],
                    });
                }
                Some(w.to_vec())
            }
        };
        let mut dirs = [
            Direction::trivial(),
            Direction::trivial(),
            Direction::trivial(),
        ];
        for d in 0..ndir {
            dirs[d] = Self::direction(
                ndir,
                d,
                net_shape[d],
                input.degree[d],
                input.knots[d],
                input.closed[d],
            )?;
        }
        let mut spline = Self {
            ndir,
            dim,
            dirs,
            user: OnceLock::from(UserNet {
                points: input.control_points.to_vec(),
                weights,
            }),
            net: Vec::new(),
            stride: 0,
            wscale: 1.0,
            derived: false,
        };
        spline.build_net()?;
        Ok(spline)
    }

    /// The homogeneous net the spline evaluates from and its weight scale,
    /// when that net is primary (the spline is the result of an operation and
    /// its control points are derived from the net): what a file or a pickle
    /// must store for the copy to evaluate bit for bit the same. `None` for a
    /// spline built from control points, which rebuild the same net.
    pub fn homogeneous(&self) -> Option<(&[f64], f64)> {
        self.derived.then_some((&self.net[..], self.wscale))
    }

    /// A spline from a homogeneous net as [`Self::homogeneous`] gives it: the
    /// directions as stored (`knots` of the wrapped net for closed ones, as
    /// [`Direction::knots`]), `n` user control points per direction, and the
    /// net of `(w P, w)` (or `P` when not `rational`) over the wrapped net,
    /// C order, with the weights multiplied by `wscale`.
    ///
    /// # Errors
    /// Any knot rule, a net of the wrong length, a value not finite, a weight
    /// not positive, or a `wscale` that is not a positive power of two.
    #[allow(clippy::too_many_arguments)]
    pub fn from_homogeneous(
        dim: usize,
        degree: &[usize],
        knots: &[&[f64]],
        n: &[usize],
        closed: &[bool],
        rational: bool,
        net: &[f64],
        wscale: f64,
    ) -> Result<TensorSpline> {
        let ndir = degree.len();
        if !(1..=3).contains(&ndir)
            || knots.len() != ndir
            || n.len() != ndir
            || closed.len() != ndir
        {
            return Err(Error::Invalid {
                param: "degree".into(),
                message: format!(
                    "needs 1 to 3 directions with knots, counts and closed flags each, got {ndir}"
                ),
            });
        }
        if dim == 0 {
            return Err(Error::Invalid {
                param: "dim".into(),
                message: "must be at least 1, got 0".into(),
            });
        }
        let mut dirs = [
            Direction::trivial(),
            Direction::trivial(),
            Direction::trivial(),
        ];
        for d in 0..ndir {
            let pre = dir_prefix(ndir, d);
            crate::limits::check_degree(pre, degree[d] as i64)?;
            if closed[d] {
                validate_periodic(pre, knots[d], n[d], degree[d])?;
            } else {
                validate(pre, knots[d], n[d], degree[d])?;
            }
            dirs[d] = Direction::new(degree[d], knots[d].to_vec(), n[d], closed[d]);
        }
        let stride = dim + usize::from(rational);
        let shape: Vec<usize> = dirs.iter().map(|d| d.n_net()).collect();
        let expected = shape.iter().product::<usize>() * stride;
        if net.len() != expected {
            return Err(Error::Invalid {
                param: "net".into(),
                message: format!("must have {expected} values for net shape {shape:?} and stride {stride}, got {}", net.len()),
            });
        }
        crate::error::check_finite("net", net, &[net.len()])?;
        if rational {
            if let Some(k) = net
                .iter()
                .skip(dim)
                .step_by(stride)
                .position(|&w| !(w > 0.0))
            {
                return Err(Error::NonPositiveWeight {
                    at: format!("net point {k}"),
                    value: net[k * stride + dim],
                });
            }
        }
        let e = wscale.log2();
        if !(wscale > 0.0 && wscale.is_finite() && e == e.round()) {
            return Err(Error::Invalid {
                param: "wscale".into(),
                message: format!("must be a positive power of two, got {wscale}"),
            });
        }
        Ok(TensorSpline {
            ndir,
            dim,
            dirs,
            user: OnceLock::new(),
            net: net.to_vec(),
            stride,
            wscale,
            derived: true,
        })
    }

    fn direction(
        ndir: usize,
        d: usize,
        n: usize,
        degree: Option<i64>,
        knots: Option<&[f64]>,
        closed: bool,
    ) -> Result<Direction> {
        let dir = dir_prefix(ndir, d);
        let p: i64 = match (degree, knots) {
            (Some(p), _) => p,
            (None, Some(k)) => {
                let extra = k.len() as i64 - n as i64 - 1;
                if closed {
                    if extra < 0 || extra % 2 != 0 {
                        return Err(Error::CannotInferDegree {
                            dir,
                            count: k.len(),
                            n,
                            rule: "a closed direction needs n + 2 degree + 1 knots",
                        });
                    }
                    extra / 2
                } else {
                    if extra < 0 {
                        return Err(Error::CannotInferDegree {
                            dir,
                            count: k.len(),
                            n,
                            rule: "an open direction needs n + degree + 1 knots",
                        });
                    }
                    extra
                }
            }
            (None, None) => 3.min(n as i64 - 1),
        };
        if p < 0 {
            return Err(Error::NegativeDegree { dir, degree: p });
        }
        crate::limits::check_degree(dir, p)?;
        if p >= n as i64 {
            return Err(Error::DegreeTooHigh {
                dir,
                degree: p,
                needed: p + 1,
                n,
            });
        }
        let p = p as usize;
        let knots = match knots {
            Some(k) => {
                if closed {
                    validate_periodic(dir, k, n, p)?;
                } else {
                    validate(dir, k, n, p)?;
                }
                k.to_vec()
            }
            None if closed => periodic_uniform(n, p),
            None => clamped_uniform(n, p),
        };
        Ok(Direction::new(p, knots, n, closed))
    }

    /// Fills the homogeneous wrapped net from the user's data.
    ///
    /// The weights are multiplied by one power of two that centres their range
    /// on 1 (a rational spline does not change when all weights are scaled
    /// alike, and a power of two scales exactly), so that `w P` overflows or
    /// underflows only for inputs that float64 cannot carry at all; those are
    /// rejected.
    pub(crate) fn build_net(&mut self) -> Result<()> {
        let Some(user) = self.user.get() else {
            return Err(Error::Invalid {
                param: "control_points".into(),
                message: "missing (internal error)".into(),
            });
        };
        let rational = user.weights.is_some();
        let dim = self.dim;
        let stride = if rational { dim + 1 } else { dim };
        let scale = match &user.weights {
            Some(w) => {
                let (lo, hi) = w
                    .iter()
                    .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
                let k = (-(lo.log2() + hi.log2()) / 2.0)
                    .round()
                    .clamp(-1000.0, 1000.0) as i32;
                2f64.powi(k)
            }
            None => 1.0,
        };
        let [n1, n2, n3] = [
            self.dirs[0].n_net(),
            self.dirs[1].n_net(),
            self.dirs[2].n_net(),
        ];
        let [m1, m2, m3] = [self.dirs[0].n, self.dirs[1].n, self.dirs[2].n];
        let mut net = vec![0.0; n1 * n2 * n3 * stride];
        for i in 0..n1 {
            for j in 0..n2 {
                for k in 0..n3 {
                    // wrapped index into the user's net
                    let src = ((i % m1) * m2 + (j % m2)) * m3 + (k % m3);
                    let dst = ((i * n2 + j) * n3 + k) * stride;
                    let w = user.weights.as_ref().map_or(1.0, |w| w[src] * scale);
                    for c in 0..dim {
                        net[dst + c] = w * user.points[src * dim + c];
                    }
                    if rational {
                        net[dst + dim] = w;
                    }
                    // w P below the normal range while P is not: the point
                    // would lose digits (or vanish) inside the net
                    let lost = || {
                        (0..dim).any(|c| {
                            let p = user.points[src * dim + c].abs();
                            p != 0.0 && net[dst + c].abs() < f64::MIN_POSITIVE.min(p)
                        })
                    };
                    if !net[dst..dst + stride].iter().all(|x| x.is_finite())
                        || (rational && (!(w > 0.0) || lost()))
                    {
                        let shape: Vec<usize> = self.directions().iter().map(|d| d.n).collect();
                        return Err(Error::Invalid {
                            param: "weights".into(),
                            message: format!(
                                "and control points do not fit in float64 together: weight * point overflows or underflows, or the weight underflows, at {}",
                                index_of(src, &shape)
                            ),
                        });
                    }
                }
            }
        }
        self.net = net;
        self.stride = stride;
        self.wscale = scale;
        Ok(())
    }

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

    /// Checks a flat array of parameter rows (`ndir` values each).
    fn check_params(&self, params: &[f64]) -> Result<()> {
        let nd = self.ndir;
        if !params.len().is_multiple_of(nd) {
            return Err(Error::Invalid {
                param: "params".into(),
                message: format!(
                    "must have {nd} values per point, got {} values",
                    params.len()
                ),
            });
        }
        let mut domains = [(0.0, 0.0); 3];
        for (d, dir) in self.directions().iter().enumerate() {
            domains[d] = dir.domain();
        }
        // in parallel and without branches per value, then the first failing
        // chunk is searched again for the message
        let inside = |c: &[f64]| {
            c.chunks_exact(nd).fold(true, |ok, t| {
                t.iter()
                    .zip(&domains)
                    .fold(ok, |ok, (&x, &(lo, hi))| ok & (lo <= x) & (x <= hi))
            })
        };
        let Some(first) = params.par_chunks(CHUNK * nd).position_first(|c| !inside(c)) else {
            return Ok(());
        };
        let start = first * CHUNK;
        for (row, t) in params[start * nd..].chunks_exact(nd).enumerate() {
            let row = start + row;
            for (d, &x) in t.iter().enumerate() {
                let (lo, hi) = domains[d];
                if !(lo <= x && x <= hi) {
                    let at = if nd == 1 {
                        format!("params[{row}]")
                    } else {
                        format!("params[{row}, {d}]")
                    };
                    return self.check_param(d, x, PARAM_NAMES[d], &at);
                }
            }
        }
        Ok(())
    }

    /// Checks one parameter of direction `d`: finite (else `param` is named)
    /// and inside the domain (`at` says where it came from).
    pub(crate) fn check_param(&self, d: usize, value: f64, param: &str, at: &str) -> Result<()> {
        let (lo, hi) = self.dirs[d].domain();
        if lo <= value && value <= hi {
            return Ok(());
        }
        if !value.is_finite() {
            return Err(Error::NonFinite {
                param: param.into(),
                at: at.into(),
                value,
            });
        }
        Err(Error::OutsideDomain {
            name: PARAM_NAMES[d],
            at: at.into(),
            value,
            dir: dir_prefix(self.ndir, d),
            lo,
            hi,
        })
    }

    fn check_deriv(&self, deriv: &[i64]) -> Result<[usize; 3]> {
        let got = || format!("{deriv:?}");
        if deriv.len() != self.ndir {
            return Err(Error::Deriv {
                reason: format!(
                    "must have one order per direction ({} for {})",
                    self.ndir,
                    kind_name(self.ndir)
                ),
                got: got(),
            });
        }
        let mut m = [0usize; 3];
        for (d, &k) in deriv.iter().enumerate() {
            if k < 0 {
                return Err(Error::Deriv {
                    reason: "orders must be non-negative".into(),
                    got: got(),
                });
            }
            if k as usize > MAX_DERIV {
                return Err(Error::Deriv {
                    reason: format!("orders must be at most {MAX_DERIV}"),
                    got: got(),
                });
            }
            m[d] = k as usize;
        }
        Ok(m)
    }

    /// Points at `params`, a flat array of rows of `ndir` parameters.
    /// Returns `dim` values per point.
    ///
    /// # Errors
    /// A parameter that is not finite or outside its direction's domain.
    pub fn evaluate(&self, params: &[f64]) -> Result<Vec<f64>> {
        filled(self.dim * (params.len() / self.ndir), |o| {
            self.evaluate_into(params, o)
        })
    }

    /// [`Self::evaluate`] into `out` (`dim` values per row of `params`): a
    /// slice of `f64`, or of `MaybeUninit<f64>` (memory that need not be
    /// initialised, see [`Slot`]); every value is written once. On error the
    /// contents of `out` are unspecified.
    ///
    /// # Errors
    /// A bad parameter, or an `out` of the wrong length.
    pub fn evaluate_into<T: Slot>(&self, params: &[f64], out: &mut [T]) -> Result<()> {
        self.check_params(params)?;
        self.check_out(out, params.len() / self.ndir * self.dim)?;
        self.scattered(
            params,
            &DerivSet::value(self.is_rational()),
            "evaluate",
            out,
        )
    }

    /// The mixed partial derivative `d^(a+b+c) r / du^a dv^b dw^c` at each row of
    /// `params`, with `deriv = [a, b, c]` (one order per direction).
    ///
    /// Rational splines use the quotient rule (Piegl & Tiller A4.4, generalised
    /// to three directions): all lower derivatives of the homogeneous map are
    /// computed and combined.
    ///
    /// # Errors
    /// A malformed `deriv` or a bad parameter.
    pub fn derivative(&self, params: &[f64], deriv: &[i64]) -> Result<Vec<f64>> {
        filled(self.dim * (params.len() / self.ndir), |o| {
            self.derivative_into(params, deriv, o)
        })
    }

    /// [`Self::derivative`] into `out`, as [`Self::evaluate_into`].
    ///
    /// # Errors
    /// A malformed `deriv`, a bad parameter or an `out` of the wrong length.
    pub fn derivative_into<T: Slot>(
        &self,
        params: &[f64],
        deriv: &[i64],
        out: &mut [T],
    ) -> Result<()> {
        let m = self.check_deriv(deriv)?;
        self.check_params(params)?;
        self.check_out(out, params.len() / self.ndir * self.dim)?;
        if self.is_zero_derivative(m) {
            out.iter_mut().for_each(|o| o.set(0.0));
            return Ok(());
        }
        self.scattered(
            params,
            &DerivSet::derivative(m, self.degrees(), self.is_rational()),
            "derivative",
            out,
        )
    }

    /// The degree of each of the three (padded) directions.
    fn degrees(&self) -> [usize; 3] {
        [0, 1, 2].map(|d| self.dirs[d].degree)
    }

    /// A polynomial spline's derivative of an order above the degree in some
    /// direction is identically zero (a rational one's is not).
    fn is_zero_derivative(&self, m: [usize; 3]) -> bool {
        !self.is_rational() && (0..3).any(|d| m[d] > self.dirs[d].degree)
    }

    /// The Jacobian `J[i][j] = d x_i / d u_j` at each row of `params`:
    /// `dim * ndir` values per point, row-major.
    ///
    /// # Errors
    /// A bad parameter.
    pub fn jacobian(&self, params: &[f64]) -> Result<Vec<f64>> {
        filled(self.dim * params.len(), |o| self.jacobian_into(params, o))
    }

    /// [`Self::jacobian`] into `out`, as [`Self::evaluate_into`].
    ///
    /// # Errors
    /// A bad parameter or an `out` of the wrong length.
    pub fn jacobian_into<T: Slot>(&self, params: &[f64], out: &mut [T]) -> Result<()> {
        self.check_params(params)?;
        self.check_out(out, params.len() / self.ndir * self.dim * self.ndir)?;
        self.scattered(
            params,
            &DerivSet::jacobian(self.ndir, self.is_rational()),
            "jacobian",
            out,
        )
    }

    /// Points (or one mixed derivative) on the tensor grid `grids[0] x grids[1] x ...`,
    /// by the separable method: one basis matrix per direction, contracted one
    /// axis at a time. Returns `prod(len) * dim` values, C order, `u` slowest.
    ///
    /// # Errors
    /// The wrong number of grids, a bad parameter or a malformed `deriv`.
    pub fn evaluate_grid(&self, grids: &[&[f64]], deriv: Option<&[i64]>) -> Result<Vec<f64>> {
        let n = grids.iter().map(|g| g.len()).product::<usize>() * self.dim;
        filled(n, |o| self.evaluate_grid_into(grids, deriv, o))
    }

    /// [`Self::evaluate_grid`] into `out`, as [`Self::evaluate_into`].
    ///
    /// # Errors
    /// As [`Self::evaluate_grid`], or an `out` of the wrong length.
    pub fn evaluate_grid_into<T: Slot>(
        &self,
        grids: &[&[f64]],
        deriv: Option<&[i64]>,
        out: &mut [T],
    ) -> Result<()> {
        if grids.len() != self.ndir {
            return Err(Error::Invalid {
                param: "grid".into(),
                message: format!(
                    "needs one parameter array per direction ({}), got {}",
                    self.ndir,
                    grids.len()
                ),
            });
        }
        let m = match deriv {
            Some(d) => self.check_deriv(d)?,
            None => [0; 3],
        };
        self.check_grids(grids)?;
        self.check_out(
            out,
            grids.iter().map(|g| g.len()).product::<usize>() * self.dim,
        )?;
        if self.is_zero_derivative(m) {
            out.iter_mut().for_each(|o| o.set(0.0));
            return Ok(());
        }
        let set = if m == [0; 3] {
            DerivSet::value(self.is_rational())
        } else {
            DerivSet::derivative(m, self.degrees(), self.is_rational())
        };
        let zero = [0.0];
        let mut g3: [&[f64]; 3] = [&zero, &zero, &zero];
        g3[..self.ndir].copy_from_slice(grids);
        self.grid(g3, &set, out)
    }

    fn check_grids(&self, grids: &[&[f64]]) -> Result<()> {
        for (d, g) in grids.iter().enumerate() {
            for (k, &t) in g.iter().enumerate() {
                self.check_param(d, t, PARAM_NAMES[d], &format!("{}[{k}]", PARAM_NAMES[d]))?;
            }
        }
        Ok(())
    }

    /// Jacobians on the tensor grid of `ndir` parameter arrays, separably and
    /// in one pass (the value and the first derivatives, then the quotient
    /// rule): `dim * ndir` values per grid point, row-major as [`Self::jacobian`].
    ///
    /// # Errors
    /// A bad parameter (the arrays' count is the caller's to get right).
    pub(crate) fn jacobian_grid(&self, grids: &[&[f64]]) -> Result<Vec<f64>> {
        self.check_grids(grids)?;
        let zero = [0.0];
        let mut g3: [&[f64]; 3] = [&zero, &zero, &zero];
        g3[..self.ndir].copy_from_slice(&grids[..self.ndir]);
        let n = grids.iter().map(|g| g.len()).product::<usize>() * self.dim * self.ndir;
        let set = DerivSet::jacobian(self.ndir, self.is_rational());
        filled(n, |o| self.grid(g3, &set, o))
    }

    fn check_out<T>(&self, out: &[T], len: usize) -> Result<()> {
        if out.len() == len {
            Ok(())
        } else {
            Err(Error::Invalid {
                param: "out".into(),
                message: format!("must have {len} values, got {}", out.len()),
            })
        }
    }

    // ----- kernels -------------------------------------------------------

    /// Scattered evaluation of the outputs of `set` at every parameter row, into `out`.
    ///
    /// Each chunk checks its own output while it is in cache; a non-finite
    /// value (possible only for extreme but valid input) is an error, never a
    /// returned NaN.
    ///
    /// The points go in blocks of [`BLOCK`] (in parallel within a block);
    /// between blocks the interrupt hook is asked ([`crate::limits::check_interrupt`]),
    /// so Ctrl-C stops a long call within one block's time.
    fn scattered<T: Slot>(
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
    fn scattered_block<T: Slot>(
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
        let fixed = value && kernels::fits(self);
        let fixed_jac = set.component_major && kernels::fits(self);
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
                        return kernels::value_rows(self, p, out).map(|k| chunk * CHUNK + k);
                    }
                    if fixed_jac {
                        return kernels::jacobian_rows(self, p, out).map(|k| chunk * CHUNK + k);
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
                    kernels::copy_checked(o, out, per_point).map(|k| chunk * CHUNK + k)
                },
            )
            .flatten()
            .min();
        bad
    }

    /// Parameter row `t` (ndir values) as three, padded with zeros, without a
    /// copy of runtime length.
    #[inline(always)]
    fn row3(&self, t: &[f64]) -> [f64; 3] {
        match self.ndir {
            1 => [t[0], 0.0, 0.0],
            2 => [t[0], t[1], 0.0],
            _ => [t[0], t[1], t[2]],
        }
    }

    /// Rows of points: values only, every degree below `MAXP`. Stack arrays
    /// for spans and basis values, the contraction in registers.
    #[inline(always)]
    fn value_rows<const C: usize>(&self, p: &[f64], o: &mut [f64], rational: bool) {
        let nd = self.ndir;
        let dim = self.dim;
        let deg = [
            self.dirs[0].degree,
            self.dirs[1].degree,
            self.dirs[2].degree,
        ];
        let (n2, n3) = (self.dirs[1].n_net(), self.dirs[2].n_net());
        let run = (deg[2] + 1) * C;
        for (t, dst) in p.chunks_exact(nd).zip(o.chunks_exact_mut(dim)) {
            let t3 = self.row3(t);
            let mut nb = [[0.0f64; MAXP]; 3];
            let mut first = [0usize; 3];
            for d in 0..3 {
                if d >= nd {
                    nb[d][0] = 1.0;
                    continue;
                }
                let dir = &self.dirs[d];
                let span = dir.span(t3[d]);
                first[d] = span - deg[d];
                crate::basis::basis_funs_fixed(
                    &dir.knots,
                    span,
                    deg[d],
                    t3[d],
                    dir.inv_row(span),
                    &mut nb[d],
                );
            }
            let mut a = [0.0; C];
            for i in 0..=deg[0] {
                let mut aj = [0.0; C];
                for j in 0..=deg[1] {
                    let base = (((first[0] + i) * n2 + first[1] + j) * n3 + first[2]) * C;
                    let row = &self.net[base..base + run];
                    let mut ak = [0.0; C];
                    for (x, &bw) in row.chunks_exact(C).zip(&nb[2][..=deg[2]]) {
                        for c in 0..C {
                            ak[c] += bw * x[c];
                        }
                    }
                    let bv = nb[1][j];
                    for c in 0..C {
                        aj[c] += bv * ak[c];
                    }
                }
                let bu = nb[0][i];
                for c in 0..C {
                    a[c] += bu * aj[c];
                }
            }
            if rational {
                let w = a[C - 1];
                for x in 0..C - 1 {
                    dst[x] = a[x] / w;
                }
            } else {
                dst[..C].copy_from_slice(&a);
            }
        }
    }

    /// Rows of Jacobians: values and first derivatives of every direction in
    /// one pass over the touched control points (the rows of the net are read
    /// once, not once per derivative), then the quotient rule.
    #[inline(always)]
    fn jacobian_rows<const C: usize>(&self, p: &[f64], o: &mut [f64]) {
        let nd = self.ndir;
        let dim = self.dim;
        let rational = self.is_rational();
        let deg = [
            self.dirs[0].degree,
            self.dirs[1].degree,
            self.dirs[2].degree,
        ];
        let (n2, n3) = (self.dirs[1].n_net(), self.dirs[2].n_net());
        let run = (deg[2] + 1) * C;
        for (t, dst) in p.chunks_exact(nd).zip(o.chunks_exact_mut(dim * nd)) {
            let t3 = self.row3(t);
            // basis values (row 0) and first derivatives (row 1) per direction
            let mut nb = [[[0.0f64; MAXP]; 2]; 3];
            let mut first = [0usize; 3];
            for d in 0..3 {
                if d >= nd {
                    nb[d][0][0] = 1.0;
                    continue;
                }
                let dir = &self.dirs[d];
                let span = dir.span(t3[d]);
                first[d] = span - deg[d];
                let [v, dv] = &mut nb[d];
                crate::basis::basis_and_derivative_fixed(
                    &dir.knots,
                    span,
                    deg[d],
                    t3[d],
                    dir.inv_row(span),
                    v,
                    dv,
                );
            }
            // a: value, du, dv, dw of the homogeneous map
            let mut a = [[0.0; C]; 4];
            for i in 0..=deg[0] {
                let mut aj = [[0.0; C]; 3]; // value, d/dv, d/dw over j
                for j in 0..=deg[1] {
                    let base = (((first[0] + i) * n2 + first[1] + j) * n3 + first[2]) * C;
                    let row = &self.net[base..base + run];
                    let mut k0 = [0.0; C];
                    let mut k1 = [0.0; C];
                    for (k, x) in row.chunks_exact(C).enumerate() {
                        let (b0, b1) = (nb[2][0][k], nb[2][1][k]);
                        for c in 0..C {
                            k0[c] += b0 * x[c];
                            k1[c] += b1 * x[c];
                        }
                    }
                    let (v0, v1) = (nb[1][0][j], nb[1][1][j]);
                    for c in 0..C {
                        aj[0][c] += v0 * k0[c];
                        aj[1][c] += v1 * k0[c];
                        aj[2][c] += v0 * k1[c];
                    }
                }
                let (u0, u1) = (nb[0][0][i], nb[0][1][i]);
                for c in 0..C {
                    a[0][c] += u0 * aj[0][c];
                    a[1][c] += u1 * aj[0][c];
                    a[2][c] += u0 * aj[1][c];
                    a[3][c] += u0 * aj[2][c];
                }
            }
            for d in 0..nd {
                for x in 0..dim {
                    dst[x * nd + d] = if rational {
                        let w = a[0][C - 1];
                        // (A_d - w_d S) / w with S = A / w
                        (a[1 + d][x] - a[1 + d][C - 1] * (a[0][x] / w)) / w
                    } else {
                        a[1 + d][x]
                    };
                }
            }
        }
    }

    /// Rows of points with a single multi-index and output, stride `C`.
    #[inline(always)]
    fn direct_rows<const C: usize>(
        &self,
        p: &[f64],
        set: &DerivSet,
        s: &mut PointScratch,
        o: &mut [f64],
        rational: bool,
    ) {
        let nd = self.ndir;
        let dim = self.dim;
        for (t, dst) in p.chunks_exact(nd).zip(o.chunks_exact_mut(dim)) {
            self.point(self.row3(t), set, s);
            let mut acc = [0.0; C];
            acc.copy_from_slice(&s.hom[..C]);
            if rational {
                let w = acc[C - 1];
                for x in 0..C - 1 {
                    dst[x] = acc[x] / w;
                }
            } else {
                dst[..C].copy_from_slice(&acc);
            }
        }
    }

    /// Rows of points in general: the quotient-rule table of `set`.
    #[inline(always)]
    fn general_rows(
        &self,
        p: &[f64],
        set: &DerivSet,
        s: &mut PointScratch,
        o: &mut [f64],
        per_point: usize,
    ) {
        let nd = self.ndir;
        for (row, t) in p.chunks_exact(nd).enumerate() {
            self.point(self.row3(t), set, s);
            set.finish(
                &s.hom,
                self.stride,
                self.dim,
                self.is_rational(),
                &mut s.res,
                &mut o[row * per_point..(row + 1) * per_point],
            );
        }
    }

    /// Homogeneous derivatives of every multi-index of `set` at one point, into `s.hom`.
    #[inline(always)]
    fn point(&self, t: [f64; 3], set: &DerivSet, s: &mut PointScratch) {
        // padded directions keep span 0 and the basis value 1 set at scratch creation
        let mut spans = [0usize; 3];
        for d in 0..self.ndir {
            let dir = &self.dirs[d];
            let p = dir.degree;
            spans[d] = dir.span(t[d]);
            if set.max[d] == 0 {
                dir.basis_into(spans[d], t[d], &mut s.basis[d], &mut s.ders[d][..p + 1]);
            } else {
                ders_basis_funs(
                    &dir.knots,
                    spans[d],
                    p,
                    t[d],
                    set.max[d],
                    &mut s.basis[d],
                    &mut s.ders[d],
                );
            }
        }
        let [p, q, r] = [
            self.dirs[0].degree,
            self.dirs[1].degree,
            self.dirs[2].degree,
        ];
        let c = self.stride;
        let first = [spans[0] - p, spans[1] - q, spans[2] - r];
        for (mi, m) in set.indices.iter().enumerate() {
            let nu = &s.ders[0][m[0] * (p + 1)..(m[0] + 1) * (p + 1)];
            let nv = &s.ders[1][m[1] * (q + 1)..(m[1] + 1) * (q + 1)];
            let nw = &s.ders[2][m[2] * (r + 1)..(m[2] + 1) * (r + 1)];
            let acc = &mut s.hom[mi * c..(mi + 1) * c];
            // The stride (dim, or dim + 1 when rational) as a constant lets the
            // compiler keep the accumulators in registers and vectorise.
            match c {
                1 => self.contract::<1>(first, nu, nv, nw, acc),
                2 => self.contract::<2>(first, nu, nv, nw, acc),
                3 => self.contract::<3>(first, nu, nv, nw, acc),
                4 => self.contract::<4>(first, nu, nv, nw, acc),
                _ => self.contract_dyn(first, nu, nv, nw, acc, &mut s.tmp),
            }
        }
    }

    /// `acc = sum_ijk nu[i] nv[j] nw[k] P[first + (i, j, k)]`, innermost over the
    /// contiguous w-run of the net, factored so that each level multiplies once.
    #[inline(always)]
    fn contract<const C: usize>(
        &self,
        first: [usize; 3],
        nu: &[f64],
        nv: &[f64],
        nw: &[f64],
        acc: &mut [f64],
    ) {
        let (n2, n3) = (self.dirs[1].n_net(), self.dirs[2].n_net());
        let run = nw.len() * C;
        let mut a = [0.0; C];
        for (i, &bu) in nu.iter().enumerate() {
            let mut aj = [0.0; C];
            for (j, &bv) in nv.iter().enumerate() {
                let base = (((first[0] + i) * n2 + first[1] + j) * n3 + first[2]) * C;
                let row = &self.net[base..base + run];
                let mut ak = [0.0; C];
                for (x, &bw) in row.chunks_exact(C).zip(nw) {
                    for cc in 0..C {
                        ak[cc] += bw * x[cc];
                    }
                }
                for cc in 0..C {
                    aj[cc] += bv * ak[cc];
                }
            }
            for cc in 0..C {
                a[cc] += bu * aj[cc];
            }
        }
        acc.copy_from_slice(&a);
    }

    /// [`Self::contract`] for any stride.
    fn contract_dyn(
        &self,
        first: [usize; 3],
        nu: &[f64],
        nv: &[f64],
        nw: &[f64],
        acc: &mut [f64],
        tmp: &mut [f64],
    ) {
        let (n2, n3) = (self.dirs[1].n_net(), self.dirs[2].n_net());
        let c = self.stride;
        acc.fill(0.0);
        for (i, &bu) in nu.iter().enumerate() {
            for (j, &bv) in nv.iter().enumerate() {
                let base = (((first[0] + i) * n2 + first[1] + j) * n3 + first[2]) * c;
                let row = &self.net[base..base + nw.len() * c];
                tmp.fill(0.0);
                for (x, &bw) in row.chunks_exact(c).zip(nw) {
                    for (t, &y) in tmp.iter_mut().zip(x) {
                        *t += bw * y;
                    }
                }
                let buv = bu * bv;
                for (a, &t) in acc.iter_mut().zip(tmp.iter()) {
                    *a += buv * t;
                }
            }
        }
    }

    /// Separable grid evaluation into `out`; like [`Self::scattered`], a
    /// non-finite result is an error.
    ///
    /// The u values go in blocks of about [`GRID_WORK`] (at least a few rows
    /// per thread); the interrupt hook is asked between blocks.
    fn grid<T: Slot>(&self, grids: [&[f64]; 3], set: &DerivSet, out: &mut [T]) -> Result<()> {
        if out.is_empty() {
            return Ok(());
        }
        let per_u = grids[1].len() * grids[2].len() * set.outputs.len() * self.dim;
        let work_per_u =
            per_u * set.indices.len() * (self.dirs[1].degree + 1) * (self.dirs[2].degree + 1);
        let rows = (GRID_WORK / work_per_u).max(4 * rayon::current_num_threads());
        for (b, (u, o)) in grids[0]
            .chunks(rows)
            .zip(out.chunks_mut(rows * per_u))
            .enumerate()
        {
            if b > 0 {
                crate::limits::check_interrupt()?;
            }
            self.grid_block([u, grids[1], grids[2]], set, o, b * rows)?;
        }
        Ok(())
    }

    /// [`Self::grid`] on the u values `grids[0]`, the first of which is u index `u0`.
    fn grid_block<T: Slot>(
        &self,
        grids: [&[f64]; 3],
        set: &DerivSet,
        out: &mut [T],
        u0: usize,
    ) -> Result<()> {
        let c = self.stride;
        let dim = self.dim;
        let rational = self.is_rational();
        let [mv, mw] = [grids[1].len(), grids[2].len()];
        let per_point = set.outputs.len() * dim;
        if out.is_empty() {
            return Ok(());
        }
        // One basis matrix per direction and derivative order: spans[d][a], vals[d][(a * (max+1) + k) * (p+1) + i].
        let mats: Vec<BasisMatrix> = (0..3)
            .map(|d| BasisMatrix::new(&self.dirs[d], grids[d], set.max[d]))
            .collect();
        let [n2, n3] = [self.dirs[1].n_net(), self.dirs[2].n_net()];
        let [p, r] = [self.dirs[0].degree, self.dirs[2].degree];
        let nset = set.indices.len();
        // A single multi-index with a single output (a value, or one derivative of a
        // polynomial spline) needs no quotient-rule table: contract and divide in place.
        let fused = nset == 1 && set.outputs.len() == 1 && c <= 4;
        let hom_len = if fused { 0 } else { nset * mv * mw * c };
        let bad = out
            .par_chunks_mut(mv * mw * per_point)
            .enumerate()
            .map_init(
                || {
                    (
                        Vec::with_capacity(n2 * n3 * c), // t1: net contracted along u
                        Vec::with_capacity(mv * n3 * c), // t2: then along v
                        vec![0.0; hom_len],              // hom: then along w, per multi-index
                        vec![0.0; nset * c],
                        vec![0.0; nset * dim],
                        vec![0.0; if fused { 0 } else { mv * mw * per_point }],
                    )
                },
                |(t1, t2, hom, pt, res, buf), (a, out)| {
                    let su = mats[0].spans[a];
                    for (mi, m) in set.indices.iter().enumerate() {
                        // u: t1[j, k, :] = sum_i Bu[a, i] P[su - p + i, j, k, :]
                        // v: t2[b, k, :] = sum_j Bv[b, j] t1[sv - q + j, k, :]
                        let bu = mats[0].row(a, m[0]);
                        let (slab, run) = (n2 * n3 * c, n3 * c);
                        kernels::grid_uv(&self.net, bu, su - p, slab, &mats[1], m[1], run, t1, t2);
                        // w: hom[mi, b, g, :] = sum_k Bw[g, k] t2[b, sw - r + k, :]
                        if fused {
                            // one multi-index, one output: contract and finish straight into `o`
                            return kernels::grid_w(
                                c, t2, &mats[2], m[2], mv, n3, r, rational, out,
                            )
                            .map(|k| (a, k));
                        }
                        let hom = &mut hom[mi * mv * mw * c..(mi + 1) * mv * mw * c];
                        kernels::grid_w_hom(c, t2, &mats[2], m[2], mv, n3, hom);
                    }
                    simd::dispatch(GridTail {
                        set,
                        hom,
                        pt,
                        res,
                        o: &mut buf[..],
                        out,
                        mv,
                        mw,
                        c,
                        dim,
                        rational,
                    })
                    .map(|k| (a, k))
                },
            )
            .flatten()
            .min();
        match bad {
            None => Ok(()),
            Some((a, k)) => {
                let (b, g) = (k / mw, k % mw);
                let idx = [u0 + a, b, g];
                let at = (0..self.ndir)
                    .map(|d| format!("{}[{}]", PARAM_NAMES[d], idx[d]))
                    .collect::<Vec<_>>()
                    .join(", ");
                Err(Error::Overflow {
                    what: "evaluate_grid",
                    at,
                })
            }
        }
    }
}

/// The general scattered kernels on one chunk of points (values, Jacobians
/// and derivatives of every degree; see [`TensorSpline::scattered_block`]),
/// as a [`Kernel`]: compiled for each instruction set, with the row
/// functions inlined.
struct GeneralRows<'a> {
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

/// The end of a grid row that is not fused: each point's homogeneous
/// derivatives `hom` (per multi-index, `mv * mw` points of stride `c`) turned
/// into its outputs by `set` (the quotient rule when rational), into the
/// buffer `o`, then copied to `out` and checked, as a [`Kernel`]. The first
/// point that is not finite.
struct GridTail<'a, T> {
    set: &'a DerivSet,
    hom: &'a [f64],
    pt: &'a mut [f64],
    res: &'a mut [f64],
    o: &'a mut [f64],
    out: &'a mut [T],
    mv: usize,
    mw: usize,
    c: usize,
    dim: usize,
    rational: bool,
}

impl<T: Slot> Kernel for GridTail<'_, T> {
    type Output = Option<usize>;
    #[inline(always)]
    fn run<const F: bool>(self) -> Option<usize> {
        let GridTail {
            set,
            hom,
            pt,
            res,
            o,
            out,
            mv,
            mw,
            c,
            dim,
            rational,
        } = self;
        let per_point = set.outputs.len() * dim;
        for bi in 0..mv {
            for g in 0..mw {
                for mi in 0..set.indices.len() {
                    let base = (mi * mv * mw + bi * mw + g) * c;
                    pt[mi * c..(mi + 1) * c].copy_from_slice(&hom[base..base + c]);
                }
                let off = (bi * mw + g) * per_point;
                set.finish(pt, c, dim, rational, res, &mut o[off..off + per_point]);
            }
        }
        kernels::copy_checked(o, out, per_point)
    }
}

/// Basis values (and derivatives) of one direction at every grid parameter.
struct BasisMatrix {
    spans: Vec<usize>,
    vals: Vec<f64>,
    p1: usize,
    rows: usize,
}

impl BasisMatrix {
    fn new(dir: &Direction, ts: &[f64], max: usize) -> Self {
        let p1 = dir.degree + 1;
        let rows = max + 1;
        let mut s = BasisScratch::new(dir.degree);
        let mut spans = Vec::with_capacity(ts.len());
        let mut vals = vec![0.0; ts.len() * rows * p1];
        for (a, &t) in ts.iter().enumerate() {
            let span = dir.span(t);
            spans.push(span);
            ders_basis_funs(
                &dir.knots,
                span,
                dir.degree,
                t,
                max,
                &mut s,
                &mut vals[a * rows * p1..(a + 1) * rows * p1],
            );
        }
        Self {
            spans,
            vals,
            p1,
            rows,
        }
    }
    fn row(&self, a: usize, k: usize) -> &[f64] {
        let o = (a * self.rows + k) * self.p1;
        &self.vals[o..o + self.p1]
    }
}

/// Per-thread work space for scattered evaluation.
struct PointScratch {
    basis: [BasisScratch; 3],
    ders: [Vec<f64>; 3],
    hom: Vec<f64>,
    tmp: Vec<f64>,
    res: Vec<f64>,
}

impl PointScratch {
    fn new(s: &TensorSpline, set: &DerivSet) -> Self {
        let mk = |d: usize| vec![0.0; (set.max[d] + 1) * (s.dirs[d].degree + 1)];
        let mut ders = [mk(0), mk(1), mk(2)];
        for der in ders.iter_mut().skip(s.ndir) {
            der[0] = 1.0; // the single basis function of a padded direction
        }
        Self {
            basis: [
                BasisScratch::new(s.dirs[0].degree),
                BasisScratch::new(s.dirs[1].degree),
                BasisScratch::new(s.dirs[2].degree),
            ],
            ders,
            hom: vec![0.0; set.indices.len() * s.stride],
            tmp: vec![0.0; s.stride],
            res: vec![0.0; set.indices.len() * s.dim],
        }
    }
}

/// A downward-closed set of derivative multi-indices in lexicographic order,
/// which of them are returned, and the quotient-rule table that turns the
/// homogeneous derivatives into those of the rational map.
#[derive(Debug, Clone)]
struct DerivSet {
    indices: Vec<[usize; 3]>,
    max: [usize; 3],
    /// Positions in `indices` of the returned multi-indices.
    outputs: Vec<usize>,
    /// Write outputs component-major (`out[c * n_out + o]`), as a Jacobian wants.
    component_major: bool,
    /// For each multi-index m: (position of l, position of m - l, binomial(m, l)) for 0 < l <= m.
    terms: Vec<Vec<(usize, usize, f64)>>,
    /// A rational derivative's set is the whole box `0..=m`; its quotient rule
    /// runs over the box directly (see [`QuotientBox`]) instead of `terms`.
    quotient_box: Option<QuotientBox>,
}

/// The quotient rule over the box `0..=m` of a rational derivative. The
/// homogeneous derivatives of an order above the degree in some direction are
/// exactly zero, so the sum for `S^(k)` runs over `0 < l <= min(k, degree)`
/// only: at most `prod(degree + 1)` terms per multi-index, not `prod(k + 1)`,
/// and no table (order (32, 32, 32) of a quadratic NURBS needed 1.8e8 stored
/// terms, 6 GB).
#[derive(Debug, Clone)]
struct QuotientBox {
    m: [usize; 3],
    degree: [usize; 3],
    /// Pascal's triangle up to `max(m)`, row-major with stride `n = max(m) + 1`
    /// (exact: C(32, 16) < 2^53).
    binom: Vec<f64>,
    n: usize,
}

impl QuotientBox {
    fn new(m: [usize; 3], degree: [usize; 3]) -> Self {
        let n = m.iter().copied().max().unwrap_or(0) + 1;
        let mut binom = vec![0.0; n * n];
        for a in 0..n {
            binom[a * n] = 1.0;
            for b in 1..=a {
                binom[a * n + b] = binom[(a - 1) * n + b - 1] + binom[(a - 1) * n + b];
            }
        }
        Self {
            m,
            degree,
            binom,
            n,
        }
    }

    /// `S^(k) = (A^(k) - sum_{0 < l <= min(k, degree)} C(k, l) w^(l) S^(k-l)) / w^(0)`
    /// for every k of the box in lexicographic order, into `res` (`dim` per k).
    #[inline(always)]
    fn finish(&self, hom: &[f64], c: usize, dim: usize, res: &mut [f64]) {
        let [m0, m1, m2] = self.m;
        let [p0, p1, p2] = self.degree;
        let n = self.n;
        let pos = |a: usize, b: usize, g: usize| (a * (m1 + 1) + b) * (m2 + 1) + g;
        let w0 = hom[dim];
        for a in 0..=m0 {
            for b in 0..=m1 {
                for g in 0..=m2 {
                    let k = pos(a, b, g);
                    for x in 0..dim {
                        res[k * dim + x] = hom[k * c + x];
                    }
                    for la in 0..=a.min(p0) {
                        for lb in 0..=b.min(p1) {
                            for lg in 0..=g.min(p2) {
                                if la + lb + lg == 0 {
                                    continue;
                                }
                                let wl = hom[pos(la, lb, lg) * c + dim];
                                let coef = self.binom[a * n + la]
                                    * self.binom[b * n + lb]
                                    * self.binom[g * n + lg]
                                    * wl;
                                let r = pos(a - la, b - lb, g - lg);
                                for x in 0..dim {
                                    res[k * dim + x] -= coef * res[r * dim + x];
                                }
                            }
                        }
                    }
                    for x in 0..dim {
                        res[k * dim + x] /= w0;
                    }
                }
            }
        }
    }
}

fn binomial(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

impl DerivSet {
    fn build(
        mut indices: Vec<[usize; 3]>,
        outputs: Vec<[usize; 3]>,
        component_major: bool,
        rational: bool,
    ) -> Self {
        indices.sort();
        indices.dedup();
        let pos = |m: &[usize; 3], idx: &[[usize; 3]]| idx.binary_search(m).ok();
        let mut max = [0usize; 3];
        for m in &indices {
            for d in 0..3 {
                max[d] = max[d].max(m[d]);
            }
        }
        let mut terms = Vec::with_capacity(indices.len());
        if rational {
            for m in &indices {
                let mut t = Vec::new();
                for l in &indices {
                    if *l != [0, 0, 0] && (0..3).all(|d| l[d] <= m[d]) {
                        let rest = [m[0] - l[0], m[1] - l[1], m[2] - l[2]];
                        if let (Some(li), Some(ri)) = (pos(l, &indices), pos(&rest, &indices)) {
                            let coef =
                                binomial(m[0], l[0]) * binomial(m[1], l[1]) * binomial(m[2], l[2]);
                            t.push((li, ri, coef));
                        }
                    }
                }
                terms.push(t);
            }
        }
        let outputs = outputs.iter().filter_map(|m| pos(m, &indices)).collect();
        Self {
            indices,
            max,
            outputs,
            component_major,
            terms,
            quotient_box: None,
        }
    }

    fn value(rational: bool) -> Self {
        Self::build(vec![[0, 0, 0]], vec![[0, 0, 0]], false, rational)
    }

    /// The derivative `m`: for a rational spline every multi-index of the box
    /// `0..=m` (lexicographic), combined by [`QuotientBox`].
    fn derivative(m: [usize; 3], degree: [usize; 3], rational: bool) -> Self {
        if !rational {
            return Self::build(vec![m], vec![m], false, false);
        }
        let mut indices = Vec::with_capacity((m[0] + 1) * (m[1] + 1) * (m[2] + 1));
        for a in 0..=m[0] {
            for b in 0..=m[1] {
                for c in 0..=m[2] {
                    indices.push([a, b, c]);
                }
            }
        }
        Self {
            outputs: vec![indices.len() - 1],
            terms: Vec::new(),
            indices,
            max: m,
            component_major: false,
            quotient_box: Some(QuotientBox::new(m, degree)),
        }
    }

    fn jacobian(ndir: usize, rational: bool) -> Self {
        let units: Vec<[usize; 3]> = (0..ndir)
            .map(|d| {
                let mut e = [0; 3];
                e[d] = 1;
                e
            })
            .collect();
        let mut indices = units.clone();
        if rational {
            indices.push([0, 0, 0]);
        }
        Self::build(indices, units, true, rational)
    }

    /// Turns the homogeneous derivatives `hom` (stride `c` per multi-index) into
    /// the requested derivatives of the spline, written to `out`.
    #[inline(always)]
    fn finish(
        &self,
        hom: &[f64],
        c: usize,
        dim: usize,
        rational: bool,
        res: &mut [f64],
        out: &mut [f64],
    ) {
        if let (true, Some(qb)) = (rational, &self.quotient_box) {
            qb.finish(hom, c, dim, res);
        } else if rational {
            // S^(m) = (A^(m) - sum_{0<l<=m} C(m,l) w^(l) S^(m-l)) / w^(0), in lexicographic order
            let w0 = hom[dim];
            for (mi, terms) in self.terms.iter().enumerate() {
                for x in 0..dim {
                    let mut v = hom[mi * c + x];
                    for &(li, ri, coef) in terms {
                        v -= coef * hom[li * c + dim] * res[ri * dim + x];
                    }
                    res[mi * dim + x] = v / w0;
                }
            }
        } else {
            for mi in 0..self.indices.len() {
                res[mi * dim..(mi + 1) * dim].copy_from_slice(&hom[mi * c..mi * c + dim]);
            }
        }
        let n_out = self.outputs.len();
        for (o, &mi) in self.outputs.iter().enumerate() {
            for x in 0..dim {
                let v = res[mi * dim + x];
                if self.component_major {
                    out[x * n_out + o] = v;
                } else {
                    out[o * dim + x] = v;
                }
            }
        }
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

#[cfg(test)]
mod tests {
    use super::test_support::{gapped_knots, wavy_solid};
    use super::*;
    use proptest::prelude::*;

    /// The grid Jacobian (one separable pass, quotient rule per point) equals
    /// the scattered Jacobian at every grid point, polynomial and rational,
    /// open and closed, including the knots and the domain ends.
    #[test]
    fn grid_jacobian_equals_scattered() {
        for (rational, closed, degree) in [
            (false, false, 3),
            (true, false, 2),
            (true, true, 3),
            (true, false, 5),
        ] {
            let s = wavy_solid(6, degree, rational, [false, closed, false]);
            let g: Vec<Vec<f64>> = s
                .directions()
                .iter()
                .map(|d| {
                    let (lo, hi) = d.domain();
                    (0..9)
                        .map(|i| lo + (hi - lo) * f64::from(i) / 8.0)
                        .collect()
                })
                .collect();
            let refs: Vec<&[f64]> = g.iter().map(Vec::as_slice).collect();
            let grid = s.jacobian_grid(&refs).unwrap();
            let mut rows = Vec::new();
            for a in &g[0] {
                for b in &g[1] {
                    for c in &g[2] {
                        rows.extend([*a, *b, *c]);
                    }
                }
            }
            let want = s.jacobian(&rows).unwrap();
            assert_eq!(grid.len(), want.len());
            let mag = want.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            for (k, (x, y)) in grid.iter().zip(&want).enumerate() {
                assert!(
                    (x - y).abs() <= 1e-12 * mag,
                    "{k}: {x} vs {y} (rational {rational}, closed {closed}, degree {degree})"
                );
            }
        }
    }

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

#[cfg(test)]
mod basis_path_tests {
    use super::*;
    use crate::basis::{basis_and_derivative_fixed, ders_basis_funs, BasisScratch};
    use proptest::prelude::*;

    proptest! {
        /// The fused value-and-derivative recurrence equals Piegl & Tiller A2.3.
        #[test]
        fn fused_first_derivatives_equal_a23(gaps in prop::collection::vec(1u8..4, 1..12), p in 0usize..6, f in 0.0f64..=1.0) {
            let knots = super::test_support::gapped_knots(&gaps, p, 0.3, 0.7);
            let n = knots.len() - p - 1;
            prop_assume!(n > p);
            let d = Direction::new(p, knots.clone(), n, false);
            let (lo, hi) = d.domain();
            let t = lo + f * (hi - lo);
            let span = d.span(t);
            let (mut v, mut dv) = ([0.0; MAXP], [0.0; MAXP]);
            basis_and_derivative_fixed(&knots, span, p, t, d.inv_row(span), &mut v, &mut dv);
            let mut want = vec![0.0; 2 * (p + 1)];
            ders_basis_funs(&knots, span, p, t, 1, &mut BasisScratch::new(p), &mut want);
            for r in 0..=p {
                prop_assert!((v[r] - want[r]).abs() <= 1e-14);
                prop_assert!((dv[r] - want[p + 1 + r]).abs() <= 1e-12 * (1.0 + want[p + 1 + r].abs()));
            }
        }
    }
}
