//! The optional sensor-error states: scale factors of the accelerometer and the gyro (3 + 3),
//! temperature coefficients of their biases (3 + 3), fed by the recording's temperature, and the
//! gyro's misalignment (6: its sensitive axes against the accelerometer's, which define the body
//! frame).
//!
//! Sensor model, per body axis, ỹ the sample as read, ΔT = T − T_ref the temperature (K, or °C:
//! a difference) from the reference temperature:
//!
//!   f = (f̃ − k_a·ΔT)/(1 + s_a) − b_a,   ω = (I − A)·(ω̃ − k_g·ΔT)/(1 + s_g) − b_g
//!
//! A the gyro's misalignment, zero on the diagonal: A = [[0, m_xy, m_xz], [m_yx, 0, m_yz],
//! [m_zx, m_zy, 0]] (rad), a gyro that reads (I + A)·ω (axis x sees m_xy of the rate about y);
//! (I − A) is its inverse to first order (A ~ 10⁻², the neglected A² a part in 10⁴). A turn about
//! z read by a misaligned x gyro is a tilt rate the bias cannot follow (it comes and goes with the
//! turns): a hand-assembled board's 0.5° is 10⁻³ rad/s of tilt rate in a 0.1 rad/s turn.
//!
//! so that bias(T) = (b·(1 + s) + k·ΔT) in the sample's terms, k in m/s²/K and rad/s/K, s a
//! fraction. The scale and temperature terms are removed here, before the mechanization removes
//! the bias (the bias is thus the one after the scale correction; it differs from the one before by
//! s·b, a part in 10⁴ of what is estimated). All four are random constants: they have a prior and
//! no process noise.
//!
//! Their sensitivities, what the error model needs: with c = (ỹ − k·ΔT)/(1 + s) the corrected
//! sample before the bias, ∂c/∂s = −c/(1 + s) and ∂c/∂k = −ΔT/(1 + s) per axis; the error model
//! takes their trapezoid over a sample interval (like the increments). The misalignment's, with c
//! the scale-corrected gyro sample: ∂ω_i/∂m_ij = −c_j, in two blocks of a diagonal sensitivity each,
//! (m_xy, m_yz, m_zx) with d = −(c_y, c_z, c_x) and (m_xz, m_yx, m_zy) with d = −(c_z, c_x, c_y).
//!
//! Layout: the blocks follow the 15 states in the order accelerometer scale, gyro scale (when
//! `scale_factors`), accelerometer temperature coefficient, gyro temperature coefficient (when
//! `temperature`), the two gyro misalignment blocks (when `misalignment`); [`Extras::gyro_blocks`]
//! tells [`super::error_model::Transition`] which blocks are the gyro's. Last, when
//! `time_offset`, one more state: the error δτ (s) of the IMU-to-fix clock offset, a random
//! constant (or a slow random walk) that enters no dynamics, only the fixes' rows (through the
//! velocity at the fix, [`super::smoother`]).

use super::error_model::N;

/// Which optional blocks run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Extras {
    pub scale_factors: bool,
    pub temperature: bool,
    pub misalignment: bool,
    /// The IMU-to-fix clock offset's error state (1 state, after the blocks of 3).
    pub time_offset: bool,
}

impl Extras {
    /// Optional blocks of 3 states.
    pub fn blocks(&self) -> usize {
        2 * (self.scale_factors as usize + self.temperature as usize + self.misalignment as usize)
    }

    /// Per block in layout order: whether it is a gyro block (it enters the attitude row) rather
    /// than an accelerometer block (the velocity row).
    pub fn gyro_blocks<const E: usize>(&self) -> [bool; E] {
        debug_assert_eq!(E, self.blocks());
        let pairs = self.scale_factors as usize + self.temperature as usize;
        // scale and temperature blocks alternate accelerometer, gyro; the misalignment's are both gyro
        std::array::from_fn(|j| j >= 2 * pairs || j % 2 == 1)
    }

    /// Error states in all.
    pub fn states(&self) -> usize {
        N + 3 * self.blocks() + self.time_offset as usize
    }

