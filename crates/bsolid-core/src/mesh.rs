//! Meshes from tensor grids of points: the paper's `MakeMesh` (quads) and
//! `MakePolyhedrons` (hexahedra), with points shared between cells, and the
//! outer boundary extracted, oriented outward and free of degenerate faces.
//!
//! Welding merges points only where the solid is continuous (see
//! [`grid_mesh`]): the seam of a closed direction (by index), lines of the
//! parameter box's faces that collapse to a point (an axis, a pole, a centre
//! circle), and seams where two boundary faces coincide with the solid on
//! both sides. Faces that coincide with the solid on the same side (a folded
//! solid) are never glued, and every tolerance is relative to a direction's
//! extent (plus the rounding of each coordinate), never one absolute number,
//! so slender solids keep their points.

use std::collections::HashMap;

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::tensor::{Direction, TensorSpline};

/// VTK's vertex order of a hexahedron, as offsets `(di, dj, dk)` on the grid.
pub const HEX_CORNERS: [[usize; 3]; 8] = [
    [0, 0, 0],
    [1, 0, 0],
    [1, 1, 0],
    [0, 1, 0],
    [0, 0, 1],
    [1, 0, 1],
    [1, 1, 1],
    [0, 1, 1],
];

/// The six faces of a VTK hexahedron (vertex positions in `HEX_CORNERS`),
/// each counter-clockwise seen from outside for a cell of positive volume.
pub const HEX_FACES: [[usize; 4]; 6] = [
    [0, 3, 2, 1],
    [4, 5, 6, 7],
    [0, 1, 5, 4],
    [1, 2, 6, 5],
    [2, 3, 7, 6],
    [3, 0, 4, 7],
];

/// The parameter-box side each of `HEX_FACES` lies on: (axis, 0 = low end, 1 = high end).
const HEX_FACE_SIDES: [(usize, usize); 6] = [(2, 0), (2, 1), (1, 0), (0, 1), (1, 1), (0, 0)];

/// A mesh built from a grid: shared points, cells, boundary faces.
#[derive(Debug, Clone, Default)]
pub struct GridMesh {
    /// Unique points, `dim` coordinates each.
    pub points: Vec<f64>,
    /// For every grid node (C order), its index in `points`.
    pub node_to_point: Vec<usize>,
    /// Cells: 8 (hexahedra) or 4 (quads) point indices each; a collapsed
    /// cell repeats indices.
    pub cells: Vec<usize>,
    /// Boundary quads, 4 indices each, oriented outward (hex meshes).
    pub boundary_quads: Vec<usize>,
    /// Boundary triangles (quads with one collapsed edge), 3 indices each.
    pub boundary_tris: Vec<usize>,
}

/// Unique index per grid node: the last node of a closed direction is the first.
fn node_ids(shape: &[usize], closed: &[bool]) -> (Vec<usize>, Vec<usize>) {
    let uniq: Vec<usize> = shape
        .iter()
        .zip(closed)
        .map(|(&m, &c)| if c && m > 1 { m - 1 } else { m })
        .collect();
    let total: usize = shape.iter().product();
    let mut ids = Vec::with_capacity(total);
    let mut first = vec![usize::MAX; uniq.iter().product()];
    let mut idx = vec![0usize; shape.len()];
    for flat in 0..total {
        let mut rest = flat;
        for d in (0..shape.len()).rev() {
            idx[d] = rest % shape[d];
            rest /= shape[d];
        }
        let mut id = 0;
        for d in 0..shape.len() {
            id = id * uniq[d] + idx[d] % uniq[d];
        }
        ids.push(id);
        if first[id] == usize::MAX {
            first[id] = flat;
        }
    }
    (ids, first)
}

/// The weld tolerance along a direction, relative to that direction's extent
/// (the longest polyline of grid points along it).
pub const WELD_RELATIVE: f64 = 1e-10;

/// The rounding allowance of the weld tolerance, in units of roundoff of each
/// coordinate's largest magnitude: points evaluated from one control point
/// (a pole, an axis) differ by a few ulps of where they sit, not of their size.
pub const WELD_ROUNDING_ULPS: f64 = 64.0;

/// Per-coordinate thresholds: two points coincide when every coordinate
/// differs by at most its threshold.
#[derive(Debug, Clone)]
struct Tolerances {
    /// `[direction][coordinate]`: lines along a direction collapse within these.
    line: Vec<Vec<f64>>,
    /// `[coordinate]`: faces of a seam coincide within these.
    seam: Vec<f64>,
    /// `[coordinate]`: the largest magnitude in the grid.
    mag: Vec<f64>,
}

