//! The Python module `bsolid._core`: array conversion and error mapping over
//! `bsolid-core`, nothing else. A core error becomes a `ValueError` with the
//! core's message (a `MemoryError`, `KeyboardInterrupt` or `RuntimeError` for
//! the few that are not the caller's mistake, see [`value_error`]); the heavy
//! work runs with the GIL released.
//!
//! The crate takes the workspace lints, `unsafe_code = "deny"` among them:
//! `fill_new` alone allows it, for its two calls.

use bsolid_core::error::ErrorKind;
use bsolid_core::{basis, shapes, Error, SplineInput, TensorSpline};
use numpy::{
    IntoPyArray, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyReadonlyArray1,
    PyReadonlyArrayDyn, PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyKeyboardInterrupt, PyMemoryError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::mem::MaybeUninit;

#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// A core error as Python sees it: `MemoryError` for an allocation the
/// system refused, `KeyboardInterrupt` for a computation stopped by Ctrl-C,
/// `RuntimeError` for a broken internal invariant (a bug, not the caller's
/// mistake), `ValueError` for everything else (a size above the limit
/// included: it is the user's number that is too large).
fn value_error(e: Error) -> PyErr {
    match e.kind() {
        ErrorKind::OutOfMemory => PyMemoryError::new_err(e.to_string()),
        ErrorKind::Interrupted => PyKeyboardInterrupt::new_err(""),
        ErrorKind::Internal => PyRuntimeError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// Arrays above this many bytes are allocated through `numpy.empty`, whose
/// failure is a `MemoryError` (rust-numpy's constructor panics instead).
const SMALL_ARRAY: usize = 1 << 16;

/// A contiguous view of a read-only array, or a ValueError naming it.
fn slice<'a>(a: &'a PyReadonlyArrayDyn<'_, f64>, name: &str) -> PyResult<&'a [f64]> {
    a.as_slice()
        .map_err(|_| PyValueError::new_err(format!("{name} must be a C-contiguous float64 array")))
}

/// Runs `f` on the rows of `params` (N, ndir) with the GIL released, writing
/// a new array of shape `(N, *tail)`.
fn rows<'py>(
    py: Python<'py>,
    params: &PyReadonlyArrayDyn<'py, f64>,
    tail: &[usize],
    f: impl FnOnce(&[f64], &mut [MaybeUninit<f64>]) -> bsolid_core::Result<()> + Send,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let n = params.shape().first().copied().unwrap_or(0);
    let p = slice(params, "params")?;
    let mut shape = vec![n];
    shape.extend_from_slice(tail);
    fill_new(py, "params", shape, |out| f(p, out))
}

/// A new array of `shape` whose every element `fill` writes, with the GIL
/// released. The array is allocated by NumPy and not zeroed first: the core
/// writes each value once (as `MaybeUninit<f64>`, never reading it), so a
/// large result costs one pass over its memory.
///
/// The result's size is checked against the core's limit first (`param`
/// names the argument that sets it), and a large array comes from
/// `numpy.empty`, so a refused allocation is a `MemoryError`.
// The binding's only unsafe code: NumPy's uninitialised constructor and the
// slice over the array's memory, each with its SAFETY argument below. The
// workspace denies `unsafe_code`; it is allowed here alone.
#[allow(unsafe_code)]
fn fill_new<'py>(
    py: Python<'py>,
    param: &str,
    shape: Vec<usize>,
    fill: impl FnOnce(&mut [MaybeUninit<f64>]) -> bsolid_core::Result<()> + Send,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    // the description is formatted only when the request is refused
    let what = || {
        let dims: Vec<String> = shape.iter().map(|s| s.to_string()).collect();
        format!("the result ({} float64 values)", dims.join(" x "))
    };
    let bytes = bsolid_core::limits::check_with(param, what, &shape, 8).map_err(value_error)?;
    let len: usize = shape.iter().product();
    let arr = if bytes <= SMALL_ARRAY {
        // SAFETY: a fresh C-contiguous float64 array; f64 needs no drop, and no
        // reference to its elements exists until `fill` has written all of them.
        unsafe { PyArrayDyn::<f64>::new(py, shape, false) }
    } else {
        // uninitialised like the above, and as C-contiguous float64
        py.import("numpy")?
            .call_method1("empty", (shape,))?
            .cast_into::<PyArrayDyn<f64>>()?
    };
    // the pointer crosses `detach` as an address (raw pointers are not Send)
    let addr = arr.data() as usize;
    py.detach(|| {
        if len == 0 {
            return fill(&mut []);
        }
        // SAFETY: `addr` points to `len` f64 owned by `arr`, which outlives
        // this call and is not touched by anyone else meanwhile; as
        // MaybeUninit they may be uninitialised.
        let out = unsafe { std::slice::from_raw_parts_mut(addr as *mut MaybeUninit<f64>, len) };
        fill(out)
    })
    .map_err(value_error)?;
    Ok(arr)
}

/// `out` as a float64 array to write a result of `shape` into, or a
/// ValueError for the first rule it breaks: an ndarray (a `numpy.memmap`
/// is one), float64, writable, C-contiguous, of exactly `shape`.
fn out_array<'py>(
    out: &Bound<'py, PyAny>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let fmt = |s: &[usize]| match s {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            s.iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let a = out.cast::<PyUntypedArray>().map_err(|_| {
        PyValueError::new_err(format!(
            "out must be a numpy array (or numpy.memmap), got {}",
            out.get_type()
                .name()
                .map_or_else(|_| "?".into(), |n| n.to_string())
        ))
    })?;
    let dtype = a.dtype();
    if !dtype.is_equiv_to(&numpy::dtype::<f64>(out.py())) {
        return Err(PyValueError::new_err(format!(
            "out must have dtype float64, got {dtype}"
        )));
    }
    if !a
        .getattr("flags")?
        .getattr("writeable")?
        .extract::<bool>()?
    {
        return Err(PyValueError::new_err(
            "out must be writable, got a read-only array",
        ));
    }
    if !a.is_c_contiguous() {
        return Err(PyValueError::new_err(
            "out must be C-contiguous, got a strided view",
        ));
    }
    if a.shape() != shape {
        return Err(PyValueError::new_err(format!(
            "out must have the grid's shape {} (len(u), ..., dim), got {}",
            fmt(shape),
            fmt(a.shape())
        )));
    }
    Ok(a.cast::<PyArrayDyn<f64>>()?.clone())
}

