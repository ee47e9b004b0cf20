//! Arithmetic shared by the kernels, compiled once per instruction set
//! (see [`crate::simd`]): the multiply-add and linear combinations of slices.

/// `a * b + c`: fused (one rounding) in the code compiled for FMA
/// (`FMA = true`, see [`crate::simd`]), else a multiply and an add.
#[inline(always)]
pub(crate) fn fma<const FMA: bool>(a: f64, b: f64, c: f64) -> f64 {
    if FMA {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

/// Appends `sum_j v_j x_j` to `dst` for the terms `(v_j, x_j)`, slices of
/// one length: the first term starts the sum (no zero-filling), the others
/// are added to it. No terms append nothing.
#[inline(always)]
pub(crate) fn extend_combination<'a, const F: bool>(
    dst: &mut Vec<f64>,
    mut terms: impl Iterator<Item = (f64, &'a [f64])>,
) {
    let start = dst.len();
    let Some((v, x)) = terms.next() else {
        return;
    };
    dst.extend(x.iter().map(|&y| v * y));
    for (v, x) in terms {
        for (d, &y) in dst[start..].iter_mut().zip(x) {
            *d = fma::<F>(v, y, *d);
        }
    }
}
