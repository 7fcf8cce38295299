//! Small quaternion steps shared by the per-sample attitude loops (real-time filter, complementary
//! filter, smoother): the exponential of a per-sample rotation vector without trig, and the
//! renormalisation of a product of unit quaternions without a square root, a small angle's atan2
//! by its series.

use crate::nav::quaternion::Quaternion;

/// exp of a rotation vector (rad): a Taylor series of cos(θ/2) and sin(θ/2)/θ for the per-sample
/// angles (θ < 0.05, truncation below 1e-12), the trig functions above.
pub(crate) fn exp_small(r: [f64; 3]) -> Quaternion {
    let t2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
    if t2 < 2.5e-3 {
        let c = 1.0 - t2 / 8.0 + t2 * t2 / 384.0;
        let s = 0.5 - t2 / 48.0 + t2 * t2 / 3840.0;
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
/// z¹¹ (truncation below 8e-15 relative), else the library function.
#[inline(always)]
pub(crate) fn small_atan2(y: f64, x: f64) -> f64 {
    if x > 0.0 && y.abs() < 0.1 * x {
        let z = y / x;
        let z2 = z * z;
        z * (1.0 + z2 * (-1.0 / 3.0 + z2 * (1.0 / 5.0 + z2 * (-1.0 / 7.0 + z2 * (1.0 / 9.0 + z2 * (-1.0 / 11.0))))))
    } else {
        y.atan2(x)
    }
}
