//! Occupancy of voxel centres: which points of a regular world-space grid lie
//! in a solid ([`Occupancy`], docs/scale.md "Voxelising").
//!
//! A voxel centre is inside when an inversion of it converges (to the
//! inversion tolerance) at parameters in the domain, the rule of
//! [`TensorSpline::invert`]. Inverting every centre with the general
//! inversion is slow for the points outside (there the iteration looks for
//! the closest point and converges only linearly), so the occupancy is found
//! another way, with the same answer:
//!
//! - **Boxes.** The solid is cut by knot insertion (the same geometry) into
//!   about [`CELL_BOXES`] sub-cells, and each sub-cell's Bézier control points
//!   give an axis-aligned box that holds it (convex hull property; weights are
//!   positive). A centre in no box is outside.
//! - **Regions.** The boundary faces of the solid (all six, less the seams of
//!   closed directions) are cut the same way into patches about
//!   [`PATCH_VOXELS`] voxels across, each with its Bézier box. When the solid
//!   does not fold, the map is a local homeomorphism inside the domain, so
//!   the boundary of the solid lies in the image of the domain's boundary,
//!   and the occupancy is constant on any connected set that meets no patch
//!   box. "Does not fold" is the validity report's verdict (valid or
//!   left-handed) at its default sampling, [`VALIDITY_SAMPLES`] points per
//!   direction and knot-span cell: a fold between the samples is not seen.
//!   The block is cut into slabs of [`SLAB`] voxel layers (one parallel task
//!   each), and each slab is split like an octree: a box of voxels that meets
//!   no patch box takes the occupancy of one of its centres; one that does is
//!   split until it is a few voxels, whose centres are then tested one by
//!   one. The centres tested
//!   are those within a few voxels of the boundary, `O(n^2)` of an `n^3`
//!   grid. A folded solid has every centre in a box tested.
//! - **The test of one centre.** Newton's method in each sub-cell whose box
//!   holds the centre, from the sub-cell's middle, each step held to the
//!   sub-cell: it converges fast when the centre lies in the sub-cell (which
//!   is close to affine), and otherwise it stops on a face of the sub-cell
//!   with the step pointing out of it. A centre that no sub-cell hits, when
//!   some sub-cell could not decide (a step that does not decrease the
//!   distance, a singular Jacobian, no decision in [`CELL_ITERATIONS`]
//!   steps), is inverted by [`TensorSpline::invert`]'s iteration on the solid
//!   as given.

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use crate::analysis::Starts;
use crate::error::{Error, Result};
use crate::iga::BezierNets;
use crate::limits::{check, check_interrupt, try_filled};
use crate::tensor::TensorSpline;

/// About this many sub-cells of the solid give the boxes of the first test.
pub const CELL_BOXES: usize = 32768;
/// Boundary patches are cut to about this many voxels across (in voxel
/// units, each axis by its pitch): the centres tested one by one are those
/// within about this distance of the boundary.
pub const PATCH_VOXELS: f64 = 2.0;
/// Boundary patches, about, at most (their boxes take 48 bytes each; a face
/// keeps at least one patch per knot span): beyond, the patches are larger
/// and more centres are tested one by one.
pub const MAX_PATCHES: usize = 1 << 19;
/// Newton steps per sub-cell at most.
pub const CELL_ITERATIONS: usize = 24;
/// Interior samples per direction and knot-span cell of the validity check
/// that allows regions (the default of the validity report).
pub const VALIDITY_SAMPLES: usize = 4;
/// A box of at most this many voxels that meets the boundary is not split.
const LEAF: usize = 8;
/// Voxel layers (along the first axis) per parallel task.
pub const SLAB: usize = 4;

type Aabb = [f64; 6];

/// One sub-cell: its box in space and its parameter box.
#[derive(Debug, Clone, Copy)]
struct Cell {
    bx: Aabb,
    lo: [f64; 3],
    hi: [f64; 3],
}

/// Boxes binned on a uniform grid, for the boxes that hold a point and
/// whether any box meets a given box.
#[derive(Debug, Clone)]
struct Bins {
    lo: [f64; 3],
    hi: [f64; 3],
    inv: [f64; 3],
    n: [usize; 3],
    start: Vec<u32>,
    items: Vec<u32>,
}

