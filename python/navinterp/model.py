"""The data model: Recording (sensor channels on one time base), Fixes (known positions) and
Reference (truth trajectory, kept apart from fixes so that any subset of it can serve as fixes).

Frames: sensor channels are in the **body** frame of their board (axes named in `Channel.axes`);
positions are in a local **ENU** navigation frame (x east, y north, z up, metres) unless a
`LocalFrame` says otherwise. Times are seconds on the recording's time base; `epoch` (if known)
is the absolute time of t = 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .errors import NavinterpError

# Standard channel names and their internal (SI) units.
CHANNEL_UNITS = {
    "accelerometer": "m/s^2",
    "gyroscope": "rad/s",
    "magnetometer": "uT",
    "temperature": "degC",
    "depth": "m",
    "pressure": "Pa",
    "speed": "m/s",
}
VECTOR_CHANNELS = ("accelerometer", "gyroscope", "magnetometer")


def check_time(t: np.ndarray, what: str = "time") -> np.ndarray:
    """A strictly increasing, finite 1-D float64 time vector, or an error naming the first bad sample."""
    t = np.asarray(t, dtype=np.float64)
    if t.ndim != 1:
        raise NavinterpError(f"{what} must be one-dimensional, got shape {t.shape}")
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise NavinterpError(f"{what} is not finite at sample {bad[0]} ({bad.size} samples in all)")
    if t.size > 1:
        step = np.diff(t)
        back = np.flatnonzero(step <= 0)
        if back.size:
            i = back[0]
            raise NavinterpError(
                f"{what} is not strictly increasing: sample {i + 1} ({float(t[i + 1])!r} s) follows sample {i} "
                f"({float(t[i])!r} s); {back.size} such steps in all"
            )
    return t


# an interval longer than this many median sample intervals is a gap in the recording
GAP_FACTOR = 10.0


def time_gaps(t: np.ndarray, factor: float = GAP_FACTOR) -> np.ndarray:
    """Indices k of the intervals t[k] .. t[k+1] longer than `factor` median intervals (gaps)."""
    t = np.asarray(t, dtype=np.float64)
    if t.size < 3:
        return np.zeros(0, dtype=np.intp)
    dt = np.diff(t)
    return np.flatnonzero(dt > factor * float(np.median(dt)))


def gap_note(t: np.ndarray, factor: float = GAP_FACTOR) -> str | None:
    """One line on the recording's gaps (count, the longest with its time), or None without any."""
    gaps = time_gaps(t, factor)
    if not gaps.size:
        return None
    t = np.asarray(t, dtype=np.float64)
    dt = t[gaps + 1] - t[gaps]
    k = int(gaps[np.argmax(dt)])
    median = float(np.median(np.diff(t)))
    return (f"{gaps.size} gap{'s' if gaps.size > 1 else ''} in the recording longer than {factor:g}x the median "
            f"sample interval ({median:.6g} s); the longest {float(t[k + 1] - t[k]):.6g} s after sample {k} "
            f"(t = {float(t[k])!r} s): no samples there")


@dataclass
class Channel:
    """One sensor channel: `data` is (N,) or (N, len(axes)), in `unit`, axes of the body frame.

    `raw` keeps the values as they were read (ADC counts, or the file's own unit) beside the
    converted ones; `saturated` marks raw samples at the ADC rails.
    """

    name: str
    data: np.ndarray
    unit: str
    axes: tuple[str, ...] = ()
    raw: np.ndarray | None = None
    raw_unit: str | None = None
    saturated: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.data = np.asarray(self.data, dtype=np.float64)
        want = (len(self.axes),) if self.axes else ()
        if self.data.shape[1:] != want:
            raise NavinterpError(
                f"channel {self.name!r}: data shape {self.data.shape} does not fit axes {self.axes}"
            )
        if self.raw is not None and len(self.raw) != len(self.data):
            raise NavinterpError(f"channel {self.name!r}: raw has {len(self.raw)} samples, data {len(self.data)}")

    def __len__(self) -> int:
        return len(self.data)

    def select(self, index: np.ndarray | slice) -> Channel:
        """The channel at the selected samples (boolean mask, indices or slice), raw counts too."""
        return replace(
            self,
            data=self.data[index],
            raw=None if self.raw is None else self.raw[index],
            saturated=None if self.saturated is None else self.saturated[index],
        )


