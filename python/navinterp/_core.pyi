"""Type stubs of the Rust extension `navinterp._core` (crates/navinterp-py).

Arrays cross as NumPy arrays: an `NDArray[np.float64]` argument must be a float64 array (most must
be C-contiguous, see each function); a `_Floats` argument is any sequence of floats (a list, a
tuple or a 1-D array), converted on the way in. Frames: body = the sensor axes; ENU = east, north,
up (the navigation frame); quaternions are (w, x, y, z), body → ENU.
"""

from collections.abc import Callable, Sequence
from os import PathLike
from typing import Any, Final

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "ADC_MAX",
    "BOARD_LOG_COLUMNS",
    "BoardLogError",
    "ad22103_celsius",
    "attitude_error_columns",
    "attitude_filter",
    "attitude_realtime",
    "attitude_smoother",
    "block_average",
    "compensate_linear",
    "convert_triad",
    "double_integration_path",
    "double_integration_rows",
    "gyro_rate_corrected",
    "magnetic_disturbance",
    "midpoint_values",
    "navigation_filter",
    "parse_board_log",
    "rest_at_start",
    "rotate_vectors",
    "static_offset",
    "still_masks",
    "still_offsets",
    "strapdown",
    "strapdown_attitude",
]

_F64 = NDArray[np.float64]
_Bool = NDArray[np.bool_]
_Floats = Sequence[float] | NDArray[np.floating[Any]]

ADC_MAX: Final[int]
"""Largest count of the thesis board's 12-bit ADC (4095)."""
BOARD_LOG_COLUMNS: Final[int]
"""Columns of a thesis board-log line (12)."""

class BoardLogError(ValueError):
    """Malformed thesis board log; `args` = (message, bad_lines) with bad_lines a list of
    (1-based line number, reason, truncated: "first", "last" or None)."""

def parse_board_log(
    path: str | PathLike[str], skip: bool = False, progress: Callable[[int, int], object] | None = None
) -> dict[str, Any]:
    """Parse a thesis board log. Returns a dict with `counts` (N×12 uint16, file column order),
    `line_numbers` (N uint64, 1-based), `bad_lines` [(line, reason, truncated)], `n_bad_lines`,
    `n_lines`, `n_bytes`, `saturated` (12 ints). `skip`: drop malformed lines (else raise);
    `progress(bytes_done, bytes_total)` is called as the file is read. Raises
    `BoardLogError(message, bad_lines)`, `OSError`."""

def ad22103_celsius(counts: _F64, volts_per_count: float, ground_offset_v: float, supply_v: float) -> _F64:
    """AD22103 temperature (°C, N) from ADC counts (N)."""

def compensate_linear(values: _F64, temperature: _F64, coefficient: float, reference: float) -> None:
    """a_corr = coefficient·(T − reference)·a + a, in place, for a C-contiguous N×K float64 array
    `values` and N temperatures (°C; `coefficient` in 1/°C, `reference` in °C)."""

def convert_triad(
    counts: NDArray[np.uint16],
    columns: Sequence[int],
    zero: _Floats,
    scale: _Floats,
    matrix: _F64 | None = None,
    temperature_column: int | None = None,
    coefficient: float = 0.0,
    reference: float = 0.0,
) -> _F64:
    """One three-axis sensor's counts (columns of the N×K uint16 `counts`, 0-based) to values:
    temperature compensation with the raw counts of `temperature_column`, zero subtraction, the
    optional 3×3 `matrix`, then `scale` (sign × unit per count). Returns N×3 float64 (body axes)."""

def block_average(values: _F64, block: int) -> _F64:
    """Mean of each block of `block` rows of (N, K) `values`; a final partial block is the mean of
    its rows. Returns (ceil(N / block), K)."""

def strapdown(
    t: _F64,
    gyro: _F64,
    accel: _F64,
    q0: _Floats,
    v0: _Floats,
    p0: _Floats,
    gravity: _Floats = ...,
    window: int = 6,
) -> tuple[_F64, _F64, _F64]:
    """Strapdown integration (RK4, quintic midpoint interpolation) of body-frame angular rate
    `gyro` (N×3, rad/s) and specific force `accel` (N×3, m/s²) sampled at `t` (N, s), from the
    initial attitude `q0` (w, x, y, z; body → ENU), velocity `v0` (m/s) and position `p0` (m);
    `gravity` (m/s², ENU; default (0, 0, −9.80665)). Returns (q N×4, v N×3 m/s, p N×3 m) in ENU."""