impl Bins {
    fn new(boxes: &[Aabb]) -> Result<Self> {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for b in boxes {
            for c in 0..3 {
                lo[c] = lo[c].min(b[c]);
                hi[c] = hi[c].max(b[3 + c]);
            }
        }
        if boxes.is_empty() {
            lo = [0.0; 3];
            hi = [0.0; 3];
        }
        // about one bin per box, shared out by the extents
        let ext = [0, 1, 2].map(|c| (hi[c] - lo[c]).max(0.0));
        let big = ext.iter().fold(0.0f64, |m, &e| m.max(e));
        let target = (boxes.len().max(1) as f64).min(1e7);
        // and no bin narrower than half the median box, so that a box spans a
        // few bins per axis (boxes grown by a tolerance larger than the solid
        // would otherwise each fill every bin)
        let median = |c: usize| {
            let mut w: Vec<f64> = boxes.iter().map(|b| b[3 + c] - b[c]).collect();
            if w.is_empty() {
                return 0.0;
            }
            let mid = w.len() / 2;
            *w.select_nth_unstable_by(mid, f64::total_cmp).1
        };
        let n = if big > 0.0 {
            let rel = ext.map(|e| (e / big).max(1e-3));
            let k = (target / (rel[0] * rel[1] * rel[2])).cbrt();
            [0, 1, 2].map(|c| {
                let by_count = (rel[c] * k).ceil();
                let m = median(c);
                let by_size = if m > 0.0 {
                    (2.0 * ext[c] / m).ceil()
                } else {
                    by_count
                };
                (by_count.min(by_size) as usize).clamp(1, 1024)
            })
        } else {
            [1; 3]
        };
        let inv = [0, 1, 2].map(|c| {
            if ext[c] > 0.0 {
                n[c] as f64 / ext[c]
            } else {
                0.0
            }
        });
        let mut bins = Self {
            lo,
            hi,
            inv,
            n,
            start: Vec::new(),
            items: Vec::new(),
        };
        let total = n[0] * n[1] * n[2];
        let mut count = try_filled(total + 1, 0u32)?;
        for b in boxes {
            let (a, z) = bins.range(b);
            for i in a[0]..=z[0] {
                for j in a[1]..=z[1] {
                    for k in a[2]..=z[2] {
                        count[(i * n[1] + j) * n[2] + k + 1] += 1;
                    }
                }
            }
        }
        for i in 0..total {
            if u64::from(count[i]) + u64::from(count[i + 1]) > u64::from(u32::MAX) {
                return Err(Error::AboveMaximum {
                    param: "boxes".into(),
                    max: i64::from(u32::MAX),
                    value: i64::from(count[i]) + i64::from(count[i + 1]),
                });
            }
            count[i + 1] += count[i];
        }
        let mut items = try_filled(count[total] as usize, 0u32)?;
        let mut fill = count.clone();
        for (ib, b) in boxes.iter().enumerate() {
            let (a, z) = bins.range(b);
            for i in a[0]..=z[0] {
                for j in a[1]..=z[1] {
                    for k in a[2]..=z[2] {
                        let cell = (i * n[1] + j) * n[2] + k;
                        items[fill[cell] as usize] = ib as u32;
                        fill[cell] += 1;
                    }
                }
            }
        }
        bins.start = count;
        bins.items = items;
        Ok(bins)
    }

    /// The bin of coordinate `x` along axis `c`, clamped to the grid.
    fn bin(&self, c: usize, x: f64) -> usize {
        let t = ((x - self.lo[c]) * self.inv[c]).floor();
        if t.is_nan() || t < 0.0 {
            0
        } else {
            (t as usize).min(self.n[c] - 1)
        }
    }

    /// The bins a box overlaps (clamped to the grid).
    fn range(&self, b: &Aabb) -> ([usize; 3], [usize; 3]) {
        (
            [0, 1, 2].map(|c| self.bin(c, b[c])),
            [0, 1, 2].map(|c| self.bin(c, b[3 + c])),
        )
    }

    /// The boxes binned where `p` is (a superset of those holding it), or
    /// none when `p` is outside all.
    fn at(&self, p: &[f64; 3]) -> &[u32] {
        if !(0..3).all(|c| self.lo[c] <= p[c] && p[c] <= self.hi[c]) {
            return &[];
        }
        let [i, j, k] = [0, 1, 2].map(|c| self.bin(c, p[c]));
        let cell = (i * self.n[1] + j) * self.n[2] + k;
        &self.items[self.start[cell] as usize..self.start[cell + 1] as usize]
    }

