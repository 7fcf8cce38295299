//! Columns of small attitude errors for the double-integration model (the Python side is
//! `navinterp.estimate.attitude_errors`, which documents the model).
//!
//! A gyro-integrated attitude C (body → navigation) with error ψ (navigation frame, small angles)
//! misses ψ × f of the specific force f (navigation frame); per unit of an unknown u whose
//! attitude error is ψ_u(t), the position gains P_u = ∬ ψ_u × f and the velocity V_u = ∫ ψ_u × f.
//! ψ_u is a constant unit vector (initial attitude error) or −∫ C·e_i·w(τ) dτ with a weight w:
//! 1 (gyro offset), a body rate ω_j (scale and cross-axis terms) or a ramp from 0 to 1 across an
//! interval (a change of the offset). All three integrals are trapezoidal over the samples, every
//! unknown in one pass; positions and velocities at query times are interpolated linearly between
//! the samples around them.

use crate::samples::{self, SampleError};

/// What moves the attitude, per unit of one unknown.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Basis {
    /// ψ = e_axis (navigation frame) throughout.
    Initial { axis: usize },
    /// ψ' = −C·e_axis (body axis).
    Offset { axis: usize },
    /// ψ' = −C·e_axis·ω_rate_axis.
    Rate { axis: usize, rate_axis: usize },
    /// ψ' = −C·e_axis·clamp((t − start)/(end − start), 0, 1).
    Ramp { axis: usize, start: f64, end: f64 },
}

/// Per-sample inputs: times (s), C row-major (9 per sample), f (navigation, m/s²), ω (body, rad/s).
pub struct Inputs<'a> {
    pub t: &'a [f64],
    pub rotation: &'a [f64],
    pub force: &'a [f64],
    pub rate: &'a [f64],
}

/// Position and velocity per unit of each unknown at the query times ((times, 3, unknowns),
/// row-major), and ψ at the requested samples ((samples, 3, unknowns)).
pub struct Columns {
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
    pub psi: Vec<f64>,
}

impl Basis {
    fn check(&self) -> Result<(), String> {
        let ok = match *self {
            Basis::Initial { axis } | Basis::Offset { axis } => axis < 3,
            Basis::Rate { axis, rate_axis } => axis < 3 && rate_axis < 3,
            Basis::Ramp { axis, start, end } => axis < 3 && start.is_finite() && end.is_finite() && end > start,
        };
        if ok {
            Ok(())
        } else {
            Err(format!("bad attitude-error basis {self:?}"))
        }
    }

    /// The derivative of ψ at sample k (zero for an initial error).
    fn rate_of_psi(&self, c: &[f64], w: &[f64], t: f64) -> [f64; 3] {
        let (axis, weight) = match *self {
            Basis::Initial { .. } => return [0.0; 3],
            Basis::Offset { axis } => (axis, 1.0),
            Basis::Rate { axis, rate_axis } => (axis, w[rate_axis]),
            Basis::Ramp { axis, start, end } => (axis, ((t - start) / (end - start)).clamp(0.0, 1.0)),
        };
        [-c[axis] * weight, -c[3 + axis] * weight, -c[6 + axis] * weight]
    }

