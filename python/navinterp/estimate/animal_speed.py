"""The speed of a swimming or flying animal for dead reckoning: a measured speed channel with its
gaps filled, the speed from the depth rate where the animal dives steeply, and its horizontal
part.

- `fill_gaps`: a speed channel with NaN spans (a paddle wheel that stalled, a sensor that logs
  only while submerged). A span up to `MAX_INTERPOLATED_GAP_S` long is interpolated linearly
  between its neighbours; a longer one is bridged by `bridge` where that is finite (the depth-rate
  speed) and by the median of the measured speed elsewhere. A note names every span; the result
  is finite everywhere (an all-NaN channel is an error).
- `depth_rate_speed`: the orientation-corrected depth rate of tagtools' `ocdr` (alias
  `speed_from_depth`; M. Johnson, animaltags tagtools): s = −ḋ / sin(pitch), with the depth rate
  ḋ by central differences and both it and the accelerometer low-passed at `cutoff_hz` (tagtools'
  default 0.2 Hz), and no estimate where |pitch| < `min_pitch_deg` (tagtools' default 20°: below
  it the errors grow as 1/sin(pitch)). Added here: no estimate shallower than `min_depth_m`
  (1 m: at the surface waves and porpoising move the pressure sensor, not the animal's dive).
  Pitch is that of the body's travel axis from the low-passed accelerometer, asin(a_f / |a|), in a
  right-handed body frame whose accelerometer reads +g upwards at rest (a descending animal has a
  negative pitch, as in tagtools).
- `horizontal`: a speed along the body's travel axis projected on the horizontal plane,
  u·cos(pitch): what dead reckoning in the plane of the fixes integrates.

Units: m, m/s, s, rad; the recording's body frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import NavinterpError
from ..model import Recording

MAX_INTERPOLATED_GAP_S = 5.0  # a NaN span up to this long is interpolated; a longer one bridged
MIN_PITCH_DEG = 20.0  # tagtools ocdr's default pitch limit
MIN_DEPTH_M = 1.0  # no depth-rate speed shallower than this
CUTOFF_HZ = 0.2  # tagtools ocdr's default low-pass cut-off
DEPTH_RATE = "depth-rate"  # the speed_channel name that asks for the depth-rate speed
HORIZONTAL_MODES = ("auto", "on", "off")


def _spans(bad: np.ndarray) -> list[tuple[int, int]]:
    """Runs of True in `bad` as (first, last + 1) index pairs."""
    edges = np.diff(np.concatenate([[0], bad.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1).tolist(), np.flatnonzero(edges == -1).tolist(), strict=True))


def fill_gaps(t: np.ndarray, u: np.ndarray, what: str, bridge: np.ndarray | None = None,
              bridge_name: str = "the depth-rate speed",
              interpolate_long: bool = False) -> tuple[np.ndarray, list[str], np.ndarray]:
    """`u` (N,) with its NaN spans filled (see the module), notes naming them, and the mask of the
    bridged samples (those `bridge_segments` re-scales). `interpolate_long`: long spans linear
    between their ends too, instead of the median (the depth-rate speed: the speed at the bottom of
    a dive is nearer that of the descent and ascent around it than the recording's median)."""
    u = np.asarray(u, dtype=float).reshape(-1)
    bad = ~np.isfinite(u)
    bridged = np.zeros(len(u), dtype=bool)
    if not bad.any():
        return u, [], bridged
    if bad.all():
        raise NavinterpError(f"{what} has no finite value (all {len(u)} samples are NaN)")
    good = np.flatnonzero(~bad)
    out = u.copy()
    out[bad] = np.interp(t[bad], t[good], u[good])
    median = float(np.median(u[good]))
    short, long_ = [], []
    for a, b in _spans(bad):
        t0 = t[a - 1] if a > 0 else t[a]
        t1 = t[b] if b < len(t) else t[b - 1]
        if t1 - t0 <= MAX_INTERPOLATED_GAP_S:
            short.append((t[a], t[b - 1]))
            continue
        sl = slice(a, b)
        fill = out[sl] if interpolate_long else np.full(b - a, median)
        by_median = np.ones(b - a, dtype=bool)
        if bridge is not None:
            bb = np.asarray(bridge, dtype=float)[sl]
            ok = np.isfinite(bb)
            fill[ok] = bb[ok]
            by_median = ~ok
        out[sl] = fill
        bridged[sl] = by_median
        long_.append((t[a], t[b - 1]))

    def listed(spans):
        shown = ", ".join(f"{x:.6g}–{y:.6g} s" for x, y in spans[:8])
        return shown + (f" … ({len(spans)} in all)" if len(spans) > 8 else "")

    notes = []
    if short:
        notes.append(f"{what}: {len(short)} NaN span{'s' if len(short) > 1 else ''} up to "
                     f"{MAX_INTERPOLATED_GAP_S:g} s interpolated linearly: {listed(short)}")
    if long_:
        via = f"{bridge_name} where it is defined, else " if bridge is not None else ""
        how = ("linear interpolation between their ends" if interpolate_long else
               f"the median measured speed {median:.3g} m/s")
        notes.append(f"{what}: {len(long_)} NaN span{'s' if len(long_) > 1 else ''} longer than "
                     f"{MAX_INTERPOLATED_GAP_S:g} s bridged by {via}{how}: {listed(long_)}")
    return out, notes, bridged


def bridge_segments(t: np.ndarray, u: np.ndarray, bridged: np.ndarray, psi: np.ndarray, ft: np.ndarray,
                    F: np.ndarray) -> tuple[np.ndarray, str | None]:
    """The bridged samples' speed scaled per segment between consecutive fixes (times `ft`,
    horizontal positions `F`): the one factor c_k on the bridged samples of segment k that makes its
    dead-reckoned displacement D_known + c_k·D_bridged as long as the chord |F_k+1 − F_k| (the
    larger root of the quadratic; the heading's errors are left to the method's correction). Where
    no root ≥ 0 exists, or the segment has no bridged sample, the bridge stays as it was. The scaled
    speed is capped at max(3 m/s, 2 × the largest measured speed)."""
    if not bridged.any() or len(ft) < 2:
        return u, None
    u = u.copy()
    dt = np.diff(t)
    step = np.column_stack([np.cos(psi[:-1]) * dt, np.sin(psi[:-1]) * dt])  # displacement per unit speed
    known = np.where(bridged[:-1], 0.0, u[:-1])[:, None] * step
    unit = np.where(bridged[:-1], u[:-1], 0.0)[:, None] * step
    ck = np.concatenate([np.zeros((1, 2)), np.cumsum(known, axis=0)])
    cu = np.concatenate([np.zeros((1, 2)), np.cumsum(unit, axis=0)])
    top = max(3.0, 2.0 * float(np.max(u[~bridged]))) if (~bridged).any() else 3.0
    solved = 0
    for k in range(len(ft) - 1):
        i0, i1 = np.searchsorted(t, [ft[k], ft[k + 1]])
        i1 = min(i1, len(t) - 1)
        if not bridged[i0:i1].any():
            continue
        Dk, Du = ck[i1] - ck[i0], cu[i1] - cu[i0]
        L = float(np.hypot(*(F[k + 1] - F[k])))
        a, b, c = float(Du @ Du), 2.0 * float(Dk @ Du), float(Dk @ Dk) - L * L
        disc = b * b - 4 * a * c
        if a <= 0 or disc < 0:
            continue
        root = (-b + np.sqrt(disc)) / (2 * a)
        if root < 0:
            continue
        seg = slice(i0, i1)
        u[seg] = np.where(bridged[seg], np.minimum(u[seg] * root, top), u[seg])
        solved += 1
    note = (f"the bridged speed solved on {solved} segment{'s' if solved != 1 else ''} between fixes: the speed that "
            "makes each segment's dead-reckoned displacement as long as its chord (a factor on the bridged samples)"
            ) if solved else None
    return u, note


def _lowpass(x: np.ndarray, t: np.ndarray, cutoff_hz: float) -> np.ndarray:
    """Zero-phase low-pass (2nd-order Butterworth, forward and backward) at `cutoff_hz`, per column;
    as it is when the cut-off is at or above the Nyquist frequency or the series too short."""
    from scipy.signal import butter, sosfiltfilt

    dt = float(np.median(np.diff(t)))
    nyquist = 0.5 / dt
    if cutoff_hz >= nyquist or len(t) < 16:
        return np.asarray(x, dtype=float)
    sos = butter(2, cutoff_hz / nyquist, output="sos")
    return sosfiltfilt(sos, np.asarray(x, dtype=float), axis=0, padlen=min(len(t) - 1, 3 * int(1 / (cutoff_hz * dt))))


def pitch(recording: Recording, forward_axis: int = 0, cutoff_hz: float = CUTOFF_HZ) -> np.ndarray:
    """Pitch (rad) of the body's travel axis per sample from the low-passed accelerometer:
    asin(a_f / |a|), positive nose up (the accelerometer reads +g upwards at rest)."""
    if "accelerometer" not in recording:
        raise NavinterpError(f"the pitch needs an accelerometer channel (channels: {sorted(recording.channels)})")
    a = _lowpass(recording["accelerometer"].data, recording.t, cutoff_hz)
    norm = np.linalg.norm(a, axis=1)
    norm[norm == 0] = np.nan
    return np.arcsin(np.clip(a[:, forward_axis] / norm, -1.0, 1.0))


def depth_per_sample(recording: Recording) -> np.ndarray:
    """The depth channel (m, positive down) at every sample: linear between the samples that have
    one (a 1 Hz depth on a 16 Hz recording is NaN between), constant beyond the first and last."""
    if "depth" not in recording:
        raise NavinterpError(f"no depth channel (channels: {sorted(recording.channels)})")
    ch = recording["depth"]
    if ch.unit != "m":
        raise NavinterpError(f"the depth channel must be in m, got {ch.unit}")
    d = np.asarray(ch.data, dtype=float).reshape(-1)
    ok = np.isfinite(d)
    if ok.sum() < 2:
        raise NavinterpError(f"the depth channel has {int(ok.sum())} finite samples; at least 2 are needed")
    return np.interp(recording.t, recording.t[ok], d[ok])


def depth_rate_speed(recording: Recording, forward_axis: int = 0, min_pitch_deg: float = MIN_PITCH_DEG,
                     min_depth_m: float = MIN_DEPTH_M, cutoff_hz: float = CUTOFF_HZ) -> np.ndarray:
    """Forward speed (m/s) from the depth rate over sin(pitch) (tagtools ocdr, see the module);
    NaN where |pitch| < `min_pitch_deg`, shallower than `min_depth_m` or negative (the animal
    moving backwards against its pitch: the depth change is not its own)."""
    t = recording.t
    d = depth_per_sample(recording)
    rate = np.gradient(d, t)  # central differences: no half-sample delay
    rate = _lowpass(rate, t, cutoff_hz)
    p = pitch(recording, forward_axis, cutoff_hz)
    s = np.full(len(t), np.nan)
    steep = (np.abs(p) >= np.radians(min_pitch_deg)) & (_lowpass(d, t, cutoff_hz) >= min_depth_m)
    s[steep] = -rate[steep] / np.sin(p[steep])
    s[s < 0] = np.nan
    return s


def horizontal(recording: Recording, u: np.ndarray, forward_axis: int, mode: str) -> tuple[np.ndarray, str | None]:
    """u·cos(pitch) when `mode` is "on", or "auto" and the recording has a depth channel (a diving
    animal; a walker's or vehicle's travel axis stays level); the speed as it is otherwise."""
    if mode not in HORIZONTAL_MODES:
        raise NavinterpError(f"horizontal_speed must be one of {HORIZONTAL_MODES}, got {mode!r}")
    if mode == "off" or (mode == "auto" and "depth" not in recording):
        return u, None
    if "accelerometer" not in recording:
        if mode == "on":
            raise NavinterpError("horizontal_speed='on' needs an accelerometer channel for the pitch")
        return u, "speed taken as horizontal: no accelerometer for the pitch"
    c = np.cos(pitch(recording, forward_axis))
    c = np.where(np.isfinite(c), c, 1.0)
    return u * c, (f"horizontal speed = speed × cos(pitch) (pitch from the accelerometer low-passed at {CUTOFF_HZ:g} "
                   f"Hz; mean cos {float(np.mean(c)):.3f})")


def speed_channel(recording: Recording, channel: str, method: str,
                  forward_axis: int = 0) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """A speed per sample (m/s) from a channel, finite everywhere, the mask of the samples bridged
    by the median (`fill_gaps`), and notes: the named channel
    with its NaN spans filled (long ones bridged by the depth-rate speed when the recording has a
    depth channel and an accelerometer), or, for `channel` == "depth-rate", the depth-rate speed
    with its undefined spans (level swimming, the surface) filled the same way."""
    dive = "depth" in recording and "accelerometer" in recording
    if channel == DEPTH_RATE:
        if not dive:
            raise NavinterpError(f"{method}: the depth-rate speed needs a depth and an accelerometer channel "
                                 f"(channels: {sorted(recording.channels)})")
        s = depth_rate_speed(recording, forward_axis)
        n = int(np.isfinite(s).sum())
        if n == 0:
            raise NavinterpError(f"{method}: the depth-rate speed is undefined everywhere (|pitch| never reaches "
                                 f"{MIN_PITCH_DEG:g}° below {MIN_DEPTH_M:g} m)")
        u, notes, bridged = fill_gaps(recording.t, s, "depth-rate speed", bridge=None, interpolate_long=True)
        return u, bridged, [f"speed from the depth rate over sin(pitch) (tagtools ocdr: |pitch| ≥ {MIN_PITCH_DEG:g}°, "
                            f"depth ≥ {MIN_DEPTH_M:g} m, low-pass {CUTOFF_HZ:g} Hz) at {n} of {len(s)} samples", *notes]
    ch = recording[channel]
    if ch.unit != "m/s":
        raise NavinterpError(f"{method}: speed channel {channel!r} must be in m/s, got {ch.unit}")
    bridge = depth_rate_speed(recording, forward_axis) if dive else None
    u, notes, bridged = fill_gaps(recording.t, np.asarray(ch.data, dtype=float).reshape(-1),
                                  f"speed channel {channel!r}", bridge)
    return u, bridged, [f"speed from channel {channel!r}", *notes]


# a run's fit is kept while its χ² stays below this quantile of its degrees of freedom: beyond, the
# dead reckoning inside the run (one speed scale, the compass, the current) does not explain its fixes
RUN_CHI2_QUANTILE = 0.999
RUN_CURRENT_SIGMA_M_S = 0.5  # prior std of each component of the current the runs share (m/s)


@dataclass
class BridgedRuns:
    """The runs of bridged segments fitted by `fit_bridged_runs`: the speed with each run's samples
    scaled, the mask of the samples still bridged (the other segments'), the fixes' positions as the
    fit puts them (F where no run was fitted), and a note (None when no run was fitted)."""

    u: np.ndarray
    bridged: np.ndarray
    F: np.ndarray
    note: str | None


def fit_bridged_runs(t: np.ndarray, u: np.ndarray, bridged: np.ndarray, psi: np.ndarray, ft: np.ndarray,
                     F: np.ndarray, sigma: np.ndarray) -> BridgedRuns:
    """The speed on runs of consecutive segments between fixes whose samples are all bridged (the
    surface intervals of a diver: no depth-rate speed there), solved with the fixes' σ instead of
    exactly per segment (`bridge_segments`). On run j the path is p0_j + s_j·B(t) + c·(t − t0) at
    its fixes, B the dead-reckoned displacement of the bridged speed (horizontal, along the
    heading ψ), s_j its scale and c a current all runs share (prior N(0, 0.5 m/s) per component):
    weighted least squares of every run's fixes (horizontal positions `F` (n, 2) at `ft`, σ
    `sigma` (n, 2)). A run whose χ² exceeds the 99.9 % quantile of its degrees of freedom, or whose
    scale is not > 0, is dropped (its dead reckoning does not explain its fixes) and the others
    refitted. The fixes of the runs kept move to the fit's positions: the path between them no
    longer passes through each noisy fix but averages them."""
    from scipy.stats import chi2

    n = len(ft)
    none = BridgedRuns(u, bridged, F, None)
    if n < 2 or not bridged.any():
        return none
    edge = np.clip(np.searchsorted(t, ft), 0, len(t) - 1)
    full = np.array([bool(bridged[edge[k]:max(edge[k + 1], edge[k] + 1)].all()) for k in range(n - 1)])
    runs = _spans(full)  # (first fix, last fix) of each run of fully bridged segments
    if not runs:
        return none
    dt = np.diff(t)
    B = np.zeros((len(t), 2))
    step = np.where(bridged[:-1], u[:-1], 0.0) * dt
    B[1:, 0] = np.cumsum(step * np.cos(psi[:-1]))
    B[1:, 1] = np.cumsum(step * np.sin(psi[:-1]))
    Bf = np.column_stack([np.interp(ft, t, B[:, 0]), np.interp(ft, t, B[:, 1])])
    tau = ft - t[0]
    w = 1.0 / sigma
    kept = list(runs)
    while kept:
        m = len(kept)
        rows, rhs = [], []
        for j, (a, b) in enumerate(kept):
            for i in range(a, b + 1):
                for ax in (0, 1):
                    r = np.zeros(3 * m + 2)
                    r[3 * j + ax] = 1.0
                    r[3 * j + 2] = Bf[i, ax] - Bf[a, ax]
                    r[3 * m + ax] = tau[i]
                    rows.append(r * w[i, ax])
                    rhs.append(F[i, ax] * w[i, ax])
        for ax in (0, 1):  # the current's prior
            r = np.zeros(3 * m + 2)
            r[3 * m + ax] = 1.0 / RUN_CURRENT_SIGMA_M_S
            rows.append(r)
            rhs.append(0.0)
        A, y = np.array(rows), np.array(rhs)
        x = np.linalg.lstsq(A, y, rcond=None)[0]
        res = A @ x - y
        bad = []
        pos = 0
        for j, (a, b) in enumerate(kept):
            k = 2 * (b - a + 1)
            c2 = float(res[pos:pos + k] @ res[pos:pos + k])
            pos += k
            dof = max(k - 3, 1)
            if x[3 * j + 2] <= 0 or c2 > chi2.ppf(RUN_CHI2_QUANTILE, dof):
                bad.append(j)
        if not bad:
            break
        kept = [r for j, r in enumerate(kept) if j not in bad]
    if not kept:
        return BridgedRuns(u, bridged, F, f"no run of bridged segments kept: {len(runs)} tried, none consistent "
                                          "with its fixes' σ (per-segment chord instead)")
    m = len(kept)
    spans = _spans(bridged)
    starts = np.array([a for a, _ in spans])
    u, bridged, F = u.copy(), bridged.copy(), F.copy()
    c = x[3 * m:3 * m + 2]
    for j, (a, b) in enumerate(kept):
        p0, s = x[3 * j:3 * j + 2], x[3 * j + 2]
        for i in range(a, b + 1):
            F[i] = p0 + s * (Bf[i] - Bf[a]) + c * tau[i]
        # the whole bridged span the run lies in takes its scale: its tails before the run's first fix
        # and after its last (a diver's surface interval before the descent's measured speed begins)
        sl = slice(*spans[int(np.searchsorted(starts, edge[a], side="right")) - 1])
        u[sl] *= s
        bridged[sl] = False
    fixes_in = sum(b - a + 1 for a, b in kept)
    note = (f"the bridged speed on {m} run{'s' if m != 1 else ''} of segments without a measured speed ({fixes_in} "
            f"fixes) by least squares with the fixes' σ: a scale per run and a current of ({c[0]:.3g}, {c[1]:.3g}) "
            "m/s; the path there averages the fixes instead of passing through each")
    if len(kept) < len(runs):
        note += f" ({len(runs) - len(kept)} run{'s' if len(runs) - len(kept) != 1 else ''} inconsistent with the " \
                "fixes' σ left to the per-segment chord)"
    return BridgedRuns(u, bridged, F, note)
