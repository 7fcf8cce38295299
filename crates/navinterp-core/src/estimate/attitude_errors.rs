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
/// row-major), and ψ at the requested samples ((samples, 3, unknowns); along the directions given,
/// (samples, unknowns)).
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
    #[inline(always)]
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

#[inline(always)]
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// ψ, V, P of one unknown.
type Values = ([f64; 3], [f64; 3], [f64; 3]);

/// The running state of one unknown: ψ, its derivative and its leak ψ × f at the current sample,
/// and V, P.
#[derive(Clone, Copy, Default)]
struct State {
    psi: [f64; 3],
    dpsi: [f64; 3],
    leak: [f64; 3],
    v: [f64; 3],
    p: [f64; 3],
}

impl State {
    fn start(basis: &Basis, c: &[f64], w: &[f64], t: f64, f: [f64; 3]) -> State {
        let psi = basis.initial_psi();
        State { psi, dpsi: basis.rate_of_psi(c, w, t), leak: cross(psi, f), v: [0.0; 3], p: [0.0; 3] }
    }

    /// One trapezoidal step of length h to the next sample (ψ' there `dpsi`, force `f`), in place.
    #[allow(clippy::needless_range_loop)] // three axes, indexed alike in five arrays
    #[inline(always)]
    fn advance(&mut self, h: f64, dpsi: [f64; 3], f: [f64; 3]) {
        for a in 0..3 {
            self.psi[a] += 0.5 * h * (self.dpsi[a] + dpsi[a]);
        }
        self.dpsi = dpsi;
        let leak = cross(self.psi, f);
        for a in 0..3 {
            let v = self.v[a] + 0.5 * h * (self.leak[a] + leak[a]);
            self.p[a] += 0.5 * h * (self.v[a] + v);
            self.v[a] = v;
        }
        self.leak = leak;
    }

    #[cfg(test)]
    fn step(&self, h: f64, dpsi: [f64; 3], f: [f64; 3]) -> State {
        let mut next = *self;
        next.advance(h, dpsi, f);
        next
    }
}

/// Slots of the grid: per body axis i, ψ' = −C·e_i·weight with weight 0 (an initial error, ψ =
/// e_i), 1 (the offset) or ω_x, ω_y, ω_z (the rate terms): slot 5·i + j; the sixteenth is zero
/// throughout (rows of whole vectors: a remainder's scalar stores would stall the next sample's
/// vector loads).
const SLOTS: usize = 16;

/// Per slot 5·i + j: 1 where the body axis is i (`AXIS_MASK[i]`), and where the weight is j
/// (`WEIGHT_MASK[j]`: 0, 1, ω_x, ω_y, ω_z); the unused sixteenth slot 0 in both.
const AXIS_MASK: [[f64; SLOTS]; 3] = mask(5, 0);
const WEIGHT_MASK: [[f64; SLOTS]; 5] = mask(1, 5);

const fn mask<const K: usize>(stride: usize, modulo: usize) -> [[f64; SLOTS]; K] {
    let mut out = [[0.0; SLOTS]; K];
    let mut s = 0;
    while s < 15 {
        let k = if modulo == 0 { s / stride } else { s % modulo };
        out[k][s] = 1.0;
        s += 1;
    }
    out
}

fn slot(basis: &Basis) -> Option<usize> {
    match *basis {
        Basis::Initial { axis } => Some(5 * axis),
        Basis::Offset { axis } => Some(5 * axis + 1),
        Basis::Rate { axis, rate_axis } => Some(5 * axis + 2 + rate_axis),
        Basis::Ramp { .. } => None,
    }
}

/// Every initial error, offset and rate term at once, component-major (`[a][slot]`) so that the
/// step is a few short loops without branches: the six references (the initial errors and the
/// offsets) every ramp is finished through, and the rate terms, integrated at every sample.
#[derive(Clone, Copy)]
struct Grid {
    psi: [[f64; SLOTS]; 3],
    dpsi: [[f64; SLOTS]; 3],
    leak: [[f64; SLOTS]; 3],
    v: [[f64; SLOTS]; 3],
    p: [[f64; SLOTS]; 3],
}

