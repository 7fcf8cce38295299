"""Magnetometer model (µT, body frame): the Earth's field for a location, local disturbances
(magnetic dipoles: a steel door, a radiator), an attached magnet, hard and soft iron, noise.

m_b = W·(R_bn·(B_earth + B_patches(p)) + B_magnet(t)) + h + n, with W the soft-iron matrix (3×3,
identity = none) and h the hard-iron offset (µT). The attached magnet rides on the board, so it is a
body-frame field (and is distorted by W like any field at the sensor).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

MU0_4PI = 1e-7  # µ0/4π, T·m/A


@dataclass(frozen=True)
class EarthField:
    """Total intensity (µT), inclination (° down from horizontal) and declination (° east of north).
    Defaults: Zurich, rounded World Magnetic Model values (about 48.5 µT, 63.5°, 3° E) — taken as
    given, not computed here; pass the values of another place or epoch."""

    total_ut: float = 48.5
    inclination_deg: float = 63.5
    declination_deg: float = 3.0

    def enu(self) -> np.ndarray:
        i, d = np.radians(self.inclination_deg), np.radians(self.declination_deg)
        h = self.total_ut * np.cos(i)
        return np.array([h * np.sin(d), h * np.cos(d), -self.total_ut * np.sin(i)])


@dataclass(frozen=True)
class DipolePatch:
    """A local disturbance: a magnetic dipole of `moment` (A·m², ENU) at `position` (m, ENU).
    Field μ0/4π·(3r̂(m·r̂) − m)/r³, with r limited to `min_distance` (m) so that passing through the
    source stays finite. A 10 A·m² dipole gives ~2 µT at 1 m (a steel door or radiator, assumed)."""

    name: str
    position: tuple[float, float, float]
    moment: tuple[float, float, float]
    min_distance: float = 0.3

    def field_enu(self, p: np.ndarray) -> np.ndarray:
        r = p - np.asarray(self.position)
        d = np.maximum(np.linalg.norm(r, axis=1, keepdims=True), self.min_distance)
        u = r / d
        m = np.asarray(self.moment)
        return MU0_4PI * (3 * u * (u @ m)[:, None] - m) / d**3 * 1e6  # T -> µT


@dataclass(frozen=True)
class AttachedMagnet:
    """A magnet fixed to the board between `t_on` and `t_off` (s): a constant body-frame field (µT),
    switched with a 0.5 s linear ramp (someone putting a phone down on it)."""

    t_on: float
    t_off: float
    field_body_ut: tuple[float, float, float]

    def field_body(self, t: np.ndarray) -> np.ndarray:
        on = np.clip((t - self.t_on) / 0.5, 0, 1) * np.clip((self.t_off - t) / 0.5, 0, 1)
        return on[:, None] * np.asarray(self.field_body_ut)


@dataclass(frozen=True)
class MagnetometerModel:
    """Defaults: Zurich field, no hard or soft iron, 0.1 µT white noise per sample (assumed; the
    HMC1053 resolves ~10 nT, the board's amplifier and ADC are coarser), no disturbances."""

    earth: EarthField = field(default_factory=EarthField)
    hard_iron_ut: tuple[float, float, float] = (0.0, 0.0, 0.0)
    soft_iron: tuple[tuple[float, ...], ...] = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    noise_ut: float = 0.1
    patches: tuple[DipolePatch, ...] = ()
    magnets: tuple[AttachedMagnet, ...] = ()
    resolution_ut: float = 0.0

    def describe(self) -> dict:
        return asdict(self) | {"earth_enu_ut": self.earth.enu().tolist()}

    def true_field_body(self, t: np.ndarray, rot_nb: Rotation, p: np.ndarray) -> np.ndarray:
        """The field at the sensor before hard/soft iron and noise (µT, body frame)."""
        b_n = np.broadcast_to(self.earth.enu(), p.shape).copy()
        for patch in self.patches:
            b_n += patch.field_enu(p)
        b_b = rot_nb.apply(b_n, inverse=True)
        for mag in self.magnets:
            b_b += mag.field_body(t)
        return b_b

    def measure(self, t: np.ndarray, rot_nb: Rotation, p: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        b = self.true_field_body(t, rot_nb, p) @ np.asarray(self.soft_iron).T + np.asarray(self.hard_iron_ut)
        b = b + self.noise_ut * rng.standard_normal(b.shape)
        if self.resolution_ut:
            b = np.round(b / self.resolution_ut) * self.resolution_ut
        return b
