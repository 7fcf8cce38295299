"""Writers of simulated sensor data: the thesis board's hex log (12 uppercase unpadded hex counts,
CRLF, no time stamps — DIGEST "The sensor board") and the generic IMU CSV of a modern MEMS IMU.

SI → counts for the thesis board is the exact inverse of `readers/board_log.py`:
  reader: compensated = raw·(1 + c·(T_counts − T_cal)); SI = sign·(compensated − zero)·scale,
  writer: raw = (zero + SI/(sign·scale)) / (1 + c·(T_counts − T_cal)), rounded, clipped to 0..4095,
so the reader's compensation undoes the simulated drift to within one count's rounding.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.signal import lfilter

from ..board import BoardDescription
from ..errors import NavinterpError

# Magnetometer gain of the thesis board, µT per count. The board's amplifier is undocumented; the
# listing sample's z reading (0x7CC) is 572 counts from the Table 4.3 offset, about the vertical field
# of Zurich (43 µT) on a level board: ~0.076 µT per count, rounded to 0.08 (assumption).
MAG_UT_PER_COUNT = 0.08
# Gas channels (cols 8, 9): the listing sample's levels 0x224, 0x269, wandering slowly (AR(1) with a
# 20 s time constant and 5 counts std; assumed — navinterp does not use them).
GAS_LEVELS = (0x224, 0x269)
GAS_STD_COUNTS = 5.0
GAS_TAU_S = 20.0
# Temperature sensor noise (AD22103 output noise and ADC; assumed), counts.
TEMPERATURE_NOISE_COUNTS = 0.3


def ad22103_counts(celsius: np.ndarray, board: BoardDescription) -> np.ndarray:
    """The inverse of the reader's AD22103 transfer: V = (0.25 V + 28 mV/°C·T)·Vs/3.3 + ground."""
    s = board.temperature
    if s is None:
        raise NavinterpError(f"board {board.source} has no temperature sensor; the board-log writer needs one")
    v = (0.25 + 0.028 * np.asarray(celsius)) * s.supply_v / 3.3 + s.ground_offset_v
    return v / board.volts_per_count


def thesis_counts(
    accel: np.ndarray, gyro: np.ndarray, mag_ut: np.ndarray, temperature_c: np.ndarray,
    rng: np.random.Generator, rate_hz: float, board: BoardDescription | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(N, 12) integer counts in file column order from body-frame SI values (m/s², rad/s, µT, °C),
    and the temperature in (unrounded) counts that drove the drift."""
    board = board or BoardDescription.thesis()
    n = len(accel)
    counts = np.zeros((n, board.n_columns), dtype=np.int64)
    t_counts = ad22103_counts(temperature_c, board)
    assert board.temperature is not None  # ad22103_counts checked it
    t_meas = t_counts + TEMPERATURE_NOISE_COUNTS * rng.standard_normal(n)
    counts[:, board.temperature.column - 1] = np.clip(np.rint(t_meas), 0, board.adc_max)
    t_cal = board.temperature.calibration_counts
    for name, si, scale in (("accelerometer", accel, None), ("gyroscope", gyro, None),
                            ("magnetometer", mag_ut, MAG_UT_PER_COUNT)):
        s = board.sensors[name]
        per_count = scale or s.scale_si_per_count
        comp = np.asarray(s.zero_counts) + si / (np.asarray(s.signs) * per_count)
        # the physical drift depends on the true temperature; the reader only sees it quantized
        raw = comp / (1.0 + s.temperature_coefficient * (t_counts - t_cal))[:, None]
        for k, c in enumerate(s.columns):
            counts[:, c - 1] = np.clip(np.rint(raw[:, k]), 0, board.adc_max)
    phi = np.exp(-1.0 / (GAS_TAU_S * rate_hz))
    for level, c in zip(GAS_LEVELS, board.extra_columns.get("gas", ()), strict=False):
        w = rng.standard_normal(n) * GAS_STD_COUNTS * np.sqrt(1 - phi**2)
        w[0] /= np.sqrt(1 - phi**2)  # stationary start
        g = lfilter([1.0], [1.0, -phi], w)
        counts[:, c - 1] = np.clip(np.rint(level + g), 0, board.adc_max)
    return counts, t_counts


_HEX_DIGITS = np.frombuffer(b"0123456789ABCDEF", dtype=np.uint8)


def _board_log_bytes(counts: np.ndarray) -> bytes:
    """The log text of (n, k) counts, built with array operations (a 37-hour log has 10⁷ lines)."""
    v = counts.astype(np.int64)
    digits = 1 + (v >= 16) + (v >= 256)  # uppercase hex without padding
    width = digits + 1
    width[:, -1] += 1  # the last field is followed by CRLF, the others by a comma
    field_end = np.cumsum(width, axis=1)
    row_start = np.concatenate([[0], np.cumsum(field_end[:, -1])[:-1]])
    start = row_start[:, None] + field_end - width  # first byte of each field
    buf = np.full(int(field_end[:, -1].sum()), ord(","), dtype=np.uint8)
    for place in range(3):  # hex digit `place` from the right, present where digits > place
        has = digits > place
        pos = start + digits - 1 - place
        buf[pos[has]] = _HEX_DIGITS[(v[has] >> (4 * place)) & 0xF]
    line_end = row_start + field_end[:, -1]
    buf[line_end - 2] = ord("\r")
    buf[line_end - 1] = ord("\n")
    return buf.tobytes()


def write_board_log(path: str | Path, counts: np.ndarray, block: int = 500_000) -> None:
    """One line per sample: uppercase hex without padding, comma-separated, CRLF."""
    from ..export.atomic import atomic_write

    with atomic_write(path) as tmp, open(tmp, "wb") as f:
        for i in range(0, len(counts), block):
            f.write(_board_log_bytes(np.asarray(counts[i:i + block])))


IMU_CSV_HEADER = ("t[s],acc_x[m/s^2],acc_y[m/s^2],acc_z[m/s^2],gyr_x[rad/s],gyr_y[rad/s],gyr_z[rad/s],"
                  "mag_x[uT],mag_y[uT],mag_z[uT],temp[degC]")


def write_imu_csv(path: str | Path, t, accel, gyro, mag_ut, temperature_c) -> None:
    """The generic IMU CSV layout (header above, %.17g: every float64 round-trips exactly)."""
    data = np.column_stack([t, accel, gyro, mag_ut, temperature_c])
    from ..export.atomic import atomic_write

    with atomic_write(path) as tmp:
        np.savetxt(tmp, data, fmt="%.17g", delimiter=",", header=IMU_CSV_HEADER, comments="")