#[allow(clippy::needless_range_loop)] // three components × fifteen slots, indexed alike in several arrays
impl Grid {
    /// ψ' of every slot at a sample: −C[a][i]·weight_j, as whole-row products with constant 0/1
    /// masks (exact: the other terms add zeros) rather than fifteen scattered stores, which vector
    /// loads of the row would then wait for.
    #[inline(always)]
    fn rates(c: &[f64], w: &[f64]) -> [[f64; SLOTS]; 3] {
        let (wm, am) = (&WEIGHT_MASK, &AXIS_MASK);
        let mut weight = [0.0; SLOTS];
        for s in 0..SLOTS {
            weight[s] = wm[1][s] + wm[2][s] * w[0] + wm[3][s] * w[1] + wm[4][s] * w[2];
        }
        let mut out = [[0.0; SLOTS]; 3];
        for (a, row) in out.iter_mut().enumerate() {
            let (c0, c1, c2) = (c[3 * a], c[3 * a + 1], c[3 * a + 2]);
            for s in 0..SLOTS {
                row[s] = -(c0 * am[0][s] + c1 * am[1][s] + c2 * am[2][s]) * weight[s];
            }
        }
        out
    }

    #[inline(always)]
    fn leak(psi: &[[f64; SLOTS]; 3], f: [f64; 3]) -> [[f64; SLOTS]; 3] {
        let mut out = [[0.0; SLOTS]; 3];
        for s in 0..SLOTS {
            out[0][s] = psi[1][s] * f[2] - psi[2][s] * f[1];
            out[1][s] = psi[2][s] * f[0] - psi[0][s] * f[2];
            out[2][s] = psi[0][s] * f[1] - psi[1][s] * f[0];
        }
        out
    }

    fn start(c: &[f64], w: &[f64], f: [f64; 3]) -> Grid {
        let mut psi = [[0.0; SLOTS]; 3];
        for (i, row) in psi.iter_mut().enumerate() {
            row[5 * i] = 1.0;
        }
        let zero = [[0.0; SLOTS]; 3];
        Grid { psi, dpsi: Grid::rates(c, w), leak: Grid::leak(&psi, f), v: zero, p: zero }
    }

    /// The trapezoid step of `State::advance` for every slot: the same operations, slot-contiguous
    /// loops the compiler vectorises (inlined into `columns_avx2` to be compiled for it).
    #[inline(always)]
    fn advance(&mut self, h: f64, c: &[f64], w: &[f64], f: [f64; 3]) {
        let half = 0.5 * h;
        let d = Grid::rates(c, w);
        for a in 0..3 {
            for s in 0..SLOTS {
                self.psi[a][s] += half * (self.dpsi[a][s] + d[a][s]);
            }
        }
        let leak = Grid::leak(&self.psi, f);
        for a in 0..3 {
            for s in 0..SLOTS {
                let v = self.v[a][s] + half * (self.leak[a][s] + leak[a][s]);
                self.p[a][s] += half * (self.v[a][s] + v);
                self.v[a][s] = v;
            }
        }
        self.dpsi = d;
        self.leak = leak;
    }

    fn state(&self, s: usize) -> State {
        let pick = |x: &[[f64; SLOTS]; 3]| [x[0][s], x[1][s], x[2][s]];
        State {
            psi: pick(&self.psi),
            dpsi: pick(&self.dpsi),
            leak: pick(&self.leak),
            v: pick(&self.v),
            p: pick(&self.p),
        }
    }

    /// The six references: the initial errors about x, y, z, then the offsets on x, y, z.
    fn references(&self) -> [State; 6] {
        std::array::from_fn(|r| self.state(5 * (r % 3) + r / 3))
    }
}

/// How an unknown's values are had at a sample.
#[derive(Clone, Copy)]
enum Track {
    /// Its slot of the grid (an initial error, offset or rate term).
    Slot(usize),
    /// A ramp across its interval, integrated itself.
    Own,
    /// A ramp before its interval: zero.
    Pending,
    /// A ramp after its interval, where ψ' = −C·e_axis as for the offset: ψ = ψ_offset + c with c
    /// constant, so its values follow from the references' (`finish`), not from a pass of its own;
    /// the index of its `Finished` record.
    Done(usize),
}