fn to_array<'py>(
    py: Python<'py>,
    data: Vec<f64>,
    shape: Vec<usize>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    data.into_pyarray(py).reshape(shape)
}

/// The tensor-product spline of the core (1, 2 or 3 parametric directions).
#[pyclass(frozen, module = "bsolid._core", name = "TensorSpline")]
struct PyTensorSpline {
    inner: TensorSpline,
}

#[pymethods]
impl PyTensorSpline {
    #[new]
    #[pyo3(signature = (ndir, control_points, weights, degree, knots, closed))]
    fn new(
        ndir: usize,
        control_points: PyReadonlyArrayDyn<'_, f64>,
        weights: Option<PyReadonlyArrayDyn<'_, f64>>,
        degree: Vec<Option<i64>>,
        knots: Vec<Option<PyReadonlyArray1<'_, f64>>>,
        closed: Vec<bool>,
    ) -> PyResult<Self> {
        let cshape = control_points.shape().to_vec();
        let cdata = slice(&control_points, "control_points")?;
        let wshape = weights.as_ref().map(|w| w.shape().to_vec());
        let wdata = match &weights {
            Some(w) => Some(slice(w, "weights")?),
            None => None,
        };
        let knot_refs: Vec<Option<&[f64]>> = knots
            .iter()
            .map(|k| {
                k.as_ref()
                    .map(|a| {
                        a.as_slice()
                            .map_err(|_| PyValueError::new_err("knots must be contiguous float64"))
                    })
                    .transpose()
            })
            .collect::<PyResult<_>>()?;
        let input = SplineInput {
            ndir,
            control_shape: &cshape,
            control_points: cdata,
            weights: wshape.as_deref().zip(wdata),
            degree: &degree,
            knots: &knot_refs,
            closed: &closed,
        };
        TensorSpline::new(input)
            .map(|inner| Self { inner })
            .map_err(value_error)
    }

    #[getter]
    fn ndir(&self) -> usize {
        self.inner.ndir()
    }
    #[getter]
    fn dim(&self) -> usize {
        self.inner.dim()
    }
    #[getter]
    fn rational(&self) -> bool {
        self.inner.is_rational()
    }
    #[getter]
    fn degree(&self) -> Vec<usize> {
        self.inner.directions().iter().map(|d| d.degree()).collect()
    }
    #[getter]
    fn closed(&self) -> Vec<bool> {
        self.inner.directions().iter().map(|d| d.closed()).collect()
    }
    #[getter]
    fn knots(&self) -> Vec<Vec<f64>> {
        self.inner
            .directions()
            .iter()
            .map(|d| d.knots().to_vec())
            .collect()
    }
    /// The homogeneous net the spline evaluates from (flat) and its weight
    /// scale, when that net is primary (the result of an operation); else None.
    #[getter]
    fn homogeneous<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<Option<(Bound<'py, PyArrayDyn<f64>>, f64)>> {
        self.inner
            .homogeneous()
            .map(|(net, scale)| Ok((to_array(py, net.to_vec(), vec![net.len()])?, scale)))
            .transpose()
    }

