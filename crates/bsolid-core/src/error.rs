//! The one error type of the core.
//!
//! Every user mistake that can reach the core becomes one variant of [`Error`](enum@Error),
//! carrying the values involved. Messages are lowercase without a final period
//! and say what was expected and what came, so that the Python binding can show
//! them unchanged as `ValueError`.

use thiserror::Error;

/// Result alias used throughout the core.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Every way an input can be rejected.
#[derive(Debug, Clone, PartialEq, Error)]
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
    /// A negative degree.
    #[error("{dir}degree must be a non-negative integer, got {degree}")]
    NegativeDegree {
        /// Direction prefix such as `"v-direction "` (may be empty).
        dir: String,
        /// The degree received.
        degree: i64,
    },
    /// A degree that the number of control points cannot carry.
    #[error("{dir}degree {degree} needs at least {needed} control points, got {n}")]
    DegreeTooHigh {
        /// Direction prefix.
        dir: String,
        /// The degree asked for.
        degree: i64,
        /// `degree + 1`.
        needed: i64,
        /// The number of control points in that direction.
        n: usize,
    },
    /// Knots given without a degree, in a count that implies no valid degree.
    #[error(
        "{dir}knots: cannot infer the degree from {count} knots and {n} control points ({rule})"
    )]
    CannotInferDegree {
        /// Direction prefix.
        dir: String,
        /// Number of knots received.
        count: usize,
        /// Number of control points.
        n: usize,
        /// The relation that failed.
        rule: &'static str,
    },
    /// The wrong number of knots for the control points and degree.
    #[error(
        "{dir}has {n} control points and degree {degree}, so it needs {expected} knots, got {got}"
    )]
    KnotCount {
        /// Direction prefix, e.g. `"v-direction "`.
        dir: String,
        /// Number of control points.
        n: usize,
        /// Degree.
        degree: usize,
        /// Expected knot count.
        expected: usize,
        /// Received knot count.
        got: usize,
    },
    /// Knots that decrease somewhere.
    #[error("{dir}knots must be non-decreasing, got knots[{index}] = {a} > knots[{next}] = {b}", next = index + 1, a = Num(*a), b = Num(*b))]
    DecreasingKnots {
        /// Direction prefix.
        dir: String,
        /// Position of the first knot of the decreasing pair.
        index: usize,
        /// `knots[index]`.
        a: f64,
        /// `knots[index + 1]`.
        b: f64,
    },
    /// A knot repeated more often than the degree allows.
    #[error("{dir}knot {value} has multiplicity {multiplicity}, but {place} knots may repeat at most {max} times for degree {degree}", value = Num(*value))]
    Multiplicity {
        /// Direction prefix.
        dir: String,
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
    /// A parametric domain of zero length.
    #[error("{dir}knots give an empty domain [knots[{lo_index}], knots[{hi_index}]] = [{lo}, {hi}]", lo = Num(*lo), hi = Num(*hi))]
    EmptyDomain {
        /// Direction prefix.
        dir: String,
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
    #[error("{dir}knots of a closed direction must be periodic: the spacing knots[{j1}] - knots[{i}] = {d1} must equal knots[{j2}] - knots[{i2}] = {d2}", j1 = i + 1, j2 = i2 + 1, d1 = Num(*d1), d2 = Num(*d2))]
    NotPeriodic {
        /// Direction prefix.
        dir: String,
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
    #[error("{name} = {value} at {at} is outside the {dir}domain [{lo}, {hi}]", value = Num(*value), lo = Num(*lo), hi = Num(*hi))]
    OutsideDomain {
        /// Parameter name, `u`, `v`, `w` or `t`.
        name: &'static str,
        /// Row description, e.g. `params[3]`.
        at: String,
        /// The value received.
        value: f64,
        /// Direction prefix.
        dir: String,
        /// Domain start.
        lo: f64,
        /// Domain end.
        hi: f64,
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
    /// A result that does not fit in float64 (inputs valid, but too extreme).
    #[error("{what} overflows float64 at {at}: the result is not finite (control points, weights or knot spacing too extreme)")]
    Overflow {
        /// What was computed, e.g. `evaluate`.
        what: &'static str,
        /// Where, e.g. `params[3]`.
        at: String,
    },
    /// A request whose size is above the limit of [`crate::limits`].
    #[error("{param}: {what} would need {} bytes, above the limit of {limit} bytes (bsolid.set_limits(max_bytes=...) or BSOLID_MAX_BYTES raises it)", Num(*bytes))]
    TooLarge {
        /// The user's argument that sets the size.
        param: String,
        /// What would be made, e.g. `the result (1000000 x 3 values)`.
        what: String,
        /// Its size in bytes (infinite when it overflows an integer).
        bytes: f64,
        /// The limit in bytes.
        limit: usize,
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
    /// Anything else, with the argument named.
    #[error("{param} {message}")]
    Invalid {
        /// Name of the argument.
        param: String,
        /// What is wrong with it.
        message: String,
    },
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
pub(crate) fn check_finite(param: &str, values: &[f64], shape: &[usize]) -> Result<()> {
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
    fn index_formatting_is_c_order() {
        assert_eq!(index_of(0, &[2, 3, 4]), "[0, 0, 0]");
        assert_eq!(index_of(23, &[2, 3, 4]), "[1, 2, 3]");
        assert_eq!(index_of(5, &[6]), "[5]");
    }

    #[test]
    fn messages_are_lowercase_without_period() {
        let e = Error::KnotCount {
            dir: "v-direction ".into(),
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
}