@dataclass
class RateStats:
    """Sample-rate statistics of a time vector (Hz and seconds)."""

    n_samples: int
    duration_s: float
    rate_hz: float
    median_dt_s: float
    dt_std_s: float
    min_dt_s: float
    max_dt_s: float

    @property
    def jitter_s(self) -> float:
        """The standard deviation of the sample intervals (s)."""
        return self.dt_std_s

    @classmethod
    def of(cls, t: np.ndarray) -> RateStats:
        """The statistics of the sample times `t` (s): rate (Hz) from the samples over the span,
        median, standard deviation, minimum and maximum of the intervals (s); NaN below 2 samples."""
        if t.size < 2:
            return cls(int(t.size), 0.0, float("nan"), float("nan"), float("nan"), float("nan"), float("nan"))
        dt = np.diff(t)
        duration = float(t[-1] - t[0])
        return cls(
            n_samples=int(t.size),
            duration_s=duration,
            rate_hz=(t.size - 1) / duration,
            median_dt_s=float(np.median(dt)),
            dt_std_s=float(np.std(dt)),
            min_dt_s=float(dt.min()),
            max_dt_s=float(dt.max()),
        )


@dataclass
class Recording:
    """Sensor channels sampled on one strictly increasing time vector `t` (seconds)."""

    t: np.ndarray
    channels: dict[str, Channel]
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.t = check_time(self.t, "recording time")
        for name, ch in self.channels.items():
            if len(ch) != len(self.t):
                raise NavinterpError(f"channel {name!r} has {len(ch)} samples, time has {len(self.t)}")

    def __len__(self) -> int:
        return len(self.t)

    def __getitem__(self, name: str) -> Channel:
        try:
            return self.channels[name]
        except KeyError:
            raise KeyError(f"no channel {name!r}; channels are {sorted(self.channels)}") from None

    def __contains__(self, name: str) -> bool:
        return name in self.channels

    @property
    def duration(self) -> float:
        """Last sample time minus first (s)."""
        return float(self.t[-1] - self.t[0]) if len(self.t) else 0.0

    def rate_stats(self) -> RateStats:
        """The sample-rate statistics of the recording's time vector (Hz, s)."""
        return RateStats.of(self.t)

    def select(self, index: np.ndarray | slice) -> Recording:
        """A recording of the selected samples (metadata shared)."""
        return Recording(self.t[index], {k: c.select(index) for k, c in self.channels.items()}, dict(self.metadata))

    def between(self, t0: float, t1: float) -> Recording:
        """The samples with t0 <= t <= t1."""
        lo, hi = np.searchsorted(self.t, [t0, t1], side="left")[0], np.searchsorted(self.t, t1, side="right")
        return self.select(slice(int(lo), int(hi)))


@dataclass
class LocalFrame:
    """A local ENU frame tangent to the WGS-84 ellipsoid at a geodetic origin (degrees, metres)."""

    lat0: float
    lon0: float
    h0: float = 0.0

    def __post_init__(self) -> None:
        # no silent wrap-around: latitude 100 is not 80, longitude 200 not -160
        if not (math.isfinite(self.lat0) and -90.0 <= self.lat0 <= 90.0):
            raise NavinterpError(f"origin latitude {self.lat0!r} deg is not a latitude (-90 .. 90)")
        if not (math.isfinite(self.lon0) and -180.0 <= self.lon0 <= 180.0):
            raise NavinterpError(f"origin longitude {self.lon0!r} deg is not a longitude (-180 .. 180)")
        if not math.isfinite(self.h0):
            raise NavinterpError(f"origin height {self.h0!r} m is not a finite number")

    def to_enu(self, lat: np.ndarray, lon: np.ndarray, h: np.ndarray) -> np.ndarray:
        """WGS-84 latitude, longitude (degrees) and ellipsoidal height (m) to (N, 3) east, north,
        up (m) about the origin."""
        import pymap3d  # well-kept geodesy: WGS-84 geodetic -> ENU via ECEF

        e, n, u = pymap3d.geodetic2enu(lat, lon, h, self.lat0, self.lon0, self.h0)
        return np.column_stack([e, n, u]).astype(np.float64)

    def to_geodetic(self, enu: np.ndarray) -> np.ndarray:
        """(N, 3) east, north, up (m) about the origin to (N, 3) WGS-84 latitude, longitude
        (degrees) and ellipsoidal height (m)."""
        import pymap3d

        lat, lon, h = pymap3d.enu2geodetic(enu[:, 0], enu[:, 1], enu[:, 2], self.lat0, self.lon0, self.h0)
        return np.column_stack([lat, lon, h]).astype(np.float64)


