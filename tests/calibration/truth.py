"""Simulated truth for the calibration tests: known parameters and fixed seeds.

Magnetometer and accelerometer/gyro readings come from the project simulator (navinterp.sim);
the thesis-count temperature drift and static segments are generated here, as the simulator
applies the count model only inside its board-log writer."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from navinterp.calibration.accelerometer import StaticSegment


def coverage_2sigma(errors: np.ndarray, stderr: np.ndarray) -> float:
    """Fraction of |error| < 2σ over all runs and parameters."""
    return float(np.mean(np.abs(errors) < 2 * stderr))


def lower_factor(A: np.ndarray) -> np.ndarray:
    """Lower-triangular L with positive diagonal and LᵀL = AᵀA (the part of A that norms can see)."""
    J = np.eye(3)[::-1]
    C = np.linalg.cholesky(J @ (A.T @ A) @ J)
    return J @ C.T @ J


def static_orientations(n: int, rng: np.random.Generator) -> Rotation:
    """n orientations spread over the sphere of gravity directions: the six faces, then random."""
    faces = np.array([[0, 0, 1], [0, 0, -1], [1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]], dtype=float)
    extra = rng.standard_normal((max(0, n - 6), 3))
    up = np.vstack([faces, extra / np.linalg.norm(extra, axis=1)[:, None]])[:n]
    # body-frame 'up' vectors -> rotations nav<-body that map body `up` to nav z
    return Rotation.align_vectors(np.tile([0, 0, 1.0], (n, 1)), up)[0] if n == 1 else \
        Rotation.concatenate([Rotation.align_vectors([[0, 0, 1.0]], [u])[0] for u in up])


def static_segments(model, rots: Rotation, rng: np.random.Generator, n_per: int = 400, rate: float = 100.0,
                    g: float = 9.80665) -> list[StaticSegment]:
    """Static segments of a TriadModel (sim) accelerometer in the given orientations."""
    segs = []
    for i in range(len(rots)):
        f_body = rots[i].apply([0, 0, g], inverse=True)
        t = np.arange(n_per) / rate
        y, _ = model.measure(np.tile(f_body, (n_per, 1)), t, np.full(n_per, model.t_cal_c), rng)
        segs.append(StaticSegment(0, n_per, y.mean(axis=0), y.std(axis=0, ddof=1) / np.sqrt(n_per), f"sim{i}"))
    return segs