impl Tolerances {
    /// The rule of the module docs: `WELD_RELATIVE` times a direction's extent
    /// plus `WELD_ROUNDING_ULPS` ulps of each coordinate's largest magnitude;
    /// or `tol` for everything when given.
    fn new(grid: &[f64], shape: &[usize], dim: usize, tol: Option<f64>) -> Self {
        let nd = shape.len();
        let mut mag = vec![0.0f64; dim];
        for p in grid.chunks_exact(dim) {
            for (m, x) in mag.iter_mut().zip(p) {
                *m = m.max(x.abs());
            }
        }
        if let Some(t) = tol {
            return Self {
                line: vec![vec![t; dim]; nd],
                seam: vec![t; dim],
                mag,
            };
        }
        let strides = strides(shape);
        let total = grid.len() / dim;
        // the lines along d come in slabs of `s` side by side (a slab's points
        // are contiguous); each task takes up to LINES of them, in parallel
        const LINES: usize = 2048;
        let extent: Vec<f64> = (0..nd)
            .map(|d| {
                let s = strides[d];
                let slab = shape[d] * s;
                let tasks: Vec<(usize, usize)> = (0..total)
                    .step_by(slab)
                    .flat_map(|start| (0..s).step_by(LINES).map(move |i| (start, i)))
                    .collect();
                tasks
                    .par_iter()
                    .map(|&(start, i)| {
                        let width = LINES.min(s - i);
                        let mut len = [0.0f64; LINES];
                        for q in 0..shape[d] - 1 {
                            let here = &grid[(start + q * s + i) * dim..][..width * dim];
                            let next = &grid[(start + (q + 1) * s + i) * dim..][..width * dim];
                            for ((l, a), b) in len
                                .iter_mut()
                                .zip(here.chunks_exact(dim))
                                .zip(next.chunks_exact(dim))
                            {
                                *l += distance(a, b);
                            }
                        }
                        len[..width].iter().copied().fold(0.0f64, f64::max)
                    })
                    .reduce(|| 0.0, f64::max)
            })
            .collect();
        let rounding: Vec<f64> = mag
            .iter()
            .map(|m| WELD_ROUNDING_ULPS * f64::EPSILON * m)
            .collect();
        let shortest = extent.iter().copied().fold(f64::INFINITY, f64::min);
        Self {
            line: extent
                .iter()
                .map(|e| rounding.iter().map(|r| WELD_RELATIVE * e + r).collect())
                .collect(),
            seam: rounding
                .iter()
                .map(|r| WELD_RELATIVE * shortest + r)
                .collect(),
            mag,
        }
    }
}

/// The Euclidean distance; if that overflows, computed again on halved and
/// scaled coordinates (no difference of finite numbers overflows then).
fn distance(a: &[f64], b: &[f64]) -> f64 {
    let d2: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
    if d2.is_finite() {
        return d2.sqrt();
    }
    let diff = |(x, y): (&f64, &f64)| (0.5 * x - 0.5 * y).abs();
    let m = a.iter().zip(b).map(diff).fold(0.0f64, f64::max);
    if m == 0.0 {
        return 0.0;
    }
    2.0 * m
        * a.iter()
            .zip(b)
            .map(|p| (diff(p) / m).powi(2))
            .sum::<f64>()
            .sqrt()
}

fn within(a: &[f64], b: &[f64], thr: &[f64]) -> bool {
    a.iter()
        .zip(b)
        .zip(thr)
        .all(|((x, y), t)| (x - y).abs() <= *t)
}

/// C-order strides of a grid.
fn strides(shape: &[usize]) -> Vec<usize> {
    let mut s = vec![1usize; shape.len()];
    for d in (0..shape.len().saturating_sub(1)).rev() {
        s[d] = s[d + 1] * shape[d + 1];
    }
    s
}

/// Union-find whose root is the smallest index of its set (so a welded point
/// keeps the position of the first of its nodes in C order).
struct Sets(Vec<usize>);

impl Sets {
    fn find(&mut self, mut i: usize) -> usize {
        while self.0[i] != i {
            self.0[i] = self.0[self.0[i]];
            i = self.0[i];
        }
        i
    }
    fn union(&mut self, a: usize, b: usize) {
        let (a, b) = (self.find(a), self.find(b));
        if a != b {
            let (lo, hi) = if a < b { (a, b) } else { (b, a) };
            self.0[hi] = lo;
        }
    }
}

/// A facet of the parameter box's boundary: a cell's face (solids) or edge
/// (surfaces) lying on one side of the box, its vertices in the order that is
/// outward for a cell of positive orientation.
#[derive(Debug, Clone, Copy)]
struct Facet {
    v: [usize; 4],
    n: usize,
    /// The corners of its cell (a quad's four twice).
    cell: [usize; 8],
}

/// The distinct vertices of a facet in cyclic order, or `None` when it has
/// collapsed (fewer than `min` distinct vertices, or folded: a vertex twice
/// but not in a row).
fn ring(v: &[usize], min: usize) -> Option<Vec<usize>> {
    let mut r: Vec<usize> = Vec::with_capacity(4);
    for &x in v {
        if r.last() != Some(&x) {
            r.push(x);
        }
    }
    while r.len() > 1 && r[0] == r[r.len() - 1] {
        r.pop();
    }
    let mut u = r.clone();
    u.sort_unstable();
    u.dedup();
    (u.len() == r.len() && r.len() >= min).then_some(r)
}

/// The boundary of a hexahedral mesh given by its cells alone (8 point
/// indices each in VTK order, a collapsed cell repeating some): the cell
/// faces ([`HEX_FACES`]) used by exactly one cell, with collapsed vertices
/// removed by the rule of the grid meshes' boundary ([`ring`]: a face left
/// with fewer than 3 distinct vertices, or folded, is dropped), as quads and
/// triangles in the order first met, outward for cells of positive volume.
pub fn hex_cells_boundary(cells: &[[usize; 8]]) -> (Vec<[usize; 4]>, Vec<[usize; 3]>) {
    let mut seen: HashMap<Vec<usize>, Option<usize>> = HashMap::new();
    let mut faces: Vec<Vec<usize>> = Vec::new();
    for c in cells {
        for f in &HEX_FACES {
            let Some(r) = ring(&f.map(|x| c[x]), 3) else {
                continue;
            };
            let mut key = r.clone();
            key.sort_unstable();
            match seen.get_mut(&key) {
                Some(once) => *once = None,
                None => {
                    seen.insert(key, Some(faces.len()));
                    faces.push(r);
                }
            }
        }
    }
    let mut once: Vec<usize> = seen.into_values().flatten().collect();
    once.sort_unstable();
    let (mut quads, mut tris) = (Vec::new(), Vec::new());
    for i in once {
        match faces[i][..] {
            [a, b, c, d] => quads.push([a, b, c, d]),
            [a, b, c] => tris.push([a, b, c]),
            _ => {}
        }
    }
    (quads, tris)
}

