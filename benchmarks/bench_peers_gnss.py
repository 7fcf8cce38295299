"""navinterp's `smoother` against a gtsam factor-graph smoother on the same GNSS outages of the
rtklib drive (drive_0708, data navinterp did not make), side by side in one run.

The outages are those of `bench_gnss_outages.py` (whose reading and windows are imported): per
run the RTK epochs of one window of L seconds are removed (windows start 60, 120, … s after the
first epoch) and each method is scored at the removed epochs against the full RTK solution: the
maximum horizontal error per window, then the median, p90 and worst over the windows.

- navinterp: `interpolate(rec, fixes_kept, "smoother")`, smoothed and forward-only path.
- gtsam: a navigation state (Pose3, velocity, bias) at each kept epoch and every `--key-step` s
  inside the outage; CombinedImuFactor (IMU preintegration, bias random walk) between states,
  GPSFactor at each kept epoch (the .pos σ, floor 2 cm), priors on the first state and bias; solved
  incrementally with ISAM2 (each state initialised by the preintegrated prediction), optionally
  polished by batch Levenberg–Marquardt (`--gtsam-solver isam2+lm`). The fix times are moved to
  the IMU clock by the clock offset navinterp estimated on the same window (`--gtsam-offset
  navinterp`, default) or by a fixed number of seconds. Roll and pitch from levelling on the first
  20 s (parked), heading from navinterp's smoothed attitude at the first sample.
- filterpy (`--filterpy`): a loosely coupled 15-state error-state Kalman filter on the same steps,
  offset and noise (filterpy's KalmanFilter for the predict/update algebra): its forward path and
  its Rauch–Tung–Striebel smoothed path.

The peers share one noise model (`PeerSettings`: the densities navinterp's smoother uses for this
IMU) and neither has navinterp's zero-velocity or non-holonomic updates.

Speed: IMU samples / wall seconds of the whole fit (gtsam: preintegration driven from Python,
graph and solve; the optimiser alone in its own column).

    python benchmarks/bench_peers_gnss.py [--lengths 15,30,60] [--max-windows N] [--filterpy]
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import gtsam
import numpy as np
from gtsam.symbol_shorthand import B, V, X

import navinterp
from navinterp.estimate.methods import interpolate

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_gnss_outages import DATASETS, FILES, windows

GRAVITY = 9.797  # m/s², latitude 40.1°, 1.6 km


@dataclass(frozen=True)
class PeerSettings:
    """Noise model of the peers: the densities navinterp's smoother uses for this IMU (its
    'consumer' grade, ×7 the data sheet's 70 µg/√Hz and 0.0038 °/s/√Hz, for vibration)."""

    accel_noise: float = 5e-3  # m/s²/√Hz
    gyro_noise: float = 5e-4  # rad/s/√Hz
    accel_bias_walk: float = 3e-4  # m/s²/√s
    gyro_bias_walk: float = 3e-5  # rad/s/√s
    accel_bias_sigma: float = 0.15  # m/s², prior
    gyro_bias_sigma: float = 0.01  # rad/s, prior about the parked mean
    fix_sigma_floor: float = 0.02  # m
    key_step: float = 0.25  # s, state spacing inside outages
    level_seconds: float = 20.0  # s parked at the start
    solver: str = "isam2"  # isam2 | isam2+lm


def load(name: str = "drive_0708"):
    imu, pos = FILES[name]
    folder = DATASETS / "rtklib-gnss-imu" / name
    rec = navinterp.read(folder / imu).recording
    full = navinterp.read_fixes(folder / pos, recording=rec)
    return rec, full.select((full.t >= rec.t[0]) & (full.t <= rec.t[-1]))


def initial_attitude(acc: np.ndarray, t: np.ndarray, level_s: float, q_heading) -> gtsam.Rot3:
    """Roll and pitch from the mean specific force while parked, yaw from a body→ENU quaternion."""
    f = acc[t < t[0] + level_s].mean(axis=0)
    roll = np.arctan2(f[1], f[2])
    pitch = np.arctan2(-f[0], np.hypot(f[1], f[2]))
    yaw = gtsam.Rot3.Quaternion(*map(float, q_heading)).yaw()
    return gtsam.Rot3.Ypr(yaw, pitch, roll)