    /// Whether any of `boxes` meets the box `q`.
    fn any_meets(&self, boxes: &[Aabb], q: &Aabb) -> bool {
        if !(0..3).all(|c| q[c] <= self.hi[c] && self.lo[c] <= q[3 + c]) {
            return false;
        }
        let (a, z) = self.range(q);
        for i in a[0]..=z[0] {
            for j in a[1]..=z[1] {
                for k in a[2]..=z[2] {
                    let cell = (i * self.n[1] + j) * self.n[2] + k;
                    for &ib in &self.items[self.start[cell] as usize..self.start[cell + 1] as usize]
                    {
                        if meets(&boxes[ib as usize], q) {
                            return true;
                        }
                    }
                }
            }
        }
        false
    }
}

fn meets(a: &Aabb, b: &Aabb) -> bool {
    (0..3).all(|c| a[c] <= b[3 + c] && b[c] <= a[3 + c])
}

fn holds(a: &Aabb, p: &[f64; 3]) -> bool {
    (0..3).all(|c| a[c] <= p[c] && p[c] <= a[3 + c])
}

/// Per element (non-empty knot-span box, C order) of `s`, its parameter box
/// and the box of its Bézier control points, grown by `grow`.
fn element_boxes(s: &TensorSpline, grow: f64) -> Result<Vec<Cell>> {
    let nets = BezierNets::new(s);
    check("cells", "the voxel boxes", &nets.counts, size_of::<Cell>())?;
    let (per, stride, rational) = (nets.per, s.stride, s.is_rational());
    let mut cells = try_filled(
        nets.elements(),
        Cell {
            bx: [0.0; 6],
            lo: [0.0; 3],
            hi: [0.0; 3],
        },
    )?;
    let knots = [0, 1, 2].map(|d| s.dirs[d].knots());
    cells.par_iter_mut().enumerate().for_each_init(
        || (vec![0.0; per * stride], vec![0.0; per * stride]),
        |(loc, tmp), (e, cell)| {
            nets.fill(s, e, loc, tmp, None);
            let mut bx = [
                f64::INFINITY,
                f64::INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::NEG_INFINITY,
                f64::NEG_INFINITY,
            ];
            for a in 0..per {
                let w = if rational { loc[a * stride + 3] } else { 1.0 };
                for c in 0..3 {
                    let x = loc[a * stride + c] / w;
                    bx[c] = bx[c].min(x);
                    bx[3 + c] = bx[3 + c].max(x);
                }
            }
            for c in 0..3 {
                // the Bézier points carry the rounding of the operators
                let pad = grow + 8.0 * f64::EPSILON * bx[c].abs().max(bx[3 + c].abs());
                bx[c] -= pad;
                bx[3 + c] += pad;
            }
            let el = nets.index(e);
            cell.bx = bx;
            cell.lo = [0, 1, 2].map(|d| knots[d][nets.spans[d][el[d]]]);
            cell.hi = [0, 1, 2].map(|d| knots[d][nets.spans[d][el[d]] + 1]);
        },
    );
    Ok(cells)
}

/// Values that cut every non-empty span of direction `d` of `s` into
/// `pieces(span)` equal parts.
fn cuts(s: &TensorSpline, d: usize, pieces: impl Fn(usize) -> usize) -> Vec<f64> {
    let dir = &s.dirs[d];
    let k = dir.knots();
    let mut out = Vec::new();
    for i in dir.degree()..dir.n_net() {
        if k[i] < k[i + 1] {
            let m = pieces(i);
            for q in 1..m {
                out.push(k[i] + (k[i + 1] - k[i]) * q as f64 / m as f64);
            }
        }
    }
    out
}

/// What Newton's method in one sub-cell found.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Verdict {
    /// Converged in the sub-cell: the centre is inside.
    Hit,
    /// Stopped on a face of the sub-cell with the step pointing out.
    Out,
    /// No decision.
    Unsure,
}

/// How the centres of a block were decided.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct VoxelStats {
    /// Centres tested one by one (Newton in sub-cells).
    pub tested: usize,
    /// Of those, the ones no sub-cell settled, inverted by the general
    /// iteration.
    pub inverted: usize,
    /// Boxes of voxels given one occupancy from one test.
    pub regions: usize,
}

