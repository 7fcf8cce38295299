"""Named simulation scenarios with stable names (accuracy benchmarks refer to them), and running
one: truth → sensor models → board log / IMU CSV, fixes, truth CSV and a JSON of every parameter.

Random streams: one `numpy.random.SeedSequence(seed)` is spawned into independent streams per
component (accelerometer, gyro, magnetometer, board ADC extras, fixes), so the same seed gives
bit-identical files and changing one component's parameters leaves the others' noise unchanged.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from ..board import BoardDescription
from ..export.atomic import atomic_write, write_text
from . import imu as imu_models
from .board_log_writer import thesis_counts, write_board_log, write_imu_csv
from .fixes import gnss_fixes, reference_fixes, write_fixes_csv, write_positions_csv
from .magnetic import AttachedMagnet, DipolePatch, MagnetometerModel
from .temperature import Constant
from .temperature import Ramp as TempRamp
from .trajectories import Leg, Motion, Path, Ramp, Trajectory, TruthState, running, strides, trapezoid, walking

THESIS_RATE_HZ = 2829 / 38.0  # the thesis test recording: 2829 samples in 38 s (74.45 Hz)
MEMS_RATE_HZ = 100.0


@dataclass
class Scenario:
    name: str
    description: str
    trajectory: Trajectory
    board: str  # "thesis" (board log, ADC counts) or "mems" (generic IMU CSV)
    rate_hz: float
    temperature: Any = field(default_factory=Constant)  # a temperature model: called with t (s), gives °C
    magnetometer: MagnetometerModel = field(default_factory=MagnetometerModel)
    reference_times: tuple[float, ...] = ()  # s; "end" is appended as the last sample's time
    gnss: dict | None = None  # gnss_fixes() keyword arguments
    # None given: the board's nominal model; always a model after __post_init__
    accelerometer: imu_models.TriadModel = None  # type: ignore[assignment]
    gyroscope: imu_models.TriadModel = None  # type: ignore[assignment]
    # errors of the whole IMU that no triad model holds (`mounting`): the IMU turned on the body by
    # (roll, pitch, yaw) °, a tilt drifting unseen by the gyro (ramp to `tilt_drift_deg` at the end,
    # about the body axis at `tilt_drift_azimuth_deg` from x), each sample taken `time_jitter_s`
    # (std) off its time stamp
    mounting_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    tilt_drift_deg: float = 0.0
    tilt_drift_azimuth_deg: float = 0.0
    time_jitter_s: float = 0.0

    def __post_init__(self):
        if self.accelerometer is None:
            self.accelerometer = (imu_models.thesis_accelerometer() if self.board == "thesis"
                                  else imu_models.mems_accelerometer())
        if self.gyroscope is None:
            self.gyroscope = imu_models.thesis_gyroscope() if self.board == "thesis" else imu_models.mems_gyroscope()

    def times(self) -> np.ndarray:
        """Sample k at k/rate, as the board-log reader's time base gives it (t = 0 … < duration)."""
        return np.arange(round(self.trajectory.duration * self.rate_hz)) / self.rate_hz


@dataclass
class SimResult:
    scenario: Scenario
    seed: int
    t: np.ndarray
    truth: TruthState
    temperature_c: np.ndarray
    accel: np.ndarray  # m/s², measured, body frame
    gyro: np.ndarray  # rad/s
    mag: np.ndarray  # µT
    counts: np.ndarray | None  # (N, 12) thesis board counts
    fixes: list  # [(name, Fixes, truth positions)]
    bias_parts: dict


def mounting(sc: Scenario, t: np.ndarray) -> Rotation | None:
    """The sensor frame relative to the body per sample (body → sensor axes: a vector v_b reads
    R⁻¹·v_b in the sensor), None when the scenario has neither mounting nor tilt drift. The drift
    is not in the gyro's rates: what the gyro does not see, as an unmodelled rate offset."""
    if not any(sc.mounting_deg) and not sc.tilt_drift_deg:
        return None
    fixed = Rotation.from_euler("xyz", sc.mounting_deg, degrees=True)
    az = np.radians(sc.tilt_drift_azimuth_deg)
    span = max(float(t[-1] - t[0]), 1e-9) if len(t) > 1 else 1.0
    angle = np.radians(sc.tilt_drift_deg) * (t - t[0]) / span
    drift = Rotation.from_rotvec(angle[:, None] * np.array([np.cos(az), np.sin(az), 0.0]))
    return drift * fixed


