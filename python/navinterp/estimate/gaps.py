"""Recordings with gaps, treated as gaps (`navinterp.interpolate`, issue 14).

Every method integrates sample to sample; across a gap — no samples for longer than
`model.GAP_FACTOR` (10) median intervals and at least `SPLIT_GAP_S` — one integration step would
span the whole gap with the motion before it, and a fit through fixes on both sides would bend its
calibration to absorb that step. So the recording is split at such gaps into pieces, each solved on
its own with the fixes inside it (the same method; where a piece's fixes do not meet a named
method's requirements, `auto` on that piece, with a note saying why), and the pieces joined:
positions, σ, velocity and attitude per sample as each piece gave them; a piece without a fix has
no position (NaN, "unknown" in the notes: nothing to tie it to); fixes that fall into a gap are kept
in the solution's fixes with NaN residuals and named in a note. Each piece's calibration parameters
are kept under their name with "@pieceK" appended (K from 1); the joined covariance is block
diagonal (the pieces share no data). Shorter gaps (under `SPLIT_GAP_S`) stay inside a piece and
are noted as before."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from itertools import pairwise

import numpy as np

from ..errors import NavinterpError
from ..model import GAP_FACTOR, Fixes, Recording, time_gaps
from ..solution import Solution

# a gap shorter than this (s) is integrated across: a few lost samples of a 100 Hz stream cost the
# integration less than a split costs the fit (the piece before it loses the fixes after it)
SPLIT_GAP_S = 1.0


def split_points(t: np.ndarray) -> np.ndarray:
    """Indices k where the recording is split: no samples between t[k] and t[k + 1] for longer than
    GAP_FACTOR median intervals and at least SPLIT_GAP_S."""
    t = np.asarray(t, dtype=np.float64)
    gaps = time_gaps(t, GAP_FACTOR)
    return gaps[(t[gaps + 1] - t[gaps]) >= SPLIT_GAP_S]


def _span(t0: float, t1: float) -> str:
    return f"{t0:.6g}–{t1:.6g} s"


def solve_in_pieces(recording: Recording, fixes: Fixes, method: str, options: dict,
                    solve: Callable[[Recording, Fixes, str, dict], Solution],
                    fixes_inside: Callable[[Recording, Fixes], tuple[Fixes, list[str], dict]],
                    meets: Callable[[str, Recording, Fixes, dict], str | None]) -> Solution | None:
    """The solution of `recording` split at its gaps, or None when it has no gap to split at.
    `solve(piece, piece_fixes, method, options)` fits one piece; `fixes_inside(piece, fixes)` picks
    a piece's fixes (raising NavinterpError when none lies inside); `meets(method, piece, fixes,
    options)` is None when a named method can run on a piece, else what it lacks."""
    cuts = split_points(recording.t)
    if not cuts.size:
        return None
    t = recording.t
    bounds = [0, *(int(k) + 1 for k in cuts), len(t)]
    parts: list[tuple[slice, Solution | None, str]] = []
    notes = [f"the recording has {cuts.size} gap{'s' if cuts.size > 1 else ''} of at least {SPLIT_GAP_S:g} s "
             f"(and {GAP_FACTOR:g}x the median sample interval): "
             + ", ".join(f"{_span(float(t[k]), float(t[k + 1]))}" for k in cuts)
             + f"; it is solved in {len(bounds) - 1} pieces, each with the fixes inside it"]
    for k, (i0, i1) in enumerate(pairwise(bounds), start=1):
        piece = recording.select(slice(i0, i1))
        span = _span(float(t[i0]), float(t[i1 - 1]))
        label = f"piece {k} ({span})"
        if i1 - i0 < 3:
            parts.append((slice(i0, i1), None, f"{label}: {i1 - i0} sample(s), too few to integrate: position unknown"))
            continue
        try:
            used, _, _ = fixes_inside(piece, fixes)
        except NavinterpError:
            parts.append((slice(i0, i1), None, f"{label}: no fix: position unknown (NaN)"))
            continue
        how = method
        if method != "auto":
            lacking = meets(method, piece, used, options)
            if lacking is not None:
                how = "auto"
                notes.append(f"{label}: {method} cannot run ({lacking}); auto solved this piece")
        try:
            sol = solve(piece, used, how, options)
        except NavinterpError as e:
            if how == "auto":
                raise NavinterpError(f"{label}: {e}") from None
            sol = solve(piece, used, "auto", options)
            notes.append(f"{label}: {method} failed ({e}); auto solved this piece")
        parts.append((slice(i0, i1), sol, f"{label}: {sol.method}, {len(used)} fix{'es' if len(used) != 1 else ''}"))
    return _join(recording, fixes, parts, notes)


def _join(recording: Recording, fixes: Fixes, parts: list[tuple[slice, Solution | None, str]],
          notes: list[str]) -> Solution:
    n = len(recording.t)
    position = np.full((n, 3), np.nan)
    sigma = np.full((n, 3), np.nan)
    solved = [s for _, s, _ in parts if s is not None]
    if not solved:
        raise NavinterpError("no piece of the recording between its gaps holds a fix: nothing to tie the path to")
    velocity = np.full((n, 3), np.nan) if any(s.velocity is not None for s in solved) else None
    attitude = np.full((n, 4), np.nan) if any(s.attitude is not None for s in solved) else None
    residuals = np.full((len(fixes), 3), np.nan)
    taken = np.zeros(len(fixes), dtype=bool)
    parameters: dict = {}
    names: list[str] = []
    blocks: list[np.ndarray] = []
    pieces_meta = []
    methods = []
    for k, (sl, sol, label) in enumerate(parts, start=1):
        notes.append(label)
        meta = {"piece": k, "t0_s": float(recording.t[sl.start]), "t1_s": float(recording.t[sl.stop - 1]),
                "samples": sl.stop - sl.start, "method": None if sol is None else sol.method}
        pieces_meta.append(meta)
        if sol is None:
            continue
        methods.append(sol.method)
        position[sl] = sol.position
        sigma[sl] = sol.position_sigma
        if velocity is not None and sol.velocity is not None:
            velocity[sl] = sol.velocity
        if attitude is not None and sol.attitude is not None:
            attitude[sl] = sol.attitude
        # each piece's fixes are the joined fixes at the same times (an edge fix may have been moved
        # onto the piece's first or last sample: matched by the nearest time within the piece's tolerance)
        for j, ft in enumerate(sol.fixes.t):
            i = int(np.argmin(np.where(taken, np.inf, np.abs(fixes.t - ft))))
            taken[i] = True
            residuals[i] = sol.residuals[j]
        for name, p in sol.parameters.items():
            parameters[f"{name}@piece{k}"] = replace(p, name=f"{name}@piece{k}")
        if sol.covariance is not None and sol.parameter_names:
            names.extend(f"{nm}@piece{k}" for nm in sol.parameter_names)
            blocks.append(np.asarray(sol.covariance, dtype=np.float64))
        notes.extend(f"piece {k}: {note}" for note in sol.notes)
        meta["notes"] = list(sol.notes)
        if "time_offset_s" in sol.metadata:
            meta["time_offset_s"] = sol.metadata["time_offset_s"]
    if (~taken).any():
        notes.append(f"{int((~taken).sum())} fixes fall into a gap or a piece that could not be solved and are not "
                     "used: " + ", ".join(f"{v:.6g} s" for v in fixes.t[~taken][:5])
                     + (" …" if (~taken).sum() > 5 else ""))
    covariance = None
    if blocks:
        size = sum(len(b) for b in blocks)
        covariance = np.zeros((size, size))
        at = 0
        for b in blocks:
            covariance[at:at + len(b), at:at + len(b)] = b
            at += len(b)
    unique = list(dict.fromkeys(methods))
    out = Solution(method=unique[0] if len(unique) == 1 else " + ".join(unique), t=recording.t.copy(),
                   position=position, position_sigma=sigma, fixes=fixes, residuals=residuals,
                   parameters=parameters, covariance=covariance, parameter_names=tuple(names) if blocks else (),
                   velocity=velocity, attitude=attitude, frame_name=solved[0].frame_name, notes=notes,
                   metadata={"pieces": pieces_meta})
    disturbance = [s.metadata.get("magnetic_disturbance") for _, s, _ in parts if s is not None]
    if any(d is not None for d in disturbance):
        mask = np.zeros(n, dtype=bool)
        for sl, s, _ in parts:
            if s is not None and s.metadata.get("magnetic_disturbance") is not None:
                mask[sl] = s.metadata["magnetic_disturbance"]
        out.metadata["magnetic_disturbance"] = mask
    return out
