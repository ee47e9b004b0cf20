//! One-dimensional refinement kernels on "fat" control points.
//!
//! A tensor-product operation along one direction is the same operation on a
//! curve whose control points are whole slabs of the net (every other index
//! and the homogeneous coordinates flattened into one row of length `l`), the
//! idea of splipy's tensordot. So knot insertion (Piegl & Tiller A5.4), degree
//! elevation (blossoms by knot insertion), clamping and splitting are written once, here, for 1, 2
//! and 3 directions alike. All work on homogeneous coordinates `(w P, w)`,
//! where they are linear.

/// A curve of degree `p` over `knots` whose `n` control points are rows of
/// length `l` in `pts` (row-major, `n * l` values).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct FatCurve {
    pub p: usize,
    pub knots: Vec<f64>,
    pub pts: Vec<f64>,
    pub l: usize,
}

/// `dst[i] = a * dst[i] + (1 - a) * y[i]`.
#[inline]
fn lerp_in_place(dst: &mut [f64], a: f64, y: &[f64]) {
    let b = 1.0 - a;
    for (d, &yi) in dst.iter_mut().zip(y) {
        *d = a * *d + b * yi;
    }
}

/// `dst[i] += a * y[i]`.
#[inline]
fn lerp_acc(dst: &mut [f64], a: f64, y: &[f64]) {
    for (d, &yi) in dst.iter_mut().zip(y) {
        *d += a * yi;
    }
}

/// Buffers of [`blossom_terms`], kept between calls.
#[derive(Default)]
struct BlossomWork {
    knots: Vec<Vec<f64>>,
    spans: Vec<usize>,
    next: Vec<(usize, f64)>,
}

/// The blossom at `p` sorted arguments of a curve of degree `p`
/// over `knots`, as its non-zero coefficients `(control point, value)` in
/// `terms`: the coefficient of the refinement by the sorted `extra` in which
/// the arguments are consecutive knots, the smallest `first.0` taken
/// `first.1` times. Boehm's single insertions, followed back
/// from that one coefficient to the curve's own: each step maps a
/// coefficient to itself, its left neighbour or a convex combination of the
/// two, so the cost is the insertions' knot copies and one term per
/// insertion, not a window of control points.
fn blossom_terms(
    knots: &[f64],
    p: usize,
    extra: &[f64],
    first: (f64, usize),
    work: &mut BlossomWork,
    terms: &mut Vec<(usize, f64)>,
) {
    let e = extra.len();
    if e > 0 {
        work.knots.resize_with(e + 1, Vec::new);
        work.spans.clear();
        work.knots[0].clear();
        work.knots[0].extend_from_slice(knots);
    }
    for (i, &x) in extra.iter().enumerate() {
        let (done, rest) = work.knots.split_at_mut(i + 1);
        let u = &done[i];
        // the span of `x`, after the copies of an existing knot equal to it
        let k = crate::knots::find_span(u, u.len() - p - 1, p, x);
        work.spans.push(k);
        let v = &mut rest[0];
        v.clear();
        v.extend_from_slice(&u[..=k]);
        v.push(x);
        v.extend_from_slice(&u[k + 1..]);
    }
    // the arguments' place in the refinement: the copies of the smallest are
    // the last ones of its value (the very last knot is no control point's
    // inner knot)
    let u: &[f64] = if e == 0 { knots } else { &work.knots[e] };
    let n = u.len() - p - 1;
    let (v0, c0) = first;
    let last = u.partition_point(|&k| k <= v0) - 1;
    let ell = (last - c0).min(n - 1);
    debug_assert!(u[ell + 1..=ell + c0].iter().all(|&k| k == v0));
    terms.clear();
    terms.push((ell, 1.0));
    for i in (0..e).rev() {
        let (u, k, x) = (&work.knots[i], work.spans[i], extra[i]);
        work.next.clear();
        let mut push = |idx: usize, c: f64| match work.next.last_mut() {
            Some(last) if last.0 == idx => last.1 += c,
            _ => work.next.push((idx, c)),
        };
        // coefficients in increasing order map to increasing ones
        for &(j, c) in terms.iter() {
            if j + p <= k {
                push(j, c);
            } else if j > k {
                push(j - 1, c);
            } else {
                let a = (x - u[j]) / (u[j + p] - u[j]);
                push(j - 1, (1.0 - a) * c);
                push(j, a * c);
            }
        }
        std::mem::swap(terms, &mut work.next);
    }
}

