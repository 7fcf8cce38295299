//! Block averaging (the thesis's "smooth size", ch. 5.2): the mean of every `block` consecutive
//! samples. A final partial block is kept as the mean of the samples it has, so nothing is dropped;
//! averaging the time vector the same way keeps every mean at the centre of its samples.

/// Mean of each block of `block` rows of a row-major `n × columns` array.
///
/// Each block is summed relative to its first row, so that large offsets (raw counts, or
/// seconds since an epoch) do not lose the small variations to rounding.
pub fn block_average(values: &[f64], columns: usize, block: usize) -> Vec<f64> {
    assert!(columns > 0 && block > 0, "columns and block must be positive");
    assert_eq!(values.len() % columns, 0, "values must hold whole rows");
    let rows = values.len() / columns;
    let mut out = Vec::with_capacity(rows.div_ceil(block) * columns);
    let mut sum = vec![0.0; columns];
    for chunk in values.chunks(block * columns) {
        let first = &chunk[..columns];
        sum.iter_mut().for_each(|s| *s = 0.0);
        let n = chunk.len() / columns;
        for row in chunk.chunks_exact(columns) {
            for ((s, &v), &f) in sum.iter_mut().zip(row).zip(first) {
                *s += v - f;
            }
        }
        out.extend(sum.iter().zip(first).map(|(&s, &f)| f + s / n as f64));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn averages_blocks_and_keeps_the_partial_tail() {
        let v: Vec<f64> = (0..7).flat_map(|i| [i as f64, 10.0 * i as f64]).collect();
        let m = block_average(&v, 2, 3);
        assert_eq!(m, vec![1.0, 10.0, 4.0, 40.0, 6.0, 60.0]);
    }

    #[test]
    fn large_offsets_do_not_swamp_small_variation() {
        // time stamps near 1.7e9 s (unix epoch) at 1 ms spacing
        let t: Vec<f64> = (0..1000).map(|i| 1.7e9 + i as f64 * 1e-3).collect();
        let m = block_average(&t, 1, 10);
        for (k, &mk) in m.iter().enumerate() {
            let expected = 1.7e9 + (10 * k) as f64 * 1e-3 + 4.5e-3;
            assert!((mk - expected).abs() < 1e-6, "{k}: {mk} vs {expected}");
        }
    }
}