def run(sc: Scenario, seed: int = 0) -> SimResult:
    # a sixth stream (the time jitter) leaves the first five as they were: SeedSequence children by index
    streams = [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(6)]
    t = sc.times()
    truth = sc.trajectory.state(t)
    sensed = truth  # the motion at the instants the samples were taken
    if sc.time_jitter_s:
        sensed = sc.trajectory.state(t + sc.time_jitter_s * streams[5].standard_normal(len(t)))
    temp = sc.temperature(t)
    f_b, w_b, rot = sensed.f_b, sensed.w_b, sensed.rotation
    m = mounting(sc, t)
    if m is not None:
        f_b, w_b, rot = m.inv().apply(f_b), m.inv().apply(w_b), rot * m
    acc, acc_parts = sc.accelerometer.measure(f_b, t, temp, streams[0])
    gyr, gyr_parts = sc.gyroscope.measure(w_b, t, temp, streams[1])
    mag = sc.magnetometer.measure(t, rot, sensed.p, streams[2])
    counts = None
    if sc.board == "thesis":
        counts, _ = thesis_counts(acc, gyr, mag, temp, streams[3], sc.rate_hz)
    fixes = []
    if sc.reference_times or sc.board:
        times = [*sc.reference_times, float(t[-1])] if sc.reference_times else [0.0, float(t[-1])]
        f, p = reference_fixes(sc.trajectory, times)
        fixes.append(("fixes", f, p))
    if sc.gnss:
        f, p = gnss_fixes(sc.trajectory, streams[4], t1=float(t[-1]), **sc.gnss)
        fixes.append(("gnss", f, p))
    parts = {"accelerometer": acc_parts, "gyroscope": gyr_parts}
    return SimResult(sc, seed, t, truth, temp, acc, gyr, mag, counts, fixes, parts)


TRUTH_HEADER = ("t[s],x[m],y[m],z[m],vx[m/s],vy[m/s],vz[m/s],qw,qx,qy,qz,wx[rad/s],wy[rad/s],wz[rad/s],"
                "fx[m/s^2],fy[m/s^2],fz[m/s^2]")


# every file name `write` may write
SIMULATED_FILES = ("board.log", "imu.csv", "fixes.csv", "fixes_truth.csv", "gnss.csv", "gnss_truth.csv",
                   "truth.csv", "params.json")


def write(res: SimResult, out: str | FsPath, file: Callable[[str], FsPath] | None = None) -> list[FsPath]:
    """Write the recording (board.log or imu.csv), fixes (+ their truth), truth.csv, params.json, each
    file atomically. `file(name)` gives each file's path (default: `out / name`; an output set's
    `OutputSet.file` registers them)."""
    out = FsPath(out)
    out.mkdir(parents=True, exist_ok=True)
    file = file or (lambda name: out / name)
    sc, tr = res.scenario, res.truth
    written = []
    if res.counts is not None:
        written.append(file("board.log"))
        write_board_log(written[-1], res.counts)
    else:
        written.append(file("imu.csv"))
        write_imu_csv(written[-1], res.t, res.accel, res.gyro, res.mag, res.temperature_c)
    for name, f, p in res.fixes:
        written += [file(f"{name}.csv"), file(f"{name}_truth.csv")]
        write_fixes_csv(written[-2], f)
        write_positions_csv(written[-1], f.t, p)
    data = np.column_stack([res.t, tr.p, tr.v, tr.q, tr.w_b, tr.f_b])
    written.append(file("truth.csv"))
    with atomic_write(written[-1]) as tmp:
        np.savetxt(tmp, data, fmt="%.17g", delimiter=",", header=TRUTH_HEADER, comments="")
    params = {
        "preset": sc.name, "description": sc.description, "seed": res.seed, "board": sc.board,
        "rate_hz": sc.rate_hz, "n_samples": int(res.t.size), "duration_s": sc.trajectory.duration,
        "read_back": ({"format": "board-log", "rate": sc.rate_hz} if sc.board == "thesis" else {"format": "imu-csv"}),
        "frames": "body x forward, y left, z up; navigation ENU; q body->ENU (w, x, y, z); flat non-rotating Earth",
        "gravity_enu_m_s2": [0.0, 0.0, -9.80665],
        "motion": _plain(sc.trajectory.motion.__dict__),
        "temperature": sc.temperature.describe(),
        "accelerometer": sc.accelerometer.describe(),
        "gyroscope": sc.gyroscope.describe(),
        "magnetometer": sc.magnetometer.describe(),
        "gnss": sc.gnss,
        "mounting_deg": list(sc.mounting_deg), "tilt_drift_deg": sc.tilt_drift_deg,
        "tilt_drift_azimuth_deg": sc.tilt_drift_azimuth_deg, "time_jitter_s": sc.time_jitter_s,
    }
    if sc.board == "thesis":
        from . import board_log_writer as w

        params["thesis_board"] = {"mag_ut_per_count": w.MAG_UT_PER_COUNT, "gas_levels": list(w.GAS_LEVELS),
                                  "temperature_noise_counts": w.TEMPERATURE_NOISE_COUNTS,
                                  "board_description": BoardDescription.thesis().source}
    written.append(file("params.json"))
    write_text(written[-1], json.dumps(_plain(params), indent=2, sort_keys=True) + "\n")
    return written


