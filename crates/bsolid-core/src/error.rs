//! The one error type of the core.
//!
//! Every user mistake that can reach the core becomes one variant of [`Error`](enum@Error),
//! carrying the values involved. Messages are lowercase without a final period
//! and say what was expected and what came, so that the Python binding can show
//! them unchanged as `ValueError`.

use thiserror::Error;

/// Result alias used throughout the core.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// A parametric direction as a message names it.
///
/// Its `Display` is the subject of a sentence: `"u-direction"`,
/// `"v-direction"`, `"w-direction"` for a surface or a solid, `"the curve"`
/// for a curve (which has one direction, so naming it would only confuse),
/// and `"the spline"` for a knot vector checked on its own. [`Dir::attr`] is
/// the same word in front of a noun (`"the curve's knots"`, `"v-direction
/// knots"`, `"knots"`) and [`Dir::domain`] the direction's domain in the
/// middle of a sentence.
///
/// # Examples
/// ```
/// use bsolid_core::Dir;
/// assert_eq!(Dir::of(3, 1).to_string(), "v-direction");
/// assert_eq!(Dir::of(1, 0).to_string(), "the curve");
/// assert_eq!(format!("{}knots", Dir::of(1, 0).attr()), "the curve's knots");
/// assert_eq!(format!("{}knots", Dir::of(2, 0).attr()), "u-direction knots");
/// assert_eq!(Dir::of(2, 1).domain().to_string(), "the v-direction domain");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Dir {
    /// The one direction of a curve.
    Curve,
    /// Direction 0, 1 or 2 (u, v, w) of a surface or a solid.
    Axis(usize),
    /// A knot vector or a basis function given on its own, outside any spline.
    Bare,
}

impl Dir {
    /// Direction `axis` of a spline with `ndir` directions.
    pub fn of(ndir: usize, axis: usize) -> Dir {
        if ndir == 1 {
            Dir::Curve
        } else {
            Dir::Axis(axis.min(2))
        }
    }

    /// The direction in front of a noun, with its trailing space.
    pub fn attr(self) -> impl std::fmt::Display {
        DirWord(self, Form::Attr)
    }

    /// "the ... domain" in the middle of a sentence.
    pub fn domain(self) -> impl std::fmt::Display {
        DirWord(self, Form::Domain)
    }
}

const AXIS_NAMES: [&str; 3] = ["u", "v", "w"];

impl std::fmt::Display for Dir {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Dir::Curve => f.write_str("the curve"),
            Dir::Axis(a) => write!(f, "{}-direction", AXIS_NAMES[(*a).min(2)]),
            Dir::Bare => f.write_str("the spline"),
        }
    }
}

#[derive(Clone, Copy)]
enum Form {
    Attr,
    Domain,
}

struct DirWord(Dir, Form);

impl std::fmt::Display for DirWord {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match (self.0, self.1) {
            (Dir::Curve, Form::Attr) => f.write_str("the curve's "),
            (Dir::Axis(_), Form::Attr) => write!(f, "{} ", self.0),
            (Dir::Bare, Form::Attr) => Ok(()),
            (Dir::Curve, Form::Domain) => f.write_str("the curve's domain"),
            (Dir::Axis(_), Form::Domain) => write!(f, "the {} domain", self.0),
            (Dir::Bare, Form::Domain) => f.write_str("the domain"),
        }
    }
}

/// "a curve", "a surface" or "a solid".
fn kind(ndir: &usize) -> &'static str {
    match ndir {
        1 => "a curve",
        2 => "a surface",
        _ => "a solid",
    }
}

/// How two splines to be joined differ ([`Error::Incompatible`]).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Mismatch {
    /// Different numbers of directions.
    Directions {
        /// The first item's.
        first: usize,
        /// This item's.
        this: usize,
    },
    /// Different degrees in one direction.
    Degree {
        /// The direction.
        dir: Dir,
        /// The first item's.
        first: usize,
        /// This item's.
        this: usize,
    },
    /// Closed in one and open in the other.
    Closed {
        /// The direction.
        dir: Dir,
        /// The first item's.
        first: bool,
        /// This item's.
        this: bool,
    },
    /// Different knot vectors.
    Knots {
        /// The direction.
        dir: Dir,
    },
}