    /// The clock offset's column (the last state), if it runs.
    pub fn time_offset_column(&self) -> Option<usize> {
        self.time_offset.then_some(N + 3 * self.blocks())
    }

    /// First column of the accelerometer scale factors (the gyro's follow), if they run.
    pub fn scale_column(&self) -> Option<usize> {
        self.scale_factors.then_some(N)
    }

    /// First column of the accelerometer temperature coefficients (the gyro's follow), if they run.
    pub fn temperature_column(&self) -> Option<usize> {
        self.temperature.then_some(if self.scale_factors { N + 6 } else { N })
    }

    /// First column of the gyro misalignment (blocks (m_xy, m_yz, m_zx), (m_xz, m_yx, m_zy)), if it runs.
    pub fn misalignment_column(&self) -> Option<usize> {
        self.misalignment.then_some(N + 6 * (self.scale_factors as usize + self.temperature as usize))
    }
}

/// The misalignment's entries in the state's order, as indices into [m_xy, m_xz, m_yx, m_yz, m_zx, m_zy]
/// (the order of [`Calibration::gyro_misalignment`]), and per block the axis j whose rate c_j axis i sees.
const MISALIGNMENT_ORDER: [usize; 6] = [0, 3, 4, 1, 2, 5];
const MISALIGNMENT_SOURCE: [[usize; 3]; 2] = [[1, 2, 0], [2, 0, 1]];

/// The estimates of the optional constants (zero where a block does not run).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Calibration {
    /// Fractions (0.01 = the sample reads 1 % high).
    pub accel_scale: [f64; 3],
    pub gyro_scale: [f64; 3],
    /// Bias change per kelvin: m/s²/K and rad/s/K.
    pub accel_temperature: [f64; 3],
    pub gyro_temperature: [f64; 3],
    /// Gyro misalignment (rad): m_xy, m_xz, m_yx, m_yz, m_zx, m_zy (m_ij: axis i reads m_ij of the
    /// rate about j).
    pub gyro_misalignment: [f64; 6],
}

fn correct(raw: [f64; 3], scale: &[f64; 3], coefficient: &[f64; 3], dtemp: f64) -> [f64; 3] {
    std::array::from_fn(|a| (raw[a] - coefficient[a] * dtemp) / (1.0 + scale[a]))
}

impl Calibration {
    /// The accelerometer sample (m/s²) with the scale and temperature terms removed.
    pub fn accel(&self, raw: [f64; 3], dtemp: f64) -> [f64; 3] {
        correct(raw, &self.accel_scale, &self.accel_temperature, dtemp)
    }

    /// The gyro sample (rad/s) with the scale and temperature terms and the misalignment removed.
    pub fn gyro(&self, raw: [f64; 3], dtemp: f64) -> [f64; 3] {
        self.aligned(self.gyro_scaled(raw, dtemp))
    }

    /// The gyro sample with the scale and temperature terms removed (c: before the misalignment).
    pub fn gyro_scaled(&self, raw: [f64; 3], dtemp: f64) -> [f64; 3] {
        correct(raw, &self.gyro_scale, &self.gyro_temperature, dtemp)
    }

    /// (I − A)·c: the misalignment removed from the scale-corrected gyro sample c.
    pub fn aligned(&self, c: [f64; 3]) -> [f64; 3] {
        let [xy, xz, yx, yz, zx, zy] = self.gyro_misalignment;
        [c[0] - xy * c[1] - xz * c[2], c[1] - yx * c[0] - yz * c[2], c[2] - zx * c[0] - zy * c[1]]
    }

    /// The two misalignment blocks' sensitivities, −c_j per axis i, for the scale-corrected gyro
    /// sample `c`.
    fn misalignment_sensitivities(c: [f64; 3]) -> [[f64; 3]; 2] {
        MISALIGNMENT_SOURCE.map(|src| src.map(|j| -c[j]))
    }

