"""What a method's model leaves out, in its σ; the fixes' consistency with their σ; coverage.

A least-squares method's covariance knows only the errors its model contains: on data it did not
simulate (a tilt drifting that the gyro does not see, a bias that wanders, a temperature ramp) the
path drifts away between the fixes while σ stays at the fixes' level. `account` adds to each
least-squares method's σ

1. an unmodelled error process per axis — a position random walk, a velocity random walk and an
   acceleration random walk (what tilt drift leaks of gravity, g·δθ, and bias instability) with
   densities per IMU grade and method family (`UNMODELLED`) — conditioned on the fixes (a
   Kalman filter and Rauch–Tung–Striebel smoother of the 3-state process over a grid, measured at
   the fixes to `PIN` of their σ, which the fit's σ already holds): it vanishes at the fixes and
   grows with the time from the nearest one, fastest after the last;
2. the fit's own misfit (the double integrations, `SCALED_BY_MISFIT`: the others' σ carries their
   misfit already): σ² is scaled by χ²/dof when that exceeds 1 (the Birge ratio: the fixes
   scatter more about the model than their σ allows, so every standard error is too small by √);
3. the misfit at the fixes (`MISFIT_AT_FIXES`: parallel- and free-double, whose path need not meet
   its fixes): the excess of each fix's residual² over its σ², a variance at the fix carried linearly
   between fixes — the terms above vanish or stay at the fit's σ there while the path misses the
   fix (the heading methods add the same in their own σ).

The smoother's filter carries process noise of its own; what it leaves out is fitted to the forward
filter's innovations at the fixes (`innovation_fit`): per axis group a factor on its σ² (at least
the NIS per row when that exceeds 1: innovations larger than predicted) and, where the innovations
grow with the gap faster than the filter predicts, an unmodelled random walk (position or velocity)
conditioned on the fixes as in 1; on an axis group with too few innovations to fit (a start and an
end fix), the IMU grade's default walk instead (`SMOOTHER_DEFAULT`). The straight line's σ is a
bound on a mover's excursion already and stays as it is.

`fix_consistency` is the χ² test of the residuals at the fixes against their σ, naming the worst
fix; `coverage` is the fraction of samples with the truth within 1σ, 2σ, 3σ and the NEES per axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import Fixes, Recording
from ..solution import Solution


@dataclass(frozen=True)
class Unmodelled:
    """Densities of the error a method family's model leaves out, per axis: position random walk
    `position_m_sqrt_s` (m/√s), velocity random walk `velocity_m_s_sqrt_s` (m/s/√s),
    acceleration random walk `acceleration_m_s2_sqrt_s` (m/s²/√s)."""

    position_m_sqrt_s: float = 0.0
    velocity_m_s_sqrt_s: float = 0.0
    acceleration_m_s2_sqrt_s: float = 0.0

    def scaled(self, k: float) -> Unmodelled:
        return Unmodelled(k * self.position_m_sqrt_s, k * self.velocity_m_s_sqrt_s, k * self.acceleration_m_s2_sqrt_s)


# The terms each method's model leaves out: the double integrations' (a constant or piecewise
# acceleration error) the attitude's drift and the bias's wander — velocity and acceleration random
# walks; dead reckoning's (speed × heading, misfits spread over segments) the heading's and speed's
# wander — position and velocity random walks. The straight line's σ is already a bound on a mover's
# excursion, the smoother's filter has process noise of its own: neither gets any.
TERMS = {"smoother": (1, 2), "parallel-double": (1, 2), "free-double": (1, 2), "free-strapdown": (1, 2),
         "parallel-heading": (0, 1), "free-heading": (0, 1), "fit-tracks": (0, 1), "gundog": (0, 1),
         "pdr": (0, 1)}

# Defaults per IMU grade (`grade`: the thesis board or consumer MEMS) and method, in the order
# (position m/√s, velocity m/s/√s, acceleration m/s²/√s). Calibrated with
# `benchmarks/bench_coverage.py --calibrate` (the simulator with randomised error models, seeds 1000
# and up, never the benchmark's; x and y scanned apart from z): per grade and method the densities
# that bring the most rows of presets to ≥ 94 % of samples within 3σ, then the NEES nearest 1
# (benchmarks/README.md), capped at
# 0.5 m/√s, 0.5 m/s/√s, 0.05 m/s²/√s. Large where the model plainly fails on some presets (the
# heading methods' 0.24–0.5 m/s/√s: a turning walk with a start and an end fix), so conservative
# where it holds. The consumer heading methods and baselines keep the densities of the first
# calibration: the second (with the walker presets) gained no row on the simulations and lost
# ms-indoor's parallel-heading (NEES y 0.68 → 0.42) and, for gundog, the rtklib drive (86 % → 71 %
# within 3σ). Thesis parallel-double's (and the z below) were set again on 2026-12-24 with the
# simulated reference fixes carrying their σ and the misfit at the fixes in the fit's σ
# (`MISFIT_AT_FIXES`). The other double integrations keep the earlier ones: with the new scan's,
# ms-indoor free-double fell to 89.3 % within 3σ (from 92.9 %), the thesis walk's to 91.1 % (from
# 96.9 %), and consumer parallel-double's thesis-walk-mems to 94.8 % (from 99.3 %; benchmarks/README.md).
UNMODELLED: dict[str, dict[str, Unmodelled]] = {
    "thesis": {"parallel-double": Unmodelled(0.0, 0.0123, 0.000637),
               "free-double": Unmodelled(0.0, 0.0, 0.00193),
               "free-strapdown": Unmodelled(0.0, 0.00406, 0.0001), "parallel-heading": Unmodelled(0.5, 0.238, 0.0),
               "free-heading": Unmodelled(0.345, 0.238, 0.0), "fit-tracks": Unmodelled(0.5, 0.0, 0.0),
               "gundog": Unmodelled(0.5, 0.0, 0.0), "smoother": Unmodelled()},
    "consumer": {"parallel-double": Unmodelled(0.0, 0.00588, 0.00193),
                 "free-double": Unmodelled(0.0, 0.00588, 0.00134),
                 "free-strapdown": Unmodelled(0.0, 0.0542, 0.00406), "parallel-heading": Unmodelled(0.0, 0.345, 0.0),
                 "free-heading": Unmodelled(0.0, 0.5, 0.0), "fit-tracks": Unmodelled(0.0, 0.0, 0.0),
                 "gundog": Unmodelled(0.0, 0.345, 0.0), "smoother": Unmodelled()},
}

# The double integrations' vertical (z) densities apart (`UNMODELLED_VERTICAL`, the same calibration
# on z alone): a drifting tilt leaks g·δθ of gravity into the horizontal acceleration but only
# g·δθ²/2 into the vertical (parallel-double's and consumer free-double's z: none, since the misfit at
# the fixes is in σ; 2026-12-24). A method missing here takes its horizontal densities on z too: the
# dead-reckoning methods, whose z is a line between the fixes' heights (with the calibration's
# 0–0.11 m/√s the rtklib drive's hills in its 30 s outages fell outside σ: 100 % → 87 % within 3σ).
UNMODELLED_VERTICAL: dict[str, dict[str, Unmodelled]] = {
    "thesis": {"parallel-double": Unmodelled(0.0, 0.0, 0.0), "free-double": Unmodelled(0.0, 0.00851, 0.00193),
               "free-strapdown": Unmodelled(0.0, 0.0123, 0.00588)},
    "consumer": {"parallel-double": Unmodelled(0.0, 0.0, 0.0), "free-double": Unmodelled(0.0, 0.0, 0.0),
                 "free-strapdown": Unmodelled(0.0, 0.0, 0.0)},
}


# pdr's (both headings'), horizontal and vertical, apart from the table above so that its own σ
# stays in one place: the similarity of its segments is in its fit σ already
# (`pedestrian.similarity_sigma`), these add the step lengths' and heading's wander between the fixes.
# `bench_coverage.py --calibrate` on seeds 1000–1002 with that fit σ (2026-12-24; benchmarks/README.md):
# consumer 13/13 rows ≥ 94 % within 3σ, thesis 4/4. The vertical: the height is a line between the
# fixes' heights, off it by the flights of stairs climbed between them (thesis: the stairs preset's).
# Along the distance walked instead of the time the same scan covered as many rows with σ further
# from the errors (median |ln NEES| 1.34 against 1.06, consumer): the thesis walk turns in place.
PDR_UNMODELLED = {"thesis": (Unmodelled(0.0374, 0.0374, 0.0), Unmodelled(0.0, 0.114, 0.0)),
                  "consumer": (Unmodelled(0.0178, 0.0178, 0.0), Unmodelled(0.0123, 0.00044, 0.0))}
for _grade, (_horizontal, _vertical) in PDR_UNMODELLED.items():
    UNMODELLED[_grade]["pdr"] = _horizontal
    UNMODELLED_VERTICAL[_grade]["pdr"] = _vertical


def densities(imu_grade: str, method: str, axis: int) -> Unmodelled:
    """The unmodelled densities of `method` on `axis` (0 x, 1 y, 2 z) for the IMU grade."""
    if axis == 2 and method in UNMODELLED_VERTICAL.get(imu_grade, {}):
        return UNMODELLED_VERTICAL[imu_grade][method]
    return UNMODELLED[imu_grade][method]


# the process is taken as measured at the fixes to this fraction of their σ: the fit's own σ holds
# the fixes' (the path meets a fix to its σ); the unmodelled part vanishes there, as the fit absorbs it
PIN = 0.1
# the methods whose σ is their fit's covariance alone, scaled by χ²/dof; the heading methods and the
# dead-reckoning baselines turn their misfit at the fixes into path noise already (a random walk of
# the excess misfit per second): scaling them too would count it twice (on the rtklib drive's 2000
# RTK epochs, with σ of centimetres, by a factor of 10⁵)
SCALED_BY_MISFIT = ("parallel-double", "free-double", "free-strapdown")
# the methods whose path need not meet its fixes and whose σ there is the fit's: the excess of each
# fix's residual over its σ is added as a variance at the fix, carried linearly between fixes
# (`baselines.misfit_variance`; the heading methods add it in their own σ)
MISFIT_AT_FIXES = ("parallel-double", "free-double")
GRID_POINTS = 1500  # the process is smoothed on this many points (plus the fix times) and interpolated
CONSISTENCY_P = 1e-3  # the χ² test's level: a warning when the residuals are this unlikely under their σ


def grade(recording: Recording) -> str:
    """The IMU grade of a recording as the smoother's `imu_grade="auto"` judges it: the thesis
    board's logs, else consumer."""
    return "thesis" if "board" in str(recording.metadata.get("format", "")) else "consumer"