/// Classes of points that coincide within `thr` (per coordinate), among `which`
/// (increasing): spatial hashing on the first three coordinates with cells at
/// least `thr` wide, so a match lies in one of the 3^3 neighbouring cells.
fn coincidence_classes(
    pts: &[f64],
    dim: usize,
    which: &[usize],
    thr: &[f64],
    mag: &[f64],
) -> HashMap<usize, usize> {
    let hd = dim.min(3);
    let cell: Vec<f64> = (0..hd).map(|c| thr[c].max(f64::EPSILON * mag[c])).collect();
    let key = |i: usize| -> [i64; 3] {
        let mut k = [0i64; 3];
        for c in 0..hd {
            if cell[c] > 0.0 {
                k[c] = (pts[i * dim + c] / cell[c]).floor() as i64;
            }
        }
        k
    };
    let mut buckets: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    let mut class = HashMap::with_capacity(which.len());
    for &i in which {
        let k = key(i);
        let mut found = None;
        'search: for o in 0..3usize.pow(hd as u32) {
            let mut nk = k;
            let mut rest = o;
            for x in nk.iter_mut().take(hd) {
                *x = x.saturating_add((rest % 3) as i64 - 1);
                rest /= 3;
            }
            if let Some(list) = buckets.get(&nk) {
                for &j in list {
                    if within(&pts[i * dim..][..dim], &pts[j * dim..][..dim], thr) {
                        found = Some(class[&j]);
                        break 'search;
                    }
                }
            }
        }
        let id = found.unwrap_or(i);
        class.insert(i, id);
        if found.is_none() {
            buckets.entry(k).or_default().push(i);
        }
    }
    class
}

/// The paper's `MakeMesh` (`axes == 2`, a grid `(m, n, dim)`) or
/// `MakePolyhedrons` (`axes == 3`, a grid `(l, m, n, 3)`), `name` the
/// function the user called: `shape` is the grid array's whole shape, and
/// [`grid_mesh`] does the rest.
///
/// # Errors
/// A grid with other than `axes + 1` axes (or, for polyhedrons, points of
/// other than 3 coordinates), and the errors of [`grid_mesh`].
pub fn mesh_of_grid(
    name: &str,
    axes: usize,
    grid: &[f64],
    shape: &[usize],
    closed: &[bool],
    tol: Option<f64>,
) -> Result<GridMesh> {
    let want = if axes == 2 {
        "(m, n, dim)"
    } else {
        "(l, m, n, 3)"
    };
    if shape.len() != axes + 1 || (axes == 3 && shape[3] != 3) {
        return Err(Error::Shape {
            param: format!("grid for {name}"),
            expected: format!("shape {want}"),
            got: shape.to_vec(),
        });
    }
    grid_mesh(grid, &shape[..axes], shape[axes], closed, tol)
}