def read_back(res: SimResult, fixes_file: str = "fixes.csv"):
    """The simulation as a user reads it: written (`write`) to a temporary folder, then the recording
    (board.log at the preset's rate, or imu.csv) and `fixes_file` (fixes.csv or gnss.csv) read back:
    (`Recording`, `Fixes`)."""
    import tempfile

    from .. import read, read_fixes

    with tempfile.TemporaryDirectory() as d:
        write(res, d)
        if res.counts is not None:
            recording = read(FsPath(d) / "board.log", rate=res.scenario.rate_hz).recording
        else:
            recording = read(FsPath(d) / "imu.csv").recording
        return recording, read_fixes(FsPath(d) / fixes_file)

def _plain(x):
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, (np.floating, np.integer, np.bool_)):
        return x.item()
    if hasattr(x, "__dataclass_fields__"):
        return _plain(x.__dict__)
    return x


# --- presets ----------------------------------------------------------------------------------


def _loop(length_per_lap: float, speed: float, duration: float | None, default_laps: float, still: float = 2.0):
    """(laps, duration): either the default number of laps, or as many as fit `duration` at `speed`."""
    if duration is None:
        return default_laps, 2 * still + default_laps * length_per_lap / speed + 1.0
    return max(0.1, (duration - 2 * still - 1.0) * speed / length_per_lap), duration


def _single_leg(name, path, duration, motion, ramp=1.5, still=2.0) -> Trajectory:
    return Trajectory(name, [Leg(path, still, duration - still, trapezoid(path.length, still, duration - still, ramp))],
                      duration, motion)


def thesis_walk_trajectory(duration: float = 38.0, motion: Motion | None = None) -> Trajectory:
    """The thesis test: stand, walk 10 m along x (east), turn round at x = 10 m (there at 16 s of
    38), walk back to the origin, stand. Times scale with `duration`."""
    k = duration / 38.0
    out = Path.line(10.0)
    back = Path.line(10.0, start=(10.0, 0.0, 0.0), heading=np.pi)
    legs = [Leg(out, 3 * k, 15 * k, trapezoid(10.0, 3 * k, 15 * k, 1.5)),
            Leg(back, 17 * k, 35 * k, trapezoid(10.0, 17 * k, 35 * k, 1.5))]
    return Trajectory("thesis-walk", legs, duration, motion or walking())


def trolley_line_trajectory(duration: float = 40.0) -> Trajectory:
    """A level trolley pushed 20 m east along a corridor, stopped at the far end, and pulled back to
    the start without turning: the board keeps one orientation throughout (the parallel board)."""
    k = duration / 40.0
    out = Path.line(20.0)
    back = Path.line(20.0, start=(20.0, 0.0, 0.0), heading=np.pi)
    legs = [Leg(out, 2 * k, 18 * k, trapezoid(20.0, 2 * k, 18 * k, 2.0)),
            Leg(back, 22 * k, 38 * k, trapezoid(20.0, 22 * k, 38 * k, 2.0), yaw_offset=-np.pi)]
    return Trajectory("trolley-line", legs, duration, Motion())