def _transition(dt: float, q: Unmodelled) -> tuple[np.ndarray, np.ndarray]:
    """F and Q of the (position, velocity, acceleration) error over dt with the densities q."""
    F = np.array([[1.0, dt, dt * dt / 2], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    a2, v2, p2 = q.acceleration_m_s2_sqrt_s ** 2, q.velocity_m_s_sqrt_s ** 2, q.position_m_sqrt_s ** 2
    Q = a2 * np.array([[dt**5 / 20, dt**4 / 8, dt**3 / 6], [dt**4 / 8, dt**3 / 3, dt**2 / 2],
                       [dt**3 / 6, dt**2 / 2, dt]])
    Q[:2, :2] += v2 * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])
    Q[0, 0] += p2 * dt
    return F, Q


def _transitions(dt: np.ndarray, q: Unmodelled) -> tuple[np.ndarray, np.ndarray]:
    """`_transition` for every step of `dt` at once: F and Q (len(dt), 3, 3)."""
    dt = np.asarray(dt, dtype=float)
    n = len(dt)
    F = np.zeros((n, 3, 3))
    F[:, 0, 0] = F[:, 1, 1] = F[:, 2, 2] = 1.0
    F[:, 0, 1] = F[:, 1, 2] = dt
    F[:, 0, 2] = dt * dt / 2
    a2, v2, p2 = q.acceleration_m_s2_sqrt_s ** 2, q.velocity_m_s_sqrt_s ** 2, q.position_m_sqrt_s ** 2
    Q = np.zeros((n, 3, 3))
    Q[:, 0, 0] = a2 * dt**5 / 20 + v2 * dt**3 / 3 + p2 * dt
    Q[:, 0, 1] = Q[:, 1, 0] = a2 * dt**4 / 8 + v2 * dt**2 / 2
    Q[:, 0, 2] = Q[:, 2, 0] = a2 * dt**3 / 6
    Q[:, 1, 1] = a2 * dt**3 / 3 + v2 * dt
    Q[:, 1, 2] = Q[:, 2, 1] = a2 * dt**2 / 2
    Q[:, 2, 2] = a2 * dt
    return F, Q