    /// A spline from what `homogeneous` gives (see the core's `from_homogeneous`).
    #[staticmethod]
    #[allow(clippy::too_many_arguments)]
    fn from_homogeneous(
        dim: usize,
        degree: Vec<usize>,
        knots: Vec<Vec<f64>>,
        n: Vec<usize>,
        closed: Vec<bool>,
        rational: bool,
        net: PyReadonlyArrayDyn<'_, f64>,
        wscale: f64,
    ) -> PyResult<Self> {
        let k: Vec<&[f64]> = knots.iter().map(Vec::as_slice).collect();
        let net = slice(&net, "net")?;
        TensorSpline::from_homogeneous(dim, &degree, &k, &n, &closed, rational, net, wscale)
            .map(|inner| Self { inner })
            .map_err(value_error)
    }
    #[getter]
    fn domain(&self) -> Vec<(f64, f64)> {
        self.inner.directions().iter().map(|d| d.domain()).collect()
    }
    #[getter]
    fn control_points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        to_array(
            py,
            self.inner.control_points().to_vec(),
            self.inner.control_shape(),
        )
    }
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArrayDyn<f64>>>> {
        let shape: Vec<usize> = self.inner.directions().iter().map(|d| d.n()).collect();
        self.inner
            .weights()
            .map(|w| to_array(py, w.to_vec(), shape))
            .transpose()
    }

    /// Points at `params` of shape (N, ndir): an array (N, dim).
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        params: PyReadonlyArrayDyn<'py, f64>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        rows(py, &params, &[self.inner.dim()], |p, o| {
            self.inner.evaluate_into(p, o)
        })
    }

    /// The mixed derivative `deriv` at `params` (N, ndir): an array (N, dim).
    fn derivative<'py>(
        &self,
        py: Python<'py>,
        params: PyReadonlyArrayDyn<'py, f64>,
        deriv: Vec<i64>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        rows(py, &params, &[self.inner.dim()], |p, o| {
            self.inner.derivative_into(p, &deriv, o)
        })
    }

    /// The Jacobian at `params` (N, ndir): an array (N, dim, ndir).
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        params: PyReadonlyArrayDyn<'py, f64>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        rows(
            py,
            &params,
            &[self.inner.dim(), self.inner.ndir()],
            |p, o| self.inner.jacobian_into(p, o),
        )
    }

    /// Points (or a derivative) on a tensor grid: an array (len(g0), ..., dim),
    /// or written into `out` (a C-contiguous, writable float64 array of that
    /// shape, a `numpy.memmap` included), which is returned.
    #[pyo3(signature = (grids, deriv=None, out=None))]
    fn evaluate_grid<'py>(
        &self,
        py: Python<'py>,
        grids: Vec<PyReadonlyArray1<'py, f64>>,
        deriv: Option<Vec<i64>>,
        out: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let slices = grids
            .iter()
            .map(|g| {
                g.as_slice()
                    .map_err(|_| PyValueError::new_err("grid arrays must be contiguous float64"))
            })
            .collect::<PyResult<Vec<&[f64]>>>()?;
        let mut shape: Vec<usize> = slices.iter().map(|s| s.len()).collect();
        shape.push(self.inner.dim());
        let Some(out) = out else {
            bsolid_core::limits::check_grid_result(&shape).map_err(value_error)?;
            return fill_new(py, "u, v, w", shape, |o| {
                self.inner.evaluate_grid_into(&slices, deriv.as_deref(), o)
            });
        };
        // the user's memory: no allocation, so no check of the result's size
        let arr = out_array(&out, &shape)?;
        {
            let mut rw = arr.try_readwrite().map_err(|_| {
                PyValueError::new_err("out must not share memory with u, v, w or be in use")
            })?;
            let o = rw
                .as_slice_mut()
                .map_err(|_| PyValueError::new_err("out must be C-contiguous"))?;
            py.detach(|| self.inner.evaluate_grid_into(&slices, deriv.as_deref(), o))
                .map_err(value_error)?;
        }
        Ok(arr)
    }

    fn refine(&self, py: Python<'_>, direction: i64, values: Vec<f64>) -> PyResult<Self> {
        wrap(py.detach(|| self.inner.refine(direction, &values)))
    }
    fn insert_knot(
        &self,
        py: Python<'_>,
        direction: i64,
        value: f64,
        times: i64,
    ) -> PyResult<Self> {
        wrap(py.detach(|| self.inner.insert_knot(direction, value, times)))
    }
    fn elevate_degree(&self, py: Python<'_>, direction: i64, times: i64) -> PyResult<Self> {
        wrap(py.detach(|| self.inner.elevate_degree(direction, times)))
    }
    fn clamped(&self, py: Python<'_>) -> PyResult<Self> {
        wrap(py.detach(|| self.inner.clamped()))
    }
    fn split(&self, py: Python<'_>, direction: i64, value: f64) -> PyResult<(Self, Self)> {
        let (a, b) = py
            .detach(|| self.inner.split(direction, value))
            .map_err(value_error)?;
        Ok((Self { inner: a }, Self { inner: b }))
    }
    fn restrict(&self, py: Python<'_>, bounds: Vec<Option<(f64, f64)>>) -> PyResult<Self> {
        wrap(py.detach(|| self.inner.restrict(&bounds)))
    }
    fn reverse(&self, direction: i64) -> PyResult<Self> {
        wrap(self.inner.reverse(direction))
    }
    fn swap(&self, d1: i64, d2: i64) -> PyResult<Self> {
        wrap(self.inner.swap(d1, d2))
    }
    fn affine(&self, a: Vec<f64>, b: Vec<f64>) -> PyResult<Self> {
        wrap(self.inner.affine(&a, &b))
    }
    fn iso(&self, direction: i64, value: f64) -> PyResult<Self> {
        wrap(self.inner.iso(direction, value))
    }
    fn volume_centroid(&self, py: Python<'_>) -> PyResult<(f64, [f64; 3])> {
        py.detach(|| self.inner.volume_centroid())
            .map_err(value_error)
    }
    #[allow(clippy::type_complexity)]
    fn quadrature<'py>(
        &self,
        py: Python<'py>,
        nq: Option<[usize; 3]>,
    ) -> PyResult<(
        Bound<'py, PyArrayDyn<f64>>,
        Bound<'py, PyArrayDyn<f64>>,
        Bound<'py, PyArrayDyn<f64>>,
    )> {
        let nq = nq.unwrap_or_else(|| self.inner.default_quadrature_points());
        let q = py
            .detach(|| self.inner.quadrature(nq))
            .map_err(value_error)?;
        let n = q.weights.len();
        Ok((
            to_array(py, q.params, vec![n, 3])?,
            to_array(py, q.points, vec![n, 3])?,
            to_array(py, q.weights, vec![n])?,
        ))
    }
    fn jacobian_determinant<'py>(
        &self,
        py: Python<'py>,
        params: PyReadonlyArrayDyn<'py, f64>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        rows(py, &params, &[], |p, o| {
            let v = self.inner.jacobian_determinant(p)?;
            for (d, x) in o.iter_mut().zip(v) {
                d.write(x);
            }
            Ok(())
        })
    }
    /// `(valid, orientation, min_det, max_det, folded, degenerate, cells,
    /// status)`, each cell `(index, bounds, min_det, max_det, argmin,
    /// min_abs_boundary)`, `status` the core's classification.
    #[allow(clippy::type_complexity)]
    fn validity(
        &self,
        py: Python<'_>,
        samples: usize,
    ) -> PyResult<(
        bool,
        i8,
        f64,
        f64,
        Vec<usize>,
        Vec<usize>,
        Vec<([usize; 3], [(f64, f64); 3], f64, f64, [f64; 3], f64)>,
        &'static str,
    )> {
        let v = py
            .detach(|| self.inner.validity(samples))
            .map_err(value_error)?;
        let status = v.status();
        let cells = v
            .cells
            .into_iter()
            .map(|c| {
                (
                    c.index,
                    c.bounds,
                    c.min_interior,
                    c.max_interior,
                    c.argmin,
                    c.min_abs_boundary,
                )
            })
            .collect();
        Ok((
            v.valid,
            v.orientation,
            v.min_det,
            v.max_det,
            v.folded,
            v.degenerate,
            cells,
            status,
        ))
    }
    #[allow(clippy::type_complexity)]
    fn invert<'py>(
        &self,
        py: Python<'py>,
        points: PyReadonlyArrayDyn<'py, f64>,
        tol: Option<f64>,
    ) -> PyResult<(
        Bound<'py, PyArrayDyn<f64>>,
        Vec<bool>,
        Bound<'py, PyArrayDyn<f64>>,
    )> {
        let n = points.shape().first().copied().unwrap_or(0);
        let p = slice(&points, "points")?;
        let tol = tol.unwrap_or_else(|| self.inner.default_invert_tol());
        let r = py
            .detach(|| self.inner.invert(p, tol))
            .map_err(value_error)?;
        let params: Vec<f64> = r.iter().flat_map(|x| x.params).collect();
        let conv: Vec<bool> = r.iter().map(|x| x.converged).collect();
        let dist: Vec<f64> = r.iter().map(|x| x.distance).collect();
        Ok((
            to_array(py, params, vec![n, 3])?,
            conv,
            to_array(py, dist, vec![n])?,
        ))
    }
    /// Sample parameters per direction (`bsolid_core::mesh::sample_parameters`).
    #[pyo3(signature = (counts, per_span=None))]
    fn sample_parameters(
        &self,
        counts: Vec<Option<usize>>,
        per_span: Option<usize>,
    ) -> PyResult<Vec<Vec<f64>>> {
        if counts.len() != self.inner.ndir() {
            return Err(PyValueError::new_err(format!(
                "plot_points must have one count per direction ({}), got {}",
                self.inner.ndir(),
                counts.len()
            )));
        }
        self.inner
            .directions()
            .iter()
            .zip(&counts)
            .map(|(d, &c)| {
                bsolid_core::mesh::sample_parameters(d, c, per_span).map_err(value_error)
            })
            .collect()
    }
    #[pyo3(signature = (counts, per_span=None))]
    fn mesh<'py>(
        &self,
        py: Python<'py>,
        counts: Vec<Option<usize>>,
        per_span: Option<usize>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let m = py
            .detach(|| self.inner.mesh(&counts, per_span))
            .map_err(value_error)?;
        let d = mesh_dict(py, &m.mesh, self.inner.dim(), self.inner.ndir())?;
        let n = m.params.len() / self.inner.ndir();
        d.set_item(
            "params",
            to_array(py, m.params, vec![n, self.inner.ndir()])?,
        )?;
        if !m.det.is_empty() {
            d.set_item("det", to_array(py, m.det, vec![n])?)?;
        }
        let shape: Vec<usize> = m.samples.iter().map(Vec::len).collect();
        d.set_item("node_to_point", indices(py, &m.mesh.node_to_point, shape)?)?;
        d.set_item("samples", m.samples)?;
        Ok(d)
    }
    /// `(indices (N, nb), values (N, orders, nb), orders)`: the non-zero
    /// basis functions at `params` (N, ndir) and their derivatives of total
    /// order up to `deriv` (`bsolid_core::iga`).
    #[allow(clippy::type_complexity)]
    fn basis_functions<'py>(
        &self,
        py: Python<'py>,
        params: PyReadonlyArrayDyn<'py, f64>,
        deriv: i64,
    ) -> PyResult<(
        Bound<'py, PyArrayDyn<i64>>,
        Bound<'py, PyArrayDyn<f64>>,
        Vec<[usize; 3]>,
    )> {
        let n = params.shape().first().copied().unwrap_or(0);
        let p = slice(&params, "params")?;
        let b = py
            .detach(|| self.inner.basis_functions(p, deriv))
            .map_err(value_error)?;
        let no = b.orders.len();
        Ok((
            indices(py, &b.indices, vec![n, b.per_point])?,
            to_array(py, b.values, vec![n, no, b.per_point])?,
            b.orders,
        ))
    }

    /// The Bézier extraction as a dict of arrays (`bsolid_core::iga::Extraction`).
    fn bezier_extraction<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let e = py
            .detach(|| self.inner.bezier_extraction())
            .map_err(value_error)?;
        let d = PyDict::new(py);
        let (nel, per) = (e.elements(), e.per_element());
        let ops = PyList::empty(py);
        for (k, op) in e.operators.iter().enumerate() {
            let p1 = e.degree[k] + 1;
            ops.append(to_array(py, op.clone(), vec![e.spans[k].len(), p1, p1])?)?;
        }
        d.set_item("operators", ops)?;
        d.set_item("degree", e.degree.clone())?;
        d.set_item("spans", e.spans.clone())?;
        d.set_item("bounds", e.bounds.clone())?;
        d.set_item("ien", indices(py, &e.ien, vec![nel, per])?)?;
        d.set_item("points", to_array(py, e.points, vec![nel, per, e.dim])?)?;
        match e.weights {
            Some(w) => d.set_item("weights", to_array(py, w, vec![nel, per])?)?,
            None => d.set_item("weights", py.None())?,
        }
        Ok(d)
    }

    /// Gauss rules per Bézier element as a dict of arrays
    /// (`bsolid_core::iga::ElementQuadrature`).
    fn element_quadrature<'py>(
        &self,
        py: Python<'py>,
        nq: Vec<usize>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let q = py
            .detach(|| self.inner.element_quadrature(&nq))
            .map_err(value_error)?;
        let (nd, dim) = (self.inner.ndir(), self.inner.dim());
        let nqt: usize = nq.iter().product();
        let nel = q.weights.len() / nqt.max(1);
        let d = PyDict::new(py);
        d.set_item(
            "reference_points",
            to_array(py, q.reference_points, vec![nqt, nd])?,
        )?;
        d.set_item(
            "reference_weights",
            to_array(py, q.reference_weights, vec![nqt])?,
        )?;
        d.set_item("params", to_array(py, q.params, vec![nel, nqt, nd])?)?;
        d.set_item("points", to_array(py, q.points, vec![nel, nqt, dim])?)?;
        d.set_item("det", to_array(py, q.det, vec![nel, nqt])?)?;
        d.set_item("weights", to_array(py, q.weights, vec![nel, nqt])?)?;
        Ok(d)
    }
    fn boundary(&self) -> PyResult<Vec<Self>> {
        Ok(self
            .inner
            .boundary()
            .map_err(value_error)?
            .into_iter()
            .map(|inner| Self { inner })
            .collect())
    }
    fn edges(&self) -> PyResult<Vec<Self>> {
        Ok(self
            .inner
            .edges()
            .map_err(value_error)?
            .into_iter()
            .map(|inner| Self { inner })
            .collect())
    }
}

