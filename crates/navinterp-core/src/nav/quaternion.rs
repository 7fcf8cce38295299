//! Unit quaternions (Hamilton convention, scalar first: w, x, y, z).
//!
//! A quaternion `q` of this crate is always the attitude **body → navigation**: `q.rotate(v_b)`
//! gives the navigation-frame coordinates of a body-frame vector, `q.conj().rotate(v_n)` the reverse.

use std::ops::Mul;

/// A quaternion w + x·i + y·j + z·k.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quaternion {
    pub w: f64,
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

impl Quaternion {
    pub const IDENTITY: Quaternion = Quaternion { w: 1.0, x: 0.0, y: 0.0, z: 0.0 };

    pub const fn new(w: f64, x: f64, y: f64, z: f64) -> Self {
        Quaternion { w, x, y, z }
    }

    /// The conjugate: for a unit quaternion, the inverse rotation.
    pub fn conj(self) -> Self {
        Quaternion::new(self.w, -self.x, -self.y, -self.z)
    }

    pub fn norm(self) -> f64 {
        (self.w * self.w + self.x * self.x + self.y * self.y + self.z * self.z).sqrt()
    }

    /// This quaternion scaled to unit norm (the caller guarantees a non-zero norm).
    pub fn normalized(self) -> Self {
        let n = self.norm();
        Quaternion::new(self.w / n, self.x / n, self.y / n, self.z / n)
    }

    /// The rotation by angle |r| (rad) about the axis r/|r|: exp(r/2). A Taylor series near zero
    /// keeps sin(θ/2)/θ accurate for the tiny per-sample angles of an integrator.
    pub fn from_rotation_vector(r: [f64; 3]) -> Self {
        let theta2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
        let theta = theta2.sqrt();
        let (c, s) = if theta < 1e-4 {
            (1.0 - theta2 / 8.0 + theta2 * theta2 / 384.0, 0.5 - theta2 / 48.0 + theta2 * theta2 / 3840.0)
        } else {
            ((0.5 * theta).cos(), (0.5 * theta).sin() / theta)
        };
        Quaternion::new(c, s * r[0], s * r[1], s * r[2])
    }

    /// v' = q ⊗ (0, v) ⊗ q*: body-frame v to navigation-frame v' for a body → navigation q.
    pub fn rotate(self, v: [f64; 3]) -> [f64; 3] {
        let m = self.to_matrix();
        [
            m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
            m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
            m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
        ]
    }

    /// The rotation matrix R with R·v = q ⊗ v ⊗ q* (q need not be exactly unit: it is normalized).
    pub fn to_matrix(self) -> [[f64; 3]; 3] {
        let q = self.normalized();
        let (w, x, y, z) = (q.w, q.x, q.y, q.z);
        [
            [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)],
            [2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)],
            [2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)],
        ]
    }

    /// The rotation angle (rad, 0..π) between two attitudes.
    pub fn angle_to(self, other: Quaternion) -> f64 {
        let d = (self.conj() * other).normalized();
        2.0 * (d.x * d.x + d.y * d.y + d.z * d.z).sqrt().atan2(d.w.abs())
    }
}

impl Mul for Quaternion {
    type Output = Quaternion;

    /// The Hamilton product: (a ⊗ b) rotates by b first, then by a.
    fn mul(self, b: Quaternion) -> Quaternion {
        let a = self;
        Quaternion::new(
            a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
            a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
            a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
            a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 3], b: [f64; 3], tol: f64) {
        for i in 0..3 {
            assert!((a[i] - b[i]).abs() < tol, "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn quarter_turn_about_up_maps_east_to_north() {
        let q = Quaternion::from_rotation_vector([0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        close(q.rotate([1.0, 0.0, 0.0]), [0.0, 1.0, 0.0], 1e-15);
        close(q.conj().rotate([0.0, 1.0, 0.0]), [1.0, 0.0, 0.0], 1e-15);
        assert!((q.w - 0.5f64.sqrt()).abs() < 1e-15 && (q.z - 0.5f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn product_composes_rotations_right_to_left() {
        // first 90° about x (y -> z), then 90° about z (x -> y): y -> z -> z
        let a = Quaternion::from_rotation_vector([0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        let b = Quaternion::from_rotation_vector([std::f64::consts::FRAC_PI_2, 0.0, 0.0]);
        close((a * b).rotate([0.0, 1.0, 0.0]), [0.0, 0.0, 1.0], 1e-15);
        close((a * b).rotate([1.0, 0.0, 0.0]), [0.0, 1.0, 0.0], 1e-15);
    }

    #[test]
    fn small_angle_series_matches_closed_form() {
        let r = [3e-5, -2e-5, 5e-5];
        let q = Quaternion::from_rotation_vector(r);
        let th = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
        let s = (0.5 * th).sin() / th;
        assert!((q.w - (0.5 * th).cos()).abs() < 1e-18);
        assert!((q.x - s * r[0]).abs() < 1e-20);
        assert!((q.norm() - 1.0).abs() < 1e-15);
        assert!((q.angle_to(Quaternion::IDENTITY) - th).abs() < 1e-15);
    }
}