/// Builds the mesh of a grid of `shape` (2 or 3 axes) of points with `dim`
/// coordinates each (C order).
///
/// Points are merged only where the mesh must be continuous:
/// - the last node of a `closed` axis is its first (by index, no tolerance);
/// - a collapsed line: a grid line lying in a boundary face of the parameter
///   box whose points all coincide (a cylinder's axis, a torus's centre circle,
///   a ball's poles and centre, an apex) becomes one point;
/// - a seam: two boundary facets (cell faces of a solid, cell edges of a
///   surface) that coincide and whose cells lie on opposite sides of them (the
///   solid continues across, as at the seam of a clamped full turn) are glued:
///   their points are merged and both stop being boundary. Facets that
///   coincide with their cells on the same side (a solid folded onto itself,
///   like the paper's first example) stay apart and stay boundary.
///
/// Points coincide when each coordinate differs by at most a threshold: with
/// `tol` given, `tol`; otherwise [`WELD_RELATIVE`] times the extent of the
/// line's direction (for seams, of the shortest direction) plus
/// [`WELD_ROUNDING_ULPS`] ulps of the coordinate's largest magnitude in the
/// grid. So a slender solid keeps its points however thin it is.
///
/// # Errors
/// A shape of other than 2 or 3 axes or with an axis below 2, a grid whose
/// length is not the shape's, non-finite points, or a `tol` that is negative
/// or not finite.
pub fn grid_mesh(
    grid: &[f64],
    shape: &[usize],
    dim: usize,
    closed: &[bool],
    tol: Option<f64>,
) -> Result<GridMesh> {
    let nd = shape.len();
    if !(2..=3).contains(&nd) || shape.iter().any(|&m| m < 2) {
        return Err(Error::Shape {
            param: "grid".into(),
            expected: "2 or 3 axes of at least 2 points each".into(),
            got: shape.to_vec(),
        });
    }
    if closed.len() != nd {
        return Err(Error::PerDirection {
            param: "closed".into(),
            item: "flag",
            ndir: nd,
            got: closed.len(),
        });
    }
    if dim == 0 {
        return Err(Error::BelowMinimum {
            param: "dim".into(),
            min: 1,
            value: 0,
        });
    }
    let expected = shape.iter().try_fold(dim, |a, &m| a.checked_mul(m));
    if expected != Some(grid.len()) {
        let mut full = shape.to_vec();
        full.push(dim);
        return Err(Error::DataLength {
            param: "grid".into(),
            shape: full,
            expected: expected.unwrap_or(usize::MAX),
            got: grid.len(),
        });
    }
    if let Some(i) = grid.iter().position(|x| !x.is_finite()) {
        return Err(Error::NonFinite {
            param: "grid".into(),
            at: format!("[{}]", i / dim),
            value: grid[i],
        });
    }
    if let Some(t) = tol {
        if !(t >= 0.0 && t.is_finite()) {
            return Err(Error::Negative {
                param: "tol".into(),
                value: t,
            });
        }
    }
    // the mesh's tables (points, cells, welding maps, boundary faces) at
    // their peak, about 200 bytes a grid point beyond the grid itself: checked
    // against the limit, then reserved once and released, so that memory the
    // system cannot give is a MemoryError here rather than an abort later
    let peak = crate::limits::check(
        "grid",
        "the mesh's tables",
        &[grid.len() / dim.max(1)],
        8 * (2 * dim + 8) + 8 * (1 << nd) + 64,
    )?;
    drop(crate::limits::try_with_capacity::<u8>(peak)?);
    let tols = Tolerances::new(grid, shape, dim, tol);
    let st = strides(shape);
    let (ids, first) = node_ids(shape, closed);
    let n_uniq = first.len();
    let mut pts = Vec::with_capacity(n_uniq * dim);
    for &f in &first {
        pts.extend_from_slice(&grid[f * dim..(f + 1) * dim]);
    }
    let mut sets = Sets((0..n_uniq).collect());

    // collapsed lines: in each boundary face, each line along a tangential axis
    for a in (0..nd).filter(|&a| !closed[a]) {
        for side in [0, shape[a] - 1] {
            for d in (0..nd).filter(|&d| d != a) {
                let t = (0..nd).find(|&t| t != a && t != d);
                for ti in 0..t.map_or(1, |t| shape[t]) {
                    let f0 = side * st[a] + t.map_or(0, |t| ti * st[t]);
                    let p0 = &grid[f0 * dim..][..dim];
                    let collapsed = (1..shape[d])
                        .all(|q| within(&grid[(f0 + q * st[d]) * dim..][..dim], p0, &tols.line[d]));
                    if collapsed {
                        for q in 1..shape[d] {
                            sets.union(ids[f0], ids[f0 + q * st[d]]);
                        }
                    }
                }
            }
        }
    }

    // the facets on the parameter box, with their cells' corners (unique node ids)
    let mut facets: Vec<Facet> = Vec::new();
    let node = |i: &[usize]| -> usize { ids[i.iter().zip(&st).map(|(a, b)| a * b).sum::<usize>()] };
    if nd == 2 {
        for i in 0..shape[0] - 1 {
            for j in 0..shape[1] - 1 {
                // edge k joins corners k and k + 1: on v = low, u = high, v = high, u = low
                let on = [
                    !closed[1] && j == 0,
                    !closed[0] && i + 2 == shape[0],
                    !closed[1] && j + 2 == shape[1],
                    !closed[0] && i == 0,
                ];
                if !on.contains(&true) {
                    continue;
                }
                let c = [
                    node(&[i, j]),
                    node(&[i + 1, j]),
                    node(&[i + 1, j + 1]),
                    node(&[i, j + 1]),
                ];
                for k in (0..4).filter(|&k| on[k]) {
                    facets.push(Facet {
                        v: [c[k], c[(k + 1) % 4], 0, 0],
                        n: 2,
                        cell: [c[0], c[1], c[2], c[3], c[0], c[1], c[2], c[3]],
                    });
                }
            }
        }
    } else {
        for i in 0..shape[0] - 1 {
            for j in 0..shape[1] - 1 {
                for k in 0..shape[2] - 1 {
                    let at = [i, j, k];
                    let on = |axis: usize, side: usize| {
                        !closed[axis] && at[axis] == if side == 0 { 0 } else { shape[axis] - 2 }
                    };
                    if !HEX_FACE_SIDES.iter().any(|&(axis, side)| on(axis, side)) {
                        continue;
                    }
                    let c = HEX_CORNERS.map(|o| node(&[i + o[0], j + o[1], k + o[2]]));
                    for (f, &(axis, side)) in HEX_FACES.iter().zip(&HEX_FACE_SIDES) {
                        if on(axis, side) {
                            facets.push(Facet {
                                v: f.map(|x| c[x]),
                                n: 4,
                                cell: c,
                            });
                        }
                    }
                }
            }
        }
    }

    // seams: coinciding facets whose cells lie on opposite sides are glued
    let min_ring = if nd == 3 { 3 } else { 2 };
    let rings: Vec<Option<Vec<usize>>> = facets
        .iter()
        .map(|f| {
            let v: Vec<usize> = f.v[..f.n].iter().map(|&x| sets.find(x)).collect();
            ring(&v, min_ring)
        })
        .collect();
    let mut used: Vec<usize> = rings.iter().flatten().flatten().copied().collect();
    used.sort_unstable();
    used.dedup();
    let class = coincidence_classes(&pts, dim, &used, &tols.seam, &tols.mag);
    let mut groups: HashMap<Vec<usize>, Vec<usize>> = HashMap::new();
    let mut order: Vec<Vec<usize>> = Vec::new();
    for (fi, r) in rings.iter().enumerate() {
        let Some(r) = r else { continue };
        let mut key: Vec<usize> = r.iter().map(|v| class[v]).collect();
        key.sort_unstable();
        if key.windows(2).any(|w| w[0] == w[1]) {
            continue; // two of its corners coincide: it cannot be matched vertex by vertex
        }
        let g = groups.entry(key.clone()).or_default();
        if g.is_empty() {
            order.push(key);
        }
        g.push(fi);
    }
    let mut glued = vec![false; facets.len()];
    for key in &order {
        let g = &groups[key];
        for x in 0..g.len() {
            for y in x + 1..g.len() {
                let (a, b) = (g[x], g[y]);
                if glued[a] || glued[b] {
                    continue;
                }
                let (Some(ra), Some(rb)) = (&rings[a], &rings[b]) else {
                    continue;
                };
                if !opposite_sides(&pts, dim, nd, [ra, rb], [&facets[a].cell, &facets[b].cell]) {
                    continue;
                }
                glued[a] = true;
                glued[b] = true;
                for &va in ra {
                    if let Some(&vb) = rb.iter().find(|&&vb| class[&vb] == class[&va]) {
                        sets.union(va, vb);
                    }
                }
            }
        }
    }

    // compact: one point per set, at its first node's position
    let mut new_index = vec![usize::MAX; n_uniq];
    let mut points = Vec::new();
    let mut count = 0;
    for i in 0..n_uniq {
        if sets.find(i) == i {
            new_index[i] = count;
            points.extend_from_slice(&pts[i * dim..(i + 1) * dim]);
            count += 1;
        }
    }
    let mut map = |i: usize| new_index[sets.find(i)];
    let node_to_point: Vec<usize> = ids.iter().map(|&id| map(id)).collect();
    let mut cells = Vec::with_capacity(
        shape.iter().map(|m| m - 1).product::<usize>() * if nd == 3 { 8 } else { 4 },
    );
    let at = |i: &[usize]| node_to_point[i.iter().zip(&st).map(|(a, b)| a * b).sum::<usize>()];
    if nd == 2 {
        for i in 0..shape[0] - 1 {
            for j in 0..shape[1] - 1 {
                cells.extend([
                    at(&[i, j]),
                    at(&[i + 1, j]),
                    at(&[i + 1, j + 1]),
                    at(&[i, j + 1]),
                ]);
            }
        }
    } else {
        for i in 0..shape[0] - 1 {
            for j in 0..shape[1] - 1 {
                for k in 0..shape[2] - 1 {
                    for o in HEX_CORNERS {
                        cells.push(at(&[i + o[0], j + o[1], k + o[2]]));
                    }
                }
            }
        }
    }
    let mut mesh = GridMesh::default();
    if nd == 3 {
        let mut quads = Vec::new();
        let mut tris = Vec::new();
        for (f, _) in facets.iter().zip(&glued).filter(|(_, g)| !**g) {
            let v: Vec<usize> = f.v.iter().map(|&x| map(x)).collect();
            match ring(&v, 3) {
                Some(r) if r.len() == 4 => quads.extend(r),
                Some(r) => tris.extend(r),
                None => {}
            }
        }
        if dim == 3 {
            if signed_cells_volume(&cells, &points) < 0.0 {
                // a left-handed parametrisation: mirror every cell (swap its w-layers)
                // so that cells have positive volume in VTK's order
                for c in cells.chunks_exact_mut(8) {
                    let (lo, hi) = c.split_at_mut(4);
                    lo.swap_with_slice(hi);
                }
            }
            orient_outward(&mut quads, &mut tris, &points);
        }
        mesh.boundary_quads = quads;
        mesh.boundary_tris = tris;
    }
    mesh.points = points;
    mesh.node_to_point = node_to_point;
    mesh.cells = cells;
    Ok(mesh)
}