fn wrap(r: bsolid_core::Result<TensorSpline>) -> PyResult<PyTensorSpline> {
    r.map(|inner| PyTensorSpline { inner }).map_err(value_error)
}

fn indices<'py>(
    py: Python<'py>,
    v: &[usize],
    shape: Vec<usize>,
) -> PyResult<Bound<'py, PyArrayDyn<i64>>> {
    let data: Vec<i64> = v.iter().map(|&x| x as i64).collect();
    data.into_pyarray(py).reshape(shape)
}

fn mesh_dict<'py>(
    py: Python<'py>,
    m: &bsolid_core::mesh::GridMesh,
    dim: usize,
    nd: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let n = m.points.len() / dim;
    d.set_item("points", to_array(py, m.points.clone(), vec![n, dim])?)?;
    let per = if nd == 3 { 8 } else { 4 };
    d.set_item(
        "cells",
        indices(py, &m.cells, vec![m.cells.len() / per, per])?,
    )?;
    d.set_item(
        "boundary_quads",
        indices(py, &m.boundary_quads, vec![m.boundary_quads.len() / 4, 4])?,
    )?;
    d.set_item(
        "boundary_tris",
        indices(py, &m.boundary_tris, vec![m.boundary_tris.len() / 3, 3])?,
    )?;
    Ok(d)
}