def _open_variance(d: np.ndarray, q: Unmodelled) -> np.ndarray:
    """Variance of the process d s from a point where it is known (no fix in between)."""
    return (q.position_m_sqrt_s**2 * d + q.velocity_m_s_sqrt_s**2 * d**3 / 3
            + q.acceleration_m_s2_sqrt_s**2 * d**5 / 20)


def unmodelled_variance(t: np.ndarray, fix_t: np.ndarray, fix_sigma: np.ndarray, q: Unmodelled) -> np.ndarray:
    """Variance (m²) at the times `t` of the error process `q` given that it was measured at the
    fixes (`fix_t` s, each with std `fix_sigma` m): smoothed on a grid from the first fix, grown
    open-ended before it."""
    t = np.asarray(t, dtype=float)
    order = np.argsort(fix_t)
    fix_t, fix_sigma = np.asarray(fix_t, float)[order], np.asarray(fix_sigma, float)[order]
    if not len(fix_t) or not (q.position_m_sqrt_s or q.velocity_m_s_sqrt_s or q.acceleration_m_s2_sqrt_s):
        return np.zeros(len(t))
    start = fix_t[0]
    grid = np.unique(np.concatenate([np.linspace(start, max(t[-1], fix_t[-1]), GRID_POINTS), fix_t]))
    measured = np.full(len(grid), np.inf)
    at = np.searchsorted(grid, fix_t)
    np.minimum.at(measured, at, (PIN * fix_sigma) ** 2)  # two fixes at one time: the better one
    n = len(grid)
    P_pred, P_filt = np.zeros((n, 3, 3)), np.zeros((n, 3, 3))
    Fs = np.zeros((n, 3, 3))
    P = np.zeros((3, 3))  # the fit holds the error's start values: none left at the first fix
    Fs[1:], Qs = _transitions(np.diff(grid), q)
    for k in range(n):
        if k:
            F = Fs[k]
            P = F @ P @ F.T + Qs[k - 1]
        P_pred[k] = P
        if np.isfinite(measured[k]):
            h = P[:, 0]
            P = P - np.outer(h, h) / (P[0, 0] + measured[k])
        P_filt[k] = P
    Ps = P_filt.copy()
    # the gains at once (a stacked pseudo-inverse: one call, not one per grid point)
    if n > 1:
        gains = P_filt[:-1] @ np.transpose(Fs[1:], (0, 2, 1)) @ np.linalg.pinv(P_pred[1:], hermitian=True)
    for k in range(n - 2, -1, -1):
        C = gains[k]
        Ps[k] = P_filt[k] + C @ (Ps[k + 1] - P_pred[k + 1]) @ C.T
    var = np.maximum(Ps[:, 0, 0], 0.0)
    out = np.interp(t, grid, var)
    before = t < start
    out[before] = var[0] + _open_variance(start - t[before], q)
    return out


