//! Raw ADC counts of one three-axis sensor to calibrated values, in one pass over a board log's
//! count matrix (a 37-hour log has 10⁷ rows: no intermediate arrays). Per sample and axis j:
//!
//! ```text
//!     c'_j = c_j · (1 + a_T · (T − T_cal))        linear temperature compensation (thesis eq. 4.9)
//!     d    = c' − zero                            zero level / offset (counts)
//!     e    = M · d   (if a calibration matrix)    soft iron, or the accelerometer's K
//!     out_j = e_j · scale_j                       sign × SI per count (1 when M already scales)
//! ```
//!
//! with T the raw counts of the temperature column.

/// How one sensor's counts become values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriadConversion {
    /// 0-based columns of the x, y, z axes in the count matrix.
    pub columns: [usize; 3],
    /// Zero levels (counts).
    pub zero: [f64; 3],
    /// Calibration matrix applied to the zero-corrected counts, or `None`.
    pub matrix: Option<[[f64; 3]; 3]>,
    /// Per-axis factor after the matrix: sign × SI unit per count.
    pub scale: [f64; 3],
    /// Temperature compensation: (0-based temperature column, coefficient a_T per count, T_cal counts).
    pub temperature: Option<(usize, f64, f64)>,
}

/// Values (row-major N×3) of the sensor from a row-major N×`n_cols` count matrix. The caller
/// guarantees the columns are < `n_cols`.
pub fn convert_triad(counts: &[u16], n_cols: usize, conv: &TriadConversion) -> Vec<f64> {
    let n = counts.len() / n_cols;
    let mut out = Vec::with_capacity(3 * n);
    for row in counts.chunks_exact(n_cols) {
        let gain = match conv.temperature {
            Some((col, coef, t_cal)) => 1.0 + coef * (f64::from(row[col]) - t_cal),
            None => 1.0,
        };
        let mut d = [0.0; 3];
        for j in 0..3 {
            d[j] = f64::from(row[conv.columns[j]]) * gain - conv.zero[j];
        }
        if let Some(m) = conv.matrix {
            d = [
                m[0][0] * d[0] + m[0][1] * d[1] + m[0][2] * d[2],
                m[1][0] * d[0] + m[1][1] * d[1] + m[1][2] * d[2],
                m[2][0] * d[0] + m[2][1] * d[1] + m[2][2] * d[2],
            ];
        }
        out.extend_from_slice(&[d[0] * conv.scale[0], d[1] * conv.scale[1], d[2] * conv.scale[2]]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compensation_zero_matrix_and_scale_in_that_order() {
        // two rows of 4 columns: temperature in column 0, the axes in columns 3, 1, 2
        let counts = [2000u16, 100, 200, 300, 2261, 110, 210, 310];
        let conv = TriadConversion {
            columns: [3, 1, 2],
            zero: [10.0, 20.0, 30.0],
            matrix: Some([[2.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 1.0]]),
            scale: [0.5, -1.0, 0.1],
            temperature: Some((0, 1e-4, 2261.0)),
        };
        let out = convert_triad(&counts, 4, &conv);
        let g = 1.0 + 1e-4 * (2000.0 - 2261.0);
        let d = [300.0 * g - 10.0, 100.0 * g - 20.0, 200.0 * g - 30.0];
        let expect = [2.0 * d[0] * 0.5, -d[1], (d[1] + d[2]) * 0.1];
        for j in 0..3 {
            assert!((out[j] - expect[j]).abs() < 1e-12, "{j}: {} vs {}", out[j], expect[j]);
        }
        // at T_cal no compensation: (310 - 10) * 2 * 0.5
        assert!((out[3] - 300.0).abs() < 1e-12);
    }
}
