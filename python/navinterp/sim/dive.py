"""A diving animal (the `whale-dive` preset): dives of a few hundred metres between surface
intervals, a tag with an accelerometer and magnetometer at `rate_hz` (1–5 Hz), depth at 1 Hz, GPS
fixes only while at the surface.

Kinematics (ENU, m, s): the animal swims along its body x axis (body frame forward-left-up,
right-handed) at a speed that changes from dive to dive and phase to phase, pitched down on
descent and up on ascent (±`pitch_deg`), level at the bottom and at the surface; its heading wanders
(a smoothed random walk) and turns at the bottom; a constant ocean current drifts it. Sensors: the
specific force and the Earth's field in the body frame with white noise (m/s², µT), depth =
−z with noise (m), NaN on the samples between whole seconds. The true horizontal speed, the
speed along the body axis and the pitch are kept for scoring.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from ..model import Channel, Fixes, Recording
from .magnetic import EarthField

G = 9.80665
FIELD = EarthField(50.0, 66.0, 10.2)  # µT, ° down, ° east: a high-latitude ocean (the fur seal's declination)


@dataclass
class DiveSim:
    """A simulated dive recording: the recording (accelerometer m/s², magnetometer µT, depth m),
    the surface GPS fixes (ENU m, σ), the truth per sample (position, body-axis speed, pitch) and
    the field's declination (° east)."""

    recording: Recording
    fixes: Fixes
    truth_p: np.ndarray
    speed: np.ndarray
    pitch: np.ndarray
    declination_deg: float


def whale_dive(seed: int = 0, duration_s: float = 7200.0, rate_hz: float = 5.0, dive_depth_m: float = 300.0,
               pitch_deg: float = 60.0, surface_s: float = 240.0, bottom_s: float = 300.0,
               fix_every_s: float = 60.0, fix_sigma_m: float = 5.0, current_m_s: tuple[float, float] = (0.05, -0.03),
               field: EarthField = FIELD) -> DiveSim:
    """A tag on a diving whale, 2 h: acc + mag 5 Hz, depth 1 Hz, GPS fixes at the surface only.

    See the module. GPS: a fix every `fix_every_s` while shallower than 0.5 m, with white noise of
    `fix_sigma_m` per axis (their stated σ)."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration_s, 1.0 / rate_hz)
    n = len(t)
    dt = 1.0 / rate_hz
    # phases: surface, descent, bottom, ascent, repeated; each dive its own speed, depth and pitch.
    # The depth profile is planned (so that every ascent ends at the surface) and the pitch follows
    # from it: sin(pitch) = (rate of climb) / speed.
    knots_t, knots_z, knots_u = [0.0], [0.0], [rng.uniform(0.3, 0.9)]
    while knots_t[-1] < duration_s:
        v = rng.uniform(1.2, 2.2)
        th = np.radians(pitch_deg) * rng.uniform(0.8, 1.1)
        bottom = dive_depth_m * rng.uniform(0.6, 1.2)
        u_surface = rng.uniform(0.3, 0.9)
        u_bottom = v * rng.uniform(0.6, 1.0)
        t_surface = surface_s * rng.uniform(0.7, 1.3)
        t_down = bottom / (v * np.sin(th))
        t_bottom = bottom_s * rng.uniform(0.6, 1.4)
        for dur, zk, u in ((t_surface, 0.0, u_surface), (t_down, -bottom, v), (t_bottom, -bottom, u_bottom),
                           (t_down, 0.0, v)):
            knots_t.append(knots_t[-1] + dur)
            knots_z.append(zk)
            knots_u.append(u)
    # speed: constant per phase (the phase's own), smoothed; depth: linear between the knots, smoothed
    w = max(1, round(10.0 * rate_hz))

    def smooth(x, width):
        return np.convolve(np.pad(x, (width // 2, width - 1 - width // 2), mode="edge"), np.ones(width) / width,
                           mode="valid")

    phase = np.clip(np.searchsorted(knots_t, t, side="right"), 1, len(knots_t) - 1)
    speed = smooth(np.asarray(knots_u)[phase], w)
    z = smooth(np.interp(t, knots_t, knots_z), w)
    climb = np.gradient(z, t)
    speed = np.maximum(speed, np.abs(climb) / np.sin(np.radians(85.0)))  # never steeper than 85°
    pitch = np.arcsin(np.clip(climb / speed, -1.0, 1.0))
    # heading: a random walk of 0.02 rad/√s, smoothed over 30 s
    yaw = smooth(np.cumsum(rng.normal(0.0, 0.02 * np.sqrt(dt), n)), max(1, round(30.0 * rate_hz)))
    yaw += rng.uniform(-np.pi, np.pi)
    v_n = np.column_stack([speed * np.cos(pitch) * np.cos(yaw), speed * np.cos(pitch) * np.sin(yaw), climb])
    v_n[:, :2] += current_m_s
    p = np.zeros((n, 3))
    p[1:, :2] = np.cumsum(0.5 * (v_n[1:, :2] + v_n[:-1, :2]) * dt, axis=0)
    p[:, 2] = np.minimum(z, 0.0) - 0.2  # the tag 0.2 m below the surface at the least
    roll = rng.normal(0.0, np.radians(3.0), n)
    rot = Rotation.from_euler("ZYX", np.column_stack([yaw, -pitch, roll]))  # body FLU → ENU; nose up = +pitch
    a_n = np.gradient(v_n, t, axis=0)
    a_n[:, 2] += G  # specific force: +g upwards at rest
    f_b = rot.inv().apply(a_n) + rng.normal(0.0, 0.05, (n, 3))
    m_b = rot.inv().apply(np.tile(field.enu(), (n, 1))) + rng.normal(0.0, 0.3, (n, 3))
    depth = -p[:, 2] + rng.normal(0.0, 0.05, n)
    whole = np.abs(t - np.round(t)) < 0.5 * dt
    depth[~whole] = np.nan
    channels = {"accelerometer": Channel("accelerometer", f_b, "m/s^2", ("x", "y", "z")),
                "magnetometer": Channel("magnetometer", m_b, "uT", ("x", "y", "z")),
                "depth": Channel("depth", depth, "m")}
    rec = Recording(t, channels, {"source": "simulated whale dive", "format": "simulated"})
    at_surface = np.flatnonzero(-p[:, 2] < 0.5)
    picks, last = [], -np.inf
    for i in at_surface:
        if t[i] - last >= fix_every_s:
            picks.append(i)
            last = t[i]
    idx = np.array(picks, dtype=int)
    fp = p[idx].copy()
    fp[:, :2] += rng.normal(0.0, fix_sigma_m, (len(idx), 2))
    fp[:, 2] = np.nan  # GPS gives no useful height here; depth does
    sig = np.full((len(idx), 3), fix_sigma_m)
    fixes = Fixes(t[idx], fp, sig)
    return DiveSim(rec, fixes, p, speed, pitch, field.declination_deg)