def fix_sigmas(fixes: Fixes, default_m: float) -> np.ndarray:
    """The fixes' σ (n, 3) m, `default_m` where they state none."""
    if fixes.sigma is None:
        return np.full((len(fixes), 3), float(default_m))
    s = np.array(fixes.sigma, dtype=float)
    s[~np.isfinite(s)] = default_m
    return s


def fix_misfit_variance(t: np.ndarray, fixes: Fixes, residuals: np.ndarray, fix_sigma: np.ndarray,
                        axis: int) -> np.ndarray | float:
    """The variance (len(t),) on `axis` of a path that misses its fixes by `residuals` (n, 3) m: the
    excess of each residual² over the fix's σ² at the fix, carried linearly between fixes
    (`baselines.misfit_variance`); 0 without a residual on that axis."""
    from .baselines import misfit_variance

    ok = np.isfinite(fixes.position[:, axis]) & np.isfinite(residuals[:, axis])
    if not ok.any():
        return 0.0
    excess = np.maximum(residuals[ok, axis] ** 2 - fix_sigma[ok, axis] ** 2, 0.0)
    return misfit_variance(t, fixes.t[ok], excess)[:, 0]


def misfit_scale(sol: Solution) -> float:
    """χ²/dof of the fit when above 1 (the variance factor its σ is too small by), else 1."""
    return _misfit_scale(sol.metadata)


def _misfit_scale(metadata: dict) -> float:
    chi2, dof = metadata.get("chi2"), metadata.get("dof")
    if chi2 is None or not dof or dof <= 0 or not np.isfinite(chi2):
        return 1.0
    return max(1.0, float(chi2) / float(dof))


def model_sigma(method: str, imu_grade: str, t: np.ndarray, sigma: np.ndarray, fixes: Fixes, metadata: dict,
                default_fix_sigma_m: float) -> tuple[np.ndarray, dict]:
    """The σ (n, 3) m at the times `t` of a fit by `method` through `fixes` whose own σ there is
    `sigma` (n, 3) and whose `metadata` holds its chi2/dof or NIS: with what its model leaves out
    (see the module's text). Returns it and what was added (`metadata["uncertainty"]`'s record,
    empty when nothing was). `account` applies it to a whole path; the leave-one-out check
    (`navinterp.estimate.loo_sigma`) to a refit at the fixes it withheld."""
    method = method.split(" (")[0]
    sig = np.array(sigma, dtype=float)
    if method not in UNMODELLED[imu_grade]:
        return sig, {}
    q = UNMODELLED[imu_grade][method]
    # the smoother: its filter's σ² ×NIS per row (> 1: the forward filter was overconfident at the
    # fixes), then the unmodelled process added, unscaled; the fits: both ×χ²/dof (SCALED_BY_MISFIT)
    nis = nis_scale(metadata) if method == "smoother" else 1.0
    fit = None
    if method == "smoother" and INNOVATION_FIT:
        fit = metadata.get("innovation_fit") or innovation_fit(t, fixes, metadata, default_fix_sigma_m)
    qz = densities(imu_grade, method, 2)
    scale = _misfit_scale(metadata) if method in SCALED_BY_MISFIT else 1.0
    s = fix_sigmas(fixes, default_fix_sigma_m)
    res = metadata.get("fix_residuals") if method in MISFIT_AT_FIXES else None
    grown_cache: dict[tuple, np.ndarray] = {}
    for a in range(3):
        if not np.isfinite(sig[:, a]).any():
            continue
        known = np.isfinite(fixes.position[:, a])
        var = unmodelled_variance(t, fixes.t[known], s[known, a], qz if a == 2 else q)
        k = nis
        grown = None
        if fit is not None and a in fit:
            f = fit[a]
            k = f["k"]
            if f["c"] > 0:
                key = (f["term"], f["c"], known.tobytes(), s[known, a].tobytes())  # x and y share theirs
                if key not in grown_cache:
                    walk = Unmodelled(*[np.sqrt(f["c"]) if j == f["term"] else 0.0 for j in range(3)])
                    grown_cache[key] = unmodelled_variance(t, fixes.t[known], s[known, a], walk)
                grown = grown_cache[key]
        if grown is not None:
            var = var + grown
        if method == "smoother" and _default_applies(a, fit):  # never beside a fitted walk: an axis has one or none
            var = var + _smoother_default(imu_grade, a, t, fixes.t[known], s[known, a], grown_cache)
        misfit = fix_misfit_variance(t, fixes, res, s, a) if res is not None else 0.0
        sig[:, a] = np.sqrt(scale * (k * sig[:, a] ** 2 + var) + misfit)
    info = {"imu_grade": imu_grade, "chi2_per_dof_scale": scale, "position_m_sqrt_s": q.position_m_sqrt_s,
            "velocity_m_s_sqrt_s": q.velocity_m_s_sqrt_s, "acceleration_m_s2_sqrt_s": q.acceleration_m_s2_sqrt_s,
            "vertical": [qz.position_m_sqrt_s, qz.velocity_m_s_sqrt_s, qz.acceleration_m_s2_sqrt_s]}
    if method == "smoother":
        info["nis_scale"] = nis
        # the grade's default walk on the axes the innovations could not fit: (position, velocity,
        # acceleration) densities per axis
        info["default_walk"] = {"xyz"[a]: [q_.position_m_sqrt_s, q_.velocity_m_s_sqrt_s, q_.acceleration_m_s2_sqrt_s]
                                for a in range(3) if _default_applies(a, fit) and np.isfinite(sig[:, a]).any()
                                for q_ in [smoother_default(imu_grade, a)] if any(q_.__dict__.values())}
        if fit is not None:
            info["innovation_fit"] = {"xyz"[a]: v for a, v in fit.items()}
    return sig, info


