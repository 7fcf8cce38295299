//! Property-based fuzzing of every core entry point that takes bytes or arrays (issue 14): the
//! board-log parser on arbitrary and mutated logs, and the strapdown, attitude filters (complementary
//! and real-time) and smoother,
//! double integration, attitude-error columns, gyro calibration and the navigation filter on
//! random small inputs with NaN, ±∞, huge values, empty and mismatched arrays. None may panic;
//! each returns `Ok` or an error whose message names what is wrong.
//!
//! `cargo test -p navinterp-core` runs a short seed run (64 cases per property unless
//! `PROPTEST_CASES` says otherwise); the long run is
//! `PROPTEST_CASES=100000 cargo test -p navinterp-core --release --test proptest_fuzz` (figures in
//! benchmarks/README.md, "Fuzzing").

use navinterp_core::attitude::disturbance::{self, DisturbanceOptions};
use navinterp_core::attitude::filter::{self, Aiding, FilterOptions, Inputs as FilterInputs};
use navinterp_core::attitude::realtime::{self, RealtimeOptions};
use navinterp_core::attitude::rest;
use navinterp_core::attitude::smoother;
use navinterp_core::corrections::gyro_rate::GyroRate;
use navinterp_core::estimate::attitude_errors::{self, Basis};
use navinterp_core::estimate::double_integration::{self, Noise, N_PARAMS};
use navinterp_core::filter::aiding::{PositionFix, VelocityFix};
use navinterp_core::filter::calibration::{Calibration, Extras};
use navinterp_core::filter::error_model::NoiseModel;
use navinterp_core::filter::mechanization::{Mechanization, NominalState};
use navinterp_core::filter::smoother::{self as nav_filter, Initial, Settings};
use navinterp_core::nav::quaternion::Quaternion;
use navinterp_core::nav::rotation::rotate_each;
use navinterp_core::nav::strapdown::{NavState, Strapdown};
use navinterp_core::readers::board_log::{self, BadLineReason, Mode, ParseError, ParseOptions, ADC_MAX, COLUMNS};
use proptest::prelude::*;

/// The seed run (no `PROPTEST_CASES`): 64 cases per property from a fixed seed, the same cases in
/// every `cargo test`; a long run (`PROPTEST_CASES` set) draws a new seed each time.
fn config() -> ProptestConfig {
    let cases: Option<u32> = std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok());
    let rng_seed = match cases {
        Some(_) => proptest::test_runner::RngSeed::Random,
        None => proptest::test_runner::RngSeed::Fixed(14),
    };
    ProptestConfig { cases: cases.unwrap_or(64), failure_persistence: None, rng_seed, ..ProptestConfig::default() }
}

// ------------------------------------------------------------------ strategies

/// Mostly ordinary values, sometimes the ones that break numerics.
fn num() -> BoxedStrategy<f64> {
    prop_oneof![
        8 => -20.0..20.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        1 => prop_oneof![Just(1e300), Just(-1e300), Just(1e-300), Just(f64::MAX), Just(f64::MIN_POSITIVE)],
    ]
    .boxed()
}

fn finite() -> impl Strategy<Value = f64> {
    -20.0..20.0f64
}

fn vec3() -> BoxedStrategy<[f64; 3]> {
    [num(), num(), num()].boxed()
}

/// Sample times: mostly increasing (positive steps, sometimes tiny or huge), sometimes anything.
fn times(max: usize) -> impl Strategy<Value = Vec<f64>> {
    prop_oneof![
        4 => prop::collection::vec(prop_oneof![8 => 1e-3..0.5f64, 1 => Just(1e-12), 1 => Just(1e4)], 0..max).prop_map(
            |steps| {
                let mut t = 0.0;
                steps.iter().map(|d| { t += d; t }).collect()
            }
        ),
        1 => prop::collection::vec(num(), 0..max),
    ]
}

/// A length near `n`: mostly `n`, sometimes one off or empty.
fn near(n: usize) -> impl Strategy<Value = usize> {
    prop_oneof![6 => Just(n), 1 => Just(n + 1), 1 => Just(n.saturating_sub(1)), 1 => Just(0)]
}

