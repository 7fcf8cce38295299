//! Small quaternion steps shared by the per-sample attitude loops (real-time filter, complementary
//! filter, smoother): the exponential of a per-sample rotation vector without trig, and the
//! renormalisation of a product of unit quaternions without a square root, a small angle's atan2
//! by its series — each shaped to keep the per-sample dependency chain short.

use crate::nav::quaternion::Quaternion;

/// exp of a rotation vector (rad): a Taylor series of cos(θ/2) and sin(θ/2)/θ for the per-sample
/// angles (θ < 0.05, truncation below 1e-12), the trig functions above. Always inlined: it is on
/// the per-sample dependency chain of every attitude loop (outlined, the real-time filter ran at
/// half its speed).
#[inline(always)]
pub(crate) fn exp_small(r: [f64; 3]) -> Quaternion {
    let t2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
    if t2 < 2.5e-3 {
        // the coefficients' reciprocals folded at compile time: no division on the dependency chain
        const C2: f64 = 1.0 / 8.0;
        const C4: f64 = 1.0 / 384.0;
        const S2: f64 = 1.0 / 48.0;
        const S4: f64 = 1.0 / 3840.0;
        let t4 = t2 * t2;
        let c = 1.0 - t2 * C2 + t4 * C4;
        let s = 0.5 - t2 * S2 + t4 * S4;
        Quaternion::new(c, s * r[0], s * r[1], s * r[2])
    } else {
        Quaternion::from_rotation_vector(r)
    }
}

/// q renormalised when it is already unit to rounding (a product of unit quaternions): one
/// Newton step of 1/√(|q|²) from 1, (3 − |q|²)/2, no square root or division on the per-sample
/// dependency chain (the norm error e becomes O(e²), so it does not accumulate).
#[inline(always)]
pub(crate) fn renorm(q: Quaternion) -> Quaternion {
    let r = 1.5 - 0.5 * (q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
    Quaternion::new(q.w * r, q.x * r, q.y * r, q.z * r)
}

/// q ⊗ e renormalised as `renorm` does, with |q ⊗ e|² taken as |q|²·|e|² (equal but for
/// rounding): the two norms are formed while the product is, so the Newton step adds one multiply
/// to the per-sample dependency chain instead of a sum of squares after the product.
#[inline(always)]
pub(crate) fn renorm_product(q: Quaternion, e: Quaternion) -> Quaternion {
    let nq = q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z;
    let ne = e.w * e.w + e.x * e.x + e.y * e.y + e.z * e.z;
    let r = 1.5 - 0.5 * (nq * ne);
    let p = q * e;
    Quaternion::new(p.w * r, p.x * r, p.y * r, p.z * r)
}

/// The rotation matrix of a quaternion already unit (no renormalisation, unlike `to_matrix`).
#[inline(always)]
pub(crate) fn matrix_of_unit(q: Quaternion) -> [[f64; 3]; 3] {
    let (w, x, y, z) = (q.w, q.x, q.y, q.z);
    [
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)],
        [2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)],
        [2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)],
    ]
}

/// atan2(y, x); for |y| < x/10 (the heading error once settled) its odd series in z = y/x to
/// z¹¹ (truncation below 8e-15 relative), else the library function. The series is evaluated in
/// Estrin's scheme (pairs of terms, then z⁴ and z⁸): half the dependent steps of Horner's.
#[inline(always)]
pub(crate) fn small_atan2(y: f64, x: f64) -> f64 {
    if x > 0.0 && y.abs() < 0.1 * x {
        let z = y / x;
        let z2 = z * z;
        let z4 = z2 * z2;
        let z8 = z4 * z4;
        let p01 = 1.0 + z2 * (-1.0 / 3.0);
        let p23 = 1.0 / 5.0 + z2 * (-1.0 / 7.0);
        let p45 = 1.0 / 9.0 + z2 * (-1.0 / 11.0);
        z * (p01 + z4 * p23 + z8 * p45)
    } else {
        y.atan2(x)
    }
}
