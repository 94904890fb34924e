"""The planners' random stream: seeded uniform numbers, injectable, recordable and replayable."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import torch

from .exceptions import InvalidConfigError

_BLOCK = 4096


class RandomStream:
    """Uniform float64 numbers in [0, 1) from a seeded ``torch.Generator``.

    The numbers are drawn from the generator in blocks and handed out in order. A block of n
    draws equals n single draws of the same generator, so the stream is the one the planners
    used before it became an object: same seed, same numbers, same trees.

    A planner takes every random number it needs from its stream (the goal-bias coin, the
    coordinates of a box sample, the anchor and noise of an on-manifold sample, a goal region's
    samples). Handing two planners streams with the same numbers, for instance a
    :class:`RecordedStream` of what one run drew, drives both by the same samples.

    Args:
        seed: seed of the generator, 0 <= seed < 2**63.
        record: keep every number handed out in :attr:`drawn` (for replay).
    """

    def __init__(self, seed: int = 0, record: bool = False) -> None:
        if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**63:
            raise InvalidConfigError(f"seed must be an integer in [0, 2**63); got {seed!r}")
        self.seed = seed
        self.record = record
        self.reset()

    def reset(self) -> None:
        """Restart the stream from its seed (and forget what was recorded)."""
        self._gen = torch.Generator().manual_seed(self.seed)
        self._buf = np.empty(0)
        self._pos = 0
        self.drawn: list[float] = []

    def _refill(self, need: int) -> None:
        rest = self._buf[self._pos :]
        more = torch.rand(max(_BLOCK, need), generator=self._gen, dtype=torch.float64).numpy()
        self._buf = np.concatenate([rest, more])
        self._pos = 0

    def uniform(self, n: int) -> np.ndarray:
        """The next n numbers: (n,) float64 in [0, 1) (a fresh array the caller may keep)."""
        if self._pos + n > len(self._buf):
            self._refill(n)
        out = self._buf[self._pos : self._pos + n].copy()
        self._pos += n
        if self.record:
            self.drawn.extend(out.tolist())
        return out

    def random(self) -> float:
        """The next number, as a Python float in [0, 1)."""
        if self._pos >= len(self._buf):
            self._refill(1)
        v = float(self._buf[self._pos])
        self._pos += 1
        if self.record:
            self.drawn.append(v)
        return v

    def normal(self, n: int) -> np.ndarray:
        """n standard normal numbers by Box-Muller, two uniforms each: (n,) float64."""
        u = self.uniform(2 * n).reshape(n, 2)
        r = np.sqrt(-2.0 * np.log1p(-u[:, 0]))  # 1 - u in (0, 1]: never log(0)
        return r * np.cos(2 * math.pi * u[:, 1])


class RecordedStream(RandomStream):
    """Replays given numbers in order (e.g. ``RandomStream(record=True).drawn`` of another run).

    Args:
        values: the numbers, each in [0, 1).

    Raises:
        InvalidConfigError: a value outside [0, 1); running out of numbers raises
            :class:`IndexError` in the planner, so a replay never silently goes random.
    """

    def __init__(self, values: Sequence[float]) -> None:
        arr = np.asarray(values, dtype=np.float64).reshape(-1)
        if len(arr) and not bool(((arr >= 0) & (arr < 1)).all()):
            raise InvalidConfigError("recorded values must lie in [0, 1)")
        self._values = arr
        self.seed = 0
        self.record = False
        self.reset()

    def reset(self) -> None:
        self._buf = self._values
        self._pos = 0
        self.drawn = []

    def _refill(self, need: int) -> None:
        raise IndexError(f"recorded stream exhausted after {len(self._values)} numbers")