fn vecs3(n: usize) -> impl Strategy<Value = Vec<[f64; 3]>> {
    near(n).prop_flat_map(|m| {
        prop_oneof![
            3 => prop::collection::vec([finite(), finite(), finite()], m),
            1 => prop::collection::vec(vec3(), m),
        ]
    })
}

fn flags(n: usize) -> impl Strategy<Value = Option<Vec<bool>>> {
    prop::option::of(near(n).prop_flat_map(|m| prop::collection::vec(any::<bool>(), m)))
}

fn quaternion() -> BoxedStrategy<Quaternion> {
    prop_oneof![
        6 => [finite(), finite(), finite(), finite()],
        1 => [num(), num(), num(), num()],
        1 => Just([0.0; 4]),
    ]
    .prop_map(|q| Quaternion::new(q[0], q[1], q[2], q[3]))
    .boxed()
}

/// Every error must say something.
fn named<E: std::fmt::Display>(e: E) -> Result<(), TestCaseError> {
    let msg = e.to_string();
    prop_assert!(!msg.trim().is_empty(), "an error without a message");
    Ok(())
}

// ------------------------------------------------------------------ board log

fn valid_line() -> impl Strategy<Value = String> {
    (prop::collection::vec(0u16..=ADC_MAX, COLUMNS), any::<bool>(), any::<bool>()).prop_map(|(v, upper, crlf)| {
        let fields: Vec<String> = v.iter().map(|x| if upper { format!("{x:X}") } else { format!("{x:x}") }).collect();
        format!("{}{}", fields.join(","), if crlf { "\r\n" } else { "\n" })
    })
}

/// A mutation of a valid log's bytes.
#[derive(Debug, Clone)]
enum Mutation {
    Flip { at: usize, byte: u8 },
    Delete { at: usize, len: usize },
    Insert { at: usize, bytes: Vec<u8> },
    Truncate { at: usize },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let special = prop_oneof![
        Just(b','),
        Just(b'\n'),
        Just(b'\r'),
        Just(b' '),
        Just(b'G'),
        Just(b'F'),
        Just(b'0'),
        Just(0u8),
        Just(0xFFu8),
        any::<u8>()
    ];
    prop_oneof![
        (any::<usize>(), special.clone()).prop_map(|(at, byte)| Mutation::Flip { at, byte }),
        (any::<usize>(), 1..6usize).prop_map(|(at, len)| Mutation::Delete { at, len }),
        (any::<usize>(), prop::collection::vec(special, 1..6)).prop_map(|(at, bytes)| Mutation::Insert { at, bytes }),
        any::<usize>().prop_map(|at| Mutation::Truncate { at }),
    ]
}

fn apply(data: &mut Vec<u8>, m: &Mutation) {
    let n = data.len();
    match m {
        Mutation::Flip { at, byte } if n > 0 => data[at % n] = *byte,
        Mutation::Delete { at, len } if n > 0 => {
            let a = at % n;
            data.drain(a..(a + len).min(n));
        }
        Mutation::Insert { at, bytes } => {
            let a = at % (n + 1);
            data.splice(a..a, bytes.iter().copied());
        }
        Mutation::Truncate { at } => data.truncate(at % (n + 1)),
        _ => {}
    }
}

