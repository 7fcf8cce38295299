"""The simulator: truth trajectories with exact derivatives, sensor error models of the thesis board
and of a modern MEMS IMU, board-log / IMU-CSV writers, fixes with their truth, named presets.
See docs/simulator.md."""

from .presets import PRESETS, Scenario, SimResult, run, scenario, write
from .trajectories import GRAVITY, Leg, Motion, Path, Ramp, Trajectory, TruthState

__all__ = ["GRAVITY", "PRESETS", "Leg", "Motion", "Path", "Ramp", "Scenario", "SimResult", "Trajectory",
           "TruthState", "run", "scenario", "write"]
