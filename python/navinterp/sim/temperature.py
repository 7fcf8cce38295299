"""Temperature profiles (°C over time, s): constant, linear ramp, and the thesis's fridge test
(a step to a new ambient, approached exponentially with the board's thermal time constant)."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

T_CAL_C = 25.88  # °C, the thesis's calibration temperature (2261.0136 counts, Table 4.2)


@dataclass(frozen=True)
class Constant:
    """Constant temperature; default the thesis calibration temperature, 25.88 °C (Table 4.2)."""

    celsius: float = T_CAL_C

    def __call__(self, t: np.ndarray) -> np.ndarray:
        return np.full(np.shape(t), self.celsius)

    def describe(self) -> dict:
        return {"kind": "constant", **asdict(self)}


@dataclass(frozen=True)
class Ramp:
    """Linear from `start_c` at `t0` s to `end_c` at `t1` s, constant outside; defaults: the board
    warming by 2 °C over 10 minutes in the hand (assumed)."""

    start_c: float = T_CAL_C
    end_c: float = T_CAL_C + 2.0
    t0: float = 0.0
    t1: float = 600.0

    def __call__(self, t: np.ndarray) -> np.ndarray:
        return np.interp(t, [self.t0, self.t1], [self.start_c, self.end_c])

    def describe(self) -> dict:
        return {"kind": "ramp", **asdict(self)}


@dataclass(frozen=True)
class Step:
    """The fridge test: `start_c` until `t_step` s, then an exponential approach to `end_c` with
    time constant `tau_s`. Defaults: room (25.88 °C) to fridge 3.8 °C — the thesis's two static
    recordings, 2261 and 1463 temperature counts (Table 4.2) — with an assumed 300 s time constant
    of a small board in still air."""

    start_c: float = T_CAL_C
    end_c: float = 3.8
    t_step: float = 0.0
    tau_s: float = 300.0

    def __call__(self, t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, dtype=np.float64)
        decay = np.exp(-np.clip(t - self.t_step, 0.0, None) / self.tau_s)
        return self.end_c + (self.start_c - self.end_c) * decay

    def describe(self) -> dict:
        return {"kind": "step", **asdict(self)}