/// What must hold of any parse: no panic (the caller), samples within the ADC range with
/// increasing line numbers inside the file, every bad line and every error naming a line.
fn check_parse(data: &[u8], mode: Mode) -> Result<(), TestCaseError> {
    match board_log::parse_bytes(data, ParseOptions { mode }) {
        Ok(log) => {
            prop_assert_eq!(log.counts.len(), log.line_numbers.len() * COLUMNS);
            prop_assert!(log.counts.iter().all(|&c| c <= ADC_MAX));
            prop_assert!(log.line_numbers.windows(2).all(|w| w[0] < w[1]));
            prop_assert!(log.line_numbers.iter().all(|&l| l >= 1 && l <= log.n_lines));
            prop_assert!(log.bad_lines.iter().all(|b| b.line >= 1 && b.line <= log.n_lines));
            prop_assert_eq!(log.n_bad_lines as usize, log.bad_lines.len());
            prop_assert_eq!(log.n_bytes as usize, data.len());
            if mode == Mode::Strict {
                // only the logger's truncated first or last line may be dropped in strict mode
                prop_assert!(log.bad_lines.iter().all(|b| b.truncated.is_some()), "{:?}", log.bad_lines);
            }
            for b in &log.bad_lines {
                let prefix = format!("line {}: ", b.line);
                prop_assert!(b.to_string().starts_with(&prefix), "{}", b);
            }
        }
        Err(e) => {
            let msg = e.to_string();
            match &e {
                ParseError::Io { .. } => prop_assert!(false, "an I/O error from memory: {}", msg),
                ParseError::BadLines { bad, .. } => {
                    prop_assert!(!bad.is_empty());
                    let prefix = format!("line {}: ", bad[0].line);
                    prop_assert!(msg.contains(&prefix), "{}", msg);
                }
                ParseError::NoSamples { bad, n_lines, .. } => {
                    // names the lines it found bad, or says the file is empty
                    if *n_lines == 0 {
                        prop_assert!(msg.contains("empty"), "{msg}");
                    } else {
                        prop_assert!(!bad.is_empty(), "no sample and no bad line in {n_lines} lines: {msg}");
                        let prefix = format!("line {}: ", bad[0].line);
                        prop_assert!(msg.contains(&prefix), "{}", msg);
                    }
                }
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn proptest_board_log_arbitrary_bytes(data in prop::collection::vec(any::<u8>(), 0..400), skip in any::<bool>()) {
        check_parse(&data, if skip { Mode::Skip } else { Mode::Strict })?;
    }

    #[test]
    fn proptest_board_log_hexlike_text(
        data in prop::collection::vec(prop::sample::select(b"0123456789abcdefABCDEFG,,,,\r\n\n \t-+x".to_vec()), 0..400),
        skip in any::<bool>(),
    ) {
        check_parse(&data, if skip { Mode::Skip } else { Mode::Strict })?;
    }

    #[test]
    fn proptest_board_log_mutated_valid_logs(
        lines in prop::collection::vec(valid_line(), 1..30),
        mutations in prop::collection::vec(mutation(), 0..6),
        skip in any::<bool>(),
    ) {
        let mut data: Vec<u8> = lines.concat().into_bytes();
        for m in &mutations {
            apply(&mut data, m);
        }
        check_parse(&data, if skip { Mode::Skip } else { Mode::Strict })?;
    }

    /// The single-pass fast path and the checking parser agree on every line they accept.
    #[test]
    fn proptest_board_log_fast_and_slow_path_agree(
        before in valid_line(),
        line in prop::collection::vec(prop::sample::select(b"0123456789abcdefABCDEF,,,\r".to_vec()), 0..60),
        after in valid_line(),
    ) {
        let mut data = before.into_bytes();
        data.extend_from_slice(&line);
        data.push(b'\n');
        data.extend_from_slice(after.as_bytes());
        let mut want = [0u16; COLUMNS];
        let single = board_log::parse_line(&line, &mut want);
        let log = board_log::parse_bytes(&data, ParseOptions { mode: Mode::Skip }).unwrap();
        match single {
            Ok(()) => {
                prop_assert_eq!(log.n_samples(), 3);
                prop_assert_eq!(&log.counts[COLUMNS..2 * COLUMNS], &want[..]);
            }
            Err(reason) => {
                prop_assert_eq!(log.n_samples(), 2);
                prop_assert_eq!(log.bad_lines.len(), 1);
                prop_assert_eq!(log.bad_lines[0].line, 2);
                prop_assert_eq!(&log.bad_lines[0].reason, &reason);
                prop_assert!(!matches!(reason, BadLineReason::NoLineEnd));
            }
        }
    }
}

// ------------------------------------------------------------------ strapdown

type StrapdownCase = (Vec<f64>, Vec<[f64; 3]>, Vec<[f64; 3]>, usize, Quaternion);

fn strapdown_case() -> impl Strategy<Value = StrapdownCase> {
    times(12).prop_flat_map(|t| {
        let n = t.len();
        (Just(t), vecs3(n), vecs3(n), 0..10usize, quaternion())
    })
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn proptest_strapdown(case in strapdown_case(), v in vec3(), p in vec3()) {
        let (t, gyro, accel, window, q) = case;
        let sd = Strapdown { window, ..Strapdown::default() };
        match sd.integrate(&t, &gyro, &accel, NavState { q, v, p }) {
            Ok(out) => prop_assert_eq!(out.len(), t.len()),
            Err(e) => named(e)?,
        }
        match sd.integrate_attitude(&t, &gyro, q) {
            Ok(out) => {
                prop_assert_eq!(out.len(), t.len());
            }
            Err(e) => named(e)?,
        }
        match sd.midpoints(&t, &accel) {
            Ok(mid) => {
                prop_assert_eq!(mid.len(), t.len() - 1);
                match sd.integrate_attitude_with(&t, &gyro, &mid, q) {
                    Ok(out) => prop_assert_eq!(out.len(), t.len()),
                    Err(e) => named(e)?,
                }
            }
            Err(e) => named(e)?,
        }
        // midpoints of any length, including wrong ones
        let mid: Vec<[f64; 3]> = accel.iter().skip(1).copied().collect();
        if let Err(e) = sd.integrate_attitude_with(&t, &gyro, &mid, q) {
            named(e)?;
        }
    }

    #[test]
    fn proptest_gyro_calibration(
        knots in prop::collection::vec(num(), 0..5),
        offsets in prop::collection::vec(vec3(), 0..5),
        m in [vec3(), vec3(), vec3()],
        case in strapdown_case(),
    ) {
        let (t, gyro, _, window, q) = case;
        match GyroRate::new(knots, offsets, m) {
            Ok(cal) => {
                match cal.apply_all(&t, &gyro) {
                    Ok(w) => prop_assert_eq!(w.len(), t.len()),
                    Err(e) => named(e)?,
                }
                let sd = Strapdown { window, ..Strapdown::default() };
                let mid: Vec<[f64; 3]> = gyro.iter().skip(1).copied().collect();
                if let Err(e) = sd.integrate_attitude_corrected(&t, &gyro, &mid, q, &cal) {
                    named(e)?;
                }
            }
            Err(e) => named(e)?,
        }
    }

    #[test]
    fn proptest_rotate_each(rot in prop::collection::vec(num(), 0..40), v in prop::collection::vec(vec3(), 0..5)) {
        match rotate_each(&rot, &v) {
            Ok(out) => prop_assert_eq!(out.len(), v.len()),
            Err(e) => named(e)?,
        }
    }
}

// ------------------------------------------------------------------ attitude filter and smoother

fn options() -> BoxedStrategy<FilterOptions> {
    prop_oneof![
        4 => Just(FilterOptions::default()),
        1 => (num(), num(), num(), num(), num(), num(), num(), num(), num()).prop_map(|o| FilterOptions {
            kp_acc: o.0,
            kp_mag: o.1,
            ki_acc: o.2,
            ki_mag: o.3,
            gravity: o.4,
            acc_tolerance: o.5,
            declination: o.6,
            bias_limit: o.7,
            min_horizontal: o.8,
        }),
    ]
    .boxed()
}

type FilterCase = (
    Vec<f64>,
    Vec<[f64; 3]>,
    Vec<[f64; 3]>,
    Option<Vec<[f64; 3]>>,
    Option<Vec<f64>>,
    Option<Vec<bool>>,
    Option<Vec<[f64; 3]>>,
);

fn filter_case() -> impl Strategy<Value = FilterCase> {
    times(12).prop_flat_map(|t| {
        let n = t.len();
        (
            Just(t),
            vecs3(n),
            vecs3(n),
            prop::option::of(vecs3(n)),
            prop::option::of(near(n).prop_flat_map(|m| prop::collection::vec(prop_oneof![0.0..=1.0f64, num()], m))),
            flags(n),
            prop::option::of(vecs3(n)),
        )
    })
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn proptest_attitude_filter(
        case in filter_case(), q0 in quaternion(), b0 in vec3(), opt in options(), kp_still in num(), eps in num(),
        window in num(), acc_max in num(), gyro_max in num(),
    ) {
        let (t, gyro, accel, mag, mag_weight, still, bias) = case;
        let inp = FilterInputs { t: &t, gyro: &gyro, accel: &accel, mag: mag.as_deref(), mag_weight: mag_weight.as_deref() };
        match filter::run(&inp, q0, b0, &opt) {
            Ok(out) => {
                prop_assert_eq!(out.q.len(), t.len());
                prop_assert_eq!(out.bias.len(), t.len());
            }
            Err(e) => named(e)?,
        }
        let aid = Aiding { acc_still: still.as_deref(), kp_still, bias: bias.as_deref() };
        match filter::run_aided(&inp, &aid, q0, b0, &opt) {
            Ok(out) => prop_assert_eq!(out.q.len(), t.len()),
            Err(e) => named(e)?,
        }
        match smoother::smooth(&inp, &aid, q0, b0, &opt, eps) {
            Ok(out) => prop_assert_eq!(out.q.len(), t.len()),
            Err(e) => named(e)?,
        }
        match smoother::still_masks(&t, &gyro, &accel, window, acc_max, gyro_max) {
            Ok(m) => {
                prop_assert_eq!(m.still.len(), t.len());
                prop_assert_eq!(m.acc_still.len(), t.len());
            }
            Err(e) => named(e)?,
        }
    }
}

fn realtime_options() -> BoxedStrategy<RealtimeOptions> {
    prop_oneof![
        4 => Just(RealtimeOptions::default()),
        1 => (
            (num(), num(), num(), num(), num(), num(), num(), num()),
            (num(), num(), num(), num(), num(), num(), num(), num()),
        )
            .prop_map(|(a, b)| RealtimeOptions {
                tau_acc: a.0,
                tau_mag: a.1,
                tau_bias: a.2,
                gravity: a.3,
                acc_tolerance: a.4,
                declination: a.5,
                bias_limit: a.6,
                rest_gyro: a.7,
                rest_acc: b.0,
                rest_time: b.1,
                mag_norm_tol: b.2,
                mag_dip_tol: b.3,
                tau_mag_ref: b.4,
                mag_new_time: b.5,
                mag_new_min_turn: b.6,
                min_horizontal: b.7,
            }),
    ]
    .boxed()
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn proptest_attitude_realtime(case in filter_case(), q0 in quaternion(), b0 in vec3(), opt in realtime_options()) {
        let (t, gyro, accel, mag, mag_weight, _, _) = case;
        let inp = FilterInputs { t: &t, gyro: &gyro, accel: &accel, mag: mag.as_deref(), mag_weight: mag_weight.as_deref() };
        match realtime::run(&inp, q0, b0, &opt) {
            Ok(out) => {
                prop_assert_eq!(out.q.len(), t.len());
                prop_assert_eq!(out.bias.len(), t.len());
                prop_assert_eq!(out.mag_weight.len(), t.len());
            }
            Err(e) => named(e)?,
        }
    }
}

fn disturbance_options() -> BoxedStrategy<DisturbanceOptions> {
    prop_oneof![
        4 => Just(DisturbanceOptions::default()),
        1 => (prop::option::of(num()), prop::option::of(num()), (num(), num(), num(), num(), num(), num(), num()))
            .prop_map(|(norm, dip, o)| DisturbanceOptions {
                expected_norm: norm,
                expected_dip_deg: dip,
                window_s: o.0,
                rate_tol_deg_s: o.1,
                rate_rel_tol: o.2,
                norm_tol: o.3,
                dip_tol_deg: o.4,
                persist_s: o.5,
                margin_s: o.6,
            }),
    ]
    .boxed()
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn proptest_magnetic_disturbance_and_rests(
        case in filter_case(), opt in disturbance_options(),
        q in prop::collection::vec(prop_oneof![6 => [finite(), finite(), finite(), finite()], 1 => [num(), num(), num(), num()]], 0..14),
        window in num(), gyro_max in num(), acc_max in num(), max_s in prop::option::of(num()), min_still in num(),
    ) {
        let (t, gyro, accel, mag, _, still, _) = case;
        let mag = mag.unwrap_or_default();
        match disturbance::detect(&t, &mag, &q, &opt) {
            Ok(d) => prop_assert_eq!(d.mask.len(), t.len()),
            Err(e) => named(e)?,
        }
        match rest::rest_at_start(&t, &gyro, &accel, window, gyro_max, acc_max, max_s) {
            Ok(k) => prop_assert!(k <= t.len()),
            Err(e) => named(e)?,
        }
        let still = still.unwrap_or_default();
        match rest::still_offsets(&t, &gyro, &accel, &still, min_still) {
            Ok(knots) => prop_assert!(knots.iter().all(|(tk, _)| tk.is_finite())),
            Err(e) => named(e)?,
        }
    }
}

// ------------------------------------------------------------------ double integration and attitude errors

type ModelCase = (Vec<f64>, Vec<f64>, Option<Vec<f64>>, Vec<f64>);

fn model_case() -> impl Strategy<Value = ModelCase> {
    times(12).prop_flat_map(|t| {
        let n = t.len();
        let t0 = t.first().copied().unwrap_or(0.0);
        let t1 = t.last().copied().unwrap_or(1.0);
        (
            Just(t),
            near(3 * n).prop_flat_map(|m| prop::collection::vec(prop_oneof![4 => finite(), 1 => num()], m)),
            prop::option::of(
                near(4 * n).prop_flat_map(|m| prop::collection::vec(prop_oneof![4 => finite(), 1 => num()], m)),
            ),
            prop::collection::vec(prop_oneof![4 => Just(0.0), 4 => Just(1.0), 1 => num()], 0..5).prop_map(move |u| {
                u.iter().map(|&a| if (0.0..=1.0).contains(&a) { t0 + a * (t1 - t0) } else { a }).collect()
            }),
        )
    })
}

fn basis() -> impl Strategy<Value = Basis> {
    prop_oneof![
        (0..4usize).prop_map(|axis| Basis::Initial { axis }),
        (0..4usize).prop_map(|axis| Basis::Offset { axis }),
        (0..4usize, 0..4usize).prop_map(|(axis, rate_axis)| Basis::Rate { axis, rate_axis }),
        (0..4usize, num(), num()).prop_map(|(axis, start, end)| Basis::Ramp { axis, start, end }),
    ]
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn proptest_double_integration(
        case in model_case(),
        x in prop::collection::vec(num(), N_PARAMS),
        cov in prop::option::of(prop_oneof![
            4 => prop::collection::vec(prop_oneof![4 => -1.0..1.0f64, 1 => num()], N_PARAMS * N_PARAMS),
            1 => prop::collection::vec(num(), 0..5),
        ]),
        gravity in vec3(),
        stride in 0..5usize,
        noise in prop::option::of((prop::collection::vec(num(), 0..4), num())),
        sort_eval in any::<bool>(),
    ) {
        let (t, accel, attitude, mut eval) = case;
        if sort_eval {
            eval.sort_by(f64::total_cmp);
        }
        let inputs = double_integration::Inputs { t: &t, accel: &accel, attitude: attitude.as_deref() };
        match double_integration::rows_at(&inputs, &eval) {
            Ok(rows) => prop_assert_eq!(rows.len(), eval.len()),
            Err(e) => named(e)?,
        }
        let x: [f64; N_PARAMS] = x.try_into().unwrap();
        let noise = noise.as_ref().map(|(times, density)| Noise { fix_times: times, density: *density });
        match double_integration::path(&inputs, &x, cov.as_deref(), gravity, stride, noise.as_ref()) {
            Ok(p) => {
                prop_assert_eq!(p.position.len(), 3 * t.len());
                prop_assert_eq!(p.position_sigma.len(), 3 * t.len());
            }
            Err(e) => named(e)?,
        }
    }

    #[test]
    fn proptest_attitude_error_columns(
        case in model_case(),
        rotation in prop::collection::vec(prop_oneof![4 => finite(), 1 => num()], 0..100),
        bases in prop::collection::vec(basis(), 0..6),
        at_samples in prop::collection::vec(0..14usize, 0..5),
        directions in prop::option::of(prop::collection::vec(vec3(), 0..5)),
        sort_samples in any::<bool>(),
    ) {
        let (t, force, _, times) = case;
        let n = t.len();
        // rotation of the right length most of the time
        let rotation: Vec<f64> = if rotation.len() % 2 == 0 {
            (0..9 * n).map(|i| rotation.get(i % rotation.len().max(1)).copied().unwrap_or(0.0)).collect()
        } else {
            rotation
        };
        let rate: Vec<f64> = force.iter().map(|f| 0.1 * f).collect();
        let mut at_samples = at_samples;
        if sort_samples {
            at_samples.sort_unstable();
        }
        let inp = attitude_errors::Inputs { t: &t, rotation: &rotation, force: &force, rate: &rate };
        match attitude_errors::columns(&inp, &bases, &times, &at_samples, directions.as_deref()) {
            Ok(c) => {
                prop_assert_eq!(c.position.len(), times.len() * 3 * bases.len());
                prop_assert_eq!(c.velocity.len(), times.len() * 3 * bases.len());
            }
            Err(e) => named(e)?,
        }
    }
}

// ------------------------------------------------------------------ navigation filter and smoother

fn settings() -> impl Strategy<Value = Settings> {
    let base = Settings {
        mechanization: Mechanization::default(),
        noise: NoiseModel {
            accel_noise: 0.02,
            gyro_noise: 1e-3,
            accel_bias_walk: 1e-4,
            gyro_bias_walk: 1e-5,
            accel_bias_time: f64::INFINITY,
            gyro_bias_time: f64::INFINITY,
        },
        epoch_interval: 0.1,
        lever_arm: [0.0; 3],
        time_offset: 0.0,
        time_offset_walk: 0.0,
        gate: [f64::INFINITY; 3],
        fix_gate: [9.0, 12.0, 16.0],
        gate_release: 3,
        zero_velocity_sigma: 0.01,
        zero_rate_sigma: 1e-3,
        nonholonomic_sigma: 0.1,
        vehicle_axes: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        magnetic_reference: std::f64::consts::FRAC_PI_2,
        magnetic_sigma: 0.1,
        smooth: true,
        forward_output: true,
        extras: Extras::default(),
    };
    prop_oneof![
        3 => (any::<bool>(), any::<bool>(), any::<bool>(), any::<bool>(), any::<bool>()).prop_map(
            move |(smooth, forward_output, sf, tc, mis)| Settings {
                smooth,
                forward_output,
                extras: Extras { scale_factors: sf, temperature: tc, misalignment: mis, time_offset: false },
                ..base
            }
        ),
        1 => (
            (num(), num(), num(), num()),
            (num(), vec3(), num(), [num(), num(), num()], 0..4usize),
            (num(), num(), num(), [vec3(), vec3(), vec3()], num(), num()),
            (vec3(), vec3(), any::<bool>()),
        ).prop_map(move |(nz, (epoch, lever, offset, gate, release), (zv, zr, nh, axes, mref, msig), (g, er, smooth))| Settings {
            mechanization: Mechanization { gravity_n: g, earth_rate_n: er },
            noise: NoiseModel { accel_noise: nz.0, gyro_noise: nz.1, accel_bias_walk: nz.2, gyro_bias_walk: nz.3, accel_bias_time: f64::INFINITY, gyro_bias_time: f64::INFINITY },
            epoch_interval: epoch,
            lever_arm: lever,
            time_offset: offset,
            time_offset_walk: 0.0,
            gate,
            fix_gate: gate,
            gate_release: release,
            zero_velocity_sigma: zv,
            zero_rate_sigma: zr,
            nonholonomic_sigma: nh,
            vehicle_axes: axes,
            magnetic_reference: mref,
            magnetic_sigma: msig,
            smooth,
            forward_output: true,
            extras: Extras::default(),
        }),
    ]
}

fn initial() -> impl Strategy<Value = Initial> {
    let base = [1.0, 1.0, 1.0, 0.1, 0.1, 0.1, 0.05, 0.05, 0.2, 0.1, 0.1, 0.1, 0.01, 0.01, 0.01];
    // 15 states, or with 1, 2 or 3 pairs of optional blocks (a size the settings may not match: a named error)
    let sigma = prop_oneof![
        4 => (0..4usize).prop_map(move |pairs| {
            let mut v = base.to_vec();
            v.extend(std::iter::repeat_n(0.01, 6 * pairs));
            v
        }),
        1 => prop::collection::vec(num(), 15),
    ];
    (quaternion(), prop_oneof![3 => Just([0.0; 3]), 1 => vec3()], sigma).prop_map(|(q, v, sigma)| Initial {
        state: NominalState::new(q, v, [0.0; 3], [0.0; 3], [0.0; 3]),
        calibration: Calibration::default(),
        sigma,
    })
}

fn position_fixes() -> impl Strategy<Value = Vec<PositionFix>> {
    prop::collection::vec(
        (prop_oneof![4 => 0.0..2.0f64, 1 => num()], vec3(), prop_oneof![3 => Just([0.1; 3]), 1 => vec3()]),
        0..5,
    )
    .prop_map(|v| v.into_iter().map(|(t, position, sigma)| PositionFix { t, position, sigma }).collect())
}

fn velocity_fixes() -> impl Strategy<Value = Vec<VelocityFix>> {
    prop::collection::vec(
        (prop_oneof![4 => 0.0..2.0f64, 1 => num()], vec3(), prop_oneof![3 => Just([0.1; 3]), 1 => vec3()]),
        0..3,
    )
    .prop_map(|v| v.into_iter().map(|(t, velocity, sigma)| VelocityFix { t, velocity, sigma }).collect())
}

type NavCase = (
    Vec<f64>,
    Vec<[f64; 3]>,
    Vec<[f64; 3]>,
    Option<Vec<bool>>,
    Option<Vec<bool>>,
    Option<Vec<bool>>,
    Option<(Vec<[f64; 3]>, Vec<bool>)>,
);

fn nav_case() -> impl Strategy<Value = NavCase> {
    times(14).prop_flat_map(|t| {
        let n = t.len();
        (
            Just(t),
            vecs3(n),
            vecs3(n).prop_map(|a| a.into_iter().map(|f| [f[0], f[1], f[2] + 9.8]).collect()),
            flags(n),
            flags(n),
            flags(n),
            prop::option::of((vecs3(n), near(n).prop_flat_map(|m| prop::collection::vec(any::<bool>(), m)))),
        )
    })
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn proptest_navigation_filter(
        case in nav_case(),
        positions in position_fixes(),
        velocities in velocity_fixes(),
        init in initial(),
        settings in settings(),
    ) {
        let (t, gyro, accel, zero_velocity, at_rest, nonholonomic, magnetometer) = case;
        let temperature: Vec<f64> = t.iter().map(|x| 0.5 * x).collect();
        // a stated speed on every other sample (NaN: none)
        let speed: Vec<f64> = (0..t.len()).map(|i| if i % 2 == 0 { 1.0 } else { f64::NAN }).collect();
        let speed_sigma = vec![0.3; t.len()];
        let inputs = nav_filter::Inputs {
            t: &t,
            gyro: &gyro,
            accel: &accel,
            positions: &positions,
            velocities: &velocities,
            zero_velocity: zero_velocity.as_deref(),
            at_rest: at_rest.as_deref(),
            nonholonomic: nonholonomic.as_deref(),
            magnetometer: magnetometer.as_ref().map(|(m, u)| (m.as_slice(), u.as_slice())),
            body_speed: Some((&speed, &speed_sigma)),
            temperature: Some(&temperature),
        };
        match nav_filter::run(&inputs, &init, &settings) {
            Ok(out) => {
                prop_assert_eq!(out.position.len(), 3 * t.len());
                prop_assert_eq!(out.quaternion.len(), 4 * t.len());
                prop_assert_eq!(out.fixes.len(), positions.len());
                prop_assert_eq!(out.velocities.len(), velocities.len());
            }
            Err(e) => named(e)?,
        }
    }
}

/// Found by `proptest_attitude_realtime`: sample intervals of 1e-12 s made the rest guard's ring
/// buffer ask for 5·10¹¹ entries (12 TB) and the allocation abort the process (a Python caller's too).
#[test]
fn realtime_filter_with_tiny_intervals_allocates_per_sample_at_most() {
    let t: Vec<f64> = (0..50).map(|i| i as f64 * 1e-12).collect();
    let gyro = vec![[0.0, 0.0, 0.0]; 50];
    let accel = vec![[0.0, 0.0, 9.81]; 50];
    let inp = FilterInputs { t: &t, gyro: &gyro, accel: &accel, mag: None, mag_weight: None };
    let out = realtime::run(&inp, Quaternion::IDENTITY, [0.0; 3], &RealtimeOptions::default()).unwrap();
    assert_eq!(out.q.len(), 50);
}