impl std::fmt::Display for Mismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Mismatch::Directions { first, this } => {
                write!(f, "it has {this} directions, item 0 has {first}")
            }
            Mismatch::Degree { dir, first, this } => {
                write!(f, "its {}degree is {this}, item 0's is {first}", dir.attr())
            }
            Mismatch::Closed { dir, first, this } => write!(
                f,
                "its {}closed flag is {this}, item 0's is {first}",
                dir.attr()
            ),
            Mismatch::Knots { dir } => {
                write!(f, "its {}knots differ from item 0's", dir.attr())
            }
        }
    }
}

/// Every way an input can be rejected, and the few ways a computation can
/// stop (a size above the limit, an allocation refused, an interrupt, a
/// broken internal invariant).
///
/// The Python binding maps [`Error::OutOfMemory`] to `MemoryError`,
/// [`Error::Interrupted`] to `KeyboardInterrupt`, [`Error::Internal`] to
/// `RuntimeError`, and every other variant (the user's mistakes, a size above
/// the limit included) to `ValueError`.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum Error {
    /// An array has the wrong number of axes or the wrong extent along one.
    #[error("{param} must have {expected}, got shape {}", fmt_shape(got))]
    Shape {
        /// Name of the argument, e.g. `control_points`.
        param: String,
        /// What the shape should have been, in words.
        expected: String,
        /// The shape received.
        got: Vec<usize>,
    },
    /// A flat buffer whose length does not match the shape it comes with.
    #[error(
        "{param} has {got} values, but its shape {} needs {expected}",
        fmt_shape(shape)
    )]
    DataLength {
        /// Name of the argument.
        param: String,
        /// The shape it was given with.
        shape: Vec<usize>,
        /// The number of values that shape needs.
        expected: usize,
        /// The number of values received.
        got: usize,
    },
    /// A flat list of points whose length is not a multiple of the point size.
    #[error("{param} must have {per} values per point, got {got} values")]
    ValuesPerPoint {
        /// Name of the argument, e.g. `points`.
        param: String,
        /// Values per point.
        per: usize,
        /// Values received.
        got: usize,
    },
    /// A list that needs one entry per parametric direction.
    #[error("{param} must have one {item} per direction ({ndir}), got {got}")]
    PerDirection {
        /// Name of the argument.
        param: String,
        /// What each entry is, e.g. `count`.
        item: &'static str,
        /// The number of directions.
        ndir: usize,
        /// The number of entries received.
        got: usize,
    },
    /// A number that must be finite is NaN or infinite.
    #[error("{param} must be finite, got {value} at {at}", value = Num(*value))]
    NonFinite {
        /// Name of the argument.
        param: String,
        /// The index where the value sits, e.g. `[2, 0, 1]`.
        at: String,
        /// The offending value.
        value: f64,
    },
    /// A weight that is zero, negative or NaN.
    #[error("weights must be positive, got {value} at {at}", value = Num(*value))]
    NonPositiveWeight {
        /// The index where the weight sits.
        at: String,
        /// The offending weight.
        value: f64,
    },
    /// A number that must be positive and finite.
    #[error("{param} must be positive and finite, got {}", Num(*value))]
    NotPositive {
        /// Name of the argument.
        param: String,
        /// The value received.
        value: f64,
    },
    /// A number that must be finite and at least 0.
    #[error("{param} must be finite and at least 0, got {}", Num(*value))]
    Negative {
        /// Name of the argument.
        param: String,
        /// The value received.
        value: f64,
    },
    /// An integer below its minimum (a count of zero, a negative `times`).
    #[error("{param} must be at least {min}, got {value}")]
    BelowMinimum {
        /// Name of the argument.
        param: String,
        /// The smallest valid value.
        min: i64,
        /// The value received.
        value: i64,
    },
    /// An integer above its maximum.
    #[error("{param} must be at most {max}, got {value}")]
    AboveMaximum {
        /// Name of the argument.
        param: String,
        /// The largest valid value.
        max: i64,
        /// The value received.
        value: i64,
    },
    /// A list with fewer items than the operation needs.
    #[error("{param} must hold at least {min} {item}, got {got}")]
    TooFewItems {
        /// Name of the argument.
        param: String,
        /// The smallest valid count.
        min: usize,
        /// What the items are, plural, e.g. `sections`.
        item: &'static str,
        /// The count received.
        got: usize,
    },
    /// A number outside a fixed interval, e.g. an angle outside `(0, 2 pi]`.
    #[error("{param} must be in {interval}, got {}", Num(*value))]
    NotInInterval {
        /// Name of the argument.
        param: String,
        /// The interval, as written in the message.
        interval: &'static str,
        /// The value received.
        value: f64,
    },
    /// An inner radius that is negative or not below the outer one.
    #[error("{param} must satisfy 0 <= {param} < {outer_param} = {}, got {}", Num(*outer), Num(*value))]
    InnerRadius {
        /// Name of the inner radius.
        param: &'static str,
        /// Name of the radius it must stay below.
        outer_param: &'static str,
        /// That radius.
        outer: f64,
        /// The inner radius received.
        value: f64,
    },
    /// A length that must be smaller than another one.
    #[error("{param} must be smaller than {bound_param} = {}, got {}", Num(*bound), Num(*value))]
    NotSmaller {
        /// Name of the argument.
        param: &'static str,
        /// Name of the bound.
        bound_param: &'static str,
        /// The bound.
        bound: f64,
        /// The value received.
        value: f64,
    },
    /// A vector that must not be zero.
    #[error("{param} must be a non-zero vector, got {}", fmt_vector(value))]
    ZeroVector {
        /// Name of the argument.
        param: String,
        /// The vector received.
        value: Vec<f64>,
    },
    /// Values that must increase strictly.
    #[error("{param} must be strictly increasing, got {param}[{index}] = {} >= {param}[{next}] = {}", Num(*a), Num(*b), next = index + 1)]
    NotIncreasing {
        /// Name of the argument.
        param: String,
        /// Position of the first value of the pair.
        index: usize,
        /// `param[index]`.
        a: f64,
        /// `param[index + 1]`.
        b: f64,
    },
    /// A direction index that the spline does not have.
    #[error("direction must be {}, got {value}", direction_choices(*ndir))]
    NoSuchDirection {
        /// The index received.
        value: i64,
        /// The spline's number of directions.
        ndir: usize,
    },
    /// An operation called on a spline of the wrong kind.
    #[error("{op} needs {expected}, got {} in {dim}-D", kind(ndir))]
    NeedsKind {
        /// The operation, e.g. `iso`.
        op: &'static str,
        /// The kinds it takes, e.g. `a surface or a solid`.
        expected: &'static str,
        /// The spline's number of directions.
        ndir: usize,
        /// The spline's physical dimension.
        dim: usize,
    },
    /// A spline argument of the wrong kind.
    #[error("{param} must be {expected}, got {} in {dim}-D", kind(ndir))]
    WrongKind {
        /// Name of the argument, e.g. `path`.
        param: String,
        /// The kinds it takes, e.g. `a curve in 2-D or 3-D`.
        expected: &'static str,
        /// Its number of directions.
        ndir: usize,
        /// Its physical dimension.
        dim: usize,
    },
    /// Splines to be joined (ruled, lofted) that do not match.
    #[error("{param}: item {index} does not match item 0 ({mismatch}); make them compatible with elevate_degree and refine first")]
    Incompatible {
        /// Name of the argument holding the splines.
        param: &'static str,
        /// The first item that differs from item 0.
        index: usize,
        /// How it differs.
        mismatch: Mismatch,
    },
    /// A rotation asked for in a dimension or with an axis that does not fit.
    #[error("{}", rotation_message(*dim, *axis))]
    RotationAxis {
        /// The points' dimension.
        dim: usize,
        /// The number of axis components given (`None`: no axis).
        axis: Option<usize>,
    },
    /// A matrix of the wrong size for the points it maps.
    #[error("matrix must be {dim} x {dim} or {n} x {n} for points of dimension {dim}, got {got}", n = dim + 1)]
    MatrixSize {
        /// The points' dimension.
        dim: usize,
        /// The size received, e.g. `2 x 3` or `8 values`.
        got: String,
    },
    /// A `(dim + 1) x (dim + 1)` matrix whose last row is not `0 ... 0 1`.
    #[error("matrix must be affine: its last row must be (0, ..., 0, 1), got {} (a projective map would change the weights)", fmt_vector(last_row))]
    NotAffine {
        /// The last row received.
        last_row: Vec<f64>,
    },
    /// A negative degree.
    #[error("{}degree must be a non-negative integer, got {degree}", dir.attr())]
    NegativeDegree {
        /// The direction.
        dir: Dir,
        /// The degree received.
        degree: i64,
    },
    /// A degree above [`crate::limits::MAX_DEGREE`].
    #[error("{}degree must be at most {max}, got {degree}", dir.attr())]
    DegreeAboveMax {
        /// The direction.
        dir: Dir,
        /// The degree asked for.
        degree: i64,
        /// The maximum.
        max: usize,
    },
    /// A degree that the number of control points cannot carry.
    #[error("{}degree {degree} needs at least {needed} control points, got {n}", dir.attr())]
    DegreeTooHigh {
        /// The direction.
        dir: Dir,
        /// The degree asked for.
        degree: i64,
        /// `degree + 1`.
        needed: i64,
        /// The number of control points in that direction.
        n: usize,
    },
    /// Degree elevation of a piecewise-constant direction with several pieces.
    #[error("{dir} has degree 0 with {pieces} pieces: a piecewise-constant spline is discontinuous, and elevating it would need knots of multiplicity degree + 1")]
    ElevateDiscontinuous {
        /// The direction.
        dir: Dir,
        /// Its number of control points (pieces).
        pieces: usize,
    },
    /// Knots given without a degree, in a count that implies no valid degree.
    #[error("{}degree cannot be inferred from {count} knots and {n} control points ({rule})", dir.attr())]
    CannotInferDegree {
        /// The direction.
        dir: Dir,
        /// Number of knots received.
        count: usize,
        /// Number of control points.
        n: usize,
        /// The relation that failed.
        rule: &'static str,
    },
    /// The wrong number of knots for the control points and degree.
    #[error(
        "{dir} has {n} control points and degree {degree}, so it needs {expected} knots, got {got}"
    )]
    KnotCount {
        /// The direction.
        dir: Dir,
        /// Number of control points.
        n: usize,
        /// Degree.
        degree: usize,
        /// Expected knot count.
        expected: usize,
        /// Received knot count.
        got: usize,
    },
    /// Too few knots for a basis function of the degree.
    #[error(
        "knots must have at least degree + 2 = {needed} values for degree {degree}, got {got}"
    )]
    TooFewKnots {
        /// The degree.
        degree: usize,
        /// `degree + 2`.
        needed: usize,
        /// Knots received.
        got: usize,
    },
    /// Knots that decrease somewhere.
    #[error("{}knots must be non-decreasing, got knots[{index}] = {a} > knots[{next}] = {b}", dir.attr(), next = index + 1, a = Num(*a), b = Num(*b))]
    DecreasingKnots {
        /// The direction.
        dir: Dir,
        /// Position of the first knot of the decreasing pair.
        index: usize,
        /// `knots[index]`.
        a: f64,
        /// `knots[index + 1]`.
        b: f64,
    },
    /// Knots whose span `last - first` overflows float64.
    #[error("{}knots must span a finite width, but {} - {} overflows float64", dir.attr(), Num(*last), Num(*first))]
    KnotWidth {
        /// The direction.
        dir: Dir,
        /// The first knot.
        first: f64,
        /// The last knot.
        last: f64,
    },
    /// A knot repeated more often than the degree allows.
    #[error("{}knot {value} has multiplicity {multiplicity}, but {place} knots may repeat at most {max} times for degree {degree}", dir.attr(), value = Num(*value))]
    Multiplicity {
        /// The direction.
        dir: Dir,
        /// The repeated knot value.
        value: f64,
        /// How often it occurs.
        multiplicity: usize,
        /// `"end"` or `"interior"`.
        place: &'static str,
        /// The allowed maximum.
        max: usize,
        /// The degree.
        degree: usize,
    },
    /// Knot insertion that would repeat a knot more often than the degree allows.
    #[error("{param}: {}knot {value} would have multiplicity {total} ({existing} + {added} inserted), but {place} knots may repeat at most {max} times for degree {degree}", dir.attr(), value = Num(*value), total = *existing as u128 + *added as u128)]
    MultiplicityExceeded {
        /// The argument that asked for the insertions (`values` or `times`).
        param: &'static str,
        /// The direction.
        dir: Dir,
        /// The knot value.
        value: f64,
        /// Its multiplicity before.
        existing: usize,
        /// How many copies were asked for.
        added: u64,
        /// `"end"` or `"interior"`.
        place: &'static str,
        /// The allowed maximum.
        max: usize,
        /// The degree.
        degree: usize,
    },
    /// A parametric domain of zero length.
    #[error("{}knots give an empty domain [knots[{lo_index}], knots[{hi_index}]] = [{lo}, {hi}]", dir.attr(), lo = Num(*lo), hi = Num(*hi))]
    EmptyDomain {
        /// The direction.
        dir: Dir,
        /// Index of the first domain knot (the degree).
        lo_index: usize,
        /// Index of the last domain knot.
        hi_index: usize,
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// Knots of a closed direction whose spacing does not repeat.
    #[error("{dir} is closed, so its knots must be periodic: the spacing knots[{j1}] - knots[{i}] = {d1} must equal knots[{j2}] - knots[{i2}] = {d2}", j1 = i + 1, j2 = i2 + 1, d1 = Num(*d1), d2 = Num(*d2))]
    NotPeriodic {
        /// The direction.
        dir: Dir,
        /// First interval start index.
        i: usize,
        /// Length of the first interval.
        d1: f64,
        /// Start of the interval one period later.
        i2: usize,
        /// Its length.
        d2: f64,
    },
    /// A parameter outside its direction's domain.
    #[error("{name} = {value} at {at} is outside {} [{lo}, {hi}]", dir.domain(), value = Num(*value), lo = Num(*lo), hi = Num(*hi))]
    OutsideDomain {
        /// Parameter name, `u`, `v`, `w` or `t`.
        name: &'static str,
        /// Row description, e.g. `params[3]`.
        at: String,
        /// The value received.
        value: f64,
        /// The direction.
        dir: Dir,
        /// Domain start.
        lo: f64,
        /// Domain end.
        hi: f64,
    },
    /// A value that must lie strictly inside a direction's domain (a split).
    #[error("{param} must lie strictly inside {} ({}, {}), got {}", dir.domain(), Num(*lo), Num(*hi), Num(*value))]
    NotInsideDomain {
        /// Name of the argument.
        param: &'static str,
        /// The direction.
        dir: Dir,
        /// The value received.
        value: f64,
        /// Domain start.
        lo: f64,
        /// Domain end.
        hi: f64,
    },
    /// Bounds of a sub-domain that are reversed or leave the domain.
    #[error("domain: {}bounds must satisfy {} <= lo < hi <= {}, got ({}, {})", dir.attr(), Num(*dlo), Num(*dhi), Num(*lo), Num(*hi))]
    BadBounds {
        /// The direction.
        dir: Dir,
        /// Lower bound received.
        lo: f64,
        /// Upper bound received.
        hi: f64,
        /// Domain start.
        dlo: f64,
        /// Domain end.
        dhi: f64,
    },
    /// A malformed derivative request.
    #[error("deriv {reason}, got {got}")]
    Deriv {
        /// What was expected.
        reason: String,
        /// What came, formatted.
        got: String,
    },
    /// An index out of its range.
    #[error("{param} must be in [{lo}, {hi}], got {value}")]
    IndexRange {
        /// Name of the argument.
        param: String,
        /// Smallest valid value.
        lo: i64,
        /// Largest valid value.
        hi: i64,
        /// The value received.
        value: i64,
    },
    /// A path whose tangent vanishes where a frame is needed (a sweep).
    #[error("{param} has a zero tangent at parameter {}", Num(*at))]
    ZeroTangent {
        /// Name of the argument, e.g. `path`.
        param: &'static str,
        /// The parameter.
        at: f64,
    },
    /// Two sections of a loft at the same place.
    #[error("surfaces: sections {first} and {second} coincide")]
    CoincidentSections {
        /// The first section.
        first: usize,
        /// The next one.
        second: usize,
    },
    /// A loft's interpolation system that cannot be solved.
    #[error("params give a singular interpolation system for {sections} sections")]
    SingularLoft {
        /// The number of sections.
        sections: usize,
    },
    /// A rational loft whose interpolated weights are not positive.
    #[error("surfaces cannot be lofted as NURBS: interpolating their weights gives {} <= 0 at control point {point} of layer {layer}", Num(*weight))]
    LoftWeight {
        /// The interpolated weight.
        weight: f64,
        /// The control point.
        point: usize,
        /// The layer.
        layer: usize,
    },
    /// A tolerance that the finest allowed approximation does not reach.
    #[error("tolerance {} not reached: {sections} sections per turn deviate by {}", Num(*tolerance), Num(*deviation))]
    ToleranceNotReached {
        /// The tolerance asked for.
        tolerance: f64,
        /// The finest approximation tried.
        sections: usize,
        /// Its deviation.
        deviation: f64,
    },
    /// Weights and control points whose products do not fit in float64.
    #[error("weights and control points do not fit in float64 together: weight * point overflows or underflows, or the weight underflows, at {at}")]
    WeightScale {
        /// The control point, e.g. `[2, 0]`.
        at: String,
    },
    /// A result that does not fit in float64 (inputs valid, but too extreme).
    #[error("{what} overflows float64 at {at}: the result is not finite (control points, weights or knot spacing too extreme)")]
    Overflow {
        /// What was computed, e.g. `evaluate`.
        what: &'static str,
        /// Where, e.g. `params[3]`.
        at: String,
    },
    /// A request whose size is above the limit of [`crate::limits`].
    #[error("{param}: {what} would need {} bytes, above the limit of {limit} bytes (bsolid.set_limits(max_bytes=...) or BSOLID_MAX_BYTES raises it){advice}", Num(*bytes))]
    TooLarge {
        /// The user's argument that sets the size.
        param: String,
        /// What would be made, e.g. `the result (1000000 x 3 values)`.
        what: String,
        /// Its size in bytes (infinite when it overflows an integer).
        bytes: f64,
        /// The limit in bytes.
        limit: usize,
        /// What to do instead, appended to the message (empty, or
        /// [`crate::limits::GRID_ADVICE`] for a grid's result).
        advice: &'static str,
    },
    /// A long computation stopped at the user's request (Ctrl-C).
    #[error("interrupted")]
    Interrupted,
    /// An allocation below the limit that the system refused.
    #[error("out of memory: {} bytes could not be allocated", Num(*bytes))]
    OutOfMemory {
        /// The size asked for.
        bytes: f64,
    },
    /// A broken internal invariant: a bug in bsolid, not a mistake of the
    /// caller (a `RuntimeError` in Python).
    #[error("internal error in {op}: {what} (please report this as a bug)")]
    Internal {
        /// The operation, e.g. `refine`.
        op: &'static str,
        /// The invariant that failed.
        what: &'static str,
    },
    /// A scale that must be a positive power of two (a file's homogeneous
    /// net carries the weights' scale, which is exact only as a power of two).
    #[error("{param} must be a positive power of two, got {}", Num(*value))]
    NotPowerOfTwo {
        /// Name of the argument.
        param: &'static str,
        /// The value received.
        value: f64,
    },
}

