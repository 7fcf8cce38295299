//! The one dense solve of the smoother's forward pass, A⁻¹·B for the S × S predicted covariance
//! A (S = 15, or more with the optional states), written out so that the S right-hand sides are swept together (a row of all of them is one
//! contiguous array the compiler vectorises): 3–4× faster than solving column by column, and the
//! largest single cost of an epoch before.

use super::error_model::Matrix;

/// A⁻¹·B by Cholesky (A = L·Lᵀ), or None when A is not positive definite.
#[allow(clippy::needless_range_loop)] // triangular index arithmetic reads best with indices
pub fn cholesky_solve<const N: usize>(a: &Matrix<N>, b: &Matrix<N>) -> Option<Matrix<N>> {
    let mut l = [[0.0f64; N]; N];
    for i in 0..N {
        for j in 0..=i {
            let sum = a[(i, j)] - l[i][..j].iter().zip(&l[j][..j]).map(|(x, y)| x * y).sum::<f64>();
            if i == j {
                if sum.is_nan() || sum <= 0.0 {
                    return None;
                }
                l[i][i] = sum.sqrt();
            } else {
                l[i][j] = sum / l[j][j];
            }
        }
    }
    // rows of B across its columns: y[i][c] = B(i, c)
    let mut y = [[0.0f64; N]; N];
    for (i, row) in y.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            *v = b[(i, c)];
        }
    }
    // L·Z = B, then Lᵀ·X = Z, all columns at once
    for i in 0..N {
        for k in 0..i {
            let f = l[i][k];
            let (done, rest) = y.split_at_mut(i);
            for (r, d) in rest[0].iter_mut().zip(&done[k]) {
                *r -= f * d;
            }
        }
        let inv = 1.0 / l[i][i];
        y[i].iter_mut().for_each(|v| *v *= inv);
    }
    for i in (0..N).rev() {
        for k in i + 1..N {
            let f = l[k][i];
            let (head, tail) = y.split_at_mut(k);
            for (r, d) in head[i].iter_mut().zip(&tail[0]) {
                *r -= f * d;
            }
        }
        let inv = 1.0 / l[i][i];
        y[i].iter_mut().for_each(|v| *v *= inv);
    }
    Some(Matrix::<N>::from_fn(|i, c| y[i][c]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn solves_like_nalgebra<const S: usize>() {
        let m = Matrix::<S>::from_fn(|i, j| ((i * 7 + j * 3) % 11) as f64 - 5.0 + if i == j { 20.0 } else { 0.0 });
        let a = m * m.transpose();
        let b = Matrix::<S>::from_fn(|i, j| (i as f64 - 3.0) * 0.5 + (j as f64).sin());
        let ours = cholesky_solve(&a, &b).unwrap();
        let theirs = a.cholesky().unwrap().solve(&b);
        assert!((ours - theirs).abs().max() < 1e-10 * theirs.abs().max());
        assert!((a * ours - b).abs().max() < 1e-9 * b.abs().max().max(1.0) * S as f64);
        let mut bad = a;
        bad[(4, 4)] = -1.0;
        assert!(cholesky_solve(&bad, &b).is_none());
    }

    #[test]
    fn solves_like_nalgebra_and_refuses_an_indefinite_matrix() {
        solves_like_nalgebra::<15>();
        solves_like_nalgebra::<21>();
        solves_like_nalgebra::<27>();
    }
}