# The smoother's innovation fit: the process terms tried (position and velocity random walk), the
# axis groups fitted apart (horizontal pooled, vertical), and the fewest innovations that also fit
# the variance factor k (fewer: k = 1, the growth c alone). Not the acceleration random walk (term 2,
# still in `unmodelled_variance`): its variance grows as t⁵, and fitted where most innovations are
# (the rtklib drive's 4 Hz fixes, gaps of 0.25–1.25 s) it took c ≈ 0.013 (m/s²)²/s and set σ in a
# 30 s outage 7× the error (NEES 0.21, 0.08, 0.17), while the one innovation after the outage was
# within the filter's own σ (5.6 m against 9.5 m). The filter's bias and attitude states carry the
# acceleration error that lasts; what it leaves out on the fixes' time scale is white acceleration,
# a velocity random walk (drive: NEES 1.73, 0.47, 0.89, 98.8 % within 3σ; benchmarks/README.md).
INNOVATION_TERMS = (0, 1)
INNOVATION_GROUPS = ((0, 1), (2,))
# more fixes than this (hours of 10 Hz GNSS): the pooled NIS factor alone; the fit and the conditioned
# walk loop over the fixes in Python (the rtklib drive's 2183: about a second)
MAX_FIT_FIXES = 20000
MIN_INNOVATIONS = 3  # per axis: fewer, and the group keeps the pooled NIS factor
# the growth is taken only where it explains the innovations better than the factor alone by this
# much in −2 ln L (the χ² test at 5 % with one degree of freedom): with fixes evenly spaced the two
# cannot be told apart, and the factor alone is the forward filter's own shape of σ, scaled
GROWTH_LR = 3.84
# off: the pooled NIS factor alone, as before the fit (benchmarks/README.md compares the two)
INNOVATION_FIT = True


# The smoother's unmodelled error where its innovations cannot measure it (an axis group with fewer
# than `MIN_INNOVATIONS` innovations per axis: a start and an end fix, or three): a random walk per
# IMU grade, horizontal (x, y) and vertical (z) apart, conditioned on the fixes as the fits' terms
# (it vanishes at a fix and grows with the time from the nearest one, bridged between fixes). It
# stands for what the filter's process noise leaves out of error models it was not tuned with — a
# tilt drift unseen by the gyro, bias instability, a temperature ramp, mounting misalignment.
# Calibrated with `benchmarks/bench_coverage.py --calibrate runs.pickle --seeds 3 --methods smoother`
# (the randomised draws of seeds 1000–1002, never the benchmark's 0–19; a velocity walk of 0 and
# 10⁻⁴…0.5 m/s/√s on the axes without a fit, x and y scanned apart from z, the rule of `UNMODELLED`;
# benchmarks/README.md, "The smoother's σ: a default walk where its innovations are too few"):
# consumer z 0.0123 m/s/√s (figure-eight's height NEES 4.1 → 0.74, free-path's 5.9 → 1.0).
# Horizontally none for either grade: those rows' NEES is 0.36–0.95 without (foot's x, y fell to
# 0.48, 0.45 with 0.0028), and the thesis board's σ covers already (NEES 0.16–0.74). Not applied
# as a floor where the fit has innovations: on z (0.0059 m/s/√s) it left the car's height NEES at
# 2.5 (its error stays near the 1 Hz GNSS fixes, where a bridged walk vanishes) and lowered every
# walker's (walker-c-pocket 0.75 → 0.52).
SMOOTHER_DEFAULT: dict[str, tuple[Unmodelled, Unmodelled]] = {
    "thesis": (Unmodelled(), Unmodelled()),
    "consumer": (Unmodelled(), Unmodelled(0.0, 0.0123, 0.0)),
}