/// Whether the cells of two coinciding facets lie on opposite sides of them
/// (the solid or surface continues across), each clearly off the facet.
///
/// Solids in space and surfaces in the plane: the signs of the cells' offsets
/// (cell centroid minus facet centroid) along the facet's normal. Otherwise
/// (a surface in space, where an edge has no sides): the offsets, taken
/// across the edge, point away from each other (make an angle above 90
/// degrees); a surface folded back onto itself has them parallel.
fn opposite_sides(
    pts: &[f64],
    dim: usize,
    nd: usize,
    rings: [&[usize]; 2],
    cells: [&[usize]; 2],
) -> bool {
    let ([ra, rb], [ca, cb]) = (rings, cells);
    let p = |i: usize| &pts[i * dim..(i + 1) * dim];
    let mean = |ix: &[usize]| -> Vec<f64> {
        let mut m = vec![0.0; dim];
        for &i in ix {
            for (a, x) in m.iter_mut().zip(p(i)) {
                *a += x;
            }
        }
        m.iter().map(|a| a / ix.len() as f64).collect()
    };
    let (fa, fb) = (mean(ra), mean(rb));
    let off = |c: &[usize], f: &[f64]| -> Vec<f64> {
        mean(c).iter().zip(f).map(|(a, b)| a - b).collect()
    };
    let (mut oa, mut ob) = (off(ca, &fa), off(cb, &fb));
    let dot = |a: &[f64], b: &[f64]| -> f64 { a.iter().zip(b).map(|(x, y)| x * y).sum() };
    let clear = |s: f64, n: &[f64], o: &[f64]| s.abs() > 1e-9 * dot(n, n).sqrt() * dot(o, o).sqrt();
    let normal: Option<Vec<f64>> = if nd == 3 && dim == 3 {
        // Newell's normal of facet a, about its centroid
        let mut n = vec![0.0; 3];
        for k in 0..ra.len() {
            let (a, b) = (p(ra[k]), p(ra[(k + 1) % ra.len()]));
            let (a, b) = (
                [a[0] - fa[0], a[1] - fa[1], a[2] - fa[2]],
                [b[0] - fa[0], b[1] - fa[1], b[2] - fa[2]],
            );
            n[0] += a[1] * b[2] - a[2] * b[1];
            n[1] += a[2] * b[0] - a[0] * b[2];
            n[2] += a[0] * b[1] - a[1] * b[0];
        }
        Some(n)
    } else if nd == 2 && dim == 2 {
        let (a, b) = (p(ra[0]), p(ra[1]));
        Some(vec![b[1] - a[1], a[0] - b[0]])
    } else {
        None
    };
    match normal {
        Some(n) => {
            let (sa, sb) = (dot(&n, &oa), dot(&n, &ob));
            sa * sb < 0.0 && clear(sa, &n, &oa) && clear(sb, &n, &ob)
        }
        None => {
            if nd == 2 {
                // across the edge: drop the offsets' components along it
                let t: Vec<f64> = p(ra[1]).iter().zip(p(ra[0])).map(|(a, b)| a - b).collect();
                let tt = dot(&t, &t);
                if tt > 0.0 {
                    for o in [&mut oa, &mut ob] {
                        let s = dot(o, &t) / tt;
                        for (x, y) in o.iter_mut().zip(&t) {
                            *x -= s * y;
                        }
                    }
                }
            }
            let s = dot(&oa, &ob);
            s < 0.0 && clear(s, &oa, &ob)
        }
    }
}

