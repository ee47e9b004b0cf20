//! The rational projection, homogeneous to Euclidean: the one place where a
//! rational spline divides by its weight.

/// A coordinate of a rational spline's result from its homogeneous sum `x`
/// (a coordinate of `sum N w P`, or a quotient rule's numerator
/// `A^(m) - sum C(m, l) w^(l) S^(m-l)`) and the weight sum `w`: `x / w`.
///
/// Every kernel projects through this function: the values of every
/// strategy and of the grid, the first-order quotient rule of the Jacobians
/// and the division by `w(0)` of the general quotient rule. A division,
/// correctly rounded, rather than a multiply by the reciprocal (two
/// roundings): a 100^3 rational grid, the one kernel that used the
/// reciprocal, measured no slower with the division (see
/// docs/architecture.md, "Evaluation").
#[inline(always)]
pub(super) fn project(x: f64, w: f64) -> f64 {
    x / w
}