def circle_trajectory(radius=5.0, laps=2.0, speed=1.2, duration=None, motion=None) -> Trajectory:
    laps, duration = _loop(2 * np.pi * radius, speed, duration, laps)
    length = laps * 2 * np.pi * radius
    path = Path(length, start=(radius, 0.0, 0.0), heading=np.pi / 2,
                bends=[Ramp(0.0, length, length / radius, 1e-3)])
    return _single_leg("circle", path, duration, motion or walking())


def _corner_path(sides, radius, smooth, laps=1.0):
    """A closed polygon with rounded 90° left corners: straights `sides` (m), corner `radius` (m)."""
    bends, s = [], 0.0
    arc = 0.5 * np.pi * radius
    seq = list(sides) * int(np.ceil(laps))
    for side in seq:
        s += side
        bends.append(Ramp(s, arc, 0.5 * np.pi, smooth))
        s += arc
    lap = sum(sides) + len(sides) * arc
    return Path(lap * laps, bends=bends)


def _track_path(laps=1.0, straight=84.39, radius=36.5, smooth=5.0):
    """A 400 m sports track (IAAF standard: 84.39 m straights, 36.5 m bend radius), anticlockwise."""
    bends, s = [], 0.0
    arc = np.pi * radius
    for _ in range(int(np.ceil(laps))):
        s += straight
        bends.append(Ramp(s, arc, np.pi, smooth))
        s += arc + straight
        bends.append(Ramp(s, arc, np.pi, smooth))
        s += arc
    return Path(laps * (2 * straight + 2 * arc), bends=bends)


def _stairs_trajectory(floors=3, floor_height=3.0, flight_length=4.0, duration=None) -> Trajectory:
    """Up `floors` floors, two flights each (half a floor each, 4 m horizontal), a 180° turn on
    every landing (2 s); walking at 1.6 steps/s with a softer bounce."""
    flight_t, turn_t, still = 5.0, 2.0, 2.0
    n = 2 * floors
    natural = 2 * still + n * flight_t + (n - 1) * turn_t
    k = 1.0 if duration is None else duration / natural
    legs, start, heading, t = [], np.zeros(3), 0.0, still * k
    for _ in range(n):
        p = Path.line(flight_length, start=start, heading=heading, rise=0.5 * floor_height)
        legs.append(Leg(p, t, t + flight_t * k, trapezoid(flight_length, t, t + flight_t * k, 1.0)))
        start, heading, t = p.end(), heading + np.pi, t + (flight_t + turn_t) * k
    return Trajectory("stairs", legs, natural * k, walking(step_frequency=1.6, vertical_acc=1.5, forward_acc=0.8))


def _car_trajectory(duration=None) -> Trajectory:
    straights, radii, turns = (300.0, 400.0, 300.0), (40.0, 60.0), (-0.5 * np.pi, 0.5 * np.pi)
    bends, s = [], straights[0]
    for r, turn, nxt in zip(radii, turns, straights[1:], strict=True):
        bends.append(Ramp(s, abs(turn) * r, turn, 10.0))
        s += abs(turn) * r + nxt
    climbs = [Ramp(100.0, 150.0, 8.0, 30.0), Ramp(250.0, 150.0, -8.0, 30.0), Ramp(700.0, 200.0, 6.0, 40.0)]
    path = Path(s, bends=bends, climbs=climbs)
    speed = 14.0  # m/s, 50 km/h in town
    duration = duration or 4.0 + s / speed + 5.0
    return _single_leg("car", path, duration, Motion(kind="car", follow_grade=True), ramp=5.0)


def _foot_trajectory(duration=None) -> Trajectory:
    """Foot-mounted IMU, two laps of a 10 × 5 m rectangle (rounded 1 m corners): strides of
    1.1 s, 40 % swing, 10 cm foot lift and a 25° toe-off/heel-strike pitch (typical gait, assumed)."""
    path = _corner_path((10.0, 5.0, 10.0, 5.0), 1.0, 1.0, laps=2)
    stride_t = 1.1
    n = int(np.ceil(path.length / 1.4))
    natural = 2.0 + n * stride_t + 2.0
    duration = duration or natural
    prof = strides(path.length, 2.0, duration - 2.0, stride_t, 0.4)
    mo = Motion(kind="foot", foot_lift=0.10, foot_pitch=np.radians(25.0))
    return Trajectory("foot", [Leg(path, 2.0, duration - 2.0, prof)], duration, mo)