@dataclass
class Fixes:
    """Known positions at known times.

    `position` is (N, 3) in the navigation frame (metres; ENU unless `frame_name` says otherwise);
    NaN in a column means that axis is not known at that fix. `sigma` is the standard deviation per
    axis (N, 3), NaN where not given. `velocity`/`velocity_sigma` are optional (N, 3).
    `geodetic_origin` is set when the fixes came from latitude/longitude (ENU about that origin).
    `extra` holds per-fix columns of the source (quality flags, satellite counts, labels).
    """

    t: np.ndarray
    position: np.ndarray
    sigma: np.ndarray = None  # type: ignore[assignment]  # None given: NaN; always (N, 3) after __post_init__
    velocity: np.ndarray | None = None
    velocity_sigma: np.ndarray | None = None
    geodetic_origin: LocalFrame | None = None
    frame_name: str = "ENU"
    extra: dict[str, np.ndarray] = field(default_factory=dict)
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.t = check_time(self.t, "fix time")
        n = len(self.t)
        self.position = _as_n3(self.position, n, "fix position")
        self.sigma = np.full((n, 3), np.nan) if self.sigma is None else _as_n3(self.sigma, n, "fix sigma")
        if np.any(self.sigma <= 0):
            i = int(np.argwhere(self.sigma <= 0)[0][0])
            raise NavinterpError(f"fix {i} at t={self.t[i]} s has a standard deviation <= 0")
        if self.velocity is not None:
            self.velocity = _as_n3(self.velocity, n, "fix velocity")
        if self.velocity_sigma is not None:
            self.velocity_sigma = _as_n3(self.velocity_sigma, n, "fix velocity sigma")
        for k, v in self.extra.items():
            if len(v) != n:
                raise NavinterpError(f"fix column {k!r} has {len(v)} values for {n} fixes")

    def __len__(self) -> int:
        return len(self.t)

    def select(self, index: np.ndarray | slice) -> Fixes:
        """The fixes selected by a boolean mask, indices or a slice (frame, origin and metadata kept)."""
        return Fixes(
            t=self.t[index],
            position=self.position[index],
            sigma=self.sigma[index],
            velocity=None if self.velocity is None else self.velocity[index],
            velocity_sigma=None if self.velocity_sigma is None else self.velocity_sigma[index],
            geodetic_origin=self.geodetic_origin,
            frame_name=self.frame_name,
            extra={k: v[index] for k, v in self.extra.items()},
            metadata=dict(self.metadata),
        )

    def outside(self, t0: float, t1: float) -> np.ndarray:
        """Indices of fixes outside [t0, t1] (e.g. outside a recording)."""
        return np.flatnonzero((self.t < t0) | (self.t > t1))


@dataclass
class Reference:
    """A truth trajectory from a dataset: positions (N, 3, NaN where unknown), optionally attitude
    quaternions (N, 4, w x y z, body to navigation frame). Never used as fixes unless asked:
    `as_fixes()` turns a chosen subset into fixes, the rest stays for scoring."""

    t: np.ndarray
    position: np.ndarray | None = None
    quaternion: np.ndarray | None = None
    frame_name: str = "ENU"
    geodetic_origin: LocalFrame | None = None
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.t = check_time(self.t, "reference time")
        n = len(self.t)
        if self.position is not None:
            self.position = _as_n3(self.position, n, "reference position")
        if self.quaternion is not None:
            q = np.asarray(self.quaternion, dtype=np.float64)
            if q.shape != (n, 4):
                raise NavinterpError(f"reference quaternion must have shape ({n}, 4), got {q.shape}")
            self.quaternion = q

    def __len__(self) -> int:
        return len(self.t)

    def as_fixes(self, index: np.ndarray | slice, sigma: float | None = None) -> Fixes:
        """The reference positions at `index` (mask, indices or slice) as fixes in the reference's
        frame, with `sigma` (m, every axis) as their standard deviation (None: not given)."""
        if self.position is None:
            raise NavinterpError("this reference has no positions to make fixes from")
        pos = self.position[index]
        t = self.t[index]
        sig = None if sigma is None else np.full(pos.shape, float(sigma))
        return Fixes(t=t, position=pos, sigma=sig,  # type: ignore[arg-type]  # None: not given
                     geodetic_origin=self.geodetic_origin, frame_name=self.frame_name)


@dataclass
class Dataset:
    """What a reader returns: a recording, and the fixes and reference the file (set) holds."""

    recording: Recording
    fixes: Fixes | None = None
    reference: Reference | None = None
    notes: list[str] = field(default_factory=list)


def _as_n3(a: np.ndarray, n: int, what: str) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    if a.ndim == 2 and a.shape[1] == 2:  # planar: height unknown
        a = np.column_stack([a, np.full(len(a), np.nan)])
    if a.shape != (n, 3):
        raise NavinterpError(f"{what} must have shape ({n}, 3), got {a.shape}")
    return a
