//! Meshes from tensor grids of points: the paper's `MakeMesh` (quads) and
//! `MakePolyhedrons` (hexahedra), with points shared between cells, seams of
//! closed directions merged, collapsed faces welded, and the outer boundary
//! extracted, oriented outward and free of degenerate faces.

use std::collections::HashMap;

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

/// Welds points closer than `tol` (spatial hashing), among `candidates`.
/// Returns the representative of every point.
fn weld(points: &[f64], dim: usize, candidates: &[usize], tol: f64) -> Vec<usize> {
    let n = points.len() / dim;
    let mut rep: Vec<usize> = (0..n).collect();
    if !(tol > 0.0) {
        return rep;
    }
    let key = |i: usize| -> Vec<i64> {
        (0..dim)
            .map(|c| (points[i * dim + c] / tol).floor() as i64)
            .collect()
    };
    let mut buckets: HashMap<Vec<i64>, Vec<usize>> = HashMap::new();
    for &i in candidates {
        let k = key(i);
        // search the 3^dim neighbouring buckets
        let mut found = None;
        let mut offs = vec![-1i64; dim];
        'search: loop {
            let nk: Vec<i64> = k.iter().zip(&offs).map(|(a, b)| a + b).collect();
            if let Some(list) = buckets.get(&nk) {
                for &j in list {
                    let d2: f64 = (0..dim)
                        .map(|c| (points[i * dim + c] - points[j * dim + c]).powi(2))
                        .sum();
                    if d2 <= tol * tol {
                        found = Some(j);
                        break 'search;
                    }
                }
            }
            let mut c = 0;
            loop {
                if c == dim {
                    break 'search;
                }
                offs[c] += 1;
                if offs[c] <= 1 {
                    break;
                }
                offs[c] = -1;
                c += 1;
            }
        }
        match found {
            Some(j) => rep[i] = rep[j],
            None => buckets.entry(k).or_default().push(i),
        }
    }
    rep
}

