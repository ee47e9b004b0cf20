//! One-dimensional refinement kernels on "fat" control points.
//!
//! A tensor-product operation along one direction is the same operation on a
//! curve whose control points are whole slabs of the net (every other index
//! and the homogeneous coordinates flattened into one row of length `l`), the
//! idea of splipy's tensordot. So knot insertion (Piegl & Tiller A5.4), degree
//! elevation (A5.9), clamping and splitting are written once, here, for 1, 2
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

    /// Degree elevation by `t` of a clamped curve: Piegl & Tiller A5.9
    /// (DegreeElevateCurve), transcribed with its own loop counters.
    #[allow(clippy::explicit_counter_loop)]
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
        let (p, l) = (self.p, self.l);
        let u = &self.knots;
        let n = self.n() - 1;
        let m = n + p + 1;
        let ph = p + t;
        let ph2 = ph / 2;
        let bin = |a: usize, b: usize| -> f64 {
            (0..b).fold(1.0, |acc, i| acc * (a - i) as f64 / (i + 1) as f64)
        };
        // Bezier degree elevation coefficients
        let mut bezalfs = vec![vec![0.0; p + 1]; ph + 1];
        bezalfs[0][0] = 1.0;
        bezalfs[ph][p] = 1.0;
        for i in 1..=ph2 {
            let inv = 1.0 / bin(ph, i);
            let mpi = p.min(i);
            for j in i.saturating_sub(t)..=mpi {
                bezalfs[i][j] = inv * bin(p, j) * bin(t, i - j);
            }
        }
        for i in ph2 + 1..ph {
            let mpi = p.min(i);
            for j in i.saturating_sub(t)..=mpi {
                bezalfs[i][j] = bezalfs[ph - i][p - j];
            }
        }
        // number of distinct interior knots bounds the output size
        let distinct = u.windows(2).filter(|w| w[0] < w[1]).count();
        let cap_pts = (n + 1) + distinct * t + t + 1;
        let mut qw = vec![0.0; cap_pts * l];
        let mut uh = vec![0.0; cap_pts + ph + 1];
        let mut bpts = vec![0.0; (p + 1) * l];
        let mut ebpts = vec![0.0; (ph + 1) * l];
        let mut next_bpts = vec![0.0; p.max(1) * l];
        let mut alfs = vec![0.0; p.max(1)];
        let mut mh = ph;
        let mut kind = ph + 1;
        let mut r: isize = -1;
        let mut a = p;
        let mut b = p + 1;
        let mut cind = 1usize;
        let mut ua = u[0];
        qw[..l].copy_from_slice(self.row(0));
        for i in 0..=ph {
            uh[i] = ua;
        }
        bpts.copy_from_slice(&self.pts[..(p + 1) * l]);
        while b < m {
            let i0 = b;
            while b < m && u[b] == u[b + 1] {
                b += 1;
            }
            let mul = b - i0 + 1;
            mh += mul + t;
            let ub = u[b];
            let oldr = r;
            r = p as isize - mul as isize;
            let lbz = if oldr > 0 {
                ((oldr + 2) / 2) as usize
            } else {
                1
            };
            let rbz = if r > 0 {
                ph - ((r + 1) / 2) as usize
            } else {
                ph
            };
            if r > 0 {
                let numer = ub - ua;
                for k in (mul + 1..=p).rev() {
                    alfs[k - mul - 1] = numer / (u[a + k] - ua);
                }
                for j in 1..=r as usize {
                    let save = r as usize - j;
                    let s = mul + j;
                    for k in (s..=p).rev() {
                        let al = alfs[k - s];
                        for c in 0..l {
                            bpts[k * l + c] =
                                al * bpts[k * l + c] + (1.0 - al) * bpts[(k - 1) * l + c];
                        }
                    }
                    next_bpts[save * l..(save + 1) * l].copy_from_slice(&bpts[p * l..(p + 1) * l]);
                }
            }
            for i in lbz..=ph {
                let e = &mut ebpts[i * l..(i + 1) * l];
                e.fill(0.0);
                let mpi = p.min(i);
                for j in i.saturating_sub(t)..=mpi {
                    let f = bezalfs[i][j];
                    for c in 0..l {
                        e[c] += f * bpts[j * l + c];
                    }
                }
            }
            if oldr > 1 {
                let mut first = kind - 2;
                let mut last = kind;
                let den = ub - ua;
                let bet = (ub - uh[kind - 1]) / den;
                for tr in 1..oldr as usize {
                    let mut i = first;
                    let mut j = last;
                    let mut kj = j - kind + 1;
                    while j - i > tr {
                        if i < cind {
                            let alf = (ub - uh[i]) / (ua - uh[i]);
                            for c in 0..l {
                                qw[i * l + c] =
                                    alf * qw[i * l + c] + (1.0 - alf) * qw[(i - 1) * l + c];
                            }
                        }
                        if j >= lbz {
                            let g = if (j as isize - tr as isize)
                                <= kind as isize - ph as isize + oldr
                            {
                                (ub - uh[j - tr]) / den
                            } else {
                                bet
                            };
                            for c in 0..l {
                                ebpts[kj * l + c] =
                                    g * ebpts[kj * l + c] + (1.0 - g) * ebpts[(kj + 1) * l + c];
                            }
                        }
                        i += 1;
                        j -= 1;
                        kj = kj.wrapping_sub(1);
                    }
                    first -= 1;
                    last += 1;
                }
            }
            if a != p {
                for _ in 0..(ph as isize - oldr) as usize {
                    uh[kind] = ua;
                    kind += 1;
                }
            }
            for j in lbz..=rbz {
                qw[cind * l..(cind + 1) * l].copy_from_slice(&ebpts[j * l..(j + 1) * l]);
                cind += 1;
            }
            if b < m {
                for j in 0..r.max(0) as usize {
                    bpts[j * l..(j + 1) * l].copy_from_slice(&next_bpts[j * l..(j + 1) * l]);
                }
                for j in r.max(0) as usize..=p {
                    bpts[j * l..(j + 1) * l].copy_from_slice(self.row(b - p + j));
                }
                a = b;
                b += 1;
                ua = ub;
            } else {
                for i in 0..=ph {
                    uh[kind + i] = ub;
                }
            }
        }
        let nh = mh - ph - 1; // last control index
        qw.truncate((nh + 1) * l);
        uh.truncate(nh + ph + 2);
        FatCurve {
            p: ph,
            knots: uh,
            pts: qw,
            l,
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