/// The mesh of a grid of points (`MakeMesh` / `MakePolyhedrons`); `tol`
/// None welds by the core's relative rule.
#[pyfunction]
#[pyo3(signature = (name, axes, grid, closed, tol=None))]
fn mesh_from_grid<'py>(
    py: Python<'py>,
    name: &str,
    axes: usize,
    grid: PyReadonlyArrayDyn<'py, f64>,
    closed: Vec<bool>,
    tol: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let shape = grid.shape().to_vec();
    let g = slice(&grid, "grid")?;
    let m = py
        .detach(|| bsolid_core::mesh::mesh_of_grid(name, axes, g, &shape, &closed, tol))
        .map_err(value_error)?;
    let nd = axes;
    let dim = shape[nd];
    let d = mesh_dict(py, &m, dim, nd)?;
    d.set_item(
        "node_to_point",
        indices(py, &m.node_to_point, shape[..nd].to_vec())?,
    )?;
    Ok(d)
}

/// `(quads, triangles)` of the boundary of hexahedra given by their cells
/// (`bsolid_core::mesh::hex_cells_boundary`).
#[pyfunction]
#[allow(clippy::type_complexity)]
fn hex_cells_boundary(
    py: Python<'_>,
    cells: Vec<[usize; 8]>,
) -> (Vec<[usize; 4]>, Vec<[usize; 3]>) {
    py.detach(|| bsolid_core::mesh::hex_cells_boundary(&cells))
}