def strapdown_attitude(
    t: _F64,
    gyro: _F64,
    q0: _Floats,
    window: int = 6,
    midpoints: _F64 | None = None,
    offset_knots: _F64 | None = None,
    offsets: _F64 | None = None,
    misalignment: _F64 | None = None,
) -> tuple[_F64, _F64]:
    """The attitude alone from body angular rate `gyro` (N×3, rad/s, C-contiguous) at `t` (N, s)
    from `q0` (w, x, y, z; body → ENU): (q N×4, rotation matrices N×3×3 body → ENU). `midpoints`
    ((N−1)×3): the rates at the interval midpoints, if had already (`midpoint_values`). A gyro
    calibration, if given, is applied to the samples and midpoints first: ω = (I − M)(ω_m − b(t)),
    b linear between `offset_knots` (K, s) with values `offsets` (K×3, rad/s), M `misalignment`
    (3×3)."""

def gyro_rate_corrected(
    t: _F64, gyro: _F64, offset_knots: _F64, offsets: _F64, misalignment: _F64 | None = None
) -> _F64:
    """A gyro calibration applied to the samples (N×3, rad/s, body): (I − M)(ω_m − b(t)), b linear
    between `offset_knots` (K, s) with values `offsets` (K×3, rad/s), M `misalignment` (3×3, none:
    0)."""

def rotate_vectors(rotation: _F64, v: _F64) -> _F64:
    """C_k·v_k for rotation matrices `rotation` (N×3×3) and vectors `v` (N×3); C-contiguous."""

def midpoint_values(t: _F64, x: _F64, window: int = 6) -> _F64:
    """The values of `x` (N×3) at the midpoints of the sample intervals of `t` (N, s) ((N−1)×3), by
    the Lagrange interpolation through `window` samples that the strapdown integration uses."""

def double_integration_rows(
    t: _F64, accel: _F64, attitude: _F64 | None, eval: _F64
) -> tuple[_F64, _F64, _F64]:
    """Design rows of the linear double-integration model at sorted times `eval` (s): returns
    (P, V, tau) with P, V of shape (M, 3, 12) — position (m) and velocity (m/s) per unknown
    [σ (3), c (3), s0 (3), v0 (3)] — and tau = eval − t[0] (M, s). `accel` is the centered specific
    force (N×3, m/s², body); `attitude` (N×4, w x y z, body → ENU) or None for a parallel board."""

def double_integration_path(
    t: _F64,
    accel: _F64,
    attitude: _F64 | None,
    x: _Floats,
    covariance: _F64 | None = None,
    gravity: _Floats = ...,
    sigma_stride: int = 1,
    noise_fix_times: _F64 | None = None,
    noise_density: float = 0.0,
) -> tuple[_F64, _F64, _F64]:
    """The path of the linear double-integration model for unknowns `x` (12) at every sample:
    (position 3×N m, velocity 3×N m/s, position σ 3×N m from `covariance` (12×12), NaN without
    it), axis-major (each axis contiguous; `.T` gives N×3 views); σ propagated every
    `sigma_stride` samples and interpolated between, plus the white-noise term density²·τ³/3 of
    `noise_density` ((m/s²)/√Hz) with τ the time (s) to the nearest of the sorted
    `noise_fix_times`. `gravity` in m/s² (ENU; default (0, 0, −9.80665))."""

def attitude_error_columns(
    t: _F64,
    rotation: _F64,
    force: _F64,
    rate: _F64,
    bases: Sequence[tuple[int, int, int, float, float]],
    times: _F64,
    samples: Sequence[int],
    directions: _F64 | None = None,
) -> tuple[_F64, _F64, _F64]:
    """Columns of small attitude errors (see `navinterp.estimate.attitude_errors`): per unknown, its
    position (m) and velocity (m/s) effect at sorted `times` (s; (M, 3, P) each) and its ψ (rad) at
    sorted sample indices `samples` ((K, 3, P); with `directions` (K, 3), ψ along each: (K, 1, P)).
    `rotation` (N, 3, 3) body → navigation, `force` (N, 3) navigation frame (m/s²), `rate` (N, 3)
    body (rad/s). Each unknown is (kind, axis, rate_axis, start, end): kind 0 initial error about
    navigation `axis`, 1 gyro offset on body `axis`, 2 its sensitivity to the rate about
    `rate_axis`, 3 an offset change ramping from `start` to `end` (s)."""

