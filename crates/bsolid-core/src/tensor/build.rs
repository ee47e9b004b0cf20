//! Building a spline: from the user's input (every rule checked) or from a
//! homogeneous net, and the homogeneous net from the user's data.

use std::sync::OnceLock;

use super::{dir_prefix, kind_name, Direction, SplineInput, TensorSpline, UserNet};
use crate::error::{check_finite, fmt_shape, index_of, Error, Result};
use crate::knots::{clamped_uniform, periodic_uniform, validate, validate_periodic};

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
            return Err(Error::IndexRange {
                param: "ndir".into(),
                lo: 1,
                hi: 3,
                value: ndir as i64,
            });
        }
        for (what, len) in [
            ("degree", input.degree.len()),
            ("knots", input.knots.len()),
            ("closed", input.closed.len()),
        ] {
            if len != ndir {
                return Err(Error::PerDirection {
                    param: what.into(),
                    item: "entry",
                    ndir,
                    got: len,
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
            return Err(Error::DataLength {
                param: "control_points".into(),
                shape: shape.to_vec(),
                expected: count,
                got: input.control_points.len(),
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
                    return Err(Error::DataLength {
                        param: "weights".into(),
                        shape: wshape.to_vec(),
                        expected: net_shape.iter().product::<usize>(),
                        got: w.len(),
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
            let got = [knots.len(), n.len(), closed.len()]
                .into_iter()
                .find(|&l| l != ndir)
                .unwrap_or(ndir);
            return Err(if (1..=3).contains(&ndir) {
                Error::PerDirection {
                    param: "knots, counts and closed flags".into(),
                    item: "entry",
                    ndir,
                    got,
                }
            } else {
                Error::IndexRange {
                    param: "degree (one per direction)".into(),
                    lo: 1,
                    hi: 3,
                    value: ndir as i64,
                }
            });
        }
        if dim == 0 {
            return Err(Error::BelowMinimum {
                param: "dim".into(),
                min: 1,
                value: 0,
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
            let mut with_stride = shape.clone();
            with_stride.push(stride);
            return Err(Error::DataLength {
                param: "net".into(),
                shape: with_stride,
                expected,
                got: net.len(),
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
            return Err(Error::NotPowerOfTwo {
                param: "weight_scale",
                value: wscale,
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

    pub(super) fn direction(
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
            return Err(Error::Internal {
                op: "build_net",
                what: "the user's control points are missing",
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
                        return Err(Error::WeightScale {
                            at: index_of(src, &shape),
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
}
