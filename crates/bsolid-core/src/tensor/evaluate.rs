//! The public evaluation calls (points, derivatives, Jacobians, grids) and
//! the checks of their arguments; the work is done by [`super::scattered`]
//! and [`super::grid`].

use rayon::prelude::*;

use super::derivs::DerivSet;
use super::strategy::Strategy;
use super::{dir_prefix, filled, kind_name, Slot, TensorSpline, CHUNK, MAX_DERIV, PARAM_NAMES};
use crate::error::{Error, Result};

impl TensorSpline {
    /// Checks a flat array of parameter rows (`ndir` values each).
    pub(crate) fn check_params(&self, params: &[f64]) -> Result<()> {
        let nd = self.ndir;
        if !params.len().is_multiple_of(nd) {
            return Err(Error::ValuesPerPoint {
                param: "params".into(),
                per: nd,
                got: params.len(),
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

    pub(super) fn check_deriv(&self, deriv: &[i64]) -> Result<[usize; 3]> {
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
        self.values_into(None, params, out)
    }

    /// [`Self::evaluate`] by the kernels of `strategy`, for the tests that
    /// hold every kernel to the same results.
    ///
    /// # Errors
    /// A bad parameter, or a strategy that does not serve this spline
    /// ([`Strategy::serves`]).
    #[doc(hidden)]
    pub fn evaluate_with(&self, strategy: Strategy, params: &[f64]) -> Result<Vec<f64>> {
        filled(self.dim * (params.len() / self.ndir), |o| {
            self.values_into(Some(strategy), params, o)
        })
    }

    /// [`Self::evaluate_into`] by `strategy`, or by the one chosen for this spline.
    fn values_into<T: Slot>(
        &self,
        strategy: Option<Strategy>,
        params: &[f64],
        out: &mut [T],
    ) -> Result<()> {
        self.check_params(params)?;
        self.check_out(out, params.len() / self.ndir * self.dim)?;
        let set = DerivSet::value(self.is_rational());
        let strategy = self.strategy(strategy, &set)?;
        self.scattered(params, &set, strategy, "evaluate", out)
    }

    /// The strategy `forced` (which must serve this spline), or the one
    /// [`Strategy::choose`] gives for `set`.
    fn strategy(&self, forced: Option<Strategy>, set: &DerivSet) -> Result<Strategy> {
        match forced {
            None => Ok(Strategy::choose(self, set.request)),
            Some(k) if k.serves(self) => Ok(k),
            Some(_) => Err(Error::Internal {
                op: "evaluate_with",
                what: "the strategy forced does not serve this spline's degrees and stride",
            }),
        }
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
        let set = DerivSet::derivative(m, self.degrees(), self.is_rational());
        let strategy = Strategy::choose(self, set.request);
        self.scattered(params, &set, strategy, "derivative", out)
    }

    /// The degree of each of the three (padded) directions.
    pub(super) fn degrees(&self) -> [usize; 3] {
        [0, 1, 2].map(|d| self.dirs[d].degree)
    }

    /// A polynomial spline's derivative of an order above the degree in some
    /// direction is identically zero (a rational one's is not).
    pub(super) fn is_zero_derivative(&self, m: [usize; 3]) -> bool {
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
        self.jacobians_into(None, params, out)
    }

    /// [`Self::jacobian`] by the kernels of `strategy`, as [`Self::evaluate_with`].
    ///
    /// # Errors
    /// A bad parameter, or a strategy that does not serve this spline.
    #[doc(hidden)]
    pub fn jacobian_with(&self, strategy: Strategy, params: &[f64]) -> Result<Vec<f64>> {
        filled(self.dim * params.len(), |o| {
            self.jacobians_into(Some(strategy), params, o)
        })
    }

    /// [`Self::jacobian_into`] by `strategy`, or by the one chosen for this spline.
    fn jacobians_into<T: Slot>(
        &self,
        strategy: Option<Strategy>,
        params: &[f64],
        out: &mut [T],
    ) -> Result<()> {
        self.check_params(params)?;
        self.check_out(out, params.len() / self.ndir * self.dim * self.ndir)?;
        let set = DerivSet::jacobian(self.ndir, self.is_rational());
        let strategy = self.strategy(strategy, &set)?;
        self.scattered(params, &set, strategy, "jacobian", out)
    }

    /// Points (or one mixed derivative) on the tensor grid `grids[0] x grids[1] x ...`,
    /// by the separable method: one basis matrix per direction, contracted one
    /// axis at a time. Returns `prod(len) * dim` values, C order, `u` slowest.
    ///
    /// # Errors
    /// The wrong number of grids, a bad parameter or a malformed `deriv`.
    pub fn evaluate_grid(&self, grids: &[&[f64]], deriv: Option<&[i64]>) -> Result<Vec<f64>> {
        let mut shape: Vec<usize> = grids.iter().map(|g| g.len()).collect();
        shape.push(self.dim);
        crate::limits::check_grid_result(&shape)?;
        filled(shape.iter().product(), |o| {
            self.evaluate_grid_into(grids, deriv, o)
        })
    }

    /// [`Self::evaluate_grid`] into `out`, as [`Self::evaluate_into`]. The
    /// result's size is not checked against the limit (`out` is the caller's
    /// memory; nothing is allocated for it; the working memory of each block
    /// is), and the grid is written in
    /// blocks of u rows, in order, so a memory-mapped `out` fills slab by slab.
    ///
    /// # Errors
    /// As [`Self::evaluate_grid`] (bar the result's size), or an `out` of the
    /// wrong length.
    pub fn evaluate_grid_into<T: Slot>(
        &self,
        grids: &[&[f64]],
        deriv: Option<&[i64]>,
        out: &mut [T],
    ) -> Result<()> {
        if grids.len() != self.ndir {
            return Err(Error::PerDirection {
                param: "grid".into(),
                item: "parameter array",
                ndir: self.ndir,
                got: grids.len(),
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

    pub(super) fn check_grids(&self, grids: &[&[f64]]) -> Result<()> {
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

    pub(super) fn check_out<T>(&self, out: &[T], len: usize) -> Result<()> {
        if out.len() == len {
            Ok(())
        } else {
            Err(Error::DataLength {
                param: "out".into(),
                shape: vec![len],
                expected: len,
                got: out.len(),
            })
        }
    }
}
