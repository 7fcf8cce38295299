"""The `smoother` method: an error-state Kalman filter with sensor-error states run forward over
the IMU samples and a Rauch–Tung–Striebel smoother run backward (Rust core,
`navinterp_core::filter`), aided by the fixes and by whatever else the recording says: zero
velocity in the stances of a foot-mounted IMU and at rests (with zero angular rate), the
non-holonomic constraint of a wheeled vehicle, a walker's motion constraint and step speed, fix
velocities. It needs a gyroscope and an
accelerometer — no magnetometer, no parallel board, and one fix is enough (dead reckoning from
it, with a σ that grows honestly).

Frames: body = the IMU's axes; navigation = the fixes' local ENU frame (Earth rate and normal
gravity by latitude when the fixes are geodetic). Units SI throughout.

The steps, in the order `fit` makes them:
1. level from the first half second's specific force; the gyro bias from the first rest if the
   recording starts still;
2. heading: the fixes decide it — twelve heading hypotheses 30° apart are run forward over the
   first fixes and the most likely kept (log-likelihood of the fixes' innovations); where the fixes
   cannot tell them apart the magnetometer (tilt-compensated) decides, else the note says the
   heading is unobservable;
3. the IMU-to-fix clock offset (dense fixes only): the most likely by a golden-section search;
4. vehicles: a first smoothed pass gives the body-frame direction of travel, the second applies
   the non-holonomic constraint along it;
   walkers (`pedestrian_constraint`): likewise the walker's axes, with the speed from the steps
   where the fixes stop;
5. the smoothed pass, whose path, velocity, attitude, biases and σ make the Solution.

Optional error states (`scale_factors`, `temperature_coefficients`, `misalignment`): the
accelerometer and gyro scale factors, the temperature coefficients of their biases fed by the
recording's temperature channel (the thesis's a_T and g_T, estimated online), and the gyro's
misalignment (its six cross-axis terms: a turn read partly as a tilt rate); random constants with a
prior per IMU grade.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np

from ..errors import NavinterpError
from ..model import Fixes, Recording
from ..units import STANDARD_GRAVITY
from .solution import Parameter, Solution

# χ² quantiles (99.99 %) for 1, 2 and 3 rows: innovations beyond them are outliers
GATE_9999 = (15.137, 18.421, 21.108)
# covariance epochs (where constraints apply): every 0.1 s, every 0.05 s for a foot (a 0.3 s stance
# then has 6 zero-velocity updates) and a vehicle (20 non-holonomic updates a second), at most
# 100 000 of them (2.8 h at 0.1 s)
DEFAULT_EPOCH_S = 0.1
STANCE_EPOCH_S = 0.05
MAX_EPOCHS = 100_000
# log-likelihood gain over 0 s that a clock offset must bring to be believed: noisy fixes (2.5 m
# GNSS) gain 10 from a spurious 0.2 s; a real offset under RTK fixes gains thousands
OFFSET_EVIDENCE = 25.0
# white-noise floors (m/s²/√Hz, rad/s/√Hz) of an IMU in a vehicle (see _prepare)
VEHICLE_ACCEL_NOISE = 0.01
VEHICLE_GYRO_NOISE = 0.0015
# accelerometer white noise (m/s²/√Hz) of a foot-mounted IMU at the least (see _prepare)
FOOT_ACCEL_NOISE = 0.15
# position fixes rejected in a row after which the next is applied anyway: a filter that has gone
# astray (a wrong heading hypothesis, a long outage) comes back to the fixes
GATE_RELEASE = 4
# magnetometer="auto": its heading rows are dropped where with them more than this fraction of the
# fixes is gated off and without them fewer (they fought the fixes)
MAGNETIC_FIGHT = 0.2
# temperature_coefficients="auto": on when the temperature channel spans more than this (°C, 1st to
# 99th percentile): over less, a coefficient's effect is below what the fixes tell from the bias
TEMPERATURE_SPAN_C = 2.0
# misalignment="auto": its six constants show only in how the path bends between fixes as the board
# turns; with fixes at fewer times than this (a loop's start and end) they are unobservable freedom,
# which the first pass spends (the thesis-board trolley loop told its speed: its vehicle axes turned
# 83°, 28 m) — not run there
MISALIGNMENT_MIN_FIXES = 3
# misalignment="auto" for these grades: hand-mounted single-axis gyros (thesis), consumer MEMS triads
# (cross-axis sensitivity of 1–2 % in their data sheets); not the factory-aligned industrial grade
MISALIGNMENT_GRADES = ("thesis", "consumer")
# constant_attitude="auto": the board is held (its gyro not integrated) when `stillness.turning` says
# it does not turn (auto's rule for the parallel board) and the gyro's rate about its mean, integrated
# over the recording, stays within this angle (rad) on every axis: no turn and back
CONSTANT_ATTITUDE_SPAN_RAD = 0.1
# gyro bias prior (rad/s) and walk (rad/s/√s) where the attitude is held: the gyro is not integrated,
# so its bias does not enter (tiny, not 0: the covariance must stay positive definite)
HELD_GYRO_BIAS_SIGMA = 1e-6
HELD_GYRO_BIAS_WALK = 1e-9


@dataclass(frozen=True)
class ImuGrade:
    """Noise and prior of an IMU class. Densities one-sided per axis; priors 1σ at turn-on.
    The white-noise densities sit above the data sheets' (×3–10): they also carry what the
    15-state model leaves out (scale factors, misalignment, vibration)."""

    name: str
    accel_noise: float  # m/s²/√Hz
    gyro_noise: float  # rad/s/√Hz
    accel_bias_walk: float  # m/s²/√s
    gyro_bias_walk: float  # rad/s/√s
    accel_bias_sigma: float  # m/s²
    gyro_bias_sigma: float  # rad/s
    # priors of the optional states (scale factors, temperature coefficients of the biases)
    accel_scale_sigma: float = 0.01  # fraction
    gyro_scale_sigma: float = 0.01  # fraction
    accel_temperature_sigma: float = 5e-3  # m/s²/K
    gyro_temperature_sigma: float = 5e-4  # rad/s/K
    gyro_misalignment_sigma: float = 0.01  # rad (cross-axis sensitivity: 0.01 = 1 %)


IMU_GRADES = {g.name: g for g in [
    # phones, wearables, hobby boards (BMI160, MPU-6050: 150–400 µg/√Hz, 0.007–0.01 °/s/√Hz;
    # sensitivity tolerances ±1–3 %, offset drifts ~0.5 mg/K and ~0.03 °/s/K)
    # (cross-axis sensitivity ±1–2 %: a 1 % prior)
    ImuGrade("consumer", 5e-3, 5e-4, 3e-4, 3e-5, 0.15, 0.01, 0.01, 0.01, 5e-3, 5e-4, 0.01),
    # industrial MEMS (ADIS, Xsens, the rtklib drive's IMU: 70 µg/√Hz, 0.0038 °/s/√Hz; factory
    # calibrated: scale within 0.1–0.3 %, temperature-compensated offsets)
    # (and aligned: 0.05–0.1° of cross-axis misalignment)
    ImuGrade("industrial", 2e-3, 2e-4, 1e-4, 1e-5, 0.05, 0.003, 0.002, 0.002, 1e-3, 5e-5, 2e-3),
    # the thesis's 2006 board: 10-bit ADC, analogue gyros with drifting offsets; ADXL320 and
    # ceramic rate gyros of percent-level sensitivity error (the simulated board draws 0.5–2 %),
    # and offset drifts the reader's linear compensation (the thesis's a_T, g_T) leaves a part of;
    # three single-axis gyros mounted by hand: their axes 0.5–1° off the accelerometer's (σ 1°)
    ImuGrade("thesis", 0.03, 3e-3, 2e-3, 2e-4, 0.3, 0.03, 0.03, 0.03, 0.02, 3e-3, 0.0175),
]}


# A stated speed is a typical pace, not a measurement: a trolley pushed "at about 1 m/s" or a walker's
# 1.2 m/s varies by a quarter along the way (and the stated value itself is a guess of that order).
SPEED_SIGMA_FRACTION = 0.25


@dataclass(frozen=True)
class SmootherOptions:
    """Options of the `smoother` method (SI units; σ are one standard deviation)."""

    imu_grade: str = "auto"  # a name in IMU_GRADES; auto: thesis for the thesis board, else consumer
    accel_noise: float | None = None  # m/s²/√Hz, instead of the grade's
    gyro_noise: float | None = None  # rad/s/√Hz, instead of the grade's
    fix_sigma_m: float = 0.05  # for fixes that state none
    fix_sigma_floor_m: float = 0.01  # no fix is trusted below this (antenna phase centre, sync)
    zero_velocity: str = "auto"  # auto | stance | rest | off
    zero_velocity_sigma_m_s: float = 0.02  # per epoch's row; with zero_velocity_time_s, that of a rest's
    zero_velocity_time_s: float | None = None  # velocity (micro-motion, white) averaged over this long:
    # a row every epoch dt then gets σ·√(this/dt), the same information per second at any epoch rate
    # (None: one σ per row, so 0.05 s epochs weigh the rests twice as much as 0.1 s ones)
    zero_rate_sigma_rad_s: float = 0.002  # at rests
    vehicle: str = "auto"  # auto | on | off: non-holonomic constraint
    nonholonomic_sigma_m_s: float = 0.1
    pedestrian: str = "auto"  # auto | on | off: a walker's device moves along the direction of travel
    pedestrian_sigma_m_s: float = 0.5  # its velocity across that direction (m/s)
    pedestrian_vertical_sigma_m_s: float = 0.1  # its velocity normal to the ground (m/s)
    pedestrian_correlation_s: float = 1.5  # how long those velocities stay alike (s): σ per update ×√(this/epoch)
    step_speed: bool = True  # with the pedestrian constraint: the speed from the steps where the fixes stop
    step_speed_sigma: float = 0.2  # its σ, a fraction of the speed (floor STEP_SPEED_FLOOR_M_S)
    time_offset_s: float | str = "auto"  # auto: estimated when the fixes are dense (≥ 1 Hz), else 0
    time_offset_state: bool | str = False  # the clock offset as an error state of the final pass (1 state:
    # refines time_offset_s, given or searched, and gives its σ); auto: where the fixes are dense (see
    # _time_offset_state)
    time_offset_sigma_s: float = 0.1  # the state's prior σ (s) about time_offset_s
    time_offset_walk_s: float = 0.0  # its random walk (s/√s; 0: a random constant)
    heading_deg: float | None = None  # initial heading (° counter-clockwise from east, ENU), if known
    declination_deg: float = 0.0  # for a magnetometer heading
    magnetometer: str = "auto"  # auto | on | off: heading updates from a calibrated magnetometer (µT)
    magnetic_heading_sigma_deg: float = 1.3  # the heading error of an undisturbed field, which lasts
    magnetic_correlation_s: float = 1.0  # about this long (s): a row every epoch dt gets σ·√(max(1, this/dt))
    lever_arm_m: tuple[float, float, float] = (0.0, 0.0, 0.0)  # fix antenna from the IMU, body frame
    level_sigma_m_s: float = 0.3  # vertical velocity 0 ± this where no fix has a height (0: not applied)
    epoch_interval_s: float | None = None  # covariance epochs at least this often; None: 0.1 s (0.05 s
    # with stances), longer for recordings over 2.8 h so that at most MAX_EPOCHS are stored (~2 kB each)
    gate: bool | str = "auto"  # reject innovations beyond the 99.99 % χ² bound; auto: where the fixes are
    # dense (≥ 20 at ≥ 1 Hz: an outlier among them can be told), and always for the constraints
    smooth: bool = True  # False: the forward filter alone (real time)
    scale_factors: bool | str = "auto"  # accelerometer and gyro scale factors (6 states); auto: on for
    # the thesis grade (percent-level errors, tens of cm over a walk), off for MEMS grades
    temperature_coefficients: bool | str = "auto"  # temperature coefficients of the biases (6 states),
    # fed by the temperature channel; auto: on when it spans more than TEMPERATURE_SPAN_C
    misalignment: bool | str = "auto"  # the gyro's misalignment (6 states: the part of the rate about
    # each axis the other two read); auto: for the thesis and consumer grades, not for a vehicle nor
    # with fixes at fewer than MISALIGNMENT_MIN_FIXES times
    constant_attitude: bool | str = "auto"  # the board does not turn (a parallel board, a level trolley on
    # a line): its attitude is held, a random walk of attitude_wobble, instead of integrating the gyro;
    # auto: where the gyro shows no turning (see CONSTANT_ATTITUDE_SPAN_RAD)
    attitude_wobble: float = 1e-4  # rad/√s: how much a board that does not turn still tilts and turns
    speed_m_s: float | None = None  # the user's statement: it moves at about this speed along its forward
    # axis (the vehicle's, else the body's x) between its start and end rests; a pseudo-measurement
    speed_sigma_m_s: float | None = None  # its σ; None: SPEED_SIGMA_FRACTION of the speed
    bias_model: str = "random-walk"  # random-walk | gauss-markov: the accelerometer and gyro biases'
    # process. gauss-markov: first-order, correlation times below, the grade's bias σ their steady
    # state (driving density σ·√(2/τ) instead of the grade's walk); a held attitude's gyro stays a walk
    accel_bias_time_s: float = 300.0  # s, the accelerometer bias's correlation time (gauss-markov)
    gyro_bias_time_s: float = 300.0  # s, the gyro bias's correlation time (gauss-markov)


def epoch_row_scale(time_s: float, epoch_s: float, *, white: bool) -> float:
    """The factor on the σ of a pseudo-measurement that enters once per covariance epoch (every
    `epoch_s` s), so that its information per second is that of its σ stated for `time_s` s,
    whatever the epoch rate. `white`: the error is white (a rest's micro-motion), its σ that of the
    mean over `time_s`: rows every dt carry σ²·time_s/dt each. Otherwise the error is correlated
    over `time_s` (a magnetic disturbance): rows closer than that are not independent, the
    time_s/dt of them together carry one σ; rows further apart each carry their σ."""
    ratio = time_s / epoch_s
    return float(np.sqrt(ratio if white else max(1.0, ratio)))


def _search_end(t: np.ndarray, fixes: Fixes, seconds: float = 120.0) -> int | None:
    """Where the searches for constants (clock offset, vehicle axes) may stop: `seconds` after the
    fixes first show motion (a fix 20 m from the first), or None (the whole recording). Their
    likelihood needs motion, not the whole of a long recording."""
    ok = np.isfinite(fixes.position[:, :2]).all(axis=1) & (fixes.t >= t[0]) & (fixes.t <= t[-1])
    ft, fp = fixes.t[ok], fixes.position[ok, :2]
    if len(ft) == 0:
        return None
    far = np.flatnonzero(np.linalg.norm(fp - fp[0], axis=1) > 20.0)
    if not far.size or ft[far[0]] + seconds >= t[-1]:
        return None
    return int(np.searchsorted(t, ft[far[0]] + seconds, side="right"))


def _earth_model(fixes: Fixes, notes: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """Gravity and the Earth's rotation in ENU: normal gravity and Ω at the geodetic origin's
    latitude and height, or standard gravity and none in a frame without one."""
    origin = fixes.geodetic_origin
    if origin is None:
        return np.array([0.0, 0.0, -STANDARD_GRAVITY]), np.zeros(3)
    from .earth_model import earth_rate_enu, normal_gravity

    lat = float(np.radians(origin.lat0))
    g = normal_gravity(lat, origin.h0)
    notes.append(f"normal gravity {g:.5f} m/s² and Earth rate at latitude {np.degrees(lat):.4f}°")
    return np.array([0.0, 0.0, -g]), earth_rate_enu(lat)


def _dense(fixes: Fixes, t: np.ndarray) -> bool:
    """At least 20 fixes inside the recording, at a median spacing of 1 s or less (GNSS)."""
    inside = fixes.t[(fixes.t >= t[0]) & (fixes.t <= t[-1])]
    return len(inside) >= 20 and float(np.median(np.diff(inside))) <= 1.0


def _fix_speeds(fixes: Fixes) -> np.ndarray:
    """Horizontal speed (m/s) between consecutive fixes with x and y."""
    ok = np.isfinite(fixes.position[:, :2]).all(axis=1)
    p, t = fixes.position[ok, :2], fixes.t[ok]
    if len(t) < 2:
        return np.zeros(0)
    return np.linalg.norm(np.diff(p, axis=0), axis=1) / np.diff(t)


def _vehicle_like(recording: Recording, fixes: Fixes) -> bool:
    """The fixes show a vehicle's speeds (median between consecutive fixes above 2 m/s, or the
    fastest above 5 m/s) and the accelerometer shows no steps."""
    from .stillness import walking

    fs = _fix_speeds(fixes)
    return bool(fs.size and (np.median(fs) > 2.0 or fs.max() > 5.0) and not walking(recording))


def _grade(recording: Recording, name: str) -> ImuGrade:
    if name == "auto":
        fmt = str(recording.metadata.get("format", ""))
        name = "thesis" if "board" in fmt else "consumer"
    if name not in IMU_GRADES:
        raise NavinterpError(f"smoother: unknown imu_grade {name!r}; grades are auto, {', '.join(IMU_GRADES)}")
    return IMU_GRADES[name]


@dataclass
class _Prepared:
    """What every pass shares."""

    t: np.ndarray
    gyro: np.ndarray
    accel: np.ndarray
    fix_t: np.ndarray
    fix_position: np.ndarray
    fix_sigma: np.ndarray
    vel_t: np.ndarray
    velocity: np.ndarray
    velocity_sigma: np.ndarray
    gravity: np.ndarray
    earth_rate: np.ndarray
    grade: ImuGrade
    zero_velocity: np.ndarray | None
    at_rest: np.ndarray | None
    notes: list[str]
    gate: bool = True
    epoch_interval: float = 0.1
    constraint_epoch: float = 0.05  # the epoch interval when the non-holonomic constraint applies
    scale_factors: bool = False
    dtemp: np.ndarray | None = None  # T − T_ref per sample (K) where the temperature coefficients run
    constant_attitude: bool = False  # the attitude is held (the gyro not integrated)
    speed: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None  # stated speed, its σ, where (per sample)
    misalignment: bool = False  # the gyro misalignment's 6 states run

    @property
    def body_axes(self) -> np.ndarray:
        """Forward, lateral, vertical in the body frame without a vehicle's: the body's x levelled by
        the first half second's specific force (the stated speed's forward axis)."""
        up = self.accel[self.t <= self.t[0] + 0.5].mean(axis=0)
        up /= np.linalg.norm(up)
        fwd = np.array([1.0, 0.0, 0.0]) - up * up[0]
        fwd /= np.linalg.norm(fwd)
        return np.array([fwd, np.cross(up, fwd), up])


def _rotation_zyx(yaw: float, pitch: float, roll: float) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    return Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_quat(scalar_first=True)


def _level(accel: np.ndarray) -> tuple[float, float]:
    """Roll and pitch (rad) from a mean specific force (body)."""
    f = accel / np.linalg.norm(accel)
    roll = float(np.arctan2(f[1], f[2]))
    pitch = float(np.arctan2(-f[0], np.hypot(f[1], f[2])))
    return roll, pitch


def _gated_fraction(out: dict) -> float:
    """The fraction of the fixes inside the recording that the gate rejected in the pass `out`."""
    rep = out["fixes"]
    used = (rep["sample"] >= 0) & (rep["rows"] > 0)
    return float(np.mean(~rep["accepted"][used])) if used.any() else 0.0


class NavigationSmoother:
    """The `smoother` method: the Rust error-state Kalman filter (15 states: position m, velocity
    m/s, attitude rad, accelerometer bias m/s², gyro bias rad/s; ENU, or the fixes' local frame)
    forward and the Rauch–Tung–Striebel smoother backward, with the initial heading, the IMU-to-fix
    clock offset, the vehicle axes and the magnetometer's use decided from the recording and the
    fixes as `options` allow (`docs/navigation_filter.md`)."""

    def __init__(self, options: SmootherOptions):
        self.o = options

    # -- preparation -----------------------------------------------------------------------
    def _prepare(self, recording: Recording, fixes: Fixes) -> _Prepared:
        missing = [c for c in ("gyroscope", "accelerometer") if c not in recording]
        if missing:
            raise NavinterpError(f"smoother needs a gyroscope and an accelerometer; the recording has no "
                                 f"{' and no '.join(missing)} channel")
        if len(recording) < 2:
            raise NavinterpError(f"smoother needs at least 2 samples, the recording has {len(recording)}")
        o = self.o
        if not (np.isfinite(o.fix_sigma_m) and o.fix_sigma_m > 0):
            raise NavinterpError(f"smoother: fix_sigma_m must be finite and > 0, got {o.fix_sigma_m}")
        zt = o.zero_velocity_time_s
        if zt is not None and not (np.isfinite(zt) and zt > 0):
            raise NavinterpError(f"smoother: zero_velocity_time_s must be finite and > 0, got {zt}")
        notes: list[str] = []
        t = recording.t
        gyro = np.ascontiguousarray(recording["gyroscope"].data, dtype=np.float64)
        accel = np.ascontiguousarray(recording["accelerometer"].data, dtype=np.float64)
        for name, x in (("gyroscope", gyro), ("accelerometer", accel)):
            bad = np.flatnonzero(~np.isfinite(x).all(axis=1))
            if bad.size:
                raise NavinterpError(f"smoother: the {name} is not finite at sample {bad[0]} (t = {t[bad[0]]:.6g} s; "
                                     f"{bad.size} samples in all)")
        known = np.isfinite(fixes.position).any(axis=1)
        if not known.any():
            raise NavinterpError("smoother needs at least 1 fix with a position; none has one")
        sigma = np.maximum(np.where(np.isfinite(fixes.sigma), fixes.sigma, o.fix_sigma_m), o.fix_sigma_floor_m)
        vel_t, vel, vel_s = self._velocity_fixes(fixes, t, notes)
        gravity, earth = _earth_model(fixes, notes)
        zv, zero_velocity, at_rest = self._zero_velocity(recording, fixes, notes)
        if at_rest is not None:
            # zero angular rate only where the board does not turn (a walker turning on the spot has
            # zero velocity, not zero rate)
            at_rest = at_rest & (np.linalg.norm(gyro - np.median(gyro, axis=0), axis=1) < 0.05)
        gate = _dense(fixes, t) if o.gate == "auto" else bool(o.gate)
        grade = self._noise(recording, fixes, zv)
        scale_factors, dtemp = self._optional_states(recording, grade, notes)
        held = self._constant_attitude(recording, gyro, notes)
        vehicle = zv != "stance" and (o.vehicle == "on" or (o.vehicle == "auto" and _vehicle_like(recording, fixes)))
        misalignment = self._misalignment(grade, held, vehicle, fixes, t, notes)
        if held:
            # the attitude a random walk of the board's wobble; the gyro (not integrated) has no bias
            # to find, so no zero-rate rows either
            grade = replace(grade, gyro_noise=float(o.attitude_wobble), gyro_bias_walk=HELD_GYRO_BIAS_WALK)
            at_rest = None
            if o.zero_velocity == "auto":
                zero_velocity = self._held_rests(recording, zero_velocity, notes)
        return _Prepared(t, gyro, accel, fixes.t.copy(), np.ascontiguousarray(fixes.position),
                         np.ascontiguousarray(sigma), vel_t, np.ascontiguousarray(vel),
                         np.ascontiguousarray(vel_s), gravity, earth, grade,
                         zero_velocity, at_rest, notes, gate, self._epoch_interval(t, zv == "stance"),
                         self._epoch_interval(t, True), scale_factors, dtemp, held, misalignment=misalignment)

    @staticmethod
    def _end_rests(recording: Recording) -> tuple[np.ndarray, list[str]]:
        """The first and the last second where they look static (`fix_checks.detect_rest`, what
        parallel-double assumes): a mask per sample and which ends ("start", "end")."""
        from .fix_checks import detect_rest

        t = recording.t
        ends = np.zeros(len(t), dtype=bool)
        found = []
        for at, part in (("start", t <= t[0] + 1.0), ("end", t >= t[-1] - 1.0)):
            if detect_rest(recording, at=at):
                ends |= part
                found.append(at)
        return ends, found

    @classmethod
    def _held_rests(cls, recording: Recording, zero_velocity: np.ndarray | None, notes: list[str]) -> np.ndarray | None:
        """The parallel board's rests: zero velocity over the first and the last second where they
        look static, the board's start and end velocity being otherwise free (σ 10 m/s) and, on a
        line, not told apart from a heading error and a bias by the fixes."""
        ends, found = cls._end_rests(recording)
        if not found:
            return zero_velocity
        notes.append(f"zero velocity over the first and last second where static ({' and '.join(found)}), as the "
                     "parallel board's model assumes")
        return ends if zero_velocity is None else zero_velocity | ends

    def _stated_speed(self, recording: Recording, prep: _Prepared, notes: list[str]):
        """The user's speed as per-sample pseudo-measurements (speed, σ; NaN where none): between the
        start and end rests (the first and last second where static, which get zero velocity), and
        the mask where it applies. None without a stated speed."""
        o = self.o
        if o.speed_m_s is None:
            return None
        v = float(o.speed_m_s)
        sigma = SPEED_SIGMA_FRACTION * v if o.speed_sigma_m_s is None else float(o.speed_sigma_m_s)
        if not (np.isfinite(v) and v > 0):
            raise NavinterpError(f"smoother: speed_m_s must be finite and > 0, got {o.speed_m_s}")
        if not (np.isfinite(sigma) and sigma > 0):
            raise NavinterpError(f"smoother: speed_sigma_m_s must be finite and > 0, got {o.speed_sigma_m_s}")
        ends, found = self._end_rests(recording)
        if found and not prep.constant_attitude:  # held boards got these rests already
            prep.zero_velocity = ends if prep.zero_velocity is None else prep.zero_velocity | ends
        moving = ~ends if prep.zero_velocity is None else ~(ends | prep.zero_velocity)
        speed = np.where(moving, v, np.nan)
        notes.append(f"stated speed {v:g} ± {sigma:g} m/s along the forward axis on {np.mean(moving):.0%} of the "
                     f"samples" + (f"; zero velocity at the {' and '.join(found)} rest" if found else ""))
        return np.ascontiguousarray(speed), np.full(len(speed), sigma), moving

    def _constant_attitude(self, recording: Recording, gyro: np.ndarray, notes: list[str]) -> bool:
        """Whether the board's attitude is held: it does not turn, so its attitude is better known
        from that than from integrating its gyro, whose noise (the 2006 board's: 0.05 °/s/√Hz and
        1 °/s ADC steps) tilts the integrated attitude and leaks gravity into the horizontal (tens
        of metres over the trolley's 40 s)."""
        from .stillness import turning

        o = self.o
        want = o.constant_attitude
        if not (isinstance(want, bool) or want == "auto"):
            raise NavinterpError(f"smoother: constant_attitude must be True, False or 'auto', got {want!r}")
        if not (np.isfinite(o.attitude_wobble) and o.attitude_wobble > 0):
            raise NavinterpError(f"smoother: attitude_wobble must be finite and > 0, got {o.attitude_wobble}")
        if want is False:
            return False
        t = recording.t
        dt = np.diff(t, prepend=t[0])
        # the angle the rate about its mean turns through: a turn and back shows, a bias does not
        span = float(np.max(np.abs(np.cumsum((gyro - gyro.mean(axis=0)) * dt[:, None], axis=0))))
        if want == "auto" and (turning(recording) or span > CONSTANT_ATTITUDE_SPAN_RAD):
            return False
        notes.append(f"constant attitude: the gyro shows no turning (its rate about its mean turns through at most "
                     f"{np.degrees(span):.1f}°), so the attitude is held (a random walk of "
                     f"{o.attitude_wobble:g} rad/√s) rather than integrated from the gyro; constant_attitude=False "
                     "integrates it")
        return True

    def _misalignment(self, grade: ImuGrade, held: bool, vehicle: bool, fixes: Fixes, t: np.ndarray,
                      notes: list[str]) -> bool:
        """Whether the gyro misalignment's states run: as asked; auto for the thesis and consumer
        grades (not the factory-aligned industrial one) where fixes at MISALIGNMENT_MIN_FIXES or more
        times inside the recording can show it and the recording is not a vehicle's; never where the
        attitude is held (the gyro is not integrated)."""
        value = self.o.misalignment
        if not (isinstance(value, bool) or value == "auto"):
            raise NavinterpError(f"smoother: misalignment must be True, False or 'auto', got {value!r}")
        on = grade.name in MISALIGNMENT_GRADES if value == "auto" else value
        if not on or held:
            return False
        if value == "auto" and vehicle:
            # the non-holonomic rows hold a vehicle's tilt and heading to its direction of travel at
            # every epoch; the six constants then add freedom to the clock-offset and axes searches
            # (drive_0708 with them: 30 s windows 0.57 -> 0.69 m median, 60 s p90 2.66 -> 3.64 m)
            notes.append("gyro misalignment not estimated: a vehicle (misalignment=True runs it anyway)")
            return False
        if value == "auto":
            known = np.isfinite(fixes.position).any(axis=1) & (fixes.t >= t[0]) & (fixes.t <= t[-1])
            times = np.unique(fixes.t[known]).size
            if times < MISALIGNMENT_MIN_FIXES:
                notes.append(f"gyro misalignment not estimated: fixes at {times} times "
                             "cannot show it (misalignment=True runs it anyway)")
                return False
        notes.append(f"gyro misalignment estimated (prior σ {np.degrees(grade.gyro_misalignment_sigma):.2g}° per "
                     f"cross-axis term; {grade.name} grade)")
        return True

    def _optional_states(self, recording: Recording, grade: ImuGrade, notes: list[str]):
        """Whether the scale factors run, and the temperature from its reference per sample (K)
        where the temperature coefficients run (None: they do not)."""
        o = self.o
        for name in ("scale_factors", "temperature_coefficients"):
            value = getattr(o, name)
            if not (isinstance(value, bool) or value == "auto"):
                raise NavinterpError(f"smoother: {name} must be True, False or 'auto', got {value!r}")
        scale = grade.name == "thesis" if o.scale_factors == "auto" else bool(o.scale_factors)
        if scale:
            notes.append(f"scale factors estimated (accelerometer prior σ {grade.accel_scale_sigma:.1%}, gyro "
                         f"{grade.gyro_scale_sigma:.1%}; {grade.name} grade)")
        dtemp = None
        want = o.temperature_coefficients
        if want is not False:
            if "temperature" not in recording:
                if want is True:
                    raise NavinterpError("smoother: temperature_coefficients=True but the recording has no "
                                         "temperature channel")
                return scale, None
            ch = recording["temperature"]
            temp = np.asarray(ch.data, dtype=np.float64).reshape(len(recording.t), -1)[:, 0]
            if ch.unit not in ("degC", "K"):
                raise NavinterpError(f"smoother: the temperature channel is in {ch.unit!r}; degC or K needed")
            ok = np.isfinite(temp)
            if not ok.any():
                raise NavinterpError("smoother: the temperature channel has no finite sample")
            # gaps in the channel: held from the last sample (or the first) before them
            if not ok.all():
                idx = np.maximum.accumulate(np.where(ok, np.arange(len(temp)), -1))
                idx[idx < 0] = np.flatnonzero(ok)[0]
                temp = temp[idx]
                notes.append(f"temperature: {np.sum(~ok)} samples without a value held from the last before")
            span = float(np.percentile(temp, 99) - np.percentile(temp, 1))
            if want is True or span > TEMPERATURE_SPAN_C:
                t = recording.t
                ref = float(np.mean(temp[t <= t[0] + 0.5]))
                dtemp = np.ascontiguousarray(temp - ref)
                notes.append(f"temperature coefficients of the biases estimated: the temperature spans {span:.1f} °C "
                             f"about {ref:.2f} {'°C' if ch.unit == 'degC' else 'K'} at the start (prior σ "
                             f"{grade.accel_temperature_sigma:g} m/s²/K, {grade.gyro_temperature_sigma:g} rad/s/K)")
        return scale, dtemp

    def _velocity_fixes(self, fixes: Fixes, t: np.ndarray, notes: list[str]):
        """The fixes' velocities (m/s, σ 0.05 m/s where none is stated) and, where no fix has a
        height, the level path's vertical velocity 0 ± level_sigma_m_s twice a second."""
        o = self.o
        if fixes.velocity is not None:
            vk = np.isfinite(fixes.velocity).any(axis=1)
            vs = fixes.velocity_sigma if fixes.velocity_sigma is not None else np.full((len(fixes), 3), np.nan)
            vs = np.where(np.isfinite(vs) & (vs > 0), vs, 0.05)
            vel_t, vel, vel_s = fixes.t[vk], fixes.velocity[vk], vs[vk]
        else:
            vel_t, vel, vel_s = np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3))
        if not np.isfinite(fixes.position[:, 2]).any() and o.level_sigma_m_s > 0:
            # no fix has a height: the vertical channel of an INS is unstable (its error doubles every
            # few minutes) and an accelerometer z bias would wander to fit it; a level walk or drive
            # holds its height
            lt = np.arange(t[0], t[-1], 0.5)
            lv = np.column_stack([np.full((len(lt), 2), np.nan), np.zeros(len(lt))])
            ls = np.full((len(lt), 3), o.level_sigma_m_s)
            order = np.argsort(np.concatenate([vel_t, lt]), kind="stable")
            vel_t = np.concatenate([vel_t, lt])[order]
            vel = np.concatenate([vel, lv])[order]
            vel_s = np.concatenate([vel_s, ls])[order]
            notes.append(f"no fix has a height: vertical velocity held at 0 ± {o.level_sigma_m_s:g} m/s (a level "
                         "path; level_sigma_m_s=0 frees it)")
        return vel_t, vel, vel_s

    def _zero_velocity(self, recording: Recording, fixes: Fixes, notes: list[str]):
        """The zero-velocity mode (stance, rest, off) and the per-sample masks of zero velocity and
        of rest (zero angular rate), None where not applied."""
        from .stance import foot_mounted, stance_mask
        from .stillness import still_mask, walking

        zv = self.o.zero_velocity
        if zv not in ("auto", "stance", "rest", "off"):
            raise NavinterpError(f"smoother: zero_velocity must be auto, stance, rest or off, got {zv!r}")
        confirm = zv == "auto"
        if zv == "auto":
            zv = "stance" if foot_mounted(recording) else "rest"
        zero_velocity = at_rest = None
        if zv == "stance":
            zero_velocity = stance_mask(recording)
            at_rest = still_mask(recording) & zero_velocity
            notes.append(f"zero velocity in the stances of a foot-mounted IMU (SHOE detector): "
                         f"{np.mean(zero_velocity):.0%} of the samples")
        elif zv == "rest":
            rests, how = still_mask(recording), "as detected, zero_velocity='rest'"
            walker = confirm and walking(recording)
            if walker:
                # a walker's steps always show in the accelerometer: steady, it is standing, also
                # while turning round on the spot (the board rotates; the stairs' landings)
                rests = still_mask(recording, gyro_std_rad_s=None)
            if confirm:
                rests, how = self._rests_the_fixes_allow(recording.t, rests, fixes, walker)
            zero_velocity = rests
            # zero angular rate too, but not for a sensor held in the hand: a person standing still
            # does not move it, but turns it a little
            at_rest = None if walker else rests
            if rests.any():
                what = "zero velocity" if walker else "zero velocity and zero angular rate"
                notes.append(f"{what} at rests ({how}): {np.sum(rests) / len(recording.t):.0%} of the samples")
        return zv, zero_velocity, at_rest

    def _noise(self, recording: Recording, fixes: Fixes, zv: str) -> ImuGrade:
        """The IMU grade's noise and priors, with the floors of a foot or a vehicle and the user's
        overrides."""
        o = self.o
        grade = _grade(recording, o.imu_grade)
        if zv == "stance" and o.accel_noise is None:
            # a foot's heel strikes (3–10 g in a few ms) and its rocking on the ground: accelerations
            # the 15-state model does not carry, felt as white noise at this level (the gaitmap walks:
            # with the grade's 5e-3 the stances' zero-velocity NIS is 30 per row, with 0.1–0.2 about 1)
            grade = replace(grade, accel_noise=max(grade.accel_noise, FOOT_ACCEL_NOISE))
        if zv != "stance" and o.vehicle != "off" and _vehicle_like(recording, fixes):
            # a vehicle's engine and road shake the IMU: on the rtklib drive the grade's densities
            # left the smoothed σ at a third of the outage errors (NEES 6–11, 70–83 % within 3σ);
            # these floors bring 86–98 % within 3σ (NEES 1.2–3.9) and the errors down a little
            floors = {"accel_noise": VEHICLE_ACCEL_NOISE, "gyro_noise": VEHICLE_GYRO_NOISE}
            raised: dict[str, Any] = {k: max(getattr(grade, k), v) for k, v in floors.items()
                                      if getattr(o, k) is None}
            grade = replace(grade, **raised)
        for name in ("accel_noise", "gyro_noise"):
            value = getattr(o, name)
            if value is not None:
                if not (np.isfinite(value) and value > 0):
                    raise NavinterpError(f"smoother: {name} must be finite and > 0, got {value}")
                override: dict[str, Any] = {name: float(value)}
                grade = replace(grade, **override)
        if o.bias_model not in ("random-walk", "gauss-markov"):
            raise NavinterpError(f"smoother: bias_model must be random-walk or gauss-markov, got {o.bias_model!r}")
        if o.bias_model == "gauss-markov":
            for name in ("accel_bias_time_s", "gyro_bias_time_s"):
                value = getattr(o, name)
                if not (np.isfinite(value) and value > 0):
                    raise NavinterpError(f"smoother: {name} must be finite and > 0, got {value}")
            # the steady state of a first-order Gauss–Markov process driven by q: σ² = q²·τ/2
            grade = replace(grade, accel_bias_walk=grade.accel_bias_sigma * np.sqrt(2.0 / o.accel_bias_time_s),
                            gyro_bias_walk=grade.gyro_bias_sigma * np.sqrt(2.0 / o.gyro_bias_time_s))
        return grade

    def _epoch_interval(self, t: np.ndarray, stances: bool) -> float:
        o = self.o
        if o.epoch_interval_s is not None:
            if not (np.isfinite(o.epoch_interval_s) and o.epoch_interval_s > 0):
                raise NavinterpError(f"smoother: epoch_interval_s must be finite and > 0, got {o.epoch_interval_s}")
            return float(o.epoch_interval_s)
        return max(STANCE_EPOCH_S if stances else DEFAULT_EPOCH_S, float(t[-1] - t[0]) / MAX_EPOCHS)

    @staticmethod
    def _rests_the_fixes_allow(t: np.ndarray, still: np.ndarray, fixes: Fixes, walker: bool) -> tuple[np.ndarray, str]:
        """A steady IMU is not always at rest: a car rolling smoothly looks still to the sensors.
        So a sensor-detected rest counts only where something confirms it:
        - dense fixes (median spacing ≤ 1 s): the two fixes around it, less than 2 s apart, agree
          (less than 0.3 m/s between them) — never inside a gap of the fixes;
        - a walker (steps in the accelerometer, `stillness.walking`): a steady sensor in the hand
          is a person standing, unless two fixes less than 2 s apart show motion;
        - otherwise none (a vehicle accelerating smoothly looks as still as one parked): ask for
          them with zero_velocity="rest"."""
        if not still.any():
            return still, ""
        if len(fixes) >= 2:
            p = fixes.position[:, :2]
            dt = np.diff(fixes.t)
            ok = np.isfinite(p).all(axis=1)
            speed = np.linalg.norm(np.diff(p, axis=0), axis=1) / dt
            close = (dt < 2.0) & ok[1:] & ok[:-1]
            i = np.searchsorted(fixes.t, t, side="right") - 1  # the fix pair (i, i + 1) around each sample
            inside = (i >= 0) & (i < len(fixes) - 1)
            pair = np.clip(i, 0, len(dt) - 1)
            if np.median(dt) <= 1.0:
                rests = still & inside & close[pair] & (speed[pair] < 0.3)
                if not walker:
                    return rests, "confirmed by the dense fixes"
                # a walker between fixes of metres (GNSS without RTK: the speed between two of them
                # is uncertain by more than 0.1 m/s, they cannot confirm 0.3 m/s): standing counts
                # unless they show motion beyond their noise
                sh = np.nanmax(np.where(np.isfinite(fixes.sigma[:, :2]), fixes.sigma[:, :2], 0.0), axis=1)
                noise = np.hypot(sh[1:], sh[:-1]) / dt
                moving = close & (speed > 0.5 + 3.0 * noise)
                vague = still & inside & (noise[pair] > 0.1) & ~moving[pair]
                if vague.any():
                    return rests | vague, "a walker standing where the fixes cannot tell, else confirmed by them"
                return rests, "confirmed by the dense fixes"
            if walker:
                return still & ~(inside & close[pair] & (speed[pair] > 0.5)), "a walker standing"
        elif walker:
            return still, "a walker standing"
        return np.zeros_like(still), ""

    # -- one pass ----------------------------------------------------------------------------
    def _initial(self, prep: _Prepared, yaw: float, fixes: Fixes):
        t = prep.t
        head = t <= t[0] + 0.5
        roll, pitch = _level(prep.accel[head].mean(axis=0))
        q0 = _rotation_zyx(yaw, pitch, roll)
        g = prep.grade
        gyro_bias = np.zeros(3)
        start_rest = prep.at_rest is not None and bool(prep.at_rest[: max(2, int(head.sum()))].all())
        if start_rest:
            gyro_bias = prep.gyro[head].mean(axis=0)
        gyro_sigma = g.gyro_bias_sigma * (0.1 if start_rest else 1.0)
        if prep.constant_attitude:
            gyro_sigma = HELD_GYRO_BIAS_SIGMA
        known = np.flatnonzero(np.isfinite(fixes.position).any(axis=1))
        first = known[0]
        p0 = np.where(np.isfinite(fixes.position[first]), fixes.position[first], 0.0)
        gap = max(0.0, float(fixes.t[first] - t[0]))
        sp = np.where(np.isfinite(fixes.position[first]), np.maximum(prep.fix_sigma[first], 0.01) + 30.0 * gap, 1e3)
        sv = 0.05 if start_rest else 10.0
        sigma0 = np.concatenate([sp, [sv] * 3, [0.03, 0.03, np.pi], [g.accel_bias_sigma] * 3,
                                 [gyro_sigma] * 3])
        if prep.scale_factors:
            sigma0 = np.concatenate([sigma0, [g.accel_scale_sigma] * 3, [g.gyro_scale_sigma] * 3])
        if prep.dtemp is not None:
            sigma0 = np.concatenate([sigma0, [g.accel_temperature_sigma] * 3, [g.gyro_temperature_sigma] * 3])
        if prep.misalignment:
            sigma0 = np.concatenate([sigma0, [g.gyro_misalignment_sigma] * 6])
        return q0, p0, gyro_bias, sigma0

    def _run(self, prep: _Prepared, fixes: Fixes, yaw: float, yaw_sigma: float, time_offset: float, *,
             smooth: bool, forward: bool = False, nonholonomic: np.ndarray | None = None,
             vehicle_axes: np.ndarray | None = None, end: int | None = None, gate: bool | None = None,
             magnetic: tuple[np.ndarray, np.ndarray, float] | None = None,
             nonholonomic_sigma: float | None = None,
             body_speed: tuple[np.ndarray, np.ndarray] | None = None, time_state: bool = False) -> dict:
        from .. import _core

        o = self.o
        q0, p0, gyro_bias, sigma0 = self._initial(prep, yaw, fixes)
        sigma0[8] = yaw_sigma
        if time_state:  # the clock offset's state, last
            sigma0 = np.concatenate([sigma0, [o.time_offset_sigma_s]])
        sl = slice(0, end)
        g = prep.grade

        def mask(m):
            return None if m is None else np.ascontiguousarray(m[sl])

        gyro = prep.gyro
        if prep.constant_attitude:
            # held: the board turns only with the Earth, as its gyro would read that (body frame)
            from scipy.spatial.transform import Rotation

            earth_b = Rotation.from_quat(q0, scalar_first=True).inv().apply(prep.earth_rate)
            gyro = np.ascontiguousarray(np.broadcast_to(earth_b, prep.gyro.shape))
        if prep.speed is not None:
            # the user's stated speed wins over the steps' (pedestrian aiding): along the vehicle's
            # (or walker's) forward axis, else the body's levelled x
            body_speed = prep.speed[0], prep.speed[1]
            if vehicle_axes is None:
                vehicle_axes = prep.body_axes
        try:
            return self._core_run(_core, prep, gyro, sl, mask, q0, p0, gyro_bias, sigma0, g, o, smooth, forward,
                                  nonholonomic, vehicle_axes, time_offset, gate, magnetic,
                                  o.nonholonomic_sigma_m_s if nonholonomic_sigma is None else nonholonomic_sigma,
                                  None if body_speed is None else
                                  tuple(np.ascontiguousarray(b[sl]) for b in body_speed), time_state)
        except ValueError as e:  # the core's named errors (a covariance that is not positive definite, ...)
            raise NavinterpError(f"smoother: {e}") from None

    @staticmethod
    def _core_run(_core, prep, gyro, sl, mask, q0, p0, gyro_bias, sigma0, g, o, smooth, forward, nonholonomic,
                  vehicle_axes, time_offset, gate, magnetic, nonholonomic_sigma, body_speed, time_state) -> dict:
        epoch = prep.epoch_interval if nonholonomic is None else prep.constraint_epoch
        return _core.navigation_filter(
            prep.t[sl], gyro[sl], prep.accel[sl], prep.fix_t, prep.fix_position, prep.fix_sigma,
            prep.vel_t, prep.velocity, prep.velocity_sigma, list(q0), [0.0, 0.0, 0.0], list(p0),
            [0.0, 0.0, 0.0], list(gyro_bias), list(sigma0),
            zero_velocity=mask(prep.zero_velocity), at_rest=mask(prep.at_rest), nonholonomic=mask(nonholonomic),
            gravity=list(prep.gravity), earth_rate=list(prep.earth_rate),
            noise=[g.accel_noise, g.gyro_noise, g.accel_bias_walk, g.gyro_bias_walk] + (
                [] if o.bias_model == "random-walk" else
                [o.accel_bias_time_s, np.inf if prep.constant_attitude else o.gyro_bias_time_s]),
            epoch_interval=epoch,
            lever_arm=list(o.lever_arm_m), time_offset=time_offset,
            gate=list(GATE_9999) if gate is not False else [np.inf] * 3,
            fix_gate=list(GATE_9999) if (prep.gate if gate is None else gate) else [np.inf] * 3,
            gate_release=GATE_RELEASE,
            zero_velocity_sigma=o.zero_velocity_sigma_m_s * (
                1.0 if o.zero_velocity_time_s is None else epoch_row_scale(o.zero_velocity_time_s, epoch, white=True)),
            zero_rate_sigma=o.zero_rate_sigma_rad_s, nonholonomic_sigma=nonholonomic_sigma,
            vehicle_axes=None if vehicle_axes is None else np.ascontiguousarray(vehicle_axes),
            magnetometer=None if magnetic is None else np.ascontiguousarray(magnetic[0][sl]),
            magnetometer_use=None if magnetic is None else np.ascontiguousarray(magnetic[1][sl] & np.isfinite(
                magnetic[0][sl]).all(axis=1)),
            magnetic_reference=float(np.pi / 2) if magnetic is None else float(magnetic[2]),
            magnetic_sigma=float(np.radians(o.magnetic_heading_sigma_deg))
            * epoch_row_scale(o.magnetic_correlation_s, epoch, white=False),
            smooth=smooth, forward_output=forward, scale_factors=prep.scale_factors,
            temperature_coefficients=prep.dtemp is not None, misalignment=prep.misalignment,
            temperature=None if prep.dtemp is None else np.ascontiguousarray(prep.dtemp[sl]),
            body_speed=None if body_speed is None else body_speed[0],
            body_speed_sigma=None if body_speed is None else body_speed[1],
            time_offset_state=time_state, time_offset_walk=float(o.time_offset_walk_s) if time_state else 0.0)

    # -- heading, clock offset, vehicle axes ---------------------------------------------------
    def _choose_heading(self, prep: _Prepared, recording: Recording, fixes: Fixes) -> tuple[float, float, str]:
        o = self.o
        if o.heading_deg is not None:
            return float(np.radians(o.heading_deg)), np.radians(2.0), f"initial heading {o.heading_deg:g}° as given"
        t = prep.t
        # the hypotheses over the first fixes that show motion: until 15 s after the first fix 20 m
        # or more from the first (at least 60 s after the first fix, or to its 10th)
        inside = (fixes.t >= t[0]) & (fixes.t <= t[-1]) & np.isfinite(fixes.position[:, :2]).all(axis=1)
        ft, fp = fixes.t[inside], fixes.position[inside, :2]
        if len(ft) == 0:
            stop = t[-1]
        else:
            far = np.flatnonzero(np.linalg.norm(fp - fp[0], axis=1) > 20.0)
            stop = max(ft[0] + 60.0, ft[min(9, len(ft) - 1)], ft[far[0]] + 15.0 if far.size else t[-1])
            stop = min(stop, t[-1])
        end = int(np.searchsorted(t, stop, side="right"))
        def likelihood(yaw: float, sigma: float) -> float:
            # ungated: a gate would cap the far-off hypotheses' misfit and make them look alike
            return self._run(prep, fixes, yaw, sigma, 0.0, smooth=False, end=end, gate=False)["log_likelihood"]

        yaws = np.radians(np.arange(0.0, 360.0, 30.0))
        ll = np.array([likelihood(y, np.radians(15.0)) for y in yaws])
        best = int(np.argmax(ll))
        # the heading is told when the best beats every hypothesis beyond its neighbours (the true
        # heading may lie between two, and both then fit) ...
        beyond = [(best + k) % len(yaws) for k in range(2, len(yaws) - 1)]
        second = np.max(ll[beyond])
        # ... or when those that fit as well lie on one side within two steps: the true heading
        # near the best's neighbour, and the hypotheses either side of it fit alike (the car preset,
        # seed 16: 30° and 330° within 2.5, the truth 0°; taking the magnetometer's 46° instead, the
        # fixes were gated off and the path ran 119 m away)
        close = {int(k) for k in np.flatnonzero(ll >= ll[best] - 3.0)}
        n = len(yaws)
        centre = next((c for c in ((best + 1) % n, (best - 1) % n)
                       if close <= {(c - 1) % n, c, (c + 1) % n}), None)
        beats_beyond = ll[best] - second > 3.0
        if beats_beyond or centre is not None:
            # refine: 5° steps within ±25° of the best hypothesis (±35° of the middle of the three)
            fine = (yaws[best] + np.radians(np.arange(-25.0, 26.0, 5.0)) if beats_beyond
                    else yaws[centre] + np.radians(np.arange(-35.0, 36.0, 5.0)))
            fl = np.array([likelihood(y, np.radians(5.0)) for y in fine])
            yaw = float(np.mod(fine[int(np.argmax(fl))], 2 * np.pi))
            return yaw, np.radians(5.0), (
                f"initial heading {np.degrees(yaw):.0f}° (ENU, from east): the most likely of 12 hypotheses 30° apart "
                f"over the first {stop - t[0]:.0f} s (log-likelihood {ll[best] - second:.1f} above the next but its "
                "neighbours" + ("" if beats_beyond else ", those within 3 of it on one side within 60°")
                + "), refined in 5° steps")
        if "magnetometer" in recording:
            from ..attitude.tilt import triad

            head = t <= t[0] + 0.5
            q = triad(prep.accel[head].mean(axis=0)[None], recording["magnetometer"].data[head].mean(axis=0)[None],
                      o.declination_deg)[0]
            from scipy.spatial.transform import Rotation

            yaw = float(Rotation.from_quat(q, scalar_first=True).as_euler("ZYX")[0])
            return yaw, np.radians(10.0), (f"initial heading {np.degrees(yaw):.0f}° from the magnetometer (the fixes "
                                           "cannot tell the heading hypotheses apart)")
        return 0.0, np.pi, ("warning: the initial heading is unobservable — no magnetometer, and the fixes cannot tell "
                            "headings apart (give heading_deg, or fixes at distinct places): the path's orientation "
                            "about the first fix is arbitrary and its σ says so")

    def _time_offset(self, prep: _Prepared, fixes: Fixes, yaw: float, yaw_sigma: float) -> tuple[float, str | None]:
        o = self.o
        if o.time_offset_s != "auto":
            return float(o.time_offset_s), None
        inside = fixes.t[(fixes.t >= prep.t[0]) & (fixes.t <= prep.t[-1])]
        if len(inside) < 20 or np.median(np.diff(inside)) > 1.0:
            return 0.0, None

        end = _search_end(prep.t, fixes)

        def cost(dt: float) -> float:
            return -self._run(prep, fixes, yaw, yaw_sigma, dt, smooth=False, end=end)["log_likelihood"]

        from scipy.optimize import minimize_scalar

        # a grid first (the likelihood has local optima a bounded search alone falls into), then the
        # bounded search within a step of the grid's best
        grid = np.arange(-0.5, 0.5001, 0.05)
        costs = np.array([cost(float(g)) for g in grid])
        g0 = float(grid[int(np.argmin(costs))])
        res = minimize_scalar(cost, bounds=(g0 - 0.05, g0 + 0.05), method="bounded", options={"xatol": 2e-3})
        base = float(costs[int(np.argmin(np.abs(grid)))])
        if not (res.fun < base - OFFSET_EVIDENCE):
            return 0.0, "IMU-to-fix clock offset: none found more likely than 0 s"
        return float(res.x), (f"IMU-to-fix clock offset estimated {res.x * 1000:+.0f} ms (fixes applied at IMU time "
                              f"t − offset; log-likelihood {base - res.fun:.0f} above 0 s)")

    def _time_offset_state(self, prep: _Prepared, fixes: Fixes, notes: list[str]) -> bool:
        """Whether the final pass carries the clock offset as an error state: as asked; auto where
        the fixes are dense (≥ 20 at ≥ 1 Hz, those the search runs on: sparse fixes tell an offset
        of tenths of a second no better than its prior). The search (a grid over ±0.5 s and a
        bounded search on the forward log-likelihood) finds a large offset, where the state's
        linearisation (the fix moved by v·δτ) would not reach; the state then refines it and
        gives its σ."""
        o = self.o
        value = o.time_offset_state
        if value not in (True, False, "auto"):
            raise NavinterpError(f"smoother: time_offset_state must be True, False or 'auto', got {value!r}")
        for name in ("time_offset_sigma_s", "time_offset_walk_s"):
            x = getattr(o, name)
            if not (np.isfinite(x) and (x > 0 if name == "time_offset_sigma_s" else x >= 0)):
                raise NavinterpError(f"smoother: {name} must be finite and {'> 0' if 'sigma' in name else '>= 0'}, "
                                     f"got {x}")
        if value == "auto":
            value = _dense(fixes, prep.t)
            if not value:
                notes.append("clock offset not estimated as a state: the fixes are not dense "
                             "(time_offset_state=True runs it anyway)")
        return bool(value)

    @staticmethod
    def _vehicle_axes(out: dict, accel: np.ndarray, moving: np.ndarray) -> np.ndarray:
        """Rows forward, lateral, vertical of the vehicle in the body frame: forward the mean
        body-frame direction of travel, vertical the mean specific force's direction."""
        from scipy.spatial.transform import Rotation

        r = Rotation.from_quat(out["quaternion"][moving], scalar_first=True)
        vb = r.inv().apply(out["velocity"][moving])
        fwd = (vb / np.linalg.norm(vb, axis=1, keepdims=True)).mean(axis=0)
        up = accel[moving].mean(axis=0)
        up /= np.linalg.norm(up)
        fwd -= up * (fwd @ up)
        fwd /= np.linalg.norm(fwd)
        return np.array([fwd, np.cross(up, fwd), up])

    def _refine_vehicle_axes(self, prep, fixes, yaw, yaw_sigma, offset, nonholonomic, axes):
        """The first pass's direction of travel is off by its attitude error (a degree or two),
        and at 15 m/s a 2° error is a 0.5 m/s sideways velocity that the constraint would fight:
        turn the axes in yaw (about their vertical) and pitch (about their lateral), each by the
        most likely angle within ±5° (golden-section on the fixes' forward log-likelihood)."""
        from scipy.optimize import minimize_scalar
        from scipy.spatial.transform import Rotation

        turn = [0.0, 0.0]
        end = _search_end(prep.t, fixes)

        def turned(angles):
            r = (Rotation.from_rotvec(np.radians(angles[0]) * axes[2])
                 * Rotation.from_rotvec(np.radians(angles[1]) * axes[1]))
            return r.apply(axes)  # rows turned in the body frame

        for i in range(2):
            def cost(a, i=i):
                trial = list(turn)
                trial[i] = a
                out = self._run(prep, fixes, yaw, yaw_sigma, offset, smooth=False, nonholonomic=nonholonomic, end=end,
                                vehicle_axes=turned(trial))
                return -out["log_likelihood"]

            res = minimize_scalar(cost, bounds=(-5.0, 5.0), method="bounded", options={"xatol": 0.1})
            if res.fun < cost(turn[i]):
                turn[i] = float(res.x)
        return turned(turn), turn

    # -- the method ------------------------------------------------------------------------------
    def fit(self, recording: Recording, fixes: Fixes) -> Solution:
        """The smoothed path (m, the fixes' frame) with its 1σ per axis, the attitude (w, x, y, z,
        body → navigation frame), the accelerometer (m/s²) and gyro (rad/s) biases at the start
        (smoothed, body axes) as parameters, the residual at every fix
        and notes on what was decided."""
        o = self.o
        prep = self._prepare(recording, fixes)
        notes = prep.notes
        prep.speed = self._stated_speed(recording, prep, notes)
        yaw, yaw_sigma, why = self._choose_heading(prep, recording, fixes)
        notes.append(why)
        offset, offset_note = self._time_offset(prep, fixes, yaw, yaw_sigma)
        if offset_note:
            notes.append(offset_note)
        vehicle_axes = nonholonomic = None
        vehicle = o.vehicle
        if vehicle not in ("auto", "on", "off"):
            raise NavinterpError(f"smoother: vehicle must be auto, on or off, got {vehicle!r}")
        mag = self._magnetometer(recording)
        if mag is not None and prep.constant_attitude and o.magnetometer == "auto":
            # held, the heading is one constant: the field's error (soft iron, a disturbance) is the
            # same at every epoch, not the independent noise the rows assume (400 rows of 5° would
            # claim 0.25°); the fixes tell the heading
            mag = None
            notes.append("magnetometer heading updates not applied: the attitude is held (one heading, which the "
                         "fixes tell; magnetometer='on' applies them)")
        first = None
        if vehicle != "off" or mag is not None:
            first = self._run(prep, fixes, yaw, yaw_sigma, offset, smooth=True)
        if vehicle != "off":
            assert first is not None
            speed = np.linalg.norm(first["velocity"][:, :2], axis=1)
            moving = speed > 3.0
            from .stance import foot_mounted

            # a vehicle: the fixes show it faster than 2 m/s (median between consecutive fixes) or
            # 5 m/s (fastest), the first pass faster than 3 m/s a fifth of the time, and there are
            # no steps and no foot swings
            is_vehicle = vehicle == "on" or (np.mean(moving) > 0.2 and _vehicle_like(recording, fixes)
                                             and not foot_mounted(recording))
            if is_vehicle and prep.speed is not None:  # moving at the stated speed: between its rests
                moving = prep.speed[2]
            if is_vehicle and moving.sum() > 10:
                nonholonomic = moving if prep.speed is not None else speed > 1.0
                guess = self._vehicle_axes(first, prep.accel, moving)
                if prep.speed is not None and guess[0] @ prep.body_axes[0] < 0:
                    # the speed is stated along the body's forward (x) half: a first pass that drifted
                    # backwards does not turn it round (forward and lateral flip, vertical stays)
                    guess = guess * np.array([[-1.0], [-1.0], [1.0]])
                vehicle_axes, turn = self._refine_vehicle_axes(prep, fixes, yaw, yaw_sigma, offset, nonholonomic, guess)
                notes.append("non-holonomic constraint (no sideways or vertical velocity) while "
                             f"{'moving' if prep.speed is not None else 'faster than 1 m/s'}, "
                             f"vehicle forward axis in the body frame {np.round(vehicle_axes[0], 3).tolist()}: the "
                             f"first pass's direction of travel turned by ({turn[0]:+.1f}°, {turn[1]:+.1f}°) in yaw "
                             "and pitch, the most likely")
        axes, aid = vehicle_axes, {}
        if nonholonomic is None:
            nonholonomic, axes, aid, first = self._pedestrian(prep, recording, fixes, yaw, yaw_sigma, offset, first,
                                                              notes)
        magnetic = None
        if mag is not None:
            from ..attitude.disturbance import detect_magnetic_disturbance

            # the first pass's attitude (gyro and fixes, no magnetometer) is the reference the
            # disturbance tests compare the field with
            assert first is not None
            disturbed = detect_magnetic_disturbance(recording.t, mag, first["quaternion"]).mask
            usable = ~disturbed
            if fixes.frame_name == "ENU":
                # magnetic north's horizontal direction in ENU, from east: π/2 − declination
                reference = float(np.pi / 2 - np.radians(o.declination_deg))
                how = f"declination {o.declination_deg:g}°"
            else:  # a floor plan's axes: where magnetic north lies in them, the fixes tell
                reference = self._magnetic_reference(prep, fixes, yaw, yaw_sigma, offset, nonholonomic, axes,
                                                     mag, usable, aid)
                how = (f"magnetic north at {np.degrees(reference):.0f}° from the fixes' x axis, the most likely "
                       f"(the fixes' frame, {fixes.frame_name!r}, is not ENU)")
            magnetic = (mag, usable, reference)
            notes.append(f"magnetometer heading updates (σ {o.magnetic_heading_sigma_deg:g}° over "
                         f"{o.magnetic_correlation_s:g} s, {how}) where "
                         f"undisturbed: {np.mean(usable):.0%} of the samples")
        time_state = self._time_offset_state(prep, fixes, notes)
        out = self._run(prep, fixes, yaw, yaw_sigma, offset, smooth=o.smooth, forward=True,
                        nonholonomic=nonholonomic, vehicle_axes=axes, magnetic=magnetic, time_state=time_state,
                        **aid)
        if magnetic is not None and o.magnetometer == "auto":
            # the field's rows fought the fixes: more than MAGNETIC_FIGHT of the fixes gated off, where
            # without them fewer are (a steady offset that the disturbance tests cannot see, a car's
            # own iron: the car preset, seed 16, the field 46° off, 44 of 61 fixes gated off, 119 m)
            gated = _gated_fraction(out)
            if gated > MAGNETIC_FIGHT:
                plain = self._run(prep, fixes, yaw, yaw_sigma, offset, smooth=o.smooth, forward=True,
                                  nonholonomic=nonholonomic, vehicle_axes=axes, magnetic=None,
                                  time_state=time_state, **aid)
                gated_plain = _gated_fraction(plain)
                if gated_plain < gated:
                    notes.append(f"magnetometer heading updates not applied: with them {gated:.0%} of the fixes "
                                 f"were rejected by the gate, without them {gated_plain:.0%} "
                                 "(magnetometer='on' applies them)")
                    out, magnetic = plain, None
        if magnetic is not None and out["magnetic_heading"]["rejected"]:
            c = out["magnetic_heading"]
            notes.append(f"magnetometer heading: {c['rejected']} of {c['applied'] + c['rejected']} updates rejected "
                         "by the gate")
        offset_meta: dict[str, Any] = {}
        if time_state:
            # the state's estimate replaces the given or searched offset (a random walk's: its mean)
            start = offset
            offset = float(np.mean(out["epoch_time_offset"]))
            sigma = float(out["epoch_sigma"][0, -1])
            offset_meta = {"time_offset_sigma_s": sigma, "time_offset_start_s": start,
                           "time_offset_forward_s": float(out["forward_time_offset"][-1]),
                           "time_offset_forward_sigma_s": float(out["forward_time_offset_sigma"][-1]),
                           "time_offset_epochs_s": out["epoch_time_offset"]}
            notes.append(f"IMU-to-fix clock offset as an error state: {offset * 1000:+.1f} ± {sigma * 1000:.1f} ms "
                         f"smoothed (forward, at the end: {offset_meta['time_offset_forward_s'] * 1000:+.1f} ± "
                         f"{offset_meta['time_offset_forward_sigma_s'] * 1000:.1f} ms), from {start * 1000:+.0f} ± "
                         f"{o.time_offset_sigma_s * 1000:.0f} ms")
        sol = self._solution(recording, fixes, prep, out, offset, vehicle_axes, notes,
                             heading_unobservable=yaw_sigma >= np.pi)
        sol.metadata.update(offset_meta)
        return sol

    def _pedestrian(self, prep, recording, fixes, yaw, yaw_sigma, offset, first, notes):
        """The pedestrian motion constraint (`pedestrian_constraint`): (mask, walker axes in the
        body frame, σ, the first pass) where a walker carries the device steadily, else
        (None, None, {}, first); the dict holds the `_run` keywords of the constraint's σ and of the
        step speed (`step_speed`)."""
        from .pedestrian_constraint import STEADY_HOLD, STEP_SPEED_FLOOR_M_S, carried_by_walker, step_speed, walker_axes

        o = self.o
        if o.pedestrian not in ("auto", "on", "off"):
            raise NavinterpError(f"smoother: pedestrian must be auto, on or off, got {o.pedestrian!r}")
        for name in ("pedestrian_sigma_m_s", "pedestrian_vertical_sigma_m_s", "pedestrian_correlation_s"):
            value = getattr(o, name)
            if not (np.isfinite(value) and value > 0):
                raise NavinterpError(f"smoother: {name} must be finite and > 0, got {value}")
        # auto: the first pass's velocity must be good enough to tell the walker's axes: dense fixes
        if o.pedestrian == "off" or (o.pedestrian == "auto" and not (_dense(fixes, prep.t)
                                                                     and carried_by_walker(recording, fixes))):
            return None, None, {}, first
        if first is None:
            first = self._run(prep, fixes, yaw, yaw_sigma, offset, smooth=True)
        found = walker_axes(first["quaternion"], first["velocity"], prep.accel)
        if found is None or (o.pedestrian == "auto" and found[1] < STEADY_HOLD):
            why = "too little walking in the first pass" if found is None else (
                f"the device turns relative to the direction of travel (steadiness {found[1]:.2f} < {STEADY_HOLD})")
            notes.append(f"pedestrian motion constraint not applied: {why}")
            return None, None, {}, first
        axes, steadiness = found
        # everywhere: standing or turning on the spot, the velocity across is zero as well
        mask = np.ones(len(prep.t), dtype=bool)
        said = [f"pedestrian motion constraint (velocity across the walker's direction of travel 0 ± "
                     f"{o.pedestrian_sigma_m_s:g} m/s, normal to the ground 0 ± {o.pedestrian_vertical_sigma_m_s:g} "
                     f"m/s), walker's forward axis in the body frame {np.round(axes[0], 3).tolist()} (steadiness "
                     f"{steadiness:.2f})"]
        # the walker's sway and bob stay alike over about a second: applied at every constraint epoch
        # as if white, their σ would be trusted √(τ/Δt) times too much; one σ-worth per τ instead
        inflate = float(np.sqrt(max(1.0, o.pedestrian_correlation_s / prep.constraint_epoch)))
        sigma = float(o.pedestrian_vertical_sigma_m_s) * inflate
        # the core's non-holonomic rows take one σ: a row scaled by k is k·v = 0 ± σ, i.e. v = 0 ± σ/k
        scaled = axes * np.array([[1.0], [o.pedestrian_vertical_sigma_m_s / o.pedestrian_sigma_m_s], [1.0]])
        aid: dict[str, Any] = {"nonholonomic_sigma": sigma}
        if o.step_speed:
            speed, note = step_speed(recording, fixes, offset)
            said.append(note)
            if np.isfinite(speed).any():
                # a fraction of the speed and a floor, as correlated over the steps as the sway
                sd = np.maximum(o.step_speed_sigma * speed, STEP_SPEED_FLOOR_M_S) * inflate
                aid["body_speed"] = (speed, np.where(np.isfinite(speed), sd, np.nan))
        if o.pedestrian == "auto":
            # kept only where it predicts the fixes better (forward log-likelihood of their innovations,
            # e.g. the first fix after an outage): a walker who runs or swings the device breaks it
            with_aid = self._run(prep, fixes, yaw, yaw_sigma, offset, smooth=False, nonholonomic=mask,
                                 vehicle_axes=scaled, **aid)["log_likelihood"]
            without = self._run(prep, fixes, yaw, yaw_sigma, offset, smooth=False)["log_likelihood"]
            if not with_aid > without:
                notes.append("pedestrian motion constraint not applied: it predicts the fixes worse (forward "
                             f"log-likelihood {with_aid:.1f} against {without:.1f} without)")
                return None, None, {}, first
        notes.extend(said)
        return mask, scaled, aid, first

    def _magnetic_reference(self, prep, fixes, yaw, yaw_sigma, offset, nonholonomic, vehicle_axes, mag, usable,
                            aid=None):
        """The angle of magnetic north's horizontal direction in the fixes' frame: 12 hypotheses
        30° apart, then 5° steps about the best, by the fixes' forward log-likelihood."""
        def likelihood(reference: float) -> float:
            return self._run(prep, fixes, yaw, yaw_sigma, offset, smooth=False, nonholonomic=nonholonomic,
                             vehicle_axes=vehicle_axes, magnetic=(mag, usable, reference),
                             **(aid or {}))["log_likelihood"]

        coarse = np.radians(np.arange(0.0, 360.0, 30.0))
        best = coarse[int(np.argmax([likelihood(r) for r in coarse]))]
        fine = best + np.radians(np.arange(-15.0, 16.0, 5.0))
        return float(np.mod(fine[int(np.argmax([likelihood(r) for r in fine]))], 2 * np.pi))

    def _magnetometer(self, recording: Recording) -> np.ndarray | None:
        """The magnetometer samples for heading updates, or None: `magnetometer="auto"` takes a
        channel in µT (calibrated; raw counts carry hard iron that would bend the heading)."""
        o = self.o
        if o.magnetometer not in ("auto", "on", "off"):
            raise NavinterpError(f"smoother: magnetometer must be auto, on or off, got {o.magnetometer!r}")
        if o.magnetometer == "off" or "magnetometer" not in recording:
            if o.magnetometer == "on":
                raise NavinterpError("smoother: magnetometer='on' but the recording has no magnetometer channel")
            return None
        ch = recording["magnetometer"]
        # auto: µT, or counts less the zero levels a board description states (the 2006 board's
        # hard iron): only the field's direction enters the heading rows, not its unit
        corrected = ch.unit == "count" and bool(recording.metadata.get("magnetometer_hard_iron_corrected"))
        if o.magnetometer == "auto" and ch.unit != "uT" and not corrected:
            return None
        for name in ("magnetic_heading_sigma_deg", "magnetic_correlation_s"):
            value = getattr(o, name)
            if not (np.isfinite(value) and value > 0):
                raise NavinterpError(f"smoother: {name} must be finite and > 0, got {value}")
        m = np.ascontiguousarray(ch.data[:, :3], dtype=np.float64)
        return np.where(np.isfinite(m), m, 0.0)

    def _solution(self, recording, fixes, prep, out, offset, vehicle_axes, notes, *,
                  heading_unobservable: bool = False) -> Solution:
        t = recording.t
        pos = out["position"]
        sig = out["position_sigma"]
        forward_sig = out["forward_position_sigma"]
        if heading_unobservable:
            sig, forward_sig = (_heading_free_sigma(s, p, fixes) for s, p in
                                ((sig, pos), (forward_sig, out["forward_position"])))
            notes.append("σ (x, y) includes the unknown heading: each sample's distance from the first fix, "
                         "the error's RMS per axis when the path may be turned by any angle about it")
        has_z = np.isfinite(fixes.position[:, 2]).any()
        if not has_z:
            pos = pos.copy()
            sig = sig.copy()
            pos[:, 2] = np.nan
            sig[:, 2] = np.nan
        rep = out["fixes"]
        rejected = np.flatnonzero((rep["sample"] >= 0) & (rep["rows"] > 0) & ~rep["accepted"])
        outside = np.flatnonzero(rep["sample"] < 0)
        if rejected.size:
            worst = rejected[np.argsort(-rep["nis"][rejected])][:5]
            notes.append(f"{rejected.size} fixes rejected by the innovation gate (99.99 % χ²), the worst: "
                         + ", ".join(f"t = {fixes.t[i]:.3f} s (NIS {rep['nis'][i]:.0f})" for i in worst)
                         + (" …" if rejected.size > 5 else ""))
        if outside.size:
            notes.append(f"{outside.size} fixes lie outside the recording and were not used")
        for name in ("zero_velocity", "zero_rate", "nonholonomic"):
            c = out[name]
            if c["rejected"]:
                notes.append(f"{name.replace('_', ' ')}: {c['rejected']} of {c['applied'] + c['rejected']} updates "
                             "rejected by the gate")
        # fix times at IMU time: t − offset
        sol_t = t
        at = fixes.t - offset
        residuals = np.full((len(fixes), 3), np.nan)
        for a in range(3):
            residuals[:, a] = fixes.position[:, a] - np.interp(at, sol_t, pos[:, a], left=np.nan, right=np.nan)
        acc_rows = rep["accepted"] & (rep["rows"] > 0)
        nis = rep["nis"][acc_rows]
        dof = rep["rows"][acc_rows]
        es = out["epoch_sigma"]
        prior = prep.grade
        params = {}
        if prep.constant_attitude:
            from scipy.spatial.transform import Rotation

            earth_b = Rotation.from_quat(out["quaternion"], scalar_first=True).inv().apply(prep.earth_rate)
            held_bias = (prep.gyro - earth_b).mean(axis=0)
            held_sigma = prep.gyro.std(axis=0) / np.sqrt(len(prep.gyro))
        for i, ax in enumerate("xyz"):
            for kind, col, unit, prior_sigma in (
                    ("accel_bias", out["epoch_accel_bias"], "m/s^2", prior.accel_bias_sigma),
                    ("gyro_bias", out["epoch_gyro_bias"], "rad/s", prior.gyro_bias_sigma)):
                j = (9 if kind == "accel_bias" else 12) + i
                s = float(es[0, j])
                info = float(np.clip(1.0 - (s / prior_sigma) ** 2, 0.0, 1.0))
                if kind == "gyro_bias" and prep.constant_attitude:
                    # held: the gyro was not integrated; a board that does not turn reads its bias,
                    # the mean of its samples (σ of the mean of white noise)
                    params[f"{kind}_{ax}"] = Parameter(
                        f"{kind}_{ax}", float(held_bias[i]), float(held_sigma[i]), unit, "mean of the samples",
                        0.0, prior_sigma, 1.0, f"gyro bias, body {ax}: the mean rate of a board that does not turn")
                    continue
                params[f"{kind}_{ax}"] = Parameter(
                    f"{kind}_{ax}", float(col[0, i]), s, unit, "fixes+prior", 0.0, prior_sigma, info,
                    f"{'accelerometer' if kind == 'accel_bias' else 'gyro'} bias at the start, body {ax} (smoothed)")
        optional = [("accel_scale", "", "accelerometer scale factor", prior.accel_scale_sigma),
                    ("gyro_scale", "", "gyro scale factor", prior.gyro_scale_sigma),
                    ("accel_temperature", "m/s^2/K", "accelerometer bias temperature coefficient",
                     prior.accel_temperature_sigma),
                    ("gyro_temperature", "rad/s/K", "gyro bias temperature coefficient", prior.gyro_temperature_sigma)]
        column = 15
        for kind, unit, what, prior_sigma in optional:
            if f"epoch_{kind}" not in out:
                continue
            for i, ax in enumerate("xyz"):
                s = float(es[0, column + i])
                info = float(np.clip(1.0 - (s / prior_sigma) ** 2, 0.0, 1.0))
                params[f"{kind}_{ax}"] = Parameter(f"{kind}_{ax}", float(out[f"epoch_{kind}"][0, i]), s, unit,
                                                   "fixes+prior", 0.0, prior_sigma, info,
                                                   f"{what}, body {ax} (smoothed; a random constant)")
            column += 3
        if "epoch_gyro_misalignment" in out:
            # the states' order (m_xy, m_yz, m_zx, m_xz, m_yx, m_zy); the output's m_xy, m_xz, m_yx, m_yz, m_zx, m_zy
            prior_sigma = prior.gyro_misalignment_sigma
            for i, name in enumerate(("xy", "xz", "yx", "yz", "zx", "zy")):
                s = float(es[0, column + (0, 3, 4, 1, 2, 5).index(i)])
                info = float(np.clip(1.0 - (s / prior_sigma) ** 2, 0.0, 1.0))
                params[f"gyro_misalignment_{name}"] = Parameter(
                    f"gyro_misalignment_{name}", float(out["epoch_gyro_misalignment"][0, i]), s, "rad",
                    "fixes+prior", 0.0, prior_sigma, info,
                    f"gyro misalignment: body {name[0]} reads this part of the rate about {name[1]} (smoothed; "
                    "a random constant)")
        meta = {
            "forward_position": out["forward_position"], "forward_position_sigma": forward_sig,
            "epoch_t": out["epoch_t"], "epoch_sigma": es, "accel_bias": out["epoch_accel_bias"],
            "gyro_bias": out["epoch_gyro_bias"], "fix_nis": rep["nis"], "fix_accepted": rep["accepted"],
            "fix_innovation": rep["innovation"], "time_offset_s": offset, "imu_grade": prep.grade.name,
            "nis_per_row": float(nis.sum() / dof.sum()) if dof.sum() else float("nan"),
            "zero_velocity_updates": out["zero_velocity"]["applied"], "nonholonomic_updates":
            out["nonholonomic"]["applied"], "log_likelihood": out["log_likelihood"],
            "speed_updates": out["body_speed"]["applied"], "speed_rejected": out["body_speed"]["rejected"],
        }
        if vehicle_axes is not None:
            meta["vehicle_axes"] = vehicle_axes
        if offset:
            notes.append("path samples are at IMU time; the fixes' clock is t + offset")
        if np.isfinite(meta["nis_per_row"]):
            notes.append(f"fix innovations: NIS per row {meta['nis_per_row']:.2f} (1 expected for consistent σ)")
        return Solution(method="smoother", t=t, position=pos, position_sigma=sig, fixes=fixes, residuals=residuals,
                        parameters=params, velocity=out["velocity"], attitude=out["quaternion"],
                        frame_name=fixes.frame_name, notes=notes, metadata=meta)