/// What kind of failure an [`Error`] is: a binding chooses its exception by it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ErrorKind {
    /// The caller's input breaks a rule, or asks for more than the size limit.
    Input,
    /// The system refused an allocation below the limit.
    OutOfMemory,
    /// The computation was stopped at the user's request.
    Interrupted,
    /// A broken internal invariant: a bug, not the caller's mistake.
    Internal,
}

impl Error {
    /// The kind of failure (Python: `ValueError`, `MemoryError`,
    /// `KeyboardInterrupt`, `RuntimeError`).
    ///
    /// # Examples
    /// ```
    /// use bsolid_core::{error::ErrorKind, Error};
    /// let bug = Error::Internal { op: "refine", what: "the seam was lost" };
    /// assert_eq!(bug.kind(), ErrorKind::Internal);
    /// assert_eq!(Error::Interrupted.kind(), ErrorKind::Interrupted);
    /// ```
    pub fn kind(&self) -> ErrorKind {
        match self {
            Error::OutOfMemory { .. } => ErrorKind::OutOfMemory,
            Error::Interrupted => ErrorKind::Interrupted,
            Error::Internal { .. } => ErrorKind::Internal,
            _ => ErrorKind::Input,
        }
    }
}

/// The valid direction indices of a spline with `ndir` directions, in words.
fn direction_choices(ndir: usize) -> String {
    match ndir {
        1 => "0 (u) for a curve".into(),
        2 => "0 or 1 (u, v) for a surface".into(),
        _ => "0, 1 or 2 (u, v, w) for a solid".into(),
    }
}