#[derive(Clone, Copy)]
struct Finished {
    t: f64,
    offset: usize,
    c: [f64; 3],
    own: State,
    references: [State; 6],
}

fn finish(t: f64, axis: usize, own: State, references: &[State; 6]) -> Finished {
    let off = references[3 + axis];
    let c = [own.psi[0] - off.psi[0], own.psi[1] - off.psi[1], own.psi[2] - off.psi[2]];
    Finished { t, offset: 3 + axis, c, own, references: *references }
}

impl Finished {
    /// ψ, V, P at time `t` from the references' values there (exact: the same trapezoid steps).
    fn at(&self, t: f64, now: &[State; 6]) -> Values {
        let dt = t - self.t;
        let (o, o0) = (now[self.offset], self.references[self.offset]);
        let mut psi = [0.0; 3];
        let mut v = [0.0; 3];
        let mut p = [0.0; 3];
        for a in 0..3 {
            psi[a] = o.psi[a] + self.c[a];
            v[a] = self.own.v[a] + (o.v[a] - o0.v[a]);
            p[a] = self.own.p[a] + self.own.v[a] * dt + (o.p[a] - o0.p[a] - o0.v[a] * dt);
            for (j, cj) in self.c.iter().enumerate() {
                let (r, r0) = (now[j], self.references[j]);
                v[a] += cj * (r.v[a] - r0.v[a]);
                p[a] += cj * (r.p[a] - r0.p[a] - r0.v[a] * dt);
            }
        }
        (psi, v, p)
    }
}

/// Every unknown's ψ, V, P at one sample (time t): from the grid, a ramp's own state, or its
/// finish through the references.
fn values_at(tracks: &[Track], own: &[State], grid: &Grid, done: &[Finished], t: f64) -> Vec<Values> {
    let refs = grid.references();
    tracks
        .iter()
        .zip(own)
        .map(|(track, own)| match *track {
            Track::Slot(s) => {
                let st = grid.state(s);
                (st.psi, st.v, st.p)
            }
            Track::Own => (own.psi, own.v, own.p),
            Track::Pending => ([0.0; 3], [0.0; 3], [0.0; 3]),
            Track::Done(i) => done[i].at(t, &refs),
        })
        .collect()
}

/// The columns for `bases` at sorted `times` (inside the recording) and ψ at sorted sample indices
/// (with `directions`, one per such sample: ψ's component along it, d·ψ — what a compass equation
/// takes, a third of the output). Cost: the grid (fifteen slots) at every sample, a ramp only
/// across its interval.
pub fn columns(
    inp: &Inputs<'_>,
    bases: &[Basis],
    times: &[f64],
    at_samples: &[usize],
    directions: Option<&[[f64; 3]]>,
) -> Result<Columns, String> {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (detected just now); the body is the same safe code.
            return unsafe { columns_avx2(inp, bases, times, at_samples, directions) };
        }
    }
    columns_body(inp, bases, times, at_samples, directions)
}

/// `columns_body` compiled for AVX2: the grid's slot loops four wide instead of two. Without fused
/// multiply-add, each operation rounds as before: the same numbers, bit for bit.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn columns_avx2(
    inp: &Inputs<'_>,
    bases: &[Basis],
    times: &[f64],
    at_samples: &[usize],
    directions: Option<&[[f64; 3]]>,
) -> Result<Columns, String> {
    columns_body(inp, bases, times, at_samples, directions)
}