/// The occupancy test of a solid on grids of one pitch ([module docs](self)).
pub struct Occupancy {
    /// The solid clamped (the same geometry): the sub-cells' evaluations.
    s: TensorSpline,
    /// The solid as given: the general inversion's (closed directions wrap).
    orig: TensorSpline,
    starts: Starts,
    cells: Vec<Cell>,
    cell_boxes: Vec<Aabb>,
    cell_bins: Bins,
    faces: Vec<Aabb>,
    face_bins: Bins,
    regions: bool,
    tol: f64,
    pitch: [f64; 3],
}

impl std::fmt::Debug for Occupancy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Occupancy")
            .field("cells", &self.cells.len())
            .field("patches", &self.faces.len())
            .field("regions", &self.regions)
            .field("tol", &self.tol)
            .field("pitch", &self.pitch)
            .finish()
    }
}

impl Occupancy {
    /// The test for grids of spacing `pitch` (per axis): `cell_boxes`
    /// sub-cells about ([`CELL_BOXES`] by default), patches of the boundary
    /// about [`PATCH_VOXELS`] voxels across, `tol` the inversion tolerance.
    ///
    /// # Errors
    /// Not a solid in 3-D, a pitch not positive and finite, a bad
    /// tolerance, boxes above the size limit.
    pub fn new(solid: &TensorSpline, pitch: [f64; 3], tol: f64, cell_boxes: usize) -> Result<Self> {
        if solid.ndir != 3 || solid.dim != 3 {
            return Err(Error::NeedsKind {
                op: "voxelize",
                expected: "a solid in 3-D",
                ndir: solid.ndir,
                dim: solid.dim,
            });
        }
        for &h in &pitch {
            if !(h > 0.0 && h.is_finite()) {
                return Err(Error::NotPositive {
                    param: "pitch".into(),
                    value: h,
                });
            }
        }
        if !(tol > 0.0 && tol.is_finite()) {
            return Err(Error::NotPositive {
                param: "tol".into(),
                value: tol,
            });
        }
        let s = solid.clamped()?;
        // sub-cells: every span cut alike, to about `cell_boxes` in all
        let spans = |t: &TensorSpline, d: usize| {
            let k = t.dirs[d].knots();
            (t.dirs[d].degree()..t.dirs[d].n_net())
                .filter(|&i| k[i] < k[i + 1])
                .count()
        };
        let ncells = (0..3).fold(1.0, |m, d| m * spans(&s, d) as f64);
        let cut = ((cell_boxes.max(1) as f64 / ncells).cbrt().round() as usize).max(1);
        let mut fine = s.clone();
        if cut > 1 {
            for d in 0..3 {
                let xs = cuts(&fine, d, |_| cut);
                fine = fine.refine(d as i64, &xs)?;
            }
        }
        // the margin of every box: the tolerance of a hit
        let cells = element_boxes(&fine, tol)?;
        // the validity report's default sampling (`validity_report()`)
        let regions = s.validity(VALIDITY_SAMPLES)?.valid;
        // boundary patches, measured in voxels
        let mut faces = Vec::new();
        let sides = s.boundary()?;
        let mut patches: Vec<TensorSpline> = Vec::new();
        for (f, face) in sides.into_iter().enumerate() {
            if solid.dirs[f / 2].closed() {
                continue; // the seam of a closed direction is inside the solid
            }
            patches.push(face);
        }
        let mut wanted: Vec<[Vec<usize>; 2]> = Vec::new();
        let mut total = 0.0;
        for face in &patches {
            let per = [0, 1].map(|t| {
                span_lengths(face, t, &pitch)
                    .iter()
                    .map(|&l| ((l / PATCH_VOXELS).ceil() as usize).max(1))
                    .collect::<Vec<_>>()
            });
            total += per[0].iter().sum::<usize>() as f64 * per[1].iter().sum::<usize>() as f64;
            wanted.push(per);
        }
        // over the cap: all patches larger alike
        let shrink = if total > MAX_PATCHES as f64 {
            (MAX_PATCHES as f64 / total).sqrt()
        } else {
            1.0
        };
        for (face, per) in patches.iter().zip(&wanted) {
            let mut fine = face.clone();
            for t in 0..2 {
                let counts = &per[t];
                let dir = &face.dirs[t];
                let k = dir.knots();
                let mut idx = 0;
                let mut map = vec![1usize; k.len()];
                for i in dir.degree()..dir.n_net() {
                    if k[i] < k[i + 1] {
                        map[i] = ((counts[idx] as f64 * shrink).floor() as usize).max(1);
                        idx += 1;
                    }
                }
                let xs = cuts(&fine, t, |i| map[i]);
                fine = fine.refine(t as i64, &xs)?;
            }
            faces.extend(element_boxes(&fine, tol)?.into_iter().map(|c| c.bx));
        }
        let cell_boxes: Vec<Aabb> = cells.iter().map(|c| c.bx).collect();
        let cell_bins = Bins::new(&cell_boxes)?;
        let face_bins = Bins::new(&faces)?;
        let starts = Starts::new(solid)?;
        Ok(Self {
            s,
            orig: solid.clone(),
            starts,
            cells,
            cell_boxes,
            cell_bins,
            faces,
            face_bins,
            regions,
            tol,
            pitch,
        })
    }