/// The message of [`Error::RotationAxis`].
fn rotation_message(dim: usize, axis: Option<usize>) -> String {
    match (dim, axis) {
        (3, None) => "axis must have 3 components for a rotation in 3-D, got none".into(),
        (3, Some(n)) => format!("axis must have 3 components for a rotation in 3-D, got {n}"),
        (2, Some(n)) => {
            format!("axis must be None for a rotation in the plane, got {n} components")
        }
        _ => format!("rotate is defined for points of dimension 2 or 3, got {dim}"),
    }
}

/// A vector as `(0, 0, 0)`.
fn fmt_vector(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|&x| Num(x).to_string()).collect();
    format!("({})", parts.join(", "))
}

/// A number in an error message: plain decimals for ordinary magnitudes
/// (`0.5`, `3`), scientific notation for tiny or huge ones (`-1e-9`).
pub struct Num(pub f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let x = self.0;
        let a = x.abs();
        if x.is_finite() && x != 0.0 && !(1e-4..1e16).contains(&a) {
            write!(f, "{x:e}")
        } else {
            write!(f, "{x}")
        }
    }
}

/// Formats a shape as Python prints it: `(5, 5, 3)`, `(4,)`.
pub fn fmt_shape(shape: &[usize]) -> String {
    match shape {
        [one] => format!("({one},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|s| s.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Formats a flat position in a C-ordered array of `shape` as `[i, j, k]`.
pub(crate) fn index_of(flat: usize, shape: &[usize]) -> String {
    let mut rest = flat;
    let mut idx = vec![0usize; shape.len()];
    for (slot, &n) in idx.iter_mut().zip(shape).rev() {
        if n > 0 {
            *slot = rest % n;
            rest /= n;
        }
    }
    let parts: Vec<String> = idx.iter().map(|i| i.to_string()).collect();
    format!("[{}]", parts.join(", "))
}

/// Checks that every value is finite; names the first one that is not.
/// Whether every value is finite, in one branch-free pass that vectorises:
/// `x * 0` is `+-0` for a finite `x` and NaN otherwise, and eight running
/// sums of those (independent lanes, so no reordering is needed) stay 0 until
/// a NaN enters them. The short-circuiting `iter().all(is_finite)` is a
/// branch per value; this was 16 % of refining a 20^3 solid.
pub(crate) fn all_finite(values: &[f64]) -> bool {
    let mut acc = [0.0f64; 8];
    let mut chunks = values.chunks_exact(8);
    for c in &mut chunks {
        for k in 0..8 {
            acc[k] += c[k] * 0.0;
        }
    }
    let tail: f64 = chunks.remainder().iter().map(|x| x * 0.0).sum();
    acc.iter().sum::<f64>() + tail == 0.0
}

pub(crate) fn check_finite(param: &str, values: &[f64], shape: &[usize]) -> Result<()> {
    if all_finite(values) {
        return Ok(());
    }
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(k) => Err(Error::NonFinite {
            param: param.to_string(),
            at: index_of(k, shape),
            value: values[k],
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_finite_finds_every_non_finite_value() {
        for n in [0usize, 1, 7, 8, 9, 31] {
            let mut v: Vec<f64> = (0..n).map(|i| i as f64 * 1e300 - 3e300).collect();
            assert!(all_finite(&v));
            for k in 0..n {
                for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    let keep = v[k];
                    v[k] = bad;
                    assert!(!all_finite(&v), "n = {n}, k = {k}, {bad}");
                    v[k] = keep;
                }
            }
        }
        assert!(all_finite(&[
            f64::MAX,
            -f64::MAX,
            f64::MIN_POSITIVE,
            -0.0,
            5e-324
        ]));
    }

    #[test]
    fn index_formatting_is_c_order() {
        assert_eq!(index_of(0, &[2, 3, 4]), "[0, 0, 0]");
        assert_eq!(index_of(23, &[2, 3, 4]), "[1, 2, 3]");
        assert_eq!(index_of(5, &[6]), "[5]");
    }

    #[test]
    fn messages_are_lowercase_without_period() {
        let e = Error::KnotCount {
            dir: Dir::of(3, 1),
            n: 5,
            degree: 2,
            expected: 8,
            got: 7,
        };
        assert_eq!(
            e.to_string(),
            "v-direction has 5 control points and degree 2, so it needs 8 knots, got 7"
        );
    }

    #[test]
    fn only_a_broken_invariant_is_internal() {
        assert_eq!(
            Error::Internal {
                op: "refinement of a closed direction",
                what: "the seam knot is missing from the refined knots",
            }
            .kind(),
            ErrorKind::Internal
        );
        assert_eq!(
            Error::OutOfMemory { bytes: 8.0 }.kind(),
            ErrorKind::OutOfMemory
        );
        assert_eq!(Error::Interrupted.kind(), ErrorKind::Interrupted);
        let too_large = Error::TooLarge {
            param: "params".into(),
            what: "the result".into(),
            bytes: 1e20,
            limit: 1,
            advice: "",
        };
        assert_eq!(too_large.kind(), ErrorKind::Input);
        assert_eq!(
            Error::NoSuchDirection { value: 3, ndir: 3 }.kind(),
            ErrorKind::Input
        );
    }

    #[test]
    fn a_curve_is_the_subject_of_its_messages() {
        let count = Error::KnotCount {
            dir: Dir::of(1, 0),
            n: 5,
            degree: 2,
            expected: 8,
            got: 7,
        };
        assert_eq!(
            count.to_string(),
            "the curve has 5 control points and degree 2, so it needs 8 knots, got 7"
        );
        let degree = Error::NegativeDegree {
            dir: Dir::of(1, 0),
            degree: -1,
        };
        assert_eq!(
            degree.to_string(),
            "the curve's degree must be a non-negative integer, got -1"
        );
        let bare = Error::NegativeDegree {
            dir: Dir::Bare,
            degree: -1,
        };
        assert_eq!(
            bare.to_string(),
            "degree must be a non-negative integer, got -1"
        );
        let outside = Error::OutsideDomain {
            name: "u",
            at: "params[1]".into(),
            value: -1e-9,
            dir: Dir::Curve,
            lo: 0.0,
            hi: 1.0,
        };
        assert_eq!(
            outside.to_string(),
            "u = -1e-9 at params[1] is outside the curve's domain [0, 1]"
        );
    }

    #[test]
    fn every_message_is_lowercase_without_a_final_period() {
        let errors = [
            Error::NoSuchDirection { value: 3, ndir: 2 },
            Error::NeedsKind {
                op: "iso",
                expected: "a surface or a solid",
                ndir: 1,
                dim: 3,
            },
            Error::MultiplicityExceeded {
                param: "values",
                dir: Dir::Curve,
                value: 0.5,
                existing: 1,
                added: 3,
                place: "interior",
                max: 2,
                degree: 2,
            },
            Error::Internal {
                op: "refine",
                what: "the seam was lost",
            },
            Error::RotationAxis { dim: 3, axis: None },
        ];
        for e in errors {
            let m = e.to_string();
            assert!(m.starts_with(|c: char| !c.is_uppercase()), "{m}");
            assert!(!m.ends_with('.'), "{m}");
        }
        assert_eq!(
            Error::NoSuchDirection { value: 3, ndir: 2 }.to_string(),
            "direction must be 0 or 1 (u, v) for a surface, got 3"
        );
        assert_eq!(
            Error::MultiplicityExceeded {
                param: "values",
                dir: Dir::Curve,
                value: 0.5,
                existing: 1,
                added: 3,
                place: "interior",
                max: 2,
                degree: 2,
            }
            .to_string(),
            "values: the curve's knot 0.5 would have multiplicity 4 (1 + 3 inserted), but interior knots may repeat at most 2 times for degree 2"
        );
    }
}