#[inline(always)]
fn columns_body(
    inp: &Inputs<'_>,
    bases: &[Basis],
    times: &[f64],
    at_samples: &[usize],
    directions: Option<&[[f64; 3]]>,
) -> Result<Columns, String> {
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
    if let Some(d) = directions {
        if d.len() != at_samples.len() || !d.as_flattened().iter().all(|v| v.is_finite()) {
            return Err(format!(
                "directions: one finite 3-vector per sample index ({}), got {}",
                at_samples.len(),
                d.len()
            ));
        }
    }
    let width = if directions.is_some() { 1 } else { 3 }; // ψ's rows per sample in the output
    let p = bases.len();
    let t = inp.t;
    let (c, f, w) = sample(inp, 0);
    let mut grid = Grid::start(c, w, f);
    let mut tracks: Vec<Track> = bases
        .iter()
        .map(|b| match (slot(b), *b) {
            (Some(s), _) => Track::Slot(s),
            (None, Basis::Ramp { start, .. }) if t[0] >= start => Track::Own,
            _ => Track::Pending,
        })
        .collect();
    let mut own: Vec<State> = bases.iter().map(|b| State::start(b, c, w, t[0], f)).collect();
    let mut position = vec![0.0; times.len() * 3 * p];
    let mut velocity = vec![0.0; times.len() * 3 * p];
    let mut psi_out = vec![0.0; at_samples.len() * width * p];
    let mut done: Vec<Finished> = Vec::new();
    // the ramps across their interval now, and those still to come, the next to start last
    let mut live: Vec<usize> = (0..p).filter(|&u| matches!(tracks[u], Track::Own)).collect();
    let start_of = |u: usize| match bases[u] {
        Basis::Ramp { start, .. } => start,
        _ => f64::NEG_INFINITY,
    };
    let mut pending: Vec<usize> = (0..p).filter(|&u| matches!(tracks[u], Track::Pending)).collect();
    pending.sort_by(|&a, &b| start_of(b).total_cmp(&start_of(a)));
    let (mut qi, mut si) = (0, 0);
    for k in 0..n {
        // ramps reaching their end at this sample continue through the references
        if live.iter().any(|&u| matches!(bases[u], Basis::Ramp { end, .. } if t[k] >= end)) {
            let refs = grid.references();
            live.retain(|&u| match bases[u] {
                Basis::Ramp { axis, end, .. } if t[k] >= end => {
                    done.push(finish(t[k], axis, own[u], &refs));
                    tracks[u] = Track::Done(done.len() - 1);
                    false
                }
                _ => true,
            });
        }
        while si < at_samples.len() && at_samples[si] == k {
            // ψ alone (the compass equations' columns): no velocities, positions or references needed
            for (u, track) in tracks.iter().enumerate() {
                let psi = match *track {
                    Track::Slot(s) => [grid.psi[0][s], grid.psi[1][s], grid.psi[2][s]],
                    Track::Own => own[u].psi,
                    Track::Pending => [0.0; 3],
                    Track::Done(i) => {
                        let (d, s) = (&done[i], 5 * (done[i].offset - 3) + 1);
                        [grid.psi[0][s] + d.c[0], grid.psi[1][s] + d.c[1], grid.psi[2][s] + d.c[2]]
                    }
                };
                match directions {
                    Some(d) => {
                        let d = d[si];
                        psi_out[si * p + u] = d[0] * psi[0] + d[1] * psi[1] + d[2] * psi[2];
                    }
                    None => {
                        for a in 0..3 {
                            psi_out[(si * 3 + a) * p + u] = psi[a];
                        }
                    }
                }
            }
            si += 1;
        }
        if k + 1 == n {
            let at_k = values_at(&tracks, &own, &grid, &done, t[k]);
            while qi < times.len() {
                write_query(&mut position, &mut velocity, qi, p, &at_k, &at_k, 0.0);
                qi += 1;
            }
            break;
        }
        let h = t[k + 1] - t[k];
        let (c, f, w) = sample(inp, k + 1);
        // queries inside this interval need the values at both its ends (rare)
        let before = (qi < times.len() && times[qi] < t[k + 1]).then(|| values_at(&tracks, &own, &grid, &done, t[k]));
        grid.advance(h, c, w, f);
        for &u in &live {
            own[u].advance(h, bases[u].rate_of_psi(c, w, t[k + 1]), f);
        }
        while let Some(&u) = pending.last() {
            if t[k + 1] <= start_of(u) {
                break;
            }
            // the ramp starts inside this interval: zero at t_k, ψ' = 0 there
            own[u] = State::default();
            own[u].advance(h, bases[u].rate_of_psi(c, w, t[k + 1]), f);
            tracks[u] = Track::Own;
            live.push(u);
            pending.pop();
        }
        if let Some(at_k) = before {
            // queries at the sample itself (a path's σ at every 20th sample) need no values at the next
            let on_sample = times[qi..].iter().take_while(|&&x| x < t[k + 1]).all(|&x| x == t[k]);
            let computed;
            let at_next = if on_sample {
                &at_k
            } else {
                computed = values_at(&tracks, &own, &grid, &done, t[k + 1]);
                &computed
            };
            while qi < times.len() && times[qi] < t[k + 1] {
                let frac = (times[qi] - t[k]) / h;
                write_query(&mut position, &mut velocity, qi, p, &at_k, at_next, frac);
                qi += 1;
            }
        }
    }
    Ok(Columns { position, velocity, psi: psi_out })
}

