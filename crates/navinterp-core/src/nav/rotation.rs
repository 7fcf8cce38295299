//! Rotation matrices per sample (row-major, 9 values each; body → navigation, as `Quaternion::to_matrix`)
//! applied to per-sample vectors: body-frame specific force or field into the navigation frame.

use crate::samples::{self, SampleError};

/// C_k·v_k for every sample k.
pub fn rotate_each(rotation: &[f64], v: &[[f64; 3]]) -> Result<Vec<[f64; 3]>, SampleError> {
    samples::check_len("rotation", rotation.len(), 9 * v.len())?;
    Ok(rotation
        .chunks_exact(9)
        .zip(v)
        .map(|(c, x)| std::array::from_fn(|i| c[3 * i] * x[0] + c[3 * i + 1] * x[1] + c[3 * i + 2] * x[2]))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nav::quaternion::Quaternion;

    #[test]
    fn matrices_rotate_as_their_quaternions() {
        let q = [Quaternion::new(0.9, 0.1, -0.2, 0.3).normalized(), Quaternion::from_rotation_vector([0.0, 0.0, 1.2])];
        let v = [[1.0, -2.0, 0.5], [0.3, 0.0, 9.8]];
        let flat: Vec<f64> = q.iter().flat_map(|q| q.to_matrix().as_flattened().to_vec()).collect();
        let out = rotate_each(&flat, &v).unwrap();
        for k in 0..2 {
            let want = q[k].rotate(v[k]);
            for i in 0..3 {
                assert!((out[k][i] - want[i]).abs() < 1e-14, "{:?} vs {want:?}", out[k]);
            }
        }
        assert!(rotate_each(&flat[..9], &v).is_err());
    }
}