    /// Per block in layout order: the sensitivity of the corrected sample (accelerometer `f` as
    /// returned by [`Self::accel`], gyro through `c`, its sample before the misalignment,
    /// [`Self::gyro_scaled`]) to the block's constants. The gyro scale factors' and temperature
    /// coefficients' leave out what passes through the misalignment (A·∂c: a part in 10² of them).
    pub fn sensitivities<const E: usize>(
        &self,
        extras: &Extras,
        f: [f64; 3],
        c: [f64; 3],
        dtemp: f64,
    ) -> [[f64; 3]; E] {
        debug_assert_eq!(E, extras.blocks());
        let mut out = [[0.0; 3]; E];
        let mut j = 0;
        if extras.scale_factors {
            out[j] = std::array::from_fn(|a| -f[a] / (1.0 + self.accel_scale[a]));
            out[j + 1] = std::array::from_fn(|a| -c[a] / (1.0 + self.gyro_scale[a]));
            j += 2;
        }
        if extras.temperature {
            out[j] = std::array::from_fn(|a| -dtemp / (1.0 + self.accel_scale[a]));
            out[j + 1] = std::array::from_fn(|a| -dtemp / (1.0 + self.gyro_scale[a]));
            j += 2;
        }
        if extras.misalignment {
            let [a, b] = Self::misalignment_sensitivities(c);
            out[j] = a;
            out[j + 1] = b;
        }
        out
    }

    /// The gyro blocks as (first column, sensitivity) at one sample (`c` its scale-corrected gyro
    /// sample, [`Self::gyro_scaled`]), for the zero-rate rows.
    pub fn gyro_columns(&self, extras: &Extras, c: [f64; 3], dtemp: f64) -> Vec<(usize, [f64; 3])> {
        let mut out = Vec::with_capacity(4);
        if let Some(col) = extras.scale_column() {
            out.push((col + 3, std::array::from_fn(|a| -c[a] / (1.0 + self.gyro_scale[a]))));
        }
        if let Some(col) = extras.temperature_column() {
            out.push((col + 3, std::array::from_fn(|a| -dtemp / (1.0 + self.gyro_scale[a]))));
        }
        if let Some(col) = extras.misalignment_column() {
            let [a, b] = Self::misalignment_sensitivities(c);
            out.push((col, a));
            out.push((col + 3, b));
        }
        out
    }

    /// Add an error-state correction's optional part (`dx` the whole error state).
    pub fn add(&mut self, extras: &Extras, dx: &[f64]) {
        for a in 0..3 {
            if let Some(c) = extras.scale_column() {
                self.accel_scale[a] += dx[c + a];
                self.gyro_scale[a] += dx[c + 3 + a];
            }
            if let Some(c) = extras.temperature_column() {
                self.accel_temperature[a] += dx[c + a];
                self.gyro_temperature[a] += dx[c + 3 + a];
            }
        }
        if let Some(c) = extras.misalignment_column() {
            for (i, &m) in MISALIGNMENT_ORDER.iter().enumerate() {
                self.gyro_misalignment[m] += dx[c + i];
            }
        }
    }

    /// accelerometer scale, gyro scale, accelerometer and gyro temperature coefficients, gyro
    /// misalignment (m_xy, m_xz, m_yx, m_yz, m_zx, m_zy).
    pub fn to_array(&self) -> [f64; 18] {
        let mut out = [0.0; 18];
        out[..3].copy_from_slice(&self.accel_scale);
        out[3..6].copy_from_slice(&self.gyro_scale);
        out[6..9].copy_from_slice(&self.accel_temperature);
        out[9..12].copy_from_slice(&self.gyro_temperature);
        out[12..].copy_from_slice(&self.gyro_misalignment);
        out
    }

    /// The inverse of [`Self::to_array`].
    pub fn from_array(c: &[f64; 18]) -> Self {
        let three = |i: usize| [c[i], c[i + 1], c[i + 2]];
        Calibration {
            accel_scale: three(0),
            gyro_scale: three(3),
            accel_temperature: three(6),
            gyro_temperature: three(9),
            gyro_misalignment: std::array::from_fn(|i| c[12 + i]),
        }
    }
}