/// Exact shapes and spline-building operations (`bsolid_core::shapes`).
#[pyfunction]
fn shape_box(origin: [f64; 3], size: [f64; 3]) -> PyResult<PyTensorSpline> {
    wrap(shapes::make_box(origin, size))
}
#[pyfunction]
fn shape_cylinder(
    radius: f64,
    inner_radius: f64,
    height: f64,
    angle: f64,
    z0: f64,
) -> PyResult<PyTensorSpline> {
    wrap(shapes::cylinder(radius, inner_radius, height, angle, z0))
}
#[pyfunction]
fn shape_torus(major: f64, minor: f64, inner_minor: f64, angle: f64) -> PyResult<PyTensorSpline> {
    wrap(shapes::torus(major, minor, inner_minor, angle))
}
#[pyfunction]
fn shape_sphere(radius: f64, inner_radius: f64) -> PyResult<PyTensorSpline> {
    wrap(shapes::sphere(radius, inner_radius))
}
#[pyfunction]
fn shape_helix(
    py: Python<'_>,
    radius: f64,
    tube_radius: f64,
    inner_tube_radius: f64,
    pitch: f64,
    turns: f64,
    tolerance: f64,
) -> PyResult<(PyTensorSpline, f64)> {
    let (s, dev) = py
        .detach(|| {
            shapes::helix(
                radius,
                tube_radius,
                inner_tube_radius,
                pitch,
                turns,
                tolerance,
            )
        })
        .map_err(value_error)?;
    Ok((PyTensorSpline { inner: s }, dev))
}
#[pyfunction]
fn op_extrude(s: &PyTensorSpline, vector: [f64; 3]) -> PyResult<PyTensorSpline> {
    wrap(shapes::extrude(&s.inner, vector))
}
#[pyfunction]
fn op_revolve(
    s: &PyTensorSpline,
    point: [f64; 3],
    axis: [f64; 3],
    angle: f64,
) -> PyResult<PyTensorSpline> {
    wrap(shapes::revolve(&s.inner, point, axis, angle))
}
#[pyfunction]
fn op_ruled(a: &PyTensorSpline, b: &PyTensorSpline) -> PyResult<PyTensorSpline> {
    wrap(shapes::ruled(&a.inner, &b.inner))
}
#[pyfunction]
#[pyo3(signature = (items, degree, params=None))]
fn op_loft(
    items: Vec<PyRef<'_, PyTensorSpline>>,
    degree: usize,
    params: Option<Vec<f64>>,
) -> PyResult<PyTensorSpline> {
    let refs: Vec<&TensorSpline> = items.iter().map(|s| &s.inner).collect();
    wrap(shapes::loft(&refs, degree, params.as_deref()))
}
#[pyfunction]
fn op_sweep(
    section: &PyTensorSpline,
    path: &PyTensorSpline,
    sections: usize,
) -> PyResult<PyTensorSpline> {
    wrap(shapes::sweep(&section.inner, &path.inner, sections))
}

