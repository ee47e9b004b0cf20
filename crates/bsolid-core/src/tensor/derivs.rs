//! Derivative sets: the multi-indices a call needs, which are returned, and
//! the quotient rule that turns homogeneous derivatives into rational ones.

use super::project::project;

/// What a call asks for, which decides its kernels (see [`super::Strategy::choose`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Request {
    /// Points.
    Values,
    /// The first derivatives of every direction, component-major.
    Jacobian,
    /// One mixed derivative of an order above 0 (with, when rational, every
    /// lower one its quotient rule needs).
    Derivative,
}

/// A downward-closed set of derivative multi-indices in lexicographic order,
/// which of them are returned, and the quotient-rule table that turns the
/// homogeneous derivatives into those of the rational map.
#[derive(Debug, Clone)]
pub(super) struct DerivSet {
    pub(super) request: Request,
    pub(super) indices: Vec<[usize; 3]>,
    pub(super) max: [usize; 3],
    /// Positions in `indices` of the returned multi-indices.
    pub(super) outputs: Vec<usize>,
    /// Write outputs component-major (`out[c * n_out + o]`), as a Jacobian wants.
    pub(super) component_major: bool,
    /// For each multi-index m: (position of l, position of m - l, binomial(m, l)) for 0 < l <= m.
    pub(super) terms: Vec<Vec<(usize, usize, f64)>>,
    /// A rational derivative's set is the whole box `0..=m`; its quotient rule
    /// runs over the box directly (see [`QuotientBox`]) instead of `terms`.
    pub(super) quotient_box: Option<QuotientBox>,
}

/// The quotient rule over the box `0..=m` of a rational derivative. The
/// homogeneous derivatives of an order above the degree in some direction are
/// exactly zero, so the sum for `S^(k)` runs over `0 < l <= min(k, degree)`
/// only: at most `prod(degree + 1)` terms per multi-index, not `prod(k + 1)`,
/// and no table (order (32, 32, 32) of a quadratic NURBS needed 1.8e8 stored
/// terms, 6 GB).
#[derive(Debug, Clone)]
pub(super) struct QuotientBox {
    m: [usize; 3],
    degree: [usize; 3],
    /// Pascal's triangle up to `max(m)`, row-major with stride `n = max(m) + 1`
    /// (exact: C(32, 16) < 2^53).
    binom: Vec<f64>,
    n: usize,
}

impl QuotientBox {
    pub(super) fn new(m: [usize; 3], degree: [usize; 3]) -> Self {
        let n = m.iter().copied().max().unwrap_or(0) + 1;
        let mut binom = vec![0.0; n * n];
        for a in 0..n {
            binom[a * n] = 1.0;
            for b in 1..=a {
                binom[a * n + b] = binom[(a - 1) * n + b - 1] + binom[(a - 1) * n + b];
            }
        }
        Self {
            m,
            degree,
            binom,
            n,
        }
    }

    /// `S^(k) = (A^(k) - sum_{0 < l <= min(k, degree)} C(k, l) w^(l) S^(k-l)) / w^(0)`
    /// for every k of the box in lexicographic order, into `res` (`dim` per k).
    #[inline(always)]
    pub(super) fn finish(&self, hom: &[f64], c: usize, dim: usize, res: &mut [f64]) {
        let [m0, m1, m2] = self.m;
        let [p0, p1, p2] = self.degree;
        let n = self.n;
        let pos = |a: usize, b: usize, g: usize| (a * (m1 + 1) + b) * (m2 + 1) + g;
        let w0 = hom[dim];
        for a in 0..=m0 {
            for b in 0..=m1 {
                for g in 0..=m2 {
                    let k = pos(a, b, g);
                    for x in 0..dim {
                        res[k * dim + x] = hom[k * c + x];
                    }
                    for la in 0..=a.min(p0) {
                        for lb in 0..=b.min(p1) {
                            for lg in 0..=g.min(p2) {
                                if la + lb + lg == 0 {
                                    continue;
                                }
                                let wl = hom[pos(la, lb, lg) * c + dim];
                                let coef = self.binom[a * n + la]
                                    * self.binom[b * n + lb]
                                    * self.binom[g * n + lg]
                                    * wl;
                                let r = pos(a - la, b - lb, g - lg);
                                for x in 0..dim {
                                    res[k * dim + x] -= coef * res[r * dim + x];
                                }
                            }
                        }
                    }
                    for x in 0..dim {
                        res[k * dim + x] = project(res[k * dim + x], w0);
                    }
                }
            }
        }
    }
}

