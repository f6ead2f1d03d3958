//! The one matrix product [`crate::GemmDdpg`] needs: the `gemm` crate's kernel, called with the
//! arguments candle's CPU backend passes it (row-major destination, one thread), so that the
//! buffer-reusing backend computes what [`crate::CandleDdpg`] computes, to the bit.
//!
//! The only `unsafe` of the crate: `gemm` takes raw pointers and strides. Every index it can
//! touch is checked against the slices first.
#![allow(unsafe_code)]

/// A strided matrix over a slice: element `(r, c)` is `data[r * rs + c * cs]`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct View<'a> {
    data: &'a [f32],
    rows: usize,
    cols: usize,
    rs: usize,
    cs: usize,
}

impl<'a> View<'a> {
    /// The row-major `rows × cols` matrix at the start of `data`.
    pub(crate) fn rows(data: &'a [f32], rows: usize, cols: usize) -> Self {
        Self { data, rows, cols, rs: cols, cs: 1 }
    }

    /// The transpose (strides swapped, nothing copied), as candle's `t()`.
    pub(crate) fn t(self) -> Self {
        Self { rows: self.cols, cols: self.rows, rs: self.cs, cs: self.rs, ..self }
    }

    /// Whether every element lies inside `data`.
    fn fits(&self) -> bool {
        self.rows == 0
            || self.cols == 0
            || (self.rows - 1) * self.rs + (self.cols - 1) * self.cs < self.data.len()
    }
}

/// `dst = a · b`, `dst` the row-major `a.rows × b.cols` matrix at its start (overwritten).
///
/// # Panics
/// If the shapes do not chain or a view or `dst` is too short.
pub(crate) fn matmul(dst: &mut [f32], a: View<'_>, b: View<'_>) {
    let (m, k, n) = (a.rows, a.cols, b.cols);
    assert_eq!(b.rows, k, "matmul: inner dimensions differ");
    assert!(a.fits() && b.fits() && dst.len() >= m * n, "matmul: a view runs past its slice");
    // SAFETY: gemm reads `a` at `r * rs + c * cs` for r < m, c < k and `b` likewise for
    // r < k, c < n, and writes `dst` at `r * n + c` for r < m, c < n: all checked above. The
    // destination is a unique borrow, so it overlaps neither input.
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            dst.as_mut_ptr(),
            1,
            n as isize,
            false,
            a.data.as_ptr(),
            a.cs as isize,
            a.rs as isize,
            b.data.as_ptr(),
            b.cs as isize,
            b.rs as isize,
            0.0,
            1.0,
            false,
            false,
            false,
            gemm::Parallelism::None,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn products_with_transposes_match_the_definition() {
        let a: Vec<f32> = (0..6).map(|x| x as f32).collect(); // 2 × 3
        let b: Vec<f32> = (0..12).map(|x| (x as f32).sin()).collect(); // 3 × 4
        let mut out = vec![0.0; 8];
        matmul(&mut out, View::rows(&a, 2, 3), View::rows(&b, 3, 4));
        for r in 0..2 {
            for c in 0..4 {
                let expected: f32 = (0..3).map(|k| a[r * 3 + k] * b[k * 4 + c]).sum();
                assert!((out[r * 4 + c] - expected).abs() < 1e-6);
            }
        }
        // aᵀ · a (3 × 3) through the transposed view.
        let mut gram = vec![0.0; 9];
        matmul(&mut gram, View::rows(&a, 2, 3).t(), View::rows(&a, 2, 3));
        assert_eq!(gram[1], a[0] * a[1] + a[3] * a[4]);
    }

    #[test]
    #[should_panic(expected = "runs past")]
    fn a_short_slice_is_refused() {
        let a = vec![1.0; 5];
        matmul(&mut [0.0; 4], View::rows(&a, 2, 3), View::rows(&a, 3, 1));
    }
}