/// The rotation matrix by `angle` (about `axis` in 3-D), row-major.
#[pyfunction]
#[pyo3(signature = (dim, angle, axis=None))]
fn rotation_matrix(dim: usize, angle: f64, axis: Option<Vec<f64>>) -> PyResult<Vec<f64>> {
    bsolid_core::ops::rotation_matrix(dim, angle, axis.as_deref()).map_err(value_error)
}

/// Splits a matrix as Python passes it (its shape and its values, row-major)
/// into `(A, b)` for `TensorSpline::affine`: a `dim x dim` linear one, or a
/// `(dim + 1) x (dim + 1)` affine one whose last row is `0 ... 0 1`. Parsing
/// the user's matrix is the binding's; the messages are the core's variants.
#[pyfunction]
fn split_affine(
    dim: usize,
    rows: usize,
    cols: usize,
    m: Vec<f64>,
) -> PyResult<(Vec<f64>, Vec<f64>)> {
    if rows.checked_mul(cols) != Some(m.len()) {
        return Err(value_error(Error::DataLength {
            param: "matrix".into(),
            shape: vec![rows, cols],
            expected: rows.saturating_mul(cols),
            got: m.len(),
        }));
    }
    if rows == dim && cols == dim {
        return Ok((m, vec![0.0; dim]));
    }
    if rows != dim + 1 || cols != dim + 1 {
        return Err(value_error(Error::MatrixSize {
            dim,
            got: format!("{rows} x {cols}"),
        }));
    }
    let (body, last) = m.split_at(dim * cols);
    if last[..dim].iter().any(|&x| x != 0.0) || last[dim] != 1.0 {
        return Err(value_error(Error::NotAffine {
            last_row: last.to_vec(),
        }));
    }
    let mut a = Vec::with_capacity(dim * dim);
    let mut b = Vec::with_capacity(dim);
    for row in body.chunks_exact(cols) {
        a.extend_from_slice(&row[..dim]);
        b.push(row[dim]);
    }
    Ok((a, b))
}

/// `BSplineBasis[{degree, knots}, index, t]`, or its `deriv`-th derivative, at every t.
#[pyfunction]
#[pyo3(signature = (degree, knots, index, t, deriv))]
fn basis_function<'py>(
    py: Python<'py>,
    degree: i64,
    knots: Vec<f64>,
    index: i64,
    t: PyReadonlyArray1<'py, f64>,
    deriv: i64,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let ts = t
        .as_slice()
        .map_err(|_| PyValueError::new_err("t must be contiguous float64"))?;
    let n = ts.len();
    let out = py
        .detach(|| basis::basis_function(degree, &knots, index, ts, deriv))
        .map_err(value_error)?;
    to_array(py, out, vec![n])
}

/// The default knot vector: clamped uniform on [0, 1], or uniform periodic when closed.
#[pyfunction]
fn default_knots(n: i64, degree: i64, closed: bool) -> PyResult<Vec<f64>> {
    bsolid_core::knots::generate(n, degree, closed).map_err(value_error)
}

/// Checks a knot vector; raises ValueError naming the rule broken.
#[pyfunction]
fn validate_knots(knots: Vec<f64>, n: i64, degree: i64, closed: bool) -> PyResult<()> {
    bsolid_core::knots::check(&knots, n, degree, closed).map_err(value_error)
}

/// The thread that imported the module: Python runs signal handlers there only.
static MAIN_THREAD: std::sync::OnceLock<std::thread::ThreadId> = std::sync::OnceLock::new();

/// The core's interrupt hook: on Python's main thread, run the signal
/// handlers (taking the GIL back for a moment) and report whether one raised
/// (Ctrl-C); elsewhere never (no thread but the main one sees signals, and a
/// worker must not wait for a GIL its caller may hold).
fn interrupted() -> bool {
    if MAIN_THREAD.get() != Some(&std::thread::current().id()) {
        return false;
    }
    Python::attach(|py| py.check_signals().is_err())
}