pub(super) fn binomial(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

impl DerivSet {
    pub(super) fn build(
        request: Request,
        mut indices: Vec<[usize; 3]>,
        outputs: Vec<[usize; 3]>,
        component_major: bool,
        rational: bool,
    ) -> Self {
        indices.sort();
        indices.dedup();
        let pos = |m: &[usize; 3], idx: &[[usize; 3]]| idx.binary_search(m).ok();
        let mut max = [0usize; 3];
        for m in &indices {
            for d in 0..3 {
                max[d] = max[d].max(m[d]);
            }
        }
        let mut terms = Vec::with_capacity(indices.len());
        if rational {
            for m in &indices {
                let mut t = Vec::new();
                for l in &indices {
                    if *l != [0, 0, 0] && (0..3).all(|d| l[d] <= m[d]) {
                        let rest = [m[0] - l[0], m[1] - l[1], m[2] - l[2]];
                        if let (Some(li), Some(ri)) = (pos(l, &indices), pos(&rest, &indices)) {
                            let coef =
                                binomial(m[0], l[0]) * binomial(m[1], l[1]) * binomial(m[2], l[2]);
                            t.push((li, ri, coef));
                        }
                    }
                }
                terms.push(t);
            }
        }
        let outputs = outputs.iter().filter_map(|m| pos(m, &indices)).collect();
        Self {
            request,
            indices,
            max,
            outputs,
            component_major,
            terms,
            quotient_box: None,
        }
    }

    pub(super) fn value(rational: bool) -> Self {
        Self::build(
            Request::Values,
            vec![[0, 0, 0]],
            vec![[0, 0, 0]],
            false,
            rational,
        )
    }

    /// The derivative `m`: for a rational spline every multi-index of the box
    /// `0..=m` (lexicographic), combined by [`QuotientBox`]. The order 0 is
    /// the value, asked for as such.
    pub(super) fn derivative(m: [usize; 3], degree: [usize; 3], rational: bool) -> Self {
        if m == [0, 0, 0] {
            return Self::value(rational);
        }
        if !rational {
            return Self::build(Request::Derivative, vec![m], vec![m], false, false);
        }
        let mut indices = Vec::with_capacity((m[0] + 1) * (m[1] + 1) * (m[2] + 1));
        for a in 0..=m[0] {
            for b in 0..=m[1] {
                for c in 0..=m[2] {
                    indices.push([a, b, c]);
                }
            }
        }
        Self {
            request: Request::Derivative,
            outputs: vec![indices.len() - 1],
            terms: Vec::new(),
            indices,
            max: m,
            component_major: false,
            quotient_box: Some(QuotientBox::new(m, degree)),
        }
    }

    pub(super) fn jacobian(ndir: usize, rational: bool) -> Self {
        let units: Vec<[usize; 3]> = (0..ndir)
            .map(|d| {
                let mut e = [0; 3];
                e[d] = 1;
                e
            })
            .collect();
        let mut indices = units.clone();
        if rational {
            indices.push([0, 0, 0]);
        }
        Self::build(Request::Jacobian, indices, units, true, rational)
    }

    /// Turns the homogeneous derivatives `hom` (stride `c` per multi-index) into
    /// the requested derivatives of the spline, written to `out`.
    #[inline(always)]
    pub(super) fn finish(
        &self,
        hom: &[f64],
        c: usize,
        dim: usize,
        rational: bool,
        res: &mut [f64],
        out: &mut [f64],
    ) {
        if let (true, Some(qb)) = (rational, &self.quotient_box) {
            qb.finish(hom, c, dim, res);
        } else if rational {
            // S^(m) = (A^(m) - sum_{0<l<=m} C(m,l) w^(l) S^(m-l)) / w^(0), in lexicographic order
            let w0 = hom[dim];
            for (mi, terms) in self.terms.iter().enumerate() {
                for x in 0..dim {
                    let mut v = hom[mi * c + x];
                    for &(li, ri, coef) in terms {
                        v -= coef * hom[li * c + dim] * res[ri * dim + x];
                    }
                    res[mi * dim + x] = project(v, w0);
                }
            }
        } else {
            for mi in 0..self.indices.len() {
                res[mi * dim..(mi + 1) * dim].copy_from_slice(&hom[mi * c..mi * c + dim]);
            }
        }
        let n_out = self.outputs.len();
        for (o, &mi) in self.outputs.iter().enumerate() {
            for x in 0..dim {
                let v = res[mi * dim + x];
                if self.component_major {
                    out[x * n_out + o] = v;
                } else {
                    out[o * dim + x] = v;
                }
            }
        }
    }
}