def _heading_free_sigma(sigma: np.ndarray, position: np.ndarray, fixes: Fixes) -> np.ndarray:
    """σ (m) with the heading unknown: the path turned by an angle ψ about the first fix moves a
    sample at distance r from it by 2r·sin(ψ/2), whose mean square over ψ uniform in 360° is 2r², r²
    per horizontal axis. The filter's own yaw σ cannot carry it: linearised, the steps' horizontal
    accelerations make the yaw look observable between zero-velocity updates (a few degrees after
    a walk, where it is not observable at all)."""
    known = np.flatnonzero(np.isfinite(fixes.position[:, :2]).all(axis=1))
    # no horizontal fix (heights or depths only): the path turns about its start
    pivot = fixes.position[known[0], :2] if known.size else position[0, :2]
    r2 = np.sum((position[:, :2] - pivot) ** 2, axis=1)
    out = np.array(sigma, dtype=float, copy=True)
    out[:, :2] = np.sqrt(out[:, :2] ** 2 + r2[:, None])
    return out


def options_from(**options) -> SmootherOptions:
    """SmootherOptions from keyword options, unknown names an error that lists the valid ones."""
    valid = {f.name for f in fields(SmootherOptions)}
    unknown = sorted(set(options) - valid)
    if unknown:
        raise NavinterpError(f"smoother: unknown option(s) {', '.join(unknown)}; its options are "
                             f"{', '.join(sorted(valid))}")
    if "lever_arm_m" in options:
        options["lever_arm_m"] = tuple(float(v) for v in options["lever_arm_m"])
    return replace(SmootherOptions(), **options)
