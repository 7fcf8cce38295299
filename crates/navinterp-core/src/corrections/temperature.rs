//! Temperature: the AD22103 transfer function and the thesis's linear drift compensation.

/// The AD22103 temperature sensor behind a ratiometric ADC (thesis ch. 4.2).
///
/// Datasheet: `V_out = (V_s / 3.3 V) · (0.25 V + 28 mV/°C · T)`. The board's ADC reads it against
/// a ground potential that must be subtracted first.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ad22103 {
    /// ADC input volts per count (2.5 V / 4096 on the thesis board).
    pub volts_per_count: f64,
    /// Ground potential subtracted from the ADC voltage, volts (0.613 V on the thesis board).
    pub ground_offset_v: f64,
    /// Sensor supply voltage, volts (2.597 V on the thesis board).
    pub supply_v: f64,
}

impl Ad22103 {
    /// The thesis board's constants.
    pub const THESIS: Ad22103 = Ad22103 { volts_per_count: 2.5 / 4096.0, ground_offset_v: 0.613, supply_v: 2.597 };

    /// Sensor output at 0 °C, volts (0.196742 V at 2.597 V supply).
    pub fn offset_v(&self) -> f64 {
        0.25 * self.supply_v / 3.3
    }

    /// Sensor slope, volts per °C (0.02203515 V/°C at 2.597 V supply).
    pub fn slope_v_per_degc(&self) -> f64 {
        0.028 * self.supply_v / 3.3
    }

    /// Temperature in °C of one ADC reading in counts.
    #[inline]
    pub fn celsius(&self, counts: f64) -> f64 {
        let volts = counts * self.volts_per_count - self.ground_offset_v;
        (volts - self.offset_v()) / self.slope_v_per_degc()
    }

    /// ADC counts of a temperature in °C (inverse of [`Ad22103::celsius`]).
    #[inline]
    pub fn counts(&self, celsius: f64) -> f64 {
        (celsius * self.slope_v_per_degc() + self.offset_v() + self.ground_offset_v) / self.volts_per_count
    }

    /// Convert a series of readings.
    pub fn celsius_series(&self, counts: &[f64]) -> Vec<f64> {
        counts.iter().map(|&c| self.celsius(c)).collect()
    }
}

/// Linear, instantaneous temperature compensation of the thesis (eq. 4.9, 4.20):
/// `a_corr = a_T · (T − T_cal) · a + a`, applied in place to a row-major `n × columns` block.
///
/// `temperature` and `reference` must be in the same unit the coefficient was fitted in (the
/// thesis uses raw temperature counts, `T_cal = 2261.0136`). The correction maps a reading taken
/// at temperature `T` to the reading the sensor would give at `T_cal`.
pub fn compensate_linear(values: &mut [f64], columns: usize, temperature: &[f64], coefficient: f64, reference: f64) {
    assert!(columns > 0, "columns must be positive");
    assert_eq!(values.len(), temperature.len() * columns, "values must hold `columns` values per temperature sample");
    for (row, &t) in values.chunks_exact_mut(columns).zip(temperature) {
        let gain = 1.0 + coefficient * (t - reference);
        for v in row {
            *v *= gain;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_example_2282_93_counts_is_26_48_degc() {
        let t = Ad22103::THESIS.celsius(2282.93);
        assert!((t - 26.48).abs() < 0.01, "{t}");
        // the thesis's calibration temperature
        assert!((Ad22103::THESIS.celsius(2261.0136) - 25.88).abs() < 0.01);
        assert!((Ad22103::THESIS.offset_v() - 0.196742).abs() < 1e-6);
        assert!((Ad22103::THESIS.slope_v_per_degc() - 0.02203515).abs() < 1e-8);
    }

    #[test]
    fn counts_inverts_celsius() {
        for c in [0.0, 1463.0238, 2261.0136, 4095.0] {
            let back = Ad22103::THESIS.counts(Ad22103::THESIS.celsius(c));
            assert!((back - c).abs() < 1e-9);
        }
    }

    #[test]
    fn compensation_reproduces_the_thesis_table_4_2() {
        // Table 4.2: the cold recording's z accelerometer mean, corrected to T_cal, equals the warm one.
        let mut cold = vec![2147.5679];
        compensate_linear(&mut cold, 1, &[1463.0238], 1.6042417e-5, 2261.0136);
        assert!((cold[0] - 2120.0754).abs() < 1e-3, "{}", cold[0]);
        // Table 4.4 for the gyro with g_T.
        let mut gyro = vec![2216.3144];
        compensate_linear(&mut gyro, 1, &[1463.0238], 2.6652104e-5, 2261.0136);
        assert!((gyro[0] - 2169.1776).abs() < 1e-3, "{}", gyro[0]);
    }
}