def _free_path_trajectory(duration=None) -> Trajectory:
    wp = np.array([[0, 0, 0], [8, 2, 0], [12, 10, 0], [5, 15, 0], [-4, 9, 0], [-2, 2, 0]], dtype=float)
    path = Path.through(wp)
    duration = duration or 4.0 + path.length / 1.2 + 1.5
    return _single_leg("free-path", path, duration, walking())


# walkers of the pedestrian suite: step frequency (Hz), step length (m) and the vertical bounce (m/s²)
# that goes with a longer stride; typical adult values (cadence 1.6–2.0 steps/s, steps 0.6–0.8 m)
WALKERS = {"a": (1.8, 0.70, 2.0), "b": (2.0, 0.80, 2.6), "c": (1.6, 0.60, 1.6)}
# how the phone is carried (Motion fields): in the hand in front (held flat, wobbling with the steps),
# swinging in the hand (±35° at half the cadence, ±0.25 m forward and back), in a trouser pocket
# (on its side, turned 20° from the direction of travel, the thigh's ±25° swing)
CARRIES = {
    "hand": {},
    "swinging": {"swing_pitch": np.radians(35.0), "swing_reach": 0.25, "forward_acc": 2.0},
    "pocket": {"swing_pitch": np.radians(25.0), "swing_reach": 0.05, "mount_yaw": np.radians(20.0),
               "mount_roll": np.radians(80.0), "vertical_acc_scale": 1.5},
}


def _walker_path(length: float, seed: int) -> Path:
    """An indoor route `length` m long: corridors of 10–25 m joined by 90° turns, and every fourth
    turn a U-turn (the walker goes back the way it came, 2 m aside: an out-and-back between fixes);
    radius 1 m."""
    rng = np.random.default_rng(seed)
    bends, s, k = [], 0.0, 0
    while True:
        s += rng.uniform(10.0, 25.0)
        if s >= length - 5.0:
            break
        turn = np.pi if k % 4 == 3 else rng.choice([-0.5, 0.5]) * np.pi
        arc = abs(turn) * 1.0
        bends.append(Ramp(s, arc, turn, 0.5))
        s += arc
        k += 1
    return Path(length, bends=bends)


def walker_trajectory(walker: str, carry: str, duration: float = 300.0) -> Trajectory:
    """A walker of WALKERS carrying the phone as CARRIES says, `duration` s on an indoor route
    (`_walker_path`, seeded by the walker) at step length × cadence."""
    f, step, bounce = WALKERS[walker]
    extra = dict(CARRIES[carry])
    bounce *= extra.pop("vertical_acc_scale", 1.0)
    speed = f * step
    still = 2.0
    path = _walker_path(speed * (duration - 2 * still - 1.5), seed=ord(walker))
    return _single_leg(f"walker-{walker}-{carry}", path, duration,
                       walking(step_frequency=f, vertical_acc=bounce, **extra))


def _steel_door() -> DipolePatch:
    return DipolePatch("steel door", position=(5.0, 1.0, 1.0), moment=(0.0, 15.0, -10.0))


@dataclass(frozen=True)
class Preset:
    name: str
    description: str
    build: Callable[[float | None, str | None], Scenario]


def _mk(name, desc, board, traj_fn, **kw):
    def build(duration=None, board_override=None):
        b = board_override or board
        rate = THESIS_RATE_HZ if b == "thesis" else kw.get("rate", MEMS_RATE_HZ)
        return Scenario(name, desc, traj_fn(duration), b, rate, **{k: v for k, v in kw.items() if k != "rate"})
    return Preset(name, desc, build)


