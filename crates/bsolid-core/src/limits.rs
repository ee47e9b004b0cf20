//! Limits instead of crashes: every request whose size follows from a user's
//! number (points, plot points, samples, quadrature points, knot counts,
//! turns) is turned into bytes before any allocation and checked against one
//! limit, and the large buffers are allocated fallibly.
//!
//! A request above the limit is an [`Error::TooLarge`] (a `ValueError` in
//! Python) naming the argument, the size and the limit; an allocation below
//! the limit that the system refuses is an [`Error::OutOfMemory`] (a
//! `MemoryError`), never an abort. The limit is process-wide, defaults to
//! [`DEFAULT_MAX_BYTES`] and is raised with [`set_max_bytes`] (in Python,
//! `bsolid.set_limits(max_bytes=...)` or the `BSOLID_MAX_BYTES` environment
//! variable); docs/limits.md lists it.

use crate::error::{Dir, Error, Result};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

/// The highest degree of any direction: one rule for constructors, degree
/// elevation and the file format (whose readers refuse more).
pub const MAX_DEGREE: usize = 64;

/// Checks a degree against [`MAX_DEGREE`]; `dir` is the direction the
/// message names.
///
/// # Errors
/// [`Error::DegreeAboveMax`] above the maximum.
pub fn check_degree(dir: Dir, degree: i64) -> Result<()> {
    if degree > MAX_DEGREE as i64 {
        return Err(Error::DegreeAboveMax {
            dir,
            degree,
            max: MAX_DEGREE,
        });
    }
    Ok(())
}

/// The default limit on one request: 16 GiB.
pub const DEFAULT_MAX_BYTES: usize = 1 << 34;

static MAX_BYTES: AtomicUsize = AtomicUsize::new(DEFAULT_MAX_BYTES);

/// The current limit in bytes.
pub fn max_bytes() -> usize {
    MAX_BYTES.load(Ordering::Relaxed)
}

/// Sets the limit in bytes (process-wide); returns the previous one.
pub fn set_max_bytes(bytes: usize) -> usize {
    MAX_BYTES.swap(bytes, Ordering::Relaxed)
}

/// The bytes of `counts` items multiplied together, of `item` bytes each,
/// or `None` if that overflows `usize`.
pub fn bytes_of(counts: &[usize], item: usize) -> Option<usize> {
    counts.iter().try_fold(item, |acc, &c| acc.checked_mul(c))
}

/// Checks that a request of `counts` (multiplied) items of `item` bytes fits
/// the limit; `param` names the user's argument and `what` what would be made.
///
/// # Errors
/// [`Error::TooLarge`] above the limit (or when the size overflows).
///
/// # Examples
/// ```
/// use bsolid_core::limits::check;
/// assert!(check("params", "the result", &[1000, 3], 8).is_ok());
/// let e = check("plot_points", "the mesh", &[1 << 20, 1 << 20, 1 << 20], 24).unwrap_err();
/// assert!(e.to_string().starts_with("plot_points: the mesh would need"));
/// ```
pub fn check(param: &str, what: &str, counts: &[usize], item: usize) -> Result<usize> {
    check_with(param, || what.to_string(), counts, item)
}

/// [`check`] with the description made only when the request is refused
/// (for hot paths, where formatting it on every call would cost more than
/// the check).
///
/// # Errors
/// As [`check`].
pub fn check_with(
    param: &str,
    what: impl FnOnce() -> String,
    counts: &[usize],
    item: usize,
) -> Result<usize> {
    check_advised(param, what, counts, item, "")
}

/// What a refused grid result suggests instead, appended to its message.
pub const GRID_ADVICE: &str = "; evaluate_grid(..., out=np.memmap(...)) fills a file instead, \
     or bsolid.dask.evaluate_grid computes it in chunks";

/// What a refused voxel occupancy suggests instead, appended to its message.
pub const VOXEL_ADVICE: &str = "; bsolid.dask.voxelize computes it in chunks";