def attitude_realtime(
    t: _F64,
    gyro: _F64,
    accel: _F64,
    mag: _F64 | None,
    mag_weight: _F64 | None,
    q0: _Floats,
    b0: _Floats,
    tau_acc: float = 3.0,
    tau_mag: float = 20.0,
    tau_bias: float = 100.0,
    gravity: float = 9.80665,
    acc_tolerance: float = 1.0,
    declination: float = 0.0,
    bias_limit: float = 0.2,
    rest_gyro: float = 0.03490658503988659,
    rest_acc: float = 0.5,
    rest_time: float = 1.5,
    mag_norm_tol: float = 0.1,
    mag_dip_tol: float = 0.17453292519943295,
    tau_mag_ref: float = 20.0,
    mag_new_time: float = 20.0,
    mag_new_min_turn: float = 1.0,
    min_horizontal: float = 0.05,
) -> tuple[_F64, _F64, _F64, _F64, _Bool]:
    """The real-time (causal) attitude filter: inputs as `attitude_filter`; time constants in s,
    `acc_tolerance`/`rest_acc` in m/s², `rest_gyro` and `bias_limit` in rad/s, `mag_dip_tol`,
    `mag_new_min_turn` and `declination` in rad, `mag_norm_tol` relative. Returns (q N×4 body →
    ENU, bias N×3 rad/s, acc_weight N, mag_weight N, rest N bool)."""

def magnetic_disturbance(
    t: _F64,
    mag: _F64,
    q_gyro: _F64,
    expected_norm: float | None = None,
    expected_dip_deg: float | None = None,
    window_s: float = 1.0,
    rate_tol_deg_s: float = 6.0,
    rate_rel_tol: float = 0.1,
    norm_tol: float = 0.05,
    dip_tol_deg: float = 4.0,
    persist_s: float = 0.5,
    margin_s: float = 0.5,
) -> tuple[_Bool, NDArray[np.uint8], _F64, _F64, _F64, float, float]:
    """Magnetic disturbance detection over whole arrays (`detect_magnetic_disturbance`): `mag`
    N×3 body, `q_gyro` N×4 body → ENU without the magnetometer. Returns (mask, reason bits,
    heading-rate difference °/s, norm, dip °, expected norm, expected dip °)."""

def rest_at_start(
    t: _F64,
    gyro: _F64,
    accel: _F64,
    window_s: float = 0.25,
    gyro_std_max: float = 0.03,
    accel_std_max: float = 0.2,
    max_seconds: float | None = None,
) -> int:
    """The number of samples of the initial rest (`navinterp.attitude.tilt.rest_at_start`)."""

def still_offsets(
    t: _F64,
    gyro: _F64,
    accel: _F64,
    still: _Bool,
    min_still_s: float = 0.3,
) -> tuple[_F64, _F64, _F64 | None]:
    """The still segments' tilt-corrected gyro offsets: (t_mid K s, offset K×3 rad/s, the offset
    interpolated at every sample N×3 rad/s — linear between the mid-times, constant outside — or
    None without segments)."""

def static_offset(t: _F64, gyro: _F64, accel: _F64 | None = None) -> tuple[list[float], list[float], list[float]]:
    """The gyro offset of a still stretch (`navinterp.attitude.tilt.static_gyro_offset`): (offset,
    standard error, per-axis std ddof 1), rad/s; tilt-corrected when `accel` is given."""