impl FatCurve {
    pub fn n(&self) -> usize {
        self.pts.len() / self.l
    }
    fn row(&self, i: usize) -> &[f64] {
        &self.pts[i * self.l..(i + 1) * self.l]
    }
    /// Last index `s` in `[p, n - 1]` with `knots[s] <= x` (P&T FindSpan; the
    /// right end of the domain maps to the last non-empty span).
    fn span(&self, x: f64) -> usize {
        crate::knots::find_span(&self.knots, self.n(), self.p, x)
    }

    /// Inserts every knot of the sorted `xs` (each in the domain) in one pass:
    /// Piegl & Tiller A5.4 (RefineKnotVectCurve).
    pub fn refine(&self, xs: &[f64]) -> FatCurve {
        if xs.is_empty() {
            return self.clone();
        }
        let (p, l) = (self.p, self.l);
        let n = self.n() - 1; // P&T's n: last control index
        let m = n + p + 1; // last knot index
        let r = xs.len() - 1;
        let u = &self.knots;
        // P&T's FindSpan returns the span of the half-open interval, with the
        // right domain end in the last span; an inserted knot equal to an
        // existing knot goes after it.
        let a = self.span(xs[0]);
        let b = self.span(xs[r]) + 1;
        let mut ubar = vec![0.0; m + r + 2];
        let mut q = vec![0.0; (n + r + 2) * l];
        for j in 0..=a - p {
            q[j * l..(j + 1) * l].copy_from_slice(self.row(j));
        }
        for j in b - 1..=n {
            q[(j + r + 1) * l..(j + r + 2) * l].copy_from_slice(self.row(j));
        }
        ubar[..=a].copy_from_slice(&u[..=a]);
        for j in b + p..=m {
            ubar[j + r + 1] = u[j];
        }
        let mut i = (b + p - 1) as isize;
        let mut k = (b + p + r) as isize;
        for j in (0..=r).rev() {
            while xs[j] <= u[i as usize] && i > a as isize {
                let (kk, ii) = (k as usize, i as usize);
                q[(kk - p - 1) * l..(kk - p) * l].copy_from_slice(self.row(ii - p - 1));
                ubar[kk] = u[ii];
                k -= 1;
                i -= 1;
            }
            let kk = k as usize;
            let ii = i as usize;
            q.copy_within((kk - p) * l..(kk - p + 1) * l, (kk - p - 1) * l);
            for ll in 1..=p {
                let ind = kk - p + ll;
                let alfa = ubar[kk + ll] - xs[j];
                if alfa.abs() == 0.0 {
                    q.copy_within(ind * l..(ind + 1) * l, (ind - 1) * l);
                } else {
                    let alfa = alfa / (ubar[kk + ll] - u[ii + ll - p]);
                    let (lo, hi) = q.split_at_mut(ind * l);
                    lerp_in_place(&mut lo[(ind - 1) * l..], alfa, &hi[..l]);
                }
            }
            ubar[kk] = xs[j];
            k -= 1;
        }
        FatCurve {
            p,
            knots: ubar,
            pts: q,
            l,
        }
    }

