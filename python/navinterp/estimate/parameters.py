"""The double-integration methods' parameters as a Solution reports them: scale, offset (o = ō +
c/σ with its σ by the delta method), start position and velocity with where each came from (fixes
or prior), and the calibration as it stood after each fix (`parameter_history`, the report's
"estimated sensor errors over time")."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..solution import Parameter
from .linear_model import AXES, OFFSET_C, S0, SCALE, V0


def parameter_history(history: list[dict], center: np.ndarray) -> dict:
    """The accelerometer scale factors and offsets (with σ) after each fix of `ongoing`, in the
    form the report plots ("estimated sensor errors over time"); offset = centering + c/σ."""
    out: dict[str, Any] = {"t": [], "values": {}, "sigmas": {}}
    for entry in history:
        if entry["x"] is None:
            continue
        names, x, cov = entry["names"], entry["x"], entry["covariance"]
        out["t"].append(entry["t"])
        for j, a in enumerate(AXES):
            if f"scale_{a}" not in names:
                continue
            i = names.index(f"scale_{a}")
            out["values"].setdefault(f"scale_{a}", []).append(float(x[i]))
            out["sigmas"].setdefault(f"scale_{a}", []).append(float(np.sqrt(cov[i, i])))
            if f"c_{a}" in names:
                k = names.index(f"c_{a}")
                g = np.array([-x[k] / x[i] ** 2, 1.0 / x[i]])
                sub = cov[np.ix_([i, k], [i, k])]
                out["values"].setdefault(f"offset_{a}", []).append(float(center[j] + x[k] / x[i]))
                out["sigmas"].setdefault(f"offset_{a}", []).append(float(np.sqrt(g @ sub @ g)))
    return out


def parameters_of(x, cov, center, keep, prior, fit) -> dict[str, Parameter]:
    info = np.ones(len(x))
    info[keep] = fit.information_from_fixes
    out = {}
    for j, a in enumerate(AXES):
        i_s, i_c, i_p, i_v = (g.start + j for g in (SCALE, OFFSET_C, S0, V0))
        src = source_of(info[i_s])
        out[f"scale_{a}"] = Parameter(f"scale_{a}", x[i_s], float(np.sqrt(cov[i_s, i_s])), "1", src, 1.0,
                                      float(prior.sigma[i_s]), float(info[i_s]),
                                      f"accelerometer scale factor, body {a}")
        if keep[i_c]:
            # offset o = ō + c/σ; its variance by the delta method
            s, c = x[i_s], x[i_c]
            g = np.array([-c / s**2, 1.0 / s])
            sub = cov[np.ix_([i_s, i_c], [i_s, i_c])]
            out[f"offset_{a}"] = Parameter(f"offset_{a}", float(center[j] + c / s), float(np.sqrt(g @ sub @ g)),
                                           "m/s^2", "fixes", description=f"accelerometer offset, body {a}")
        if keep[i_p]:
            out[f"s0_{a}"] = Parameter(f"s0_{a}", x[i_p], float(np.sqrt(cov[i_p, i_p])), "m", "fixes",
                                       description=f"start position, {a}")
        if keep[i_v]:
            held = bool(np.isfinite(prior.sigma[i_v]))  # by the rest prior
            out[f"v0_{a}"] = Parameter(f"v0_{a}", x[i_v], float(np.sqrt(cov[i_v, i_v])), "m/s",
                                       source_of(info[i_v]) if held else "fixes", 0.0 if held else None,
                                       float(prior.sigma[i_v]) if held else None, float(info[i_v]),
                                       f"start velocity, {a}")
    return out


def source_of(info: float) -> str:
    if info >= 0.9:
        return "fixes"
    if info <= 0.5:
        return "prior"
    return "fixes+prior"