def key_times(fix_t: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray]:
    """State times: every fix, and gaps longer than 1.5 steps filled evenly; index of each fix's key."""
    out = [fix_t[:1]]
    for a, b in itertools.pairwise(fix_t):
        n = max(1, round((b - a) / step))
        out.append(a + (b - a) * np.arange(1, n + 1) / n)
    kt = np.concatenate(out)
    return kt, np.searchsorted(kt, fix_t)


def segments(imu_t: np.ndarray, kt: np.ndarray):
    """Zero-order-hold integration segments between the keys: (key interval, sample, dt)."""
    edges = np.union1d(imu_t[(imu_t > kt[0]) & (imu_t < kt[-1])], kt)
    start, dt = edges[:-1], np.diff(edges)
    sample = np.clip(np.searchsorted(imu_t, start, side="right") - 1, 0, len(imu_t) - 1)
    interval = np.searchsorted(kt, start, side="right") - 1
    keep = dt > 1e-9
    return interval[keep], sample[keep], dt[keep]


def steps(rec, fixes, offset: float, s: PeerSettings):
    """What both peers step through: the IMU samples, the fixes inside the recording at IMU time
    t − offset with their σ (floored), the key times, each IMU piece between keys and where each
    key's pieces begin."""
    acc = rec.channels["accelerometer"].data
    gyr = rec.channels["gyroscope"].data
    ft = fixes.t - offset
    inside = (ft >= rec.t[0]) & (ft <= rec.t[-1])
    ft, fp = ft[inside], fixes.position[inside]
    fsig = np.maximum(fixes.sigma[inside], s.fix_sigma_floor)
    kt, fix_key = key_times(ft, s.key_step)
    interval, sample, dt = segments(rec.t, kt)
    bounds = np.searchsorted(interval, np.arange(len(kt)))
    return acc, gyr, ft, fp, fsig, kt, fix_key, sample, dt, bounds


def gtsam_fit(rec, fixes, offset: float, q_heading, s: PeerSettings) -> dict:
    """Fixes at IMU time t − offset; returns the key times and positions and the optimiser's seconds."""
    acc, gyr, ft, fp, fsig, kt, fix_key, sample, dt, bounds = steps(rec, fixes, offset, s)

    p = gtsam.PreintegrationCombinedParams.MakeSharedU(GRAVITY)
    eye = np.eye(3)
    p.setAccelerometerCovariance(s.accel_noise**2 * eye)
    p.setGyroscopeCovariance(s.gyro_noise**2 * eye)
    p.setIntegrationCovariance(1e-8 * eye)
    p.setBiasAccCovariance(s.accel_bias_walk**2 * eye)
    p.setBiasOmegaCovariance(s.gyro_bias_walk**2 * eye)

    parked = rec.t < rec.t[0] + s.level_seconds
    bias = gtsam.imuBias.ConstantBias(np.zeros(3), gyr[parked].mean(axis=0))
    state = gtsam.NavState(initial_attitude(acc, rec.t, s.level_seconds, q_heading), fp[0], np.zeros(3))
    graph = gtsam.NonlinearFactorGraph()
    values = gtsam.Values()
    graph.add(gtsam.PriorFactorPose3(X(0), state.pose(), gtsam.noiseModel.Diagonal.Sigmas(
        np.array([0.02, 0.02, 0.1, 0.05, 0.05, 0.05]))))
    graph.add(gtsam.PriorFactorVector(V(0), np.zeros(3), gtsam.noiseModel.Isotropic.Sigma(3, 0.05)))
    graph.add(gtsam.PriorFactorConstantBias(B(0), bias, gtsam.noiseModel.Diagonal.Sigmas(np.r_[
        np.full(3, s.accel_bias_sigma), np.full(3, s.gyro_bias_sigma)])))
    values.insert(X(0), state.pose())
    values.insert(V(0), state.velocity())
    values.insert(B(0), bias)
    gps = np.full(len(kt), -1)
    gps[fix_key] = np.arange(len(ft))

    def add_gps(k: int) -> None:
        j = gps[k]
        if j >= 0:
            graph.add(gtsam.GPSFactor(X(k), fp[j], gtsam.noiseModel.Diagonal.Sigmas(fsig[j])))

    add_gps(0)
    isam_params = gtsam.ISAM2Params()
    isam_params.setFactorization("QR")  # Cholesky finds the outages' states indeterminate
    isam_params.setRelinearizeThreshold(0.05)
    isam_params.relinearizeSkip = 1
    isam = gtsam.ISAM2(isam_params)
    pim = gtsam.PreintegratedCombinedMeasurements(p, bias)
    solve_s = 0.0
    batch = 4  # states per ISAM2 update (1 s of fixes)
    for k in range(1, len(kt)):
        pim.resetIntegrationAndSetBias(bias)
        for m in range(bounds[k - 1], bounds[k]):
            pim.integrateMeasurement(acc[sample[m]], gyr[sample[m]], dt[m])
        graph.add(gtsam.CombinedImuFactor(X(k - 1), V(k - 1), X(k), V(k), B(k - 1), B(k), pim))
        add_gps(k)
        state = pim.predict(state, bias)
        values.insert(X(k), state.pose())
        values.insert(V(k), state.velocity())
        values.insert(B(k), bias)
        if k % batch == 0 or k == len(kt) - 1:
            t0 = time.perf_counter()
            isam.update(graph, values)
            est = isam.calculateEstimate()
            solve_s += time.perf_counter() - t0
            graph, values = gtsam.NonlinearFactorGraph(), gtsam.Values()
            state = gtsam.NavState(est.atPose3(X(k)), est.atVector(V(k)))
            bias = est.atConstantBias(B(k))
    t0 = time.perf_counter()
    isam.update()
    est = isam.calculateEstimate()
    if s.solver == "isam2+lm":
        est = gtsam.LevenbergMarquardtOptimizer(isam.getFactorsUnsafe(), est).optimize()
    solve_s += time.perf_counter() - t0
    pos = np.array([est.atPose3(X(k)).translation() for k in range(len(kt))])
    return {"t": kt, "position": pos, "solve_s": solve_s}