def smoother_default(imu_grade: str, axis: int) -> Unmodelled:
    """The smoother's default unmodelled walk on `axis` (0 x, 1 y, 2 z) for the IMU grade, used where
    its innovation fit has too few innovations on the axis."""
    horizontal, vertical = SMOOTHER_DEFAULT[imu_grade]
    return vertical if axis == 2 else horizontal


def _default_applies(axis: int, fit: dict | None) -> bool:
    return fit is None or axis not in fit


def _smoother_default(imu_grade: str, axis: int, t: np.ndarray, fix_t: np.ndarray, fix_sigma: np.ndarray,
                      cache: dict) -> np.ndarray | float:
    """The variance of the grade's default walk on `axis`, conditioned on the fixes (0 where the
    grade has none), for an axis the smoother's innovation fit could not fit."""
    q = smoother_default(imu_grade, axis)
    if not (q.position_m_sqrt_s or q.velocity_m_s_sqrt_s or q.acceleration_m_s2_sqrt_s):
        return 0.0
    key = ("default", q, fix_t.tobytes(), fix_sigma.tobytes())
    if key not in cache:
        cache[key] = unmodelled_variance(t, fix_t, fix_sigma, q)
    return cache[key]


def _unit_predicted(fix_t: np.ndarray, term: int) -> np.ndarray:
    """The forward predicted variance at each of the sorted `fix_t` (s) of a unit-density random
    walk of `term` (0 position, 1 velocity, 2 acceleration) measured exactly at the earlier fixes
    (the first fix's: 0, the process starts there)."""
    q = Unmodelled(*[1.0 if j == term else 0.0 for j in range(3)])
    out = np.zeros(len(fix_t))
    P = np.zeros((3, 3))
    Fs, Qs = _transitions(np.diff(fix_t), q)
    for k in range(1, len(fix_t)):
        F = Fs[k - 1]
        P = F @ P @ F.T + Qs[k - 1]
        out[k] = P[0, 0]
        if P[0, 0] > 0:
            h = P[:, 0]
            P = P - np.outer(h, h) / P[0, 0]
    return out


def _fit_k_c(e2: np.ndarray, S: np.ndarray, u: np.ndarray, floor: float) -> tuple[float, float, float]:
    """Maximum likelihood of e² ~ N(0, k·S + c·u) over k ≥ `floor` and c ≥ 0: (k, c, −2 ln L). A
    grid in log k and log c, then refined from its best point."""
    from scipy.optimize import minimize

    def nll(k: float, c: float) -> float:
        v = k * S + c * u
        return float(np.sum(np.log(v) + e2 / v))

    k_alone = max(floor, float(np.mean(e2 / S)))
    best = (k_alone, 0.0, nll(k_alone, 0.0))
    if not (u > 0).any():
        return best
    # c around the size that would explain the innovations alone, k from the floor up
    scale = float(np.median(e2[u > 0] / u[u > 0])) or float(np.median(S[u > 0] / u[u > 0]))
    ks = floor * np.geomspace(1.0, max(2.0, 10.0 * k_alone / floor), 13)
    cs = scale * np.geomspace(1e-4, 1e2, 25)
    vals = np.array([[nll(k, c) for c in cs] for k in ks])
    i, j = np.unravel_index(int(np.argmin(vals)), vals.shape)
    if vals[i, j] < best[2]:
        best = (float(ks[i]), float(cs[j]), float(vals[i, j]))
        r = minimize(lambda x: nll(float(np.exp(x[0])), float(np.exp(x[1]))), [np.log(ks[i]), np.log(cs[j])],
                     method="L-BFGS-B", bounds=[(np.log(floor), np.log(floor) + 30.0), (np.log(cs[0]) - 5, 60.0)])
        k, c = float(np.exp(r.x[0])), float(np.exp(r.x[1]))
        if nll(k, c) < best[2]:
            best = (k, c, nll(k, c))
    return best