/// The sum of the signed volumes of the straight-edged cells (5 tetrahedra each).
fn signed_cells_volume(cells: &[usize], points: &[f64]) -> f64 {
    let p = |i: usize| [points[3 * i], points[3 * i + 1], points[3 * i + 2]];
    let tet = |a: [f64; 3], b: [f64; 3], c: [f64; 3], d: [f64; 3]| {
        let (u, v, w) = (
            [b[0] - a[0], b[1] - a[1], b[2] - a[2]],
            [c[0] - a[0], c[1] - a[1], c[2] - a[2]],
            [d[0] - a[0], d[1] - a[1], d[2] - a[2]],
        );
        u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0])
            + u[2] * (v[0] * w[1] - v[1] * w[0])
    };
    cells
        .chunks_exact(8)
        .map(|c| {
            [
                (0, 1, 3, 4),
                (1, 2, 3, 6),
                (1, 3, 4, 6),
                (3, 4, 6, 7),
                (1, 4, 5, 6),
            ]
            .iter()
            .map(|&(a, b, cc, d)| tet(p(c[a]), p(c[b]), p(c[cc]), p(c[d])))
            .sum::<f64>()
        })
        .sum()
}

/// Turns the boundary faces (consistently oriented, from the cells' order)
/// outward: the volume they enclose by the divergence theorem, taken about
/// the points' mean (so that a small solid far from the origin keeps it), is
/// made positive.
fn orient_outward(quads: &mut [usize], tris: &mut [usize], points: &[f64]) {
    let n = points.len() / 3;
    if n == 0 {
        return;
    }
    let mut c = [0.0; 3];
    for q in points.chunks_exact(3) {
        for k in 0..3 {
            c[k] += q[k] / n as f64;
        }
    }
    let p = |i: usize| {
        [
            points[3 * i] - c[0],
            points[3 * i + 1] - c[1],
            points[3 * i + 2] - c[2],
        ]
    };
    let tet = |a: [f64; 3], b: [f64; 3], c: [f64; 3]| {
        a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
            + a[2] * (b[0] * c[1] - b[1] * c[0])
    };
    let mut vol = 0.0;
    for q in quads.chunks_exact(4) {
        vol += tet(p(q[0]), p(q[1]), p(q[2])) + tet(p(q[0]), p(q[2]), p(q[3]));
    }
    for t in tris.chunks_exact(3) {
        vol += tet(p(t[0]), p(t[1]), p(t[2]));
    }
    if vol < 0.0 {
        for q in quads.chunks_exact_mut(4) {
            q.swap(1, 3);
        }
        for t in tris.chunks_exact_mut(3) {
            t.swap(1, 2);
        }
    }
}

/// Sample parameters of one direction: `count` equally spaced over the
/// domain (the paper's PlotPoints), or by default every knot of the domain
/// and, for a curved direction (degree >= 2), a few samples in every span
/// (`per_span`, by default `ceil(24 / spans)` clamped to [2, 8]) so that mesh
/// lines follow the knots.
///
/// # Errors
/// A count below 2.
pub fn sample_parameters(
    dir: &Direction,
    count: Option<usize>,
    per_span: Option<usize>,
) -> Result<Vec<f64>> {
    let (lo, hi) = dir.domain();
    if per_span == Some(0) {
        return Err(Error::BelowMinimum {
            param: "per_span".into(),
            min: 1,
            value: 0,
        });
    }
    if let Some(n) = count {
        if n < 2 {
            return Err(Error::BelowMinimum {
                param: "plot_points".into(),
                min: 2,
                value: n.try_into().unwrap_or(i64::MAX),
            });
        }
        crate::limits::check("plot_points", "the sample parameters", &[n], 8)?;
        let mut t = crate::limits::try_with_capacity(n)?;
        t.extend((0..n).map(|i| {
            if i + 1 == n {
                hi
            } else {
                lo + (hi - lo) * i as f64 / (n - 1) as f64
            }
        }));
        return Ok(t);
    }
    let k = dir.knots();
    let mut breaks: Vec<f64> = k[dir.degree()..=dir.n_net()].to_vec();
    breaks.dedup();
    let spans = breaks.len() - 1;
    let per = match per_span {
        Some(k) if dir.degree() > 1 => k,
        _ if dir.degree() <= 1 => 1,
        _ => 24usize.div_ceil(spans).clamp(2, 8),
    };
    let total = spans
        .checked_mul(per)
        .and_then(|c| c.checked_add(1))
        .unwrap_or(usize::MAX);
    crate::limits::check("per_span", "the sample parameters", &[total], 8)?;
    let mut t = crate::limits::try_with_capacity(total)?;
    for w in breaks.windows(2) {
        for q in 0..per {
            t.push(w[0] + (w[1] - w[0]) * q as f64 / per as f64);
        }
    }
    t.push(hi);
    Ok(t)
}