def horizontal_max(at: np.ndarray, t: np.ndarray, p: np.ndarray, truth: np.ndarray) -> float:
    est = np.column_stack([np.interp(at, t, p[:, i]) for i in range(2)])
    return float(np.max(np.linalg.norm(est - truth[:, :2], axis=1)))


def run(lengths: list[float], max_windows: int | None, s: PeerSettings, gtsam_offset: str,
        use_filterpy: bool, verbose: bool) -> list[dict]:
    rec, full = load()
    n = len(rec.t)
    rows = []
    for length in lengths:
        errs: dict[str, list[float]] = {k: [] for k in ("smoothed", "forward", "gtsam", "filterpy", "filterpy_forward")}
        secs: dict[str, list[float]] = {"navinterp": [], "gtsam": [], "gtsam_solve": [], "filterpy": []}
        offsets = []
        for a, b in windows(full.t, length, rec.t[-1])[:max_windows]:
            gone = (full.t > a) & (full.t < b)
            kept = full.select(~gone)
            truth = full.position[gone]
            t0 = time.perf_counter()
            sol = interpolate(rec, kept, "smoother")
            secs["navinterp"].append(time.perf_counter() - t0)
            off = float(sol.metadata["time_offset_s"])
            offsets.append(off)
            at = full.t[gone] - off
            errs["smoothed"].append(horizontal_max(at, sol.t, sol.position, truth))
            errs["forward"].append(horizontal_max(at, sol.t, sol.metadata["forward_position"], truth))

            g_off = off if gtsam_offset == "navinterp" else float(gtsam_offset)
            t0 = time.perf_counter()
            g = gtsam_fit(rec, kept, g_off, sol.attitude[0], s)
            secs["gtsam"].append(time.perf_counter() - t0)
            secs["gtsam_solve"].append(g["solve_s"])
            errs["gtsam"].append(horizontal_max(full.t[gone] - g_off, g["t"], g["position"], truth))

            if use_filterpy:
                t0 = time.perf_counter()
                f = filterpy_fit(rec, kept, g_off, sol.attitude[0], s)
                secs["filterpy"].append(time.perf_counter() - t0)
                for key, path in (("filterpy", "position"), ("filterpy_forward", "forward_position")):
                    errs[key].append(horizontal_max(full.t[gone] - g_off, f["t"], f[path], truth))
            if verbose:
                print(f"  L={length:.0f} [{a:.0f}, {b:.0f}] s: offset {1000 * off:+.0f} ms, "
                      + ", ".join(f"{k} {v[-1]:.2f} m" for k, v in errs.items() if v)
                      + ", " + ", ".join(f"{k} {v[-1]:.2f} s" for k, v in secs.items() if v), file=sys.stderr)
        stats = {k: (np.median(v), np.percentile(v, 90), np.max(v)) for k, v in errs.items() if v}
        fit = {k: float(np.median(v)) for k, v in secs.items() if v}
        rows.append({"L": length, "windows": len(offsets), "errors": stats, "fit_s": fit,
                     "rate": {k: n / v for k, v in fit.items()}, "offset_ms": 1000 * float(np.median(offsets))})
    return rows


def skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def exp_so3(w: np.ndarray) -> np.ndarray:
    a = float(np.linalg.norm(w))
    k = skew(w)
    if a < 1e-9:
        return np.eye(3) + k
    return np.eye(3) + np.sin(a) / a * k + (1.0 - np.cos(a)) / a**2 * (k @ k)


def filterpy_fit(rec, fixes, offset: float, q_heading, s: PeerSettings) -> dict:
    """Loosely coupled error-state filter (δp, δv, nav-frame attitude error, accel and gyro bias)
    on the gtsam run's steps (its key times, zero-order hold of the IMU): nominal strapdown per
    sample, filterpy's KalmanFilter for the predict/update algebra, corrections fed back into the
    nominal at each fix, then the Rauch–Tung–Striebel pass written for that reset error state
    (filterpy's `rts_smoother` assumes a state that is never reset)."""
    from filterpy.kalman import KalmanFilter

    acc, gyr, ft, fp, fsig, kt, fix_key, sample, dt, bounds = steps(rec, fixes, offset, s)
    gps = np.full(len(kt), -1)
    gps[fix_key] = np.arange(len(ft))

    parked = rec.t < rec.t[0] + s.level_seconds
    c = initial_attitude(acc, rec.t, s.level_seconds, q_heading).matrix()
    p, v = fp[0].astype(float).copy(), np.zeros(3)
    ba, bg = np.zeros(3), gyr[parked].mean(axis=0)
    g = np.array([0.0, 0.0, -GRAVITY])
    kf = KalmanFilter(dim_x=15, dim_z=3)
    kf.P = np.diag(np.r_[np.full(6, 0.05), 0.02, 0.02, 0.1, np.full(3, s.accel_bias_sigma),
                         np.full(3, s.gyro_bias_sigma)] ** 2)
    h = np.hstack([np.eye(3), np.zeros((3, 12))])
    qc = np.zeros((15, 15))
    qc[3:6, 3:6] = s.accel_noise**2 * np.eye(3)
    qc[6:9, 6:9] = s.gyro_noise**2 * np.eye(3)
    qc[9:12, 9:12] = s.accel_bias_walk**2 * np.eye(3)
    qc[12:15, 12:15] = s.gyro_bias_walk**2 * np.eye(3)
    eye15 = np.eye(15)
    n = len(kt)
    pos = np.empty((n, 3))
    dxs = np.zeros((n, 15))
    p_post = np.empty((n, 15, 15))
    p_prior = np.empty((n, 15, 15))
    phis = np.empty((n, 15, 15))

    def correct(k: int) -> None:
        nonlocal p, v, c, ba, bg
        j = gps[k]
        kf.x = np.zeros(15)
        if j >= 0:
            kf.update(fp[j] - p, R=np.diag(fsig[j] ** 2), H=h)
            dx = kf.x.copy()
            p, v = p + dx[0:3], v + dx[3:6]
            c = exp_so3(dx[6:9]) @ c
            ba, bg = ba + dx[9:12], bg + dx[12:15]
            dxs[k] = dx
        pos[k], p_post[k] = p, kf.P

    correct(0)
    for k in range(1, n):
        phi, q = eye15.copy(), np.zeros((15, 15))
        for m in range(bounds[k - 1], bounds[k]):
            h_dt, i = dt[m], sample[m]
            f = acc[i] - ba
            cf = c @ f
            fm = eye15.copy()
            fm[0:3, 3:6] = h_dt * np.eye(3)
            fm[3:6, 6:9] = -h_dt * skew(cf)
            fm[3:6, 9:12] = -h_dt * c
            fm[6:9, 12:15] = -h_dt * c
            phi = fm @ phi
            q = fm @ q @ fm.T + qc * h_dt
            a_n = cf + g
            p = p + v * h_dt + 0.5 * a_n * h_dt**2
            v = v + a_n * h_dt
            c = c @ exp_so3((gyr[i] - bg) * h_dt)
        kf.predict(F=phi, Q=q)
        phis[k], p_prior[k] = phi, kf.P
        correct(k)
    forward = pos.copy()
    ds = np.zeros(15)
    for k in range(n - 2, -1, -1):
        gain = np.linalg.solve(p_prior[k + 1], phis[k + 1] @ p_post[k]).T
        ds = gain @ (ds + dxs[k + 1])
        pos[k] += ds[0:3]
    return {"t": kt, "position": pos, "forward_position": forward}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--lengths", default="15,30,60", help="outage lengths L (s), comma-separated")
    ap.add_argument("--max-windows", type=int, default=None, help="first N windows per length (default all)")
    ap.add_argument("--gtsam-offset", default="navinterp",
                    help="clock offset (s) for gtsam's fixes (applied at IMU time t − offset), or 'navinterp'")
    ap.add_argument("--gtsam-solver", default="isam2", choices=["isam2", "isam2+lm"])
    ap.add_argument("--key-step", type=float, default=0.25)
    ap.add_argument("--filterpy", action="store_true", help="also run the filterpy reference filter")
    ap.add_argument("--verbose", action="store_true", help="per-window figures to stderr")
    a = ap.parse_args()
    s = PeerSettings(key_step=a.key_step, solver=a.gtsam_solver)
    lengths = [float(x) for x in a.lengths.split(",")]
    rows = run(lengths, a.max_windows, s, a.gtsam_offset, a.filterpy, a.verbose)
    methods = [("smoothed", "navinterp smoothed"), ("forward", "navinterp forward"), ("gtsam", f"gtsam ({s.solver})"),
               ("filterpy", "filterpy EKF+RTS"), ("filterpy_forward", "filterpy EKF forward")]
    methods = [m for m in methods if m[0] in rows[0]["errors"]]
    print("drive_0708: max horizontal error at the removed epochs per window (m), median / p90 / worst; "
          "median fit time (s) and IMU samples/s")
    print("| L (s) | windows | " + " | ".join(label for _, label in methods)
          + " | navinterp fit (s) | gtsam fit (s) (solve) | " + ("filterpy fit (s) | " if a.filterpy else "")
          + "navinterp samples/s | gtsam samples/s | " + ("filterpy samples/s | " if a.filterpy else "")
          + "navinterp / gtsam speed | clock offset (ms) |")
    print("|" + "---|" * (2 + len(methods) + 6 + 2 * a.filterpy))
    for r in rows:
        e, f, rate = r["errors"], r["fit_s"], r["rate"]
        cells = [f"{r['L']:.0f}", str(r["windows"])]
        cells += [" / ".join(f"{x:.2f}" for x in e[k]) for k, _ in methods]
        cells += [f"{f['navinterp']:.2f}", f"{f['gtsam']:.2f} ({f['gtsam_solve']:.2f})"]
        cells += [f"{f['filterpy']:.2f}"] if a.filterpy else []
        cells += [f"{rate['navinterp'] / 1e3:.0f} k", f"{rate['gtsam'] / 1e3:.1f} k"]
        cells += [f"{rate['filterpy'] / 1e3:.1f} k"] if a.filterpy else []
        cells += [f"{f['gtsam'] / f['navinterp']:.1f}×", f"{r['offset_ms']:+.0f}"]
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