    /// Sub-cells, boundary patches, and whether regions away from the
    /// boundary take one test (the solid does not fold).
    pub fn summary(&self) -> (usize, usize, bool) {
        (self.cells.len(), self.faces.len(), self.regions)
    }

    /// The occupancy of the centres `origin + (start + i) * pitch`, `i` over
    /// `shape` (C order, the first axis slowest), and how it was decided.
    ///
    /// # Errors
    /// An origin not finite, a result above the size limit, an interrupt.
    pub fn classify(
        &self,
        origin: [f64; 3],
        start: [usize; 3],
        shape: [usize; 3],
    ) -> Result<(Vec<bool>, VoxelStats)> {
        crate::error::check_finite("origin", &origin, &[3])?;
        crate::limits::check_voxels(&shape)?;
        for c in 0..3 {
            if start[c].checked_add(shape[c]).is_none_or(|e| e > 1 << 53) {
                return Err(Error::AboveMaximum {
                    param: "start".into(),
                    max: 1 << 53,
                    value: i64::try_from(start[c]).unwrap_or(i64::MAX),
                });
            }
        }
        let mut out = try_filled(shape[0] * shape[1] * shape[2], false)?;
        let stats = [0, 1, 2].map(|_| AtomicUsize::new(0));
        let layer = shape[1] * shape[2];
        if layer == 0 {
            return Ok((out, VoxelStats::default()));
        }
        let centre =
            |i: [usize; 3]| [0, 1, 2].map(|c| origin[c] + (start[c] + i[c]) as f64 * self.pitch[c]);
        let group = SLAB * rayon::current_num_threads().max(1) * 2;
        for (g, chunk) in out.chunks_mut(group * layer).enumerate() {
            check_interrupt()?;
            chunk
                .par_chunks_mut(SLAB * layer)
                .enumerate()
                .for_each(|(k, slab)| {
                    let i0 = g * group + k * SLAB;
                    let rows = slab.len() / layer;
                    let mut local = VoxelStats::default();
                    let mut hint = usize::MAX;
                    let mut stack = vec![([i0, 0, 0], [i0 + rows, shape[1], shape[2]])];
                    while let Some((a, z)) = stack.pop() {
                        let lo = centre(a);
                        let hi = centre([z[0] - 1, z[1] - 1, z[2] - 1]);
                        let q = [lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]];
                        if !self.cell_bins.any_meets(&self.cell_boxes, &q) {
                            continue; // outside every box
                        }
                        let n = (z[0] - a[0]) * (z[1] - a[1]) * (z[2] - a[2]);
                        let set = |slab: &mut [bool], i: usize, j: usize, l: usize, v: bool| {
                            slab[((i - i0) * shape[1] + j) * shape[2] + l] = v;
                        };
                        if self.regions && !self.face_bins.any_meets(&self.faces, &q) {
                            local.regions += 1;
                            let m = [0, 1, 2].map(|c| (a[c] + z[c] - 1) / 2);
                            if self.inside(&centre(m), &mut hint, &mut local) {
                                for i in a[0]..z[0] {
                                    for j in a[1]..z[1] {
                                        for l in a[2]..z[2] {
                                            set(slab, i, j, l, true);
                                        }
                                    }
                                }
                            }
                            continue;
                        }
                        if n <= LEAF {
                            for i in a[0]..z[0] {
                                for j in a[1]..z[1] {
                                    for l in a[2]..z[2] {
                                        let v =
                                            self.inside(&centre([i, j, l]), &mut hint, &mut local);
                                        set(slab, i, j, l, v);
                                    }
                                }
                            }
                            continue;
                        }
                        // halve the longest side
                        let c = (0..3).max_by_key(|&c| z[c] - a[c]).unwrap_or(0);
                        let mid = (a[c] + z[c]) / 2;
                        let (mut z1, mut a2) = (z, a);
                        z1[c] = mid;
                        a2[c] = mid;
                        stack.push((a2, z));
                        stack.push((a, z1));
                    }
                    stats[0].fetch_add(local.tested, Ordering::Relaxed);
                    stats[1].fetch_add(local.inverted, Ordering::Relaxed);
                    stats[2].fetch_add(local.regions, Ordering::Relaxed);
                });
        }
        let [tested, inverted, regions] = stats.map(|a| a.into_inner());
        Ok((
            out,
            VoxelStats {
                tested,
                inverted,
                regions,
            },
        ))
    }

    /// Whether the centre `p` is inside ([module docs](self)); `hint` is the
    /// last sub-cell that held a centre, tried first.
    fn inside(&self, p: &[f64; 3], hint: &mut usize, stats: &mut VoxelStats) -> bool {
        stats.tested += 1;
        let mut unsure = false;
        if *hint < self.cells.len() && holds(&self.cells[*hint].bx, p) {
            match self.in_cell(&self.cells[*hint], p) {
                Verdict::Hit => return true,
                Verdict::Unsure => unsure = true,
                Verdict::Out => {}
            }
        }
        for &ic in self.cell_bins.at(p) {
            let ic = ic as usize;
            if ic == *hint || !holds(&self.cells[ic].bx, p) {
                continue;
            }
            match self.in_cell(&self.cells[ic], p) {
                Verdict::Hit => {
                    *hint = ic;
                    return true;
                }
                Verdict::Unsure => unsure = true,
                Verdict::Out => {}
            }
        }
        if unsure {
            stats.inverted += 1;
            return self.starts.invert_one(&self.orig, *p, self.tol).converged;
        }
        false
    }

    /// Newton's method for `r(x) = p` in one sub-cell, each step held to it.
    fn in_cell(&self, c: &Cell, p: &[f64; 3]) -> Verdict {
        let mut x = [0, 1, 2].map(|d| 0.5 * (c.lo[d] + c.hi[d]));
        let width = [0, 1, 2].map(|d| c.hi[d] - c.lo[d]);
        let Some((mut r, mut dist)) = self.residual(&x, p) else {
            return Verdict::Unsure;
        };
        let mut held_before = false;
        for _ in 0..CELL_ITERATIONS {
            if dist <= self.tol {
                return Verdict::Hit;
            }
            let mut j = [0.0; 9];
            if self.s.jacobian_into(&x, &mut j).is_err() {
                return Verdict::Unsure;
            }
            let Some(dx) = solve3(&j, &r) else {
                return Verdict::Unsure;
            };
            // the step, held to the sub-cell; how far it points out of it
            let mut y = x;
            let mut over = 0.0f64;
            for d in 0..3 {
                let t = x[d] + dx[d];
                y[d] = t.clamp(c.lo[d], c.hi[d]);
                over = over.max((t - y[d]).abs() / width[d]);
            }
            let held = over > 0.0;
            let moved = (0..3).fold(0.0f64, |m, d| m.max((y[d] - x[d]).abs() / width[d]));
            if held && held_before && over > 1e-6 && moved < 0.25 * over {
                // settled on a face with the solution beyond it
                return Verdict::Out;
            }
            // a step that does not decrease the distance is shortened
            let mut accepted = None;
            let mut step = 1.0;
            for _ in 0..8 {
                let z = [0, 1, 2].map(|d| x[d] + step * (y[d] - x[d]));
                if let Some((rz, dz)) = self.residual(&z, p) {
                    if dz < dist {
                        accepted = Some((z, rz, dz));
                        break;
                    }
                }
                step *= 0.5;
            }
            let Some((z, rz, dz)) = accepted else {
                // no decrease: settled on a face with the solution beyond it
                // (held there the step before too), or unsure
                return if held && held_before && over > 1e-6 {
                    Verdict::Out
                } else {
                    Verdict::Unsure
                };
            };
            x = z;
            r = rz;
            dist = dz;
            held_before = held;
        }
        if dist <= self.tol {
            Verdict::Hit
        } else {
            Verdict::Unsure
        }
    }

    fn residual(&self, x: &[f64; 3], p: &[f64; 3]) -> Option<([f64; 3], f64)> {
        let mut v = [0.0; 3];
        self.s.evaluate_into(x, &mut v).ok()?;
        let r = [v[0] - p[0], v[1] - p[1], v[2] - p[2]];
        let d = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
        d.is_finite().then_some((r, d))
    }
}