/// A spline's mesh over its sample grid, with the samples, the parameters
/// and (solids in 3-D) `det J` of every mesh point.
#[derive(Debug, Clone)]
pub struct SplineMesh {
    /// The mesh.
    pub mesh: GridMesh,
    /// Sample parameters per direction.
    pub samples: Vec<Vec<f64>>,
    /// Parameters of every mesh point (`ndir` each).
    pub params: Vec<f64>,
    /// `det J` at every mesh point (solids in 3-D), else empty.
    pub det: Vec<f64>,
}

impl TensorSpline {
    /// Samples the spline on its grid (see [`sample_parameters`]) and builds
    /// the quad (surface) or hexahedral (solid) mesh, welded as
    /// [`grid_mesh`] does: a closed direction's seam by index, collapsed lines
    /// and seams where the solid continues across within a tolerance relative
    /// to each direction's extent.
    ///
    /// # Errors
    /// A curve, or a bad count.
    pub fn mesh(&self, counts: &[Option<usize>], per_span: Option<usize>) -> Result<SplineMesh> {
        if self.ndir < 2 {
            return Err(Error::NeedsKind {
                op: "mesh",
                expected: "a surface or a solid",
                ndir: self.ndir,
                dim: self.dim,
            });
        }
        if counts.len() != self.ndir {
            return Err(Error::PerDirection {
                param: "plot_points".into(),
                item: "count",
                ndir: self.ndir,
                got: counts.len(),
            });
        }
        let samples: Vec<Vec<f64>> = self
            .directions()
            .iter()
            .zip(counts)
            .map(|(d, &c)| sample_parameters(d, c, per_span))
            .collect::<Result<_>>()?;
        let shape: Vec<usize> = samples.iter().map(Vec::len).collect();
        // per grid point: its coordinates (grid, welded points), parameters,
        // det J, a cell's corner indices and the welding tables, as bytes
        let per_point = 8 * (3 * self.dim + 2 * self.ndir + 2) + 8 * (1 << self.ndir) + 64;
        crate::limits::check(
            if per_span.is_some() {
                "per_span"
            } else {
                "plot_points"
            },
            &format!(
                "the mesh ({} sample points)",
                shape
                    .iter()
                    .map(|s| s.to_string())
                    .collect::<Vec<_>>()
                    .join(" x ")
            ),
            &shape,
            per_point,
        )?;
        let refs: Vec<&[f64]> = samples.iter().map(Vec::as_slice).collect();
        let grid = self.evaluate_grid(&refs, None)?;
        let closed: Vec<bool> = self.directions().iter().map(|d| d.closed).collect();
        let mesh = grid_mesh(&grid, &shape, self.dim, &closed, None)?;
        let npts = mesh.points.len() / self.dim;
        let mut params = vec![0.0; npts * self.ndir];
        let mut seen = vec![false; npts];
        let total: usize = shape.iter().product();
        let mut det_nodes = Vec::new();
        if self.ndir == 3 && self.dim == 3 {
            det_nodes = self.jacobian_determinant_grid([&samples[0], &samples[1], &samples[2]])?;
        }
        let mut det = if det_nodes.is_empty() {
            Vec::new()
        } else {
            vec![0.0; npts]
        };
        let mut idx = vec![0usize; self.ndir];
        for flat in 0..total {
            let p = mesh.node_to_point[flat];
            if seen[p] {
                continue;
            }
            seen[p] = true;
            let mut rest = flat;
            for d in (0..self.ndir).rev() {
                idx[d] = rest % shape[d];
                rest /= shape[d];
            }
            for d in 0..self.ndir {
                params[p * self.ndir + d] = samples[d][idx[d]];
            }
            if !det.is_empty() {
                det[p] = det_nodes[flat];
            }
        }
        Ok(SplineMesh {
            mesh,
            samples,
            params,
            det,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two cubes side by side lose their shared face (10 quads); a cell with
    /// a collapsed edge (a wedge) gives two triangles and drops its
    /// collapsed face, by the grid meshes' rule.
    #[test]
    fn boundary_of_hexahedra_given_by_cells() {
        let (q, t) = hex_cells_boundary(&[[0, 1, 2, 3, 4, 5, 6, 7], [1, 8, 9, 2, 5, 10, 11, 6]]);
        assert_eq!((q.len(), t.len()), (10, 0));
        assert!(!q.iter().any(|f| {
            let mut s = f.to_vec();
            s.sort_unstable();
            s == [1, 2, 5, 6]
        }));
        // the edge 4-5 collapsed onto 7-6: vertices 4 = 7 and 5 = 6
        let (q, t) = hex_cells_boundary(&[[0, 1, 2, 3, 7, 6, 6, 7]]);
        assert_eq!((q.len(), t.len()), (3, 2), "{q:?} {t:?}");
    }

    fn cube_grid(n: usize) -> Vec<f64> {
        let mut g = Vec::new();
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    g.extend([i as f64, j as f64, k as f64]);
                }
            }
        }
        g
    }