    /// The same curve on its domain with clamped ends: the domain ends are
    /// inserted until they have multiplicity `p`, and the control points and
    /// knots outside are dropped. A clamped curve is returned unchanged.
    pub fn clamp(&self) -> FatCurve {
        let p = self.p;
        let n = self.n();
        let (lo, hi) = (self.knots[p], self.knots[n]);
        let count = |v: f64| self.knots.iter().filter(|&&k| k == v).count();
        let mut xs = Vec::new();
        xs.extend(std::iter::repeat_n(lo, p.saturating_sub(count(lo))));
        xs.extend(std::iter::repeat_n(hi, p.saturating_sub(count(hi))));
        let c = self.refine(&xs);
        // left: the first index of `lo` and its multiplicity
        let first = c.knots.iter().position(|&k| k == lo).unwrap_or(0);
        let mult_lo = c.knots.iter().filter(|&&k| k == lo).count();
        let start = (first + mult_lo).saturating_sub(p + 1);
        let last = c
            .knots
            .iter()
            .rposition(|&k| k == hi)
            .unwrap_or(c.knots.len() - 1);
        let mult_hi = c.knots.iter().filter(|&&k| k == hi).count();
        // knots kept: [lo]*(p+1) + interior + [hi]*(p+1)
        let interior: Vec<f64> = c.knots[first + mult_lo..last + 1 - mult_hi].to_vec();
        let mut knots = vec![lo; p + 1];
        knots.extend_from_slice(&interior);
        knots.extend(std::iter::repeat_n(hi, p + 1));
        let n_new = knots.len() - p - 1;
        let pts = c.pts[start * c.l..(start + n_new) * c.l].to_vec();
        FatCurve {
            p,
            knots,
            pts,
            l: c.l,
        }
    }

    /// Degree elevation by `t` of a clamped curve, one degree at a time.
    ///
    /// Raising the degree `p` to `p + 1` keeps every knot and adds one copy of
    /// each distinct value: the knot vector `s`. Coefficient `j` of the raised
    /// curve is the mean of `p + 1` blossom values of the curve,
    ///
    /// `Q_j = 1/(p+1) * sum_{i=1}^{p+1} b(s_{j+1}, ..., s_{j+p+1} without s_{j+i})`
    ///
    /// (Lyche & Mørken, *Spline Methods*, the degree-elevation theorem; Cohen,
    /// Lyche & Schumaker 1985). Each blossom value is the coefficient of the
    /// curve on a refinement of its own knots in which those `p` arguments are
    /// consecutive knots, so it is computed by Boehm knot insertion
    /// (`blossom_terms`, at most a few knots, followed back to the curve's
    /// own coefficients): every step is a convex combination, so the raised
    /// net is accurate to rounding for any knot spacing. One raise costs
    /// `O(p^2)` per new control point. Piegl &
    /// Tiller's A5.9 (Bézier extraction, elevation, then knot removal) was used
    /// before; its removal step divides by ratios of span lengths and lost up
    /// to 6e6 (relative) for knots 1e-8 apart at degree 8.
    pub fn elevate(&self, t: usize) -> FatCurve {
        if t == 0 {
            return self.clone();
        }
        if self.p == 0 {
            // one constant piece (callers reject more): t + 1 copies of its point
            let lo = self.knots[0];
            let hi = self.knots[self.knots.len() - 1];
            let mut knots = vec![lo; t + 1];
            knots.extend(std::iter::repeat_n(hi, t + 1));
            let pts = self.row(0).repeat(t + 1);
            return FatCurve {
                p: t,
                knots,
                pts,
                l: self.l,
            };
        }
        let mut c = self.elevate_once();
        for _ in 1..t {
            c = c.elevate_once();
        }
        c
    }