/// Builds the mesh of a grid of `shape` (2 or 3 axes) of points with `dim`
/// coordinates each (C order), merging the seams of `closed` axes and welding
/// boundary points closer than `tol`.
pub fn grid_mesh(grid: &[f64], shape: &[usize], dim: usize, closed: &[bool], tol: f64) -> GridMesh {
    let nd = shape.len();
    let (ids, first) = node_ids(shape, closed);
    let n_uniq = first.len();
    let mut pts = Vec::with_capacity(n_uniq * dim);
    for &f in &first {
        pts.extend_from_slice(&grid[f * dim..(f + 1) * dim]);
    }
    // boundary nodes of the parameter box (closed axes have no boundary)
    let mut on_boundary = vec![false; n_uniq];
    let total: usize = shape.iter().product();
    let mut idx = vec![0usize; nd];
    for flat in 0..total {
        let mut rest = flat;
        for d in (0..nd).rev() {
            idx[d] = rest % shape[d];
            rest /= shape[d];
        }
        if (0..nd).any(|d| !closed[d] && (idx[d] == 0 || idx[d] + 1 == shape[d])) {
            on_boundary[ids[flat]] = true;
        }
    }
    let candidates: Vec<usize> = (0..n_uniq).filter(|&i| on_boundary[i]).collect();
    let rep = weld(&pts, dim, &candidates, tol);
    // compact
    let mut new_index = vec![usize::MAX; n_uniq];
    let mut points = Vec::new();
    let mut count = 0;
    for i in 0..n_uniq {
        if rep[i] == i {
            new_index[i] = count;
            points.extend_from_slice(&pts[i * dim..(i + 1) * dim]);
            count += 1;
        }
    }
    let node_to_point: Vec<usize> = ids.iter().map(|&id| new_index[rep[id]]).collect();
    let node = |i: usize, j: usize, k: usize| -> usize {
        if nd == 2 {
            node_to_point[i * shape[1] + j]
        } else {
            node_to_point[(i * shape[1] + j) * shape[2] + k]
        }
    };
    let mut cells = Vec::new();
    let mut mesh = GridMesh::default();
    if nd == 2 {
        for i in 0..shape[0].saturating_sub(1) {
            for j in 0..shape[1].saturating_sub(1) {
                cells.extend([
                    node(i, j, 0),
                    node(i + 1, j, 0),
                    node(i + 1, j + 1, 0),
                    node(i, j + 1, 0),
                ]);
            }
        }
    } else {
        let mut candidates = Vec::new();
        let last = [
            shape[0].saturating_sub(2),
            shape[1].saturating_sub(2),
            shape[2].saturating_sub(2),
        ];
        for i in 0..shape[0].saturating_sub(1) {
            for j in 0..shape[1].saturating_sub(1) {
                for k in 0..shape[2].saturating_sub(1) {
                    let start = cells.len();
                    for c in HEX_CORNERS {
                        cells.push(node(i + c[0], j + c[1], k + c[2]));
                    }
                    // only faces on the parameter box can be outer faces
                    let at = [i, j, k];
                    for (f, &(axis, side)) in HEX_FACES.iter().zip(&HEX_FACE_SIDES) {
                        if !closed[axis] && at[axis] == if side == 0 { 0 } else { last[axis] } {
                            candidates.push(f.map(|v| cells[start + v]));
                        }
                    }
                }
            }
        }
        if dim == 3 && signed_cells_volume(&cells, &points) < 0.0 {
            // a left-handed parametrisation: mirror every cell (swap its w-layers)
            // so that cells have positive volume in VTK's order
            for c in cells.chunks_exact_mut(8) {
                let (lo, hi) = c.split_at_mut(4);
                lo.swap_with_slice(hi);
            }
        }
        let (q, t) = hex_boundary(&candidates, &points, dim);
        mesh.boundary_quads = q;
        mesh.boundary_tris = t;
    }
    mesh.points = points;
    mesh.node_to_point = node_to_point;
    mesh.cells = cells;
    mesh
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

/// The outer faces among the parameter-box faces `candidates`: those that
/// appear once (a welded seam of a clamped full turn makes its two sides
/// cancel), with collapsed vertices removed (a quad with three distinct
/// vertices becomes a triangle, one with fewer is dropped), oriented outward
/// (the signed volume they enclose is made positive).
fn hex_boundary(candidates: &[[usize; 4]], points: &[f64], dim: usize) -> (Vec<usize>, Vec<usize>) {
    let mut count: HashMap<Vec<usize>, (usize, Vec<usize>)> = HashMap::new();
    {
        for face in candidates {
            // distinct vertices in cyclic order
            let mut ring: Vec<usize> = Vec::with_capacity(4);
            for &v in face.iter() {
                if ring.last() != Some(&v) && !(ring.len() == 3 && ring[0] == v) {
                    ring.push(v);
                }
            }
            if ring.len() > 1 && ring[0] == ring[ring.len() - 1] {
                ring.pop();
            }
            let mut uniq = ring.clone();
            uniq.sort_unstable();
            uniq.dedup();
            if uniq.len() < 3 || uniq.len() != ring.len() {
                continue; // collapsed to a segment or a point (or folded): not a face
            }
            let e = count.entry(uniq).or_insert((0, ring));
            e.0 += 1;
        }
    }
    let mut quads = Vec::new();
    let mut tris = Vec::new();
    let mut faces: Vec<&Vec<usize>> = count
        .values()
        .filter(|(n, _)| *n == 1)
        .map(|(_, r)| r)
        .collect();
    faces.sort();
    for ring in &faces {
        if ring.len() == 4 {
            quads.extend_from_slice(ring);
        } else {
            tris.extend_from_slice(ring);
        }
    }
    if dim == 3 {
        let p = |i: usize| [points[3 * i], points[3 * i + 1], points[3 * i + 2]];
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
    (quads, tris)
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let m = grid_mesh(&cube_grid(3), &[3, 3, 3], 3, &[false; 3], 1e-9);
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
        let m = grid_mesh(&g, &[2, 5, 2], 3, &[false, true, false], 1e-9);
        assert_eq!(m.points.len() / 3, 2 * 4 * 2);
        assert_eq!(m.cells.len() / 8, 4);
        assert_eq!(m.boundary_quads.len() / 4, 16);
    }
}

use crate::error::{Error, Result};
use crate::tensor::{Direction, TensorSpline};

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
        return Err(Error::Invalid {
            param: "per_span".into(),
            message: "must be at least 1, got 0".into(),
        });
    }
    if let Some(n) = count {
        if n < 2 {
            return Err(Error::Invalid {
                param: "plot_points".into(),
                message: format!("must be at least 2 per direction, got {n}"),
            });
        }
        return Ok((0..n)
            .map(|i| {
                if i + 1 == n {
                    hi
                } else {
                    lo + (hi - lo) * i as f64 / (n - 1) as f64
                }
            })
            .collect());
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
    let mut t = Vec::with_capacity(spans * per + 1);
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
    /// the quad (surface) or hexahedral (solid) mesh; a closed direction's
    /// seam is merged and collapsed faces welded (tolerance `1e-10` of the
    /// control net's size).
    ///
    /// # Errors
    /// A curve, or a bad count.
    pub fn mesh(&self, counts: &[Option<usize>], per_span: Option<usize>) -> Result<SplineMesh> {
        if self.ndir < 2 {
            return Err(Error::Invalid {
                param: "mesh".into(),
                message: "needs a surface or a solid; sample a curve instead".into(),
            });
        }
        if counts.len() != self.ndir {
            return Err(Error::Invalid {
                param: "plot_points".into(),
                message: format!(
                    "must have one count per direction ({}), got {}",
                    self.ndir,
                    counts.len()
                ),
            });
        }
        let samples: Vec<Vec<f64>> = self
            .directions()
            .iter()
            .zip(counts)
            .map(|(d, &c)| sample_parameters(d, c, per_span))
            .collect::<Result<_>>()?;
        let refs: Vec<&[f64]> = samples.iter().map(Vec::as_slice).collect();
        let grid = self.evaluate_grid(&refs, None)?;
        let shape: Vec<usize> = samples.iter().map(Vec::len).collect();
        let closed: Vec<bool> = self.directions().iter().map(|d| d.closed).collect();
        let size = self
            .control_points()
            .iter()
            .fold(1.0f64, |a, &x| a.max(x.abs()));
        let mesh = grid_mesh(&grid, &shape, self.dim, &closed, 1e-10 * size);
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