def innovation_fit(t: np.ndarray, fixes: Fixes, metadata: dict, default_fix_sigma_m: float) -> dict | None:
    """What the smoother's forward innovations at the fixes say its σ lacks: per axis group
    (`INNOVATION_GROUPS`) the variance factor k ≥ 1 on its filter's σ² and the density² c of one
    unmodelled random walk (the `INNOVATION_TERMS` one of the highest likelihood), from
    e² ~ N(0, k·S + c·u): e the innovation at a fix, S its predicted variance (the forward σ² the
    epoch before, plus the fix's σ²) and u the predicted variance of the unit random walk since the
    fixes before. None without the forward filter's output."""
    fs = metadata.get("forward_position_sigma")
    inn = metadata.get("fix_innovation")
    acc = metadata.get("fix_accepted")
    et = metadata.get("epoch_t")
    if fs is None or inn is None or acc is None or et is None or len(et) < 2 or len(fixes) > MAX_FIT_FIXES:
        return None
    fs, inn, et = np.asarray(fs, float), np.asarray(inn, float), np.asarray(et, float)
    at = fixes.t - float(metadata.get("time_offset_s", 0.0))
    inside = np.asarray(acc, bool) & (at >= t[0]) & (at <= t[-1])
    # the forward σ the epoch before the fix's (its posterior there: the prior at the fix less one epoch)
    j = np.clip(np.searchsorted(et, at, side="right") - 2, 0, len(et) - 1)
    prior = np.column_stack([np.interp(et[j], t, fs[:, a]) for a in range(3)])
    fsig = fix_sigmas(fixes, default_fix_sigma_m)
    nis_pooled = nis_scale(metadata)
    unit_cache: dict[tuple, np.ndarray] = {}
    out = {}
    for group in INNOVATION_GROUPS:
        e2s: list[np.ndarray] = []
        preds: list[np.ndarray] = []
        units: dict[int, list[np.ndarray]] = {tm: [] for tm in INNOVATION_TERMS}
        for a in group:
            ok = inside & np.isfinite(inn[:, a]) & np.isfinite(fixes.position[:, a]) & np.isfinite(prior[:, a])
            idx = np.flatnonzero(ok)
            idx = idx[np.argsort(at[idx])]
            if len(idx) < 2:
                continue
            for tm in INNOVATION_TERMS:  # x and y: usually the same fixes, computed once
                key = (tm, idx.tobytes())
                if key not in unit_cache:
                    unit_cache[key] = _unit_predicted(at[idx], tm)[1:]
                units[tm].append(unit_cache[key])
            e2s.append(inn[idx[1:], a] ** 2)
            preds.append(prior[idx[1:], a] ** 2 + fsig[idx[1:], a] ** 2)
        if not e2s:
            continue
        e2, S = np.concatenate(e2s), np.concatenate(preds)
        good = S > 0
        if int(good.sum()) < MIN_INNOVATIONS * len(e2s):
            continue  # too few to tell: the pooled NIS factor stays
        e2, S = e2[good], S[good]
        # the factor: the axes' own (maximum likelihood), never below the pooled NIS (which weighs the
        # innovations by the whole covariance, the axes' correlation included)
        k_alone = max(nis_pooled, float(np.mean(e2 / S)))
        base = float(np.sum(np.log(k_alone * S) + e2 / (k_alone * S)))
        tm, k, c, m2ll = 0, k_alone, 0.0, base
        for term in INNOVATION_TERMS:
            kt, ct, m = _fit_k_c(e2, S, np.concatenate(units[term])[good], nis_pooled)
            if m < m2ll:
                tm, k, c, m2ll = term, kt, ct, m
        if base - m2ll < GROWTH_LR:  # the growth does not explain the innovations better than the factor
            tm, k, c = 0, k_alone, 0.0
        for a in group:
            out[a] = {"term": tm, "k": k, "c": c, "innovations": len(e2)}
    return out


def nis_scale(metadata: dict) -> float:
    """The smoother's forward NIS per row when above 1 (the variance factor its filter's σ is too
    small by at the fixes), else 1."""
    nis = float(metadata.get("nis_per_row", np.nan))
    return nis if np.isfinite(nis) and nis > 1.0 else 1.0


def account(sol: Solution, recording: Recording, default_fix_sigma_m: float, imu_grade: str | None = None) -> None:
    """Add what the method's model leaves out to `sol.position_sigma` (in place; see the module's
    text); `metadata["uncertainty"]` records the grade, the densities and the misfit factor (the
    smoother's: the NIS factor)."""
    g = imu_grade or grade(recording)
    sig, info = model_sigma(sol.method, g, sol.t, sol.position_sigma, sol.fixes,
                            {**sol.metadata, "fix_residuals": sol.residuals}, default_fix_sigma_m)
    if not info:
        return
    sol.position_sigma[:] = sig
    sol.metadata["uncertainty"] = info
    fit = info.get("innovation_fit")
    if fit:
        sol.notes.append(_innovation_note(fit))
    elif info.get("nis_scale", 1.0) > 1.0:
        sol.notes.append(f"σ scaled by √(NIS per row) = {np.sqrt(info['nis_scale']):.3g}: the forward filter's "
                         "innovations at the fixes were larger than their predicted σ")
    if info.get("default_walk"):
        walks = ", ".join(f"{a} " + ", ".join(f"{v:g} {unit}" for v, (_, unit) in zip(d, TERM_NAMES, strict=True) if v)
                          for a, d in info["default_walk"].items())
        sol.notes.append(f"σ includes the {g} IMU's default unmodelled walk where the fixes' innovations are too few "
                         f"to measure it: {walks} (conditioned on the fixes)")
    dens = (info["position_m_sqrt_s"], info["velocity_m_s_sqrt_s"], info["acceleration_m_s2_sqrt_s"])
    if not any(dens) and not any(info["vertical"]):
        return
    what = f"σ includes what the model leaves out ({g} IMU: random walks of " \
           f"{info['position_m_sqrt_s']:g} m/√s, {info['velocity_m_s_sqrt_s']:g} m/s/√s, " \
           f"{info['acceleration_m_s2_sqrt_s']:g} m/s²/√s in x and y, " \
           f"{', '.join(f'{v:g}' for v in info['vertical'])} in z, conditioned on the fixes)"
    if info["chi2_per_dof_scale"] > 1.0:
        what += f", scaled by √(χ²/dof) = {np.sqrt(info['chi2_per_dof_scale']):.3g}"
    sol.notes.append(what)