def attitude_filter(
    t: _F64,
    gyro: _F64,
    accel: _F64,
    mag: _F64 | None,
    mag_weight: _F64 | None,
    q0: _Floats,
    b0: _Floats,
    kp_acc: float = 0.1,
    kp_mag: float = 0.1,
    ki_acc: float = 0.002,
    ki_mag: float = 0.002,
    acc_tolerance: float = 2.0,
    gravity: float = 9.80665,
    declination: float = 0.0,
    bias_limit: float = 0.2,
    min_horizontal: float = 0.05,
) -> tuple[_F64, _F64, _F64]:
    """The gyro-aided attitude filter (explicit complementary filter with gyro-offset estimation,
    heading-only magnetometer correction). `t` (N, s), `gyro` (N×3, rad/s, body), `accel` (N×3,
    m/s², body), `mag` (N×3, body, any unit) or None, `mag_weight` (N, 0..1) or None, `q0` (w, x,
    y, z; body → ENU), `b0` (rad/s). Gains in 1/s (kp_*) and 1/s² (ki_*), `acc_tolerance` and
    `gravity` in m/s², `declination` in rad east of north, `bias_limit` in rad/s. Returns (q N×4
    body → ENU, bias N×3 rad/s, acc_weight N)."""

def still_masks(
    t: _F64, gyro: _F64, accel: _F64, window: float = 0.5, acc_std_max: float = 0.1, gyro_std_max: float = 0.04
) -> tuple[_Bool, _Bool]:
    """Still-period flags: (acc_still N bool, still N bool) — the std of |a| (m/s²) and the root of
    the summed per-axis rate variances (rad/s) over a centred `window` (s) below the limits."""

def attitude_smoother(
    t: _F64,
    gyro: _F64,
    accel: _F64,
    mag: _F64 | None,
    mag_weight: _F64 | None,
    acc_still: _Bool,
    bias: _F64 | None,
    q0: _Floats,
    b0: _Floats,
    kp_still: float = 3.0,
    eps: float = 0.5,
    kp_acc: float = 0.0,
    kp_mag: float = 0.1,
    ki_acc: float = 0.0,
    ki_mag: float = 0.0,
    acc_tolerance: float = 2.0,
    gravity: float = 9.80665,
    declination: float = 0.0,
    bias_limit: float = 0.2,
    min_horizontal: float = 0.05,
) -> tuple[_F64, _F64, _F64, _F64, _F64, _F64]:
    """Forward–backward smoothed attitude. Arguments as `attitude_filter`, plus `acc_still` (N
    bool, required), `bias` (N×3 rad/s known offsets, or None), `kp_still` (1/s), `eps` (s).
    Returns (q, q_forward, q_backward N×4 body → ENU, bias_forward, bias_backward N×3 rad/s,
    weight_backward N)."""