    /// The sparse matrix of one degree elevation of a clamped curve of degree
    /// `p >= 1`: the raised knots and, per raised control point, its non-zero
    /// coefficients `(old index, value)`, all non-negative and summing to 1.
    pub fn elevation_rows(p: usize, knots: &[f64]) -> (Vec<f64>, Vec<Vec<(usize, f64)>>) {
        let n = knots.len() - p - 1;
        // raised knots: one more copy of every distinct value
        let mut s = Vec::with_capacity(knots.len() + knots.len() / 2 + 2);
        for (i, &k) in knots.iter().enumerate() {
            s.push(k);
            if i + 1 == knots.len() || knots[i + 1] != k {
                s.push(k);
            }
        }
        let q = p + 1;
        let n_new = s.len() - q - 1;
        let mult = |v: f64| {
            let a = knots.partition_point(|&k| k < v);
            let b = knots.partition_point(|&k| k <= v);
            b - a
        };
        let mut rows = Vec::with_capacity(n_new);
        let mut acc: Vec<f64> = Vec::new();
        let mut runs: Vec<(f64, usize)> = Vec::with_capacity(q);
        let mut extra: Vec<f64> = Vec::with_capacity(p);
        let mut work = BlossomWork::default();
        let mut terms: Vec<(usize, f64)> = Vec::new();
        for j in 0..n_new {
            let args = &s[j + 1..=j + q];
            // the arguments as runs of equal values: dropping any copy of a
            // run gives the same blossom, so each run's is computed once
            runs.clear();
            for &x in args {
                match runs.last_mut() {
                    Some((v, c)) if *v == x => *c += 1,
                    _ => runs.push((x, 1)),
                }
            }
            // the window of old control points every blossom of this row needs
            let lo = crate::knots::find_span(knots, n, p, args[0]).saturating_sub(p + 1);
            let hi = (crate::knots::find_span(knots, n, p, args[q - 1]) + 1).min(n - 1);
            let w = hi - lo + 1;
            acc.clear();
            acc.resize(w, 0.0);
            for (r, &(_, copies)) in runs.iter().enumerate() {
                // the values to insert: each value's copies beyond the old ones
                extra.clear();
                for (r2, &(v, c)) in runs.iter().enumerate() {
                    let c = if r2 == r { c - 1 } else { c };
                    extra.extend(std::iter::repeat_n(v, c.saturating_sub(mult(v))));
                }
                // the smallest remaining argument and its copies
                let first = match (r, runs[0].1) {
                    (0, 1) => runs[1],
                    (0, c) => (runs[0].0, c - 1),
                    _ => runs[0],
                };
                blossom_terms(
                    &knots[lo..=hi + p + 1],
                    p,
                    &extra,
                    first,
                    &mut work,
                    &mut terms,
                );
                for &(k, v) in &terms {
                    acc[k] += v * copies as f64;
                }
            }
            let inv = 1.0 / q as f64;
            rows.push(
                acc.iter()
                    .enumerate()
                    .filter(|&(_, &v)| v != 0.0)
                    .map(|(k, &v)| (lo + k, v * inv))
                    .collect(),
            );
        }
        (s, rows)
    }

    fn elevate_once(&self) -> FatCurve {
        let (s, rows) = Self::elevation_rows(self.p, &self.knots);
        let l = self.l;
        let mut pts = Vec::with_capacity(rows.len() * l);
        for row in &rows {
            let start = pts.len();
            pts.resize(start + l, 0.0);
            for &(k, v) in row {
                lerp_acc(&mut pts[start..], v, self.row(k));
            }
        }
        FatCurve {
            p: self.p + 1,
            knots: s,
            pts,
            l,
        }
    }

    /// The same curve traversed backwards, `r'(x) = r(lo + hi - x)` on its
    /// domain `[lo, hi]`: the points in reverse order, the knots mirrored
    /// (the domain ends swap exactly).
    pub fn reversed(&self) -> FatCurve {
        let (lo, hi) = (self.knots[self.p], self.knots[self.n()]);
        let knots = self
            .knots
            .iter()
            .rev()
            .map(|&k| {
                if k == lo {
                    hi
                } else if k == hi {
                    lo
                } else {
                    (lo + hi) - k
                }
            })
            .collect();
        let pts = self
            .pts
            .chunks_exact(self.l)
            .rev()
            .flatten()
            .copied()
            .collect();
        FatCurve {
            p: self.p,
            knots,
            pts,
            l: self.l,
        }
    }

