"""The calibration of a Solution (every estimated parameter with value, standard deviation, unit and
source, the covariance, the fit's notes) as JSON or TOML, read back identically by `read_calibration`.

Layout (the same in both):

    method = "parallel-double"
    frame = "ENU"
    parameter_names = ["scale_x", ...]          # order of the covariance rows
    covariance = [[...], ...]                   # units: products of the parameters' units
    notes = ["..."]
    [fit]                                       # scalar fit statistics (chi2, dof, ...)
    [parameters.scale_x]
    value = 0.98, sigma = 0.01, unit = "1", source = "fixes", information = 1.0, description = "..."
    prior_mean = 1.0, prior_sigma = 0.05        # only when the parameter has a prior

JSON cannot hold NaN or infinity: there they are the strings "NaN", "Infinity", "-Infinity" (TOML
writes nan and inf). A missing covariance is absent.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from ..errors import NavinterpError
from ..estimate.solution import Parameter, Solution
from .atomic import write_text

# metadata that differs between identical runs (timings): kept on the Solution for benchmarks, never
# written, so that identical inputs give byte-identical files
LOG_ONLY = frozenset({"iterations_s"})

_NONFINITE = {"NaN": math.nan, "Infinity": math.inf, "-Infinity": -math.inf}


def calibration_dict(solution: Solution) -> dict[str, Any]:
    """The calibration as plain data (floats, strings, lists, dicts)."""
    params = {}
    for name, p in solution.parameters.items():
        d: dict[str, Any] = {"value": float(p.value), "sigma": float(p.sigma), "unit": p.unit, "source": p.source,
                             "information": float(p.information), "description": p.description}
        if p.prior_mean is not None:
            d["prior_mean"] = float(p.prior_mean)
        if p.prior_sigma is not None:
            d["prior_sigma"] = float(p.prior_sigma)
        params[name] = d
    fit = {k: _plain_scalar(v) for k, v in solution.metadata.items()
           if _plain_scalar(v) is not None and k not in LOG_ONLY}
    out: dict[str, Any] = {
        "content": "navinterp calibration",
        "navinterp_version": __version__,
        "method": solution.method,
        "frame": solution.frame_name,
        "parameter_names": list(solution.parameter_names),
        "notes": list(solution.notes),
        "fit": fit,
        "parameters": params,
    }
    if solution.covariance is not None:
        out["covariance"] = np.asarray(solution.covariance, dtype=np.float64).tolist()
    return out


def _plain_scalar(v: Any) -> Any:
    """Scalar fit statistics and short lists of numbers (e.g. chi2, dof, centring offsets); None for others."""
    if isinstance(v, np.generic) and v.dtype.kind in "iuf":
        return v.item()
    if isinstance(v, (bool, int, float, str)):
        return v
    if isinstance(v, (list, tuple)) and 0 < len(v) <= 100 and all(
            isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
        return [float(x) for x in v]
    return None


def parameters_from_dict(d: dict[str, Any]) -> dict[str, Parameter]:
    """The parameters (value, standard error, unit, source) of a calibration document as read by
    `read_calibration`, by name."""
    out = {}
    for name, p in d.get("parameters", {}).items():
        try:
            out[name] = Parameter(name=name, value=float(p["value"]), sigma=float(p["sigma"]), unit=str(p["unit"]),
                                  source=str(p["source"]), prior_mean=p.get("prior_mean"),
                                  prior_sigma=p.get("prior_sigma"), information=float(p.get("information", 1.0)),
                                  description=str(p.get("description", "")))
        except KeyError as e:
            raise NavinterpError(f"calibration parameter {name!r} lacks {e.args[0]!r}") from None
    return out


def _encode(x: Any) -> Any:
    if isinstance(x, float) and not math.isfinite(x):
        return "NaN" if math.isnan(x) else ("Infinity" if x > 0 else "-Infinity")
    if isinstance(x, dict):
        return {k: _encode(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_encode(v) for v in x]
    return x


def _decode(x: Any, key: str = "") -> Any:
    if isinstance(x, str) and x in _NONFINITE and key not in ("unit", "source", "description", "method", "frame"):
        return _NONFINITE[x]
    if isinstance(x, dict):
        return {k: _decode(v, k) for k, v in x.items()}
    if isinstance(x, list):
        return [_decode(v, key) for v in x]
    return x


def write_calibration(solution: Solution, path: str | Path) -> Path:
    """Write the calibration as .json or .toml (chosen by the suffix). Returns the path."""
    path = Path(path)
    d = calibration_dict(solution)
    suffix = path.suffix.lower()
    if suffix == ".json":
        write_text(path, json.dumps(_encode(d), indent=2, allow_nan=False) + "\n")
    elif suffix == ".toml":
        import tomli_w

        header = ("# navinterp calibration: value and sigma (one standard deviation) in `unit`; source = what "
                  "determined it (fixes, prior, fixes+prior)\n")
        write_text(path, header + tomli_w.dumps(d))
    else:
        raise NavinterpError(f"{path}: cannot tell the output format from {path.suffix!r}; use .json or .toml")
    return path


def read_calibration(path: str | Path) -> dict[str, Any]:
    """Read a calibration file (.json or .toml) back into the dictionary `calibration_dict` gives."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".json", ".toml"):
        raise NavinterpError(f"{path}: not a .json or .toml calibration file")
    try:
        text = path.read_text(encoding="utf-8")
        if suffix == ".json":
            d = _decode(json.loads(text))
        else:
            if sys.version_info >= (3, 11):
                import tomllib
            else:  # pragma: no cover
                import tomli as tomllib
            d = tomllib.loads(text)
    except (UnicodeDecodeError, ValueError) as e:  # JSONDecodeError and TOMLDecodeError are ValueErrors
        raise NavinterpError(f"{path}: not a readable calibration file ({e})") from None
    if not isinstance(d, dict) or d.get("content") != "navinterp calibration" or not isinstance(
            d.get("parameters", {}), dict):
        raise NavinterpError(f"{path}: not a navinterp calibration file (content = 'navinterp calibration')")
    return d