/// Sample k's rotation (9, row-major), specific force and rate (inlined: returned through memory,
/// the three cost a store-forwarding stall per sample).
#[inline(always)]
fn sample<'a>(inp: &Inputs<'a>, k: usize) -> (&'a [f64], [f64; 3], &'a [f64]) {
    let f = &inp.force[3 * k..3 * k + 3];
    (&inp.rotation[9 * k..9 * k + 9], [f[0], f[1], f[2]], &inp.rate[3 * k..3 * k + 3])
}

/// Query q's position and velocity per unknown, a fraction `frac` of the way from the values
/// `at` one sample to those `next` at the following.
fn write_query(
    position: &mut [f64],
    velocity: &mut [f64],
    q: usize,
    p: usize,
    at: &[Values],
    next: &[Values],
    frac: f64,
) {
    for u in 0..p {
        let ((_, va, pa), (_, vb, pb)) = (at[u], next[u]);
        for ax in 0..3 {
            let i = (q * 3 + ax) * p + u;
            position[i] = pa[ax] + frac * (pb[ax] - pa[ax]);
            velocity[i] = va[ax] + frac * (vb[ax] - va[ax]);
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
        let out = columns(&inp, &bases, &times, &[0, n - 1], None).unwrap();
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

    /// Every unknown integrated on its own over every sample (what the references save): positions
    /// and velocities at `times`, ψ at the sample indices `at`.
    fn brute_force(inp: &Inputs<'_>, bases: &[Basis], times: &[f64], at: &[usize]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let n = inp.t.len();
        let p = bases.len();
        let (mut pos, mut vel) = (vec![0.0; times.len() * 3 * p], vec![0.0; times.len() * 3 * p]);
        let mut psi = vec![0.0; at.len() * 3 * p];
        for (u, b) in bases.iter().enumerate() {
            let f = |k: usize| [inp.force[3 * k], inp.force[3 * k + 1], inp.force[3 * k + 2]];
            let c = |k: usize| &inp.rotation[9 * k..9 * k + 9];
            let w = |k: usize| &inp.rate[3 * k..3 * k + 3];
            let mut states = vec![State::start(b, c(0), w(0), inp.t[0], f(0))];
            for k in 0..n - 1 {
                let next =
                    states[k].step(inp.t[k + 1] - inp.t[k], b.rate_of_psi(c(k + 1), w(k + 1), inp.t[k + 1]), f(k + 1));
                states.push(next);
            }
            for (j, &k) in at.iter().enumerate() {
                for a in 0..3 {
                    psi[(j * 3 + a) * p + u] = states[k].psi[a];
                }
            }
            for (q, &tq) in times.iter().enumerate() {
                let k = inp.t.partition_point(|&x| x <= tq).clamp(1, n - 1) - 1;
                let frac = (tq - inp.t[k]) / (inp.t[k + 1] - inp.t[k]);
                for a in 0..3 {
                    let i = (q * 3 + a) * p + u;
                    pos[i] = states[k].p[a] + frac * (states[k + 1].p[a] - states[k].p[a]);
                    vel[i] = states[k].v[a] + frac * (states[k + 1].v[a] - states[k].v[a]);
                }
            }
        }
        (pos, vel, psi)
    }

    #[test]
    fn ramps_through_the_references_equal_their_own_integration() {
        let n = 5000;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.01 + 0.003 * (k as f64 * 0.7).sin()).collect();
        let mut rotation = Vec::with_capacity(9 * n);
        let mut force = Vec::with_capacity(3 * n);
        let mut rate = Vec::with_capacity(3 * n);
        for &ti in &t {
            let (s, c) = (0.4 * ti + 0.2 * (1.3 * ti).sin()).sin_cos();
            let (st, ct) = (0.05 * (2.0 * ti).sin()).sin_cos(); // a wobbling tilt about x
                                                                // R_z(yaw) · R_x(tilt), row-major
            rotation.extend_from_slice(&[c, -s * ct, s * st, s, c * ct, -c * st, 0.0, st, ct]);
            force.extend_from_slice(&[0.3 * (3.0 * ti).cos(), 0.2 * (2.2 * ti).sin(), 9.81 + 0.5 * (11.0 * ti).sin()]);
            rate.extend_from_slice(&[0.1 * (2.0 * ti).cos(), 0.02, 0.4 + 0.26 * (1.3 * ti).cos()]);
        }
        let inp = Inputs { t: &t, rotation: &rotation, force: &force, rate: &rate };
        let bases = [
            Basis::Initial { axis: 2 },
            Basis::Offset { axis: 1 },
            Basis::Rate { axis: 2, rate_axis: 2 },
            Basis::Ramp { axis: 0, start: -1.0, end: 7.005 }, // already running at the start
            Basis::Ramp { axis: 1, start: 7.005, end: 21.0 },
            Basis::Ramp { axis: 2, start: 21.0, end: t[n - 1] },
            Basis::Ramp { axis: 2, start: 10.0, end: 10.004 }, // inside one sample interval
        ];
        let times = [0.0, 3.3333, 7.005, 12.0, 21.0, 33.21, t[n - 1]];
        let at = [0, 700, 1000, 2100, 3500, n - 1]; // before, inside and after the ramps
        let out = columns(&inp, &bases, &times, &at, None).unwrap();
        let (pos, vel, psi) = brute_force(&inp, &bases, &times, &at);
        for (i, (a, b)) in out.psi.iter().zip(&psi).enumerate() {
            assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()), "psi {i}: {a} vs {b}");
        }
        let scale = pos.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for (i, (a, b)) in out.position.iter().zip(&pos).enumerate() {
            assert!((a - b).abs() <= 1e-10 * scale, "position {i}: {a} vs {b}");
        }
        let vscale = vel.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for (i, (a, b)) in out.velocity.iter().zip(&vel).enumerate() {
            assert!((a - b).abs() <= 1e-10 * vscale, "velocity {i}: {a} vs {b}");
        }
        // the AVX2 build of the pass (taken where the CPU has it) and the plain one: bit for bit
        let plain = columns_body(&inp, &bases, &times, &at, None).unwrap();
        assert_eq!((&plain.position, &plain.velocity, &plain.psi), (&out.position, &out.velocity, &out.psi));
        // ψ along a direction per sample (a compass equation's): d·ψ of the full ψ
        let directions: Vec<[f64; 3]> = at.iter().map(|&k| [0.3, -1.0 + k as f64 * 1e-4, 2.0]).collect();
        let along = columns(&inp, &bases, &times, &at, Some(&directions)).unwrap();
        let p = bases.len();
        for (si, d) in directions.iter().enumerate() {
            for u in 0..p {
                let want: f64 = (0..3).map(|a| d[a] * out.psi[(si * 3 + a) * p + u]).sum();
                assert!((along.psi[si * p + u] - want).abs() <= 1e-15 * (1.0 + want.abs()), "sample {si}, unknown {u}");
            }
        }
        assert_eq!((&along.position, &along.velocity), (&out.position, &out.velocity));
        assert!(columns(&inp, &bases, &times, &at, Some(&directions[1..])).is_err());
    }

    #[test]
    fn refuses_bad_inputs() {
        let t = [0.0, 1.0];
        let r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0].repeat(2);
        let z = [0.0; 6];
        let inp = Inputs { t: &t, rotation: &r, force: &z, rate: &z };
        assert!(columns(&inp, &[Basis::Offset { axis: 3 }], &[], &[], None).is_err());
        assert!(columns(&inp, &[Basis::Offset { axis: 0 }], &[2.0], &[], None).is_err());
        assert!(columns(&inp, &[Basis::Ramp { axis: 0, start: 1.0, end: 1.0 }], &[], &[], None).is_err());
        assert!(columns(&inp, &[Basis::Offset { axis: 0 }], &[0.5], &[2], None).is_err());
        assert!(columns(&inp, &[Basis::Offset { axis: 0 }], &[0.5, 1.0], &[0, 1], None).is_ok());
    }
}