def navigation_filter(
    t: _F64,
    gyro: _F64,
    accel: _F64,
    fix_t: _F64,
    fix_position: _F64,
    fix_sigma: _F64,
    velocity_t: _F64,
    velocity: _F64,
    velocity_sigma: _F64,
    q0: _Floats,
    v0: _Floats,
    p0: _Floats,
    accel_bias0: _Floats,
    gyro_bias0: _Floats,
    sigma0: _Floats,
    *,
    zero_velocity: _Bool | None = None,
    at_rest: _Bool | None = None,
    nonholonomic: _Bool | None = None,
    gravity: _Floats = ...,
    earth_rate: _Floats = ...,
    noise: _Floats = ...,
    epoch_interval: float = 0.05,
    lever_arm: _Floats = ...,
    time_offset: float = 0.0,
    gate: _Floats = ...,
    fix_gate: _Floats = ...,
    gate_release: int = 0,
    zero_velocity_sigma: float = 0.01,
    zero_rate_sigma: float = 0.0,
    nonholonomic_sigma: float = 0.1,
    vehicle_axes: _F64 | None = None,
    magnetometer: _F64 | None = None,
    magnetometer_use: _Bool | None = None,
    magnetic_reference: float = ...,
    magnetic_sigma: float = 0.1,
    smooth: bool = True,
    forward_output: bool = False,
    scale_factors: bool = False,
    temperature_coefficients: bool = False,
    temperature: _F64 | None = None,
    calibration0: _Floats | None = None,
    body_speed: _F64 | None = None,
    body_speed_sigma: _F64 | None = None,
    misalignment: bool = False,
    time_offset_state: bool = False,
    time_offset_walk: float = 0.0,
) -> dict[str, Any]:
    """The error-state Kalman filter forward and (with `smooth`) the Rauch–Tung–Striebel smoother
    backward over IMU samples `t` (N, s), `gyro` (N×3, rad/s) and `accel` (N×3, m/s²), body frame.

    Position fixes: `fix_t` (M, s), `fix_position` (M×3, m ENU, NaN = axis unknown), `fix_sigma`
    (M×3, m); velocity fixes likewise (m/s). Masks per sample: `zero_velocity`, `at_rest` (zero
    angular rate), `nonholonomic`. Initial state: `q0` (w, x, y, z body → ENU), `v0` (m/s), `p0`
    (m), biases `accel_bias0` (m/s²) and `gyro_bias0` (rad/s), `sigma0` (15: position m, velocity
    m/s, attitude rad, accelerometer bias m/s², gyro bias rad/s). `gravity` (m/s², ENU; default
    (0, 0, −9.80665)), `earth_rate` (rad/s, ENU; default 0). `noise` = (accelerometer m/s²/√Hz,
    gyro rad/s/√Hz, accelerometer bias walk m/s²/√s, gyro bias walk rad/s/√s, and optionally the
    accelerometer and gyro bias correlation times s for Gauss–Markov biases (omitted or ∞: random
    walks); default (1e-3, 1e-4, 1e-4, 1e-5)). `epoch_interval` (s), `lever_arm` (m, body, IMU to fix antenna),
    `time_offset` (s, added to the fix times). `gate`, `fix_gate`: χ² bounds for 1, 2, 3 rows of
    the constraints and velocity fixes, and of the position fixes (default ∞: no gate);
    `gate_release`: after so many position fixes rejected in a row the next is applied.
    `zero_velocity_sigma`, `nonholonomic_sigma` (m/s), `zero_rate_sigma` (rad/s).
    `vehicle_axes` (3×3): rows forward, lateral, vertical in the body frame. `magnetometer` (N×3,
    body, calibrated) with `magnetometer_use` (N, bool: undisturbed): heading updates toward
    `magnetic_reference` (rad, ENU angle of the field's horizontal direction; default π/2), σ
    `magnetic_sigma` (rad). Optional error states: `scale_factors` (accelerometer and gyro,
    fractions) and `temperature_coefficients` (of the biases, m/s²/K and rad/s/K; `temperature`
    (N): T − T_ref per sample, K), 3 + 3 each, and `misalignment` (the gyro's 6 cross-axis terms,
    rad; in the state's order m_xy, m_yz, m_zx, m_xz, m_yx, m_zy, m_ij the part of the rate about j
    that axis i reads), their σ appended to `sigma0` in that order and their start values in
    `calibration0` (12, or 18 with the misalignment m_xy, m_xz, m_yx, m_yz, m_zx, m_zy; default 0).
    `time_offset_state`: the clock offset's error state (1, last; its σ last in `sigma0`, s),
    started at `time_offset`, a random constant or a random walk of `time_offset_walk` (s/√s).
    `body_speed` with `body_speed_sigma` (N, m/s; NaN = none): the speed along row 0 of
    `vehicle_axes` (a walker's from the steps).

    Returns a dict of arrays: position, velocity, position_sigma (N×3), quaternion (N×4),
    forward_position and forward_position_sigma (N×3, with `forward_output`), epoch_t (E),
    epoch_sigma (E×S, S = 15, 21, 27 or 33 states, one more with the clock offset), epoch_accel_bias,
    epoch_gyro_bias (E×3; with the optional states also epoch_accel_scale, epoch_gyro_scale,
    epoch_accel_temperature, epoch_gyro_temperature, epoch_gyro_misalignment (E×6, m_xy, m_xz,
    m_yx, m_yz, m_zx, m_zy); with `time_offset_state` epoch_time_offset (E, s, smoothed),
    forward_time_offset and forward_time_offset_sigma (E, s, the forward filter's)),
    fixes / velocities (dicts per fix: sample (−1 = outside), innovation, nis, rows, accepted),
    zero_velocity, zero_rate, nonholonomic, magnetic_heading, body_speed (dicts of counts: applied,
    rejected, nis_sum, rows) and the fixes' log_likelihood (float)."""