/// Checks a voxel occupancy of `shape` (one byte per voxel) against the
/// limit; the refusal names `shape` and suggests [`VOXEL_ADVICE`].
///
/// # Errors
/// As [`check`].
pub fn check_voxels(shape: &[usize]) -> Result<usize> {
    let what = || {
        let dims: Vec<String> = shape.iter().map(|s| s.to_string()).collect();
        format!("the occupancy ({} voxels)", dims.join(" x "))
    };
    check_advised("shape", what, shape, 1, VOXEL_ADVICE)
}

/// Checks the result of a tensor grid, `shape` (the grid's lengths, then
/// dim) float64 values, against the limit; the refusal names `u, v, w` and
/// suggests [`GRID_ADVICE`]. The one rule for `evaluate_grid`'s result in
/// Rust and Python; a user's `out=` array skips it (nothing is allocated for
/// the result).
///
/// # Errors
/// As [`check`].
///
/// # Examples
/// ```
/// use bsolid_core::limits::check_grid_result;
/// let e = check_grid_result(&[1 << 20, 1 << 20, 1 << 20, 3]).unwrap_err();
/// assert!(e.to_string().contains("out=np.memmap(...)"));
/// ```
pub fn check_grid_result(shape: &[usize]) -> Result<usize> {
    let what = || {
        let dims: Vec<String> = shape.iter().map(|s| s.to_string()).collect();
        format!("the result ({} float64 values)", dims.join(" x "))
    };
    check_advised("u, v, w", what, shape, 8, GRID_ADVICE)
}

/// [`check_with`], the refusal ending in `advice`.
fn check_advised(
    param: &str,
    what: impl FnOnce() -> String,
    counts: &[usize],
    item: usize,
    advice: &'static str,
) -> Result<usize> {
    let limit = max_bytes();
    match bytes_of(counts, item) {
        Some(b) if b <= limit => Ok(b),
        b => Err(Error::TooLarge {
            param: param.to_string(),
            what: what(),
            bytes: b.map_or(f64::INFINITY, |b| b as f64),
            limit,
            advice,
        }),
    }
}

/// An empty vector with room for `n` values, allocated fallibly.
///
/// # Errors
/// [`Error::OutOfMemory`] when the system refuses the allocation (or the
/// size overflows).
pub fn try_with_capacity<T>(n: usize) -> Result<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| Error::OutOfMemory {
        bytes: n as f64 * std::mem::size_of::<T>() as f64,
    })?;
    Ok(v)
}

/// `n` copies of `value`, allocated fallibly.
///
/// # Errors
/// As [`try_with_capacity`].
pub fn try_filled<T: Clone>(n: usize, value: T) -> Result<Vec<T>> {
    let mut v = try_with_capacity(n)?;
    v.resize(n, value);
    Ok(v)
}

static INTERRUPT_HOOK: OnceLock<fn() -> bool> = OnceLock::new();

/// Installs the function long computations ask, between blocks of work and
/// on the thread that called the core, whether the user wants them to stop
/// (the Python binding asks Python's signal handlers: Ctrl-C). Only the first
/// call has an effect.
pub fn set_interrupt_hook(hook: fn() -> bool) {
    let _ = INTERRUPT_HOOK.set(hook);
}

/// [`Error::Interrupted`] when the hook says to stop.
///
/// # Errors
/// [`Error::Interrupted`].
pub fn check_interrupt() -> Result<()> {
    match INTERRUPT_HOOK.get() {
        Some(hook) if hook() => Err(Error::Interrupted),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_are_checked_without_overflow() {
        assert_eq!(bytes_of(&[3, 4], 8), Some(96));
        assert_eq!(bytes_of(&[usize::MAX, 2], 8), None);
        let e = check("n", "the table", &[usize::MAX, usize::MAX], 8).unwrap_err();
        assert!(matches!(e, Error::TooLarge { .. }), "{e}");
        assert!(e.to_string().contains("inf bytes") || e.to_string().contains("bytes"));
    }

    #[test]
    fn a_refused_allocation_is_an_error() {
        let e = try_with_capacity::<f64>(usize::MAX / 4).unwrap_err();
        assert!(matches!(e, Error::OutOfMemory { .. }), "{e}");
    }
}