    fn initial_psi(&self) -> [f64; 3] {
        let mut out = [0.0; 3];
        if let Basis::Initial { axis } = *self {
            out[axis] = 1.0;
        }
        out
    }
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// The running state of one unknown: ψ, its leak ψ × f, V, P and ψ's derivative at the current sample.
#[derive(Clone, Copy)]
struct State {
    psi: [f64; 3],
    dpsi: [f64; 3],
    leak: [f64; 3],
    v: [f64; 3],
    p: [f64; 3],
}

/// The columns for `bases` at sorted `times` (inside the recording) and ψ at sorted sample indices.
pub fn columns(inp: &Inputs<'_>, bases: &[Basis], times: &[f64], at_samples: &[usize]) -> Result<Columns, String> {
    let n = samples::check_time(inp.t).map_err(|e: SampleError| e.to_string())?;
    samples::check_len("rotation", inp.rotation.len(), 9 * n).map_err(|e| e.to_string())?;
    samples::check_len("force", inp.force.len(), 3 * n).map_err(|e| e.to_string())?;
    samples::check_len("rate", inp.rate.len(), 3 * n).map_err(|e| e.to_string())?;
    samples::check_finite("rotation", inp.rotation, 9).map_err(|e| e.to_string())?;
    samples::check_finite("force", inp.force, 3).map_err(|e| e.to_string())?;
    samples::check_finite("rate", inp.rate, 3).map_err(|e| e.to_string())?;
    bases.iter().try_for_each(Basis::check)?;
    let (t0, t1) = (inp.t[0], inp.t[n - 1]);
    if times.iter().any(|&x| !(t0..=t1).contains(&x)) || times.windows(2).any(|w| w[1] < w[0]) {
        return Err(format!("query times must be sorted and inside the recording ({t0} .. {t1} s)"));
    }
    if at_samples.iter().any(|&k| k >= n) || at_samples.windows(2).any(|w| w[1] < w[0]) {
        return Err(format!("sample indices must be sorted and below {n}"));
    }
    let p = bases.len();
    let sample =
        |k: usize| (&inp.rotation[9 * k..9 * k + 9], &inp.force[3 * k..3 * k + 3], &inp.rate[3 * k..3 * k + 3]);
    let (c, f, w) = sample(0);
    let f0 = [f[0], f[1], f[2]];
    let mut state: Vec<State> = bases
        .iter()
        .map(|b| {
            let psi = b.initial_psi();
            State { psi, dpsi: b.rate_of_psi(c, w, inp.t[0]), leak: cross(psi, f0), v: [0.0; 3], p: [0.0; 3] }
        })
        .collect();
    let mut next = state.clone();
    let mut position = vec![0.0; times.len() * 3 * p];
    let mut velocity = vec![0.0; times.len() * 3 * p];
    let mut psi_out = vec![0.0; at_samples.len() * 3 * p];
    let (mut qi, mut si) = (0, 0);
    for k in 0..n {
        while si < at_samples.len() && at_samples[si] == k {
            for (u, s) in state.iter().enumerate() {
                for a in 0..3 {
                    psi_out[(si * 3 + a) * p + u] = s.psi[a];
                }
            }
            si += 1;
        }
        // query times in [t_k, t_{k+1}): linear between the two samples (the last sample ends it)
        if k + 1 == n {
            while qi < times.len() {
                write_query(&mut position, &mut velocity, qi, p, &state, &state, 0.0);
                qi += 1;
            }
            break;
        }
        let h = inp.t[k + 1] - inp.t[k];
        let (c, f, w) = sample(k + 1);
        let f1 = [f[0], f[1], f[2]];
        for (s, (b, nx)) in state.iter().zip(bases.iter().zip(next.iter_mut())) {
            let dpsi = b.rate_of_psi(c, w, inp.t[k + 1]);
            let mut psi = s.psi;
            for a in 0..3 {
                psi[a] += 0.5 * h * (s.dpsi[a] + dpsi[a]);
            }
            let leak = cross(psi, f1);
            let mut v = s.v;
            let mut pp = s.p;
            for a in 0..3 {
                v[a] += 0.5 * h * (s.leak[a] + leak[a]);
                pp[a] += 0.5 * h * (s.v[a] + v[a]);
            }
            *nx = State { psi, dpsi, leak, v, p: pp };
        }
        while qi < times.len() && times[qi] < inp.t[k + 1] {
            let frac = (times[qi] - inp.t[k]) / h;
            write_query(&mut position, &mut velocity, qi, p, &state, &next, frac);
            qi += 1;
        }
        std::mem::swap(&mut state, &mut next);
    }
    Ok(Columns { position, velocity, psi: psi_out })
}

fn write_query(position: &mut [f64], velocity: &mut [f64], q: usize, p: usize, a: &[State], b: &[State], frac: f64) {
    for (u, (sa, sb)) in a.iter().zip(b.iter()).enumerate() {
        for ax in 0..3 {
            let i = (q * 3 + ax) * p + u;
            position[i] = sa.p[ax] + frac * (sb.p[ax] - sa.p[ax]);
            velocity[i] = sa.v[ax] + frac * (sb.v[ax] - sa.v[ax]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A board turning at a constant rate about up, f constant in the navigation frame: the
    /// offset's ψ and position have closed forms.
    #[test]
    fn offset_about_up_matches_closed_form() {
        let n = 20001;
        let w = 0.3;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 1e-3).collect();
        let mut rotation = Vec::with_capacity(9 * n);
        for &ti in &t {
            let (s, c) = (w * ti).sin_cos();
            rotation.extend_from_slice(&[c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0]);
        }
        let force: Vec<f64> = (0..n).flat_map(|_| [0.0, 0.0, 9.8]).collect();
        let rate: Vec<f64> = (0..n).flat_map(|_| [0.0, 0.0, w]).collect();
        let inp = Inputs { t: &t, rotation: &rotation, force: &force, rate: &rate };
        let bases = [Basis::Offset { axis: 0 }, Basis::Initial { axis: 1 }];
        let times = [10.0, 20.0];
        let out = columns(&inp, &bases, &times, &[0, n - 1]).unwrap();
        // ψ(t) = −∫ (cos wτ, sin wτ, 0) dτ = (−sin wt / w, (cos wt − 1)/w, 0)
        let tt: f64 = 20.0;
        let psi_x = out.psi[6]; // sample 1, axis x, basis 0 of 2
        let psi_y = out.psi[8];
        assert!((psi_x + (w * tt).sin() / w).abs() < 1e-6);
        assert!((psi_y - ((w * tt).cos() - 1.0) / w).abs() < 1e-6);
        // leak = ψ × (0, 0, g) = g·(ψ_y, −ψ_x, 0); position x = g ∬ ψ_y
        let g = 9.8;
        let px = |t: f64| g * ((1.0 - (w * t).cos()) / w.powi(3) - t * t / (2.0 * w));
        let got = out.position[6]; // query 1 (t = 20), axis x, basis 0
        assert!((got - px(tt)).abs() < 1e-5 * px(tt).abs(), "{got} vs {}", px(tt));
        // the initial error about y: leak = e_y × g e_z = g e_x, position g t²/2
        let got = out.position[1]; // query 0 (t = 10), axis x, basis 1
        assert!((got - g * 50.0).abs() < 1e-6);
    }

    #[test]
    fn refuses_bad_inputs() {
        let t = [0.0, 1.0];
        let r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0].repeat(2);
        let z = [0.0; 6];
        let inp = Inputs { t: &t, rotation: &r, force: &z, rate: &z };
        assert!(columns(&inp, &[Basis::Offset { axis: 3 }], &[], &[]).is_err());
        assert!(columns(&inp, &[Basis::Offset { axis: 0 }], &[2.0], &[]).is_err());
        assert!(columns(&inp, &[Basis::Ramp { axis: 0, start: 1.0, end: 1.0 }], &[], &[]).is_err());
        assert!(columns(&inp, &[Basis::Offset { axis: 0 }], &[0.5], &[2]).is_err());
        assert!(columns(&inp, &[Basis::Offset { axis: 0 }], &[0.5, 1.0], &[0, 1]).is_ok());
    }
}