    /// Splits a clamped curve at `x` strictly inside its domain into the parts
    /// over `[lo, x]` and `[x, hi]`, both clamped.
    pub fn split(&self, x: f64) -> (FatCurve, FatCurve) {
        let p = self.p;
        let target = p.max(1);
        let have = self.knots.iter().filter(|&&k| k == x).count();
        let c = self.refine(&vec![x; target.saturating_sub(have)]);
        let ix = c.knots.iter().position(|&k| k == x).unwrap_or(0);
        let total = c.knots.len();
        let n = c.n();
        let mut left_knots = c.knots[..ix].to_vec();
        left_knots.extend(std::iter::repeat_n(x, p + 1));
        let n_left = left_knots.len() - p - 1;
        let mut right_knots = vec![x; p + 1];
        right_knots.extend_from_slice(&c.knots[ix + target..total]);
        let n_right = right_knots.len() - p - 1;
        let l = c.l;
        let left = FatCurve {
            p,
            knots: left_knots,
            pts: c.pts[..n_left * l].to_vec(),
            l,
        };
        let right = FatCurve {
            p,
            knots: right_knots,
            pts: c.pts[(n - n_right) * l..].to_vec(),
            l,
        };
        (left, right)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::basis::{basis_funs, BasisScratch};

    fn eval(c: &FatCurve, x: f64) -> Vec<f64> {
        let s = c.span(x);
        let mut sc = BasisScratch::new(c.p);
        let mut nb = vec![0.0; c.p + 1];
        basis_funs(&c.knots, s, c.p, x, &mut sc, &mut nb);
        let mut out = vec![0.0; c.l];
        for (i, b) in nb.iter().enumerate() {
            for k in 0..c.l {
                out[k] += b * c.row(s - c.p + i)[k];
            }
        }
        out
    }

    fn sample() -> FatCurve {
        FatCurve {
            p: 3,
            knots: vec![0.0, 0.0, 0.0, 0.0, 0.3, 0.5, 0.5, 0.8, 1.0, 1.0, 1.0, 1.0],
            pts: vec![
                0.0, 1.0, 1.0, 3.0, 2.0, -1.0, 3.0, 0.5, 4.0, 2.0, 5.0, 0.0, 6.0, 1.0, 7.0, -2.0,
            ],
            l: 2,
        }
    }

    fn same(a: &FatCurve, b: &FatCurve) {
        for i in 0..=50 {
            let x = f64::from(i) / 50.0;
            let (p, q) = (eval(a, x), eval(b, x));
            for k in 0..a.l {
                assert!((p[k] - q[k]).abs() < 1e-13, "x={x}: {p:?} vs {q:?}");
            }
        }
    }

    #[test]
    fn refinement_keeps_the_curve() {
        let c = sample();
        let r = c.refine(&[0.1, 0.3, 0.5, 0.65, 0.65, 1.0]);
        assert_eq!(r.n(), c.n() + 6);
        same(&c, &r);
    }

    #[test]
    fn elevation_keeps_the_curve() {
        let c = sample();
        for t in 1..4 {
            let e = c.elevate(t);
            assert_eq!(e.p, 3 + t);
            assert_eq!(e.knots.len(), e.n() + e.p + 1);
            same(&c, &e);
        }
    }

    #[test]
    fn clamping_an_unclamped_curve() {
        let c = FatCurve {
            p: 2,
            knots: vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
            pts: vec![0.0, 1.0, 3.0, 2.0],
            l: 1,
        };
        let k = c.clamp();
        assert_eq!(k.knots, vec![2.0, 2.0, 2.0, 3.0, 4.0, 4.0, 4.0]);
        for i in 0..=20 {
            let x = 2.0 + f64::from(i) / 10.0;
            assert!((eval(&c, x)[0] - eval(&k, x)[0]).abs() < 1e-14);
        }
    }

    #[test]
    fn split_parts_join() {
        let c = sample();
        let (a, b) = c.split(0.4);
        assert_eq!(a.knots.last(), Some(&0.4));
        assert_eq!(b.knots[0], 0.4);
        let (p, q) = (eval(&a, 0.2), eval(&c, 0.2));
        assert!((p[0] - q[0]).abs() < 1e-14);
        let (p, q) = (eval(&b, 0.9), eval(&c, 0.9));
        assert!((p[1] - q[1]).abs() < 1e-14);
    }
}
