//! The optional sensor-error states: scale factors of the accelerometer and the gyro (3 + 3), and
//! temperature coefficients of their biases (3 + 3), fed by the recording's temperature.
//!
//! Sensor model, per body axis, ỹ the sample as read, ΔT = T − T_ref the temperature (K, or °C:
//! a difference) from the reference temperature:
//!
//!   f = (f̃ − k_a·ΔT)/(1 + s_a) − b_a,   ω = (ω̃ − k_g·ΔT)/(1 + s_g) − b_g
//!
//! so that bias(T) = (b·(1 + s) + k·ΔT) in the sample's terms, k in m/s²/K and rad/s/K, s a
//! fraction. The scale and temperature terms are removed here, before the mechanization removes
//! the bias (the bias is thus the one after the scale correction; it differs from the one before by
//! s·b, a part in 10⁴ of what is estimated). All four are random constants: they have a prior and
//! no process noise.
//!
//! Their sensitivities, what the error model needs: with c = (ỹ − k·ΔT)/(1 + s) the corrected
//! sample before the bias, ∂c/∂s = −c/(1 + s) and ∂c/∂k = −ΔT/(1 + s) per axis; the error model
//! takes their trapezoid over a sample interval (like the increments).
//!
//! Layout: the blocks follow the 15 states in the order accelerometer scale, gyro scale (when
//! `scale_factors`), accelerometer temperature coefficient, gyro temperature coefficient (when
//! `temperature`): alternately accelerometer and gyro blocks, as [`super::error_model::Transition`]
//! expects.

use super::error_model::N;

/// Which optional blocks run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Extras {
    pub scale_factors: bool,
    pub temperature: bool,
}

impl Extras {
    /// Optional blocks of 3 states.
    pub fn blocks(&self) -> usize {
        2 * (self.scale_factors as usize + self.temperature as usize)
    }

    /// Error states in all.
    pub fn states(&self) -> usize {
        N + 3 * self.blocks()
    }

    /// First column of the accelerometer scale factors (the gyro's follow), if they run.
    pub fn scale_column(&self) -> Option<usize> {
        self.scale_factors.then_some(N)
    }

    /// First column of the accelerometer temperature coefficients (the gyro's follow), if they run.
    pub fn temperature_column(&self) -> Option<usize> {
        self.temperature.then_some(if self.scale_factors { N + 6 } else { N })
    }
}

/// The estimates of the optional constants (zero where a block does not run).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Calibration {
    /// Fractions (0.01 = the sample reads 1 % high).
    pub accel_scale: [f64; 3],
    pub gyro_scale: [f64; 3],
    /// Bias change per kelvin: m/s²/K and rad/s/K.
    pub accel_temperature: [f64; 3],
    pub gyro_temperature: [f64; 3],
}

fn correct(raw: [f64; 3], scale: &[f64; 3], coefficient: &[f64; 3], dtemp: f64) -> [f64; 3] {
    std::array::from_fn(|a| (raw[a] - coefficient[a] * dtemp) / (1.0 + scale[a]))
}

impl Calibration {
    /// The accelerometer sample (m/s²) with the scale and temperature terms removed.
    pub fn accel(&self, raw: [f64; 3], dtemp: f64) -> [f64; 3] {
        correct(raw, &self.accel_scale, &self.accel_temperature, dtemp)
    }

    /// The gyro sample (rad/s) with the scale and temperature terms removed.
    pub fn gyro(&self, raw: [f64; 3], dtemp: f64) -> [f64; 3] {
        correct(raw, &self.gyro_scale, &self.gyro_temperature, dtemp)
    }

    /// Per block in layout order: the sensitivity of the corrected sample (accelerometer `f`,
    /// gyro `w`, as returned by [`Self::accel`] and [`Self::gyro`]) to the block's constants.
    pub fn sensitivities<const E: usize>(
        &self,
        extras: &Extras,
        f: [f64; 3],
        w: [f64; 3],
        dtemp: f64,
    ) -> [[f64; 3]; E] {
        debug_assert_eq!(E, extras.blocks());
        let mut out = [[0.0; 3]; E];
        let mut j = 0;
        if extras.scale_factors {
            out[j] = std::array::from_fn(|a| -f[a] / (1.0 + self.accel_scale[a]));
            out[j + 1] = std::array::from_fn(|a| -w[a] / (1.0 + self.gyro_scale[a]));
            j += 2;
        }
        if extras.temperature {
            out[j] = std::array::from_fn(|a| -dtemp / (1.0 + self.accel_scale[a]));
            out[j + 1] = std::array::from_fn(|a| -dtemp / (1.0 + self.gyro_scale[a]));
        }
        out
    }

    /// The gyro blocks as (first column, sensitivity) at one sample, for the zero-rate rows.
    pub fn gyro_columns(&self, extras: &Extras, w: [f64; 3], dtemp: f64) -> Vec<(usize, [f64; 3])> {
        let mut out = Vec::with_capacity(2);
        if let Some(c) = extras.scale_column() {
            out.push((c + 3, std::array::from_fn(|a| -w[a] / (1.0 + self.gyro_scale[a]))));
        }
        if let Some(c) = extras.temperature_column() {
            out.push((c + 3, std::array::from_fn(|a| -dtemp / (1.0 + self.gyro_scale[a]))));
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
    }

    /// accelerometer scale, gyro scale, accelerometer and gyro temperature coefficients.
    pub fn to_array(&self) -> [f64; 12] {
        let mut out = [0.0; 12];
        out[..3].copy_from_slice(&self.accel_scale);
        out[3..6].copy_from_slice(&self.gyro_scale);
        out[6..9].copy_from_slice(&self.accel_temperature);
        out[9..].copy_from_slice(&self.gyro_temperature);
        out
    }
}
