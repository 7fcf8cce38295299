"""BROAD benchmark trials (Laidig et al., Data 6(7):72, 2021; CC BY 4.0): one HDF5 file per trial.

Datasets `imu_acc` (m/s^2), `imu_gyr` (rad/s), `imu_mag` (uT), N x 3 in the IMU body frame;
`opt_quat` (N x 4, w x y z, body to ENU) and `opt_pos` (N x 3, m) from optical motion capture, NaN
during occlusions; `movement` (bool, the samples the benchmark scores); attribute `sampling_rate` (Hz).
All on one clock: sample i is at t = i / sampling_rate.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import FormatError
from ..model import Channel, Dataset, Recording, Reference
from . import check_on_bad_line, register

_HDF5_MAGIC = b"\x89HDF\r\n\x1a\n"
_SHAPES = {"imu_acc": 3, "imu_gyr": 3, "imu_mag": 3, "opt_quat": 4, "opt_pos": 3, "movement": None}


def _sniff(path: Path) -> bool:
    try:
        with open(path, "rb") as f:
            if f.read(8) != _HDF5_MAGIC:
                return False
        import h5py

        with h5py.File(path, "r") as h:
            return "imu_acc" in h and "imu_gyr" in h and "sampling_rate" in h.attrs
    except Exception:  # sniffing must never raise
        return False


def _trial_description(path: Path) -> dict | None:
    """The trial's entry in `trials.json` beside the file (description and groups), if there is one."""
    tj = path.with_name("trials.json")
    if not tj.is_file():
        return None
    try:
        trials = json.loads(tj.read_text(encoding="utf-8"))["trials"]
    except (ValueError, KeyError, TypeError) as e:
        raise FormatError(tj, f"not the BROAD trials.json ({e})") from None
    return trials.get(path.stem)


@register("broad", "BROAD benchmark trial (HDF5): IMU acc/gyr/mag with optical position and attitude", _sniff)
def read_broad(path: str | Path, *, on_bad_line: str = "strict") -> Dataset:
    """Read a BROAD trial: Recording (accelerometer, gyroscope, magnetometer, movement) and Reference
    (optical position and quaternion, NaN where occluded; NaN counts in the reference metadata).
    `on_bad_line` is accepted for a uniform interface; HDF5 arrays have no lines to skip."""
    import h5py

    path = Path(path)
    check_on_bad_line(on_bad_line)
    try:
        h = h5py.File(path, "r")
    except OSError as e:
        raise FormatError(path, f"not a readable HDF5 file ({e})") from None
    with h:
        arrays = {}
        for name, width in _SHAPES.items():
            if name not in h:
                raise FormatError(path, f"HDF5 dataset {name!r} is missing (datasets: {', '.join(sorted(h))})",
                                  field=name)
            a = h[name][()]
            want = (len(a), width) if width else (len(a),)
            if a.ndim == 0 or a.shape != want:
                raise FormatError(path, f"HDF5 dataset {name!r} has shape {a.shape}, expected "
                                  f"{('N', width) if width else ('N',)}", field=name)
            arrays[name] = a
        if "sampling_rate" not in h.attrs:
            raise FormatError(path, "attribute 'sampling_rate' (Hz) is missing", field="sampling_rate")
        rate = float(h.attrs["sampling_rate"])
        info = h.attrs.get("info")
    if not np.isfinite(rate) or rate <= 0:
        raise FormatError(path, f"sampling_rate must be a positive number of Hz, got {rate}", field="sampling_rate")
    n = len(arrays["imu_acc"])
    for name, a in arrays.items():
        if len(a) != n:
            raise FormatError(path, f"HDF5 dataset {name!r} has {len(a)} samples, imu_acc has {n}", field=name)
    for name in ("imu_acc", "imu_gyr", "imu_mag"):
        bad = np.flatnonzero(~np.isfinite(arrays[name]).all(axis=1))
        if bad.size:
            raise FormatError(path, f"HDF5 dataset {name!r} is not finite at sample {bad[0]} "
                              f"({bad.size} samples in all)", field=name)

    t = np.arange(n, dtype=np.float64) / rate
    movement = arrays["movement"].astype(bool)
    channels = {
        "accelerometer": Channel("accelerometer", arrays["imu_acc"], "m/s^2", ("x", "y", "z")),
        "gyroscope": Channel("gyroscope", arrays["imu_gyr"], "rad/s", ("x", "y", "z")),
        "magnetometer": Channel("magnetometer", arrays["imu_mag"], "uT", ("x", "y", "z")),
        # 1 where the benchmark scores the sample (movement phase), 0 in the rest phases
        "movement": Channel("movement", movement.astype(np.float64), "bool"),
    }
    pos, quat = arrays["opt_pos"].astype(np.float64), arrays["opt_quat"].astype(np.float64)
    nan_pos = int(np.isnan(pos).any(axis=1).sum())
    nan_quat = int(np.isnan(quat).any(axis=1).sum())
    meta = {
        "source": str(path), "format": "broad", "trial": path.stem, "sampling_rate_hz": rate,
        "time_base": f"t = sample index / sampling_rate ({rate:g} Hz)",
        "n_movement_samples": int(movement.sum()), "bad_lines": [], "n_bad_lines": 0,
        "reference_n_nan_position": nan_pos, "reference_n_nan_quaternion": nan_quat,
        # each gyro sample is the mean rate over the interval it ends (VQF's convention, by the
        # benchmark's authors; measured: a trapezoid of two samples, half a sample late, scores
        # 2.3° instead of 1.6° offline on the 1400 °/s trial 07)
        "rate_timing": "interval-end",
    }
    if info is not None:
        meta["info"] = info.decode() if isinstance(info, bytes) else str(info)
    trial = _trial_description(path)
    if trial is not None:
        meta["description"] = trial.get("description")
        meta["groups"] = list(trial.get("groups", []))
    ref = Reference(t=t.copy(), position=pos, quaternion=quat, frame_name="ENU",
                    metadata={"source": "optical motion capture (BROAD opt_pos, opt_quat)",
                              "n_nan_position": nan_pos, "n_nan_quaternion": nan_quat})
    notes = [f"reference: {nan_pos} samples without position and {nan_quat} without attitude (occlusions)"]
    return Dataset(recording=Recording(t, channels, meta), reference=ref, notes=notes)
