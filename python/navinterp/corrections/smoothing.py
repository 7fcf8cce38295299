"""Block averaging, the thesis's "smooth size" (ch. 5.2, Figures 5.2-5.3)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .. import _core
from ..errors import NavinterpError
from ..model import Recording


def block_average(recording: Recording, block: int) -> Recording:
    """Average every `block` consecutive samples of all channels and of the time vector, so each
    averaged sample sits at the mean time of the samples it stands for. A final partial block is
    kept (the mean of the samples it has). Raw counts are averaged too (as floats)."""
    if not isinstance(block, (int, np.integer)) or block < 1:
        raise NavinterpError(f"block size must be a positive integer number of samples, got {block!r}")
    if block == 1:
        return recording

    def avg(a: np.ndarray) -> np.ndarray:
        a2 = np.ascontiguousarray(np.asarray(a, dtype=np.float64).reshape(len(a), -1))
        return _core.block_average(a2, int(block)).reshape((-1, *np.shape(a)[1:]))

    channels = {}
    for name, ch in recording.channels.items():
        channels[name] = replace(
            ch,
            data=avg(ch.data),
            raw=None if ch.raw is None else avg(ch.raw),
            # a block is saturated if any of its samples was
            saturated=None if ch.saturated is None else _any_in_blocks(ch.saturated, block),
        )
    meta = dict(recording.metadata, block_average=int(block))
    return Recording(avg(recording.t), channels, meta)


def _any_in_blocks(mask: np.ndarray, block: int) -> np.ndarray:
    n = len(mask)
    idx = np.arange(0, n, block)
    return np.logical_or.reduceat(mask, idx, axis=0)
