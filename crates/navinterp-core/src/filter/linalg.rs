//! The dense algebra of an epoch link of the smoother, on S × S matrices held as arrays of rows
//! (S = 15, or more with the optional states): every inner loop runs along a whole row (all S
//! right-hand sides or columns at once), one contiguous array of a fixed length the compiler
//! vectorises — 3–4× faster than nalgebra's column-by-column solve, and faster than loops over a
//! triangle only, whose lengths vary.

use super::error_model::Matrix;

/// S × S, row-major: `m[i]` is row i.
pub type Rows<const N: usize> = [[f64; N]; N];

/// The smoother's link from the predicted covariance A = Φ·P⁺·Φᵀ + Q and B = Φ·P⁺, by the
/// Cholesky factor A = L·Lᵀ: W = L⁻¹·B, X = L⁻ᵀ·W = A⁻¹·B (the transpose of the smoother gain
/// C = P⁺·Φᵀ·A⁻¹ = Xᵀ) and Wᵀ·W = Bᵀ·A⁻¹·B = C·Φ·P⁺ (what the gain takes off P⁺; exactly
/// symmetric). None when A is not positive definite. L and X are the numbers of the textbook's
/// row-by-row Cholesky and substitutions, bit for bit.
#[inline(always)] // called once per epoch; inlined so that the AVX2 instance of the pass has it
#[allow(clippy::needless_range_loop)] // triangular index arithmetic reads best with indices
pub fn smoother_link<const N: usize>(a: &Matrix<N>, b: &Rows<N>) -> Option<(Rows<N>, Rows<N>)> {
    // L by columns, lt[j][i] = L(i, j): column j from A(i, j) − Σ_{m<j} L(i, m)·L(j, m), the sums
    // of all rows i at once (lanes; rows above j compute unused values, so the loop has a fixed
    // length), each in the order of the textbook's row-by-row dot products
    let mut lt = [[0.0f64; N]; N];
    for j in 0..N {
        let mut s = [0.0f64; N];
        for m in 0..j {
            let f = lt[m][j];
            for (v, x) in s.iter_mut().zip(&lt[m]) {
                *v += x * f;
            }
        }
        let d = a[(j, j)] - s[j];
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        let ljj = d.sqrt();
        lt[j][j] = ljj;
        for i in j + 1..N {
            lt[j][i] = (a[(i, j)] - s[i]) / ljj;
        }
    }
    let mut y = *b;
    // L·W = B, all columns at once
    for i in 0..N {
        for k in 0..i {
            let f = lt[k][i];
            let (done, rest) = y.split_at_mut(i);
            for (r, d) in rest[0].iter_mut().zip(&done[k]) {
                *r -= f * d;
            }
        }
        let inv = 1.0 / lt[i][i];
        y[i].iter_mut().for_each(|v| *v *= inv);
    }
    // Wᵀ·W: the sum over the rows of W of their outer products (whole rows: loops of a fixed
    // length vectorise best; element (r, c) and (c, r) add the same products in the same order,
    // so the result is exactly symmetric)
    let mut wtw = [[0.0f64; N]; N];
    for w in &y {
        for (m, &f) in wtw.iter_mut().zip(w) {
            for (v, x) in m.iter_mut().zip(w) {
                *v += f * x;
            }
        }
    }
    // Lᵀ·X = W
    for i in (0..N).rev() {
        for k in i + 1..N {
            let f = lt[i][k];
            let (head, tail) = y.split_at_mut(k);
            for (r, d) in head[i].iter_mut().zip(&tail[0]) {
                *r -= f * d;
            }
        }
        let inv = 1.0 / lt[i][i];
        y[i].iter_mut().for_each(|v| *v *= inv);
    }
    Some((y, wtw))
}

/// Copy the upper triangle onto the lower.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
pub fn mirror_upper<const N: usize>(m: &mut Rows<N>) {
    for i in 1..N {
        for j in 0..i {
            m[i][j] = m[j][i];
        }
    }
}

/// D + C·P·Cᵀ for symmetric D and P, with C given by its transpose X = Cᵀ (rows of X are columns
/// of C): Y = C·P and Y·Cᵀ row by row; D plus the upper triangle, mirrored (exactly symmetric).
#[inline(always)] // once per epoch of the backward pass
#[allow(clippy::needless_range_loop)]
pub fn add_congruence<const N: usize>(d: &Rows<N>, x: &Rows<N>, p: &Rows<N>) -> Rows<N> {
    // Y(a, ·) = Σ_i C(a, i)·P(i, ·) = Σ_i X(i, a)·P(i, ·)
    let mut y = [[0.0f64; N]; N];
    for i in 0..N {
        for a in 0..N {
            let f = x[i][a];
            for (v, q) in y[a].iter_mut().zip(&p[i]) {
                *v += f * q;
            }
        }
    }
    // Z(a, b) = Σ_i Y(a, i)·C(b, i) = Σ_i Y(a, i)·X(i, b), b ≥ a
    let mut z = [[0.0f64; N]; N];
    for a in 0..N {
        for i in 0..N {
            let f = y[a][i];
            for (v, q) in z[a].iter_mut().zip(&x[i]) {
                *v += f * q;
            }
        }
    }
    for a in 0..N {
        for b in a..N {
            let m = d[a][b] + z[a][b];
            z[a][b] = m;
            z[b][a] = m;
        }
    }
    z
}

#[cfg(test)]
mod tests {
    use super::*;

    fn to_matrix<const N: usize>(r: &Rows<N>) -> Matrix<N> {
        Matrix::<N>::from_fn(|i, j| r[i][j])
    }

    fn like_nalgebra<const S: usize>() {
        let m = Matrix::<S>::from_fn(|i, j| ((i * 7 + j * 3) % 11) as f64 - 5.0 + if i == j { 20.0 } else { 0.0 });
        let a = m * m.transpose();
        let b = Matrix::<S>::from_fn(|i, j| (i as f64 - 3.0) * 0.5 + (j as f64).sin());
        let rows = |m: &Matrix<S>| -> Rows<S> { std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)])) };
        let (x, wtw) = smoother_link(&a, &rows(&b)).unwrap();
        let (x, wtw) = (to_matrix(&x), to_matrix(&wtw));
        let theirs = a.cholesky().unwrap().solve(&b);
        assert!((x - theirs).abs().max() < 1e-10 * theirs.abs().max());
        assert!((a * x - b).abs().max() < 1e-9 * b.abs().max().max(1.0) * S as f64);
        let reduction = theirs.transpose() * b; // C·B with C = Xᵀ
        assert!((wtw - reduction).abs().max() < 1e-10 * reduction.abs().max());
        assert_eq!(wtw, wtw.transpose());
        let mut bad = a;
        bad[(4, 4)] = -1.0;
        assert!(smoother_link(&bad, &rows(&b)).is_none());
        // D + C·P·Cᵀ
        let c = theirs.transpose();
        let p = Matrix::<S>::from_fn(|i, j| ((i * 5 + j * 5) % 7) as f64 + if i == j { 9.0 } else { 0.0 });
        let d = a * 0.1;
        let ours = to_matrix(&add_congruence(&rows(&d), &rows(&theirs), &rows(&p)));
        let dense = d + c * p * c.transpose();
        assert!((ours - dense).abs().max() < 1e-12 * dense.abs().max());
        assert_eq!(ours, ours.transpose());
    }

    #[test]
    fn link_and_congruence_equal_the_dense_products_and_refuse_an_indefinite_matrix() {
        like_nalgebra::<15>();
        like_nalgebra::<21>();
        like_nalgebra::<27>();
    }
}
