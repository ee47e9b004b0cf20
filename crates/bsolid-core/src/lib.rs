//! # bsolid-core
//!
//! B-spline and NURBS curves, surfaces and solids in pure Rust: knot vectors,
//! basis functions and one tensor-product evaluator for 1, 2 or 3 parametric
//! directions, polynomial or rational, in any physical dimension.
//!
//! Every input rule lives here and reports an [`Error`]; nothing panics on
//! user input. The Python package `bsolid` is a thin face over this crate.
//!
//! ```
//! use bsolid_core::{SplineInput, TensorSpline};
//! // a quadratic Bezier curve in the plane
//! let pts = [0.0, 0.0, 1.0, 2.0, 2.0, 0.0];
//! let curve = TensorSpline::new(SplineInput {
//!     ndir: 1, control_shape: &[3, 2], control_points: &pts, weights: None,
//!     degree: &[None], knots: &[None], closed: &[false],
//! }).unwrap();
//! assert_eq!(curve.evaluate(&[0.5]).unwrap(), vec![1.0, 1.0]);
//! ```

pub mod analysis;
pub mod basis;
pub mod error;
pub mod iga;
pub mod knots;
pub mod limits;
pub mod mesh;
pub mod ops;
mod refine;
pub mod shapes;
pub mod simd;
pub mod tensor;
pub mod voxel;

pub use error::{Dir, Error, Result};
pub use tensor::{Direction, SplineInput, TensorSpline};