    #[test]
    fn cube_counts() {
        let m = grid_mesh(&cube_grid(3), &[3, 3, 3], 3, &[false; 3], None).unwrap();
        assert_eq!(m.points.len() / 3, 27);
        assert_eq!(m.cells.len() / 8, 8);
        assert_eq!(m.boundary_quads.len() / 4, 24);
        assert!(m.boundary_tris.is_empty());
    }

    #[test]
    fn closed_axis_merges_its_seam() {
        // a ring of 5 samples around (last = first)
        let mut g = Vec::new();
        for i in 0..2 {
            for j in 0..5 {
                let a = std::f64::consts::TAU * j as f64 / 4.0;
                for k in 0..2 {
                    let r = 1.0 + i as f64;
                    g.extend([r * a.cos(), r * a.sin(), k as f64]);
                }
            }
        }
        let m = grid_mesh(&g, &[2, 5, 2], 3, &[false, true, false], None).unwrap();
        assert_eq!(m.points.len() / 3, 2 * 4 * 2);
        assert_eq!(m.cells.len() / 8, 4);
        assert_eq!(m.boundary_quads.len() / 4, 16);
        // the same ring not marked closed: its two end faces coincide with the
        // solid on both sides, so they are glued as a seam
        let open = grid_mesh(&g, &[2, 5, 2], 3, &[false; 3], None).unwrap();
        assert_eq!(open.points.len(), m.points.len());
        assert_eq!(open.boundary_quads.len(), m.boundary_quads.len());
    }

    fn boxed(size: [f64; 3], n: [usize; 3]) -> Vec<f64> {
        let mut g = Vec::new();
        for i in 0..n[0] {
            for j in 0..n[1] {
                for k in 0..n[2] {
                    let t = [i, j, k];
                    g.extend((0..3).map(|d| size[d] * t[d] as f64 / (n[d] - 1) as f64));
                }
            }
        }
        g
    }

    #[test]
    fn slender_boxes_keep_their_points() {
        for size in [[1e6, 1e-5, 1e-5], [1e-8, 1e8, 1.0], [1e-300, 1e300, 1.0]] {
            let m = grid_mesh(&boxed(size, [3, 2, 2]), &[3, 2, 2], 3, &[false; 3], None).unwrap();
            assert_eq!(m.points.len() / 3, 12, "{size:?}");
            assert_eq!(m.boundary_quads.len() / 4, 2 * (2 + 1 + 2), "{size:?}");
        }
    }

    #[test]
    fn a_folded_grid_keeps_its_faces() {
        // y goes 0, 1, 0 along v: the v0 and v1 faces coincide with the cells on
        // the same side (y > 0), and so do the two halves of the other faces
        let mut g = Vec::new();
        for i in 0..2 {
            for j in 0..3 {
                for k in 0..2 {
                    g.extend([i as f64, if j == 1 { 1.0 } else { 0.0 }, k as f64]);
                }
            }
        }
        let m = grid_mesh(&g, &[2, 3, 2], 3, &[false; 3], None).unwrap();
        assert_eq!(m.points.len() / 3, 12);
        assert_eq!(m.boundary_quads.len() / 4, 2 * (2 + 2 + 1));
    }

    #[test]
    fn collapsed_lines_become_points() {
        // a solid cone over a square: the w1 face collapses to its apex
        let mut g = Vec::new();
        for i in 0..3 {
            for j in 0..3 {
                for k in 0..2 {
                    let s = 1.0 - k as f64;
                    g.extend([s * i as f64, s * j as f64, k as f64]);
                }
            }
        }
        let m = grid_mesh(&g, &[3, 3, 2], 3, &[false; 3], None).unwrap();
        assert_eq!(m.points.len() / 3, 9 + 1);
        // the base's 4 quads, and 4 sides of 2 triangles
        assert_eq!(m.boundary_quads.len() / 4, 4);
        assert_eq!(m.boundary_tris.len() / 3, 8);
    }

    #[test]
    fn bad_input() {
        let g = cube_grid(2);
        let err = |r: Result<GridMesh>| r.unwrap_err().to_string();
        assert_eq!(
            err(grid_mesh(&g, &[2, 2, 2], 3, &[false; 3], Some(-1.0))),
            "tol must be finite and at least 0, got -1"
        );
        assert!(err(grid_mesh(&g, &[2, 2, 1], 3, &[false; 3], None))
            .starts_with("grid must have 2 or 3 axes"));
        assert_eq!(
            err(grid_mesh(&g[..9], &[2, 2, 2], 3, &[false; 3], None)),
            "grid has 9 values, but its shape (2, 2, 2, 3) needs 24"
        );
        assert_eq!(
            err(grid_mesh(&g, &[2, 2, 2], 3, &[false; 2], None)),
            "closed must have one flag per direction (3), got 2"
        );
        let mut bad = g.clone();
        bad[4] = f64::NAN;
        assert_eq!(
            err(grid_mesh(&bad, &[2, 2, 2], 3, &[false; 3], None)),
            "grid must be finite, got NaN at [1]"
        );
    }
}