TERM_NAMES = (("position", "m/√s"), ("velocity", "m/s/√s"), ("acceleration", "m/s²/√s"))


def _innovation_note(fit: dict) -> str:
    """The smoother's note of what its forward innovations added to σ, per axis group."""
    parts = []
    for group in INNOVATION_GROUPS:
        axes = [a for a in "xyz" if "xyz".index(a) in group and a in fit]
        if not axes:
            continue
        f = fit[axes[0]]
        part = f"{', '.join(axes)}: ×√k = {np.sqrt(f['k']):.3g}"
        if f["c"] > 0:
            name, unit = TERM_NAMES[f["term"]]
            part += f" and a {name} random walk of {np.sqrt(f['c']):.3g} {unit} between the fixes"
        parts.append(part)
    return ("σ fitted to the forward filter's innovations at the fixes (maximum likelihood, the growth where it "
            "explains them better at 5 %): " + "; ".join(parts))


@dataclass(frozen=True)
class Consistency:
    """The χ² test of the residuals at the fixes against their σ: `chi2` over `dof`, its upper tail
    probability `p`, and the worst fix (index, time s, axis, residual m, σ m)."""

    chi2: float
    dof: int
    p: float
    worst: tuple[int, float, str, float, float]

    @property
    def consistent(self) -> bool:
        return self.p >= CONSISTENCY_P

    def warning(self) -> str:
        k, t, axis, r, s = self.worst
        return (f"warning: the residuals at the fixes are inconsistent with their σ (χ² = {self.chi2:.4g} over "
                f"{self.dof} degrees of freedom, p = {self.p:.2g}); worst: fix {k} at t = {t:.6g} s, {axis} residual "
                f"{r:+.4g} m against σ {s:.4g} m ({abs(r) / s:.1f}σ): a fix is wrong, its σ too small, or the "
                "method's model does not hold here")


def fix_consistency(sol: Solution, default_fix_sigma_m: float) -> Consistency | None:
    """The χ² test of `sol.residuals` against the fixes' σ; None without residuals. Degrees of
    freedom: the fit's own where it states them (residuals minus the unknowns the fixes
    determined), else the number of residuals."""
    from scipy.stats import chi2 as chi2_dist

    s = fix_sigmas(sol.fixes, default_fix_sigma_m)
    r = np.asarray(sol.residuals, dtype=float)
    ok = np.isfinite(r) & np.isfinite(s)
    if not ok.any():
        return None
    z = np.where(ok, r / np.where(ok, s, 1.0), 0.0)
    chi2 = float(np.sum(z**2))
    n = int(ok.sum())
    dof = sol.metadata.get("dof")
    dof = int(dof) if isinstance(dof, (int, np.integer)) and 0 < dof <= n else n
    p = float(chi2_dist.sf(chi2, dof))
    k, a = np.unravel_index(int(np.argmax(np.abs(z))), z.shape)
    return Consistency(chi2, dof, p, (int(k), float(sol.fixes.t[k]), "xyz"[a], float(r[k, a]), float(s[k, a])))


def coverage(error: np.ndarray, sigma: np.ndarray) -> dict[str, float | list[float]]:
    """Of the (n, 3) errors (estimate − truth, m) and σ (m): the fraction of finite axis values
    within 1σ, 2σ, 3σ (`within_1`, …), the NEES per axis (`nees`: mean of (e/σ)², 1 when σ is
    right) and the count `n`. NaN where nothing is finite."""
    e = np.asarray(error, dtype=float)
    s = np.asarray(sigma, dtype=float)
    ok = np.isfinite(e) & np.isfinite(s) & (s > 0)
    z = np.abs(np.where(ok, e / np.where(ok, s, 1.0), np.nan))
    n = int(ok.sum())
    out: dict[str, float | list[float]] = {"n": n}
    for k in (1, 2, 3):
        out[f"within_{k}"] = float(np.mean(z[ok] <= k)) if n else float("nan")
    out["nees"] = [float(np.nanmean(z[:, a] ** 2)) if ok[:, a].any() else float("nan") for a in range(z.shape[1])]
    return out