PRESETS: dict[str, Preset] = {p.name: p for p in [
    _mk("thesis-walk", "thesis board in the hand, 10 m along x and back in 38 s; fixes at 0 s, 16 s (x = 10 m) "
        "and the end", "thesis", lambda d: thesis_walk_trajectory(d or 38.0),
        temperature=Constant(26.48), reference_times=(0.0, 16.0)),
    _mk("thesis-walk-mems", "the thesis walk with a modern MEMS IMU at 100 Hz", "mems",
        lambda d: thesis_walk_trajectory(d or 38.0), temperature=Constant(26.48), reference_times=(0.0, 16.0)),
    _mk("trolley", "trolley (level, smooth) once round a 20 x 8 m corridor loop at ~1 m/s, thesis board",
        "thesis", lambda d: _single_leg("trolley", _corner_path((18.0, 6.0, 18.0, 6.0), 1.0, 0.5), d or 60.0, Motion()),
        reference_times=(0.0,)),
    _mk("trolley-line", "level trolley pushed 20 m east and pulled back without turning (constant orientation: "
        "the parallel board), thesis board; fixes at 0 s, 20 s (far end) and the end", "thesis",
        lambda d: trolley_line_trajectory(d or 40.0), reference_times=(0.0, 20.0)),
    _mk("circle", "walking two laps of a 5 m radius circle at 1.2 m/s, board in the hand, thesis board",
        "thesis", lambda d: circle_trajectory(duration=d), reference_times=(0.0,)),
    _mk("rectangle", "running one lap of a 400 m sports track, thesis board; 1 Hz GNSS (2.5 m) with an outage "
        "40-70 s", "thesis", lambda d: _single_leg("rectangle", _track_path(), d or 106.0, running(), ramp=3.0),
        reference_times=(0.0,), gnss={"period": 1.0, "sigma": 2.5, "outages": [(40.0, 70.0)]}),
    _mk("figure-eight", "walking a figure-eight of two 4 m circles past a steel door, modern MEMS 100 Hz",
        "mems", lambda d: _single_leg("figure-eight", Path(16 * np.pi, start=(0, 0, 0), bends=[
            Ramp(0.0, 8 * np.pi, 2 * np.pi, 0.5), Ramp(8 * np.pi, 8 * np.pi, -2 * np.pi, 0.5)]), d or 50.0, walking()),
        reference_times=(0.0,), magnetometer=MagnetometerModel(patches=(_steel_door(),))),
    _mk("stairs", "walking up three floors (six flights, 180-degree landing turns), thesis board; a fix on "
        "every floor", "thesis", lambda d: _stairs_trajectory(duration=d),
        reference_times=(0.0, 16.0, 30.0), temperature=TempRamp(25.88, 24.0, 0.0, 60.0)),
    _mk("car", "car, 50 km/h, 1.2 km with two turns and hills, modern MEMS 100 Hz; 1 Hz GNSS with a tunnel "
        "outage 30-60 s", "mems", _car_trajectory, reference_times=(0.0,),
        gnss={"period": 1.0, "sigma": 2.5, "outages": [(30.0, 60.0)]},
        magnetometer=MagnetometerModel(hard_iron_ut=(12.0, -8.0, 20.0),
                                       soft_iron=((1.05, 0.02, 0.0), (0.02, 0.97, 0.01), (0.0, 0.01, 1.0)))),
    _mk("foot", "foot-mounted IMU, two laps of a 10 x 5 m rectangle; stance phases with zero velocity; "
        "modern MEMS 200 Hz", "mems", _foot_trajectory, rate=200.0, reference_times=(0.0,)),
    _mk("free-path", "walking a free path through six waypoints, phone magnet attached 20-25 s, MEMS 100 Hz",
        "mems", _free_path_trajectory, reference_times=(0.0,),
        magnetometer=MagnetometerModel(magnets=(AttachedMagnet(20.0, 25.0, (30.0, -10.0, 5.0)),))),
] + [
    _mk(f"walker-{w}-{c}", f"walker {w} ({WALKERS[w][0]:g} steps/s of {WALKERS[w][1]:g} m), phone "
        f"{'in the hand' if c == 'hand' else 'swinging in the hand' if c == 'swinging' else 'in a trouser pocket'}"
        ", 5 min on an indoor route with U-turns, modern MEMS 100 Hz; a fix every 30 s", "mems",
        lambda d, w=w, c=c: walker_trajectory(w, c, d or 300.0), reference_times=tuple(np.arange(0.0, 300.0, 30.0)))
    for w in WALKERS for c in CARRIES
]}


def scenario(name: str, duration: float | None = None, board: str | None = None) -> Scenario:
    if name not in PRESETS:
        raise KeyError(f"no preset {name!r}; presets are {', '.join(PRESETS)}")
    return PRESETS[name].build(duration, board)


# presets that are not a board on a Trajectory: a function of the seed giving the recording, fixes and truth
from .dive import whale_dive  # noqa: E402

ANIMAL_PRESETS: dict[str, Callable[..., Any]] = {
    "whale-dive": whale_dive,  # tag on a diving whale: acc + mag 5 Hz, depth 1 Hz, GPS at the surface only
}