/// `J^{-1} (-r)` for the row-major 3x3 `J` (rows the coordinates, columns the
/// directions) by Cramer's rule, or `None` when `J` is singular to rounding.
fn solve3(j: &[f64; 9], r: &[f64; 3]) -> Option<[f64; 3]> {
    let m = |i: usize, k: usize| j[3 * i + k];
    let det = m(0, 0) * (m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1))
        - m(0, 1) * (m(1, 0) * m(2, 2) - m(1, 2) * m(2, 0))
        + m(0, 2) * (m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0));
    let scale = (0..3)
        .map(|k| (m(0, k).powi(2) + m(1, k).powi(2) + m(2, k).powi(2)).sqrt())
        .product::<f64>();
    if !(det.abs() > 1e-12 * scale) || !det.is_finite() {
        return None;
    }
    let b = [-r[0], -r[1], -r[2]];
    let col = |k: usize| -> f64 {
        let a = |i: usize, c: usize| if c == k { b[i] } else { m(i, c) };
        a(0, 0) * (a(1, 1) * a(2, 2) - a(1, 2) * a(2, 1))
            - a(0, 1) * (a(1, 0) * a(2, 2) - a(1, 2) * a(2, 0))
            + a(0, 2) * (a(1, 0) * a(2, 1) - a(1, 1) * a(2, 0))
    };
    let x = [col(0) / det, col(1) / det, col(2) / det];
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Per non-empty span of direction `t` of the surface `f`, the length in
/// voxels (each axis divided by its pitch) of the longest control polygon
/// over the span's control points.
fn span_lengths(f: &TensorSpline, t: usize, pitch: &[f64; 3]) -> Vec<f64> {
    let dirs = &f.dirs;
    let other = 1 - t;
    let (nt, no) = (dirs[t].n_net(), dirs[other].n_net());
    let stride = f.stride;
    let rational = f.is_rational();
    let point = |it: usize, io: usize| -> [f64; 3] {
        let (i, j) = if t == 0 { (it, io) } else { (io, it) };
        let off = (i * dirs[1].n_net() + j) * dirs[2].n_net() * stride;
        let w = if rational { f.net[off + 3] } else { 1.0 };
        [0, 1, 2].map(|c| f.net[off + c] / w / pitch[c])
    };
    let p = dirs[t].degree();
    let k = dirs[t].knots();
    let mut out = Vec::new();
    for s in p..nt {
        if k[s] < k[s + 1] {
            let mut best = 0.0f64;
            for io in 0..no {
                let mut len = 0.0;
                for it in s - p..s {
                    let (a, b) = (point(it, io), point(it + 1, io));
                    len += ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2))
                        .sqrt();
                }
                best = best.max(len);
            }
            out.push(if best.is_finite() { best.min(1e6) } else { 1e6 });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn torus() -> TensorSpline {
        crate::shapes::torus(2.0, 1.0, 0.0, std::f64::consts::TAU).expect("torus")
    }

    /// Every centre agrees with the general inversion, and regions decide
    /// most of the grid.
    #[test]
    fn agrees_with_the_inversion() {
        let t = torus();
        let n = [24usize, 24, 10];
        let origin = [-3.0 + 0.125, -3.0 + 0.125, -1.0 + 0.1];
        let pitch = [0.25, 0.25, 0.2];
        let occ = Occupancy::new(&t, pitch, t.default_invert_tol(), CELL_BOXES).expect("occupancy");
        let (got, stats) = occ.classify(origin, [0, 0, 0], n).expect("classify");
        let mut pts = Vec::new();
        for i in 0..n[0] {
            for j in 0..n[1] {
                for k in 0..n[2] {
                    pts.extend([
                        origin[0] + i as f64 * pitch[0],
                        origin[1] + j as f64 * pitch[1],
                        origin[2] + k as f64 * pitch[2],
                    ]);
                }
            }
        }
        let inv = t.invert(&pts, t.default_invert_tol()).expect("invert");
        let want: Vec<bool> = inv.iter().map(|x| x.converged).collect();
        assert_eq!(got, want);
        assert!(stats.regions > 0);
        assert!(got.iter().any(|&v| v) && got.iter().any(|&v| !v));
    }

    /// A folded solid takes no regions; every centre the inversion finds
    /// inside is inside here too (Newton in the sub-cells can find more
    /// preimages than the closest-point search).
    #[test]
    fn a_folded_solid_tests_centres_one_by_one() {
        // a 4^3 grid of the unit cube, quadratic, one inner point pushed
        // beyond its neighbours: det J changes sign
        let n = 4;
        let mut pts = Vec::new();
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    pts.extend([i, j, k].map(|x| x as f64 / 3.0));
                }
            }
        }
        pts[(n + 1) * n * 3 + 3] = 1.4; // point (1, 1, 1), its x
        let s = TensorSpline::new(crate::SplineInput {
            ndir: 3,
            control_shape: &[n, n, n, 3],
            control_points: &pts,
            weights: None,
            degree: &[Some(2); 3],
            knots: &[None, None, None],
            closed: &[false; 3],
        })
        .expect("solid");
        let v = s.validity(4).expect("validity");
        assert!(!v.valid);
        let pitch = [0.1, 0.1, 0.1];
        let origin = [-0.05, -0.05, -0.05];
        let n = [12usize, 12, 12];
        let occ = Occupancy::new(&s, pitch, s.default_invert_tol(), 4096).expect("occupancy");
        assert!(!occ.summary().2);
        let (got, stats) = occ.classify(origin, [0, 0, 0], n).expect("classify");
        assert_eq!(stats.regions, 0);
        let mut pts = Vec::new();
        for i in 0..n[0] {
            for j in 0..n[1] {
                for k in 0..n[2] {
                    pts.extend([0, 1, 2].map(|c| origin[c] + [i, j, k][c] as f64 * pitch[c]));
                }
            }
        }
        let inv = s.invert(&pts, s.default_invert_tol()).expect("invert");
        for (g, w) in got.iter().zip(&inv) {
            assert!(*g || !w.converged);
        }
        assert!(got.iter().any(|&g| g) && got.iter().any(|&g| !g));
    }

    /// Bad input is an error naming the parameter, never a panic.
    #[test]
    fn bad_input_is_an_error() {
        let t = torus();
        let tol = t.default_invert_tol();
        for (pitch, tol, name) in [
            ([0.1, 0.0, 0.1], tol, "pitch"),
            ([0.1, f64::NAN, 0.1], tol, "pitch"),
            ([0.1, 0.1, f64::INFINITY], tol, "pitch"),
            ([0.1, 0.1, 0.1], 0.0, "tol"),
            ([0.1, 0.1, 0.1], f64::NAN, "tol"),
        ] {
            let e = Occupancy::new(&t, pitch, tol, CELL_BOXES).expect_err("refused");
            assert!(e.to_string().contains(name), "{e}");
        }
        let face = t.iso(0, 0.5).expect("face");
        let e = Occupancy::new(&face, [0.1; 3], tol, CELL_BOXES).expect_err("a surface");
        assert!(e.to_string().contains("solid"), "{e}");
        let occ = Occupancy::new(&t, [0.5; 3], tol, 64).expect("occupancy");
        let e = occ
            .classify([f64::NAN, 0.0, 0.0], [0; 3], [2; 3])
            .expect_err("origin");
        assert!(e.to_string().contains("origin"), "{e}");
        // an empty grid, and one far from the solid
        assert!(occ
            .classify([0.0; 3], [0; 3], [0, 3, 3])
            .expect("empty")
            .0
            .is_empty());
        let (far, stats) = occ.classify([50.0, 0.0, 0.0], [0; 3], [3; 3]).expect("far");
        assert!(far.iter().all(|&v| !v) && stats.tested == 0);
    }

    /// Boxes grown by a tolerance far larger than the solid (a tiny solid
    /// with the default tolerance) fill a few bins each, not every bin.
    #[test]
    fn boxes_wider_than_the_solid_fill_few_bins() {
        let t = crate::shapes::torus(2e-200, 1e-200, 0.0, std::f64::consts::TAU).expect("torus");
        let occ = Occupancy::new(&t, [1e-201; 3], 1e-12, CELL_BOXES).expect("occupancy");
        assert!(occ.cell_bins.items.len() <= 8 * occ.cells.len());
        assert!(occ.face_bins.items.len() <= 8 * occ.faces.len().max(1));
        let (got, _) = occ
            .classify([-3e-200, -3e-200, -1e-200], [0; 3], [4, 4, 4])
            .expect("classify");
        assert!(
            got.iter().all(|&v| v),
            "every centre within tol of the solid"
        );
    }
}
