//! The dense algebra of the smoother's backward pass, on S × S matrices held as arrays of rows
//! (S = 15, or more with the optional states): every inner loop runs along a whole row, one
//! contiguous array of a fixed length the compiler vectorises (faster than nalgebra's
//! column-by-column products, and than loops over a triangle only, whose lengths vary). No fused
//! multiply-add: every operation rounds the same on every x86-64 CPU.

/// S × S, row-major: `m[i]` is row i.
pub type Rows<const N: usize> = [[f64; N]; N];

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

/// P·v for a symmetric P (its rows are its columns): Σ_k v_k·row k.
#[inline(always)]
pub fn sym_mat_vec<const N: usize>(p: &Rows<N>, v: &[f64; N]) -> [f64; N] {
    let mut out = [0.0f64; N];
    for (row, &x) in p.iter().zip(v) {
        for (o, &e) in out.iter_mut().zip(row) {
            *o += e * x;
        }
    }
    out
}

/// The diagonal of P·Λ·P for symmetric P and Λ: row i of P·Λ (Σ_k P(i, k)·row k of Λ) dotted
/// with row i of P.
#[inline(always)] // once per epoch of the backward pass
pub fn quadratic_diagonal<const N: usize>(p: &Rows<N>, lam: &Rows<N>) -> [f64; N] {
    let mut out = [0.0f64; N];
    for (o, pr) in out.iter_mut().zip(p) {
        let mut m = [0.0f64; N];
        for (&f, lr) in pr.iter().zip(lam) {
            for (v, &x) in m.iter_mut().zip(lr) {
                *v += f * x;
            }
        }
        *o = m.iter().zip(pr).fold(0.0, |a, (x, y)| a + x * y);
    }
    out
}

/// One scalar row of a measurement update, backward (the modified Bryson–Frazier smoother): with
/// the row's Jacobian h, the gain k the filter used, the innovation's variance s and the
/// innovation ν, the adjoint after the row λ and its information Λ become those before it,
///
///   λ ← −h·ν/s + (I − k·hᵀ)ᵀ·λ,   Λ ← h·hᵀ/s + (I − k·hᵀ)ᵀ·Λ·(I − k·hᵀ)
///
/// (with u = Λ·k: Λ − (u·hᵀ + h·uᵀ) + (kᵀ·u + 1/s)·h·hᵀ, each element summed in an order that
/// keeps Λ exactly symmetric).
#[inline(always)]
pub fn row_backward<const N: usize>(
    lam: &mut [f64; N],
    info: &mut Rows<N>,
    h: &[f64; N],
    k: &[f64; N],
    s: f64,
    nu: f64,
) {
    let f = nu / s + k.iter().zip(lam.iter()).fold(0.0, |a, (x, y)| a + x * y);
    for (l, &hi) in lam.iter_mut().zip(h) {
        *l -= hi * f;
    }
    let u = sym_mat_vec(info, k);
    let w = k.iter().zip(&u).fold(0.0, |a, (x, y)| a + x * y) + 1.0 / s;
    for (row, (&ua, &ha)) in info.iter_mut().zip(u.iter().zip(h)) {
        for (v, (&ub, &hb)) in row.iter_mut().zip(u.iter().zip(h)) {
            *v = (*v - (ua * hb + ha * ub)) + w * (ha * hb);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::filter::error_model::{Matrix, Vector};

    fn to_matrix<const N: usize>(r: &Rows<N>) -> Matrix<N> {
        Matrix::<N>::from_fn(|i, j| r[i][j])
    }

    fn rows<const N: usize>(m: &Matrix<N>) -> Rows<N> {
        std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
    }

    fn like_nalgebra<const S: usize>() {
        let m = Matrix::<S>::from_fn(|i, j| ((i * 7 + j * 3) % 11) as f64 - 5.0 + if i == j { 20.0 } else { 0.0 });
        let p = m * m.transpose();
        let lam = Matrix::<S>::from_fn(|i, j| ((i * 5 + j * 5) % 7) as f64 + if i == j { 9.0 } else { 0.0 }) * 1e-3;
        let v = Vector::<S>::from_fn(|i, _| (i as f64 * 0.7).cos());
        let pv = sym_mat_vec(&rows(&p), &v.into());
        assert!((Vector::<S>::from(pv) - p * v).abs().max() < 1e-12 * (p * v).abs().max());
        let q = quadratic_diagonal(&rows(&p), &rows(&lam));
        let dense = p * lam * p;
        assert!((0..S).all(|i| (q[i] - dense[(i, i)]).abs() < 1e-12 * dense[(i, i)].abs()));
        // a row backward: the textbook's matrices
        let h = Vector::<S>::from_fn(|i, _| if i % 4 == 1 { 1.0 } else { 0.1 * i as f64 - 0.5 });
        let (r, nu) = (0.3, 0.7);
        let s = (h.transpose() * p * h)[0] + r;
        let k = p * h / s;
        let a = Matrix::<S>::identity() - k * h.transpose();
        let (mut l, mut big) = (v.into(), rows(&lam));
        row_backward(&mut l, &mut big, &h.into(), &k.into(), s, nu);
        let l_ref = -h * (nu / s) + a.transpose() * v;
        let big_ref = h * h.transpose() / s + a.transpose() * lam * a;
        assert!((Vector::<S>::from(l) - l_ref).abs().max() < 1e-12 * l_ref.abs().max());
        assert!((to_matrix(&big) - big_ref).abs().max() < 1e-12 * big_ref.abs().max());
        assert_eq!(to_matrix(&big), to_matrix(&big).transpose());
    }

    #[test]
    fn backward_products_equal_the_dense_ones() {
        like_nalgebra::<15>();
        like_nalgebra::<21>();
        like_nalgebra::<27>();
    }
}