/// Sets the size limit of one request in bytes; returns the previous one.
#[pyfunction]
fn set_max_bytes(bytes: usize) -> usize {
    bsolid_core::limits::set_max_bytes(bytes)
}

/// Refuses a voxel occupancy of `shape` above the size limit
/// (`bsolid_core::limits::check_voxels`), before any work.
#[pyfunction]
fn check_voxels(shape: [usize; 3]) -> PyResult<()> {
    bsolid_core::limits::check_voxels(&shape)
        .map(|_| ())
        .map_err(value_error)
}

/// The size limit of one request in bytes.
#[pyfunction]
fn max_bytes() -> usize {
    bsolid_core::limits::max_bytes()
}

/// The occupancy test of a solid on grids of one pitch
/// (`bsolid_core::voxel::Occupancy`).
#[pyclass(frozen, module = "bsolid._core", name = "Occupancy")]
struct PyOccupancy {
    inner: bsolid_core::voxel::Occupancy,
}

#[pymethods]
impl PyOccupancy {
    #[new]
    #[pyo3(signature = (solid, pitch, tol=None, cell_boxes=None))]
    fn new(
        py: Python<'_>,
        solid: &Bound<'_, PyTensorSpline>,
        pitch: [f64; 3],
        tol: Option<f64>,
        cell_boxes: Option<usize>,
    ) -> PyResult<Self> {
        let s = &solid.get().inner;
        let tol = tol.unwrap_or_else(|| s.default_invert_tol());
        let cells = cell_boxes.unwrap_or(bsolid_core::voxel::CELL_BOXES);
        py.detach(|| bsolid_core::voxel::Occupancy::new(s, pitch, tol, cells))
            .map(|inner| Self { inner })
            .map_err(value_error)
    }
    /// `(sub-cells, boundary patches, regions)`.
    #[getter]
    fn summary(&self) -> (usize, usize, bool) {
        self.inner.summary()
    }
    /// The occupancy of `origin + (start + i) * pitch` over `shape` and
    /// `(tested, inverted, regions)`.
    #[allow(clippy::type_complexity)]
    fn classify<'py>(
        &self,
        py: Python<'py>,
        origin: [f64; 3],
        start: [usize; 3],
        shape: [usize; 3],
    ) -> PyResult<(Bound<'py, PyArrayDyn<bool>>, (usize, usize, usize))> {
        let (occ, st) = py
            .detach(|| self.inner.classify(origin, start, shape))
            .map_err(value_error)?;
        let a = occ.into_pyarray(py).reshape(shape.to_vec())?;
        Ok((a, (st.tested, st.inverted, st.regions)))
    }
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyTensorSpline>()?;
    m.add_class::<PyOccupancy>()?;
    let _ = MAIN_THREAD.set(std::thread::current().id());
    bsolid_core::limits::set_interrupt_hook(interrupted);
    m.add_function(wrap_pyfunction!(set_max_bytes, m)?)?;
    m.add_function(wrap_pyfunction!(max_bytes, m)?)?;
    m.add_function(wrap_pyfunction!(check_voxels, m)?)?;
    m.add("MAX_DEGREE", bsolid_core::limits::MAX_DEGREE)?;
    m.add("HEX_FACES", bsolid_core::mesh::HEX_FACES.to_vec())?;
    m.add("DEFAULT_MAX_BYTES", bsolid_core::limits::DEFAULT_MAX_BYTES)?;
    m.add_function(wrap_pyfunction!(basis_function, m)?)?;
    m.add_function(wrap_pyfunction!(default_knots, m)?)?;
    m.add_function(wrap_pyfunction!(rotation_matrix, m)?)?;
    for f in [
        wrap_pyfunction!(shape_box, m)?,
        wrap_pyfunction!(shape_cylinder, m)?,
        wrap_pyfunction!(shape_torus, m)?,
        wrap_pyfunction!(shape_sphere, m)?,
        wrap_pyfunction!(shape_helix, m)?,
        wrap_pyfunction!(op_extrude, m)?,
        wrap_pyfunction!(op_revolve, m)?,
        wrap_pyfunction!(op_ruled, m)?,
        wrap_pyfunction!(op_loft, m)?,
        wrap_pyfunction!(op_sweep, m)?,
        wrap_pyfunction!(mesh_from_grid, m)?,
        wrap_pyfunction!(hex_cells_boundary, m)?,
    ] {
        m.add_function(f)?;
    }
    m.add_function(wrap_pyfunction!(split_affine, m)?)?;
    m.add_function(wrap_pyfunction!(validate_knots, m)?)?;
    m.add("MAX_DERIV", bsolid_core::tensor::MAX_DERIV)?;
    Ok(())
}
